/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The complete symmetry group of a shape (thesis §4.4; see tessera/symmetry.h for the method).
 *
 * Beyond the thesis: (1) folds above 2P, which the moment functions cannot see (they look
 * like a revolution), are found on the shape itself: a true revolution must pass d_A at
 * irrational angles, otherwise every fold up to max_fold is tried with the cheap early-exit
 * test; (2) for such high-fold axes the perpendicular elements (vertical mirrors, 2-fold axes)
 * are likewise invisible, so they are proposed from the vertices farthest from the axis, which
 * any symmetry permutes among themselves (the points of a polyhedral surface farthest from a
 * line are vertices); (3) spherical symmetry is tested with rotations about irrational axes
 * when every moment function is constant within the tolerance. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sym_axes.h"
#include "sym_geometry.h"
#include "sym_group.h"
#include "sym_params.h"
#include "tessera/distance.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"
#include "util.h"
#include "vec3.h"

typedef struct sym_ctx {
  tsr_device *dev;
  tsr_bvh bvh;           /* origin = the shape's centroid */
  double tol;            /* absolute */
  size_t n_candidates;
  double time_verify;
  tsr_status st;         /* sticky error from the device */
  tsr_error *err;
  tsr_sym_element *el;
  size_t n_el, cap_el;
  struct verified {
    double M[9], dist;
    int ok;
  } * cache;             /* every candidate verified so far: closures retry products */
  size_t n_cache, cap_cache;
  size_t max_candidates; /* budget of candidates verified on the shape */
  double same;           /* entrywise matrix tolerance under which two elements are one */
  int exhausted;
  tsr_kdtree kd;         /* the vertices (bvh.points), built at the first refinement */
  int kd_ready;
  int inexact;           /* some element verified with d_A above the resolution (rounded input) */
  size_t n_refined;      /* refinements so far (at most MAX_REFINEMENTS) */
  int faceted;           /* a faceted round shape: verified at half the tolerance (verify_continuous) */
} sym_ctx;

static int verify(const double M[9], double *dist, void *user) {
  sym_ctx *c = user;
  if (c->st) return 0;
  /* d_A is symmetric in A and A^-1 = A^T (the same two one-sided terms, swapped), so an
   * element's inverse, met later in every group with rotations of order >= 3, costs nothing */
  double Mt[9] = {M[0], M[3], M[6], M[1], M[4], M[7], M[2], M[5], M[8]};
  for (size_t i = 0; i < c->n_cache; ++i)
    if (tsr_sym_equal(c->cache[i].M, M, 1e-9) || tsr_sym_equal(c->cache[i].M, Mt, 1e-9)) {
      *dist = c->cache[i].dist;
      return c->cache[i].ok;
    }
  double t0 = tsr_now();
  c->n_candidates++;
  double A[12] = {M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8], 0, 0, 0};
  int ok = 0;
  if (c->n_candidates > c->max_candidates) { /* pathological input: stop, report what was found */
    c->exhausted = 1;
    return 0;
  }
  if (tsr_symmetry_fits(&c->bvh, c->bvh.points, c->bvh.n_points, A, c->tol, 64) &&
      tsr_symmetry_fits(&c->bvh, c->bvh.points, c->bvh.n_points, A, c->tol, 1024)) {
    double d = INFINITY;
    /* digits far below the tolerance decide nothing: resolved to a thousandth of it */
    c->st = tsr_symmetry_distance_resolved(c->dev, &c->bvh, c->bvh.points, c->bvh.n_points, A, 1e-3 * c->tol, &d, c->err);
    if (!c->st && d <= c->tol) {
      ok = 1;
      *dist = d;
    }
  }
  c->time_verify += tsr_now() - t0;
  if (!c->st && !tsr_grow((void **)&c->cache, &c->cap_cache, c->n_cache + 1, sizeof *c->cache)) {
    memcpy(c->cache[c->n_cache].M, M, 9 * sizeof(double));
    c->cache[c->n_cache].dist = ok ? *dist : INFINITY;
    c->cache[c->n_cache].ok = ok;
    c->n_cache++;
  }
  return ok;
}

/* Faceted round shapes. A sample element of a continuous family (a rotation by an irrational
 * angle, or by half the step of the finest vertex ring) counts only when its d_A is within HALF
 * the tolerance. A faceted round shape (a 99-gon tube, a geodesic sphere) passes every such
 * rotation up to its facet error f (the sagitta R (1 - cos(π/n)) of an n-gon ring), while its
 * finite group verifies with d_A of the order of the input's rounding r. The rule grants the
 * exact group whenever r < ε/4 (test_group_catalogue asserts it for every catalogue solid): a vertex and its image then each move by less than
 * ε/4, so rounding alone leaves d_A < ε/2, and a deviation above ε/2 is geometry, not rounding:
 * the tolerance tells the facets apart, and the shape keeps its finite group (D99h, Ih). Only
 * f <= ε/2 makes it a revolution (D∞h) or a sphere (Kh).
 *
 * When the samples pass at ε but not at ε/2, every member of the continuous family (a half-turn
 * at any azimuth, a rotation by any angle) has d_A up to f, within ε: at ε the search would keep
 * such near misses, and their products fill the closure with rotations by arbitrary angles
 * (thousands of elements, D198h for a 99-gon). The shape is then verified at ε/2 from here on
 * (enter_faceted): the bound that separates its exact elements (below ε/2 when r < ε/4) from
 * the family we refused (above it). Elements and cached results above ε/2 are
 * dropped. */
static void enter_faceted(sym_ctx *c) {
  if (c->faceted) return;
  c->faceted = 1;
  c->tol *= 0.5;
  for (size_t i = 0; i < c->n_cache; ++i)
    if (c->cache[i].ok && c->cache[i].dist > c->tol) c->cache[i].ok = 0, c->cache[i].dist = INFINITY;
  size_t k = c->n_el ? 1 : 0; /* the identity stays first */
  for (size_t i = 1; i < c->n_el; ++i)
    if (c->el[i].distance <= c->tol) c->el[k++] = c->el[i];
  c->n_el = k;
}

/* The samples of a continuous family, each at the tolerance: 1 when all pass within half of it
 * (the family holds), 0 otherwise; when all pass at the tolerance but not within half of it, the
 * shape is a faceted round shape (enter_faceted). */
