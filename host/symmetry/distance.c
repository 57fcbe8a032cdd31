/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Point-to-surface distances and the verification distance d_A of a candidate isometry
 * (thesis §4.4.3, eq. 4.8: d_M(S,R) = max over the vertices p of S of the distance from p to
 * the surface of R; d_A(S) = max(d_M(S, AS), d_M(AS, S))), see tessera/distance.h.
 *
 * This file holds the exact closest point on a triangle (after C. Ericson, "Real-Time Collision
 * Detection", Morgan Kaufmann 2005, §5.1.5 "Closest point on triangle to point": the query is
 * classified into the Voronoi regions of the triangle's vertices, edges and face), the BVH
 * traversal (nearest child first, explicit stack, pruning by box distance; the BVH is built by
 * host/symmetry/bvh.c), the C reference of kernels/distance.cl, the dispatch to the kernel, and the
 * early-exit tests used to reject wrong candidates cheaply.
 *
 * The closest-point routine departs from Ericson's barycentric formulation for robustness:
 * the face region is decided by the signs of the three edge planes s_e = (e x (p - v)) . n,
 * with n the cross product of the two edges adjacent to the longest edge's opposite corner, and
 * measured along n, |(p - a) . n| / |n|; outside the face region the closest point lies on an
 * edge whose plane has p on its outer side (s_e < 0), measured by clamped projection (vertex
 * regions are the clamped ends, returned exactly). Triangles with |n| <= 1e-8 l_max^2
 * (segments, points, needles) are measured as the union of their three edges. The kernel
 * performs exactly the same operations in the same order. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl_runtime.h"
#include "tessera/distance.h"
#include "util.h"
#include "vec3.h"

enum { SAMPLE_POINTS = 32 };               /* exact sample that bounds the maximum from below */
static const double kDegenerate = 1e-16;   /* |n|^2 <= kDegenerate * l_max^4: measure the edges */
static const double kWithinSlack = 1e-9;   /* tsr_point_within prunes at eps^2 (1 + kWithinSlack) */
#define DEFAULT_BATCH ((size_t)1 << 23)   /* pairs per kernel launch: 64 MiB of output */

/* ---- closest point on a triangle ----------------------------------------------------------- */
static inline void sub3(const double a[3], const double b[3], double r[3]) {
  r[0] = a[0] - b[0], r[1] = a[1] - b[1], r[2] = a[2] - b[2];
}

/* Squared distance from p to segment [a, b] (e = b - a, ap = p - a, bp = p - b); lowers *best
 * and, when x is not NULL, stores the closest point there. Ends are returned exactly. */
static inline void segment_d2(const double p[3], const double a[3], const double b[3], const double e[3],
                              const double ap[3], const double bp[3], double *best, double *x) {
  double num = dot3(ap, e), den = dot3(e, e), d2, y[3];
  if (num <= 0) {
    d2 = dot3(ap, ap);
    if (x) y[0] = a[0], y[1] = a[1], y[2] = a[2];
  } else if (num >= den) {
    d2 = dot3(bp, bp);
    if (x) y[0] = b[0], y[1] = b[1], y[2] = b[2];
  } else {
    double t = num / den, d[3];
    y[0] = a[0] + t * e[0], y[1] = a[1] + t * e[1], y[2] = a[2] + t * e[2];
    sub3(p, y, d);
    d2 = dot3(d, d);
  }
  if (d2 < *best) {
    *best = d2;
    if (x) x[0] = y[0], x[1] = y[1], x[2] = y[2];
  }
}

/* Squared distance from p to triangle abc; the closest point in x when x is not NULL. */
static double triangle_d2(const double p[3], const double a[3], const double b[3], const double c[3], double *x) {
  double ab[3], bc[3], ca[3], ap[3], bp[3], cp[3], n[3];
  sub3(b, a, ab), sub3(c, b, bc), sub3(a, c, ca);
  sub3(p, a, ap), sub3(p, b, bp), sub3(p, c, cp);
  double lab = dot3(ab, ab), lbc = dot3(bc, bc), lca = dot3(ca, ca);
  double lmax;
  if (lca >= lab && lca >= lbc) /* n = ab x bc = bc x ca = ca x ab: use the two shorter edges */
    cross3(ab, bc, n), lmax = lca;
  else if (lab >= lbc)
    cross3(bc, ca, n), lmax = lab;
  else
    cross3(ca, ab, n), lmax = lbc;
  double nn = dot3(n, n);
  double sab = -1, sbc = -1, sca = -1;
  if (nn > kDegenerate * lmax * lmax) {
    double t[3];
    cross3(ab, ap, t), sab = dot3(t, n);
    cross3(bc, bp, t), sbc = dot3(t, n);
    cross3(ca, cp, t), sca = dot3(t, n);
    if (sab >= 0 && sbc >= 0 && sca >= 0) { /* face region: distance to the plane */
      double h = dot3(ap, n);
      if (x) {
        double f = h / nn;
        x[0] = p[0] - f * n[0], x[1] = p[1] - f * n[1], x[2] = p[2] - f * n[2];
      }
      return h * h / nn;
    }
  }
  double best = INFINITY;
  if (sab < 0) segment_d2(p, a, b, ab, ap, bp, &best, x);
  if (sbc < 0) segment_d2(p, b, c, bc, bp, cp, &best, x);
  if (sca < 0) segment_d2(p, c, a, ca, cp, ap, &best, x);
  return best;
}

double tsr_point_triangle_distance(const double p[3], const double a[3], const double b[3], const double c[3],
                                   double closest[3]) {
  return sqrt(triangle_d2(p, a, b, c, closest));
}

/* ---- traversal ------------------------------------------------------------------------------ */
static inline double box_d2(const double *bd, const double q[3]) {
  double s = 0;
  for (int d = 0; d < 3; ++d) {
    /* max(lo - q, q - hi, 0) without libm's fmax call (equal for finite inputs) */
    double below = bd[d] - q[d], above = q[d] - bd[3 + d];
    double e = below > above ? below : above;
    e = e > 0.0 ? e : 0.0;
    s += e * e;
  }
  return s;
}

/* Smallest squared distance from q to a triangle of bvh, searching only nodes closer than
 * `best` (the initial bound, INFINITY for an unbounded search) and stopping as soon as a
 * triangle at squared distance <= stop2 is found. Returns the smallest value found (best when
 * nothing is closer); NaN if the traversal stack would overflow (never, for a built BVH). */
/* Lowers best with the triangles listed in q's grid cell, stopping at one within stop2 (the
 * kernel's grid_probe performs the same operations). */
static double grid_probe(const tsr_bvh *bvh, const double q[3], double best, double stop2) {
  uint64_t c[3];
  for (int d = 0; d < 3; ++d) {
    double f = floor((q[d] - bvh->grid_lo[d]) / bvh->grid_cell);
    if (!(f >= 0.0 && f < 2097152.0)) return best;
    c[d] = (uint64_t)f;
  }
  uint64_t key = c[0] | c[1] << 21 | c[2] << 42;
  size_t mask = bvh->grid_cap - 1, s = (size_t)tsr_grid_hash(key) & mask;
  while (bvh->grid_slots[2 * s] != UINT64_MAX) {
    if (bvh->grid_slots[2 * s] == key) {
      uint64_t range = bvh->grid_slots[2 * s + 1];
      const uint32_t *tris = bvh->grid_tris + (uint32_t)range;
      for (uint32_t k = 0; k < (uint32_t)(range >> 32); ++k) {
        const double *t = bvh->corners + 9 * (size_t)tris[k];
        double d2 = triangle_d2(q, t, t + 3, t + 6, NULL);
        if (d2 < best) best = d2;
        if (best <= stop2) break;
      }
      break;
    }
    s = (s + 1) & mask;
  }
  return best;
}

static double nearest_d2(const tsr_bvh *bvh, const double q[3], double best, double stop2) {
  uint32_t stack[TSR_BVH_MAX_DEPTH];
  double stack_d2[TSR_BVH_MAX_DEPTH];
  int sp = 0;
  uint32_t node = 0;
  if (stop2 >= 0 && bvh->grid_cap) { /* a query that may stop early: its cell first */
    best = grid_probe(bvh, q, best, stop2);
    if (best <= stop2) return best;
  }
  if (!(box_d2(bvh->bounds, q) < best)) return best;
  for (;;) {
    const uint32_t *info = bvh->info + 2 * (size_t)node;
    if (info[1] == 0) {
      uint32_t l = info[0], r = l + 1;
      double dl = box_d2(bvh->bounds + 6 * (size_t)l, q), dr = box_d2(bvh->bounds + 6 * (size_t)r, q);
      if (dr < dl) {
        uint32_t tn = l;
        l = r, r = tn;
        double td = dl;
        dl = dr, dr = td;
      }
      if (dl < best) {
        if (dr < best) {
          if (sp == TSR_BVH_MAX_DEPTH) return NAN;
          stack[sp] = r, stack_d2[sp] = dr, ++sp;
        }
        node = l;
        continue;
      }
    } else {
      const double *t = bvh->corners + 9 * (size_t)info[0];
      for (uint32_t k = 0; k < info[1]; ++k, t += 9) {
        double d2 = triangle_d2(q, t, t + 3, t + 6, NULL);
        if (d2 < best) best = d2;
      }
      if (best <= stop2) return best;
    }
    for (;;) {
      if (sp == 0) return best;
      --sp;
      if (stack_d2[sp] < best) {
        node = stack[sp];
        break;
      }
    }
  }
}

static inline void apply(const double *T, const double p[3], double q[3]) {
  q[0] = T[0] * p[0] + T[1] * p[1] + T[2] * p[2] + T[9];
  q[1] = T[3] * p[0] + T[4] * p[1] + T[5] * p[2] + T[10];
  q[2] = T[6] * p[0] + T[7] * p[1] + T[8] * p[2] + T[11];
}

/* ---- processing order --------------------------------------------------------------------- */
typedef struct {
  uint64_t code;
  uint32_t index;
} morton_key;

/* Stable LSD radix sort by code, 8 bits a pass (passes in which every key has the same byte
 * are skipped): from index order, ties stay in index order. tmp holds n keys. */
static void radix_sort(morton_key *keys, morton_key *tmp, size_t n) {
  for (int shift = 0; shift < 64; shift += 8) {
    size_t count[257] = {0};
    for (size_t i = 0; i < n; ++i) count[((keys[i].code >> shift) & 0xff) + 1]++;
    int trivial = 0;
    for (int b = 1; b <= 256; ++b) trivial |= count[b] == n;
    if (trivial) continue;
    for (int b = 1; b <= 256; ++b) count[b] += count[b - 1];
    for (size_t i = 0; i < n; ++i) tmp[count[(keys[i].code >> shift) & 0xff]++] = keys[i];
    memcpy(keys, tmp, n * sizeof *keys);
  }
}

static uint64_t spread_bits(uint64_t v) { /* 21 bits -> every third bit */
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

/* The points in Morton (Z-curve) order of their bounding box, ties by index: consecutive
 * queries are then close in space and share the BVH nodes they read from cache (about twice
 * the throughput on meshes whose vertex order is not coherent). The order depends only on the
 * points (an isometry keeps neighbours neighbours) and never changes a result, since every
 * query is independent. NULL (= input order) for few points or when memory is short. */
static uint32_t *spatial_order(const double *points, size_t n) {
  if (n < 256 || n > UINT32_MAX) return NULL;
  morton_key *keys = tsr_alloc_array(2 * n, sizeof *keys);
  uint32_t *order = tsr_alloc_array(n, sizeof *order);
  if (!keys || !order) {
    free(keys), free(order);
    return NULL;
  }
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) lo[d] = fmin(lo[d], points[3 * i + d]), hi[d] = fmax(hi[d], points[3 * i + d]);
  for (size_t i = 0; i < n; ++i) {
    uint64_t code = 0;
    for (int d = 0; d < 3; ++d) {
      double u = (points[3 * i + d] - lo[d]) / (hi[d] - lo[d]);
      if (!(u >= 0)) u = 0; /* also NaN (flat extent or non-finite input): no undefined conversion */
      if (u > 1) u = 1;
      code |= spread_bits((uint64_t)(u * 2097151.0)) << d;
    }
    keys[i].code = code, keys[i].index = (uint32_t)i;
  }
  radix_sort(keys, keys + n, n);
  for (size_t i = 0; i < n; ++i) order[i] = keys[i].index;
  free(keys);
  return order;
}

void tsr_point_distance_reference(const tsr_bvh *target, const double *points, size_t n_points,
                                  const double *transforms, size_t n_transforms, int threads, double *out) {
  size_t total = n_points * n_transforms;
  uint32_t *order = spatial_order(points, n_points);
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(dynamic, 64)
  for (size_t g = 0; g < total; ++g) {
    size_t j = g / n_points, i = g % n_points;
    if (order) i = order[i];
    double q[3];
    apply(transforms + 12 * j, points + 3 * i, q);
    out[j * n_points + i] = sqrt(nearest_d2(target, q, INFINITY, -1.0));
  }
  free(order);
}

/* ---- early exit ---------------------------------------------------------------------------- */
int tsr_point_within(const tsr_bvh *target, const double q[3], double eps) {
  if (!(eps >= 0)) return 0;
  double e2 = eps * eps, prune = e2 * (1 + kWithinSlack);
  if (!(prune > 0)) prune = 0x1p-1022; /* eps = 0: still visit boxes at distance 0 */
  return nearest_d2(target, q, prune, e2) <= e2;
}

static size_t gcd_size(size_t a, size_t b) {
  while (b) {
    size_t t = a % b;
    a = b, b = t;
  }
  return a;
}

/* Stride of the sampling permutation k -> (k * s) mod n (see tsr_transform_fits). */
static size_t sample_stride(size_t n) {
  if (n <= 2) return 1;
  size_t s = (size_t)(0.6180339887498949 * (double)n) | 1;
  if (s >= n) s = n - 1;
  for (size_t k = 0;; ++k) { /* odd candidates alternately above and below the golden ratio */
    size_t up = s + 2 * k, down = s >= 2 * k ? s - 2 * k : 0;
    if (up < n && gcd_size(up, n) == 1) return up;
    if (down >= 1 && gcd_size(down, n) == 1) return down;
  }
}

int tsr_transform_fits(const tsr_bvh *target, const double *points, size_t n_points, const double transform[12],
                       double eps, size_t max_points) {
  size_t m = (max_points == 0 || max_points > n_points) ? n_points : max_points;
  size_t s = sample_stride(n_points), i = 0;
  for (size_t k = 0; k < m; ++k, i = (i + s) % n_points) {
    double q[3];
    apply(transform, points + 3 * i, q);
    if (!tsr_point_within(target, q, eps)) return 0;
  }
  return 1;
}

int tsr_isometry_inverse(const double A[12], double inv[12]) {
  for (int k = 0; k < 12; ++k)
    if (!isfinite(A[k])) return -1;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double s = A[r] * A[c] + A[3 + r] * A[3 + c] + A[6 + r] * A[6 + c]; /* (M^T M)_rc */
      if (fabs(s - (r == c ? 1.0 : 0.0)) > 1e-6) return -1;
    }
  double t[12];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t[3 * r + c] = A[3 * c + r];
  for (int r = 0; r < 3; ++r) t[9 + r] = -(t[3 * r] * A[9] + t[3 * r + 1] * A[10] + t[3 * r + 2] * A[11]);
  memcpy(inv, t, sizeof t);
  return 0;
}

