/* SPDX-License-Identifier: GPL-3.0-or-later */
/* report.html (tessera/report_html.h, docs/report.md): one self-contained
 * page showing what `tessera analyze` found. It follows the thesis' own way of presenting a
 * result (ch. 5 and 9: the scene coloured by class, the instances, the hierarchy, the
 * compression figures) as a page a user can open anywhere without a network.
 *
 * Layout of the file: the static sections (summary, charts drawn here as inline SVG, the HAG's
 * SVG, tolerances, command line) are plain HTML so they read even without JavaScript; the 3D
 * view is built by host/writers/report_view.js from the JSON data block, both embedded at build time
 * with three.min.js (cmake/embed_file.cmake). The JSON is streamed through a filter that writes
 * every '<' as \u003c, so no string in it (a file name, the command line) can close its
 * <script> element; JSON has '<' only inside strings, so the data stays the same. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "json_out.h"
#include "tessera/report_html.h"
#include "util.h"

extern const char tsr_three_js[];
extern const size_t tsr_three_js_len;
extern const char tsr_report_view_js[];
extern const size_t tsr_report_view_js_len;

enum { MAX_PATTERNS = 4096, MAX_GROUP_ELEMENTS = 512 };
#define MAX_PATTERN_ENTRIES ((size_t)4 << 20)

int tsr_report_html_has_3d(void) { return tsr_three_js_len > 0; }

/* ---- command line ------------------------------------------------------------------------ */

static int needs_quotes(const char *s) {
  if (!*s) return 1;
  for (const char *c = s; *c; ++c)
    if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./=:,+-@%", *c)) return 1;
  return 0;
}

char *tsr_report_command_line(const char *prefix, int argc, char *const *argv) {
  size_t len = strlen(prefix ? prefix : "") + 1;
  for (int i = 0; i < argc; ++i) len += 4 * strlen(argv[i]) + 3;
  char *s = malloc(len), *p = s;
  if (!s) return NULL;
  p += sprintf(p, "%s", prefix ? prefix : "");
  for (int i = 0; i < argc; ++i) {
    if (p != s) *p++ = ' ';
    if (!needs_quotes(argv[i])) {
      p += sprintf(p, "%s", argv[i]);
      continue;
    }
    *p++ = '\'';
    for (const char *c = argv[i]; *c; ++c) {
      if (*c == '\'') memcpy(p, "'\\''", 4), p += 4;
      else *p++ = *c;
    }
    *p++ = '\'';
  }
  *p = 0;
  return s;
}

/* ---- small writers ----------------------------------------------------------------------- */

static void html_text(FILE *fp, const char *s) {
  for (const unsigned char *c = (const unsigned char *)(s ? s : ""); *c; ++c) {
    switch (*c) {
    case '<': fputs("&lt;", fp); break;
    case '>': fputs("&gt;", fp); break;
    case '&': fputs("&amp;", fp); break;
    case '"': fputs("&quot;", fp); break;
    case '\'': fputs("&#39;", fp); break;
    default: fputc(*c, fp);
    }
  }
}

/* A FILE that forwards to another one, writing '<' as the JSON escape \u003c. */
static ssize_t lt_escape_write(void *cookie, const char *buf, size_t n) {
  FILE *out = cookie;
  size_t start = 0;
  for (size_t i = 0; i < n; ++i) {
    if (buf[i] != '<') continue;
    if (i > start && fwrite(buf + start, 1, i - start, out) != i - start) return -1;
    if (fputs("\\u003c", out) < 0) return -1;
    start = i + 1;
  }
  if (n > start && fwrite(buf + start, 1, n - start, out) != n - start) return -1;
  return (ssize_t)n;
}

/* The raw value after a key: the next bytes written are the value itself. */
static void json_raw_value(tsr_json *j) { j->after_key = 0; }

static const char b64_alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static void base64_write(FILE *fp, const unsigned char *b, size_t n) {
  char chunk[4096];
  size_t used = 0;
  for (size_t i = 0; i < n; i += 3) {
    uint32_t v = (uint32_t)b[i] << 16;
    if (i + 1 < n) v |= (uint32_t)b[i + 1] << 8;
    if (i + 2 < n) v |= b[i + 2];
    chunk[used++] = b64_alphabet[(v >> 18) & 63];
    chunk[used++] = b64_alphabet[(v >> 12) & 63];
    chunk[used++] = i + 1 < n ? b64_alphabet[(v >> 6) & 63] : '=';
    chunk[used++] = i + 2 < n ? b64_alphabet[v & 63] : '=';
    if (used + 4 > sizeof chunk) fwrite(chunk, 1, used, fp), used = 0;
  }
  fwrite(chunk, 1, used, fp);
}

