/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mean shift in the transformation space Γ = R³ × RP³ (thesis §8.3.4 and Appendix C, the flat
 * mean of the Epanechnikov kernel, eq. C.4 and §C.2; Comaniciu & Meer 2002), see
 * tessera/meanshift.h: the C reference (OpenMP), the dispatch to kernels/meanshift.cl, and the
 * merging of the converged points into modes.
 *
 * Neighbour index. The flat kernel needs, for every iterate, all input points within h. A
 * point within h of x has mu_t |Δt|² ≤ h², so its translation lies within r_t = h / sqrt(mu_t)
 * of x's: a uniform grid on the translations with cells of side ≥ r_t holds all of them in the
 * 27 cells around x's cell. Cells are keyed by their integer coordinates (21 bits each, x in
 * the low bits); the points are sorted by (key, then the point's 7 coordinates), so the points
 * of one cell are contiguous, and so are the points of the (up to) three cells of one x-row:
 * one binary search over the sorted keys per (dy, dz) row gives a contiguous range, 9 ranges
 * per iterate. The kernel searches the same arrays, uploaded once, so no host round trip per
 * iteration is needed. (bench/bench_meanshift.c compares this with a FLANN k-d tree in 7-D.)
 *
 * Determinism. Every quaternion is first given its canonical sign (first non-zero component
 * positive) and the points are sorted by their coordinates, so the candidates of an iterate are
 * summed in an order that depends only on the set of points: the result is the same, bit for
 * bit, whatever the input order or the thread count (every point is shifted independently). The
 * kernel performs the same operations in the same order (FP contraction off on both sides);
 * only asin and division may differ in the last ulps between a device's libm and the host's.
 *
 * RP³ mean: each q_i in the ball is taken with the sign that makes q_i · q ≥ 0 for the current
 * iterate q, summed, and the sum normalised (the chordal L2 mean). The angle θ between two
 * rotations is 4 asin(|q_a − s q_b| / 2) (s the aligning sign), stable near 0 where acos is not.
 *
 * Modes. Points whose iterates met the same ball contents at some step follow the same path
 * from then on and stop at the same bits, so the converged positions collapse to a few distinct
 * values. These are made unique (hashing), sorted, and linked by single linkage
 * (dist < merge_radius) through a grid with cells of side merge_radius / sqrt(mu_t); a
 * component's mode is the mean of its distinct positions weighted by their multiplicities,
 * summed in sorted order (a component of one distinct position keeps it exactly). Modes are sorted by decreasing support, then by
 * position (t, then q, lexicographic).
 *
 * Membership. A candidate's θ is first bounded, 4x ≤ θ ≤ 4x / sqrt(1 − x²), and asin is only
 * evaluated when the bounds do not decide (see in_ball): same decision, far fewer asin calls. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl_runtime.h"
#include "tessera/meanshift.h"
#include "util.h"

enum { REC = 8, Q = 4 };          /* a point record: t[3], 0, q[4] (two aligned 32-byte halves) */
#define GRID_AXIS_CELLS 2097152.0 /* 2^21 cells per axis in a key */
#define DEFAULT_BATCH ((size_t)1 << 20)
/* The light loops (copies, keys) run on one thread below this many points: waking a team costs
 * more than the loop there, and much more on a loaded machine. */
#define PARALLEL_MIN ((size_t)1 << 16)

/* ---- the metric ------------------------------------------------------------------------- */
static inline double rotation_angle(const double *qa, const double *qb, double *sign) {
  double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  double s = dot < 0.0 ? -1.0 : 1.0;
  double c2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    double d = qa[k] - s * qb[k];
    c2 += d * d;
  }
  double half = 0.5 * sqrt(c2);
  if (half > 1.0) half = 1.0;
  if (sign) *sign = s;
  return 4.0 * asin(half);
}

/* Whether mu_t |Δt|² (dist2_t, already ≤ h2) + mu_q θ² ≤ h2 for the rotations qa, qb, and the
 * aligning sign of qb. With x = |qa − s qb| / 2, θ = 4 asin x lies in [4x, 4x / sqrt(1 − x²)]
 * (sin y ≤ y ≤ tan y): a candidate clearly outside or inside by a relative margin of 1e-12 is
 * decided from these bounds, only the others evaluate asin. The decision is the one the exact
 * formula gives (its rounding error is ~1e-16), and asin, the costliest operation of the
 * iterations, is rarely called. The kernel's in_ball is the same function. */