int tsr_symmetry_fits(const tsr_bvh *shape, const double *points, size_t n_points, const double A[12], double eps,
                      size_t max_points) {
  double inv[12];
  if (tsr_isometry_inverse(A, inv)) return 0;
  size_t m = (max_points == 0 || max_points > n_points) ? n_points : max_points;
  size_t s = sample_stride(n_points), i = 0;
  for (size_t k = 0; k < m; ++k, i = (i + s) % n_points) {
    double q[3];
    apply(A, points + 3 * i, q);
    if (!tsr_point_within(shape, q, eps)) return 0;
    apply(inv, points + 3 * i, q);
    if (!tsr_point_within(shape, q, eps)) return 0;
  }
  return 1;
}

/* ---- dispatch ------------------------------------------------------------------------------- */
static tsr_status check_inputs(const char *fn, const tsr_bvh *target, const double *points, size_t n_points,
                               const double *transforms, size_t n_transforms, const void *out, tsr_error *err) {
  if (!target || !target->n_nodes || !target->bounds || !target->info || !target->corners)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: no BVH (build it with tsr_bvh_build)", fn);
  if ((n_points && !points) || (n_transforms && !transforms) || (n_points && n_transforms && !out))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: NULL points, transforms or output", fn);
  if (n_transforms && n_points > SIZE_MAX / 12 / n_transforms)
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: %zu points x %zu transforms overflow", fn, n_points, n_transforms);
  for (size_t i = 0; i < 3 * n_points; ++i)
    if (!isfinite(points[i])) return tsr_error_set(err, TSR_ERR_NONFINITE, "%s: point %zu is not finite", fn, i / 3);
  for (size_t i = 0; i < 12 * n_transforms; ++i)
    if (!isfinite(transforms[i]))
      return tsr_error_set(err, TSR_ERR_NONFINITE, "%s: transform %zu is not finite", fn, i / 12);
  return TSR_OK;
}