/* "key": "<base64 of n bytes>" */
static void json_kbase64(tsr_json *j, const char *key, const void *bytes, size_t n) {
  tsr_json_key(j, key);
  json_raw_value(j);
  fputc('"', j->fp);
  base64_write(j->fp, bytes, n);
  fputc('"', j->fp);
}

/* little-endian encoders (the page reads the arrays as little-endian typed arrays) */
static void put_f32(unsigned char *p, double v) {
  float f = (float)v;
  uint32_t u;
  memcpy(&u, &f, 4);
  for (int k = 0; k < 4; ++k) p[k] = (unsigned char)(u >> (8 * k));
}
static void put_u32(unsigned char *p, uint32_t u) {
  for (int k = 0; k < 4; ++k) p[k] = (unsigned char)(u >> (8 * k));
}
static void put_u16(unsigned char *p, uint32_t u) { p[0] = (unsigned char)u, p[1] = (unsigned char)(u >> 8); }

static const char *element_kind(tsr_sym_kind k) {
  switch (k) {
  case TSR_SYM_IDENTITY: return "identity";
  case TSR_SYM_ROTATION: return "rotation";
  case TSR_SYM_MIRROR: return "mirror";
  case TSR_SYM_INVERSION: return "inversion";
  case TSR_SYM_ROTOREFLECTION: return "rotoreflection";
  case TSR_SYM_REVOLUTION: return "revolution";
  case TSR_SYM_MIRROR_PENCIL: return "mirror_pencil";
  case TSR_SYM_HALF_TURN_FAN: return "half_turn_fan";
  case TSR_SYM_ALL_ROTATIONS: return "all_rotations";
  }
  return "unknown";
}

/* ---- the charts (inline SVG, drawn here so that they read without JavaScript) ------------ */

static void svg_timings(FILE *fp, const tsr_report_html_input *in) {
  double max = 0, total = 0;
  for (size_t i = 0; i < in->n_timings; ++i) {
    double s = in->timings[i].seconds;
    if (isfinite(s) && s > max) max = s;
    if (isfinite(s) && s > 0) total += s;
  }
  const int row = 22, label_w = 150, bar_w = 420, width = 680;
  int height = (int)in->n_timings * row + 8;
  fprintf(fp, "<svg class=\"chart\" id=\"chart-timings\" xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
              "viewBox=\"0 0 %d %d\" role=\"img\" aria-label=\"stage timings\">\n",
          width, height, width, height);
  for (size_t i = 0; i < in->n_timings; ++i) {
    double s = in->timings[i].seconds;
    if (!isfinite(s) || s < 0) s = 0;
    double w = max > 0 ? bar_w * s / max : 0;
    int y = 4 + (int)i * row;
    fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"end\">", label_w - 8, y + 15);
    html_text(fp, in->timings[i].name);
    fprintf(fp, "</text><rect x=\"%d\" y=\"%d\" width=\"%.2f\" height=\"%d\" fill=\"#4a7fb5\"/>", label_w, y + 3,
            w < 1 && s > 0 ? 1.0 : w, row - 6);
    fprintf(fp, "<text x=\"%.2f\" y=\"%d\">%.3g s", label_w + w + 6, y + 15, s);
    if (total > 0) fprintf(fp, " (%.0f %%)", 100 * s / total);
    fputs("</text>\n", fp);
  }
  fputs("</svg>\n", fp);
}

static void svg_compression(FILE *fp, const tsr_report_html_input *in) {
  const int group = 50, label_w = 150, bar_w = 420, width = 680;
  int height = (int)in->n_compression * group + 8;
  fprintf(fp, "<svg class=\"chart\" id=\"chart-compression\" xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
              "viewBox=\"0 0 %d %d\" role=\"img\" aria-label=\"compression\">\n",
          width, height, width, height);
  for (size_t i = 0; i < in->n_compression; ++i) {
    const tsr_report_compression *c = &in->compression[i];
    double flat = isfinite(c->flat) && c->flat > 0 ? c->flat : 0, inst = isfinite(c->instanced) && c->instanced > 0 ? c->instanced : 0;
    double max = fmax(flat, inst);
    int y = 4 + (int)i * group;
    fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"end\">", label_w - 8, y + 15);
    html_text(fp, c->name);
    fprintf(fp, "</text><text x=\"%d\" y=\"%d\" text-anchor=\"end\" class=\"ratio\">", label_w - 8, y + 33);
    if (inst > 0) fprintf(fp, "%.3g : 1", flat / inst);
    fputs("</text>\n", fp);
    const double vals[2] = {flat, inst};
    const char *names[2] = {"flat", "instanced"}, *colours[2] = {"#9a9a9a", "#3a9a5b"};
    for (int k = 0; k < 2; ++k) {
      double w = max > 0 ? bar_w * vals[k] / max : 0;
      int by = y + 3 + 18 * k;
      fprintf(fp, "<rect x=\"%d\" y=\"%d\" width=\"%.2f\" height=\"15\" fill=\"%s\"/>", label_w, by, w < 1 && vals[k] > 0 ? 1.0 : w,
              colours[k]);
      fprintf(fp, "<text x=\"%.2f\" y=\"%d\">%s %.6g</text>\n", label_w + w + 6, by + 12, names[k], vals[k]);
    }
  }
  fputs("</svg>\n", fp);
}

