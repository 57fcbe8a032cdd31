/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Helpers for threads, time and memory (see util.h). */
#include <omp.h>
#include <stdio.h>
#include <time.h>

#include <string.h>
#include <sys/mman.h>

#include "util.h"

enum { HUGE_ARRAY_BYTES = 32u << 20, HUGE_PAGE_BYTES = 2u << 20 };

void *tsr_alloc_array(size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) return NULL;
  size_t bytes = n * size;
  if (bytes >= HUGE_ARRAY_BYTES) {
    void *p = NULL;
    if (posix_memalign(&p, HUGE_PAGE_BYTES, bytes)) return NULL;
    madvise(p, bytes & ~(size_t)(HUGE_PAGE_BYTES - 1), MADV_HUGEPAGE); /* a hint: failure is harmless */
    return p;
  }
  return malloc(bytes ? bytes : 1);
}

void *tsr_calloc_array(size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) return NULL;
  if (n * size >= HUGE_ARRAY_BYTES) {
    void *p = tsr_alloc_array(n, size);
    if (p) memset(p, 0, n * size);
    return p;
  }
  return calloc(n ? n : 1, size ? size : 1);
}

int tsr_grow(void **p, size_t *cap, size_t need, size_t size) {
  if (need <= *cap) return 0;
  size_t ncap = *cap ? *cap : 16;
  while (ncap < need) {
    if (ncap > SIZE_MAX / 2) return -1;
    ncap *= 2;
  }
  if (size && ncap > SIZE_MAX / size) return -1;
  void *q = realloc(*p, ncap * size);
  if (!q) return -1;
  *p = q;
  *cap = ncap;
  return 0;
}

double tsr_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int tsr_threads(int requested) {
  if (requested > 0) return requested;
  int n = omp_get_max_threads();
  return n > 0 ? n : 1;
}

size_t tsr_peak_rss(void) {
  FILE *f = fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  size_t kb = 0;
  while (fgets(line, sizeof line, f))
    if (sscanf(line, "VmHWM: %zu kB", &kb) == 1) break;
  fclose(f);
  return kb * 1024;
}
