/* SPDX-License-Identifier: GPL-3.0-or-later */
/* glTF 2.0 binary (.glb) writer (Khronos glTF 2.0 specification, §4.4 binary format): one mesh
 * per stored mesh shared by all nodes that use it, TRS nodes with scale (1,1,-1) for mirrored
 * copies, the hierarchy of instances (thesis ch. 9) as a node tree repeated per instance, and
 * EXT_mesh_gpu_instancing for repeated leaves. See tessera/export.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic_file.h"
#include "tessera/export.h"
#include "util.h"

typedef struct {
  unsigned char *data;
  size_t size, cap;
} bytes_buf;

static int put(bytes_buf *b, const void *p, size_t n) {
  if (tsr_grow((void **)&b->data, &b->cap, b->size + n, 1)) return -1;
  memcpy(b->data + b->size, p, n);
  b->size += n;
  return 0;
}
static int pad4(bytes_buf *b, unsigned char with) {
  while (b->size % 4)
    if (put(b, &with, 1)) return -1;
  return 0;
}

typedef struct {
  char *s;
  size_t len, cap;
} text_buf;

static int tprintf(text_buf *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#include <stdarg.h>
static int tprintf(text_buf *t, const char *fmt, ...) {
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    size_t room = t->cap - t->len;
    int n = vsnprintf(t->s ? t->s + t->len : NULL, t->s ? room : 0, fmt, ap);
    va_end(ap);
    if (n < 0) return -1;
    if ((size_t)n < room) {
      t->len += (size_t)n;
      return 0;
    }
    if (tsr_grow((void **)&t->s, &t->cap, t->len + (size_t)n + 1, 1)) return -1;
  }
}

/* Appends a mesh's buffers and returns the accessor indices through *pos_acc, *idx_acc. */
static int add_mesh(bytes_buf *bin, text_buf *views, text_buf *accs, size_t *n_views, size_t *n_accs, const tsr_mesh_shape *s,
                    const double offset[3]) {
  size_t pos_off = bin->size;
  float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < s->n_vertices; ++v) {
    float q[3];
    for (int k = 0; k < 3; ++k) {
      q[k] = (float)(s->positions[3 * v + k] + offset[k]);
      if (q[k] < mn[k]) mn[k] = q[k];
      if (q[k] > mx[k]) mx[k] = q[k];
    }
    if (put(bin, q, sizeof q)) return -1;
  }
  size_t pos_len = bin->size - pos_off, idx_off = bin->size;
  int small = s->n_vertices <= 65535;
  for (size_t i = 0; i < 3 * s->n_triangles; ++i) {
    if (small) {
      uint16_t x = (uint16_t)s->triangles[i];
      if (put(bin, &x, 2)) return -1;
    } else if (put(bin, &s->triangles[i], 4)) {
      return -1;
    }
  }
  size_t idx_len = bin->size - idx_off;
  if (pad4(bin, 0)) return -1;
  if (tprintf(views, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34962}", *n_views ? "," : "", pos_off,
              pos_len) ||
      tprintf(views, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34963}", idx_off, idx_len))
    return -1;
  if (tprintf(accs,
              "%s{\"bufferView\":%zu,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\",\"min\":[%.9g,%.9g,%.9g],"
              "\"max\":[%.9g,%.9g,%.9g]}",
              *n_accs ? "," : "", *n_views, s->n_vertices, mn[0], mn[1], mn[2], mx[0], mx[1], mx[2]) ||
      tprintf(accs, ",{\"bufferView\":%zu,\"componentType\":%d,\"count\":%zu,\"type\":\"SCALAR\"}", *n_views + 1,
              small ? 5123 : 5125, 3 * s->n_triangles))
    return -1;
  *n_views += 2;
  *n_accs += 2;
  return 0;
}

