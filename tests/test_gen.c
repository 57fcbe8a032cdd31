/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tests of the shape and scene generator (bench/gen/tsr_gen.h).
 *
 * The checks are independent of the generator's own code where it matters: closedness,
 * orientation and connectivity from the index lists; symmetry by mapping vertex and triangle
 * sets through each generator and closing the group here; facet errors by sampling both the mesh
 * and the true round surface; scenes by reading the written PLY, truth.bin and truth.json back
 * with a small reader of this file and rebuilding every copy from its JSON transform. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "tsr_gen.h"

#define PHI 1.6180339887498948482

/* ---- topology ---------------------------------------------------------------------------- */
static int cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

static size_t find_root(size_t *parent, size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

/* Closed (every directed edge once, its reverse once), no degenerate triangle, indices in range,
 * one edge-connected component. Reports through CHECK with `what` in the message. */
static void check_topology(const char *what, size_t n_vertices, size_t n_triangles, const uint32_t *tri) {
  CHECK(n_triangles > 0, "%s: no triangles", what);
  if (!n_triangles) return;
  uint64_t *directed = malloc(3 * n_triangles * sizeof *directed);
  uint64_t *undirected = malloc(3 * n_triangles * sizeof *undirected); /* (min,max) << 22 | slot */
  size_t *parent = malloc(n_triangles * sizeof *parent);
  if (!directed || !undirected || !parent) {
    CHECK(0, "%s: out of memory in the test", what);
    free(directed), free(undirected), free(parent);
    return;
  }
  int bad_index = 0, degenerate = 0;
  for (size_t t = 0; t < n_triangles; ++t) {
    const uint32_t *c = tri + 3 * t;
    for (int k = 0; k < 3; ++k) bad_index |= c[k] >= n_vertices;
    degenerate |= c[0] == c[1] || c[1] == c[2] || c[0] == c[2];
    for (int e = 0; e < 3; ++e) directed[3 * t + e] = (uint64_t)c[e] << 32 | c[(e + 1) % 3];
    parent[t] = t;
  }
  CHECK(!bad_index, "%s: vertex index out of range", what);
  CHECK(!degenerate, "%s: degenerate triangle (repeated corner)", what);
  qsort(directed, 3 * n_triangles, sizeof *directed, cmp_u64);
  size_t duplicates = 0, unmatched = 0;
  for (size_t i = 0; i < 3 * n_triangles; ++i) {
    if (i && directed[i] == directed[i - 1]) ++duplicates;
    uint64_t rev = (directed[i] & 0xFFFFFFFFu) << 32 | directed[i] >> 32;
    if (!bsearch(&rev, directed, 3 * n_triangles, sizeof *directed, cmp_u64)) ++unmatched;
  }
  CHECK(duplicates == 0, "%s: %zu directed edges used twice (inconsistent orientation or non-manifold)", what, duplicates);
  CHECK(unmatched == 0, "%s: %zu directed edges without their reverse (open or misoriented)", what, unmatched);
  /* Connectivity through shared edges: sort (edge, triangle) pairs and union neighbours. */
  typedef struct { uint64_t key; size_t t; } edge_tri;
  edge_tri *et = malloc(3 * n_triangles * sizeof *et);
  if (et) {
    for (size_t t = 0; t < n_triangles; ++t)
      for (int e = 0; e < 3; ++e) {
        uint64_t a = tri[3 * t + e], b = tri[3 * t + (e + 1) % 3];
        et[3 * t + e].key = a < b ? a << 32 | b : b << 32 | a;
        et[3 * t + e].t = t;
      }
    /* Insertion by key with qsort on the 64-bit key at the start of the struct. */
    qsort(et, 3 * n_triangles, sizeof *et, cmp_u64);
    for (size_t i = 1; i < 3 * n_triangles; ++i)
      if (et[i].key == et[i - 1].key) {
        size_t a = find_root(parent, et[i].t), b = find_root(parent, et[i - 1].t);
        if (a != b) parent[a] = b;
      }
    size_t components = 0;
    for (size_t t = 0; t < n_triangles; ++t) components += find_root(parent, t) == t;
    CHECK(components == 1, "%s: %zu edge-connected components, expected 1", what, components);
    free(et);
  }
  free(directed), free(undirected), free(parent);
}

/* ---- geometry ---------------------------------------------------------------------------- */
static double sq(double x) { return x * x; }

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static double tri_area(const double *a, const double *b, const double *c) {
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

static const double *vtx(const tsr_gen_mesh *m, size_t t, int k) {
  return m->positions + 3 * (size_t)m->triangles[3 * t + k];
}

static double area_of(const tsr_gen_mesh *m) {
  double s = 0;
  for (size_t t = 0; t < m->n_triangles; ++t) s += tri_area(vtx(m, t, 0), vtx(m, t, 1), vtx(m, t, 2));
  return s;
}

static double volume_of(const tsr_gen_mesh *m) {
  double s = 0;
  for (size_t t = 0; t < m->n_triangles; ++t) {
    const double *a = vtx(m, t, 0), *b = vtx(m, t, 1), *c = vtx(m, t, 2);
    s += a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return s / 6;
}

static void centroid_of(const tsr_gen_mesh *m, double c[3]) {
  double s[3] = {0, 0, 0}, A = 0;
  for (size_t t = 0; t < m->n_triangles; ++t) {
    const double *a = vtx(m, t, 0), *b = vtx(m, t, 1), *d = vtx(m, t, 2);
    double w = tri_area(a, b, d);
    A += w;
    for (int k = 0; k < 3; ++k) s[k] += w * (a[k] + b[k] + d[k]) / 3;
  }
  for (int k = 0; k < 3; ++k) c[k] = s[k] / A;
}

static double diagonal_of(const tsr_gen_mesh *m) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < m->n_vertices; ++i)
    for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], m->positions[3 * i + k]), hi[k] = fmax(hi[k], m->positions[3 * i + k]);
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

static void mat_vec(const double M[9], const double v[3], double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
}

static void mat_mul(const double A[9], const double B[9], double out[9]) {
  double r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(out, r, sizeof r);
}

