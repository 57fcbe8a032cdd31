/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Moment integrals: OpenCL kernel vs C reference (1 thread, all threads), orders 8 and 10,
 * side by side in one run, with the flop count per triangle and the fraction of the FMA peak
 * measured in the same run.
 *   bench_moments [--triangles N] [--tiles K] [--repeat R] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "peak.h"
#include "tessera/moments.h"
#include "tsr_monomials.h"
#include "tsr_quadrature.h"
#include "util.h"

/* flops of kernels/moments.cl per triangle: 21 for edges, normal and area; per quadrature
 * point 12 (position, 6 FMA), 1 (weight*area), NMON multiplications for the monomials and
 * NMON FMAs (2 flops) for the accumulation. */
static double flops_per_triangle(int P) {
  int nq = TSR_QUAD_POINTS(2 * P), nmon = TSR_MONO_COUNT(P);
  return 21.0 + nq * (13.0 + 3.0 * nmon);
}

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double urand(void) {
  rng_state ^= rng_state << 13, rng_state ^= rng_state >> 7, rng_state ^= rng_state << 17;
  return (double)(rng_state >> 11) * 0x1.0p-53;
}

int main(int argc, char **argv) {
  size_t nt = 2000000, ntiles = 20000;
  int repeat = 3, single = 0;
  for (int i = 1; i < argc; ++i)
    if (!strcmp(argv[i], "--single")) single = 1; /* one thread everywhere: stable on a busy machine */
  if (single) setenv("POCL_MAX_PTHREAD_COUNT", "1", 1);
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--triangles")) nt = strtoull(argv[i + 1], NULL, 10);
    else if (!strcmp(argv[i], "--tiles")) ntiles = strtoull(argv[i + 1], NULL, 10);
    else if (!strcmp(argv[i], "--repeat")) repeat = atoi(argv[i + 1]);
  }
  /* soup: ntiles clusters of random triangles (indexed, ~0.5 vertex per triangle) */
  tsr_soup s = {0};
  s.n_vertices = nt / 2 + 3;
  s.n_triangles = nt;
  s.positions = malloc(3 * s.n_vertices * sizeof(double));
  s.triangles = malloc(3 * nt * sizeof(uint32_t));
  size_t per_tile_v = s.n_vertices / ntiles + 1;
  for (size_t v = 0; v < s.n_vertices; ++v) {
    size_t tile = v / per_tile_v;
    for (int d = 0; d < 3; ++d) s.positions[3 * v + d] = 10.0 * (double)(tile % 100) + (d == 2 ? (double)(tile / 100) : 0) + urand();
  }
  size_t *offsets = malloc((ntiles + 1) * sizeof(size_t));
  uint32_t *members = malloc(nt * sizeof(uint32_t));
  for (size_t k = 0; k <= ntiles; ++k) offsets[k] = k * nt / ntiles;
  for (size_t k = 0; k < ntiles; ++k)
    for (size_t t = offsets[k]; t < offsets[k + 1]; ++t) {
      members[t] = (uint32_t)t;
      size_t base = k * per_tile_v;
      for (int c = 0; c < 3; ++c) {
        size_t v = base + (size_t)(urand() * per_tile_v);
        s.triangles[3 * t + c] = (uint32_t)(v < s.n_vertices ? v : s.n_vertices - 1);
      }
    }
  int threads = single ? 1 : tsr_threads(0);
  double peak1 = tsr_bench_fma_peak(1, 0.5), peakN = tsr_bench_fma_peak(threads, 0.5);
  printf("machine: %d threads; measured FMA peak %.1f GFlop/s (1 thread), %.1f GFlop/s (%d threads)\n", threads, peak1 * 1e-9,
         peakN * 1e-9, threads);
  printf("soup: %zu triangles in %zu shapes\n\n", nt, ntiles);
  printf("%-6s %-34s %10s %12s %10s %8s\n", "order", "path", "seconds", "Mtri/s", "GFlop/s", "peak%");
  tsr_error e;
  for (int P = 4; P <= 5; ++P) {
    double fpt = flops_per_triangle(P);
    struct {
      const char *name;
      tsr_device_kind kind;
      int threads;
      double peak;
    } paths[3] = {{"opencl (PoCL)", TSR_DEVICE_OPENCL, threads, peakN}, {"C reference, 1 thread", TSR_DEVICE_CPU, 1, peak1},
                  {"C reference, all threads", TSR_DEVICE_CPU, threads, peakN}};
    for (int k = 0; k < 3; ++k) {
      tsr_device *dev;
      tsr_device_options o = {.kind = paths[k].kind, .threads = paths[k].threads};
      if (tsr_device_open(&o, &dev, &e)) {
        printf("%-6d %-34s unavailable: %s\n", 2 * P, paths[k].name, e.message);
        continue;
      }
      tsr_moments m;
      tsr_moments_options mo = {.max_order = 2 * P};
      if (paths[k].kind == TSR_DEVICE_OPENCL) { /* compile outside the timing */
        tsr_moments_compute(&s, 1, (size_t[]){0, 64}, members, NULL, &mo, dev, &m, &e);
        tsr_moments_free(&m);
      }
      double best = INFINITY;
      for (int r = 0; r < (k == 1 ? 1 : repeat); ++r) {
        if (tsr_moments_compute(&s, ntiles, offsets, members, NULL, &mo, dev, &m, &e)) {
          printf("error: %s\n", e.message);
          break;
        }
        double t = m.time_integrals_s;
        if (t < best) best = t;
        tsr_moments_free(&m);
      }
      double gf = fpt * (double)nt / best;
      printf("%-6d %-34s %10.3f %12.2f %10.1f %7.1f%%\n", 2 * P, paths[k].name, best, (double)nt / best * 1e-6, gf * 1e-9,
             100.0 * gf / paths[k].peak);
      tsr_device_close(dev);
    }
    printf("       (%.0f flops per triangle at order %d)\n", fpt, 2 * P);
  }
  tsr_soup_free(&s);
  free(offsets);
  free(members);
  return 0;
}
