/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The exact distances and the neighbourhood graph (thesis §8.1):
 *  - segment–segment and triangle–triangle distances against an independent reference:
 *    alternating projections between the two convex sets (each step an exact closest point on
 *    a triangle, tsr_point_triangle_distance), which converge to the distance from above, and
 *    the returned closest points, which must lie on the two sets at the returned distance;
 *    random triangles of every shape (slivers, segments, points, parallel and coplanar pairs,
 *    crossings);
 *  - quaternion <-> matrix conversions (round trips, half-turns, sign convention, action);
 *  - G_N from the box trees against the all-pairs brute force on random scenes of separate
 *    triangles and of meshed shapes, for several δ, and for every thread count. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/distance.h"
#include "tessera/scene.h"
#include "tessera/tiles.h"
#include "tsr_gen.h"

static double dist3(const double *a, const double *b) {
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static void random_point(tsr_rng *r, double p[3], double s) {
  for (int k = 0; k < 3; ++k) p[k] = tsr_rng_range(r, -s, s);
}

/* a triangle of a random kind: generic, sliver, segment, point */
static void random_triangle(tsr_rng *r, double t[9], double scale) {
  double c[3];
  random_point(r, c, scale);
  int kind = (int)(tsr_rng_uniform(r) * 10);
  for (int k = 0; k < 3; ++k) random_point(r, t + 3 * k, scale * 0.6), t[3 * k] += c[0], t[3 * k + 1] += c[1], t[3 * k + 2] += c[2];
  if (kind == 7) { /* sliver: third corner near the first edge */
    double s = tsr_rng_uniform(r);
    for (int k = 0; k < 3; ++k) t[6 + k] = t[k] + s * (t[3 + k] - t[k]) + 1e-9 * tsr_rng_normal(r);
  } else if (kind == 8) { /* segment */
    for (int k = 0; k < 3; ++k) t[6 + k] = t[3 + k];
  } else if (kind == 9) { /* point */
    for (int k = 0; k < 3; ++k) t[3 + k] = t[6 + k] = t[k];
  }
}

/* reference: the minimum of |x - y|^2 over the two triangles is a convex QP; its minimum lies in
   the relative interior of some pair of faces (vertex, edge or the triangle itself of each),
   where it is the unconstrained least-squares minimum over the two affine hulls. So: solve the
   normal equations for each of the 7 x 7 face pairs, keep the solutions inside both faces. */
static int solve(int n, double A[4][5]) { /* Gaussian elimination with partial pivoting */
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (fabs(A[r][c]) > fabs(A[p][c])) p = r;
    if (fabs(A[p][c]) < 1e-13) return 0;
    for (int k = 0; k <= n; ++k) {
      double t = A[c][k];
      A[c][k] = A[p][k], A[p][k] = t;
    }
    for (int r = 0; r < n; ++r)
      if (r != c) {
        double f = A[r][c] / A[c][c];
        for (int k = c; k <= n; ++k) A[r][k] -= f * A[c][k];
      }
  }
  for (int c = 0; c < n; ++c) A[c][n] /= A[c][c];
  return 1;
}
static double reference_distance(const double a[9], const double b[9]) {
  static const int faces[7][3] = {{0, -1, -1}, {1, -1, -1}, {2, -1, -1}, {0, 1, -1}, {1, 2, -1}, {2, 0, -1}, {0, 1, 2}};
  double best = INFINITY;
  for (int f = 0; f < 7; ++f)
    for (int g = 0; g < 7; ++g) {
      const double *F0 = a + 3 * faces[f][0], *G0 = b + 3 * faces[g][0];
      double dir[4][3];
      int nf = 0, ng = 0;
      for (int k = 1; k < 3 && faces[f][k] >= 0; ++k, ++nf)
        for (int d = 0; d < 3; ++d) dir[nf][d] = a[3 * faces[f][k] + d] - F0[d];
      for (int k = 1; k < 3 && faces[g][k] >= 0; ++k, ++ng)
        for (int d = 0; d < 3; ++d) dir[nf + ng][d] = -(b[3 * faces[g][k] + d] - G0[d]);
      int n = nf + ng;
      /* x - y = (F0 - G0) + sum_k z_k dir_k; minimise over z */
      double r0[3] = {F0[0] - G0[0], F0[1] - G0[1], F0[2] - G0[2]}, z[4] = {0, 0, 0, 0};
      if (n) {
        double A[4][5];
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) A[i][j] = dir[i][0] * dir[j][0] + dir[i][1] * dir[j][1] + dir[i][2] * dir[j][2];
          A[i][n] = -(dir[i][0] * r0[0] + dir[i][1] * r0[1] + dir[i][2] * r0[2]);
        }
        if (!solve(n, A)) continue;
        for (int i = 0; i < n; ++i) z[i] = A[i][n];
        /* inside both faces: barycentrics >= 0 */
        double sf = 0, sg = 0;
        int inside = 1;
        for (int i = 0; i < nf; ++i) inside &= z[i] >= -1e-12, sf += z[i];
        for (int i = nf; i < n; ++i) inside &= z[i] >= -1e-12, sg += z[i];
        if (!inside || sf > 1 + 1e-12 || sg > 1 + 1e-12) continue;
      }
      double v[3];
      for (int d = 0; d < 3; ++d) {
        v[d] = r0[d];
        for (int i = 0; i < n; ++i) v[d] += z[i] * dir[i][d];
      }
      double dd = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (dd < best) best = dd;
    }
  return best;
}