typedef struct {
  bytes_buf bin;
  text_buf views, accs, meshes, nodes, roots;
  size_t n_views, n_accs, n_nodes, n_roots;
  int oom;
  const tsr_instancing *in;
  int gpu_instancing;
  /* EXT_mesh_gpu_instancing groups of each HAG node (index n_nodes: a one-level scene's root),
   * computed and written once, shared by the node's copies */
  size_t **groups;      /* per node: triples (mesh, TRANSLATION accessor, ROTATION accessor) */
  size_t *n_groups;
  unsigned char *grouped_done;
  unsigned char *tile_grouped; /* scratch: n_tiles */
  size_t *variant_first;       /* per HAG node: the group slot of its variant 0 (variants follow) */
  int used_instancing;
  size_t *fixed_mesh;          /* per stored mesh written as a part with fixed triangles: their glTF mesh */
  unsigned char *whole;        /* per stored mesh: written whole although in->parts has a part (tsr_glb_whole_meshes) */
} glb_writer;

/* Whether stored mesh i is written as its symmetry part in this file. */
static int as_part(const glb_writer *w, size_t i) {
  return tsr_instancing_mesh_compressed(w->in, i) && !(w->whole && w->whole[i]);
}

tsr_status tsr_glb_whole_meshes(const tsr_instancing *in, const tsr_hierarchy *h, unsigned char *whole, tsr_error *err) {
  memset(whole, 0, in->n_meshes);
  if (!in->parts) return TSR_OK;
  size_t *drawn = tsr_calloc_array(in->n_meshes + 1, sizeof(size_t));
  tsr_tile_instance *placed = h ? tsr_alloc_array(in->n_tiles + 1, sizeof *placed) : NULL;
  if (!drawn || (h && !placed)) {
    free(drawn), free(placed);
    return tsr_error_set(err, TSR_ERR_MEMORY, "glTF: out of memory");
  }
  tsr_status st = h ? tsr_hierarchy_placements(in, h, NULL, placed, err) : TSR_OK;
  for (size_t k = 0; !st && k < in->n_tiles; ++k) drawn[h ? placed[k].mesh : in->tiles[k].mesh]++;
  for (size_t i = 0; !st && i < in->n_meshes; ++i) {
    if (!tsr_instancing_mesh_compressed(in, i)) continue;
    const tsr_mesh_part *p = &in->parts[i];
    const tsr_mesh_shape *S = &in->shapes[i];
    double idx = S->n_vertices <= 65535 ? 2 : 4;
    double whole_bytes = 12.0 * (double)S->n_vertices + 3 * idx * (double)S->n_triangles;
    double kids = (double)p->n_elements + (p->n_fixed ? 1 : 0);
    double part_bytes = 12.0 * (double)(p->part_shape.n_vertices + p->fixed_shape.n_vertices) +
                        3 * idx * (double)(p->n_part + p->n_fixed) + (p->n_fixed ? 400 : 0) + 64 * kids * (double)drawn[i];
    whole[i] = part_bytes >= whole_bytes;
  }
  free(drawn), free(placed);
  return st;
}

static void append_mesh(glb_writer *w, const tsr_mesh_shape *s, const double offset[3], size_t material) {
  w->oom |= add_mesh(&w->bin, &w->views, &w->accs, &w->n_views, &w->n_accs, s, offset);
  w->oom |= tprintf(&w->meshes, "%s{\"primitives\":[{\"attributes\":{\"POSITION\":%zu},\"indices\":%zu,\"material\":%zu,\"mode\":4}]}",
                    w->meshes.len ? "," : "", w->n_accs - 2, w->n_accs - 1, material);
}

static size_t material_of(const glb_writer *w, uint32_t cls, int no_colors) { return no_colors || !w->in ? 0 : cls; }

static size_t transform_node(glb_writer *w, const double M[9], const double t[3], const text_buf *kids, size_t n_kids);

/* Appends a node drawing glTF mesh `mesh` by (M, t) (identity: no transform), returns its index. */
static size_t mesh_node(glb_writer *w, size_t mesh, const double *M, const double *t) {
  w->oom |= tprintf(&w->nodes, "%s{\"mesh\":%zu", w->n_nodes ? "," : "", mesh);
  if (M) {
    double R[9], q[4];
    int mirrored;
    tsr_isometry_decompose(M, R, &mirrored, NULL, q);
    float qf[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]}, tf[3] = {(float)t[0], (float)t[1], (float)t[2]};
    w->oom |= tprintf(&w->nodes, ",\"translation\":[%.9g,%.9g,%.9g]", tf[0], tf[1], tf[2]);
    if (!(qf[0] == 0 && qf[1] == 0 && qf[2] == 0 && qf[3] == 1))
      w->oom |= tprintf(&w->nodes, ",\"rotation\":[%.9g,%.9g,%.9g,%.9g]", qf[0], qf[1], qf[2], qf[3]);
    if (mirrored) w->oom |= tprintf(&w->nodes, ",\"scale\":[1,1,-1]");
  }
  w->oom |= tprintf(&w->nodes, "}");
  return w->n_nodes++;
}

