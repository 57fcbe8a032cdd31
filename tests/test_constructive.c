/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The constructive symmetry algorithm (thesis §4.5.3–4.5.4) on the generator's assemblies, each
 * under random rigid motions (and mirrored), against the assemblies' exact groups:
 *  - the pliers of Fig. 4.12: C2 (a C2 head and two Cs handles swapped by the half-turn);
 *  - three spheres on a circle, Fig. 4.11: D3h, the 3-fold axis from a circular permutation;
 *  - 12 cones at the vertices of an icosahedron, Fig. 4.13: Ih with 15 mirror planes and 31
 *    rotation axes (6 five-fold, 10 three-fold, 15 two-fold);
 * every element within 1e-8 (matrix entries) of the truth, and the same group as the single-shape
 * path on the whole assembly. Also the continuous cases: concentric round tiles (D∞h, Kh) and
 * round tiles on a line (C∞v). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "group_check.h"
#include "mesh_soup.h"
#include "tessera/constructive.h"
#include "tessera/tessera.h"
#include "tsr_gen.h"

static tsr_device *g_cpu, *g_cl;

static void matmul(const double *a, const double *b, double *c) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

typedef struct {
  tsr_soup soup;
  tsr_tiles tiles;
  tsr_moments m;
  tsr_instancing in;
} pipeline;

static int run_pipeline(const tsr_gen_mesh *mesh, tsr_device *dev, pipeline *p) {
  tsr_error e;
  memset(p, 0, sizeof *p);
  tsr_test_soup_from_mesh(mesh, &p->soup);
  tsr_moments_options mo = {.max_order = 8};
  tsr_instancing_options io = {0};
  if (tsr_tiles_build(&p->soup, NULL, &p->tiles, &e) || tsr_tiles_measure(&p->soup, &p->tiles, dev, &e) ||
      tsr_moments_of_tiles(&p->soup, &p->tiles, &mo, dev, &p->m, &e) ||
      tsr_instancing_compute(&p->soup, &p->tiles, &p->m, &io, dev, &p->in, &e)) {
    CHECK(0, "pipeline: %s", e.message);
    return -1;
  }
  return 0;
}

static void pipeline_free(pipeline *p) {
  tsr_instancing_free(&p->in);
  tsr_moments_free(&p->m);
  tsr_tiles_free(&p->tiles);
  tsr_soup_free(&p->soup);
}

/* Distinct rotation axes by fold (rotations only; a k-fold axis counts once, with its highest
 * fold), and mirror planes. */
static void count_axes(const tsr_symmetry *s, int *mirrors, int fold_count[64]) {
  double axes[256][3];
  int fold[256], n = 0;
  *mirrors = 0;
  memset(fold_count, 0, 64 * sizeof(int));
  for (size_t i = 0; i < s->n_elements; ++i) {
    const tsr_sym_element *e = &s->elements[i];
    if (e->kind == TSR_SYM_MIRROR) ++*mirrors;
    if (e->kind != TSR_SYM_ROTATION) continue;
    int k = 0;
    for (; k < n; ++k)
      if (fabs(fabs(axes[k][0] * e->axis[0] + axes[k][1] * e->axis[1] + axes[k][2] * e->axis[2]) - 1) < 1e-9) break;
    if (k == n && n < 256) memcpy(axes[n], e->axis, sizeof axes[n]), fold[n++] = e->fold;
    else if (k < n && e->fold > fold[k]) fold[k] = e->fold;
  }
  for (int k = 0; k < n; ++k)
    if (fold[k] < 64) fold_count[fold[k]]++;
}

