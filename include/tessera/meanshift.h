/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — mean-shift clustering in the transformation space Γ = R³ × RP³ (thesis §8.3.2,
 * §8.3.4 and Appendix C; Comaniciu & Meer 2002; neighbours on RP³ after Atramentov & LaValle
 * 2002).
 *
 * A point of Γ is an isometry x ↦ R x + t written as (t, q): t the translation, q a unit
 * quaternion (w, x, y, z) of the rotation R, with q and −q the same rotation. Improper maps are
 * clustered apart by the caller (Γ⁻, stored as the rotation −K of the improper K); this module
 * sees rotations only.
 *
 * Metric: dist²(a, b) = mu_t |t_a − t_b|² + mu_q θ(a, b)², where θ = 2 acos(|q_a · q_b|) is the
 * angle of the rotation between them (0..π; the sign of q does not matter).
 *
 * Kernel: Epanechnikov, whose mean-shift step is the flat mean over the ball dist ≤ h
 * (Appendix C, eq. C.4). The mean of the rotations in the ball is the normalised sum of their
 * quaternions, each taken with the sign that makes q · q_current ≥ 0 (the chordal L2 mean on
 * RP³); the mean of the translations is their arithmetic mean.
 *
 * Every point is shifted from its own position until the step is below `convergence` (in the
 * metric) or `max_iterations` steps were taken. Converged positions closer than `merge_radius`
 * join one mode (single linkage, in a fixed order: the result does not depend on the input
 * order, the thread count or the device, within the tolerance of docs/tolerances.md).
 *
 * Two paths compute the same iterations: the C reference (always built, OpenMP) and the OpenCL
 * kernel kernels/meanshift.cl (one work-item per point). Neighbour candidates of each iterate
 * come from a uniform grid on the translations (cells of side ≥ h / sqrt(mu_t), sorted cell keys
 * searched by bisection: the 27 cells around the iterate), built once on the host; the kernel
 * searches the same arrays. Quaternions are given a canonical sign and the points sorted by cell
 * and coordinates first, so every sum runs in an order fixed by the set of points: the result is
 * bit for bit the same for any input order, any signs of the input quaternions and any thread
 * count; kernel and C reference perform the same operations (see docs/tolerances.md).
 *
 * Cost: each step of each point scans the candidates of its 27 cells, so a mode of support k
 * costs about k² candidate tests per step; a cloud of n points on M modes, n² / M. */
#ifndef TESSERA_MEANSHIFT_H
#define TESSERA_MEANSHIFT_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tsr_gamma_point {
  double t[3]; /* translation */
  double q[4]; /* unit quaternion (w, x, y, z); q ~ −q */
} tsr_gamma_point;

typedef struct tsr_meanshift_options {
  double mu_t;          /* weight of |Δt|²; > 0 */
  double mu_q;          /* weight of θ² (radians²); > 0 */
  double bandwidth;     /* h, the radius of the flat kernel in the metric; > 0 */
  double convergence;   /* stop a point when its step is below this; 0: 1e-3 h */
  double merge_radius;  /* converged points closer than this share a mode; 0: h / 2 */
  int max_iterations;   /* cap per point; 0: 100 */
} tsr_meanshift_options;

typedef struct tsr_meanshift_result {
  size_t n_points;
  size_t n_modes;
  tsr_gamma_point *modes;   /* n_modes modes, sorted by decreasing support, then by position */
  uint32_t *support;        /* n_modes: points labelled with each mode */
  uint32_t *label;          /* n_points: the mode of each input point */
  tsr_gamma_point *converged; /* n_points: where each point's iterations ended */
  int iterations;           /* the largest number of steps any point took */
  int capped;               /* points that stopped at max_iterations */
} tsr_meanshift_result;

/* Clusters points[0..n) (n may be 0). device NULL or a "cpu" device: the C reference; an
 * OpenCL device: the kernel. On success *out holds arrays it owns (free with
 * tsr_meanshift_result_free); on failure *out is zeroed and err says why (non-finite or
 * non-unit quaternion: TSR_ERR_ARGUMENT naming the point; bad options: TSR_ERR_ARGUMENT). */
tsr_status tsr_meanshift(tsr_device *device, const tsr_gamma_point *points, size_t n,
                         const tsr_meanshift_options *options, tsr_meanshift_result *out, tsr_error *err);

void tsr_meanshift_result_free(tsr_meanshift_result *result);

/* dist² of the metric above. θ is evaluated as 4 asin(|q_a − s q_b| / 2) with s = ±1 the sign
 * that makes s q_a · q_b ≥ 0 (the same angle as 2 acos(|q_a · q_b|), without the loss of
 * precision of acos near 1). */
double tsr_gamma_distance2(const tsr_gamma_point *a, const tsr_gamma_point *b, double mu_t, double mu_q);

/* The metric and bandwidth from the tolerances (docs/tolerances.md, "Mean shift in Γ"):
 * translations are measured in units of eps_t = translation_tolerance, rotations in units of
 * eps_q = rotation_tolerance radians, mu_t = 1 / eps_t², mu_q = 1 / eps_q², h = 1, so that
 * dist ≤ 1 reads "within both tolerances"; convergence, merge_radius and max_iterations are set
 * to 0 (their defaults). Both tolerances must be finite and > 0 (TSR_ERR_ARGUMENT otherwise;
 * *out is then zeroed). */
tsr_status tsr_meanshift_options_for(double translation_tolerance, double rotation_tolerance,
                                     tsr_meanshift_options *out, tsr_error *err);

/* The default tolerances of the scene stages from the relative tolerance epsilon (the symmetry
 * tolerance, relative to the bounding-box diagonal) and the scene's diagonal D:
 * eps_t = TSR_MEANSHIFT_TOLERANCE_FACTOR · epsilon · D and eps_q = eps_t / D radians (a rotation
 * by eps_q moves a point at distance D from its axis by eps_t: the two parts of the metric weigh
 * the same displacement at the scene's scale), then tsr_meanshift_options_for. The factor leaves
 * room for the error of both tiles' canonical frames in one mapping. */
#define TSR_MEANSHIFT_TOLERANCE_FACTOR 10.0
tsr_status tsr_meanshift_options_from_scene(double epsilon, double diagonal, tsr_meanshift_options *out,
                                            tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