/* Appends the node placing stored mesh `mesh` by (M, t) and returns its index: one node using
 * the mesh, or, for a mesh written as a part under a subgroup K of its symmetries
 * (tessera/symmetry_parts.h), a node of the transform whose children draw the part's mesh under
 * each element of K (mirrored ones by negative-determinant TRS, as for mirrored tiles) and the
 * fixed triangles' mesh: nodes have one parent, so every copy repeats those few nodes while
 * the meshes are shared. */
static size_t tile_node(glb_writer *w, uint32_t mesh, const double *M, const double *t) {
  if (!as_part(w, mesh)) return mesh_node(w, mesh, M, t);
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  const tsr_mesh_part *p = &w->in->parts[mesh];
  size_t parent = w->n_nodes, n_kids = p->n_elements + (p->n_fixed ? 1 : 0);
  text_buf kids = {0};
  for (size_t e = 0; e < n_kids; ++e) w->oom |= tprintf(&kids, e ? ",%zu" : "%zu", parent + 1 + e);
  (void)transform_node(w, M ? M : I, M ? t : zero, &kids, n_kids);
  free(kids.s);
  for (size_t e = 0; e < p->n_elements; ++e) (void)mesh_node(w, mesh, e ? p->elements[e] : NULL, zero);
  if (p->n_fixed) (void)mesh_node(w, w->fixed_mesh[mesh], NULL, NULL);
  return parent;
}

/* The instancing groups of a list of own tiles: every stored mesh placed (not in place) with a
 * proper map at least twice; its TRANSLATION and ROTATION accessors appended to the buffer. */
static void make_groups(glb_writer *w, size_t slot, const uint32_t *own_tiles, size_t n_own) {
  w->grouped_done[slot] = 1;
  const tsr_instancing *in = w->in;
  size_t *count = tsr_calloc_array(in->n_meshes + 1, sizeof(size_t));
  size_t *list = tsr_calloc_array(3 * n_own + 3, sizeof(size_t));
  if (!count || !list) {
    free(count), free(list);
    w->oom = 1;
    return;
  }
  for (size_t k = 0; k < n_own; ++k) {
    const tsr_tile_instance *ti = &in->tiles[own_tiles[k]];
    /* a mesh written as a part is a node tree, which EXT_mesh_gpu_instancing cannot repeat */
    if (!tsr_instancing_in_place(in, own_tiles[k]) && ti->proper && !as_part(w, ti->mesh))
      count[ti->mesh]++;
  }
  size_t ng = 0;
  for (size_t k = 0; k < n_own && !w->oom; ++k) { /* groups in order of first occurrence */
    const tsr_tile_instance *ti = &in->tiles[own_tiles[k]];
    if (tsr_instancing_in_place(in, own_tiles[k]) || !ti->proper || count[ti->mesh] < 2) continue;
    size_t m = ti->mesh, n = count[m];
    count[m] = 0; /* done */
    size_t t_off = w->bin.size;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t j = k; j < n_own; ++j) {
      const tsr_tile_instance *tj = &in->tiles[own_tiles[j]];
      if (tj->mesh != m || !tj->proper || tsr_instancing_in_place(in, own_tiles[j])) continue;
      float tf[3] = {(float)tj->t[0], (float)tj->t[1], (float)tj->t[2]};
      for (int r = 0; r < 3; ++r) lo[r] = fminf(lo[r], tf[r]), hi[r] = fmaxf(hi[r], tf[r]);
      w->oom |= put(&w->bin, tf, sizeof tf);
    }
    size_t r_off = w->bin.size;
    for (size_t j = k; j < n_own; ++j) {
      const tsr_tile_instance *tj = &in->tiles[own_tiles[j]];
      if (tj->mesh != m || !tj->proper || tsr_instancing_in_place(in, own_tiles[j])) continue;
      double R[9], q[4];
      int mirrored;
      tsr_isometry_decompose(tj->M, R, &mirrored, NULL, q);
      float qf[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]};
      w->oom |= put(&w->bin, qf, sizeof qf);
    }
    size_t end = w->bin.size;
    w->oom |= tprintf(&w->views, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}",
                      t_off, r_off - t_off, r_off, end - r_off);
    w->oom |= tprintf(&w->accs,
                      ",{\"bufferView\":%zu,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\",\"min\":[%.9g,%.9g,%.9g],"
                      "\"max\":[%.9g,%.9g,%.9g]},{\"bufferView\":%zu,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC4\"}",
                      w->n_views, n, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], w->n_views + 1, n);
    list[3 * ng] = m, list[3 * ng + 1] = w->n_accs, list[3 * ng + 2] = w->n_accs + 1;
    w->n_views += 2, w->n_accs += 2, ++ng;
  }
  free(count);
  w->groups[slot] = list;
  w->n_groups[slot] = ng;
}

