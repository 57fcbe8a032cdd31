/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mean shift in Γ = R³ × RP³ (thesis §8.3.4, App. C; host/solvers/meanshift.c): points per second
 * of the OpenCL kernel (kernels/meanshift.cl) and of the C reference (all threads), side by
 * side on the same clouds, and the neighbour source of the C reference: the grid on the
 * translations (what tessera uses) against a FLANN k-d tree in 7-D (Atramentov & LaValle 2002:
 * coordinates sqrt(mu_t) t and 2 sqrt(mu_q) q, both q and −q inserted, exact radius search,
 * then the exact metric test), in the same run.
 *
 * Clouds, in tolerance units (mu_t = mu_q = 1 after tsr_meanshift_options_for, h = 1):
 *   modes  — `--modes M` modes (default 300), each holding an equal share of 90 % of the points
 *            spread by 0.2 h, plus 10 % uniform noise (random rotations, translations over the
 *            whole box): "many points on a few hundred modes plus noise". The work per point is
 *            the size of its ball, about n / M points, so the cost grows as n² / M.
 *   gamma  — what the local-symmetry stage produces: clusters of 2 to 50 points (a copy
 *            transform supported by the tile pairs of one group) with as many modes as needed,
 *            plus 30 % isolated points (pairs of congruent tiles that map nothing else).
 * Translations fill a box of side L chosen so that the modes are ~20 h apart on average.
 *
 *   bench_meanshift [--kind modes|gamma] [--sizes 1e4,1e5,...] [--modes M] [--ref-max N]
 *                   [--flann-max N] [--single-max N] [--warm] [--repeat R] [--seed S]
 * --ref-max: largest size the C reference runs at (above: kernel only); --flann-max: largest
 * size the FLANN variant runs at; --single-max: largest size the 1-thread C reference runs at;
 * --warm: one untimed C run per size first, so no timed run pays the heap's first page faults. Each figure is the best of R runs (default 1). */
#include <flann/flann.h>
#include <malloc.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/device.h"
#include "tessera/meanshift.h"
#include "util.h"

