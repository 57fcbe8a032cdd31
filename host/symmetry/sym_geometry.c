/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Symmetry candidates from the shape itself and their refinement on it (beyond thesis §4.4).
 *
 * The thesis takes candidate axes from the moment functions only (§4.4.1) and their parameters
 * from the rotated coefficients (§4.4.2). Both are exact for exact input, but a file written with
 * few digits perturbs the moments by about the rounding, and what the moments then say about a
 * nearly isotropic shape (a geodesic sphere: every order almost constant) or a fold above 2P is
 * noise. The shape's own points say more: a symmetry about the centre permutes the vertices (and
 * the face centres) that share a rotation-invariant signature, so small classes of such points
 * lie on the axes (tsr_shell_directions), and a candidate that is nearly right is pulled onto the
 * shape by matching each vertex with the vertex nearest to its image and solving the orthogonal
 * Procrustes problem (W. Kabsch, "A solution for the best rotation to relate two sets of
 * vectors", Acta Cryst. A32, 1976), with the SVD of the 3x3 correlation obtained from the
 * eigen-decomposition of HᵀH. Whether a refined candidate is a symmetry is still decided by d_A. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sym_axes.h"
#include "sym_geometry.h"
#include "sym_group.h"
#include "util.h"
#include "vec3.h"

/* ---- kd-tree ------------------------------------------------------------------------------ */
static void select_median(const double *pts, uint32_t *idx, size_t lo, size_t hi, size_t k, int dim) {
  /* quickselect (Hoare partition): idx[k] gets the element of rank k along dim, those before it
   * are not larger and those after it not smaller */
  long l = (long)lo, h = (long)hi - 1, kk = (long)k;
  while (l < h) {
    double pivot = pts[3 * (size_t)idx[(l + h) / 2] + dim];
    long i = l, j = h;
    while (i <= j) {
      while (pts[3 * (size_t)idx[i] + dim] < pivot) ++i;
      while (pts[3 * (size_t)idx[j] + dim] > pivot) --j;
      if (i <= j) {
        uint32_t t = idx[i];
        idx[i] = idx[j], idx[j] = t;
        ++i, --j;
      }
    }
    if (kk <= j) h = j;
    else if (kk >= i) l = i;
    else return;
  }
}

static void build_range(const double *pts, uint32_t *idx, size_t lo, size_t hi, int depth) {
  while (hi - lo > 1) {
    size_t mid = lo + (hi - lo) / 2;
    select_median(pts, idx, lo, hi, mid, depth % 3);
    build_range(pts, idx, lo, mid, depth + 1);
    lo = mid + 1, ++depth;
  }
}

int tsr_kdtree_build(tsr_kdtree *t, const double *points, size_t n) {
  memset(t, 0, sizeof *t);
  t->order = tsr_alloc_array(n ? n : 1, sizeof(uint32_t));
  if (!t->order) return -1;
  for (size_t i = 0; i < n; ++i) t->order[i] = (uint32_t)i;
  t->points = points, t->n = n;
  build_range(points, t->order, 0, n, 0);
  return 0;
}

void tsr_kdtree_free(tsr_kdtree *t) {
  if (!t) return;
  free(t->order);
  memset(t, 0, sizeof *t);
}

static void nearest_range(const tsr_kdtree *t, const double q[3], size_t lo, size_t hi, int depth, size_t *best, double *bd2) {
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    uint32_t i = t->order[mid];
    const double *p = t->points + 3 * (size_t)i;
    double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2], d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < *bd2 || (d2 == *bd2 && i < *best)) *bd2 = d2, *best = i;
    double diff = q[depth % 3] - p[depth % 3];
    size_t nlo = diff < 0 ? lo : mid + 1, nhi = diff < 0 ? mid : hi; /* near side */
    size_t flo = diff < 0 ? mid + 1 : lo, fhi = diff < 0 ? hi : mid; /* far side */
    nearest_range(t, q, nlo, nhi, depth + 1, best, bd2);
    if (diff * diff > *bd2) return;
    lo = flo, hi = fhi, ++depth;
  }
}

size_t tsr_kdtree_nearest(const tsr_kdtree *t, const double q[3], double max_d2, double *d2) {
  size_t best = SIZE_MAX;
  double bd2 = max_d2;
  nearest_range(t, q, 0, t->n, 0, &best, &bd2);
  if (d2) *d2 = bd2;
  return best;
}

