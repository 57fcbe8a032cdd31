/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The verification distance (thesis §4.4.3, eq. 4.8) on the C path:
 * 1. the closest point on a triangle (Ericson §5.1.5 regions) against points constructed in
 *    each Voronoi region (vertex, edge, face: known closest point) and against dense sampling
 *    of the triangle, for regular, obtuse, thin, collinear, two-equal-corner and point triangles;
 * 2. BVH invariants (every triangle in exactly one leaf, boxes nested and tight, depth bound,
 *    points = distinct vertices) and the reference traversal against brute force over every
 *    triangle — with this routine and with the generator's independent one — on random meshes,
 *    degenerate triangles and a pathological input that would make the SAH deep;
 * 3. tsr_point_within / tsr_transform_fits / tsr_symmetry_fits against the exact distances
 *    (no false rejection when the true distance <= eps (1 - 1e-9), no acceptance beyond);
 * 4. d_A: ~0 for the 48 symmetries of a cube and of a re-meshed cube, clearly positive for
 *    generic rotations; for an asymmetric blob at least its documented asymmetry for each
 *    element of its principal-axis D2h (mirrors included); the two-shape form on a cube and a
 *    re-meshed, rotated, translated copy;
 * 5. determinism (same BVH, bit-identical results for 1 and 2 threads and repeated calls) and
 *    the error paths. Fresh seed per run (printed on failure). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/distance.h"
#include "tsr_gen.h"

static void sub(const double a[3], const double b[3], double r[3]) { r[0] = a[0] - b[0], r[1] = a[1] - b[1], r[2] = a[2] - b[2]; }
static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double norm(const double a[3]) { return sqrt(dot(a, a)); }
static void cross(const double a[3], const double b[3], double r[3]) {
  r[0] = a[1] * b[2] - a[2] * b[1], r[1] = a[2] * b[0] - a[0] * b[2], r[2] = a[0] * b[1] - a[1] * b[0];
}
static double dist3(const double a[3], const double b[3]) {
  double d[3];
  sub(a, b, d);
  return norm(d);
}
static void rand_unit(tsr_rng *r, double v[3]) {
  for (;;) {
    for (int d = 0; d < 3; ++d) v[d] = tsr_rng_normal(r);
    double n = norm(v);
    if (n > 1e-3) {
      for (int d = 0; d < 3; ++d) v[d] /= n;
      return;
    }
  }
}

/* ---- 1. closest point on a triangle ------------------------------------------------------- */
enum { TRI_REGULAR, TRI_OBTUSE, TRI_THIN, TRI_COLLINEAR, TRI_TWO_EQUAL, TRI_POINT, TRI_KINDS };

static void random_triangle(tsr_rng *r, int kind, double scale, const double shift[3], double v[3][3]) {
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < 3; ++d) v[k][d] = shift[d] + scale * tsr_rng_range(r, -1, 1);
  double e[3];
  sub(v[1], v[0], e);
  switch (kind) {
  case TRI_OBTUSE: /* c near the middle of ab, off by 10 % of |ab| */
  case TRI_THIN: {  /* c within 1e-4 |ab| of the line ab (well above the degeneracy threshold) */
    double u[3], off = kind == TRI_OBTUSE ? 0.1 : 1e-4, t = tsr_rng_range(r, 0.2, 0.8);
    rand_unit(r, u);
    double eu = dot(e, u) / dot(e, e);
    for (int d = 0; d < 3; ++d) u[d] -= eu * e[d];
    double un = norm(u);
    for (int d = 0; d < 3; ++d) v[2][d] = v[0][d] + t * e[d] + off * norm(e) * u[d] / un;
    break;
  }
  case TRI_COLLINEAR: {
    double t = tsr_rng_range(r, -1, 2);
    for (int d = 0; d < 3; ++d) v[2][d] = v[0][d] + t * e[d];
    break;
  }
  case TRI_TWO_EQUAL: memcpy(v[tsr_rng_next(r) % 2 ? 1 : 2], v[0], sizeof v[0]); break;
  case TRI_POINT: memcpy(v[1], v[0], sizeof v[0]), memcpy(v[2], v[0], sizeof v[0]); break;
  default: break;
  }
}

/* Distance from p to segment ab computed independently (closed form, clamped). */
static double seg_dist(const double p[3], const double a[3], const double b[3]) {
  double e[3], ap[3];
  sub(b, a, e), sub(p, a, ap);
  double ee = dot(e, e), t = ee > 0 ? dot(ap, e) / ee : 0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  double x[3] = {a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2]};
  return dist3(p, x);
}

/* min over a barycentric grid of N+1 points per edge (and the three edges finely) */
static double sampled_distance(const double p[3], double v[3][3], int N) {
  double best = INFINITY;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; i + j <= N; ++j) {
      double u = (double)i / N, w = (double)j / N, x[3];
      for (int d = 0; d < 3; ++d) x[d] = (1 - u - w) * v[0][d] + u * v[1][d] + w * v[2][d];
      double dd = dist3(p, x);
      if (dd < best) best = dd;
    }
  return best;
}

