/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Proofs of the moment coefficients (thesis §4.1–4.3, appendix A; host/moments/moments.c, kernels/moments.cl):
 * 1. identity: Σ C^{2p}_{2l,m} Y_{2l}^m(ω) equals a direct quadrature of ∫|s×ω|^{2p} dA;
 * 2. tessellation independence: a cube as 12 and as 40 000 triangles, a triangle split at
 *    random interior points, give the same coefficients;
 * 3. rotation covariance: C(R·mesh) = D(R) C(mesh) for random rotations and reflections;
 * 5. closed forms for the l = 0 terms (cube, single triangle, sphere limit) and the zeros the
 *    symmetry groups force (cube: degree 2; icosahedron: degrees 2, 4, 8).
 * (4., kernel vs reference, is test_kernel_moments.c.) Runs on the C path. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "mesh_soup.h"
#include "moments_internal.h"
#include "poly3.h"
#include "tessera/moments.h"
#include "tessera/sh.h"
#include "tsr_quadrature.h"
#include "util.h"

static tsr_device *g_dev;

static void moments_of(const tsr_soup *s, tsr_moments *m) {
  tsr_error e;
  tsr_moments_options o = {.max_order = 10};
  CHECK(tsr_moments_of_soup(s, NULL, &o, g_dev, m, &e) == TSR_OK, "moments: %s", e.message);
}

/* Scale of order 2p: C^{2p}_{0,0} = S_p^0 ∫|s|^{2p} dA > 0. */
static double order_scale(const tsr_moments *m, int p) { return fabs(m->coeffs[tsr_moment_index(p, 0, 0)]); }

static double direct_moment(const tsr_soup *s, const double g[3], int p, const double w[3]) {
  double sum = 0;
  for (size_t t = 0; t < s->n_triangles; ++t) {
    double v[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) v[k][d] = s->positions[3 * (size_t)s->triangles[3 * t + k] + d] - g[d];
    double e1[3], e2[3];
    for (int d = 0; d < 3; ++d) e1[d] = v[1][d] - v[0][d], e2[d] = v[2][d] - v[0][d];
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int q = 0; q < 25; ++q) {
      double x[3];
      for (int d = 0; d < 3; ++d) x[d] = v[0][d] + tsr_quad_deg10[q][0] * e1[d] + tsr_quad_deg10[q][1] * e2[d];
      double c[3] = {x[1] * w[2] - x[2] * w[1], x[2] * w[0] - x[0] * w[2], x[0] * w[1] - x[1] * w[0]};
      sum += area * tsr_quad_deg10[q][2] * pow(c[0] * c[0] + c[1] * c[1] + c[2] * c[2], p);
    }
  }
  return sum;
}

static void test_identity(tsr_rng *rng) {
  tsr_gen_mesh blob;
  CHECK(tsr_gen_blob(tsr_rng_next(rng), 3, &blob, NULL, NULL) == TSR_GEN_OK, "blob");
  tsr_soup s;
  tsr_test_soup_from_mesh(&blob, &s);
  double R[9], t[3] = {tsr_rng_range(rng, -50, 50), tsr_rng_range(rng, -50, 50), tsr_rng_range(rng, -50, 50)};
  tsr_rng_rotation(rng, R);
  tsr_test_soup_transform(&s, R, t); /* arbitrary placement: the centroid must be found */
  tsr_moments m;
  moments_of(&s, &m);
  for (int trial = 0; trial < 12; ++trial) {
    double w[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
    double l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int d = 0; d < 3; ++d) w[d] /= l;
    for (int p = 1; p <= 5; ++p) {
      double a = tsr_moment_value(m.coeffs, p, w), b = direct_moment(&s, m.centroid, p, w);
      CHECK(fabs(a - b) <= 1e-12 * b, "p=%d: SH sum %.17g, direct quadrature %.17g (rel %.2g)", p, a, b, fabs(a - b) / b);
      /* the polynomial form agrees too */
      double poly[66];
      tsr_moment_polynomial(m.coeffs, p, poly);
      double c = tsr_poly_eval(poly, 2 * p, w);
      CHECK(fabs(c - b) <= 1e-12 * b, "p=%d: moment polynomial %.17g, direct %.17g", p, c, b);
    }
  }
  tsr_moments_free(&m);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&blob);
}

