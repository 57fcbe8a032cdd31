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
  double load, tiles, moments, local_symmetries, patterns, export_s, check, total;
  size_t x3d[2], glb[2]; /* instanced, flat */
  double dev_x3d[2], dev_glb[2], dev_exact;
  size_t rebuilt_x3d, rebuilt_glb;
  size_t drawn_tiles; /* with a hierarchy: tiles drawn when every path is expanded */
  int covered;        /* with a hierarchy: every input tile drawn exactly once */
  tsr_surface_distance surf[3]; /* --match surface: exact, x3d, glb */
  const tsr_local_symmetries *ls; /* with a hierarchy: what the scene level left out */
  /* the check tile by tile (judge_tiles): the largest tile check tolerance, the worst ratio of a
   * deviation to its tile's tolerance and where, the tiles above it */
  double check_tolerance, worst_ratio, worst_dev, worst_tol, max_welded;
  size_t worst_tile, n_failed;
  int worst_slot, check_ok;
  /* the fallback (fall_back_flat): tiles written flat, which, why, the hierarchy's rebuild time */
  size_t flat_tiles;
  uint8_t *flat_mask;
  /* --mirrors copy: the mirrored instances made proper instances of twins, the twins stored */
  int mirrors_copy;
  size_t mirrors_copied, mirror_twins;
  /* --symmetry-compression: whether it was asked for, the parts the check wrote whole again, its time */
  int symmetry_compression;
  size_t symmetry_parts_dropped;
  double symmetry_compression_s;
  char fallback_reason[256];
} figures;

/* whether the written files passed: every tile within its tolerance in every file, every
 * triangle rebuilt (mesh) or every tile measured (surface), every tile drawn once */
static int check_passed(const tsr_soup *soup, const tsr_instancing *in, const tsr_hierarchy *h, const figures *f) {
  int covered = !h || (f->covered && f->drawn_tiles == in->n_tiles);
  if (in->match == TSR_MATCH_SURFACE) return !f->n_failed && f->surf[0].tiles == in->n_tiles && covered;
  return !f->n_failed && f->rebuilt_x3d == soup->n_triangles && f->rebuilt_glb == soup->n_triangles && covered;
}

/* The check's verdict and its fallback in report.json (lossless or surface object) */
static void check_json(tsr_json *j, const tsr_instancing *in, const figures *f) {
  tsr_json_knumber(j, "worst_tolerance_ratio", f->worst_ratio);
  tsr_json_kint(j, "worst_tile", (int64_t)f->worst_tile);
  tsr_json_knumber(j, "max_weld_displacement", f->max_welded);
  tsr_json_kint(j, "flat_tiles", (int64_t)f->flat_tiles);
  if (f->flat_tiles) {
    tsr_json_kstring(j, "fallback_reason", f->fallback_reason);
    tsr_json_key(j, "flat_tile_ids");
    tsr_json_array(j);
    for (size_t k = 0; k < in->n_tiles; ++k)
      if (f->flat_mask && f->flat_mask[k]) tsr_json_int(j, (int64_t)k);
    tsr_json_array_end(j);
  }
  tsr_json_kbool(j, "ok", f->check_ok);
}

