/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Decimal number parsing for the native loaders.
 * Fast path after W. D. Clinger, "How to read floating point numbers accurately" (PLDI 1990):
 * when the decimal significand w is below 2^53 and the power of ten p satisfies |p| <= 22,
 * both w and 10^|p| are exact doubles and one IEEE multiplication or division gives the
 * correctly rounded result. Other inputs fall back to strtod, which is also exact. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "numparse.h"

static const double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                  1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static int is_digit(char c) { return c >= '0' && c <= '9'; }

static const char *slow_path(const char *p, const char *end, double *out) {
  char buf[128];
  size_t n = (size_t)(end - p);
  if (n >= sizeof buf) n = sizeof buf - 1;
  memcpy(buf, p, n);
  buf[n] = '\0';
  char *stop = NULL;
  errno = 0;
  double v = strtod(buf, &stop);
  if (stop == buf) return NULL;
  *out = v;
  return p + (stop - buf);
}

const char *tsr_parse_double(const char *p, const char *end, double *out) {
  const char *s = p;
  int neg = 0;
  if (s < end && (*s == '-' || *s == '+')) {
    neg = (*s == '-');
    ++s;
  }
  uint64_t w = 0;
  int ndig = 0, exp10 = 0, any = 0;
  while (s < end && is_digit(*s)) {
    if (ndig < 19) {
      w = w * 10 + (uint64_t)(*s - '0');
      if (w) ++ndig;
    } else {
      ++exp10; /* digits beyond 19 are dropped: only the slow path is exact then */
      ndig = 99;
    }
    ++s;
    any = 1;
  }
  if (s < end && *s == '.') {
    ++s;
    while (s < end && is_digit(*s)) {
      if (ndig < 19) {
        w = w * 10 + (uint64_t)(*s - '0');
        if (w) ++ndig;
        --exp10;
      } else {
        ndig = 99;
      }
      ++s;
      any = 1;
    }
  }
  if (!any) return slow_path(p, end, out); /* "nan", "inf", ".e" ... */
  if (s < end && (*s == 'e' || *s == 'E')) {
    const char *e = s + 1;
    int eneg = 0;
    if (e < end && (*e == '-' || *e == '+')) {
      eneg = (*e == '-');
      ++e;
    }
    if (e < end && is_digit(*e)) {
      int ev = 0;
      while (e < end && is_digit(*e)) {
        if (ev < 100000) ev = ev * 10 + (*e - '0');
        ++e;
      }
      exp10 += eneg ? -ev : ev;
      s = e;
    }
  }
  if (ndig > 19 || w > (UINT64_C(1) << 53) || exp10 < -22 || exp10 > 22) return slow_path(p, end, out);
  double v = (double)w;
  if (exp10 < 0)
    v /= kPow10[-exp10];
  else
    v *= kPow10[exp10];
  *out = neg ? -v : v;
  return s;
}

const char *tsr_parse_int64(const char *p, const char *end, int64_t *out) {
  const char *s = p;
  int neg = 0;
  if (s < end && (*s == '-' || *s == '+')) {
    neg = (*s == '-');
    ++s;
  }
  if (s >= end || !is_digit(*s)) return NULL;
  uint64_t v = 0;
  while (s < end && is_digit(*s)) {
    if (v > (UINT64_C(1) << 62)) return NULL;
    v = v * 10 + (uint64_t)(*s - '0');
    ++s;
  }
  if (v > (uint64_t)INT64_MAX) return NULL;
  *out = neg ? -(int64_t)v : (int64_t)v;
  return s;
}
