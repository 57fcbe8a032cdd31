/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera-gen: command-line front end of the shape and scene generator (see tsr_gen.h).
 *
 *   tessera-gen scene OUT.ply [--triangles N] [--shapes K] [--mirrored F] [--remeshed F]
 *                             [--near-miss N] [--seed S] [--obj] [--stl] [--soup] [--quiet]
 *   tessera-gen scene OUT.ply --hierarchy [--levels L] [--rows R] [--cols C] [--chairs K]
 *                             [--mirrored-groups F] [--remeshed F] [--near-miss N] [--triangles N]
 *                             [--top N] [--segments S] [--tolerance T] [--soup] [--shuffle] [--seed S]
 *                             [--obj] [--stl] [--quiet] [--furniture] [--layout facing|pinwheel]
 *                             [--leg-sides N] [--leg-shape tube|prism] [--leg-triangulation chiral|symmetric]
 *                             [--strip-caps] [--box-divisions K] [--no-knob] [--part-gap G]
 *                             [--seat-clearance C] [--object-gap G] [--row-gap G] [--mirrored-last M]
 *                             [--neighbour-distance D] [--digits D] [--indexed]
 *   tessera-gen shape NAME OUT.ply [--n N] [--segments S] [--rings R] [--level L] [--seed S]
 *                             [--remesh K] [--bump F] [--scale F]
 *   tessera-gen assembly NAME OUT.ply
 *   tessera-gen cad OUT.ply [--copies N] [--triangulations T] [--mirrored K] [--seed S] [--obj] [--soup] [--quiet]
 *   tessera-gen catalogue OUTDIR [--digits D] [--seed S] [--near] [--ply]
 *   tessera-gen gltf-instanced OUT.gltf|OUT.glb [--meshes K] [--levels L] [--branching B]
 *                             [--blob-level V] [--offset D] [--scale F] [--spread S] [--matrix-digits D]
 *                             [--seed S] [--quiet]
 *   tessera-gen list
 *
 * Errors are one line on stderr and a non-zero exit status (2 for bad usage, 1 for failures). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <sys/stat.h>

#include "atomic_file.h"
#include "tsr_gen.h"
#include "util.h"

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int usage_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "tessera-gen: ");
  vfprintf(stderr, fmt, ap);
  fprintf(stderr, "\n");
  va_end(ap);
  return 2;
}

static void print_usage(FILE *fp) {
  fprintf(fp,
          "usage:\n"
          "  tessera-gen scene OUT.ply [--triangles N] [--shapes K] [--mirrored F] [--remeshed F]\n"
          "                            [--near-miss N] [--seed S] [--obj] [--stl] [--soup] [--quiet]\n"
          "      defaults: 100000 triangles, 8 shapes, 0.25 mirrored, 0.1 re-meshed, 4 near misses,\n"
          "      seed 1, indexed vertices. Also writes OUT.truth.bin and OUT.truth.json.\n"
          "  tessera-gen scene OUT.ply --hierarchy [--levels L] [--rows R] [--cols C] [--chairs K]\n"
          "                            [--mirrored-groups F] [--remeshed F] [--near-miss N] [--triangles N]\n"
          "                            [--top N] [--segments S] [--tolerance T] [--soup] [--shuffle] [--seed S]\n"
          "      chairs (seat, back, knob, 4 legs) -> tables with K chairs -> R x C groups -> the scene;\n"
          "      defaults: levels 3, 2 x 3, 4 chairs, 0.25 mirrored groups, 0.1 re-meshed tiles, 2 near\n"
          "      misses (a chair moved by 10 x T x its diagonal), 100000 triangles, tolerance 1e-6.\n"
          "      Also writes OUT.hierarchy.json (docs/generator.md), OUT.truth.bin (tile of every\n"
          "      triangle) and OUT.truth.json.\n"
          "      Real-scene parts: [--furniture] [--layout facing|pinwheel] [--leg-sides N] [--leg-shape tube|prism]\n"
          "      [--leg-triangulation chiral|symmetric] [--strip-caps] [--box-divisions K] [--no-knob] [--part-gap G]\n"
          "      [--seat-clearance C] [--object-gap G] [--row-gap G] [--mirrored-last M] [--neighbour-distance D]\n"
          "      [--digits D] [--indexed]; --furniture (the other options change it): 3 rows of 4 pinwheel\n"
          "      table groups, the last row mirrored, 40-gon chiral tube legs, boxes 3 x 3 a face, a soup\n"
          "      with 6 digits: 88464 triangles, 348 tiles (docs/generator.md).\n"
          "  tessera-gen shape NAME OUT.ply [--n N] [--segments S] [--rings R] [--level L] [--seed S]\n"
          "                            [--remesh K] [--bump F] [--scale F]\n"
          "  tessera-gen assembly NAME OUT.ply      (pliers, three_spheres, icosahedral)\n"
          "  tessera-gen cad OUT.ply [--copies N] [--triangulations T] [--mirrored K] [--seed S] [--obj] [--soup] [--quiet]\n"
          "      one chiral CAD-like part, N copies (default 10) with T triangulations (default 6), K mirrored\n"
          "      (default 3). Also writes OUT.truth.bin and OUT.truth.json.\n"
          "  tessera-gen catalogue OUTDIR [--digits D] [--seed S] [--near] [--ply]\n"
          "      the solids catalogue (Platonic, Archimedean, prisms, antiprisms, pyramids,\n"
          "      tubes, geodesic spheres), each moved randomly and written with D significant digits\n"
          "      (default 6, 1..17; seed 1) as OUTDIR/NAME.obj (or .ply, float64 holding the rounded values);\n"
          "      --near: rotated about its centre and kept near the origin instead of translated up to a diagonal\n"
          "  tessera-gen gltf-instanced OUT.gltf|OUT.glb [--meshes K] [--levels L] [--branching B]\n"
          "                            [--blob-level V] [--offset D] [--scale F] [--spread S] [--matrix-digits D]\n"
          "                            [--seed S] [--quiet]\n"
          "      defaults: 3 meshes, 5 levels, branching 2, blob level 2 (320 triangles), offset 200,\n"
          "      scale 10, spread 100, 9 digits (exact float32), seed 1. Also writes OUT.truth.json.\n"
          "  tessera-gen list\n");
}

