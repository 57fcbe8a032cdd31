/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Exact polyhedra with known point groups: the five Platonic solids and the snub cube (from the
 * convex hull of their standard vertex coordinates, e.g. H. S. M. Coxeter, Regular Polytopes,
 * 1973, and, for the snub cube, the tribonacci-constant coordinates listed in its Wikipedia
 * article), and the n-gonal prisms, antiprisms and pyramids (built directly).
 *
 * Groups are given by generators in the frames documented in tsr_gen.h. Notation: P is the
 * cyclic coordinate permutation (x,y,z) -> (y,z,x), a 3-fold rotation about (1,1,1). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

static const double PERMUTE_XYZ[9] = {0, 1, 0, 0, 0, 1, 1, 0, 0}; /* (x,y,z) -> (y,z,x) */
static const double C2_Z[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double C4_Z[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
static const double INVERSION[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1};
static const double SWAP_XY[9] = {0, 1, 0, 1, 0, 0, 0, 0, 1}; /* mirror x = y */
static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
static const double MIRROR_Y[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double C2_X[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};

#define PHI 1.6180339887498948482

/* Hull of `points`, scaled to circumradius 1 (the largest |p| becomes 1), then centred. */
static int hull_solid(double *points, size_t n, tsr_gen_mesh *out) {
  double r = 0.0;
  for (size_t i = 0; i < n; ++i)
    r = fmax(r, sqrt(points[3 * i] * points[3 * i] + points[3 * i + 1] * points[3 * i + 1] +
                     points[3 * i + 2] * points[3 * i + 2]));
  for (size_t i = 0; i < 3 * n; ++i) points[i] /= r;
  int rc = tsr_gen_convex_hull(points, n, 1e-9, out);
  if (rc) return rc;
  tsr_gen_mesh_center(out);
  return TSR_GEN_OK;
}

static void icosahedral_group(tsr_gen_symmetry *sym) {
  tsr_gen_symmetry_init(sym, "Ih", 120);
  double c5[9], axis[3] = {0.0, 1.0, PHI};
  tsr_gen_mat_rotation(axis, 2.0 * M_PI / 5.0, c5);
  tsr_gen_symmetry_add(sym, PERMUTE_XYZ);
  tsr_gen_symmetry_add(sym, C2_Z);
  tsr_gen_symmetry_add(sym, c5);
  tsr_gen_symmetry_add(sym, INVERSION);
}

static void octahedral_group(tsr_gen_symmetry *sym) {
  tsr_gen_symmetry_init(sym, "Oh", 48);
  tsr_gen_symmetry_add(sym, C4_Z);
  tsr_gen_symmetry_add(sym, PERMUTE_XYZ);
  tsr_gen_symmetry_add(sym, INVERSION);
}

int tsr_gen_tetrahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  double p[12] = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
  int rc = hull_solid(p, 4, out);
  if (rc) return rc;
  tsr_gen_symmetry_init(sym, "Td", 24);
  tsr_gen_symmetry_add(sym, PERMUTE_XYZ);
  tsr_gen_symmetry_add(sym, C2_Z);
  tsr_gen_symmetry_add(sym, SWAP_XY);
  return TSR_GEN_OK;
}

int tsr_gen_cube(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  double p[24];
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) p[3 * i + k] = (i >> k) & 1 ? 1.0 : -1.0;
  int rc = hull_solid(p, 8, out);
  if (rc) return rc;
  octahedral_group(sym);
  return TSR_GEN_OK;
}

int tsr_gen_octahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  double p[18] = {0};
  for (int i = 0; i < 6; ++i) p[3 * i + i / 2] = (i & 1) ? -1.0 : 1.0;
  int rc = hull_solid(p, 6, out);
  if (rc) return rc;
  octahedral_group(sym);
  return TSR_GEN_OK;
}

/* The three cyclic permutations of (0, ±a, ±b): 12 points appended at p. */
static size_t cyclic_family(double a, double b, double *p) {
  size_t n = 0;
  for (int shift = 0; shift < 3; ++shift)
    for (int s = 0; s < 4; ++s) {
      double base[3] = {0.0, (s & 1) ? -a : a, (s & 2) ? -b : b};
      for (int k = 0; k < 3; ++k) p[3 * n + (k + shift) % 3] = base[k];
      ++n;
    }
  return n;
}

int tsr_gen_icosahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  double p[36];
  cyclic_family(1.0, PHI, p);
  int rc = hull_solid(p, 12, out);
  if (rc) return rc;
  icosahedral_group(sym);
  return TSR_GEN_OK;
}

int tsr_gen_dodecahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  double p[60];
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) p[3 * i + k] = (i >> k) & 1 ? 1.0 : -1.0;
  cyclic_family(PHI, 1.0 / PHI, p + 24);
  int rc = hull_solid(p, 20, out);
  if (rc) return rc;
  icosahedral_group(sym);
  return TSR_GEN_OK;
}

