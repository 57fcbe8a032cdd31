/* SPDX-License-Identifier: GPL-3.0-or-later */
/* One case of the symmetry-group catalogue, shared by bench/bench_group_catalogue.c
 * and tests/test_group_catalogue.c: catalogue entry `index` (bench/gen/catalogue_solids.c) moved
 * by a random rigid motion and written with `digits` significant digits (each coordinate through
 * "%.*g" and strtod: what a file written that way holds); the tolerance by the rounding rule
 * (1e-6, tessera's default, when the largest vertex rounding error is below a quarter of it
 * relative to the bounding-box diagonal, else 1e-4); the expected group from the brute force
 * (tests/brute_group.c) at tolerance x diagonal on the rounded mesh; and the library's group of
 * the whole shape, computed as `tessera symmetry` does (tiles for the degenerate flags, then
 * tsr_symmetry_detect of all triangles with that tolerance). */
#ifndef TSR_TEST_CATALOGUE_CASE_H
#define TSR_TEST_CATALOGUE_CASE_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tsr_gen.h"

typedef struct catalogue_case {
  char name[32], family[16];
  int digits;
  uint64_t seed;          /* run seed: the mesh is tsr_gen_solids_moved(index, digits, seed, motion) */
  tsr_gen_motion motion;  /* FAR (translation up to a diagonal per axis) or NEAR (centred) */
  size_t n_vertices, n_triangles;
  double rounding;        /* largest |rounded - exact| over vertices, / diagonal */
  double tolerance;       /* relative to the diagonal: 1e-6 or 1e-4 */
  char exact[16];         /* brute force on the unrounded, unmoved mesh at 1e-9 x diagonal */
  int exact_order;
  char expected[16];      /* brute force on the rounded mesh at tolerance x diagonal */
  int expected_order;
  char got[16];           /* tessera */
  int got_order;
  int expected_closed;    /* brute_group.closed: the maps within tolerance formed a group */
  int asserted;           /* the expectation is a group and either the rounding is below a quarter of the tolerance
                             (rounding < tolerance / 4) or the rounded mesh still has the exact
                             group on its vertices (expected == exact; 4 digits at 1e-4, where the
                             rounding is above a quarter of the tolerance); otherwise the rounding
                             broke the symmetry at this tolerance, the group depends on how
                             distances are measured, and the case is reported but not asserted */
  int pass;               /* got == expected (name and order) */
  int got_exact;          /* got == exact (name and order) */
  int half_order;         /* elements the brute force finds on the rounded mesh at tolerance / 2 */
  int contained;          /* every one of them is an element of tessera's group (entries within
                             0.02): what a case that is not asserted must still satisfy, since
                             each moves every vertex onto a vertex within half the tolerance and
                             so has d_A within it too; -1 when tessera's group is continuous */
  int group_ok;           /* tessera's group is a group its name and order describe (closed, census
                             of the name: tsr_symmetry_check_group); 1 for continuous groups */
  char group_why[160];    /* why not */
  double brute_s, library_s;
  char error[160];        /* non-empty when the case could not be run */
} catalogue_case;

/* Runs the case (device may be NULL: the C path); returns 0, or -1 with c->error set (then
 * c->pass = 0). The rounded mesh is tsr_gen_solids_moved(index, digits, seed, motion): the file
 * `tessera-gen catalogue OUT --digits D --seed S [--near]` writes for it. */
int catalogue_case_run(size_t index, int digits, uint64_t seed, tsr_gen_motion motion, tsr_device *device,
                       catalogue_case *c);

#endif
