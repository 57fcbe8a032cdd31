/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Symmetry parameters from moment coefficients (thesis §4.4.2). Internal. */
#ifndef TSR_SYM_PARAMS_H
#define TSR_SYM_PARAMS_H

/* A rotation R (row-major) with R·axis = +z (rows: two unit vectors perpendicular to the
 * axis, then the axis). */
void tsr_frame_to_z(const double axis[3], double R[9]);

/* The m-spectrum of the moment functions about `axis`: e[m] for m = 0..2P is the energy of
 * the harmonics of order m (both signs, all degrees l >= 1 for m = 0), summed over the orders
 * 2p = 2..2P each divided by (C^{2p}_{0,0})² so every order weighs the same. */
void tsr_moment_spectrum(const double *coeffs, int P, const double axis[3], double *e);

/* The fold the moment functions show about `axis`: the gcd of the m >= 1 whose energy is above
 * the rounding floor (1e-20 relative to the orders' C_{0,0}^2) and above threshold^2 times the
 * strongest order's; 0 when no m >= 1 is (the moments look like a revolution about the axis:
 * a true revolution or a fold above 2P). */
int tsr_moment_fold(const double *spectrum, int P, double threshold);

/* Relative amplitude of the odd orders m (0 at the rounding floor): 0 when the moment functions are
 * mirror-symmetric about the plane normal to the axis (with the basis of tessera/sh.h the
 * mirror z -> -z multiplies Y_{2l}^m by (-1)^m; the thesis's Property 1 says l+m, a typo). */
double tsr_moment_mirror_residual(const double *spectrum, int P);

/* max over orders of |D(X) C - C| / C^{2p}_{0,0}: 0 when the moment functions are invariant
 * under the isometry X (3x3). */
double tsr_moment_residual(const double *coeffs, int P, const double X[9]);

#endif