static void test_closest_point(tsr_rng *rng) {
  int counts[3] = {0, 0, 0}; /* constructed vertex, edge, face queries */
  for (int trial = 0; trial < 3000; ++trial) {
    int kind = trial % TRI_KINDS;
    double scale = pow(10.0, tsr_rng_range(rng, -3, 3));
    double shift[3];
    for (int d = 0; d < 3; ++d) shift[d] = tsr_rng_uniform(rng) < 0.5 ? 0 : scale * tsr_rng_range(rng, -100, 100);
    double v[3][3];
    random_triangle(rng, kind, scale, shift, v);
    double lmax = fmax(dist3(v[0], v[1]), fmax(dist3(v[1], v[2]), dist3(v[2], v[0])));
    double mag = 0; /* rounding of the corners' coordinates: ~1e-16 of their magnitude */
    for (int k = 0; k < 3; ++k) mag = fmax(mag, norm(v[k]));
    double size = lmax + 1e-3 * mag;
    double e1[3], e2[3], n[3];
    sub(v[1], v[0], e1), sub(v[2], v[0], e2), cross(e1, e2, n);
    int flat = norm(n) <= 1e-6 * lmax * lmax;
    double nh[3] = {0, 0, 0};
    if (!flat)
      for (int d = 0; d < 3; ++d) nh[d] = n[d] / norm(n);

    /* (a) constructed queries with a known closest point */
    if (!flat) {
      for (int region = 0; region < 3; ++region) {
        double x[3], p[3];
        if (region == 2) { /* face: interior point + normal offset */
          double u = tsr_rng_range(rng, 0.05, 0.9), w = tsr_rng_range(rng, 0.05, 0.95 - u);
          double z = lmax * tsr_rng_range(rng, -2, 2);
          for (int d = 0; d < 3; ++d) x[d] = v[0][d] + u * e1[d] + w * e2[d], p[d] = x[d] + z * nh[d];
        } else if (region == 1) { /* edge k: a point on it + outward in-plane normal + normal */
          int k = (int)(tsr_rng_next(rng) % 3);
          const double *a = v[k], *b = v[(k + 1) % 3], *c = v[(k + 2) % 3];
          double e[3], m[3], ac[3];
          sub(b, a, e), cross(e, nh, m), sub(c, a, ac);
          if (dot(m, ac) > 0)
            for (int d = 0; d < 3; ++d) m[d] = -m[d];
          double mn = norm(m), t = tsr_rng_range(rng, 0.05, 0.95), s = lmax * tsr_rng_range(rng, 0.01, 2);
          double z = lmax * tsr_rng_range(rng, -2, 2);
          for (int d = 0; d < 3; ++d) x[d] = a[d] + t * e[d], p[d] = x[d] + s * m[d] / mn + z * nh[d];
        } else { /* vertex k: a direction in its Voronoi cone */
          int k = (int)(tsr_rng_next(rng) % 3);
          const double *a = v[k], *b = v[(k + 1) % 3], *c = v[(k + 2) % 3];
          double ab[3], ac[3], dir[3];
          sub(b, a, ab), sub(c, a, ac);
          int ok = 0;
          for (int tries = 0; tries < 1000 && !ok; ++tries) {
            rand_unit(rng, dir);
            ok = dot(dir, ab) < -1e-3 * norm(ab) && dot(dir, ac) < -1e-3 * norm(ac);
          }
          if (!ok) continue;
          double rr = lmax * tsr_rng_range(rng, 0.01, 3);
          for (int d = 0; d < 3; ++d) x[d] = a[d], p[d] = a[d] + rr * dir[d];
        }
        counts[region]++;
        double got[3], dist = tsr_point_triangle_distance(p, v[0], v[1], v[2], got);
        double want = dist3(p, x);
        /* thin triangles: the plane is known to ~1e-16 l / (h/l) (see distance.h) */
        double tol = (kind == TRI_THIN ? 1e-10 : 1e-13) * size;
        CHECK(fabs(dist - want) <= tol, "region %d kind %d: distance %.17g, expected %.17g (scale %g)", region, kind, dist,
              want, size);
        CHECK(dist3(got, x) <= (kind == TRI_THIN ? 1e-7 : 1e-10) * size + 1e-6 * fabs(dist),
              "region %d kind %d: closest point off by %g (scale %g)", region, kind, dist3(got, x), size);
        CHECK(fabs(dist3(p, got) - dist) <= 1e-13 * size + 1e-13 * dist, "closest point and distance disagree");
      }
    }
    /* (b) random queries against the edges (lower envelope) and a dense sampling */
    for (int q = 0; q < 3; ++q) {
      double p[3], spread = lmax * pow(10.0, tsr_rng_range(rng, -3, 1)) + 1e-3 * scale;
      double c[3];
      for (int d = 0; d < 3; ++d) c[d] = (v[0][d] + v[1][d] + v[2][d]) / 3, p[d] = c[d] + spread * tsr_rng_range(rng, -1, 1);
      double got[3], dist = tsr_point_triangle_distance(p, v[0], v[1], v[2], got);
      double edges = fmin(seg_dist(p, v[0], v[1]), fmin(seg_dist(p, v[1], v[2]), seg_dist(p, v[2], v[0])));
      double tol = (kind == TRI_THIN ? 1e-10 : 1e-13) * (size + spread);
      CHECK(dist <= edges + tol, "kind %d: distance %.17g above the edges' %.17g", kind, dist, edges);
      if (flat) CHECK(fabs(dist - edges) <= tol, "kind %d (flat): distance %.17g, edges %.17g", kind, dist, edges);
      /* the generator's routine is Ericson's barycentric one, which fails on zero-area
       * triangles (NaN or a wrong region); compare with it on proper triangles only */
      if (kind == TRI_REGULAR || kind == TRI_OBTUSE) {
        double gen = tsr_gen_point_triangle_distance(p, v[0], v[1], v[2]);
        CHECK(fabs(dist - gen) <= tol + 1e-9 * size, "kind %d: distance %.17g, generator's %.17g", kind, dist, gen);
      }
      if (q == 0 && trial % 10 < TRI_KINDS) {
        const int N = 300;
        double s = sampled_distance(p, v, N);
        /* the sampled set is a subset of the triangle: never closer; a grid of spacing lmax/N
         * comes within lmax/N of the closest point */
        double tol_s = tol + 1e-15 * mag; /* a sample point (1-u-w) a + u b + w c carries ~3 ulp of |corner| */
        CHECK(dist <= s + tol_s, "kind %d: distance %.17g above a sampled point's %.17g", kind, dist, s);
        CHECK(s <= dist + 1.01 * lmax / N + tol_s, "kind %d: distance %.17g, sampling %.17g", kind, dist, s);
      }
      CHECK(fabs(dist3(p, got) - dist) <= 1e-13 * (size + spread), "closest point and distance disagree");
    }
  }
  CHECK(counts[0] > 300 && counts[1] > 300 && counts[2] > 300, "region coverage %d %d %d", counts[0], counts[1], counts[2]);
}

/* ---- meshes ------------------------------------------------------------------------------- */
typedef struct {
  double *pos;
  size_t nv;
  uint32_t *tri;
  size_t nt;
} soup;

static void soup_free(soup *s) { free(s->pos), free(s->tri), memset(s, 0, sizeof *s); }

static void soup_from_mesh(const tsr_gen_mesh *m, soup *s) {
  s->nv = m->n_vertices, s->nt = m->n_triangles;
  s->pos = malloc(3 * s->nv * sizeof(double));
  s->tri = malloc(3 * s->nt * sizeof(uint32_t));
  memcpy(s->pos, m->positions, 3 * s->nv * sizeof(double));
  memcpy(s->tri, m->triangles, 3 * s->nt * sizeof(uint32_t));
}

/* Random small triangles in a box, vertices partly shared, ~10 % degenerate (repeated index,
 * collinear corner, single point), a few long ones. */
