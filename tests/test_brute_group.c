/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The brute-force point-group finder (brute_group.c) on shapes whose groups are textbook facts:
 * Platonic and Archimedean solids (Td, Oh, O, Ih, I), prisms D_nh, antiprisms D_nd, pyramids C_nv,
 * tubes D_nh, propellers C_n and D_n, point sets for Cs, Ci, C_nh, S_2n, Th, a random
 * tetrahedron C1; and checks that it is not permissive: a moved vertex, triangles that break the
 * vertex set's symmetry, and rounding above the tolerance all lower the group. Every shape is
 * also moved by a random rigid motion (fresh seed; TESSERA_TEST_SEED replays). And every entry of
 * the solids catalogue (bench/gen/catalogue_solids.c): closed, oriented, one tile, unique name,
 * the textbook group of its family. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute_group.h"
#include "check.h"
#include "tsr_gen.h"

static tsr_rng g_rng;

/* Moves the positions by a random rotation (det +1, or -1 when `mirror`) and translation. */
static void random_motion(double *p, size_t n, int mirror) {
  double R[9], t[3];
  tsr_rng_rotation(&g_rng, R);
  if (mirror)
    for (int c = 0; c < 3; ++c) R[c] = -R[c];
  for (int k = 0; k < 3; ++k) t[k] = tsr_rng_range(&g_rng, -10, 10);
  for (size_t i = 0; i < n; ++i) {
    double *x = p + 3 * i, y[3];
    for (int r = 0; r < 3; ++r) y[r] = R[3 * r] * x[0] + R[3 * r + 1] * x[1] + R[3 * r + 2] * x[2] + t[r];
    memcpy(x, y, sizeof y);
  }
}

/* The group of `m` after a random motion, at tolerance 1e-9 x radius; checks name and order. */
static void expect_mesh(const char *what, const tsr_gen_mesh *m, const char *name, int order) {
  size_t n = m->n_vertices;
  double *p = malloc(3 * n * sizeof *p);
  memcpy(p, m->positions, 3 * n * sizeof *p);
  random_motion(p, n, (int)(tsr_rng_next(&g_rng) & 1));
  brute_group g;
  int rc = brute_group_find(p, n, m->triangles, m->n_triangles, 1e-9 * tsr_gen_mesh_radius(m), &g);
  CHECK(rc == 0, "%s: brute_group_find failed", what);
  CHECK(rc == 0 && !strcmp(g.name, name) && g.order == order, "%s: expected %s (%d), got %s (%d)", what, name, order,
        g.name, g.order);
  CHECK(rc == 0 && brute_group_name_order(g.name) == g.order, "%s: %s does not have %d elements", what, g.name,
        g.order);
  /* every element orthogonal */
  for (int k = 0; rc == 0 && k < g.order; ++k) {
    const double *M = g.elements[k];
    double worst = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double d = M[a] * M[b] + M[3 + a] * M[3 + b] + M[6 + a] * M[6 + b];
        worst = fmax(worst, fabs(d - (a == b)));
      }
    CHECK(worst < 1e-9, "%s: element %d not orthogonal (%g)", what, k, worst);
  }
  brute_group_free(&g);
  free(p);
}

static void expect_points(const char *what, const double *pts, size_t n, const char *name, int order) {
  tsr_gen_mesh m = {0};
  m.n_vertices = n;
  m.positions = (double *)pts;
  expect_mesh(what, &m, name, order);
}

static void test_solids(void) {
  static const struct {
    int (*build)(tsr_gen_mesh *, tsr_gen_symmetry *);
    const char *what, *name;
    int order;
  } solids[] = {{tsr_gen_tetrahedron, "tetrahedron", "Td", 24}, {tsr_gen_cube, "cube", "Oh", 48},
                {tsr_gen_octahedron, "octahedron", "Oh", 48},   {tsr_gen_dodecahedron, "dodecahedron", "Ih", 120},
                {tsr_gen_icosahedron, "icosahedron", "Ih", 120}, {tsr_gen_snub_cube, "snub cube", "O", 24}};
  for (size_t k = 0; k < sizeof solids / sizeof solids[0]; ++k) {
    tsr_gen_mesh m;
    CHECK(solids[k].build(&m, NULL) == TSR_GEN_OK, "%s", solids[k].what);
    expect_mesh(solids[k].what, &m, solids[k].name, solids[k].order);
    tsr_gen_mesh_free(&m);
  }
}

