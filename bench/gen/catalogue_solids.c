/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The solids catalogue: every entry by index, with a name, a family and an exact
 * mesh (closed, outward, one tile), for measuring symmetry detection against an independent
 * brute force.
 *
 * Sources of the shapes:
 *  - the five Platonic solids and the snub cube: the builders of polyhedra.c;
 *  - the other twelve Archimedean solids: the convex hull (hull.c) of their standard Cartesian
 *    vertex coordinates (the permutation/sign families listed, e.g., in the Wikipedia article of
 *    each solid; P. Cromwell, Polyhedra, 1997, ch. 2 for the solids themselves). The snub
 *    dodecahedron uses the family of even permutations with an even number of plus signs built
 *    from xi, the real root of xi^3 - 2 xi = phi;
 *  - prisms, antiprisms, pyramids and closed thick-walled tubes: polyhedra.c and revolution.c;
 *  - geodesic spheres: class I subdivision (each edge cut into f equal parts, the triangular grid
 *    of every face kept, vertices projected radially onto the unit sphere) of the icosahedron
 *    (group Ih), octahedron (Oh) and tetrahedron (Td) for frequencies f = 1..6; a chiral variant
 *    of the icosahedral one whose interior face points are turned by a small angle about each
 *    face centre (no mirror left: group I, f = 4..6; at f = 3 the one interior point of a face is
 *    its centre, which the turn does not move); and UV
 *    spheres (D_sh).
 * Faces with four or more corners are triangulated as a fan around their centre, so every mesh
 * keeps the full group of its solid (a fan from a corner would lower it). The groups are NOT
 * recorded here: the harness and the tests take them from an independent brute force
 * (tests/brute_group.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

#define PHI 1.6180339887498948482

typedef enum solid_family {
  F_PLATONIC, F_ARCHIMEDEAN, F_PRISM, F_ANTIPRISM, F_PYRAMID, F_TUBE, F_GEODESIC
} solid_family;

static const char *const family_names[] = {"platonic", "archimedean", "prism", "antiprism",
                                           "pyramid", "tube", "geodesic"};

/* The polygon side counts sampled for prisms, antiprisms and pyramids (3..64), and for tubes
 * (3..100): every count from 3 to 12 plus primes, powers of two and their neighbours. */
static const int polygon_sides[] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 16, 17, 20, 24, 31, 32, 48, 63, 64};
static const int tube_sides[] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 16, 20, 24, 31, 40, 48, 64, 77, 99, 100};
enum { N_POLYGON_SIDES = sizeof polygon_sides / sizeof polygon_sides[0],
       N_TUBE_SIDES = sizeof tube_sides / sizeof tube_sides[0] };

typedef enum archimedean_kind {
  A_TRUNCATED_TETRAHEDRON, A_CUBOCTAHEDRON, A_TRUNCATED_CUBE, A_TRUNCATED_OCTAHEDRON,
  A_RHOMBICUBOCTAHEDRON, A_TRUNCATED_CUBOCTAHEDRON, A_SNUB_CUBE, A_ICOSIDODECAHEDRON,
  A_TRUNCATED_DODECAHEDRON, A_TRUNCATED_ICOSAHEDRON, A_RHOMBICOSIDODECAHEDRON,
  A_TRUNCATED_ICOSIDODECAHEDRON, A_SNUB_DODECAHEDRON, A_COUNT
} archimedean_kind;

static const char *const archimedean_names[A_COUNT] = {
    "truncated_tetrahedron", "cuboctahedron", "truncated_cube", "truncated_octahedron",
    "rhombicuboctahedron", "truncated_cuboctahedron", "snub_cube", "icosidodecahedron",
    "truncated_dodecahedron", "truncated_icosahedron", "rhombicosidodecahedron",
    "truncated_icosidodecahedron", "snub_dodecahedron"};

static const char *const platonic_names[5] = {"tetrahedron", "cube", "octahedron", "dodecahedron",
                                              "icosahedron"};

