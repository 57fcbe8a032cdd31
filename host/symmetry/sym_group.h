/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Group-element helpers for the symmetry stage (internal; see tessera/symmetry.h). */
#ifndef TSR_SYM_GROUP_H
#define TSR_SYM_GROUP_H

#include <stddef.h>

#include "tessera/symmetry.h"

void tsr_sym_mul(const double A[9], const double B[9], double C[9]); /* C = A B (may alias) */
void tsr_sym_rotation(const double axis[3], double angle, double R[9]);
void tsr_sym_mirror(const double normal[3], double M[9]);
void tsr_sym_rotoreflection(const double axis[3], double angle, double M[9]); /* mirror ∘ rotation */
int tsr_sym_equal(const double A[9], const double B[9], double tol);          /* max |Aij - Bij| <= tol */
/* tsr_sym_classify with angles matched to fractions of 2π within tol (of a turn). */
void tsr_sym_classify_tol(const double M[9], double tol, tsr_sym_element *e);
/* tsr_symmetry_name with axes equal/perpendicular within tol (radians). */
int tsr_symmetry_name_tol(const tsr_sym_element *el, size_t n, double tol, char name[16], double principal[3]);

/* Verifies a candidate isometry on the shape: 1 when it is a symmetry (and *distance = d_A). The
 * function may replace M by a refined element that verified in its place. */
typedef int (*tsr_sym_verify_fn)(double M[9], double *distance, void *user);

/* Closes (*elements)[0..*n) under right multiplication by the listed generators (indices into
 * the array), verifying every new product (the element kept is the one verify leaves); products that fail verification are dropped and
 * clear *closed (and end the closure when stop_on_failure is set). Two matrices within same_tol
 * entrywise are the same element. Stops at max_elements (clearing *closed). The array grows
 * as needed. */
tsr_status tsr_sym_close(tsr_sym_element **elements, size_t *n, size_t *cap, size_t max_elements, size_t n_generators,
                         const size_t *generators, tsr_sym_verify_fn verify, void *user, int stop_on_failure,
                         double same_tol, int *closed, tsr_error *err);

#endif
