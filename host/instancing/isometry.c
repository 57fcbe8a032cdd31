/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Isometries between congruent shapes (thesis §4.5.3, "Finding a seed transform" and
 * Property 4; continuous cases §8.3.3) and mesh-level matching for lossless instancing.
 *
 * Seed: the critical directions of M^{2p} with their values are labels that any isometry
 * preserves (M_B(Jω) = M_A(ω)). Two non-parallel labelled directions of A matched to two of B
 * fix J up to the reflection through their plane; both handednesses and every sign are
 * returned and the caller verifies them on the shapes. Order 2 is read from the eigenvectors
 * of the quadratic form M^2 (its critical points) in closed form; higher orders use the
 * critical-point search of sym_axes.c. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poly3.h"
#include "sym_axes.h"
#include "tessera/isometry.h"
#include "tessera/moments.h"
#include "util.h"
#include "vec3.h"

typedef tsr_labelled_direction labelled;

static void normalize3(double *v) {
  double n = sqrt(dot3(v, v));
  if (n > 0) v[0] /= n, v[1] /= n, v[2] /= n;
}

/* Isolated labelled critical directions of order 2p; returns their number. */
static int directions(const double *coeffs, int p, int grid_level, double label_tol, labelled *out, int cap) {
  double mean = fabs(tsr_moment_mean(coeffs, p));
  int n = 0;
  if (p == 1) {
    double poly[6];
    tsr_moment_polynomial(coeffs, 1, poly);
    double Q[9] = {poly[0], poly[1] / 2, poly[2] / 2, poly[1] / 2, poly[3], poly[4] / 2, poly[2] / 2, poly[4] / 2, poly[5]};
    double w[3], V[9];
    tsr_sym_eigen3(Q, w, V);
    for (int i = 0; i < 3; ++i) {
      int distinct = 1;
      for (int j = 0; j < 3; ++j)
        if (j != i && fabs(w[j] - w[i]) <= label_tol * mean) distinct = 0;
      if (!distinct || n == cap) continue; /* a repeated eigenvalue spans a plane of critical points */
      out[n].d[0] = V[i], out[n].d[1] = V[3 + i], out[n].d[2] = V[6 + i];
      out[n].value = w[i];
      ++n;
    }
  } else {
    tsr_critical_dir found[512];
    int k = tsr_moment_critical_points_level(coeffs, p, grid_level, found, 512);
    for (int i = 0; i < k && n < cap; ++i) {
      if (found[i].kind == 2) continue; /* on a circle or plateau: not a fixed direction */
      memcpy(out[n].d, found[i].dir, 3 * sizeof(double));
      out[n].value = found[i].value;
      ++n;
    }
  }
  for (int i = 0; i < n; ++i) {
    out[i].mult = 0;
    for (int j = 0; j < n; ++j) out[i].mult += fabs(out[j].value - out[i].value) <= label_tol * mean;
  }
  return n;
}

/* Columns u, w, ±u×w with w the part of v perpendicular to u. */
static void frame_of(const double u[3], const double v[3], int handed, double F[9]) {
  double w[3] = {v[0] - dot3(u, v) * u[0], v[1] - dot3(u, v) * u[1], v[2] - dot3(u, v) * u[2]};
  normalize3(w);
  double x[3];
  cross3(u, w, x);
  for (int r = 0; r < 3; ++r) F[3 * r] = u[r], F[3 * r + 1] = w[r], F[3 * r + 2] = handed * x[r];
}

static int add_unique(double (*out)[9], int n, int cap, const double M[9]) {
  for (int i = 0; i < n; ++i) {
    double d = 0;
    for (int k = 0; k < 9; ++k) d = fmax(d, fabs(out[i][k] - M[k]));
    if (d < 1e-9) return n;
  }
  if (n < cap) memcpy(out[n++], M, 9 * sizeof(double));
  return n;
}

/* Shortest rotation taking unit a to unit b (Theorem 9's q0); a half-turn about any
 * perpendicular axis when they are opposite. */
