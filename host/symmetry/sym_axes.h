/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Candidate symmetry axes: zeros of the tangential gradient of M^{2p} on the sphere
 * (thesis §4.4.1, Theorem 8). Internal to the symmetry stage. */
#ifndef TSR_SYM_AXES_H
#define TSR_SYM_AXES_H

#include <stddef.h>

typedef struct tsr_critical_dir {
  double dir[3];   /* unit; sign canonical (first component above 1e-12 in magnitude positive) */
  double value;    /* M^{2p}(dir): a rotation-invariant label */
  int p;           /* order 2p it is a critical point of */
  int kind;        /* +1 maximum, -1 minimum, 0 saddle, 2 degenerate (a circle or a plateau) */
  double residual; /* |tangential gradient| / mean value of M^{2p} at dir */
} tsr_critical_dir;

/* Mean value of M^{2p} over the sphere, C^{2p}_{0,0} / sqrt(4π): the scale of gradients. */
double tsr_moment_mean(const double *coeffs, int p);

/* Relative anisotropy of order 2p: sqrt(Σ_{l>=1} d_{2l}) / C_{0,0} (0 = constant function). */
double tsr_moment_anisotropy(const double *coeffs, int p);

/* All critical points of M^{2p} (as a function on the sphere, ω ~ -ω identified): samples
 * the gradient norm on a geodesic grid (icosahedron refined 4 times, 2562 directions), takes
 * its local minima over the grid and runs Newton's method on the sphere from each (analytic
 * gradient and Hessian of the degree-2p polynomial), merges duplicates. Returns the number
 * written (at most cap). */
int tsr_moment_critical_points(const double *coeffs, int p, tsr_critical_dir *out, int cap);
/* The same on the geodesic grid of `level` (0..5; 4 above: 2562 directions, 3: 642). */
int tsr_moment_critical_points_level(const double *coeffs, int p, int level, tsr_critical_dir *out, int cap);

/* Tangential gradient of M^{2p} at unit direction d, divided by the mean of M^{2p}. */
double tsr_moment_gradient_residual(const double *coeffs, int p, const double d[3]);

/* Refines d (unit, in place) to a common critical point of the orders listed (Gauss-Newton
 * on the sum of squared normalised tangential gradients). Returns the final residual (max
 * over orders). */
double tsr_refine_common_critical(const double *coeffs, const int *orders, int n_orders, double d[3]);

/* The geodesic grid used above (icosahedron refined `level` times): directions and
 * neighbour lists, built once; level 0..5. Thread-safe. */
typedef struct tsr_geodesic_grid {
  int n;
  const double *dirs;      /* 3n */
  const int *nbr_offsets;  /* n+1 */
  const int *nbrs;
} tsr_geodesic_grid;
const tsr_geodesic_grid *tsr_geodesic(int level);

/* Eigen-decomposition of the symmetric 3x3 matrix A (cyclic Jacobi, to 1e-16 of its diagonal):
 * eigenvalues w[3] in no particular order, unit eigenvectors as the columns of V (row-major). */
void tsr_sym_eigen3(const double A[9], double w[3], double V[9]);

#endif
