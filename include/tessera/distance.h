/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the verification distance of a candidate isometry (thesis §4.4.3, eq. 4.8).
 *
 *   d_M(S, R) = max over the mesh vertices p of S of  min over q in the SURFACE of R of |p - q|
 *   d_A(S)    = max(d_M(S, A S), d_M(A S, S))
 *
 * Because A is an isometry both terms are queries against the one surface S:
 *   d_M(A S, S) = max_p dist(A p, S)        d_M(S, A S) = max_p dist(A^-1 p, S)
 * and the same machinery checks that an isometry J maps a shape X onto a shape Y:
 *   max(max_x dist(J x, Y), max_y dist(J^-1 y, X))      (tsr_isometry_distances).
 *
 * The surface is a set of triangles held in a bounding-volume hierarchy (tsr_bvh, built on the
 * host by host/symmetry/bvh.c: binned surface-area heuristic, leaves of at most 4 triangles by default,
 * a guaranteed depth bound). A distance is the exact distance from a point to the nearest
 * triangle: the BVH is traversed nearest child first with an explicit stack and pruned by the
 * distance to each node's box, and every triangle reached is measured with an exact
 * closest-point routine that follows the Voronoi-region construction of C. Ericson, "Real-Time
 * Collision Detection" (2005), §5.1.5 (tsr_point_triangle_distance). The OpenCL kernel
 * (kernels/distance.cl) runs one work-item per (point, transform) pair; the C reference (OpenMP
 * over the pairs) is the same algorithm.
 *
 * Transforms: 12 doubles each, row-major 3x3 M followed by t; a point p maps to q = M p + t.
 * Nothing here requires M to be orthogonal except where a function inverts it (tsr_isometry_*,
 * tsr_symmetry_*), which check |M^T M - I| <= 1e-6 entrywise and use M^-1 = M^T.
 *
 * Coordinates: a BVH stores its triangles and points relative to the `origin` given to
 * tsr_bvh_build (positions - origin; NULL = the zero vector). Every query point and transform
 * passed with a BVH is in those local coordinates. Pass the shape's centre as the origin to get
 * the "A about the centre" convention of the symmetry search and full precision far from the
 * scene origin.
 *
 * Accuracy (double precision throughout, on the host and on the device): for a triangle whose
 * smallest height h is not tiny against its longest edge l, the computed distance is within a
 * few units of 2^-53 x (l + |p - triangle|) x l/h of the exact distance from the (rounded) query
 * point — about 1e-15 relative to the shape size for well-shaped triangles, and at worst
 * ~1.5e-8 x l for slivers near the degeneracy threshold (h/l ~ 1e-8): a triangle with
 * |n| <= 1e-8 l^2 (n the doubled-area normal) is measured as the union of its three edges, which
 * is exact for zero-area triangles (segments, points) and off by at most h otherwise. The
 * transformed point M p + t carries a rounding error of ~1e-16 x |p|. The kernel and the
 * reference perform the same operations in the same order (the kernel disables FP contraction)
 * and normally agree bit for bit; the tests allow 1e-12 relative to the shape size. Pruning by
 * box distance is exact up to rounding (a box is never pruned unless its computed distance is
 * at least the best distance found).
 *
 * Inputs must be finite: tsr_bvh_build rejects non-finite vertices of included triangles, and
 * the dispatch functions reject non-finite points and transforms (TSR_ERR_NONFINITE). The
 * reference functions do not check; a non-finite input then gives NaN or an arbitrary value in
 * that output only (never undefined behaviour).
 *
 * Threads: every function is reentrant; a tsr_bvh is read-only after tsr_bvh_build and may be
 * shared between threads. No global state. */
#ifndef TESSERA_DISTANCE_H
#define TESSERA_DISTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The largest number of nodes on a root-to-leaf path. The kernel's traversal stack has this
 * many entries; tsr_bvh_build guarantees the bound (it switches to median splits when a branch
 * gets deep), so every triangle count the builder accepts (< 2^31) fits. */