/* Strict number parsing: the whole argument must be a finite number in [lo, hi]. */
static int parse_double(const char *s, double lo, double hi, double *out) {
  if (!s || !*s) return -1;
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || *end || !isfinite(v) || v < lo || v > hi) return -1;
  *out = v;
  return 0;
}

/* An integer, also accepted in exponent form such as 1e7 or 1.27e7 when that is an integer. */
static int parse_count(const char *s, double lo, double hi, double *out) {
  double v;
  if (parse_double(s, lo, hi, &v) || v != floor(v)) return -1;
  *out = v;
  return 0;
}

static int parse_seed(const char *s, uint64_t *out) {
  if (!s || !*s || *s == '-') return -1;
  char *end;
  errno = 0;
  unsigned long long v = strtoull(s, &end, 0);
  if (errno || *end) return -1;
  *out = (uint64_t)v;
  return 0;
}

static int cmd_list(void) {
  printf("shapes (tessera-gen shape NAME OUT.ply ...):\n");
  for (size_t i = 0; i < tsr_gen_catalog_size(); ++i)
    printf("  %-20s %s\n", tsr_gen_catalog_name(i), tsr_gen_catalog_help(i));
  printf("assemblies (tessera-gen assembly NAME OUT.ply):\n");
  printf("  %-20s head C2 + two mirror-symmetric handles; whole C2 (2)\n", "pliers");
  printf("  %-20s three geodesic spheres at 120 degrees; whole D3h (12)\n", "three_spheres");
  printf("  %-20s twelve C20v cones on the icosahedron's vertices; whole Ih (120)\n", "icosahedral");
  return 0;
}

