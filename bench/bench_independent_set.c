/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Maximum (weighted) independent sets (thesis §8.2.1, §9.3.1): the greedy against the exact
 * Cliquer search, side by side on the same random graphs, unweighted and weighted.
 *   bench_independent_set [--budget S] [--seed N] [--quick]
 * Families (n = 50 .. 2000 for the overlap-like ones):
 *   interval  random intervals on a line, overlapping ones adjacent (instances along a row);
 *   disk      unit-disk graphs in the unit cube (instances overlapping in space), mean degree
 *             about 3 and 8;
 *   gnp       G(n, p) with mean degree about 4 and 10 (n = 50 .. 200): no geometry, the
 *             hard case for the exact search.
 * For every graph: the greedy (minimum weighted degree, Definition 24, and GWMIN), the exact
 * search with a budget of S seconds per graph (default 10), and the front function with its
 * defaults (300 vertices, 0.5 s). Ratios greedy/exact are taken only where the exact search
 * finished; the summary gives their worst and mean per family. Weights, when on, are uniform
 * integers 1..100 (instance costs in triangles). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/independent_set.h"
#include "util.h"

static uint64_t rng_state;
static uint64_t rng_next(void) { /* splitmix64 */
  uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
static double rng_uniform(void) { return (double)(rng_next() >> 11) * 0x1.0p-53; }

typedef struct edge_list {
  uint32_t *e;
  size_t m, cap;
} edge_list;

static void push(edge_list *l, uint32_t a, uint32_t b) {
  if (l->m == l->cap) {
    l->cap = l->cap ? 2 * l->cap : 1024;
    l->e = realloc(l->e, 2 * l->cap * sizeof *l->e);
    if (!l->e) abort();
  }
  l->e[2 * l->m] = a, l->e[2 * l->m + 1] = b, l->m++;
}

/* intervals of random length on [0, n / density]: mean degree about 2 * density */
static void make_interval(size_t n, double density, edge_list *l) {
  double *s = malloc(n * sizeof *s), *len = malloc(n * sizeof *len);
  double span = (double)n / density;
  for (size_t i = 0; i < n; ++i) s[i] = rng_uniform() * span, len[i] = 0.5 + rng_uniform();
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b)
      if (s[a] < s[b] + len[b] && s[b] < s[a] + len[a]) push(l, a, b);
  free(s), free(len);
}

/* points in the unit cube, adjacent closer than r: mean degree about n (4/3) pi r^3 */
static void make_disk(size_t n, double degree, edge_list *l) {
  double r = cbrt(degree / ((double)n * 4.0 / 3.0 * M_PI));
  double *p = malloc(3 * n * sizeof *p);
  for (size_t i = 0; i < 3 * n; ++i) p[i] = rng_uniform();
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b) {
      double dx = p[3 * a] - p[3 * b], dy = p[3 * a + 1] - p[3 * b + 1], dz = p[3 * a + 2] - p[3 * b + 2];
      if (dx * dx + dy * dy + dz * dz < r * r) push(l, a, b);
    }
  free(p);
}

static void make_gnp(size_t n, double degree, edge_list *l) {
  double p = degree / (double)(n - 1);
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b)
      if (rng_uniform() < p) push(l, a, b);
}

typedef struct family_stats {
  const char *name;
  double worst[2], sum[2]; /* [unweighted, weighted], greedy (Def. 24) / exact */
  double worst_gwmin[2], sum_gwmin[2];
  int finished[2], graphs[2];
} family_stats;

static double run_ratio(const tsr_mis_result *g, const tsr_mis_result *x) { return x->weight > 0 ? g->weight / x->weight : 1; }

static void bench_graph(family_stats *f, const char *shape, size_t n, double param, int weighted, double budget) {
  edge_list l = {0};
  if (!strcmp(f->name, "interval")) make_interval(n, param, &l);
  else if (!strcmp(f->name, "disk")) make_disk(n, param, &l);
  else make_gnp(n, param, &l);
  double *w = NULL;
  if (weighted) {
    w = malloc(n * sizeof *w);
    for (size_t i = 0; i < n; ++i) w[i] = (double)(1 + rng_next() % 100);
  }
  tsr_mis_graph *g;
  tsr_error e;
  if (tsr_mis_graph_create(n, l.e, l.m, w, &g, &e)) {
    fprintf(stderr, "graph: %s\n", e.message);
    exit(1);
  }
  tsr_mis_result greedy, gwmin, exact, front;
  tsr_mis_options def;
  tsr_mis_options_default(&def);
  double t0 = tsr_now();
  if (tsr_mis_greedy(g, TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, &greedy, &e)) goto fail;
  double t_greedy = tsr_now() - t0;
  if (tsr_mis_greedy(g, TSR_MIS_GREEDY_GWMIN, &gwmin, &e)) goto fail;
  t0 = tsr_now();
  if (tsr_mis_exact(g, budget, &exact, &e)) goto fail;
  double t_exact = tsr_now() - t0;
  t0 = tsr_now();
  if (tsr_mis_solve(g, &def, &front, &e)) goto fail;
  double t_front = tsr_now() - t0;
  int k = weighted ? 1 : 0;
  f->graphs[k]++;
  char ratio[32] = "-", ratio2[32] = "-";
  if (exact.exact) {
    double r = run_ratio(&greedy, &exact), r2 = run_ratio(&gwmin, &exact);
    f->finished[k]++;
    f->sum[k] += r, f->sum_gwmin[k] += r2;
    if (r < f->worst[k]) f->worst[k] = r;
    if (r2 < f->worst_gwmin[k]) f->worst_gwmin[k] = r2;
    snprintf(ratio, sizeof ratio, "%.4f", r);
    snprintf(ratio2, sizeof ratio2, "%.4f", r2);
  }
  printf("%-8s %-10s %-3s %5zu %6zu %5zu %5zu | %10.0f %8.2e | %10.0f %8.3f %-3s | %-6s %-6s | %10.0f %7.3f %zu/%zu\n",
         f->name, shape, weighted ? "w" : "1", n, l.m, exact.component_count, exact.largest_component, greedy.weight,
         t_greedy, exact.weight, t_exact, exact.exact ? "yes" : "NO", ratio, ratio2, front.weight, t_front,
         front.exact_component_count, front.component_count);
  fflush(stdout);
  tsr_mis_result_free(&greedy), tsr_mis_result_free(&gwmin), tsr_mis_result_free(&exact), tsr_mis_result_free(&front);
  tsr_mis_graph_destroy(g);
  free(w), free(l.e);
  return;
fail:
  fprintf(stderr, "independent set: %s\n", e.message);
  exit(1);
}