typedef enum geodesic_kind { G_ICOSAHEDRAL, G_CHIRAL, G_OCTAHEDRAL, G_TETRAHEDRAL, G_UV } geodesic_kind;
typedef struct geodesic_entry {
  geodesic_kind kind;
  int a, b; /* frequency (a), or UV segments (a) x rings (b) */
} geodesic_entry;
static const geodesic_entry geodesics[] = {
    {G_ICOSAHEDRAL, 1, 0}, {G_ICOSAHEDRAL, 2, 0}, {G_ICOSAHEDRAL, 3, 0}, {G_ICOSAHEDRAL, 4, 0},
    {G_ICOSAHEDRAL, 5, 0}, {G_ICOSAHEDRAL, 6, 0}, {G_CHIRAL, 4, 0},      {G_CHIRAL, 5, 0},
    {G_CHIRAL, 6, 0},      {G_OCTAHEDRAL, 1, 0},  {G_OCTAHEDRAL, 2, 0},
    {G_OCTAHEDRAL, 3, 0},  {G_OCTAHEDRAL, 4, 0},  {G_OCTAHEDRAL, 5, 0},  {G_OCTAHEDRAL, 6, 0},
    {G_TETRAHEDRAL, 1, 0}, {G_TETRAHEDRAL, 2, 0}, {G_TETRAHEDRAL, 3, 0}, {G_TETRAHEDRAL, 4, 0},
    {G_TETRAHEDRAL, 5, 0}, {G_TETRAHEDRAL, 6, 0}, {G_UV, 8, 5},          {G_UV, 12, 6},
    {G_UV, 20, 10}};
enum { N_GEODESICS = sizeof geodesics / sizeof geodesics[0] };

enum {
  FIRST_ARCHIMEDEAN = 5,
  FIRST_PRISM = FIRST_ARCHIMEDEAN + A_COUNT,
  FIRST_ANTIPRISM = FIRST_PRISM + N_POLYGON_SIDES,
  FIRST_PYRAMID = FIRST_ANTIPRISM + N_POLYGON_SIDES,
  FIRST_TUBE = FIRST_PYRAMID + N_POLYGON_SIDES,
  FIRST_GEODESIC = FIRST_TUBE + N_TUBE_SIDES,
  CATALOGUE_SIZE = FIRST_GEODESIC + N_GEODESICS
};

size_t tsr_gen_solids_count(void) { return CATALOGUE_SIZE; }

/* ---- point sets from permutation and sign families ---------------------------------------- */
typedef struct point_set {
  double p[3 * 128];
  size_t n;
  int overflow;
} point_set;

/* Adds p unless it is already in the set (zero coordinates make sign choices coincide). */
static void add_point(point_set *s, double x, double y, double z) {
  for (size_t i = 0; i < s->n; ++i)
    if (fabs(s->p[3 * i] - x) < 1e-12 && fabs(s->p[3 * i + 1] - y) < 1e-12 && fabs(s->p[3 * i + 2] - z) < 1e-12)
      return;
  if (s->n == 128) {
    s->overflow = 1;
    return;
  }
  s->p[3 * s->n] = x, s->p[3 * s->n + 1] = y, s->p[3 * s->n + 2] = z;
  ++s->n;
}

enum { EVEN_PERMUTATIONS = 1, ALL_PERMUTATIONS = 2 };
enum { ANY_SIGNS = 0, EVEN_MINUS = 1, EVEN_PLUS = 2 };

/* Every permutation (even ones only, or all) of (a, b, c) with every sign choice allowed by
 * `signs`: any; an even number of minus signs; an even number of plus signs. */
static void add_family(point_set *s, double a, double b, double c, int perms, int signs) {
  static const int P[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {1, 0, 2}, {0, 2, 1}, {2, 1, 0}};
  const double v[3] = {a, b, c};
  for (int q = 0; q < (perms == EVEN_PERMUTATIONS ? 3 : 6); ++q)
    for (int m = 0; m < 8; ++m) {
      int minus = (m & 1) + ((m >> 1) & 1) + ((m >> 2) & 1);
      if (signs == EVEN_MINUS && (minus & 1)) continue;
      if (signs == EVEN_PLUS && ((3 - minus) & 1)) continue;
      double x[3];
      for (int k = 0; k < 3; ++k) x[k] = ((m >> k) & 1 ? -1.0 : 1.0) * v[P[q][k]];
      add_point(s, x[0], x[1], x[2]);
    }
}