static void random_soup(tsr_rng *r, size_t nt, double scale, soup *s) {
  s->nt = nt, s->nv = 3 * nt;
  s->pos = malloc(3 * s->nv * sizeof(double));
  s->tri = malloc(3 * nt * sizeof(uint32_t));
  double size = scale / cbrt((double)nt) * 2;
  for (size_t t = 0; t < nt; ++t) {
    double c[3], big = tsr_rng_uniform(r) < 0.02 ? 20 : 1;
    for (int d = 0; d < 3; ++d) c[d] = scale * tsr_rng_range(r, -1, 1);
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) s->pos[9 * t + 3 * k + d] = c[d] + big * size * tsr_rng_range(r, -1, 1);
    for (int k = 0; k < 3; ++k) s->tri[3 * t + k] = (uint32_t)(3 * t + k);
    double u = tsr_rng_uniform(r);
    if (u < 0.03) s->tri[3 * t + 1] = s->tri[3 * t];
    else if (u < 0.06) s->tri[3 * t + 1] = s->tri[3 * t + 2] = s->tri[3 * t];
    else if (u < 0.10) {
      double l = tsr_rng_range(r, -0.5, 1.5);
      for (int d = 0; d < 3; ++d) s->pos[9 * t + 6 + d] = s->pos[9 * t + d] + l * (s->pos[9 * t + 3 + d] - s->pos[9 * t + d]);
    } else if (u < 0.3 && t > 0) s->tri[3 * t] = s->tri[3 * (tsr_rng_next(r) % t) + (tsr_rng_next(r) % 3)]; /* shared */
  }
}

/* Triangles at geometrically growing positions: a SAH split peels one triangle off per level,
 * so without the depth guard the tree would be as deep as the input is long. */
static void geometric_soup(size_t nt, soup *s) {
  s->nt = nt, s->nv = 3 * nt;
  s->pos = malloc(3 * s->nv * sizeof(double));
  s->tri = malloc(3 * nt * sizeof(uint32_t));
  for (size_t t = 0; t < nt; ++t) {
    double x = pow(1.25, (double)t), w = 0.1 * x;
    double c[9] = {x, 0, 0, x + w, w, 0, x, 0, w};
    memcpy(s->pos + 9 * t, c, sizeof c);
    for (int k = 0; k < 3; ++k) s->tri[3 * t + k] = (uint32_t)(3 * t + k);
  }
}

static double brute_force(const soup *s, const uint32_t *ids, size_t n_ids, const double origin[3], const double q[3],
                          int independent) {
  double best = INFINITY;
  for (size_t i = 0; i < n_ids; ++i) {
    size_t t = ids ? ids[i] : i;
    double v[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) v[k][d] = s->pos[3 * (size_t)s->tri[3 * t + k] + d] - origin[d];
    double d = independent ? tsr_gen_point_triangle_distance(q, v[0], v[1], v[2])
                           : tsr_point_triangle_distance(q, v[0], v[1], v[2], NULL);
    if (d < best) best = d;
  }
  return best;
}

static int box_contains(const double *outer, const double *inner) {
  for (int d = 0; d < 3; ++d)
    if (inner[d] < outer[d] || inner[3 + d] > outer[3 + d]) return 0;
  return 1;
}

static void check_bvh(const tsr_bvh *b, const soup *s, const uint32_t *ids, size_t n_ids, const char *what) {
  CHECK(b->n_triangles == n_ids, "%s: %zu triangles, expected %zu", what, b->n_triangles, n_ids);
  CHECK(b->depth >= 1 && b->depth <= TSR_BVH_MAX_DEPTH, "%s: depth %d", what, b->depth);
  unsigned char *seen = calloc(b->n_triangles + 1, 1);
  int *depth = calloc(b->n_nodes + 1, sizeof(int));
  depth[0] = 1;
  int maxdepth = 0;
  size_t bad = 0;
  for (size_t k = 0; k < b->n_nodes; ++k) {
    const double *bd = b->bounds + 6 * k;
    uint32_t a = b->info[2 * k], cnt = b->info[2 * k + 1];
    if (depth[k] > maxdepth) maxdepth = depth[k];
    if (cnt == 0) {
      if (!(a > k && a + 1 < b->n_nodes)) {
        bad++;
        continue;
      }
      depth[a] = depth[a + 1] = depth[k] + 1;
      if (!box_contains(bd, b->bounds + 6 * (size_t)a) || !box_contains(bd, b->bounds + 6 * (size_t)a + 6)) bad++;
    } else {
      if (cnt > (uint32_t)b->max_leaf || (size_t)a + cnt > b->n_triangles) {
        bad++;
        continue;
      }
      double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
      for (uint32_t i = a; i < a + cnt; ++i) {
        seen[i]++;
        for (int c = 0; c < 3; ++c)
          for (int d = 0; d < 3; ++d) {
            double x = b->corners[9 * (size_t)i + 3 * c + d];
            lo[d] = fmin(lo[d], x), hi[d] = fmax(hi[d], x);
          }
      }
      for (int d = 0; d < 3; ++d)
        if (lo[d] != bd[d] || hi[d] != bd[3 + d]) bad++; /* tight */
    }
  }
  CHECK(bad == 0, "%s: %zu malformed nodes", what, bad);
  CHECK(maxdepth == b->depth, "%s: depth %d recorded, %d found", what, b->depth, maxdepth);
  size_t missing = 0;
  for (size_t i = 0; i < b->n_triangles; ++i) missing += seen[i] != 1;
  CHECK(missing == 0, "%s: %zu leaf-order triangles not in exactly one leaf", what, missing);
  /* corners are the soup's (minus origin) of the recorded id; ids are a permutation of the input */
  size_t wrong = 0;
  for (size_t i = 0; i < b->n_triangles; ++i) {
    uint32_t t = b->triangle_ids[i];
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d)
        wrong += b->corners[9 * i + 3 * c + d] != s->pos[3 * (size_t)s->tri[3 * (size_t)t + c] + d] - b->origin[d];
  }
  CHECK(wrong == 0, "%s: %zu corner coordinates differ from the soup", what, wrong);
  /* points: distinct vertex indices of the included triangles, ascending */
  unsigned char *used = calloc(s->nv + 1, 1);
  for (size_t i = 0; i < n_ids; ++i)
    for (int c = 0; c < 3; ++c) used[s->tri[3 * (size_t)(ids ? ids[i] : i) + c]] = 1;
  size_t n_used = 0;
  for (size_t v = 0; v < s->nv; ++v) n_used += used[v];
  CHECK(b->n_points == n_used, "%s: %zu points, %zu distinct vertices", what, b->n_points, n_used);
  size_t order = 0;
  for (size_t i = 0; i < b->n_points; ++i) {
    uint32_t v = b->point_vertex[i];
    order += (i && v <= b->point_vertex[i - 1]) || v >= s->nv || !used[v];
    for (int d = 0; d < 3 && v < s->nv; ++d) order += b->points[3 * i + d] != s->pos[3 * (size_t)v + d] - b->origin[d];
  }
  CHECK(order == 0, "%s: %zu point entries wrong", what, order);
  free(seen), free(depth), free(used);
}

static void random_transform(tsr_rng *r, double scale, double T[12]) {
  double R[9];
  tsr_rng_rotation(r, R);
  if (tsr_rng_uniform(r) < 0.4)
    for (int k = 0; k < 3; ++k) R[k] = -R[k]; /* mirror */
  memcpy(T, R, sizeof R);
  for (int d = 0; d < 3; ++d) T[9 + d] = tsr_rng_uniform(r) < 0.3 ? 0 : 0.3 * scale * tsr_rng_normal(r);
}