static void compare_coeffs(const tsr_moments *a, const tsr_moments *b, double rel, const char *what) {
  for (int p = 1; p <= a->P; ++p) {
    double scale = order_scale(a, p), worst = 0;
    for (int l = 0; l <= p; ++l)
      for (int m = -2 * l; m <= 2 * l; ++m) {
        size_t i = tsr_moment_index(p, l, m);
        worst = fmax(worst, fabs(a->coeffs[i] - b->coeffs[i]));
      }
    CHECK(worst <= rel * scale, "%s, order %d: max |ΔC| = %.3g (%.3g of scale)", what, 2 * p, worst, worst / scale);
  }
}

/* The cube of the generator (circumradius 1) as 12 triangles: two per face along a diagonal. */
static void cube12(tsr_gen_mesh *m) {
  tsr_gen_mesh ref;
  tsr_gen_cube(&ref, NULL);
  double lo[3], hi[3];
  tsr_gen_mesh_bounds(&ref, lo, hi);
  tsr_gen_mesh_free(&ref);
  static const uint32_t quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  m->n_vertices = 8, m->n_triangles = 12;
  m->positions = malloc(24 * sizeof(double));
  m->triangles = malloc(36 * sizeof(uint32_t));
  for (int i = 0; i < 8; ++i)
    for (int d = 0; d < 3; ++d) m->positions[3 * i + d] = ((i >> d) & 1) ? hi[d] : lo[d];
  for (int f = 0; f < 6; ++f) {
    const uint32_t *q = quads[f];
    uint32_t t[6] = {q[0], q[1], q[2], q[0], q[2], q[3]};
    memcpy(m->triangles + 6 * f, t, sizeof t);
  }
}

static void test_tessellation(tsr_rng *rng) {
  tsr_gen_mesh cube, fine;
  cube12(&cube);
  CHECK(tsr_gen_mesh_copy(&cube, &fine) == TSR_GEN_OK, "cube");
  size_t splits = (40000 - cube.n_triangles) / 2;
  CHECK(tsr_gen_remesh(&fine, tsr_rng_next(rng), splits) == TSR_GEN_OK, "remesh");
  CHECK(cube.n_triangles == 12 && fine.n_triangles == 40000, "cubes of %zu and %zu triangles", cube.n_triangles, fine.n_triangles);
  double R[9], t[3] = {3, -7, 11};
  tsr_rng_rotation(rng, R);
  tsr_gen_mesh_transform(&cube, R, t);
  tsr_gen_mesh_transform(&fine, R, t);
  tsr_soup s1, s2;
  tsr_test_soup_from_mesh(&cube, &s1);
  tsr_test_soup_from_mesh(&fine, &s2);
  tsr_moments m1, m2;
  moments_of(&s1, &m1);
  moments_of(&s2, &m2);
  printf("cube: %zu vs %zu triangles\n", s1.n_triangles, s2.n_triangles);
  compare_coeffs(&m1, &m2, 1e-12, "cube 12 vs 40000 triangles");
  CHECK(tsr_close(m1.area[0], m2.area[0], 0, 1e-13), "areas %.17g %.17g", m1.area[0], m2.area[0]);
  tsr_moments_free(&m1), tsr_moments_free(&m2);
  tsr_soup_free(&s1), tsr_soup_free(&s2);
  tsr_gen_mesh_free(&cube), tsr_gen_mesh_free(&fine);

  /* one triangle split 1->3 at random interior points, many times */
  tsr_gen_mesh tri = {0}, split;
  tri.n_vertices = 3, tri.n_triangles = 1;
  tri.positions = malloc(9 * sizeof(double));
  tri.triangles = malloc(3 * sizeof(uint32_t));
  for (int i = 0; i < 9; ++i) tri.positions[i] = tsr_rng_range(rng, -2, 2);
  tri.triangles[0] = 0, tri.triangles[1] = 1, tri.triangles[2] = 2;
  CHECK(tsr_gen_mesh_copy(&tri, &split) == TSR_GEN_OK, "copy");
  CHECK(tsr_gen_remesh(&split, tsr_rng_next(rng), 500) == TSR_GEN_OK, "remesh triangle");
  tsr_soup a, b;
  tsr_test_soup_from_mesh(&tri, &a);
  tsr_test_soup_from_mesh(&split, &b);
  tsr_moments ma, mb;
  moments_of(&a, &ma);
  moments_of(&b, &mb);
  compare_coeffs(&ma, &mb, 1e-12, "triangle vs random splits");
  tsr_moments_free(&ma), tsr_moments_free(&mb);
  tsr_soup_free(&a), tsr_soup_free(&b);
  tsr_gen_mesh_free(&tri), tsr_gen_mesh_free(&split);
}

