/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The complete symmetry group of generated shapes (thesis ch. 4, host/symmetry): each shape in random orientations and positions, some re-meshed so that the mesh no
 * longer follows the symmetry (thesis Fig. 4.1, 7b), must give exactly the group of the
 * generator's ground truth: the same Schoenflies name and order, and every element within
 * 1e-8 of a true element (matrix entries, i.e. axes within ~1e-8 rad) with d_A within the
 * tolerance. Round shapes give their discrete group below their facet error and the
 * continuous one (D∞h, Kh) above it. Real models (../shared, skipped when absent): Spot, the
 * teapot and Suzanne have one mirror plane, the Stanford bunny none. Files written with few
 * digits: the icosahedron with 6 decimals at 1e-6, a 40-sided pipe with 6 and a
 * 32-gon prism with 5 significant digits at 1e-4, a geodesic sphere with 4 at 1e-4 and 1e-3. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "group_check.h"
#include "mesh_soup.h"
#include "tessera/distance.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"

static tsr_device *g_cpu, *g_cl;

static void matmul(const double *a, const double *b, double *c) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

/* Detects the group of `m` turned by a random isometry and compares with `truth` (elements
 * in the mesh's own frame). */
static void check_shape(const char *name, const tsr_gen_mesh *mesh, const tsr_gen_symmetry *truth, const char *expect_group,
                        double tolerance, int remesh, tsr_rng *rng, tsr_device *dev) {
  tsr_gen_mesh m;
  tsr_gen_mesh_copy(mesh, &m);
  if (remesh) CHECK(tsr_gen_remesh(&m, tsr_rng_next(rng), (size_t)remesh) == TSR_GEN_OK, "%s: remesh", name);
  double R[9], t[3] = {tsr_rng_range(rng, -20, 20), tsr_rng_range(rng, -20, 20), tsr_rng_range(rng, -20, 20)};
  tsr_rng_rotation(rng, R);
  tsr_gen_mesh_transform(&m, R, t);
  tsr_soup s;
  tsr_test_soup_from_mesh(&m, &s);
  tsr_symmetry sym;
  tsr_error e;
  tsr_symmetry_options o = {.tolerance = tolerance};
  if (tsr_symmetry_detect(&s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e) != TSR_OK) {
    CHECK(0, "%s: %s", name, e.message);
    tsr_soup_free(&s), tsr_gen_mesh_free(&m);
    return;
  }
  tsr_test_check_group(&sym, tolerance, name);
  const char *want = expect_group ? expect_group : truth->name;
  CHECK(!strcmp(sym.group, want), "%s%s: group %s, expected %s", name, remesh ? " (re-meshed)" : "", sym.group, want);
  CHECK(sym.closed, "%s: the group did not close", name);
  if (!expect_group) { /* discrete: compare the elements one by one */
    static double truth_el[1024][9];
    int n = tsr_gen_group_elements(truth, truth_el, 1024);
    CHECK(n == truth->order && (int)sym.n_elements == n && sym.order == n, "%s: %zu elements (order %d), truth %d", name,
          sym.n_elements, sym.order, n);
    double worst = 0;
    int unmatched = 0;
    for (size_t i = 0; i < sym.n_elements; ++i) {
      double best = INFINITY;
      for (int k = 0; k < n; ++k) { /* truth in world axes: R G R^T */
        double RG[9], W[9], Rt[9];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Rt[3 * a + b] = R[3 * b + a];
        matmul(R, truth_el[k], RG);
        matmul(RG, Rt, W);
        double d = 0;
        for (int q = 0; q < 9; ++q) d = fmax(d, fabs(W[q] - sym.elements[i].matrix[q]));
        best = fmin(best, d);
      }
      worst = fmax(worst, best);
      unmatched += best > 1e-8;
      CHECK(sym.elements[i].distance <= sym.tolerance, "%s: element %zu has d_A %.3g above the tolerance %.3g", name, i,
            sym.elements[i].distance, sym.tolerance);
    }
    CHECK(unmatched == 0, "%s%s: %d elements off the truth (worst entry error %.3g)", name, remesh ? " (re-meshed)" : "", unmatched,
          worst);
  }
  tsr_symmetry_free(&sym);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&m);
}

