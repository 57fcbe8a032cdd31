/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The hierarchy stage (tsr_hierarchy_build, thesis ch. 9) on generated hierarchical scenes of
 * 10^5..10^7 triangles, timed apart from the stages before it: the closed patterns are taken from the
 * generator's ground truth (the detected ones are timed end to end by `tessera analyze`; bench/RESULTS.md,
 * Hierarchy and End-to-end runs at scale), that is its closed
 * patterns that are units: chair_leg, table_leg, chair, object, ...; the table+n_chairs patterns of
 * near misses are left out) with the truth's instances and transforms; everything else is the
 * library's: the PLY is written and loaded, tiles, moments and the tile instancing computed
 * (mesh mode, tsr_analyze through the instancing), then the stage timed with each selection (alpha-greedy, MWIS greedy, MWIS exact).
 *
 *   bench_hierarchy [--sizes 1e5,1e6,1e7] [--dir DIR] [--repeat R]
 *   bench_hierarchy --input FILE   a real scene through the whole pipeline (local symmetries and
 *                                  patterns by the symmetry method), then the stage
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/analyze.h"
#include "tessera/hierarchy.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "tessera/tessera.h"
#include "tsr_gen.h"
#include "util.h"

/* the truth's unit patterns as a tsr_patterns (instance 0 sorted, other rows in its order) */
static int truth_patterns(const tsr_gen_hierarchy *g, tsr_patterns *out) {
  memset(out, 0, sizeof *out);
  out->items = calloc(g->n_patterns + 1, sizeof *out->items);
  if (!out->items) return -1;
  for (size_t p = 0; p < g->n_patterns; ++p) {
    const tsr_gen_hier_pattern *gp = &g->patterns[p];
    const tsr_gen_hier_unit *u = &g->units[gp->unit];
    if (strcmp(u->name, gp->name) || u->tiles_per_instance != gp->n_tiles) continue; /* not a unit */
    size_t n = u->tiles_per_instance, m = u->n_instances;
    tsr_pattern *P = &out->items[out->n++];
    P->n_tiles = n, P->n_instances = m, P->frequency = m, P->closed = 1, P->exact_frequency = 1;
    P->tiles = malloc(n * m * sizeof *P->tiles);
    P->rotation = malloc(m * sizeof *P->rotation);
    P->translation = malloc(m * sizeof *P->translation);
    size_t *perm = malloc(n * sizeof *perm);
    if (!P->tiles || !P->rotation || !P->translation || !perm) return -1;
    for (size_t q = 0; q < n; ++q) perm[q] = q;
    for (size_t a = 1; a < n; ++a)
      for (size_t b = a; b > 0 && u->tiles[perm[b - 1]] > u->tiles[perm[b]]; --b) {
        size_t t = perm[b];
        perm[b] = perm[b - 1], perm[b - 1] = t;
      }
    for (size_t r = 0; r < m; ++r) {
      for (size_t q = 0; q < n; ++q) P->tiles[r * n + q] = u->tiles[r * n + perm[q]];
      memcpy(P->rotation[r], u->instances[r].rotation, sizeof P->rotation[r]);
      memcpy(P->translation[r], u->instances[r].translation, sizeof P->translation[r]);
    }
    free(perm);
    ++out->n_closed, ++out->n_frequent;
  }
  return 0;
}

/* the stage with each selection, best of `repeat`; one table row */
static int time_stage(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                      const tsr_patterns *pats, int repeat, double inst_s) {
  tsr_error e;
  double best[3] = {1e300, 1e300, 1e300}, comp[3] = {0};
  tsr_hierarchy keep = {0};
  size_t inexact = 0;
  for (int sel = 0; sel < 3; ++sel)
    for (int r = 0; r < repeat; ++r) {
      tsr_hierarchy_options ho = {.selection = (tsr_hierarchy_mis)sel};
      tsr_hierarchy h;
      double t = tsr_now();
      if (tsr_hierarchy_build(soup, tiles, in, pats, &ho, &h, &e)) {
        fprintf(stderr, "%s: %s\n", path, e.message);
        return 1;
      }
      t = tsr_now() - t;
      if (t < best[sel]) best[sel] = t;
      comp[sel] = h.compression;
      if (sel == 2) inexact = h.n_inexact;
      if (sel == 0 && r == 0) keep = h;
      else tsr_hierarchy_free(&h);
    }
  printf("| %s | %zu | %zu | %zu | %.2f | **%.3f** | %.3f | %.3f | %zu | %zu | %zu | %zu | %.4f / %.4f / %.4f | %zu |\n", path,
         soup->n_triangles, tiles->n_tiles, pats->n_closed, inst_s, best[0], best[1], best[2], keep.n_nodes, keep.depth,
         keep.n_arcs, keep.n_removed_single, comp[0], comp[1], comp[2], inexact);
  fflush(stdout);
  tsr_hierarchy_free(&keep);
  return 0;
}

