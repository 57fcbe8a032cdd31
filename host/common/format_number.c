/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Decimal output of doubles, byte for byte what C's printf("%.*g") writes (ISO C11 7.21.6.1, the
 * g conversion, with glibc's exact round-half-even on the binary value), and the double that a
 * correctly rounding reader (strtod) gets back from it. Why not printf: the flat X3D of a
 * 12.7 M-triangle scene holds 19 M numbers, and the lossless check re-reads as many; glibc's
 * exact multi-precision path cost about a sixth of the whole `analyze` there.
 *
 * Method: x = m 2^q exactly (m < 2^53). For the significant digits we need N = round(x 10^s),
 * s = P - 1 - X, X the decimal exponent of the rounded value. When 0 <= s <= 25 and q + s <= 0,
 * x 10^s = m 5^s / 2^-(q+s): the numerator fits in 128 bits (5^25 < 2^59), so the quotient and
 * the remainder are exact and so is the rounding, ties included (the printf rule; a tie needs an
 * exact binary half, e.g. 0.125 at two digits). Other values (|x| >= 10^P, tiny, integral
 * beyond 2^53, not finite) go to snprintf/strtod, which are exact too. The tests compare both
 * ways on random values of every magnitude (test_format_number). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

typedef unsigned __int128 u128;

static const uint64_t pow10_u64[20] = {1ull,
                                       10ull,
                                       100ull,
                                       1000ull,
                                       10000ull,
                                       100000ull,
                                       1000000ull,
                                       10000000ull,
                                       100000000ull,
                                       1000000000ull,
                                       10000000000ull,
                                       100000000000ull,
                                       1000000000000ull,
                                       10000000000000ull,
                                       100000000000000ull,
                                       1000000000000000ull,
                                       10000000000000000ull,
                                       100000000000000000ull,
                                       1000000000000000000ull,
                                       10000000000000000000ull};

/* N = round-half-even(m 2^q 10^s) for 0 <= s <= 25, q + s <= 0; 0 when out of that range. */
static int scaled_round(uint64_t m, int q, int s, uint64_t *n) {
  if (s < 0 || s > 25 || q + s > 0) return 0;
  int shift = -(q + s);
  u128 num = (u128)m;
  for (int i = 0; i < s; ++i) num *= 5;
  if (shift >= 128) return 0;
  u128 quo = num >> shift, rem = shift ? num & (((u128)1 << shift) - 1) : 0;
  if (shift) {
    u128 half = (u128)1 << (shift - 1);
    if (rem > half || (rem == half && (quo & 1))) ++quo;
  }
  if (quo >> 64) return 0;
  *n = (uint64_t)quo;
  return 1;
}

/* The P significant digits of |x| > 0 (finite) as the integer *digits in [10^(P-1), 10^P) and
 * the decimal exponent *exp10 of the first, as printf rounds them; 0 when outside the exact range. */
static int significant_digits(double ax, int P, uint64_t *digits, int *exp10) {
  int e2;
  double fr = frexp(ax, &e2);            /* ax = fr 2^e2, fr in [0.5, 1) */
  uint64_t m = (uint64_t)ldexp(fr, 53); /* exact: 53 bits */
  int q = e2 - 53;
  int X = (int)floor(log10(ax)); /* may be off by one near powers of ten: corrected below */
  for (int attempt = 0; attempt < 3; ++attempt) {
    uint64_t n;
    if (!scaled_round(m, q, P - 1 - X, &n)) return 0;
    if (n >= pow10_u64[P]) {
      ++X;
      continue;
    }
    if (n < pow10_u64[P - 1]) {
      --X;
      continue;
    }
    *digits = n, *exp10 = X;
    return 1;
  }
  return 0;
}

size_t tsr_format_g(char *buf, size_t size, double x, int digits) {
  int P = digits < 1 ? 1 : digits;
  if (P > 17 || size < 32 || !isfinite(x) || x == 0) return (size_t)snprintf(buf, size, "%.*g", P, x);
  uint64_t n;
  int X;
  if (!significant_digits(fabs(x), P, &n, &X)) return (size_t)snprintf(buf, size, "%.*g", P, x);
  char d[20];
  for (int i = P - 1; i >= 0; --i) d[i] = (char)('0' + n % 10), n /= 10;
  int nd = P; /* trailing zeros go (no '#' flag) */
  while (nd > 1 && d[nd - 1] == '0') --nd;
  char *w = buf;
  if (signbit(x)) *w++ = '-';
  if (X >= -4 && X < P) { /* %f style with P - 1 - X decimals */
    if (X >= 0) {
      for (int i = 0; i <= X; ++i) *w++ = d[i]; /* X + 1 <= P digits before the point */
      if (nd > X + 1) {
        *w++ = '.';
        for (int i = X + 1; i < nd; ++i) *w++ = d[i];
      }
    } else {
      *w++ = '0';
      *w++ = '.';
      for (int i = 0; i < -X - 1; ++i) *w++ = '0';
      for (int i = 0; i < nd; ++i) *w++ = d[i];
    }
  } else { /* %e style with P - 1 decimals */
    *w++ = d[0];
    if (nd > 1) {
      *w++ = '.';
      for (int i = 1; i < nd; ++i) *w++ = d[i];
    }
    *w++ = 'e';
    int ex = X;
    *w++ = ex < 0 ? '-' : '+';
    if (ex < 0) ex = -ex;
    if (ex >= 100) *w++ = (char)('0' + ex / 100);
    *w++ = (char)('0' + ex / 10 % 10);
    *w++ = (char)('0' + ex % 10);
  }
  *w = 0;
  return (size_t)(w - buf);
}

/* Powers of ten exact in a double: 10^k = 5^k 2^k, and 5^k < 2^53 for k <= 22. */
static const double pow10_exact[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                       1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

double tsr_round_digits(double x, int digits) {
  int P = digits < 1 ? 1 : digits;
  if (P <= 15 && isfinite(x) && x != 0) {
    uint64_t n;
    int X;
    if (significant_digits(fabs(x), P, &n, &X)) {
      /* the value written is n 10^k; n < 2^53 and 10^|k| exact, so one multiplication or
       * division rounds it correctly, as strtod does (Clinger's fast path) */
      int k = X - (P - 1);
      double v;
      if (k >= 0 && k <= 22) v = (double)n * pow10_exact[k];
      else if (k < 0 && k >= -22) v = (double)n / pow10_exact[-k];
      else goto slow;
      return signbit(x) ? -v : v;
    }
  }
slow:;
  char buf[64];
  snprintf(buf, sizeof buf, "%.*g", P, x);
  return strtod(buf, NULL);
}

size_t tsr_format_u32(char *buf, uint32_t v) {
  char t[10];
  int n = 0;
  do t[n++] = (char)('0' + v % 10), v /= 10;
  while (v);
  for (int i = 0; i < n; ++i) buf[i] = t[n - 1 - i];
  buf[n] = 0;
  return (size_t)n;
}