static inline int in_ball(const double *qa, const double *qb, double dist2_t, double mu_q, double h2, double *sign) {
  double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  double s = dot < 0.0 ? -1.0 : 1.0;
  double c2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    double d = qa[k] - s * qb[k];
    c2 += d * d;
  }
  *sign = s;
  double x2 = 0.25 * c2;                    /* x² */
  double lower = mu_q * (16.0 * x2);        /* mu_q (4x)² ≤ mu_q θ² */
  if (dist2_t + lower * (1.0 - 1e-12) > h2) return 0;
  if (x2 < 0.5) {
    double upper = lower / (1.0 - x2);      /* mu_q (4x)² / (1 − x²) ≥ mu_q θ² */
    if (dist2_t + upper * (1.0 + 1e-12) <= h2) return 1;
  }
  double half_chord = sqrt(x2);
  if (half_chord > 1.0) half_chord = 1.0;
  double theta = 4.0 * asin(half_chord);
  return !(dist2_t + mu_q * (theta * theta) > h2);
}

static inline double record_distance2(const double *a, const double *b, double mu_t, double mu_q) {
  double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  double theta = rotation_angle(a + Q, b + Q, NULL);
  return mu_t * (d0 * d0 + d1 * d1 + d2 * d2) + mu_q * (theta * theta);
}

double tsr_gamma_distance2(const tsr_gamma_point *a, const tsr_gamma_point *b, double mu_t, double mu_q) {
  double ra[REC] = {0}, rb[REC] = {0};
  memcpy(ra, a->t, 3 * sizeof(double)), memcpy(ra + Q, a->q, 4 * sizeof(double));
  memcpy(rb, b->t, 3 * sizeof(double)), memcpy(rb + Q, b->q, 4 * sizeof(double));
  return record_distance2(ra, rb, mu_t, mu_q);
}

tsr_status tsr_meanshift_options_for(double translation_tolerance, double rotation_tolerance,
                                     tsr_meanshift_options *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  if (!(translation_tolerance > 0 && isfinite(translation_tolerance) && rotation_tolerance > 0 && isfinite(rotation_tolerance)))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "mean shift: tolerances must be finite and > 0 (translation %g, rotation %g)",
                         translation_tolerance, rotation_tolerance);
  out->mu_t = 1.0 / (translation_tolerance * translation_tolerance);
  out->mu_q = 1.0 / (rotation_tolerance * rotation_tolerance);
  out->bandwidth = 1.0;
  if (!(out->mu_t > 0 && isfinite(out->mu_t) && out->mu_q > 0 && isfinite(out->mu_q))) {
    memset(out, 0, sizeof *out);
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "mean shift: tolerances %g, %g give a metric out of range",
                         translation_tolerance, rotation_tolerance);
  }
  return TSR_OK;
}

tsr_status tsr_meanshift_options_from_scene(double epsilon, double diagonal, tsr_meanshift_options *out,
                                            tsr_error *err) {
  double eps_t = TSR_MEANSHIFT_TOLERANCE_FACTOR * epsilon * diagonal;
  return tsr_meanshift_options_for(eps_t, eps_t / diagonal, out, err);
}

/* ---- options ---------------------------------------------------------------------------- */
typedef struct {
  double mu_t, mu_q, h2, conv2, merge2, radius_t, merge_t;
  int max_iterations;
} params;

static tsr_status check_options(const tsr_meanshift_options *o, params *p, tsr_error *err) {
  if (!o) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: NULL options");
  if (!(o->mu_t > 0 && isfinite(o->mu_t) && o->mu_q > 0 && isfinite(o->mu_q) && o->bandwidth > 0 && isfinite(o->bandwidth)))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: mu_t (%g), mu_q (%g) and the bandwidth (%g) must be finite and > 0",
                         o->mu_t, o->mu_q, o->bandwidth);
  if (!(o->convergence >= 0 && isfinite(o->convergence) && o->merge_radius >= 0 && isfinite(o->merge_radius)))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: convergence (%g) and merge radius (%g) must be finite and >= 0",
                         o->convergence, o->merge_radius);
  if (o->max_iterations < 0)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: max_iterations (%d) must be >= 0", o->max_iterations);
  double h = o->bandwidth, conv = o->convergence > 0 ? o->convergence : 1e-3 * h;
  double merge = o->merge_radius > 0 ? o->merge_radius : 0.5 * h;
  p->mu_t = o->mu_t, p->mu_q = o->mu_q;
  p->h2 = h * h, p->conv2 = conv * conv, p->merge2 = merge * merge;
  p->radius_t = h / sqrt(o->mu_t), p->merge_t = merge / sqrt(o->mu_t);
  p->max_iterations = o->max_iterations > 0 ? o->max_iterations : 100;
  if (!(isfinite(p->h2) && isfinite(p->merge2) && isfinite(p->radius_t) && isfinite(p->merge_t) && p->radius_t > 0 && p->merge_t > 0))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: bandwidth %g and merge radius %g out of range for mu_t %g", h, merge,
                         o->mu_t);
  return TSR_OK;
}