static void shortest_rotation(const double a[3], const double b[3], double R[9]) {
  double axis[3];
  cross3(a, b, axis);
  double s = sqrt(dot3(axis, axis)), c = dot3(a, b);
  if (s < 1e-12) {
    if (c > 0) {
      double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      memcpy(R, I, sizeof I);
      return;
    }
    double h[3] = {1, 0, 0};
    if (fabs(a[0]) > 0.9) h[0] = 0, h[1] = 1;
    cross3(a, h, axis);
    normalize3(axis);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R[3 * i + j] = 2 * axis[i] * axis[j] - (i == j);
    return;
  }
  for (int k = 0; k < 3; ++k) axis[k] /= s;
  double t = 1 - c, x = axis[0], y = axis[1], z = axis[2];
  R[0] = t * x * x + c, R[1] = t * x * y - s * z, R[2] = t * x * z + s * y;
  R[3] = t * x * y + s * z, R[4] = t * y * y + c, R[5] = t * y * z - s * x;
  R[6] = t * x * z - s * y, R[7] = t * y * z + s * x, R[8] = t * z * z + c;
}

static void matmul(const double *A, const double *B, double *C) {
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(C, T, sizeof T);
}

int tsr_isometry_labels(const double *coeffs, int p, double label_tol, tsr_labelled_direction *out, int cap) {
  return directions(coeffs, p, 4, label_tol, out, cap < TSR_ISOMETRY_MAX_LABELS ? cap : TSR_ISOMETRY_MAX_LABELS);
}

int tsr_isometry_candidates(const double *ca, const double *cb, int P, int p, double label_tol, double angle_tol,
                            double (*out)[9], int cap, int *n_axes) {
  (void)P;
  labelled A[TSR_ISOMETRY_MAX_LABELS];
  int na = directions(ca, p, 4, label_tol, A, TSR_ISOMETRY_MAX_LABELS);
  return tsr_isometry_candidates_labelled(ca, A, na, cb, p, label_tol, angle_tol, out, cap, n_axes);
}

int tsr_isometry_candidates_labelled(const double *ca, const tsr_labelled_direction *A, int na, const double *cb, int p,
                                     double label_tol, double angle_tol, double (*out)[9], int cap, int *n_axes) {
  labelled B[TSR_ISOMETRY_MAX_LABELS];
  *n_axes = 0;
  if (na == 0) return 0;
  int nb = directions(cb, p, 4, label_tol, B, TSR_ISOMETRY_MAX_LABELS);
  if (nb == 0) return 0;
  double mean = fabs(tsr_moment_mean(ca, p));
  /* a1: the rarest label; a2: the rarest among the directions not parallel to a1, then the
   * most perpendicular */
  int i1 = 0;
  for (int i = 1; i < na; ++i)
    if (A[i].mult < A[i1].mult) i1 = i;
  int i2 = -1;
  for (int i = 0; i < na; ++i) {
    if (i == i1 || fabs(dot3(A[i].d, A[i1].d)) > 0.95) continue;
    if (i2 < 0 || A[i].mult < A[i2].mult ||
        (A[i].mult == A[i2].mult && fabs(dot3(A[i].d, A[i1].d)) < fabs(dot3(A[i2].d, A[i1].d))))
      i2 = i;
  }
  int n = 0;
  if (i2 < 0) { /* one fixed direction: map the axis; the turn about it is left to the caller */
    *n_axes = 1;
    for (int j = 0; j < nb; ++j) {
      if (fabs(B[j].value - A[i1].value) > label_tol * mean) continue;
      for (int s = -1; s <= 1; s += 2) {
        double bj[3] = {s * B[j].d[0], s * B[j].d[1], s * B[j].d[2]}, R[9], M[9];
        shortest_rotation(A[i1].d, bj, R);
        n = add_unique(out, n, cap, R);
        /* the mirrored copy: a mirror containing A's axis, then the rotation */
        double h[3] = {1, 0, 0}, nrm[3];
        if (fabs(A[i1].d[0]) > 0.9) h[0] = 0, h[1] = 1;
        cross3(A[i1].d, h, nrm);
        normalize3(nrm);
        double S[9];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) S[3 * r + c] = (r == c) - 2 * nrm[r] * nrm[c];
        matmul(R, S, M);
        n = add_unique(out, n, cap, M);
      }
    }
    return n;
  }
  *n_axes = 2;
  double cos12 = dot3(A[i1].d, A[i2].d);
  double FA[9], FAt[9];
  frame_of(A[i1].d, A[i2].d, 1, FA);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) FAt[3 * r + c] = FA[3 * c + r];
  for (int j1 = 0; j1 < nb; ++j1) {
    if (fabs(B[j1].value - A[i1].value) > label_tol * mean) continue;
    for (int j2 = 0; j2 < nb; ++j2) {
      if (j2 == j1 || fabs(B[j2].value - A[i2].value) > label_tol * mean) continue;
      double c = dot3(B[j1].d, B[j2].d);
      if (fabs(fabs(c) - fabs(cos12)) > angle_tol) continue;
      for (int s1 = -1; s1 <= 1; s1 += 2)
        for (int s2 = -1; s2 <= 1; s2 += 2) {
          if (fabs(s1 * s2 * c - cos12) > angle_tol) continue;
          double u[3] = {s1 * B[j1].d[0], s1 * B[j1].d[1], s1 * B[j1].d[2]};
          double v[3] = {s2 * B[j2].d[0], s2 * B[j2].d[1], s2 * B[j2].d[2]};
          for (int handed = -1; handed <= 1; handed += 2) {
            double FB[9], M[9];
            frame_of(u, v, handed, FB);
            matmul(FB, FAt, M);
            n = add_unique(out, n, cap, M);
          }
        }
    }
  }
  return n;
}

