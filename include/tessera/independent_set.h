/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — maximum (weighted) independent sets of overlap graphs (thesis §8.2.1 and §9.3.1).
 *
 * The frequency of a pattern is the size of a maximum independent set of the overlap graph of
 * its instances (§8.2.1); a usable hierarchy keeps, under each node, the sub-instances of a
 * maximum weighted independent set of their overlap graph (§9.3.1, Property 9). Both problems
 * are NP-hard; like the thesis, tessera solves small graphs exactly and large ones greedily:
 *
 * - Exact: Östergård's maximum-(weight-)clique algorithm (Cliquer, the library behind the
 *   "wclique" program the thesis used) on the complement of each connected component.
 * - Greedy (Kako et al. 2005; Sakai, Togasaki & Yamazaki 2003): repeatedly take the vertex
 *   with the best key in the remaining graph, delete it and its neighbours. Two keys:
 *     TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE (the default, thesis Definition 24): the minimum
 *       weighted degree d_w(v) = w(N(v)) / w(v); with unit weights this is the minimum degree
 *       of §8.2.1. Guarantee: w(I) >= sum_v w(v)^2 / w(N[v]) (N[v] = N(v) + v, "GWMIN2").
 *     TSR_MIS_GREEDY_GWMIN: the maximum w(v) / (deg(v) + 1).
 *       Guarantee: w(I) >= sum_v w(v) / (deg(v) + 1).
 *   Ties go to the lowest vertex index. O((n + m) log n) with an indexed binary heap. The set
 *   is maximal (no vertex can be added).
 *
 * Components. The vertices of different connected components never constrain each other, so
 * every component is solved on its own (overlap graphs are mostly small components): the
 * components within the budget below exactly, the others greedily. The greedy on the whole
 * graph gives, on each component, the same set as the greedy on that component alone.
 *
 * Budget (tsr_mis_options):
 *   exact_max_vertices (default TSR_MIS_DEFAULT_EXACT_MAX_VERTICES = 300, per component; the
 *     thesis used the exact solver below 100 vertices): larger components are not given to
 *     Cliquer. Components of up to TSR_MIS_EXACT_VERTEX_LIMIT vertices can be solved exactly.
 *   exact_time_budget_s (default TSR_MIS_DEFAULT_EXACT_TIME_BUDGET_S = 0.5 s of wall time per
 *     graph, <= 0: no limit): the total time of the graph's Cliquer searches. Components are
 *     searched smallest first (ties: lowest vertex), each with what is left of the budget; a
 *     watchdog thread stops a search when it is spent (the search then unwinds in O(depth k^2)
 *     for a k-vertex component: milliseconds), and the components not yet searched are left to
 *     the greedy. A stopped component gets the better of the greedy's set and the best clique
 *     Cliquer had found, completed to a maximal set; stopped and unsearched components count as
 *     not exact. A time budget makes which components finish depend on the machine's speed and
 *     load; for bit-reproducible output on every machine set it to 0 and bound the work with
 *     exact_max_vertices alone (which does not bound the time: one 500-vertex component ran
 *     for more than 9 minutes).

 * Weights: optional, one per vertex, finite and > 0 (NULL: every weight 1, the unweighted
 * problem). Cliquer works with integer weights whose sum fits an int: integer weights with a
 * component sum up to 2^29 are used as they are (the exact answer is exact); otherwise each
 * component's weights are scaled to integers summing to about 2^29 and rounded (at least 1),
 * so the "exact" set is optimal to within n * 2^-30 of the component's total weight. The weight
 * reported is always summed from the caller's weights.
 *
 * Determinism: the same graph and options give the same set (without a time budget, on every
 * machine). The functions compute on the calling thread (plus the watchdog, which only waits)
 * and may be called from several threads at once; Cliquer keeps global state, so calls into it
 * are serialised by a lock (the time budget counts from the moment a component's search
 * starts, not while it waits for the lock). */
#ifndef TESSERA_INDEPENDENT_SET_H
#define TESSERA_INDEPENDENT_SET_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
  TSR_MIS_DEFAULT_EXACT_MAX_VERTICES = 300,
  TSR_MIS_EXACT_VERTEX_LIMIT = 16384 /* exact_max_vertices is capped to this */
};
#define TSR_MIS_DEFAULT_EXACT_TIME_BUDGET_S 0.5

