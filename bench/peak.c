/* SPDX-License-Identifier: GPL-3.0-or-later */
/* FMA peak measurement (see peak.h). */
#include <omp.h>
#include <stdio.h>

#include "peak.h"
#include "util.h"

#if defined(__AVX512F__)
#define LANES 8
#elif defined(__AVX__)
#define LANES 4
#else
#define LANES 2
#endif
typedef double vd __attribute__((vector_size(8 * LANES)));
enum { CHAINS = 16, INNER = 4096 };

static double run_chains(long outer, double seed) {
  vd acc[CHAINS], m, a;
  for (int i = 0; i < LANES; ++i) m[i] = 0.999999999, a[i] = 1e-9 * seed;
  for (int c = 0; c < CHAINS; ++c)
    for (int i = 0; i < LANES; ++i) acc[c][i] = c + i + seed;
  for (long o = 0; o < outer; ++o)
    for (int it = 0; it < INNER; ++it)
#pragma GCC unroll 16
      for (int c = 0; c < CHAINS; ++c) acc[c] = acc[c] * m + a; /* contracted to one FMA */
  double s = 0;
  for (int c = 0; c < CHAINS; ++c)
    for (int i = 0; i < LANES; ++i) s += acc[c][i];
  return s;
}

double tsr_bench_fma_peak(int threads, double seconds) {
  threads = tsr_threads(threads);
  long outer = 16;
  double best = 0;
  volatile double sink = 0;
  for (int round = 0; round < 12; ++round) {
    double t0 = tsr_now();
    #pragma omp parallel num_threads(threads) reduction(+ : sink)
    sink += run_chains(outer, 1.0 + omp_get_thread_num());
    double dt = tsr_now() - t0;
    double flops = 2.0 * LANES * CHAINS * (double)INNER * (double)outer * threads;
    if (dt > 0 && flops / dt > best) best = flops / dt;
    if (dt < seconds / 4) outer *= 2;
  }
  (void)sink;
  return best;
}