static int archimedean_points(archimedean_kind kind, point_set *s) {
  memset(s, 0, sizeof *s);
  const double r2 = sqrt(2.0), phi2 = PHI * PHI, phi3 = phi2 * PHI;
  switch (kind) {
  case A_TRUNCATED_TETRAHEDRON: add_family(s, 3, 1, 1, ALL_PERMUTATIONS, EVEN_MINUS); break;
  case A_CUBOCTAHEDRON: add_family(s, 1, 1, 0, ALL_PERMUTATIONS, ANY_SIGNS); break;
  case A_TRUNCATED_CUBE: add_family(s, r2 - 1.0, 1, 1, ALL_PERMUTATIONS, ANY_SIGNS); break;
  case A_TRUNCATED_OCTAHEDRON: add_family(s, 0, 1, 2, ALL_PERMUTATIONS, ANY_SIGNS); break;
  case A_RHOMBICUBOCTAHEDRON: add_family(s, 1, 1, 1.0 + r2, ALL_PERMUTATIONS, ANY_SIGNS); break;
  case A_TRUNCATED_CUBOCTAHEDRON: add_family(s, 1, 1.0 + r2, 1.0 + 2.0 * r2, ALL_PERMUTATIONS, ANY_SIGNS); break;
  case A_ICOSIDODECAHEDRON:
    add_family(s, 0, 0, PHI, ALL_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 0.5, PHI / 2, phi2 / 2, EVEN_PERMUTATIONS, ANY_SIGNS);
    break;
  case A_TRUNCATED_DODECAHEDRON:
    add_family(s, 0, 1 / PHI, 2 + PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 1 / PHI, PHI, 2 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, PHI, 2, PHI + 1, EVEN_PERMUTATIONS, ANY_SIGNS);
    break;
  case A_TRUNCATED_ICOSAHEDRON:
    add_family(s, 0, 1, 3 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 1, 2 + PHI, 2 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, PHI, 2, phi3, EVEN_PERMUTATIONS, ANY_SIGNS);
    break;
  case A_RHOMBICOSIDODECAHEDRON:
    add_family(s, 1, 1, phi3, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, phi2, PHI, 2 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 2 + PHI, 0, phi2, EVEN_PERMUTATIONS, ANY_SIGNS);
    break;
  case A_TRUNCATED_ICOSIDODECAHEDRON:
    add_family(s, 1 / PHI, 1 / PHI, 3 + PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 2 / PHI, PHI, 1 + 2 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 1 / PHI, phi2, -1 + 3 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, 2 * PHI - 1, 2, 2 + PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    add_family(s, PHI, 3, 2 * PHI, EVEN_PERMUTATIONS, ANY_SIGNS);
    break;
  case A_SNUB_DODECAHEDRON: {
    /* xi: real root of xi^3 - 2 xi - phi = 0 (Newton from 1.7; the function is increasing
     * and convex there). */
    double xi = 1.7;
    for (int it = 0; it < 60; ++it) xi -= (xi * xi * xi - 2 * xi - PHI) / (3 * xi * xi - 2);
    const double al = xi - 1 / xi, be = xi * PHI + phi2 + PHI / xi;
    add_family(s, 2 * al, 2, 2 * be, EVEN_PERMUTATIONS, EVEN_PLUS);
    add_family(s, al + be / PHI + PHI, -al * PHI + be + 1 / PHI, al / PHI + be * PHI - 1, EVEN_PERMUTATIONS, EVEN_PLUS);
    add_family(s, al + be / PHI - PHI, al * PHI - be + 1 / PHI, al / PHI + be * PHI + 1, EVEN_PERMUTATIONS, EVEN_PLUS);
    add_family(s, -al / PHI + be * PHI + 1, -al + be / PHI - PHI, al * PHI + be - 1 / PHI, EVEN_PERMUTATIONS, EVEN_PLUS);
    add_family(s, -al / PHI + be * PHI - 1, al - be / PHI - PHI, al * PHI + be + 1 / PHI, EVEN_PERMUTATIONS, EVEN_PLUS);
    break;
  }
  default: return TSR_GEN_EARG;
  }
  return s->overflow ? TSR_GEN_EFAIL : TSR_GEN_OK;
}

static const int archimedean_vertex_count[A_COUNT] = {12, 12, 24, 24, 24, 48, 24, 30, 60, 60, 60, 120, 60};

static int archimedean(archimedean_kind kind, tsr_gen_mesh *out) {
  if (kind == A_SNUB_CUBE) return tsr_gen_snub_cube(out, NULL);
  point_set *s = malloc(sizeof *s);
  if (!s) return TSR_GEN_ENOMEM;
  int rc = archimedean_points(kind, s);
  if (!rc && s->n != (size_t)archimedean_vertex_count[kind]) rc = TSR_GEN_EFAIL;
  if (!rc) {
    double r = 0;
    for (size_t i = 0; i < s->n; ++i)
      r = fmax(r, sqrt(s->p[3 * i] * s->p[3 * i] + s->p[3 * i + 1] * s->p[3 * i + 1] + s->p[3 * i + 2] * s->p[3 * i + 2]));
    for (size_t i = 0; i < 3 * s->n; ++i) s->p[i] /= r;
    rc = tsr_gen_convex_hull(s->p, s->n, 1e-9, out);
    if (!rc) tsr_gen_mesh_center(out);
  }
  free(s);
  return rc;
}

/* ---- geodesic spheres ---------------------------------------------------------------------- */
/* Index of the vertex at p (within 1e-9), adding it when new. Quadratic, fine for the < 400
 * vertices of frequency 6. */
static uint32_t shared_vertex(tsr_gen_builder *b, const double p[3]) {
  const tsr_gen_mesh *m = &b->mesh;
  for (size_t i = 0; i < m->n_vertices; ++i) {
    const double *q = m->positions + 3 * i;
    if (fabs(q[0] - p[0]) < 1e-9 && fabs(q[1] - p[1]) < 1e-9 && fabs(q[2] - p[2]) < 1e-9) return (uint32_t)i;
  }
  return tsr_gen_builder_vertex(b, p[0], p[1], p[2]);
}

/* Class I subdivision of `base` (triangles only, vertices on the unit sphere) at frequency f.
 * With `twist` != 0 the points strictly inside a face are turned by `twist` radians about the
 * face centre before the projection (all faces alike, counter-clockwise seen from outside),
 * which keeps the rotations and removes the mirrors. */
static int subdivide(const tsr_gen_mesh *base, int f, double twist, tsr_gen_mesh *out) {
  tsr_gen_builder b = {0};
  size_t per_face = (size_t)(f + 1) * (size_t)(f + 2) / 2;
  uint32_t *idx = malloc(per_face * sizeof *idx);
  if (!idx) return TSR_GEN_ENOMEM;
  for (size_t t = 0; t < base->n_triangles && !b.failed; ++t) {
    const double *A = base->positions + 3 * base->triangles[3 * t];
    const double *B = base->positions + 3 * base->triangles[3 * t + 1];
    const double *C = base->positions + 3 * base->triangles[3 * t + 2];
    double centre[3], normal[3], rot[9];
    for (int k = 0; k < 3; ++k) centre[k] = (A[k] + B[k] + C[k]) / 3.0;
    double e1[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}, e2[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
    normal[0] = e1[1] * e2[2] - e1[2] * e2[1];
    normal[1] = e1[2] * e2[0] - e1[0] * e2[2];
    normal[2] = e1[0] * e2[1] - e1[1] * e2[0];
    tsr_gen_mat_rotation(normal, twist, rot);
    size_t slot = 0;
    for (int i = 0; i <= f; ++i)
      for (int j = 0; j + i <= f; ++j) {
        double p[3];
        for (int k = 0; k < 3; ++k) p[k] = A[k] + (e1[k] * i + e2[k] * j) / f;
        if (twist != 0.0 && i > 0 && j > 0 && i + j < f) {
          double d[3] = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]}, rd[3];
          tsr_gen_mat_vec(rot, d, rd);
          for (int k = 0; k < 3; ++k) p[k] = centre[k] + rd[k];
        }
        double len = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (int k = 0; k < 3; ++k) p[k] /= len;
        idx[slot++] = shared_vertex(&b, p);
      }
    /* slot of (i, j): rows of decreasing length f+1, f, ... */
#define SLOT(i, j) ((size_t)(i) * (size_t)(2 * f + 3 - (i)) / 2 + (size_t)(j))
    for (int i = 0; i < f; ++i)
      for (int j = 0; j + i < f; ++j) {
        tsr_gen_builder_triangle(&b, idx[SLOT(i, j)], idx[SLOT(i + 1, j)], idx[SLOT(i, j + 1)]);
        if (i + j + 1 < f)
          tsr_gen_builder_triangle(&b, idx[SLOT(i + 1, j)], idx[SLOT(i + 1, j + 1)], idx[SLOT(i, j + 1)]);
      }
#undef SLOT
  }
  free(idx);
  return tsr_gen_builder_finish_shape(&b, out);
}

