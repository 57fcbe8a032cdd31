/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The matching of single tiles under an isometry (thesis §8.3.4), shared by the local stage
 * (reference components) and the patterns above it (not a public API). A tile is described by
 * its centroid and pose points (tile_matcher.c says which); an isometry carries tile x onto
 * tile y when both are of one class and every pose point of x lands within the tolerance on one
 * of y's. */
#ifndef TESSERA_TILE_MATCHER_H
#define TESSERA_TILE_MATCHER_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/instancing.h"
#include "tessera/scene.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

/* The geometry every match uses. */
typedef struct tsr_tile_matcher {
  size_t n_tiles, n_classes;
  const tsr_instancing *in;
  const uint32_t *cls;       /* in->tiles[x].cls, gathered */
  double *centroid;          /* 3 n */
  double *tol;               /* base tolerance of each tile (factor x max(ε diag, floor)) */
  double factor;             /* that factor (tolerance_factor, 4 by default) */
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
} tsr_tile_matcher;

/* Builds the matcher of these tiles: centroids, pose points, tolerances (factor x the tile
 * tolerance), the centroid grid and G_N's adjacency (g may be NULL: no adjacency). Errors:
 * memory. Free with tsr_tile_matcher_free (also after a failed init). */
tsr_status tsr_tile_matcher_init(tsr_tile_matcher *c, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_neighbour_graph *g, double tolerance_factor, tsr_error *err);
void tsr_tile_matcher_free(tsr_tile_matcher *c);

/* The image of tile x under (R, t): the lowest tile y of x's class, not flagged in `used`
 * (may be NULL), whose centroid and pose points are those of x mapped, within tol. UINT32_MAX
 * when none. lever: distance from the map's anchor (widens the tolerance by eps x lever). */
uint32_t tsr_tile_matcher_image(const tsr_tile_matcher *c, const double R[9], const double t[3], uint32_t x,
                              double lever, const uint8_t *used);

/* Every pose point of tile x under (R, t) lies within tol of one of tile y's (1) or not (0). */
int tsr_tile_matcher_pose_match(const tsr_tile_matcher *c, const double R[9], const double t[3], uint32_t x, uint32_t y,
                                double tol);

#endif