/* ---- the hierarchy: which node draws each input tile, at what depth ----------------------- */

typedef struct {
  uint32_t *tile_node;  /* the node drawing each input tile (UINT32_MAX: none) */
  uint8_t *tile_depth;  /* arcs from the root to that node */
  size_t visits;        /* drawn tiles */
  int too_deep;
} hag_walk;

static int hag_visit(void *user, const tsr_hierarchy_draw *d) {
  hag_walk *w = user;
  if (d->depth > 255) return w->too_deep = 1, 1;
  w->tile_node[d->input] = (uint32_t)d->node;
  w->tile_depth[d->input] = (uint8_t)d->depth;
  w->visits++;
  return 0;
}

/* Walks in->hierarchy into w (tile_node, tile_depth; freed by the caller), every index checked
 * by the walk; w is zeroed when there is no hierarchy. */
static tsr_status hag_expand(const tsr_report_html_input *in, const char *path, hag_walk *w, tsr_error *err) {
  memset(w, 0, sizeof *w);
  const tsr_hierarchy *h = in->hierarchy;
  if (!h || !h->n_nodes) return TSR_OK;
  size_t nt = in->instancing->n_tiles;
  if (h->nodes[0].n_tiles != nt)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the hierarchy's root holds %zu tiles, the scene %zu", path,
                         h->nodes[0].n_tiles, nt);
  w->tile_node = malloc(4 * nt + 4);
  w->tile_depth = malloc(nt + 1);
  if (!w->tile_node || !w->tile_depth) {
    free(w->tile_node), free(w->tile_depth);
    memset(w, 0, sizeof *w);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  for (size_t k = 0; k < nt; ++k) w->tile_node[k] = UINT32_MAX, w->tile_depth[k] = 255;
  tsr_error we = {0};
  tsr_status st = tsr_hierarchy_walk(h, NULL, 0, hag_visit, w, NULL, &we);
  if (!st && !w->too_deep) return TSR_OK;
  free(w->tile_node), free(w->tile_depth);
  w->tile_node = NULL, w->tile_depth = NULL;
  if (w->too_deep) return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the hierarchy is deeper than 255 levels", path);
  return tsr_error_set(err, st, "%s: %s", path, we.message);
}

/* ---- the JSON data block ----------------------------------------------------------------- */