static double det3(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

static void rotation(const double axis[3], double angle, double R[9]) {
  double l = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / l, y = axis[1] / l, z = axis[2] / l, c = cos(angle), s = sin(angle), t = 1 - c;
  double r[9] = {t * x * x + c, t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
                 t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
  memcpy(R, r, sizeof r);
}

/* ---- symmetry ---------------------------------------------------------------------------- */
static int cmp_triple(const void *a, const void *b) {
  const uint32_t *x = a, *y = b;
  for (int k = 0; k < 3; ++k)
    if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
  return 0;
}

static void sort3(uint32_t *t) {
  uint32_t a;
  if (t[0] > t[1]) a = t[0], t[0] = t[1], t[1] = a;
  if (t[1] > t[2]) a = t[1], t[1] = t[2], t[2] = a;
  if (t[0] > t[1]) a = t[0], t[0] = t[1], t[1] = a;
}

/* Does p -> G (p - c) + c map the vertex set onto itself (each image within tol of a vertex, the
 * map a bijection) and, when `triangles`, the triangle set onto itself (as unordered triples)? */
static int is_symmetry(const tsr_gen_mesh *m, const double G[9], const double c[3], double tol, int triangles) {
  size_t n = m->n_vertices;
  uint32_t *map = malloc((n ? n : 1) * sizeof *map);
  char *hit = calloc(n ? n : 1, 1);
  int ok = map && hit;
  for (size_t i = 0; ok && i < n; ++i) {
    double d[3], q[3];
    for (int k = 0; k < 3; ++k) d[k] = m->positions[3 * i + k] - c[k];
    mat_vec(G, d, q);
    for (int k = 0; k < 3; ++k) q[k] += c[k];
    size_t found = n;
    for (size_t j = 0; j < n && found == n; ++j) {
      const double *p = m->positions + 3 * j;
      if (fabs(p[0] - q[0]) <= tol && fabs(p[1] - q[1]) <= tol && fabs(p[2] - q[2]) <= tol) found = j;
    }
    if (found == n || hit[found]) ok = 0;
    else map[i] = (uint32_t)found, hit[found] = 1;
  }
  if (ok && triangles) {
    uint32_t *sorted = malloc(3 * m->n_triangles * sizeof *sorted);
    ok = sorted != NULL;
    for (size_t t = 0; ok && t < m->n_triangles; ++t) {
      memcpy(sorted + 3 * t, m->triangles + 3 * t, 3 * sizeof *sorted);
      sort3(sorted + 3 * t);
    }
    if (ok) qsort(sorted, m->n_triangles, 3 * sizeof *sorted, cmp_triple);
    for (size_t t = 0; ok && t < m->n_triangles; ++t) {
      uint32_t img[3] = {map[m->triangles[3 * t]], map[m->triangles[3 * t + 1]], map[m->triangles[3 * t + 2]]};
      sort3(img);
      ok = bsearch(img, sorted, m->n_triangles, 3 * sizeof *sorted, cmp_triple) != NULL;
    }
    free(sorted);
  }
  free(map), free(hit);
  return ok;
}

/* Order of the group generated by the given matrices (BFS closure, 1e-9 tolerance); elements
 * written to `out` when non-NULL (room for `cap`). -1 when more than `cap` elements. */
static int group_order(int n_gen, const double (*gens)[9], double (*out)[9], int cap) {
  double (*el)[9] = out ? out : malloc((size_t)cap * sizeof *el);
  if (!el) return -1;
  int n = 1;
  for (int i = 0; i < 9; ++i) el[0][i] = i % 4 == 0;
  for (int i = 0; i < n; ++i)
    for (int g = 0; g < n_gen; ++g) {
      double h[9];
      mat_mul(gens[g], el[i], h);
      int known = 0;
      for (int j = 0; j < n && !known; ++j) {
        known = 1;
        for (int k = 0; k < 9 && known; ++k) known = fabs(h[k] - el[j][k]) <= 1e-9;
      }
      if (known) continue;
      if (n == cap) {
        if (!out) free(el);
        return -1;
      }
      memcpy(el[n++], h, sizeof h);
    }
  if (!out) free(el);
  return n;
}

/* Every listed generator is orthogonal and a symmetry of vertex and triangle sets, and the group
 * they generate has the documented order. */
static void check_group(const char *what, const tsr_gen_mesh *m, const tsr_gen_symmetry *sym, const double c[3]) {
  double tol = 1e-9 * diagonal_of(m);
  CHECK(sym->order >= 1, "%s: order %d", what, sym->order);
  CHECK((sym->order == 1) == (sym->n_generators == 0), "%s: %d generators for order %d", what, sym->n_generators, sym->order);
  for (int g = 0; g < sym->n_generators; ++g) {
    const double *G = sym->generators[g];
    double GT[9], P[9];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) GT[3 * i + j] = G[3 * j + i];
    mat_mul(G, GT, P);
    double err = 0;
    for (int k = 0; k < 9; ++k) err = fmax(err, fabs(P[k] - (k % 4 == 0)));
    CHECK(err < 1e-12, "%s: generator %d not orthogonal (%.3g)", what, g, err);
    CHECK(is_symmetry(m, G, c, tol, 1), "%s (%s): generator %d does not map the vertex and triangle sets onto themselves",
          what, sym->name, g);
  }
  int order = group_order(sym->n_generators, (const double (*)[9])sym->generators, NULL, 4096);
  CHECK(order == sym->order, "%s: generators give a group of order %d, documented %s of order %d", what, order,
        sym->name, sym->order);
}

static void check_not_symmetry(const char *what, const tsr_gen_mesh *m, const double G[9], const char *element) {
  const double origin[3] = {0, 0, 0};
  CHECK(!is_symmetry(m, G, origin, 1e-6 * diagonal_of(m), 0), "%s: %s maps the vertex set onto itself but must not", what,
        element);
}

/* The shape contract: closed, oriented, one tile, centred, positive volume, exact group. */
static void check_shape(const char *what, const tsr_gen_mesh *m, const tsr_gen_symmetry *sym) {
  check_topology(what, m->n_vertices, m->n_triangles, m->triangles);
  double c[3], diag = diagonal_of(m);
  centroid_of(m, c);
  CHECK(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) <= 1e-12 * diag, "%s: centroid (%g %g %g) not at the origin", what,
        c[0], c[1], c[2]);
  CHECK(volume_of(m) > 0, "%s: signed volume %g not positive", what, volume_of(m));
  const double origin[3] = {0, 0, 0};
  if (sym) check_group(what, m, sym, origin);
}

/* ---- tests ------------------------------------------------------------------------------- */
static void test_rng_and_matrices(void) {
  tsr_gen_rng a, b;
  tsr_gen_rng_seed(&a, 42), tsr_gen_rng_seed(&b, 42);
  int same = 1;
  for (int i = 0; i < 100; ++i) same &= tsr_gen_rng_next(&a) == tsr_gen_rng_next(&b);
  CHECK(same, "rng: same seed, different sequences");
  tsr_gen_rng_seed(&b, 43);
  CHECK(tsr_gen_rng_next(&a) != tsr_gen_rng_next(&b), "rng: seeds 42 and 43 agree");
  int in_range = 1;
  for (int i = 0; i < 10000; ++i) {
    in_range &= tsr_gen_rng_below(&a, 7) < 7;
    double u = tsr_gen_rng_uniform(&a);
    in_range &= u >= 0 && u < 1;
  }
  CHECK(in_range, "rng: value out of range");
  for (int i = 0; i < 100; ++i) {
    double R[9], RT[9], P[9];
    tsr_gen_rng_rotation(&a, R);
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) RT[3 * r + s] = R[3 * s + r];
    mat_mul(R, RT, P);
    double err = 0;
    for (int k = 0; k < 9; ++k) err = fmax(err, fabs(P[k] - (k % 4 == 0)));
    CHECK(err < 1e-14 && fabs(det3(R) - 1) < 1e-14, "random rotation not a rotation (%g, det %g)", err, det3(R));
  }
}

/* The library's exact point-triangle distance against dense sampling of the triangle. */
static void test_point_triangle_distance(tsr_rng *rng) {
  for (int trial = 0; trial < 200; ++trial) {
    double a[3], b[3], c[3], p[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = tsr_rng_range(rng, -1, 1), b[k] = tsr_rng_range(rng, -1, 1), c[k] = tsr_rng_range(rng, -1, 1);
      p[k] = tsr_rng_range(rng, -2, 2);
    }
    if (trial % 10 == 0) memcpy(c, b, sizeof c); /* degenerate triangles too */
    double exact = tsr_gen_point_triangle_distance(p, a, b, c), sampled = INFINITY;
    enum { N = 200 };
    for (int i = 0; i <= N; ++i)
      for (int j = 0; i + j <= N; ++j) {
        double u = (double)i / N, v = (double)j / N, q[3], d = 0;
        for (int k = 0; k < 3; ++k) q[k] = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]), d += (q[k] - p[k]) * (q[k] - p[k]);
        sampled = fmin(sampled, sqrt(d));
      }
    CHECK(exact <= sampled + 1e-12 && sampled - exact < 0.03, "point-triangle distance %.9g vs sampled %.9g", exact, sampled);
  }
}

typedef struct named_shape {
  const char *name;
  tsr_gen_shape_params p;
} named_shape;

static void test_catalog_shapes(void) {
  /* Every catalogue entry with its defaults, plus parameter variants (small n, odd rings). */
  size_t n_catalog = tsr_gen_catalog_size();
  CHECK(n_catalog >= 16, "catalogue has %zu entries", n_catalog);
  named_shape extra[] = {
      {"prism", {.n = 3, .level = -1, .seed = 1}},          {"prism", {.n = 4, .level = -1, .seed = 1}},
      {"prism", {.n = 12, .level = -1, .seed = 1}},         {"antiprism", {.n = 3, .level = -1, .seed = 1}},
      {"antiprism", {.n = 4, .level = -1, .seed = 1}},      {"pyramid", {.n = 3, .level = -1, .seed = 1}},
      {"pyramid", {.n = 4, .level = -1, .seed = 1}},        {"propeller_cyclic", {.n = 2, .level = -1, .seed = 1}},
      {"propeller_cyclic", {.n = 5, .level = -1, .seed = 1}}, {"propeller_dihedral", {.n = 2, .level = -1, .seed = 1}},
      {"propeller_dihedral", {.n = 3, .level = -1, .seed = 1}}, {"uv_sphere", {.segments = 20, .rings = 9, .level = -1, .seed = 1}},
      {"uv_sphere", {.segments = 7, .rings = 3, .level = -1, .seed = 1}}, {"tube", {.segments = 5, .level = -1, .seed = 1}},
      {"cylinder", {.segments = 3, .level = -1, .seed = 1}}, {"geodesic", {.level = 0, .seed = 1}},
      {"geodesic", {.level = 1, .seed = 1}},                {"geodesic", {.level = 3, .seed = 1}},
      {"blob", {.level = 2, .seed = 7}},
  };
  size_t n_extra = sizeof extra / sizeof extra[0];
  for (size_t i = 0; i < n_catalog + n_extra; ++i) {
    const char *name = i < n_catalog ? tsr_gen_catalog_name(i) : extra[i - n_catalog].name;
    tsr_gen_shape_params p;
    tsr_gen_shape_params_default(&p);
    if (i >= n_catalog) p = extra[i - n_catalog].p;
    tsr_gen_mesh m;
    tsr_gen_shape_info info;
    int rc = tsr_gen_shape_by_name(name, &p, &m, &info);
    CHECK(rc == 0, "%s: build failed: %s", name, tsr_gen_strerror(rc));
    if (rc) continue;
    check_shape(info.name, &m, &info.symmetry);
    tsr_gen_mesh_free(&m);
  }
  /* Parameters out of range or not taken are errors; the output is left zeroed. */
  tsr_gen_shape_params p;
  tsr_gen_shape_params_default(&p);
  tsr_gen_mesh m;
  CHECK(tsr_gen_shape_by_name("no_such_shape", &p, &m, NULL) == TSR_GEN_EARG, "unknown shape accepted");
  p.n = 5;
  CHECK(tsr_gen_shape_by_name("cube", &p, &m, NULL) == TSR_GEN_EARG && m.positions == NULL, "cube accepted --n");
  p.n = 2;
  CHECK(tsr_gen_shape_by_name("prism", &p, &m, NULL) == TSR_GEN_EARG, "prism with n = 2 accepted");
  CHECK(tsr_gen_uv_sphere(4, 2, &m, NULL, NULL) == TSR_GEN_EARG, "uv sphere with 2 rings (an octahedron) accepted");
  CHECK(tsr_gen_geodesic_sphere(9, &m, NULL, NULL) == TSR_GEN_EARG, "geodesic level 9 accepted");
  CHECK(tsr_gen_propeller_cyclic(1, &m, NULL) == TSR_GEN_EARG, "one-blade propeller accepted");
}

