/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Spherical harmonics: orthonormality, solid-harmonic polynomials, S_p^l (eq. 4.3 and the
 * values checked in DESIGN.md), and the Wigner rotation convention. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poly3.h"
#include "tessera/sh.h"

/* Gauss-Legendre nodes/weights on [-1,1] by Newton iteration on P_n. */
static void gauss_legendre(int n, double *x, double *w) {
  for (int i = 0; i < n; ++i) {
    double t = cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = t;
      for (int k = 2; k <= n; ++k) {
        double p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
        p0 = p1, p1 = p2;
      }
      dp = n * (t * p1 - p0) / (t * t - 1);
      double dt = p1 / dp;
      t -= dt;
      if (fabs(dt) < 1e-16) break;
    }
    x[i] = t;
    w[i] = 2 / ((1 - t * t) * dp * dp);
  }
}

static void test_orthonormal(void) {
  const int L = TSR_SH_MAX_L, nt = L + 2, np = 2 * L + 3, nb = (L + 1) * (L + 1);
  double xt[64], wt[64];
  gauss_legendre(nt, xt, wt);
  double *gram = calloc((size_t)nb * nb, sizeof(double)), *y = malloc(nb * sizeof(double));
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      double phi = 2 * M_PI * j / np, s = sqrt(1 - xt[i] * xt[i]);
      double d[3] = {s * cos(phi), s * sin(phi), xt[i]};
      tsr_sh_eval(L, d, y);
      double w = wt[i] * 2 * M_PI / np;
      for (int a = 0; a < nb; ++a)
        for (int b = 0; b < nb; ++b) gram[a * nb + b] += w * y[a] * y[b];
    }
  double worst = 0;
  for (int a = 0; a < nb; ++a)
    for (int b = 0; b < nb; ++b) worst = fmax(worst, fabs(gram[a * nb + b] - (a == b)));
  CHECK(worst < 1e-12, "orthonormality error %.3g up to l=%d", worst, L);
  free(gram), free(y);
}