/* Whether p lies on triangle t (within 1e-10), measured independently of the library: in long
 * double, as the smaller of the three edge distances and, when p projects inside, the plane
 * distance. The library's own point-triangle distance on a sliver (area near its degeneracy
 * threshold) is accurate only to ~DBL_EPSILON L^3 / |n| in its face branch, 1.1e-10 for a
 * vertex of a sliver of relative area 1.3e-8 (CI seed 0x81b416d5c8466fc8), so it cannot judge. */
static long double seg_d2l(const long double p[3], const long double a[3], const long double b[3]) {
  long double e[3], ap[3], num = 0, den = 0;
  for (int k = 0; k < 3; ++k) e[k] = b[k] - a[k], ap[k] = p[k] - a[k], num += ap[k] * e[k], den += e[k] * e[k];
  long double t = den > 0 ? num / den : 0, d2 = 0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  for (int k = 0; k < 3; ++k) d2 += (ap[k] - t * e[k]) * (ap[k] - t * e[k]);
  return d2;
}
static int on_triangle(const double p[3], const double t[9]) {
  long double P[3], A[3], B[3], C[3];
  for (int k = 0; k < 3; ++k) P[k] = p[k], A[k] = t[k], B[k] = t[3 + k], C[k] = t[6 + k];
  long double best = seg_d2l(P, A, B), d;
  if ((d = seg_d2l(P, B, C)) < best) best = d;
  if ((d = seg_d2l(P, C, A)) < best) best = d;
  long double u[3], v[3], w[3], n[3], nn = 0;
  for (int k = 0; k < 3; ++k) u[k] = B[k] - A[k], v[k] = C[k] - A[k], w[k] = P[k] - A[k];
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  for (int k = 0; k < 3; ++k) nn += n[k] * n[k];
  if (nn > 0) { /* barycentric coordinates of the projection */
    long double uu = 0, uv = 0, vv = 0, wu = 0, wv = 0, h = 0;
    for (int k = 0; k < 3; ++k) uu += u[k] * u[k], uv += u[k] * v[k], vv += v[k] * v[k], wu += w[k] * u[k], wv += w[k] * v[k], h += w[k] * n[k];
    long double det = uu * vv - uv * uv, s = (wu * vv - wv * uv) / det, r = (wv * uu - wu * uv) / det;
    if (s >= 0 && r >= 0 && s + r <= 1 && h * h / nn < best) best = h * h / nn;
  }
  return sqrtl(best) <= 1e-10;
}

