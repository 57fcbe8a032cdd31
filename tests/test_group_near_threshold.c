/* SPDX-License-Identifier: GPL-3.0-or-later */
/* A reported group is a group, also near the tolerance (host/symmetry/sym_subgroup.c).
 *
 * Catalogue solids (bench/gen/catalogue_solids.c) moved by a random rigid motion and written with
 * 4 significant digits round their vertices by r = 1.2-2.9e-4 of the diagonal; at a tolerance ε
 * within a factor of ~2 of r some elements of the exact group pass and others just fail, and the
 * elements that pass need not compose into a group (the previous code reported "Td (order 308)"
 * for a 77-gonal tube at ε = 2r, and left verified elements out with closed = false in most such
 * cases). For sampled entries and ε = r x {factors around 1}, asserted:
 *  (a) the elements are closed under composition within the group-closure tolerance
 *      2 max(1e-6, 2ε) (docs/tolerances.md) and no two are one (tsr_symmetry_check_group);
 *  (b) the name agrees with the elements: their census (element orders, mirrors, inversion) is
 *      that of the named group, and order = number of elements = the order the name implies;
 *      checked independently here too, by counting proper elements and mirrors per name family;
 *  (c) every element verifies: its d_A, measured again here on the shape, is within ε x diagonal;
 *  (d) maximality against the independent brute force (tests/brute_group.c): the group it finds on
 *      the vertices at ε/2 (every element moves every vertex onto a vertex within ε/2, so its d_A
 *      is within ε/2 too: a verified group) is never larger than tessera's;
 *  (e) the report says the group is closed.
 * Two cases (motions CI and a seed hunt met) have fixed seeds.
 * The seed (printed on failure) picks the entries and the motion; TESSERA_TEST_SEED repeats a run. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute_group.h"
#include "check.h"
#include "mesh_soup.h"
#include "tessera/distance.h"
#include "tessera/symmetry.h"
#include "tsr_gen.h"

/* Proper elements and mirrors a named finite point group has (Cotton, ch. 3); -1 when unknown. */
static int expected_census(const char *name, int *proper, int *mirrors) {
  int n = 0;
  char suffix[8] = "";
  static const struct { const char *name; int proper, mirrors; } fixed[] = {
      {"C1", 1, 0}, {"Cs", 1, 1}, {"Ci", 1, 0}, {"T", 12, 0}, {"Td", 12, 6}, {"Th", 12, 3}, {"O", 24, 0},
      {"Oh", 24, 9}, {"I", 60, 0}, {"Ih", 60, 15}};
  for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; ++i)
    if (!strcmp(name, fixed[i].name)) return *proper = fixed[i].proper, *mirrors = fixed[i].mirrors, 0;
  if (name[0] == 'S' && sscanf(name + 1, "%d", &n) == 1 && n % 2 == 0) return *proper = n / 2, *mirrors = 0, 0;
  if ((name[0] == 'C' || name[0] == 'D') && sscanf(name + 1, "%d%7s", &n, suffix) >= 1 && n >= 2) {
    int dihedral = name[0] == 'D';
    *proper = dihedral ? 2 * n : n;
    if (!suffix[0]) *mirrors = 0;
    else if (!strcmp(suffix, "v")) *mirrors = dihedral ? -1 : n;
    else if (!strcmp(suffix, "h")) *mirrors = dihedral ? n + 1 : 1;
    else if (!strcmp(suffix, "d")) *mirrors = dihedral ? n : -1;
    else return -1;
    return *mirrors < 0 ? -1 : 0;
  }
  return -1;
}