/* ---- refinement ------------------------------------------------------------------------- */



/* The orthogonal X with det X = sign maximising tr(X Hᵀ) (H = Σ q pᵀ). 0 when H is of rank < 2. */
static int procrustes(const double H[9], double sign, double X[9]) {
  double S[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) S[3 * i + j] = H[i] * H[j] + H[3 + i] * H[3 + j] + H[6 + i] * H[6 + j]; /* HᵀH */
  double w[3], V[9];
  tsr_sym_eigen3(S, w, V);
  int o[3] = {0, 1, 2};
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (w[o[j]] > w[o[i]]) {
        int t = o[i];
        o[i] = o[j], o[j] = t;
      }
  double v[3][3], u[3][3];
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) v[i][k] = V[3 * k + o[i]];
  if (!(w[o[0]] > 0) || !(w[o[1]] > 1e-20 * w[o[0]])) return 0;
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 3; ++k) u[i][k] = H[3 * k] * v[i][0] + H[3 * k + 1] * v[i][1] + H[3 * k + 2] * v[i][2];
    if (i == 1) {
      double d = dot3(u[1], u[0]);
      for (int k = 0; k < 3; ++k) u[1][k] -= d * u[0][k];
    }
    double nrm = sqrt(dot3(u[i], u[i]));
    if (!(nrm > 0)) return 0;
    for (int k = 0; k < 3; ++k) u[i][k] /= nrm;
  }
  cross3(u[0], u[1], u[2]);
  double vv[9] = {v[0][0], v[1][0], v[2][0], v[0][1], v[1][1], v[2][1], v[0][2], v[1][2], v[2][2]}; /* columns v_i */
  double d3 = sign * (det3(vv) < 0 ? -1 : 1);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X[3 * r + c] = u[0][r] * v[0][c] + u[1][r] * v[1][c] + d3 * u[2][r] * v[2][c];
  return 1;
}

static int has_axis(tsr_sym_kind k) { return k == TSR_SYM_ROTATION || k == TSR_SYM_MIRROR || k == TSR_SYM_ROTOREFLECTION; }

int tsr_refine_isometry(const tsr_kdtree *t, const double M[9], double cut, size_t max_samples, double angle_tol,
                        double out[9]) {
  size_t n = t->n;
  if (n < 4) return 0;
  tsr_sym_element e0;
  tsr_sym_classify_tol(M, 1e-8, &e0);
  if (!has_axis(e0.kind)) return 0;
  size_t ns = max_samples && max_samples < n ? max_samples : n;
  size_t stride = 1;
  if (ns < n) { /* golden-ratio stride coprime with n: spread samples over the vertex list */
    stride = (size_t)(0.6180339887498949 * (double)n) | 1;
    for (;; stride += 2) {
      size_t a = stride, b = n;
      while (b) {
        size_t r = a % b;
        a = b, b = r;
      }
      if (a == 1) break;
    }
  }
  double X[9], sign = det3(M) < 0 ? -1 : 1;
  memcpy(X, M, sizeof X);
  int matched = 0;
  for (int round = 0; round < 3; ++round) {
    double H[9] = {0};
    matched = 0;
    for (size_t k = 0; k < ns; ++k) {
      const double *p = t->points + 3 * ((k * stride) % n);
      double q[3] = {dot3(X, p), dot3(X + 3, p), dot3(X + 6, p)}, d2;
      size_t j = tsr_kdtree_nearest(t, q, cut * cut, &d2);
      if (j == SIZE_MAX) continue;
      const double *m = t->points + 3 * j;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) H[3 * r + c] += m[r] * p[c];
      ++matched;
    }
    if (matched < 4 || !procrustes(H, sign, X)) return 0;
  }
  /* snap: the refined axis (normal), and for rotations and
   * rotoreflections the refined angle replaced by the simplest fraction of a turn within
   * angle_tol (the least-squares angle is as precise as the vertices; products of measured
   * elements are not, and their drift would otherwise accumulate) */
  tsr_sym_element e1;
  tsr_sym_classify_tol(X, angle_tol, &e1);
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (e1.kind == TSR_SYM_IDENTITY || e1.kind == TSR_SYM_INVERSION)
    for (int i = 0; i < 9; ++i) out[i] = e1.kind == TSR_SYM_IDENTITY ? I[i] : -I[i];
  else if (e1.kind == TSR_SYM_MIRROR) tsr_sym_mirror(e1.axis, out);
  else if (e1.fold > 0 && e1.kind == TSR_SYM_ROTATION) tsr_sym_rotation(e1.axis, 2 * M_PI * e1.power / e1.fold, out);
  else if (e1.fold > 0) tsr_sym_rotoreflection(e1.axis, 2 * M_PI * e1.power / e1.fold, out);
  else memcpy(out, X, 9 * sizeof(double));
  return 1;
}