#ifdef TESSERA_HAVE_OPENCL /* used by the OpenCL path only */
static size_t batch_pairs(void) {
  const char *env = getenv("TESSERA_DISTANCE_BATCH");
  if (env && *env) {
    char *end;
    unsigned long long v = strtoull(env, &end, 10);
    if (*end == '\0' && v >= 1) return v > DEFAULT_BATCH ? DEFAULT_BATCH : (size_t)v;
  }
  return DEFAULT_BATCH;
}
#endif

/* The squared distances of the first SAMPLE_POINTS points of the sampling order under each
 * transform, maximised: a lower bound of every transform's max squared distance. */
static void sample_lower_bounds(const tsr_bvh *t, const double *points, size_t n_points, const double *transforms,
                                size_t n_transforms, int threads, double *lower2) {
  size_t m = n_points < SAMPLE_POINTS ? n_points : SAMPLE_POINTS, s = sample_stride(n_points);
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(dynamic, 1)
  for (size_t j = 0; j < n_transforms; ++j) {
    double lo = 0;
    size_t i = 0;
    for (size_t k = 0; k < m; ++k, i = (i + s) % n_points) {
      double q[3];
      apply(transforms + 12 * j, points + 3 * i, q);
      double d2 = nearest_d2(t, q, INFINITY, -1.0);
      if (isnan(d2) || d2 > lo) lo = d2;
    }
    lower2[j] = lo;
  }
}