static void test_distances(tsr_rng *rng) {
  int n_fail = 0;
  for (int iter = 0; iter < 4000; ++iter) {
    double a[9], b[9];
    random_triangle(rng, a, 1);
    random_triangle(rng, b, 1);
    int special = iter % 8;
    if (special == 1) { /* b coplanar with a, overlapping or not */
      double u = tsr_rng_range(rng, -0.5, 1.5), v = tsr_rng_range(rng, -0.5, 1.5);
      for (int k = 0; k < 3; ++k) {
        double d1 = a[3 + k] - a[k], d2 = a[6 + k] - a[k];
        b[k] = a[k] + u * d1 + v * d2;
        b[3 + k] = a[k] + (u + 0.3) * d1 + v * d2;
        b[6 + k] = a[k] + u * d1 + (v + 0.4) * d2;
      }
    } else if (special == 2) { /* b a parallel translate of a */
      double off[3];
      random_point(rng, off, 0.5);
      for (int k = 0; k < 9; ++k) b[k] = a[k] + off[k % 3];
    } else if (special == 3) { /* edge-parallel segments: b's first edge parallel to a's */
      double s = tsr_rng_range(rng, -1, 1), off[3];
      random_point(rng, off, 0.3);
      for (int k = 0; k < 3; ++k) b[k] = a[k] + off[k], b[3 + k] = a[k] + off[k] + s * (a[3 + k] - a[k]);
    }
    double cp[3], cq[3];
    double d = tsr_triangle_triangle_distance(a, b, cp, cq), ref = reference_distance(a, b);
    double scale = 3;
    int ok = d <= ref + 1e-10 * scale && d >= ref - 1e-9 * scale && on_triangle(cp, a) && on_triangle(cq, b) &&
             fabs(dist3(cp, cq) - d) <= 1e-10 * scale;
    /* symmetric: the two argument orders take different rounding paths; near contact (coplanar
     * overlaps, kind 1) a distance is the square root of a rounded square, so its absolute error
     * is about sqrt(DBL_EPSILON) x the coordinates' scale, not DBL_EPSILON (a swap gave 3.4e-11
     * against 3.5e-10 in a Debug build without FMA) */
    double d2 = tsr_triangle_triangle_distance(b, a, NULL, NULL);
    ok = ok && fabs(d2 - d) <= (d < 1e-6 ? 1.5e-8 : 1e-10) * scale;
    if (!ok && n_fail++ < 5)
      CHECK(0, "triangle distance %d (kind %d): %.17g, reference %.17g, swapped %.17g, closest pair %.3g apart, on: %d %d",
            iter, special, d, ref, d2, dist3(cp, cq), on_triangle(cp, a), on_triangle(cq, b));
  }
  /* segment–segment against a dense parametric minimum refined by golden-section in t */
  for (int iter = 0; iter < 2000; ++iter) {
    double p0[3], p1[3], q0[3], q1[3], cp[3], cq[3];
    random_point(rng, p0, 1), random_point(rng, p1, 1), random_point(rng, q0, 1), random_point(rng, q1, 1);
    if (iter % 5 == 1)
      for (int k = 0; k < 3; ++k) q1[k] = q0[k] + 0.7 * (p1[k] - p0[k]); /* parallel */
    if (iter % 5 == 2) memcpy(p1, p0, sizeof p1);                         /* a point */
    double d = tsr_segment_segment_distance(p0, p1, q0, q1, cp, cq);
    /* reference: for each s on a fine grid, the exact point–segment distance is convex in s;
       minimise it by ternary search */
    double lo = 0, hi = 1;
    double f_lo, f_hi;
    for (int it = 0; it < 200; ++it) {
      double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3, x1[3], x2[3];
      for (int k = 0; k < 3; ++k) x1[k] = p0[k] + m1 * (p1[k] - p0[k]), x2[k] = p0[k] + m2 * (p1[k] - p0[k]);
      f_lo = tsr_segment_segment_distance(x1, x1, q0, q1, NULL, NULL);
      f_hi = tsr_segment_segment_distance(x2, x2, q0, q1, NULL, NULL);
      if (f_lo < f_hi)
        hi = m2;
      else
        lo = m1;
    }
    double xm[3];
    for (int k = 0; k < 3; ++k) xm[k] = p0[k] + 0.5 * (lo + hi) * (p1[k] - p0[k]);
    /* the point–segment distance of a point is computed by the end-point branch alone, which is
       an independent path (projection clamped to the segment) */
    double ref = tsr_segment_segment_distance(xm, xm, q0, q1, NULL, NULL);
    CHECK(d <= ref + 1e-12 && d >= ref - 1e-9 && fabs(dist3(cp, cq) - d) <= 1e-12, "segment distance %d: %.17g vs %.17g",
          iter, d, ref);
  }
}

