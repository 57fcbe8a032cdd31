/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Verification distance (thesis §4.4.3, eq. 4.8): BVH build time, point-to-surface queries
 * per second on the OpenCL kernel (kernels/distance.cl) and on the C reference (1 thread, all
 * threads), and the early-exit rejection of wrong candidates (tsr_symmetry_fits), on
 * asymmetric blobs (tsr_gen_blob, re-meshed to the target size) of ~1e4, 1e5 and 2.3e5
 * triangles, with 1, 8 and 48 transforms.
 *
 * Transforms are "near" (a rotation by 1e-7 rad: every point lands within ~1e-7 of the surface,
 * the case of the candidates that survive the early exit) or "wrong" (uniformly random
 * rotations and mirrors, far from any symmetry). The queries are the mesh vertices under every
 * transform (full distance matrix, tsr_point_distance); rates are measured on every k-th vertex,
 * k chosen to keep a measurement under 2e6 queries (3e5 for the 1-thread reference).
 *   bench_distance [--repeat R] [--single] [--max-triangles N] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/distance.h"
#include "tsr_gen.h"
#include "util.h"

static void transforms_of(tsr_gen_rng *r, int near, size_t n, double *T) {
  for (size_t j = 0; j < n; ++j) {
    double R[9], axis[3];
    if (near) {
      tsr_gen_rng_unit_vector(r, axis);
      tsr_gen_mat_rotation(axis, 1e-7, R);
    } else {
      tsr_gen_rng_rotation(r, R);
      if (j % 2)
        for (int k = 0; k < 9; k += 3) R[k] = -R[k];
    }
    memcpy(T + 12 * j, R, sizeof R);
    T[12 * j + 9] = T[12 * j + 10] = T[12 * j + 11] = 0;
  }
}

/* best of `repeat` wall times of tsr_point_distance */
static double time_distance(tsr_device *dev, const tsr_bvh *b, const double *pts, size_t np, const double *T, size_t nt,
                            int repeat, double *out) {
  double best = INFINITY;
  tsr_error e;
  for (int r = 0; r < repeat; ++r) {
    double t0 = tsr_now();
    if (tsr_point_distance(dev, b, pts, np, T, nt, out, &e)) {
      fprintf(stderr, "error: %s\n", e.message);
      return NAN;
    }
    double t = tsr_now() - t0;
    if (t < best) best = t;
  }
  return best;
}

/* every k-th vertex, k chosen so that at most max_queries queries run for nt transforms */
static size_t subset(const tsr_bvh *b, size_t nt, double max_queries, double *pts) {
  size_t k = 1;
  while ((double)(b->n_points / k) * (double)nt > max_queries) ++k;
  size_t n = 0;
  for (size_t i = 0; i < b->n_points; i += k, ++n) memcpy(pts + 3 * n, b->points + 3 * i, 3 * sizeof(double));
  return n;
}