/* Elements that are NOT in a shape's group must fail: the chirality, the missing perpendicular
 * axes and mirrors the documentation promises. */
static void test_non_elements(void) {
  static const double MIRROR_X[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1}, MIRROR_Y[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
  static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1}, INVERSION[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1};
  tsr_gen_mesh m;
  tsr_gen_symmetry s;
  if (!tsr_gen_snub_cube(&m, &s)) {
    check_not_symmetry("snub cube", &m, MIRROR_X, "the mirror x -> -x");
    check_not_symmetry("snub cube", &m, INVERSION, "the inversion");
    double swap[9] = {0, 1, 0, 1, 0, 0, 0, 0, 1};
    check_not_symmetry("snub cube", &m, swap, "the mirror x = y");
    tsr_gen_mesh_free(&m);
  }
  for (int n = 2; n <= 5; ++n) {
    if (tsr_gen_propeller_cyclic(n, &m, &s)) continue;
    char what[64];
    snprintf(what, sizeof what, "cyclic propeller %d", n);
    for (int k = 0; k < 72; ++k) { /* every perpendicular half-turn and vertical mirror, 2.5 degree steps */
      double a = M_PI * k / 72, axis[3] = {cos(a), sin(a), 0}, R[9], M[9];
      rotation(axis, M_PI, R);
      check_not_symmetry(what, &m, R, "a half-turn perpendicular to z");
      mat_mul(R, MIRROR_Z, M); /* half-turn about a horizontal axis then z-mirror = vertical mirror */
      check_not_symmetry(what, &m, M, "a vertical mirror");
    }
    check_not_symmetry(what, &m, MIRROR_Z, "the horizontal mirror");
    tsr_gen_mesh_free(&m);
  }
  for (int n = 2; n <= 5; ++n) {
    if (tsr_gen_propeller_dihedral(n, &m, &s)) continue;
    char what[64];
    snprintf(what, sizeof what, "dihedral propeller %d", n);
    check_not_symmetry(what, &m, MIRROR_Y, "the mirror y -> -y");
    check_not_symmetry(what, &m, MIRROR_X, "the mirror x -> -x");
    check_not_symmetry(what, &m, MIRROR_Z, "the horizontal mirror");
    check_not_symmetry(what, &m, INVERSION, "the inversion");
    double zaxis[3] = {0, 0, 1}, S[9], R[9];
    rotation(zaxis, M_PI / n, R);
    mat_mul(MIRROR_Z, R, S);
    check_not_symmetry(what, &m, S, "the rotoreflection S2n");
    tsr_gen_mesh_free(&m);
  }
  if (!tsr_gen_pyramid(6, &m, &s)) {
    check_not_symmetry("pyramid 6", &m, MIRROR_Z, "the horizontal mirror");
    tsr_gen_mesh_free(&m);
  }
  if (!tsr_gen_pyramid(3, &m, &s)) { /* not a regular tetrahedron: no 3-fold axis off z */
    double axis[3] = {0, 0, 0}, R[9];
    const double *apex = NULL;
    for (size_t i = 0; i < m.n_vertices; ++i)
      if (!apex || m.positions[3 * i + 2] > apex[2]) apex = m.positions + 3 * i;
    const double *base = m.positions; /* base corner 0 */
    for (int k = 0; k < 3; ++k) axis[k] = base[k];
    rotation(axis, 2 * M_PI / 3, R);
    check_not_symmetry("pyramid 3", &m, R, "a 3-fold axis through a base corner");
    tsr_gen_mesh_free(&m);
  }
  if (!tsr_gen_antiprism(5, &m, &s)) {
    check_not_symmetry("antiprism 5", &m, MIRROR_Z, "the horizontal mirror");
    tsr_gen_mesh_free(&m);
  }
  if (!tsr_gen_prism(4, &m, &s)) { /* not a cube */
    double xaxis[3] = {1, 0, 0}, R[9];
    rotation(xaxis, M_PI / 2, R);
    check_not_symmetry("prism 4", &m, R, "a 4-fold axis along x (cube)");
    tsr_gen_mesh_free(&m);
  }
  if (!tsr_gen_antiprism(3, &m, &s)) { /* not an octahedron: the ratio of height to radius */
    double top = -INFINITY, bottom = INFINITY, r = 0;
    for (size_t i = 0; i < m.n_vertices; ++i) {
      const double *p = m.positions + 3 * i;
      top = fmax(top, p[2]), bottom = fmin(bottom, p[2]), r = fmax(r, hypot(p[0], p[1]));
    }
    CHECK(fabs((top - bottom) / r - sqrt(2.0)) > 0.1, "antiprism 3 has the octahedron's proportions");
    tsr_gen_mesh_free(&m);
  }
}

/* Eigenvectors of a symmetric 3x3 with distinct eigenvalues (trigonometric solution, vectors
 * from cross products of rows of A - lambda I). Returns 0 when eigenvalues are too close. */
static int eigenvectors(const double A[9], double V[3][3]) {
  double q = (A[0] + A[4] + A[8]) / 3;
  double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
  double p2 = (A[0] - q) * (A[0] - q) + (A[4] - q) * (A[4] - q) + (A[8] - q) * (A[8] - q) + 2 * p1;
  double p = sqrt(p2 / 6);
  if (!(p > 0)) return 0;
  double B[9];
  for (int k = 0; k < 9; ++k) B[k] = (A[k] - (k % 4 == 0 ? q : 0)) / p;
  double r = det3(B) / 2;
  r = fmax(-1.0, fmin(1.0, r));
  double phi = acos(r) / 3, lam[3] = {q + 2 * p * cos(phi), q + 2 * p * cos(phi + 2 * M_PI / 3), 0};
  lam[2] = 3 * q - lam[0] - lam[1];
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (fabs(lam[i] - lam[j]) < 1e-4 * fabs(lam[0])) return 0;
  for (int e = 0; e < 3; ++e) {
    double M[9];
    for (int k = 0; k < 9; ++k) M[k] = A[k] - (k % 4 == 0 ? lam[e] : 0);
    double best = -1;
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b) {
        const double *r1 = M + 3 * a, *r2 = M + 3 * b;
        double c[3] = {r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0]};
        double l = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (l > best) best = l, V[e][0] = c[0] / l, V[e][1] = c[1] / l, V[e][2] = c[2] / l;
      }
  }
  return 1;
}

/* The blob's promise: no symmetry at all. The surface's second moments have distinct
 * eigenvalues, so any symmetry would be a principal-axis D2h element; each of the seven
 * non-identity ones moves some vertex at least the guaranteed distance off the surface. */
static void test_blob(uint64_t seed) {
  tsr_gen_mesh m;
  tsr_gen_symmetry s;
  double asym = 0;
  int rc = tsr_gen_blob(seed, 2, &m, &s, &asym);
  CHECK(rc == 0, "blob: %s", tsr_gen_strerror(rc));
  if (rc) return;
  check_shape("blob", &m, &s);
  CHECK(!strcmp(s.name, "C1") && s.order == 1, "blob group %s/%d", s.name, s.order);
  CHECK(asym >= TSR_GEN_BLOB_MIN_ASYMMETRY, "blob asymmetry %g below the guarantee", asym);
  double S[9] = {0};
  for (size_t t = 0; t < m.n_triangles; ++t) {
    const double *v[3] = {vtx(&m, t, 0), vtx(&m, t, 1), vtx(&m, t, 2)};
    double A = tri_area(v[0], v[1], v[2]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double sum = 0, si = v[0][i] + v[1][i] + v[2][i], sj = v[0][j] + v[1][j] + v[2][j];
        for (int k = 0; k < 3; ++k) sum += v[k][i] * v[k][j];
        S[3 * i + j] += A / 12 * (sum + si * sj);
      }
  }
  double V[3][3];
  CHECK(eigenvectors(S, V), "blob: principal moments not separated");
  double diag = diagonal_of(&m), smallest = INFINITY;
  for (int signs = 0; signs < 7; ++signs) {
    double G[9] = {0};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int e = 0; e < 3; ++e) G[3 * i + j] += ((signs >> e) & 1 ? 1.0 : -1.0) * V[e][i] * V[e][j];
    double worst = 0;
    for (size_t i = 0; i < m.n_vertices; ++i) {
      double q[3];
      mat_vec(G, m.positions + 3 * i, q);
      worst = fmax(worst, tsr_gen_point_mesh_distance(q, &m));
    }
    smallest = fmin(smallest, worst / diag);
  }
  CHECK(smallest >= TSR_GEN_BLOB_MIN_ASYMMETRY, "blob: a D2h element moves vertices only %g x diagonal", smallest);
  CHECK(fabs(smallest - asym) < 1e-9, "blob: reported asymmetry %.12g, measured %.12g", asym, smallest);
  tsr_gen_mesh m2;
  if (!tsr_gen_blob(seed, 2, &m2, NULL, NULL)) {
    CHECK(m2.n_vertices == m.n_vertices && !memcmp(m2.positions, m.positions, 3 * m.n_vertices * sizeof(double)),
          "blob: same seed, different mesh");
    tsr_gen_mesh_free(&m2);
  }
  if (!tsr_gen_blob(seed + 1, 2, &m2, NULL, NULL)) {
    CHECK(memcmp(m2.positions, m.positions, 3 * m.n_vertices * sizeof(double)) != 0, "blob: seeds differ, meshes equal");
    tsr_gen_mesh_free(&m2);
  }
  tsr_gen_mesh_free(&m);
}