/* "classes": each with its group (the representative's, in world axes) */
static tsr_status data_classes(tsr_json *j, const tsr_instancing *ins, const char *path, tsr_error *err) {
  size_t nt = ins->n_tiles;
  size_t *members = tsr_calloc_array(ins->n_classes + 1, sizeof(size_t));
  if (!members) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  for (size_t k = 0; k < nt; ++k) members[ins->tiles[k].cls]++;
  tsr_json_key(j, "classes");
  tsr_json_array(j);
  for (size_t c = 0; c < ins->n_classes; ++c) {
    const tsr_symmetry *g = &ins->class_group[c];
    tsr_json_object(j);
    tsr_json_kint(j, "rep", ins->class_rep[c]);
    tsr_json_kint(j, "members", (int64_t)members[c]);
    tsr_json_kstring(j, "group", g->group[0] ? g->group : "C1");
    tsr_json_kint(j, "order", g->order);
    tsr_json_kint(j, "continuous", g->continuous);
    size_t ne = g->n_elements < MAX_GROUP_ELEMENTS ? g->n_elements : MAX_GROUP_ELEMENTS;
    tsr_json_kint(j, "elements_left_out", (int64_t)(g->n_elements - ne));
    tsr_json_key(j, "elements");
    tsr_json_array(j);
    for (size_t e = 0; e < ne; ++e) {
      const tsr_sym_element *el = &g->elements[e];
      tsr_json_object(j);
      tsr_json_kstring(j, "kind", element_kind(el->kind));
      tsr_json_kvec3(j, "axis", el->axis);
      tsr_json_knumber(j, "angle", el->angle);
      tsr_json_kint(j, "fold", el->fold);
      tsr_json_kint(j, "power", el->power);
      tsr_json_knumber(j, "d_A", el->distance);
      tsr_json_object_end(j);
    }
    tsr_json_array_end(j);
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
  free(members);

  return TSR_OK;
}

/* One stored mesh: float32 positions (centred on their tile's centroid), uint16/uint32 indices,
 * and for a symmetry part each triangle's element */
static tsr_status data_mesh(tsr_json *j, const tsr_instancing *ins, size_t i, const char *path, tsr_error *err) {
  const tsr_mesh_shape *s = &ins->shapes[i];
  int wide = s->n_vertices > 65535;
  size_t pos_bytes = 12 * s->n_vertices, idx_bytes = 3 * s->n_triangles * (wide ? 4 : 2);
  unsigned char *buf = calloc(1, (pos_bytes > idx_bytes ? pos_bytes : idx_bytes) + 4);
  if (!buf) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  double bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < s->n_vertices; ++v)
    for (int a = 0; a < 3; ++a) {
      double x = s->positions[3 * v + a];
      put_f32(buf + 12 * v + 4 * a, x);
      bmin[a] = fmin(bmin[a], x), bmax[a] = fmax(bmax[a], x);
    }
  if (!s->n_vertices)
    for (int a = 0; a < 3; ++a) bmin[a] = bmax[a] = 0;
  tsr_json_object(j);
  tsr_json_kint(j, "tile", ins->meshes[i].tile);
  tsr_json_kint(j, "class", ins->meshes[i].cls);
  tsr_json_kint(j, "instances", (int64_t)ins->meshes[i].n_instances);
  tsr_json_kint(j, "vertices", (int64_t)s->n_vertices);
  tsr_json_kint(j, "triangles", (int64_t)s->n_triangles);
  tsr_json_kvec3(j, "bmin", bmin);
  tsr_json_kvec3(j, "bmax", bmax);
  json_kbase64(j, "positions", buf, pos_bytes);
  int bad_index = 0;
  for (size_t t = 0; t < 3 * s->n_triangles; ++t) {
    uint32_t v = s->triangles[t];
    if (v >= s->n_vertices) bad_index = 1, v = 0;
    if (wide) put_u32(buf + 4 * t, v);
    else put_u16(buf + 2 * t, v);
  }
  tsr_json_kint(j, "index_bits", wide ? 32 : 16);
  json_kbase64(j, "indices", buf, idx_bytes);
  free(buf);
  if (tsr_instancing_mesh_compressed(ins, i)) { /* the "symmetry part" colouring: each triangle's element */
    const tsr_mesh_part *p = &ins->parts[i];
    uint16_t *el = tsr_alloc_array(s->n_triangles + 1, sizeof(uint16_t));
    unsigned char *b16 = tsr_alloc_array(2 * s->n_triangles + 2, 1);
    if (!el || !b16 || tsr_mesh_part_element_of(s, p, el, err)) {
      free(el), free(b16);
      return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    }
    for (size_t t = 0; t < s->n_triangles; ++t) put_u16(b16 + 2 * t, el[t]);
    tsr_json_key(j, "symmetry");
    tsr_json_object(j);
    tsr_json_kstring(j, "group", p->group);
    tsr_json_kint(j, "order", (int64_t)p->n_elements);
    tsr_json_kint(j, "stored_triangles", (int64_t)tsr_mesh_part_stored_triangles(p));
    tsr_json_kbool(j, "remeshed", p->remeshed);
    json_kbase64(j, "element_of", b16, 2 * s->n_triangles);
    tsr_json_object_end(j);
    free(el), free(b16);
  }
  tsr_json_object_end(j);
  if (bad_index) return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: stored mesh %zu has a vertex index out of range", path, i);
  return TSR_OK;
}

/* "meshes" */
static tsr_status data_meshes(tsr_json *j, const tsr_instancing *ins, const char *path, tsr_error *err) {
  tsr_json_key(j, "meshes");
  tsr_json_array(j);
  for (size_t i = 0; i < ins->n_meshes; ++i) {
    tsr_status st = data_mesh(j, ins, i, path, err);
    if (st) return st;
  }
  tsr_json_array_end(j);

  return TSR_OK;
}