/* The base solid scaled to circumradius 1 about its centre (its hull mesh has no face-centre
 * vertices: all faces are triangles). */
static int unit_base(geodesic_kind kind, tsr_gen_mesh *base) {
  int rc = kind == G_OCTAHEDRAL ? tsr_gen_octahedron(base, NULL)
                                : kind == G_TETRAHEDRAL ? tsr_gen_tetrahedron(base, NULL) : tsr_gen_icosahedron(base, NULL);
  if (rc) return rc;
  double r = tsr_gen_mesh_radius(base);
  for (size_t i = 0; i < 3 * base->n_vertices; ++i) base->positions[i] /= r;
  return TSR_GEN_OK;
}

static int geodesic(const geodesic_entry *g, tsr_gen_mesh *out, char *name, size_t name_size) {
  if (g->kind == G_UV) {
    snprintf(name, name_size, "uv_sphere%dx%d", g->a, g->b);
    return tsr_gen_uv_sphere(g->a, g->b, out, NULL, NULL);
  }
  static const char *const prefix[] = {"geodesic_ico", "geodesic_chiral", "geodesic_oct", "geodesic_tet"};
  snprintf(name, name_size, "%s_f%d", prefix[g->kind], g->a);
  tsr_gen_mesh base = {0};
  int rc = unit_base(g->kind, &base);
  if (rc) return rc;
  /* 0.08 rad: interior points move by about 0.08 x their distance from the face centre, far
   * above any tolerance used, yet small enough that the triangles keep their orientation. */
  rc = subdivide(&base, g->a, g->kind == G_CHIRAL ? 0.08 : 0.0, out);
  tsr_gen_mesh_free(&base);
  return rc;
}