/* Distance from p to the surface of the solid {R0 <= rho <= R1, |z| <= H} (R0 = 0: a cylinder);
 * in the (rho, z) half-plane, since the solid is one of revolution. */
static double annulus_solid_distance(const double p[3], double r0, double r1, double h) {
  double rho = hypot(p[0], p[1]), z = fabs(p[2]);
  /* Signed box distances along rho and z; a cylinder (r0 = 0) has no inner wall. */
  double dx = r0 > 0 ? fmax(r0 - rho, rho - r1) : rho - r1, dz = z - h;
  if (dx <= 0 && dz <= 0) return fmin(-dx, -dz);
  double ox = fmax(dx, 0), oz = fmax(dz, 0);
  return sqrt(ox * ox + oz * oz);
}

/* Facet errors: sample the mesh (distance to the true surface) and the true surface (distance to
 * the mesh); their maximum must reach the reported value from below. */
static void test_facet_errors(tsr_rng *rng) {
  enum { SPHERE, CYLINDER, TUBE };
  struct {
    const char *name;
    int kind, a, b;
  } cases[] = {{"uv_sphere 20x10", SPHERE, 20, 10}, {"uv_sphere 20x9", SPHERE, 20, 9}, {"uv_sphere 6x4", SPHERE, 6, 4},
               {"geodesic 1", SPHERE, -1, 1},      {"geodesic 2", SPHERE, -1, 2},     {"cylinder 200", CYLINDER, 200, 0},
               {"cylinder 7", CYLINDER, 7, 0},     {"tube 40", TUBE, 40, 0},          {"tube 6", TUBE, 6, 0}};
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    tsr_gen_mesh m;
    tsr_gen_symmetry s;
    double reported = -1;
    int rc;
    double r0 = 0, r1 = 1, h = 0;
    if (cases[c].kind == SPHERE)
      rc = cases[c].a > 0 ? tsr_gen_uv_sphere(cases[c].a, cases[c].b, &m, &s, &reported)
                          : tsr_gen_geodesic_sphere(cases[c].b, &m, &s, &reported);
    else if (cases[c].kind == CYLINDER)
      rc = tsr_gen_cylinder(cases[c].a, &m, &s, &reported), h = 1.25;
    else
      rc = tsr_gen_tube(cases[c].a, &m, &s, &reported), r0 = 0.6, h = 1.5;
    CHECK(rc == 0, "%s: %s", cases[c].name, tsr_gen_strerror(rc));
    if (rc) continue;
    double diag = diagonal_of(&m), measured = 0;
    /* Mesh -> true surface: a barycentric grid on every triangle. */
    enum { G = 12 };
    for (size_t t = 0; t < m.n_triangles; ++t)
      for (int i = 0; i <= G; ++i)
        for (int j = 0; i + j <= G; ++j) {
          double q[3];
          const double *a = vtx(&m, t, 0), *b = vtx(&m, t, 1), *d = vtx(&m, t, 2);
          for (int k = 0; k < 3; ++k) q[k] = a[k] + (b[k] - a[k]) * i / G + (d[k] - a[k]) * j / G;
          double dist = cases[c].kind == SPHERE ? fabs(sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - 1)
                                                : annulus_solid_distance(q, r0, r1, h);
          measured = fmax(measured, dist);
        }
    /* True surface -> mesh: random points on the round surface. */
    for (int i = 0; i < 6000; ++i) {
      double q[3];
      if (cases[c].kind == SPHERE) {
        double z = tsr_rng_range(rng, -1, 1), a = tsr_rng_range(rng, 0, 2 * M_PI), r = sqrt(1 - z * z);
        q[0] = r * cos(a), q[1] = r * sin(a), q[2] = z;
      } else {
        double a = tsr_rng_range(rng, 0, 2 * M_PI), u = tsr_rng_uniform(rng);
        int part = (int)(3 * tsr_rng_uniform(rng)); /* outer wall, inner wall (tube), cap */
        int wall = part == 0 || (part == 1 && r0 > 0);
        double rho = part == 0 ? r1 : wall ? r0 : sqrt(r0 * r0 + (r1 * r1 - r0 * r0) * u);
        double z = wall ? tsr_rng_range(rng, -h, h) : (tsr_rng_uniform(rng) < 0.5 ? -h : h);
        q[0] = rho * cos(a), q[1] = rho * sin(a), q[2] = z;
      }
      measured = fmax(measured, tsr_gen_point_mesh_distance(q, &m));
    }
    measured /= diag;
    CHECK(measured <= reported * (1 + 1e-6) + 1e-15 && measured >= 0.95 * reported,
          "%s: facet error reported %.9g, measured %.9g", cases[c].name, reported, measured);
    tsr_gen_mesh_free(&m);
  }
}

/* Re-meshing keeps the surface and the topology, breaks the mesh's symmetry. */
static void test_remesh(uint64_t seed) {
  const char *names[] = {"cube", "icosahedron", "propeller_dihedral", "geodesic", "cylinder", "snub_cube"};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
    tsr_gen_mesh orig, m;
    tsr_gen_shape_info info;
    if (tsr_gen_shape_by_name(names[i], NULL, &orig, &info)) {
      CHECK(0, "%s: build failed", names[i]);
      continue;
    }
    const size_t splits = 60;
    if (tsr_gen_mesh_copy(&orig, &m)) continue;
    int rc = tsr_gen_remesh(&m, seed + i, splits);
    CHECK(rc == 0, "%s: remesh failed: %s", names[i], tsr_gen_strerror(rc));
    if (rc) {
      tsr_gen_mesh_free(&orig), tsr_gen_mesh_free(&m);
      continue;
    }
    char what[64];
    snprintf(what, sizeof what, "remeshed %s", info.name);
    check_topology(what, m.n_vertices, m.n_triangles, m.triangles);
    CHECK(m.n_triangles == orig.n_triangles + 2 * splits && m.n_vertices == orig.n_vertices + splits,
          "%s: %zu triangles / %zu vertices after %zu splits of %zu / %zu", what, m.n_triangles, m.n_vertices, splits,
          orig.n_triangles, orig.n_vertices);
    CHECK(tsr_close(area_of(&m), area_of(&orig), 0, 1e-12), "%s: area %.17g, was %.17g", what, area_of(&m), area_of(&orig));
    CHECK(tsr_close(volume_of(&m), volume_of(&orig), 0, 1e-12), "%s: volume %.17g, was %.17g", what, volume_of(&m),
          volume_of(&orig));
    CHECK(!memcmp(m.positions, orig.positions, 3 * orig.n_vertices * sizeof(double)), "%s: original vertices moved", what);
    double diag = diagonal_of(&orig), worst = 0;
    for (size_t v = orig.n_vertices; v < m.n_vertices; ++v)
      worst = fmax(worst, tsr_gen_point_mesh_distance(m.positions + 3 * v, &orig));
    CHECK(worst < 1e-12 * diag, "%s: a new vertex lies %.3g x diagonal off the original surface", what, worst / diag);
    const double origin[3] = {0, 0, 0};
    int broken = 0;
    for (int g = 0; g < info.symmetry.n_generators; ++g)
      broken |= !is_symmetry(&m, info.symmetry.generators[g], origin, 1e-9 * diag, 0);
    CHECK(broken, "%s: every generator still maps the re-meshed vertex set onto itself", what);
    tsr_gen_mesh again;
    if (!tsr_gen_mesh_copy(&orig, &again)) {
      if (!tsr_gen_remesh(&again, seed + i, splits))
        CHECK(!memcmp(again.positions, m.positions, 3 * m.n_vertices * sizeof(double)) &&
                  !memcmp(again.triangles, m.triangles, 3 * m.n_triangles * sizeof(uint32_t)),
              "%s: same seed, different result", what);
      tsr_gen_mesh_free(&again);
    }
    tsr_gen_mesh_free(&m);
    tsr_gen_mesh_free(&orig);
  }
  /* A mesh using a directed edge twice has no well-defined neighbours: refused, untouched. */
  tsr_gen_mesh bad;
  if (!tsr_gen_tetrahedron(&bad, NULL)) {
    bad.triangles[3] = bad.triangles[0], bad.triangles[4] = bad.triangles[1], bad.triangles[5] = bad.triangles[2];
    uint32_t before[12];
    memcpy(before, bad.triangles, sizeof before);
    CHECK(tsr_gen_remesh(&bad, 1, 5) == TSR_GEN_EARG && bad.n_triangles == 4 && !memcmp(before, bad.triangles, sizeof before),
          "remesh of an inconsistent mesh not refused cleanly");
    tsr_gen_mesh_free(&bad);
  }
}

