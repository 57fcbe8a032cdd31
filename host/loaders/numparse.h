/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Exact, fast parsing of ASCII numbers from a memory range (not NUL-terminated). */
#ifndef TSR_NUMPARSE_H
#define TSR_NUMPARSE_H

#include <stdint.h>

/* Parses a decimal floating-point number starting at p (no leading blanks skipped) and
 * stops at or before end. Returns the first character after the number, or NULL when p
 * does not start a number. The value is the correctly rounded double: the Clinger fast path
 * (significand < 2^53 and |exponent| <= 22, one exact operation) covers the numbers scene
 * files write, everything else goes through strtod. "nan"/"inf" parse to NaN/Inf so the
 * caller can report them. */
const char *tsr_parse_double(const char *p, const char *end, double *out);

/* Parses an optionally signed decimal integer. Returns NULL when p does not start one or it
 * does not fit in int64. */
const char *tsr_parse_int64(const char *p, const char *end, int64_t *out);

static inline int tsr_is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
static inline const char *tsr_skip_blanks(const char *p, const char *end) {
  while (p < end && tsr_is_blank(*p)) ++p;
  return p;
}
static inline const char *tsr_skip_space(const char *p, const char *end) { /* blanks and newlines */
  while (p < end && (tsr_is_blank(*p) || *p == '\n')) ++p;
  return p;
}

#endif