typedef int (*builder0)(tsr_gen_mesh *, tsr_gen_symmetry *);
typedef int (*builder1)(int, tsr_gen_mesh *, tsr_gen_symmetry *);

static void polyhedra(tsr_rng *rng) {
  struct {
    const char *name;
    builder0 build;
  } shapes[] = {{"tetrahedron", tsr_gen_tetrahedron}, {"cube", tsr_gen_cube}, {"octahedron", tsr_gen_octahedron},
                {"dodecahedron", tsr_gen_dodecahedron}, {"icosahedron", tsr_gen_icosahedron}, {"snub cube", tsr_gen_snub_cube}};
  for (size_t i = 0; i < sizeof shapes / sizeof shapes[0]; ++i) {
    tsr_gen_mesh m;
    tsr_gen_symmetry sym;
    CHECK(shapes[i].build(&m, &sym) == TSR_GEN_OK, "%s", shapes[i].name);
    for (int trial = 0; trial < 2; ++trial) check_shape(shapes[i].name, &m, &sym, NULL, 1e-6, 0, rng, trial ? g_cl : g_cpu);
    check_shape(shapes[i].name, &m, &sym, NULL, 1e-6, 40 + (int)m.n_triangles, rng, g_cpu);
    tsr_gen_mesh_free(&m);
  }
}

static void families(tsr_rng *rng) {
  struct {
    const char *name;
    builder1 build;
    int lo, hi;
  } fam[] = {{"prism", tsr_gen_prism, 3, 8},
             {"antiprism", tsr_gen_antiprism, 3, 8},
             {"pyramid", tsr_gen_pyramid, 3, 8},
             {"cyclic propeller", tsr_gen_propeller_cyclic, 2, 7},
             {"dihedral propeller", tsr_gen_propeller_dihedral, 2, 7}};
  for (size_t f = 0; f < sizeof fam / sizeof fam[0]; ++f)
    for (int n = fam[f].lo; n <= fam[f].hi; ++n) {
      tsr_gen_mesh m;
      tsr_gen_symmetry sym;
      char name[64];
      snprintf(name, sizeof name, "%s %d", fam[f].name, n);
      CHECK(fam[f].build(n, &m, &sym) == TSR_GEN_OK, "%s", name);
      check_shape(name, &m, &sym, NULL, 1e-6, 0, rng, g_cpu);
      check_shape(name, &m, &sym, NULL, 1e-6, (n & 1) ? 30 : 0, rng, (n & 1) ? g_cpu : g_cl);
      tsr_gen_mesh_free(&m);
    }
}

static void round_shapes(tsr_rng *rng) {
  tsr_gen_mesh m;
  tsr_gen_symmetry sym;
  double facet;
  CHECK(tsr_gen_uv_sphere(20, 10, &m, &sym, &facet) == TSR_GEN_OK, "uv sphere");
  check_shape("uv sphere 20", &m, &sym, NULL, 1e-6, 0, rng, g_cpu);
  check_shape("uv sphere 20", &m, &sym, NULL, 1e-6, 60, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_tube(40, &m, &sym, &facet) == TSR_GEN_OK, "tube");
  check_shape("tube 40", &m, &sym, NULL, 1e-6, 0, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_cylinder(200, &m, &sym, &facet) == TSR_GEN_OK, "cylinder");
  check_shape("cylinder 200 below its facet error", &m, &sym, NULL, 0.3 * facet, 0, rng, g_cl);
  /* just above its facet error: every rotation about the axis passes d_A, but the facets lie
   * above half the tolerance, which rounding alone cannot reach: D200h (symmetry.c,
   * enter_faceted), with exactly the 800 elements of the truth. The tolerance is relative to the
   * diagonal of the MOVED shape's box, up to ~1.7 times the unmoved one (`facet`'s), so the
   * facet error lands between 0.53 and 0.91 of the tolerance whatever the motion */
  check_shape("cylinder 200 within its facet error, above half of it", &m, &sym, NULL, 1.1 * facet, 0, rng, g_cpu);
  check_shape("cylinder 200 above its facet error", &m, &sym, "Dinfh", 3 * facet, 0, rng, g_cpu);
  check_shape("cylinder 200 above its facet error", &m, &sym, "Dinfh", 3 * facet, 100, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_geodesic_sphere(4, &m, &sym, &facet) == TSR_GEN_OK, "geodesic");
  check_shape("geodesic sphere below its facet error", &m, &sym, NULL, 0.3 * facet, 0, rng, g_cl);
  check_shape("geodesic sphere above its facet error", &m, &sym, "Kh", 3 * facet, 0, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_blob(tsr_rng_next(rng), 3, &m, &sym, NULL) == TSR_GEN_OK, "blob");
  check_shape("blob", &m, &sym, NULL, 1e-6, 0, rng, g_cpu);
  check_shape("blob", &m, &sym, NULL, 1e-3, 0, rng, g_cpu); /* asymmetric by >= 2 % of the diagonal */
  tsr_gen_mesh_free(&m);
}

