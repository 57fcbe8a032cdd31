/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Symmetry parameters read from the moment coefficients (thesis §4.4.2, Properties 1-3).
 *
 * The coefficients are rotated so that the candidate axis is z (real Wigner matrices, see
 * tessera/sh.h). Then a rotation by α about z turns each pair (C_m, C_-m) by mα, so the
 * moment functions have the rotation 2π/k exactly when every order m carrying energy is a
 * multiple of k (Property 3), and a revolution when only m = 0 carries energy (Property 2);
 * the mirror z -> -z multiplies Y_{2l}^m by (-1)^m (Property 1, corrected: the thesis writes
 * l+m, but for the even degrees used here only the parity of m matters). Instead of solving
 * Property 3 for α with an arctangent, the fold is the gcd of the orders m that carry energy:
 * the same information, without a division by a small coefficient. Rotoreflections and any
 * other isometry are checked by the residual of the rotated coefficients. */
#include <math.h>
#include <string.h>

#include "sym_params.h"
#include "tessera/moments.h"
#include "util.h"

void tsr_frame_to_z(const double axis[3], double R[9]) {
  double a[3] = {axis[0], axis[1], axis[2]};
  double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (int k = 0; k < 3; ++k) a[k] /= n;
  double h[3] = {0, 0, 0};
  int k = fabs(a[0]) < fabs(a[1]) ? (fabs(a[0]) < fabs(a[2]) ? 0 : 2) : (fabs(a[1]) < fabs(a[2]) ? 1 : 2);
  h[k] = 1;
  double u[3] = {h[1] * a[2] - h[2] * a[1], h[2] * a[0] - h[0] * a[2], h[0] * a[1] - h[1] * a[0]};
  double un = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int i = 0; i < 3; ++i) u[i] /= un;
  double v[3] = {a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]};
  memcpy(R, u, 3 * sizeof(double));
  memcpy(R + 3, v, 3 * sizeof(double));
  memcpy(R + 6, a, 3 * sizeof(double));
}

void tsr_moment_spectrum(const double *coeffs, int P, const double axis[3], double *e) {
  double R[9], rot[TSR_MOMENT_MAX_P * 40 + 8];
  tsr_frame_to_z(axis, R);
  tsr_moments_rotate(P, coeffs, R, rot);
  for (int m = 0; m <= 2 * P; ++m) e[m] = 0;
  for (int p = 1; p <= P; ++p) {
    double c00 = coeffs[tsr_moment_index(p, 0, 0)];
    if (!(c00 > 0)) continue;
    double w = 1.0 / (c00 * c00);
    for (int l = 1; l <= p; ++l)
      for (int m = -2 * l; m <= 2 * l; ++m) e[m < 0 ? -m : m] += w * tsr_sq(rot[tsr_moment_index(p, l, m)]);
  }
}

int tsr_moment_fold(const double *e, int P, double threshold) {
  /* An order m counts when its energy is above the rounding floor and not negligible next to
   * the strongest order: the fold is the gcd of those m. Relative to the strongest order, an
   * ε-symmetric shape's stray harmonics are ε-small whatever its overall anisotropy. */
  double top = 0;
  for (int m = 1; m <= 2 * P; ++m) top = fmax(top, e[m]);
  double cut = fmax(1e-20, threshold * threshold * top);
  int g = 0;
  for (int m = 1; m <= 2 * P; ++m) {
    if (!(e[m] > cut)) continue;
    int a = g, b = m;
    while (b) {
      int t = a % b;
      a = b, b = t;
    }
    g = a;
  }
  return g;
}

double tsr_moment_mirror_residual(const double *e, int P) {
  double odd = 0, all = 0;
  for (int m = 0; m <= 2 * P; ++m) {
    all += e[m];
    if (m & 1) odd += e[m];
  }
  /* relative amplitude of the odd orders, or 0 when they are at the rounding floor */
  return odd <= 1e-20 ? 0.0 : sqrt(odd / all);
}

double tsr_moment_residual(const double *coeffs, int P, const double X[9]) {
  double rot[TSR_MOMENT_MAX_P * 40 + 8];
  tsr_moments_rotate(P, coeffs, X, rot);
  double worst = 0;
  for (int p = 1; p <= P; ++p) {
    double c00 = coeffs[tsr_moment_index(p, 0, 0)], d = 0;
    if (!(c00 > 0)) continue;
    for (int l = 1; l <= p; ++l)
      for (int m = -2 * l; m <= 2 * l; ++m) {
        size_t i = tsr_moment_index(p, l, m);
        d += tsr_sq(rot[i] - coeffs[i]);
      }
    worst = fmax(worst, sqrt(d) / c00);
  }
  return worst;
}