static int cmd_hierarchy_scene(int argc, char **argv) {
  const char *out = argv[0];
  tsr_gen_hierarchy_options o;
  tsr_gen_hierarchy_options_default(&o);
  unsigned flags = 0;
  int quiet = 0;
  /* the preset first, wherever it stands: the other options then change it */
  for (int i = 1; i < argc; ++i)
    if (!strcmp(argv[i], "--furniture")) tsr_gen_hierarchy_options_furniture(&o), flags |= TSR_GEN_WRITE_OBJ;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--hierarchy") || !strcmp(a, "--furniture")) continue;
    else if (!strcmp(a, "--indexed")) o.soup = 0;
    else if (!strcmp(a, "--no-knob")) o.no_knob = 1;
    else if (!strcmp(a, "--strip-caps")) o.leg_strip_caps = 1;
    else if (!strcmp(a, "--layout")) {
      if (v && !strcmp(v, "facing")) o.layout = TSR_GEN_LAYOUT_FACING;
      else if (v && !strcmp(v, "pinwheel")) o.layout = TSR_GEN_LAYOUT_PINWHEEL;
      else return usage_error("--layout: expected facing or pinwheel, got '%s'", v ? v : "");
      ++i;
    } else if (!strcmp(a, "--leg-shape")) {
      if (v && !strcmp(v, "tube")) o.leg_shape = TSR_GEN_LEG_TUBE;
      else if (v && !strcmp(v, "prism")) o.leg_shape = TSR_GEN_LEG_PRISM;
      else return usage_error("--leg-shape: expected tube or prism, got '%s'", v ? v : "");
      ++i;
    } else if (!strcmp(a, "--leg-triangulation")) {
      if (v && !strcmp(v, "chiral")) o.leg_triangulation = TSR_GEN_TRI_CHIRAL;
      else if (v && !strcmp(v, "symmetric")) o.leg_triangulation = TSR_GEN_TRI_SYMMETRIC;
      else return usage_error("--leg-triangulation: expected chiral or symmetric, got '%s'", v ? v : "");
      ++i;
    } else if (!strcmp(a, "--leg-sides")) {
      if (parse_count(v, 12, 100, &d) || (int)d % 4) return usage_error("--leg-sides: expected a multiple of 4 in [12, 100], got '%s'", v ? v : "");
      o.leg_sides = (int)d, ++i;
    } else if (!strcmp(a, "--box-divisions")) {
      if (parse_count(v, 0, 16, &d)) return usage_error("--box-divisions: expected an integer in [0, 16], got '%s'", v ? v : "");
      o.box_divisions = (int)d, ++i;
    } else if (!strcmp(a, "--part-gap")) {
      if (parse_double(v, 0, 0.05, &d)) return usage_error("--part-gap: expected a distance in [0, 0.05], got '%s'", v ? v : "");
      o.part_gap = d, ++i;
    } else if (!strcmp(a, "--seat-clearance")) {
      if (parse_double(v, 0, 0.5, &d)) return usage_error("--seat-clearance: expected a distance in [0, 0.5], got '%s'", v ? v : "");
      o.seat_clearance = d, ++i;
    } else if (!strcmp(a, "--object-gap")) {
      if (parse_double(v, 0, 10, &d)) return usage_error("--object-gap: expected a distance in [0, 10], got '%s'", v ? v : "");
      o.object_gap = d, ++i;
    } else if (!strcmp(a, "--row-gap")) {
      if (parse_double(v, 0, 100, &d)) return usage_error("--row-gap: expected a distance in [0, 100], got '%s'", v ? v : "");
      o.row_gap = d, ++i;
    } else if (!strcmp(a, "--mirrored-last")) {
      if (parse_count(v, 0, 100000, &d)) return usage_error("--mirrored-last: expected an integer in [0, 100000], got '%s'", v ? v : "");
      o.mirrored_last = (int)d, ++i;
    } else if (!strcmp(a, "--neighbour-distance")) {
      if (parse_double(v, 0, 1, &d)) return usage_error("--neighbour-distance: expected a distance in [0, 1], got '%s'", v ? v : "");
      o.neighbour_distance = d, ++i;
    } else if (!strcmp(a, "--digits")) {
      if (parse_count(v, 3, 17, &d)) return usage_error("--digits: expected an integer in [3, 17], got '%s'", v ? v : "");
      o.digits = (int)d, ++i;
    }
    else if (!strcmp(a, "--obj")) flags |= TSR_GEN_WRITE_OBJ;
    else if (!strcmp(a, "--stl")) flags |= TSR_GEN_WRITE_STL;
    else if (!strcmp(a, "--soup")) o.soup = 1;
    else if (!strcmp(a, "--shuffle")) o.shuffle = 1;
    else if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--levels")) {
      if (parse_count(v, 1, 3, &d)) return usage_error("--levels: expected 1 (chairs), 2 (objects) or 3 (groups), got '%s'", v ? v : "");
      o.levels = (int)d, ++i;
    } else if (!strcmp(a, "--rows")) {
      if (parse_count(v, 1, 64, &d)) return usage_error("--rows: expected an integer in [1, 64], got '%s'", v ? v : "");
      o.rows = (int)d, ++i;
    } else if (!strcmp(a, "--cols")) {
      if (parse_count(v, 1, 64, &d)) return usage_error("--cols: expected an integer in [1, 64], got '%s'", v ? v : "");
      o.cols = (int)d, ++i;
    } else if (!strcmp(a, "--chairs")) {
      if (parse_count(v, 1, 12, &d)) return usage_error("--chairs: expected an integer in [1, 12], got '%s'", v ? v : "");
      o.chairs = (int)d, ++i;
    } else if (!strcmp(a, "--mirrored-groups")) {
      if (parse_double(v, 0, 1, &d)) return usage_error("--mirrored-groups: expected a fraction in [0, 1], got '%s'", v ? v : "");
      o.mirrored_fraction = d, ++i;
    } else if (!strcmp(a, "--remeshed")) {
      if (parse_double(v, 0, 1, &d)) return usage_error("--remeshed: expected a fraction in [0, 1], got '%s'", v ? v : "");
      o.remeshed_fraction = d, ++i;
    } else if (!strcmp(a, "--near-miss")) {
      if (parse_count(v, 0, 1000, &d)) return usage_error("--near-miss: expected an integer in [0, 1000], got '%s'", v ? v : "");
      o.n_near_miss = (int)d, ++i;
    } else if (!strcmp(a, "--triangles")) {
      if (parse_count(v, 1, 7e8, &d)) return usage_error("--triangles: expected an integer in [1, 7e8], got '%s'", v ? v : "");
      o.target_triangles = (size_t)d, ++i;
    } else if (!strcmp(a, "--top")) {
      if (parse_count(v, 2, 100000, &d)) return usage_error("--top: expected an integer in [2, 100000], got '%s'", v ? v : "");
      o.n_top = (size_t)d, ++i;
    } else if (!strcmp(a, "--segments")) {
      if (parse_count(v, 8, 256, &d) || (int)d % 4) return usage_error("--segments: expected a multiple of 4 in [8, 256], got '%s'", v ? v : "");
      o.segments = (int)d, ++i;
    } else if (!strcmp(a, "--tolerance")) {
      if (parse_double(v, 1e-12, 1e-2, &d)) return usage_error("--tolerance: expected a relative tolerance in [1e-12, 1e-2], got '%s'", v ? v : "");
      o.tolerance = d, ++i;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &o.seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
      ++i;
    } else
      return usage_error("scene --hierarchy: unknown option '%s'", a);
  }
  if (o.n_near_miss > 0 && o.levels < 2)
    return usage_error("%s", "scene --hierarchy: near misses move a chair inside an object: they need --levels 2 or 3 (or --near-miss 0)");
  if (o.layout == TSR_GEN_LAYOUT_PINWHEEL && o.chairs != 4)
    return usage_error("scene --hierarchy: --layout pinwheel puts one chair on each side of the table: it needs --chairs 4, got %d", o.chairs);
  if (o.leg_sides && o.layout != TSR_GEN_LAYOUT_PINWHEEL)
    return usage_error("%s", "scene --hierarchy: --leg-sides makes the chair and table legs one shape, which needs --layout pinwheel");
  if (o.leg_strip_caps && (o.leg_shape != TSR_GEN_LEG_PRISM || !o.leg_sides))
    return usage_error("%s", "scene --hierarchy: --strip-caps is for --leg-shape prism with --leg-sides");
  if ((o.layout == TSR_GEN_LAYOUT_PINWHEEL || o.part_gap > 0) && !(o.neighbour_distance > 0))
    return usage_error("%s", "scene --hierarchy: --layout pinwheel and --part-gap need --neighbour-distance D (the contacts are then computed for D)");
  if (o.neighbour_distance > 0 && o.row_gap > 0 && !(o.row_gap > o.neighbour_distance))
    return usage_error("scene --hierarchy: --row-gap %g must exceed --neighbour-distance %g (the rows would join in G_N)", o.row_gap, o.neighbour_distance);
  if (o.mirrored_last > 0 && o.n_top && (size_t)o.mirrored_last >= o.n_top)
    return usage_error("scene --hierarchy: --mirrored-last %d must be below the number of top-level instances (--top %zu)", o.mirrored_last, o.n_top);
  double t0 = tsr_now();
  tsr_gen_hierarchy h;
  int rc = tsr_gen_hierarchy_build(&o, &h);
  if (rc) {
    fprintf(stderr, "tessera-gen: scene --hierarchy: %s\n", tsr_gen_strerror(rc));
    return rc == TSR_GEN_EARG ? 2 : 1;
  }
  double t1 = tsr_now();
  tsr_error err;
  tsr_error_clear(&err);
  /* OUT.obj: the OBJ is the output asked for; the PLY and the truth files take its base name */
  char *ply_path = NULL;
  size_t out_len = strlen(out);
  if (out_len > 4 && !strcasecmp(out + out_len - 4, ".obj")) {
    ply_path = malloc(out_len + 1);
    if (!ply_path) {
      tsr_gen_hierarchy_free(&h);
      fprintf(stderr, "tessera-gen: %s: out of memory\n", out);
      return 1;
    }
    memcpy(ply_path, out, out_len - 4);
    memcpy(ply_path + out_len - 4, ".ply", 5);
    flags |= TSR_GEN_WRITE_OBJ;
  }
  tsr_status st = tsr_gen_hierarchy_write(&h, ply_path ? ply_path : out, flags, &err);
  free(ply_path);
  double t2 = tsr_now();
  if (st) {
    fprintf(stderr, "tessera-gen: %s\n", err.message);
    tsr_gen_hierarchy_free(&h);
    return 1;
  }
  if (!quiet)
    printf("%s: %zu triangles, %zu tiles, %zu units, %zu top-level instances, %zu groups, %zu objects, %zu parts "
           "(%zu mirrored tiles, %zu re-meshed, %zu near misses), %zu closed patterns; build %.2f s, write %.2f s, "
           "peak RSS %.0f MB\n",
           out, h.scene.n_triangles, h.n_tiles, h.n_units, h.n_top, h.n_groups, h.n_objects, h.n_parts,
           h.scene.n_mirrored, h.scene.n_remeshed, h.n_near_miss, h.n_patterns, t1 - t0, t2 - t1,
           (double)tsr_peak_rss() / 1048576.0);
  tsr_gen_hierarchy_free(&h);
  return 0;
}

