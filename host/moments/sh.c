/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Real spherical harmonics, regular solid harmonics as polynomials, the coefficients S_p^l
 * of sin^{2p} (thesis §4.3 and appendix A, eq. 4.3) and real Wigner rotation matrices by
 * the recurrence of Ivanic & Ruedenberg (1996, with the 1998 erratum). See tessera/sh.h for
 * the basis and sign conventions. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "poly3.h"
#include "tessera/sh.h"

static double factorial(int n) {
  double f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}
static double binomial(int n, int k) {
  if (k < 0 || k > n) return 0;
  double r = 1;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}
static double norm_lm(int l, int m) {
  m = abs(m);
  return sqrt((2.0 * l + 1.0) / (4.0 * M_PI) * factorial(l - m) / factorial(l + m));
}

void tsr_sh_eval(int lmax, const double dir[3], double *out) {
  double r = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  double x = 0, y = 0, z = 1;
  if (r > 0) x = dir[0] / r, y = dir[1] / r, z = dir[2] / r;
  /* P_l^m(z) * sin^-m θ is a polynomial; work with Q_l^m = P_l^m / sin^m θ and multiply by the
   * trig parts rho^m cos(mφ) = Re (x+iy)^m, rho^m sin(mφ) = Im (x+iy)^m. */
  double Q[TSR_SH_MAX_L + 1][TSR_SH_MAX_L + 1];
  for (int m = 0; m <= lmax; ++m) {
    /* Q_m^m = (2m-1)!!, Q_{m+1}^m = (2m+1) z Q_m^m, (l-m) Q_l^m = (2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m */
    double qmm = 1;
    for (int i = 1; i <= m; ++i) qmm *= 2 * i - 1;
    Q[m][m] = qmm;
    if (m + 1 <= lmax) Q[m + 1][m] = (2 * m + 1) * z * qmm;
    for (int l = m + 2; l <= lmax; ++l) Q[l][m] = ((2 * l - 1) * z * Q[l - 1][m] - (l + m - 1) * Q[l - 2][m]) / (l - m);
  }
  double cm = 1, sm = 0; /* Re, Im of (x+iy)^m */
  for (int m = 0; m <= lmax; ++m) {
    for (int l = m; l <= lmax; ++l) {
      double n = norm_lm(l, m);
      if (m == 0)
        out[tsr_sh_index(l, 0)] = n * Q[l][0];
      else {
        out[tsr_sh_index(l, m)] = M_SQRT2 * n * Q[l][m] * cm;
        out[tsr_sh_index(l, -m)] = M_SQRT2 * n * Q[l][m] * sm;
      }
    }
    double c2 = cm * x - sm * y, s2 = cm * y + sm * x;
    cm = c2, sm = s2;
  }
}

/* ---- solid harmonics as polynomials ---------------------------------------------------- */
static double *g_solid[TSR_SH_MAX_L + 1][2 * TSR_SH_MAX_L + 1];
static pthread_once_t g_solid_once = PTHREAD_ONCE_INIT;

static void build_solid_harmonics(void) {
  double *tmp = malloc((size_t)tsr_mono_count(TSR_SH_MAX_L) * sizeof(double));
  double *pi = malloc((size_t)tsr_mono_count(TSR_SH_MAX_L) * sizeof(double));
  double *zterm = malloc((size_t)tsr_mono_count(TSR_SH_MAX_L) * sizeof(double));
  double *zr = malloc((size_t)tsr_mono_count(TSR_SH_MAX_L) * sizeof(double));
  for (int l = 0; l <= TSR_SH_MAX_L; ++l)
    for (int m = 0; m <= l; ++m) {
      /* Pi_l^m(z, r^2) = sum_k c_k z^(l-m-2k) r^(2k),
       * c_k = 2^-l (-1)^k C(l,k) C(2l-2k,l) (l-2k)!/(l-2k-m)!  (m-th derivative of P_l) */
      int dpi = l - m;
      memset(pi, 0, (size_t)tsr_mono_count(dpi) * sizeof(double));
      for (int k = 0; 2 * k <= l - m; ++k) {
        double c = ldexp(1.0, -l) * ((k & 1) ? -1 : 1) * binomial(l, k) * binomial(2 * l - 2 * k, l) *
                   factorial(l - 2 * k) / factorial(l - 2 * k - m);
        int dz = l - m - 2 * k;
        memset(zterm, 0, (size_t)tsr_mono_count(dz) * sizeof(double));
        zterm[tsr_mono_index(dz, 0, 0)] = c;
        tsr_poly_mul_r2(zterm, dz, k, zr);
        for (int i = 0; i < tsr_mono_count(dpi); ++i) pi[i] += zr[i];
      }
      /* Re and Im of (x+iy)^m */
      double *re = calloc((size_t)tsr_mono_count(m), sizeof(double)), *im = calloc((size_t)tsr_mono_count(m), sizeof(double));
      for (int j = 0; j <= m; ++j) {
        double c = binomial(m, j);
        int idx = tsr_mono_index(m, m - j, j);
        switch (j & 3) {
        case 0: re[idx] += c; break;
        case 1: im[idx] += c; break;
        case 2: re[idx] -= c; break;
        default: im[idx] -= c; break;
        }
      }
      double n = norm_lm(l, m) * (m ? M_SQRT2 : 1.0);
      for (int part = 0; part < (m ? 2 : 1); ++part) {
        double *out = malloc((size_t)tsr_mono_count(l) * sizeof(double));
        tsr_poly_mul(pi, dpi, part == 0 ? re : im, m, tmp);
        for (int i = 0; i < tsr_mono_count(l); ++i) out[i] = n * tmp[i];
        g_solid[l][TSR_SH_MAX_L + (part == 0 ? m : -m)] = out;
      }
      free(re), free(im);
    }
  free(tmp), free(pi), free(zterm), free(zr);
}

