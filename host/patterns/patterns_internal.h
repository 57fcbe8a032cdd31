/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared by instances.c, patterns.c and agglomerative.c (not a public API): the search for the
 * instances of a tile set, a hash set of tile sets, and the common final steps. The matching of
 * single tiles under an isometry is the local stage's (tile_matcher.h). */
#ifndef TESSERA_PATTERNS_INTERNAL_H
#define TESSERA_PATTERNS_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/patterns.h"
#include "tile_matcher.h"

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

/* Every instance of the reference set ref[0..k) (sorted, connected): the distinct tile sets
 * the candidate isometries carry it onto, in the order found (the reference itself first).
 * *tiles (n x k, correspondence order), *rot, *trans are malloc'ed. Errors: memory, and
 * TSR_ERR_RANGE beyond max_instances. */
tsr_status tsr_pattern_search(tsr_tile_matcher *c, const uint32_t *ref, size_t k, size_t max_instances,
                              tsr_pattern *out, tsr_error *err);
/* The same, also trying the n_extra maps x -> extra_R[i] x + extra_t[i] after the anchor's (the
 * maps that carried the reference onto another set when it was grown). */
tsr_status tsr_pattern_search_with(tsr_tile_matcher *c, const uint32_t *ref, size_t k, size_t max_instances,
                                   const double (*extra_R)[9], const double (*extra_t)[3], size_t n_extra,
                                   tsr_pattern *out, tsr_error *err);

/* Frequencies, σ filter, pattern graph under the root, closed and maximal flags, closed_only
 * filter, deterministic order; takes ownership of cand[0..n) (freed or moved into out). */
tsr_status tsr_patterns_finish(tsr_pattern *cand, size_t n, const tsr_pattern_options *o, int frequencies_known,
                               tsr_patterns *out, tsr_error *err);
void tsr_pattern_free_one(tsr_pattern *p);
/* The 1-patterns: one per verified class. */
tsr_status tsr_patterns_of_classes(const tsr_tile_matcher *c, tsr_pattern **out, size_t *n, tsr_error *err);
/* Frequency of one pattern by MIS of its instances' overlap graph. */
tsr_status tsr_pattern_frequency(tsr_pattern *p, size_t n_tiles, const tsr_mis_options *mis, tsr_error *err);

#endif