static int verify_continuous(sym_ctx *c, const double (*M)[9], int n) {
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    double d;
    if (!verify(M[i], &d, c)) return 0;
    worst = fmax(worst, d);
  }
  if (worst <= 0.5 * c->tol) return 1;
  enter_faceted(c);
  return 0;
}

/* A candidate "nearly fits" when 64 sample vertices lie within NEAR tolerances of the surface
 * (both ways), the tolerance taken at most ROUNDING of the diagonal: the refinement corrects what
 * the rounding of a file leaves (4 significant digits and more: at most ~1e-4 of the diagonal,
 * the loosest rounding the catalogue tests), which keeps the candidates within a few times that; a wrong
 * candidate is off by a good part of the shape, and on a noisy scan at a loose tolerance nearly
 * everything would nearly fit. Refinements cost 768 nearest-vertex queries each and are capped
 * per shape; past the cap d_A alone decides. */
#define ROUNDING 1e-4
enum { NEAR = 4, MAX_REFINEMENTS = 1024 };

/* M refined on the vertices (tsr_refine_isometry, matches within NEAR tolerances); 0 when no
 * refinement is possible, the cap is reached or it changes nothing. */
static int refine(sym_ctx *c, const double M[9], double R[9]) {
  if (!c->kd_ready) {
    if (tsr_kdtree_build(&c->kd, c->bvh.points, c->bvh.n_points)) {
      c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for the symmetry refinement");
      return 0;
    }
    c->kd_ready = 1;
  }
  if (c->n_refined >= MAX_REFINEMENTS) return 0;
  c->n_refined++;
  return tsr_refine_isometry(&c->kd, M, NEAR * c->tol, 256, fmax(1e-8, c->same / (2 * M_PI)), R) &&
         !tsr_sym_equal(R, M, 1e-15);
}

/* verify(M), with the element refined on the vertices where the input's rounding calls for it:
 * when M fails but nearly fits (see NEAR:
 * an axis or a normal slightly off, as rounding leaves the moments' candidates), the refined
 * element is verified in its place; when M passes with a d_A above the resolution of the
 * verification (a thousandth of the tolerance: the input is not exact), the refined element
 * replaces it when it verifies too, even with a slightly larger d_A (a max, where the
 * refinement minimises a sum of squares): it is the element the vertex correspondence defines,
 * with its angle an exact fraction of a turn, so products of measured elements do not drift away
 * from the shape's own elements over the long words of the closure (a 32-gon prism at 1e-4 gave
 * rotations by π + 2e-4, fold 13959). Once one element has shown that the input is not exact,
 * every candidate that nearly fits is refined first and the refined element verified (then M
 * itself if that fails): one d_A per element instead of two. On success M holds the element
 * that verified. The shape decides either way: only d_A within the tolerance accepts. */
static int verify_refined(sym_ctx *c, double M[9], double *dist) {
  double R[9], d2, A[12] = {M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8], 0, 0, 0};
  double near = NEAR * fmin(c->tol, ROUNDING * c->bvh.diagonal);
  if (c->inexact) { /* refine first: one d_A instead of two for every element of a rounded shape */
    if (tsr_symmetry_fits(&c->bvh, c->bvh.points, c->bvh.n_points, A, near, 64) && refine(c, M, R) && verify(R, dist, c)) {
      memcpy(M, R, sizeof R);
      return 1;
    }
    return verify(M, dist, c);
  }
  if (verify(M, dist, c)) {
    if (*dist > 1e-3 * c->tol && !c->st && !c->exhausted) {
      c->inexact = 1;
      if (refine(c, M, R) && verify(R, &d2, c)) {
        memcpy(M, R, sizeof R);
        *dist = d2;
      }
    }
    return 1;
  }
  if (c->st || c->exhausted) return 0;
  if (!tsr_symmetry_fits(&c->bvh, c->bvh.points, c->bvh.n_points, A, near, 64)) return 0;
  if (!refine(c, M, R) || !verify(R, dist, c)) return 0;
  memcpy(M, R, sizeof R);
  return 1;
}

/* A product of group elements, verified: the refined element only when it stays within `same`
 * of the product (else M itself): the listed group must hold the product of any two of its
 * elements within the closure tolerance, and a refinement may move an element by a few ε. */
static int verify_product_cb(double M[9], double *dist, void *user) {
  sym_ctx *c = user;
  double R[9];
  memcpy(R, M, sizeof R);
  if (verify_refined(c, R, dist) && tsr_sym_equal(R, M, c->same)) {
    memcpy(M, R, sizeof R);
    return 1;
  }
  if (c->st || c->exhausted) return 0;
  return verify(M, dist, c);
}

/* Appends a verified element unless an equal one is listed. Returns its index. */
static long add_element(sym_ctx *c, const double M[9], double dist) {
  for (size_t i = 0; i < c->n_el; ++i)
    if (tsr_sym_equal(c->el[i].matrix, M, c->same)) {
      if (i > 0 && dist < c->el[i].distance) { /* the same element, better placed: keep this one */
        tsr_sym_classify_tol(M, fmax(1e-8, c->same / (2 * M_PI)), &c->el[i]);
        c->el[i].distance = dist;
      }
      return (long)i;
    }
  if (tsr_grow((void **)&c->el, &c->cap_el, c->n_el + 1, sizeof *c->el)) {
    c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for symmetry elements");
    return -1;
  }
  tsr_sym_classify_tol(M, fmax(1e-8, c->same / (2 * M_PI)), &c->el[c->n_el]);
  c->el[c->n_el].distance = dist;
  return (long)c->n_el++;
}

/* Candidate axes from classes of equivalent points (tsr_shell_directions): the vertices by their
 * distance from the centre and their valence, the triangle centres by distance and perimeter.
 * At most 8 classes of each and 3 directions per class. Returns the number written to out. */