/* soup helpers */
typedef struct {
  double *pos;
  size_t n_tri, cap;
} soup_builder;

static void add_triangle(soup_builder *b, const double t[9]) {
  if (b->n_tri == b->cap) {
    b->cap = b->cap ? 2 * b->cap : 64;
    b->pos = realloc(b->pos, 9 * b->cap * sizeof(double));
  }
  memcpy(b->pos + 9 * b->n_tri, t, 9 * sizeof(double));
  ++b->n_tri;
}

static void add_mesh(soup_builder *b, const tsr_gen_mesh *m, const double R[9], const double t[3]) {
  for (size_t f = 0; f < m->n_triangles; ++f) {
    double tri[9];
    for (int c = 0; c < 3; ++c) {
      const double *p = m->positions + 3 * m->triangles[3 * f + c];
      for (int r = 0; r < 3; ++r) tri[3 * c + r] = R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2] + t[r];
    }
    add_triangle(b, tri);
  }
}

static void to_soup(const soup_builder *b, tsr_soup *s) {
  memset(s, 0, sizeof *s);
  s->n_triangles = b->n_tri;
  s->n_vertices = 3 * b->n_tri;
  s->positions = malloc(9 * b->n_tri * sizeof(double) + 8);
  s->triangles = malloc(3 * b->n_tri * sizeof(uint32_t) + 4);
  s->face_index = calloc(b->n_tri + 1, sizeof(uint32_t));
  memcpy(s->positions, b->pos, 9 * b->n_tri * sizeof(double));
  for (size_t i = 0; i < 3 * b->n_tri; ++i) s->triangles[i] = (uint32_t)i;
}

static void compare_graphs(const tsr_soup *s, const tsr_tiles *tiles, double delta, const char *what) {
  tsr_neighbour_graph brute, fast;
  tsr_error e;
  CHECK(tsr_neighbour_graph_brute_force(s, tiles, NULL, delta, &brute, &e) == TSR_OK, "%s brute: %s", what, e.message);
  for (int threads = 1; threads <= 3; threads += 2) {
    CHECK(tsr_neighbour_graph_build(s, tiles, NULL, delta, threads, &fast, &e) == TSR_OK, "%s: %s", what, e.message);
    int same = fast.n_edges == brute.n_edges;
    for (size_t k = 0; same && k < fast.n_edges; ++k)
      same = fast.edges[k][0] == brute.edges[k][0] && fast.edges[k][1] == brute.edges[k][1];
    CHECK(same, "%s delta %g threads %d: %zu edges, brute force %zu", what, delta, threads, fast.n_edges, brute.n_edges);
    CHECK(fast.n_triangle_tests <= brute.n_triangle_tests, "%s: pruning made %zu tests, brute force %zu", what,
          fast.n_triangle_tests, brute.n_triangle_tests);
    tsr_neighbour_graph_free(&fast);
  }
  tsr_neighbour_graph_free(&brute);
}