static tsr_status write_report(const char *path, const cli_options *o, const tsr_soup *soup, const tsr_tiles *tiles,
                               const tsr_moments *m, const tsr_instancing *in, const tsr_patterns *pats,
                               const tsr_hierarchy *h, const tsr_device *dev, const figures *f, int digits, tsr_error *err) {
  tsr_atomic_file af;
  tsr_status st = tsr_atomic_open(&af, path, err);
  if (st) return st;
  tsr_json j;
  cli_json_begin(&j, af.fp, 2, "tessera.report");
  tsr_json_key(&j, "input");
  tsr_json_object(&j);
  cli_json_input_summary(&j, soup);
  tsr_json_kint(&j, "degenerate_triangles", (int64_t)tiles->n_degenerate);
  tsr_json_knumber(&j, "diagonal", tiles->diagonal);
  tsr_json_object_end(&j);
  tsr_json_key(&j, "options");
  tsr_json_object(&j);
  tsr_json_knumber(&j, "tolerance", in->tolerance);
  tsr_json_knumber(&j, "tolerance_floor", in->floor);
  tsr_json_knumber(&j, "class_tolerance", in->descriptor.tolerance);
  tsr_json_knumber(&j, "weld_tolerance", tiles->weld_tolerance);
  tsr_json_kint(&j, "order", 2 * m->P);
  tsr_json_kint(&j, "x3d_digits", digits);
  tsr_json_kstring(&j, "match", in->match == TSR_MATCH_SURFACE ? "surface" : "mesh");
  tsr_json_kstring(&j, "device", tsr_device_description(dev));
  tsr_json_kstring(&j, "hierarchy", h ? "ray-tracing" : "none");
  tsr_json_kstring(&j, "mirrors", f->mirrors_copy ? "copy" : "instance");
  tsr_json_kstring(&j, "symmetry_compression", f->symmetry_compression ? "auto" : "off");
  tsr_json_object_end(&j);
  /* the figures */
  size_t stored = in->stored_triangles;
  tsr_json_key(&j, "figures");
  tsr_json_object(&j);
  tsr_json_kint(&j, "tiles", (int64_t)in->n_tiles);
  tsr_json_kint(&j, "descriptor_classes", (int64_t)in->descriptor.n_classes);
  tsr_json_kint(&j, "classes", (int64_t)in->n_classes);
  tsr_json_kint(&j, "stored_meshes", (int64_t)in->n_meshes);
  tsr_json_kint(&j, "instances", (int64_t)(in->n_tiles - in->n_meshes));
  tsr_json_kint(&j, "mirrored_instances", (int64_t)in->n_mirrored);
  tsr_json_kint(&j, "mirror_image_copies", (int64_t)in->n_mirror_copies);
  /* --mirrors copy: the mirrored instances drawn from mirrored twins by proper maps */
  tsr_json_kint(&j, "mirrored_copies", (int64_t)f->mirrors_copied);
  tsr_json_kint(&j, "mirror_twin_meshes", (int64_t)f->mirror_twins);
  tsr_json_kint(&j, "remeshed_copies", (int64_t)in->n_remeshed_copies);
  tsr_json_kint(&j, "descriptor_false_positives", (int64_t)in->n_descriptor_splits);
  tsr_json_kint(&j, "input_triangles", (int64_t)in->input_triangles);
  tsr_json_kint(&j, "stored_triangles", (int64_t)stored);
  /* symmetry-based compression (thesis §5.1): meshes written as a part under a subgroup of
   * their symmetries, and the triangles the mesh level would store without it */
  size_t compressed = 0; /* as written: the fallback to flat tiles leaves every mesh whole */
  for (size_t i = 0; i < in->n_meshes; ++i) compressed += (size_t)tsr_instancing_mesh_compressed(in, i);
  tsr_json_kint(&j, "symmetry_compressed_meshes", (int64_t)compressed);
  tsr_json_kint(&j, "symmetry_parts_dropped", (int64_t)f->symmetry_parts_dropped); /* by the check, before any flat tile */
  size_t whole = 0;
  for (size_t i = 0; i < in->n_meshes; ++i) whole += in->shapes[i].n_triangles;
  tsr_json_kint(&j, "stored_triangles_without_symmetry", (int64_t)whole);
  tsr_json_knumber(&j, "triangle_compression", stored ? (double)in->input_triangles / (double)stored : 0);
  if (pats) { /* the patterns the hierarchy was built from (patterns.json's counts, thesis Fig. 8.23) */
    tsr_json_kint(&j, "patterns", (int64_t)pats->n_frequent);
    tsr_json_kint(&j, "closed_patterns", (int64_t)pats->n_closed);
  }
  tsr_json_key(&j, "x3d");
  tsr_json_object(&j);
  tsr_json_kint(&j, "flat_bytes", (int64_t)f->x3d[1]);
  tsr_json_kint(&j, "instanced_bytes", (int64_t)f->x3d[0]);
  tsr_json_knumber(&j, "ratio", f->x3d[0] ? (double)f->x3d[1] / (double)f->x3d[0] : 0);
  tsr_json_object_end(&j);
  tsr_json_key(&j, "glb");
  tsr_json_object(&j);
  tsr_json_kint(&j, "flat_bytes", (int64_t)f->glb[1]);
  tsr_json_kint(&j, "instanced_bytes", (int64_t)f->glb[0]);
  tsr_json_knumber(&j, "ratio", f->glb[0] ? (double)f->glb[1] / (double)f->glb[0] : 0);
  tsr_json_object_end(&j);
  tsr_json_object_end(&j);
  if (h) { /* the hierarchy of instances (thesis ch. 9; hierarchy.json has every node and arc) */
    size_t refs = 0;
    for (size_t i = 0; i < h->n_nodes; ++i) refs += h->nodes[i].n_paths * h->nodes[i].n_arcs;
    tsr_json_key(&j, "hierarchy");
    tsr_json_object(&j);
    tsr_json_kint(&j, "depth", (int64_t)h->depth);
    tsr_json_kint(&j, "nodes", (int64_t)h->n_nodes);
    tsr_json_kint(&j, "arcs", (int64_t)h->n_arcs);
    tsr_json_kint(&j, "references", (int64_t)refs);
    tsr_json_kint(&j, "removed_single", (int64_t)h->n_removed_single);
    tsr_json_knumber(&j, "cost_flat", h->cost_flat);
    tsr_json_knumber(&j, "cost", h->cost);
    tsr_json_knumber(&j, "compression", h->compression);
    tsr_json_knumber(&j, "stored_cost", h->stored_cost);
    tsr_json_knumber(&j, "stored_compression", h->stored_compression);
    tsr_json_knumber(&j, "ref_cost", h->ref_cost);
    tsr_json_knumber(&j, "time_s", h->time_s);
    /* what the transformation space left out: classes over its bound (their tiles are in no
     * local symmetry, pattern or hierarchy node above the tiles), large-group maps it filtered */
    if (f->ls) {
      tsr_json_kint(&j, "filtered_mappings", (int64_t)f->ls->filtered_mappings);
      tsr_json_kint(&j, "left_out_tiles", (int64_t)f->ls->excluded_tiles);
      tsr_json_key(&j, "left_out_classes");
      tsr_json_array(&j);
      for (size_t k = 0; k < f->ls->n_excluded_classes; ++k) tsr_json_int(&j, (int64_t)f->ls->excluded_classes[k]);
      tsr_json_array_end(&j);
    }
    tsr_json_object_end(&j);
  }
  /* the check: lossless (mesh) or surface */
  double tol = f->check_tolerance; /* the largest tile check tolerance; each tile is held to its own */
  tsr_json_kstring(&j, "check", in->match == TSR_MATCH_SURFACE ? "surface" : "lossless");
  if (in->match == TSR_MATCH_SURFACE) {
    tsr_json_key(&j, "surface");
    tsr_json_object(&j);
    tsr_json_knumber(&j, "tolerance", tol);
    tsr_json_knumber(&j, "max_distance_exact", f->surf[0].max_distance);
    tsr_json_knumber(&j, "max_distance_x3d", f->surf[1].max_distance);
    tsr_json_knumber(&j, "max_distance_glb", f->surf[2].max_distance);
    tsr_json_kint(&j, "worst_tile_x3d", (int64_t)f->surf[1].worst_tile);
    tsr_json_kint(&j, "worst_tile_glb", (int64_t)f->surf[2].worst_tile);
    tsr_json_knumber(&j, "max_deviation_flat_x3d", f->dev_x3d[1]);
    tsr_json_knumber(&j, "max_deviation_flat_glb", f->dev_glb[1]);
    tsr_json_kint(&j, "tiles_checked", (int64_t)f->surf[0].tiles);
    tsr_json_kint(&j, "instances_checked", (int64_t)f->surf[0].instances);
    tsr_json_kbool(&j, "through_hierarchy", h != NULL);
    if (h) tsr_json_kint(&j, "tiles_drawn", (int64_t)f->drawn_tiles);
    check_json(&j, in, f);
    tsr_json_object_end(&j);
  } else {
    tsr_json_key(&j, "lossless");
    tsr_json_object(&j);
    tsr_json_knumber(&j, "tolerance", tol);
    tsr_json_knumber(&j, "max_deviation_exact", f->dev_exact);
    tsr_json_knumber(&j, "max_deviation_x3d", f->dev_x3d[0]);
    tsr_json_knumber(&j, "max_deviation_glb", f->dev_glb[0]);
    tsr_json_knumber(&j, "max_deviation_flat_x3d", f->dev_x3d[1]);
    tsr_json_knumber(&j, "max_deviation_flat_glb", f->dev_glb[1]);
    tsr_json_kint(&j, "triangles_reconstructed_x3d", (int64_t)f->rebuilt_x3d);
    tsr_json_kint(&j, "triangles_reconstructed_glb", (int64_t)f->rebuilt_glb);
    tsr_json_kbool(&j, "through_hierarchy", h != NULL);
    if (h) tsr_json_kint(&j, "tiles_drawn", (int64_t)f->drawn_tiles);
    check_json(&j, in, f);
    tsr_json_object_end(&j);
  }
  tsr_json_key(&j, "timing_s");
  tsr_json_object(&j);
  tsr_json_knumber(&j, "load", f->load);
  tsr_json_knumber(&j, "tiles", f->tiles);
  tsr_json_knumber(&j, "moments", f->moments);
  tsr_json_knumber(&j, "classes", in->time_classes_s);
  tsr_json_knumber(&j, "symmetry_groups", in->time_groups_s);
  tsr_json_knumber(&j, "isometries", in->time_isometries_s);
  tsr_json_knumber(&j, "variants", in->time_variants_s);
  if (h) {
    tsr_json_knumber(&j, "local_symmetries", f->local_symmetries);
    tsr_json_knumber(&j, "patterns", f->patterns);
    tsr_json_knumber(&j, "hierarchy", h->time_s);
  }
  tsr_json_knumber(&j, "symmetry_compression", f->symmetry_compression_s);
  tsr_json_knumber(&j, "export", f->export_s);
  tsr_json_knumber(&j, in->match == TSR_MATCH_SURFACE ? "surface_check" : "lossless_check", f->check);
  tsr_json_knumber(&j, "total", tsr_now() - f->total);
  tsr_json_object_end(&j);
  tsr_json_kint(&j, "peak_memory_bytes", (int64_t)tsr_peak_rss());
  /* classes and meshes */
  tsr_json_key(&j, "classes");
  tsr_json_array(&j);
  size_t *members = tsr_calloc_array(in->n_classes + 1, sizeof(size_t));
  for (size_t k = 0; members && k < in->n_tiles; ++k) members[in->tiles[k].cls]++;
  for (size_t c = 0; c < in->n_classes; ++c) {
    const tsr_symmetry *g = &in->class_group[c];
    tsr_json_object(&j);
    tsr_json_kint(&j, "id", (int64_t)c);
    tsr_json_kint(&j, "representative", in->class_rep[c]);
    tsr_json_kint(&j, "members", members ? (int64_t)members[c] : 0);
    tsr_json_kstring(&j, "group", g->group[0] ? g->group : "C1");
    tsr_json_kint(&j, "group_order", g->order);
    tsr_json_kvec3(&j, "principal_axis", g->principal_axis);
    tsr_json_object_end(&j);
  }
  free(members);
  tsr_json_array_end(&j);
  /* which parts scene.glb writes whole (its repeated nodes would cost more: tsr_glb_whole_meshes) */
  unsigned char *glb_whole = in->parts ? tsr_calloc_array(in->n_meshes + 1, 1) : NULL;
  if (glb_whole && tsr_glb_whole_meshes(in, h, glb_whole, err)) memset(glb_whole, 0, in->n_meshes);
  tsr_json_key(&j, "meshes");
  tsr_json_array(&j);
  for (size_t i = 0; i < in->n_meshes; ++i) {
    tsr_json_object(&j);
    tsr_json_kint(&j, "id", (int64_t)i);
    tsr_json_kint(&j, "tile", in->meshes[i].tile);
    tsr_json_kint(&j, "class", in->meshes[i].cls);
    tsr_json_kint(&j, "triangles", (int64_t)in->shapes[i].n_triangles);
    tsr_json_kint(&j, "vertices", (int64_t)in->shapes[i].n_vertices);
    tsr_json_kint(&j, "instances", (int64_t)in->meshes[i].n_instances);
    if (tsr_instancing_mesh_compressed(in, i)) { /* written as a part under a subgroup of its symmetries */
      const tsr_mesh_part *p = &in->parts[i];
      tsr_json_key(&j, "symmetry_part");
      tsr_json_object(&j);
      tsr_json_kstring(&j, "group", p->group);
      tsr_json_kint(&j, "order", (int64_t)p->n_elements);
      tsr_json_kint(&j, "self_maps", (int64_t)p->n_self_maps);
      tsr_json_kint(&j, "pieces", (int64_t)p->n_pieces);
      tsr_json_kint(&j, "stored_triangles", (int64_t)tsr_mesh_part_stored_triangles(p));
      tsr_json_kstring(&j, "in_glb", glb_whole && glb_whole[i] ? "whole" : "part");
      tsr_json_kbool(&j, "remeshed", p->remeshed);
      tsr_json_key(&j, "part");
      tsr_json_array(&j);
      for (size_t t = 0; t < p->n_part; ++t) tsr_json_int(&j, p->part[t]);
      tsr_json_array_end(&j);
      tsr_json_key(&j, "fixed");
      tsr_json_array(&j);
      for (size_t t = 0; t < p->n_fixed; ++t) tsr_json_int(&j, p->fixed[t]);
      tsr_json_array_end(&j);
      tsr_json_object_end(&j);
    }
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
  free(glb_whole);
  tsr_json_key(&j, "tiles");
  tsr_json_array(&j);
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_instance *ti = &in->tiles[k];
    tsr_json_object(&j);
    tsr_json_kint(&j, "id", (int64_t)k);
    tsr_json_kint(&j, "class", ti->cls);
    tsr_json_kint(&j, "mesh", ti->mesh);
    tsr_json_kint(&j, "triangles", tiles->info[k].n_triangles);
    tsr_json_knumber(&j, "area", tiles->info[k].area);
    tsr_json_kvec3(&j, "centroid", ti->t);
    tsr_json_kbool(&j, "mirrored", !ti->proper);
    kvec9(&j, "mesh_transform", ti->M);
    kvec9(&j, "class_transform", ti->class_M);
    tsr_json_knumber(&j, "deviation", ti->deviation);
    tsr_json_knumber(&j, "d_A", ti->distance);
    tsr_json_knumber(&j, "tolerance", tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, NULL));
    tsr_json_kstring(&j, "group", in->class_group[ti->cls].group[0] ? in->class_group[ti->cls].group : "C1");
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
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

/* The check through the hierarchy (every path from the root expanded, thesis Definition 20):
 * --match mesh: every drawn tile against its input tile corner by corner, each arc's transform
 * as each file writes it (tsr_hierarchy_deviations); --match surface: the two-sided surface
 * distance of every input tile's drawn copy (tsr_hierarchy_placements: the own tile's stored
 * mesh under the composed map, every transform encoded as the file writes it). Both: every input
 * tile drawn exactly once. Both walk the hierarchy by tsr_hierarchy_walk, which checks every index. */
static int hierarchy_check(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h,
                           const tsr_encoding *x3d, const tsr_encoding *glb, int surface, tsr_device *dev, figures *f,
                           double *per_tile, tsr_error *e) {
  const tsr_encoding *encs[3] = {NULL, x3d, glb};
  double devs[3];
  size_t rebuilt = 0;
  for (size_t i = 0; i < 3 * in->n_tiles; ++i) per_tile[i] = INFINITY; /* a tile not measured fails */
  if (tsr_hierarchy_tile_deviations(soup, tiles, in, h, encs, 3, devs, surface ? NULL : per_tile, &rebuilt, &f->drawn_tiles,
                                    &f->covered, e))
    return cli_fail(e);
  if (!surface) {
    f->dev_exact = devs[0], f->dev_x3d[0] = devs[1], f->dev_glb[0] = devs[2];
    f->rebuilt_x3d = f->rebuilt_glb = rebuilt;
    return 0;
  }
  if (!f->covered) return 0; /* reported by the caller */
  tsr_instancing placed = *in;
  placed.tiles = tsr_alloc_array(in->n_tiles + 1, sizeof(tsr_tile_instance));
  if (!placed.tiles) return tsr_error_set(e, TSR_ERR_MEMORY, "hierarchy check: out of memory"), cli_fail(e);
  int rc = 0;
  for (int k = 0; k < 3 && !rc; ++k) {
    tsr_encoding positions = {0};
    if (encs[k]) /* the placements carry the encoded transforms; a symmetry part's own are this file's */
      positions.position = encs[k]->position, positions.user = encs[k]->user, positions.whole = encs[k]->whole,
      positions.part_transform = encs[k]->transform;
    const tsr_encoding *pe[1] = {encs[k] ? &positions : NULL};
    if (tsr_hierarchy_placements(in, h, encs[k], placed.tiles, e) ||
        tsr_instancing_surface_tile_distances(soup, tiles, &placed, pe, 1, dev, &f->surf[k], per_tile + in->n_tiles * (size_t)k, e))
      rc = cli_fail(e);
  }
  free(placed.tiles);
  return rc;
}

/* ---- the check of the written files, tile by tile, and its fallback ------------------------
 * Every tile is held to its own tolerance (tsr_tile_tolerance: what instancing accepted it at,
 * plus the rounding of the numbers as each file stores them), in every file. Tiles that miss it
 * are written flat (tsr_instancing_uninstance), the hierarchy is built again without sharing
 * them, everything is written and checked again. */

enum { CHECK_ENCODINGS = 3, CHECK_SLOTS = 2 * CHECK_ENCODINGS }; /* exact, X3D, GLB; instanced and flat */
static const char *const check_file[CHECK_SLOTS] = {"double precision", "flat (double precision)", "scene.x3d", "flat.x3d",
                                                    "scene.glb", "flat.glb"};

/* The four scene files into the private directory (the writers share only read-only inputs; the
 * flat X3D, the largest, first). An error is reported for the first file in the order below. */
static int write_scene_files(const char *tmpdir, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                             const tsr_hierarchy *h, int digits, int no_colors, int gpu_instancing, tsr_device *dev,
                             figures *f) {
  char path[4][8300];
  const char *names[4] = {"scene.x3d", "flat.x3d", "scene.glb", "flat.glb"};
  for (int i = 0; i < 4; ++i) snprintf(path[i], sizeof path[i], "%s/%s", tmpdir, names[i]);
  tsr_export_options xo = {.digits = digits, .hierarchy = h, .no_colors = no_colors, .gpu_instancing = gpu_instancing};
  tsr_export_options xf = {.digits = digits, .flat = 1, .no_colors = no_colors};
  static const int job_order[4] = {1, 0, 3, 2};
  tsr_status job_st[4] = {TSR_OK, TSR_OK, TSR_OK, TSR_OK};
  tsr_error job_err[4];
  memset(job_err, 0, sizeof job_err);
  int writers = tsr_device_threads(dev) < 4 ? tsr_device_threads(dev) : 4; /* --threads 1 writes one at a time */
  #pragma omp parallel for num_threads(writers) schedule(dynamic, 1)
  for (int k = 0; k < 4; ++k) {
    int i = job_order[k];
    const tsr_export_options *xopt = (i == 0 || i == 2) ? &xo : &xf;
    if (i < 2)
      job_st[i] = tsr_write_x3d(path[i], soup, tiles, in, xopt, &f->x3d[i], &job_err[i]);
    else
      job_st[i] = tsr_write_glb(path[i], soup, tiles, in, xopt, &f->glb[i - 2], &job_err[i]);
  }
  for (int i = 0; i < 4; ++i)
    if (job_st[i]) return cli_fail(&job_err[i]);
  return 0;
}

/* Measures every tile in every file: dev[CHECK_SLOTS k + 2e (+ 1 flat)] for e = exact, X3D, GLB;
 * the instanced slots hold corner deviations (mesh) or the surface distance d(k) (surface), through
 * the hierarchy when there is one. Fills the file-wide figures of f as before. */
static int measure_tiles(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h,
                         int *digits, tsr_device *dev, figures *f, double *dev_tile, tsr_error *e) {
  int surface = in->match == TSR_MATCH_SURFACE;
  size_t n = in->n_tiles;
  tsr_encoding x3d, glb;
  tsr_x3d_encoding(digits, &x3d);
  tsr_glb_encoding(&glb);
  /* scene.glb writes whole the parts that its repeated nodes would make larger (as the writer) */
  unsigned char *glb_whole = in->parts ? tsr_alloc_array(in->n_meshes + 1, 1) : NULL;
  if (in->parts && (!glb_whole || tsr_glb_whole_meshes(in, h, glb_whole, e))) {
    free(glb_whole);
    if (!glb_whole) tsr_error_set(e, TSR_ERR_MEMORY, "check: out of memory");
    return cli_fail(e);
  }
  glb.whole = glb_whole;
  const tsr_encoding *encs[CHECK_ENCODINGS] = {NULL, &x3d, &glb};
  double devs[CHECK_SLOTS];
  tsr_instancing_deviations(soup, tiles, in, encs, CHECK_ENCODINGS, devs, &f->rebuilt_x3d, dev_tile);
  f->rebuilt_glb = f->rebuilt_x3d; /* one correspondence serves both files */
  f->dev_exact = surface ? in->max_deviation : devs[0]; /* surface: not a corner correspondence (0) */
  f->dev_x3d[0] = devs[2], f->dev_x3d[1] = devs[3], f->dev_glb[0] = devs[4], f->dev_glb[1] = devs[5];
  double *per = tsr_alloc_array(n * CHECK_ENCODINGS + 1, sizeof(double));
  if (!per) return free(glb_whole), tsr_error_set(e, TSR_ERR_MEMORY, "check: out of memory"), cli_fail(e);
  int rc = 0;
  if (h) rc = hierarchy_check(soup, tiles, in, h, &x3d, &glb, surface, dev, f, per, e);
  else if (surface) {
    if (tsr_instancing_surface_tile_distances(soup, tiles, in, encs, CHECK_ENCODINGS, dev, f->surf, per, e)) rc = cli_fail(e);
  }
  /* the instanced slots: through the hierarchy, or the surface distances */
  if (!rc && (h || surface))
    for (size_t k = 0; k < n; ++k)
      for (int c = 0; c < CHECK_ENCODINGS; ++c)
        dev_tile[CHECK_SLOTS * k + 2 * c] = surface && h ? per[n * (size_t)c + k] : per[CHECK_ENCODINGS * k + (size_t)c];
  free(per), free(glb_whole);
  return rc;
}

/* |x| of the tile's farthest bounding-box corner from the origin: a bound on its coordinates */
static double tile_magnitude(const tsr_tile_info *ti) {
  double s = 0;
  for (int d = 0; d < 3; ++d) s += tsr_sq(fmax(fabs(ti->bbox_min[d]), fabs(ti->bbox_max[d])));
  return sqrt(s);
}

/* Each tile against its own tolerance in each slot (the rounding of the slot's file: a tile in
 * world coordinates, an instance under one map, or a copy under 1 + arcs maps whose numbers stay
 * within twice the scene's coordinates plus the tile's size; tessera/instancing.h). */
static void judge_tiles(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h, int digits,
                        const double *dev_tile, uint8_t *failed, figures *f) {
  const double unit[CHECK_ENCODINGS] = {TSR_ROUNDING_DOUBLE, TSR_ROUNDING_X3D(digits), TSR_ROUNDING_FLOAT32};
  double scene = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) scene = fmax(scene, tile_magnitude(&tiles->info[k]));
  f->n_failed = 0, f->worst_ratio = 0, f->check_tolerance = 0, f->worst_slot = 0, f->worst_tile = 0;
  f->worst_dev = 0, f->worst_tol = 0, f->max_welded = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_info *ti = &tiles->info[k];
    double x = tile_magnitude(ti), d = tsr_tile_diagonal(ti);
    /* what welding moved this tile's corners: the flat file's error in double precision (it
     * stores the welded positions in world coordinates, so nothing else is in it but ulps) */
    double welded = dev_tile[CHECK_SLOTS * k + 1];
    if (!isfinite(welded)) welded = 0; /* the tile could not be measured: it fails below */
    f->max_welded = fmax(f->max_welded, welded);
    failed[k] = 0;
    for (int s = 0; s < CHECK_SLOTS; ++s) {
      int flat = s & 1;
      tsr_rounding r = {.unit = unit[s / 2], .magnitude = flat ? x : h ? 2 * scene + d : x + d,
                        .transforms = flat ? 0u : (h ? (unsigned)h->depth : 1u) + (in->parts ? 1u : 0u), .welded = welded};
      double tol = tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, &r), dv = dev_tile[CHECK_SLOTS * k + (size_t)s];
      double ratio = tol > 0 ? dv / tol : (dv > 0 ? INFINITY : 0);
      f->check_tolerance = fmax(f->check_tolerance, tol);
      if (!(dv <= tol)) failed[k] = 1, ratio = isnan(ratio) ? INFINITY : ratio;
      if (ratio > f->worst_ratio || (k == 0 && s == 0))
        f->worst_ratio = ratio, f->worst_tile = k, f->worst_slot = s, f->worst_dev = dv, f->worst_tol = tol;
    }
    f->n_failed += failed[k];
  }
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

