/* SPDX-License-Identifier: GPL-3.0-or-later */
/* One case of the symmetry-group catalogue: see catalogue_case.h. */
#include "catalogue_case.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute_group.h"
#include "mesh_soup.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"
#include "tsr_gen.h"
#include "util.h"

int catalogue_case_run(size_t index, int digits, uint64_t seed, tsr_gen_motion motion, tsr_device *device,
                       catalogue_case *c) {
  memset(c, 0, sizeof *c);
  c->digits = digits, c->seed = seed, c->motion = motion;
  tsr_gen_mesh exact = {0}, moved = {0};
  tsr_gen_solid_info info;
  if (tsr_gen_solids_entry(index, &exact, &info)) {
    snprintf(c->error, sizeof c->error, "catalogue entry %zu does not build", index);
    return -1;
  }
  snprintf(c->name, sizeof c->name, "%s", info.name);
  snprintf(c->family, sizeof c->family, "%s", info.family);
  c->n_vertices = exact.n_vertices, c->n_triangles = exact.n_triangles;
  int rc = -1;
  brute_group g = {0};
  if (brute_group_find(exact.positions, exact.n_vertices, exact.triangles, exact.n_triangles,
                       1e-9 * tsr_gen_mesh_diagonal(&exact), &g)) {
    snprintf(c->error, sizeof c->error, "%s: brute force failed on the exact mesh", c->name);
    goto done;
  }
  snprintf(c->exact, sizeof c->exact, "%s", g.name);
  c->exact_order = g.order;
  brute_group_free(&g);

  /* random rigid motion, then rounding */
  if (tsr_gen_solids_moved(index, digits, seed, motion, &moved, NULL, &c->rounding)) {
    snprintf(c->error, sizeof c->error, "%s: the rounded case does not build", c->name);
    goto done;
  }
  const double diag = tsr_gen_mesh_diagonal(&moved);
  c->tolerance = c->rounding < 1e-6 / 4 ? 1e-6 : 1e-4;

  double t0 = tsr_now();
  if (brute_group_find(moved.positions, moved.n_vertices, moved.triangles, moved.n_triangles, c->tolerance * diag, &g)) {
    snprintf(c->error, sizeof c->error, "%s: brute force failed on the rounded mesh", c->name);
    goto done;
  }
  c->brute_s = tsr_now() - t0;
  snprintf(c->expected, sizeof c->expected, "%s", g.name);
  c->expected_order = g.order;
  c->expected_closed = g.closed;
  /* the rounding rule's premise (rounding below a quarter of the tolerance: every exact symmetry holds
   * within the tolerance); or, above it (4 digits at 1e-4), the brute force shows that it still
   * holds on the rounded vertices: each element of the exact group moves every vertex onto a
   * vertex within the tolerance, so d_A (vertex to surface, never more than vertex to vertex)
   * passes it too, and the exact group is the answer */
  c->asserted = g.closed && (c->rounding < c->tolerance / 4 || (!strcmp(g.name, c->exact) && g.order == c->exact_order));
  brute_group_free(&g);
  brute_group half = {0};
  if (brute_group_find(moved.positions, moved.n_vertices, moved.triangles, moved.n_triangles, 0.5 * c->tolerance * diag, &half)) {
    snprintf(c->error, sizeof c->error, "%s: brute force failed on the rounded mesh at half the tolerance", c->name);
    goto done;
  }
  c->half_order = half.order;

  /* the library, as `tessera symmetry` runs it */
  tsr_soup soup;
  tsr_test_soup_from_mesh(&moved, &soup);
  tsr_tiles tiles = {0};
  tsr_symmetry sym = {0};
  tsr_error e;
  tsr_symmetry_options so = {.tolerance = c->tolerance};
  t0 = tsr_now();
  if (tsr_tiles_build(&soup, NULL, &tiles, &e) ||
      tsr_symmetry_detect(&soup, NULL, 0, tiles.degenerate, NULL, 0, &so, device, &sym, &e)) {
    snprintf(c->error, sizeof c->error, "%.31s: tessera failed: %.100s", c->name, e.message);
  } else {
    c->library_s = tsr_now() - t0;
    snprintf(c->got, sizeof c->got, "%s", sym.group);
    c->got_order = sym.order;
    c->pass = !strcmp(c->got, c->expected) && c->got_order == c->expected_order;
    c->got_exact = !strcmp(c->got, c->exact) && c->got_order == c->exact_order;
    c->group_ok = sym.continuous || (sym.closed && sym.order == (int)sym.n_elements &&
                                     !tsr_symmetry_check_group(sym.elements, sym.n_elements, 2 * fmax(1e-6, 2 * c->tolerance),
                                                               sym.group, c->group_why, sizeof c->group_why));
    c->contained = sym.continuous ? -1 : 1;
    for (int k = 0; k < half.order && c->contained == 1; ++k) {
      int found = 0;
      for (size_t i = 0; i < sym.n_elements && !found; ++i) {
        double worst = 0;
        for (int q = 0; q < 9; ++q) worst = fmax(worst, fabs(sym.elements[i].matrix[q] - half.elements[k][q]));
        found = worst < 0.02;
      }
      c->contained = found;
    }
    rc = 0;
  }
  tsr_symmetry_free(&sym);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  brute_group_free(&half);
done:
  tsr_gen_mesh_free(&exact);
  tsr_gen_mesh_free(&moved);
  return rc;
}