static const double kIdentity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};

/* ---- 2. reference vs brute force ---------------------------------------------------------- */
static void test_reference(tsr_rng *rng) {
  tsr_error e;
  for (int trial = 0; trial < 24; ++trial) {
    soup s = {0};
    double scale = pow(10.0, tsr_rng_range(rng, -2, 3));
    int kind = trial % 4;
    if (kind == 0) {
      tsr_gen_mesh m;
      CHECK(tsr_gen_blob(tsr_rng_next(rng), 1 + trial % 3, &m, NULL, NULL) == TSR_GEN_OK, "blob");
      tsr_gen_scale(&m, scale);
      soup_from_mesh(&m, &s);
      tsr_gen_mesh_free(&m);
    } else if (kind == 3) {
      geometric_soup(150 + tsr_rng_next(rng) % 200, &s);
      scale = s.pos[3 * s.nv - 3];
    } else {
      random_soup(rng, 1 + tsr_rng_next(rng) % (kind == 1 ? 20 : 2500), scale, &s);
    }
    /* a random subset of the triangles (or all), in a random order with a repeat */
    size_t n_ids = s.nt;
    uint32_t *ids = NULL;
    if (trial % 2) {
      n_ids = 1 + tsr_rng_next(rng) % s.nt;
      ids = malloc((n_ids + 1) * sizeof(uint32_t));
      for (size_t i = 0; i < n_ids; ++i) ids[i] = (uint32_t)(tsr_rng_next(rng) % s.nt);
    }
    double origin[3] = {0, 0, 0};
    if (trial % 3 == 1)
      for (int d = 0; d < 3; ++d) origin[d] = scale * tsr_rng_range(rng, -1, 1);
    tsr_bvh_options o = {.max_leaf = (int)(1 + tsr_rng_next(rng) % 8), .bins = (int)(2 + tsr_rng_next(rng) % 30)};
    tsr_bvh b;
    CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, ids, n_ids, origin, trial % 5 ? &o : NULL, &b, &e) == TSR_OK,
          "build: %s", e.message);
    check_bvh(&b, &s, ids, n_ids, kind == 3 ? "geometric" : "random");
    size_t np = 1 + tsr_rng_next(rng) % 300;
    double *pts = malloc(3 * np * sizeof(double)), *out = malloc(2 * np * sizeof(double));
    for (size_t i = 0; i < np; ++i) {
      double u = tsr_rng_uniform(rng);
      if (u < 0.4 && b.n_points) { /* near a vertex */
        memcpy(pts + 3 * i, b.points + 3 * (tsr_rng_next(rng) % b.n_points), 3 * sizeof(double));
        double z = u < 0.1 ? 0 : scale * pow(10.0, tsr_rng_range(rng, -8, -1));
        for (int d = 0; d < 3; ++d) pts[3 * i + d] += z * tsr_rng_normal(rng);
      } else {
        for (int d = 0; d < 3; ++d)
          pts[3 * i + d] = b.lo[d] + (b.hi[d] - b.lo[d]) * tsr_rng_range(rng, -0.5, 1.5);
      }
    }
    double T[24];
    memcpy(T, kIdentity, sizeof kIdentity);
    random_transform(rng, scale, T + 12);
    tsr_point_distance_reference(&b, pts, np, T, 2, 1 + trial % 2, out);
    double size = b.diagonal + norm(origin) * 1e-3;
    size_t bad = 0;
    for (size_t j = 0; j < 2; ++j)
      for (size_t i = 0; i < np; ++i) {
        double q[3];
        const double *M = T + 12 * j, *p = pts + 3 * i;
        for (int d = 0; d < 3; ++d) q[d] = M[3 * d] * p[0] + M[3 * d + 1] * p[1] + M[3 * d + 2] * p[2] + M[9 + d];
        double mine = brute_force(&s, ids, n_ids, origin, q, 0), gen = brute_force(&s, ids, n_ids, origin, q, 1);
        double got = out[j * np + i];
        if (!tsr_close(got, mine, 1e-13 * size, 1e-13) && bad++ < 5)
          CHECK(0, "trial %d pair (%zu,%zu): BVH %.17g, brute force %.17g", trial, i, j, got, mine);
        /* the generator's routine is an independent check (on meshes without degenerate
         * triangles: it is not made for them) */
        if ((kind == 0 || kind == 3) && !tsr_close(got, gen, 1e-9 * size, 1e-9) && bad++ < 5)
          CHECK(0, "trial %d pair (%zu,%zu): BVH %.17g, generator's brute force %.17g", trial, i, j, got, gen);
      }
    /* max over points through the device API (C path) equals the max of the matrix */
    double mx[2];
    CHECK(tsr_max_distance(NULL, &b, pts, np, T, 2, mx, &e) == TSR_OK, "max: %s", e.message);
    for (size_t j = 0; j < 2; ++j) {
      double m = 0;
      for (size_t i = 0; i < np; ++i) m = fmax(m, out[j * np + i]);
      CHECK(mx[j] == m, "trial %d: max %.17g, max of distances %.17g", trial, mx[j], m);
    }
    tsr_bvh_free(&b);
    free(ids), free(pts), free(out);
    soup_free(&s);
  }
}

