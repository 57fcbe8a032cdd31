/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Homogeneous polynomials in (x, y, z) with double coefficients (internal).
 *
 * A polynomial of degree d has (d+1)(d+2)/2 coefficients. Monomial x^a y^b z^c (a+b+c = d)
 * sits at index tsr_mono_index(d, a, b) = (d-a)(d-a+1)/2 + (d-a-b): x^d first, then
 * x^(d-1) y, x^(d-1) z, x^(d-2) y^2, ... z^d last. The moments kernel accumulates the
 * integrals of these monomials in the same order (kernels/moments.cl). */
#ifndef TSR_POLY3_H
#define TSR_POLY3_H

#include <stddef.h>

enum { TSR_POLY_MAX_DEGREE = 24 };

static inline int tsr_mono_count(int d) { return (d + 1) * (d + 2) / 2; }
static inline int tsr_mono_index(int d, int a, int b) { return (d - a) * (d - a + 1) / 2 + (d - a - b); }
/* Exponents of monomial `index` of degree d. */
void tsr_mono_exponents(int d, int index, int *a, int *b, int *c);

/* out (degree da+db) = p (degree da) * q (degree db). out must not alias p or q. */
void tsr_poly_mul(const double *p, int da, const double *q, int db, double *out);
/* p times (x^2+y^2+z^2)^k; out has degree d+2k. */
void tsr_poly_mul_r2(const double *p, int d, int k, double *out);
/* Value at (x,y,z). */
double tsr_poly_eval(const double *p, int d, const double x[3]);
/* Value, gradient and Hessian (row-major 3x3) at x; grad/hess may be NULL. */
double tsr_poly_eval_derivs(const double *p, int d, const double x[3], double grad[3], double hess[9]);
/* out(x) = p(M x) for a 3x3 row-major M (out has the same degree). */
void tsr_poly_substitute(const double *p, int d, const double M[9], double *out);
/* Integral of x^a y^b z^c over the unit sphere (0 unless a, b, c are all even). */
double tsr_sphere_monomial_integral(int a, int b, int c);

#endif