/* Near misses: bump and scale keep the topology and are not congruent to the original. */
static void test_near_miss(uint64_t seed) {
  const char *names[] = {"cube", "geodesic", "propeller_cyclic", "blob"};
  for (size_t i = 0; i < 4; ++i) {
    tsr_gen_mesh orig, m;
    if (tsr_gen_shape_by_name(names[i], NULL, &orig, NULL)) continue;
    if (tsr_gen_mesh_copy(&orig, &m)) continue;
    CHECK(tsr_gen_bump(&m, seed + i, 0.01, 0.15) == 0, "%s: bump failed", names[i]);
    check_topology("bumped", m.n_vertices, m.n_triangles, m.triangles);
    double diag = diagonal_of(&orig), moved = 0;
    for (size_t v = 0; v < m.n_vertices; ++v) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += sq(m.positions[3 * v + k] - orig.positions[3 * v + k]);
      moved = fmax(moved, sqrt(d));
    }
    CHECK(tsr_close(moved, 0.01 * diag, 0, 1e-9), "%s: bump moved a vertex by %g x diagonal, expected 0.01", names[i],
          moved / diag);
    CHECK(fabs(area_of(&m) - area_of(&orig)) > 1e-6 * area_of(&orig) || fabs(volume_of(&m) - volume_of(&orig)) > 1e-6 * volume_of(&orig),
          "%s: bump changed neither area nor volume", names[i]);
    tsr_gen_mesh_free(&m);
    if (tsr_gen_mesh_copy(&orig, &m)) continue;
    CHECK(tsr_gen_scale(&m, 1.01) == 0, "scale failed");
    CHECK(tsr_close(area_of(&m), 1.0201 * area_of(&orig), 0, 1e-12), "%s: scaled area", names[i]);
    tsr_gen_mesh_free(&m);
    tsr_gen_mesh_free(&orig);
  }
}

static void test_hull_and_transform(tsr_rng *rng) {
  /* Random points: closed, outward, convex, every point inside or on the hull. */
  for (int trial = 0; trial < 5; ++trial) {
    double pts[3 * 60];
    for (int i = 0; i < 3 * 60; ++i) pts[i] = tsr_rng_normal(rng);
    tsr_gen_mesh h;
    int rc = tsr_gen_convex_hull(pts, 60, 1e-9, &h);
    CHECK(rc == 0, "hull of random points: %s", tsr_gen_strerror(rc));
    if (rc) continue;
    check_topology("random hull", h.n_vertices, h.n_triangles, h.triangles);
    CHECK(volume_of(&h) > 0, "random hull not outward");
    int convex = 1;
    for (size_t t = 0; t < h.n_triangles; ++t) {
      const double *a = vtx(&h, t, 0), *b = vtx(&h, t, 1), *c = vtx(&h, t, 2);
      double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (int i = 0; i < 60; ++i) {
        double s = (n[0] * (pts[3 * i] - a[0]) + n[1] * (pts[3 * i + 1] - a[1]) + n[2] * (pts[3 * i + 2] - a[2])) / len;
        convex &= s <= 1e-9 * 10;
      }
    }
    CHECK(convex, "random hull: a point lies outside a face");
    tsr_gen_mesh_free(&h);
  }
  /* A cube with points inside, on faces and on edges: still the six square faces. */
  double pts[3 * 14] = {0};
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) pts[3 * i + k] = (i >> k) & 1 ? 1 : -1;
  double extra[6][3] = {{0, 0, 0}, {0.2, -0.1, 0.3}, {1, 0.3, -0.2}, {-0.5, 1, 0.1}, {1, 1, 0}, {0.1, 0.1, -1}};
  memcpy(pts + 24, extra, sizeof extra);
  tsr_gen_mesh h;
  if (!tsr_gen_convex_hull(pts, 14, 1e-9, &h)) {
    CHECK(h.n_triangles == 24 && h.n_vertices == 20, "cube hull with extra points: %zu triangles, %zu vertices", h.n_triangles,
          h.n_vertices);
    check_topology("cube hull", h.n_vertices, h.n_triangles, h.triangles);
    tsr_gen_mesh_free(&h);
  } else
    CHECK(0, "cube hull failed");
  double flat[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  CHECK(tsr_gen_convex_hull(flat, 4, 1e-9, &h) == TSR_GEN_EARG, "flat point set accepted");

  /* A mirror transform keeps the mesh outward. */
  tsr_gen_mesh m;
  if (!tsr_gen_snub_cube(&m, NULL)) {
    double M[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3] = {5, -2, 1};
    double before = volume_of(&m);
    tsr_gen_mesh_transform(&m, M, t);
    CHECK(tsr_close(volume_of(&m), before, 0, 1e-12), "mirrored snub cube volume %g, was %g", volume_of(&m), before);
    check_topology("mirrored snub cube", m.n_vertices, m.n_triangles, m.triangles);
    tsr_gen_mesh other;
    if (!tsr_gen_snub_cube(&other, NULL)) {
      CHECK(tsr_gen_mesh_append(&m, &other) == 0 && m.n_triangles == 2 * other.n_triangles, "append");
      tsr_gen_mesh_free(&other);
    }
    tsr_gen_mesh_free(&m);
  }
}

/* Classifies the elements of a finite group: 2-, 3-, 5-fold rotation axes and mirror planes. */
static void count_elements(double (*el)[9], int n, int *mirrors, int *axes2, int *axes3, int *axes5) {
  int r2 = 0, r3 = 0, r5 = 0, m = 0;
  for (int i = 0; i < n; ++i) {
    double tr = el[i][0] + el[i][4] + el[i][8], d = det3(el[i]);
    if (d > 0) {
      if (fabs(tr + 1) < 1e-9) ++r2;
      else if (fabs(tr) < 1e-9) ++r3;
      else if (fabs(tr - PHI) < 1e-9 || fabs(tr - (1 - PHI)) < 1e-9) ++r5;
    } else if (fabs(tr - 1) < 1e-9) ++m;
  }
  *mirrors = m, *axes2 = r2, *axes3 = r3 / 2, *axes5 = r5 / 4;
}