static inline double max_nan(double m, double v) { return (isnan(m) || isnan(v)) ? NAN : (v > m ? v : m); }

/* C path of tsr_max_distance: per-thread running maxima (squared) as early-exit bounds. */
static tsr_status max_distance_reference(const tsr_bvh *target, const double *points, size_t n_points,
                                         const double *transforms, size_t n_transforms, int threads, double floor,
                                         double *out_max, tsr_error *err) {
  threads = tsr_threads(threads);
  double *lower2 = tsr_alloc_array(n_transforms, sizeof(double));
  double *local = tsr_alloc_array((size_t)threads * n_transforms, sizeof(double));
  if (!lower2 || !local) {
    free(lower2), free(local);
    return tsr_error_set(err, TSR_ERR_MEMORY, "tsr_max_distance: out of memory for %zu transforms", n_transforms);
  }
  sample_lower_bounds(target, points, n_points, transforms, n_transforms, threads, lower2);
  for (size_t j = 0; j < n_transforms; ++j) lower2[j] = fmax(lower2[j], floor * floor), out_max[j] = lower2[j];
  size_t total = n_points * n_transforms;
  uint32_t *order = spatial_order(points, n_points);
  #pragma omp parallel num_threads(threads)
  {
    int id = omp_get_thread_num();
    double *lm = local + (size_t)id * n_transforms;
    memcpy(lm, lower2, n_transforms * sizeof(double));
    #pragma omp for schedule(dynamic, 256)
    for (size_t g = 0; g < total; ++g) {
      size_t j = g / n_points, i = g % n_points;
      if (order) i = order[i];
      double q[3];
      apply(transforms + 12 * j, points + 3 * i, q);
      double d2 = nearest_d2(target, q, INFINITY, isnan(lm[j]) ? -1.0 : lm[j]);
      lm[j] = max_nan(lm[j], d2);
    }
  }
  for (int id = 0; id < threads; ++id)
    for (size_t j = 0; j < n_transforms; ++j) out_max[j] = max_nan(out_max[j], local[(size_t)id * n_transforms + j]);
  for (size_t j = 0; j < n_transforms; ++j) out_max[j] = sqrt(out_max[j]);
  free(lower2), free(local), free(order);
  return TSR_OK;
}

