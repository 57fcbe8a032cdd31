/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The agglomerative baseline (thesis §8.2, after Kuramochi & Karypis 2004): depth-first
 * traversal of the lattice of σ-frequent connected tile sets (Algorithms 1 and 2).
 *
 * From every frequent 1-pattern (a verified congruence class), ExtendPattern(P) forms every
 * (k+1)-set I ∪ {y} of an instance I of P and a neighbour y of I in G_N; those sets fall into
 * patterns Q by congruence (each new set not yet placed founds a pattern whose instances are
 * searched in the whole scene: they are exactly the generated sets congruent to it, since every
 * instance of Q holds an instance of P). The generating parent of Q (§8.2.2): take Q's lowest
 * instance (sorted tile lists compared lexicographically), remove its lowest tile whose removal
 * leaves it connected; the pattern of what remains is Q's unique generating parent. Only then is
 * Q's frequency computed (tessera/independent_set.h, exact within 300 vertices and 2 s per graph) and Q extended when frequent.
 * closed_only swaps lines 6 and 8 (§8.2.4): the frequency of every one-tile extension Q is
 * computed, and P is closed iff none has P's frequency (frequencies never grow with inclusion,
 * and a connected superset is reached by one-tile steps, so this is Definition 18).
 *
 * Cost. Q is met once from each of its frequent k-tile sub-patterns; its search and its
 * frequency are done once (a cache keyed by Q's instances: the search always starts from Q's
 * lowest instance, so it would give the same instances again). A frequency is computed only
 * where it is used (Q's generating parent, or closed_only) and only when an upper bound (the
 * instance count, the tiles the instances cover divided by k + 1) reaches what is needed.
 * The output is the same as without these shortcuts. */
#include <stdlib.h>
#include <string.h>

#include "patterns_internal.h"
#include "util.h"

/* Patterns already searched, keyed by every instance (sorted tile set): a pattern Q of k + 1 tiles
 * is met once from each of its frequent k-tile sub-patterns, and its lowest instance, the set a
 * search starts from, is the same each time, so the search would give the same instances (and
 * the overlap graph the same frequency). Q's instances are kept in the search's order. */
typedef struct searched {
  size_t off;          /* sets[off .. off + m k) */
  uint32_t m, k;
  size_t frequency;
  uint8_t known, exact;
} searched;

typedef struct search_cache {
  tsr_set_table owner; /* instance set -> index into q */
  uint32_t *sets;
  size_t n_sets, cap_sets;
  searched *q;
  size_t n, cap;
  size_t bytes, max_bytes; /* beyond max_bytes new patterns are searched without being kept */
} search_cache;

typedef struct agg {
  tsr_tile_matcher c;
  tsr_pattern_options o;
  tsr_mis_options mis;
  int sigma;
  tsr_pattern *pat;
  uint8_t *direct_closed;
  size_t n, cap;
  double t0;
  size_t evaluated, searches;
  search_cache cache;
  tsr_error *err;
} agg;

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return x < y ? -1 : x > y;
}

static tsr_status push(agg *A, tsr_pattern *p) {
  if (A->n == A->cap) {
    size_t cap = A->cap ? 2 * A->cap : 64;
    tsr_pattern *np = realloc(A->pat, cap * sizeof *np);
    if (np) A->pat = np;
    uint8_t *dc = realloc(A->direct_closed, cap);
    if (dc) A->direct_closed = dc;
    if (!np || !dc) return tsr_error_set(A->err, TSR_ERR_MEMORY, "patterns: out of memory");
    A->cap = cap;
  }
  A->pat[A->n] = *p;
  A->direct_closed[A->n] = 1;
  A->n++;
  return TSR_OK;
}

/* The lowest tile of s[0..k) whose removal leaves s connected in G_N; writes the rest in rest. */
static void generating_rest(tsr_tile_matcher *c, const uint32_t *s, size_t k, uint32_t *rest, uint32_t *queue) {
  for (size_t drop = 0; drop < k; ++drop) {
    size_t nr = 0;
    for (size_t q = 0; q < k; ++q)
      if (q != drop) rest[nr++] = s[q];
    if (nr <= 1) return;
    uint32_t in_set = ++c->stamp_value, seen = ++c->stamp_value;
    for (size_t q = 0; q < nr; ++q) c->stamp[rest[q]] = in_set;
    size_t head = 0, tail = 0;
    queue[tail++] = rest[0];
    c->stamp[rest[0]] = seen;
    while (head < tail) {
      uint32_t x = queue[head++];
      for (size_t e = c->adj_off[x]; e < c->adj_off[x + 1]; ++e) {
        uint32_t y = c->adj[e];
        if (c->stamp[y] == in_set) {
          c->stamp[y] = seen;
          queue[tail++] = y;
        }
      }
    }
    if (tail == nr) return;
  }
}