static void test_rotation_covariance(tsr_rng *rng) {
  tsr_gen_mesh blob;
  CHECK(tsr_gen_blob(tsr_rng_next(rng), 3, &blob, NULL, NULL) == TSR_GEN_OK, "blob");
  tsr_soup s;
  tsr_test_soup_from_mesh(&blob, &s);
  tsr_moments m;
  moments_of(&s, &m);
  double *rot = malloc(m.n_coeffs * sizeof(double));
  for (int trial = 0; trial < 6; ++trial) {
    double R[9], t[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
    tsr_rng_rotation(rng, R);
    if (trial & 1) /* a reflection: negate one row */
      for (int j = 0; j < 3; ++j) R[3 * (trial % 3) + j] = -R[3 * (trial % 3) + j];
    tsr_soup s2;
    tsr_test_soup_from_mesh(&blob, &s2);
    tsr_test_soup_transform(&s2, R, t);
    tsr_moments m2;
    moments_of(&s2, &m2);
    tsr_moments_rotate(m.P, m.coeffs, R, rot);
    tsr_moments expect = m2;
    expect.coeffs = rot;
    compare_coeffs(&m2, &expect, 1e-12, trial & 1 ? "C(K mesh) vs D(K) C(mesh), K improper" : "C(R mesh) vs D(R) C(mesh)");
    tsr_moments_free(&m2);
    tsr_soup_free(&s2);
  }
  free(rot);
  tsr_moments_free(&m);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&blob);
}

static double fact(int n) { return n < 2 ? 1 : n * fact(n - 1); }

/* ∫ over the surface of a cube of side a centred at the origin of |s|^{2p}. */
static double cube_radial_integral(double a, int p) {
  double h = a / 2, total = 0;
  for (int i = 0; i <= p; ++i)
    for (int j = 0; i + j <= p; ++j) {
      int k = p - i - j;
      double mult = fact(p) / (fact(i) * fact(j) * fact(k));
      double ix = 2 * pow(h, 2 * i + 1) / (2 * i + 1), iy = 2 * pow(h, 2 * j + 1) / (2 * j + 1);
      total += mult * ix * iy * pow(h, 2 * k);
    }
  return 6 * total;
}

/* ∫_T |s - g|^{2p} dA over one triangle, by expanding (Σ λi λj Gij)^p in barycentric
 * coordinates and ∫ λ1^a λ2^b λ3^c = 2A a!b!c!/(a+b+c+2)!. */