#ifdef TESSERA_HAVE_OPENCL
/* Runs the kernel over all (point, transform) pairs in batches. Without stop2 every distance is
 * read into out. With stop2 (squared lower bounds of the maxima, per transform; max mode) a
 * traversal may stop once it is within the bound, and out_max[j] (initialised by the caller) is
 * raised to the largest output of transform j; out is then NULL. */
static tsr_status distance_opencl(tsr_cl *cl, const tsr_bvh *bvh, const double *points, size_t n_points,
                                  const double *transforms, size_t n_transforms, const double *stop2, double *out,
                                  double *out_max, tsr_error *err) {
  size_t total = n_points * n_transforms;
  if (total == 0) return TSR_OK;
  size_t cap = batch_pairs();
  if (cap > total) cap = total;
  if (cap * sizeof(double) > cl->max_alloc) cap = (size_t)(cl->max_alloc / sizeof(double));
  cl_kernel k = NULL;
  cl_mem b[8] = {0}, ob = NULL;
  double *scratch = NULL, *sorted = NULL;
  uint32_t *order = spatial_order(points, n_points);
  if (order) { /* the points in processing order; results are scattered back */
    sorted = tsr_alloc_array(3 * n_points, sizeof(double));
    if (!sorted) {
      free(order);
      order = NULL;
    } else {
      for (size_t i = 0; i < n_points; ++i) memcpy(sorted + 3 * i, points + 3 * (size_t)order[i], 3 * sizeof(double));
    }
  }
  char opts[64];
  snprintf(opts, sizeof opts, "-DTSR_BVH_MAX_DEPTH=%d", (int)TSR_BVH_MAX_DEPTH);
  tsr_status st = tsr_cl_kernel(cl, "distance", opts, "point_distance", &k, err);
  if (!st) st = tsr_cl_buffer_in(cl, bvh->bounds, 6 * bvh->n_nodes * sizeof(double), &b[0], err);
  if (!st) st = tsr_cl_buffer_in(cl, bvh->info, 2 * bvh->n_nodes * sizeof(uint32_t), &b[1], err);
  if (!st) st = tsr_cl_buffer_in(cl, bvh->corners, 9 * bvh->n_triangles * sizeof(double), &b[2], err);
  if (!st) st = tsr_cl_buffer_in(cl, sorted ? sorted : points, 3 * n_points * sizeof(double), &b[3], err);
  if (!st) st = tsr_cl_buffer_in(cl, transforms, 12 * n_transforms * sizeof(double), &b[4], err);
  if (!st && stop2) st = tsr_cl_buffer_in(cl, stop2, n_transforms * sizeof(double), &b[5], err);
  if (!st && !stop2) st = tsr_cl_buffer_in(cl, NULL, 0, &b[5], err); /* unused placeholder */
  int use_grid = stop2 && bvh->grid_cap;
  if (!st) st = tsr_cl_buffer_in(cl, use_grid ? bvh->grid_slots : NULL, use_grid ? 2 * bvh->grid_cap * sizeof(uint64_t) : 0, &b[6], err);
  if (!st) st = tsr_cl_buffer_in(cl, use_grid ? bvh->grid_tris : NULL, use_grid ? bvh->n_grid_entries * sizeof(uint32_t) : 0, &b[7], err);
  cl_double4 grid_params = {{bvh->grid_lo[0], bvh->grid_lo[1], bvh->grid_lo[2], bvh->grid_cell}};
  cl_ulong grid_mask = use_grid ? (cl_ulong)(bvh->grid_cap - 1) : 0;
  if (!st && (!out || order)) {
    scratch = tsr_alloc_array(cap, sizeof(double));
    if (!scratch) st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_max_distance: out of memory for %zu results", cap);
  }
  cl_ulong np = (cl_ulong)n_points;
  cl_int use_stop = stop2 != NULL;
  for (size_t start = 0; !st && start < total; start += cap) {
    size_t count = total - start < cap ? total - start : cap;
    /* a fresh output buffer per launch, so TESSERA_CL_POISON covers every batch */
    st = tsr_cl_buffer_out(cl, count * sizeof(double), &ob, err);
    cl_ulong first = (cl_ulong)start;
    cl_uint cnt = (cl_uint)count;
    if (!st)
      st = tsr_cl_set_args(k, err, sizeof(cl_mem), &b[0], sizeof(cl_mem), &b[1], sizeof(cl_mem), &b[2], sizeof(cl_mem),
                           &b[3], sizeof(cl_ulong), &np, sizeof(cl_mem), &b[4], sizeof(cl_mem), &b[5], sizeof(cl_int),
                           &use_stop, sizeof(cl_ulong), &first, sizeof(cl_uint), &cnt, sizeof(cl_mem), &ob, sizeof(cl_mem),
                           &b[6], sizeof(cl_mem), &b[7], sizeof(cl_double4), &grid_params,
                           sizeof(cl_ulong), &grid_mask, (size_t)0);
    if (!st) {
      double *dst = scratch ? scratch : out + start;
      st = tsr_cl_launch_1d(cl, k, count, 64, "point_distance", err);
      if (!st) st = tsr_cl_read(cl, ob, count * sizeof(double), dst, "point_distance", err);
    }
    if (!st && !out)
      for (size_t g = 0; g < count; ++g) {
        size_t j = (start + g) / n_points;
        out_max[j] = max_nan(out_max[j], scratch[g]);
      }
    else if (!st && order)
      for (size_t g = 0; g < count; ++g) {
        size_t j = (start + g) / n_points, i = (start + g) % n_points;
        out[j * n_points + order[i]] = scratch[g];
      }
    if (ob) clReleaseMemObject(ob);
    ob = NULL;
  }
  for (int i = 0; i < 8; ++i)
    if (b[i]) clReleaseMemObject(b[i]);
  if (k) clReleaseKernel(k);
  free(scratch), free(sorted), free(order);
  return st;
}
#endif

