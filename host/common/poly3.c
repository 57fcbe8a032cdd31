/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Homogeneous polynomials in three variables (see poly3.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poly3.h"

void tsr_mono_exponents(int d, int index, int *a, int *b, int *c) {
  int k = 0; /* k = d - a: the block of monomials with a = d - k holds k+1 entries */
  while ((k + 1) * (k + 2) / 2 <= index) ++k;
  int within = index - k * (k + 1) / 2; /* = d - a - b = c */
  *a = d - k;
  *c = within;
  *b = k - within;
}

void tsr_poly_mul(const double *p, int da, const double *q, int db, double *out) {
  int d = da + db;
  memset(out, 0, (size_t)tsr_mono_count(d) * sizeof(double));
  for (int i = 0; i < tsr_mono_count(da); ++i) {
    if (p[i] == 0) continue;
    int a1, b1, c1;
    tsr_mono_exponents(da, i, &a1, &b1, &c1);
    for (int j = 0; j < tsr_mono_count(db); ++j) {
      if (q[j] == 0) continue;
      int a2, b2, c2;
      tsr_mono_exponents(db, j, &a2, &b2, &c2);
      out[tsr_mono_index(d, a1 + a2, b1 + b2)] += p[i] * q[j];
    }
  }
}

void tsr_poly_mul_r2(const double *p, int d, int k, double *out) {
  double r2[6] = {0};
  r2[tsr_mono_index(2, 2, 0)] = r2[tsr_mono_index(2, 0, 2)] = r2[tsr_mono_index(2, 0, 0)] = 1.0;
  double *cur = malloc((size_t)tsr_mono_count(d + 2 * k) * sizeof(double));
  double *nxt = malloc((size_t)tsr_mono_count(d + 2 * k) * sizeof(double));
  memcpy(cur, p, (size_t)tsr_mono_count(d) * sizeof(double));
  for (int i = 0; i < k; ++i) {
    tsr_poly_mul(cur, d + 2 * i, r2, 2, nxt);
    double *t = cur;
    cur = nxt;
    nxt = t;
  }
  memcpy(out, cur, (size_t)tsr_mono_count(d + 2 * k) * sizeof(double));
  free(cur);
  free(nxt);
}

double tsr_poly_eval(const double *p, int d, const double x[3]) { return tsr_poly_eval_derivs(p, d, x, NULL, NULL); }

static double ipow(double x, int n) {
  double r = 1;
  for (int i = 0; i < n; ++i) r *= x;
  return r;
}

double tsr_poly_eval_derivs(const double *p, int d, const double x[3], double grad[3], double hess[9]) {
  double px[TSR_POLY_MAX_DEGREE + 1], py[TSR_POLY_MAX_DEGREE + 1], pz[TSR_POLY_MAX_DEGREE + 1];
  for (int i = 0; i <= d; ++i) px[i] = ipow(x[0], i), py[i] = ipow(x[1], i), pz[i] = ipow(x[2], i);
#define P(arr, e) ((e) < 0 ? 0.0 : arr[e])
  double v = 0, g[3] = {0, 0, 0}, h[9] = {0};
  for (int i = 0; i < tsr_mono_count(d); ++i) {
    double c = p[i];
    if (c == 0) continue;
    int a, b, e;
    tsr_mono_exponents(d, i, &a, &b, &e);
    v += c * px[a] * py[b] * pz[e];
    if (grad) {
      g[0] += c * a * P(px, a - 1) * py[b] * pz[e];
      g[1] += c * b * px[a] * P(py, b - 1) * pz[e];
      g[2] += c * e * px[a] * py[b] * P(pz, e - 1);
    }
    if (hess) {
      h[0] += c * a * (a - 1) * P(px, a - 2) * py[b] * pz[e];
      h[4] += c * b * (b - 1) * px[a] * P(py, b - 2) * pz[e];
      h[8] += c * e * (e - 1) * px[a] * py[b] * P(pz, e - 2);
      h[1] += c * a * b * P(px, a - 1) * P(py, b - 1) * pz[e];
      h[2] += c * a * e * P(px, a - 1) * py[b] * P(pz, e - 1);
      h[5] += c * b * e * px[a] * P(py, b - 1) * P(pz, e - 1);
    }
  }
#undef P
  if (grad) memcpy(grad, g, sizeof g);
  if (hess) {
    h[3] = h[1], h[6] = h[2], h[7] = h[5];
    memcpy(hess, h, sizeof h);
  }
  return v;
}

void tsr_poly_substitute(const double *p, int d, const double M[9], double *out) {
  /* p(Mx) = sum_i c_i (m0.x)^a (m1.x)^b (m2.x)^c; powers of the three linear forms are
   * built once and multiplied out. */
  int n = tsr_mono_count(d);
  memset(out, 0, (size_t)n * sizeof(double));
  double *pw[3][TSR_POLY_MAX_DEGREE + 1];
  for (int r = 0; r < 3; ++r) {
    pw[r][0] = calloc(1, sizeof(double));
    pw[r][0][0] = 1.0;
    double lin[3];
    lin[tsr_mono_index(1, 1, 0)] = M[3 * r], lin[tsr_mono_index(1, 0, 1)] = M[3 * r + 1], lin[tsr_mono_index(1, 0, 0)] = M[3 * r + 2];
    for (int e = 1; e <= d; ++e) {
      pw[r][e] = malloc((size_t)tsr_mono_count(e) * sizeof(double));
      tsr_poly_mul(pw[r][e - 1], e - 1, lin, 1, pw[r][e]);
    }
  }
  double *t1 = malloc((size_t)n * sizeof(double)), *t2 = malloc((size_t)n * sizeof(double));
  for (int i = 0; i < n; ++i) {
    if (p[i] == 0) continue;
    int a, b, c;
    tsr_mono_exponents(d, i, &a, &b, &c);
    tsr_poly_mul(pw[0][a], a, pw[1][b], b, t1);
    tsr_poly_mul(t1, a + b, pw[2][c], c, t2);
    for (int k = 0; k < n; ++k) out[k] += p[i] * t2[k];
  }
  free(t1), free(t2);
  for (int r = 0; r < 3; ++r)
    for (int e = 0; e <= d; ++e) free(pw[r][e]);
}

double tsr_sphere_monomial_integral(int a, int b, int c) {
  if ((a & 1) || (b & 1) || (c & 1)) return 0.0;
  /* 2 Gamma((a+1)/2) Gamma((b+1)/2) Gamma((c+1)/2) / Gamma((a+b+c+3)/2) */
  return 2.0 * exp(lgamma(0.5 * (a + 1)) + lgamma(0.5 * (b + 1)) + lgamma(0.5 * (c + 1)) - lgamma(0.5 * (a + b + c + 3)));
}
