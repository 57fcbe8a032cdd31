/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The choice of a node's sub-instances: non-overlap (Property 9) by a maximum weighted
 * independent set of their overlap graph (§9.3.1, Kako et al. 2005; Cliquer for small graphs),
 * and the storage cost of the ray-tracing hierarchy with its α-greedy (§9.3.2):
 *   C(P) = N_poly(P) - sum_i n_i + sum_{children Q picked} C(Q) + (#picked) C_ref.
 * The removal of single-instantiated patterns (Algorithm 7) that recomputes these costs bottom
 * up is driven by hag.c. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hierarchy_internal.h"
#include "tessera/independent_set.h"
#include "util.h"

double tsr_hag_cost(const tsr_hag_problem *p, double total, const uint8_t *chosen) {
  double cost = total;
  uint8_t *seen = calloc(p->n_groups + 1, 1);
  for (size_t i = 0; i < p->n; ++i) {
    if (!chosen[i]) continue;
    cost -= p->n_poly[i];
    cost += p->ref_cost;
    if (seen && !seen[p->group[i]]) {
      seen[p->group[i]] = 1;
      cost += p->group_cost[p->group[i]];
    }
  }
  free(seen);
  return cost;
}

/* adjacency in compressed form (both directions) */
typedef struct adjacency {
  size_t *off;
  uint32_t *nb;
} adjacency;

static int adjacency_build(const tsr_hag_problem *p, adjacency *a) {
  a->off = calloc(p->n + 1, sizeof *a->off);
  a->nb = tsr_alloc_array(2 * p->n_edges + 1, sizeof *a->nb);
  if (!a->off || !a->nb) return -1;
  for (size_t k = 0; k < p->n_edges; ++k) ++a->off[p->edges[2 * k] + 1], ++a->off[p->edges[2 * k + 1] + 1];
  for (size_t i = 0; i < p->n; ++i) a->off[i + 1] += a->off[i];
  size_t *fill = tsr_alloc_array(p->n + 1, sizeof *fill);
  if (!fill) return -1;
  memcpy(fill, a->off, p->n * sizeof *fill);
  for (size_t k = 0; k < p->n_edges; ++k) {
    uint32_t u = p->edges[2 * k], v = p->edges[2 * k + 1];
    a->nb[fill[u]++] = v, a->nb[fill[v]++] = u;
  }
  free(fill);
  return 0;
}

static void adjacency_free(adjacency *a) { free(a->off), free(a->nb); }

/* max-heap of (alpha, index): larger alpha first, then lower index */
typedef struct heap_item {
  double alpha;
  uint32_t i;
} heap_item;

static int before(heap_item a, heap_item b) { return a.alpha > b.alpha || (a.alpha == b.alpha && a.i < b.i); }

static void heap_push(heap_item *h, size_t *n, heap_item x) {
  size_t k = (*n)++;
  h[k] = x;
  while (k && before(h[k], h[(k - 1) / 2])) {
    heap_item t = h[k];
    h[k] = h[(k - 1) / 2], h[(k - 1) / 2] = t;
    k = (k - 1) / 2;
  }
}

static heap_item heap_pop(heap_item *h, size_t *n) {
  heap_item top = h[0];
  h[0] = h[--*n];
  size_t k = 0;
  for (;;) {
    size_t l = 2 * k + 1, r = l + 1, m = k;
    if (l < *n && before(h[l], h[m])) m = l;
    if (r < *n && before(h[r], h[m])) m = r;
    if (m == k) break;
    heap_item t = h[k];
    h[k] = h[m], h[m] = t;
    k = m;
  }
  return top;
}

/* §9.3.2, the α-greedy: repeatedly the candidate of largest α(i) = n_i - cost(i). tessera
 * reads cost(i) as C_ref + C(child)/k (k: the child's candidates in this node) while the child
 * is not picked yet and C_ref after: with the thesis's cost(i) = C(child) for a first pick,
 * C(P) <- C(P) - α would not be the C(P) of its own formula (one C_ref short), and a child
 * whose first instance alone does not pay for it (any leaf: C(child) = n_i) would never be
 * started, however many instances follow. Each α changes at most once (when its child is first
 * picked), so a heap with lazy re-insertion gives O(k log k). */
static tsr_status alpha_greedy(const tsr_hag_problem *p, uint8_t *chosen, tsr_error *err) {
  adjacency a = {0};
  heap_item *h = tsr_alloc_array(2 * p->n + 1, sizeof *h);
  uint8_t *gone = calloc(p->n + 1, 1), *picked = calloc(p->n_groups + 1, 1);
  size_t *k_of = calloc(p->n_groups + 1, sizeof *k_of);
  if (!h || !gone || !picked || !k_of || adjacency_build(p, &a)) {
    free(h), free(gone), free(picked), free(k_of), adjacency_free(&a);
    return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy: out of memory");
  }
  for (size_t i = 0; i < p->n; ++i) ++k_of[p->group[i]];
#define ALPHA(i)                                                                                                           \
  (p->n_poly[i] - p->ref_cost - (picked[p->group[i]] ? 0.0 : p->group_cost[p->group[i]] / (double)k_of[p->group[i]]))
  size_t hn = 0;
  for (size_t i = 0; i < p->n; ++i) heap_push(h, &hn, (heap_item){ALPHA(i), (uint32_t)i});
  while (hn) {
    heap_item top = heap_pop(h, &hn);
    if (gone[top.i]) continue;
    double alpha = ALPHA(top.i);
    if (alpha != top.alpha) { /* stale: its child was picked since */
      heap_push(h, &hn, (heap_item){alpha, top.i});
      continue;
    }
    if (!(alpha > 0)) break; /* no candidate lowers C(P) any more */
    chosen[top.i] = 1;
    gone[top.i] = 1;
    picked[p->group[top.i]] = 1;
    for (size_t k = a.off[top.i]; k < a.off[top.i + 1]; ++k) gone[a.nb[k]] = 1;
  }
#undef ALPHA
  free(h), free(gone), free(picked), free(k_of), adjacency_free(&a);
  return TSR_OK;
}

/* a child whose chosen instances do not pay for storing it once is not used at all */
static tsr_status drop_unpaid(const tsr_hag_problem *p, uint8_t *chosen, tsr_error *err) {
  double *gain = calloc(p->n_groups + 1, sizeof *gain);
  if (!gain) return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy: out of memory");
  for (size_t i = 0; i < p->n; ++i)
    if (chosen[i]) gain[p->group[i]] += p->n_poly[i] - p->ref_cost;
  for (size_t i = 0; i < p->n; ++i)
    if (chosen[i] && !(gain[p->group[i]] > p->group_cost[p->group[i]])) chosen[i] = 0;
  free(gain);
  return TSR_OK;
}

static tsr_status mwis(const tsr_hag_problem *p, int exact_search, const tsr_mis_options *mis, uint8_t *chosen,
                       int *exact, tsr_error *err) {
  size_t *k_of = calloc(p->n_groups + 1, sizeof *k_of);
  uint32_t *vid = tsr_alloc_array(p->n + 1, sizeof *vid), *back = tsr_alloc_array(p->n + 1, sizeof *back);
  double *w = tsr_alloc_array(p->n + 1, sizeof *w);
  uint32_t *e = tsr_alloc_array(2 * p->n_edges + 1, sizeof *e);
  tsr_status st = TSR_OK;
  tsr_mis_graph *g = NULL;
  tsr_mis_result r = {0};
  if (!k_of || !vid || !back || !w || !e) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy: out of memory");
    goto done;
  }
  for (size_t i = 0; i < p->n; ++i) ++k_of[p->group[i]];
  size_t nv = 0, ne = 0;
  for (size_t i = 0; i < p->n; ++i) {
    double wi = p->n_poly[i] - p->ref_cost - p->group_cost[p->group[i]] / (double)k_of[p->group[i]];
    vid[i] = UINT32_MAX;
    if (wi > 0 && isfinite(wi)) vid[i] = (uint32_t)nv, back[nv] = (uint32_t)i, w[nv++] = wi;
  }
  for (size_t k = 0; k < p->n_edges; ++k) {
    uint32_t u = vid[p->edges[2 * k]], v = vid[p->edges[2 * k + 1]];
    if (u != UINT32_MAX && v != UINT32_MAX && u != v) e[2 * ne] = u, e[2 * ne + 1] = v, ++ne;
  }
  st = tsr_mis_graph_create(nv, e, ne, w, &g, err);
  if (st) goto done;
  if (exact_search) {
    st = tsr_mis_solve(g, mis, &r, err);
  } else {
    st = tsr_mis_greedy(g, mis ? mis->greedy_rule : TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, &r, err);
  }
  if (st) goto done;
  if (exact) *exact = r.exact;
  for (size_t k = 0; k < r.count; ++k) chosen[back[r.vertices[k]]] = 1;
done:
  tsr_mis_result_free(&r);
  tsr_mis_graph_destroy(g);
  free(k_of), free(vid), free(back), free(w), free(e);
  return st;
}

tsr_status tsr_hag_choose(const tsr_hag_problem *p, tsr_hierarchy_mis method, const tsr_mis_options *mis,
                          uint8_t *chosen, int *exact, tsr_error *err) {
  memset(chosen, 0, p->n);
  if (exact) *exact = p->n <= 1;
  if (!p->n) return TSR_OK;
  tsr_status st;
  switch (method) {
  case TSR_HIERARCHY_ALPHA_GREEDY: st = alpha_greedy(p, chosen, err); break;
  case TSR_HIERARCHY_MWIS_GREEDY: st = mwis(p, 0, mis, chosen, exact, err); break;
  case TSR_HIERARCHY_MWIS_EXACT: st = mwis(p, 1, mis, chosen, exact, err); break;
  default: return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: unknown selection method %d", (int)method);
  }
  return st ? st : drop_unpaid(p, chosen, err);
}