tsr_status tsr_point_distance(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                              const double *transforms, size_t n_transforms, double *out, tsr_error *err) {
  tsr_status st = check_inputs("tsr_point_distance", target, points, n_points, transforms, n_transforms, out, err);
  if (st) return st;
#ifdef TESSERA_HAVE_OPENCL
  if (tsr_device_is_opencl(device))
    return distance_opencl(&device->cl, target, points, n_points, transforms, n_transforms, NULL, out, NULL, err);
#endif
  tsr_point_distance_reference(target, points, n_points, transforms, n_transforms, tsr_device_threads(device), out);
  return TSR_OK;
}

/* tsr_max_distance with the maxima resolved down to `floor` only (out = max(max, floor)): the
 * floor raises the lower bounds every traversal may stop at. */
static tsr_status max_distance_floor(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                                     const double *transforms, size_t n_transforms, double floor, double *out_max,
                                     tsr_error *err);

tsr_status tsr_max_distance(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                            const double *transforms, size_t n_transforms, double *out_max, tsr_error *err) {
  return max_distance_floor(device, target, points, n_points, transforms, n_transforms, 0.0, out_max, err);
}

static tsr_status max_distance_floor(tsr_device *device, const tsr_bvh *target, const double *points, size_t n_points,
                                     const double *transforms, size_t n_transforms, double floor, double *out_max,
                                     tsr_error *err) {
  tsr_status st = check_inputs("tsr_max_distance", target, points, n_points, transforms, n_transforms, out_max, err);
  if (st) return st;
  if (n_transforms && !out_max) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_max_distance: NULL output");
  if (n_points == 0) {
    for (size_t j = 0; j < n_transforms; ++j) out_max[j] = 0.0;
    return TSR_OK;
  }
#ifdef TESSERA_HAVE_OPENCL
  if (tsr_device_is_opencl(device)) {
    double *lower2 = tsr_alloc_array(n_transforms, sizeof(double));
    if (!lower2) return tsr_error_set(err, TSR_ERR_MEMORY, "tsr_max_distance: out of memory for %zu transforms", n_transforms);
    sample_lower_bounds(target, points, n_points, transforms, n_transforms, tsr_device_threads(device), lower2);
    for (size_t j = 0; j < n_transforms; ++j) lower2[j] = fmax(lower2[j], floor * floor), out_max[j] = sqrt(lower2[j]);
    st = distance_opencl(&device->cl, target, points, n_points, transforms, n_transforms, lower2, NULL, out_max, err);
    free(lower2);
    return st;
  }
#endif
  return max_distance_reference(target, points, n_points, transforms, n_transforms, tsr_device_threads(device), floor,
                                out_max, err);
}