/* The fallback: the failing tiles written flat, the hierarchy built again around them (a flat
 * tile has a mesh of its own, so no arc can draw it from another tile). */
static int fall_back_flat(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m, const uint8_t *failed,
                          tsr_instancing *in, const tsr_patterns *pats, const tsr_hierarchy_options *ho, tsr_hierarchy *hier,
                          int use_hierarchy, figures *f, tsr_error *e) {
  size_t n_taken = 0;
  if (tsr_instancing_uninstance(soup, tiles, m->centroid, failed, in, &n_taken, e)) return cli_fail(e);
  f->flat_tiles += n_taken;
  for (size_t k = 0; k < in->n_tiles; ++k) f->flat_mask[k] |= failed[k];
  if (!use_hierarchy) return 0;
  tsr_hierarchy_free(hier);
  if (tsr_hierarchy_build(soup, tiles, in, pats, ho, hier, e)) return cli_fail(e);
  return 0;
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

/* Writes whole again every stored mesh written as a symmetry part from which a failed tile is
 * drawn (through a hierarchy: its own tile's mesh, tsr_hierarchy_placements); returns how many.
 * A corner drawn from a part is off by the self-map's deviation plus the instance's, which can
 * pass the tile's tolerance where the instance alone did not. */
static size_t drop_failed_parts(tsr_instancing *in, const tsr_hierarchy *h, const uint8_t *failed) {
  if (!in->parts) return 0;
  tsr_tile_instance *placed = h ? tsr_alloc_array(in->n_tiles + 1, sizeof *placed) : NULL;
  tsr_error e;
  if (placed && tsr_hierarchy_placements(in, h, NULL, placed, &e)) free(placed), placed = NULL;
  size_t dropped = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) {
    if (!failed[k]) continue;
    uint32_t mesh = placed ? placed[k].mesh : in->tiles[k].mesh;
    if (tsr_instancing_mesh_compressed(in, mesh)) tsr_instancing_drop_part(in, mesh), ++dropped;
    if (h && !placed) { /* the drawing mesh unknown: every part goes */
      for (size_t i = 0; i < in->n_meshes; ++i)
        if (tsr_instancing_mesh_compressed(in, i)) tsr_instancing_drop_part(in, i), ++dropped;
      break;
    }
  }
  free(placed);
  return dropped;
}

