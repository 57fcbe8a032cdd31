/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Maximum (weighted) independent sets (host/solvers/independent_set.c): the Cliquer path against
 * a brute force over every subset (n <= 20) and against a second exact method (branching on a
 * closed neighbourhood, n <= 64); the greedy against a naive quadratic re-implementation of the
 * same rule, against the optimum, and against its proven lower bounds; components solved
 * apart; the budget falling back to the greedy; empty graphs, bad arguments, threads. Fresh
 * random graphs each run (the seed is printed on failure, TESSERA_TEST_SEED replays). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "tessera/independent_set.h"

/* ---- random graphs ------------------------------------------------------------------------ */

typedef struct test_graph {
  size_t n, m;
  uint32_t *edges; /* 2 m */
  double *weights; /* n or NULL */
} test_graph;

static void test_graph_free(test_graph *t) {
  free(t->edges), free(t->weights);
  memset(t, 0, sizeof *t);
}

static void add_edge(test_graph *t, size_t *cap, uint32_t a, uint32_t b) {
  if (t->m == *cap) {
    *cap = *cap ? 2 * *cap : 64;
    t->edges = realloc(t->edges, 2 * *cap * sizeof *t->edges);
  }
  t->edges[2 * t->m] = a;
  t->edges[2 * t->m + 1] = b;
  t->m++;
}

enum weight_kind { UNWEIGHTED, INTEGER_WEIGHTS, REAL_WEIGHTS };

static void random_weights(tsr_rng *rng, test_graph *t, enum weight_kind kind) {
  t->weights = NULL;
  if (kind == UNWEIGHTED || t->n == 0) return;
  t->weights = malloc(t->n * sizeof *t->weights);
  for (size_t v = 0; v < t->n; ++v)
    t->weights[v] = kind == INTEGER_WEIGHTS ? (double)(1 + tsr_rng_next(rng) % 10) : tsr_rng_range(rng, 0.1, 5.0);
}

/* G(n, p), each edge given in a random direction, some twice (the graph must merge them). */
static test_graph random_gnp(tsr_rng *rng, size_t n, double p, enum weight_kind kind) {
  test_graph t = {n, 0, NULL, NULL};
  size_t cap = 0;
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b)
      if (tsr_rng_uniform(rng) < p) {
        if (tsr_rng_next(rng) & 1) add_edge(&t, &cap, a, b);
        else add_edge(&t, &cap, b, a);
        if (tsr_rng_uniform(rng) < 0.05) add_edge(&t, &cap, b, a);
      }
  random_weights(rng, &t, kind);
  return t;
}

/* Unit-disk graph of random points in the unit square: the shape of overlap graphs. */
static test_graph random_disk(tsr_rng *rng, size_t n, double radius, enum weight_kind kind) {
  test_graph t = {n, 0, NULL, NULL};
  size_t cap = 0;
  double *xy = malloc(2 * (n ? n : 1) * sizeof *xy);
  for (size_t v = 0; v < 2 * n; ++v) xy[v] = tsr_rng_uniform(rng);
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b)
      if (hypot(xy[2 * a] - xy[2 * b], xy[2 * a + 1] - xy[2 * b + 1]) < radius) add_edge(&t, &cap, a, b);
  free(xy);
  random_weights(rng, &t, kind);
  return t;
}

static tsr_mis_graph *build(const test_graph *t) {
  tsr_mis_graph *g = NULL;
  tsr_error e;
  tsr_status s = tsr_mis_graph_create(t->n, t->edges, t->m, t->weights, &g, &e);
  CHECK(s == TSR_OK && g, "graph_create: %s", e.message);
  return g;
}

static double tsr_sq3(double x, double y, double z) { return x * x + y * y + z * z; }

static double w_of(const test_graph *t, size_t v) { return t->weights ? t->weights[v] : 1.0; }

/* adjacency bitmasks (n <= 64) */
static void masks(const test_graph *t, uint64_t *adj) {
  memset(adj, 0, t->n * sizeof *adj);
  for (size_t k = 0; k < t->m; ++k) {
    uint32_t a = t->edges[2 * k], b = t->edges[2 * k + 1];
    adj[a] |= 1ull << b;
    adj[b] |= 1ull << a;
  }
}

/* ---- references --------------------------------------------------------------------------- */