/* An undirected simple graph in compressed adjacency form, built by tsr_mis_graph_create. */
typedef struct tsr_mis_graph tsr_mis_graph;

/* Builds a graph of vertex_count vertices (0 allowed; at most UINT32_MAX - 1) from
 * edge_count edges, edges[2k] – edges[2k+1] (edges may be NULL when edge_count is 0; the
 * same edge given twice, in either direction, is one edge) and optional weights[vertex_count]
 * (NULL: unit weights; else each finite and > 0). The inputs are copied. Errors, with *out set
 * to NULL: an endpoint >= vertex_count or a self-loop (TSR_ERR_ARGUMENT naming the edge), a bad
 * weight (TSR_ERR_ARGUMENT naming the vertex), NULL out or edges with edge_count > 0
 * (TSR_ERR_ARGUMENT), no memory (TSR_ERR_MEMORY). */
tsr_status tsr_mis_graph_create(size_t vertex_count, const uint32_t *edges, size_t edge_count,
                                const double *weights, tsr_mis_graph **out, tsr_error *err);
void tsr_mis_graph_destroy(tsr_mis_graph *graph); /* NULL allowed */

size_t tsr_mis_graph_vertex_count(const tsr_mis_graph *graph);
size_t tsr_mis_graph_edge_count(const tsr_mis_graph *graph); /* distinct edges */
int tsr_mis_graph_is_weighted(const tsr_mis_graph *graph);   /* weights were given */
/* 1 when u and v (both < vertex_count) are adjacent; O(log deg). */
int tsr_mis_graph_adjacent(const tsr_mis_graph *graph, uint32_t u, uint32_t v);

typedef enum tsr_mis_greedy_rule {
  TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE = 0, /* thesis Definition 24 (default) */
  TSR_MIS_GREEDY_GWMIN = 1                /* max w(v) / (deg(v) + 1) */
} tsr_mis_greedy_rule;

typedef struct tsr_mis_options {
  size_t exact_max_vertices;  /* components up to this size go to Cliquer; 0: none (greedy only) */
  double exact_time_budget_s; /* per graph, all its Cliquer searches together; <= 0: no limit */
  tsr_mis_greedy_rule greedy_rule;
} tsr_mis_options;

/* The defaults above (300 vertices, 0.5 s, minimum weighted degree). */
void tsr_mis_options_default(tsr_mis_options *options);

typedef struct tsr_mis_result {
  uint32_t *vertices;  /* count vertex indices, increasing (NULL when count is 0) */
  size_t count;
  double weight;       /* sum of the caller's weights of the set (count when unweighted) */
  int exact;           /* 1 iff every component was solved exactly: the set is maximum */
  size_t component_count;       /* connected components of the graph (isolated vertices count) */
  size_t exact_component_count; /* of which solved exactly (trivial ones included) */
  size_t largest_component;     /* vertices of the largest component */
  size_t stopped_component_count; /* within exact_max_vertices but not solved: the time budget
                                     ran out during or before their search */
} tsr_mis_result;

void tsr_mis_result_free(tsr_mis_result *result); /* frees vertices, zeroes *result; NULL allowed */

/* The front function: each component exact within the budget of options (NULL: the
 * defaults), greedy beyond. On success *result holds the set (free with tsr_mis_result_free).
 * Errors leave *result zeroed: NULL graph or result, an unknown greedy_rule
 * (TSR_ERR_ARGUMENT), no memory (TSR_ERR_MEMORY). */
tsr_status tsr_mis_solve(const tsr_mis_graph *graph, const tsr_mis_options *options,
                         tsr_mis_result *result, tsr_error *err);

/* The greedy of `rule` on the whole graph (result->exact is 1 only when every component is
 * trivially solved by it: a single vertex or a complete graph whose best vertex it takes). */
tsr_status tsr_mis_greedy(const tsr_mis_graph *graph, tsr_mis_greedy_rule rule,
                          tsr_mis_result *result, tsr_error *err);

/* Exact on every component of up to TSR_MIS_EXACT_VERTEX_LIMIT vertices within time_budget_s
 * for the whole graph (<= 0: no limit); result->exact says whether all finished. Same as
 * tsr_mis_solve with exact_max_vertices = TSR_MIS_EXACT_VERTEX_LIMIT. */
tsr_status tsr_mis_exact(const tsr_mis_graph *graph, double time_budget_s, tsr_mis_result *result,
                         tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