static void test_solid_harmonics(tsr_rng *rng) {
  double y[(TSR_SH_MAX_L + 1) * (TSR_SH_MAX_L + 1)];
  for (int trial = 0; trial < 50; ++trial) {
    double d[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
    double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    tsr_sh_eval(TSR_SH_MAX_L, d, y);
    for (int l = 0; l <= TSR_SH_MAX_L; ++l)
      for (int m = -l; m <= l; ++m) {
        double v = tsr_poly_eval(tsr_solid_harmonic(l, m), l, d) / pow(r, l);
        CHECK(tsr_close(v, y[tsr_sh_index(l, m)], 1e-12, 1e-11), "R_%d^%d / r^l = %.17g but Y = %.17g", l, m, v,
              y[tsr_sh_index(l, m)]);
      }
  }
  /* Y_1^{-1,0,1} are sqrt(3/4pi) (y, z, x): the documented sign convention */
  double d[3] = {0.3, -0.5, 0.8};
  tsr_sh_eval(1, d, y);
  double c = sqrt(3 / (4 * M_PI)) / sqrt(0.09 + 0.25 + 0.64);
  CHECK(tsr_close(y[1], c * -0.5, 1e-15, 1e-14) && tsr_close(y[2], c * 0.8, 1e-15, 1e-14) && tsr_close(y[3], c * 0.3, 1e-15, 1e-14),
        "degree 1 harmonics are not (y, z, x): %g %g %g", y[1], y[2], y[3]);
}

static void test_sin_power(tsr_rng *rng) {
  /* values verified independently in DESIGN.md */
  CHECK(fabs(tsr_sin_power_coefficient(1, 0) - 2.363272) < 5e-7, "S_1^0 = %.9f", tsr_sin_power_coefficient(1, 0));
  CHECK(fabs(tsr_sin_power_coefficient(1, 1) + 1.056887) < 5e-7, "S_1^1 = %.9f", tsr_sin_power_coefficient(1, 1));
  CHECK(fabs(tsr_sin_power_coefficient(2, 2) - 0.270088) < 5e-7, "S_2^2 = %.9f", tsr_sin_power_coefficient(2, 2));
  CHECK(fabs(tsr_sin_power_coefficient(5, 5) + 0.004287) < 5e-7, "S_5^5 = %.9f", tsr_sin_power_coefficient(5, 5));
  double y[(TSR_SH_MAX_L + 1) * (TSR_SH_MAX_L + 1)];
  for (int trial = 0; trial < 20; ++trial) {
    double beta = tsr_rng_range(rng, 0, M_PI);
    double d[3] = {sin(beta), 0, cos(beta)};
    tsr_sh_eval(TSR_SH_MAX_L, d, y);
    for (int p = 1; 2 * p <= TSR_SH_MAX_L; ++p) {
      double s = 0;
      for (int l = 0; l <= p; ++l) s += tsr_sin_power_coefficient(p, l) * y[tsr_sh_index(2 * l, 0)];
      CHECK(tsr_close(s, pow(sin(beta), 2 * p), 1e-13, 1e-12), "p=%d beta=%g: sum %.17g, sin^2p %.17g", p, beta, s,
            pow(sin(beta), 2 * p));
    }
  }
}

static void matmul3(const double *a, const double *b, double *c) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

static void test_rotation(tsr_rng *rng) {
  const int L = TSR_SH_MAX_L;
  size_t nd = tsr_sh_rotation_size(L);
  double *D = malloc(nd * sizeof(double)), *D1 = malloc(nd * sizeof(double)), *D2 = malloc(nd * sizeof(double));
  double y[(TSR_SH_MAX_L + 1) * (TSR_SH_MAX_L + 1)], yr[(TSR_SH_MAX_L + 1) * (TSR_SH_MAX_L + 1)];
  for (int trial = 0; trial < 20; ++trial) {
    double R[9], R1[9], R2[9];
    tsr_rng_rotation(rng, R1);
    tsr_rng_rotation(rng, R2);
    matmul3(R1, R2, R);
    tsr_sh_rotation(L, R, D);
    tsr_sh_rotation(L, R1, D1);
    tsr_sh_rotation(L, R2, D2);
    /* Y_l^m(R^T w) = sum_n D_l[n][m] Y_l^n(w): coefficients of the turned function are D c */
    double w[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
    double rtw[3] = {R[0] * w[0] + R[3] * w[1] + R[6] * w[2], R[1] * w[0] + R[4] * w[1] + R[7] * w[2],
                     R[2] * w[0] + R[5] * w[1] + R[8] * w[2]};
    tsr_sh_eval(L, w, y);
    tsr_sh_eval(L, rtw, yr);
    for (int l = 0; l <= L; ++l) {
      int n = 2 * l + 1, off = tsr_sh_rotation_offset(l);
      for (int m = -l; m <= l; ++m) {
        double s = 0;
        for (int k = -l; k <= l; ++k) s += D[off + (k + l) * n + (m + l)] * y[tsr_sh_index(l, k)];
        CHECK(tsr_close(s, yr[tsr_sh_index(l, m)], 1e-12, 1e-11), "l=%d m=%d: D gives %.17g, Y(R^T w) = %.17g", l, m, s,
              yr[tsr_sh_index(l, m)]);
      }
      /* representation: D(R1 R2) = D(R1) D(R2), and orthogonal */
      double worst = 0, worst_o = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          double s = 0, o = 0;
          for (int k = 0; k < n; ++k) {
            s += D1[off + i * n + k] * D2[off + k * n + j];
            o += D[off + i * n + k] * D[off + j * n + k];
          }
          worst = fmax(worst, fabs(s - D[off + i * n + j]));
          worst_o = fmax(worst_o, fabs(o - (i == j)));
        }
      CHECK(worst < 1e-12 && worst_o < 1e-12, "l=%d: |D(R1R2)-D(R1)D(R2)| = %.3g, |DD^T - I| = %.3g", l, worst, worst_o);
    }
  }
  free(D), free(D1), free(D2);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  test_orthonormal();
  test_solid_harmonics(&rng);
  test_sin_power(&rng);
  test_rotation(&rng);
  return tsr_test_finish();
}