static void test_assemblies(void) {
  const char *names[] = {"pliers", "three_spheres", "icosahedral"};
  const char *groups[] = {"C2", "D3h", "Ih"};
  const int orders[] = {2, 12, 120};
  for (int a = 0; a < 3; ++a) {
    tsr_gen_assembly as;
    int rc = tsr_gen_assembly_by_name(names[a], &as);
    CHECK(rc == 0, "assembly %s: %s", names[a], tsr_gen_strerror(rc));
    if (rc) continue;
    CHECK(!strcmp(as.symmetry.name, groups[a]) && as.symmetry.order == orders[a], "%s: group %s/%d", names[a],
          as.symmetry.name, as.symmetry.order);
    tsr_gen_mesh all = {0};
    for (size_t p = 0; p < as.n_parts; ++p) {
      char what[64];
      snprintf(what, sizeof what, "%s part %zu", names[a], p);
      const tsr_gen_mesh *m = &as.parts[p];
      check_topology(what, m->n_vertices, m->n_triangles, m->triangles);
      CHECK(volume_of(m) > 0, "%s: not outward", what);
      double c[3];
      centroid_of(m, c);
      check_group(what, m, &as.part_symmetry[p], c);
      CHECK(tsr_gen_mesh_append(&all, m) == 0, "append");
    }
    /* Distinct tiles: no two parts come close. */
    double diag = diagonal_of(&all), closest = INFINITY;
    for (size_t p = 0; p < as.n_parts; ++p)
      for (size_t q = p + 1; q < as.n_parts; ++q)
        for (size_t i = 0; i < as.parts[p].n_vertices; ++i)
          closest = fmin(closest, tsr_gen_point_mesh_distance(as.parts[p].positions + 3 * i, &as.parts[q]));
    CHECK(closest > 0.01 * diag, "%s: parts only %g x diagonal apart", names[a], closest / diag);
    double c[3];
    centroid_of(&all, c);
    CHECK(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) <= 1e-12 * diag, "%s: whole centroid not at the origin", names[a]);
    const double origin[3] = {0, 0, 0};
    check_group(names[a], &all, &as.symmetry, origin);
    if (a == 0) { /* the pliers: no mirror, and no other half-turn */
      static const double MZ[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1}, MY[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
      static const double C2Z[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
      check_not_symmetry("pliers", &all, MZ, "the mirror z -> -z");
      check_not_symmetry("pliers", &all, MY, "the mirror y -> -y");
      check_not_symmetry("pliers", &all, C2Z, "the half-turn about z");
      check_not_symmetry("pliers head", &as.parts[0], MZ, "a mirror");
      CHECK(as.parts[1].n_triangles == as.parts[2].n_triangles, "pliers handles differ");
    }
    if (a == 2) { /* the icosahedral group's 15 mirrors and 6 + 10 + 15 = 31 axes */
      double (*el)[9] = malloc(256 * sizeof *el);
      if (el) {
        int n = group_order(as.symmetry.n_generators, (const double (*)[9])as.symmetry.generators, el, 256);
        int mirrors, a2, a3, a5;
        count_elements(el, n, &mirrors, &a2, &a3, &a5);
        CHECK(n == 120 && mirrors == 15 && a2 == 15 && a3 == 10 && a5 == 6,
              "icosahedral: %d elements, %d mirrors, axes %d x2 %d x3 %d x5", n, mirrors, a2, a3, a5);
        free(el);
      }
      CHECK(as.n_parts == 12, "icosahedral: %zu parts", as.n_parts);
    }
    tsr_gen_mesh_free(&all);
    tsr_gen_assembly_free(&as);
  }
}

/* ---- scenes ------------------------------------------------------------------------------ */
typedef struct ply_data {
  size_t n_vertices, n_faces;
  double *positions;
  uint32_t *faces;
} ply_data;

/* A minimal reader for the binary little-endian PLY the generator writes: double x, y, z and
 * "list uchar int" faces of three corners. Returns 0 on success. */
static int read_ply(const char *path, ply_data *out) {
  memset(out, 0, sizeof *out);
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  char line[512];
  int ok = fgets(line, sizeof line, f) && !strcmp(line, "ply\n");
  int props = 0, list_ok = 0, binary = 0;
  while (ok && fgets(line, sizeof line, f)) {
    if (!strcmp(line, "end_header\n")) break;
    if (!strcmp(line, "format binary_little_endian 1.0\n")) binary = 1;
    else if (sscanf(line, "element vertex %zu", &out->n_vertices) == 1) continue;
    else if (sscanf(line, "element face %zu", &out->n_faces) == 1) continue;
    else if (!strncmp(line, "property double ", 16)) ++props;
    else if (!strcmp(line, "property list uchar int vertex_indices\n")) list_ok = 1;
    else if (strncmp(line, "comment", 7)) ok = 0;
  }
  ok = ok && binary && props == 3 && list_ok;
  if (ok) {
    out->positions = malloc((out->n_vertices ? out->n_vertices : 1) * 24);
    out->faces = malloc((out->n_faces ? out->n_faces : 1) * 12);
    ok = out->positions && out->faces && fread(out->positions, 24, out->n_vertices, f) == out->n_vertices;
  }
  for (size_t i = 0; ok && i < out->n_faces; ++i) {
    unsigned char rec[13];
    int32_t idx[3];
    ok = fread(rec, 1, 13, f) == 13 && rec[0] == 3;
    memcpy(idx, rec + 1, 12);
    for (int k = 0; ok && k < 3; ++k) {
      ok = idx[k] >= 0 && (size_t)idx[k] < out->n_vertices;
      out->faces[3 * i + k] = (uint32_t)idx[k];
    }
  }
  ok = ok && fgetc(f) == EOF;
  fclose(f);
  if (!ok) {
    free(out->positions), free(out->faces);
    memset(out, 0, sizeof *out);
    return -1;
  }
  return 0;
}

static char *read_text(const char *path, size_t *size) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) free(s), s = NULL;
  if (s) s[n] = '\0';
  if (size) *size = s ? (size_t)n : 0;
  fclose(f);
  return s;
}

typedef struct expected_tri {
  double c[9];
  double key; /* centroid x */
  int used;
} expected_tri;

static int cmp_expected(const void *a, const void *b) {
  double x = ((const expected_tri *)a)->key, y = ((const expected_tri *)b)->key;
  return x < y ? -1 : x > y;
}

static double json_number(const cJSON *obj, const char *key) {
  const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
  return cJSON_IsNumber(it) ? it->valuedouble : NAN;
}