/* Every subset (n <= 20): independent[S] and weight[S] from S without its lowest vertex. */
static double brute_force(const test_graph *t) {
  size_t n = t->n, full = (size_t)1 << n;
  uint64_t adj[64];
  masks(t, adj);
  unsigned char *independent = malloc(full);
  double *weight = malloc(full * sizeof *weight);
  independent[0] = 1;
  weight[0] = 0;
  double best = 0;
  for (size_t s = 1; s < full; ++s) {
    int low = __builtin_ctzll(s);
    size_t rest = s & (s - 1);
    independent[s] = independent[rest] && !(adj[low] & rest);
    weight[s] = weight[rest] + w_of(t, (size_t)low);
    if (independent[s] && weight[s] > best) best = weight[s];
  }
  free(independent), free(weight);
  return best;
}

/* A second exact method (n <= 64): an optimal set with positive weights is maximal, so it
 * holds the vertex v of minimum degree in P or one of v's neighbours in P: branch on them. */
static double branch_mwis(const test_graph *t, const uint64_t *adj, uint64_t p) {
  if (!p) return 0;
  int v = -1, best_degree = 65;
  for (uint64_t q = p; q; q &= q - 1) {
    int u = __builtin_ctzll(q), d = __builtin_popcountll(adj[u] & p);
    if (d < best_degree) best_degree = d, v = u;
  }
  double best = 0;
  uint64_t choices = (adj[v] & p) | (1ull << v);
  for (uint64_t q = choices; q; q &= q - 1) {
    int u = __builtin_ctzll(q);
    double w = w_of(t, (size_t)u) + branch_mwis(t, adj, p & ~(adj[u] | (1ull << u)));
    if (w > best) best = w;
  }
  return best;
}

/* The greedy, naively: every step recomputes every key from scratch over the remaining graph. */
static void naive_greedy(const test_graph *t, tsr_mis_greedy_rule rule, unsigned char *chosen) {
  size_t n = t->n;
  unsigned char *alive = malloc(n ? n : 1);
  memset(alive, 1, n);
  memset(chosen, 0, n);
  /* quadratic adjacency matrix */
  unsigned char *mat = calloc(n ? n * n : 1, 1);
  for (size_t k = 0; k < t->m; ++k) {
    uint32_t a = t->edges[2 * k], b = t->edges[2 * k + 1];
    mat[a * n + b] = mat[b * n + a] = 1;
  }
  for (;;) {
    size_t pick = SIZE_MAX;
    double pick_key = 0;
    for (size_t v = 0; v < n; ++v) {
      if (!alive[v]) continue;
      size_t degree = 0;
      double nw = 0;
      for (size_t u = 0; u < n; ++u)
        if (alive[u] && mat[v * n + u]) degree++, nw += w_of(t, u);
      double key = rule == TSR_MIS_GREEDY_GWMIN ? ((double)degree + 1.0) / w_of(t, v) : nw / w_of(t, v);
      if (pick == SIZE_MAX || key < pick_key) pick = v, pick_key = key;
    }
    if (pick == SIZE_MAX) break;
    chosen[pick] = 1;
    alive[pick] = 0;
    for (size_t u = 0; u < n; ++u)
      if (mat[pick * n + u]) alive[u] = 0;
  }
  free(alive), free(mat);
}

/* ---- checks on a result ------------------------------------------------------------------ */

/* sorted, in range, independent, weight as reported; maximal if asked. Returns the weight. */
static double check_set(const char *what, const test_graph *t, const tsr_mis_graph *g, const tsr_mis_result *r,
                        int must_be_maximal) {
  unsigned char *in = calloc(t->n ? t->n : 1, 1);
  double w = 0;
  for (size_t i = 0; i < r->count; ++i) {
    uint32_t v = r->vertices[i];
    CHECK(v < t->n, "%s: vertex %u out of range", what, (unsigned)v);
    if (v >= t->n) break;
    CHECK(i == 0 || r->vertices[i - 1] < v, "%s: vertices not increasing at %zu", what, i);
    in[v] = 1;
    w += w_of(t, v);
  }
  for (size_t k = 0; k < t->m; ++k)
    CHECK(!(in[t->edges[2 * k]] && in[t->edges[2 * k + 1]]), "%s: edge %u-%u inside the set (n=%zu)", what,
          (unsigned)t->edges[2 * k], (unsigned)t->edges[2 * k + 1], t->n);
  CHECK(tsr_close(w, r->weight, 1e-9, 1e-12), "%s: reported weight %.17g, the set weighs %.17g", what, r->weight, w);
  if (must_be_maximal)
    for (uint32_t v = 0; v < t->n; ++v) {
      if (in[v]) continue;
      int blocked = 0;
      for (uint32_t u = 0; u < t->n && !blocked; ++u)
        if (in[u] && tsr_mis_graph_adjacent(g, u, v)) blocked = 1;
      CHECK(blocked, "%s: vertex %u could be added (not maximal, n=%zu)", what, (unsigned)v, t->n);
      if (!blocked) break;
    }
  free(in);
  return w;
}

