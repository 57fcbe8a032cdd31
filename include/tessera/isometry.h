/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — isometries between congruent shapes (thesis §4.5.3 Property 4, §8.3.3).
 *
 * A shape here is a tile (or a set of tiles) with its moments and centroid. An isometry maps
 * shape A onto shape B: q = M (p - g_A) + g_B with M orthogonal (det +1 proper, det -1 a mirrored
 * copy). One *seed* M comes from matched labelled critical directions of the moment functions:
 * M^{2p}_B(M ω) = M^{2p}_A(ω), so critical directions map onto critical directions with the
 * same value (a rotation-invariant label). Two non-parallel matched directions fix M up to a
 * reflection; every candidate is verified on the shapes. By Property 4, all maps A -> B are
 * then M·G for G in A's symmetry group.
 *
 * Shapes with a continuous group get a documented canonical choice (§8.3.3, Theorem 9):
 *  - revolution (C∞v, D∞h): the shortest rotation taking A's axis to B's axis (q0 of Theorem 9);
 *    the set of all maps is that rotation followed by any rotation about B's axis (and, for
 *    D∞h, composed with the half-turns perpendicular to it) — tsr_isometry_family;
 *  - spherical (K, Kh): the identity rotation; the set of all maps is every rotation.
 * Mesh-level matching (tsr_mesh_match) decides whether an isometry maps A's triangles onto B's
 * one to one: what lossless instancing needs (re-meshed copies are congruent but not instances
 * of the same mesh). */
#ifndef TESSERA_ISOMETRY_H
#define TESSERA_ISOMETRY_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Candidate linear parts M (3x3 row-major, orthogonal) mapping shape A onto shape B, both
 * given by one shape's moment coefficient vector (tessera/moments.h layout, orders 2..2P):
 * from the critical directions of order 2p (p = 1: the eigenvectors of the quadratic form;
 * higher p: tsr_moment_critical_points), matched by label within label_tol (relative) and by
 * angle within angle_tol (radians), with every sign and both handednesses. Returns the number
 * written to out (at most cap); 0 when the order gives fewer than two usable directions (then
 * *n_axes = 1 means one isolated direction was matched: out[0..] map A's axis onto B's). */
int tsr_isometry_candidates(const double *coeffs_a, const double *coeffs_b, int P, int p, double label_tol,
                            double angle_tol, double (*out)[9], int cap, int *n_axes);

/* The same in two steps, for one shape A matched against many shapes B: A's labelled critical
 * directions of order 2p, computed once (tsr_isometry_labels: at most
 * min(cap, TSR_ISOMETRY_MAX_LABELS) written to out, their number returned; a pure function of
 * the arguments), then the candidates against each B (tsr_isometry_candidates_labelled, with A's
 * coefficients, labels and count; same contract and the very same output as
 * tsr_isometry_candidates given the same label_tol). */
enum { TSR_ISOMETRY_MAX_LABELS = 512 };
typedef struct tsr_labelled_direction {
  double d[3];  /* unit critical direction */
  double value; /* the moment function there: the label an isometry preserves */
  int mult;     /* directions of the same shape with the same label (within label_tol) */
} tsr_labelled_direction;
int tsr_isometry_labels(const double *coeffs, int p, double label_tol, tsr_labelled_direction *out, int cap);
int tsr_isometry_candidates_labelled(const double *coeffs_a, const tsr_labelled_direction *labels_a, int n_labels_a,
                                     const double *coeffs_b, int p, double label_tol, double angle_tol, double (*out)[9],
                                     int cap, int *n_axes);

/* A shape's mesh for mesh-level matching: distinct (welded) vertices relative to the shape's
 * centroid and triangles as indices into them. */
typedef struct tsr_mesh_shape {
  size_t n_vertices;
  double *positions;     /* 3*n_vertices, centred */
  size_t n_triangles;
  uint32_t *triangles;   /* 3*n_triangles local vertex indices */
  uint32_t *soup_triangle; /* n_triangles: the soup triangle each one is */
  double centroid[3];
  double radius;         /* max |p| */
} tsr_mesh_shape;
void tsr_mesh_shape_free(tsr_mesh_shape *m);

/* Lookup structures of a mesh shape: a spatial hash of its vertices (cell size 4·tol) and a
 * hash of its oriented triangles (corner cycles). */
typedef struct tsr_mesh_index tsr_mesh_index;
tsr_status tsr_mesh_index_build(const tsr_mesh_shape *m, double tol, tsr_mesh_index **out, tsr_error *err);
void tsr_mesh_index_free(tsr_mesh_index *v);

/* Whether M maps every vertex of A within tol of a distinct vertex of B and every triangle of A
 * onto a triangle of B with the same orientation (its corners in the same cyclic order when
 * det M > 0, in reversed order when det M < 0: the winding rule of glTF, under which a mirrored
 * instance keeps its faces' fronts), one to one, with equal counts. Returns the
 * largest vertex deviation, or -1 when it does not. When it does and tri_map is not NULL,
 * tri_map[i] = the triangle of B that triangle i of A lands on; corner_map (may be NULL) gets
 * for each corner k of triangle i the corner of tri_map[i] it lands on (3*n_triangles). */
double tsr_mesh_match(const tsr_mesh_shape *a, const tsr_mesh_shape *b, const tsr_mesh_index *b_index,
                      const double M[9], double tol, uint32_t *tri_map, uint8_t *corner_map);
/* The same under x -> M x + t (t: 3 values; tsr_mesh_match is t = 0, to the bit): A's vertices
 * placed in B's coordinates, e.g. a stored mesh drawn by a composed map against a tile centred
 * on its own centroid. */
double tsr_mesh_match_placed(const tsr_mesh_shape *a, const tsr_mesh_shape *b, const tsr_mesh_index *b_index,
                             const double M[9], const double t[3], double tol, uint32_t *tri_map, uint8_t *corner_map);

#ifdef __cplusplus
}
#endif
#endif
