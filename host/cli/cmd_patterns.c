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

/* The command line of patterns. */
typedef struct patterns_args {
  cli_options o;
  const char *json, *ply;
  int full, method;
  tsr_local_symmetry_options lo;
  tsr_instancing_options io;
  tsr_pattern_options po;
} patterns_args;

/* 1. The arguments: CLI_OK to run, CLI_USAGE after printing the error, -1 after the help. */
static int parse_args(int argc, char **argv, patterns_args *p) {
  memset(p, 0, sizeof *p);
  p->method = TSR_PATTERNS_SYMMETRY;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &p->o);
    if (r == 0) r = cli_scene_option(argc, argv, &i, &p->lo, &p->io);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    char *end = NULL;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return -1;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      p->json = argv[++i];
    } else if (!strcmp(a, "--export-patterns") && i + 1 < argc) {
      p->ply = argv[++i];
    } else if (!strcmp(a, "--full")) {
      p->full = 1;
    } else if (!strcmp(a, "--closed-only")) {
      p->po.closed_only = 1;
    } else if (!strcmp(a, "--method") && i + 1 < argc) {
      ++i;
      if (!strcmp(argv[i], "symmetry")) p->method = TSR_PATTERNS_SYMMETRY;
      else if (!strcmp(argv[i], "agglomerative")) p->method = TSR_PATTERNS_AGGLOMERATIVE;
      else {
        cli_error("--method expects symmetry or agglomerative, got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (!strcmp(a, "--time-limit") && i + 1 < argc) {
      p->po.time_limit_s = strtod(argv[++i], &end);
      if (*end || end == argv[i] || !(p->po.time_limit_s > 0 && p->po.time_limit_s < 1e9)) {
        cli_error("--time-limit expects a number of seconds > 0, got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (cli_positional("patterns", a, &p->o, usage)) {
      return CLI_USAGE;
    }
  }
  p->po.sigma = p->lo.sigma; /* one σ for the edge labels and the patterns */
  if (!p->o.input || !p->json) {
    cli_error(!p->o.input ? "patterns: no input file" : "patterns: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* What the command computed. */
typedef struct patterns_run {
  tsr_soup soup;
  tsr_analysis a;        /* through the patterns (symmetry method) or the instancing; a.patterns by either method */
  tsr_neighbour_graph g; /* the agglomerative method's */
  double load_s, graph_s, patterns_s;
} patterns_run;

/* 2. The chain: through the local symmetries and the patterns grown from them (symmetry), or
 * through the instancing, then the neighbourhood graph and the lattice traversal (agglomerative). */
static int run_patterns(const patterns_args *p, tsr_device *dev, patterns_run *r) {
  int symmetry = p->method == TSR_PATTERNS_SYMMETRY;
  tsr_analyze_options ao = cli_scene_chain(&p->o, symmetry ? TSR_STAGE_PATTERNS : TSR_STAGE_INSTANCING, &p->io, &p->lo);
  ao.patterns = p->po;
  int rc = cli_analysis(&p->o, dev, &ao, &r->soup, &r->a, &r->load_s);
  if (rc || symmetry) {
    r->patterns_s = r->a.seconds[4];
    return rc;
  }
  tsr_error e;
  const tsr_tiles *tiles = &r->a.tiles;
  double t = tsr_now();
  double delta = (p->lo.neighbour_distance > 0 ? p->lo.neighbour_distance : 1e-4) * tiles->diagonal;
  if (tsr_neighbour_graph_build(&r->soup, tiles, NULL, delta, p->o.device.threads, &r->g, &e)) rc = cli_fail(&e);
  r->graph_s = tsr_now() - t;
  t = tsr_now();
  if (!rc && tsr_patterns_agglomerative(tiles, &r->a.instancing, &r->g, &p->po, &r->a.patterns, &e)) {
    fprintf(stderr, "tessera: %s: %s\n", p->o.input, e.message);
    rc = CLI_FAIL;
  }
  r->patterns_s = tsr_now() - t;
  return rc;
}

/* The counts (Fig. 8.23) and the root: the whole scene, frequency 1, above every pattern. */
static void write_counts(tsr_json *j, const patterns_args *p, const patterns_run *r) {
  const tsr_patterns *pats = &r->a.patterns;
  const tsr_local_symmetries *ls = &r->a.local;
  tsr_json_key(j, "counts");
  tsr_json_object(j);
  tsr_json_kint(j, "frequent", (int64_t)pats->n_frequent);
  tsr_json_kint(j, "closed", (int64_t)pats->n_closed);
  tsr_json_kint(j, "maximal", (int64_t)pats->n_maximal);
  tsr_json_kint(j, "listed", (int64_t)pats->n);
  tsr_json_kint(j, "inexact_frequencies", (int64_t)pats->n_inexact);
  tsr_json_kint(j, "candidates", (int64_t)pats->n_candidates);
  tsr_json_kint(j, "local_symmetries", (int64_t)ls->n);
  tsr_json_kint(j, "graph_edges", (int64_t)(p->method == TSR_PATTERNS_SYMMETRY ? ls->graph.n_edges : r->g.n_edges));
  tsr_json_object_end(j);
  tsr_json_key(j, "root");
  tsr_json_object(j);
  tsr_json_kint(j, "tiles", (int64_t)r->a.tiles.n_tiles);
  tsr_json_kint(j, "frequency", 1);
  tsr_json_key(j, "includes");
  tsr_json_array(j);
  uint8_t *under = calloc(pats->n + 1, 1);
  for (size_t q = 0; under && q < pats->n; ++q)
    for (size_t k = 0; k < pats->items[q].n_includes; ++k) under[pats->items[q].includes[k]] = 1;
  for (size_t q = 0; under && q < pats->n; ++q)
    if (!under[q]) tsr_json_int(j, (int64_t)q);
  free(under);
  tsr_json_array_end(j);
  tsr_json_object_end(j);
}

/* With --full (symmetry method): every local symmetry's supporting tile pairs. */
static void write_local_pairs(tsr_json *j, const tsr_local_symmetries *ls) {
  tsr_json_key(j, "local_symmetries");
  tsr_json_array(j);
  for (size_t k = 0; k < ls->n; ++k) {
    tsr_json_array(j);
    for (size_t q = 0; q < ls->items[k].n_pairs; ++q) {
      tsr_json_array(j);
      tsr_json_int(j, ls->items[k].pairs[q][0]);
      tsr_json_int(j, ls->items[k].pairs[q][1]);
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
  }
  tsr_json_array_end(j);
}

static void write_timing(tsr_json *j, const patterns_args *p, const patterns_run *r, double t0) {
  const tsr_local_symmetries *ls = &r->a.local;
  const tsr_patterns *pats = &r->a.patterns;
  tsr_json_key(j, "timing_s");
  tsr_json_object(j);
  tsr_json_knumber(j, "load", r->load_s);
  tsr_json_knumber(j, "tiles", r->a.seconds[0]);
  tsr_json_knumber(j, "moments", r->a.seconds[1]);
  tsr_json_knumber(j, "instancing", r->a.seconds[2]);
  tsr_json_knumber(j, "graph", p->method == TSR_PATTERNS_SYMMETRY ? ls->time_graph_s : r->graph_s);
  tsr_json_knumber(j, "local_symmetries",
                   ls->time_labels_s + ls->time_points_s + ls->time_meanshift_s + ls->time_merge_s + ls->time_join_s);
  tsr_json_knumber(j, "instances", pats->time_instances_s);
  tsr_json_knumber(j, "frequency", pats->time_frequency_s);
  tsr_json_knumber(j, "pattern_graph", pats->time_graph_s);
  tsr_json_knumber(j, "patterns", r->patterns_s);
  tsr_json_knumber(j, "total", tsr_now() - t0);
  tsr_json_object_end(j);
}

/* 3. The JSON (docs/schema/patterns.schema.json) into the open file. */
static void write_json(tsr_json *j, FILE *fp, const patterns_args *p, const tsr_device *dev, const patterns_run *r, double t0) {
  const tsr_patterns *pats = &r->a.patterns;
  cli_json_begin(j, fp, 3, "tessera.patterns");
  tsr_json_kstring(j, "input", p->o.input);
  tsr_json_kint(j, "triangles", (int64_t)r->soup.n_triangles);
  tsr_json_kint(j, "tiles", (int64_t)r->a.tiles.n_tiles);
  tsr_json_kint(j, "classes", (int64_t)r->a.instancing.n_classes);
  tsr_json_knumber(j, "tolerance", r->a.instancing.tolerance);
  tsr_json_kint(j, "sigma", pats->sigma);
  tsr_json_kstring(j, "method", p->method == TSR_PATTERNS_SYMMETRY ? "symmetry" : "agglomerative");
  tsr_json_kbool(j, "closed_only", p->po.closed_only);
  tsr_json_kstring(j, "device", tsr_device_description(dev));
  write_counts(j, p, r);
  tsr_json_key(j, "patterns");
  tsr_json_array(j);
  for (size_t q = 0; q < pats->n; ++q) write_pattern(j, pats, q);
  tsr_json_array_end(j);
  if (p->full && p->method == TSR_PATTERNS_SYMMETRY) write_local_pairs(j, &r->a.local);
  write_timing(j, p, r, t0);
  tsr_json_object_end(j);
}

/* 4. --export-patterns: the soup, every tile coloured by the largest closed pattern holding it. */
static int write_patterns_ply(const char *ply, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_patterns *pats) {
  tsr_error e;
  int rc = CLI_OK;
  uint8_t *rgb = tsr_alloc_array(3 * soup->n_triangles + 1, 1);
  uint32_t *best = tsr_alloc_array(tiles->n_tiles + 1, sizeof *best);
  if (!rgb || !best) {
    cli_error("%s: out of memory", ply);
    rc = CLI_FAIL;
  } else {
    for (size_t x = 0; x < tiles->n_tiles; ++x) best[x] = UINT32_MAX;
    for (size_t p = 0; p < pats->n; ++p) { /* listed by size: the last closed one holding a tile wins */
      const tsr_pattern *P = &pats->items[p];
      if (!P->closed) continue;
      for (size_t q = 0; q < P->n_instances * P->n_tiles; ++q) best[P->tiles[q]] = (uint32_t)p;
    }
    for (size_t t = 0; t < soup->n_triangles; ++t) {
      uint32_t b = best[tiles->tile_of_triangle[t]];
      if (b == UINT32_MAX) rgb[3 * t] = rgb[3 * t + 1] = rgb[3 * t + 2] = 160;
      else colour_of(b, rgb + 3 * t);
    }
    tsr_ply_mesh pm = {soup->n_vertices, soup->positions, soup->n_triangles, soup->triangles, rgb, 1,
                       "tessera patterns: one colour per largest closed pattern, grey outside every pattern"};
    if (tsr_write_ply(ply, &pm, &e)) rc = cli_fail(&e);
  }
  free(rgb);
  free(best);
  return rc;
}

/* 3-4. The JSON through a temporary file, committed only when the PLY (written first) is. */
static int write_outputs(const patterns_args *p, const tsr_device *dev, const patterns_run *r, double t0) {
  tsr_error e;
  tsr_atomic_file f;
  if (tsr_atomic_open(&f, p->json, &e)) return cli_fail(&e);
  tsr_json j;
  write_json(&j, f.fp, p, dev, r, t0);
  int rc = p->ply ? write_patterns_ply(p->ply, &r->soup, &r->a.tiles, &r->a.patterns) : CLI_OK;
  if (rc) tsr_atomic_abort(&f);
  else if (tsr_atomic_commit(&f, &e)) rc = cli_fail(&e);
  return rc;
}

int cmd_patterns(int argc, char **argv) {
  patterns_args p;
  int rc = parse_args(argc, argv, &p);
  if (rc) return rc < 0 ? CLI_OK : rc;
  double t0 = tsr_now();
  patterns_run r;
  memset(&r, 0, sizeof r);
  tsr_device *dev = NULL;
  rc = cli_open_device(&p.o, &dev);
  if (!rc) rc = run_patterns(&p, dev, &r);
  if (!rc) rc = write_outputs(&p, dev, &r, t0);
  if (!rc && !p.o.quiet)
    printf("%s: %zu tiles, %zu frequent patterns, %zu closed (sigma %d, %s), %.3f s\n", p.o.input, r.a.tiles.n_tiles,
           r.a.patterns.n_frequent, r.a.patterns.n_closed, r.a.patterns.sigma,
           p.method == TSR_PATTERNS_SYMMETRY ? "symmetry" : "agglomerative", tsr_now() - t0);
  tsr_neighbour_graph_free(&r.g);
  tsr_analysis_free(&r.a);
  tsr_soup_free(&r.soup);
  tsr_device_close(dev);
  return rc;
}
