/* SPDX-License-Identifier: GPL-3.0-or-later */
/* X3D 3.3 XML writer (ISO/IEC 19775-1, 19776-1): DEF/USE instancing of stored meshes, the
 * measure of compression the thesis uses (§5.1), and the hierarchy of instances (ch. 9: every
 * pattern a Group DEF, every further instance a Transform + Group USE). See tessera/export.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic_file.h"
#include "tessera/export.h"
#include "util.h"

#define X3D_FIELD_OF_VIEW 0.785398163397448 /* the X3D default, pi/4 */

typedef struct {
  FILE *fp;
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  int digits, no_colors;
  unsigned char *mesh_defined;    /* n_meshes */
  unsigned char *class_defined;   /* n_classes + 1 (the last: the grey of no_colors) */
  unsigned char *pattern_defined; /* per (hierarchy node, variant): at variant_first[node] + variant */
  size_t *variant_first;          /* hierarchy nodes + 1 */
  unsigned char *common_defined;  /* per (hierarchy node, common group): at common_first[node] + common */
  size_t *common_first;           /* hierarchy nodes + 1 */
} x3d_writer;

/* The numbers of a mesh go through a local buffer (fprintf per number took most of the write). */
typedef struct {
  FILE *fp;
  size_t used;
  char buf[1 << 16];
} number_sink;
static void sink_flush(number_sink *k) {
  if (k->used) fwrite(k->buf, 1, k->used, k->fp); /* a short write shows as ferror(fp) at close */
  k->used = 0;
}
static void sink_reserve(number_sink *k, size_t n) {
  if (k->used + n > sizeof k->buf) sink_flush(k);
}

static void shape_geometry(FILE *fp, const tsr_mesh_shape *s, const double offset[3], int digits) {
  static _Thread_local number_sink sink;
  number_sink *k = &sink;
  k->fp = fp, k->used = 0;
  /* face normals (normalPerVertex false), as glTF's renderers compute them for a mesh without
   * normals: a mesh written as a symmetry part then looks exactly like the whole one, whose
   * smooth vertex normals would differ along the part's edges */
  fputs("<IndexedTriangleSet solid='false' normalPerVertex='false' index='", fp);
  for (size_t c = 0; c < 3 * s->n_triangles; ++c) {
    sink_reserve(k, 12);
    if (c) k->buf[k->used++] = ' ';
    k->used += tsr_format_u32(k->buf + k->used, s->triangles[c]);
  }
  sink_flush(k);
  fputs("'><Coordinate point='", fp);
  for (size_t v = 0; v < s->n_vertices; ++v) {
    const double *p = s->positions + 3 * v;
    double q[3] = {p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]};
    for (int d = 0; d < 3; ++d) {
      sink_reserve(k, 40);
      if (v || d) k->buf[k->used++] = ' ';
      k->used += tsr_format_g(k->buf + k->used, 40, q[d], digits);
    }
  }
  sink_flush(k);
  fputs("'/></IndexedTriangleSet>", fp);
}

/* The class's Appearance: defined at its first use, USEd after (one DEF for all with no_colors). */
static void appearance(x3d_writer *w, uint32_t cls) {
  size_t slot = w->no_colors || !w->in ? (w->in ? w->in->n_classes : 0) : cls;
  if (w->class_defined[slot]) {
    fprintf(w->fp, "<Appearance USE='C%zu'/>", slot);
    return;
  }
  w->class_defined[slot] = 1;
  double rgb[3];
  tsr_export_class_colour(cls, w->no_colors || !w->in, rgb);
  fprintf(w->fp, "<Appearance DEF='C%zu'><Material diffuseColor='%.3g %.3g %.3g'/></Appearance>", slot, rgb[0], rgb[1], rgb[2]);
}

