/* SPDX-License-Identifier: GPL-3.0-or-later */
/* host/common/format_number.c against the C library: tsr_format_g must write exactly what
 * snprintf("%.*g") writes and tsr_round_digits must equal strtod of that text, on random doubles
 * of every magnitude and digit count, on random bit patterns, and on the hard cases (ties that
 * are exact binary halves, carries into a new power of ten, the %f/%e switch, signed zero). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "util.h"

static size_t mismatches;

static void one(double x, int digits) {
  char want[64], got[64];
  snprintf(want, sizeof want, "%.*g", digits, x);
  memset(got, '#', sizeof got);
  size_t n = tsr_format_g(got, sizeof got, x, digits);
  double back = strtod(want, NULL), mine = tsr_round_digits(x, digits);
  int same_back = (isnan(back) && isnan(mine)) || (memcmp(&back, &mine, sizeof back) == 0);
  if (strcmp(want, got) || n != strlen(want) || !same_back) {
    if (mismatches++ < 10)
      CHECK(0, "x = %a (%.17g), %d digits: printf '%s', tsr_format_g '%s' (length %zu), strtod %a, tsr_round_digits %a", x, x,
            digits, want, got, n, back, mine);
  }
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng r;
  tsr_rng_seed(&r, seed);
  /* hard cases */
  const double special[] = {0.0, -0.0, 1.0, -1.0, 0.125, 0.375, 2.5, 0.5, 1e-4, 9.99995e-5, 1e-5, 99999.95, 999999999.5,
                            123456789.0, 1e9, 1e15, 1e16, 1e17, 1e22, 1e23, 0.1, 0.2, 0.3, 1.0 / 3, 2.0 / 3, 9.5, 95.0,
                            0.95, 0.0095, 1e-300, 5e-324, DBL_MAX, DBL_MIN, 4503599627370496.5, 9007199254740993.0,
                            INFINITY, -INFINITY, NAN};
  for (size_t i = 0; i < sizeof special / sizeof *special; ++i)
    for (int d = 0; d <= 17; ++d) one(special[i], d);
  /* ties: k + 1/2 scaled by powers of two are exact halves at some digit count */
  for (int i = 0; i < 20000; ++i) {
    double k = (double)(tsr_rng_next(&r) % 100000000) + 0.5;
    one(ldexp(k, -(int)(tsr_rng_next(&r) % 12)), 1 + (int)(tsr_rng_next(&r) % 12));
  }
  /* every magnitude, both signs, every digit count */
  for (int i = 0; i < 400000; ++i) {
    double mant = tsr_rng_uniform(&r) * 9 + 1, e = (double)((int)(tsr_rng_next(&r) % 60) - 30);
    double x = mant * pow(10, e) * (tsr_rng_next(&r) & 1 ? -1 : 1);
    one(x, 1 + (int)(tsr_rng_next(&r) % 17));
  }
  /* scene coordinates written with the X3D default of 9 digits */
  for (int i = 0; i < 400000; ++i) one(tsr_rng_range(&r, -2000, 2000), 9);
  /* decimal numbers as the loaders read them, re-written at the same or fewer digits */
  for (int i = 0; i < 100000; ++i) {
    char t[40];
    snprintf(t, sizeof t, "%.*g", 1 + (int)(tsr_rng_next(&r) % 9), tsr_rng_range(&r, -1000, 1000));
    one(strtod(t, NULL), 1 + (int)(tsr_rng_next(&r) % 17));
  }
  /* random bit patterns (every exponent, subnormals and non-finite values included) */
  for (int i = 0; i < 200000; ++i) {
    uint64_t bits = tsr_rng_next(&r);
    double x;
    memcpy(&x, &bits, sizeof x);
    one(x, 1 + (int)(tsr_rng_next(&r) % 17));
  }
  /* unsigned integers */
  for (int i = 0; i < 100000; ++i) {
    uint32_t v = i < 1000 ? (uint32_t)i : (uint32_t)tsr_rng_next(&r);
    if (i == 1000) v = UINT32_MAX;
    char want[16], got[16];
    snprintf(want, sizeof want, "%u", v);
    size_t n = tsr_format_u32(got, v);
    CHECK(!strcmp(want, got) && n == strlen(want), "%u: '%s' vs '%s'", v, want, got);
  }
  CHECK(mismatches == 0, "%zu mismatches in all", mismatches);
  return tsr_test_finish();
}
