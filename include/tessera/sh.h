/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — real spherical harmonics and their rotations (thesis §4.3).
 *
 * Basis (orthonormal on the unit sphere), with the associated Legendre functions taken
 * WITHOUT the Condon–Shortley phase, P_l^m(t) = (1-t^2)^(m/2) d^m/dt^m P_l(t):
 *   Y_l^m  = sqrt(2) N_l^m P_l^m(cos θ) cos(m φ)      m > 0
 *   Y_l^0  =         N_l^0 P_l(cos θ)
 *   Y_l^m  = sqrt(2) N_l^|m| P_l^|m|(cos θ) sin(|m| φ) m < 0
 *   N_l^m  = sqrt((2l+1)/(4π) (l-|m|)!/(l+|m|)!)
 * so Y_1^-1, Y_1^0, Y_1^1 are sqrt(3/4π) times y, z, x.
 *
 * Full-basis layout: Y_l^m at index l*l + l + m (l = 0..lmax, m = -l..l).
 * Rotation blocks: D_l is a (2l+1)x(2l+1) row-major block starting at
 * tsr_sh_rotation_offset(l) = sum_{l'<l} (2l'+1)^2, rows/columns indexed by m + l.
 * Convention (tested on meshes): if f(ω) = sum_m c_m Y_l^m(ω) and g(ω) = f(Rᵀω) (g is f
 * turned by R), then g's coefficients are D_l(R) c. */
#ifndef TESSERA_SH_H
#define TESSERA_SH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { TSR_SH_MAX_L = 12 };

static inline int tsr_sh_index(int l, int m) { return l * l + l + m; }
static inline int tsr_sh_rotation_offset(int l) { return l * (4 * l * l - 1) / 3; } /* sum (2l'+1)^2 */
static inline size_t tsr_sh_rotation_size(int lmax) { return (size_t)tsr_sh_rotation_offset(lmax + 1); }

/* All Y_l^m(dir) for l <= lmax (lmax <= TSR_SH_MAX_L) into out[(lmax+1)^2]; dir need not be
 * unit length (it is normalised; the zero vector gives the value at +z). */
void tsr_sh_eval(int lmax, const double dir[3], double *out);

/* Monomial coefficients (layout of host/poly3.h, degree l) of the regular solid harmonic
 * R_l^m(x) = |x|^l Y_l^m(x/|x|), a homogeneous polynomial of degree l. Owned by the library,
 * valid for the whole run; l <= TSR_SH_MAX_L. Thread-safe. */
const double *tsr_solid_harmonic(int l, int m);

/* The real Wigner matrices D_0(R) .. D_lmax(R) of the rotation R (3x3 row-major, det +1),
 * by the recurrence of Ivanic & Ruedenberg (J. Phys. Chem. 100, 6342, 1996; erratum 102,
 * 9099, 1998). D must hold tsr_sh_rotation_size(lmax) doubles. For det R = -1 pass -R:
 * even-degree functions do not see the central inversion. */
void tsr_sh_rotation(int lmax, const double R[9], double *D);

/* S_p^l of thesis eq. 4.3: sin^{2p}(β) = sum_{l=0..p} S_p^l Y_{2l}^0(β). */
double tsr_sin_power_coefficient(int p, int l);

#ifdef __cplusplus
}
#endif
#endif