/* ---- the grid --------------------------------------------------------------------------- */
typedef struct {
  double lo[3], cell;
  size_t n_cells;
  uint64_t *keys;   /* n_cells sorted cell keys */
  uint32_t *starts; /* n_cells + 1: first record of each cell, then n */
} grid;

static void grid_free(grid *g) { free(g->keys), free(g->starts), memset(g, 0, sizeof *g); }

static inline uint64_t cell_coord(double v, double lo, double cell) {
  double f = floor((v - lo) / cell);
  if (f < 0.0) f = 0.0;
  if (f > GRID_AXIS_CELLS - 1.0) f = GRID_AXIS_CELLS - 1.0;
  return (uint64_t)f;
}

static int lex_compare(const double *a, const double *b) {
  for (int k = 0; k < REC; ++k)
    if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
  return 0;
}

typedef struct {
  uint64_t key;
  uint32_t index;
} keyed;

static void radix_sort(keyed *keys, keyed *tmp, size_t n) { /* stable, by key */
  for (int shift = 0; shift < 64; shift += 8) {
    size_t count[257] = {0};
    for (size_t i = 0; i < n; ++i) count[((keys[i].key >> shift) & 0xff) + 1]++;
    int trivial = 0;
    for (int b = 1; b <= 256; ++b) trivial |= count[b] == n;
    if (trivial) continue;
    for (int b = 1; b <= 256; ++b) count[b] += count[b - 1];
    for (size_t i = 0; i < n; ++i) tmp[count[(keys[i].key >> shift) & 0xff]++] = keys[i];
    memcpy(keys, tmp, n * sizeof *keys);
  }
}

static int compare_records(const void *a, const void *b, void *ctx) {
  const double *rec = ctx;
  uint32_t i = ((const keyed *)a)->index, j = ((const keyed *)b)->index;
  int c = lex_compare(rec + REC * (size_t)i, rec + REC * (size_t)j);
  return c ? c : (i > j) - (i < j);
}

/* Sorts the n records by (cell key, coordinates, index) into sorted[] (REC doubles each) and
 * builds g over them; order[k] = the input index of sorted record k. min_cell: the smallest
 * side that keeps the search correct (r_t); the side grows when 2^21 cells per axis would not
 * cover the points. */
static tsr_status grid_build(const double *rec, size_t n, double min_cell, int threads, grid *g, double *sorted,
                             uint32_t *order, tsr_error *err) {
  memset(g, 0, sizeof *g);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      double v = rec[REC * i + d];
      lo[d] = v < lo[d] ? v : lo[d];
      hi[d] = v > hi[d] ? v : hi[d];
    }
  double extent = 0;
  for (int d = 0; d < 3 && n; ++d) extent = hi[d] - lo[d] > extent ? hi[d] - lo[d] : extent;
  double cell = min_cell * (1.0 + 1e-9); /* a point at exactly r_t along one axis stays within one cell after rounding */
  if (extent / cell > GRID_AXIS_CELLS - 4.0) cell = extent / (GRID_AXIS_CELLS - 4.0);
  for (int d = 0; d < 3; ++d) g->lo[d] = n ? lo[d] : 0.0;
  g->cell = cell;
  keyed *keys = tsr_alloc_array(n ? n : 1, sizeof *keys), *tmp = tsr_alloc_array(n ? n : 1, sizeof *tmp);
  g->starts = tsr_alloc_array(n + 1, sizeof *g->starts);
  g->keys = tsr_alloc_array(n ? n : 1, sizeof *g->keys);
  if (!keys || !tmp || !g->starts || !g->keys) {
    free(keys), free(tmp), grid_free(g);
    return tsr_error_set(err, TSR_ERR_MEMORY, "tsr_meanshift: out of memory for the grid of %zu points", n);
  }
#pragma omp parallel for num_threads(threads) schedule(static) if (n >= PARALLEL_MIN)
  for (size_t i = 0; i < n; ++i) {
    const double *r = rec + REC * i;
    uint64_t c0 = cell_coord(r[0], g->lo[0], cell), c1 = cell_coord(r[1], g->lo[1], cell), c2 = cell_coord(r[2], g->lo[2], cell);
    keys[i].key = c0 | c1 << 21 | c2 << 42;
    keys[i].index = (uint32_t)i;
  }
  radix_sort(keys, tmp, n);
  /* runs of one key, then each run sorted by coordinates */
  size_t n_cells = 0;
  for (size_t i = 0; i < n; ++i)
    if (i == 0 || keys[i].key != keys[i - 1].key) g->starts[n_cells] = (uint32_t)i, g->keys[n_cells++] = keys[i].key;
  g->starts[n_cells] = (uint32_t)n;
  g->n_cells = n_cells;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 16) if (n >= PARALLEL_MIN)
  for (size_t c = 0; c < n_cells; ++c) {
    size_t a = g->starts[c], b = g->starts[c + 1];
    if (b - a > 1) qsort_r(keys + a, b - a, sizeof *keys, compare_records, (void *)rec);
  }