static int cmd_scene(int argc, char **argv) {
  if (argc < 1) return usage_error("%s", "scene: missing OUT.ply");
  const char *out = argv[0];
  if (out[0] == '-') return usage_error("scene: expected OUT.ply, got option '%s'", out);
  for (int i = 1; i < argc; ++i)
    if (!strcmp(argv[i], "--hierarchy")) return cmd_hierarchy_scene(argc, argv);
  tsr_gen_scene_options o;
  tsr_gen_scene_options_default(&o);
  unsigned flags = 0;
  int quiet = 0;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--obj")) flags |= TSR_GEN_WRITE_OBJ;
    else if (!strcmp(a, "--stl")) flags |= TSR_GEN_WRITE_STL;
    else if (!strcmp(a, "--soup")) o.soup = 1;
    else if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--triangles")) {
      if (parse_count(v, 1, 7e8, &d)) return usage_error("--triangles: expected an integer in [1, 7e8], got '%s'", v ? v : "");
      o.target_triangles = (size_t)d, ++i;
    } else if (!strcmp(a, "--shapes")) {
      if (parse_count(v, 1, 1024, &d)) return usage_error("--shapes: expected an integer in [1, 1024], got '%s'", v ? v : "");
      o.n_shapes = (int)d, ++i;
    } else if (!strcmp(a, "--mirrored")) {
      if (parse_double(v, 0, 1, &d)) return usage_error("--mirrored: expected a fraction in [0, 1], got '%s'", v ? v : "");
      o.mirrored_fraction = d, ++i;
    } else if (!strcmp(a, "--remeshed")) {
      if (parse_double(v, 0, 1, &d)) return usage_error("--remeshed: expected a fraction in [0, 1], got '%s'", v ? v : "");
      o.remeshed_fraction = d, ++i;
    } else if (!strcmp(a, "--near-miss")) {
      if (parse_count(v, 0, 1000000, &d)) return usage_error("--near-miss: expected an integer in [0, 1000000], got '%s'", v ? v : "");
      o.n_near_miss = (int)d, ++i;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &o.seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
      ++i;
    } else
      return usage_error("scene: unknown option '%s'", a);
  }
  double t0 = tsr_now();
  tsr_gen_scene s;
  int rc = tsr_gen_scene_build(&o, &s);
  if (rc) {
    fprintf(stderr, "tessera-gen: scene: %s\n", tsr_gen_strerror(rc));
    return 1;
  }
  double t1 = tsr_now();
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_scene_write(&s, out, flags, &err);
  double t2 = tsr_now();
  if (st) {
    fprintf(stderr, "tessera-gen: %s\n", err.message);
    tsr_gen_scene_free(&s);
    return 1;
  }
  if (!quiet)
    printf("%s: %zu triangles, %zu vertices, %zu copies (%zu mirrored, %zu re-meshed, %zu near misses), "
           "%zu shapes, %zu distinct meshes; build %.2f s, write %.2f s, peak RSS %.0f MB\n",
           out, s.n_triangles, s.n_vertices, s.n_copies, s.n_mirrored, s.n_remeshed, s.n_near_miss, s.n_shapes,
           s.n_distinct_meshes, t1 - t0, t2 - t1, (double)tsr_peak_rss() / 1048576.0);
  tsr_gen_scene_free(&s);
  return 0;
}