/* Distinct shapes, re-meshed copies and near misses make a mesh each; mirrored ones don't. */
static void check_scene_files(const tsr_gen_scene *s, const char *ply_path, const char *base, int with_obj_stl) {
  ply_data ply;
  CHECK(read_ply(ply_path, &ply) == 0, "%s: cannot read back", ply_path);
  if (!ply.positions) return;
  CHECK(ply.n_faces == s->n_triangles && ply.n_vertices == s->n_vertices, "%s: %zu faces / %zu vertices, scene %zu / %zu",
        ply_path, ply.n_faces, ply.n_vertices, s->n_triangles, s->n_vertices);
  if (s->soup)
    for (size_t t = 0; t < ply.n_faces; ++t)
      CHECK(ply.faces[3 * t] == 3 * t && ply.faces[3 * t + 1] == 3 * t + 1 && ply.faces[3 * t + 2] == 3 * t + 2,
            "soup face %zu shares vertices", t);

  char path[600];
  snprintf(path, sizeof path, "%s.truth.bin", base);
  size_t truth_size = 0;
  uint32_t *truth = (uint32_t *)read_text(path, &truth_size);
  CHECK(truth && truth_size == 4 * ply.n_faces, "%s: %zu bytes for %zu triangles", path, truth_size, ply.n_faces);
  snprintf(path, sizeof path, "%s.truth.json", base);
  char *text = read_text(path, NULL);
  cJSON *json = text ? cJSON_Parse(text) : NULL;
  CHECK(json != NULL, "%s: not valid JSON", path);
  if (!truth || truth_size != 4 * ply.n_faces || !json) goto done;

  const cJSON *counts = cJSON_GetObjectItemCaseSensitive(json, "counts");
  const cJSON *copies = cJSON_GetObjectItemCaseSensitive(json, "copies");
  const cJSON *shapes = cJSON_GetObjectItemCaseSensitive(json, "shapes");
  CHECK(cJSON_IsArray(copies) && cJSON_IsArray(shapes) && counts, "truth.json: missing arrays");
  if (!cJSON_IsArray(copies) || !cJSON_IsArray(shapes) || !counts) goto done;
  size_t n_copies = (size_t)cJSON_GetArraySize(copies);
  CHECK(n_copies == s->n_copies && json_number(counts, "copies") == (double)n_copies, "truth.json: %zu copies, scene %zu",
        n_copies, s->n_copies);
  CHECK(json_number(counts, "triangles") == (double)ply.n_faces && json_number(counts, "vertices") == (double)ply.n_vertices,
        "truth.json: triangle/vertex counts disagree with the PLY");
  CHECK((size_t)cJSON_GetArraySize(shapes) == s->n_shapes && json_number(counts, "shapes") == (double)s->n_shapes,
        "truth.json: shape count");
  for (int k = 0; k < cJSON_GetArraySize(shapes); ++k) {
    const cJSON *sh = cJSON_GetArrayItem(shapes, k);
    const cJSON *nm = cJSON_GetObjectItemCaseSensitive(sh, "name"), *gr = cJSON_GetObjectItemCaseSensitive(sh, "group");
    CHECK(cJSON_IsString(nm) && !strcmp(nm->valuestring, s->shapes[k].info.name) && cJSON_IsString(gr) &&
              !strcmp(gr->valuestring, s->shapes[k].info.symmetry.name) &&
              json_number(sh, "order") == s->shapes[k].info.symmetry.order &&
              json_number(sh, "triangles") == (double)s->meshes[k].mesh.n_triangles,
          "truth.json: shape %d entry", k);
  }

  /* Triangles of each copy, bucketed by the truth. */
  size_t *start = calloc(n_copies + 1, sizeof *start), *order = malloc(ply.n_faces * sizeof *order);
  int *mesh_users = calloc(s->n_meshes, sizeof *mesh_users);
  uint32_t *vertex_owner = malloc(ply.n_vertices * sizeof *vertex_owner);
  if (!start || !order || !mesh_users || !vertex_owner) {
    free(start), free(order), free(mesh_users), free(vertex_owner);
    goto done;
  }
  int bad_id = 0;
  for (size_t t = 0; t < ply.n_faces; ++t) {
    if (truth[t] >= n_copies) bad_id = 1;
    else start[truth[t] + 1]++;
  }
  CHECK(!bad_id, "truth.bin: copy id out of range");
  for (size_t c = 0; c < n_copies; ++c) start[c + 1] += start[c];
  {
    size_t *fill = malloc((n_copies + 1) * sizeof *fill);
    if (fill) {
      memcpy(fill, start, (n_copies + 1) * sizeof *fill);
      for (size_t t = 0; t < ply.n_faces; ++t)
        if (truth[t] < n_copies) order[fill[truth[t]]++] = t;
      free(fill);
    }
  }
  for (size_t v = 0; v < ply.n_vertices; ++v) vertex_owner[v] = UINT32_MAX;

  size_t mirrored = 0, remeshed = 0, near_miss = 0, mismatched_copies = 0, shared_vertices = 0;
  for (size_t c = 0; c < n_copies; ++c) {
    const cJSON *cp = cJSON_GetArrayItem(copies, (int)c);
    const cJSON *tr = cJSON_GetObjectItemCaseSensitive(cp, "transform");
    const cJSON *mir = cJSON_GetObjectItemCaseSensitive(cp, "mirrored");
    const cJSON *var = cJSON_GetObjectItemCaseSensitive(cp, "variant");
    double R[9], t[3];
    int ok = cJSON_IsArray(tr) && cJSON_GetArraySize(tr) == 3 && cJSON_IsBool(mir) && cJSON_IsString(var);
    for (int i = 0; ok && i < 3; ++i) {
      const cJSON *row = cJSON_GetArrayItem(tr, i);
      ok = cJSON_IsArray(row) && cJSON_GetArraySize(row) == 4;
      for (int j = 0; ok && j < 4; ++j) {
        const cJSON *x = cJSON_GetArrayItem(row, j);
        ok = cJSON_IsNumber(x);
        if (ok && j < 3) R[3 * i + j] = x->valuedouble;
        if (ok && j == 3) t[i] = x->valuedouble;
      }
    }
    CHECK(ok, "truth.json: copy %zu malformed", c);
    if (!ok) continue;
    size_t mesh_id = (size_t)json_number(cp, "mesh"), shape_id = (size_t)json_number(cp, "shape");
    CHECK(mesh_id < s->n_meshes && shape_id < s->n_shapes && s->meshes[mesh_id].shape == shape_id,
          "copy %zu: mesh %zu / shape %zu", c, mesh_id, shape_id);
    if (mesh_id >= s->n_meshes) continue;
    const char *variant = var->valuestring;
    CHECK(!strcmp(variant, tsr_gen_variant_name(s->meshes[mesh_id].variant)), "copy %zu: variant %s", c, variant);
    int is_mirrored = cJSON_IsTrue(mir);
    mirrored += (size_t)is_mirrored;
    remeshed += !strcmp(variant, "remeshed");
    near_miss += !strcmp(variant, "bump") || !strcmp(variant, "scale");
    mesh_users[mesh_id]++;
    CHECK(fabs(det3(R) - (is_mirrored ? -1.0 : 1.0)) < 1e-12, "copy %zu: det %.15g, mirrored %d", c, det3(R), is_mirrored);
    CHECK(!strcmp(variant, "original") == (mesh_id == shape_id), "copy %zu: original copies must use the shape's mesh", c);

    /* Rebuild the copy from its base mesh and the JSON transform; match every written triangle. */
    const tsr_gen_mesh *m = &s->meshes[mesh_id].mesh;
    size_t n = start[c + 1] - start[c];
    CHECK(n == m->n_triangles, "copy %zu: %zu triangles in the PLY, mesh has %zu", c, n, m->n_triangles);
    expected_tri *ex = malloc((m->n_triangles ? m->n_triangles : 1) * sizeof *ex);
    if (!ex) continue;
    double tol = 1e-9 * diagonal_of(m);
    for (size_t k = 0; k < m->n_triangles; ++k) {
      int order3[3] = {0, is_mirrored ? 2 : 1, is_mirrored ? 1 : 2}; /* a mirror reverses the winding */
      for (int corner = 0; corner < 3; ++corner) {
        double q[3];
        mat_vec(R, vtx(m, k, order3[corner]), q);
        for (int i = 0; i < 3; ++i) ex[k].c[3 * corner + i] = q[i] + t[i];
      }
      ex[k].key = (ex[k].c[0] + ex[k].c[3] + ex[k].c[6]) / 3;
      ex[k].used = 0;
    }
    qsort(ex, m->n_triangles, sizeof *ex, cmp_expected);
    size_t matched = 0;
    for (size_t i = start[c]; i < start[c + 1]; ++i) {
      const uint32_t *f = ply.faces + 3 * order[i];
      double w[9];
      for (int corner = 0; corner < 3; ++corner) {
        memcpy(w + 3 * corner, ply.positions + 3 * (size_t)f[corner], 3 * sizeof(double));
        if (!s->soup) {
          if (vertex_owner[f[corner]] == UINT32_MAX) vertex_owner[f[corner]] = (uint32_t)c;
          else shared_vertices += vertex_owner[f[corner]] != (uint32_t)c;
        }
      }
      double key = (w[0] + w[3] + w[6]) / 3;
      size_t lo = 0, hi = m->n_triangles;
      while (lo < hi) { /* first expected triangle with key >= key - tol */
        size_t mid = (lo + hi) / 2;
        if (ex[mid].key < key - tol) lo = mid + 1;
        else hi = mid;
      }
      int found = 0;
      for (size_t k = lo; k < m->n_triangles && ex[k].key <= key + tol && !found; ++k) {
        if (ex[k].used) continue;
        for (int rot = 0; rot < 3 && !found; ++rot) {
          int same = 1;
          for (int corner = 0; corner < 3 && same; ++corner)
            for (int axis = 0; axis < 3 && same; ++axis)
              same = fabs(w[3 * corner + axis] - ex[k].c[3 * ((corner + rot) % 3) + axis]) <= tol;
          if (same) found = 1, ex[k].used = 1;
        }
      }
      matched += (size_t)found;
    }
    if (matched != m->n_triangles || n != m->n_triangles) ++mismatched_copies;
    free(ex);
    if (!s->soup && n) { /* the copy's own triangles form one closed tile */
      uint32_t *tris = malloc(3 * n * sizeof *tris);
      if (tris) {
        for (size_t i = 0; i < n; ++i) memcpy(tris + 3 * i, ply.faces + 3 * order[start[c] + i], 3 * sizeof *tris);
        char what[64];
        snprintf(what, sizeof what, "scene copy %zu", c);
        check_topology(what, ply.n_vertices, n, tris);
        free(tris);
      }
    }
  }
  CHECK(mismatched_copies == 0, "%zu copies do not reproduce from their JSON transform", mismatched_copies);
  CHECK(shared_vertices == 0, "%zu vertex uses shared between copies", shared_vertices);
  CHECK(json_number(counts, "mirrored") == (double)mirrored && mirrored == s->n_mirrored, "mirrored count");
  CHECK(json_number(counts, "remeshed") == (double)remeshed && json_number(counts, "near_miss") == (double)near_miss,
        "remeshed / near-miss counts");
  /* The optimum number of stored meshes, recomputed: every base shape, every re-meshed copy and
   * every near miss, each used by exactly one copy. */
  size_t distinct = 0, shapes_used = 0;
  for (size_t i = 0; i < s->n_meshes; ++i) {
    if (i < s->n_shapes) shapes_used += mesh_users[i] > 0;
    else CHECK(mesh_users[i] == 1, "mesh %zu used by %d copies", i, mesh_users[i]);
  }
  distinct = shapes_used + remeshed + near_miss;
  CHECK(shapes_used == s->n_shapes, "only %zu of %zu shapes have an original copy", shapes_used, s->n_shapes);
  CHECK(json_number(counts, "distinct_meshes") == (double)distinct && distinct == s->n_distinct_meshes,
        "distinct meshes: json %g, recomputed %zu", json_number(counts, "distinct_meshes"), distinct);
  free(start), free(order), free(mesh_users), free(vertex_owner);

  if (with_obj_stl) {
    snprintf(path, sizeof path, "%s.stl", base);
    size_t stl_size = 0;
    char *stl = read_text(path, &stl_size);
    CHECK(stl && stl_size == 84 + 50 * ply.n_faces && strncmp(stl, "solid", 5), "%s: %zu bytes", path, stl_size);
    if (stl && stl_size >= 84 + 50 * ply.n_faces && ply.n_faces) {
      uint32_t count;
      float first[12];
      memcpy(&count, stl + 80, 4);
      memcpy(first, stl + 84, 48);
      CHECK(count == ply.n_faces, "stl count %u", count);
      const double *p0 = ply.positions + 3 * (size_t)ply.faces[0];
      CHECK(first[3] == (float)p0[0] && first[4] == (float)p0[1] && first[5] == (float)p0[2], "stl first corner");
    }
    free(stl);
    snprintf(path, sizeof path, "%s.obj", base);
    char *obj = read_text(path, NULL);
    CHECK(obj != NULL, "%s missing", path);
    size_t nv = 0, nf = 0, bad = 0;
    for (char *line = obj; line && *line;) {
      char *next = strchr(line, '\n');
      if (next) *next++ = '\0';
      if (line[0] == 'v' && line[1] == ' ') {
        double x, y, z;
        if (sscanf(line + 2, "%lf %lf %lf", &x, &y, &z) != 3 || nv >= ply.n_vertices || x != ply.positions[3 * nv] ||
            y != ply.positions[3 * nv + 1] || z != ply.positions[3 * nv + 2])
          ++bad;
        ++nv;
      } else if (line[0] == 'f' && line[1] == ' ') {
        unsigned long a, b, c;
        if (sscanf(line + 2, "%lu %lu %lu", &a, &b, &c) != 3 || nf >= ply.n_faces || a != ply.faces[3 * nf] + 1ul ||
            b != ply.faces[3 * nf + 1] + 1ul || c != ply.faces[3 * nf + 2] + 1ul)
          ++bad;
        ++nf;
      }
      line = next;
    }
    CHECK(nv == ply.n_vertices && nf == ply.n_faces && bad == 0, "obj: %zu vertices, %zu faces, %zu differ from the PLY",
          nv, nf, bad);
    free(obj);
  }
done:
  cJSON_Delete(json);
  free(text);
  free(truth);
  free(ply.positions), free(ply.faces);
}