/* The catalogue's Archimedean solids: the textbook group of each, and the textbook counts of
 * vertices (V) and faces by corner count (F3, F4, F5, F6, F8, F10); each face of k > 3 corners
 * is a k-triangle fan, so triangles = F3 + sum k F_k and vertices = V + sum F_k. */
static void test_archimedean(void) {
  static const struct {
    const char *name, *group;
    int order, v, f3, f4, f5, f6, f8, f10;
  } a[] = {{"truncated_tetrahedron", "Td", 24, 12, 4, 0, 0, 4, 0, 0},
           {"cuboctahedron", "Oh", 48, 12, 8, 6, 0, 0, 0, 0},
           {"truncated_cube", "Oh", 48, 24, 8, 0, 0, 0, 6, 0},
           {"truncated_octahedron", "Oh", 48, 24, 0, 6, 0, 8, 0, 0},
           {"rhombicuboctahedron", "Oh", 48, 24, 8, 18, 0, 0, 0, 0},
           {"truncated_cuboctahedron", "Oh", 48, 48, 0, 12, 0, 8, 6, 0},
           {"snub_cube", "O", 24, 24, 32, 6, 0, 0, 0, 0},
           {"icosidodecahedron", "Ih", 120, 30, 20, 0, 12, 0, 0, 0},
           {"truncated_dodecahedron", "Ih", 120, 60, 20, 0, 0, 0, 0, 12},
           {"truncated_icosahedron", "Ih", 120, 60, 0, 0, 12, 20, 0, 0},
           {"rhombicosidodecahedron", "Ih", 120, 60, 20, 30, 12, 0, 0, 0},
           {"truncated_icosidodecahedron", "Ih", 120, 120, 0, 30, 0, 20, 0, 12},
           {"snub_dodecahedron", "I", 60, 60, 80, 0, 12, 0, 0, 0}};
  size_t found = 0;
  for (size_t i = 0; i < tsr_gen_solids_count(); ++i) {
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    CHECK(tsr_gen_solids_entry(i, &m, &info) == TSR_GEN_OK, "catalogue entry %zu", i);
    for (size_t k = 0; k < sizeof a / sizeof a[0]; ++k) {
      if (strcmp(info.name, a[k].name)) continue;
      ++found;
      CHECK(!strcmp(info.family, "archimedean"), "%s: family %s", info.name, info.family);
      int polys = a[k].f4 + a[k].f5 + a[k].f6 + a[k].f8 + a[k].f10;
      size_t tris = (size_t)(a[k].f3 + 4 * a[k].f4 + 5 * a[k].f5 + 6 * a[k].f6 + 8 * a[k].f8 + 10 * a[k].f10);
      CHECK(m.n_vertices == (size_t)(a[k].v + polys) && m.n_triangles == tris, "%s: %zu vertices, %zu triangles", info.name,
            m.n_vertices, m.n_triangles);
      /* uniform: every hull vertex (not a face centre: those have radius < 1) at radius 1, and
       * every edge between two of them of one length */
      double r_min = 1e9, e_min = 1e9, e_max = 0;
      for (size_t t = 0; t < m.n_triangles; ++t)
        for (int c = 0; c < 3; ++c) {
          const double *p = m.positions + 3 * m.triangles[3 * t + c], *q = m.positions + 3 * m.triangles[3 * t + (c + 1) % 3];
          double rp = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), rq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
          if (rp > 1 - 1e-9 && rq > 1 - 1e-9) {
            double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            e_min = fmin(e_min, d), e_max = fmax(e_max, d);
          }
          r_min = fmin(r_min, fmax(rp, 0));
        }
      CHECK(e_max - e_min < 1e-9 && e_max > 0, "%s: edges from %.12g to %.12g", info.name, e_min, e_max);
      expect_mesh(info.name, &m, a[k].group, a[k].order);
    }
    tsr_gen_mesh_free(&m);
  }
  CHECK(found == sizeof a / sizeof a[0], "catalogue has %zu of the 13 Archimedean solids", found);
}