int tsr_gen_snub_cube(tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (!out) return TSR_GEN_EARG;
  /* Tribonacci constant: the real root of t^3 = t^2 + t + 1. */
  const double t = (1.0 + cbrt(19.0 + 3.0 * sqrt(33.0)) + cbrt(19.0 - 3.0 * sqrt(33.0))) / 3.0;
  const double magnitude[3] = {1.0, 1.0 / t, t};
  /* The six permutations of three slots with their parities. */
  static const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {1, 0, 2}, {0, 2, 1}, {2, 1, 0}};
  double p[72];
  size_t n = 0;
  for (int q = 0; q < 6; ++q) {
    int odd_perm = q >= 3;
    for (int s = 0; s < 8; ++s) {
      int plus = 3 - ((s & 1) + ((s >> 1) & 1) + ((s >> 2) & 1));
      /* Even permutations take an even number of + signs, odd ones an odd number: the other
       * half of the sign choices is the mirror-image snub cube. */
      if ((plus & 1) != odd_perm) continue;
      for (int k = 0; k < 3; ++k) p[3 * n + k] = ((s >> k) & 1 ? -1.0 : 1.0) * magnitude[perms[q][k]];
      ++n;
    }
  }
  if (n != 24) return TSR_GEN_EFAIL;
  int rc = hull_solid(p, 24, out);
  if (rc) return rc;
  tsr_gen_symmetry_init(sym, "O", 24);
  tsr_gen_symmetry_add(sym, C4_Z);
  tsr_gen_symmetry_add(sym, PERMUTE_XYZ);
  return TSR_GEN_OK;
}

/* ---- n-gonal families -------------------------------------------------------------------- */
static uint32_t ring(tsr_gen_builder *b, int n, double phase, double z) {
  uint32_t first = (uint32_t)b->mesh.n_vertices;
  for (int k = 0; k < n; ++k) {
    double a = 2.0 * M_PI * (k + phase) / n;
    tsr_gen_builder_vertex(b, cos(a), sin(a), z);
  }
  return first;
}

/* Fan cap over ring [first, first+n): seen from +z when `up`, else from -z. */
static int cap(tsr_gen_builder *b, uint32_t first, int n, int up) {
  uint32_t *c = malloc((size_t)n * sizeof *c);
  if (!c) return -1;
  for (int k = 0; k < n; ++k) c[k] = first + (uint32_t)(up ? k : n - 1 - k);
  tsr_gen_builder_fan(b, (size_t)n, c);
  free(c);
  return 0;
}

int tsr_gen_prism(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || n < 3 || n > 9999) return TSR_GEN_EARG;
  tsr_gen_builder b = {0};
  const double half = 0.8;
  uint32_t bot = ring(&b, n, 0.0, -half), top = ring(&b, n, 0.0, half);
  for (int k = 0; k < n; ++k) {
    uint32_t k1 = (uint32_t)((k + 1) % n);
    tsr_gen_builder_quad(&b, bot + (uint32_t)k, bot + k1, top + k1, top + (uint32_t)k);
  }
  if (cap(&b, top, n, 1) || cap(&b, bot, n, 0)) b.failed = 1;
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  char name[8];
  snprintf(name, sizeof name, "D%dh", n);
  tsr_gen_symmetry_init(sym, name, 4 * n);
  double cn[9], zaxis[3] = {0, 0, 1};
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / n, cn);
  tsr_gen_symmetry_add(sym, cn);
  tsr_gen_symmetry_add(sym, C2_X);
  tsr_gen_symmetry_add(sym, MIRROR_Z);
  return TSR_GEN_OK;
}

int tsr_gen_antiprism(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || n < 3 || n > 9999) return TSR_GEN_EARG;
  tsr_gen_builder b = {0};
  const double half = 0.5;
  uint32_t top = ring(&b, n, 0.0, half), bot = ring(&b, n, 0.5, -half);
  for (int k = 0; k < n; ++k) {
    uint32_t k0 = (uint32_t)k, k1 = (uint32_t)((k + 1) % n);
    /* Bottom corner k sits at angle (k + 1/2) * 2pi/n, between top corners k and k+1. */
    tsr_gen_builder_triangle(&b, top + k0, bot + k0, top + k1);
    tsr_gen_builder_triangle(&b, bot + k0, bot + k1, top + k1);
  }
  if (cap(&b, top, n, 1) || cap(&b, bot, n, 0)) b.failed = 1;
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  char name[8];
  snprintf(name, sizeof name, "D%dd", n);
  tsr_gen_symmetry_init(sym, name, 4 * n);
  double cn[9], c2[9], zaxis[3] = {0, 0, 1};
  double c2axis[3] = {cos(M_PI / (2.0 * n)), sin(M_PI / (2.0 * n)), 0.0};
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / n, cn);
  tsr_gen_mat_rotation(c2axis, M_PI, c2);
  tsr_gen_symmetry_add(sym, cn);
  tsr_gen_symmetry_add(sym, c2);
  tsr_gen_symmetry_add(sym, MIRROR_Y);
  return TSR_GEN_OK;
}

int tsr_gen_pyramid(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || n < 3 || n > 9999) return TSR_GEN_EARG;
  tsr_gen_builder b = {0};
  uint32_t base = ring(&b, n, 0.0, 0.0);
  uint32_t apex = tsr_gen_builder_vertex(&b, 0.0, 0.0, 1.2);
  for (int k = 0; k < n; ++k)
    tsr_gen_builder_triangle(&b, base + (uint32_t)k, base + (uint32_t)((k + 1) % n), apex);
  if (cap(&b, base, n, 0)) b.failed = 1;
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  char name[8];
  snprintf(name, sizeof name, "C%dv", n);
  tsr_gen_symmetry_init(sym, name, 2 * n);
  double cn[9], zaxis[3] = {0, 0, 1};
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / n, cn);
  tsr_gen_symmetry_add(sym, cn);
  tsr_gen_symmetry_add(sym, MIRROR_Y);
  return TSR_GEN_OK;
}