/* The greedy's bounds: GWMIN w(I) >= sum w/(deg+1); GWMIN2 w(I) >= sum w^2 / w(N[v]). */
static void check_greedy_bound(const char *what, const test_graph *t, const tsr_mis_graph *g, tsr_mis_greedy_rule rule,
                               double got) {
  double bound = 0;
  for (uint32_t v = 0; v < t->n; ++v) {
    size_t degree = 0;
    double closed = w_of(t, v);
    for (uint32_t u = 0; u < t->n; ++u)
      if (u != v && tsr_mis_graph_adjacent(g, v, u)) degree++, closed += w_of(t, u);
    bound += rule == TSR_MIS_GREEDY_GWMIN ? w_of(t, v) / ((double)degree + 1.0) : w_of(t, v) * w_of(t, v) / closed;
  }
  CHECK(got >= bound * (1 - 1e-12) - 1e-12, "%s: greedy weight %.17g below its guarantee %.17g (n=%zu m=%zu)", what,
        got, bound, t->n, t->m);
}

static const char *kind_name(enum weight_kind k) {
  return k == UNWEIGHTED ? "unweighted" : k == INTEGER_WEIGHTS ? "integer weights" : "real weights";
}

/* exact optimum for the quantised weights: within n 2^-30 of the total (see the header) */
static int same_optimum(double got, double want, const test_graph *t, enum weight_kind kind) {
  if (kind != REAL_WEIGHTS) return got == want;
  double total = 0;
  for (size_t v = 0; v < t->n; ++v) total += w_of(t, v);
  return fabs(got - want) <= (double)t->n * ldexp(total, -30) + 1e-12 * total;
}

/* ---- the tests ------------------------------------------------------------------------------ */

static void test_small_vs_brute_force(tsr_rng *rng) {
  static const double densities[] = {0.05, 0.15, 0.3, 0.5, 0.8, 1.0};
  int graphs = 0;
  for (int round = 0; round < 60; ++round)
    for (int d = 0; d < 6; ++d)
      for (int kind = 0; kind < 3; ++kind) {
        size_t n = 1 + tsr_rng_next(rng) % (round < 50 ? 14 : 20);
        test_graph t = round % 3 == 2 ? random_disk(rng, n, 0.1 + 0.5 * densities[d], (enum weight_kind)kind)
                                      : random_gnp(rng, n, densities[d], (enum weight_kind)kind);
        tsr_mis_graph *g = build(&t);
        if (!g) {
          test_graph_free(&t);
          continue;
        }
        graphs++;
        double opt = brute_force(&t);
        tsr_error e;
        tsr_mis_result r;
        char what[160];
        snprintf(what, sizeof what, "exact, %s, n=%zu m=%zu p=%.2f", kind_name((enum weight_kind)kind), n, t.m,
                 densities[d]);
        CHECK(tsr_mis_exact(g, 0, &r, &e) == TSR_OK, "%s: %s", what, e.message);
        CHECK(r.exact == 1 && r.stopped_component_count == 0, "%s: not exact", what);
        double w = check_set(what, &t, g, &r, 1);
        CHECK(same_optimum(w, opt, &t, (enum weight_kind)kind), "%s: weight %.17g, brute force %.17g", what, w, opt);
        tsr_mis_result_free(&r);

        snprintf(what, sizeof what, "solve (defaults), %s, n=%zu m=%zu", kind_name((enum weight_kind)kind), n, t.m);
        CHECK(tsr_mis_solve(g, NULL, &r, &e) == TSR_OK, "%s: %s", what, e.message);
        CHECK(r.exact == 1, "%s: not exact", what);
        w = check_set(what, &t, g, &r, 1);
        CHECK(same_optimum(w, opt, &t, (enum weight_kind)kind), "%s: weight %.17g, brute force %.17g", what, w, opt);
        tsr_mis_result_free(&r);

        for (int rule = 0; rule < 2; ++rule) {
          snprintf(what, sizeof what, "greedy rule %d, %s, n=%zu m=%zu", rule, kind_name((enum weight_kind)kind), n,
                   t.m);
          CHECK(tsr_mis_greedy(g, (tsr_mis_greedy_rule)rule, &r, &e) == TSR_OK, "%s: %s", what, e.message);
          w = check_set(what, &t, g, &r, 1);
          CHECK(w <= opt * (1 + 1e-12), "%s: greedy %.17g above the optimum %.17g", what, w, opt);
          check_greedy_bound(what, &t, g, (tsr_mis_greedy_rule)rule, w);
          if (r.exact) CHECK(tsr_close(w, opt, 1e-12, 1e-12), "%s: says exact, %.17g vs optimum %.17g", what, w, opt);
          /* the heap implementation against the naive one; with real weights the rule of
           * Definition 24 subtracts where the naive one sums, so near-ties may differ there */
          if (kind != REAL_WEIGHTS || rule == TSR_MIS_GREEDY_GWMIN) {
            unsigned char naive[20];
            naive_greedy(&t, (tsr_mis_greedy_rule)rule, naive);
            size_t k = 0;
            int same = 1;
            for (uint32_t v = 0; v < n; ++v)
              if (naive[v]) same &= k < r.count && r.vertices[k++] == v;
            CHECK(same && k == r.count, "%s: differs from the naive greedy", what);
          }
          tsr_mis_result_free(&r);
        }
        tsr_mis_graph_destroy(g);
        test_graph_free(&t);
      }
  CHECK(graphs == 60 * 6 * 3, "built %d graphs", graphs);
}