int main(int argc, char **argv) {
  double budget = 10;
  int quick = 0;
  rng_state = 20261216;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--budget") && i + 1 < argc) budget = atof(argv[++i]);
    else if (!strcmp(argv[i], "--seed") && i + 1 < argc) rng_state = strtoull(argv[++i], NULL, 0);
    else if (!strcmp(argv[i], "--quick")) quick = 1;
    else {
      fprintf(stderr, "usage: %s [--budget S] [--seed N] [--quick]\n", argv[0]);
      return 2;
    }
  }
  printf("exact budget %.3g s per graph; front function: %d vertices, %.2g s per graph\n", budget,
         TSR_MIS_DEFAULT_EXACT_MAX_VERTICES, TSR_MIS_DEFAULT_EXACT_TIME_BUDGET_S);
  printf("%-8s %-10s %-3s %5s %6s %5s %5s | %10s %8s | %10s %8s %-3s | %-6s %-6s | %10s %7s %s\n", "family", "shape", "wt",
         "n", "m", "comp", "big", "greedy", "t_gr s", "exact", "t_ex s", "fin", "ratio", "gwmin", "front", "t_fr s",
         "exact comps");
  family_stats fam[3] = {{"interval", {1, 1}, {0, 0}, {1, 1}, {0, 0}, {0, 0}, {0, 0}},
                         {"disk", {1, 1}, {0, 0}, {1, 1}, {0, 0}, {0, 0}, {0, 0}},
                         {"gnp", {1, 1}, {0, 0}, {1, 1}, {0, 0}, {0, 0}, {0, 0}}};
  static const size_t overlap_sizes[] = {50, 100, 200, 500, 1000, 2000};
  static const size_t gnp_sizes[] = {50, 100, 150, 200};
  int reps = quick ? 1 : 3;
  for (int weighted = 0; weighted < 2; ++weighted)
    for (int rep = 0; rep < reps; ++rep) {
      for (size_t s = 0; s < sizeof overlap_sizes / sizeof *overlap_sizes; ++s) {
        bench_graph(&fam[0], "deg~2", overlap_sizes[s], 1.0, weighted, budget);
        bench_graph(&fam[0], "deg~6", overlap_sizes[s], 3.0, weighted, budget);
        bench_graph(&fam[1], "deg~3", overlap_sizes[s], 3.0, weighted, budget);
        bench_graph(&fam[1], "deg~8", overlap_sizes[s], 8.0, weighted, budget);
      }
      for (size_t s = 0; s < sizeof gnp_sizes / sizeof *gnp_sizes; ++s) {
        bench_graph(&fam[2], "deg~4", gnp_sizes[s], 4.0, weighted, budget);
        bench_graph(&fam[2], "deg~10", gnp_sizes[s], 10.0, weighted, budget);
      }
    }
  printf("\nsummary: greedy/exact over the graphs whose exact search finished\n");
  printf("%-8s %-10s %9s %12s %12s %12s %12s\n", "family", "weights", "finished", "worst(D24)", "mean(D24)",
         "worst(GWMIN)", "mean(GWMIN)");
  for (int f = 0; f < 3; ++f)
    for (int k = 0; k < 2; ++k)
      printf("%-8s %-10s %4d/%-4d %12.4f %12.4f %12.4f %12.4f\n", fam[f].name, k ? "1..100" : "unit", fam[f].finished[k],
             fam[f].graphs[k], fam[f].worst[k], fam[f].finished[k] ? fam[f].sum[k] / fam[f].finished[k] : NAN,
             fam[f].worst_gwmin[k], fam[f].finished[k] ? fam[f].sum_gwmin[k] / fam[f].finished[k] : NAN);
  return 0;
}