static void header(x3d_writer *w, const char *what) {
  FILE *fp = w->fp;
  fprintf(fp,
          "<?xml version='1.0' encoding='UTF-8'?>\n"
          "<!DOCTYPE X3D PUBLIC 'ISO//Web3D//DTD X3D 3.3//EN' 'http://www.web3d.org/specifications/x3d-3.3.dtd'>\n"
          "<X3D profile='Interchange' version='3.3'>\n<head><meta name='generator' content='tessera %s'/>"
          "<meta name='description' content='%s'/></head>\n<Scene>\n",
          TESSERA_VERSION_STRING, what);
  /* a headlight and a view of the whole bounding box (without them a browser may show nothing) */
  double c[3], pos[3];
  tsr_export_viewpoint(w->soup, X3D_FIELD_OF_VIEW, c, pos);
  int d = w->digits;
  fprintf(fp, "<NavigationInfo headlight='true' type='\"EXAMINE\" \"ANY\"'/>\n");
  fprintf(fp,
          "<Viewpoint description='the whole scene' position='%.*g %.*g %.*g' orientation='0 0 1 0' "
          "centerOfRotation='%.*g %.*g %.*g' fieldOfView='%.9g'/>\n",
          d, pos[0], d, pos[1], d, pos[2], d, c[0], d, c[1], d, c[2], X3D_FIELD_OF_VIEW);
}

static tsr_status world_shape(x3d_writer *w, size_t k, const double g[3], uint32_t cls, tsr_error *err) {
  tsr_mesh_shape s;
  tsr_status st = tsr_tile_mesh_shape(w->soup, w->tiles, k, g, &s, err);
  if (st) return st;
  fputs("<Shape>", w->fp);
  appearance(w, cls);
  shape_geometry(w->fp, &s, g, w->digits);
  fputs("</Shape>\n", w->fp);
  tsr_mesh_shape_free(&s);
  return TSR_OK;
}

static void transform_open(x3d_writer *w, const double M[9], const double t[3]) {
  double R[9], aa[4];
  int mirrored, d = w->digits;
  tsr_isometry_decompose(M, R, &mirrored, aa, NULL);
  fprintf(w->fp, "<Transform translation='%.*g %.*g %.*g' rotation='%.*g %.*g %.*g %.*g'%s>", d, t[0], d, t[1], d, t[2], d, aa[0], d,
          aa[1], d, aa[2], d, aa[3], mirrored ? " scale='1 1 -1'" : "");
}

/* A stored mesh written as a part under a subgroup K of its symmetries (tessera/symmetry_parts.h):
 * a Group DEF'd at its first use, USEd after, holding the part's Shape (DEF'd), a Transform
 * of each further element of K around a USE of it, and the fixed triangles' Shape. */
static void part_group(x3d_writer *w, uint32_t mesh) {
  if (w->mesh_defined[mesh]) {
    fprintf(w->fp, "<Group USE='M%u'/>", mesh);
    return;
  }
  w->mesh_defined[mesh] = 1;
  static const double zero[3] = {0, 0, 0};
  const tsr_mesh_part *p = &w->in->parts[mesh];
  fprintf(w->fp, "<Group DEF='M%u'><Shape DEF='M%up'>", mesh, mesh);
  appearance(w, w->in->meshes[mesh].cls);
  shape_geometry(w->fp, &p->part_shape, zero, w->digits);
  fputs("</Shape>", w->fp);
  for (size_t e = 1; e < p->n_elements; ++e) {
    transform_open(w, p->elements[e], zero);
    fprintf(w->fp, "<Shape USE='M%up'/></Transform>", mesh);
  }
  if (p->n_fixed) {
    fputs("<Shape>", w->fp);
    appearance(w, w->in->meshes[mesh].cls);
    shape_geometry(w->fp, &p->fixed_shape, zero, w->digits);
    fputs("</Shape>", w->fp);
  }
  fputs("</Group>", w->fp);
}

/* Tile k as the one-level file writes it: in place, or its stored mesh (DEF once, USE after) under its isometry. */
static tsr_status instanced_tile(x3d_writer *w, size_t k, tsr_error *err) {
  const tsr_tile_instance *ti = &w->in->tiles[k];
  if (tsr_instancing_in_place(w->in, k)) return world_shape(w, k, ti->t, ti->cls, err); /* the only copy, as in the flat file */
  transform_open(w, ti->M, ti->t);
  if (tsr_instancing_mesh_compressed(w->in, ti->mesh)) {
    part_group(w, ti->mesh);
  } else if (w->mesh_defined[ti->mesh]) {
    fprintf(w->fp, "<Shape USE='M%u'/>", ti->mesh);
  } else {
    w->mesh_defined[ti->mesh] = 1;
    static const double zero[3] = {0, 0, 0};
    fprintf(w->fp, "<Shape DEF='M%u'>", ti->mesh);
    appearance(w, w->in->meshes[ti->mesh].cls);
    shape_geometry(w->fp, &w->in->shapes[ti->mesh], zero, w->digits);
    fputs("</Shape>", w->fp);
  }
  fputs("</Transform>\n", w->fp);
  return TSR_OK;
}