/* n = 24..64: Cliquer against the branching reference, and greedy <= exact. */
static void test_medium_vs_branching(tsr_rng *rng) {
  double worst_ratio = 1;
  for (int round = 0; round < 36; ++round) {
    enum weight_kind kind = (enum weight_kind)(round % 3);
    size_t n = 24 + tsr_rng_next(rng) % 41;
    test_graph t = round % 2 ? random_disk(rng, n, 0.12 + 0.1 * tsr_rng_uniform(rng), kind)
                             : random_gnp(rng, n, 0.06 + 0.25 * tsr_rng_uniform(rng), kind);
    tsr_mis_graph *g = build(&t);
    if (!g) {
      test_graph_free(&t);
      continue;
    }
    uint64_t adj[64];
    masks(&t, adj);
    double opt = branch_mwis(&t, adj, n == 64 ? ~0ull : (1ull << n) - 1);
    tsr_error e;
    tsr_mis_result r, gr;
    char what[160];
    snprintf(what, sizeof what, "exact, %s, n=%zu m=%zu", kind_name(kind), n, t.m);
    CHECK(tsr_mis_exact(g, 0, &r, &e) == TSR_OK, "%s: %s", what, e.message);
    CHECK(r.exact, "%s: not exact", what);
    double w = check_set(what, &t, g, &r, 1);
    CHECK(same_optimum(w, opt, &t, kind), "%s: weight %.17g, branching %.17g", what, w, opt);
    CHECK(tsr_mis_greedy(g, TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, &gr, &e) == TSR_OK, "greedy: %s", e.message);
    double wg = check_set("greedy (medium)", &t, g, &gr, 1);
    CHECK(wg <= w * (1 + 1e-9), "%s: greedy %.17g above exact %.17g", what, wg, w);
    if (w > 0 && wg / w < worst_ratio) worst_ratio = wg / w;
    tsr_mis_result_free(&r);
    tsr_mis_result_free(&gr);
    tsr_mis_graph_destroy(g);
    test_graph_free(&t);
  }
  printf("medium graphs: worst greedy/exact ratio %.3f\n", worst_ratio);
}

/* A disjoint union of random parts (labels spread over the whole range, each part's vertices
 * keeping their relative order), plus isolated vertices: exact = sum of the parts' optima,
 * greedy = union of the parts' greedy sets. */