enum { TSR_BVH_MAX_DEPTH = 64, TSR_BVH_MAX_LEAF = 16 };

typedef struct tsr_bvh_options {
  int max_leaf; /* triangles per leaf at most, 1..TSR_BVH_MAX_LEAF; 0 = 4 */
  int bins;     /* SAH bins per axis, 2..64; 0 = 16 */
} tsr_bvh_options;

/* A bounding-volume hierarchy over a set of triangles, stored flat (as the kernel reads it).
 *
 * Node k: bounds[6k..6k+5] = lo x, y, z, hi x, y, z (the exact min/max of its triangles'
 * corners); info[2k] and info[2k+1] = for an inner node (info[2k+1] == 0): its first child c
 * (its children are c and c+1, both > k); for a leaf (info[2k+1] = count, 1..max_leaf): its
 * triangles are leaf-order triangles info[2k] .. info[2k]+count-1. Node 0 is the root.
 * Leaf-order triangle i has corners corners[9i..9i+8] (a, b, c as in the soup) and soup
 * triangle id triangle_ids[i].
 *
 * Query points: points (3*n_points) are the distinct vertices of the included triangles,
 * deduplicated by vertex index (not by position: two vertices at the same position are two
 * points), in ascending vertex index, relative to origin; point_vertex[i] is the vertex index
 * of point i. These are the "mesh vertices of S" of eq. 4.8.
 *
 * Everything is owned by the struct and released by tsr_bvh_free. Same input and options give
 * an identical BVH (deterministic, single-threaded build). */
typedef struct tsr_bvh {
  size_t n_nodes;
  double *bounds;          /* 6*n_nodes */
  uint32_t *info;          /* 2*n_nodes */
  size_t n_triangles;      /* included triangles (with repetitions, if the id list repeats) */
  double *corners;         /* 9*n_triangles, leaf order */
  uint32_t *triangle_ids;  /* n_triangles, leaf order */
  size_t n_points;
  double *points;          /* 3*n_points */
  uint32_t *point_vertex;  /* n_points */
  double origin[3];        /* subtracted from every position */
  double lo[3], hi[3];     /* bounds of the included triangles (local coordinates) */
  double diagonal;         /* |hi - lo| */
  int depth;               /* nodes on the longest root-to-leaf path, <= TSR_BVH_MAX_DEPTH */
  int max_leaf;            /* the leaf bound it was built with */
  /* A hashed uniform grid over the same triangles, for the queries that may stop early: the
   * cell holding q is searched first, and a triangle within the stop distance found there ends
   * the query without a traversal. On flat or finely re-meshed surfaces many sliver boxes
   * overlap every point, and the traversal visited about ten leaves before meeting the triangle
   * under the point; the cell holds it directly. Cell c = floor((q - grid_lo) / grid_cell) per
   * axis, 0 <= c < 2^21, key c0 | c1 << 21 | c2 << 42, slot = tsr_grid_hash(key) & (grid_cap-1)
   * with linear probing; slot s is grid_slots[2s] = the cell's key (UINT64_MAX = empty) and
   * grid_slots[2s+1] = count << 32 | first: its leaf-order triangles are grid_tris[first ..
   * first+count), every triangle whose bounding box meets the cell (those with boxes of more
   * than 8 cells only where they pass near it; see host/symmetry/bvh.c), larger ones first. grid_cap = 0: no grid (fewer than 256
   * triangles). Results never depend on the grid. */
  size_t grid_cap;
  uint64_t *grid_slots;    /* 2*grid_cap */
  uint32_t *grid_tris;     /* n_grid_entries */
  size_t n_grid_entries;
  double grid_lo[3], grid_cell;
} tsr_bvh;

/* The slot hash of a grid cell key (the kernel computes the same). */
static inline uint64_t tsr_grid_hash(uint64_t z) {
  z ^= z >> 33;
  z *= 0xff51afd7ed558ccdull;
  z ^= z >> 33;
  z *= 0xc4ceb9fe1a85ec53ull;
  z ^= z >> 33;
  return z;
}