static int cmd_shape(int argc, char **argv) {
  if (argc < 2) return usage_error("%s", "shape: expected NAME OUT.ply");
  const char *name = argv[0], *out = argv[1];
  tsr_gen_shape_params p;
  tsr_gen_shape_params_default(&p);
  double remesh = 0, bump = 0, scale = 0, d;
  for (int i = 2; i < argc; i += 2) { /* every shape option takes a value */
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--n")) {
      if (parse_count(v, 2, 9999, &d)) return usage_error("--n: expected an integer in [2, 9999], got '%s'", v ? v : "");
      p.n = (int)d;
    } else if (!strcmp(a, "--segments")) {
      if (parse_count(v, 3, 9999, &d)) return usage_error("--segments: expected an integer in [3, 9999], got '%s'", v ? v : "");
      p.segments = (int)d;
    } else if (!strcmp(a, "--rings")) {
      if (parse_count(v, 3, 9999, &d)) return usage_error("--rings: expected an integer in [3, 9999], got '%s'", v ? v : "");
      p.rings = (int)d;
    } else if (!strcmp(a, "--level")) {
      if (parse_count(v, 0, 8, &d)) return usage_error("--level: expected an integer in [0, 8], got '%s'", v ? v : "");
      p.level = (int)d;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &p.seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
    } else if (!strcmp(a, "--remesh")) {
      if (parse_count(v, 0, 1e8, &remesh)) return usage_error("--remesh: expected a split count in [0, 1e8], got '%s'", v ? v : "");
    } else if (!strcmp(a, "--bump")) {
      if (parse_double(v, 1e-9, 0.1, &bump)) return usage_error("--bump: expected a height fraction in (0, 0.1], got '%s'", v ? v : "");
    } else if (!strcmp(a, "--scale")) {
      if (parse_double(v, 1e-6, 1e6, &scale)) return usage_error("--scale: expected a factor in [1e-6, 1e6], got '%s'", v ? v : "");
    } else
      return usage_error("shape: unknown option '%s'", a);
  }
  tsr_gen_mesh m;
  tsr_gen_shape_info info;
  int known = 0;
  for (size_t i = 0; i < tsr_gen_catalog_size() && !known; ++i) known = !strcmp(tsr_gen_catalog_name(i), name);
  if (!known) return usage_error("shape: unknown shape '%s'; 'tessera-gen list' shows the shapes", name);
  int rc = tsr_gen_shape_by_name(name, &p, &m, &info);
  if (rc == TSR_GEN_EARG)
    return usage_error("shape %s: a parameter is out of range or not one this shape takes; 'tessera-gen list' shows them", name);
  if (rc) {
    fprintf(stderr, "tessera-gen: shape %s: %s\n", name, tsr_gen_strerror(rc));
    return 1;
  }
  char variant[64] = "original";
  if (remesh > 0 || bump > 0 || scale > 0) {
    snprintf(variant, sizeof variant, "%s%s%s", remesh > 0 ? "+remeshed" : "", bump > 0 ? "+bump" : "", scale > 0 ? "+scaled" : "");
    memmove(variant, variant + 1, strlen(variant)); /* drop the leading '+' */
  }
  if (remesh > 0) rc = tsr_gen_remesh(&m, p.seed, (size_t)remesh);
  if (!rc && bump > 0) rc = tsr_gen_bump(&m, p.seed, bump, 0.15);
  if (!rc && scale > 0) rc = tsr_gen_scale(&m, scale);
  if (rc) {
    fprintf(stderr, "tessera-gen: shape %s: %s\n", name, tsr_gen_strerror(rc));
    tsr_gen_mesh_free(&m);
    return 1;
  }
  char comment[160];
  snprintf(comment, sizeof comment, "tessera-gen shape %s (%s) group %s order %d", info.name, variant,
           info.symmetry.name, info.symmetry.order);
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_mesh_write_ply(&m, out, comment, &err);
  if (st) {
    fprintf(stderr, "tessera-gen: %s\n", err.message);
    tsr_gen_mesh_free(&m);
    return 1;
  }
  /* A modified mesh no longer has the base shape's mesh symmetry: say whose group it is. */
  printf("%s: %s (%s), %zu vertices, %zu triangles, %sgroup %s (order %d)", out, info.name, variant, m.n_vertices,
         m.n_triangles, strcmp(variant, "original") ? "base shape's " : "", info.symmetry.name, info.symmetry.order);
  if (info.round_group[0]) printf(", %s beyond facet error %.6g", info.round_group, info.facet_error);
  if (info.asymmetry > 0) printf(", asymmetry %.4g", info.asymmetry);
  printf("\n");
  tsr_gen_mesh_free(&m);
  return 0;
}

