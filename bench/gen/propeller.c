/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Chiral propellers: n blades on a hub, as one closed edge-connected mesh.
 *
 * Construction: a star-shaped cross-section (radius per angular sample: hub 0.35, blade tips 1)
 * is swept along z in [-h, h] while turning uniformly by TWIST radians, which makes every blade a
 * strip of a helicoid (a constant-pitch propeller blade). The twist removes every mirror: a mirror
 * containing the axis reverses the sense of the twist, and one perpendicular to it (or any
 * rotoreflection) maps level z to -z, where the section has turned the other way.
 *   Dn: the section is symmetric about each blade's centre line, and both ends are closed by equal
 *       flat fans, so the half-turn about the x axis (blade 0's centre line at z = 0) maps vertex
 *       (level i, sample j) to (level L-i, sample -j): a symmetry.
 *   Cn: the section is lopsided (a steep leading edge, a long trailing slope — no reflection of the
 *       sample sequence maps it onto itself, since the single tip sample would have to stay put)
 *       and the bottom is closed by a cone instead of a flat fan, so nothing maps top to bottom.
 * Side quads are split along the diagonal (i,j)-(i+1,j+1); both the n-fold rotation and the
 * half-turn above map that diagonal choice onto itself. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

enum { SAMPLES_PER_BLADE = 12, LEVELS = 6 };
#define HALF_HEIGHT 0.3
#define TWIST 0.5
#define CONE_DEPTH 0.2

/* Dihedral section: radius by the distance (in samples) to the blade's centre line. */
static const double symmetric_profile[7] = {1.0, 0.93, 0.72, 0.45, 0.35, 0.35, 0.35};
/* Cyclic section, sample 0 = tip: long trailing slope, then hub, then a steep leading edge. */
static const double lopsided_profile[SAMPLES_PER_BLADE] = {1.0,  0.97, 0.88, 0.74, 0.58, 0.44,
                                                           0.35, 0.35, 0.35, 0.35, 0.50, 0.82};

static int propeller(int n, int cyclic, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || n < 2 || n > 1000) return TSR_GEN_EARG;
  const int m = SAMPLES_PER_BLADE, around = n * m;
  tsr_gen_builder b = {0};
  for (int i = 0; i <= LEVELS; ++i) {
    double z = -HALF_HEIGHT + 2.0 * HALF_HEIGHT * i / LEVELS;
    double turn = TWIST * z / (2.0 * HALF_HEIGHT);
    for (int j = 0; j < around; ++j) {
      int k = j % m;
      double r = cyclic ? lopsided_profile[k] : symmetric_profile[k < m - k ? k : m - k];
      double a = 2.0 * M_PI * j / around + turn;
      tsr_gen_builder_vertex(&b, r * cos(a), r * sin(a), z);
    }
  }
  for (int i = 0; i < LEVELS; ++i)
    for (int j = 0; j < around; ++j) {
      uint32_t v00 = (uint32_t)(i * around + j), v01 = (uint32_t)(i * around + (j + 1) % around);
      uint32_t v10 = v00 + (uint32_t)around, v11 = v01 + (uint32_t)around;
      tsr_gen_builder_triangle(&b, v00, v01, v11);
      tsr_gen_builder_triangle(&b, v00, v11, v10);
    }
  uint32_t top_ring = (uint32_t)(LEVELS * around);
  uint32_t top = tsr_gen_builder_vertex(&b, 0, 0, HALF_HEIGHT);
  uint32_t bottom = tsr_gen_builder_vertex(&b, 0, 0, cyclic ? -HALF_HEIGHT - CONE_DEPTH : -HALF_HEIGHT);
  for (int j = 0; j < around; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % around);
    tsr_gen_builder_triangle(&b, top_ring + j0, top_ring + j1, top);
    tsr_gen_builder_triangle(&b, j1, j0, bottom);
  }
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  char name[8];
  snprintf(name, sizeof name, cyclic ? "C%d" : "D%d", n);
  tsr_gen_symmetry_init(sym, name, cyclic ? n : 2 * n);
  double cn[9], zaxis[3] = {0, 0, 1};
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / n, cn);
  tsr_gen_symmetry_add(sym, cn);
  if (!cyclic) {
    static const double C2_X[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    tsr_gen_symmetry_add(sym, C2_X);
  }
  return TSR_GEN_OK;
}

int tsr_gen_propeller_cyclic(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym) { return propeller(n, 1, out, sym); }

int tsr_gen_propeller_dihedral(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym) { return propeller(n, 0, out, sym); }