/* ---- mesh-level matching ------------------------------------------------------------------ */
void tsr_mesh_shape_free(tsr_mesh_shape *m) {
  if (!m) return;
  free(m->positions);
  free(m->triangles);
  free(m->soup_triangle);
  memset(m, 0, sizeof *m);
}

struct tsr_mesh_index {
  double cell, inv_cell;
  size_t cap_v;          /* power of two */
  int64_t *cell_keys;    /* per slot: packed cell key, or INT64_MIN */
  uint32_t *cell_first;  /* first vertex of the cell's chain */
  uint32_t *next;        /* per vertex: next vertex in the same cell, UINT32_MAX ends */
  size_t cap_t;
  uint64_t *tri_keys;    /* oriented corner triple packed (21 bits each, see tri_key), or UINT64_MAX */
  uint32_t *tri_first;   /* first triangle with this key */
  uint32_t *tri_next;    /* per triangle: next with the same key */
  const tsr_mesh_shape *mesh;
};

static uint64_t mix(uint64_t z) {
  z ^= z >> 33;
  z *= 0xff51afd7ed558ccdull;
  z ^= z >> 33;
  z *= 0xc4ceb9fe1a85ec53ull;
  return z ^ (z >> 33);
}

static int64_t cell_key(int64_t x, int64_t y, int64_t z) {
  return ((x & 0x1fffff) << 42) | ((y & 0x1fffff) << 21) | (z & 0x1fffff);
}

/* An oriented triangle's key: its corners rotated (not permuted) so that the packed triple is
 * smallest, so (a,b,c), (b,c,a), (c,a,b) share a key and (a,c,b) has another: face orientation
 * is part of the geometry a lossless instance must reproduce. */
static uint64_t tri_key(uint32_t a, uint32_t b, uint32_t c) {
  uint64_t k0 = ((uint64_t)a << 42) | ((uint64_t)b << 21) | c, k1 = ((uint64_t)b << 42) | ((uint64_t)c << 21) | a,
           k2 = ((uint64_t)c << 42) | ((uint64_t)a << 21) | b;
  uint64_t k = k0 < k1 ? k0 : k1;
  return k < k2 ? k : k2;
}

void tsr_mesh_index_free(tsr_mesh_index *v) {
  if (!v) return;
  free(v->cell_keys), free(v->cell_first), free(v->next), free(v->tri_keys), free(v->tri_first), free(v->tri_next);
  free(v);
}