/* ---- 3. early exit ------------------------------------------------------------------------ */
static void test_early_exit(tsr_rng *rng) {
  tsr_error e;
  for (int trial = 0; trial < 8; ++trial) {
    tsr_gen_mesh m;
    CHECK(tsr_gen_blob(tsr_rng_next(rng), 2, &m, NULL, NULL) == TSR_GEN_OK, "blob");
    soup s;
    soup_from_mesh(&m, &s);
    tsr_gen_mesh_free(&m);
    if (trial % 2) { /* make some triangles degenerate */
      for (size_t t = 0; t < s.nt; t += 7) s.tri[3 * t + 1] = s.tri[3 * t];
    }
    tsr_bvh b;
    CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, NULL, NULL, &b, &e) == TSR_OK, "build: %s", e.message);
    size_t np = 400;
    double *pts = malloc(3 * np * sizeof(double)), *d = malloc(np * sizeof(double));
    for (size_t i = 0; i < np; ++i)
      for (int k = 0; k < 3; ++k) pts[3 * i + k] = b.lo[k] + (b.hi[k] - b.lo[k]) * tsr_rng_range(rng, -0.3, 1.3);
    memcpy(pts, b.points, 3 * sizeof(double)); /* one point exactly on the surface (eps 0) */
    tsr_point_distance_reference(&b, pts, np, kIdentity, 1, 1, d);
    size_t false_reject = 0, false_accept = 0;
    for (size_t i = 0; i < np; ++i) {
      double lo = d[i] / (1 - 1e-9) * (1 + 1e-12), hi = d[i] * (1 - 1e-9) * (1 - 1e-12);
      false_reject += !tsr_point_within(&b, pts + 3 * i, lo);
      false_reject += !tsr_point_within(&b, pts + 3 * i, lo * tsr_rng_range(rng, 1, 3));
      if (d[i] > 0) false_accept += tsr_point_within(&b, pts + 3 * i, hi) + tsr_point_within(&b, pts + 3 * i, hi * tsr_rng_uniform(rng));
    }
    CHECK(tsr_point_within(&b, pts, 0.0) == 1 && d[0] == 0, "a vertex is within 0 of its surface (d %g)", d[0]);
    CHECK(tsr_point_within(&b, pts + 3, -1.0) == 0 && tsr_point_within(&b, pts + 3, NAN) == 0, "negative/NaN eps");
    CHECK(false_reject == 0 && false_accept == 0, "trial %d: point_within false rejections %zu, false acceptances %zu",
          trial, false_reject, false_accept);
    /* transform_fits: random transforms near the identity, eps around the true maximum */
    for (int k = 0; k < 30; ++k) {
      double T[12], axis[3], R[9];
      rand_unit(rng, axis);
      tsr_gen_mat_rotation(axis, k < 5 ? 0.0 : pow(10.0, tsr_rng_range(rng, -6, -1)), R);
      if (k % 3 == 2)
        for (int c = 0; c < 3; ++c) R[c] = -R[c];
      memcpy(T, R, sizeof R);
      for (int c = 0; c < 3; ++c) T[9 + c] = k < 5 ? 0 : b.diagonal * 1e-4 * tsr_rng_normal(rng);
      size_t nq = b.n_points;
      double *dq = malloc(nq * sizeof(double));
      tsr_point_distance_reference(&b, b.points, nq, T, 1, 2, dq);
      double dmax = 0;
      for (size_t i = 0; i < nq; ++i) dmax = fmax(dmax, dq[i]);
      double mx;
      CHECK(tsr_max_distance(NULL, &b, b.points, nq, T, 1, &mx, &e) == TSR_OK && mx == dmax, "max %.17g vs %.17g", mx, dmax);
      CHECK(tsr_transform_fits(&b, b.points, nq, T, dmax / (1 - 1e-9) * (1 + 1e-12), 0) == 1,
            "transform %d: rejected with eps just above its max distance %.17g", k, dmax);
      if (dmax > 0) {
        int fit = tsr_transform_fits(&b, b.points, nq, T, dmax * (1 - 1e-9), 0);
        CHECK(fit == 0, "transform %d: accepted with eps below its max distance %.17g", k, dmax);
        /* a sample: rejection only if a sampled point is really farther than eps */
        double eps = dmax * tsr_rng_range(rng, 0.2, 1.0);
        size_t mp = 1 + tsr_rng_next(rng) % nq;
        fit = tsr_transform_fits(&b, b.points, nq, T, eps, mp);
        size_t far = 0;
        for (size_t i = 0; i < nq; ++i) far += dq[i] > eps * (1 - 1e-9);
        if (!fit) CHECK(far > 0, "transform %d: rejected but no point is farther than eps", k);
        if (mp == nq) CHECK(fit == (far == 0), "transform %d: all points sampled, fit %d, %zu far", k, fit, far);
      }
      free(dq);
    }
    tsr_bvh_free(&b);
    soup_free(&s);
    free(pts), free(d);
  }
}

/* ---- 4. d_A -------------------------------------------------------------------------------- */
static void to12(const double M[9], const double t[3], double T[12]) {
  memcpy(T, M, 9 * sizeof(double));
  for (int d = 0; d < 3; ++d) T[9 + d] = t ? t[d] : 0;
}

/* rotation angle between two orthogonal matrices of equal determinant */
static double angle_between(const double A[9], const double B[9]) {
  double tr = 0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) tr += A[3 * k + i] * B[3 * k + i];
  return acos(fmax(-1.0, fmin(1.0, (tr - 1) / 2)));
}

static void test_cube(tsr_rng *rng, int remeshed) {
  tsr_error e;
  tsr_gen_mesh m;
  tsr_gen_symmetry sym;
  CHECK(tsr_gen_cube(&m, &sym) == TSR_GEN_OK, "cube");
  if (remeshed) CHECK(tsr_gen_remesh(&m, tsr_rng_next(rng), 200) == TSR_GEN_OK, "remesh");
  double diag = tsr_gen_mesh_diagonal(&m);
  soup s;
  soup_from_mesh(&m, &s);
  tsr_bvh b;
  CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, NULL, NULL, &b, &e) == TSR_OK, "build: %s", e.message);
  double G[64][9];
  int n = tsr_gen_group_elements(&sym, G, 64);
  CHECK(n == 48, "cube group has %d elements", n);
  double A[48 * 12], d[48];
  for (int k = 0; k < n; ++k) to12(G[k], NULL, A + 12 * k);
  CHECK(tsr_symmetry_distances(NULL, &b, b.points, b.n_points, A, (size_t)n, d, &e) == TSR_OK, "d_A: %s", e.message);
  for (int k = 0; k < n; ++k) {
    CHECK(d[k] <= 1e-12 * diag, "%s cube: symmetry %d has d_A %.3g (diagonal %g)", remeshed ? "re-meshed" : "exact", k, d[k], diag);
    CHECK(tsr_symmetry_fits(&b, b.points, b.n_points, A + 12 * k, 1e-9 * diag, 0), "symmetry %d rejected by the early exit", k);
  }
  double one;
  CHECK(tsr_symmetry_distance(NULL, &b, b.points, b.n_points, A + 12 * 5, &one, &e) == TSR_OK && one == d[5], "single d_A");
  /* generic rotations: a fixed one and random ones at least 0.05 rad from every symmetry */
  for (int k = 0; k < 12; ++k) {
    double R[9], T[12];
    if (k == 0) {
      double axis[3] = {1, 2, 3};
      tsr_gen_mat_rotation(axis, 0.4, R);
    } else {
      tsr_rng_rotation(rng, R);
      if (k % 2)
        for (int c = 0; c < 9; c += 3) R[c] = -R[c];
    }
    double nearest = INFINITY;
    for (int g = 0; g < n; ++g)
      if ((tsr_gen_mat_det(G[g]) > 0) == (tsr_gen_mat_det(R) > 0)) nearest = fmin(nearest, angle_between(G[g], R));
    if (nearest < 0.05) continue;
    to12(R, NULL, T);
    double dd;
    CHECK(tsr_symmetry_distance(NULL, &b, b.points, b.n_points, T, &dd, &e) == TSR_OK, "d_A: %s", e.message);
    CHECK(dd >= 1e-3 * diag, "generic rotation %d (%.3f rad from the group): d_A %.3g < 1e-3 diagonal", k, nearest, dd);
    CHECK(!tsr_symmetry_fits(&b, b.points, b.n_points, T, 1e-4 * diag, 0), "generic rotation %d accepted", k);
  }
  /* two shapes: X = this cube, Y = a re-meshed copy turned by R and moved by t. J = (R, t) A
   * maps X onto Y for every symmetry A; a J off by a small rotation does not. */
  tsr_gen_mesh y;
  CHECK(tsr_gen_mesh_copy(&m, &y) == TSR_GEN_OK, "copy");
  CHECK(tsr_gen_remesh(&y, tsr_rng_next(rng), 150) == TSR_GEN_OK, "remesh");
  double R[9], t[3];
  tsr_rng_rotation(rng, R);
  for (int c = 0; c < 3; ++c) t[c] = 10 * tsr_rng_normal(rng);
  tsr_gen_mesh_transform(&y, R, t);
  soup sy;
  soup_from_mesh(&y, &sy);
  tsr_bvh by;
  CHECK(tsr_bvh_build(sy.pos, sy.nv, sy.tri, sy.nt, NULL, 0, t, NULL, &by, &e) == TSR_OK, "build: %s", e.message);
  double J[49 * 12], dj[49];
  for (int k = 0; k < n; ++k) {
    double RA[9];
    tsr_gen_mat_mul(R, G[k], RA);
    to12(RA, NULL, J + 12 * k); /* Y's local frame has its origin at t */
  }
  double axis[3] = {0.3, -1, 0.2}, Rs[9], RRs[9];
  tsr_gen_mat_rotation(axis, 0.01, Rs);
  tsr_gen_mat_mul(R, Rs, RRs);
  to12(RRs, NULL, J + 12 * n);
  CHECK(tsr_isometry_distances(NULL, &b, b.points, b.n_points, &by, by.points, by.n_points, J, (size_t)n + 1, dj, &e) == TSR_OK,
        "isometry distances: %s", e.message);
  for (int k = 0; k < n; ++k) CHECK(dj[k] <= 1e-12 * diag, "J A_%d: distance %.3g", k, dj[k]);
  CHECK(dj[n] >= 1e-3 * diag, "J off by 0.01 rad: distance %.3g", dj[n]);
  tsr_bvh_free(&by);
  soup_free(&sy);
  tsr_gen_mesh_free(&y);
  tsr_bvh_free(&b);
  soup_free(&s);
  tsr_gen_mesh_free(&m);
}