/* A node placing a tile's copy: in place, or its stored mesh under its isometry. */
static size_t own_tile_node(glb_writer *w, uint32_t tile) {
  const tsr_tile_instance *ti = &w->in->tiles[tile];
  return tsr_instancing_in_place(w->in, tile) ? tile_node(w, ti->mesh, NULL, NULL) : tile_node(w, ti->mesh, ti->M, ti->t);
}

/* A transform node (TRS as float32, scale (1,1,-1) when mirrored) over the listed children. */
static size_t transform_node(glb_writer *w, const double M[9], const double t[3], const text_buf *kids, size_t n_kids) {
  double R[9], q[4];
  int mirrored;
  tsr_isometry_decompose(M, R, &mirrored, NULL, q);
  float qf[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]};
  float tf[3] = {(float)t[0], (float)t[1], (float)t[2]};
  w->oom |= tprintf(&w->nodes, "%s{\"translation\":[%.9g,%.9g,%.9g]", w->n_nodes ? "," : "", tf[0], tf[1], tf[2]);
  if (!(qf[0] == 0 && qf[1] == 0 && qf[2] == 0 && qf[3] == 1))
    w->oom |= tprintf(&w->nodes, ",\"rotation\":[%.9g,%.9g,%.9g,%.9g]", qf[0], qf[1], qf[2], qf[3]);
  if (mirrored) w->oom |= tprintf(&w->nodes, ",\"scale\":[1,1,-1]");
  if (n_kids) w->oom |= tprintf(&w->nodes, ",\"children\":[%s]", kids->s);
  w->oom |= tprintf(&w->nodes, "}");
  return w->n_nodes++;
}

/* The own tiles variant `variant` of node `ni` draws as its reference tiles (its replaced
 * positions left out) into own_tiles; -1 when an index is out of range. */
static int variant_own_tiles(const tsr_hierarchy *h, size_t ni, size_t variant, size_t n_tiles, uint32_t *own_tiles, size_t *n_own) {
  const tsr_hierarchy_node *nd = &h->nodes[ni];
  *n_own = 0;
  for (size_t k = 0; k < nd->n_own; ++k) {
    if (nd->own[k] >= nd->n_tiles || nd->tiles[nd->own[k]] >= n_tiles) return -1;
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(nd, variant, nd->own[k]);
    if (rep && rep->tile >= n_tiles) return -1;
    if (!rep) own_tiles[(*n_own)++] = nd->tiles[nd->own[k]];
  }
  return 0;
}

/* Appends the nodes of a content (own tiles, then variant `variant`'s replaced tiles and the arcs
 * of HAG node `ni`, or none) and writes their indices into `out` (a comma-separated list). */