typedef struct span { size_t off; } span;
typedef struct span_order { const uint32_t *arena; size_t k; } span_order; /* sets of k tiles */
static int span_cmp(const void *x, const void *y, void *ctx) {
  const span_order *o = ctx;
  const uint32_t *a = o->arena + ((const span *)x)->off, *b = o->arena + ((const span *)y)->off;
  for (size_t i = 0; i < o->k; ++i)
    if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
  return 0;
}

static void cache_free(search_cache *C) {
  tsr_set_table_free(&C->owner);
  free(C->sets);
  free(C->q);
  memset(C, 0, sizeof *C);
}

/* Keeps Q's instances (sorted sets, in Q's order); returns Q's index, UINT32_MAX when the cache
 * is full, UINT32_MAX - 1 when out of memory. */
static uint32_t cache_put(search_cache *C, const tsr_pattern *Q, uint32_t *scratch) {
  size_t k = Q->n_tiles, m = Q->n_instances;
  size_t need = m * (8 * k + 40) + sizeof(searched); /* the sets twice, the table's entry and slots */
  if (C->bytes + need > C->max_bytes || C->n >= UINT32_MAX - 2) return UINT32_MAX;
  if (C->n == C->cap) {
    size_t cap = C->cap ? 2 * C->cap : 256;
    searched *nq = realloc(C->q, cap * sizeof *nq);
    if (!nq) return UINT32_MAX - 1;
    C->q = nq;
    C->cap = cap;
  }
  if (C->n_sets + m * k > C->cap_sets) {
    size_t cap = C->cap_sets ? C->cap_sets : 4096;
    while (cap < C->n_sets + m * k) cap *= 2;
    uint32_t *ns = realloc(C->sets, cap * sizeof *ns);
    if (!ns) return UINT32_MAX - 1;
    C->sets = ns;
    C->cap_sets = cap;
  }
  uint32_t id = (uint32_t)C->n;
  searched *e = &C->q[C->n++];
  *e = (searched){C->n_sets, (uint32_t)m, (uint32_t)k, 0, 0, 0};
  for (size_t r = 0; r < m; ++r) {
    memcpy(scratch, Q->tiles + r * k, k * sizeof *scratch);
    qsort(scratch, k, sizeof *scratch, cmp_u32);
    memcpy(C->sets + C->n_sets, scratch, k * sizeof *scratch);
    C->n_sets += k;
    if (tsr_set_table_put(&C->owner, scratch, k, id) < 0) return UINT32_MAX - 1;
  }
  C->bytes += need;
  return id;
}

/* An upper bound of the frequency: pairwise disjoint instances of k tiles each cover k tiles
 * each, so at most (tiles covered) / k of them; and at most the number of instances. */
static size_t frequency_bound(tsr_tile_matcher *c, const uint32_t *sets, size_t m, size_t k) {
  uint32_t mark = ++c->stamp_value;
  size_t covered = 0;
  for (size_t i = 0; i < m * k; ++i)
    if (c->stamp[sets[i]] != mark) {
      c->stamp[sets[i]] = mark;
      ++covered;
    }
  size_t b = covered / k;
  return b < m ? b : m;
}

/* Q's frequency when it may reach need (else a value < need, not computed: the bound says so).
 * The overlap graph is built from the instances in Q's order, as from Q itself. */
static tsr_status cached_frequency(agg *A, uint32_t id, size_t need, size_t *freq) {
  searched *e = &A->cache.q[id];
  if (e->known) {
    *freq = e->frequency;
    return TSR_OK;
  }
  const uint32_t *sets = A->cache.sets + e->off;
  size_t bound = frequency_bound(&A->c, sets, e->m, e->k);
  if (bound < need) {
    *freq = bound; /* below need: the exact value is never used */
    return TSR_OK;
  }
  tsr_pattern P = {0};
  P.n_tiles = e->k;
  P.n_instances = e->m;
  P.tiles = (uint32_t *)sets;
  tsr_status st = tsr_pattern_frequency(&P, A->c.n_tiles, &A->mis, A->err);
  if (st) return st;
  e = &A->cache.q[id];
  e->frequency = P.frequency;
  e->exact = (uint8_t)P.exact_frequency;
  e->known = 1;
  *freq = e->frequency;
  return TSR_OK;
}