tsr_status tsr_mesh_index_build(const tsr_mesh_shape *m, double tol, tsr_mesh_index **out, tsr_error *err) {
  *out = NULL;
  if (m->n_vertices >= (1u << 21) || m->n_triangles >= UINT32_MAX)
    return tsr_error_set(err, TSR_ERR_RANGE, "mesh index: shape too large (%zu vertices)", m->n_vertices);
  tsr_mesh_index *v = calloc(1, sizeof *v);
  if (!v) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
  v->mesh = m;
  v->cell = fmax(4 * tol, 1e-300);
  v->inv_cell = 1.0 / v->cell;
  v->cap_v = 16;
  while (v->cap_v < 2 * m->n_vertices) v->cap_v <<= 1;
  v->cap_t = 16;
  while (v->cap_t < 2 * m->n_triangles) v->cap_t <<= 1;
  v->cell_keys = tsr_alloc_array(v->cap_v, sizeof(int64_t));
  v->cell_first = tsr_alloc_array(v->cap_v, sizeof(uint32_t));
  v->next = tsr_alloc_array(m->n_vertices + 1, sizeof(uint32_t));
  v->tri_keys = tsr_alloc_array(v->cap_t, sizeof(uint64_t));
  v->tri_first = tsr_alloc_array(v->cap_t, sizeof(uint32_t));
  v->tri_next = tsr_alloc_array(m->n_triangles + 1, sizeof(uint32_t));
  if (!v->cell_keys || !v->cell_first || !v->next || !v->tri_keys || !v->tri_first || !v->tri_next) {
    tsr_mesh_index_free(v);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for a mesh index");
  }
  for (size_t i = 0; i < v->cap_v; ++i) v->cell_keys[i] = INT64_MIN;
  for (size_t i = 0; i < v->cap_t; ++i) v->tri_keys[i] = UINT64_MAX;
  for (size_t i = m->n_vertices; i-- > 0;) { /* chains in ascending vertex order */
    const double *p = m->positions + 3 * i;
    int64_t key = cell_key((int64_t)floor(p[0] * v->inv_cell), (int64_t)floor(p[1] * v->inv_cell), (int64_t)floor(p[2] * v->inv_cell));
    size_t s = mix((uint64_t)key) & (v->cap_v - 1);
    while (v->cell_keys[s] != INT64_MIN && v->cell_keys[s] != key) s = (s + 1) & (v->cap_v - 1);
    if (v->cell_keys[s] == INT64_MIN) v->cell_keys[s] = key, v->cell_first[s] = UINT32_MAX;
    v->next[i] = v->cell_first[s];
    v->cell_first[s] = (uint32_t)i;
  }
  for (size_t t = m->n_triangles; t-- > 0;) {
    const uint32_t *c = m->triangles + 3 * t;
    uint64_t key = tri_key(c[0], c[1], c[2]);
    size_t s = mix(key) & (v->cap_t - 1);
    while (v->tri_keys[s] != UINT64_MAX && v->tri_keys[s] != key) s = (s + 1) & (v->cap_t - 1);
    if (v->tri_keys[s] == UINT64_MAX) v->tri_keys[s] = key, v->tri_first[s] = UINT32_MAX;
    v->tri_next[t] = v->tri_first[s];
    v->tri_first[s] = (uint32_t)t;
  }
  *out = v;
  return TSR_OK;
}

/* Nearest vertex of the index within tol of q, or UINT32_MAX. */
static uint32_t nearest_vertex(const tsr_mesh_index *v, const double q[3], double tol, double *dist) {
  int64_t lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = (int64_t)floor((q[k] - tol) * v->inv_cell), hi[k] = (int64_t)floor((q[k] + tol) * v->inv_cell);
  uint32_t best = UINT32_MAX;
  double bd = tol * tol;
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) {
        int64_t key = cell_key(x, y, z);
        size_t s = mix((uint64_t)key) & (v->cap_v - 1);
        while (v->cell_keys[s] != INT64_MIN && v->cell_keys[s] != key) s = (s + 1) & (v->cap_v - 1);
        if (v->cell_keys[s] == INT64_MIN) continue;
        for (uint32_t i = v->cell_first[s]; i != UINT32_MAX; i = v->next[i]) {
          const double *p = v->mesh->positions + 3 * (size_t)i;
          double d2 = tsr_sq(p[0] - q[0]) + tsr_sq(p[1] - q[1]) + tsr_sq(p[2] - q[2]);
          if (d2 <= bd) bd = d2, best = i;
        }
      }
  *dist = sqrt(bd);
  return best;
}

/* The slot of B's triangle key in the index's table: its own, or the empty one where it would be. */
static size_t triangle_slot(const tsr_mesh_index *bi, uint64_t key) {
  size_t s = mix(key) & (bi->cap_t - 1);
  while (bi->tri_keys[s] != UINT64_MAX && bi->tri_keys[s] != key) s = (s + 1) & (bi->cap_t - 1);
  return s;
}

double tsr_mesh_match(const tsr_mesh_shape *a, const tsr_mesh_shape *b, const tsr_mesh_index *bi, const double M[9],
                      double tol, uint32_t *tri_map, uint8_t *corner_map) {
  static const double zero[3] = {0, 0, 0};
  return tsr_mesh_match_placed(a, b, bi, M, zero, tol, tri_map, corner_map);
}

