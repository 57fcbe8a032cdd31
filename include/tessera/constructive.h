/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the constructive symmetry algorithm (thesis §4.5.3–4.5.4).
 *
 * The symmetries of a shape made of tiles, from the groups, classes and positions of the tiles
 * alone: every isometry L about the composite centroid g that maps each tile onto a tile of the
 * same congruence class, the tiles being permuted one to one. The per-tile groups, classes and
 * representative-to-tile maps come from tsr_instancing_compute (§4.5.1–4.5.2).
 *
 * Candidates (complete, so no candidate is missed and none needs a d_A on the whole shape):
 *  - when two tile "anchors" are not parallel — an anchor is a tile's offset o_k = g_k - g
 *    (its image must be the offset of the image tile) or the axis of a tile with a continuous
 *    group (its image must be ± the axis of the image tile) — every symmetry is fixed by the
 *    images of the two anchors up to the mirror through their plane: two candidates per
 *    consistent pair of image tiles (lengths and angle preserved);
 *  - otherwise, when some tile has a finite group, from that tile's maps (Property 4, eq. 4.11):
 *    L = M_a' G M_a^-1 for every image tile a' of its class and every G of the representative's
 *    group, kept when L o_a = o_a';
 *  - otherwise every anchor lies on one line u (or there is none): the group is continuous,
 *    revolution about u (or all rotations), and the mirrors, half-turns and inversion it also
 *    holds are tested with one representative each.
 * Each candidate is then checked tile by tile (the pruning of §4.5.3: a branch ends at the first
 * tile that has no image): tile k goes to an unused tile j of its class with L o_k = o_j, and
 * M_j^-1 L M_k must be an element of the representative's group (membership in a finite group by
 * matrix comparison; in a continuous group by the coset of its axis). A vertex of tile k then
 * moves by at most |L o_k - o_j| + |L - M_j G M_k^-1| r_k from its image, which is the
 * element's reported distance; it must stay within the tolerance.
 *
 * Zero-area tiles take no part (they carry no surface). Matrices are 3x3 row-major, acting on
 * s - g. */
#ifndef TESSERA_CONSTRUCTIVE_H
#define TESSERA_CONSTRUCTIVE_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/instancing.h"
#include "tessera/status.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tsr_constructive_options {
  double tolerance;    /* ε relative to the composite's bounding-box diagonal; 0 = 1e-6 */
  size_t max_elements; /* cap on the listed group; 0 = 4096 */
} tsr_constructive_options;

typedef struct tsr_constructive_stats {
  size_t n_tiles;          /* tiles taking part (non-zero area) */
  size_t n_candidates;     /* candidate isometries examined */
  size_t n_tile_tests;     /* tile-to-tile mapping tests (the explored branches) */
  const char *method;      /* "anchor pairs", "tile maps" or "continuous" */
  double time_s;
} tsr_constructive_stats;

/* The group of the tiles `subset[0..n)` (all tiles when subset == NULL) taken as one shape.
 * `in` must be the instancing of these tiles (classes, groups, class maps, tile centroids
 * in->tiles[k].t); `tiles` gives the areas and bounds.
 * out is filled like tsr_symmetry_detect's result (group name, order, elements with kind,
 * axis, angle, fold and distance, centroid, diagonal, tolerance; closed = 1; the frame has e3
 * on the principal axis). stats may be NULL. Errors: TSR_ERR_ARGUMENT (no tile with area),
 * TSR_ERR_MEMORY, TSR_ERR_RANGE (more than max_elements elements). */
tsr_status tsr_constructive_symmetry(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *subset, size_t n,
                                     const tsr_constructive_options *options, tsr_symmetry *out,
                                     tsr_constructive_stats *stats, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
