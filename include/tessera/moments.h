/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — generalized even moments and their spherical-harmonic coefficients
 * (thesis §4.1–4.3, appendix A).
 *
 *   M^{2p}(ω) = ∫_S |s × ω|^{2p} dA,  s measured from the shape's area-weighted centroid,
 *   M^{2p}(ω) = Σ_{l=0..p} Σ_{m=-2l..2l} C^{2p}_{2l,m} Y_{2l}^m(ω)                  (eq. 4.4)
 *   C^{2p}_{2l,m} = S_p^l sqrt(4π/(4l+1)) ∫_S |s|^{2(p-l)} R_{2l}^m(s) dA            (eq. 4.5)
 *
 * with Y and R the real (solid) harmonics of tessera/sh.h. Each integrand is a homogeneous
 * polynomial of degree 2p; it is integrated exactly (up to rounding) with a symmetric Gauss
 * rule of degree 2P on every triangle: the kernel (kernels/moments.cl) integrates the
 * monomials s^α of degree 2..2P per triangle and reduces them per shape, and the host maps
 * those integrals linearly to the coefficients. Nothing is sampled on the sphere.
 *
 * Coefficient layout (per shape, orders 2p = 2..2P): index tsr_moment_index(p, l, m) =
 * TSR_MONO_COUNT(p-1) + l(2l-1) + (m + 2l), i.e. order by order, degree 2l ascending, m
 * ascending; (p+1)(2p+1) coefficients for order 2p. The same count holds the integrals of
 * the monomials of degree 2p (layout of kernels/tsr_monomials.h), kept in `monomials`.
 *
 * Units: C^{2p} scales as length^{2p+2}. */
#ifndef TESSERA_MOMENTS_H
#define TESSERA_MOMENTS_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/soup.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { TSR_MOMENT_MAX_P = 5 }; /* orders up to 2P = 10 */

/* Coefficients (or monomial integrals) of orders 2..2P per shape. */
static inline size_t tsr_moment_count(int P) { return (size_t)(P * (4 * P * P + 15 * P + 17) / 6); }
static inline size_t tsr_moment_index(int p, int l, int m) {
  return tsr_moment_count(p - 1) + (size_t)(l * (2 * l - 1) + m + 2 * l);
}

typedef struct tsr_moments_options {
  int max_order;       /* 2P: even, 2..10; 0 = 10 */
  uint32_t chunk_size; /* triangles per kernel work item; 0 = 64 */
} tsr_moments_options;

typedef struct tsr_moments {
  int P;               /* orders 2..2P */
  size_t n_shapes;
  size_t n_coeffs;     /* per shape: tsr_moment_count(P) */
  double *area;        /* n_shapes */
  double *centroid;    /* 3*n_shapes */
  double *coeffs;      /* n_shapes*n_coeffs */
  double *monomials;   /* n_shapes*n_coeffs: ∫ s^α dA, s from the centroid */
  size_t n_triangles;  /* non-degenerate triangles integrated */
  double time_centroid_s, time_integrals_s, time_transform_s;
} tsr_moments;

/* Moments of n_shapes shapes given as CSR over the soup's triangles (shape k = triangles
 * [offsets[k], offsets[k+1]) of `triangles`; a triangle may belong to several shapes).
 * Triangles flagged in `degenerate` (may be NULL) are skipped. Runs the kernel on an OpenCL
 * device or the C reference otherwise; both agree within 1e-12 relative to the scale
 * ∫|s|^{2p} dA of each order (docs/tolerances.md). `out` is overwritten.
 * Errors: TSR_ERR_ARGUMENT (order), TSR_ERR_MEMORY, TSR_ERR_OPENCL. */
tsr_status tsr_moments_compute(const tsr_soup *soup, size_t n_shapes, const size_t *offsets,
                               const uint32_t *triangles, const uint8_t *degenerate,
                               const tsr_moments_options *options, tsr_device *device, tsr_moments *out,
                               tsr_error *err);
/* One shape per tile. */
tsr_status tsr_moments_of_tiles(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments_options *options,
                                tsr_device *device, tsr_moments *out, tsr_error *err);
/* The whole soup as one shape (degenerate triangles by the tiles' flags if given). */
tsr_status tsr_moments_of_soup(const tsr_soup *soup, const uint8_t *degenerate, const tsr_moments_options *options,
                               tsr_device *device, tsr_moments *out, tsr_error *err);
void tsr_moments_free(tsr_moments *m);

/* SH coefficients of order 2p (p <= P) from monomial integrals of degree 2p (both in the
 * layouts above, `mono` pointing at the shape's whole monomial vector). */
void tsr_moments_from_monomials(int P, const double *mono, double *coeffs);

/* M^{2p}(ω) from one shape's coefficient vector; ω need not be unit (it is normalised). */
double tsr_moment_value(const double *coeffs, int p, const double omega[3]);
/* The homogeneous polynomial G of degree 2p (layout of host/poly3.h) equal to M^{2p} on the
 * unit sphere: G(x) = Σ C^{2p}_{2l,m} R_{2l}^m(x) |x|^{2(p-l)}. */
void tsr_moment_polynomial(const double *coeffs, int p, double *poly);
/* Rotates one shape's coefficient vector (orders 2..2P): out = coefficients of the shape
 * turned by R (3x3 row-major orthogonal; det -1 allowed, see tessera/sh.h). out may not alias. */
void tsr_moments_rotate(int P, const double *coeffs, const double R[9], double *out);

#ifdef __cplusplus
}
#endif
#endif