int tsr_gen_solids_entry(size_t index, tsr_gen_mesh *out, tsr_gen_solid_info *info) {
  if (out) memset(out, 0, sizeof *out);
  if (info) memset(info, 0, sizeof *info);
  if (!out || index >= CATALOGUE_SIZE) return TSR_GEN_EARG;
  tsr_gen_solid_info local;
  tsr_gen_solid_info *in = info ? info : &local;
  memset(in, 0, sizeof *in);
  int rc;
  solid_family fam;
  if (index < FIRST_ARCHIMEDEAN) {
    fam = F_PLATONIC;
    snprintf(in->name, sizeof in->name, "%s", platonic_names[index]);
    switch (index) {
    case 0: rc = tsr_gen_tetrahedron(out, NULL); break;
    case 1: rc = tsr_gen_cube(out, NULL); break;
    case 2: rc = tsr_gen_octahedron(out, NULL); break;
    case 3: rc = tsr_gen_dodecahedron(out, NULL); break;
    default: rc = tsr_gen_icosahedron(out, NULL); break;
    }
  } else if (index < FIRST_PRISM) {
    fam = F_ARCHIMEDEAN;
    archimedean_kind k = (archimedean_kind)(index - FIRST_ARCHIMEDEAN);
    snprintf(in->name, sizeof in->name, "%s", archimedean_names[k]);
    rc = archimedean(k, out);
  } else if (index < FIRST_ANTIPRISM) {
    fam = F_PRISM;
    int n = polygon_sides[index - FIRST_PRISM];
    snprintf(in->name, sizeof in->name, "prism%d", n);
    rc = tsr_gen_prism(n, out, NULL);
  } else if (index < FIRST_PYRAMID) {
    fam = F_ANTIPRISM;
    int n = polygon_sides[index - FIRST_ANTIPRISM];
    snprintf(in->name, sizeof in->name, "antiprism%d", n);
    rc = tsr_gen_antiprism(n, out, NULL);
  } else if (index < FIRST_TUBE) {
    fam = F_PYRAMID;
    int n = polygon_sides[index - FIRST_PYRAMID];
    snprintf(in->name, sizeof in->name, "pyramid%d", n);
    rc = tsr_gen_pyramid(n, out, NULL);
  } else if (index < FIRST_GEODESIC) {
    fam = F_TUBE;
    int n = tube_sides[index - FIRST_TUBE];
    snprintf(in->name, sizeof in->name, "tube%d", n);
    rc = tsr_gen_tube(n, out, NULL, NULL);
  } else {
    fam = F_GEODESIC;
    rc = geodesic(&geodesics[index - FIRST_GEODESIC], out, in->name, sizeof in->name);
  }
  snprintf(in->family, sizeof in->family, "%s", family_names[fam]);
  if (rc) {
    tsr_gen_mesh_free(out);
    if (info) memset(info, 0, sizeof *info);
  }
  return rc;
}