/* Builds the BVH of the triangles `ids` (n_ids soup triangle ids < n_triangles; NULL = all
 * n_triangles triangles in order) of the soup (positions: 3*n_vertices doubles, triangles:
 * 3*n_triangles vertex indices). Degenerate triangles (zero area: segments or points) may be
 * included; distances to them are well defined. A repeated id includes the triangle twice
 * (harmless). `origin` (NULL = 0) is subtracted from every position; `options` may be NULL.
 * On success *out owns the arrays; on failure *out is zeroed (nothing to free).
 * Errors: TSR_ERR_ARGUMENT (NULL arrays, bad options), TSR_ERR_EMPTY (no triangle),
 * TSR_ERR_RANGE (an id >= n_triangles, a vertex index >= n_vertices, more than 2^31-1
 * triangles, or — never expected — the depth bound), TSR_ERR_NONFINITE (a used vertex or the
 * origin is NaN/inf), TSR_ERR_MEMORY. */
tsr_status tsr_bvh_build(const double *positions, size_t n_vertices, const uint32_t *triangles, size_t n_triangles,
                         const uint32_t *ids, size_t n_ids, const double origin[3], const tsr_bvh_options *options,
                         tsr_bvh *out, tsr_error *err);
/* Frees the arrays and zeroes *bvh. Safe on a zeroed struct and on NULL. */
void tsr_bvh_free(tsr_bvh *bvh);

/* Exact distance from p to the closed triangle abc (any shape: a zero-area triangle is the
 * segment or point it spans). When `closest` is not NULL it receives the closest point of the
 * triangle. Voronoi regions after Ericson §5.1.5: the face region is decided by the signs of
 * the three edge planes and measured along the normal; vertex and edge regions by clamped
 * projection onto the edges. Accuracy as in the file comment. */
double tsr_point_triangle_distance(const double p[3], const double a[3], const double b[3], const double c[3],
                                   double closest[3]);

/* The C reference: out[j*n_points + i] = distance from M_j p_i + t_j to the surface of
 * `target` for every point i < n_points (3 doubles each) and transform j < n_transforms
 * (12 doubles each). OpenMP over the pairs with `threads` threads (0 = all cores).
 * `out` holds n_transforms*n_points doubles. The points are processed in Morton order of
 * their bounding box (consecutive queries close in space share cached BVH nodes: about 2x on
 * large meshes); that order is a temporary array of 4 + 32 bytes per point, and when it cannot
 * be allocated the input order is used. Results never depend on the order. */
void tsr_point_distance_reference(const tsr_bvh *target, const double *points, size_t n_points,
                                  const double *transforms, size_t n_transforms, int threads, double *out);

/* The same on a device: the kernel on an OpenCL device, the reference with the device's
 * threads otherwise (device NULL = reference, 1 thread). Large jobs run in batches of at most
 * 2^23 pairs (64 MiB of output) per launch; the BVH, the points (in the Morton order of the
 * reference; results are scattered back) and the transforms are uploaded once per call. The environment variable TESSERA_DISTANCE_BATCH (pairs per launch, >= 1)
 * overrides the batch size (for tests). out as above.
 * Errors: TSR_ERR_ARGUMENT (NULL), TSR_ERR_NONFINITE (a point or transform), TSR_ERR_MEMORY
 * (a buffer larger than the device allows), TSR_ERR_OPENCL (names the failing call). */
tsr_status tsr_point_distance(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                              const double *transforms, size_t n_transforms, double *out, tsr_error *err);

/* out_max[j] = max over i of the distance from M_j p_i + t_j to the surface of `target` (the
 * d_M term of eq. 4.8); 0 when n_points == 0. Exact like tsr_point_distance: a point's
 * traversal stops early once it is certainly closer than a lower bound of the maximum (the
 * exact distances of 32 sample points per transform, and on the host also the running maximum),
 * which never changes the maximum. On the device when it is OpenCL. Errors as above. */
