/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_group_catalogue: tessera's symmetry groups on the solids catalogue against
 * an independent brute force (tests/brute_group.c). For every catalogue entry
 * (bench/gen/catalogue_solids.c) and 4, 5, 6, 7 significant digits: a random rigid motion, the
 * coordinates rounded as a file written with that many digits holds them, the tolerance by the
 * rounding rule (1e-6 when the rounding is below a quarter of it, else 1e-4), the brute force's
 * group (expected) and tessera's (got). One line per case, then passes per family.
 *
 *   bench_group_catalogue [--seed S] [--digits D] [--only SUBSTRING] [--device cpu|auto]
 *                         [--near] [--failures]   (print only the failing cases)
 * --near: the shapes stay centred near the origin (TSR_GEN_MOTION_NEAR, bench/gen/tsr_gen.h)
 * instead of being translated by up to a diagonal per axis.
 * The seed is printed; --seed replays a run. Exit status 0 (a benchmark measures, it does not
 * assert; tests/test_group_catalogue.c asserts). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "catalogue_case.h"
#include "tsr_gen.h"

#define MAX_FAMILIES 16

int main(int argc, char **argv) {
  uint64_t seed = ((uint64_t)time(NULL) << 20) ^ (uint64_t)getpid();
  int only_digits = 0, failures_only = 0;
  tsr_gen_motion motion = TSR_GEN_MOTION_FAR;
  const char *only = NULL;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--seed") && i + 1 < argc) seed = strtoull(argv[++i], NULL, 0);
    else if (!strcmp(argv[i], "--digits") && i + 1 < argc) only_digits = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!strcmp(argv[i], "--failures")) failures_only = 1;
    else if (!strcmp(argv[i], "--near")) motion = TSR_GEN_MOTION_NEAR;
    else if (!strcmp(argv[i], "--device") && i + 1 < argc) {
      ++i;
      if (!strcmp(argv[i], "auto")) dopt.kind = TSR_DEVICE_AUTO;
      else if (strcmp(argv[i], "cpu")) {
        fprintf(stderr, "bench_group_catalogue: --device expects cpu or auto\n");
        return 2;
      }
    } else {
      fprintf(stderr, "usage: bench_group_catalogue [--seed S] [--digits D] [--only SUBSTRING] [--device cpu|auto] [--near] [--failures]\n");
      return 2;
    }
  }
  tsr_device *dev = NULL;
  tsr_error e;
  if (tsr_device_open(&dopt, &dev, &e)) {
    fprintf(stderr, "bench_group_catalogue: %s\n", e.message);
    return 1;
  }
  printf("# bench_group_catalogue --seed %llu%s   device: %s\n", (unsigned long long)seed,
         motion == TSR_GEN_MOTION_NEAR ? " --near" : "", tsr_device_description(dev));
  printf("# %-28s %-11s %6s %9s %9s %-7s %-11s %-11s %-4s %8s %8s\n", "name", "family", "digits", "rounding", "tolerance",
         "exact", "expected", "got", "ok", "brute_s", "tessera_s");
  char families[MAX_FAMILIES][16];
  /* per family and per digit count (index 4..7): cases, passes, cases whose rounded mesh keeps
   * the exact group at the chosen tolerance, and passes among those */
  int fam_total[MAX_FAMILIES] = {0}, fam_pass[MAX_FAMILIES] = {0}, fam_exact[MAX_FAMILIES] = {0}, n_fam = 0;
  int fam_exact_pass[MAX_FAMILIES] = {0}, dig_total[8] = {0}, dig_pass[8] = {0}, dig_exact[8] = {0}, dig_exact_pass[8] = {0};
  int got_exact = 0, dig_got_exact[8] = {0};
  int total = 0, passed = 0, errors = 0, edge = 0, fam_asserted[MAX_FAMILIES] = {0}, dig_asserted[8] = {0};
  double brute_s = 0, lib_s = 0;
  for (size_t idx = 0; idx < tsr_gen_solids_count(); ++idx) {
    tsr_gen_solid_info info;
    tsr_gen_mesh m;
    if (tsr_gen_solids_entry(idx, &m, &info)) {
      printf("entry %zu: does not build\n", idx);
      ++errors;
      continue;
    }
    tsr_gen_mesh_free(&m);
    if (only && !strstr(info.name, only)) continue;
    for (int digits = 4; digits <= 7; ++digits) {
      if (only_digits && digits != only_digits) continue;
      catalogue_case c;
      int rc = catalogue_case_run(idx, digits, seed, motion, dev, &c);
      int f = 0;
      while (f < n_fam && strcmp(families[f], c.family)) ++f;
      if (f == n_fam && n_fam < MAX_FAMILIES) snprintf(families[n_fam++], 16, "%s", c.family);
      if (f >= MAX_FAMILIES) f = MAX_FAMILIES - 1;
      ++total, ++fam_total[f];
      if (rc) {
        ++errors;
        printf("  %-28s %6d ERROR %s\n", c.name, digits, c.error);
        continue;
      }
      int kept = !strcmp(c.exact, c.expected) && c.exact_order == c.expected_order;
      if (!c.asserted) ++edge;
      passed += c.pass && c.asserted, fam_pass[f] += c.pass && c.asserted, fam_asserted[f] += c.asserted;
      fam_exact[f] += kept, fam_exact_pass[f] += kept && c.pass;
      ++dig_total[digits], dig_pass[digits] += c.pass && c.asserted, dig_exact[digits] += kept;
      dig_exact_pass[digits] += kept && c.pass, dig_asserted[digits] += c.asserted;
      brute_s += c.brute_s, lib_s += c.library_s;
      got_exact += c.got_exact, dig_got_exact[digits] += c.got_exact;
      if (failures_only && c.pass) continue;
      char ex[24], got[24];
      snprintf(ex, sizeof ex, "%s(%d)", c.expected, c.expected_order);
      snprintf(got, sizeof got, "%s(%d)", c.got, c.got_order);
      printf("  %-28s %-11s %6d %9.2e %9.0e %-7s %-11s %-11s %-4s %8.3f %8.3f\n", c.name, c.family, digits, c.rounding,
             c.tolerance, c.exact, ex, got, c.asserted ? (c.pass ? "pass" : "FAIL") : (c.pass ? "edge=" : "edge!"),
             c.brute_s, c.library_s);
      fflush(stdout);
    }
  }
  printf("# summary (seed %llu): %d / %d asserted cases pass; %d edge cases (rounding >= tolerance / 4: not asserted;\n"
         "#   'edge=' tessera agrees with the brute force, 'edge!' it does not); %d errors; brute force %.1f s, tessera %.1f s\n",
         (unsigned long long)seed, passed, total - edge - errors, edge, errors, brute_s, lib_s);
  printf("# tessera gives the exact (unrounded) group in %d / %d cases (4 digits: %d / %d, 5: %d / %d, 6: %d / %d, 7: %d / %d)\n",
         got_exact, total - errors, dig_got_exact[4], dig_total[4], dig_got_exact[5], dig_total[5], dig_got_exact[6],
         dig_total[6], dig_got_exact[7], dig_total[7]);
  printf("# kept = the brute force finds the exact (unrounded) group on the rounded mesh at the chosen tolerance\n");
  printf("# %-12s %6s %9s %6s %6s %10s\n", "family", "cases", "asserted", "pass", "kept", "pass&kept");
  for (int f = 0; f < n_fam; ++f)
    printf("# %-12s %6d %9d %6d %6d %10d\n", families[f], fam_total[f], fam_asserted[f], fam_pass[f], fam_exact[f],
           fam_exact_pass[f]);
  for (int d = 4; d <= 7; ++d)
    if (dig_total[d])
      printf("# %-12s %6d %9d %6d %6d %10d\n", d == 4 ? "4 digits" : d == 5 ? "5 digits" : d == 6 ? "6 digits" : "7 digits",
             dig_total[d], dig_asserted[d], dig_pass[d], dig_exact[d], dig_exact_pass[d]);
  tsr_device_close(dev);
  return 0;
}
