/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Symmetry candidates taken from the shape itself, and their refinement on it (internal to the
 * symmetry stage; see sym_geometry.c). */
#ifndef TSR_SYM_GEOMETRY_H
#define TSR_SYM_GEOMETRY_H

#include <stddef.h>
#include <stdint.h>

/* A static kd-tree over n points (3 doubles each, not copied: they must outlive the tree),
 * balanced by median splits on the axis depth % 3 (implicit layout: the node of the range
 * [lo, hi) is its middle element). */
typedef struct tsr_kdtree {
  const double *points;
  size_t n;
  uint32_t *order; /* n point indices in tree layout */
} tsr_kdtree;

/* 0, or -1 when out of memory (then *t is zeroed). */
int tsr_kdtree_build(tsr_kdtree *t, const double *points, size_t n);
void tsr_kdtree_free(tsr_kdtree *t);
/* Index of the point nearest to q (the lowest index among exact ties) and its squared distance,
 * among the points closer than sqrt(max_d2) (INFINITY: all); SIZE_MAX when there is none. */
size_t tsr_kdtree_nearest(const tsr_kdtree *t, const double q[3], double max_d2, double *d2);

/* Refines the orthogonal matrix M (about the origin of the points) on the point set: every one
 * of at most `max_samples` sample points p (a fixed golden-ratio stride) is matched with the
 * point nearest to M p; matches farther than `cut` are dropped; the orthogonal matrix with the
 * determinant of M that best maps the samples onto their matches (least squares, the Kabsch /
 * orthogonal Procrustes solution) replaces M; three rounds. The result is then snapped to the
 * element its classification at `angle_tol` turns names (tsr_sym_classify_tol): the identity or
 * the inversion, a mirror through the refined plane, or a rotation (rotoreflection) about the
 * refined axis by the simplest fraction of a turn within angle_tol of the refined angle (the
 * refined matrix itself when no fraction with a denominator up to 100000 is that close). Writes
 * out and returns 1 when at least 4 matches held in every round and M has an axis (is not the
 * identity or the inversion), else 0. */
int tsr_refine_isometry(const tsr_kdtree *t, const double M[9], double cut, size_t max_samples, double angle_tol,
                        double out[9]);

/* Candidate axes from the shape's own points (thesis §4.4.1 takes them from the moments only).
 * Any symmetry about the centre permutes the points that share a rotation-invariant signature:
 * the distance from the centre (within `tol_r`, chained) and a second invariant key (within
 * `tol_key`: the vertex valence, a triangle's perimeter). The points of a small class of this
 * kind lie on symmetry axes more often than not (the 12 vertices of an icosahedron on its 5-fold
 * axes, a face centre on the axis of the face). The classes are ranked by size (smallest first,
 * points closer than 4·tol_r to the centre skipped), and from each of the first `max_classes`
 * up to `per_class` directions (unit, pairwise non-parallel within 1e-3 rad) are written to
 * out (3 doubles each, room for cap). Returns the number written, or -1 when out of memory. */
int tsr_shell_directions(const double *points, const double *keys, size_t n, double tol_r, double tol_key, int max_classes,
                         int per_class, double *out, int cap);

#endif
