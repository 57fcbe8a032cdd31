/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Minimal test harness shared by the tessera tests.
 *
 * - CHECK(cond, fmt, ...) records a failure (with file:line and the message) and goes on.
 * - tsr_test_seed() gives the run's random seed: $TESSERA_TEST_SEED if set, else a fresh one
 *   from the clock and pid; it is printed on every failure so a run can be replayed.
 * - tsr_close(a, b, abs_tol, rel_tol): |a-b| <= abs_tol + rel_tol*max(|a|,|b|); NaN never
 *   compares close (a poisoned output element therefore always fails).
 * - tsr_test_shared(rel, out, size): path of a file of ../shared/data, decompressed from .xz into
 *   the build tree on first use; returns 0 when the shared folder is absent (the test should
 *   then exit with TSR_TEST_SKIP, which ctest reports as skipped) and -1 when it is present but
 *   cannot be decompressed (a failure: a missing xz must not turn into a skip). */
#ifndef TSR_TEST_CHECK_H
#define TSR_TEST_CHECK_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define TSR_TEST_SKIP 77

extern int tsr_test_failures;
uint64_t tsr_test_seed(void);
void tsr_test_fail(const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int tsr_test_finish(void); /* prints a summary, returns the exit code */

#define CHECK(cond, ...)                                   \
  do {                                                     \
    if (!(cond)) tsr_test_fail(__FILE__, __LINE__, __VA_ARGS__); \
  } while (0)

static inline int tsr_close(double a, double b, double abs_tol, double rel_tol) {
  if (isnan(a) || isnan(b)) return 0;
  double m = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
  return fabs(a - b) <= abs_tol + rel_tol * m;
}

/* xoshiro256** seeded from tsr_test_seed() (or an explicit seed). */
typedef struct { uint64_t s[4]; } tsr_rng;
void tsr_rng_seed(tsr_rng *r, uint64_t seed);
uint64_t tsr_rng_next(tsr_rng *r);
double tsr_rng_uniform(tsr_rng *r);            /* [0,1) */
double tsr_rng_range(tsr_rng *r, double a, double b);
double tsr_rng_normal(tsr_rng *r);
void tsr_rng_rotation(tsr_rng *r, double R[9]); /* uniform random rotation, row-major */

/* Path of ../shared/data/<rel> ready to read: 1; shared data absent: 0; present but unusable: -1. */
int tsr_test_shared(const char *rel, char *out, size_t size);
/* A fresh temporary directory for this test's files (under the build tree). */
const char *tsr_test_tmpdir(void);

#endif