#pragma omp parallel for num_threads(threads) schedule(static) if (n >= PARALLEL_MIN)
  for (size_t k = 0; k < n; ++k) {
    order[k] = keys[k].index;
    memcpy(sorted + REC * k, rec + REC * (size_t)keys[k].index, REC * sizeof(double));
  }
  free(keys), free(tmp);
  return TSR_OK;
}

/* First cell whose key is >= key. */
static inline size_t lower_bound(const uint64_t *keys, size_t n, uint64_t key) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (keys[mid] < key) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/* The record range [*a, *b) of the x-row (cx-1..cx+1, cy, cz) of the grid; empty when the row
 * lies outside the key space. */
static inline void row_range(const grid *g, int64_t cx, int64_t cy, int64_t cz, size_t *a, size_t *b) {
  *a = *b = 0;
  if (cy < 0 || cz < 0 || cy >= (int64_t)GRID_AXIS_CELLS || cz >= (int64_t)GRID_AXIS_CELLS) return;
  int64_t x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < (int64_t)GRID_AXIS_CELLS ? cx + 1 : cx;
  uint64_t base = (uint64_t)cy << 21 | (uint64_t)cz << 42;
  uint64_t k0 = base | (uint64_t)x0, k1 = base | (uint64_t)x1;
  size_t c = lower_bound(g->keys, g->n_cells, k0), e = c;
  while (e < g->n_cells && g->keys[e] <= k1) ++e;
  *a = g->starts[c], *b = g->starts[e];
}

/* n records aligned to 64 bytes (free with free()); NULL on overflow or exhaustion. */
static double *records_alloc(size_t n) {
  if (n > SIZE_MAX / (REC * sizeof(double))) return NULL;
  return aligned_alloc(64, n * REC * sizeof(double)); /* a multiple of 64 bytes */
}

/* ---- the C reference of the kernel ------------------------------------------------------ */
/* Shifts the iterate x (a record) until its step is below the convergence distance or the cap
 * is reached; returns the number of steps (negative when capped). kernels/meanshift.cl's
 * shift_point performs the same operations in the same order. */
static int shift_point(const grid *g, const double *pts, const params *p, double x[REC]) {
  for (int it = 1;; ++it) {
    double st[3] = {0, 0, 0}, sq[4] = {0, 0, 0, 0};
    uint32_t count = 0;
    int64_t cx = (int64_t)cell_coord(x[0], g->lo[0], g->cell), cy = (int64_t)cell_coord(x[1], g->lo[1], g->cell),
            cz = (int64_t)cell_coord(x[2], g->lo[2], g->cell);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        size_t a, b;
        row_range(g, cx, cy + dy, cz + dz, &a, &b);
        for (size_t j = a; j < b; ++j) {
          const double *r = pts + REC * j;
          double d0 = r[0] - x[0], d1 = r[1] - x[1], d2 = r[2] - x[2];
          double dist2 = p->mu_t * (d0 * d0 + d1 * d1 + d2 * d2);
          if (dist2 > p->h2) continue;
          double s;
          if (!in_ball(x + Q, r + Q, dist2, p->mu_q, p->h2, &s)) continue;
          st[0] += r[0], st[1] += r[1], st[2] += r[2];
          sq[0] += s * r[4], sq[1] += s * r[5], sq[2] += s * r[6], sq[3] += s * r[7];
          ++count;
        }
      }
    if (count == 0) return it; /* cannot happen for a point of the cloud; stop where it is */
    double y[REC];
    double inv = 1.0 / (double)count;
    y[0] = st[0] * inv, y[1] = st[1] * inv, y[2] = st[2] * inv;
    double nq = sqrt(sq[0] * sq[0] + sq[1] * sq[1] + sq[2] * sq[2] + sq[3] * sq[3]);
    if (nq > 1e-300) {
      for (int k = 0; k < 4; ++k) y[Q + k] = sq[k] / nq;
    } else {
      for (int k = 0; k < 4; ++k) y[Q + k] = x[Q + k];
    }
    y[3] = 0.0;
    double step2 = record_distance2(x, y, p->mu_t, p->mu_q);
    memcpy(x, y, sizeof y);
    if (step2 < p->conv2) return it;
    if (it >= p->max_iterations) return -it;
  }
}

/* Gives q its canonical sign: the first non-zero component positive. */
static void canonical_sign(double *q) {
  for (int k = 0; k < 4; ++k)
    if (q[k] != 0.0) {
      if (q[k] < 0.0)
        for (int m = 0; m < 4; ++m) q[m] = -q[m];
      return;
    }
}