static tsr_status stopped(agg *A) {
  return tsr_error_set(A->err, TSR_ERR_RANGE,
                       "patterns: agglomerative method stopped at the time limit of %g s after %zu frequent patterns "
                       "(%zu evaluated); raise --time-limit or --sigma, or use --method symmetry",
                       A->o.time_limit_s, A->n, A->evaluated);
}

static tsr_status extend(agg *A, size_t pi) {
  if (A->o.time_limit_s > 0 && tsr_now() - A->t0 > A->o.time_limit_s) return stopped(A);
  tsr_tile_matcher *c = &A->c;
  size_t k = A->pat[pi].n_tiles, m = A->pat[pi].n_instances, freq = A->pat[pi].frequency;
  tsr_set_table pset = {0}, ext = {0}, owner = {0};
  uint32_t *buf = malloc((3 * (k + 1) + c->n_tiles + 1) * sizeof *buf);
  span *order = NULL;
  tsr_status st = TSR_OK;
  if (!buf) goto nomem;
  uint32_t *s = buf, *t = buf + (k + 1), *rest = buf + 2 * (k + 1), *queue = buf + 3 * (k + 1);
  for (size_t r = 0; r < m; ++r) {
    memcpy(s, A->pat[pi].tiles + r * k, k * sizeof *s);
    qsort(s, k, sizeof *s, cmp_u32);
    if (tsr_set_table_put(&pset, s, k, 0) < 0) goto nomem;
  }
  for (size_t e = 0; e < pset.n; ++e) {
    const uint32_t *I = pset.arena + pset.off[e];
    uint32_t mark = ++c->stamp_value;
    for (size_t q = 0; q < k; ++q) c->stamp[I[q]] = mark;
    for (size_t q = 0; q < k; ++q)
      for (size_t a = c->adj_off[I[q]]; a < c->adj_off[I[q] + 1]; ++a) {
        uint32_t y = c->adj[a];
        if (c->stamp[y] == mark) continue;
        size_t w = 0, i = 0;
        while (i < k && I[i] < y) t[w++] = I[i++];
        t[w++] = y;
        while (i < k) t[w++] = I[i++];
        if (tsr_set_table_put(&ext, t, k + 1, 0) < 0) goto nomem;
      }
  }
  order = malloc((ext.n + 1) * sizeof *order);
  if (!order) goto nomem;
  for (size_t e = 0; e < ext.n; ++e) order[e].off = ext.off[e];
  span_order so = {ext.arena, k + 1};
  qsort_r(order, ext.n, sizeof *order, span_cmp, &so);
  for (size_t e = 0; e < ext.n && !st; ++e) {
    const uint32_t *S = ext.arena + order[e].off;
    if (tsr_set_table_get(&owner, S, k + 1) != UINT32_MAX) continue;
    if (A->o.time_limit_s > 0 && tsr_now() - A->t0 > A->o.time_limit_s) {
      st = stopped(A);
      break;
    }
    /* Q: the pattern of S (its lowest instance), searched once over the whole traversal */
    tsr_pattern Q = {0};
    int have_Q = 0;
    uint32_t id = tsr_set_table_get(&A->cache.owner, S, k + 1);
    if (id == UINT32_MAX) {
      st = tsr_pattern_search(c, S, k + 1, A->o.max_instances, &Q, A->err);
      if (st) break;
      A->searches++;
      have_Q = 1;
      id = cache_put(&A->cache, &Q, t);
      if (id == UINT32_MAX - 1) {
        tsr_pattern_free_one(&Q);
        goto nomem;
      }
    }
    A->evaluated++;
    /* Q's instances as sorted sets (every one is a generated set, and sets come in order) */
    if (id != UINT32_MAX) {
      const searched *q = &A->cache.q[id];
      for (size_t r = 0; r < q->m; ++r)
        if (tsr_set_table_put(&owner, A->cache.sets + q->off + r * (k + 1), k + 1, 0) < 0) {
          tsr_pattern_free_one(&Q);
          goto nomem;
        }
    } else {
      for (size_t r = 0; r < Q.n_instances; ++r) {
        memcpy(t, Q.tiles + r * (k + 1), (k + 1) * sizeof *t);
        qsort(t, k + 1, sizeof *t, cmp_u32);
        if (tsr_set_table_put(&owner, t, k + 1, 0) < 0) {
          tsr_pattern_free_one(&Q);
          goto nomem;
        }
      }
    }
    /* S is Q's lowest instance */
    generating_rest(c, S, k + 1, rest, queue);
    int parent = tsr_set_table_get(&pset, rest, k) != UINT32_MAX;
    /* Q's frequency where it matters: whether it equals P's (closed_only) and reaches σ (the
       generating parent). Skipped when an upper bound says it can reach neither. */
    size_t need = parent ? (size_t)A->sigma : SIZE_MAX;
    if (A->o.closed_only && freq < need) need = freq;
    size_t qf = 0;
    if (need != SIZE_MAX) {
      if (id != UINT32_MAX) st = cached_frequency(A, id, need, &qf);
      else {
        st = tsr_pattern_frequency(&Q, c->n_tiles, &A->mis, A->err);
        qf = Q.frequency;
      }
    }
    if (!st && A->o.closed_only && qf == freq) A->direct_closed[pi] = 0;
    if (!st && parent && qf >= (size_t)A->sigma) {
      if (!have_Q) {
        st = tsr_pattern_search(c, S, k + 1, A->o.max_instances, &Q, A->err);
        if (st) break;
        A->searches++;
      }
      if (id != UINT32_MAX) {
        Q.frequency = A->cache.q[id].frequency;
        Q.exact_frequency = A->cache.q[id].exact;
      }
      st = push(A, &Q);
      if (st) {
        tsr_pattern_free_one(&Q);
        break;
      }
      st = extend(A, A->n - 1);
      continue;
    }
    tsr_pattern_free_one(&Q);
  }
  free(buf);
  free(order);
  tsr_set_table_free(&pset);
  tsr_set_table_free(&ext);
  tsr_set_table_free(&owner);
  return st;
nomem:
  free(buf);
  free(order);
  tsr_set_table_free(&pset);
  tsr_set_table_free(&ext);
  tsr_set_table_free(&owner);
  return tsr_error_set(A->err, TSR_ERR_MEMORY, "patterns: out of memory extending a pattern");
}