/* "tiles": mesh, class, flags (bit 0 mirrored), triangles, transform (M row-major, t - origin) */
static tsr_status data_tiles(tsr_json *j, const tsr_report_html_input *in, const double origin[3], const char *path,
                             tsr_error *err) {
  const tsr_instancing *ins = in->instancing;
  const tsr_tiles *tiles = in->tiles;
  size_t nt = ins->n_tiles;
  unsigned char *buf = calloc(1, 48 * nt + 4);
  if (!buf) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  tsr_json_key(j, "tiles");
  tsr_json_object(j);
  tsr_json_kint(j, "n", (int64_t)nt);
  for (size_t k = 0; k < nt; ++k) put_u32(buf + 4 * k, ins->tiles[k].mesh);
  json_kbase64(j, "mesh", buf, 4 * nt);
  for (size_t k = 0; k < nt; ++k) put_u32(buf + 4 * k, ins->tiles[k].cls);
  json_kbase64(j, "class", buf, 4 * nt);
  for (size_t k = 0; k < nt; ++k) put_u32(buf + 4 * k, tiles->info[k].n_triangles);
  json_kbase64(j, "triangles", buf, 4 * nt);
  for (size_t k = 0; k < nt; ++k) buf[k] = ins->tiles[k].proper ? 0 : 1;
  json_kbase64(j, "flags", buf, nt);
  for (size_t k = 0; k < nt; ++k) {
    const tsr_tile_instance *ti = &ins->tiles[k];
    for (int e = 0; e < 9; ++e) put_f32(buf + 48 * k + 4 * e, ti->M[e]);
    for (int a = 0; a < 3; ++a) put_f32(buf + 48 * k + 36 + 4 * a, ti->t[a] - origin[a]);
  }
  json_kbase64(j, "transform", buf, 48 * nt);
  /* the class maps, for drawing the group of any tile (M G M^T, axes M a) */
  for (size_t k = 0; k < nt; ++k)
    for (int e = 0; e < 9; ++e) put_f32(buf + 36 * k + 4 * e, ins->tiles[k].class_M[e]);
  json_kbase64(j, "class_transform", buf, 36 * nt);
  tsr_json_object_end(j);
  free(buf);

  return TSR_OK;
}

/* "patterns": every instance's tiles (capped) */
static tsr_status data_patterns(tsr_json *j, const tsr_report_html_input *in, const char *path, tsr_error *err) {
  size_t nt = in->instancing->n_tiles;
  tsr_json_key(j, "patterns");
  if (!in->patterns) {
    tsr_json_null(j);
  } else {
    const tsr_patterns *p = in->patterns;
    tsr_json_object(j);
    tsr_json_kstring(j, "method", p->method == TSR_PATTERNS_AGGLOMERATIVE ? "agglomerative" : "symmetry");
    tsr_json_kint(j, "sigma", p->sigma);
    tsr_json_kint(j, "n", (int64_t)p->n);
    tsr_json_key(j, "items");
    tsr_json_array(j);
    size_t entries = 0, shown = 0;
    for (size_t i = 0; i < p->n && shown < MAX_PATTERNS; ++i) {
      const tsr_pattern *pt = &p->items[i];
      size_t m = pt->n_tiles * pt->n_instances;
      if (pt->n_instances && m / pt->n_instances != pt->n_tiles) break;
      if (entries + m > MAX_PATTERN_ENTRIES) break;
      unsigned char *pb = calloc(1, 4 * m + 4);
      if (!pb) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
      for (size_t e = 0; e < m; ++e) {
        if (pt->tiles[e] >= nt) {
          free(pb);
          return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: pattern %zu names tile %u of %zu", path, i, pt->tiles[e], nt);
        }
        put_u32(pb + 4 * e, pt->tiles[e]);
      }
      tsr_json_object(j);
      tsr_json_kint(j, "id", (int64_t)i);
      tsr_json_kint(j, "tiles", (int64_t)pt->n_tiles);
      tsr_json_kint(j, "instances", (int64_t)pt->n_instances);
      tsr_json_kint(j, "frequency", (int64_t)pt->frequency);
      tsr_json_kbool(j, "exact", pt->exact_frequency);
      tsr_json_kbool(j, "closed", pt->closed);
      tsr_json_kbool(j, "maximal", pt->maximal);
      json_kbase64(j, "members", pb, 4 * m);
      tsr_json_object_end(j);
      free(pb);
      entries += m;
      shown++;
    }
    tsr_json_array_end(j);
    tsr_json_kint(j, "left_out", (int64_t)(p->n - shown));
    tsr_json_object_end(j);
  }

  return TSR_OK;
}