/* ---- the kernel dispatch ---------------------------------------------------------------- */
#ifdef TESSERA_HAVE_OPENCL
static size_t batch_points(void) {
  const char *s = getenv("TESSERA_MEANSHIFT_BATCH");
  if (s && *s) {
    char *end;
    unsigned long long v = strtoull(s, &end, 10);
    if (*end == '\0' && v > 0) return (size_t)v;
  }
  return DEFAULT_BATCH;
}

static tsr_status shift_opencl(tsr_cl *cl, const grid *g, const double *pts, size_t n, const params *p, double *conv,
                               int32_t *steps, tsr_error *err) {
  if (n == 0) return TSR_OK;
  cl_kernel k = NULL;
  cl_mem b[3] = {0}, oc = NULL, os = NULL;
  tsr_status st = tsr_cl_kernel(cl, "meanshift", "", "meanshift_shift", &k, err);
  if (!st) st = tsr_cl_buffer_in(cl, pts, REC * n * sizeof(double), &b[0], err);
  if (!st) st = tsr_cl_buffer_in(cl, g->keys, g->n_cells * sizeof(uint64_t), &b[1], err);
  if (!st) st = tsr_cl_buffer_in(cl, g->starts, (g->n_cells + 1) * sizeof(uint32_t), &b[2], err);
  cl_double4 grid_params = {{g->lo[0], g->lo[1], g->lo[2], g->cell}};
  cl_double4 metric = {{p->mu_t, p->mu_q, p->h2, p->conv2}};
  cl_ulong n_cells = (cl_ulong)g->n_cells;
  cl_int max_it = p->max_iterations;
  size_t cap = batch_points();
  if (cap > n) cap = n;
  for (size_t start = 0; !st && start < n; start += cap) {
    size_t count = n - start < cap ? n - start : cap;
    /* fresh output buffers per launch, so TESSERA_CL_POISON covers every batch */
    st = tsr_cl_buffer_out(cl, REC * count * sizeof(double), &oc, err);
    if (!st) st = tsr_cl_buffer_out(cl, count * sizeof(cl_int), &os, err);
    cl_ulong first = (cl_ulong)start;
    cl_uint cnt = (cl_uint)count;
    if (!st)
      st = tsr_cl_set_args(k, err, sizeof(cl_mem), &b[0], sizeof(cl_mem), &b[1], sizeof(cl_mem), &b[2], sizeof(cl_ulong), &n_cells,
                           sizeof(cl_double4), &grid_params, sizeof(cl_double4), &metric, sizeof(cl_int), &max_it,
                           sizeof(cl_ulong), &first, sizeof(cl_uint), &cnt, sizeof(cl_mem), &oc, sizeof(cl_mem), &os, (size_t)0);
    if (!st) st = tsr_cl_launch_1d(cl, k, count, 64, "meanshift_shift", err);
    if (!st) st = tsr_cl_read(cl, oc, REC * count * sizeof(double), conv + REC * start, "meanshift_shift", err);
    if (!st) st = tsr_cl_read(cl, os, count * sizeof(cl_int), steps + start, "meanshift_shift", err);
    if (oc) clReleaseMemObject(oc);
    if (os) clReleaseMemObject(os);
    oc = os = NULL;
  }
  for (int i = 0; i < 3; ++i)
    if (b[i]) clReleaseMemObject(b[i]);
  if (k) clReleaseKernel(k);
  return st;
}
#endif

