/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Internal interface between the HAG construction (hag.c), its cost model and selection
 * (hierarchy_cost.c) and the tests: the choice of one node's sub-instances (thesis §9.3.1,
 * §9.3.2). Not part of the public API. */
#ifndef TSR_HIERARCHY_INTERNAL_H
#define TSR_HIERARCHY_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/hierarchy.h"

/* One node's choice: n candidate sub-instances, candidate i holding n_poly[i] triangles and
 * being an instance of child `group[i]` (0..n_groups-1) whose storage cost is group_cost[g];
 * edges[2k], edges[2k+1] are overlapping candidates. */
typedef struct tsr_hag_problem {
  size_t n;
  const double *n_poly;
  const uint32_t *group;
  size_t n_groups;
  const double *group_cost;
  const uint32_t *edges;
  size_t n_edges;
  double ref_cost;
} tsr_hag_problem;

/* C(P) of §9.3.2 for the chosen candidates (chosen[i] != 0) of a node of `total` triangles:
 * total - sum of the chosen n_i + sum over the distinct chosen children of C(child)
 * + (chosen count) x C_ref. */
double tsr_hag_cost(const tsr_hag_problem *p, double total, const uint8_t *chosen);

/* Chooses pairwise non-overlapping candidates (chosen[n], 0/1) by `method`:
 *  ALPHA_GREEDY  the α-greedy of §9.3.2: repeatedly the candidate of largest α, deleting its
 *                overlapping neighbours, while α > 0; α = n_i - C_ref - C(child)/k_g until the
 *                child (k_g candidates here) is first picked, n_i - C_ref after (see the file);
 *                ties to the lowest index.
 *  MWIS_GREEDY   the minimum weighted degree greedy (§9.3.1, Definition 24) with the weight of a
 *                candidate its saving when its child's cost is shared by all k_g candidates of
 *                that child: w_i = n_i - C_ref - C(child)/k_g (candidates with w_i <= 0 left out);
 *  MWIS_EXACT    the same weights, exact through Cliquer within `mis` (greedy beyond).
 * Then a child whose chosen instances do not pay for it (sum (n_i - C_ref) <= C(child)) is
 * dropped, so C(P) <= total always holds.
 * *exact (may be NULL): the independent set was solved exactly (the α-greedy: 0 unless n <= 1).
 * Errors: TSR_ERR_MEMORY, and those of tessera/independent_set.h. */
tsr_status tsr_hag_choose(const tsr_hag_problem *p, tsr_hierarchy_mis method, const tsr_mis_options *mis,
                          uint8_t *chosen, int *exact, tsr_error *err);

#endif
