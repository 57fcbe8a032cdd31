/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Small internal helpers shared by the host code: checked allocation with overflow tests,
 * wall-clock time, thread counts. Not part of the public API. */
#ifndef TSR_UTIL_H
#define TSR_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* n*size bytes, or NULL when the product overflows or malloc fails. */
/* n elements of `size` bytes (NULL on overflow or exhaustion; free with free()). Arrays of
 * 32 MiB and more are aligned to 2 MiB and marked for transparent huge pages: on the scales
 * tessera runs at, first-touch page faults of 4 KiB pages cost more than the work done in the
 * memory (a 12.7 M-triangle soup touches gigabytes). */
void *tsr_alloc_array(size_t n, size_t size);
void *tsr_calloc_array(size_t n, size_t size);
/* Grows *p (holding *cap elements of `size` bytes) to at least `need` elements. 0 on success. */
int tsr_grow(void **p, size_t *cap, size_t need, size_t size);

/* Seconds on a monotonic clock. */
double tsr_now(void);

/* Worker threads: `requested` if > 0, else the OpenMP default (all cores). */
int tsr_threads(int requested);

/* Peak resident set size of this process in bytes (from /proc/self/status), 0 if unknown. */
size_t tsr_peak_rss(void);

static inline double tsr_sq(double x) { return x * x; }

/* Writes x as printf("%.*g", digits, x) does, byte for byte, with its terminating NUL, into buf
 * (size >= 32 bytes), and returns the length; digits < 1 counts as 1. Fast and exact for the
 * usual magnitudes, snprintf otherwise (format_number.c). */
size_t tsr_format_g(char *buf, size_t size, double x, int digits);
/* The double that strtod reads back from tsr_format_g's text for x. */
double tsr_round_digits(double x, int digits);
/* Decimal digits of v with a NUL (buf of 11 bytes or more); returns the length. */
size_t tsr_format_u32(char *buf, uint32_t v);

#endif