/* tsr_analyze's stage callback: the progress line, and the end of cli_memory_keep after the tiles */
static void analyze_stage(tsr_pipeline_stage st, const char *what, void *user) {
  stage(user, "%s", what);
  cli_release_after_tiles(st, what, NULL);
}

int cmd_analyze(int argc, char **argv) {
  cli_options o = {0};
  const char *outdir = NULL;
  tsr_instancing_options io = {0};
  tsr_local_symmetry_options lo = {0};
  tsr_pattern_options po = {0};
  tsr_hierarchy_options ho = {0};
  int order = 8, digits = 9, use_hierarchy = 1, gpu_instancing = 0, no_colors = 0, mirrors_copy = 0;
  int symmetry_compression = 1;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    if (!strcmp(a, "--list-options")) {
      cli_analyze_options_print(stdout);
      return CLI_OK;
    }
    /* every option is on the one list batch forwards by (analyze_options.c) */
    if (a[0] == '-' && a[1] && strcmp(a, "-o") && strcmp(a, "--output") && strcmp(a, "-h") && strcmp(a, "--help")) {
      const cli_option_spec *spec = cli_analyze_option(a);
      if (!spec) return cli_error("analyze: unknown option: %s", a), usage(stderr), CLI_USAGE;
      if (spec->example && i + 1 >= argc) return cli_error("analyze: option %s needs a value", a), CLI_USAGE;
    }
    int r = cli_common_option(argc, argv, &i, &o);
    if (r == 0) r = cli_scene_option(argc, argv, &i, &lo, &io); /* --tolerance, --sigma, --neighbour-distance, --no-reduction */
    if (r == 0) r = cli_hierarchy_option(argc, argv, &i, &ho); /* --ref-cost, --selection, --keep-single */
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    char *end = NULL;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return CLI_OK;
    } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && i + 1 < argc) {
      outdir = argv[++i];
    } else if (!strcmp(a, "--class-tolerance") && i + 1 < argc) {
      io.class_tolerance = strtod(argv[++i], &end);
      if (*end || !(io.class_tolerance > 0 && io.class_tolerance < 1))
        return cli_error("--class-tolerance expects a number in (0, 1)"), CLI_USAGE;
    } else if (!strcmp(a, "--order") && i + 1 < argc) {
      if (cli_moment_order(argv[++i], &order)) return CLI_USAGE;
    } else if (!strcmp(a, "--digits") && i + 1 < argc) {
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 3 || v > 17) return cli_error("--digits expects 3..17"), CLI_USAGE;
      digits = (int)v;
    } else if (!strcmp(a, "--match") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "mesh")) io.match = TSR_MATCH_MESH;
      else if (!strcmp(v, "surface")) io.match = TSR_MATCH_SURFACE;
      else return cli_error("--match expects mesh or surface, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--hierarchy") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "ray-tracing")) use_hierarchy = 1;
      else if (!strcmp(v, "none")) use_hierarchy = 0;
      else return cli_error("--hierarchy expects ray-tracing or none, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--mirrors") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "instance")) mirrors_copy = 0;
      else if (!strcmp(v, "copy")) mirrors_copy = 1;
      else return cli_error("--mirrors expects instance or copy, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--symmetry-compression") && i + 1 < argc) {
      const char *v = argv[++i];
      if (!strcmp(v, "auto")) symmetry_compression = 1;
      else if (!strcmp(v, "off")) symmetry_compression = 0;
      else return cli_error("--symmetry-compression expects auto or off, got '%s'", v), CLI_USAGE;
    } else if (!strcmp(a, "--closed-only")) {
      po.closed_only = 1;
    } else if (!strcmp(a, "--gpu-instancing")) {
      gpu_instancing = 1;
    } else if (!strcmp(a, "--no-colors")) {
      no_colors = 1;
    } else if (cli_positional("analyze", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!o.input || !outdir) {
    cli_error(!o.input ? "analyze: no input file" : "analyze: -o OUTDIR is required");
    usage(stderr);
    return CLI_USAGE;
  }
  progress pg = {.o = &o, .tty = isatty(2), .t0 = tsr_now()};
  figures f = {.total = tsr_now()};
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_moments m = {0};
  tsr_instancing in = {0};
  tsr_local_symmetries ls = {0};
  tsr_patterns pats = {0};
  tsr_hierarchy hier = {0};
  const tsr_hierarchy *h = NULL;
  tsr_device *dev = NULL;
  tsr_error e;
  int rc = cli_open_device(&o, &dev);
  if (!rc) {
    stage(&pg, "loading %s", o.input);
    rc = cli_load(&o, &soup, &f.load);
    if (!rc) rc = check_float32_range(&soup, o.input);
  }
  /* everything is written into a private directory inside OUTDIR and moved into place only
   * when all files are complete: a failed run leaves no partial output */
  char tmpdir[4096];
  snprintf(tmpdir, sizeof tmpdir, "%s/.tessera-tmp-%d", outdir, (int)getpid());
  if (!rc && (make_dir(outdir) || make_dir(tmpdir))) {
    cli_error("%s: cannot create the output directory: %s", outdir, strerror(errno));
    rc = CLI_FAIL;
  }
  if (!rc) { /* the chain (tessera/analyze.h); with --hierarchy none it stops at the object level */
    lo.threads = o.device.threads;
    tsr_analyze_options ao = {.last = use_hierarchy ? TSR_STAGE_HIERARCHY : TSR_STAGE_INSTANCING, .weld = o.weld,
                              .moment_order = order, .instancing = io, .local = lo, .patterns = po, .hierarchy = ho,
                              /* EXT_mesh_gpu_instancing repeats one mesh, not a part's node tree */
                              .mirrors_copy = mirrors_copy, .symmetry_compression_off = !symmetry_compression || gpu_instancing,
                              .on_stage = analyze_stage, .user = &pg};
    tsr_analysis a;
    cli_memory_keep(); /* the tiles' transient arrays (cli_common.c); analyze_stage releases */
    if (tsr_analyze(&soup, &ao, dev, &a, &e)) rc = cli_fail(&e);
    cli_memory_release();
    tiles = a.tiles, m = a.moments, in = a.instancing, ls = a.local, pats = a.patterns, hier = a.hierarchy;
    f.tiles = a.seconds[0], f.moments = a.seconds[1], f.local_symmetries = a.seconds[3], f.patterns = a.seconds[4];
    if (use_hierarchy) f.ls = &ls;
    if (a.has_hierarchy) h = &hier;
    f.mirrors_copy = mirrors_copy, f.mirrors_copied = a.mirrors_copied, f.mirror_twins = a.mirror_twins;
    f.symmetry_compression = symmetry_compression && !gpu_instancing;
    f.symmetry_compression_s = a.seconds[6];
    ho.proper_only = mirrors_copy; /* the fallback's rebuild of the hierarchy below takes proper maps too */
    if (use_hierarchy && ls.n_excluded_classes)
      cli_error("%s: %zu classes (%zu tiles) left out of the scene level: their maps would pass the transformation "
                "space's bound of %zu points; they are instanced as tiles, in no pattern",
                o.input, ls.n_excluded_classes, ls.excluded_tiles, lo.max_points ? lo.max_points : (size_t)1 << 25);
  }
  if (!rc) inject_test_fault(&tiles, &in);
  int surface = in.match == TSR_MATCH_SURFACE;
  double *dev_tile = NULL;
  uint8_t *failed = NULL;
  if (!rc) {
    dev_tile = tsr_alloc_array(in.n_tiles * CHECK_SLOTS + 1, sizeof(double));
    failed = tsr_calloc_array(in.n_tiles + 1, 1);
    f.flat_mask = tsr_calloc_array(in.n_tiles + 1, 1);
    if (!dev_tile || !failed || !f.flat_mask) {
      cli_error("%s: out of memory for the check", o.input);
      rc = CLI_FAIL;
    }
  }
  /* write, check every tile; once more with the failing tiles written flat (see fall_back_flat) */
  for (int round = 0; !rc; ++round) {
    if (h)
      stage(&pg, "hierarchy of %zu nodes, depth %zu, compression 1 : %.3f; writing", h->n_nodes, h->depth, h->compression);
    else
      stage(&pg, "%zu classes, %zu stored meshes; writing", in.n_classes, in.n_meshes);
    double t = tsr_now();
    rc = write_scene_files(tmpdir, &soup, &tiles, &in, h, digits, no_colors, gpu_instancing, dev, &f);
    f.export_s += tsr_now() - t;
    if (rc) break;
    stage(&pg, surface ? "surface check" : "lossless check");
    t = tsr_now();
    rc = measure_tiles(&soup, &tiles, &in, h, &digits, dev, &f, dev_tile, &e);
    if (!rc) judge_tiles(&tiles, &in, h, digits, dev_tile, failed, &f);
    f.check += tsr_now() - t;
    if (rc || !f.n_failed) break;
    size_t dropped = drop_failed_parts(&in, h, failed);
    if (dropped) { /* first the symmetry parts the failing tiles are drawn from, whole again */
      f.symmetry_parts_dropped += dropped;
      stage(&pg, "%zu tiles miss their tolerance; %zu stored meshes written whole instead of as symmetry parts", f.n_failed,
            dropped);
      --round;
      continue;
    }
    if (round == 1) break;
    if (!f.fallback_reason[0])
      snprintf(f.fallback_reason, sizeof f.fallback_reason, "%s %.3g > tile tolerance %.3g at tile %zu in %s",
               surface && !(f.worst_slot & 1) ? "surface distance" : "deviation", f.worst_dev, f.worst_tol, f.worst_tile,
               check_file[f.worst_slot]);
    stage(&pg, "%zu tiles miss their tolerance (%s); writing them flat", f.n_failed, f.fallback_reason);
    rc = fall_back_flat(&soup, &tiles, &m, failed, &in, &pats, &ho, &hier, h != NULL, &f, &e);
  }
  free(dev_tile), free(failed);
  if (!rc) {
    f.check_ok = check_passed(&soup, &in, h, &f);
    char rpath[8300];
    snprintf(rpath, sizeof rpath, "%s/report.json", tmpdir);
    if (!rc && h && write_hierarchy_files(tmpdir, h, &pats, o.input, &e)) rc = cli_fail(&e);
    if (!rc && write_report(rpath, &o, &soup, &tiles, &m, &in, h ? &pats : NULL, h, dev, &f, digits, &e)) rc = cli_fail(&e);
    /* report.html beside report.json: the scene in 3D, charts, tolerances (tessera/report_html.h) */
    if (!rc) {
      char hpath[8300], check[640];
      snprintf(hpath, sizeof hpath, "%s/report.html", tmpdir);
      double bound = f.check_tolerance;
      int at = 0;
      if (surface)
        at = snprintf(check, sizeof check, "surface: max d_A %.3g (X3D), %.3g (GLB); each tile within its own tolerance (largest %.3g)",
                      f.surf[1].max_distance, f.surf[2].max_distance, bound);
      else
        at = snprintf(check, sizeof check, "lossless: max deviation %.3g (X3D), %.3g (GLB); each tile within its own tolerance (largest %.3g)",
                      f.dev_x3d[0], f.dev_glb[0], bound);
      if (f.flat_tiles && at > 0 && (size_t)at < sizeof check)
        snprintf(check + at, sizeof check - (size_t)at, "; %zu tiles written flat (uninstanced): %s", f.flat_tiles,
                 f.fallback_reason);
      const tsr_report_timing timings[] = {
          {"load", f.load}, {"tiles", f.tiles}, {"moments", f.moments}, {"classes", in.time_classes_s},
          {"symmetry groups", in.time_groups_s}, {"isometries", in.time_isometries_s}, {"variants", in.time_variants_s},
          {"local symmetries", f.local_symmetries}, {"patterns", f.patterns}, {"hierarchy", h ? h->time_s : 0.0},
          {"symmetry compression", f.symmetry_compression_s}, {"export", f.export_s}, {surface ? "surface check" : "lossless check", f.check}};
      const tsr_report_compression compression[] = {{"triangles", (double)in.input_triangles, (double)in.stored_triangles},
                                                    {"X3D bytes", (double)f.x3d[1], (double)f.x3d[0]},
                                                    {"GLB bytes", (double)f.glb[1], (double)f.glb[0]},
                                                    {"hierarchy: stored (each node once, meshes shared)", h ? h->cost_flat : 0.0,
                                                     h ? h->stored_cost : 0.0},
                                                    {"hierarchy: thesis C(P) (Fig. 9.10)", h ? h->cost_flat : 0.0,
                                                     h ? h->cost : 0.0}};
      /* the HAG as drawn by Graphviz, inlined (hierarchy.svg was written just above) */
      char *svg_text = NULL;
      if (h) {
        char spath[8300];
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
      }
      const tsr_report_tolerance tolerances[] = {{"ε, relative to each tile's diagonal", in.tolerance},
                                                 {"tolerance floor (absolute)", in.floor},
                                                 {"descriptor class tolerance", in.descriptor.tolerance},
                                                 {"weld tolerance (absolute)", tiles.weld_tolerance},
                                                 {"largest tile check tolerance (absolute)", bound},
                                                 {"moment order 2P", 2.0 * m.P}};
      char *command_line = tsr_report_command_line("tessera analyze", argc, argv);
      tsr_report_html_input report = {
          .title = o.input, .soup = &soup, .tiles = &tiles, .instancing = &in,
          .patterns = h ? &pats : NULL, .hierarchy = h, .hierarchy_svg = svg_text,
          .timings = timings, .n_timings = sizeof timings / sizeof timings[0],
          .compression = compression, .n_compression = sizeof compression / sizeof compression[0] - (h ? 0 : 2),
          .tolerances = tolerances, .n_tolerances = sizeof tolerances / sizeof tolerances[0],
          .command_line = command_line, .check = check};
      if (tsr_write_report_html(hpath, &report, &e)) rc = cli_fail(&e);
      free(command_line);
      free(svg_text);
    }
    /* the check held after the fallback, or this is a bug: then nothing is written rather than
     * a scene that silently differs from the input */
    if (!rc && !f.check_ok) {
      cli_error("%s: %s check failed%s (%s %.3g > tile tolerance %.3g at tile %zu in %s; %zu/%zu of %zu triangles rebuilt%s; "
                "%zu drawn for %zu tiles); no output written",
                o.input, surface ? "surface" : "lossless", f.flat_tiles ? " with the failing tiles written flat" : "",
                surface && !(f.worst_slot & 1) ? "surface distance" : "deviation", f.worst_dev, f.worst_tol, f.worst_tile,
                check_file[f.worst_slot], f.rebuilt_x3d, f.rebuilt_glb, soup.n_triangles, h ? " through the hierarchy" : "",
                h ? f.drawn_tiles : in.n_tiles, in.n_tiles);
      rc = CLI_FAIL;
    }
  }
  {
    static const char *const all[9] = {"report.json", "report.html",    "scene.x3d",     "flat.x3d",     "scene.glb",
                                       "flat.glb",    "hierarchy.json", "hierarchy.dot", "hierarchy.svg"};
    int n_files = h ? 9 : 6;
    for (int i = 0; i < 9; ++i) {
      char from[8300], to[8300];
      snprintf(from, sizeof from, "%s/%s", tmpdir, all[i]);
      snprintf(to, sizeof to, "%s/%s", outdir, all[i]);
      if (!rc && i < n_files && rename(from, to) != 0) {
        cli_error("%s: cannot move into place: %s", to, strerror(errno));
        rc = CLI_FAIL;
      }
      unlink(from); /* on failure: discard what was written */
    }
    rmdir(tmpdir);
  }
  if (!rc && f.flat_tiles) /* said even with --quiet: the output is less compressed than it could be */
    cli_error("%s: %zu of %zu tiles written flat (uninstanced): their instanced copies missed the tile tolerance (%s); "
              "the output is lossless, less compressed",
              o.input, f.flat_tiles, in.n_tiles, f.fallback_reason);
  if (!rc && !tsr_report_html_has_3d()) /* said even with --quiet: a report without its main view */
    cli_error("warning: %s/report.html has no 3D view: this tessera was built with TESSERA_REPORT_3D=OFF "
              "(docs/report.md, Build)",
              outdir);
  free(f.flat_mask);
  if (!rc && !o.quiet) {
    double tc = in.stored_triangles ? (double)in.input_triangles / (double)in.stored_triangles : 0;
    char hier_summary[160] = "";
    if (h)
      snprintf(hier_summary, sizeof hier_summary, "hierarchy of %zu nodes (depth %zu, cost 1 : %.2f), ", h->n_nodes, h->depth,
               h->compression);
    char mirrors[96];
    if (f.mirrors_copy)
      snprintf(mirrors, sizeof mirrors, "0 mirrored: %zu mirrored copies drawn from %zu twins", f.mirrors_copied, f.mirror_twins);
    else
      snprintf(mirrors, sizeof mirrors, "%zu mirrored", in.n_mirrored);
    printf("%s: %zu triangles, %zu tiles, %zu classes, %zu stored meshes (%zu instances, %s), "
           "triangles %.2f:1, X3D %.2f:1, GLB %.2f:1, max %s %.3g, %s%.2f s -> %s/\n",
           o.input, soup.n_triangles, tiles.n_tiles, in.n_classes, in.n_meshes, in.n_tiles - in.n_meshes, mirrors, tc,
           f.x3d[0] ? (double)f.x3d[1] / (double)f.x3d[0] : 0, f.glb[0] ? (double)f.glb[1] / (double)f.glb[0] : 0,
           surface ? "surface distance" : "deviation",
           surface ? fmax(f.surf[1].max_distance, f.surf[2].max_distance) : fmax(f.dev_x3d[0], f.dev_glb[0]), hier_summary,
           tsr_now() - f.total, outdir);
  }
  tsr_hierarchy_free(&hier);
  tsr_patterns_free(&pats);
  tsr_local_symmetries_free(&ls);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
