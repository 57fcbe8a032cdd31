/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — congruence descriptor and congruence classes of shapes (thesis §4.5.2,
 * eq. 4.9–4.10, Tables 4.9–4.10).
 *
 * Descriptor (eq. 4.10): d^{2k}_{2l} = Σ_m (C^{2k}_{2l,m})², k = 1..P, l = 0..k. Rotations act
 * on each degree 2l by an orthogonal matrix and mirrors only change signs, so every d is
 * invariant under isometries (Kazhdan et al. 2003).
 *
 * Comparison features (scale-aware, what the classes compare): for each shape
 *   log(area), log(s_k) with s_k = (C^{2k}_{0,0})^{1/(2k+2)} (a length),
 *   r_{k,l} = sqrt(d^{2k}_{2l}) / C^{2k}_{0,0} for l = 1..k (dimensionless, linear in the
 *   coefficients so that values near zero are not amplified).
 * Differences of these are relative differences: two shapes are descriptor-equal at relative
 * tolerance τ when their feature vectors are within Euclidean distance τ. A vertex moved by
 * δ changes the features by about (2k+2)·δ/size, so τ = 10·ε for a geometric tolerance ε
 * (fraction of the shape's diagonal) is the default.
 *
 * Classes: shapes in index order; each shape not yet classed starts a class and collects every
 * unclassed shape whose features are within τ of its own (FLANN k-d tree radius search, exact).
 * Classes are numbered by their first (lowest-index) member, the representative, so the result
 * does not depend on thread count or device. Shapes with zero area form a class of their own
 * each. Cheap exact invariants (area, and the descriptor itself) are all the descriptor stage
 * uses; triangle counts are NOT used (copies may be meshed differently). The symmetry and
 * isometry stages refine these classes (tsr_classes_refine). */
#ifndef TESSERA_CLASSES_H
#define TESSERA_CLASSES_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/moments.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Components of D_{2P}: Σ_{k=1..P} (k+1). */
static inline size_t tsr_descriptor_size(int P) { return (size_t)(P * (P + 3) / 2); }
/* Feature vector length: 1 + P + P(P+1)/2. */
static inline size_t tsr_feature_size(int P) { return (size_t)(1 + P + P * (P + 1) / 2); }

/* D_{2P} of one shape (coefficient vector of a tsr_moments with m->P >= P), layout k-major:
 * d^{2}_{0}, d^{2}_{2}, d^{4}_{0}, d^{4}_{2}, d^{4}_{4}, ... */
void tsr_descriptor(const double *coeffs, int P, double *out);
/* Comparison features of one shape (see above); area > 0 expected (else all zeros). */
void tsr_descriptor_features(const double *coeffs, double area, int P, double *out);

typedef struct tsr_class_options {
  int max_order;    /* 2P used by the descriptor: even, 2..m->P*2; 0 = min(8, 2 m->P) */
  double tolerance; /* τ, relative; 0 = 1e-5 (= 10 x the default geometric tolerance 1e-6) */
  const double *shape_tolerance; /* NULL, or m->n_shapes values: shape s looks for the shapes within
                                    max(τ, shape_tolerance[s]) of its features (a file rounded to a
                                    few digits moves the features of small shapes more; borrowed) */
} tsr_class_options;

typedef struct tsr_classes {
  size_t n_shapes;
  size_t n_classes;
  uint32_t *class_of;       /* n_shapes */
  size_t *class_offsets;    /* n_classes+1 */
  uint32_t *class_members;  /* n_shapes, grouped by class, ascending; first = representative */
  int P;                    /* descriptor order used (2P) */
  double tolerance;         /* τ used */
  double *features;         /* n_shapes * tsr_feature_size(P) */
  double time_s;
} tsr_classes;

/* Errors: TSR_ERR_ARGUMENT (order/tolerance), TSR_ERR_MEMORY. */
tsr_status tsr_classes_build(const tsr_moments *m, const tsr_class_options *options, tsr_classes *out, tsr_error *err);

/* Splits classes: two members stay together only when `same(rep_or_member_a, b, user)`
 * says so, applied against each sub-class's first member in index order (a shape joins the
 * first sub-class whose first member it matches, else starts a new one). Used to require equal
 * symmetry groups (thesis Table 4.10) and a verified isometry. Renumbers classes by first
 * member. `same` must be symmetric and deterministic. */
tsr_status tsr_classes_refine(tsr_classes *c, int (*same)(uint32_t a, uint32_t b, void *user), void *user,
                              tsr_error *err);

void tsr_classes_free(tsr_classes *c);

#ifdef __cplusplus
}
#endif
#endif