/* "hierarchy": the nodes, and for every tile the node that draws it and its depth */
static tsr_status data_hierarchy(tsr_json *j, const tsr_report_html_input *in, const hag_walk *walk, const char *path,
                                 tsr_error *err) {
  size_t nt = in->instancing->n_tiles;
  tsr_json_key(j, "hierarchy");
  if (!in->hierarchy || !in->hierarchy->n_nodes) {
    tsr_json_null(j);
  } else {
    const tsr_hierarchy *h = in->hierarchy;
    const hag_walk *w = walk;
    tsr_json_object(j);
    tsr_json_kint(j, "depth", (int64_t)h->depth);
    tsr_json_knumber(j, "compression", h->compression);
    tsr_json_knumber(j, "ref_cost", h->ref_cost);
    tsr_json_kint(j, "tiles_drawn", (int64_t)w->visits);
    tsr_json_key(j, "nodes");
    tsr_json_array(j);
    for (size_t i = 0; i < h->n_nodes; ++i) {
      const tsr_hierarchy_node *n = &h->nodes[i];
      tsr_json_object(j);
      tsr_json_kint(j, "pattern", n->pattern);
      tsr_json_kint(j, "tiles", (int64_t)n->n_tiles);
      tsr_json_kint(j, "own", (int64_t)n->n_own);
      tsr_json_kint(j, "arcs", (int64_t)n->n_arcs);
      tsr_json_kint(j, "parents", (int64_t)n->n_parents);
      tsr_json_kint(j, "paths", (int64_t)n->n_paths);
      tsr_json_kint(j, "level", (int64_t)n->level);
      tsr_json_knumber(j, "cost", n->cost);
      tsr_json_object_end(j);
    }
    tsr_json_array_end(j);
    unsigned char *hb = calloc(1, 4 * nt + 4);
    if (!hb) {
      return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    }
    for (size_t k = 0; k < nt; ++k) put_u32(hb + 4 * k, w->tile_node[k]);
    json_kbase64(j, "tile_node", hb, 4 * nt);
    json_kbase64(j, "tile_depth", w->tile_depth, nt);
    free(hb);
    tsr_json_object_end(j);
  }
  return TSR_OK;
}

static tsr_status write_data(FILE *fp, const tsr_report_html_input *in, const hag_walk *walk, const char *path, tsr_error *err) {
  const tsr_instancing *ins = in->instancing;
  const tsr_tiles *tiles = in->tiles;
  size_t nt = ins->n_tiles;
  tsr_json j;
  tsr_json_init(&j, fp, 1);
  tsr_json_object(&j);
  tsr_json_kstring(&j, "format", "tessera.report.html");
  tsr_json_kint(&j, "format_version", 1);
  tsr_json_kstring(&j, "title", in->title ? in->title : "tessera report");
  /* positions are drawn relative to the centre of the scene's bounds: float32 then keeps the
   * detail of a tile far from the origin */
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t k = 0; k < nt; ++k)
    for (int a = 0; a < 3; ++a) lo[a] = fmin(lo[a], tiles->info[k].bbox_min[a]), hi[a] = fmax(hi[a], tiles->info[k].bbox_max[a]);
  double origin[3];
  for (int a = 0; a < 3; ++a) origin[a] = nt ? 0.5 * (lo[a] + hi[a]) : 0;
  tsr_json_kvec3(&j, "origin", origin);
  tsr_json_knumber(&j, "diagonal", tiles->diagonal);
  tsr_json_kint(&j, "input_triangles", (int64_t)in->soup->n_triangles);
  tsr_json_kint(&j, "box_threshold", (int64_t)(in->box_threshold ? in->box_threshold : TSR_REPORT_BOX_THRESHOLD));
  tsr_json_kstring(&j, "match", ins->match == TSR_MATCH_SURFACE ? "surface" : "mesh");

  tsr_status st = data_classes(&j, ins, path, err);
  if (!st) st = data_meshes(&j, ins, path, err);
  if (!st) st = data_tiles(&j, in, origin, path, err);
  if (!st) st = data_patterns(&j, in, path, err);
  if (!st) st = data_hierarchy(&j, in, walk, path, err);
  if (st) return st;
  tsr_json_object_end(&j);
  return TSR_OK;
}

/* ---- the page ---------------------------------------------------------------------------- */

static const char page_style[] =
    "body{font:14px/1.4 system-ui,sans-serif;margin:0;color:#222;background:#f4f4f2}"
    "header,section{padding:8px 16px}header h1{margin:4px 0;font-size:20px}"
    "h2{font-size:16px;margin:12px 0 6px}"
    "#view-section{display:flex;gap:12px;align-items:flex-start;flex-wrap:wrap}"
    "#view{position:relative;width:900px;max-width:100%;height:600px;background:#20242b;border-radius:4px}"
    "#view canvas{display:block;width:100%;height:100%;cursor:crosshair}"
    "#view-controls{position:absolute;left:8px;top:8px;background:rgba(255,255,255,.85);padding:4px 8px;border-radius:4px}"
    "#view-note{position:absolute;left:8px;bottom:8px;color:#ddd;font-size:12px;pointer-events:none}"
    "#panel{flex:1;min-width:280px;max-width:460px;background:#fff;border:1px solid #ccc;border-radius:4px;padding:8px 12px;"
    "max-height:600px;overflow:auto}"
    "#panel table,.figures td,.tolerances td{border-collapse:collapse}#panel td{padding:1px 6px 1px 0;vertical-align:top}"
    ".figures td,.tolerances td{padding:2px 10px 2px 0}"
    ".chart text{font:12px system-ui,sans-serif;fill:#222}.chart .ratio{font-weight:bold}"
    "pre{background:#fff;border:1px solid #ccc;padding:6px;white-space:pre-wrap;word-break:break-all}"
    ".note{color:#855}.tile-link{color:#2a5db0;cursor:pointer;text-decoration:underline}"
    "#hierarchy-svg svg{max-width:100%;height:auto;background:#fff}";