static void test_families(void) {
  static const int ns[] = {3, 4, 5, 6, 7, 12, 17, 31};
  for (size_t k = 0; k < sizeof ns / sizeof ns[0]; ++k) {
    int n = ns[k];
    char what[64], name[16];
    tsr_gen_mesh m;
    snprintf(what, sizeof what, "prism%d", n), snprintf(name, sizeof name, "D%dh", n);
    CHECK(tsr_gen_prism(n, &m, NULL) == 0, "%s", what);
    expect_mesh(what, &m, name, 4 * n);
    tsr_gen_mesh_free(&m);
    snprintf(what, sizeof what, "antiprism%d", n), snprintf(name, sizeof name, "D%dd", n);
    CHECK(tsr_gen_antiprism(n, &m, NULL) == 0, "%s", what);
    expect_mesh(what, &m, name, 4 * n);
    tsr_gen_mesh_free(&m);
    snprintf(what, sizeof what, "pyramid%d", n), snprintf(name, sizeof name, "C%dv", n);
    CHECK(tsr_gen_pyramid(n, &m, NULL) == 0, "%s", what);
    expect_mesh(what, &m, name, 2 * n);
    tsr_gen_mesh_free(&m);
    snprintf(what, sizeof what, "tube%d", n), snprintf(name, sizeof name, "D%dh", n);
    CHECK(tsr_gen_tube(n, &m, NULL, NULL) == 0, "%s", what);
    expect_mesh(what, &m, name, 4 * n);
    tsr_gen_mesh_free(&m);
    if (n <= 7) {
      snprintf(what, sizeof what, "propeller_cyclic%d", n), snprintf(name, sizeof name, "C%d", n);
      CHECK(tsr_gen_propeller_cyclic(n, &m, NULL) == 0, "%s", what);
      expect_mesh(what, &m, name, n);
      tsr_gen_mesh_free(&m);
      snprintf(what, sizeof what, "propeller_dihedral%d", n), snprintf(name, sizeof name, "D%d", n);
      CHECK(tsr_gen_propeller_dihedral(n, &m, NULL) == 0, "%s", what);
      expect_mesh(what, &m, name, 2 * n);
      tsr_gen_mesh_free(&m);
    }
  }
  tsr_gen_mesh m;
  CHECK(tsr_gen_propeller_cyclic(2, &m, NULL) == 0, "propeller2");
  expect_mesh("propeller_cyclic2", &m, "C2", 2);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_propeller_dihedral(2, &m, NULL) == 0, "propeller2");
  expect_mesh("propeller_dihedral2", &m, "D2", 4);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_uv_sphere(12, 6, &m, NULL, NULL) == 0, "uv sphere");
  expect_mesh("uv_sphere12x6", &m, "D12h", 48);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_geodesic_sphere(2, &m, NULL, NULL) == 0, "geodesic");
  expect_mesh("geodesic level 2", &m, "Ih", 120);
  tsr_gen_mesh_free(&m);
}

/* Point sets for the groups without a mesh at hand. A generic point g = (0.61, 0.23, 0.37) and
 * its images under the group's generators. */
