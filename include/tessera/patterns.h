/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — frequent and closed geometric patterns of a scene (thesis ch. 8: §8.1 definitions,
 * §8.2 the agglomerative approach, §8.3.4 patterns from the local symmetries, Algorithm 5).
 *
 * A pattern is a connected set of tiles of the neighbourhood graph G_N (tessera/scene.h) known
 * up to an isometry (proper or mirrored): its instances are the tile sets congruent to its
 * reference instance (instance 0), tile by tile (same verified congruence class, and the
 * isometry carries each tile onto its image as a surface: its centroid and the orbit of a
 * generic point under the tile's group, or its axis for revolution tiles, land within the
 * tolerance). The frequency is the size of a maximum independent set of the overlap graph of
 * the instances (tessera/independent_set.h); a pattern is σ-frequent when it is >= σ, closed
 * when no σ-frequent pattern containing it has the same frequency, maximal when none contains it.
 *
 * Two methods:
 *   symmetry       (host/patterns/instances.c + patterns.c) from each local symmetry T and each of
 *                  its supporting tile pairs (i, T(i)), the instance pair grown along G_N
 *                  (a neighbour k joins when T carries k onto a congruent tile, §8.3.4); the
 *                  grown sets of every cluster are grouped by congruence (Property 8), every
 *                  pattern's instances completed by a search of the scene for its reference
 *                  (anchor-tile maps, then the maps that grew the set, held to each tile's own
 *                  tolerance; so the frequencies do not depend on which clusters happened to
 *                  hold which copies); single tiles are the 1-patterns.
 *   agglomerative  (host/patterns/agglomerative.c) depth-first traversal of the lattice of
 *                  connected tile sets from the frequent 1-patterns, one-tile extensions of every
 *                  instance, each (k+1)-pattern expanded only from its generating parent
 *                  (§8.2.2), exact frequencies (Algorithms 1 and 2); closed_only swaps lines 6
 *                  and 8 of Algorithm 2 (§8.2.4).
 * Both then build the pattern graph (P ⊂ P' iff an instance of P lies in the reference instance
 * of P', transitive reduction kept as `includes`) under a root of frequency 1 standing for the
 * whole scene and mark closed (Algorithm 5) and maximal patterns.
 *
 * Conventions: 3x3 row-major matrices, maps x ↦ R x + t in the input's coordinates. Output
 * order is deterministic (by size, then by the reference's sorted tile list). */
#ifndef TESSERA_PATTERNS_H
#define TESSERA_PATTERNS_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/independent_set.h"
#include "tessera/instancing.h"
#include "tessera/scene.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tsr_pattern_method { TSR_PATTERNS_SYMMETRY = 0, TSR_PATTERNS_AGGLOMERATIVE = 1 } tsr_pattern_method;

typedef struct tsr_pattern {
  size_t n_tiles;            /* tiles of every instance */
  size_t n_instances;        /* all instances, overlapping ones included */
  uint32_t *tiles;           /* n_instances x n_tiles: instance r's tiles, tiles[r*n_tiles + q] is the
                                image of the reference's q-th tile (the reference, r = 0, is sorted) */
  double (*rotation)[9];     /* n_instances: R of the map from the reference onto instance r */
  double (*translation)[3];  /* n_instances: t */
  size_t frequency;          /* maximum number of pairwise disjoint instances */
  int exact_frequency;       /* the independent set was solved exactly */
  int closed, maximal;
  size_t n_includes;
  uint32_t *includes;        /* indices (into tsr_patterns.items) of the direct sub-patterns */
} tsr_pattern;

typedef struct tsr_pattern_options {
  int sigma;                 /* frequency threshold; 0 = 2 */
  int closed_only;           /* keep only the closed patterns in the output */
  double time_limit_s;       /* agglomerative: stop with TSR_ERR_RANGE past this wall time; <= 0 none */
  double tolerance_factor;   /* a tile matches within this many of its tolerances
                                (max(ε x tile diagonal, floor)), plus ε per unit of
                                distance from the anchor tile; 0 = 4 (the near misses of the
                                generator lie at 10 tolerances) */
  size_t max_instances;      /* per pattern; 0 = 2^20 (TSR_ERR_RANGE beyond) */
  tsr_mis_options mis;       /* exact_max_vertices 0 and budget 0: the defaults of
                                tessera/independent_set.h */
} tsr_pattern_options;

typedef struct tsr_patterns {
  tsr_pattern_method method;
  int sigma;
  size_t n;                  /* patterns listed (σ-frequent; only the closed ones with closed_only) */
  tsr_pattern *items;
  size_t n_frequent, n_closed, n_maximal;
  size_t n_candidates;       /* symmetry: grown instance pairs; agglomerative: patterns evaluated */
  size_t n_inexact;          /* patterns whose frequency is not exact */
  double time_instances_s, time_frequency_s, time_graph_s;
} tsr_patterns;

/* The symmetry method (above) from the local symmetries ls computed on these tiles.
 * Errors: TSR_ERR_ARGUMENT (sizes differ), TSR_ERR_MEMORY, TSR_ERR_RANGE (max_instances). */
tsr_status tsr_patterns_symmetry(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_local_symmetries *ls,
                                 const tsr_pattern_options *options, tsr_patterns *out, tsr_error *err);

/* The agglomerative method on the neighbourhood graph g. Errors: TSR_ERR_ARGUMENT,
 * TSR_ERR_MEMORY, TSR_ERR_RANGE (time limit reached: the message says so and after how many
 * patterns; or max_instances). On failure *out is zeroed. */
tsr_status tsr_patterns_agglomerative(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                      const tsr_pattern_options *options, tsr_patterns *out, tsr_error *err);

void tsr_patterns_free(tsr_patterns *p);

#ifdef __cplusplus
}
#endif
#endif