enum { GEOMETRIC_AXES = 48 };
static int geometric_axes(sym_ctx *c, const tsr_soup *soup, const uint32_t *triangles, size_t n, double *out, int cap) {
  const tsr_bvh *b = &c->bvh;
  double *keys = tsr_alloc_array(b->n_points > b->n_triangles ? b->n_points : b->n_triangles, sizeof(double));
  double *centres = tsr_alloc_array(3 * b->n_triangles, sizeof(double));
  if (!keys || !centres) {
    free(keys), free(centres);
    c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for candidate axes");
    return 0;
  }
  /* valence: point_vertex is ascending, so each corner's point is found by bisection */
  memset(keys, 0, b->n_points * sizeof(double));
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t v = soup->triangles[3 * (size_t)triangles[t] + k];
      size_t lo = 0, hi = b->n_points;
      while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (b->point_vertex[mid] < v) lo = mid + 1;
        else hi = mid;
      }
      if (lo < b->n_points && b->point_vertex[lo] == v) keys[lo] += 1;
    }
  int nv = tsr_shell_directions(b->points, keys, b->n_points, 2 * c->tol, 0.5, 8, 3, out, cap);
  for (size_t t = 0; t < b->n_triangles; ++t) {
    const double *v = b->corners + 9 * t;
    double per = 0;
    for (int e = 0; e < 3; ++e) {
      const double *p = v + 3 * e, *q = v + 3 * ((e + 1) % 3);
      per += sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
    }
    keys[t] = per;
    for (int k = 0; k < 3; ++k) centres[3 * t + k] = (v[k] + v[3 + k] + v[6 + k]) / 3;
  }
  int nt = nv < 0 ? -1 : tsr_shell_directions(centres, keys, b->n_triangles, 2 * c->tol, 6 * c->tol, 8, 3, out + 3 * nv, cap - nv);
  free(keys), free(centres);
  if (nv < 0 || nt < 0) {
    c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for candidate axes");
    return 0;
  }
  return nv + nt;
}

static int try_element(sym_ctx *c, const double M_in[9]) {
  for (size_t i = 0; i < c->n_el; ++i)
    if (tsr_sym_equal(c->el[i].matrix, M_in, c->same)) return 1;
  double d, M[9];
  memcpy(M, M_in, sizeof M);
  if (!verify_refined(c, M, &d)) return 0;
  return add_element(c, M, d) >= 0;
}


/* The squared distance of the vertex farthest from the axis through the centre along unit a
 * (the lowest index among ties, up to 1e-12 relative), and that vertex in *best; -1 without
 * vertices. */
static double farthest_from_axis(const sym_ctx *c, const double a[3], size_t *best) {
  double rbest = -1;
  for (size_t i = 0; i < c->bvh.n_points; ++i) {
    const double *p = c->bvh.points + 3 * i;
    double h = dot3(p, a), r2 = dot3(p, p) - h * h;
    if (r2 > rbest + 1e-12 * (1 + rbest)) rbest = r2, *best = i;
  }
  return rbest;
}

/* Candidates for the elements perpendicular to a high-fold axis, from the vertices farthest
 * from the axis: a vertical mirror maps v0 to a vertex v at the same height (normal along
 * v0 - v in the plane), a 2-fold axis perpendicular to a maps v0 to one at the opposite height
 * (axis along the bisector of their projections). */
static void perpendicular_from_vertices(sym_ctx *c, const double a[3]) {
  const double *pt = c->bvh.points;
  size_t n = c->bvh.n_points, best = 0;
  double rbest = farthest_from_axis(c, a, &best);
  if (rbest <= 0) return;
  const double *v0 = pt + 3 * best;
  double h0 = dot3(v0, a), r0 = sqrt(rbest), p0[3];
  for (int k = 0; k < 3; ++k) p0[k] = v0[k] - h0 * a[k];
  /* at most 16 tries of each kind: at a loose tolerance on a dense mesh most vertices qualify */
  int have_mirror = 0, have_c2 = 0, tries_mirror = 0, tries_c2 = 0;
  for (size_t i = 0; i < n && !(have_mirror && have_c2) && (tries_mirror < 16 || tries_c2 < 16); ++i) {
    const double *v = pt + 3 * i;
    double h = dot3(v, a), pv[3];
    for (int k = 0; k < 3; ++k) pv[k] = v[k] - h * a[k];
    double r = sqrt(dot3(pv, pv));
    if (fabs(r - r0) > 2 * c->tol) continue;
    if (!have_mirror && tries_mirror < 16 && fabs(h - h0) <= 2 * c->tol && i != best) {
      double nrm[3] = {p0[0] - pv[0], p0[1] - pv[1], p0[2] - pv[2]};
      if (sqrt(dot3(nrm, nrm)) > 1e-9 * r0) {
        double M[9];
        tsr_sym_mirror(nrm, M);
        have_mirror = try_element(c, M);
        ++tries_mirror;
      }
    }
    if (!have_c2 && tries_c2 < 16 && fabs(h + h0) <= 2 * c->tol) {
      ++tries_c2;
      double bis[3] = {p0[0] + pv[0], p0[1] + pv[1], p0[2] + pv[2]};
      if (sqrt(dot3(bis, bis)) <= 1e-9 * r0) { /* opposite projections: the axis is perpendicular to both */
        bis[0] = a[1] * p0[2] - a[2] * p0[1], bis[1] = a[2] * p0[0] - a[0] * p0[2], bis[2] = a[0] * p0[1] - a[1] * p0[0];
      }
      double M[9];
      tsr_sym_rotation(bis, M_PI, M);
      have_c2 = try_element(c, M);
    }
  }
  /* a vertex on the axis's own mirror image: v0 itself may lie on a vertical mirror */
  if (!have_mirror) {
    double nrm[3] = {a[1] * p0[2] - a[2] * p0[1], a[2] * p0[0] - a[0] * p0[2], a[0] * p0[1] - a[1] * p0[0]};
    double M[9];
    tsr_sym_mirror(nrm, M);
    try_element(c, M);
  }
  if (!have_c2) {
    double M[9];
    tsr_sym_rotation(p0, M_PI, M);
    try_element(c, M);
  }
}

/* The vertex farthest from the axis (lowest index among ties) and its ring: the vertices at
 * the same distance and height within 2·tol. Any rotation about the axis that is a symmetry
 * permutes the ring, so the fold divides... and shows as the angle from v0 to a ring vertex. */