/* The name of a (node, variant) Group: P<node> for the base, P<node>v<variant> for the others. */
static void group_name(char *buf, size_t size, uint32_t node, uint32_t variant) {
  if (variant) snprintf(buf, size, "P%uv%u", node, variant);
  else snprintf(buf, size, "P%u", node);
}

enum { ALL_PARTS, COMMON_PARTS, DIFFERING_PARTS };

static tsr_status pattern_parts(x3d_writer *w, const tsr_hierarchy *h, size_t ni, size_t variant, int parts, size_t depth,
                                tsr_error *err);

/* The content of variant `variant` of HAG node `ni`. A further variant (with a common group) is
 * the common group (DEF'd at its first use, USEd after: the parts it draws as variant 0 does)
 * followed by its differing parts. */
static tsr_status pattern_content(x3d_writer *w, const tsr_hierarchy *h, size_t ni, size_t variant, size_t depth,
                                  tsr_error *err) {
  const tsr_hierarchy_node *nd = &h->nodes[ni];
  if (!variant || variant >= nd->n_variants || nd->variants[variant].common >= nd->n_commons)
    return pattern_parts(w, h, ni, variant, ALL_PARTS, depth, err);
  uint32_t c = nd->variants[variant].common;
  size_t differing = 0;
  for (size_t k = 0; k < nd->n_own; ++k) differing += (size_t)tsr_hierarchy_own_differs(nd, variant, k);
  for (size_t a = 0; a < nd->n_arcs; ++a) differing += (size_t)tsr_hierarchy_arc_differs(nd, variant, a);
  if (differing < nd->n_own + nd->n_arcs) {
    unsigned char *defined = &w->common_defined[w->common_first[ni] + c];
    if (*defined) {
      fprintf(w->fp, "<Group USE='P%zuc%u'/>\n", ni, c);
    } else {
      *defined = 1;
      fprintf(w->fp, "<Group DEF='P%zuc%u'>\n", ni, c);
      tsr_status st = pattern_parts(w, h, ni, variant, COMMON_PARTS, depth, err);
      if (st) return st;
      fputs("</Group>\n", w->fp);
    }
  }
  return pattern_parts(w, h, ni, variant, DIFFERING_PARTS, depth, err);
}

/* The parts of variant `variant` of HAG node `ni` (all, those drawn as variant 0 does, or the
 * others): its own tiles (a replaced one as the replacement's Transform around the other stored
 * mesh's copy), then its arcs, each child variant defined at its first occurrence (depth first:
 * the DEF precedes every USE in document order); variants share every child Group and mesh. */
static tsr_status pattern_parts(x3d_writer *w, const tsr_hierarchy *h, size_t ni, size_t variant, int parts, size_t depth,
                                tsr_error *err) {
  const tsr_hierarchy_node *nd = &h->nodes[ni];
  if (depth > h->n_nodes) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: a cycle through node %zu", ni);
  for (size_t k = 0; k < nd->n_own; ++k) {
    if (parts != ALL_PARTS && tsr_hierarchy_own_differs(nd, variant, k) != (parts == DIFFERING_PARTS)) continue;
    if (nd->own[k] >= nd->n_tiles || nd->tiles[nd->own[k]] >= w->in->n_tiles)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: own tile out of range", ni);
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(nd, variant, nd->own[k]);
    if (rep && rep->tile >= w->in->n_tiles)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: replacement tile out of range", ni);
    if (rep) transform_open(w, rep->M, rep->t);
    tsr_status st = instanced_tile(w, rep ? rep->tile : nd->tiles[nd->own[k]], err);
    if (st) return st;
    if (rep) fputs("</Transform>\n", w->fp);
  }
  for (size_t a = 0; a < nd->n_arcs; ++a) {
    if (parts != ALL_PARTS && tsr_hierarchy_arc_differs(nd, variant, a) != (parts == DIFFERING_PARTS)) continue;
    const tsr_hierarchy_arc *arc = &nd->arcs[a];
    if (arc->child >= h->n_nodes || arc->child == 0)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: arc to node %u out of range", ni, arc->child);
    uint32_t cv = tsr_hierarchy_arc_variant(nd, variant, a);
    size_t nv = h->nodes[arc->child].n_variants ? h->nodes[arc->child].n_variants : 1;
    if (cv >= nv) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node %zu: arc to variant %u of node %u out of range", ni, cv, arc->child);
    char name[48];
    group_name(name, sizeof name, arc->child, cv);
    transform_open(w, arc->M, arc->t);
    unsigned char *defined = &w->pattern_defined[w->variant_first[arc->child] + cv];
    if (*defined) {
      fprintf(w->fp, "<Group USE='%s'/>", name);
    } else {
      *defined = 1;
      fprintf(w->fp, "<Group DEF='%s'>\n", name);
      tsr_status st = pattern_content(w, h, arc->child, cv, depth + 1, err);
      if (st) return st;
      fputs("</Group>", w->fp);
    }
    fputs("</Transform>\n", w->fp);
  }
  return TSR_OK;
}