double tsr_mesh_match_placed(const tsr_mesh_shape *a, const tsr_mesh_shape *b, const tsr_mesh_index *bi, const double M[9],
                             const double offset[3], double tol, uint32_t *tri_map, uint8_t *corner_map) {
  if (a->n_vertices != b->n_vertices || a->n_triangles != b->n_triangles) return -1;
  /* Most maps tried are wrong (a seed times every element of a large group, against meshes of
   * another variant), and a wrong map misplaces almost every vertex: a few vertices looked up
   * before anything is allocated reject it in O(1) instead of O(vertices + triangles). The
   * answer is the same either way: the full pass below repeats these lookups. */
  for (size_t i = 0, n_probe = a->n_vertices < 4 ? a->n_vertices : 4; i < n_probe; ++i) {
    const double *p = a->positions + 3 * (a->n_vertices * i / n_probe);
    double q[3] = {M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + offset[0], M[3] * p[0] + M[4] * p[1] + M[5] * p[2] + offset[1],
                   M[6] * p[0] + M[7] * p[1] + M[8] * p[2] + offset[2]};
    double d;
    if (nearest_vertex(bi, q, tol, &d) == UINT32_MAX) return -1;
  }
  /* A shape whose vertex set maps onto itself under its whole group (a tube, a prism) passes
   * the vertex probes under every element, and only its triangles tell the elements apart:
   * two triangles of A looked up as B's triangles (the full pass's own test at those triangles:
   * the same nearest vertices, the same key) reject a wrong element in O(1) as well. */
  int improper = M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]) < 0;
  for (size_t i = 0, n_probe = a->n_triangles < 2 ? a->n_triangles : 2; i < n_probe; ++i) {
    const uint32_t *c = a->triangles + 3 * (a->n_triangles * i / n_probe);
    uint32_t m[3];
    for (int k = 0; k < 3; ++k) {
      const double *p = a->positions + 3 * (size_t)c[k];
      double q[3] = {M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + offset[0], M[3] * p[0] + M[4] * p[1] + M[5] * p[2] + offset[1],
                     M[6] * p[0] + M[7] * p[1] + M[8] * p[2] + offset[2]};
      double d;
      if ((m[k] = nearest_vertex(bi, q, tol, &d)) == UINT32_MAX) return -1;
    }
    uint64_t key = tri_key(m[0], improper ? m[2] : m[1], improper ? m[1] : m[2]);
    if (bi->tri_keys[triangle_slot(bi, key)] != key) return -1;
  }
  uint32_t *vmap = tsr_alloc_array(a->n_vertices + 1, sizeof(uint32_t));
  uint8_t *used_v = calloc(b->n_vertices + 1, 1), *used_t = calloc(b->n_triangles + 1, 1);
  double worst = 0;
  int ok = vmap && used_v && used_t;
  for (size_t i = 0; i < a->n_vertices && ok; ++i) {
    const double *p = a->positions + 3 * i;
    double q[3] = {M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + offset[0], M[3] * p[0] + M[4] * p[1] + M[5] * p[2] + offset[1],
                   M[6] * p[0] + M[7] * p[1] + M[8] * p[2] + offset[2]};
    double d;
    uint32_t j = nearest_vertex(bi, q, tol, &d);
    if (j == UINT32_MAX || used_v[j]) {
      ok = 0;
      break;
    }
    used_v[j] = 1;
    vmap[i] = j;
    if (d > worst) worst = d;
  }
  /* an improper M reverses the geometric orientation of every image triangle; the renderers'
   * rule (glTF: a negative determinant flips the winding) restores it, so the corners must land
   * in reversed cyclic order */
  for (size_t t = 0; t < a->n_triangles && ok; ++t) {
    const uint32_t *c = a->triangles + 3 * t;
    uint32_t m0 = vmap[c[0]], m1 = improper ? vmap[c[2]] : vmap[c[1]], m2 = improper ? vmap[c[1]] : vmap[c[2]];
    uint64_t key = tri_key(m0, m1, m2);
    size_t s = triangle_slot(bi, key);
    uint32_t found = UINT32_MAX;
    if (bi->tri_keys[s] == key)
      for (uint32_t u = bi->tri_first[s]; u != UINT32_MAX; u = bi->tri_next[u])
        if (!used_t[u]) {
          found = u;
          break;
        }
    if (found == UINT32_MAX) {
      ok = 0;
      break;
    }
    used_t[found] = 1;
    if (tri_map) tri_map[t] = found;
    if (corner_map) {
      const uint32_t *bc = b->triangles + 3 * (size_t)found;
      uint32_t mm[3] = {vmap[c[0]], vmap[c[1]], vmap[c[2]]};
      uint8_t taken = 0;
      for (int k = 0; k < 3; ++k)
        for (int q = 0; q < 3; ++q)
          if (!(taken & (1 << q)) && bc[q] == mm[k]) {
            corner_map[3 * t + k] = (uint8_t)q;
            taken |= (uint8_t)(1 << q);
            break;
          }
    }
  }
  free(vmap), free(used_v), free(used_t);
  return ok ? worst : -1;
}