const double *tsr_solid_harmonic(int l, int m) {
  pthread_once(&g_solid_once, build_solid_harmonics);
  if (l < 0 || l > TSR_SH_MAX_L || m < -l || m > l) return NULL;
  return g_solid[l][TSR_SH_MAX_L + m];
}

/* ---- S_p^l, eq. 4.3 -------------------------------------------------------------------- */
double tsr_sin_power_coefficient(int p, int l) {
  if (l < 0 || l > p) return 0.0;
  double s = 0;
  for (int k = l; k <= 2 * l; ++k) {
    double num = ldexp(1.0, 2 * p + 1) * factorial(p) * factorial(2 * k) * factorial(p + k - l);
    double den = factorial(2 * (p + k - l) + 1) * factorial(k - l) * factorial(k) * factorial(2 * l - k);
    s += ((k & 1) ? -1.0 : 1.0) * num / den;
  }
  return sqrt((4.0 * l + 1.0) * M_PI) / ldexp(1.0, 2 * l) * s;
}

/* ---- rotations: Ivanic & Ruedenberg ---------------------------------------------------- */
/* element (m, n) of D_l, m, n in [-l, l] */
#define DL(D, l, m, n) (D)[tsr_sh_rotation_offset(l) + ((m) + (l)) * (2 * (l) + 1) + ((n) + (l))]

static double P_fn(const double *D, int i, int l, int a, int b) {
  /* uses D_1 (elements R1(i, .)) and D_{l-1} */
  double ri1 = DL(D, 1, i, 1), rim1 = DL(D, 1, i, -1), ri0 = DL(D, 1, i, 0);
  if (b == l) return ri1 * DL(D, l - 1, a, l - 1) - rim1 * DL(D, l - 1, a, -l + 1);
  if (b == -l) return ri1 * DL(D, l - 1, a, -l + 1) + rim1 * DL(D, l - 1, a, l - 1);
  return ri0 * DL(D, l - 1, a, b);
}

void tsr_sh_rotation(int lmax, const double R[9], double *D) {
  D[0] = 1.0;
  if (lmax < 1) return;
  /* D_1: real harmonics of degree 1 are (y, z, x) for m = -1, 0, 1 */
  static const int axis_of_m[3] = {1, 2, 0};
  for (int m = -1; m <= 1; ++m)
    for (int n = -1; n <= 1; ++n) DL(D, 1, m, n) = R[3 * axis_of_m[m + 1] + axis_of_m[n + 1]];
  for (int l = 2; l <= lmax; ++l)
    for (int m = -l; m <= l; ++m)
      for (int n = -l; n <= l; ++n) {
        int d0 = (m == 0);
        double denom = (abs(n) < l) ? (double)((l + n) * (l - n)) : (double)((2 * l) * (2 * l - 1));
        double u = sqrt((double)((l + m) * (l - m)) / denom);
        double v = 0.5 * sqrt((1.0 + d0) * (l + abs(m) - 1) * (l + abs(m)) / denom) * (1 - 2 * d0);
        double w = -0.5 * sqrt((double)((l - abs(m) - 1) * (l - abs(m))) / denom) * (1 - d0);
        double val = 0;
        if (u != 0) val += u * P_fn(D, 0, l, m, n);
        if (v != 0) {
          double V;
          if (m == 0)
            V = P_fn(D, 1, l, 1, n) + P_fn(D, -1, l, -1, n);
          else if (m > 0)
            V = P_fn(D, 1, l, m - 1, n) * sqrt(1.0 + (m == 1)) - P_fn(D, -1, l, -m + 1, n) * (1 - (m == 1));
          else
            V = P_fn(D, 1, l, m + 1, n) * (1 - (m == -1)) + P_fn(D, -1, l, -m - 1, n) * sqrt(1.0 + (m == -1));
          val += v * V;
        }
        if (w != 0) {
          double W;
          if (m > 0)
            W = P_fn(D, 1, l, m + 1, n) + P_fn(D, -1, l, -m - 1, n);
          else
            W = P_fn(D, 1, l, m - 1, n) - P_fn(D, -1, l, -m + 1, n);
          val += w * W;
        }
        DL(D, l, m, n) = val;
      }
}
