/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera's symmetry group of every solid of the catalogue (bench/gen/
 * catalogue_solids.c), moved by a random rigid motion and rounded to 4..7 significant digits,
 * must equal the group the independent brute force (brute_group.c) finds at the rounding
 * rule's tolerance (see catalogue_case.h). Fails on any mismatch.
 *
 * To stay under a minute in Release, each entry runs at one digit count (4 + (index + seed) % 4,
 * so every digit count is covered and a new seed moves the pairing) and the n-gonal families are
 * sampled: n in {3, 4, 5, 6, 7, 8, 12, 17, 31, 64} for prisms, antiprisms and pyramids,
 * {3, 4, 5, 6, 7, 8, 12, 31, 40} for tubes; every Platonic, Archimedean and geodesic entry runs.
 * TESSERA_GROUP_CATALOGUE_FULL=1 (CMake option TESSERA_GROUP_CATALOGUE_FULL) runs every entry at
 * all four digit counts (what bench_group_catalogue measures; tube99 and tube100 there: the
 * faceted-tube rule of host/symmetry/symmetry.c, enter_faceted). Also checked: the brute force's
 * group on the rounded mesh equals its group on the exact mesh whenever 4 x rounding <
 * tolerance (each exact symmetry then still holds within the tolerance), so the expectation
 * itself is sound.
 *
 * Asserted (catalogue_case.h): rounding below a quarter of the tolerance (the rounding rule), and,
 * with 4 significant digits (rounding 1.2e-4 .. 2.8e-4 of the diagonal, above even 1e-4 / 4),
 * every case whose rounded mesh still has the exact group on its vertices within 1e-4 (the brute
 * force says so; d_A, vertex to surface, then passes every exact element too). The other 4-digit
 * cases lost their symmetry to the rounding at that tolerance: their group depends on how
 * distances are measured (vertex displacement in the brute force, d_A in tessera), so their group
 * is not asserted; what is asserted for them is that tessera's group holds every element the
 * brute force finds at HALF the tolerance (each moves every vertex onto a vertex within ε/2, so
 * its d_A is within ε/2 too: tessera must not miss it), or is a larger verified group (tessera
 * reports the largest verified subgroup, which need not hold them).
 *
 * Near the origin (TSR_GEN_MOTION_NEAR, bench/gen/tsr_gen.h: the shape written about its own
 * centre, every coordinate in [-1, 1], like a 4-digit sphere `0.4472 0.2236 0`): every
 * sampled entry (FULL: every entry) also runs with 4 significant digits, where the rounding is
 * 1.6-3.2e-5 of the diagonal, about a quarter of 1e-4, and tessera must give the EXACT group
 * (the brute force's on the unrounded mesh) at 1e-4, whatever the brute force finds on the
 * rounded vertices. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "catalogue_case.h"
#include "check.h"
#include "tsr_gen.h"

static int sampled(const char *name) {
  static const char *const families[] = {"prism", "antiprism", "pyramid", "tube"};
  static const int polygon[] = {3, 4, 5, 6, 7, 8, 12, 17, 31, 64};
  static const int tube[] = {3, 4, 5, 6, 7, 8, 12, 31, 40};
  for (int f = 0; f < 4; ++f) {
    size_t l = strlen(families[f]);
    if (strncmp(name, families[f], l) || name[l] < '0' || name[l] > '9') continue;
    int n = atoi(name + l);
    const int *list = f == 3 ? tube : polygon, len = f == 3 ? 9 : 10;
    for (int k = 0; k < len; ++k)
      if (list[k] == n) return 1;
    return 0;
  }
  return 1;
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  const char *full_env = getenv("TESSERA_GROUP_CATALOGUE_FULL");
  int full = full_env && !strcmp(full_env, "1");
  tsr_device_options o = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  tsr_error e;
  CHECK(tsr_device_open(&o, &dev, &e) == TSR_OK, "device: %s", e.message);
  int cases = 0, passes = 0, edge = 0, near_cases = 0, near_exact = 0;
  for (size_t idx = 0; dev && idx < tsr_gen_solids_count(); ++idx) {
    tsr_gen_mesh m;
    tsr_gen_solid_info info;
    CHECK(tsr_gen_solids_entry(idx, &m, &info) == TSR_GEN_OK, "catalogue entry %zu does not build", idx);
    tsr_gen_mesh_free(&m);
    if (!full && !sampled(info.name)) continue;
    /* near the origin, 4 digits: the exact group */
    catalogue_case n;
    int rc_near = catalogue_case_run(idx, 4, seed, TSR_GEN_MOTION_NEAR, dev, &n);
    ++near_cases;
    CHECK(rc_near == 0, "%s", n.error);
    if (!rc_near) {
      CHECK(n.group_ok, "%s near the origin with 4 digits: %s (%d): %s", n.name, n.got, n.got_order, n.group_why);
      near_exact += n.got_exact;
      CHECK(n.tolerance == 1e-4, "%s near the origin with 4 digits: tolerance %.0e, expected 1e-4 (rounding %.2e)", n.name,
            n.tolerance, n.rounding);
      CHECK(n.got_exact, "%s near the origin with 4 digits (rounding %.2e, tolerance %.0e): tessera %s (%d), exact group %s (%d); the brute force on the rounded mesh: %s (%d)",
            n.name, n.rounding, n.tolerance, n.got, n.got_order, n.exact, n.exact_order, n.expected, n.expected_order);
    }
    for (int digits = 4; digits <= 7; ++digits) {
      if (!full && digits != 4 + (int)((idx + seed) % 4)) continue;
      catalogue_case c;
      int rc = catalogue_case_run(idx, digits, seed, TSR_GEN_MOTION_FAR, dev, &c);
      ++cases;
      CHECK(rc == 0, "%s", c.error);
      if (rc) continue;
      CHECK(c.group_ok, "%s with %d digits (tolerance %.0e): %s (%d): %s", c.name, digits, c.tolerance, c.got, c.got_order,
            c.group_why);
      if (!c.asserted) { /* the rounding broke the exact symmetry at this tolerance */
        ++edge;
        /* still: every element that survives on the vertices within half the tolerance, unless
         * tessera reports a larger verified group (the reported group is the largest verified
         * subgroup, which need not hold those elements: seed 0x71feb7d78f7d75dd, geodesic_oct_f1
         * gives O (24) against the brute force's 4 elements at half the tolerance) */
        CHECK(c.contained == 1 || (c.contained == 0 && c.got_order > c.half_order),
              "%s with %d digits (rounding %.2e, tolerance %.0e): tessera %s (%d) lacks an element of the brute force's %d at half the tolerance%s",
              c.name, digits, c.rounding, c.tolerance, c.got, c.got_order, c.half_order, c.contained < 0 ? " (tessera: continuous)" : "");
        continue;
      }
      passes += c.pass;
      CHECK(c.pass, "%s with %d digits (rounding %.2e, tolerance %.0e): tessera %s (%d), brute force %s (%d)", c.name,
            digits, c.rounding, c.tolerance, c.got, c.got_order, c.expected, c.expected_order);
      CHECK(!(4 * c.rounding < c.tolerance) || (!strcmp(c.exact, c.expected) && c.exact_order == c.expected_order),
            "%s with %d digits: brute force %s (%d) on the rounded mesh, %s (%d) on the exact one", c.name, digits,
            c.expected, c.expected_order, c.exact, c.exact_order);
    }
  }
  printf("test_group_catalogue: %d / %d asserted cases pass (%s); %d more cases (4 significant digits) lost their\n"
         "  exact group to the rounding at the tolerance: only their elements at half the tolerance are asserted\n",
         passes, cases - edge, full ? "full catalogue" : "sampled", edge);
  printf("test_group_catalogue: near the origin with 4 significant digits, the exact group in %d / %d cases\n", near_exact,
         near_cases);
  tsr_device_close(dev);
  return tsr_test_finish();
}