/* ---- d_A ------------------------------------------------------------------------------------- */
static tsr_status symmetry_distances(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                     const double *A, size_t n_candidates, double floor, double *d_out, tsr_error *err);

tsr_status tsr_symmetry_distances(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                  const double *A, size_t n_candidates, double *d_out, tsr_error *err) {
  return symmetry_distances(device, shape, points, n_points, A, n_candidates, 0.0, d_out, err);
}

tsr_status tsr_symmetry_distance_resolved(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                          const double A[12], double resolution, double *d_A, tsr_error *err) {
  return symmetry_distances(device, shape, points, n_points, A, 1, resolution > 0 ? resolution : 0.0, d_A, err);
}

static tsr_status symmetry_distances(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                     const double *A, size_t n_candidates, double floor, double *d_out, tsr_error *err) {
  if (n_candidates && (!A || !d_out)) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_symmetry_distances: NULL candidates or output");
  if (n_candidates > SIZE_MAX / 24 / sizeof(double))
    return tsr_error_set(err, TSR_ERR_MEMORY, "tsr_symmetry_distances: %zu candidates overflow", n_candidates);
  double *T = tsr_alloc_array(24 * n_candidates, sizeof(double));
  double *m = tsr_alloc_array(2 * n_candidates, sizeof(double));
  tsr_status st = TSR_OK;
  if (!T || !m) st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_symmetry_distances: out of memory for %zu candidates", n_candidates);
  for (size_t k = 0; !st && k < n_candidates; ++k) {
    memcpy(T + 24 * k, A + 12 * k, 12 * sizeof(double));
    if (tsr_isometry_inverse(A + 12 * k, T + 24 * k + 12))
      st = tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_symmetry_distances: candidate %zu is not an isometry (|M^T M - I| > 1e-6 or not finite)", k);
  }
  if (!st) st = max_distance_floor(device, shape, points, n_points, T, 2 * n_candidates, floor, m, err);
  if (!st)
    for (size_t k = 0; k < n_candidates; ++k) d_out[k] = max_nan(m[2 * k], m[2 * k + 1]);
  free(T), free(m);
  return st;
}

