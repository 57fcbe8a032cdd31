/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared by the local stage's files (not a public API): the tile-level test every supporting
 * pair of a local symmetry passes (pair_support.c), so that a component's copy map is accepted
 * only when the local-symmetry stage would accept it as one cluster, and the joins after the
 * clustering (cluster_merge.c, large_group_join.c), which local_symmetries.c calls. */
#ifndef TESSERA_LOCAL_SYMMETRIES_INTERNAL_H
#define TESSERA_LOCAL_SYMMETRIES_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/scene.h"

/* τ_k: the tolerance of tile k, max(in->tolerance × its bounding-box diagonal, in->floor). */
double tsr_ls_tile_tolerance(const tsr_tiles *tiles, const tsr_instancing *in, uint32_t k);
/* The relative precision the tiles' frames are known to, which sets Γ's units
 * (tsr_meanshift_options_from_scene): eps itself for an input at full precision or in float32;
 * for a file written with a few decimals or significant digits (in->frame_floor > 0) the tile
 * tolerance relative to the tile's size, max(eps, frame_floor / d), d the bounding-box diagonal
 * that nine in ten of the tiles with a congruent partner reach. A tile's frame, fitted to its
 * rounded vertices, is off by about its tolerance over its size in angle, and a bandwidth below
 * that leaves every pair of such tiles in a mode of its own (a furniture scene written with 6
 * or 7 digits: every copy map rejected, Γ 300 times larger). The smallest tenth is left out so
 * that a few tiny tiles cannot widen the bandwidth for the whole scene. Float32 inputs keep eps:
 * on the Conference room, whose tiles reach down to 1e-5 of the scene, any wider bandwidth made
 * the reference and all-pairs mappings cut some groups of pairs differently
 * (tests/check_reference_mapping.py), so there the frames keep the thesis's units. */
double tsr_ls_frame_epsilon(const tsr_tiles *tiles, const tsr_instancing *in, double eps);
/* Half the bounding-box diagonal of tile k (the lever of a rotation error on its points). */
double tsr_ls_tile_radius(const tsr_tiles *tiles, uint32_t k);
/* Least-squares map x -> K x + t, K = sgn R (R a rotation, sgn = +1 proper, -1 improper),
 * taking a[k] onto b[k] for the k with use[k] (n entries; Horn 1987). When the used a[k] are
 * (nearly) collinear the rotation is not fixed by them: K is left as given and only t fitted.
 * K and t are in/out; nothing is written when no k is used. */
void tsr_ls_fit_map(const double (*a)[3], const double (*b)[3], const uint8_t *use, size_t n, int sgn, double K[9],
                    double t[3]);
/* min over G in the class group of |K - M_j G M_i^T|_F (√2 × the angle for small angles): how
 * far K is from the pair's own maps, i.e. from its points in Γ. Finite groups only. */
double tsr_ls_pair_rotation_gap(const tsr_instancing *in, const double K[9], uint32_t i, uint32_t j);
/* 1 when the pair (i, j) of congruent tiles is supported by x -> K x + t exactly as a cluster's
 * pair is: |K p_i + t - p_j| <= τ_i + τ_j, and some isometry M_j G M_i^T of the pair (G in
 * the class group; the class map alone for a continuous group) is within the same bound of K
 * on the tile's points (0.25 |K - M_j G M_i^T|_F × radius_i). p are the tiles' centroids. */
int tsr_ls_pair_supported(const tsr_tiles *tiles, const tsr_instancing *in, const double K[9], const double t[3],
                          uint32_t i, uint32_t j);
/* For a pair of tiles with a finite group: how far x -> K x + t is from supporting (i, j), as
 * max(|K p_i + t - p_j|, 0.25 |K - M_j G M_i^T|_F radius_i) / (τ_i + τ_j); supported iff <= 1.
 * What a consensus drops first (cluster_merge.c). */
double tsr_ls_pair_excess(const tsr_tiles *tiles, const tsr_instancing *in, const double K[9], const double t[3],
                          uint32_t i, uint32_t j);

/* A grid over points (cell edge `cell`): the key of p's cell (21 bits per axis, clamped) and
 * entries sorted by (key, item) (tsr_ls_cell_cmp, a qsort comparator). */
typedef struct {
  uint64_t key;
  uint32_t item;
} tsr_ls_cell_entry;
uint64_t tsr_ls_cell_key(const double p[3], double cell);
int tsr_ls_cell_cmp(const void *x, const void *y);
/* The entries of the 27 cells around p in the sorted grid[0..m): grid[begin[r] .. end[r]). */
void tsr_ls_cell_ranges(const tsr_ls_cell_entry *grid, size_t m, const double p[3], double cell, size_t begin[27],
                        size_t end[27]);

/* Joins to every local symmetry of out the pairs (i, j) of tiles with a large finite group
 * (TSR_LARGE_GROUP_ORDER) that it supports as a cluster's pair and that the mapping generates
 * (cc: the reference mapping's component classes, NULL for all-pairs; component: each tile's
 * component of the reduced graph); pairs stay sorted (large_group_join.c). */
tsr_status tsr_ls_join_large_groups(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_component_classes *cc,
                                    const uint32_t *component, tsr_local_symmetries *out, tsr_error *err);

/* The order of local symmetries (a qsort comparator on tsr_local_symmetry): proper first, more
 * pairs first, then by first pair, then by translation. */
int tsr_ls_item_cmp(const void *x, const void *y);
/* qsort order of (i, j) index pairs (uint32_t[2]): by i, then j. */
int tsr_ls_index_pair_cmp(const void *x, const void *y);

/* The clusters of mean shift that came out with fewer than min_pairs pairs (single pairs
 * included: left->items, any order) split by the components (component[i], component[j]) of
 * their pairs when component is not NULL, joined where one map supports every pair of both at
 * the tile level and their maps are within 3 bandwidths in Γ (cluster_merge.c); those that
 * reach min_pairs are moved to out (out->items grown through *cap, unsorted). origin: the point
 * Γ's translations are measured from; eps_t, eps_q: the mean shift's translation and rotation
 * bandwidths. left is reordered and its moved items emptied (the caller frees left).
 * Errors: TSR_ERR_MEMORY (both lists left valid for freeing). */
tsr_status tsr_ls_merge_leftovers(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *component,
                                  const double origin[3], double eps_t, double eps_q, int min_pairs,
                                  tsr_local_symmetries *left, tsr_local_symmetries *out, size_t *cap, tsr_error *err);

#endif