/* ---- merging ---------------------------------------------------------------------------- */
static uint32_t find_root(uint32_t *parent, uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

typedef struct {
  double pos[REC];
  uint32_t support, first; /* first: the component's index in first-appearance order */
} mode_rec;

static int compare_modes(const void *a, const void *b) {
  const mode_rec *x = a, *y = b;
  if (x->support != y->support) return x->support > y->support ? -1 : 1;
  int c = lex_compare(x->pos, y->pos);
  return c ? c : (x->first > y->first) - (x->first < y->first);
}

/* A hash of a record's coordinates (−0 and +0 hash alike, as lex_compare finds them equal). */
static uint64_t record_hash(const double *x) {
  uint64_t h = 0x9e3779b97f4a7c15ull;
  for (int k = 0; k < REC; ++k) {
    double v = x[k] + 0.0;
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    h = (h ^ b) * 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  }
  return h;
}

static int compare_converged(const void *a, const void *b, void *ctx) {
  const double *rec = ctx;
  uint32_t i = *(const uint32_t *)a, j = *(const uint32_t *)b;
  int c = lex_compare(rec + REC * (size_t)i, rec + REC * (size_t)j);
  return c ? c : (i > j) - (i < j);
}

/* conv: the n converged records (sorted-point order). Fills out->modes, support and the
 * labels of the sorted points in label_sorted. */
static tsr_status merge_modes(const double *conv, size_t n, const params *p, int threads, tsr_meanshift_result *out,
                              uint32_t *label_sorted, tsr_error *err) {
  tsr_status st = TSR_OK;
  uint32_t *idx = tsr_alloc_array(n ? n : 1, sizeof *idx), *uniq_of = tsr_alloc_array(n ? n : 1, sizeof *uniq_of);
  double *uniq = NULL, *usorted = NULL;
  uint32_t *mult = NULL, *parent = NULL, *uorder = NULL, *comp = NULL;
  mode_rec *modes = NULL;
  grid ug = {0};
  if (!idx || !uniq_of) goto oom;
  /* distinct positions by hashing (runs of equal neighbours first: points of one cluster are
   * adjacent in sorted order and mostly stop at the same bits); idx[u] = the first point of the
   * provisional distinct position u, label_sorted[k] = u */
  size_t cap = 16;
  while (cap < 2 * n) cap <<= 1;
  uint32_t *table = tsr_alloc_array(cap, sizeof *table);
  if (!table) goto oom;
  memset(table, 0xff, cap * sizeof *table);
  size_t nu = 0;
  for (size_t k = 0; k < n; ++k) {
    const double *x = conv + REC * k;
    if (k > 0 && lex_compare(x, x - REC) == 0) {
      label_sorted[k] = label_sorted[k - 1];
      continue;
    }
    size_t h = (size_t)record_hash(x) & (cap - 1);
    while (table[h] != UINT32_MAX && lex_compare(conv + REC * (size_t)idx[table[h]], x) != 0) h = (h + 1) & (cap - 1);
    if (table[h] == UINT32_MAX) table[h] = (uint32_t)nu, idx[nu++] = (uint32_t)k;
    label_sorted[k] = table[h];
  }
  free(table);
  /* the distinct positions in lexicographic order: uniq_of[r] = the first point of rank r */
  {
    uint32_t *ord = tsr_alloc_array(nu ? nu : 1, sizeof *ord), *rank = tsr_alloc_array(nu ? nu : 1, sizeof *rank);
    if (!ord || !rank) {
      free(ord), free(rank);
      goto oom;
    }
    for (size_t u = 0; u < nu; ++u) ord[u] = idx[u];
    qsort_r(ord, nu, sizeof *ord, compare_converged, (void *)conv); /* distinct positions: no ties */
    for (size_t r = 0; r < nu; ++r) uniq_of[r] = ord[r], rank[label_sorted[ord[r]]] = (uint32_t)r;
    mult = tsr_calloc_array(nu ? nu : 1, sizeof *mult);
    if (!mult) {
      free(ord), free(rank);
      goto oom;
    }
    for (size_t k = 0; k < n; ++k) label_sorted[k] = rank[label_sorted[k]], mult[label_sorted[k]]++;
    free(ord), free(rank);
  }
  uniq = tsr_alloc_array(REC * (nu ? nu : 1), sizeof(double));
  usorted = tsr_alloc_array(REC * (nu ? nu : 1), sizeof(double));
  parent = tsr_alloc_array(nu ? nu : 1, sizeof *parent);
  uorder = tsr_alloc_array(nu ? nu : 1, sizeof *uorder);
  comp = tsr_alloc_array(nu ? nu : 1, sizeof *comp);
  if (!uniq || !usorted || !parent || !uorder || !comp) goto oom;
  for (size_t u = 0; u < nu; ++u)
    memcpy(uniq + REC * u, conv + REC * (size_t)uniq_of[u], REC * sizeof(double)), parent[u] = (uint32_t)u;
  /* single linkage over the distinct positions */
  st = grid_build(uniq, nu, p->merge_t, threads, &ug, usorted, uorder, err);
  if (st) goto done;
  for (size_t k = 0; k < nu; ++k) {
    const double *x = usorted + REC * k;
    int64_t cx = (int64_t)cell_coord(x[0], ug.lo[0], ug.cell), cy = (int64_t)cell_coord(x[1], ug.lo[1], ug.cell),
            cz = (int64_t)cell_coord(x[2], ug.lo[2], ug.cell);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        size_t a, b;
        row_range(&ug, cx, cy + dy, cz + dz, &a, &b);
        for (size_t j = a; j < b; ++j) {
          if (j <= k) continue; /* each pair once */
          if (!(record_distance2(x, usorted + REC * j, p->mu_t, p->mu_q) < p->merge2)) continue;
          uint32_t ra = find_root(parent, uorder[k]), rb = find_root(parent, uorder[j]);
          if (ra != rb) parent[ra > rb ? ra : rb] = ra < rb ? ra : rb; /* the root is the smallest member */
        }
      }
  }
  /* components in order of their smallest member (uniques are in lexicographic order) */
  size_t nm = 0;
  for (size_t u = 0; u < nu; ++u) {
    uint32_t r = find_root(parent, (uint32_t)u);
    comp[u] = r == u ? (uint32_t)nm++ : comp[r];
  }
  modes = tsr_calloc_array(nm ? nm : 1, sizeof *modes);
  double *acc = tsr_calloc_array(8 * (nm ? nm : 1), sizeof(double)); /* t sum, q sum, weight */
  double *ref_q = tsr_alloc_array(4 * (nm ? nm : 1), sizeof(double));
  if (!modes || !acc || !ref_q) {
    free(acc), free(ref_q);
    goto oom;
  }
  for (size_t u = 0; u < nu; ++u) {
    uint32_t c = comp[u];
    const double *x = uniq + REC * u;
    double w = (double)mult[u], *a = acc + 8 * (size_t)c;
    if (modes[c].support == 0) memcpy(ref_q + 4 * (size_t)c, x + Q, 4 * sizeof(double)), modes[c].first = c;
    double s;
    rotation_angle(ref_q + 4 * (size_t)c, x + Q, &s);
    for (int d = 0; d < 3; ++d) a[d] += w * x[d];
    for (int k = 0; k < 4; ++k) a[3 + k] += s * w * x[Q + k];
    a[7] += w;
    modes[c].support += mult[u];
  }
  for (size_t u = 0; u < nu; ++u) /* a component of one distinct position: that position, exactly */
    if (modes[comp[u]].support == mult[u]) memcpy(modes[comp[u]].pos, uniq + REC * u, REC * sizeof(double)), acc[8 * comp[u] + 7] = -1;
  for (size_t c = 0; c < nm; ++c) {
    double *a = acc + 8 * c;
    if (a[7] < 0) continue;
    for (int d = 0; d < 3; ++d) modes[c].pos[d] = a[d] / a[7];
    double nq = sqrt(a[3] * a[3] + a[4] * a[4] + a[5] * a[5] + a[6] * a[6]);
    for (int k = 0; k < 4; ++k) modes[c].pos[Q + k] = nq > 1e-300 ? a[3 + k] / nq : ref_q[4 * c + k];
    modes[c].pos[3] = 0.0;
    canonical_sign(modes[c].pos + Q);
  }
  free(acc), free(ref_q);
  qsort(modes, nm, sizeof *modes, compare_modes);
  uint32_t *rank = comp; /* reuse: component -> rank after sorting */
  uint32_t *comp_rank = tsr_alloc_array(nm ? nm : 1, sizeof *comp_rank);
  if (!comp_rank) goto oom;
  for (size_t m = 0; m < nm; ++m) comp_rank[modes[m].first] = (uint32_t)m;
  for (size_t u = 0; u < nu; ++u) rank[u] = comp_rank[comp[u]];
  free(comp_rank);
  for (size_t i = 0; i < n; ++i) label_sorted[i] = rank[label_sorted[i]];
  out->n_modes = nm;
  out->modes = tsr_alloc_array(nm ? nm : 1, sizeof *out->modes);
  out->support = tsr_alloc_array(nm ? nm : 1, sizeof *out->support);
  if (!out->modes || !out->support) goto oom;
  for (size_t m = 0; m < nm; ++m) {
    memcpy(out->modes[m].t, modes[m].pos, 3 * sizeof(double));
    memcpy(out->modes[m].q, modes[m].pos + Q, 4 * sizeof(double));
    out->support[m] = modes[m].support;
  }
  goto done;
oom:
  st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_meanshift: out of memory merging the modes of %zu points", n);
done:
  grid_free(&ug);
  free(idx), free(uniq_of), free(uniq), free(usorted), free(mult), free(parent), free(uorder), free(comp), free(modes);
  return st;
}