static int cmd_assembly(int argc, char **argv) {
  if (argc != 2) return usage_error("%s", "assembly: expected NAME OUT.ply");
  tsr_gen_assembly a;
  int rc = tsr_gen_assembly_by_name(argv[0], &a);
  if (rc == TSR_GEN_EARG) return usage_error("assembly: unknown assembly '%s'; 'tessera-gen list' shows them", argv[0]);
  if (rc) {
    fprintf(stderr, "tessera-gen: assembly %s: %s\n", argv[0], tsr_gen_strerror(rc));
    return 1;
  }
  tsr_gen_mesh all = {0};
  for (size_t i = 0; i < a.n_parts && !rc; ++i) rc = tsr_gen_mesh_append(&all, &a.parts[i]);
  if (rc) {
    fprintf(stderr, "tessera-gen: assembly %s: %s\n", argv[0], tsr_gen_strerror(rc));
    tsr_gen_mesh_free(&all);
    tsr_gen_assembly_free(&a);
    return 1;
  }
  char comment[128];
  snprintf(comment, sizeof comment, "tessera-gen assembly %s: %zu parts, group %s order %d", a.name, a.n_parts,
           a.symmetry.name, a.symmetry.order);
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_mesh_write_ply(&all, argv[1], comment, &err);
  if (st) fprintf(stderr, "tessera-gen: %s\n", err.message);
  else
    printf("%s: %s, %zu parts, %zu triangles, group %s (order %d)\n", argv[1], a.name, a.n_parts, all.n_triangles,
           a.symmetry.name, a.symmetry.order);
  tsr_gen_mesh_free(&all);
  tsr_gen_assembly_free(&a);
  return st ? 1 : 0;
}