static void test_components(tsr_rng *rng) {
  for (int round = 0; round < 12; ++round) {
    enum weight_kind kind = (enum weight_kind)(round % 3);
    int parts = 2 + (int)(tsr_rng_next(rng) % 6), isolated = (int)(tsr_rng_next(rng) % 4);
    test_graph part[8];
    size_t total = (size_t)isolated;
    for (int p = 0; p < parts; ++p) {
      /* connected parts, so the component count is known: a random tree plus G(n, p) edges */
      size_t n = 2 + tsr_rng_next(rng) % 14;
      part[p] = random_gnp(rng, n, 0.25, kind);
      size_t cap = part[p].m;
      for (uint32_t v = 1; v < n; ++v) add_edge(&part[p], &cap, (uint32_t)(tsr_rng_next(rng) % v), v);
      total += n;
    }
    uint32_t *perm = malloc(total * sizeof *perm);
    for (uint32_t v = 0; v < total; ++v) perm[v] = v;
    for (size_t v = total; v-- > 1;) {
      size_t j = tsr_rng_next(rng) % (v + 1);
      uint32_t x = perm[v];
      perm[v] = perm[j], perm[j] = x;
    }
    test_graph u = {total, 0, NULL, NULL};
    size_t cap = 0;
    u.weights = kind == UNWEIGHTED ? NULL : malloc(total * sizeof *u.weights);
    size_t base = 0;
    double want = (double)isolated * 1.0, want_greedy = 0;
    uint32_t **ids = malloc((size_t)parts * sizeof *ids);
    unsigned char *union_greedy = calloc(total, 1);
    for (int p = 0; p < parts; ++p) {
      size_t n = part[p].n;
      ids[p] = malloc(n * sizeof **ids);
      memcpy(ids[p], perm + base, n * sizeof **ids);
      base += n;
      /* insertion sort: keeps the relative order, so lowest-index ties match */
      for (size_t i = 1; i < n; ++i)
        for (size_t j = i; j > 0 && ids[p][j - 1] > ids[p][j]; --j) {
          uint32_t x = ids[p][j];
          ids[p][j] = ids[p][j - 1], ids[p][j - 1] = x;
        }
      for (size_t k = 0; k < part[p].m; ++k)
        add_edge(&u, &cap, ids[p][part[p].edges[2 * k]], ids[p][part[p].edges[2 * k + 1]]);
      if (u.weights)
        for (size_t v = 0; v < n; ++v) u.weights[ids[p][v]] = part[p].weights[v];
      want += n <= 20 ? brute_force(&part[p]) : 0;
      unsigned char chosen[64];
      naive_greedy(&part[p], TSR_MIS_GREEDY_GWMIN, chosen);
      for (size_t v = 0; v < n; ++v)
        if (chosen[v]) union_greedy[ids[p][v]] = 1, want_greedy += w_of(&part[p], v);
    }
    for (size_t i = base; i < total; ++i)
      if (u.weights) u.weights[perm[i]] = 1.0; /* isolated vertices: weight 1 */
    tsr_mis_graph *g = build(&u);
    if (g) {
      tsr_error e;
      tsr_mis_result r;
      CHECK(tsr_mis_solve(g, NULL, &r, &e) == TSR_OK, "components: %s", e.message);
      CHECK(r.component_count == (size_t)(parts + isolated), "components: counted %zu, built %d", r.component_count,
            parts + isolated);
      CHECK(r.exact && r.exact_component_count == r.component_count, "components: not all exact");
      double w = check_set("components", &u, g, &r, 1);
      CHECK(same_optimum(w, want, &u, kind), "components (%s): weight %.17g, sum of the parts' optima %.17g",
            kind_name(kind), w, want);
      tsr_mis_result_free(&r);
      CHECK(tsr_mis_greedy(g, TSR_MIS_GREEDY_GWMIN, &r, &e) == TSR_OK, "components greedy: %s", e.message);
      int same = 1;
      size_t k = 0;
      for (uint32_t v = 0; v < total; ++v) {
        int isolated_vertex = 1;
        for (int p = 0; p < parts && isolated_vertex; ++p)
          for (size_t i = 0; i < part[p].n; ++i)
            if (ids[p][i] == v) isolated_vertex = 0;
        if (union_greedy[v] || isolated_vertex) same &= k < r.count && r.vertices[k++] == v;
      }
      CHECK(same && k == r.count, "components: the greedy on the union is not the union of the parts' greedy sets");
      tsr_mis_result_free(&r);
      tsr_mis_graph_destroy(g);
    }
    (void)want_greedy;
    for (int p = 0; p < parts; ++p) test_graph_free(&part[p]), free(ids[p]);
    free(ids), free(perm), free(union_greedy);
    test_graph_free(&u);
  }
}

/* Over the vertex budget: the greedy's set exactly; a spent time budget: exact = 0, a maximal
 * independent set at least as heavy as the greedy's. */
