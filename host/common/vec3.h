/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The 3-vector and 3x3 helpers the stages share (internal). Matrices are row-major double[9].
 * Each formula keeps the operation order of the copies it replaces, so results are unchanged to
 * the bit. */
#ifndef TSR_VEC3_H
#define TSR_VEC3_H

static inline double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* c = a x b; c may be a or b */
static inline void cross3(const double a[3], const double b[3], double c[3]) {
  double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
  c[0] = x, c[1] = y, c[2] = z;
}

static inline double det3(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

#endif
