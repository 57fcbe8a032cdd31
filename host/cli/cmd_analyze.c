/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera analyze IN -o OUTDIR`: the main job. Load, tiles, moments, congruence classes,
 * symmetry groups of the class representatives, isometries, then (unless --hierarchy none) the
 * local symmetries, the patterns (symmetry method) and the hierarchy of instances (thesis ch. 9),
 * and the lossless output:
 *   OUTDIR/report.json   docs/schema/report.schema.json
 *   OUTDIR/scene.x3d     hierarchical (a Group DEF per pattern, USEd by every instance) or, with
 *                        --hierarchy none, one level of tile instances (DEF/USE)
 *   OUTDIR/flat.x3d      the flat reference
 *   OUTDIR/report.html   the same, to look at: 3D view, charts (tessera/report_html.h)
 *   OUTDIR/scene.glb     the same (node tree per instance, shared meshes), OUTDIR/flat.glb
 *   OUTDIR/hierarchy.json, hierarchy.dot, hierarchy.svg   the HAG (not with --hierarchy none)
 * Every file is written to a temporary name and renamed only when all of them are complete.
 * --match mesh (default) stores one mesh per distinct triangulation and checks that the files
 * reproduce every input triangle; --match surface stores one mesh per verified class (thesis
 * §5.1) and checks the surface distance of every instance to its tile (tessera/surface_check.h). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "tessera/export.h"
#include "tessera/hierarchy.h"
#include "tessera/hierarchy_io.h"
#include "tessera/instancing.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "tessera/report_html.h"
#include "tessera/surface_check.h"
#include "tessera/verdict.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera analyze IN -o OUTDIR [--tolerance T] [--class-tolerance T] [--order 2P] [--digits D]\n"
          "                       [--match mesh|surface] [--hierarchy ray-tracing|none] [--ref-cost C]\n"
          "                       [--selection alpha|mwis-greedy|mwis-exact] [--keep-single] [--gpu-instancing]\n"
          "                       [--closed-only] [--no-colors] [--sigma S] [--neighbour-distance D] [--no-reduction]\n"
          "                       [--mapping reference|all-pairs] [--max-transform-points N] [--mirrors instance|copy]\n"
          "                       [--symmetry-compression auto|off]\n"
          "                       [options]\n"
          "  The whole pipeline: tiles, moments, congruence classes, symmetry groups, isometries, and the scene\n"
          "  written back instanced (X3D DEF/USE, glTF 2.0 binary) with flat references, plus report.json.\n"
          "  --tolerance T        geometric tolerance, relative to each tile's bounding-box diagonal (default 1e-6)\n"
          "  --class-tolerance T  descriptor tolerance (default 10 x tolerance)\n"
          "  --order 2P           moment order for descriptors, axes and labels, even, 2..10 (default 8)\n"
          "  --digits D           significant digits of the X3D numbers (default 9)\n"
          "  --match mesh|surface what an instance shares with its stored mesh: the same triangles (mesh, the\n"
          "                       default: lossless, one stored mesh per distinct triangulation) or the same\n"
          "                       surface (one stored mesh per congruence class; every instance within\n"
          "                       its own tolerance of its tile, two-sided surface distance d_A)\n"
          "  --hierarchy H        ray-tracing (default): local symmetries, patterns and the hierarchy of instances\n"
          "                       (thesis ch. 9) written as nested DEF/USE groups, plus hierarchy.json/.dot/.svg;\n"
          "                       none: one level of tile instances\n"
          "  --ref-cost C         cost of one reference (transform) in triangles (default %g)\n"
          "  --selection M        sub-instance selection: alpha (default), mwis-greedy, mwis-exact\n"
          "  --keep-single        keep single-instantiated patterns (skip Algorithm 7)\n"
          "  --gpu-instancing     glTF: repeated leaves of one node as one EXT_mesh_gpu_instancing node\n"
          "  --no-colors          plain grey instead of a colour per congruence class (X3D and glTF)\n"
          "  --closed-only        the hierarchy is built from the closed patterns only (as patterns --closed-only)\n"
          "  --symmetry-compression M\n"
          "                       auto (default): a stored mesh that its own symmetries map onto itself is written\n"
          "                       as a part under a subgroup of them where that lowers stored triangles + C_ref per\n"
          "                       reference (thesis 5.1; mesh mode only, lossless; rotations only with --mirrors\n"
          "                       copy; not with --gpu-instancing); off: every mesh whole\n"
          "  --mirrors M          instance (default): a mirrored copy is an instance placed by a negative-determinant\n"
          "                       map; copy: it is a proper instance of a mirrored twin of the stored mesh, shared\n"
          "                       by every copy of that handedness, and no transform has det < 0 (for engines\n"
          "                       that mishandle mirrored instances); both lossless\n"
          "  --list-options       print every option analyze takes, one a line (TAB and an example value)\n"
          "  --sigma S, --neighbour-distance D, --no-reduction, --mapping M, --max-transform-points N\n"
          "                       as for local-symmetries and patterns\n"
          "%s",
          TSR_HIERARCHY_DEFAULT_REF_COST, cli_common_help);
}

typedef struct {
  const cli_options *o;
  int tty;
  double t0;
} progress;

static void stage(progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void stage(progress *p, const char *fmt, ...) {
  if (p->o->quiet || !(p->tty || p->o->verbose)) return;
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "tessera: [%7.2f s] ", tsr_now() - p->t0);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

static int make_dir(const char *dir) {
  if (mkdir(dir, 0755) == 0 || errno == EEXIST) {
    struct stat st;
    if (stat(dir, &st) == 0 && S_ISDIR(st.st_mode)) return 0;
  }
  return -1;
}

static void kvec9(tsr_json *j, const char *key, const double M[9]) {
  tsr_json_key(j, key);
  tsr_json_array(j);
  for (int r = 0; r < 3; ++r) tsr_json_vec3(j, M + 3 * r);
  tsr_json_array_end(j);
}

typedef struct {
  double load, tiles, moments, local_symmetries, patterns, total;
  const tsr_local_symmetries *ls; /* with a hierarchy: what the scene level left out */
  /* --mirrors copy: the mirrored instances made proper instances of twins, the twins stored */
  int mirrors_copy;
  size_t mirrors_copied, mirror_twins;
  /* --symmetry-compression: whether it was asked for, its time */
  int symmetry_compression;
  double symmetry_compression_s;
  tsr_verdict v; /* the written files' check (tessera/verdict.h) */
} figures;

/* The check's verdict and its fallback in report.json (lossless or surface object) */
static void check_json(tsr_json *j, const tsr_instancing *in, const figures *f) {
  tsr_json_knumber(j, "worst_tolerance_ratio", f->v.worst_ratio);
  tsr_json_kint(j, "worst_tile", (int64_t)f->v.worst_tile);
  tsr_json_knumber(j, "max_weld_displacement", f->v.max_welded);
  tsr_json_kint(j, "flat_tiles", (int64_t)f->v.flat_tiles);
  if (f->v.flat_tiles) {
    tsr_json_kstring(j, "fallback_reason", f->v.fallback_reason);
    tsr_json_key(j, "flat_tile_ids");
    tsr_json_array(j);
    for (size_t k = 0; k < in->n_tiles; ++k)
      if (f->v.flat_mask && f->v.flat_mask[k]) tsr_json_int(j, (int64_t)k);
    tsr_json_array_end(j);
  }
  tsr_json_kbool(j, "ok", f->v.ok);
}

/* What report.json is written from. */
typedef struct report_ctx {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_moments *m;
  const tsr_instancing *in;
  const tsr_patterns *pats;  /* NULL without a hierarchy */
  const tsr_hierarchy *h;    /* NULL without one */
  const tsr_device *dev;
  const figures *f;
  int digits;
} report_ctx;

/* "options": the tolerances and choices the run used */
static void report_options(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  const tsr_tiles *tiles = ctx->tiles;
  const tsr_hierarchy *h = ctx->h;
  const figures *f = ctx->f;
  const tsr_moments *m = ctx->m;
  const tsr_device *dev = ctx->dev;
  int digits = ctx->digits;
  tsr_json_key(j, "options");
  tsr_json_object(j);
  tsr_json_knumber(j, "tolerance", in->tolerance);
  tsr_json_knumber(j, "tolerance_floor", in->floor);
  tsr_json_knumber(j, "class_tolerance", in->descriptor.tolerance);
  tsr_json_knumber(j, "weld_tolerance", tiles->weld_tolerance);
  tsr_json_kint(j, "order", 2 * m->P);
  tsr_json_kint(j, "x3d_digits", digits);
  tsr_json_kstring(j, "match", in->match == TSR_MATCH_SURFACE ? "surface" : "mesh");
  tsr_json_kstring(j, "device", tsr_device_description(dev));
  tsr_json_kstring(j, "hierarchy", h ? "ray-tracing" : "none");
  tsr_json_kstring(j, "mirrors", f->mirrors_copy ? "copy" : "instance");
  tsr_json_kstring(j, "symmetry_compression", f->symmetry_compression ? "auto" : "off");
  tsr_json_object_end(j);
}

/* "figures": counts, stored triangles, symmetry compression, the files' bytes */
static void report_figures(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  const figures *f = ctx->f;
  const tsr_patterns *pats = ctx->pats;
  /* the figures */
  size_t stored = in->stored_triangles;
  tsr_json_key(j, "figures");
  tsr_json_object(j);
  tsr_json_kint(j, "tiles", (int64_t)in->n_tiles);
  tsr_json_kint(j, "descriptor_classes", (int64_t)in->descriptor.n_classes);
  tsr_json_kint(j, "classes", (int64_t)in->n_classes);
  tsr_json_kint(j, "stored_meshes", (int64_t)in->n_meshes);
  tsr_json_kint(j, "instances", (int64_t)(in->n_tiles - in->n_meshes));
  tsr_json_kint(j, "mirrored_instances", (int64_t)in->n_mirrored);
  tsr_json_kint(j, "mirror_image_copies", (int64_t)in->n_mirror_copies);
  /* --mirrors copy: the mirrored instances drawn from mirrored twins by proper maps */
  tsr_json_kint(j, "mirrored_copies", (int64_t)f->mirrors_copied);
  tsr_json_kint(j, "mirror_twin_meshes", (int64_t)f->mirror_twins);
  tsr_json_kint(j, "remeshed_copies", (int64_t)in->n_remeshed_copies);
  tsr_json_kint(j, "descriptor_false_positives", (int64_t)in->n_descriptor_splits);
  tsr_json_kint(j, "input_triangles", (int64_t)in->input_triangles);
  tsr_json_kint(j, "stored_triangles", (int64_t)stored);
  /* symmetry-based compression (thesis §5.1): meshes written as a part under a subgroup of
   * their symmetries, and the triangles the mesh level would store without it */
  size_t compressed = 0; /* as written: the fallback to flat tiles leaves every mesh whole */
  for (size_t i = 0; i < in->n_meshes; ++i) compressed += (size_t)tsr_instancing_mesh_compressed(in, i);
  tsr_json_kint(j, "symmetry_compressed_meshes", (int64_t)compressed);
  tsr_json_kint(j, "symmetry_parts_dropped", (int64_t)f->v.symmetry_parts_dropped); /* by the check, before any flat tile */
  size_t whole = 0;
  for (size_t i = 0; i < in->n_meshes; ++i) whole += in->shapes[i].n_triangles;
  tsr_json_kint(j, "stored_triangles_without_symmetry", (int64_t)whole);
  tsr_json_knumber(j, "triangle_compression", stored ? (double)in->input_triangles / (double)stored : 0);
  if (pats) { /* the patterns the hierarchy was built from (patterns.json's counts, thesis Fig. 8.23) */
    tsr_json_kint(j, "patterns", (int64_t)pats->n_frequent);
    tsr_json_kint(j, "closed_patterns", (int64_t)pats->n_closed);
  }
  tsr_json_key(j, "x3d");
  tsr_json_object(j);
  tsr_json_kint(j, "flat_bytes", (int64_t)f->v.x3d_bytes[1]);
  tsr_json_kint(j, "instanced_bytes", (int64_t)f->v.x3d_bytes[0]);
  tsr_json_knumber(j, "ratio", f->v.x3d_bytes[0] ? (double)f->v.x3d_bytes[1] / (double)f->v.x3d_bytes[0] : 0);
  tsr_json_object_end(j);
  tsr_json_key(j, "glb");
  tsr_json_object(j);
  tsr_json_kint(j, "flat_bytes", (int64_t)f->v.glb_bytes[1]);
  tsr_json_kint(j, "instanced_bytes", (int64_t)f->v.glb_bytes[0]);
  tsr_json_knumber(j, "ratio", f->v.glb_bytes[0] ? (double)f->v.glb_bytes[1] / (double)f->v.glb_bytes[0] : 0);
  tsr_json_object_end(j);
  tsr_json_object_end(j);
}

/* "hierarchy": the hierarchy of instances (thesis ch. 9; hierarchy.json has every node and arc) */
static void report_hierarchy(tsr_json *j, const report_ctx *ctx) {
  const tsr_hierarchy *h = ctx->h;
  const figures *f = ctx->f;
  if (h) { /* the hierarchy of instances (thesis ch. 9; hierarchy.json has every node and arc) */
    size_t refs = 0;
    for (size_t i = 0; i < h->n_nodes; ++i) refs += h->nodes[i].n_paths * h->nodes[i].n_arcs;
    tsr_json_key(j, "hierarchy");
    tsr_json_object(j);
    tsr_json_kint(j, "depth", (int64_t)h->depth);
    tsr_json_kint(j, "nodes", (int64_t)h->n_nodes);
    tsr_json_kint(j, "arcs", (int64_t)h->n_arcs);
    tsr_json_kint(j, "references", (int64_t)refs);
    tsr_json_kint(j, "removed_single", (int64_t)h->n_removed_single);
    tsr_json_knumber(j, "cost_flat", h->cost_flat);
    tsr_json_knumber(j, "cost", h->cost);
    tsr_json_knumber(j, "compression", h->compression);
    tsr_json_knumber(j, "stored_cost", h->stored_cost);
    tsr_json_knumber(j, "stored_compression", h->stored_compression);
    tsr_json_knumber(j, "ref_cost", h->ref_cost);
    tsr_json_knumber(j, "time_s", h->time_s);
    /* what the transformation space left out: classes over its bound (their tiles are in no
     * local symmetry, pattern or hierarchy node above the tiles), large-group maps it filtered */
    if (f->ls) {
      tsr_json_kint(j, "filtered_mappings", (int64_t)f->ls->filtered_mappings);
      tsr_json_kint(j, "left_out_tiles", (int64_t)f->ls->excluded_tiles);
      tsr_json_key(j, "left_out_classes");
      tsr_json_array(j);
      for (size_t k = 0; k < f->ls->n_excluded_classes; ++k) tsr_json_int(j, (int64_t)f->ls->excluded_classes[k]);
      tsr_json_array_end(j);
    }
    tsr_json_object_end(j);
  }
}

/* "check" and its "lossless" or "surface" object */
static void report_check(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  const tsr_hierarchy *h = ctx->h;
  const figures *f = ctx->f;
  /* the check: lossless (mesh) or surface */
  double tol = f->v.check_tolerance; /* the largest tile check tolerance; each tile is held to its own */
  tsr_json_kstring(j, "check", in->match == TSR_MATCH_SURFACE ? "surface" : "lossless");
  if (in->match == TSR_MATCH_SURFACE) {
    tsr_json_key(j, "surface");
    tsr_json_object(j);
    tsr_json_knumber(j, "tolerance", tol);
    tsr_json_knumber(j, "max_distance_exact", f->v.surf[0].max_distance);
    tsr_json_knumber(j, "max_distance_x3d", f->v.surf[1].max_distance);
    tsr_json_knumber(j, "max_distance_glb", f->v.surf[2].max_distance);
    tsr_json_kint(j, "worst_tile_x3d", (int64_t)f->v.surf[1].worst_tile);
    tsr_json_kint(j, "worst_tile_glb", (int64_t)f->v.surf[2].worst_tile);
    tsr_json_knumber(j, "max_deviation_flat_x3d", f->v.dev_x3d[1]);
    tsr_json_knumber(j, "max_deviation_flat_glb", f->v.dev_glb[1]);
    tsr_json_kint(j, "tiles_checked", (int64_t)f->v.surf[0].tiles);
    tsr_json_kint(j, "instances_checked", (int64_t)f->v.surf[0].instances);
    tsr_json_kbool(j, "through_hierarchy", h != NULL);
    if (h) tsr_json_kint(j, "tiles_drawn", (int64_t)f->v.drawn_tiles);
    check_json(j, in, f);
    tsr_json_object_end(j);
  } else {
    tsr_json_key(j, "lossless");
    tsr_json_object(j);
    tsr_json_knumber(j, "tolerance", tol);
    tsr_json_knumber(j, "max_deviation_exact", f->v.dev_exact);
    tsr_json_knumber(j, "max_deviation_x3d", f->v.dev_x3d[0]);
    tsr_json_knumber(j, "max_deviation_glb", f->v.dev_glb[0]);
    tsr_json_knumber(j, "max_deviation_flat_x3d", f->v.dev_x3d[1]);
    tsr_json_knumber(j, "max_deviation_flat_glb", f->v.dev_glb[1]);
    tsr_json_kint(j, "triangles_reconstructed_x3d", (int64_t)f->v.rebuilt_x3d);
    tsr_json_kint(j, "triangles_reconstructed_glb", (int64_t)f->v.rebuilt_glb);
    tsr_json_kbool(j, "through_hierarchy", h != NULL);
    if (h) tsr_json_kint(j, "tiles_drawn", (int64_t)f->v.drawn_tiles);
    check_json(j, in, f);
    tsr_json_object_end(j);
  }
}

/* "timing_s" and "peak_memory_bytes" */
static void report_timing(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  const tsr_hierarchy *h = ctx->h;
  const figures *f = ctx->f;
  tsr_json_key(j, "timing_s");
  tsr_json_object(j);
  tsr_json_knumber(j, "load", f->load);
  tsr_json_knumber(j, "tiles", f->tiles);
  tsr_json_knumber(j, "moments", f->moments);
  tsr_json_knumber(j, "classes", in->time_classes_s);
  tsr_json_knumber(j, "symmetry_groups", in->time_groups_s);
  tsr_json_knumber(j, "isometries", in->time_isometries_s);
  tsr_json_knumber(j, "variants", in->time_variants_s);
  if (h) {
    tsr_json_knumber(j, "local_symmetries", f->local_symmetries);
    tsr_json_knumber(j, "patterns", f->patterns);
    tsr_json_knumber(j, "hierarchy", h->time_s);
  }
  tsr_json_knumber(j, "symmetry_compression", f->symmetry_compression_s);
  tsr_json_knumber(j, "export", f->v.export_s);
  tsr_json_knumber(j, in->match == TSR_MATCH_SURFACE ? "surface_check" : "lossless_check", f->v.check_s);
  tsr_json_knumber(j, "total", tsr_now() - f->total);
  tsr_json_object_end(j);
  tsr_json_kint(j, "peak_memory_bytes", (int64_t)tsr_peak_rss());
}

/* "classes": each congruence class and its symmetry group */
static void report_classes(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  /* classes and meshes */
  tsr_json_key(j, "classes");
  tsr_json_array(j);
  size_t *members = tsr_calloc_array(in->n_classes + 1, sizeof(size_t));
  for (size_t k = 0; members && k < in->n_tiles; ++k) members[in->tiles[k].cls]++;
  for (size_t c = 0; c < in->n_classes; ++c) {
    const tsr_symmetry *g = &in->class_group[c];
    tsr_json_object(j);
    tsr_json_kint(j, "id", (int64_t)c);
    tsr_json_kint(j, "representative", in->class_rep[c]);
    tsr_json_kint(j, "members", members ? (int64_t)members[c] : 0);
    tsr_json_kstring(j, "group", g->group[0] ? g->group : "C1");
    tsr_json_kint(j, "group_order", g->order);
    tsr_json_kvec3(j, "principal_axis", g->principal_axis);
    tsr_json_object_end(j);
  }
  free(members);
  tsr_json_array_end(j);
}

/* "meshes": each stored mesh, and its symmetry part when it is written as one */
static void report_meshes(tsr_json *j, const report_ctx *ctx, tsr_error *err) {
  const tsr_instancing *in = ctx->in;
  const tsr_hierarchy *h = ctx->h;
  /* which parts scene.glb writes whole (its repeated nodes would cost more: tsr_glb_whole_meshes) */
  unsigned char *glb_whole = in->parts ? tsr_calloc_array(in->n_meshes + 1, 1) : NULL;
  if (glb_whole && tsr_glb_whole_meshes(in, h, glb_whole, err)) memset(glb_whole, 0, in->n_meshes);
  tsr_json_key(j, "meshes");
  tsr_json_array(j);
  for (size_t i = 0; i < in->n_meshes; ++i) {
    tsr_json_object(j);
    tsr_json_kint(j, "id", (int64_t)i);
    tsr_json_kint(j, "tile", in->meshes[i].tile);
    tsr_json_kint(j, "class", in->meshes[i].cls);
    tsr_json_kint(j, "triangles", (int64_t)in->shapes[i].n_triangles);
    tsr_json_kint(j, "vertices", (int64_t)in->shapes[i].n_vertices);
    tsr_json_kint(j, "instances", (int64_t)in->meshes[i].n_instances);
    if (tsr_instancing_mesh_compressed(in, i)) { /* written as a part under a subgroup of its symmetries */
      const tsr_mesh_part *p = &in->parts[i];
      tsr_json_key(j, "symmetry_part");
      tsr_json_object(j);
      tsr_json_kstring(j, "group", p->group);
      tsr_json_kint(j, "order", (int64_t)p->n_elements);
      tsr_json_kint(j, "self_maps", (int64_t)p->n_self_maps);
      tsr_json_kint(j, "pieces", (int64_t)p->n_pieces);
      tsr_json_kint(j, "stored_triangles", (int64_t)tsr_mesh_part_stored_triangles(p));
      tsr_json_kstring(j, "in_glb", glb_whole && glb_whole[i] ? "whole" : "part");
      tsr_json_kbool(j, "remeshed", p->remeshed);
      tsr_json_key(j, "part");
      tsr_json_array(j);
      for (size_t t = 0; t < p->n_part; ++t) tsr_json_int(j, p->part[t]);
      tsr_json_array_end(j);
      tsr_json_key(j, "fixed");
      tsr_json_array(j);
      for (size_t t = 0; t < p->n_fixed; ++t) tsr_json_int(j, p->fixed[t]);
      tsr_json_array_end(j);
      tsr_json_object_end(j);
    }
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
  free(glb_whole);
}

/* "tiles": each tile's class, mesh, maps and tolerance */
static void report_tiles(tsr_json *j, const report_ctx *ctx) {
  const tsr_instancing *in = ctx->in;
  const tsr_tiles *tiles = ctx->tiles;
  tsr_json_key(j, "tiles");
  tsr_json_array(j);
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_instance *ti = &in->tiles[k];
    tsr_json_object(j);
    tsr_json_kint(j, "id", (int64_t)k);
    tsr_json_kint(j, "class", ti->cls);
    tsr_json_kint(j, "mesh", ti->mesh);
    tsr_json_kint(j, "triangles", tiles->info[k].n_triangles);
    tsr_json_knumber(j, "area", tiles->info[k].area);
    tsr_json_kvec3(j, "centroid", ti->t);
    tsr_json_kbool(j, "mirrored", !ti->proper);
    kvec9(j, "mesh_transform", ti->M);
    kvec9(j, "class_transform", ti->class_M);
    tsr_json_knumber(j, "deviation", ti->deviation);
    tsr_json_knumber(j, "d_A", ti->distance);
    tsr_json_knumber(j, "tolerance", tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, NULL));
    tsr_json_kstring(j, "group", in->class_group[ti->cls].group[0] ? in->class_group[ti->cls].group : "C1");
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
}

static tsr_status write_report(const char *path, const tsr_soup *soup, const tsr_tiles *tiles,
                               const tsr_moments *m, const tsr_instancing *in, const tsr_patterns *pats,
                               const tsr_hierarchy *h, const tsr_device *dev, const figures *f, int digits, tsr_error *err) {
  tsr_atomic_file af;
  tsr_status st = tsr_atomic_open(&af, path, err);
  if (st) return st;
  report_ctx ctx = {soup, tiles, m, in, pats, h, dev, f, digits};
  tsr_json j;
  cli_json_begin(&j, af.fp, 2, "tessera.report");
  tsr_json_key(&j, "input");
  tsr_json_object(&j);
  cli_json_input_summary(&j, soup);
  tsr_json_kint(&j, "degenerate_triangles", (int64_t)tiles->n_degenerate);
  tsr_json_knumber(&j, "diagonal", tiles->diagonal);
  tsr_json_object_end(&j);
  report_options(&j, &ctx);
  report_figures(&j, &ctx);
  report_hierarchy(&j, &ctx);
  report_check(&j, &ctx);
  report_timing(&j, &ctx);
  report_classes(&j, &ctx);
  report_meshes(&j, &ctx, err);
  report_tiles(&j, &ctx);
  tsr_json_object_end(&j);
  return tsr_atomic_commit(&af, err);
}

/* hierarchy.json, hierarchy.dot and hierarchy.svg (Graphviz) into the private directory */
static tsr_status write_hierarchy_files(const char *dir, const tsr_hierarchy *h, const tsr_patterns *pats, const char *input,
                                        tsr_error *err) {
  char json[8300], dot[8300], svg[8300];
  snprintf(json, sizeof json, "%s/hierarchy.json", dir);
  snprintf(dot, sizeof dot, "%s/hierarchy.dot", dir);
  snprintf(svg, sizeof svg, "%s/hierarchy.svg", dir);
  tsr_status st = tsr_hierarchy_write_json(json, h, pats, input, 0, err);
  if (!st) st = tsr_hierarchy_write_dot(dot, h, err);
  if (!st) st = tsr_hierarchy_render_svg(dot, svg, err);
  return st;
}

/* The fault a test injects (TESSERA_TEST_FAULT_TILE=N, never documented for users): the N-th tile
 * in tile order that is written under a transform has its translation moved by a thousandth of
 * its size, after the hierarchy is built and before the files are written, so that the check
 * must catch it and the fallback must repair it. */
static void inject_test_fault(const tsr_tiles *tiles, tsr_instancing *in) {
  const char *v = getenv("TESSERA_TEST_FAULT_TILE");
  if (!v || !*v) return;
  long nth = strtol(v, NULL, 10);
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (size_t k = 0; k < in->n_tiles; ++k) {
    /* not a tile drawn from its own mesh under the identity either: one written as a symmetry
     * part is under a transform only until the check drops its part, and then the fault (in its
     * translation) would vanish with the transform instead of being repaired */
    const tsr_tile_instance *t = &in->tiles[k];
    int own = in->meshes[t->mesh].n_instances == 1 && in->meshes[t->mesh].tile == k && !memcmp(t->M, I, sizeof I);
    if (own || nth-- > 0) continue;
    const tsr_tile_info *ti = &tiles->info[k];
    double d = tsr_tile_diagonal(ti);
    in->tiles[k].t[0] += 1e-3 * d + 100 * tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, NULL);
    return;
  }
}

/* glTF stores float32 (scene.glb, flat.glb), and analyze checks every file it writes: a scene beyond
 * float32's range cannot be written within any tolerance. It is refused after the load, saying
 * why, rather than by the final check, whose failure stands for a bug (and before the tiles,
 * whose degeneracy test squares lengths and called a cube scaled by 1e80 or 1e-80 all
 * degenerate). The bounds: coordinates up to a quarter of FLT_MAX (the hierarchy's translations
 * compose up to about twice the scene's coordinates), and a bounding-box diagonal of at least
 * FLT_MIN, float32's smallest normal number (below it float32 resolves 1.4e-45 at best, coarser
 * than the tolerance: a cube of 1e-40 failed the check in flat.glb). A scene whose points all
 * coincide (diagonal 0) is left to the tiles' "all degenerate". */
static int check_float32_range(const tsr_soup *soup, const char *input) {
  double mn[3], mx[3], big = 0, s = 0;
  tsr_soup_bounds(soup, mn, mx);
  for (int d = 0; d < 3; ++d) big = fmax(big, fmax(fabs(mn[d]), fabs(mx[d])));
  if (big > FLT_MAX / 4) {
    cli_error("%s: coordinates up to %.3g: beyond what glTF's float32 numbers hold (at most %.3g here, with room for "
              "the instance transforms); scale the scene down",
              input, big, FLT_MAX / 4);
    return CLI_FAIL;
  }
  for (int d = 0; d < 3; ++d) s += tsr_sq(mx[d] - mn[d]);
  double diag = sqrt(s);
  if (diag > 0 && diag < FLT_MIN) {
    cli_error("%s: the scene's bounding-box diagonal is %.3g: below the smallest normal float32 number (%.3g), so "
              "glTF's float32 numbers cannot hold it within the tolerance; scale the scene up",
              input, diag, FLT_MIN);
    return CLI_FAIL;
  }
  return CLI_OK;
}

/* Everything one run of analyze holds, so that cmd_analyze reads as its steps. */
typedef struct analyze_run {
  int argc;
  char **argv;
  cli_options o;
  const char *outdir;
  tsr_analyze_options ao;
  int digits, use_hierarchy, gpu_instancing, no_colors, symmetry_compression;
  progress pg;
  figures f;
  tsr_soup soup;
  tsr_analysis a;
  const tsr_hierarchy *h; /* &a.hierarchy when one was built */
  tsr_device *dev;
  char tmpdir[4096];
} analyze_run;

/* tsr_analyze's stage callback: the progress line, and the end of cli_memory_keep after the tiles */
static void analyze_stage(tsr_pipeline_stage st, const char *what, void *user) {
  stage(user, "%s", what);
  cli_release_after_tiles(st, what, NULL);
}

/* tsr_write_checked's step callback: the progress line */
static void write_step(const char *what, void *user) { stage(user, "%s", what); }

enum { ARGS_DONE = -1 }; /* --help or --list-options answered */

/* Step 1: the options, every one on the list batch forwards by (analyze_options.c). */
static int parse_args(analyze_run *r) {
  int argc = r->argc;
  char **argv = r->argv;
  cli_options *o = &r->o;
  tsr_analyze_options *ao = &r->ao;
  int order = 8, mirrors_copy = 0;
  r->digits = 9, r->use_hierarchy = 1, r->symmetry_compression = 1;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    if (!strcmp(a, "--list-options")) {
      cli_analyze_options_print(stdout);
      return ARGS_DONE;
    }
    if (a[0] == '-' && a[1] && strcmp(a, "-o") && strcmp(a, "--output") && strcmp(a, "-h") && strcmp(a, "--help")) {
      const cli_option_spec *spec = cli_analyze_option(a);
      if (!spec) return cli_error("analyze: unknown option: %s", a), usage(stderr), CLI_USAGE;
      if (spec->example && i + 1 >= argc) return cli_error("analyze: option %s needs a value", a), CLI_USAGE;
    }
    int c = cli_common_option(argc, argv, &i, o);
    if (c == 0) c = cli_scene_option(argc, argv, &i, &ao->local, &ao->instancing); /* --tolerance, --sigma, ... */
    if (c == 0) c = cli_hierarchy_option(argc, argv, &i, &ao->hierarchy); /* --ref-cost, --selection, --keep-single */
    if (c < 0) return CLI_USAGE;
    if (c) continue;
    char *end = NULL;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return ARGS_DONE;
    } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && i + 1 < argc) {
      r->outdir = argv[++i];
    } else if (!strcmp(a, "--class-tolerance") && i + 1 < argc) {
      ao->instancing.class_tolerance = strtod(argv[++i], &end);
      if (*end || !(ao->instancing.class_tolerance > 0 && ao->instancing.class_tolerance < 1))
        return cli_error("--class-tolerance expects a number in (0, 1)"), CLI_USAGE;
    } else if (!strcmp(a, "--order") && i + 1 < argc) {
      if (cli_moment_order(argv[++i], &order)) return CLI_USAGE;
    } else if (!strcmp(a, "--digits") && i + 1 < argc) {
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 3 || v > 17) return cli_error("--digits expects 3..17"), CLI_USAGE;
      r->digits = (int)v;
    } else if (!strcmp(a, "--match") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "mesh")) ao->instancing.match = TSR_MATCH_MESH;
      else if (!strcmp(v, "surface")) ao->instancing.match = TSR_MATCH_SURFACE;
      else return cli_error("--match expects mesh or surface, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--hierarchy") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "ray-tracing")) r->use_hierarchy = 1;
      else if (!strcmp(v, "none")) r->use_hierarchy = 0;
      else return cli_error("--hierarchy expects ray-tracing or none, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--mirrors") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "instance")) mirrors_copy = 0;
      else if (!strcmp(v, "copy")) mirrors_copy = 1;
      else return cli_error("--mirrors expects instance or copy, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--symmetry-compression") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "auto")) r->symmetry_compression = 1;
      else if (!strcmp(v, "off")) r->symmetry_compression = 0;
      else return cli_error("--symmetry-compression expects auto or off, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--closed-only")) {
      ao->patterns.closed_only = 1;
    } else if (!strcmp(a, "--gpu-instancing")) {
      r->gpu_instancing = 1;
    } else if (!strcmp(a, "--no-colors")) {
      r->no_colors = 1;
    } else if (cli_positional("analyze", a, o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!o->input || !r->outdir) {
    cli_error(!o->input ? "analyze: no input file" : "analyze: -o OUTDIR is required");
    usage(stderr);
    return CLI_USAGE;
  }
  /* the chain (tessera/analyze.h); with --hierarchy none it stops at the object level */
  ao->local.threads = o->device.threads;
  ao->last = r->use_hierarchy ? TSR_STAGE_HIERARCHY : TSR_STAGE_INSTANCING;
  ao->weld = o->weld;
  ao->moment_order = order;
  ao->mirrors_copy = mirrors_copy;
  /* EXT_mesh_gpu_instancing repeats one mesh, not a part's node tree */
  ao->symmetry_compression_off = !r->symmetry_compression || r->gpu_instancing;
  ao->on_stage = analyze_stage, ao->user = &r->pg;
  return CLI_OK;
}

/* Step 2: the device and the input, refused when glTF's float32 cannot hold it. */
static int load_input(analyze_run *r) {
  int rc = cli_open_device(&r->o, &r->dev);
  if (rc) return rc;
  stage(&r->pg, "loading %s", r->o.input);
  rc = cli_load(&r->o, &r->soup, &r->f.load);
  return rc ? rc : check_float32_range(&r->soup, r->o.input);
}

/* Step 3: everything is written into a private directory inside OUTDIR and moved into place
 * only when all files are complete: a failed run leaves no partial output. */
static int make_private_dir(analyze_run *r) {
  snprintf(r->tmpdir, sizeof r->tmpdir, "%s/.tessera-tmp-%d", r->outdir, (int)getpid());
  if (make_dir(r->outdir) || make_dir(r->tmpdir)) {
    cli_error("%s: cannot create the output directory: %s", r->outdir, strerror(errno));
    r->tmpdir[0] = 0;
    return CLI_FAIL;
  }
  return CLI_OK;
}

/* Step 4: the chain. */
static int run_chain(analyze_run *r) {
  tsr_error e;
  int rc = CLI_OK;
  cli_memory_keep(); /* the tiles' transient arrays (cli_common.c); analyze_stage releases */
  if (tsr_analyze(&r->soup, &r->ao, r->dev, &r->a, &e)) rc = cli_fail(&e);
  cli_memory_release();
  figures *f = &r->f;
  f->tiles = r->a.seconds[0], f->moments = r->a.seconds[1], f->local_symmetries = r->a.seconds[3];
  f->patterns = r->a.seconds[4];
  if (r->use_hierarchy) f->ls = &r->a.local;
  if (r->a.has_hierarchy) r->h = &r->a.hierarchy;
  f->mirrors_copy = r->ao.mirrors_copy, f->mirrors_copied = r->a.mirrors_copied, f->mirror_twins = r->a.mirror_twins;
  f->symmetry_compression = r->symmetry_compression && !r->gpu_instancing;
  f->symmetry_compression_s = r->a.seconds[6];
  const tsr_local_symmetries *ls = &r->a.local;
  if (!rc && r->use_hierarchy && ls->n_excluded_classes)
    cli_error("%s: %zu classes (%zu tiles) left out of the scene level: their maps would pass the transformation "
              "space's bound of %zu points; they are instanced as tiles, in no pattern",
              r->o.input, ls->n_excluded_classes, ls->excluded_tiles,
              r->ao.local.max_points ? r->ao.local.max_points : (size_t)1 << 25);
  return rc;
}

/* Step 5: the scene files, checked tile by tile and repaired where a tile misses (tessera/verdict.h). */
static int write_scene(analyze_run *r) {
  tsr_write_options wo = {.digits = r->digits, .no_colors = r->no_colors, .gpu_instancing = r->gpu_instancing,
                          .on_step = write_step, .user = &r->pg};
  tsr_error e;
  if (tsr_write_checked(r->tmpdir, &r->soup, &r->a, &r->ao, &wo, r->dev, &r->f.v, &e)) return cli_fail(&e);
  r->h = r->a.has_hierarchy ? &r->a.hierarchy : NULL;
  return CLI_OK;
}

/* The HAG as drawn by Graphviz (hierarchy.svg, already written), to inline; NULL without one. */
static char *read_svg(const char *tmpdir) {
  char spath[8300], *svg_text = NULL;
  snprintf(spath, sizeof spath, "%s/hierarchy.svg", tmpdir);
  FILE *sf = fopen(spath, "rb");
  if (sf && fseek(sf, 0, SEEK_END) == 0) {
    long n = ftell(sf);
    if (n > 0 && fseek(sf, 0, SEEK_SET) == 0 && (svg_text = malloc((size_t)n + 1)) != NULL) {
      size_t got = fread(svg_text, 1, (size_t)n, sf);
      svg_text[got] = 0;
    }
  }
  if (sf) fclose(sf);
  return svg_text;
}

/* Step 6b: report.html beside report.json: the scene in 3D, charts, tolerances (tessera/report_html.h). */
static int write_html_report(analyze_run *r) {
  const figures *f = &r->f;
  const tsr_instancing *in = &r->a.instancing;
  const tsr_hierarchy *h = r->h;
  int surface = in->match == TSR_MATCH_SURFACE;
  char hpath[8300], check[640];
  snprintf(hpath, sizeof hpath, "%s/report.html", r->tmpdir);
  double bound = f->v.check_tolerance;
  int at = 0;
  if (surface)
    at = snprintf(check, sizeof check, "surface: max d_A %.3g (X3D), %.3g (GLB); each tile within its own tolerance (largest %.3g)",
                  f->v.surf[1].max_distance, f->v.surf[2].max_distance, bound);
  else
    at = snprintf(check, sizeof check, "lossless: max deviation %.3g (X3D), %.3g (GLB); each tile within its own tolerance (largest %.3g)",
                  f->v.dev_x3d[0], f->v.dev_glb[0], bound);
  if (f->v.flat_tiles && at > 0 && (size_t)at < sizeof check)
    snprintf(check + at, sizeof check - (size_t)at, "; %zu tiles written flat (uninstanced): %s", f->v.flat_tiles,
             f->v.fallback_reason);
  const tsr_report_timing timings[] = {
      {"load", f->load}, {"tiles", f->tiles}, {"moments", f->moments}, {"classes", in->time_classes_s},
      {"symmetry groups", in->time_groups_s}, {"isometries", in->time_isometries_s}, {"variants", in->time_variants_s},
      {"local symmetries", f->local_symmetries}, {"patterns", f->patterns}, {"hierarchy", h ? h->time_s : 0.0},
      {"symmetry compression", f->symmetry_compression_s}, {"export", f->v.export_s},
      {surface ? "surface check" : "lossless check", f->v.check_s}};
  const tsr_report_compression compression[] = {{"triangles", (double)in->input_triangles, (double)in->stored_triangles},
                                                {"X3D bytes", (double)f->v.x3d_bytes[1], (double)f->v.x3d_bytes[0]},
                                                {"GLB bytes", (double)f->v.glb_bytes[1], (double)f->v.glb_bytes[0]},
                                                {"hierarchy: stored (each node once, meshes shared)", h ? h->cost_flat : 0.0,
                                                 h ? h->stored_cost : 0.0},
                                                {"hierarchy: thesis C(P) (Fig. 9.10)", h ? h->cost_flat : 0.0,
                                                 h ? h->cost : 0.0}};
  char *svg_text = h ? read_svg(r->tmpdir) : NULL;
  const tsr_report_tolerance tolerances[] = {{"ε, relative to each tile's diagonal", in->tolerance},
                                             {"tolerance floor (absolute)", in->floor},
                                             {"descriptor class tolerance", in->descriptor.tolerance},
                                             {"weld tolerance (absolute)", r->a.tiles.weld_tolerance},
                                             {"largest tile check tolerance (absolute)", bound},
                                             {"moment order 2P", 2.0 * r->a.moments.P}};
  char *command_line = tsr_report_command_line("tessera analyze", r->argc, r->argv);
  tsr_report_html_input report = {
      .title = r->o.input, .soup = &r->soup, .tiles = &r->a.tiles, .instancing = in,
      .patterns = h ? &r->a.patterns : NULL, .hierarchy = h, .hierarchy_svg = svg_text,
      .timings = timings, .n_timings = sizeof timings / sizeof timings[0],
      .compression = compression, .n_compression = sizeof compression / sizeof compression[0] - (h ? 0 : 2),
      .tolerances = tolerances, .n_tolerances = sizeof tolerances / sizeof tolerances[0],
      .command_line = command_line, .check = check};
  tsr_error e;
  int rc = tsr_write_report_html(hpath, &report, &e) ? cli_fail(&e) : CLI_OK;
  free(command_line);
  free(svg_text);
  return rc;
}

/* Step 6: hierarchy.json/.dot/.svg, report.json and report.html. */
static int write_reports(analyze_run *r) {
  char rpath[8300];
  snprintf(rpath, sizeof rpath, "%s/report.json", r->tmpdir);
  tsr_error e;
  if (r->h && write_hierarchy_files(r->tmpdir, r->h, &r->a.patterns, r->o.input, &e)) return cli_fail(&e);
  if (write_report(rpath, &r->soup, &r->a.tiles, &r->a.moments, &r->a.instancing, r->h ? &r->a.patterns : NULL,
                   r->h, r->dev, &r->f, r->digits, &e))
    return cli_fail(&e);
  return write_html_report(r);
}

/* Step 7: the check held after the fallback, or this is a bug: then nothing is written rather
 * than a scene that silently differs from the input. */
static int require_check(const analyze_run *r) {
  const tsr_verdict *v = &r->f.v;
  if (v->ok) return CLI_OK;
  const tsr_instancing *in = &r->a.instancing;
  int surface = in->match == TSR_MATCH_SURFACE;
  cli_error("%s: %s check failed%s (%s %.3g > tile tolerance %.3g at tile %zu in %s; %zu/%zu of %zu triangles rebuilt%s; "
            "%zu drawn for %zu tiles); no output written",
            r->o.input, surface ? "surface" : "lossless", v->flat_tiles ? " with the failing tiles written flat" : "",
            surface && !(v->worst_slot & 1) ? "surface distance" : "deviation", v->worst_dev, v->worst_tol, v->worst_tile,
            tsr_verdict_slot_name(v->worst_slot), v->rebuilt_x3d, v->rebuilt_glb, r->soup.n_triangles,
            r->h ? " through the hierarchy" : "", r->h ? v->drawn_tiles : in->n_tiles, in->n_tiles);
  return CLI_FAIL;
}

/* Step 8: every file moved into OUTDIR when all went well; the private directory removed either way. */
static int move_into_place(const analyze_run *r, int rc) {
  if (!r->tmpdir[0]) return rc;
  static const char *const all[9] = {"report.json", "report.html",    "scene.x3d",     "flat.x3d",     "scene.glb",
                                     "flat.glb",    "hierarchy.json", "hierarchy.dot", "hierarchy.svg"};
  int n_files = r->h ? 9 : 6;
  for (int i = 0; i < 9; ++i) {
    char from[8300], to[8300];
    snprintf(from, sizeof from, "%s/%s", r->tmpdir, all[i]);
    snprintf(to, sizeof to, "%s/%s", r->outdir, all[i]);
    if (!rc && i < n_files && rename(from, to) != 0) {
      cli_error("%s: cannot move into place: %s", to, strerror(errno));
      rc = CLI_FAIL;
    }
    unlink(from); /* on failure: discard what was written */
  }
  rmdir(r->tmpdir);
  return rc;
}

/* Step 9: what is said on stderr even with --quiet, and the summary line. */
static void summarise(const analyze_run *r) {
  const figures *f = &r->f;
  const tsr_instancing *in = &r->a.instancing;
  const tsr_hierarchy *h = r->h;
  if (f->v.flat_tiles) /* said even with --quiet: the output is less compressed than it could be */
    cli_error("%s: %zu of %zu tiles written flat (uninstanced): their instanced copies missed the tile tolerance (%s); "
              "the output is lossless, less compressed",
              r->o.input, f->v.flat_tiles, in->n_tiles, f->v.fallback_reason);
  if (!tsr_report_html_has_3d()) /* said even with --quiet: a report without its main view */
    cli_error("warning: %s/report.html has no 3D view: this tessera was built with TESSERA_REPORT_3D=OFF "
              "(docs/report.md, Build)",
              r->outdir);
  if (r->o.quiet) return;
  int surface = in->match == TSR_MATCH_SURFACE;
  double tc = in->stored_triangles ? (double)in->input_triangles / (double)in->stored_triangles : 0;
  char hier_summary[160] = "";
  if (h)
    snprintf(hier_summary, sizeof hier_summary, "hierarchy of %zu nodes (depth %zu, cost 1 : %.2f), ", h->n_nodes, h->depth,
             h->compression);
  char mirrors[96];
  if (f->mirrors_copy)
    snprintf(mirrors, sizeof mirrors, "0 mirrored: %zu mirrored copies drawn from %zu twins", f->mirrors_copied, f->mirror_twins);
  else
    snprintf(mirrors, sizeof mirrors, "%zu mirrored", in->n_mirrored);
  printf("%s: %zu triangles, %zu tiles, %zu classes, %zu stored meshes (%zu instances, %s), "
         "triangles %.2f:1, X3D %.2f:1, GLB %.2f:1, max %s %.3g, %s%.2f s -> %s/\n",
         r->o.input, r->soup.n_triangles, r->a.tiles.n_tiles, in->n_classes, in->n_meshes, in->n_tiles - in->n_meshes, mirrors,
         tc, f->v.x3d_bytes[0] ? (double)f->v.x3d_bytes[1] / (double)f->v.x3d_bytes[0] : 0,
         f->v.glb_bytes[0] ? (double)f->v.glb_bytes[1] / (double)f->v.glb_bytes[0] : 0,
         surface ? "surface distance" : "deviation",
         surface ? fmax(f->v.surf[1].max_distance, f->v.surf[2].max_distance) : fmax(f->v.dev_x3d[0], f->v.dev_glb[0]),
         hier_summary, tsr_now() - f->total, r->outdir);
}

int cmd_analyze(int argc, char **argv) {
  analyze_run *r = calloc(1, sizeof *r);
  if (!r) return cli_error("analyze: out of memory"), CLI_FAIL;
  r->argc = argc, r->argv = argv;
  int rc = parse_args(r);
  if (rc) {
    free(r);
    return rc == ARGS_DONE ? CLI_OK : rc;
  }
  r->pg = (progress){.o = &r->o, .tty = isatty(2), .t0 = tsr_now()};
  r->f.total = tsr_now();
  rc = load_input(r);
  if (!rc) rc = make_private_dir(r);
  if (!rc) rc = run_chain(r);
  if (!rc) inject_test_fault(&r->a.tiles, &r->a.instancing);
  if (!rc) rc = write_scene(r);
  if (!rc) rc = write_reports(r);
  if (!rc) rc = require_check(r);
  rc = move_into_place(r, rc);
  if (!rc) summarise(r);
  tsr_verdict_free(&r->f.v);
  tsr_analysis_free(&r->a);
  tsr_soup_free(&r->soup);
  tsr_device_close(r->dev);
  free(r);
  return rc;
}