static int cmd_cad(int argc, char **argv) {
  if (argc < 1 || argv[0][0] == '-') return usage_error("%s", "cad: expected OUT.ply");
  const char *out = argv[0];
  tsr_gen_cad_options o = {.copies = 10, .triangulations = 6, .mirrored = 3, .seed = 1};
  unsigned flags = 0;
  int quiet = 0;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--obj")) flags |= TSR_GEN_WRITE_OBJ;
    else if (!strcmp(a, "--soup")) o.soup = 1;
    else if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--copies")) {
      if (parse_count(v, 1, 100000, &d)) return usage_error("--copies: expected an integer in [1, 100000], got '%s'", v ? v : "");
      o.copies = (int)d, ++i;
    } else if (!strcmp(a, "--triangulations")) {
      if (parse_count(v, 1, 1000, &d)) return usage_error("--triangulations: expected an integer in [1, 1000], got '%s'", v ? v : "");
      o.triangulations = (int)d, ++i;
    } else if (!strcmp(a, "--mirrored")) {
      if (parse_count(v, 0, 100000, &d)) return usage_error("--mirrored: expected a copy count, got '%s'", v ? v : "");
      o.mirrored = (int)d, ++i;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &o.seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
      ++i;
    } else
      return usage_error("cad: unknown option '%s'", a);
  }
  if (o.mirrored > o.copies) return usage_error("--mirrored: %d copies mirrored out of %d", o.mirrored, o.copies);
  tsr_gen_scene s;
  int rc = tsr_gen_cad_scene_build(&o, &s);
  if (rc) {
    fprintf(stderr, "tessera-gen: cad: %s\n", tsr_gen_strerror(rc));
    return 1;
  }
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_scene_write(&s, out, flags, &err);
  if (st) fprintf(stderr, "tessera-gen: %s\n", err.message);
  else if (!quiet)
    printf("%s: %zu triangles, %zu copies (%zu mirrored) of one part with %zu triangulations\n", out, s.n_triangles,
           s.n_copies, s.n_mirrored, s.n_meshes);
  tsr_gen_scene_free(&s);
  return st ? 1 : 0;
}

/* The solids catalogue as files: every entry moved and rounded exactly as
 * bench_group_catalogue's case with the same seed, digits and motion (tsr_gen_solids_moved), so that
 * `tessera symmetry OUTDIR/NAME.obj` reproduces a case of the benchmark. */
static int cmd_catalogue(int argc, char **argv) {
  if (argc < 1 || argv[0][0] == '-') return usage_error("%s", "catalogue: expected OUTDIR");
  const char *dir = argv[0];
  int digits = 6, ply = 0;
  tsr_gen_motion motion = TSR_GEN_MOTION_FAR;
  uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--digits")) {
      if (parse_count(v, 1, 17, &d)) return usage_error("--digits: expected an integer in [1, 17], got '%s'", v ? v : "");
      digits = (int)d, ++i;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
      ++i;
    } else if (!strcmp(a, "--ply")) {
      ply = 1;
    } else if (!strcmp(a, "--near")) {
      motion = TSR_GEN_MOTION_NEAR;
    } else
      return usage_error("catalogue: unknown option '%s'", a);
  }
  if (mkdir(dir, 0777) && errno != EEXIST) {
    fprintf(stderr, "tessera-gen: %s: cannot create the directory: %s\n", dir, strerror(errno));
    return 1;
  }
  size_t n = tsr_gen_solids_count();
  for (size_t idx = 0; idx < n; ++idx) {
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    double rounding;
    int rc = tsr_gen_solids_moved(idx, digits, seed, motion, &m, &info, &rounding);
    if (rc) {
      fprintf(stderr, "tessera-gen: catalogue entry %zu: %s\n", idx, tsr_gen_strerror(rc));
      return 1;
    }
    char path[4096], comment[200];
    snprintf(path, sizeof path, "%s/%s.%s", dir, info.name, ply ? "ply" : "obj");
    snprintf(comment, sizeof comment, "tessera-gen catalogue %s (%s), %d significant digits, seed %llu%s, rounding %.3g of the diagonal",
             info.name, info.family, digits, (unsigned long long)seed, motion == TSR_GEN_MOTION_NEAR ? " near" : "", rounding);
    tsr_error err;
    tsr_error_clear(&err);
    tsr_status st = TSR_OK;
    if (ply) {
      st = tsr_gen_mesh_write_ply(&m, path, comment, &err);
    } else {
      tsr_atomic_file f;
      st = tsr_atomic_open(&f, path, &err);
      if (!st) {
        fprintf(f.fp, "# %s\n", comment);
        for (size_t v = 0; v < m.n_vertices; ++v)
          fprintf(f.fp, "v %.*g %.*g %.*g\n", digits, m.positions[3 * v], digits, m.positions[3 * v + 1], digits,
                  m.positions[3 * v + 2]);
        for (size_t t = 0; t < m.n_triangles; ++t)
          fprintf(f.fp, "f %u %u %u\n", m.triangles[3 * t] + 1, m.triangles[3 * t + 1] + 1, m.triangles[3 * t + 2] + 1);
        st = tsr_atomic_commit(&f, &err);
      }
    }
    tsr_gen_mesh_free(&m);
    if (st) {
      fprintf(stderr, "tessera-gen: %s\n", err.message);
      return 1;
    }
  }
  printf("%s: %zu catalogue solids, %d significant digits, seed %llu\n", dir, n, digits, (unsigned long long)seed);
  return 0;
}