int main(int argc, char **argv) {
  int repeat = 3, single = 0;
  size_t max_tri = 230000;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--single")) single = 1;
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--max-triangles") && i + 1 < argc) max_tri = strtoull(argv[++i], NULL, 10);
    else {
      fprintf(stderr, "usage: %s [--repeat R] [--single] [--max-triangles N]\n", argv[0]);
      return 2;
    }
  }
  if (repeat < 1) repeat = 1;
  if (single) setenv("POCL_MAX_PTHREAD_COUNT", "1", 1);
  int threads = single ? 1 : tsr_threads(0);
  tsr_error e;
  tsr_device *cl = NULL, *cpu1 = NULL, *cpuN = NULL;
  tsr_device_options o1 = {.kind = TSR_DEVICE_CPU, .threads = 1}, oN = {.kind = TSR_DEVICE_CPU, .threads = threads};
  tsr_device_options ocl = {.kind = TSR_DEVICE_OPENCL};
  if (tsr_device_open(&o1, &cpu1, &e) || tsr_device_open(&oN, &cpuN, &e)) {
    fprintf(stderr, "error: %s\n", e.message);
    return 1;
  }
  if (tsr_device_open(&ocl, &cl, &e)) {
    printf("OpenCL unavailable: %s\n", e.message);
    cl = NULL;
  }
  printf("machine: %d threads; OpenCL: %s\n", threads, cl ? tsr_device_description(cl) : "none");
  printf("BVH: binned SAH, leaves of <= %d triangles (default options)\n\n", 4);

  static const struct {
    int level;
    size_t target;
  } sizes[] = {{4, 10000}, {6, 100000}, {6, 230000}};
  static const size_t n_transforms[] = {1, 8, 48};
  printf("%-9s %-8s %-6s %-4s %12s %14s %14s %14s\n", "triangles", "points", "kind", "T", "build ms", "kernel Mq/s",
         "ref 1t Mq/s", "ref all Mq/s");
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, 20070101);
  struct {
    size_t nt;
    tsr_bvh b;
  } shapes[3];
  int n_shapes = 0;
  for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; ++s) {
    if (sizes[s].target > max_tri) break;
    tsr_gen_mesh m;
    if (tsr_gen_blob(1000 + s, sizes[s].level, &m, NULL, NULL) ||
        (sizes[s].target > m.n_triangles && tsr_gen_remesh(&m, 77 + s, (sizes[s].target - m.n_triangles) / 2))) {
      fprintf(stderr, "error: generator\n");
      return 1;
    }
    double build = INFINITY;
    tsr_bvh b = {0};
    for (int r = 0; r < repeat; ++r) {
      tsr_bvh_free(&b);
      double t0 = tsr_now();
      if (tsr_bvh_build(m.positions, m.n_vertices, m.triangles, m.n_triangles, NULL, 0, NULL, NULL, &b, &e)) {
        fprintf(stderr, "error: %s\n", e.message);
        return 1;
      }
      double t = tsr_now() - t0;
      if (t < build) build = t;
    }
    size_t np = b.n_points;
    for (int near = 1; near >= 0; --near)
      for (size_t k = 0; k < sizeof n_transforms / sizeof n_transforms[0]; ++k) {
        size_t nt = n_transforms[k];
        double *T = malloc(12 * nt * sizeof(double)), *out = malloc(np * nt * sizeof(double));
        if (!T || !out) return 1;
        transforms_of(&rng, near, nt, T);
        double *pts = malloc(3 * np * sizeof(double));
        if (!pts) return 1;
        double tk = NAN;
        size_t nq = subset(&b, nt, 2e6, pts); /* rates, measured on at most 2e6 queries */
        if (cl) {
          time_distance(cl, &b, pts, 1, T, 1, 1, out); /* program build outside the timing */
          tk = time_distance(cl, &b, pts, nq, T, nt, repeat, out);
        }
        double tN = time_distance(cpuN, &b, pts, nq, T, nt, repeat, out);
        double qN = (double)nq * (double)nt;
        size_t n1 = subset(&b, nt, 3e5, pts);
        double t1 = time_distance(cpu1, &b, pts, n1, T, nt, 1, out);
        printf("%-9zu %-8zu %-6s %-4zu %12.1f %14.3f %14.3f %14.3f\n", m.n_triangles, np, near ? "near" : "wrong", nt,
               1e3 * build, cl ? qN / tk * 1e-6 : NAN, (double)n1 * (double)nt / t1 * 1e-6, qN / tN * 1e-6);
        free(pts);
        free(T), free(out);
      }
    printf("          (BVH: %zu nodes, depth %d)\n", b.n_nodes, b.depth);
    shapes[n_shapes].nt = m.n_triangles;
    shapes[n_shapes].b = b;
    ++n_shapes;
    tsr_gen_mesh_free(&m);
  }

  /* d_A per candidate (both terms, max over all vertices) and the early exit */
  printf("\n%-9s %-6s %14s %15s %13s %22s %22s\n", "triangles", "kind", "d_A kernel ms", "d_A ref all ms",
         "candidates", "fits(16 points) ms/rej", "fits(all) ms/rej");
  for (int s = 0; s < n_shapes; ++s) {
    tsr_bvh *b = &shapes[s].b;
    double eps = 1e-3 * b->diagonal;
    for (int near = 1; near >= 0; --near) {
      size_t nc = near ? 8 : 1000, nd = 4; /* d_A timed on the first nd candidates */
      double *A = malloc(12 * nc * sizeof(double)), *d = malloc(nc * sizeof(double));
      if (!A || !d) return 1;
      transforms_of(&rng, near, nc, A);
      double tk = NAN, tr;
      if (cl) {
        double t0 = tsr_now();
        if (tsr_symmetry_distances(cl, b, b->points, b->n_points, A, nd, d, &e)) fprintf(stderr, "error: %s\n", e.message);
        tk = tsr_now() - t0;
      }
      double t0 = tsr_now();
      if (tsr_symmetry_distances(cpuN, b, b->points, b->n_points, A, nd, d, &e)) fprintf(stderr, "error: %s\n", e.message);
      tr = tsr_now() - t0;
      double tf[2];
      size_t rejected[2] = {0, 0};
      for (int k = 0; k < 2; ++k) {
        t0 = tsr_now();
        for (size_t c = 0; c < nc; ++c) rejected[k] += !tsr_symmetry_fits(b, b->points, b->n_points, A + 12 * c, eps, k ? 0 : 16);
        tf[k] = tsr_now() - t0;
      }
      printf("%-9zu %-6s %14.2f %15.2f %13zu %13.4f %4zu/%-4zu %13.4f %4zu/%-4zu\n", shapes[s].nt, near ? "near" : "wrong",
             1e3 * tk / (double)nd, 1e3 * tr / (double)nd, nc, 1e3 * tf[0] / (double)nc, rejected[0], nc,
             1e3 * tf[1] / (double)nc, rejected[1], nc);
      free(A), free(d);
    }
  }
  printf("(ms per candidate; d_A over all vertices, both terms; fits = tsr_symmetry_fits, 1 thread, eps = 1e-3 x\n"
         " diagonal, on 16 sampled vertices or all, rej = candidates rejected)\n");
  for (int s = 0; s < n_shapes; ++s) tsr_bvh_free(&shapes[s].b);
  tsr_device_close(cl), tsr_device_close(cpu1), tsr_device_close(cpuN);
  return 0;
}