tsr_status tsr_symmetry_distance(tsr_device *device, const tsr_bvh *shape, const double *points, size_t n_points,
                                 const double A[12], double *d_A, tsr_error *err) {
  return tsr_symmetry_distances(device, shape, points, n_points, A, 1, d_A, err);
}

tsr_status tsr_isometry_distances(tsr_device *device, const tsr_bvh *X, const double *x_points, size_t n_x,
                                  const tsr_bvh *Y, const double *y_points, size_t n_y, const double *J,
                                  size_t n_candidates, double *d_out, tsr_error *err) {
  if (n_candidates && (!J || !d_out)) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_isometry_distances: NULL candidates or output");
  if (n_candidates > SIZE_MAX / 12 / sizeof(double))
    return tsr_error_set(err, TSR_ERR_MEMORY, "tsr_isometry_distances: %zu candidates overflow", n_candidates);
  double *inv = tsr_alloc_array(12 * n_candidates, sizeof(double));
  double *m = tsr_alloc_array(2 * n_candidates, sizeof(double));
  tsr_status st = TSR_OK;
  if (!inv || !m) st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_isometry_distances: out of memory for %zu candidates", n_candidates);
  for (size_t k = 0; !st && k < n_candidates; ++k)
    if (tsr_isometry_inverse(J + 12 * k, inv + 12 * k))
      st = tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_isometry_distances: candidate %zu is not an isometry (|M^T M - I| > 1e-6 or not finite)", k);
  if (!st) st = tsr_max_distance(device, Y, x_points, n_x, J, n_candidates, m, err);
  if (!st) st = tsr_max_distance(device, X, y_points, n_y, inv, n_candidates, m + n_candidates, err);
  if (!st)
    for (size_t k = 0; k < n_candidates; ++k) d_out[k] = max_nan(m[k], m[n_candidates + k]);
  free(inv), free(m);
  return st;
}