static void content_nodes(glb_writer *w, const tsr_hierarchy *h, size_t slot, const uint32_t *own_tiles, size_t n_own, size_t ni,
                          size_t variant, text_buf *out, size_t *n_out, size_t depth, tsr_status *st, tsr_error *err) {
  const tsr_instancing *in = w->in;
  if (w->gpu_instancing) {
    if (!w->grouped_done[slot]) make_groups(w, slot, own_tiles, n_own);
    for (size_t g = 0; g < w->n_groups[slot] && !w->oom; ++g) {
      const size_t *G = w->groups[slot] + 3 * g;
      w->oom |= tprintf(&w->nodes,
                        "%s{\"mesh\":%zu,\"extensions\":{\"EXT_mesh_gpu_instancing\":{\"attributes\":{\"TRANSLATION\":%zu,"
                        "\"ROTATION\":%zu}}}}",
                        w->n_nodes ? "," : "", G[0], G[1], G[2]);
      w->oom |= tprintf(out, *n_out ? ",%zu" : "%zu", w->n_nodes++);
      ++*n_out;
      w->used_instancing = 1;
    }
  }
  for (size_t k = 0; k < n_own && !w->oom; ++k) {
    size_t tile = own_tiles[k];
    const tsr_tile_instance *ti = &in->tiles[tile];
    int in_place = tsr_instancing_in_place(in, tile);
    if (w->gpu_instancing && !in_place && ti->proper) {
      int grouped = 0;
      for (size_t g = 0; g < w->n_groups[slot]; ++g) grouped |= w->groups[slot][3 * g] == ti->mesh;
      if (grouped) continue;
    }
    size_t idx = in_place ? tile_node(w, ti->mesh, NULL, NULL) : tile_node(w, ti->mesh, ti->M, ti->t);
    w->oom |= tprintf(out, *n_out ? ",%zu" : "%zu", idx);
    ++*n_out;
  }
  if (!h) return;
  const tsr_hierarchy_node *nd = &h->nodes[ni];
  if (depth > h->n_nodes) {
    *st = tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: a cycle through node %zu", ni);
    return;
  }
  for (size_t k = 0; k < nd->n_own && !w->oom; ++k) { /* drawn from another stored mesh, then moved */
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(nd, variant, nd->own[k]);
    if (!rep) continue;
    text_buf kid = {0};
    w->oom |= tprintf(&kid, "%zu", own_tile_node(w, rep->tile));
    size_t idx = transform_node(w, rep->M, rep->t, &kid, 1);
    free(kid.s);
    w->oom |= tprintf(out, *n_out ? ",%zu" : "%zu", idx);
    ++*n_out;
  }
  for (size_t a = 0; a < nd->n_arcs && !w->oom && !*st; ++a) {
    const tsr_hierarchy_arc *arc = &nd->arcs[a];
    if (arc->child >= h->n_nodes || arc->child == 0) {
      *st = tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: arc to node %u out of range", ni, arc->child);
      return;
    }
    const tsr_hierarchy_node *ch = &h->nodes[arc->child];
    uint32_t cv = tsr_hierarchy_arc_variant(nd, variant, a);
    if (cv >= (ch->n_variants ? ch->n_variants : 1)) {
      *st = tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: arc to variant %u of node %u out of range", ni, cv, arc->child);
      return;
    }
    uint32_t *child_own = tsr_alloc_array(ch->n_own + 1, sizeof(uint32_t));
    if (!child_own) {
      w->oom = 1;
      return;
    }
    size_t n_child_own = 0;
    if (variant_own_tiles(h, arc->child, cv, in->n_tiles, child_own, &n_child_own)) {
      free(child_own);
      *st = tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %u: own tile out of range", arc->child);
      return;
    }
    text_buf kids = {0};
    size_t n_kids = 0;
    content_nodes(w, h, w->variant_first[arc->child] + cv, child_own, n_child_own, arc->child, cv, &kids, &n_kids, depth + 1, st,
                  err);
    free(child_own);
    if (!*st && !w->oom) {
      size_t idx = transform_node(w, arc->M, arc->t, &kids, n_kids);
      w->oom |= tprintf(out, *n_out ? ",%zu" : "%zu", idx);
      ++*n_out;
    }
    free(kids.s);
  }
}