/* ---- candidate axes from classes of equivalent points ---------------------------------- */
typedef struct point_key {
  double r, key;
  uint32_t i;
} point_key;

static int by_radius(const void *a, const void *b) {
  const point_key *x = a, *y = b;
  if (x->r != y->r) return x->r < y->r ? -1 : 1;
  return x->i < y->i ? -1 : (x->i > y->i);
}

static int by_key(const void *a, const void *b) {
  const point_key *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return x->i < y->i ? -1 : (x->i > y->i);
}

typedef struct point_class {
  size_t first, count;
  double r;
} point_class;

static int by_size(const void *a, const void *b) {
  const point_class *x = a, *y = b;
  if (x->count != y->count) return x->count < y->count ? -1 : 1;
  if (x->r != y->r) return x->r > y->r ? -1 : 1; /* farther first: directions more precise */
  return x->first < y->first ? -1 : (x->first > y->first);
}

int tsr_shell_directions(const double *points, const double *keys, size_t n, double tol_r, double tol_key, int max_classes,
                         int per_class, double *out, int cap) {
  if (n == 0 || cap <= 0) return 0;
  point_key *pk = tsr_alloc_array(n, sizeof *pk);
  point_class *cl = tsr_alloc_array(n, sizeof *cl);
  if (!pk || !cl) {
    free(pk), free(cl);
    return -1;
  }
  for (size_t i = 0; i < n; ++i) {
    const double *p = points + 3 * i;
    pk[i].r = sqrt(dot3(p, p)), pk[i].key = keys ? keys[i] : 0, pk[i].i = (uint32_t)i;
  }
  qsort(pk, n, sizeof *pk, by_radius);
  size_t ncl = 0;
  for (size_t s = 0; s < n;) { /* runs of radii chained within tol_r, then split by key */
    size_t e = s + 1;
    while (e < n && pk[e].r - pk[e - 1].r <= tol_r) ++e;
    if (e - s > 16) {
      qsort(pk + s, e - s, sizeof *pk, by_key);
    } else { /* most runs are one point long: no qsort call (and its buffer) for each */
      for (size_t i = s + 1; i < e; ++i)
        for (size_t j = i; j > s && by_key(&pk[j], &pk[j - 1]) < 0; --j) {
          point_key t = pk[j];
          pk[j] = pk[j - 1], pk[j - 1] = t;
        }
    }
    for (size_t a = s; a < e;) {
      size_t b = a + 1;
      while (b < e && pk[b].key - pk[b - 1].key <= tol_key) ++b;
      if (pk[a].r > 4 * tol_r) cl[ncl].first = a, cl[ncl].count = b - a, cl[ncl].r = pk[a].r, ++ncl;
      a = b;
    }
    s = e;
  }
  qsort(cl, ncl, sizeof *cl, by_size);
  int nout = 0;
  for (size_t c = 0; c < ncl && (int)c < max_classes && nout < cap; ++c) {
    int taken = 0;
    for (size_t k = 0; k < cl[c].count && taken < per_class && nout < cap; ++k) {
      const point_key *q = &pk[cl[c].first + k];
      double d[3] = {points[3 * (size_t)q->i] / q->r, points[3 * (size_t)q->i + 1] / q->r, points[3 * (size_t)q->i + 2] / q->r};
      int dup = 0;
      for (int j = 0; j < nout && !dup; ++j) dup = fabs(dot3(out + 3 * j, d)) > cos(1e-3);
      if (dup) continue;
      memcpy(out + 3 * nout, d, sizeof d);
      ++nout, ++taken;
    }
  }
  free(pk), free(cl);
  return nout;
}