static int cmd_gltf_instanced(int argc, char **argv) {
  if (argc < 1) return usage_error("%s", "gltf-instanced: missing OUT.gltf or OUT.glb");
  const char *out = argv[0];
  if (out[0] == '-') return usage_error("gltf-instanced: expected OUT.gltf or OUT.glb, got option '%s'", out);
  tsr_gen_gltf_instanced_options o = {.n_meshes = 3, .levels = 5, .branching = 2, .blob_level = 2, .offset = 200, .scale = 10,
                                      .spread = 100, .seed = 1, .matrix_digits = 9};
  int quiet = 0;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--meshes")) {
      if (parse_count(v, 1, 64, &d)) return usage_error("--meshes: expected an integer in [1, 64], got '%s'", v ? v : "");
      o.n_meshes = (int)d, ++i;
    } else if (!strcmp(a, "--levels")) {
      if (parse_count(v, 1, 16, &d)) return usage_error("--levels: expected an integer in [1, 16], got '%s'", v ? v : "");
      o.levels = (int)d, ++i;
    } else if (!strcmp(a, "--branching")) {
      if (parse_count(v, 1, 16, &d)) return usage_error("--branching: expected an integer in [1, 16], got '%s'", v ? v : "");
      o.branching = (int)d, ++i;
    } else if (!strcmp(a, "--blob-level")) {
      if (parse_count(v, 1, 4, &d)) return usage_error("--blob-level: expected an integer in [1, 4], got '%s'", v ? v : "");
      o.blob_level = (int)d, ++i;
    } else if (!strcmp(a, "--matrix-digits")) {
      if (parse_count(v, 3, 9, &d)) return usage_error("--matrix-digits: expected an integer in [3, 9], got '%s'", v ? v : "");
      o.matrix_digits = (int)d, ++i;
    } else if (!strcmp(a, "--offset")) {
      if (parse_double(v, 0, 1e7, &d)) return usage_error("--offset: expected a length in [0, 1e7], got '%s'", v ? v : "");
      o.offset = d, ++i;
    } else if (!strcmp(a, "--scale")) {
      if (parse_double(v, 1e-6, 1e6, &d)) return usage_error("--scale: expected a factor in [1e-6, 1e6], got '%s'", v ? v : "");
      o.scale = d, ++i;
    } else if (!strcmp(a, "--spread")) {
      if (parse_double(v, 0, 1e7, &d)) return usage_error("--spread: expected a length in [0, 1e7], got '%s'", v ? v : "");
      o.spread = d, ++i;
    } else if (!strcmp(a, "--seed")) {
      if (parse_seed(v, &o.seed)) return usage_error("--seed: expected an unsigned 64-bit integer, got '%s'", v ? v : "");
      ++i;
    } else
      return usage_error("gltf-instanced: unknown option '%s'", a);
  }
  tsr_gen_gltf_instanced_truth t;
  tsr_error err;
  tsr_error_clear(&err);
  if (tsr_gen_gltf_instanced_write(&o, out, &t, &err)) {
    fprintf(stderr, "tessera-gen: %s\n", err.message);
    return 1;
  }
  if (!quiet)
    printf("%s: %zu meshes (%zu stored triangles) used by %zu of %zu nodes (%zu flat triangles), max |W^T W - I| %.3g\n", out,
           t.n_meshes, t.stored_triangles, t.n_instances, t.n_nodes, t.flat_triangles, t.max_orthogonality_error);
  return 0;
}

int main(int argc, char **argv) {
  if (argc < 2) return usage_error("%s", "missing command: scene, shape, assembly, catalogue, list or help");
  const char *cmd = argv[1];
  if (!strcmp(cmd, "scene")) return cmd_scene(argc - 2, argv + 2);
  if (!strcmp(cmd, "shape")) return cmd_shape(argc - 2, argv + 2);
  if (!strcmp(cmd, "assembly")) return cmd_assembly(argc - 2, argv + 2);
  if (!strcmp(cmd, "cad")) return cmd_cad(argc - 2, argv + 2);
  if (!strcmp(cmd, "catalogue")) return cmd_catalogue(argc - 2, argv + 2);
  if (!strcmp(cmd, "gltf-instanced")) return cmd_gltf_instanced(argc - 2, argv + 2);
  if (!strcmp(cmd, "list")) return argc == 2 ? cmd_list() : usage_error("%s", "list: takes no arguments");
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    print_usage(stdout);
    return 0;
  }
  return usage_error("unknown command '%s'", cmd);
}