static int ring_folds(sym_ctx *c, const double a[3], int *folds, int cap) {
  const double *pt = c->bvh.points;
  size_t n = c->bvh.n_points, best = 0;
  double rbest = farthest_from_axis(c, a, &best);
  if (rbest <= 0) return 0;
  double R[9];
  tsr_frame_to_z(a, R);
  const double *v0 = pt + 3 * best;
  double h0 = dot3(v0, a), r0 = sqrt(rbest), phi0 = atan2(dot3(R + 3, v0), dot3(R, v0));
  double angle_tol = fmax(1e-9, 2 * c->tol / r0);
  int nf = 0;
  for (size_t i = 0; i < n; ++i) {
    const double *v = pt + 3 * i;
    double h = dot3(v, a), r = sqrt(fmax(0.0, dot3(v, v) - h * h));
    if (i == best || fabs(r - r0) > 2 * c->tol || fabs(h - h0) > 2 * c->tol) continue;
    double theta = fmod(atan2(dot3(R + 3, v), dot3(R, v)) - phi0 + 4 * M_PI, 2 * M_PI);
    if (theta < angle_tol) continue;
    long k = lround(2 * M_PI / theta);
    if (k < 2 || k > 1000000 || fabs(2 * M_PI / (double)k - theta) > angle_tol) continue;
    int dup = 0;
    for (int j = 0; j < nf && !dup; ++j) dup = folds[j] == k;
    if (!dup && nf < cap) folds[nf++] = (int)k;
  }
  return nf;
}

/* Elements about one candidate axis. Returns 1 when the axis is a true revolution axis.
 *
 * The fold is decided by d_A, not read from the moments: the moments' m-spectrum is exact for
 * exact input, but input rounding well inside the tolerance leaves noise in every m, and a fold
 * above 2P shows no m at all. So every fold 2..2P is tried, then the folds the ring of vertices
 * farthest from the axis allows (about the axis as refined by the first rotation that verified),
 * each with the early-exit test first. Near a surface of revolution every rotation about the axis
 * stays within the facet error of the surface, so "the first k that passes" would pick a near
 * miss (201 for a 200-gon); the fold with the smallest d_A divides the exact one, which is the
 * largest passing multiple of it (rounding spreads the d_A of the exact fold and its divisors, so
 * the smallest d_A alone may pick a divisor). */
static int axis_elements(sym_ctx *c, int P, const double a_in[3], int max_fold) {
  double a[3] = {a_in[0], a_in[1], a_in[2]};
  {
    /* a revolution must pass at angles that are no rational fraction of 2π, and at the worst
     * angle for a polygonal ring: half the step of the finest ring fold (a vertex then lands
     * mid-chord, where a facet is farthest from the round surface; a 100-gon tube at a
     * tolerance between the two passes at 1 rad and √2 rad but is no revolution) */
    double R[3][9], d;
    tsr_sym_rotation(a, 1.0, R[0]);
    tsr_sym_rotation(a, M_SQRT2, R[1]);
    if (!c->faceted && verify(R[0], &d, c) && verify(R[1], &d, c)) {
      int ring[256], nr = ring_folds(c, a, ring, 256), finest = 0;
      for (int i = 0; i < nr; ++i)
        if (ring[i] > finest) finest = ring[i];
      if (finest >= 2) tsr_sym_rotation(a, M_PI / finest, R[2]);
      if (verify_continuous(c, (const double(*)[9])R, finest >= 2 ? 3 : 2)) return 1;
    }
  }
  enum { MAX_FOLDS = 300 };
  int folds[MAX_FOLDS], nf = 0, tested[MAX_FOLDS], n_tested = 0;
  double dist[MAX_FOLDS], mats[MAX_FOLDS][9];
  int ok[MAX_FOLDS];
  for (int k = 2 * P; k >= 2; --k) folds[nf++] = k;
  for (int stage = 0; stage < 2; ++stage) {
    if (stage == 1) {
      /* the ring folds, about the axis refined by the best rotation found so far */
      int best = -1;
      for (int i = 0; i < n_tested; ++i)
        if (ok[i] && (best < 0 || dist[i] < dist[best])) best = i;
      if (best >= 0) {
        tsr_sym_element e;
        tsr_sym_classify_tol(mats[best], 1e-8, &e);
        if (e.kind == TSR_SYM_ROTATION && dot3(e.axis, a) * dot3(e.axis, a) > 0.5) {
          double sg = dot3(e.axis, a) < 0 ? -1 : 1;
          for (int k = 0; k < 3; ++k) a[k] = sg * e.axis[k];
        }
      }
      /* the 8 largest: the exact fold and its larger divisors (loose tolerances make rings
       * of near-misses) */
      int ring[256];
      nf = ring_folds(c, a, ring, 256);
      for (int i = 0; i < nf; ++i)
        for (int j = i + 1; j < nf; ++j)
          if (ring[j] > ring[i]) {
            int t = ring[i];
            ring[i] = ring[j], ring[j] = t;
          }
      if (nf > 8) nf = 8;
      for (int i = 0; i < nf; ++i) folds[i] = ring[i];
    }
    for (int i = 0; i < nf && n_tested < MAX_FOLDS && !c->st; ++i) {
      int k = folds[i], dup = 0;
      for (int j = 0; j < n_tested && !dup; ++j) dup = tested[j] == k;
      if (dup || k > max_fold) continue;
      tsr_sym_rotation(a, 2 * M_PI / k, mats[n_tested]);
      tested[n_tested] = k;
      ok[n_tested] = verify_refined(c, mats[n_tested], &dist[n_tested]);
      ++n_tested;
    }
  }
  int k_true = 1, pick = -1, k_best = 0;
  double best_d = INFINITY;
  for (int i = 0; i < n_tested; ++i)
    if (ok[i] && dist[i] < best_d) best_d = dist[i], k_best = tested[i];
  for (int i = 0; i < n_tested; ++i)
    if (ok[i] && tested[i] % k_best == 0 && tested[i] > k_true) k_true = tested[i], pick = i;
  if (pick >= 0) {
    add_element(c, mats[pick], dist[pick]);
    tsr_sym_element e;
    tsr_sym_classify_tol(mats[pick], 1e-8, &e);
    double sg = dot3(e.axis, a) < 0 ? -1 : 1;
    for (int k = 0; k < 3; ++k) a[k] = sg * e.axis[k];
    /* the elements containing the axis: vertical mirrors, 2-fold axes perpendicular to it */
    perpendicular_from_vertices(c, a);
  }
  /* the mirror normal to the axis: about the candidate itself, then about the axis of the
   * rotation found when that moved it (at a loose tolerance an ε-rotation about a nearby axis
   * can pass while the candidate is the exact mirror normal) */
  double M[9];
  tsr_sym_mirror(a_in, M);
  if (!try_element(c, M) && fabs(dot3(a, a_in)) < 1 - 1e-15) {
    tsr_sym_mirror(a, M);
    try_element(c, M);
  }
  /* rotoreflections S_2d (angle π/d) for d dividing the fold; S_2 is the inversion */
  for (int d = k_true; d >= 2; --d) {
    if (k_true % d) continue;
    tsr_sym_rotoreflection(a, M_PI / d, M);
    if (try_element(c, M)) break;
  }
  return 0;
}

