/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The triangle rules of kernels/tsr_quadrature.h integrate every monomial u^i v^j up to
 * their degree exactly (over the reference triangle: i! j! / (i+j+2)!), have positive
 * weights summing to 1 and points inside the triangle; and they are NOT exact one degree
 * higher (so the table really is the rule of the stated degree, not a better one by luck). */
#include <math.h>

#include "check.h"
#include "tsr_quadrature.h"

static double fact(int n) { return n < 2 ? 1 : n * fact(n - 1); }

static void check_rule(const double (*rule)[3], int n, int degree) {
  double wsum = 0;
  for (int q = 0; q < n; ++q) {
    wsum += rule[q][2];
    CHECK(rule[q][2] > 0 && rule[q][0] > 0 && rule[q][1] > 0 && rule[q][0] + rule[q][1] < 1,
          "degree %d point %d outside or weight not positive", degree, q);
  }
  CHECK(fabs(wsum - 1) < 1e-15, "degree %d weights sum to %.17g", degree, wsum);
  double worst = 0, next = 0;
  for (int i = 0; i <= degree + 1; ++i)
    for (int j = 0; i + j <= degree + 1; ++j) {
      double s = 0;
      for (int q = 0; q < n; ++q) s += rule[q][2] * pow(rule[q][0], i) * pow(rule[q][1], j);
      s *= 0.5; /* area of the reference triangle */
      double exact = fact(i) * fact(j) / fact(i + j + 2);
      double e = fabs(s - exact) / exact;
      if (i + j <= degree)
        worst = fmax(worst, e);
      else
        next = fmax(next, e);
    }
  CHECK(worst < 4e-15, "degree %d rule: worst relative error %.3g on monomials of degree <= %d", degree, worst, degree);
  CHECK(next > 1e-8, "degree %d rule is also exact at degree %d (error %.3g): wrong table?", degree, degree + 1, next);
}

int main(void) {
  check_rule(tsr_quad_deg2, 3, 2);
  check_rule(tsr_quad_deg4, 6, 4);
  check_rule(tsr_quad_deg6, 12, 6);
  check_rule(tsr_quad_deg8, 16, 8);
  check_rule(tsr_quad_deg10, 25, 10);
  return tsr_test_finish();
}