tsr_status tsr_max_distance(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                            const double *transforms, size_t n_transforms, double *out_max, tsr_error *err);

/* ---- cheap early-exit tests on the host (for rejecting wrong candidates) ------------------- */

/* 1 when some triangle of `target` is within eps of q (eps >= 0), else 0. Nodes farther than
 * eps (inflated by 1e-9 relative, so rounding never prunes a qualifying triangle) are skipped
 * and the search stops at the first triangle within eps: much cheaper than the distance when
 * the answer is 0 or the surface is close. Agrees with the reference distance d: 1 whenever
 * d <= eps, 0 whenever d > eps, up to the rounding of d. NaN q or eps gives 0. */
int tsr_point_within(const tsr_bvh *target, const double q[3], double eps);

/* 1 when every one of the first min(max_points, n_points) points (max_points 0 = all) in a
 * fixed pseudo-random order lies within eps of `target` after the transform (q = M p + t),
 * 0 at the first point that does not. The order is the permutation i_k = (k * s) mod n_points
 * with s the odd number nearest 0.618 n_points coprime with n_points (a golden-ratio stride that
 * spreads consecutive samples over the vertex list); it depends only on n_points. No false
 * rejection: a transform whose tested points all have distance <= eps passes. 1 for
 * n_points == 0. Host only, one thread. */
int tsr_transform_fits(const tsr_bvh *target, const double *points, size_t n_points, const double transform[12],
                       double eps, size_t max_points);

/* The two-sided version for a symmetry candidate A of `shape`: tests A p and A^-1 p for the
 * same sample of points (alternately), 0 at the first miss. A must be orthogonal (0 if not).
 * A 1 means d_A <= eps is still possible; 0 means d_A > eps for certain. */
int tsr_symmetry_fits(const tsr_bvh *shape, const double *points, size_t n_points, const double A[12], double eps,
                      size_t max_points);

/* ---- d_A and the two-shape version -------------------------------------------------------- */

/* inv = the inverse of the isometry A (orthogonal M): (M^T, -M^T t). Returns 0, or -1 (inv
 * untouched) when |M^T M - I| > 1e-6 entrywise or an entry is not finite. */
int tsr_isometry_inverse(const double A[12], double inv[12]);

/* d_A = max(d_M(S, A S), d_M(A S, S)) for the shape S = `shape` with mesh vertices `points`
 * (normally shape->points and shape->n_points), computed as max(max_p dist(A p, S),
 * max_p dist(A^-1 p, S)). A (12 doubles) is about the origin of the BVH's local coordinates
 * (the caller centres: build the BVH with the shape's centre as origin). The batch version
 * takes n_candidates transforms (12 doubles each) and writes d_out[k]; both terms of every
 * candidate run in one kernel call. Errors as tsr_point_distance, plus TSR_ERR_ARGUMENT when
 * a candidate is not orthogonal (the message names it). */
tsr_status tsr_symmetry_distance(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                 const double A[12], double *d_A, tsr_error *err);
tsr_status tsr_symmetry_distances(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                  const double *A, size_t n_candidates, double *d_out, tsr_error *err);
/* d_A resolved down to `resolution` only: d_out = max(d_A, resolution) exactly (a query stops
 * at the first surface point within the resolution, which cannot raise the maximum), for the
 * verification of candidates where distances far below the tolerance need no digits. */
tsr_status tsr_symmetry_distance_resolved(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                          const double A[12], double resolution, double *d_A, tsr_error *err);

/* For isometries J_k (12 doubles each) from the local coordinates of shape X to those of shape
 * Y: d_out[k] = max(max over x_points of dist(J_k x, Y), max over y_points of dist(J_k^-1 y, X)),
 * 0 when J_k maps X exactly onto Y. With X == Y this is d_A. Errors as above. */
tsr_status tsr_isometry_distances(tsr_device *device, const tsr_bvh *X, const double *x_points, size_t n_x,
                                  const tsr_bvh *Y, const double *y_points, size_t n_y, const double *J,
                                  size_t n_candidates, double *d_out, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