/* Sign of the third moment ∫ (s·a)^3 dA (s from the centroid), exact on each triangle
 * (cubic polynomial: the degree-4 rule). 0 when it vanishes within rounding. */
static double third_moment(const tsr_bvh *b, const double a[3]) {
  static const double w[6][3] = {{0.445948490915965, 0.445948490915965, 0.223381589678011},
                                 {0.108103018168070, 0.445948490915965, 0.223381589678011},
                                 {0.445948490915965, 0.108103018168070, 0.223381589678011},
                                 {0.091576213509771, 0.091576213509771, 0.109951743655322},
                                 {0.816847572980459, 0.091576213509771, 0.109951743655322},
                                 {0.091576213509771, 0.816847572980459, 0.109951743655322}};
  double s = 0, scale = 0;
  for (size_t t = 0; t < b->n_triangles; ++t) {
    const double *v = b->corners + 9 * t;
    double e1[3] = {v[3] - v[0], v[4] - v[1], v[5] - v[2]}, e2[3] = {v[6] - v[0], v[7] - v[1], v[8] - v[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    double area = 0.5 * sqrt(dot3(n, n));
    for (int q = 0; q < 6; ++q) {
      double x = dot3(v, a) + w[q][0] * dot3(e1, a) + w[q][1] * dot3(e2, a);
      s += area * w[q][2] * x * x * x;
      scale += area * w[q][2] * fabs(x * x * x);
    }
  }
  return fabs(s) > 1e-9 * scale ? s : 0.0;
}


static void normalize3(double v[3]) {
  double n = sqrt(dot3(v, v));
  if (n > 0) v[0] /= n, v[1] /= n, v[2] /= n;
}

/* Canonical frame (rows e1, e2, e3), unique up to the shape's own group: e3 on the principal
 * axis (or the mirror normal for Cs), oriented by the third moment when that is not zero;
 * e1 along a symmetry element perpendicular to e3, else towards the strongest azimuthal
 * harmonic of the moments, else (no axis) the inertia-like directions of M^2. */
static void canonical_frame(tsr_symmetry *s, const double *coeffs, int P, const tsr_bvh *b) {
  double e3[3] = {s->principal_axis[0], s->principal_axis[1], s->principal_axis[2]};
  double e1[3] = {0, 0, 0};
  if (dot3(e3, e3) < 0.5) {
    /* no axis: eigenvectors of the quadratic form of M^2 (inertia-like, from degree 2) */
    double poly[6];
    tsr_moment_polynomial(coeffs, 1, poly);
    /* G(x) = x^T Q x with Q from the monomial coefficients x^2, xy, xz, y^2, yz, z^2 */
    double Q[9] = {poly[0], poly[1] / 2, poly[2] / 2, poly[1] / 2, poly[3], poly[4] / 2, poly[2] / 2, poly[4] / 2, poly[5]};
    double V[9], w[3];
    tsr_sym_eigen3(Q, w, V);
    int order[3] = {0, 1, 2};
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (w[order[j]] < w[order[i]]) {
          int t = order[i];
          order[i] = order[j], order[j] = t;
        }
    for (int k = 0; k < 3; ++k) e3[k] = V[3 * k + order[2]], e1[k] = V[3 * k + order[0]];
    if (s->group[0] == 'C' && s->group[1] == 's') { /* Cs: the mirror normal is e3 */
      for (size_t i = 0; i < s->n_elements; ++i)
        if (s->elements[i].kind == TSR_SYM_MIRROR) memcpy(e3, s->elements[i].axis, sizeof e3);
      double d = dot3(e1, e3);
      for (int k = 0; k < 3; ++k) e1[k] -= d * e3[k];
      if (dot3(e1, e1) < 1e-12) {
        double h[3] = {1, 0, 0};
        if (fabs(e3[0]) > 0.9) h[0] = 0, h[1] = 1;
        cross3(e3, h, e1);
      }
      normalize3(e1);
    }
  } else {
    for (size_t i = 0; i < s->n_elements && dot3(e1, e1) < 0.5; ++i) {
      const tsr_sym_element *el = &s->elements[i];
      int perp = fabs(dot3(el->axis, e3)) < 1e-6;
      if (perp && (el->kind == TSR_SYM_MIRROR || (el->kind == TSR_SYM_ROTATION && el->fold == 2)))
        memcpy(e1, el->axis, sizeof e1);
    }
    if (dot3(e1, e1) < 0.5) {
      /* strongest azimuthal harmonic m >= 1 of the moments about e3: phase gives an azimuth */
      double R[9], rot[TSR_MOMENT_MAX_P * 40 + 8];
      tsr_frame_to_z(e3, R);
      tsr_moments_rotate(P, coeffs, R, rot);
      double best = 0, phi = 0;
      for (int p = 1; p <= P; ++p)
        for (int l = 1; l <= p; ++l)
          for (int m = 1; m <= 2 * l; ++m) {
            double cm = rot[tsr_moment_index(p, l, m)], sm = rot[tsr_moment_index(p, l, -m)];
            double c00 = coeffs[tsr_moment_index(p, 0, 0)];
            double amp = sqrt(cm * cm + sm * sm) / (c00 > 0 ? c00 : 1);
            if (amp > best * (1 + 1e-9)) best = amp, phi = atan2(sm, cm) / m;
          }
      double u[3] = {R[0], R[1], R[2]}, v[3] = {R[3], R[4], R[5]};
      for (int k = 0; k < 3; ++k) e1[k] = cos(phi) * u[k] + sin(phi) * v[k];
      if (best == 0) memcpy(e1, u, sizeof e1);
    }
  }
  double m3 = third_moment(b, e3);
  if (m3 < 0) e3[0] = -e3[0], e3[1] = -e3[1], e3[2] = -e3[2];
  double m1 = third_moment(b, e1);
  if (m1 < 0) e1[0] = -e1[0], e1[1] = -e1[1], e1[2] = -e1[2];
  double e2[3];
  cross3(e3, e1, e2);
  normalize3(e2);
  cross3(e2, e3, e1);
  memcpy(s->frame, e1, sizeof e1);
  memcpy(s->frame + 3, e2, sizeof e2);
  memcpy(s->frame + 6, e3, sizeof e3);
}

void tsr_symmetry_free(tsr_symmetry *s) {
  if (!s) return;
  free(s->elements);
  memset(s, 0, sizeof *s);
}

static void add_family(sym_ctx *c, tsr_sym_kind kind, const double axis[3]) {
  if (tsr_grow((void **)&c->el, &c->cap_el, c->n_el + 1, sizeof *c->el)) {
    c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for symmetry elements");
    return;
  }
  tsr_sym_element *e = &c->el[c->n_el++];
  memset(e, 0, sizeof *e);
  e->kind = kind;
  e->matrix[0] = e->matrix[4] = e->matrix[8] = 1;
  if (axis) memcpy(e->axis, axis, 3 * sizeof(double));
}

/* 0. The shape's moment coefficients: the caller's (moments, moment_shape) or computed here
 * into own; the centroid goes to out. */
static tsr_status shape_moments(const tsr_soup *soup, const uint32_t *triangles, size_t n, const uint8_t *degenerate,
                                const tsr_moments *moments, size_t moment_shape, int order, tsr_device *device,
                                tsr_moments *own, const double **coeffs, int *P, tsr_symmetry *out, tsr_error *err) {
  tsr_status st = TSR_OK;
  if (moments) {
    *coeffs = moments->coeffs + moment_shape * moments->n_coeffs;
    *P = moments->P < order / 2 ? moments->P : order / 2;
    memcpy(out->centroid, moments->centroid + 3 * moment_shape, sizeof out->centroid);
    if (!(moments->area[moment_shape] > 0)) st = tsr_error_set(err, TSR_ERR_EMPTY, "symmetry: the shape has no area");
  } else {
    size_t offsets[2] = {0, n};
    tsr_moments_options mo = {.max_order = order};
    st = tsr_moments_compute(soup, 1, offsets, triangles, degenerate, &mo, device, own, err);
    if (!st && !(own->area[0] > 0)) st = tsr_error_set(err, TSR_ERR_EMPTY, "symmetry: the shape has no area");
    *coeffs = own->coeffs;
    *P = own->P;
    if (!st) memcpy(out->centroid, own->centroid, sizeof out->centroid);
  }
  return st;
}

/* 1. Spherical? Every moment function constant within the tolerance, and the shape invariant
 * under rotations about irrational axes. */
static int is_spherical(sym_ctx *c, const double *coeffs, int P, double eps) {
  int isotropic = 1;
  for (int p = 1; p <= P; ++p) isotropic &= tsr_moment_anisotropy(coeffs, p) <= fmax(1e-9, 10 * eps);
  if (!isotropic) return 0;
  static const double axes[3][3] = {{0.36, 0.48, 0.8}, {-0.6, 0.0, 0.8}, {0.48, -0.8, 0.36}};
  static const double angles[3] = {1.0, M_SQRT2, 2.718281828459045};
  double R[3][9];
  for (int i = 0; i < 3; ++i) tsr_sym_rotation(axes[i], angles[i], R[i]);
  return verify_continuous(c, (const double(*)[9])R, 3);
}

/* 2. Candidate axes from the moment functions, then from the shape's own points; NULL (with
 * c->st set) when out of memory. */
static tsr_critical_dir *candidate_axes(sym_ctx *c, const tsr_soup *soup, const uint32_t *triangles, size_t n,
                                        const double *coeffs, int P, double thr, tsr_symmetry *out, int *n_cand_out) {
  int n_cand = 0, informative[TSR_MOMENT_MAX_P], n_inf = 0;
  for (int p = 1; p <= P; ++p)
    if (tsr_moment_anisotropy(coeffs, p) > 1e-10) informative[n_inf++] = p, out->orders_used |= 1 << p;
  tsr_critical_dir *cand = tsr_alloc_array(512 * (size_t)(n_inf ? n_inf : 1) + GEOMETRIC_AXES, sizeof *cand);
  if (!cand) c->st = tsr_error_set(c->err, TSR_ERR_MEMORY, "out of memory for candidate axes");
  for (int i = 0; i < n_inf && !c->st; ++i) {
    tsr_critical_dir found[512];
    int k = tsr_moment_critical_points(coeffs, informative[i], found, 512);
    for (int j = 0; j < k; ++j) {
      /* a symmetry axis is critical for every order (Theorem 8): keep the common ones */
      int common = 1;
      for (int q = 0; q < n_inf && common; ++q)
        common = tsr_moment_gradient_residual(coeffs, informative[q], found[j].dir) <= thr;
      if (!common) continue;
      double d[3] = {found[j].dir[0], found[j].dir[1], found[j].dir[2]};
      double res = tsr_refine_common_critical(coeffs, informative, n_inf, d);
      /* duplicates (within the tolerance) keep the best common critical point */
      int dup = -1;
      for (int q = 0; q < n_cand && dup < 0; ++q)
        if (fabs(dot3(cand[q].dir, d)) > cos(c->same)) dup = q;
      if (dup >= 0) {
        if (res < cand[dup].residual) memcpy(cand[dup].dir, d, sizeof d), cand[dup].residual = res;
        continue;
      }
      cand[n_cand] = found[j];
      memcpy(cand[n_cand].dir, d, sizeof d);
      cand[n_cand].residual = res;
      ++n_cand;
    }
  }
  /* and from the shape's own points (sym_geometry.c): what the moments say about a nearly
   * isotropic shape written with few digits is rounding noise */
  double dirs[3 * GEOMETRIC_AXES];
  int nd = c->st ? 0 : geometric_axes(c, soup, triangles, n, dirs, GEOMETRIC_AXES);
  for (int j = 0; j < nd; ++j) {
    int dup = 0;
    for (int q = 0; q < n_cand && !dup; ++q) dup = fabs(dot3(cand[q].dir, dirs + 3 * j)) > cos(c->same);
    if (dup) continue;
    memset(&cand[n_cand], 0, sizeof cand[n_cand]);
    memcpy(cand[n_cand].dir, dirs + 3 * j, 3 * sizeof(double));
    cand[n_cand].kind = 2;
    ++n_cand;
  }
  *n_cand_out = n_cand;
  return cand;
}

/* 3. Parameters and verification, axis by axis; 1 when an axis of revolution was found (into
 * rev_axis). Axes about which the moments look like a revolution come first: the moment
 * functions are then constant along the circle perpendicular to them, so the candidates found
 * on that circle sit at arbitrary azimuths and are skipped (the perpendicular elements come
 * from the vertices instead, see perpendicular_from_vertices). */
static int verify_axes(sym_ctx *c, const tsr_critical_dir *cand, int n_cand, const double *coeffs, int P, double thr,
                       int max_fold, double rev_axis[3]) {
  int revolution = 0;
  int *blind = cand ? tsr_alloc_array((size_t)(n_cand ? n_cand : 1), sizeof(int)) : NULL;
  for (int i = 0; i < n_cand && blind; ++i) {
    double e[2 * TSR_MOMENT_MAX_P + 1];
    tsr_moment_spectrum(coeffs, P, cand[i].dir, e);
    blind[i] = tsr_moment_fold(e, P, thr) == 0;
  }
  double blind_axes[64][3];
  int n_blind = 0;
  for (int pass = 0; pass < 2 && blind; ++pass)
    for (int i = 0; i < n_cand && !c->st && !revolution; ++i) {
      if (blind[i] != (pass == 0)) continue;
      int skip = 0;
      for (int j = 0; j < n_blind && !skip; ++j) skip = fabs(dot3(blind_axes[j], cand[i].dir)) < 1e-6;
      if (skip) continue;
      if (axis_elements(c, P, cand[i].dir, max_fold)) {
        revolution = 1;
        memcpy(rev_axis, cand[i].dir, 3 * sizeof(double));
      } else if (blind[i] && n_blind < 64) {
        memcpy(blind_axes[n_blind++], cand[i].dir, 3 * sizeof(double));
      }
    }
  free(blind);
  return revolution;
}

/* 4a. The group of a spherical shape: K, or Kh with the central inversion. */
static void spherical_group(sym_ctx *c, tsr_symmetry *out) {
  double M[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1}, d;
  int kh = verify(M, &d, c);
  c->n_el = 1;
  add_family(c, TSR_SYM_ALL_ROTATIONS, NULL);
  if (kh) add_element(c, M, d);
  snprintf(out->group, sizeof out->group, "%s", kh ? "Kh" : "K");
  out->continuous = 2;
}

/* 4b. The group of a shape of revolution about rev_axis: Cinf, Cinfv, Cinfh or Dinfh, from the
 * horizontal mirror, the inversion and one vertical mirror. */
static void revolution_group(sym_ctx *c, const double rev_axis[3], tsr_symmetry *out) {
  double S[9], d, I[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1};
  tsr_sym_mirror(rev_axis, S);
  int sigma_h = verify(S, &d, c);
  double ds = d, di = 0;
  int inv = verify(I, &di, c);
  double perp[3] = {rev_axis[1] - rev_axis[2], rev_axis[2] - rev_axis[0], rev_axis[0] - rev_axis[1]};
  if (dot3(perp, perp) < 1e-12) perp[0] = 1, perp[1] = 0, perp[2] = 0;
  double nrm[3];
  cross3(rev_axis, perp, nrm);
  double V[9], dv;
  tsr_sym_mirror(nrm, V);
  int sigma_v = verify(V, &dv, c);
  c->n_el = 1;
  add_family(c, TSR_SYM_REVOLUTION, rev_axis);
  if (sigma_v) add_family(c, TSR_SYM_MIRROR_PENCIL, rev_axis);
  if (sigma_h) add_element(c, S, ds);
  if (inv) add_element(c, I, di);
  if (sigma_h || inv) add_family(c, TSR_SYM_HALF_TURN_FAN, rev_axis);
  snprintf(out->group, sizeof out->group, "%s", (sigma_h || inv) ? (sigma_v ? "Dinfh" : "Cinfh") : (sigma_v ? "Cinfv" : "Cinf"));
  out->continuous = 1;
  memcpy(out->principal_axis, rev_axis, 3 * sizeof(double));
}

/* 4c. A finite point group: the largest verified subgroup of the closure of the elements found. */
static tsr_status finite_group(sym_ctx *c, size_t max_elements, tsr_symmetry *out, tsr_error *err) {
  /* no finite point group is larger than 120 unless it is axial (4n for an n-fold axis) */
  int biggest_fold = 1;
  for (size_t i = 1; i < c->n_el; ++i)
    if ((c->el[i].kind == TSR_SYM_ROTATION || c->el[i].kind == TSR_SYM_ROTOREFLECTION) && c->el[i].fold > biggest_fold)
      biggest_fold = c->el[i].fold;
  size_t cap = 4 * (size_t)biggest_fold > 120 ? 4 * (size_t)biggest_fold : 120;
  /* At a loose tolerance a shape can have ε-symmetries that are no symmetry of its ideal form
   * (a cylinder turned by a random half-turn stays within its facet error), and near the
   * tolerance two elements that pass can compose into one that fails: the group reported is
   * the largest verified subgroup (sym_subgroup.c), the closure itself when all of it verifies.
   * Elements within twice `same` are one (two measured copies of one ideal element). */
  tsr_status st = tsr_sym_largest_subgroup(&c->el, &c->n_el, &c->cap_el, cap < max_elements ? cap : max_elements,
                                           verify_product_cb, c, 2 * c->same, &out->n_dropped, err);
  if (!st && !c->st) {
    out->order = tsr_sym_group_name(c->el, c->n_el, out->group, out->principal_axis);
    if (out->order != (int)c->n_el) /* cannot happen: the search keeps only groups it can name */
      st = tsr_error_set(err, TSR_ERR_ARGUMENT, "symmetry: internal error, %zu elements name no point group", c->n_el);
  }
  out->complete = out->n_dropped == 0;
  return st;
}

tsr_status tsr_symmetry_detect(const tsr_soup *soup, const uint32_t *triangles, size_t n, const uint8_t *degenerate,
                               const tsr_moments *moments, size_t moment_shape, const tsr_symmetry_options *options,
                               tsr_device *device, tsr_symmetry *out, tsr_error *err) {
  tsr_symmetry_options o = {0};
  if (options) o = *options;
  memset(out, 0, sizeof *out);
  double eps = o.tolerance > 0 ? o.tolerance : 1e-6;
  int order = o.max_order ? o.max_order : 10;
  if (!isfinite(eps) || eps >= 1 || order < 2 || order > 10 || (order & 1))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "symmetry: tolerance must be in (0,1) and the order even in 2..10");
  double t0 = tsr_now();
  uint32_t *all = NULL;
  if (!triangles) {
    all = tsr_alloc_array(soup->n_triangles, sizeof(uint32_t));
    if (!all) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
    for (size_t t = 0; t < soup->n_triangles; ++t) all[t] = (uint32_t)t;
    triangles = all, n = soup->n_triangles;
  }
  tsr_moments own = {0};
  const double *coeffs;
  int P;
  tsr_status st =
      shape_moments(soup, triangles, n, degenerate, moments, moment_shape, order, device, &own, &coeffs, &P, out, err);
  out->time_moments_s = tsr_now() - t0;
  sym_ctx c = {.dev = device, .err = err, .max_candidates = o.max_candidates > 0 ? (size_t)o.max_candidates : 20000};
  if (!st)
    st = tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, triangles, n, out->centroid,
                       NULL, &c.bvh, err);
  if (st) {
    free(all);
    tsr_moments_free(&own);
    return st;
  }
  out->diagonal = c.bvh.diagonal;
  c.tol = eps * c.bvh.diagonal;
  /* two isometries that move no point by more than the tolerance are one element: entrywise
   * |A-B| <= tol / (half the diagonal) */
  c.same = fmax(1e-6, 2 * eps);
  out->tolerance = c.tol;
  out->n_vertices = c.bvh.n_points;
  int max_fold = o.max_fold > 0 ? o.max_fold : (int)(c.bvh.n_points < 4096 ? c.bvh.n_points : 4096);
  size_t max_elements = o.max_elements > 0 ? (size_t)o.max_elements : 4096;
  /* moment residuals only pre-filter candidates, the shape decides; an ε-symmetry leaves
   * residuals of a few ε, and past a few percent the moments say nothing useful */
  double thr = fmax(1e-8, fmin(0.05, 20 * eps));
  double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  add_element(&c, identity, 0.0);

  /* 1. spherical? */
  double t1 = tsr_now();
  double v1 = c.time_verify;
  int spherical = is_spherical(&c, coeffs, P, eps);
  /* 2. candidate axes from the moment functions */
  tsr_critical_dir *cand = NULL;
  int n_cand = 0;
  if (!spherical && !c.st) cand = candidate_axes(&c, soup, triangles, n, coeffs, P, thr, out, &n_cand);
  out->time_axes_s = tsr_now() - t1 - (c.time_verify - v1);
  /* 3. parameters and verification, axis by axis */
  double t2 = tsr_now(), v2 = c.time_verify;
  double rev_axis[3] = {0, 0, 0};
  int revolution = verify_axes(&c, cand, n_cand, coeffs, P, thr, max_fold, rev_axis);
  if (!spherical && !c.st) {
    double M[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1};
    try_element(&c, M); /* the central inversion needs no axis (§4.4) */
  }
  out->time_parameters_s = tsr_now() - t2 - (c.time_verify - v2);
  /* 4. the group */
  double t3 = tsr_now(), v3 = c.time_verify;
  out->closed = 1, out->complete = 1;
  if (spherical && !c.st)
    spherical_group(&c, out);
  else if (revolution && !c.st)
    revolution_group(&c, rev_axis, out);
  else if (!c.st)
    st = finite_group(&c, max_elements, out, err);
  out->time_group_s = tsr_now() - t3 - (c.time_verify - v3);
  out->time_verification_s = c.time_verify;
  if (!st) st = c.st;
  out->n_candidates = c.n_candidates;
  if (c.exhausted) out->complete = 0;
  out->elements = c.el;
  out->n_elements = c.n_el;
  if (!st) canonical_frame(out, coeffs, P, &c.bvh);
  free(cand);
  free(all);
  free(c.cache);
  tsr_kdtree_free(&c.kd);
  tsr_bvh_free(&c.bvh);
  tsr_moments_free(&own);
  if (st) {
    tsr_symmetry_free(out);
    return st;
  }
  return TSR_OK;
}