tsr_status tsr_write_x3d(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err) {
  tsr_export_options o = {0};
  if (options) o = *options;
  x3d_writer w = {.soup = soup, .tiles = tiles, .in = in, .digits = o.digits > 0 && o.digits <= 17 ? o.digits : 9,
                  .no_colors = o.no_colors};
  const tsr_hierarchy *h = o.flat ? NULL : o.hierarchy;
  if (!o.flat && !in) return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the instanced scene needs the instancing", path);
  if (h && (!h->n_nodes || h->nodes[0].n_tiles != in->n_tiles))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the hierarchy's root does not hold the scene's %zu tiles", path, in->n_tiles);
  w.class_defined = tsr_calloc_array((in ? in->n_classes : 0) + 1, 1);
  w.mesh_defined = tsr_calloc_array((in ? in->n_meshes : 0) + 1, 1);
  w.variant_first = tsr_calloc_array((h ? h->n_nodes : 0) + 1, sizeof *w.variant_first);
  size_t n_groups = 0;
  for (size_t i = 0; h && w.variant_first && i < h->n_nodes; ++i)
    w.variant_first[i] = n_groups, n_groups += h->nodes[i].n_variants ? h->nodes[i].n_variants : 1;
  w.pattern_defined = tsr_calloc_array(n_groups + 1, 1);
  w.common_first = tsr_calloc_array((h ? h->n_nodes : 0) + 1, sizeof *w.common_first);
  size_t n_commons = 0;
  for (size_t i = 0; h && w.common_first && i < h->n_nodes; ++i) w.common_first[i] = n_commons, n_commons += h->nodes[i].n_commons;
  w.common_defined = tsr_calloc_array(n_commons + 1, 1);
  if (!w.class_defined || !w.mesh_defined || !w.pattern_defined || !w.variant_first || !w.common_first || !w.common_defined) {
    free(w.class_defined), free(w.mesh_defined), free(w.pattern_defined), free(w.variant_first);
    free(w.common_first), free(w.common_defined);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) {
    free(w.class_defined), free(w.mesh_defined), free(w.pattern_defined), free(w.variant_first);
    free(w.common_first), free(w.common_defined);
    return st;
  }
  w.fp = f.fp;
  if (o.flat) {
    header(&w, "flat: every tile in world coordinates");
    for (size_t k = 0; k < tiles->n_tiles && !st; ++k)
      st = world_shape(&w, k, in ? in->tiles[k].t : tiles->info[k].centroid, in ? in->tiles[k].cls : 0, err);
  } else if (h) {
    header(&w, "hierarchical: every pattern a Group DEF, every instance of it a Transform of a Group USE; each distinct "
               "tile mesh stored once (DEF), every copy a Transform + USE; tiles without copies in world coordinates");
    st = pattern_content(&w, h, 0, 0, 0, err);
  } else {
    header(&w, "instanced: each distinct tile mesh stored once (DEF), every copy a Transform + USE; "
               "tiles without copies in world coordinates");
    for (size_t k = 0; k < in->n_tiles && !st; ++k) st = instanced_tile(&w, k, err);
  }
  fputs("</Scene>\n</X3D>\n", w.fp);
  free(w.class_defined), free(w.mesh_defined), free(w.pattern_defined), free(w.variant_first);
  free(w.common_first), free(w.common_defined);
  if (st) {
    tsr_atomic_abort(&f);
    return st;
  }
  st = tsr_atomic_commit(&f, err);
  if (!st && bytes) {
    struct stat sb;
    *bytes = stat(path, &sb) == 0 ? (size_t)sb.st_size : 0;
  }
  return st;
}
