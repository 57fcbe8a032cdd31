/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The 3-vector and 3x3 helpers the stages share (internal). Matrices are row-major double[9].
 * Each formula keeps the operation order of the copies it replaces, so results are unchanged to
 * the bit. */
#ifndef TSR_VEC3_H
#define TSR_VEC3_H

#include <math.h>

static inline double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* c = a x b; c may be a or b */
static inline void cross3(const double a[3], const double b[3], double c[3]) {
  double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
  c[0] = x, c[1] = y, c[2] = z;
}

static inline double det3(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

static inline double dist3(const double a[3], const double b[3]) {
  double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return sqrt(x * x + y * y + z * z);
}

/* o = M v (o must not be v) */
static inline void mat3_vec(const double M[9], const double v[3], double o[3]) {
  for (int i = 0; i < 3; ++i) o[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
}

/* C = A B (C must be neither) */
static inline void mat3_mul(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* C = A B^T (C must be neither) */
static inline void mat3_mul_bt(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
}

/* w = M v; w may be v */
static inline void apply3(const double M[9], const double v[3], double w[3]) {
  double r[3];
  for (int k = 0; k < 3; ++k) r[k] = M[3 * k] * v[0] + M[3 * k + 1] * v[1] + M[3 * k + 2] * v[2];
  w[0] = r[0], w[1] = r[1], w[2] = r[2];
}

/* o = R p + t (o must not be p) */
static inline void affine_apply(const double R[9], const double t[3], const double p[3], double o[3]) {
  mat3_vec(R, p, o);
  for (int i = 0; i < 3; ++i) o[i] += t[i];
}

/* (AM, c) = (A, b) ∘ (M, t), the map x ↦ A (M x + t) + b; the outputs must be none of the inputs */
static inline void affine_compose(const double A[9], const double b[3], const double M[9], const double t[3], double AM[9],
                                  double c[3]) {
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) AM[3 * r + k] = A[3 * r] * M[k] + A[3 * r + 1] * M[3 + k] + A[3 * r + 2] * M[6 + k];
    c[r] = A[3 * r] * t[0] + A[3 * r + 1] * t[1] + A[3 * r + 2] * t[2] + b[r];
  }
}

#endif