/* Jacobi eigenvectors of a symmetric 3x3 matrix: columns of V. */
static void jacobi3(double A[9], double V[9]) {
  tsr_gen_mat_identity(V);
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = fabs(A[1]) + fabs(A[2]) + fabs(A[5]);
    if (off <= 1e-300) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        double apq = A[3 * p + q];
        if (apq == 0) continue;
        double th = (A[3 * q + q] - A[3 * p + p]) / (2 * apq);
        double tt = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1)), c = 1 / sqrt(tt * tt + 1), sn = tt * c;
        for (int k = 0; k < 3; ++k) {
          double akp = A[3 * k + p], akq = A[3 * k + q];
          A[3 * k + p] = c * akp - sn * akq, A[3 * k + q] = sn * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          double apk = A[3 * p + k], aqk = A[3 * q + k];
          A[3 * p + k] = c * apk - sn * aqk, A[3 * q + k] = sn * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          double vkp = V[3 * k + p], vkq = V[3 * k + q];
          V[3 * k + p] = c * vkp - sn * vkq, V[3 * k + q] = sn * vkp + c * vkq;
        }
      }
  }
}

static void test_blob(tsr_rng *rng) {
  tsr_error e;
  for (int trial = 0; trial < 3; ++trial) {
    tsr_gen_mesh m;
    double asym = 0;
    CHECK(tsr_gen_blob(tsr_rng_next(rng), 2 + trial, &m, NULL, &asym) == TSR_GEN_OK, "blob");
    CHECK(asym >= TSR_GEN_BLOB_MIN_ASYMMETRY, "blob asymmetry %g", asym);
    double diag = tsr_gen_mesh_diagonal(&m);
    soup s;
    soup_from_mesh(&m, &s);
    tsr_bvh b;
    CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, NULL, NULL, &b, &e) == TSR_OK, "build: %s", e.message);
    /* principal axes: second moments of the surface about the centroid (the origin) */
    double S[9] = {0}, V[9];
    for (size_t t = 0; t < m.n_triangles; ++t) {
      const double *v[3];
      for (int i = 0; i < 3; ++i) v[i] = m.positions + 3 * (size_t)m.triangles[3 * t + i];
      double u[3], w[3], n[3], sm[3];
      sub(v[1], v[0], u), sub(v[2], v[0], w), cross(u, w, n);
      for (int k = 0; k < 3; ++k) sm[k] = v[0][k] + v[1][k] + v[2][k];
      double area = 0.5 * norm(n);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) S[3 * i + j] += area / 12 * (v[0][i] * v[0][j] + v[1][i] * v[1][j] + v[2][i] * v[2][j] + sm[i] * sm[j]);
    }
    jacobi3(S, V);
    double A[7 * 12], d[7];
    for (int signs = 0; signs < 7; ++signs) {
      double D[9] = {0}, g[9], VT[9];
      for (int k = 0; k < 3; ++k) D[4 * k] = (signs >> k) & 1 ? 1.0 : -1.0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) VT[3 * i + j] = V[3 * j + i];
      tsr_gen_mat_mul(V, D, g);
      tsr_gen_mat_mul(g, VT, g);
      to12(g, NULL, A + 12 * signs);
    }
    CHECK(tsr_symmetry_distances(NULL, &b, b.points, b.n_points, A, 7, d, &e) == TSR_OK, "d_A: %s", e.message);
    for (int k = 0; k < 7; ++k) {
      int mirror = k == 3 || k == 5 || k == 6; /* one axis flipped */
      CHECK(d[k] >= TSR_GEN_BLOB_MIN_ASYMMETRY * diag * 0.99 && d[k] >= asym * diag * 0.99,
            "blob %d: %s %d has d_A %.4g < %.4g (asymmetry %.4g)", trial, mirror ? "mirror" : "element", k, d[k],
            TSR_GEN_BLOB_MIN_ASYMMETRY * diag, asym);
    }
    tsr_bvh_free(&b);
    soup_free(&s);
    tsr_gen_mesh_free(&m);
  }
}

