/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Measured double-precision peak of this machine: an FMA loop on the widest vectors the
 * compiler targets (-march=native), enough independent chains to hide the FMA latency, on
 * every thread at once. Returns flop/s (an FMA counts 2). */
#ifndef TSR_BENCH_PEAK_H
#define TSR_BENCH_PEAK_H

double tsr_bench_fma_peak(int threads, double seconds);

#endif