static double triangle_radial_integral(const double v[3][3], int p) {
  double g[3], u[3][3];
  for (int d = 0; d < 3; ++d) g[d] = (v[0][d] + v[1][d] + v[2][d]) / 3;
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < 3; ++d) u[k][d] = v[k][d] - g[d];
  double G[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) G[i][j] = u[i][0] * u[j][0] + u[i][1] * u[j][1] + u[i][2] * u[j][2];
  double e1[3], e2[3];
  for (int d = 0; d < 3; ++d) e1[d] = v[1][d] - v[0][d], e2[d] = v[2][d] - v[0][d];
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double A = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  /* terms: λ1², λ2², λ3², λ1λ2, λ1λ3, λ2λ3 with coefficients G11, G22, G33, 2G12, 2G13, 2G23 */
  double coef[6] = {G[0][0], G[1][1], G[2][2], 2 * G[0][1], 2 * G[0][2], 2 * G[1][2]};
  int ex[6][3] = {{2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}};
  double total = 0;
  int k[6];
  for (k[0] = 0; k[0] <= p; ++k[0])
    for (k[1] = 0; k[0] + k[1] <= p; ++k[1])
      for (k[2] = 0; k[0] + k[1] + k[2] <= p; ++k[2])
        for (k[3] = 0; k[0] + k[1] + k[2] + k[3] <= p; ++k[3])
          for (k[4] = 0; k[0] + k[1] + k[2] + k[3] + k[4] <= p; ++k[4]) {
            k[5] = p - k[0] - k[1] - k[2] - k[3] - k[4];
            double mult = fact(p), c = 1;
            int e[3] = {0, 0, 0};
            for (int i = 0; i < 6; ++i) {
              mult /= fact(k[i]);
              c *= pow(coef[i], k[i]);
              for (int d = 0; d < 3; ++d) e[d] += ex[i][d] * k[i];
            }
            total += mult * c * 2 * A * fact(e[0]) * fact(e[1]) * fact(e[2]) / fact(e[0] + e[1] + e[2] + 2);
          }
  return total;
}

static double S0(int p) { return tsr_sin_power_coefficient(p, 0); }