tsr_status tsr_symmetry_of_tiles(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *moments,
                                 const tsr_symmetry_options *options, tsr_device *device, tsr_symmetry *out,
                                 tsr_error *err) {
  enum { LARGE = 20000 };
  size_t nt = tiles->n_tiles;
  memset(out, 0, nt * sizeof *out);
  tsr_status first = TSR_OK;
  size_t first_tile = SIZE_MAX;
  tsr_error first_err = {0};
  int threads = tsr_device_threads(device);
  /* large tiles: one after the other on the given device */
  for (size_t k = 0; k < nt && !first; ++k) {
    size_t n = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k];
    if (n < LARGE) continue;
    if (!(moments->area[k] > 0)) continue;
    tsr_status st = tsr_symmetry_detect(soup, tiles->tile_triangles + tiles->tile_offsets[k], n, tiles->degenerate, moments, k,
                                        options, device, &out[k], &first_err);
    if (st) first = st, first_tile = k;
  }
  /* small tiles: in parallel, each on its own single-threaded C path */
  #pragma omp parallel num_threads(threads)
  {
    tsr_device *cpu = NULL;
    tsr_device_options o = {.kind = TSR_DEVICE_CPU, .threads = 1};
    tsr_error e;
    tsr_status mine = tsr_device_open(&o, &cpu, &e);
    #pragma omp for schedule(dynamic, 1)
    for (size_t k = 0; k < nt; ++k) {
      size_t n = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k];
      if (n >= LARGE || mine) continue;
      if (!(moments->area[k] > 0)) {
        snprintf(out[k].group, sizeof out[k].group, "C1");
        out[k].order = 1, out[k].closed = 1, out[k].complete = 1;
        continue;
      }
      tsr_status st = tsr_symmetry_detect(soup, tiles->tile_triangles + tiles->tile_offsets[k], n, tiles->degenerate,
                                          moments, k, options, cpu, &out[k], &e);
      if (st) {
        #pragma omp critical
        if (k < first_tile) first = st, first_tile = k, first_err = e;
      }
    }
    if (mine) {
      #pragma omp critical
      if (!first) first = mine, first_err = e;
    }
    tsr_device_close(cpu);
  }
  if (first) {
    for (size_t k = 0; k < nt; ++k) tsr_symmetry_free(&out[k]);
    if (err) {
      *err = first_err;
      if (first_tile != SIZE_MAX) {
        char msg[TSR_ERROR_MESSAGE_SIZE];
        snprintf(msg, sizeof msg, "tile %zu: %.2000s", first_tile, first_err.message);
        tsr_error_set(err, first, "%s", msg);
      }
    }
    return first;
  }
  return TSR_OK;
}