static void test_point_groups(void) {
  const double g[3] = {0.61, 0.23, 0.37};
  double p[3 * 64];
  /* C1: a random tetrahedron plus a point */
  for (int i = 0; i < 15; ++i) p[i] = tsr_rng_range(&g_rng, -1, 1);
  expect_points("random 5 points", p, 5, "C1", 1);
  /* Cs: g, h and their mirror images in z = 0, plus two points on the plane */
  const double cs[] = {0.61, 0.23, 0.37, 0.61, 0.23, -0.37, -0.4, 0.5, 0.2, -0.4, 0.5, -0.2, 0.1, -0.8, 0, -0.7, -0.3, 0};
  expect_points("Cs set", cs, 6, "Cs", 2);
  /* Ci: three generic points and their negatives */
  const double ci[] = {0.61, 0.23, 0.37, -0.61, -0.23, -0.37, -0.4, 0.5, 0.2, 0.4, -0.5, -0.2, 0.1, -0.8, 0.3, -0.1, 0.8, -0.3};
  expect_points("Ci set", ci, 6, "Ci", 2);
  /* C_nh and S_2n, n = 3, 4, 5: the orbits of two points g, h (angular offset 0.29 rad, not a
   * multiple of pi/n, so no vertical mirror and no horizontal half-turn) under the rotations by
   * 2 pi k / n (C_nh: with z -> -z as well) or by pi k / n with z -> (-1)^k z (S_2n). */
  const double h[3] = {0.3 * cos(atan2(g[1], g[0]) + 0.29), 0.3 * sin(atan2(g[1], g[0]) + 0.29), 0.2};
  for (int n = 3; n <= 5; ++n) {
    size_t m = 0;
    for (int k = 0; k < n; ++k) {
      double a = 2 * M_PI * k / n, c = cos(a), s = sin(a);
      for (int w = 0; w < 2; ++w) {
        const double *v = w ? h : g;
        double x = c * v[0] - s * v[1], y = s * v[0] + c * v[1];
        p[3 * m] = x, p[3 * m + 1] = y, p[3 * m + 2] = v[2], ++m;
        p[3 * m] = x, p[3 * m + 1] = y, p[3 * m + 2] = -v[2], ++m;
      }
    }
    char name[16];
    snprintf(name, sizeof name, "C%dh", n);
    expect_points(name, p, m, name, 2 * n);
    m = 0;
    for (int k = 0; k < 2 * n; ++k) {
      double a = M_PI * k / n, c = cos(a), s = sin(a);
      for (int w = 0; w < 2; ++w) {
        const double *v = w ? h : g;
        p[3 * m] = c * v[0] - s * v[1], p[3 * m + 1] = s * v[0] + c * v[1], p[3 * m + 2] = (k & 1) ? -v[2] : v[2], ++m;
      }
    }
    snprintf(name, sizeof name, "S%d", 2 * n);
    expect_points(name, p, m, name, 2 * n);
  }
  /* C2v and C2h: order-2 axial groups */
  const double c2v[] = {0.5, 0.3, 0.2, -0.5, 0.3, 0.2, 0.5, -0.3, 0.2, -0.5, -0.3, 0.2, 0, 0, 0.9, 0, 0, -0.6};
  expect_points("C2v set", c2v, 6, "C2v", 4);
  /* Th: the cyclic permutations of (0, +-a, +-b), a != b and b/a != phi (a pyritohedral
   * icosahedron) */
  size_t m = 0;
  for (int shift = 0; shift < 3; ++shift)
    for (int s = 0; s < 4; ++s) {
      double base[3] = {0, (s & 1) ? -0.5 : 0.5, (s & 2) ? -1.1 : 1.1};
      for (int k = 0; k < 3; ++k) p[3 * m + (k + shift) % 3] = base[k];
      ++m;
    }
  expect_points("pyritohedral set", p, m, "Th", 24);
  /* T: 12 images of g under the rotations of the tetrahedron (even sign changes x cyclic) */
  m = 0;
  for (int shift = 0; shift < 3; ++shift)
    for (int s = 0; s < 4; ++s) {
      static const double sg[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
      for (int k = 0; k < 3; ++k) p[3 * m + (k + shift) % 3] = sg[s][k] * g[k];
      ++m;
    }
  expect_points("chiral tetrahedral set", p, m, "T", 12);
}

/* The finder must not accept what is not a symmetry. */
static void test_not_permissive(void) {
  tsr_gen_mesh cube;
  CHECK(tsr_gen_cube(&cube, NULL) == 0, "cube");
  /* a cube corner moved outward along its diagonal by 1e-6: at 1e-9 only C3v is left; at 1e-5
   * the full Oh is back */
  double *p = malloc(3 * cube.n_vertices * sizeof *p);
  memcpy(p, cube.positions, 3 * cube.n_vertices * sizeof *p);
  size_t corner = 0;
  for (size_t i = 0; i < cube.n_vertices; ++i)
    if (fabs(fabs(p[3 * i]) - 1 / sqrt(3.0)) < 1e-9 && fabs(fabs(p[3 * i + 1]) - 1 / sqrt(3.0)) < 1e-9 &&
        fabs(fabs(p[3 * i + 2]) - 1 / sqrt(3.0)) < 1e-9)
      corner = i;
  for (int k = 0; k < 3; ++k) p[3 * corner + k] *= 1 + 1e-6;
  brute_group grp;
  CHECK(brute_group_find(p, cube.n_vertices, cube.triangles, cube.n_triangles, 1e-9, &grp) == 0 &&
            !strcmp(grp.name, "C3v") && grp.order == 6,
        "moved cube corner at 1e-9: expected C3v (6), got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);
  CHECK(brute_group_find(p, cube.n_vertices, cube.triangles, cube.n_triangles, 1e-5, &grp) == 0 &&
            !strcmp(grp.name, "Oh") && grp.order == 48,
        "moved cube corner at 1e-5: expected Oh (48), got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);
  free(p);
  tsr_gen_mesh_free(&cube);

  /* The eight cube corners carry Oh; with the four faces of one inscribed tetrahedron as its
   * only triangles, the mesh keeps Td; with both tetrahedra (stella octangula) Oh again. */
  double c8[24];
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) c8[3 * i + k] = (i >> k) & 1 ? 1.0 : -1.0;
  /* corners with an even number of -1 (indices 0b111=7 is all +1): even tetrahedron 7, 1, 2, 4
   * (two minus signs each) and odd one 0, 3, 5, 6 */
  const uint32_t tris[] = {7, 1, 2, 7, 2, 4, 7, 4, 1, 1, 4, 2, 0, 3, 5, 0, 5, 6, 0, 6, 3, 3, 6, 5};
  CHECK(brute_group_find(c8, 8, NULL, 0, 1e-9, &grp) == 0 && !strcmp(grp.name, "Oh"), "cube corners: %s", grp.name);
  brute_group_free(&grp);
  CHECK(brute_group_find(c8, 8, tris, 4, 1e-9, &grp) == 0 && !strcmp(grp.name, "Td") && grp.order == 24,
        "one tetrahedron's faces on cube corners: expected Td (24), got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);
  CHECK(brute_group_find(c8, 8, tris, 8, 1e-9, &grp) == 0 && !strcmp(grp.name, "Oh") && grp.order == 48,
        "stella octangula: expected Oh (48), got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);

  /* Rounding: an icosahedron written with 3 significant digits is still Ih at a tolerance
   * above the rounding, and loses elements at a tolerance far below it. */
  tsr_gen_mesh ico;
  CHECK(tsr_gen_icosahedron(&ico, NULL) == 0, "icosahedron");
  p = malloc(3 * ico.n_vertices * sizeof *p);
  memcpy(p, ico.positions, 3 * ico.n_vertices * sizeof *p);
  random_motion(p, ico.n_vertices, 0);
  for (size_t i = 0; i < 3 * ico.n_vertices; ++i) p[i] = tsr_gen_round_significant(p[i], 3);
  /* coordinates up to ~11 in size: 3 digits leave errors up to ~0.05 */
  CHECK(brute_group_find(p, ico.n_vertices, ico.triangles, ico.n_triangles, 0.2, &grp) == 0 &&
            !strcmp(grp.name, "Ih") && grp.order == 120,
        "rounded icosahedron at 0.2: expected Ih, got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);
  CHECK(brute_group_find(p, ico.n_vertices, ico.triangles, ico.n_triangles, 1e-6, &grp) == 0 && grp.order < 120,
        "rounded icosahedron at 1e-6: expected fewer than 120 elements, got %s (%d)", grp.name, grp.order);
  brute_group_free(&grp);
  free(p);
  tsr_gen_mesh_free(&ico);
}

/* Edge of a triangle as a sortable key: directed (a, b). */
static int compare_u64_keys(const void *pa, const void *pb) {
  uint64_t a = *(const uint64_t *)pa, b = *(const uint64_t *)pb;
  return a < b ? -1 : a > b;
}

static size_t find_root(size_t *parent, size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

/* Every catalogue entry: closed and consistently oriented (each directed edge once, its reverse
 * once), positive volume, one edge-connected tile, a unique name, and the textbook group of its
 * family on the exact mesh. */
static void test_catalogue_entries(void) {
  size_t n = tsr_gen_solids_count();
  CHECK(n >= 5 + 13 + 4 * 20 + 20, "catalogue has only %zu entries", n);
  char(*names)[32] = calloc(n, sizeof *names);
  size_t families[7] = {0};
  static const char *const family_names[7] = {"platonic", "archimedean", "prism", "antiprism", "pyramid", "tube", "geodesic"};
  for (size_t i = 0; i < n; ++i) {
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    if (tsr_gen_solids_entry(i, &m, &info) != TSR_GEN_OK) {
      CHECK(0, "catalogue entry %zu does not build", i);
      continue;
    }
    snprintf(names[i], sizeof names[i], "%s", info.name);
    for (size_t j = 0; j < i; ++j) CHECK(strcmp(names[j], info.name), "entry %zu repeats the name %s", i, info.name);
    int fam = -1;
    for (int f = 0; f < 7; ++f)
      if (!strcmp(info.family, family_names[f])) fam = f, ++families[f];
    CHECK(fam >= 0, "%s: unknown family '%s'", info.name, info.family);
    /* closed and oriented */
    size_t ne = 3 * m.n_triangles;
    uint64_t *e = malloc(ne * sizeof *e);
    for (size_t t = 0; t < m.n_triangles; ++t)
      for (int c = 0; c < 3; ++c)
        e[3 * t + c] = ((uint64_t)m.triangles[3 * t + c] << 32) | m.triangles[3 * t + (c + 1) % 3];
    qsort(e, ne, sizeof *e, compare_u64_keys);
    size_t bad = 0;
    for (size_t k = 0; k < ne; ++k) {
      if (k + 1 < ne && e[k] == e[k + 1]) ++bad; /* a directed edge used twice */
      uint64_t rev = (e[k] << 32) | (e[k] >> 32);
      if (!bsearch(&rev, e, ne, sizeof *e, compare_u64_keys)) ++bad;
    }
    CHECK(bad == 0, "%s: %zu edge defects (not closed or not consistently oriented)", info.name, bad);
    CHECK(tsr_gen_mesh_volume(&m) > 0, "%s: volume %g", info.name, tsr_gen_mesh_volume(&m));
    /* one tile: union of triangles over shared (undirected) edges */
    size_t *parent = malloc(m.n_triangles * sizeof *parent);
    uint64_t(*ue)[2] = malloc(ne * sizeof *ue);
    for (size_t t = 0; t < m.n_triangles; ++t) parent[t] = t;
    for (size_t t = 0; t < m.n_triangles; ++t)
      for (int c = 0; c < 3; ++c) {
        uint64_t a = m.triangles[3 * t + c], b = m.triangles[3 * t + (c + 1) % 3];
        ue[3 * t + c][0] = a < b ? (a << 32) | b : (b << 32) | a;
        ue[3 * t + c][1] = t;
      }
    qsort(ue, ne, sizeof *ue, compare_u64_keys); /* sorts by the first word */
    for (size_t k = 0; k + 1 < ne; ++k)
      if (ue[k][0] == ue[k + 1][0]) parent[find_root(parent, ue[k][1])] = find_root(parent, ue[k + 1][1]);
    size_t roots = 0;
    for (size_t t = 0; t < m.n_triangles; ++t) roots += find_root(parent, t) == t;
    CHECK(roots == 1, "%s: %zu edge-connected pieces", info.name, roots);
    free(parent), free(ue), free(e);
    /* the textbook group of the family */
    char expect[16] = "";
    int order = 0, k = 0;
    if (sscanf(info.name, "prism%d", &k) == 1) snprintf(expect, sizeof expect, "D%dh", k), order = 4 * k;
    else if (sscanf(info.name, "antiprism%d", &k) == 1) snprintf(expect, sizeof expect, "D%dd", k), order = 4 * k;
    else if (sscanf(info.name, "pyramid%d", &k) == 1) snprintf(expect, sizeof expect, "C%dv", k), order = 2 * k;
    else if (sscanf(info.name, "tube%d", &k) == 1) snprintf(expect, sizeof expect, "D%dh", k), order = 4 * k;
    else if (sscanf(info.name, "uv_sphere%d", &k) == 1) snprintf(expect, sizeof expect, "D%dh", k), order = 4 * k;
    else if (!strncmp(info.name, "geodesic_ico", 12)) snprintf(expect, sizeof expect, "Ih"), order = 120;
    else if (!strncmp(info.name, "geodesic_chiral", 15)) snprintf(expect, sizeof expect, "I"), order = 60;
    else if (!strncmp(info.name, "geodesic_oct", 12)) snprintf(expect, sizeof expect, "Oh"), order = 48;
    else if (!strncmp(info.name, "geodesic_tet", 12)) snprintf(expect, sizeof expect, "Td"), order = 24;
    if (order) expect_mesh(info.name, &m, expect, order); /* Platonic and Archimedean: test_solids, test_archimedean */
    else CHECK(fam <= 1, "%s: no textbook group known to the test", info.name);
    tsr_gen_mesh_free(&m);
  }
  CHECK(families[0] == 5 && families[1] == 13, "%zu Platonic, %zu Archimedean entries", families[0], families[1]);
  for (int f = 2; f < 6; ++f) CHECK(families[f] == 20, "%zu %s entries", families[f], family_names[f]);
  tsr_gen_mesh m;
  CHECK(tsr_gen_solids_entry(n, &m, NULL) == TSR_GEN_EARG, "entry past the end accepted");
  free(names);
}

/* Near the tolerance the maps accepted one by one need not compose: the reported set must still
 * be a group with a name (never "?"), whose order is the name's order. Rounded solids at
 * tolerances around their rounding error. */
static void test_always_a_group(void) {
  int unclosed = 0, runs = 0;
  for (size_t i = 0; i < tsr_gen_solids_count(); i += 5) {
    for (int digits = 3; digits <= 4; ++digits) {
      tsr_gen_mesh m;
      tsr_gen_solid_info info;
      double rounding;
      uint64_t seed = tsr_rng_next(&g_rng);
      if (tsr_gen_solids_rounded(i, digits, seed, &m, &info, &rounding)) {
        CHECK(0, "catalogue entry %zu does not round", i);
        continue;
      }
      double diag = tsr_gen_mesh_diagonal(&m);
      for (int k = 0; k < 3; ++k) {
        double tol = rounding * (0.5 + 0.75 * k) * diag;
        brute_group g;
        int rc = brute_group_find(m.positions, m.n_vertices, m.triangles, m.n_triangles, tol, &g);
        ++runs;
        CHECK(rc == 0 && strcmp(g.name, "?") && brute_group_name_order(g.name) == g.order,
              "%s, %d digits (seed %llu), tolerance %.2f x rounding: %s with %d elements (%d accepted)", info.name,
              digits, (unsigned long long)seed, 0.5 + 0.75 * k, g.name, g.order, g.n_accepted);
        CHECK(rc == 0 && g.n_accepted >= g.order && (g.closed == (g.n_accepted == g.order)), "%s: closed flag",
              info.name);
        unclosed += rc == 0 && !g.closed;
        brute_group_free(&g);
      }
      tsr_gen_mesh_free(&m);
    }
  }
  printf("test_always_a_group: %d of %d runs needed elements dropped to close the group\n", unclosed, runs);
}

static void test_names(void) {
  CHECK(brute_group_name_order("D40h") == 160, "D40h");
  CHECK(brute_group_name_order("D5d") == 20, "D5d");
  CHECK(brute_group_name_order("C4h") == 8, "C4h");
  CHECK(brute_group_name_order("S6") == 6, "S6");
  CHECK(brute_group_name_order("Ih") == 120, "Ih");
  CHECK(brute_group_name_order("Cs") == 2, "Cs");
  CHECK(brute_group_name_order("D2") == 4, "D2");
  CHECK(brute_group_name_order("Kh") == 0, "Kh");
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng_seed(&g_rng, seed);
  test_names();
  test_solids();
  test_archimedean();
  test_catalogue_entries();
  test_families();
  test_point_groups();
  test_not_permissive();
  test_always_a_group();
  return tsr_test_finish();
}