static void check_assembly(const char *name, tsr_rng *rng, int mirrored, tsr_device *dev) {
  tsr_gen_assembly a;
  CHECK(tsr_gen_assembly_by_name(name, &a) == TSR_GEN_OK, "%s: build", name);
  tsr_gen_mesh whole = {0};
  for (size_t i = 0; i < a.n_parts; ++i) CHECK(tsr_gen_mesh_append(&whole, &a.parts[i]) == TSR_GEN_OK, "%s: append", name);
  /* a random rigid motion, mirrored on request (then with flipped winding, as a mirrored copy) */
  double R[9], t[3] = {tsr_rng_range(rng, -50, 50), tsr_rng_range(rng, -50, 50), tsr_rng_range(rng, -50, 50)};
  tsr_rng_rotation(rng, R);
  if (mirrored) {
    for (int c = 0; c < 3; ++c) R[6 + c] = -R[6 + c];
    tsr_gen_mesh_flip(&whole);
  }
  tsr_gen_mesh_transform(&whole, R, t);
  pipeline p;
  if (run_pipeline(&whole, dev, &p)) goto out;
  CHECK(p.tiles.n_tiles == a.n_parts, "%s: %zu tiles, %zu parts", name, p.tiles.n_tiles, a.n_parts);
  tsr_symmetry s;
  tsr_constructive_stats st;
  tsr_error e;
  if (tsr_constructive_symmetry(&p.tiles, &p.in, NULL, 0, NULL, &s, &st, &e) != TSR_OK) {
    CHECK(0, "%s: constructive: %s", name, e.message);
    pipeline_free(&p);
    goto out;
  }
  tsr_test_check_group(&s, 1e-6, name);
  CHECK(!strcmp(s.group, a.symmetry.name) && s.order == a.symmetry.order, "%s%s: group %s (%d), expected %s (%d) [%s]", name,
        mirrored ? " mirrored" : "", s.group, s.order, a.symmetry.name, a.symmetry.order, st.method);
  /* every element equals one of the truth's, turned into world axes: R G R^T */
  static double truth[256][9];
  int n = tsr_gen_group_elements(&a.symmetry, truth, 256);
  CHECK(n == a.symmetry.order, "%s: truth closure", name);
  double Rt[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rt[3 * r + c] = R[3 * c + r];
  int unmatched = 0;
  double worst = 0;
  for (size_t i = 0; i < s.n_elements; ++i) {
    double best = INFINITY;
    for (int k = 0; k < n; ++k) {
      double RG[9], W[9];
      matmul(R, truth[k], RG);
      matmul(RG, Rt, W);
      double d = 0;
      for (int q = 0; q < 9; ++q) d = fmax(d, fabs(W[q] - s.elements[i].matrix[q]));
      best = fmin(best, d);
    }
    worst = fmax(worst, best);
    unmatched += best > 1e-8;
    CHECK(s.elements[i].distance <= s.tolerance, "%s: element %zu distance %.3g above the tolerance %.3g", name, i,
          s.elements[i].distance, s.tolerance);
  }
  CHECK(unmatched == 0 && (int)s.n_elements == n, "%s: %zu elements, %d off the truth (worst %.3g)", name, s.n_elements, unmatched,
        worst);
  if (!strcmp(name, "icosahedral")) { /* Fig. 4.13 */
    int mirrors, folds[64];
    count_axes(&s, &mirrors, folds);
    CHECK(mirrors == 15 && folds[5] == 6 && folds[3] == 10 && folds[2] == 15,
          "icosahedral: %d mirrors, %d five-fold, %d three-fold, %d two-fold axes (expected 15, 6, 10, 15)", mirrors, folds[5],
          folds[3], folds[2]);
  }
  /* the single-shape path on the whole gives the same group */
  tsr_symmetry single;
  tsr_symmetry_options so = {0};
  if (tsr_symmetry_detect(&p.soup, NULL, 0, NULL, NULL, 0, &so, dev, &single, &e) == TSR_OK) {
    tsr_test_check_group(&single, 1e-6, name);
    CHECK(!strcmp(single.group, s.group), "%s: single-shape path %s, constructive %s", name, single.group, s.group);
    tsr_symmetry_free(&single);
  } else {
    CHECK(0, "%s: single shape: %s", name, e.message);
  }
  printf("%s%s: %s (%d elements) from %zu tiles, %zu candidates, %zu tile tests, %s, %.4f s\n", name, mirrored ? " mirrored" : "",
         s.group, s.order, st.n_tiles, st.n_candidates, st.n_tile_tests, st.method, st.time_s);
  tsr_symmetry_free(&s);
  pipeline_free(&p);
out:
  tsr_gen_mesh_free(&whole);
  tsr_gen_assembly_free(&a);
}

/* Round tiles: a tube with caps far from exact (a 24-segment cylinder is D24h as a mesh; at a
 * tolerance above its facet error it is round). Concentric cylinders of two sizes: D∞h; a
 * cylinder and a cone on its axis: C∞v; two concentric spheres: Kh. */
static void check_round(tsr_rng *rng, tsr_device *dev) {
  struct {
    const char *label;
    const char *expect;
  } cases[] = {{"two coaxial cylinders", "Dinfh"}, {"cylinder and a 200-sided pyramid (a cone) on its axis", "Cinfv"}, {"two concentric spheres", "Kh"}};
  for (int c = 0; c < 3; ++c) {
    tsr_gen_mesh whole = {0}, a = {0}, b = {0};
    tsr_gen_symmetry sym;
    if (c == 0) {
      CHECK(tsr_gen_cylinder(200, &a, &sym, NULL) == TSR_GEN_OK, "cylinder");
      CHECK(tsr_gen_cylinder(200, &b, &sym, NULL) == TSR_GEN_OK, "cylinder");
      double S[9] = {3, 0, 0, 0, 3, 0, 0, 0, 0.2};
      tsr_gen_mesh_transform(&b, S, NULL); /* a flat wide disc around the first */
    } else if (c == 1) {
      CHECK(tsr_gen_cylinder(200, &a, &sym, NULL) == TSR_GEN_OK, "cylinder");
      CHECK(tsr_gen_pyramid(200, &b, &sym) == TSR_GEN_OK, "cone");
      double up[3] = {0, 0, 3}, I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      tsr_gen_mesh_transform(&b, I, up);
    } else {
      CHECK(tsr_gen_geodesic_sphere(4, &a, &sym, NULL) == TSR_GEN_OK, "sphere");
      CHECK(tsr_gen_geodesic_sphere(4, &b, &sym, NULL) == TSR_GEN_OK, "sphere");
      double S[9] = {3, 0, 0, 0, 3, 0, 0, 0, 3};
      tsr_gen_mesh_transform(&b, S, NULL);
    }
    tsr_gen_mesh_append(&whole, &a);
    tsr_gen_mesh_append(&whole, &b);
    double R[9], t[3] = {tsr_rng_range(rng, -9, 9), tsr_rng_range(rng, -9, 9), tsr_rng_range(rng, -9, 9)};
    tsr_rng_rotation(rng, R);
    tsr_gen_mesh_transform(&whole, R, t);
    pipeline p;
    memset(&p, 0, sizeof p);
    tsr_error e;
    tsr_test_soup_from_mesh(&whole, &p.soup);
    tsr_moments_options mo = {.max_order = 8};
    tsr_instancing_options io = {.tolerance = 2e-3}; /* above the facet error: round */
    int ok = !tsr_tiles_build(&p.soup, NULL, &p.tiles, &e) && !tsr_tiles_measure(&p.soup, &p.tiles, dev, &e) &&
             !tsr_moments_of_tiles(&p.soup, &p.tiles, &mo, dev, &p.m, &e) &&
             !tsr_instancing_compute(&p.soup, &p.tiles, &p.m, &io, dev, &p.in, &e);
    CHECK(ok, "%s: pipeline: %s", cases[c].label, e.message);
    if (ok) {
      tsr_symmetry s;
      tsr_constructive_stats st;
      tsr_constructive_options co = {.tolerance = 2e-3};
      if (tsr_constructive_symmetry(&p.tiles, &p.in, NULL, 0, &co, &s, &st, &e) == TSR_OK) {
        tsr_test_check_group(&s, co.tolerance, cases[c].label);
        CHECK(!strcmp(s.group, cases[c].expect), "%s: %s, expected %s (tile groups %s, %s) [%s]", cases[c].label, s.group,
              cases[c].expect, p.in.class_group[p.in.tiles[0].cls].group, p.in.class_group[p.in.tiles[1].cls].group, st.method);
        if (s.continuous == 1) { /* the axis is the cylinder's: R e_z */
          double want[3] = {R[2], R[5], R[8]};
          double c2 = fabs(want[0] * s.principal_axis[0] + want[1] * s.principal_axis[1] + want[2] * s.principal_axis[2]);
          CHECK(c2 > 1 - 1e-8, "%s: axis off by %.3g rad", cases[c].label, acos(fmin(1, c2)));
        }
        printf("%s: %s [%s]\n", cases[c].label, s.group, st.method);
        tsr_symmetry_free(&s);
      } else {
        CHECK(0, "%s: %s", cases[c].label, e.message);
      }
    }
    pipeline_free(&p);
    tsr_gen_mesh_free(&whole), tsr_gen_mesh_free(&a), tsr_gen_mesh_free(&b);
  }
}

/* An assembly with one part moved: the group shrinks to what still holds (pruning must not
 * keep a branch that maps the moved part onto an unmoved one). */
static void check_perturbed(const char *name, size_t part, double radial, const char *expect, int expect_order, tsr_rng *rng) {
  tsr_gen_assembly a;
  CHECK(tsr_gen_assembly_by_name(name, &a) == TSR_GEN_OK, "%s: build", name);
  double c[3], I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  tsr_gen_mesh_centroid(&a.parts[part], c);
  double n = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), shift[3] = {radial * c[0] / n, radial * c[1] / n, radial * c[2] / n};
  tsr_gen_mesh_transform(&a.parts[part], I, shift);
  tsr_gen_mesh whole = {0};
  for (size_t i = 0; i < a.n_parts; ++i) tsr_gen_mesh_append(&whole, &a.parts[i]);
  double R[9], t[3] = {tsr_rng_range(rng, -5, 5), tsr_rng_range(rng, -5, 5), tsr_rng_range(rng, -5, 5)};
  tsr_rng_rotation(rng, R);
  tsr_gen_mesh_transform(&whole, R, t);
  pipeline p;
  if (!run_pipeline(&whole, g_cpu, &p)) {
    tsr_symmetry s;
    tsr_constructive_stats st;
    tsr_error e;
    if (tsr_constructive_symmetry(&p.tiles, &p.in, NULL, 0, NULL, &s, &st, &e) == TSR_OK) {
      tsr_test_check_group(&s, 1e-6, name);
      CHECK(!strcmp(s.group, expect) && s.order == expect_order, "%s with part %zu moved: %s (%d), expected %s (%d)", name, part,
            s.group, s.order, expect, expect_order);
      printf("%s, part %zu moved by %g: %s (%d elements), %zu candidates\n", name, part, radial, s.group, s.order, st.n_candidates);
      tsr_symmetry_free(&s);
    } else {
      CHECK(0, "%s perturbed: %s", name, e.message);
    }
    pipeline_free(&p);
  }
  tsr_gen_mesh_free(&whole);
  tsr_gen_assembly_free(&a);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_error e;
  tsr_device_options c = {.kind = TSR_DEVICE_CPU}, a = {.kind = TSR_DEVICE_AUTO};
  CHECK(tsr_device_open(&c, &g_cpu, &e) == TSR_OK && tsr_device_open(&a, &g_cl, &e) == TSR_OK, "devices: %s", e.message);
  const char *names[] = {"pliers", "three_spheres", "icosahedral"};
  for (int i = 0; i < 3; ++i)
    for (int trial = 0; trial < 3; ++trial) check_assembly(names[i], &rng, trial == 2, trial ? g_cpu : g_cl);
  check_round(&rng, g_cpu);
  /* a cone moved outward: only the stabilizer of its vertex in Ih is left, C5v */
  check_perturbed("icosahedral", 0, 0.05, "C5v", 10, &rng);
  /* a handle of the pliers moved away from the head: nothing is left */
  check_perturbed("pliers", 1, 0.05, "C1", 1, &rng);
  /* a sphere moved outward: the mirror z = 0 through the three centres stays, and the mirror
   * through the moved sphere's centre and the axis */
  check_perturbed("three_spheres", 0, 0.05, "C2v", 4, &rng);
  tsr_device_close(g_cpu);
  tsr_device_close(g_cl);
  return tsr_test_finish();
}