static double det3(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

/* One case; returns 1 when the verified set was not closed (the near-threshold situation). */
static int run_case(size_t index, uint64_t seed, double factor, tsr_device *dev, int *cases) {
  tsr_gen_mesh m;
  tsr_gen_solid_info info;
  double rounding;
  CHECK(tsr_gen_solids_moved(index, 4, seed, TSR_GEN_MOTION_FAR, &m, &info, &rounding) == TSR_GEN_OK,
        "catalogue entry %zu does not build", index);
  double eps = factor * rounding, diag = tsr_gen_mesh_diagonal(&m);
  tsr_soup s;
  tsr_test_soup_from_mesh(&m, &s);
  tsr_symmetry sym;
  tsr_error e;
  tsr_symmetry_options o = {.tolerance = eps};
  int near = 0;
  ++*cases;
  if (tsr_symmetry_detect(&s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e) != TSR_OK) {
    CHECK(0, "%s at %.3e: %s", info.name, eps, e.message);
    tsr_soup_free(&s), tsr_gen_mesh_free(&m);
    return 0;
  }
  char what[96];
  snprintf(what, sizeof what, "%s (4 digits, rounding %.3e) at tolerance %.3e (x%.2f)", info.name, rounding, eps, factor);
  near = !sym.complete;
  CHECK(sym.closed, "%s: reported as not closed", what);
  if (!sym.continuous) {
    /* (a), (b): the library's validator */
    char why[200];
    double closure_tol = 2 * fmax(1e-6, 2 * eps);
    CHECK(tsr_symmetry_check_group(sym.elements, sym.n_elements, closure_tol, sym.group, why, sizeof why) == 0,
          "%s: %s (%d): %s", what, sym.group, sym.order, why);
    /* (b) again, from the element kinds alone */
    int proper = 0, mirrors = 0, want_proper = -1, want_mirrors = -1;
    for (size_t i = 0; i < sym.n_elements; ++i) {
      proper += det3(sym.elements[i].matrix) > 0;
      mirrors += sym.elements[i].kind == TSR_SYM_MIRROR;
    }
    CHECK(expected_census(sym.group, &want_proper, &want_mirrors) == 0, "%s: unknown group name %s", what, sym.group);
    CHECK(sym.order == (int)sym.n_elements && sym.order == tsr_schoenflies_order(sym.group), "%s: %s with order %d and %zu elements",
          what, sym.group, sym.order, sym.n_elements);
    CHECK(proper == want_proper && mirrors == want_mirrors &&
              (int)sym.n_elements == (proper == (int)sym.n_elements ? proper : 2 * proper),
          "%s: %s has %d rotations (identity included) and %d mirrors, %zu elements; expected %d and %d", what, sym.group,
          proper, mirrors, sym.n_elements, want_proper, want_mirrors);
    /* (c): every element's d_A, measured again */
    tsr_bvh bvh;
    CHECK(tsr_bvh_build(s.positions, s.n_vertices, s.triangles, s.n_triangles, NULL, 0, sym.centroid, NULL, &bvh, &e) == TSR_OK,
          "%s: %s", what, e.message);
    double worst = 0;
    for (size_t i = 0; i < sym.n_elements; ++i) {
      double A[12] = {0}, d = INFINITY;
      memcpy(A, sym.elements[i].matrix, 9 * sizeof(double));
      CHECK(tsr_symmetry_distance(NULL, &bvh, bvh.points, bvh.n_points, A, &d, &e) == TSR_OK, "%s: %s", what, e.message);
      worst = fmax(worst, d);
    }
    tsr_bvh_free(&bvh);
    /* the library verifies at a resolution of a thousandth of the tolerance */
    CHECK(worst <= sym.tolerance * (1 + 1e-3) + 1e-12 * diag, "%s: an element of %s has d_A %.4e above the tolerance %.4e", what,
          sym.group, worst, sym.tolerance);
    /* (d): the brute force's group at half the tolerance is no larger */
    brute_group g;
    CHECK(brute_group_find(m.positions, m.n_vertices, m.triangles, m.n_triangles, 0.5 * eps * diag, &g) == 0,
          "%s: brute force failed", what);
    CHECK(g.order <= sym.order, "%s: tessera %s (%d), but the brute force finds %s (%d) at half the tolerance", what, sym.group,
          sym.order, g.name, g.order);
    brute_group_free(&g);
  }
  tsr_symmetry_free(&sym);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&m);
  return near;
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  tsr_device_options o = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  tsr_error e;
  CHECK(tsr_device_open(&o, &dev, &e) == TSR_OK, "device: %s", e.message);
  /* always: the 77-gonal tube (the case named Td with 308 elements), one Platonic, one
   * Archimedean, a pyramid (Cnv, like a turbine) and a UV sphere; then entries drawn by
   * the seed among those under 3000 triangles */
  static const char *const always[] = {"tube77", "cube", "truncated_octahedron", "pyramid10", "uv_sphere12x6"};
  size_t count = tsr_gen_solids_count(), picked[16], n_picked = 0, fixed_index[2] = {0, 0};
  /* motions CI and a seed hunt met: (1) a product's 3-fold rotation of the cube read as
   * 2π·675/2024 by its angle, so the group of 48 did not name and C1 was reported (the fold now
   * comes from the order in the multiplication table); (2) the closure of a truncated
   * octahedron's verified elements held 50 (one element measured twice, both kept) and named no
   * group, and C1 was reported (such a closure is now searched for subgroups) */
  static const struct { const char *name; uint64_t seed; } fixed[2] = {{"cube", 0x09b75d766247d25cULL},
                                                                      {"truncated_octahedron", 0x48f36a6911169c0bULL}};
  for (size_t idx = 0; idx < count; ++idx) {
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    if (tsr_gen_solids_entry(idx, &m, &info)) continue;
    tsr_gen_mesh_free(&m);
    for (size_t k = 0; k < sizeof always / sizeof always[0]; ++k)
      if (!strcmp(info.name, always[k])) picked[n_picked++] = idx;
    for (int f = 0; f < 2; ++f)
      if (!strcmp(info.name, fixed[f].name)) fixed_index[f] = idx;
  }
  CHECK(n_picked == sizeof always / sizeof always[0], "some fixed entries are missing from the catalogue");
  for (int tries = 0; n_picked < 9 && tries < 1000; ++tries) {
    size_t idx = (size_t)(tsr_rng_next(&rng) % count), dup = 0;
    for (size_t k = 0; k < n_picked; ++k) dup |= picked[k] == idx;
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    if (dup || tsr_gen_solids_entry(idx, &m, &info)) continue;
    size_t nt = m.n_triangles;
    tsr_gen_mesh_free(&m);
    if (nt <= 3000) picked[n_picked++] = idx;
  }
  int cases = 0, near = 0;
  for (size_t k = 0; k < n_picked; ++k) {
    /* around the threshold: the elements of the exact group pass one by one near ε = r */
    double factors[3] = {tsr_rng_range(&rng, 0.8, 1.2), tsr_rng_range(&rng, 1.2, 1.7), 2.0};
    for (int f = 0; f < 3; ++f) near += run_case(picked[k], seed, factors[f], dev, &cases);
  }
  for (int f = 0; f < 2; ++f) near += run_case(fixed_index[f], fixed[f].seed, 2.0, dev, &cases);
  printf("test_group_near_threshold: %d cases, %d of them with verified elements left out of the group\n", cases, near);
  /* the sweep must reach the situation it is about */
  CHECK(near > 0, "no case left a verified element out: the sweep missed the threshold");
  tsr_device_close(dev);
  return tsr_test_finish();
}