tsr_status tsr_write_glb(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err) {
  tsr_export_options o = {0};
  if (options) o = *options;
  const tsr_hierarchy *h = o.flat ? NULL : o.hierarchy;
  if (!o.flat && !in) return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the instanced scene needs the instancing", path);
  if (h && (!h->n_nodes || h->nodes[0].n_tiles != in->n_tiles))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the hierarchy's root does not hold the scene's %zu tiles", path, in->n_tiles);
  glb_writer w = {.in = in, .gpu_instancing = o.gpu_instancing && !o.flat};
  if (!o.flat && in && in->parts) { /* the meshes cheaper whole in glTF (tsr_glb_whole_meshes) */
    if (!(w.whole = tsr_alloc_array(in->n_meshes + 1, 1))) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    tsr_status ws = tsr_glb_whole_meshes(in, h, w.whole, err);
    if (ws) {
      free(w.whole);
      return ws;
    }
  }
  text_buf json = {0}, mats = {0};
  tsr_status st = TSR_OK;
  static const double zero[3] = {0, 0, 0};
  /* materials: one per congruence class (the colours of the X3D file), or one grey */
  size_t n_mat = o.no_colors || !in ? 1 : in->n_classes;
  for (size_t c = 0; c < n_mat; ++c) {
    double rgb[3];
    tsr_export_class_colour((uint32_t)c, o.no_colors || !in, rgb);
    w.oom |= tprintf(&mats, "%s{\"pbrMetallicRoughness\":{\"baseColorFactor\":[%.3g,%.3g,%.3g,1],\"metallicFactor\":0,"
                     "\"roughnessFactor\":0.8},\"doubleSided\":true}", c ? "," : "", rgb[0], rgb[1], rgb[2]);
  }
  if (o.flat) {
    for (size_t k = 0; k < tiles->n_tiles && !st && !w.oom; ++k) {
      tsr_mesh_shape s;
      const double *g = in ? in->tiles[k].t : tiles->info[k].centroid;
      st = tsr_tile_mesh_shape(soup, tiles, k, g, &s, err);
      if (st) break;
      append_mesh(&w, &s, g, material_of(&w, in ? in->tiles[k].cls : 0, o.no_colors));
      tsr_mesh_shape_free(&s);
      (void)mesh_node(&w, k, NULL, NULL);
      w.oom |= tprintf(&w.roots, k ? ",%zu" : "%zu", k);
      ++w.n_roots;
    }
  } else {
    for (size_t i = 0; i < in->n_meshes && !w.oom && !st; ++i) {
      size_t tile = in->meshes[i].tile;
      size_t mat = material_of(&w, in->meshes[i].cls, o.no_colors);
      if (tsr_instancing_in_place(in, tile)) { /* the only copy: in world coordinates, as in the flat file */
        tsr_mesh_shape s;
        st = tsr_tile_mesh_shape(soup, tiles, tile, in->tiles[tile].t, &s, err);
        if (st) break;
        append_mesh(&w, &s, in->tiles[tile].t, mat);
        tsr_mesh_shape_free(&s);
      } else if (as_part(&w, i)) {
        append_mesh(&w, &in->parts[i].part_shape, zero, mat); /* glTF mesh i: the part */
      } else {
        append_mesh(&w, &in->shapes[i], zero, mat);
      }
    }
    /* the fixed triangles of the meshes written as parts, after the stored meshes */
    w.fixed_mesh = tsr_calloc_array(in->n_meshes + 1, sizeof(size_t));
    if (!w.fixed_mesh) w.oom = 1;
    for (size_t i = 0, next = in->n_meshes; i < in->n_meshes && !w.oom; ++i) {
      if (!as_part(&w, i) || !in->parts[i].n_fixed) continue;
      append_mesh(&w, &in->parts[i].fixed_shape, zero, material_of(&w, in->meshes[i].cls, o.no_colors));
      w.fixed_mesh[i] = next++;
    }
    /* a group slot per (HAG node, variant), the last one for a one-level scene's root */
    w.variant_first = tsr_calloc_array((h ? h->n_nodes : 0) + 1, sizeof(size_t));
    size_t slots = 1;
    for (size_t i = 0; h && w.variant_first && i < h->n_nodes; ++i)
      w.variant_first[i] = slots - 1, slots += h->nodes[i].n_variants ? h->nodes[i].n_variants : 1;
    w.groups = tsr_calloc_array(slots, sizeof(size_t *));
    w.n_groups = tsr_calloc_array(slots, sizeof(size_t));
    w.grouped_done = tsr_calloc_array(slots, 1);
    uint32_t *own = tsr_alloc_array(in->n_tiles + 1, sizeof(uint32_t));
    if (!w.groups || !w.n_groups || !w.grouped_done || !own || !w.variant_first) w.oom = 1;
    if (!w.oom && !st) {
      size_t n_own = 0;
      if (h) {
        if (variant_own_tiles(h, 0, 0, in->n_tiles, own, &n_own))
          st = tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: hierarchy: root: own tile out of range", path);
      } else {
        for (size_t k = 0; k < in->n_tiles; ++k) own[n_own++] = (uint32_t)k;
      }
      if (!st) content_nodes(&w, h, h ? 0 : slots - 1, own, n_own, 0, 0, &w.roots, &w.n_roots, 0, &st, err);
    }
    free(own);
    for (size_t s = 0; w.groups && s < slots; ++s) free(w.groups[s]);
    free(w.groups), free(w.n_groups), free(w.grouped_done), free(w.variant_first), free(w.fixed_mesh);
  }
  /* a camera framing the scene (the X3D Viewpoint's) */
  double c[3], pos[3], fov = 0.785398163397448;
  double r = tsr_export_viewpoint(soup, fov, c, pos);
  double dist = pos[2] - c[2], znear = r > 0 ? 0.5 * (dist - r) : 0.1, zfar = r > 0 ? 2 * (dist + r) : 100;
  if (!st && !w.oom) {
    w.oom |= tprintf(&w.nodes, "%s{\"name\":\"view of the whole scene\",\"camera\":0,\"translation\":[%.9g,%.9g,%.9g]}",
                     w.n_nodes ? "," : "", (float)pos[0], (float)pos[1], (float)pos[2]);
    w.oom |= tprintf(&w.roots, w.n_roots ? ",%zu" : "%zu", w.n_nodes++);
    ++w.n_roots;
    w.oom |= tprintf(&json, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"tessera %s (%s)\"},", TESSERA_VERSION_STRING,
                     o.flat ? "flat" : h ? "hierarchical" : "instanced");
    if (w.used_instancing) w.oom |= tprintf(&json, "\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\"],");
    w.oom |= tprintf(&json,
                     "\"scene\":0,\"scenes\":[{\"nodes\":[%s]}],\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":%.9g,"
                     "\"znear\":%.9g,\"zfar\":%.9g}}],",
                     w.roots.s ? w.roots.s : "", fov, (float)znear, (float)zfar);
    w.oom |= tprintf(&json, "\"nodes\":[%s],\"meshes\":[%s],\"materials\":[%s],\"accessors\":[%s],\"bufferViews\":[%s],\"buffers\":[{\"byteLength\":%zu}]}",
                     w.nodes.s ? w.nodes.s : "", w.meshes.s ? w.meshes.s : "", mats.s ? mats.s : "", w.accs.s ? w.accs.s : "",
                     w.views.s ? w.views.s : "", w.bin.size);
    while (!w.oom && json.len % 4) w.oom |= tprintf(&json, " ");
  }
  if (w.oom && !st) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  if (!st && (uint64_t)12 + 16 + json.len + w.bin.size > UINT32_MAX)
    st = tsr_error_set(err, TSR_ERR_RANGE, "%s: %zu bytes exceed the 4 GiB limit of a .glb file", path, json.len + w.bin.size);
  if (!st) {
    tsr_atomic_file f;
    st = tsr_atomic_open(&f, path, err);
    if (!st) {
      uint32_t header[3] = {0x46546C67u, 2u, (uint32_t)(12 + 8 + json.len + 8 + w.bin.size)};
      uint32_t jchunk[2] = {(uint32_t)json.len, 0x4E4F534Au}, bchunk[2] = {(uint32_t)w.bin.size, 0x004E4942u};
      fwrite(header, 4, 3, f.fp);
      fwrite(jchunk, 4, 2, f.fp);
      fwrite(json.s, 1, json.len, f.fp);
      fwrite(bchunk, 4, 2, f.fp);
      if (w.bin.size) fwrite(w.bin.data, 1, w.bin.size, f.fp);
      st = tsr_atomic_commit(&f, err);
      if (!st && bytes) *bytes = 12 + 8 + json.len + 8 + w.bin.size;
    }
  }
  free(w.bin.data), free(w.views.s), free(w.accs.s), free(w.meshes.s), free(w.nodes.s), free(w.roots.s), free(json.s), free(mats.s);
  free(w.whole);
  return st;
}