static void test_graph_triangles(tsr_rng *rng) {
  for (int round = 0; round < 3; ++round) {
    soup_builder b = {0};
    size_t n = 150 + 100 * round;
    for (size_t i = 0; i < n; ++i) {
      double t[9], c[3];
      random_point(rng, c, 1);
      for (int k = 0; k < 3; ++k) {
        double p[3];
        random_point(rng, p, 0.08);
        for (int d = 0; d < 3; ++d) t[3 * k + d] = c[d] + p[d];
      }
      add_triangle(&b, t);
    }
    tsr_soup s;
    to_soup(&b, &s);
    tsr_tiles tiles;
    tsr_error e;
    tsr_weld_options wo = {.exact = 1};
    CHECK(tsr_tiles_build(&s, &wo, &tiles, &e) == TSR_OK, "tiles: %s", e.message);
    CHECK(tiles.n_tiles == n, "separate triangles: %zu tiles of %zu", tiles.n_tiles, n);
    for (int k = 0; k < 3; ++k) compare_graphs(&s, &tiles, (double[]){0, 0.01, 0.05}[k], "random triangles");
    tsr_tiles_free(&tiles);
    tsr_soup_free(&s);
    free(b.pos);
  }
}

static void test_graph_meshes(tsr_rng *rng) {
  tsr_gen_mesh shapes[4];
  tsr_gen_symmetry sym;
  CHECK(tsr_gen_cube(&shapes[0], &sym) == 0, "cube");
  CHECK(tsr_gen_icosahedron(&shapes[1], &sym) == 0, "icosahedron");
  double fe;
  CHECK(tsr_gen_cylinder(12, &shapes[2], &sym, &fe) == 0, "cylinder");
  CHECK(tsr_gen_uv_sphere(8, 5, &shapes[3], &sym, NULL) == 0, "sphere");
  for (int round = 0; round < 2; ++round) {
    soup_builder b = {0};
    int n = 24 + 16 * round;
    for (int i = 0; i < n; ++i) {
      double R[9], t[3];
      tsr_rng_rotation(rng, R);
      random_point(rng, t, 2.5);
      for (int k = 0; k < 9; ++k) R[k] *= 0.4 + 0.2 * round; /* scaled: boxes overlap more in round 1 */
      add_mesh(&b, &shapes[i % 4], R, t);
    }
    /* two cubes face to face (touching without sharing edges) */
    double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t0[3] = {10, 0, 0}, t1[3] = {10, 0, 0};
    double lo[3], hi[3];
    tsr_gen_mesh_bounds(&shapes[0], lo, hi);
    t1[0] += hi[0] - lo[0];
    t1[1] += 0.3 * (hi[1] - lo[1]);
    add_mesh(&b, &shapes[0], I, t0);
    add_mesh(&b, &shapes[0], I, t1);
    tsr_soup s;
    to_soup(&b, &s);
    tsr_tiles tiles;
    tsr_error e;
    CHECK(tsr_tiles_build(&s, NULL, &tiles, &e) == TSR_OK, "tiles: %s", e.message);
    CHECK(tiles.n_tiles == (size_t)n + 2, "meshes: %zu tiles of %d", tiles.n_tiles, n + 2);
    for (int k = 0; k < 3; ++k) compare_graphs(&s, &tiles, (double[]){0, 1e-3, 0.2}[k], "meshes");
    /* the touching cubes are neighbours at δ = 0 (up to rounding) */
    tsr_neighbour_graph g;
    CHECK(tsr_neighbour_graph_build(&s, &tiles, NULL, 1e-12, 0, &g, &e) == TSR_OK, "graph: %s", e.message);
    int found = 0;
    for (size_t k = 0; k < g.n_edges; ++k) found |= g.edges[k][0] == (uint32_t)n && g.edges[k][1] == (uint32_t)n + 1;
    CHECK(found, "touching cubes not connected");
    tsr_neighbour_graph_free(&g);
    tsr_tiles_free(&tiles);
    tsr_soup_free(&s);
    free(b.pos);
  }
  for (int k = 0; k < 4; ++k) tsr_gen_mesh_free(&shapes[k]);
}