static void test_closed_forms(tsr_rng *rng) {
  /* S_p^0 = 2π J_p / sqrt(4π), J_p = ∫ sin^{2p+1} = 2^{2p+1} p!^2/(2p+1)! (appendix A) */
  for (int p = 1; p <= 5; ++p) {
    double J = pow(2, 2 * p + 1) * fact(p) * fact(p) / fact(2 * p + 1);
    CHECK(tsr_close(S0(p), 2 * M_PI * J / sqrt(4 * M_PI), 0, 1e-14), "S_%d^0 = %.17g", p, S0(p));
  }
  /* cube of side a */
  tsr_gen_mesh cube;
  CHECK(tsr_gen_cube(&cube, NULL) == TSR_GEN_OK, "cube");
  tsr_soup s;
  tsr_test_soup_from_mesh(&cube, &s);
  double R[9], t[3] = {5, 6, 7};
  tsr_rng_rotation(rng, R);
  tsr_test_soup_transform(&s, R, t);
  double lo[3], hi[3];
  tsr_gen_mesh_bounds(&cube, lo, hi);
  double side = hi[0] - lo[0];
  tsr_moments m;
  moments_of(&s, &m);
  for (int p = 1; p <= 5; ++p) {
    double expect = S0(p) * cube_radial_integral(side, p), got = m.coeffs[tsr_moment_index(p, 0, 0)];
    CHECK(tsr_close(got, expect, 0, 1e-13), "cube C^%d_00 = %.17g, closed form %.17g", 2 * p, got, expect);
  }
  /* the cube's group forces degree-2 harmonics to vanish (isotropic), not degree 4 */
  for (int p = 1; p <= 5; ++p)
    for (int mm = -2; mm <= 2; ++mm)
      CHECK(fabs(m.coeffs[tsr_moment_index(p, 1, mm)]) <= 1e-13 * order_scale(&m, p), "cube degree-2 coefficient p=%d m=%d = %.3g",
            p, mm, m.coeffs[tsr_moment_index(p, 1, mm)]);
  double e4 = 0;
  for (int mm = -4; mm <= 4; ++mm) e4 += tsr_sq(m.coeffs[tsr_moment_index(2, 2, mm)]);
  CHECK(sqrt(e4) > 1e-3 * order_scale(&m, 2), "cube degree-4 energy %.3g should not vanish", sqrt(e4));
  tsr_moments_free(&m);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&cube);

  /* single triangle */
  for (int trial = 0; trial < 5; ++trial) {
    double v[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) v[k][d] = tsr_rng_range(rng, -3, 3);
    tsr_soup ts = {0};
    ts.n_vertices = 3, ts.n_triangles = 1;
    ts.positions = malloc(9 * sizeof(double));
    memcpy(ts.positions, v, 9 * sizeof(double));
    ts.triangles = malloc(3 * sizeof(uint32_t));
    ts.triangles[0] = 0, ts.triangles[1] = 1, ts.triangles[2] = 2;
    ts.face_index = calloc(1, sizeof(uint32_t));
    moments_of(&ts, &m);
    for (int p = 1; p <= 5; ++p) {
      double expect = S0(p) * triangle_radial_integral(v, p), got = m.coeffs[tsr_moment_index(p, 0, 0)];
      CHECK(tsr_close(got, expect, 0, 1e-12), "triangle C^%d_00 = %.17g, closed form %.17g", 2 * p, got, expect);
    }
    tsr_moments_free(&m);
    tsr_soup_free(&ts);
  }

  /* sphere: geodesic spheres converge to S_p^0 4π R^{2p+2} at second order in the edge length;
   * the icosahedral group forces degrees 2, 4 and 8 to vanish at every level. */
  double err_prev = 0;
  for (int level = 3; level <= 5; ++level) {
    tsr_gen_mesh g;
    double facet;
    CHECK(tsr_gen_geodesic_sphere(level, &g, NULL, &facet) == TSR_GEN_OK, "geodesic");
    tsr_soup gs;
    tsr_test_soup_from_mesh(&g, &gs);
    moments_of(&gs, &m);
    double err = fabs(m.coeffs[tsr_moment_index(3, 0, 0)] / (S0(3) * 4 * M_PI) - 1);
    printf("geodesic level %d: relative deviation of C^6_00 from the sphere %.3g\n", level, err);
    CHECK(err < 30 * facet, "level %d: C^6_00 off by %.3g (facet error %.3g)", level, err, facet);
    if (level > 3) CHECK(err / err_prev > 0.2 && err / err_prev < 0.3, "not second-order convergence: %.3g -> %.3g", err_prev, err);
    err_prev = err;
    for (int p = 1; p <= 5; ++p)
      for (int l = 1; l <= p; ++l) {
        if (2 * l == 6 || 2 * l == 10) continue;
        double e = 0;
        for (int mm = -2 * l; mm <= 2 * l; ++mm) e += tsr_sq(m.coeffs[tsr_moment_index(p, l, mm)]);
        CHECK(sqrt(e) <= 1e-13 * order_scale(&m, p), "icosahedral: degree %d of order %d has energy %.3g", 2 * l, 2 * p, sqrt(e));
      }
    double e6 = 0;
    for (int mm = -6; mm <= 6; ++mm) e6 += tsr_sq(m.coeffs[tsr_moment_index(3, 3, mm)]);
    CHECK(sqrt(e6) > 1e-9 * order_scale(&m, 3), "degree 6 of a geodesic sphere should be seen (%.3g)", sqrt(e6));
    tsr_moments_free(&m);
    tsr_soup_free(&gs);
    tsr_gen_mesh_free(&g);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_error e;
  tsr_device_options o = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&o, &g_dev, &e) == TSR_OK, "device: %s", e.message);
  test_identity(&rng);
  test_tessellation(&rng);
  test_rotation_covariance(&rng);
  test_closed_forms(&rng);
  tsr_device_close(g_dev);
  return tsr_test_finish();
}
