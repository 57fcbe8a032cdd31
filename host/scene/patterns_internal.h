/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared by instances.c, patterns.c and agglomerative.c (not a public API): the matching of
 * tile sets under isometries, a hash set of tile sets, and the common final steps. */
#ifndef TESSERA_PATTERNS_INTERNAL_H
#define TESSERA_PATTERNS_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/patterns.h"

/* A hash table of tile sets (sorted uint32 lists of any length) with one value each. */
typedef struct tsr_set_table {
  uint32_t *arena;
  size_t arena_n, arena_cap;
  size_t *off;      /* entry e: arena[off[e] .. off[e] + len[e]) */
  uint32_t *len;
  uint32_t *value;
  size_t n, cap;
  uint32_t *slot;   /* hash slots: entry + 1, 0 empty */
  size_t n_slots;
} tsr_set_table;

void tsr_set_table_free(tsr_set_table *t);
/* The value of set s (k tiles, sorted), or UINT32_MAX when absent. */
uint32_t tsr_set_table_get(const tsr_set_table *t, const uint32_t *s, size_t k);
/* Inserts (s, value) when absent; returns 1 inserted, 0 present, -1 no memory. */
int tsr_set_table_put(tsr_set_table *t, const uint32_t *s, size_t k, uint32_t value);

/* The geometry every match uses. */
typedef struct tsr_pattern_context {
  size_t n_tiles, n_classes;
  const tsr_instancing *in;
  const uint32_t *cls;       /* in->tiles[x].cls, gathered */
  double *centroid;          /* 3 n */
  double *tol;               /* base tolerance of each tile (factor x max(ε diag, floor)) */
  double eps;                /* relative tolerance x factor, for the lever arm */
  size_t *pose_off;          /* n+1 */
  double *pose;              /* 3 per pose point, world coordinates */
  double *axis_point;        /* 3 n: c + r u for axial tiles (else the centroid) */
  double *axis_point2;       /* 3 n: c - r u when the axis may flip (else axis_point) */
  uint8_t *finite_anchor;    /* per class: the group is finite and small enough to anchor on */
  int *class_order;          /* per class: elements of the finite group used (0 otherwise) */
  size_t *mult_off;          /* n_classes+1: per finite-anchor class, its order^2 entries of mult */
  int8_t *mult;              /* index of G_a G_b (row a, column b), -1 when no element matches */
  size_t *class_off;         /* n_classes+1 */
  uint32_t *class_tiles;
  size_t *adj_off;           /* n+1, G_N adjacency */
  uint32_t *adj;
  /* centroid grid: tiles sorted by cell key */
  double cell;
  size_t n_cells;
  uint64_t *cell_key;
  size_t *cell_start;        /* n_cells+1 */
  uint32_t *cell_tiles;
  uint32_t *stamp;           /* n scratch marks */
  uint32_t stamp_value;
} tsr_pattern_context;

tsr_status tsr_pattern_context_init(tsr_pattern_context *c, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_neighbour_graph *g, double tolerance_factor, tsr_error *err);
void tsr_pattern_context_free(tsr_pattern_context *c);

/* The image of tile x under (R, t): the lowest tile y of x's class, not flagged in `used`
 * (may be NULL), whose centroid and pose points are those of x mapped, within tol. UINT32_MAX
 * when none. lever: distance from the map's anchor (widens the tolerance by eps x lever). */
uint32_t tsr_pattern_map_tile(const tsr_pattern_context *c, const double R[9], const double t[3], uint32_t x,
                              double lever, const uint8_t *used);

/* Every instance of the reference set ref[0..k) (sorted, connected): the distinct tile sets
 * the candidate isometries carry it onto, in the order found (the reference itself first).
 * *tiles (n x k, correspondence order), *rot, *trans are malloc'ed. Errors: memory, and
 * TSR_ERR_RANGE beyond max_instances. */
tsr_status tsr_pattern_search(tsr_pattern_context *c, const uint32_t *ref, size_t k, size_t max_instances,
                              tsr_pattern *out, tsr_error *err);

/* Frequencies, σ filter, pattern graph under the root, closed and maximal flags, closed_only
 * filter, deterministic order; takes ownership of cand[0..n) (freed or moved into out). */
tsr_status tsr_patterns_finish(tsr_pattern *cand, size_t n, const tsr_pattern_options *o, int frequencies_known,
                               tsr_patterns *out, tsr_error *err);
void tsr_pattern_free_one(tsr_pattern *p);
/* The 1-patterns: one per verified class. */
tsr_status tsr_patterns_of_classes(const tsr_pattern_context *c, tsr_pattern **out, size_t *n, tsr_error *err);
/* Frequency of one pattern by MIS of its instances' overlap graph. */
tsr_status tsr_pattern_frequency(tsr_pattern *p, size_t n_tiles, const tsr_mis_options *mis, tsr_error *err);

#endif