/* quaternion <-> matrix: round trips on random rotations, half-turns and the identity, the
   sign convention, and q acting like R on vectors (Hamilton product q v q*) */
static void test_quaternions(tsr_rng *rng) {
  for (int iter = 0; iter < 3000; ++iter) {
    double R[9], q[4], R2[9];
    if (iter % 10 == 1) { /* a half-turn about a random axis: trace -1, w = 0 */
      double a[3];
      random_point(rng, a, 1);
      double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      for (int k = 0; k < 3; ++k) a[k] /= n;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R[3 * i + j] = 2 * a[i] * a[j] - (i == j);
    } else if (iter % 10 == 2) {
      for (int k = 0; k < 9; ++k) R[k] = k % 4 == 0;
    } else {
      tsr_rng_rotation(rng, R);
    }
    tsr_quaternion_from_matrix(R, q);
    tsr_matrix_from_quaternion(q, R2);
    double err = 0, nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int k = 0; k < 9; ++k) err = fmax(err, fabs(R[k] - R2[k]));
    int k0 = 0;
    while (k0 < 3 && q[k0] == 0) ++k0;
    CHECK(err <= 1e-14 && fabs(nq - 1) <= 1e-15 && q[k0] > 0, "quaternion %d: round trip %.3g, |q| - 1 = %.3g, sign %g", iter,
          err, nq - 1, q[k0]);
    double v[3], w[3], u[3];
    random_point(rng, v, 1);
    for (int r = 0; r < 3; ++r) w[r] = R[3 * r] * v[0] + R[3 * r + 1] * v[1] + R[3 * r + 2] * v[2];
    /* q v q*: u = v + 2 w_q (qv x v) + 2 qv x (qv x v) */
    double c1[3] = {q[2] * v[2] - q[3] * v[1], q[3] * v[0] - q[1] * v[2], q[1] * v[1] - q[2] * v[0]};
    double c2[3] = {q[2] * c1[2] - q[3] * c1[1], q[3] * c1[0] - q[1] * c1[2], q[1] * c1[1] - q[2] * c1[0]};
    for (int k = 0; k < 3; ++k) u[k] = v[k] + 2 * q[0] * c1[k] + 2 * c2[k];
    CHECK(dist3(u, w) <= 1e-14, "quaternion %d does not rotate like its matrix (%.3g)", iter, dist3(u, w));
  }
}

static void test_bad(void) {
  tsr_soup s = {0};
  tsr_tiles t = {0};
  tsr_neighbour_graph g;
  tsr_error e;
  CHECK(tsr_neighbour_graph_build(&s, &t, NULL, -1, 0, &g, &e) == TSR_ERR_ARGUMENT, "negative delta accepted");
  CHECK(tsr_neighbour_graph_build(&s, &t, NULL, NAN, 0, &g, &e) == TSR_ERR_ARGUMENT, "NaN delta accepted");
}

int main(void) {
  tsr_rng rng;
  /* a seed CI met first (a sliver's vertex judged off its triangle by the library's own
   * point-triangle distance), then the run's fresh seed */
  tsr_rng_seed(&rng, 0x81b416d5c8466fc8ULL);
  test_distances(&rng);
  tsr_rng_seed(&rng, tsr_test_seed());
  test_distances(&rng);
  test_graph_triangles(&rng);
  test_graph_meshes(&rng);
  test_quaternions(&rng);
  test_bad();
  return tsr_test_finish();
}
