/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera symmetry IN --json OUT.json [--per-tile] [--tolerance T] [--order 2P]`: the complete
 * symmetry group of the whole input taken as one shape, and with --per-tile of every tile
 * (thesis §4.4). Layout: docs/schema/symmetry.schema.json. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "tessera/constructive.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/symmetry.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera symmetry IN --json OUT.json [--per-tile] [--tolerance T] [--order 2P] [options]\n"
          "  The complete symmetry group (mirrors, k-fold rotations, rotoreflections, inversion, revolution,\n"
          "  spherical) of the whole input about its centroid, and with --per-tile of every tile.\n"
          "  --tolerance T  accept an isometry when d_A <= T x bounding-box diagonal (default 1e-6, exact CAD;\n"
          "                 scans want ~1e-2)\n"
          "  --order 2P     highest moment order for the axes, even, 2..10 (default 10; 8 with --constructive)\n"
          "  --constructive the group of the whole from the groups, classes and positions of its tiles\n"
          "                 (thesis 4.5.3) instead of the single-shape algorithm on the whole\n"
          "%s",
          cli_common_help);
}

static const char *kind_name(tsr_sym_kind k) {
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

void cli_write_symmetry(tsr_json *j, const tsr_symmetry *s);
void cli_write_symmetry(tsr_json *j, const tsr_symmetry *s) {
  tsr_json_object(j);
  tsr_json_kstring(j, "group", s->group);
  tsr_json_kint(j, "order", s->order);
  tsr_json_kstring(j, "continuous", s->continuous == 2 ? "spherical" : (s->continuous == 1 ? "axial" : "no"));
  tsr_json_kbool(j, "closed", s->closed);
  tsr_json_kbool(j, "complete", s->complete);
  tsr_json_kint(j, "dropped", (int64_t)s->n_dropped);
  tsr_json_kvec3(j, "centroid", s->centroid);
  tsr_json_knumber(j, "diagonal", s->diagonal);
  tsr_json_knumber(j, "tolerance", s->tolerance);
  tsr_json_kvec3(j, "principal_axis", s->principal_axis);
  tsr_json_key(j, "frame");
  tsr_json_array(j);
  for (int r = 0; r < 3; ++r) tsr_json_vec3(j, s->frame + 3 * r);
  tsr_json_array_end(j);
  tsr_json_key(j, "elements");
  tsr_json_array(j);
  for (size_t i = 0; i < s->n_elements; ++i) {
    const tsr_sym_element *e = &s->elements[i];
    tsr_json_object(j);
    tsr_json_kstring(j, "kind", kind_name(e->kind));
    if (e->kind != TSR_SYM_IDENTITY && e->kind != TSR_SYM_INVERSION && e->kind != TSR_SYM_ALL_ROTATIONS)
      tsr_json_kvec3(j, "axis", e->axis);
    if (e->kind == TSR_SYM_ROTATION || e->kind == TSR_SYM_ROTOREFLECTION) {
      tsr_json_knumber(j, "angle", e->angle);
      tsr_json_knumber(j, "angle_deg", e->angle * 180 / M_PI);
      tsr_json_kint(j, "fold", e->fold);
      tsr_json_kint(j, "power", e->power);
    }
    if (e->kind <= TSR_SYM_ROTOREFLECTION) {
      tsr_json_key(j, "matrix");
      tsr_json_array(j);
      for (int r = 0; r < 3; ++r) tsr_json_vec3(j, e->matrix + 3 * r);
      tsr_json_array_end(j);
      tsr_json_knumber(j, "d_A", e->distance);
    }
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
  tsr_json_kint(j, "candidates_tested", (int64_t)s->n_candidates);
  tsr_json_kint(j, "vertices", (int64_t)s->n_vertices);
  tsr_json_key(j, "orders_used");
  tsr_json_array(j);
  for (int p = 1; p <= 5; ++p)
    if (s->orders_used & (1 << p)) tsr_json_int(j, 2 * p);
  tsr_json_array_end(j);
  tsr_json_key(j, "timing_s");
  tsr_json_object(j);
  tsr_json_knumber(j, "moments", s->time_moments_s);
  tsr_json_knumber(j, "axes", s->time_axes_s);
  tsr_json_knumber(j, "parameters", s->time_parameters_s);
  tsr_json_knumber(j, "verification", s->time_verification_s);
  tsr_json_knumber(j, "group", s->time_group_s);
  tsr_json_object_end(j);
  tsr_json_object_end(j);
}

/* The command line of symmetry. */
typedef struct symmetry_args {
  cli_options o;
  const char *json;
  int per_tile, constructive;
  tsr_symmetry_options so;
} symmetry_args;

/* The arguments: CLI_OK to run, CLI_USAGE after printing the error, -1 after the help. */
static int parse_args(int argc, char **argv, symmetry_args *s) {
  memset(s, 0, sizeof *s);
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &s->o);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return -1;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      s->json = argv[++i];
    } else if (!strcmp(a, "--per-tile")) {
      s->per_tile = 1;
    } else if (!strcmp(a, "--constructive")) {
      s->constructive = 1;
    } else if (!strcmp(a, "--tolerance") && i + 1 < argc) {
      char *end;
      s->so.tolerance = strtod(argv[++i], &end);
      if (*end || !(s->so.tolerance > 0 && s->so.tolerance < 1)) {
        cli_error("--tolerance expects a number in (0, 1), got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (!strcmp(a, "--order") && i + 1 < argc) {
      if (cli_moment_order(argv[++i], &s->so.max_order)) return CLI_USAGE;
    } else if (cli_positional("symmetry", a, &s->o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!s->o.input || !s->json) {
    cli_error(!s->o.input ? "symmetry: no input file" : "symmetry: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* What the command computed. */
typedef struct symmetry_run {
  tsr_soup soup;
  tsr_analysis a; /* tiles; with --per-tile or --constructive their moments; with --constructive the instancing */
  tsr_symmetry whole, *per; /* per: one per tile with --per-tile, else NULL */
  tsr_constructive_stats cs;
  double load_s;
} symmetry_run;

/* The chain the method stands on (tessera/analyze.h): the tiles for the single-shape algorithm
 * on the whole, their moments up to order 10 for it per tile; tiles, moments up to order 8,
 * classes, groups and maps for the constructive one (thesis 4.5.1-4.5.2). */
static int run_chain(const symmetry_args *s, tsr_device *dev, symmetry_run *r) {
  tsr_analyze_options ao = {.instancing = {.tolerance = s->so.tolerance}, .symmetry_compression_off = 1};
  if (s->constructive)
    ao.last = TSR_STAGE_INSTANCING, ao.moment_order = s->so.max_order ? s->so.max_order : 8;
  else
    ao.last = s->per_tile ? TSR_STAGE_MOMENTS : TSR_STAGE_TILES, ao.moment_order = s->so.max_order ? s->so.max_order : 10;
  return cli_analysis(&s->o, dev, &ao, &r->soup, &r->a, &r->load_s);
}

/* The groups: of the whole, and with --per-tile of every tile. */
static int run_groups(const symmetry_args *s, tsr_device *dev, symmetry_run *r) {
  tsr_error e;
  const tsr_tiles *tiles = &r->a.tiles;
  if (s->constructive) { /* the mappings (thesis 4.5.3) */
    tsr_constructive_options co = {.tolerance = s->so.tolerance};
    if (tsr_constructive_symmetry(tiles, &r->a.instancing, NULL, 0, &co, &r->whole, &r->cs, &e)) return cli_fail(&e);
  } else if (tsr_symmetry_detect(&r->soup, NULL, 0, tiles->degenerate, NULL, 0, &s->so, dev, &r->whole, &e)) {
    return cli_fail(&e);
  }
  if (!s->per_tile) return CLI_OK;
  r->per = calloc(tiles->n_tiles + 1, sizeof *r->per);
  if (!r->per) return cli_error("out of memory"), CLI_FAIL;
  if (s->constructive) {
    for (size_t k = 0; k < tiles->n_tiles; ++k)
      if (tsr_instancing_tile_group(&r->a.instancing, k, &r->per[k], &e)) return cli_fail(&e);
  } else if (tsr_symmetry_of_tiles(&r->soup, tiles, &r->a.moments, &s->so, dev, r->per, &e)) {
    free(r->per), r->per = NULL;
    return cli_fail(&e);
  }
  return CLI_OK;
}

/* The JSON (docs/schema/symmetry.schema.json), through a temporary file. */
static int write_json(const symmetry_args *s, const tsr_device *dev, const symmetry_run *r, double t0) {
  tsr_error e;
  tsr_atomic_file f;
  if (tsr_atomic_open(&f, s->json, &e)) return cli_fail(&e);
  const tsr_instancing *in = &r->a.instancing;
  tsr_json j;
  cli_json_begin(&j, f.fp, 3, "tessera.symmetry");
  tsr_json_kstring(&j, "input", s->o.input);
  tsr_json_kint(&j, "triangles", (int64_t)r->soup.n_triangles);
  tsr_json_knumber(&j, "tolerance", s->so.tolerance > 0 ? s->so.tolerance : 1e-6);
  tsr_json_kstring(&j, "device", tsr_device_description(dev));
  tsr_json_knumber(&j, "load_s", r->load_s);
  tsr_json_kstring(&j, "method", s->constructive ? "constructive" : "single-shape");
  if (s->constructive) { /* thesis Table 4.14: where the time goes */
    tsr_json_key(&j, "constructive");
    tsr_json_object(&j);
    tsr_json_kint(&j, "tiles", (int64_t)r->cs.n_tiles);
    tsr_json_kint(&j, "classes", (int64_t)in->n_classes);
    tsr_json_kstring(&j, "search", r->cs.method);
    tsr_json_kint(&j, "candidates", (int64_t)r->cs.n_candidates);
    tsr_json_kint(&j, "tile_tests", (int64_t)r->cs.n_tile_tests);
    tsr_json_key(&j, "timing_s");
    tsr_json_object(&j);
    tsr_json_knumber(&j, "tiles", r->a.tiles.time_measure_s);
    tsr_json_knumber(&j, "moments", r->a.seconds[1]);
    tsr_json_knumber(&j, "tile_groups", in->time_groups_s);
    tsr_json_knumber(&j, "congruency", in->time_classes_s + in->time_isometries_s + in->time_variants_s);
    tsr_json_knumber(&j, "mappings", r->cs.time_s);
    tsr_json_object_end(&j);
    tsr_json_object_end(&j);
  }
  tsr_json_key(&j, "whole");
  cli_write_symmetry(&j, &r->whole);
  if (r->per) {
    tsr_json_key(&j, "tiles");
    tsr_json_array(&j);
    for (size_t k = 0; k < r->a.tiles.n_tiles; ++k) cli_write_symmetry(&j, &r->per[k]);
    tsr_json_array_end(&j);
  }
  tsr_json_knumber(&j, "total_s", tsr_now() - t0);
  tsr_json_object_end(&j);
  return tsr_atomic_commit(&f, &e) ? cli_fail(&e) : CLI_OK;
}

int cmd_symmetry(int argc, char **argv) {
  symmetry_args s;
  int rc = parse_args(argc, argv, &s);
  if (rc) return rc < 0 ? CLI_OK : rc;
  double t0 = tsr_now();
  symmetry_run r;
  memset(&r, 0, sizeof r);
  tsr_device *dev = NULL;
  rc = cli_open_device(&s.o, &dev);
  if (!rc) rc = run_chain(&s, dev, &r);
  if (!rc) rc = run_groups(&s, dev, &r);
  if (!rc) rc = write_json(&s, dev, &r, t0);
  if (!rc && !s.o.quiet) {
    printf("%s: group %s", s.o.input, r.whole.group);
    if (r.whole.order) printf(" (order %d)", r.whole.order);
    printf(", %zu elements, tolerance %.3g, %.3f s\n", r.whole.n_elements, r.whole.tolerance, tsr_now() - t0);
  }
  if (r.per)
    for (size_t k = 0; k < r.a.tiles.n_tiles; ++k) tsr_symmetry_free(&r.per[k]);
  free(r.per);
  tsr_symmetry_free(&r.whole);
  tsr_analysis_free(&r.a);
  tsr_soup_free(&r.soup);
  tsr_device_close(dev);
  return rc;
}