/* Files written with few digits. The mesh is moved by a random rigid motion (the
 * translation within `shift`), every coordinate rounded as "%.*f" (decimals) or "%.*g"
 * (significant digits) writes it, and the group searched at `tolerance`. The expectation is the
 * generator's group, measured independently of the search: every true element (conjugated by
 * the motion) must have d_A within the tolerance on the rounded mesh, otherwise the motion is
 * drawn again (the rounding, not the search, would then decide). Each element found must be
 * within twice the element tolerance of a true one. */
static void round_mesh(tsr_gen_mesh *m, int significant, int digits) {
  char buf[64];
  for (size_t i = 0; i < 3 * m->n_vertices; ++i) {
    snprintf(buf, sizeof buf, significant ? "%.*g" : "%.*f", digits, m->positions[i]);
    m->positions[i] = strtod(buf, NULL);
  }
}

static void check_rounded(const char *name, const tsr_gen_mesh *mesh, const tsr_gen_symmetry *truth, int significant,
                          int digits, double shift, double tolerance, int want_closed, tsr_rng *rng, tsr_device *dev) {
  static double truth_el[1024][9];
  int n = tsr_gen_group_elements(truth, truth_el, 1024);
  CHECK(n == truth->order, "%s: truth closes to %d elements, expected %d", name, n, truth->order);
  for (int draw = 0; draw < 10; ++draw) {
    tsr_gen_mesh m;
    tsr_gen_mesh_copy(mesh, &m);
    double R[9], Rt[9], t[3];
    for (int k = 0; k < 3; ++k) t[k] = tsr_rng_range(rng, -shift, shift);
    tsr_rng_rotation(rng, R);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Rt[3 * a + b] = R[3 * b + a];
    tsr_gen_mesh_transform(&m, R, t);
    round_mesh(&m, significant, digits);
    tsr_soup s;
    tsr_test_soup_from_mesh(&m, &s);
    tsr_symmetry sym;
    tsr_error e;
    tsr_symmetry_options o = {.tolerance = tolerance};
    if (tsr_symmetry_detect(&s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e) != TSR_OK) {
      CHECK(0, "%s: %s", name, e.message);
      tsr_soup_free(&s), tsr_gen_mesh_free(&m);
      return;
    }
    tsr_test_check_group(&sym, tolerance, name);
    /* the reference: d_A of every true element on the rounded mesh, about its centroid */
    tsr_bvh bvh;
    CHECK(tsr_bvh_build(s.positions, s.n_vertices, s.triangles, s.n_triangles, NULL, 0, sym.centroid, NULL, &bvh, &e) == TSR_OK,
          "%s: %s", name, e.message);
    double world[1024][9], worst = 0;
    for (int k = 0; k < n; ++k) {
      double RG[9];
      matmul(R, truth_el[k], RG);
      matmul(RG, Rt, world[k]);
      double A[12] = {0}, d = INFINITY;
      memcpy(A, world[k], sizeof world[k]);
      CHECK(tsr_symmetry_distance(NULL, &bvh, bvh.points, bvh.n_points, A, &d, &e) == TSR_OK, "%s: %s", name, e.message);
      worst = fmax(worst, d);
    }
    tsr_bvh_free(&bvh);
    if (worst <= sym.tolerance) {
      CHECK(!strcmp(sym.group, truth->name) && sym.order == n, "%s (%d %s, tolerance %.0e): group %s (%d), expected %s (%d)",
            name, digits, significant ? "significant digits" : "decimals", tolerance, sym.group, sym.order, truth->name, n);
      CHECK(sym.closed || !want_closed, "%s at %.0e: the group did not close", name, tolerance);
      double same = 2 * fmax(1e-6, 2 * tolerance), off = 0;
      for (size_t i = 0; i < sym.n_elements; ++i) {
        double best = INFINITY;
        for (int k = 0; k < n; ++k) {
          double d = 0;
          for (int q = 0; q < 9; ++q) d = fmax(d, fabs(world[k][q] - sym.elements[i].matrix[q]));
          best = fmin(best, d);
        }
        off = fmax(off, best);
        CHECK(sym.elements[i].distance <= sym.tolerance, "%s: element %zu has d_A %.3g above the tolerance %.3g", name, i,
              sym.elements[i].distance, sym.tolerance);
      }
      CHECK(off <= same, "%s: an element is %.3g (entrywise) off the nearest true one", name, off);
      draw = 10;
    } else if (draw == 9) {
      CHECK(0, "%s: the rounding alone breaks the truth in 10 draws (worst d_A %.3g, tolerance %.3g)", name, worst,
            sym.tolerance);
    }
    tsr_symmetry_free(&sym);
    tsr_soup_free(&s);
    tsr_gen_mesh_free(&m);
  }
}