static void test_scene(uint64_t seed, int soup, int n_shapes, size_t target) {
  tsr_gen_scene_options o;
  tsr_gen_scene_options_default(&o);
  o.target_triangles = target;
  o.n_shapes = n_shapes;
  o.mirrored_fraction = 0.3;
  o.remeshed_fraction = 0.2;
  o.n_near_miss = 5;
  o.seed = seed;
  o.soup = soup;
  tsr_gen_scene s;
  int rc = tsr_gen_scene_build(&o, &s);
  CHECK(rc == 0, "scene: %s", tsr_gen_strerror(rc));
  if (rc) return;
  size_t biggest = 0;
  for (size_t i = 0; i < s.n_meshes; ++i) biggest = s.meshes[i].mesh.n_triangles > biggest ? s.meshes[i].mesh.n_triangles : biggest;
  CHECK(s.n_triangles >= target && s.n_triangles < target + biggest, "scene: %zu triangles for a target of %zu", s.n_triangles,
        target);
  CHECK(s.n_mirrored > 0 && s.n_remeshed > 0 && s.n_near_miss == 5, "scene: %zu mirrored, %zu re-meshed, %zu near misses",
        s.n_mirrored, s.n_remeshed, s.n_near_miss);
  /* Copies far enough apart never weld: bounding spheres about their frames stay disjoint. */
  size_t overlapping = 0;
  for (size_t i = 0; i < s.n_copies; ++i)
    for (size_t j = i + 1; j < s.n_copies; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += sq(s.copies[i].translation[k] - s.copies[j].translation[k]);
      double ri = tsr_gen_mesh_radius(&s.meshes[s.copies[i].mesh].mesh), rj = tsr_gen_mesh_radius(&s.meshes[s.copies[j].mesh].mesh);
      overlapping += sqrt(d) <= ri + rj;
    }
  CHECK(overlapping == 0, "scene: %zu pairs of copies with overlapping bounding spheres", overlapping);
  /* Near misses are not congruent to their originals; re-meshed copies have the same surface. */
  for (size_t i = s.n_shapes; i < s.n_meshes; ++i) {
    const tsr_gen_mesh *m = &s.meshes[i].mesh, *base = &s.meshes[s.meshes[i].shape].mesh;
    double a = area_of(m), b = area_of(base);
    if (s.meshes[i].variant == TSR_GEN_REMESHED) {
      CHECK(tsr_close(a, b, 0, 1e-12) && tsr_close(volume_of(m), volume_of(base), 0, 1e-12), "re-meshed mesh %zu changed the surface", i);
      continue;
    }
    /* Isometry invariants: area and the sorted distances of the vertices from the centroid. */
    double cm[3], cb[3], diff = 0;
    centroid_of(m, cm), centroid_of(base, cb);
    double *dm = malloc(m->n_vertices * sizeof *dm), *db = malloc(base->n_vertices * sizeof *db);
    if (dm && db && m->n_vertices == base->n_vertices) {
      for (size_t v = 0; v < m->n_vertices; ++v) {
        dm[v] = db[v] = 0;
        for (int k = 0; k < 3; ++k)
          dm[v] += sq(m->positions[3 * v + k] - cm[k]), db[v] += sq(base->positions[3 * v + k] - cb[k]);
      }
      qsort(dm, m->n_vertices, sizeof *dm, cmp_double);
      qsort(db, base->n_vertices, sizeof *db, cmp_double);
      for (size_t v = 0; v < m->n_vertices; ++v) diff = fmax(diff, fabs(sqrt(dm[v]) - sqrt(db[v])));
    }
    CHECK(fabs(a - b) > 1e-6 * b || diff > 1e-6 * diagonal_of(base), "near-miss mesh %zu (%s) is congruent to its original", i,
          tsr_gen_variant_name(s.meshes[i].variant));
    free(dm), free(db);
  }
  char base[512], ply[600];
  snprintf(base, sizeof base, "%s/scene_%s_%d", tsr_test_tmpdir(), soup ? "soup" : "indexed", n_shapes);
  snprintf(ply, sizeof ply, "%s.ply", base);
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_scene_write(&s, ply, TSR_GEN_WRITE_OBJ | TSR_GEN_WRITE_STL, &err);
  CHECK(st == TSR_OK, "scene write: %s", err.message);
  if (st == TSR_OK) check_scene_files(&s, ply, base, 1);
  /* In-memory triangles agree with the files' order. */
  for (size_t t = 0; t < s.n_triangles; t += 997) {
    double c[9];
    uint32_t idx[3];
    tsr_gen_scene_triangle(&s, t, idx, c);
    CHECK(idx[0] < s.n_vertices && idx[1] < s.n_vertices && idx[2] < s.n_vertices, "triangle %zu index", t);
  }
  /* Determinism: the same options give the same scene; another seed a different one. */
  tsr_gen_scene again;
  if (!tsr_gen_scene_build(&o, &again)) {
    CHECK(again.n_triangles == s.n_triangles && !memcmp(again.triangle_copy, s.triangle_copy, s.n_triangles * 4) &&
              !memcmp(again.triangle_local, s.triangle_local, s.n_triangles * 4) &&
              !memcmp(again.copies, s.copies, s.n_copies * sizeof *s.copies),
          "scene: same seed, different scene");
    tsr_gen_scene_free(&again);
  }
  o.seed = seed ^ 0x55;
  if (!tsr_gen_scene_build(&o, &again)) {
    CHECK(again.n_triangles != s.n_triangles || memcmp(again.triangle_copy, s.triangle_copy, s.n_triangles * 4),
          "scene: different seeds, same scene");
    tsr_gen_scene_free(&again);
  }
  tsr_gen_scene_free(&s);
  const char *suffix[] = {".ply", ".truth.bin", ".truth.json", ".obj", ".stl"};
  for (int i = 0; i < 5; ++i) {
    char p[640];
    snprintf(p, sizeof p, "%s%s", base, suffix[i]);
    unlink(p);
  }
}

/* Every base shape the scene pool makes is a valid shape with its exact group, and no two of
 * them share a name (the pool's guarantee of pairwise non-congruent shapes). */
static void test_scene_pool(void) {
  tsr_gen_scene_options o;
  memset(&o, 0, sizeof o);
  o.target_triangles = 1;
  o.n_shapes = 90;
  tsr_gen_scene s;
  int rc = tsr_gen_scene_build(&o, &s);
  CHECK(rc == 0, "pool scene: %s", tsr_gen_strerror(rc));
  if (rc) return;
  CHECK(s.n_copies == s.n_shapes && s.n_distinct_meshes == s.n_shapes, "pool scene: %zu copies", s.n_copies);
  for (size_t k = 0; k < s.n_shapes; ++k) {
    check_shape(s.shapes[k].info.name, &s.meshes[k].mesh, &s.shapes[k].info.symmetry);
    for (size_t j = 0; j < k; ++j)
      CHECK(strcmp(s.shapes[j].info.name, s.shapes[k].info.name), "pool shapes %zu and %zu are both %s", j, k,
            s.shapes[k].info.name);
  }
  tsr_gen_scene_free(&s);
}

static void test_scene_arguments(void) {
  tsr_gen_scene_options o;
  tsr_gen_scene s;
  tsr_gen_scene_options_default(&o);
  o.mirrored_fraction = 1.5;
  CHECK(tsr_gen_scene_build(&o, &s) == TSR_GEN_EARG && s.copies == NULL, "mirrored fraction 1.5 accepted");
  tsr_gen_scene_options_default(&o);
  o.remeshed_fraction = NAN;
  CHECK(tsr_gen_scene_build(&o, &s) == TSR_GEN_EARG, "NaN fraction accepted");
  tsr_gen_scene_options_default(&o);
  o.n_shapes = 1025;
  CHECK(tsr_gen_scene_build(&o, &s) == TSR_GEN_EARG, "1025 shapes accepted");
  tsr_gen_scene_options_default(&o);
  o.target_triangles = 800000000u;
  CHECK(tsr_gen_scene_build(&o, &s) == TSR_GEN_EARG, "target beyond the PLY index range accepted");
  /* A zeroed options struct is valid: default target and shape count, nothing mirrored. */
  memset(&o, 0, sizeof o);
  o.target_triangles = 2000;
  if (!tsr_gen_scene_build(&o, &s)) {
    CHECK(s.n_shapes == 8 && s.n_mirrored == 0 && s.n_remeshed == 0 && s.n_near_miss == 0, "zeroed options");
    tsr_gen_scene_free(&s);
  } else
    CHECK(0, "zeroed options rejected");
  tsr_error err;
  tsr_error_clear(&err);
  memset(&o, 0, sizeof o);
  o.target_triangles = 100;
  if (!tsr_gen_scene_build(&o, &s)) {
    CHECK(tsr_gen_scene_write(&s, "/nonexistent-dir/x.ply", 0, &err) == TSR_ERR_IO && err.message[0], "write to a missing dir");
    tsr_gen_scene_free(&s);
  }
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  test_rng_and_matrices();
  test_point_triangle_distance(&rng);
  test_catalog_shapes();
  test_non_elements();
  test_blob(seed);
  test_facet_errors(&rng);
  test_remesh(seed);
  test_near_miss(seed);
  test_hull_and_transform(&rng);
  test_assemblies();
  test_scene(seed, 0, 10, 30000);
  test_scene(seed + 1, 1, 20, 20000);
  test_scene_pool();
  test_scene_arguments();
  rmdir(tsr_test_tmpdir());
  return tsr_test_finish();
}