tsr_status tsr_patterns_agglomerative(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                      const tsr_pattern_options *options, tsr_patterns *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  agg A = {0};
  A.o = options ? *options : (tsr_pattern_options){0};
  A.sigma = A.o.sigma > 0 ? A.o.sigma : 2;
  A.mis = A.o.mis;
  if (!A.mis.exact_max_vertices && !(A.mis.exact_time_budget_s > 0)) {
    /* the defaults (components up to 300 vertices to Cliquer) with 2 s per graph: large overlap
       graphs of big lattices would otherwise keep Cliquer for hours; the flag says when the
       greedy answered */
    tsr_mis_options_default(&A.mis);
    A.mis.exact_time_budget_s = 2;
  }
  A.err = err;
  A.cache.max_bytes = (size_t)1 << 30;
  A.t0 = tsr_now();
  tsr_status st = tsr_tile_matcher_init(&A.c, tiles, in, g, A.o.tolerance_factor, err);
  if (st) return st;
  tsr_pattern *ones = NULL;
  size_t n1 = 0;
  st = tsr_patterns_of_classes(&A.c, &ones, &n1, err);
  for (size_t i = 0; i < n1 && !st; ++i) {
    st = tsr_pattern_frequency(&ones[i], A.c.n_tiles, &A.mis, err);
    A.evaluated++;
    if (st) break;
    if (ones[i].frequency < (size_t)A.sigma) {
      tsr_pattern_free_one(&ones[i]);
      continue;
    }
    st = push(&A, &ones[i]);
    if (st) break;
    memset(&ones[i], 0, sizeof ones[i]);
    st = extend(&A, A.n - 1);
  }
  for (size_t i = 0; i < n1; ++i) tsr_pattern_free_one(&ones[i]);
  free(ones);
  double t1 = tsr_now();
  size_t n_frequent = A.n;
  if (!st && A.o.closed_only) { /* keep the closed ones found by the swapped lines */
    size_t w = 0;
    for (size_t i = 0; i < A.n; ++i) {
      if (A.direct_closed[i]) A.pat[w++] = A.pat[i];
      else tsr_pattern_free_one(&A.pat[i]);
    }
    A.n = w;
  }
  tsr_tile_matcher_free(&A.c);
  cache_free(&A.cache);
  free(A.direct_closed);
  if (st) {
    for (size_t i = 0; i < A.n; ++i) tsr_pattern_free_one(&A.pat[i]);
    free(A.pat);
    return st;
  }
  tsr_pattern_options fo = A.o;
  fo.sigma = A.sigma;
  st = tsr_patterns_finish(A.pat, A.n, &fo, 1, out, err);
  if (st) return st;
  out->method = TSR_PATTERNS_AGGLOMERATIVE;
  out->n_candidates = A.evaluated;
  out->n_frequent = n_frequent;
  out->time_instances_s = t1 - A.t0;
  return TSR_OK;
}