static void test_budget(tsr_rng *rng) {
  for (int kind = 0; kind < 3; ++kind) {
    /* G(220, 0.1): connected with near certainty, and hard for a clique search on its
     * complement (it would run for far longer than the budget) */
    test_graph t = random_gnp(rng, 220, 0.1, (enum weight_kind)kind);
    size_t cap = t.m;
    for (uint32_t v = 1; v < t.n; ++v) add_edge(&t, &cap, v - 1, v); /* surely connected */
    tsr_mis_graph *g = build(&t);
    if (!g) {
      test_graph_free(&t);
      continue;
    }
    tsr_error e;
    tsr_mis_result greedy, r;
    CHECK(tsr_mis_greedy(g, TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, &greedy, &e) == TSR_OK, "greedy: %s", e.message);
    tsr_mis_options o;
    tsr_mis_options_default(&o);
    CHECK(o.exact_max_vertices == TSR_MIS_DEFAULT_EXACT_MAX_VERTICES && o.exact_time_budget_s == 0.5,
          "default options");
    o.exact_max_vertices = 219;
    CHECK(tsr_mis_solve(g, &o, &r, &e) == TSR_OK, "solve: %s", e.message);
    CHECK(r.exact == 0 && r.component_count == 1 && r.exact_component_count == 0 && r.stopped_component_count == 0,
          "over the vertex budget: exact %d, %zu components, %zu exact, %zu stopped", r.exact, r.component_count,
          r.exact_component_count, r.stopped_component_count);
    CHECK(r.largest_component == 220, "largest component %zu", r.largest_component);
    CHECK(r.count == greedy.count && !memcmp(r.vertices, greedy.vertices, r.count * sizeof *r.vertices),
          "over the vertex budget: not the greedy's set");
    tsr_mis_result_free(&r);

    o.exact_max_vertices = 300;
    o.exact_time_budget_s = 1e-9; /* spent by the time Cliquer first looks at the clock */
    CHECK(tsr_mis_solve(g, &o, &r, &e) == TSR_OK, "solve: %s", e.message);
    CHECK(r.exact == 0 && r.stopped_component_count == 1 && r.exact_component_count == 0,
          "%s, time budget spent: exact %d, %zu stopped", kind_name((enum weight_kind)kind), r.exact,
          r.stopped_component_count);
    double w = check_set("time budget spent", &t, g, &r, 1);
    CHECK(w >= greedy.weight, "time budget spent: %.17g lighter than the greedy's %.17g", w, greedy.weight);
    tsr_mis_result_free(&r);
    tsr_mis_result_free(&greedy);
    tsr_mis_graph_destroy(g);
    test_graph_free(&t);
  }
}

static double seconds_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A search that Cliquer cannot finish (a 500-vertex unit-disk graph of mean degree 8 in the
 * cube: one such search ran for more than 9 minutes) is stopped by the watchdog in the middle
 * of one outer iteration. The bound on the time is a liveness check (without the watchdog the
 * call does not return for minutes), not a speed measurement. */