/* The chain through `last` on the file at `path` (tessera/analyze.h, the tolerance rule
 * included; no symmetry compression, which the stage does not read). *inst_s: the wall time
 * of the load and the chain through the instancing. Prints the error and returns nonzero on
 * failure; *soup and *a are the caller's to free either way. */
static int run_chain(const char *path, tsr_pipeline_stage last, tsr_device *dev, tsr_soup *soup, tsr_analysis *a,
                     double *inst_s) {
  tsr_error e;
  tsr_analyze_options ao = {.last = last, .symmetry_compression_off = 1};
  memset(a, 0, sizeof *a);
  double t0 = tsr_now();
  tsr_status st = tsr_soup_load(soup, path, NULL, &e);
  double load_s = tsr_now() - t0;
  if (!st) st = tsr_analyze(soup, &ao, dev, a, &e);
  *inst_s = load_s + a->seconds[0] + a->seconds[1] + a->seconds[2];
  if (st) fprintf(stderr, "%s: %s\n", path, e.message);
  return st ? 1 : 0;
}

/* a real input through the whole pipeline (local symmetries, patterns by the symmetry method) */
static int run_input(const char *path, tsr_device *dev, int repeat) {
  tsr_soup soup = {0};
  tsr_analysis a;
  double inst_s;
  int rc = run_chain(path, TSR_STAGE_PATTERNS, dev, &soup, &a, &inst_s);
  if (!rc) rc = time_stage(path, &soup, &a.tiles, &a.instancing, &a.patterns, repeat, inst_s);
  tsr_analysis_free(&a);
  tsr_soup_free(&soup);
  return rc;
}

int main(int argc, char **argv) {
  const char *sizes = "1e5,1e6", *dir = "/tmp", *input = NULL;
  int repeat = 1;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--sizes") && i + 1 < argc) sizes = argv[++i];
    else if (!strcmp(argv[i], "--dir") && i + 1 < argc) dir = argv[++i];
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--input") && i + 1 < argc) input = argv[++i];
    else {
      fprintf(stderr, "usage: bench_hierarchy [--sizes 1e5,1e6,1e7 | --input FILE] [--dir DIR] [--repeat R]\n");
      return 2;
    }
  }
  tsr_device_options dop = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  tsr_error e;
  if (tsr_device_open(&dop, &dev, &e)) {
    fprintf(stderr, "%s\n", e.message);
    return 1;
  }
  printf("| input | triangles | tiles | patterns | instancing s | stage s: alpha | mwis-greedy | mwis-exact | nodes | depth | arcs | "
         "removed | compression alpha / greedy / exact | inexact (exact) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  if (input) {
    int rc = run_input(input, dev, repeat);
    tsr_device_close(dev);
    return rc;
  }
  char *list = strdup(sizes);
  for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
    tsr_gen_hierarchy_options go;
    tsr_gen_hierarchy_options_default(&go);
    go.target_triangles = (size_t)strtod(tok, NULL);
    go.seed = 12;
    tsr_gen_hierarchy g;
    char path[1024];
    snprintf(path, sizeof path, "%s/bench_hierarchy_%s.ply", dir, tok);
    if (tsr_gen_hierarchy_build(&go, &g) || tsr_gen_hierarchy_write(&g, path, 0, &e)) {
      fprintf(stderr, "generator failed for %s\n", tok);
      return 1;
    }
    tsr_patterns pats;
    if (truth_patterns(&g, &pats)) return 1;
    tsr_gen_hierarchy_free(&g);
    tsr_soup soup = {0};
    tsr_analysis a;
    double inst_s;
    if (run_chain(path, TSR_STAGE_INSTANCING, dev, &soup, &a, &inst_s) ||
        time_stage(path, &soup, &a.tiles, &a.instancing, &pats, repeat, inst_s))
      return 1;
    tsr_patterns_free(&pats);
    tsr_analysis_free(&a);
    tsr_soup_free(&soup);
    remove(path);
    const char *ext[] = {".hierarchy.json", ".truth.bin", ".truth.json"};
    for (int k = 0; k < 3; ++k) {
      char side[1100];
      snprintf(side, sizeof side, "%s/bench_hierarchy_%s%s", dir, tok, ext[k]);
      remove(side);
    }
  }
  free(list);
  tsr_device_close(dev);
  return 0;
}