/* ---- entry point ------------------------------------------------------------------------ */
void tsr_meanshift_result_free(tsr_meanshift_result *r) {
  if (!r) return;
  free(r->modes), free(r->support), free(r->label), free(r->converged);
  memset(r, 0, sizeof *r);
}

tsr_status tsr_meanshift(tsr_device *device, const tsr_gamma_point *points, size_t n,
                         const tsr_meanshift_options *options, tsr_meanshift_result *out, tsr_error *err) {
  if (!out) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: NULL result");
  memset(out, 0, sizeof *out);
  params p;
  tsr_status st = check_options(options, &p, err);
  if (st) return st;
  if (n && !points) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: NULL points");
  if (n >= UINT32_MAX) return tsr_error_set(err, TSR_ERR_RANGE, "tsr_meanshift: %zu points (at most 2^32 - 2)", n);
  for (size_t i = 0; i < n; ++i) {
    const tsr_gamma_point *g = points + i;
    double nq = g->q[0] * g->q[0] + g->q[1] * g->q[1] + g->q[2] * g->q[2] + g->q[3] * g->q[3];
    int finite = isfinite(g->t[0]) && isfinite(g->t[1]) && isfinite(g->t[2]) && isfinite(nq);
    if (!finite || fabs(nq - 1.0) > 1e-6)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_meanshift: point %zu: %s", i,
                           finite ? "quaternion is not of unit length (|q|^2 differs from 1 by more than 1e-6)"
                                  : "non-finite coordinate");
  }
  int threads = tsr_device_threads(device);
  const char *verbose_env = getenv("TESSERA_MEANSHIFT_VERBOSE");
  int verbose = verbose_env && *verbose_env == '1';
  double t_start = tsr_now(), t_grid = 0, t_shift = 0, t_merge = 0;
  if (threads < 1) threads = tsr_threads(0);
  double *rec = tsr_alloc_array(REC * (n ? n : 1), sizeof(double));
  double *pts = records_alloc(n ? n : 1); /* 64-byte aligned: the kernel reads it as double4 in place on CPU devices */
  double *conv = tsr_alloc_array(REC * (n ? n : 1), sizeof(double));
  uint32_t *order = tsr_alloc_array(n ? n : 1, sizeof *order);
  uint32_t *label_sorted = tsr_alloc_array(n ? n : 1, sizeof *label_sorted);
  int32_t *steps = tsr_alloc_array(n ? n : 1, sizeof *steps);
  grid g = {0};
  if (!rec || !pts || !conv || !order || !label_sorted || !steps) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_meanshift: out of memory for %zu points", n);
    goto done;
  }