static void test_budget_stops_a_long_search(tsr_rng *rng) {
  for (int kind = 0; kind < 2; ++kind) {
    size_t n = 500;
    double r = cbrt(8.0 / ((double)n * 4.0 / 3.0 * M_PI));
    test_graph t = {n, 0, NULL, NULL};
    size_t cap = 0;
    double *p = malloc(3 * n * sizeof *p);
    for (size_t i = 0; i < 3 * n; ++i) p[i] = tsr_rng_uniform(rng);
    for (uint32_t a = 0; a < n; ++a)
      for (uint32_t b = a + 1; b < n; ++b)
        if (tsr_sq3(p[3 * a] - p[3 * b], p[3 * a + 1] - p[3 * b + 1], p[3 * a + 2] - p[3 * b + 2]) < r * r)
          add_edge(&t, &cap, a, b);
    for (uint32_t v = 1; v < n; ++v) add_edge(&t, &cap, v - 1, v); /* one component */
    free(p);
    /* plus 10 small components (paths with chords, 12 vertices each): searched first, so
     * solved exactly before the hard one takes the rest of the graph's budget */
    enum { SMALL = 10, SMALL_N = 12 };
    for (int part = 0; part < SMALL; ++part) {
      uint32_t base = (uint32_t)(n + (size_t)part * SMALL_N);
      for (uint32_t v = 1; v < SMALL_N; ++v) add_edge(&t, &cap, base + v - 1, base + v);
      for (int chord = 0; chord < 6; ++chord) {
        uint32_t a = (uint32_t)(tsr_rng_next(rng) % SMALL_N), b = (uint32_t)(tsr_rng_next(rng) % SMALL_N);
        if (a != b) add_edge(&t, &cap, base + a, base + b);
      }
    }
    t.n = n + SMALL * SMALL_N;
    random_weights(rng, &t, kind ? INTEGER_WEIGHTS : UNWEIGHTED);
    tsr_mis_graph *g = build(&t);
    if (!g) {
      test_graph_free(&t);
      continue;
    }
    tsr_error e;
    tsr_mis_result r0, greedy;
    double t0 = seconds_now();
    CHECK(tsr_mis_exact(g, 0.2, &r0, &e) == TSR_OK, "exact: %s", e.message);
    double elapsed = seconds_now() - t0;
    CHECK(elapsed < 60, "%s: a 0.2 s budget took %.1f s", kind_name((enum weight_kind)(kind ? 1 : 0)), elapsed);
    CHECK(r0.exact == 0 && r0.stopped_component_count == 1, "%s: finished within 0.2 s?",
          kind_name((enum weight_kind)(kind ? 1 : 0)));
    CHECK(r0.component_count == 1 + SMALL && r0.exact_component_count == SMALL && r0.largest_component == n,
          "%zu components (%d built), %zu exact (want the %d small ones), largest %zu", r0.component_count, 1 + SMALL,
          r0.exact_component_count, SMALL, r0.largest_component);
    double w = check_set("stopped search", &t, g, &r0, 1);
    CHECK(tsr_mis_greedy(g, TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, &greedy, &e) == TSR_OK, "greedy");
    CHECK(w >= greedy.weight, "stopped search %.17g lighter than the greedy's %.17g", w, greedy.weight);
    printf("stopped search (%s, n=%zu m=%zu): %.3f s, weight %g, greedy %g\n",
           kind_name((enum weight_kind)(kind ? 1 : 0)), t.n, t.m, elapsed, w, greedy.weight);
    tsr_mis_result_free(&r0);
    tsr_mis_result_free(&greedy);
    tsr_mis_graph_destroy(g);
    test_graph_free(&t);
  }
}

static void test_edge_cases(void) {
  tsr_error e;
  tsr_mis_graph *g = NULL;
  tsr_mis_result r;
  /* the empty graph */
  CHECK(tsr_mis_graph_create(0, NULL, 0, NULL, &g, &e) == TSR_OK && g, "empty graph: %s", e.message);
  CHECK(tsr_mis_solve(g, NULL, &r, &e) == TSR_OK, "empty solve: %s", e.message);
  CHECK(r.count == 0 && r.weight == 0 && r.exact == 1 && r.component_count == 0, "empty graph result");
  tsr_mis_result_free(&r);
  CHECK(tsr_mis_greedy(g, TSR_MIS_GREEDY_GWMIN, &r, &e) == TSR_OK && r.count == 0, "empty greedy");
  tsr_mis_result_free(&r);
  tsr_mis_graph_destroy(g);
  /* no edges: every vertex */
  double w5[5] = {1, 2, 3, 4, 5};
  CHECK(tsr_mis_graph_create(5, NULL, 0, w5, &g, &e) == TSR_OK, "edgeless: %s", e.message);
  CHECK(tsr_mis_solve(g, NULL, &r, &e) == TSR_OK, "edgeless solve");
  CHECK(r.count == 5 && r.weight == 15 && r.exact == 1 && r.component_count == 5, "edgeless: %zu vertices, %g",
        r.count, r.weight);
  tsr_mis_result_free(&r);
  tsr_mis_graph_destroy(g);
  /* a triangle with a pendant, edges repeated: K3 + the heaviest choice */
  uint32_t ed[] = {0, 1, 1, 2, 2, 0, 1, 0, 2, 3};
  double wt[] = {1, 5, 2, 2};
  CHECK(tsr_mis_graph_create(4, ed, 5, wt, &g, &e) == TSR_OK, "pendant: %s", e.message);
  CHECK(tsr_mis_graph_edge_count(g) == 4 && tsr_mis_graph_vertex_count(g) == 4 && tsr_mis_graph_is_weighted(g),
        "repeated edges merged: %zu", tsr_mis_graph_edge_count(g));
  CHECK(tsr_mis_graph_adjacent(g, 0, 1) && tsr_mis_graph_adjacent(g, 3, 2) && !tsr_mis_graph_adjacent(g, 0, 3),
        "adjacency");
  CHECK(tsr_mis_exact(g, 0, &r, &e) == TSR_OK && r.count == 2 && r.vertices[0] == 1 && r.vertices[1] == 3 &&
            r.weight == 7,
        "pendant: exact set {1, 3} of weight 7");
  tsr_mis_result_free(&r);
  CHECK(tsr_mis_exact(g, 1e300, &r, &e) == TSR_OK && r.exact && r.weight == 7, "a huge time budget");
  tsr_mis_result_free(&r);
  tsr_mis_graph_destroy(g);

  /* bad arguments */
  uint32_t out_of_range[] = {0, 1, 1, 7};
  g = (tsr_mis_graph *)&e; /* must be reset to NULL */
  CHECK(tsr_mis_graph_create(3, out_of_range, 2, NULL, &g, &e) == TSR_ERR_ARGUMENT && !g, "endpoint out of range");
  CHECK(strstr(e.message, "edge 1") != NULL, "the message names the edge: %s", e.message);
  uint32_t loop[] = {0, 1, 2, 2};
  CHECK(tsr_mis_graph_create(3, loop, 2, NULL, &g, &e) == TSR_ERR_ARGUMENT && !g, "self-loop");
  double bad[][3] = {{1, 0, 1}, {1, -2, 1}, {1, NAN, 1}, {1, INFINITY, 1}};
  for (int i = 0; i < 4; ++i)
    CHECK(tsr_mis_graph_create(3, NULL, 0, bad[i], &g, &e) == TSR_ERR_ARGUMENT && !g, "weight case %d accepted", i);
  CHECK(strstr(e.message, "vertex 1") != NULL, "the message names the vertex: %s", e.message);
  CHECK(tsr_mis_graph_create(3, NULL, 2, NULL, &g, &e) == TSR_ERR_ARGUMENT, "edges NULL with edge_count 2");
  CHECK(tsr_mis_graph_create(3, NULL, 0, NULL, NULL, &e) == TSR_ERR_ARGUMENT, "NULL out");
  CHECK(tsr_mis_solve(NULL, NULL, &r, &e) == TSR_ERR_ARGUMENT && r.count == 0 && !r.vertices, "NULL graph");
  CHECK(tsr_mis_graph_create(3, NULL, 0, NULL, &g, &e) == TSR_OK, "3 vertices");
  CHECK(tsr_mis_greedy(g, (tsr_mis_greedy_rule)7, &r, &e) == TSR_ERR_ARGUMENT, "unknown rule");
  CHECK(tsr_mis_solve(g, NULL, NULL, &e) == TSR_ERR_ARGUMENT, "NULL result");
  tsr_mis_graph_destroy(g);
  tsr_mis_graph_destroy(NULL);
  tsr_mis_result_free(NULL);
}

