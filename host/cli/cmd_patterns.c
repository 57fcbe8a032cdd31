/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera patterns IN --json OUT.json [--sigma S] [--method symmetry|agglomerative]
 * [--export-patterns OUT.ply] [--time-limit S] [--closed-only] [--full]` + the options of
 * local-symmetries: the σ-frequent patterns of the scene, their frequencies, closed and maximal
 * flags and the pattern graph (thesis ch. 8, tessera/patterns.h). Layout:
 * docs/schema/patterns.schema.json. The JSON (and the PLY) are written only when everything
 * succeeded, each through a temporary file. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "ply_write.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera patterns IN --json OUT.json [--sigma S] [--method symmetry|agglomerative]\n"
          "                        [--export-patterns OUT.ply] [--time-limit S] [--closed-only] [--full]\n"
          "                        [--neighbour-distance D] [--tolerance T] [--no-reduction]\n"
          "                        [--mapping reference|all-pairs] [options]\n"
          "  Frequent and closed patterns of the scene (thesis 8.1-8.3): connected tile sets occurring at\n"
          "  least S times disjointly, their instances and transforms, and the pattern graph.\n"
          "  --sigma S               frequency threshold, integer >= 2 (default 2)\n"
          "  --method M              symmetry (default: instances grown from the local symmetries) or\n"
          "                          agglomerative (the lattice traversal of 8.2, exact frequencies)\n"
          "  --closed-only           list the closed patterns only\n"
          "  --time-limit S          stop (exit 1, nothing written) after S seconds of pattern search\n"
          "  --export-patterns P.ply the soup with every tile coloured by the largest closed pattern holding it\n"
          "  --full                  also list the supporting tile pairs of the local symmetries (symmetry method)\n"
          "  --neighbour-distance D  tiles closer than D x bounding-box diagonal are neighbours (default 1e-4)\n"
          "  --tolerance T           symmetry tolerance, relative, in (0, 1) (default 1e-6)\n"
          "  --no-reduction          map every pair of congruent tiles (the basic mappings of 8.3.5)\n"
          "  --mapping M             reference (default) or all-pairs: see tessera local-symmetries --help\n"
          "%s",
          cli_common_help);
}

static void colour_of(uint32_t id, uint8_t rgb[3]) {
  double h = fmod(0.1 + 0.6180339887498949 * id, 1.0) * 6.0, s = 0.7, v = 0.95;
  int i = (int)h;
  double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i % 6) {
  case 0: r = v, g = t, b = p; break;
  case 1: r = q, g = v, b = p; break;
  case 2: r = p, g = v, b = t; break;
  case 3: r = p, g = q, b = v; break;
  case 4: r = t, g = p, b = v; break;
  default: r = v, g = p, b = q; break;
  }
  rgb[0] = (uint8_t)lround(255 * r), rgb[1] = (uint8_t)lround(255 * g), rgb[2] = (uint8_t)lround(255 * b);
}

static void write_pattern(tsr_json *j, const tsr_patterns *P, size_t id) {
  const tsr_pattern *p = &P->items[id];
  tsr_json_object(j);
  tsr_json_kint(j, "id", (int64_t)id);
  tsr_json_kint(j, "tiles", (int64_t)p->n_tiles);
  tsr_json_kint(j, "frequency", (int64_t)p->frequency);
  tsr_json_kint(j, "instance_count", (int64_t)p->n_instances);
  tsr_json_kbool(j, "closed", p->closed);
  tsr_json_kbool(j, "maximal", p->maximal);
  tsr_json_kbool(j, "exact_frequency", p->exact_frequency);
  tsr_json_key(j, "includes");
  tsr_json_array(j);
  for (size_t i = 0; i < p->n_includes; ++i) tsr_json_int(j, p->includes[i]);
  tsr_json_array_end(j);
  tsr_json_key(j, "instances");
  tsr_json_array(j);
  for (size_t r = 0; r < p->n_instances; ++r) {
    tsr_json_array(j);
    for (size_t q = 0; q < p->n_tiles; ++q) tsr_json_int(j, p->tiles[r * p->n_tiles + q]);
    tsr_json_array_end(j);
  }
  tsr_json_array_end(j);
  tsr_json_key(j, "transforms");
  tsr_json_array(j);
  for (size_t r = 0; r < p->n_instances; ++r) {
    const double *R = p->rotation[r];
    double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
    tsr_json_object(j);
    tsr_json_kbool(j, "proper", det > 0);
    tsr_json_key(j, "rotation");
    tsr_json_array(j);
    for (int i = 0; i < 3; ++i) tsr_json_vec3(j, R + 3 * i);
    tsr_json_array_end(j);
    tsr_json_kvec3(j, "translation", p->translation[r]);
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
  tsr_json_object_end(j);
}

int cmd_patterns(int argc, char **argv) {
  cli_options o = {0};
  const char *json = NULL, *ply = NULL;
  int full = 0, method = TSR_PATTERNS_SYMMETRY;
  tsr_local_symmetry_options lo = {0};
  tsr_instancing_options io = {0};
  tsr_pattern_options po = {0};
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &o);
    if (r == 0) r = cli_scene_option(argc, argv, &i, &lo, &io);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    char *end = NULL;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return CLI_OK;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      json = argv[++i];
    } else if (!strcmp(a, "--export-patterns") && i + 1 < argc) {
      ply = argv[++i];
    } else if (!strcmp(a, "--full")) {
      full = 1;
    } else if (!strcmp(a, "--closed-only")) {
      po.closed_only = 1;
    } else if (!strcmp(a, "--method") && i + 1 < argc) {
      ++i;
      if (!strcmp(argv[i], "symmetry")) method = TSR_PATTERNS_SYMMETRY;
      else if (!strcmp(argv[i], "agglomerative")) method = TSR_PATTERNS_AGGLOMERATIVE;
      else {
        cli_error("--method expects symmetry or agglomerative, got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (!strcmp(a, "--time-limit") && i + 1 < argc) {
      po.time_limit_s = strtod(argv[++i], &end);
      if (*end || end == argv[i] || !(po.time_limit_s > 0 && po.time_limit_s < 1e9)) {
        cli_error("--time-limit expects a number of seconds > 0, got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (cli_positional("patterns", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  po.sigma = lo.sigma; /* one σ for the edge labels and the patterns */
  if (!o.input || !json) {
    cli_error(!o.input ? "patterns: no input file" : "patterns: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  double t0 = tsr_now(), load_s = 0, tiles_s = 0, moments_s = 0, inst_s = 0;
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_moments m = {0};
  tsr_instancing in = {0};
  tsr_local_symmetries ls = {0};
  tsr_patterns pats = {0};
  tsr_neighbour_graph g = {0};
  double graph_s = 0, patterns_s = 0;
  tsr_device *dev = NULL;
  tsr_error e;
  int rc = cli_open_device(&o, &dev);
  if (!rc) {
    double stage_s[4] = {0, 0, 0, 0};
    rc = cli_object_level(&o, dev, &io, &soup, &tiles, &m, &in, stage_s);
    load_s = stage_s[0], tiles_s = stage_s[1], moments_s = stage_s[2], inst_s = stage_s[3];
  }
  lo.threads = o.device.threads;
  if (!rc && method == TSR_PATTERNS_SYMMETRY) {
    if (tsr_local_symmetries_compute(&soup, &tiles, &in, &lo, dev, &ls, &e)) rc = cli_fail(&e);
    double t = tsr_now();
    if (!rc && tsr_patterns_symmetry(&tiles, &in, &ls, &po, &pats, &e)) rc = cli_fail(&e);
    patterns_s = tsr_now() - t;
  } else if (!rc) {
    double t = tsr_now();
    double delta = (lo.neighbour_distance > 0 ? lo.neighbour_distance : 1e-4) * tiles.diagonal;
    if (tsr_neighbour_graph_build(&soup, &tiles, NULL, delta, o.device.threads, &g, &e)) rc = cli_fail(&e);
    graph_s = tsr_now() - t;
    t = tsr_now();
    if (!rc && tsr_patterns_agglomerative(&tiles, &in, &g, &po, &pats, &e)) {
      fprintf(stderr, "tessera: %s: %s\n", o.input, e.message);
      rc = CLI_FAIL;
    }
    patterns_s = tsr_now() - t;
  }
  if (!rc) {
    tsr_atomic_file f;
    if (tsr_atomic_open(&f, json, &e)) {
      rc = cli_fail(&e);
    } else {
      tsr_json j;
      cli_json_begin(&j, f.fp, 3, "tessera.patterns");
      tsr_json_kstring(&j, "input", o.input);
      tsr_json_kint(&j, "triangles", (int64_t)soup.n_triangles);
      tsr_json_kint(&j, "tiles", (int64_t)tiles.n_tiles);
      tsr_json_kint(&j, "classes", (int64_t)in.n_classes);
      tsr_json_knumber(&j, "tolerance", in.tolerance);
      tsr_json_kint(&j, "sigma", pats.sigma);
      tsr_json_kstring(&j, "method", method == TSR_PATTERNS_SYMMETRY ? "symmetry" : "agglomerative");
      tsr_json_kbool(&j, "closed_only", po.closed_only);
      tsr_json_kstring(&j, "device", tsr_device_description(dev));
      tsr_json_key(&j, "counts"); /* Fig. 8.23 */
      tsr_json_object(&j);
      tsr_json_kint(&j, "frequent", (int64_t)pats.n_frequent);
      tsr_json_kint(&j, "closed", (int64_t)pats.n_closed);
      tsr_json_kint(&j, "maximal", (int64_t)pats.n_maximal);
      tsr_json_kint(&j, "listed", (int64_t)pats.n);
      tsr_json_kint(&j, "inexact_frequencies", (int64_t)pats.n_inexact);
      tsr_json_kint(&j, "candidates", (int64_t)pats.n_candidates);
      tsr_json_kint(&j, "local_symmetries", (int64_t)ls.n);
      tsr_json_kint(&j, "graph_edges", (int64_t)(method == TSR_PATTERNS_SYMMETRY ? ls.graph.n_edges : g.n_edges));
      tsr_json_object_end(&j);
      tsr_json_key(&j, "root"); /* the whole scene, frequency 1, above every pattern */
      tsr_json_object(&j);
      tsr_json_kint(&j, "tiles", (int64_t)tiles.n_tiles);
      tsr_json_kint(&j, "frequency", 1);
      tsr_json_key(&j, "includes");
      tsr_json_array(&j);
      {
        uint8_t *under = calloc(pats.n + 1, 1);
        for (size_t p = 0; under && p < pats.n; ++p)
          for (size_t q = 0; q < pats.items[p].n_includes; ++q) under[pats.items[p].includes[q]] = 1;
        for (size_t p = 0; under && p < pats.n; ++p)
          if (!under[p]) tsr_json_int(&j, (int64_t)p);
        free(under);
      }
      tsr_json_array_end(&j);
      tsr_json_object_end(&j);
      tsr_json_key(&j, "patterns");
      tsr_json_array(&j);
      for (size_t p = 0; p < pats.n; ++p) write_pattern(&j, &pats, p);
      tsr_json_array_end(&j);
      if (full && method == TSR_PATTERNS_SYMMETRY) {
        tsr_json_key(&j, "local_symmetries");
        tsr_json_array(&j);
        for (size_t k = 0; k < ls.n; ++k) {
          tsr_json_array(&j);
          for (size_t q = 0; q < ls.items[k].n_pairs; ++q) {
            tsr_json_array(&j);
            tsr_json_int(&j, ls.items[k].pairs[q][0]);
            tsr_json_int(&j, ls.items[k].pairs[q][1]);
            tsr_json_array_end(&j);
          }
          tsr_json_array_end(&j);
        }
        tsr_json_array_end(&j);
      }
      tsr_json_key(&j, "timing_s");
      tsr_json_object(&j);
      tsr_json_knumber(&j, "load", load_s);
      tsr_json_knumber(&j, "tiles", tiles_s);
      tsr_json_knumber(&j, "moments", moments_s);
      tsr_json_knumber(&j, "instancing", inst_s);
      tsr_json_knumber(&j, "graph", method == TSR_PATTERNS_SYMMETRY ? ls.time_graph_s : graph_s);
      tsr_json_knumber(&j, "local_symmetries",
                       ls.time_labels_s + ls.time_points_s + ls.time_meanshift_s + ls.time_merge_s + ls.time_join_s);
      tsr_json_knumber(&j, "instances", pats.time_instances_s);
      tsr_json_knumber(&j, "frequency", pats.time_frequency_s);
      tsr_json_knumber(&j, "pattern_graph", pats.time_graph_s);
      tsr_json_knumber(&j, "patterns", patterns_s);
      tsr_json_knumber(&j, "total", tsr_now() - t0);
      tsr_json_object_end(&j);
      tsr_json_object_end(&j);
      if (ply) { /* the PLY first: the JSON is committed only when it is written */
        uint8_t *rgb = tsr_alloc_array(3 * soup.n_triangles + 1, 1);
        uint32_t *best = tsr_alloc_array(tiles.n_tiles + 1, sizeof *best);
        if (!rgb || !best) {
          cli_error("%s: out of memory", ply);
          rc = CLI_FAIL;
        } else {
          for (size_t x = 0; x < tiles.n_tiles; ++x) best[x] = UINT32_MAX;
          for (size_t p = 0; p < pats.n; ++p) { /* listed by size: the last closed one holding a tile wins */
            const tsr_pattern *P = &pats.items[p];
            if (!P->closed) continue;
            for (size_t q = 0; q < P->n_instances * P->n_tiles; ++q) best[P->tiles[q]] = (uint32_t)p;
          }
          for (size_t t = 0; t < soup.n_triangles; ++t) {
            uint32_t b = best[tiles.tile_of_triangle[t]];
            if (b == UINT32_MAX) rgb[3 * t] = rgb[3 * t + 1] = rgb[3 * t + 2] = 160;
            else colour_of(b, rgb + 3 * t);
          }
          tsr_ply_mesh pm = {soup.n_vertices, soup.positions, soup.n_triangles, soup.triangles, rgb, 1,
                             "tessera patterns: one colour per largest closed pattern, grey outside every pattern"};
          if (tsr_write_ply(ply, &pm, &e)) rc = cli_fail(&e);
        }
        free(rgb);
        free(best);
      }
      if (rc) tsr_atomic_abort(&f);
      else if (tsr_atomic_commit(&f, &e)) rc = cli_fail(&e);
    }
    if (!rc && !o.quiet)
      printf("%s: %zu tiles, %zu frequent patterns, %zu closed (sigma %d, %s), %.3f s\n", o.input, tiles.n_tiles,
             pats.n_frequent, pats.n_closed, pats.sigma, method == TSR_PATTERNS_SYMMETRY ? "symmetry" : "agglomerative",
             tsr_now() - t0);
  }
  tsr_patterns_free(&pats);
  tsr_neighbour_graph_free(&g);
  tsr_local_symmetries_free(&ls);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