/* A closed thick-walled pipe of s sides: outer and inner walls and two annuli, every quad split
 * along one diagonal (4s vertices, 8s triangles; the surface, not the triangulation, has D_sh). */
static void split_pipe(int s, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  tsr_gen_builder b = {0};
  const double radius[4] = {1.0, 1.0, 0.8, 0.8}, z[4] = {-0.25, 0.25, -0.25, 0.25};
  uint32_t ring[4];
  for (int r = 0; r < 4; ++r) {
    ring[r] = (uint32_t)b.mesh.n_vertices;
    for (int j = 0; j < s; ++j) tsr_gen_builder_vertex(&b, radius[r] * cos(2 * M_PI * j / s), radius[r] * sin(2 * M_PI * j / s), z[r]);
  }
  for (int j = 0; j < s; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % s);
    const uint32_t quads[4][4] = {{ring[0] + j0, ring[0] + j1, ring[1] + j1, ring[1] + j0},
                                  {ring[2] + j1, ring[2] + j0, ring[3] + j0, ring[3] + j1},
                                  {ring[1] + j0, ring[1] + j1, ring[3] + j1, ring[3] + j0},
                                  {ring[0] + j1, ring[0] + j0, ring[2] + j0, ring[2] + j1}};
    for (int q = 0; q < 4; ++q) {
      tsr_gen_builder_triangle(&b, quads[q][0], quads[q][1], quads[q][2]);
      tsr_gen_builder_triangle(&b, quads[q][0], quads[q][2], quads[q][3]);
    }
  }
  CHECK(tsr_gen_builder_finish_shape(&b, out) == TSR_GEN_OK, "split pipe");
  double zaxis[3] = {0, 0, 1}, yaxis[3] = {0, 1, 0}, Rz[9], My[9], Mz[9];
  tsr_gen_mat_rotation(zaxis, 2 * M_PI / s, Rz);
  tsr_gen_mat_reflection(yaxis, My);
  tsr_gen_mat_reflection(zaxis, Mz);
  char name[8];
  snprintf(name, sizeof name, "D%dh", s);
  tsr_gen_symmetry_init(sym, name, 4 * s);
  tsr_gen_symmetry_add(sym, Rz), tsr_gen_symmetry_add(sym, My), tsr_gen_symmetry_add(sym, Mz);
}