#pragma omp parallel for num_threads(threads) schedule(static) if (n >= PARALLEL_MIN)
  for (size_t i = 0; i < n; ++i) {
    double *r = rec + REC * i;
    memcpy(r, points[i].t, 3 * sizeof(double));
    double nq = sqrt(points[i].q[0] * points[i].q[0] + points[i].q[1] * points[i].q[1] + points[i].q[2] * points[i].q[2] +
                     points[i].q[3] * points[i].q[3]);
    for (int k = 0; k < 4; ++k) r[Q + k] = points[i].q[k] / nq;
    canonical_sign(r + Q);
    r[3] = 0.0;
  }
  st = grid_build(rec, n, p.radius_t, threads, &g, pts, order, err);
  if (st) goto done;
  t_grid = tsr_now();
  free(rec), rec = NULL;
#ifdef TESSERA_HAVE_OPENCL
  if (tsr_device_is_opencl(device)) {
    st = shift_opencl(&device->cl, &g, pts, n, &p, conv, steps, err);
    if (st) goto done;
  } else
#endif
  {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 64) if (n >= 256)
    for (size_t k = 0; k < n; ++k) {
      double *x = conv + REC * k;
      memcpy(x, pts + REC * k, REC * sizeof(double));
      steps[k] = shift_point(&g, pts, &p, x);
    }
  }
  for (size_t k = 0; k < n; ++k) {
    canonical_sign(conv + REC * k + Q);
    int s = steps[k] < 0 ? -steps[k] : steps[k];
    if (s > out->iterations) out->iterations = s;
    out->capped += steps[k] < 0;
  }
  t_shift = tsr_now();
  st = merge_modes(conv, n, &p, threads, out, label_sorted, err);
  if (st) goto done;
  t_merge = tsr_now();
  out->n_points = n;
  out->label = tsr_alloc_array(n ? n : 1, sizeof *out->label);
  out->converged = tsr_alloc_array(n ? n : 1, sizeof *out->converged);
  if (!out->label || !out->converged) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_meanshift: out of memory for %zu labels", n);
    goto done;
  }
  for (size_t k = 0; k < n; ++k) {
    uint32_t i = order[k];
    out->label[i] = label_sorted[k];
    memcpy(out->converged[i].t, conv + REC * k, 3 * sizeof(double));
    memcpy(out->converged[i].q, conv + REC * k + Q, 4 * sizeof(double));
  }
  if (verbose)
    fprintf(stderr, "tessera: mean shift of %zu points (%s): grid %.3f s, shift %.3f s, merge %.3f s, labels %.3f s; %zu cells, %zu modes\n",
            n, tsr_device_is_opencl(device) ? "kernel" : "C", t_grid - t_start, t_shift - t_grid, t_merge - t_shift,
            tsr_now() - t_merge, g.n_cells, out->n_modes);
done:
  if (st) tsr_meanshift_result_free(out);
  grid_free(&g);
  free(rec), free(pts), free(conv), free(order), free(label_sorted), free(steps);
  return st;
}