/* Concurrent calls (Cliquer is serialised inside) give the serial answers. */
static void test_threads(tsr_rng *rng) {
  enum { GRAPHS = 24 };
  test_graph t[GRAPHS];
  tsr_mis_graph *g[GRAPHS];
  tsr_mis_result serial[GRAPHS], parallel[GRAPHS];
  for (int i = 0; i < GRAPHS; ++i) {
    t[i] = random_disk(rng, 40 + tsr_rng_next(rng) % 120, 0.08, (enum weight_kind)(i % 3));
    g[i] = build(&t[i]);
  }
  tsr_mis_options o;
  tsr_mis_options_default(&o);
  o.exact_time_budget_s = 0; /* bit-reproducible */
  for (int i = 0; i < GRAPHS; ++i) CHECK(tsr_mis_solve(g[i], &o, &serial[i], NULL) == TSR_OK, "serial %d", i);
  int failures = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : failures)
  for (int i = 0; i < GRAPHS; ++i) failures += tsr_mis_solve(g[i], &o, &parallel[i], NULL) != TSR_OK;
  CHECK(failures == 0, "parallel solves failed");
  for (int i = 0; i < GRAPHS; ++i) {
    CHECK(serial[i].count == parallel[i].count && serial[i].exact == parallel[i].exact &&
              !memcmp(serial[i].vertices, parallel[i].vertices, serial[i].count * sizeof(uint32_t)),
          "graph %d: the parallel answer differs from the serial one", i);
    tsr_mis_result_free(&serial[i]);
    tsr_mis_result_free(&parallel[i]);
    tsr_mis_graph_destroy(g[i]);
    test_graph_free(&t[i]);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  test_edge_cases();
  test_small_vs_brute_force(&rng);
  test_medium_vs_branching(&rng);
  test_components(&rng);
  test_budget(&rng);
  test_budget_stops_a_long_search(&rng);
  test_threads(&rng);
  return tsr_test_finish();
}
