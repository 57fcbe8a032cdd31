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

int cmd_symmetry(int argc, char **argv) {
  cli_options o = {0};
  const char *json = NULL;
  int per_tile = 0, constructive = 0;
  tsr_symmetry_options so = {0};
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &o);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return CLI_OK;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      json = argv[++i];
    } else if (!strcmp(a, "--per-tile")) {
      per_tile = 1;
    } else if (!strcmp(a, "--constructive")) {
      constructive = 1;
    } else if (!strcmp(a, "--tolerance") && i + 1 < argc) {
      char *end;
      so.tolerance = strtod(argv[++i], &end);
      if (*end || !(so.tolerance > 0 && so.tolerance < 1)) {
        cli_error("--tolerance expects a number in (0, 1), got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (!strcmp(a, "--order") && i + 1 < argc) {
      if (cli_moment_order(argv[++i], &so.max_order)) return CLI_USAGE;
    } else if (cli_positional("symmetry", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!o.input || !json) {
    cli_error(!o.input ? "symmetry: no input file" : "symmetry: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  double t0 = tsr_now(), load_s = 0;
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_moments m = {0};
  tsr_symmetry whole = {0}, *per = NULL;
  tsr_device *dev = NULL;
  tsr_error e;
  int rc = cli_open_device(&o, &dev);
  if (!rc) rc = cli_load(&o, &soup, &load_s);
  cli_memory_keep();
  if (!rc && tsr_tiles_build(&soup, &o.weld, &tiles, &e)) rc = cli_fail(&e);
  cli_memory_release();
  tsr_instancing in = {0};
  tsr_constructive_stats cs = {0};
  double t_tiles = 0, t_moments = 0;
  if (!rc && constructive) {
    /* tiles, their moments, classes, groups and maps (thesis 4.5.1-4.5.2), then the mappings */
    double t = tsr_now();
    if (tsr_tiles_measure(&soup, &tiles, dev, &e)) rc = cli_fail(&e);
    t_tiles = tsr_now() - t;
    tsr_moments_options mo = {.max_order = so.max_order ? so.max_order : 8};
    t = tsr_now();
    if (!rc && tsr_moments_of_tiles(&soup, &tiles, &mo, dev, &m, &e)) rc = cli_fail(&e);
    t_moments = tsr_now() - t;
    tsr_instancing_options io = {.tolerance = so.tolerance};
    tsr_instancing_tolerances(&soup, &io);
    if (!rc && tsr_instancing_compute(&soup, &tiles, &m, &io, dev, &in, &e)) rc = cli_fail(&e);
    tsr_constructive_options co = {.tolerance = so.tolerance};
    if (!rc && tsr_constructive_symmetry(&tiles, &in, NULL, 0, &co, &whole, &cs, &e)) rc = cli_fail(&e);
    if (!rc && per_tile) {
      per = calloc(tiles.n_tiles + 1, sizeof *per);
      if (!per) rc = CLI_FAIL, cli_error("out of memory");
      for (size_t k = 0; !rc && k < tiles.n_tiles; ++k)
        if (tsr_instancing_tile_group(&in, k, &per[k], &e)) rc = cli_fail(&e);
    }
  } else if (!rc && tsr_symmetry_detect(&soup, NULL, 0, tiles.degenerate, NULL, 0, &so, dev, &whole, &e)) {
    rc = cli_fail(&e);
  }
  if (!rc && per_tile && !constructive) {
    tsr_moments_options mo = {.max_order = so.max_order ? so.max_order : 10};
    per = calloc(tiles.n_tiles + 1, sizeof *per);
    if (!per) rc = CLI_FAIL, cli_error("out of memory");
    if (!rc && tsr_moments_of_tiles(&soup, &tiles, &mo, dev, &m, &e)) rc = cli_fail(&e);
    if (!rc && tsr_symmetry_of_tiles(&soup, &tiles, &m, &so, dev, per, &e)) rc = cli_fail(&e), free(per), per = NULL;
  }
  if (!rc) {
    tsr_atomic_file f;
    if (tsr_atomic_open(&f, json, &e)) {
      rc = cli_fail(&e);
    } else {
      tsr_json j;
      cli_json_begin(&j, f.fp, 3, "tessera.symmetry");
      tsr_json_kstring(&j, "input", o.input);
      tsr_json_kint(&j, "triangles", (int64_t)soup.n_triangles);
      tsr_json_knumber(&j, "tolerance", so.tolerance > 0 ? so.tolerance : 1e-6);
      tsr_json_kstring(&j, "device", tsr_device_description(dev));
      tsr_json_knumber(&j, "load_s", load_s);
      tsr_json_kstring(&j, "method", constructive ? "constructive" : "single-shape");
      if (constructive) { /* thesis Table 4.14: where the time goes */
        tsr_json_key(&j, "constructive");
        tsr_json_object(&j);
        tsr_json_kint(&j, "tiles", (int64_t)cs.n_tiles);
        tsr_json_kint(&j, "classes", (int64_t)in.n_classes);
        tsr_json_kstring(&j, "search", cs.method);
        tsr_json_kint(&j, "candidates", (int64_t)cs.n_candidates);
        tsr_json_kint(&j, "tile_tests", (int64_t)cs.n_tile_tests);
        tsr_json_key(&j, "timing_s");
        tsr_json_object(&j);
        tsr_json_knumber(&j, "tiles", t_tiles);
        tsr_json_knumber(&j, "moments", t_moments);
        tsr_json_knumber(&j, "tile_groups", in.time_groups_s);
        tsr_json_knumber(&j, "congruency", in.time_classes_s + in.time_isometries_s + in.time_variants_s);
        tsr_json_knumber(&j, "mappings", cs.time_s);
        tsr_json_object_end(&j);
        tsr_json_object_end(&j);
      }
      tsr_json_key(&j, "whole");
      cli_write_symmetry(&j, &whole);
      if (per) {
        tsr_json_key(&j, "tiles");
        tsr_json_array(&j);
        for (size_t k = 0; k < tiles.n_tiles; ++k) cli_write_symmetry(&j, &per[k]);
        tsr_json_array_end(&j);
      }
      tsr_json_knumber(&j, "total_s", tsr_now() - t0);
      tsr_json_object_end(&j);
      if (tsr_atomic_commit(&f, &e)) rc = cli_fail(&e);
    }
    if (!rc && !o.quiet) {
      printf("%s: group %s", o.input, whole.group);
      if (whole.order) printf(" (order %d)", whole.order);
      printf(", %zu elements, tolerance %.3g, %.3f s\n", whole.n_elements, whole.tolerance, tsr_now() - t0);
    }
  }
  if (per)
    for (size_t k = 0; k < tiles.n_tiles; ++k) tsr_symmetry_free(&per[k]);
  free(per);
  tsr_symmetry_free(&whole);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