static void figures_table(FILE *fp, const tsr_report_html_input *in) {
  const tsr_instancing *ins = in->instancing;
  fputs("<table class=\"figures\" id=\"figures\">", fp);
  fprintf(fp, "<tr><td>input triangles</td><td id=\"fig-triangles\">%zu</td></tr>", in->soup->n_triangles);
  fprintf(fp, "<tr><td>tiles</td><td id=\"fig-tiles\">%zu</td></tr>", ins->n_tiles);
  fprintf(fp, "<tr><td>congruence classes</td><td id=\"fig-classes\">%zu</td></tr>", ins->n_classes);
  fprintf(fp, "<tr><td>stored meshes</td><td id=\"fig-meshes\">%zu (%zu stored triangles)</td></tr>", ins->n_meshes,
          ins->stored_triangles);
  fprintf(fp, "<tr><td>instances</td><td>%zu, of which %zu mirrored</td></tr>", ins->n_tiles - ins->n_meshes, ins->n_mirrored);
  fprintf(fp, "<tr><td>match</td><td>%s</td></tr>", ins->match == TSR_MATCH_SURFACE ? "surface" : "mesh (lossless)");
  if (in->patterns)
    fprintf(fp, "<tr><td>patterns</td><td>%zu (%zu closed, %zu maximal; σ = %d)</td></tr>", in->patterns->n,
            in->patterns->n_closed, in->patterns->n_maximal, in->patterns->sigma);
  if (in->hierarchy)
    fprintf(fp, "<tr><td>hierarchy</td><td>%zu nodes, depth %zu, compression %.3g : 1</td></tr>", in->hierarchy->n_nodes,
            in->hierarchy->depth, in->hierarchy->compression);
  if (in->check) {
    fputs("<tr><td>check</td><td>", fp);
    html_text(fp, in->check);
    fputs("</td></tr>", fp);
  }
  fputs("</table>\n", fp);
}