static void rounded_inputs(tsr_rng *rng) {
  tsr_gen_mesh m;
  tsr_gen_symmetry sym;
  CHECK(tsr_gen_icosahedron(&m, &sym) == TSR_GEN_OK && tsr_gen_scale(&m, 2.0) == TSR_GEN_OK, "icosahedron");
  check_rounded("icosahedron, 6 decimals", &m, &sym, 0, 6, 2.0, 1e-6, 1, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  split_pipe(40, &m, &sym);
  /* closed is not required: a mirror or half-turn a few milliradians off the true ones slides
   * the vertices along the walls and can verify at 1e-4 without composing with the group */
  check_rounded("40-sided thick pipe, 6 significant digits", &m, &sym, 1, 6, 2.0, 1e-4, 0, rng, g_cpu);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_geodesic_sphere(2, &m, &sym, NULL) == TSR_GEN_OK && tsr_gen_scale(&m, 0.5) == TSR_GEN_OK, "geodesic");
  check_rounded("geodesic sphere f4, 4 significant digits", &m, &sym, 1, 4, 0.0, 1e-4, 1, rng, g_cpu);
  /* at 1e-3 small rotations about arbitrary axes stay within the tolerance of this near-sphere:
   * they verify, do not compose with the group and are dropped, which `closed` = 0 reports */
  check_rounded("geodesic sphere f4, 4 significant digits", &m, &sym, 1, 4, 0.0, 1e-3, 0, rng, g_cl);
  tsr_gen_mesh_free(&m);
  CHECK(tsr_gen_prism(32, &m, &sym) == TSR_GEN_OK, "prism");
  /* not required to close: a small turn about the axis slides a 32-gon's side faces along
   * themselves, so some random draws verify turns ~1e-3 off the group's within 1e-4 (seen with
   * seed 0xea2dca124d9fa109); they are dropped and `closed` says so, the group is still D32h */
  check_rounded("32-gon prism, 5 significant digits", &m, &sym, 1, 5, 1.0, 1e-4, 0, rng, g_cpu);
  tsr_gen_mesh_free(&m);
}

static void real_models(void) {
  struct {
    const char *file, *group;
  } models[] = {{"models/spot.obj.xz", "Cs"}, {"models/teapot.obj.xz", "Cs"}, {"models/suzanne.obj.xz", "Cs"},
                {"models/stanford-bunny.obj.xz", "C1"}};
  for (size_t i = 0; i < sizeof models / sizeof models[0]; ++i) {
    char path[4096];
    int have = tsr_test_shared(models[i].file, path, sizeof path);
    CHECK(have >= 0, "%s: present but unusable", models[i].file);
    if (have <= 0) {
      printf("skipping %s (../shared/data absent)\n", models[i].file);
      continue;
    }
    tsr_soup s = {0};
    tsr_error e;
    CHECK(tsr_soup_load(&s, path, NULL, &e) == TSR_OK, "%s", e.message);
    tsr_tiles t;
    CHECK(tsr_tiles_build(&s, NULL, &t, &e) == TSR_OK, "%s", e.message);
    /* float-precision files: 1e-4 of the diagonal (the mirror of the teapot holds to 1e-4) */
    tsr_symmetry_options o = {.tolerance = 1e-4};
    tsr_symmetry sym;
    CHECK(tsr_symmetry_detect(&s, NULL, 0, t.degenerate, NULL, 0, &o, g_cl, &sym, &e) == TSR_OK, "%s", e.message);
    printf("%s: %s (%zu elements)\n", models[i].file, sym.group, sym.n_elements);
    tsr_test_check_group(&sym, o.tolerance, models[i].file);
    CHECK(!strcmp(sym.group, models[i].group), "%s: group %s, expected %s", models[i].file, sym.group, models[i].group);
    tsr_symmetry_free(&sym);
    tsr_tiles_free(&t);
    tsr_soup_free(&s);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_error e;
  tsr_device_options c = {.kind = TSR_DEVICE_CPU}, a = {.kind = TSR_DEVICE_AUTO};
  CHECK(tsr_device_open(&c, &g_cpu, &e) == TSR_OK && tsr_device_open(&a, &g_cl, &e) == TSR_OK, "devices: %s", e.message);
  polyhedra(&rng);
  families(&rng);
  round_shapes(&rng);
  rounded_inputs(&rng);
  real_models();
  tsr_device_close(g_cpu);
  tsr_device_close(g_cl);
  return tsr_test_finish();
}