/* ---- random clouds -------------------------------------------------------------------- */
typedef struct {
  uint64_t s;
} rng;
static uint64_t next(rng *r) { /* splitmix64 */
  uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static double uniform(rng *r) { return (double)(next(r) >> 11) * 0x1.0p-53; }
static double normal(rng *r) {
  double u = uniform(r) + 1e-300, v = uniform(r);
  return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}
static void unit_quaternion(rng *r, double q[4]) {
  double n = 0;
  for (int k = 0; k < 4; ++k) q[k] = normal(r), n += q[k] * q[k];
  n = sqrt(n);
  for (int k = 0; k < 4; ++k) q[k] /= n;
}

/* A point near c: translation offset and rotation offset of up to `spread` h each (eps = 1). */
static void near_point(rng *r, const tsr_gamma_point *c, double spread, tsr_gamma_point *p) {
  for (int d = 0; d < 3; ++d) p->t[d] = c->t[d] + spread * (2 * uniform(r) - 1) / sqrt(3.0);
  double a = spread * uniform(r), axis[3], n = 0;
  for (int d = 0; d < 3; ++d) axis[d] = normal(r), n += axis[d] * axis[d];
  n = sqrt(n);
  double dq[4] = {cos(a / 2), sin(a / 2) * axis[0] / n, sin(a / 2) * axis[1] / n, sin(a / 2) * axis[2] / n};
  const double *b = c->q;
  p->q[0] = dq[0] * b[0] - dq[1] * b[1] - dq[2] * b[2] - dq[3] * b[3];
  p->q[1] = dq[0] * b[1] + dq[1] * b[0] + dq[2] * b[3] - dq[3] * b[2];
  p->q[2] = dq[0] * b[2] - dq[1] * b[3] + dq[2] * b[0] + dq[3] * b[1];
  p->q[3] = dq[0] * b[3] + dq[1] * b[2] - dq[2] * b[1] + dq[3] * b[0];
  if (uniform(r) < 0.5)
    for (int k = 0; k < 4; ++k) p->q[k] = -p->q[k];
}

static tsr_gamma_point *make_cloud(const char *kind, size_t n, size_t n_modes, uint64_t seed, size_t *modes_out) {
  rng r = {seed};
  tsr_gamma_point *p = tsr_alloc_array(n, sizeof *p);
  if (!p) return NULL;
  int gamma = strcmp(kind, "gamma") == 0;
  size_t clustered = gamma ? (size_t)(0.7 * (double)n) : (size_t)(0.9 * (double)n);
  if (gamma) n_modes = clustered / 26 + 1; /* mean cluster size 26 */
  double L = 20.0 * cbrt((double)n_modes); /* mean spacing of the modes ~ 20 h */
  tsr_gamma_point *c = tsr_alloc_array(n_modes, sizeof *c);
  for (size_t k = 0; k < n_modes; ++k) {
    for (int d = 0; d < 3; ++d) c[k].t[d] = L * uniform(&r);
    unit_quaternion(&r, c[k].q);
  }
  size_t i = 0;
  if (gamma) {
    for (size_t k = 0; i < clustered; ++k) {
      size_t m = 2 + next(&r) % 49;
      for (size_t j = 0; j < m && i < clustered; ++j) near_point(&r, &c[k % n_modes], 0.2, &p[i++]);
    }
  } else {
    for (; i < clustered; ++i) near_point(&r, &c[i % n_modes], 0.2, &p[i]);
  }
  for (; i < n; ++i) {
    for (int d = 0; d < 3; ++d) p[i].t[d] = L * uniform(&r);
    unit_quaternion(&r, p[i].q);
  }
  /* shuffle */
  for (size_t k = n; k > 1; --k) {
    size_t j = next(&r) % k;
    tsr_gamma_point t = p[k - 1];
    p[k - 1] = p[j], p[j] = t;
  }
  free(c);
  *modes_out = n_modes;
  return p;
}

/* ---- the FLANN variant of the C reference ------------------------------------------------ */
static double angle_between(const double *qa, const double *qb, double *sign) {
  double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  double s = dot < 0 ? -1.0 : 1.0, c2 = 0;
  for (int k = 0; k < 4; ++k) c2 += (qa[k] - s * qb[k]) * (qa[k] - s * qb[k]);
  double h = 0.5 * sqrt(c2);
  *sign = s;
  return 4 * asin(h > 1 ? 1 : h);
}

static int compare_int(const void *a, const void *b) {
  int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

/* The same flat mean shift as tsr_meanshift (every point from itself, same convergence and
 * cap), candidates from a radius search in 7-D; returns the seconds taken (index build
 * included), converged positions in out. Points are summed in input-index order. */
static double flann_meanshift(const tsr_gamma_point *p, size_t n, const tsr_meanshift_options *o, int threads,
                              tsr_gamma_point *out, size_t *max_ball) {
  double t0 = tsr_now();
  double st = sqrt(o->mu_t), sq = 2 * sqrt(o->mu_q), h2 = o->bandwidth * o->bandwidth, conv2 = tsr_sq(1e-3 * o->bandwidth);
  double *data = tsr_alloc_array(2 * n * 7, sizeof(double));
  for (size_t i = 0; i < n; ++i)
    for (int s = 0; s < 2; ++s) {
      double *row = data + 7 * (2 * i + (size_t)s);
      for (int d = 0; d < 3; ++d) row[d] = st * p[i].t[d];
      for (int k = 0; k < 4; ++k) row[3 + k] = (s ? -sq : sq) * p[i].q[k];
    }
  struct FLANNParameters fp = DEFAULT_FLANN_PARAMETERS;
  fp.algorithm = FLANN_INDEX_KDTREE_SINGLE;
  fp.leaf_max_size = 16;
  fp.checks = FLANN_CHECKS_UNLIMITED;
  fp.sorted = 0;
  fp.cores = 1;
  fp.log_level = FLANN_LOG_NONE;
  float speedup;
  flann_index_t index = flann_build_index_double(data, (int)(2 * n), 7, &speedup, &fp);
  int cap = 1 << 12;
  if ((size_t)cap > 2 * n) cap = (int)(2 * n);
  size_t biggest = 0;
#pragma omp parallel num_threads(threads) reduction(max : biggest)
  {
    int my_cap = cap;
    int *idx = malloc((size_t)my_cap * sizeof *idx);
    double *dist = malloc((size_t)my_cap * sizeof *dist);
    struct FLANNParameters sp = fp;
#pragma omp for schedule(dynamic, 64)
    for (size_t i = 0; i < n; ++i) {
      tsr_gamma_point x = p[i];
      for (int it = 1; it <= (o->max_iterations > 0 ? o->max_iterations : 100); ++it) {
        double query[7];
        for (int d = 0; d < 3; ++d) query[d] = st * x.t[d];
        for (int k = 0; k < 4; ++k) query[3 + k] = sq * x.q[k];
        int found;
        for (;;) { /* grow the result arrays until every neighbour fits */
          found = flann_radius_search_double(index, query, idx, dist, my_cap, (float)(h2 * (1 + 1e-5)), &sp);
          if (found < my_cap || my_cap >= (int)(2 * n)) break;
          my_cap = 2 * my_cap > (int)(2 * n) ? (int)(2 * n) : 2 * my_cap;
          idx = realloc(idx, (size_t)my_cap * sizeof *idx), dist = realloc(dist, (size_t)my_cap * sizeof *dist);
        }
        if ((size_t)found > biggest) biggest = (size_t)found;
        for (int k = 0; k < found; ++k) idx[k] /= 2; /* the point of each copy; both copies never match */
        qsort(idx, (size_t)found, sizeof *idx, compare_int);
        double sum_t[3] = {0, 0, 0}, sum_q[4] = {0, 0, 0, 0};
        size_t count = 0;
        for (int k = 0; k < found; ++k) {
          if (k && idx[k] == idx[k - 1]) continue;
          const tsr_gamma_point *c = p + idx[k];
          double dt2 = 0, s;
          for (int d = 0; d < 3; ++d) dt2 += tsr_sq(c->t[d] - x.t[d]);
          double th = angle_between(x.q, c->q, &s);
          if (o->mu_t * dt2 + o->mu_q * th * th > h2) continue;
          for (int d = 0; d < 3; ++d) sum_t[d] += c->t[d];
          for (int q = 0; q < 4; ++q) sum_q[q] += s * c->q[q];
          ++count;
        }
        if (!count) break;
        tsr_gamma_point y;
        double nq = sqrt(sum_q[0] * sum_q[0] + sum_q[1] * sum_q[1] + sum_q[2] * sum_q[2] + sum_q[3] * sum_q[3]);
        for (int d = 0; d < 3; ++d) y.t[d] = sum_t[d] / (double)count;
        for (int q = 0; q < 4; ++q) y.q[q] = sum_q[q] / nq;
        double step2 = tsr_gamma_distance2(&x, &y, o->mu_t, o->mu_q);
        x = y;
        if (step2 < conv2) break;
      }
      out[i] = x;
    }
    free(idx), free(dist);
  }
  flann_free_index_double(index, &fp);
  free(data);
  *max_ball = biggest;
  return tsr_now() - t0;
}

/* ---- driver -------------------------------------------------------------------------------- */
static double run(tsr_device *d, const tsr_gamma_point *p, size_t n, const tsr_meanshift_options *o, int repeat,
                  tsr_meanshift_result *keep) {
  double best = INFINITY;
  for (int k = 0; k < repeat; ++k) {
    tsr_meanshift_result r;
    tsr_error e;
    double t0 = tsr_now();
    if (tsr_meanshift(d, p, n, o, &r, &e) != TSR_OK) {
      fprintf(stderr, "bench_meanshift: %s\n", e.message);
      exit(1);
    }
    double t = tsr_now() - t0;
    best = t < best ? t : best;
    if (k == repeat - 1 && keep) *keep = r;
    else tsr_meanshift_result_free(&r);
  }
  return best;
}

int main(int argc, char **argv) {
  const char *kind = "modes", *sizes = "1e4,1e5,1e6,1e7";
  size_t n_modes = 300, ref_max = (size_t)-1, flann_max = 1000000, single_max = 1000000;
  int repeat = 1, warm = 0;
  uint64_t seed = 12345;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--kind") && i + 1 < argc) kind = argv[++i];
    else if (!strcmp(argv[i], "--sizes") && i + 1 < argc) sizes = argv[++i];
    else if (!strcmp(argv[i], "--modes") && i + 1 < argc) n_modes = (size_t)atof(argv[++i]);
    else if (!strcmp(argv[i], "--ref-max") && i + 1 < argc) ref_max = (size_t)atof(argv[++i]);
    else if (!strcmp(argv[i], "--flann-max") && i + 1 < argc) flann_max = (size_t)atof(argv[++i]);
    else if (!strcmp(argv[i], "--single-max") && i + 1 < argc) single_max = (size_t)atof(argv[++i]);
    else if (!strcmp(argv[i], "--warm")) warm = 1;
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--seed") && i + 1 < argc) seed = strtoull(argv[++i], NULL, 0);
    else {
      fprintf(stderr, "usage: bench_meanshift [--kind modes|gamma] [--sizes 1e4,...] [--modes M] [--ref-max N] [--flann-max N] [--single-max N] [--warm] [--repeat R] [--seed S]\n");
      return 2;
    }
  }
  if (strcmp(kind, "modes") && strcmp(kind, "gamma")) {
    fprintf(stderr, "bench_meanshift: --kind must be modes or gamma\n");
    return 2;
  }
  /* freed memory stays in the heap (as `tessera analyze` does): a run does not pay the page
   * faults of the arrays the previous run freed, so the order of the runs does not matter
   * once the heap has grown (the first C run of each size pays them; see --warm) */
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
  tsr_device *cpu = NULL, *cl = NULL;
  tsr_error e;
  tsr_device_options co = {.kind = TSR_DEVICE_CPU}, go = {.kind = TSR_DEVICE_OPENCL};
  if (tsr_device_open(&co, &cpu, &e) != TSR_OK) return fprintf(stderr, "%s\n", e.message), 1;
  if (tsr_device_open(&go, &cl, &e) != TSR_OK) fprintf(stderr, "no OpenCL device (%s): C reference only\n", e.message), cl = NULL;
  int threads = tsr_threads(0);
  printf("# C reference: %s\n# kernel: %s\n", tsr_device_description(cpu), cl ? tsr_device_description(cl) : "none");
  printf("# kind %s, seed %llu; times are the best of %d run(s), in seconds (points/s in brackets)\n", kind, (unsigned long long)seed,
         repeat);
  printf("%-9s %-6s %-7s %-6s %-22s %-22s %-7s %-22s %-22s %s\n", "points", "modes", "found", "steps", "C grid", "kernel",
         "C/kern", "C FLANN", "C grid 1 thread", "agreement");
  tsr_meanshift_options o;
  tsr_meanshift_options_for(1.0, 1.0, &o, &e);
  char *list = strdup(sizes);
  for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
    size_t n = (size_t)atof(tok), modes;
    tsr_gamma_point *p = make_cloud(kind, n, n_modes, seed, &modes);
    if (!p) return fprintf(stderr, "out of memory for %zu points\n", n), 1;
    tsr_meanshift_result ref = {0}, dev = {0};
    double t_ref = NAN, t_dev = NAN, t_flann = NAN, t_one = NAN;
    if (warm) run(cpu, p, n, &o, 1, NULL); /* untimed: grows the heap to this size */
    if (n <= ref_max) t_ref = run(cpu, p, n, &o, repeat, &ref);
    if (cl) {
      run(cl, p, n < 1000 ? n : 1000, &o, 1, NULL); /* build the program before timing */
      t_dev = run(cl, p, n, &o, repeat, &dev);
    }
    char agree[200] = "";
    if (ref.label && dev.label) {
      size_t same = 0, close = 0;
      for (size_t i = 0; i < n; ++i) {
        same += ref.label[i] == dev.label[i];
        close += tsr_gamma_distance2(&ref.converged[i], &dev.converged[i], o.mu_t, o.mu_q) < 1e-20;
      }
      snprintf(agree, sizeof agree, "kernel: labels %zu/%zu equal, positions %zu/%zu within 1e-10 h", same, n, close, n);
    }
    size_t max_ball = 0;
    if (n <= flann_max && ref.label) {
      tsr_gamma_point *fo = tsr_alloc_array(n, sizeof *fo);
      t_flann = flann_meanshift(p, n, &o, threads, fo, &max_ball);
      size_t close = 0;
      for (size_t i = 0; i < n; ++i) close += tsr_gamma_distance2(&ref.converged[i], &fo[i], o.mu_t, o.mu_q) < 1e-12;
      size_t len = strlen(agree);
      snprintf(agree + len, sizeof agree - len, "; FLANN positions %zu/%zu within 1e-6 h (largest ball %zu)", close, n, max_ball);
      free(fo);
    }
    if (n <= single_max) {
      tsr_device_options o1 = {.kind = TSR_DEVICE_CPU, .threads = 1};
      tsr_device *one;
      if (tsr_device_open(&o1, &one, &e) == TSR_OK) {
        t_one = run(one, p, n, &o, repeat, NULL);
        tsr_device_close(one);
      }
    }
    char c1[32], c2[32], c3[32], c4[32];
#define RATE(buf, t) (isnan(t) ? snprintf(buf, sizeof buf, "-") : snprintf(buf, sizeof buf, "%.3g (%.3g)", t, (double)n / (t)))
    RATE(c1, t_ref), RATE(c2, t_dev), RATE(c3, t_flann), RATE(c4, t_one);
    printf("%-9zu %-6zu %-7zu %-6d %-22s %-22s %-7.3g %-22s %-22s %s\n", n, modes, ref.label ? ref.n_modes : dev.n_modes,
           ref.label ? ref.iterations : dev.iterations, c1, c2, t_ref / t_dev, c3, c4, agree);
    fflush(stdout);
    tsr_meanshift_result_free(&ref), tsr_meanshift_result_free(&dev);
    free(p);
  }
  free(list);
  tsr_device_close(cpu);
  if (cl) tsr_device_close(cl);
  return 0;
}