/* ---- 5. determinism and errors -------------------------------------------------------------- */
static int same_bvh(const tsr_bvh *a, const tsr_bvh *b) {
  return a->n_nodes == b->n_nodes && a->n_triangles == b->n_triangles && a->n_points == b->n_points &&
         a->depth == b->depth && !memcmp(a->bounds, b->bounds, 6 * a->n_nodes * sizeof(double)) &&
         !memcmp(a->info, b->info, 2 * a->n_nodes * sizeof(uint32_t)) &&
         !memcmp(a->corners, b->corners, 9 * a->n_triangles * sizeof(double)) &&
         !memcmp(a->triangle_ids, b->triangle_ids, a->n_triangles * sizeof(uint32_t)) &&
         !memcmp(a->points, b->points, 3 * a->n_points * sizeof(double)) &&
         !memcmp(a->point_vertex, b->point_vertex, a->n_points * sizeof(uint32_t));
}

static void test_determinism(tsr_rng *rng) {
  tsr_error e;
  soup s;
  random_soup(rng, 20000, 3.0, &s);
  tsr_bvh a, b;
  CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, NULL, NULL, &a, &e) == TSR_OK, "build: %s", e.message);
  CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, NULL, NULL, &b, &e) == TSR_OK, "build: %s", e.message);
  CHECK(same_bvh(&a, &b), "two builds of the same input differ");
  check_bvh(&a, &s, NULL, s.nt, "20000 random");
  size_t np = 3000;
  double T[3 * 12];
  for (int k = 0; k < 3; ++k) random_transform(rng, 3.0, T + 12 * k);
  double *r1 = malloc(3 * np * sizeof(double)), *r2 = malloc(3 * np * sizeof(double)), *r3 = malloc(3 * np * sizeof(double));
  tsr_point_distance_reference(&a, a.points, np, T, 3, 1, r1);
  tsr_point_distance_reference(&b, b.points, np, T, 3, 2, r2);
  tsr_device *cpu;
  tsr_device_options o = {.kind = TSR_DEVICE_CPU, .threads = 2};
  CHECK(tsr_device_open(&o, &cpu, &e) == TSR_OK, "cpu device: %s", e.message);
  CHECK(tsr_point_distance(cpu, &a, a.points, np, T, 3, r3, &e) == TSR_OK, "distance: %s", e.message);
  CHECK(!memcmp(r1, r2, 3 * np * sizeof(double)) && !memcmp(r1, r3, 3 * np * sizeof(double)),
        "results differ between runs / thread counts");
  double m1[3], m2[3], d1[3], d2[3];
  CHECK(tsr_max_distance(cpu, &a, a.points, np, T, 3, m1, &e) == TSR_OK, "max: %s", e.message);
  CHECK(tsr_max_distance(NULL, &a, a.points, np, T, 3, m2, &e) == TSR_OK, "max: %s", e.message);
  CHECK(!memcmp(m1, m2, sizeof m1), "max differs between 1 and 2 threads");
  CHECK(tsr_symmetry_distances(cpu, &a, a.points, np, T, 3, d1, &e) == TSR_OK, "d_A: %s", e.message);
  CHECK(tsr_symmetry_distances(cpu, &a, a.points, np, T, 3, d2, &e) == TSR_OK, "d_A: %s", e.message);
  CHECK(!memcmp(d1, d2, sizeof d1), "d_A differs between calls");
  tsr_device_close(cpu);
  free(r1), free(r2), free(r3);
  tsr_bvh_free(&a), tsr_bvh_free(&b);
  soup_free(&s);
}

static void test_errors(void) {
  tsr_error e;
  tsr_bvh b;
  double pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, NAN, 0, 0};
  uint32_t tri[6] = {0, 1, 2, 0, 1, 3}, ids[2] = {0, 7};
  CHECK(tsr_bvh_build(pos, 4, tri, 2, ids, 0, NULL, NULL, &b, &e) == TSR_ERR_EMPTY, "no ids: %s", e.message);
  CHECK(tsr_bvh_build(pos, 4, tri, 2, ids, 2, NULL, NULL, &b, &e) == TSR_ERR_RANGE, "bad id: %s", e.message);
  CHECK(tsr_bvh_build(pos, 3, tri, 2, NULL, 0, NULL, NULL, &b, &e) == TSR_ERR_RANGE, "bad vertex: %s", e.message);
  CHECK(tsr_bvh_build(pos, 4, tri, 2, NULL, 0, NULL, NULL, &b, &e) == TSR_ERR_NONFINITE, "NaN vertex: %s", e.message);
  tsr_bvh_options bad = {.max_leaf = 99};
  CHECK(tsr_bvh_build(pos, 4, tri, 1, NULL, 0, NULL, &bad, &b, &e) == TSR_ERR_ARGUMENT, "bad options: %s", e.message);
  double org[3] = {INFINITY, 0, 0};
  CHECK(tsr_bvh_build(pos, 4, tri, 1, NULL, 0, org, NULL, &b, &e) == TSR_ERR_NONFINITE, "bad origin: %s", e.message);
  CHECK(b.n_nodes == 0 && b.bounds == NULL, "failed build leaves the struct zeroed");
  tsr_bvh_free(&b);
  tsr_bvh_free(NULL);
  CHECK(tsr_bvh_build(pos, 4, tri, 1, NULL, 0, NULL, NULL, &b, &e) == TSR_OK, "one triangle: %s", e.message);
  CHECK(b.n_nodes == 1 && b.n_points == 3 && b.depth == 1, "one triangle: %zu nodes %zu points", b.n_nodes, b.n_points);
  double q[3] = {0.25, 0.25, 2}, out = -1, T[12], Tn[12];
  CHECK(tsr_point_distance(NULL, &b, q, 1, kIdentity, 1, &out, &e) == TSR_OK && fabs(out - 2) < 1e-15, "distance %g", out);
  double qn[3] = {0, NAN, 0};
  CHECK(tsr_point_distance(NULL, &b, qn, 1, kIdentity, 1, &out, &e) == TSR_ERR_NONFINITE, "NaN point: %s", e.message);
  memcpy(T, kIdentity, sizeof T);
  T[0] = 2; /* not orthogonal */
  CHECK(tsr_symmetry_distance(NULL, &b, b.points, b.n_points, T, &out, &e) == TSR_ERR_ARGUMENT, "scaling: %s", e.message);
  CHECK(tsr_isometry_inverse(T, Tn) == -1 && !tsr_symmetry_fits(&b, b.points, 3, T, 1, 0), "non-orthogonal inverse");
  CHECK(tsr_point_distance(NULL, NULL, q, 1, kIdentity, 1, &out, &e) == TSR_ERR_ARGUMENT, "no BVH: %s", e.message);
  double mx = -1;
  CHECK(tsr_max_distance(NULL, &b, NULL, 0, kIdentity, 1, &mx, &e) == TSR_OK && mx == 0, "no points: max %g", mx);
  CHECK(tsr_transform_fits(&b, NULL, 0, kIdentity, 0, 0) == 1, "no points fit");
  tsr_bvh_free(&b);
}