tsr_status tsr_write_report_html(const char *path, const tsr_report_html_input *in, tsr_error *err) {
  if (!path || !in || !in->soup || !in->tiles || !in->instancing || !in->tiles->info)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: report.html needs the soup, the measured tiles and the instancing",
                         path ? path : "report.html");
  if (in->instancing->n_tiles != in->tiles->n_tiles)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: the instancing has %zu tiles, the tiles %zu", path, in->instancing->n_tiles,
                         in->tiles->n_tiles);
  if ((in->n_timings && !in->timings) || (in->n_compression && !in->compression) || (in->n_tolerances && !in->tolerances))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: a list of the report has a count but no entries", path);
  for (size_t k = 0; k < in->instancing->n_tiles; ++k)
    if (in->instancing->tiles[k].cls >= in->instancing->n_classes || in->instancing->tiles[k].mesh >= in->instancing->n_meshes)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: tile %zu names a class or stored mesh out of range", path, k);
  if (in->patterns)
    for (size_t i = 0; i < in->patterns->n; ++i) {
      const tsr_pattern *pt = &in->patterns->items[i];
      for (size_t e = 0; e < pt->n_tiles * pt->n_instances; ++e)
        if (pt->tiles[e] >= in->instancing->n_tiles)
          return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: pattern %zu names tile %u of %zu", path, i, pt->tiles[e],
                               in->instancing->n_tiles);
    }
  hag_walk walk;
  tsr_status st = hag_expand(in, path, &walk, err);
  if (st) return st;
  int with_3d = tsr_report_html_has_3d();
  tsr_atomic_file af;
  st = tsr_atomic_open(&af, path, err);
  if (st) {
    free(walk.tile_node), free(walk.tile_depth);
    return st;
  }
  FILE *fp = af.fp;
  const char *title = in->title ? in->title : "tessera report";
  fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>tessera report — ", fp);
  html_text(fp, title);
  fprintf(fp, "</title>\n<style>%s</style>\n</head>\n<body>\n<header><h1>tessera report: ", page_style);
  html_text(fp, title);
  fputs("</h1>\n", fp);
  figures_table(fp, in);
  fputs("</header>\n", fp);

  fputs("<section id=\"view-section\">\n", fp);
  if (with_3d) {
    fputs("<div id=\"view\"><canvas id=\"view-canvas\"></canvas>"
          "<div id=\"view-controls\">colour by <select id=\"colour-by\">"
          "<option value=\"class\">congruence class</option><option value=\"mesh\">stored mesh</option>"
          "<option value=\"pattern\">largest closed pattern</option><option value=\"level\">hierarchy level</option>"
          "<option value=\"mirrored\">mirrored / proper</option>"
          "<option value=\"symmetry\">symmetry part and its images</option></select> "
          "<label><input type=\"checkbox\" id=\"mark-mirrored\" checked> mark mirrored</label> "
          "<label><input type=\"checkbox\" id=\"show-boxes\"> boxes only</label> "
          "<label>section <select id=\"section-axis\"><option value=\"off\">off</option><option value=\"x\">x</option>"
          "<option value=\"y\">y</option><option value=\"z\">z</option></select></label> "
          "<input type=\"range\" id=\"section-pos\" min=\"0\" max=\"1000\" value=\"500\" disabled> "
          "<label><input type=\"checkbox\" id=\"section-flip\" disabled> keep the other side</label> "
          "<button type=\"button\" id=\"show-hidden\" disabled>show hidden (0)</button></div>"
          "<div id=\"view-note\">drag: orbit · shift/right drag: pan · wheel: zoom · click: select a tile · double click: zoom to it</div></div>\n"
          "<aside id=\"panel\"><p>Click a tile to see its class, group, instances and patterns.</p></aside>\n",
          fp);
  } else {
    fputs("<p class=\"note\" id=\"no-3d\">This tessera was built with TESSERA_REPORT_3D=OFF: the report has no 3D view "
          "(see docs/report.md, Build).</p>\n",
          fp);
  }
  fputs("</section>\n", fp);

  fputs("<section id=\"charts\"><h2>Stage timings</h2>\n", fp);
  svg_timings(fp, in);
  fputs("<h2>Compression</h2>\n", fp);
  svg_compression(fp, in);
  fputs("</section>\n", fp);

  fputs("<section id=\"hierarchy\"><h2>Hierarchy of instances</h2>\n", fp);
  if (in->hierarchy_svg) {
    const char *svg = strstr(in->hierarchy_svg, "<svg");
    fputs("<div id=\"hierarchy-svg\">", fp);
    fputs(svg ? svg : in->hierarchy_svg, fp); /* the prolog (<?xml ...?>, DOCTYPE) has no place inside HTML */
    fputs("</div>\n", fp);
  } else {
    fputs("<p class=\"note\">No hierarchy was computed for this report.</p>\n", fp);
  }
  fputs("</section>\n", fp);

  fputs("<section id=\"tolerances\"><h2>Tolerances</h2>\n<table class=\"tolerances\">", fp);
  for (size_t i = 0; i < in->n_tolerances; ++i) {
    fputs("<tr><td>", fp);
    html_text(fp, in->tolerances[i].name);
    fprintf(fp, "</td><td>%.6g</td></tr>", in->tolerances[i].value);
  }
  fputs("</table>\n", fp);
  if (in->command_line) {
    fputs("<h2>Command line</h2>\n<pre id=\"command-line\">", fp);
    html_text(fp, in->command_line);
    fputs("</pre>\n", fp);
  }
  fputs("</section>\n", fp);

  if (with_3d) {
    fputs("<script type=\"application/json\" id=\"tessera-data\">", fp);
    static cookie_io_functions_t escape_io = {.write = lt_escape_write};
    FILE *jf = fopencookie(fp, "w", escape_io);
    if (!jf) {
      free(walk.tile_node), free(walk.tile_depth);
      tsr_atomic_abort(&af);
      return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    }
    st = write_data(jf, in, &walk, path, err);
    if (fclose(jf) != 0 && !st) st = tsr_error_set(err, TSR_ERR_IO, "%s: write failed", path);
    free(walk.tile_node), free(walk.tile_depth);
    walk.tile_node = NULL, walk.tile_depth = NULL;
    if (st) {
      tsr_atomic_abort(&af);
      return st;
    }
    fputs("</script>\n<script>\n", fp);
    fwrite(tsr_three_js, 1, tsr_three_js_len, fp);
    fputs("\n</script>\n<script>\n", fp);
    fwrite(tsr_report_view_js, 1, tsr_report_view_js_len, fp);
    fputs("\n</script>\n", fp);
  }
  fputs("</body>\n</html>\n", fp);
  free(walk.tile_node), free(walk.tile_depth);
  return tsr_atomic_commit(&af, err);
}