/* ---- rounding and random motion ------------------------------------------------------------ */
double tsr_gen_round_significant(double x, int digits) {
  char buf[64];
  snprintf(buf, sizeof buf, "%.*g", digits, x);
  return strtod(buf, NULL);
}

void tsr_gen_random_motion(tsr_gen_rng *rng, double scale, double R[9], double t[3]) {
  tsr_gen_rng_rotation(rng, R);
  for (int k = 0; k < 3; ++k) t[k] = tsr_gen_rng_range(rng, -scale, scale);
}

uint64_t tsr_gen_solids_case_seed(uint64_t seed, size_t index, int digits) {
  return tsr_gen_mix_seed(seed, 32 * (uint64_t)index + (uint64_t)(digits & 31));
}

/* The two motions of a catalogue case (tsr_gen.h, tsr_gen_solids_moved). FAR: translation with
 * coordinates uniform in [-diagonal, diagonal] (the coordinates then reach a few times the shape's
 * size, so each significant digit of a file costs more relative to the shape). NEAR: the shape
 * written about its own centre: scaled to circumradius 1 - TSR_GEN_NEAR_TRANSLATION about its
 * area centroid (where the entries are centred), rotated, translated by at most
 * TSR_GEN_NEAR_TRANSLATION: every coordinate lies in [-1, 1]. */
static void solids_motion(tsr_gen_rng *rng, tsr_gen_motion motion, tsr_gen_mesh *m) {
  double R[9], t[3];
  if (motion != TSR_GEN_MOTION_NEAR) {
    tsr_gen_random_motion(rng, tsr_gen_mesh_diagonal(m), R, t);
    tsr_gen_mesh_transform(m, R, t);
    return;
  }
  double r = tsr_gen_mesh_radius(m), scale = r > 0 ? (1.0 - TSR_GEN_NEAR_TRANSLATION) / r : 1.0;
  for (size_t i = 0; i < 3 * m->n_vertices; ++i) m->positions[i] *= scale;
  tsr_gen_rng_rotation(rng, R);
  double u[3], len2;
  do { /* uniform in the unit ball by rejection */
    len2 = 0;
    for (int k = 0; k < 3; ++k) u[k] = tsr_gen_rng_range(rng, -1, 1), len2 += u[k] * u[k];
  } while (len2 > 1);
  for (int k = 0; k < 3; ++k) t[k] = TSR_GEN_NEAR_TRANSLATION * u[k];
  tsr_gen_mesh_transform(m, R, t);
}

int tsr_gen_solids_moved(size_t index, int digits, uint64_t seed, tsr_gen_motion motion, tsr_gen_mesh *out,
                         tsr_gen_solid_info *info, double *rounding) {
  if (out) memset(out, 0, sizeof *out);
  if (rounding) *rounding = 0;
  if (!out || digits < 1 || digits > 17 || (motion != TSR_GEN_MOTION_FAR && motion != TSR_GEN_MOTION_NEAR)) {
    if (info) memset(info, 0, sizeof *info);
    return TSR_GEN_EARG;
  }
  int rc = tsr_gen_solids_entry(index, out, info);
  if (rc) return rc;
  tsr_gen_rng rng;
  uint64_t case_seed = tsr_gen_solids_case_seed(seed, index, digits);
  /* the far motion keeps the seeds it always had (runs and files replay); the near one draws
   * from another stream of the same case seed */
  tsr_gen_rng_seed(&rng, motion == TSR_GEN_MOTION_NEAR ? tsr_gen_mix_seed(case_seed, 0x6e656172u) : case_seed);
  solids_motion(&rng, motion, out);
  double worst = 0;
  for (size_t v = 0; v < out->n_vertices; ++v) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      double *x = out->positions + 3 * v + k, r = tsr_gen_round_significant(*x, digits);
      d2 += (r - *x) * (r - *x);
      *x = r;
    }
    worst = fmax(worst, sqrt(d2));
  }
  double diag = tsr_gen_mesh_diagonal(out);
  if (rounding) *rounding = diag > 0 ? worst / diag : 0;
  return TSR_GEN_OK;
}

int tsr_gen_solids_rounded(size_t index, int digits, uint64_t seed, tsr_gen_mesh *out, tsr_gen_solid_info *info,
                           double *rounding) {
  return tsr_gen_solids_moved(index, digits, seed, TSR_GEN_MOTION_FAR, out, info, rounding);
}