/* The probe grid of a BVH (tessera/distance.h): every listed triangle's bounding box meets its
 * cell, every triangle is listed in the cell of each of its
 * points (checked at random points of random triangles), lists are larger-first, and maxima
 * through the grid's early exits equal the maxima of the full distance matrix for transforms
 * close to symmetries (where nearly every query ends in its cell) and far from them. */
static void test_grid(tsr_rng *rng) {
  tsr_error e;
  for (int trial = 0; trial < 6; ++trial) {
    tsr_gen_mesh m;
    tsr_gen_symmetry sym;
    if (trial % 2 == 0) {
      CHECK(tsr_gen_cube(&m, &sym) == TSR_GEN_OK, "cube");
      CHECK(tsr_gen_remesh(&m, tsr_rng_next(rng), 300 + tsr_rng_next(rng) % 2000) == TSR_GEN_OK, "remesh");
    } else {
      CHECK(tsr_gen_blob(tsr_rng_next(rng), 3, &m, NULL, NULL) == TSR_GEN_OK, "blob");
    }
    soup s;
    soup_from_mesh(&m, &s);
    tsr_gen_mesh_free(&m);
    tsr_bvh b;
    double origin[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
    CHECK(tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, origin, NULL, &b, &e) == TSR_OK, "build: %s", e.message);
    CHECK(b.n_triangles >= 256 && b.grid_cap > 0 && b.grid_slots && b.grid_tris, "trial %d: %zu triangles and no grid",
          trial, b.n_triangles);
    if (!b.grid_cap) {
      tsr_bvh_free(&b), soup_free(&s);
      continue;
    }
    double h = b.grid_cell;
    size_t cells = 0, entries = 0, far = 0, unordered = 0;
    for (size_t k = 0; k < b.grid_cap; ++k) {
      uint64_t key = b.grid_slots[2 * k];
      if (key == UINT64_MAX) continue;
      ++cells;
      uint64_t range = b.grid_slots[2 * k + 1];
      uint32_t first = (uint32_t)range, count = (uint32_t)(range >> 32);
      double c[3];
      for (int d = 0; d < 3; ++d) c[d] = b.grid_lo[d] + ((double)((key >> (21 * d)) & 0x1fffff) + 0.5) * h;
      double prev = INFINITY;
      for (uint32_t i = 0; i < count; ++i) {
        const double *t = b.corners + 9 * (size_t)b.grid_tris[first + i];
        /* listed only where its bounding box meets the cell */
        for (int d = 0; d < 3; ++d)
          far += fmin(t[d], fmin(t[3 + d], t[6 + d])) > c[d] + 0.5 * h * (1 + 1e-9) ||
                 fmax(t[d], fmax(t[3 + d], t[6 + d])) < c[d] - 0.5 * h * (1 + 1e-9);
        double e1[3], e2[3], n[3];
        sub(t + 3, t, e1), sub(t + 6, t, e2), cross(e1, e2, n);
        double a = dot(n, n);
        unordered += a > prev;
        prev = a;
      }
      entries += count;
    }
    CHECK(entries == b.n_grid_entries && cells * 2 <= b.grid_cap, "trial %d: %zu entries (%zu recorded), %zu cells in %zu slots",
          trial, entries, b.n_grid_entries, cells, b.grid_cap);
    CHECK(far == 0 && unordered == 0, "trial %d: %zu listed triangles far from their cell, %zu lists out of order", trial, far,
          unordered);
    size_t missing = 0;
    for (int k = 0; k < 2000; ++k) { /* a random point of a random triangle: listed in its cell */
      uint32_t i = (uint32_t)(tsr_rng_next(rng) % b.n_triangles);
      const double *t = b.corners + 9 * (size_t)i;
      double u = tsr_rng_uniform(rng), v = tsr_rng_uniform(rng);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      double p[3];
      for (int d = 0; d < 3; ++d) p[d] = t[d] + u * (t[3 + d] - t[d]) + v * (t[6 + d] - t[d]);
      uint64_t key = 0;
      for (int d = 0; d < 3; ++d) key |= (uint64_t)floor((p[d] - b.grid_lo[d]) / h) << (21 * d);
      size_t slot = (size_t)tsr_grid_hash(key) & (b.grid_cap - 1);
      while (b.grid_slots[2 * slot] != UINT64_MAX && b.grid_slots[2 * slot] != key) slot = (slot + 1) & (b.grid_cap - 1);
      int found = 0;
      if (b.grid_slots[2 * slot] == key) {
        uint64_t range = b.grid_slots[2 * slot + 1];
        for (uint32_t j = 0; j < (uint32_t)(range >> 32); ++j) found |= b.grid_tris[(uint32_t)range + j] == i;
      }
      missing += !found;
    }
    CHECK(missing == 0, "trial %d: %zu of 2000 surface points miss their triangle in their cell", trial, missing);
    /* maxima through the early exits (grid first) against the full matrix */
    enum { NT = 8 };
    double T[NT * 12];
    for (int j = 0; j < NT; ++j) {
      double R[9], axis[3];
      rand_unit(rng, axis);
      double G[64][9];
      int ng = trial % 2 == 0 ? tsr_gen_group_elements(&sym, G, 64) : 0;
      if (j < NT / 2 && ng > 0) { /* a symmetry turned by 0 .. 1e-6 rad: distances 0 or tiny */
        double Rs[9];
        tsr_gen_mat_rotation(axis, j == 0 ? 0.0 : pow(10.0, tsr_rng_range(rng, -12, -6)), Rs);
        tsr_gen_mat_mul(Rs, G[tsr_rng_next(rng) % (uint64_t)ng], R);
      } else if (j < NT / 2) {
        tsr_gen_mat_rotation(axis, j == 0 ? 0.0 : pow(10.0, tsr_rng_range(rng, -12, -6)), R);
      } else {
        tsr_rng_rotation(rng, R);
      }
      to12(R, NULL, T + 12 * j);
    }
    size_t np = b.n_points;
    double *d = malloc(np * NT * sizeof(double)), mx[NT];
    tsr_point_distance_reference(&b, b.points, np, T, NT, 2, d);
    CHECK(tsr_max_distance(NULL, &b, b.points, np, T, NT, mx, &e) == TSR_OK, "max: %s", e.message);
    for (int j = 0; j < NT; ++j) {
      double want = 0;
      for (size_t i = 0; i < np; ++i) want = fmax(want, d[(size_t)j * np + i]);
      CHECK(mx[j] == want, "trial %d transform %d: max through the grid %.17g, of the matrix %.17g", trial, j, mx[j], want);
    }
    free(d);
    tsr_bvh_free(&b);
    soup_free(&s);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  test_closest_point(&rng);
  test_reference(&rng);
  test_early_exit(&rng);
  test_cube(&rng, 0);
  test_cube(&rng, 1);
  test_grid(&rng);
  test_blob(&rng);
  test_determinism(&rng);
  test_errors();
  return tsr_test_finish();
}
