/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tile-level instancing (thesis §4.5.2–4.5.3 and §5.1; see tessera/instancing.h).
 *
 * Work is split so the result does not depend on scheduling: the groups of the class
 * representatives are computed in parallel (each on its own single-threaded C path), the
 * relation of every member to its representative in parallel (pure functions of the two
 * tiles), and the decisions that depend on earlier tiles (mesh variants, classes split off a
 * descriptor class) one tile after the other in tile order. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "sym_axes.h"
#include "sym_group.h"
#include "tessera/distance.h"
#include "tessera/instancing.h"
#include "util.h"
#include "vec3.h"

enum { REL_NONE = 0, REL_MESH = 1, REL_SURFACE = 2 };

typedef struct {
  int kind;
  double M[9];      /* representative (centred) -> member (centred) */
  double value;     /* mesh deviation or surface d_A */
} relation;

typedef struct {
  uint32_t rep;
  tsr_mesh_shape mesh;
  tsr_mesh_index *index;
  tsr_symmetry group;
  double (*elements)[9]; /* the finite group's matrices (identity first) */
  size_t n_elements;
  double tol;           /* absolute tolerance of this class */
  double diag;          /* the representative's bounding-box diagonal */
  int informative[8], n_informative;
  tsr_labelled_direction *labels[8]; /* the representative's labelled directions of each informative order */
  int n_labels[8];
  tsr_bvh bvh;          /* built on demand (surface checks) */
  int have_bvh;
  double *surface_points; /* the BVH's query points without bitwise repeats (see distinct_points) */
  size_t n_surface_points;
  double *sorted_radii;   /* |p| of every mesh vertex, ascending (see radii_compatible) */
} class_data;

/* A member's side of the surface checks: its BVH and distinct query points, built on demand. */
typedef struct {
  tsr_bvh bvh;
  int have_bvh;
  double *points;
  size_t n_points;
} member_surface;


static void transpose3(const double *A, double *T) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T[3 * i + j] = A[3 * j + i];
}

/* The points of a BVH without bitwise repeats, first occurrences in order. A soup stores every
 * corner of every triangle as its own vertex, so the same position comes about six times; d_A
 * is a maximum over points, which repeats cannot change, and every test on a sample of the
 * points is a necessary condition that any subset of them may decide (tsr_transform_fits: no
 * false rejection). So the answers are those of the full list, at a sixth of the queries.
 * NULL when out of memory (the caller then uses the full list). */
static double *distinct_points(const double *pts, size_t n, size_t *n_out) {
  size_t cap = 16;
  while (cap < 2 * n) cap <<= 1;
  uint32_t *slot = tsr_alloc_array(cap, sizeof(uint32_t));
  double *out = tsr_alloc_array(3 * n + 3, sizeof(double));
  if (!slot || !out || n >= UINT32_MAX) {
    free(slot), free(out);
    return NULL;
  }
  memset(slot, 0xff, cap * sizeof(uint32_t));
  size_t m = 0;
  for (size_t i = 0; i < n; ++i) {
    const double *p = pts + 3 * i;
    uint64_t bits[3], h = 0x9e3779b97f4a7c15ull;
    memcpy(bits, p, sizeof bits);
    for (int k = 0; k < 3; ++k) h = (h ^ bits[k]) * 0xff51afd7ed558ccdull, h ^= h >> 29;
    size_t s = h & (cap - 1);
    while (slot[s] != UINT32_MAX && memcmp(out + 3 * (size_t)slot[s], p, 3 * sizeof(double))) s = (s + 1) & (cap - 1);
    if (slot[s] != UINT32_MAX) continue;
    slot[s] = (uint32_t)m;
    memcpy(out + 3 * m, p, 3 * sizeof(double));
    ++m;
  }
  free(slot);
  *n_out = m;
  return out;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* |p| of every vertex of a (centred) mesh, ascending; NULL when out of memory. */
static double *sorted_radii(const tsr_mesh_shape *S) {
  double *r = tsr_alloc_array(S->n_vertices + 1, sizeof(double));
  if (!r) return NULL;
  for (size_t i = 0; i < S->n_vertices; ++i) {
    const double *p = S->positions + 3 * i;
    r[i] = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  }
  qsort(r, S->n_vertices, sizeof(double), cmp_double);
  return r;
}

/* A necessary condition for tsr_mesh_match(A, B, M, tol) to succeed under ANY orthogonal M:
 * the match pairs every vertex p of A with a distinct vertex b of B at |M p - b| <= tol, so
 * ||p| - |b|| <= tol for every pair, and a one-to-one pairing of two sets of numbers within a
 * bound exists exactly when pairing them in sorted order stays within it (the bottleneck
 * matching on a line). The slack covers the rounding of |M p| and M's departure from
 * orthogonality (products of a few orthonormal matrices: ~1e-15; 1e-8 allowed). A re-meshed
 * copy whose extra vertices sit at other radii is told apart in O(V) instead of trying every
 * seed times every element of the group (members x seeds x |G|, what made the 12.7 M soup
 * quadratic). Returns 1 when compatible (or when a list is missing). */
static int radii_compatible(const double *ra, const double *rb, size_t n, double tol) {
  if (!ra || !rb) return 1;
  for (size_t i = 0; i < n; ++i) {
    double r = fmax(ra[i], rb[i]);
    if (fabs(ra[i] - rb[i]) > tol * (1 + 1e-6) + 1e-8 * r) return 0;
  }
  return 1;
}

void tsr_instancing_free(tsr_instancing *in) {
  if (!in) return;
  tsr_instancing_drop_parts(in); /* first: it recounts stored_triangles from the shapes */
  free(in->tiles);
  free(in->class_rep);
  if (in->class_group)
    for (size_t k = 0; k < in->n_classes; ++k) tsr_symmetry_free(&in->class_group[k]);
  free(in->class_group);
  free(in->meshes);
  if (in->shapes)
    for (size_t i = 0; i < in->n_meshes; ++i) tsr_mesh_shape_free(&in->shapes[i]);
  free(in->shapes);
  tsr_classes_free(&in->descriptor);
  memset(in, 0, sizeof *in);
}

tsr_status tsr_tile_mesh_shape(const tsr_soup *soup, const tsr_tiles *tiles, size_t k, const double g[3], tsr_mesh_shape *out,
                               tsr_error *err) {
  memset(out, 0, sizeof *out);
  size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1], nt = e - b;
  out->triangles = tsr_alloc_array(3 * nt, sizeof(uint32_t));
  out->soup_triangle = tsr_alloc_array(nt, sizeof(uint32_t));
  /* corner -> soup vertex, then corner -> welded vertex: gathered in separate passes */
  uint32_t *corner_vertex = tsr_alloc_array(3 * nt, sizeof(uint32_t)), *corner_weld = tsr_alloc_array(3 * nt, sizeof(uint32_t));
  /* an edge-connected tile of nt triangles has at most nt + 2 welded vertices */
  size_t max_vertices = nt + 2 < 3 * nt ? nt + 2 : 3 * nt;
  out->positions = tsr_alloc_array(3 * max_vertices, sizeof(double));
  if (!out->triangles || !out->soup_triangle || !corner_vertex || !corner_weld || !out->positions) {
    free(corner_vertex), free(corner_weld);
    tsr_mesh_shape_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the mesh of tile %zu", k);
  }
  /* The tile's triangles lie anywhere in the soup (a shuffled soup scatters them), so nearly
   * every read below misses the cache. Each pass reads addresses that are already known, so the
   * processor overlaps the misses; one loop that hashes as it reads would wait for each. */
  for (size_t i = 0; i < nt; ++i) out->soup_triangle[i] = tiles->tile_triangles[b + i];
  for (size_t i = 0; i < nt; ++i) {
    const uint32_t *tri = soup->triangles + 3 * (size_t)out->soup_triangle[i];
    corner_vertex[3 * i] = tri[0], corner_vertex[3 * i + 1] = tri[1], corner_vertex[3 * i + 2] = tri[2];
  }
  for (size_t c = 0; c < 3 * nt; ++c) corner_weld[c] = tiles->weld_of_vertex[corner_vertex[c]];
  /* local ids of the welded vertices, in order of first use (a small open-addressing map) */
  size_t cap = 16;
  while (cap <= 3 * nt) cap <<= 1; /* more slots than corners: a free one always exists */
  uint32_t *keys = tsr_alloc_array(cap, sizeof(uint32_t)), *vals = tsr_alloc_array(cap, sizeof(uint32_t));
  if (!keys || !vals) {
    free(keys), free(vals), free(corner_vertex), free(corner_weld);
    tsr_mesh_shape_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the mesh of tile %zu", k);
  }
  memset(keys, 0xff, cap * sizeof(uint32_t));
  size_t nv = 0;
  for (size_t c = 0; c < 3 * nt; ++c) {
    uint32_t w = corner_weld[c];
    size_t s = (w * 2654435761u) & (cap - 1);
    while (keys[s] != UINT32_MAX && keys[s] != w) s = (s + 1) & (cap - 1);
    if (keys[s] == UINT32_MAX) {
      if (nv == max_vertices) { /* not edge-connected after all: room for every corner */
        double *grown = realloc(out->positions, 9 * nt * sizeof(double));
        if (!grown) goto nomem;
        out->positions = grown;
        max_vertices = 3 * nt;
      }
      keys[s] = w, vals[s] = (uint32_t)nv;
      corner_vertex[nv] = corner_vertex[c]; /* reused: the first soup vertex of local vertex nv (nv <= c) */
      ++nv;
    }
    out->triangles[c] = vals[s];
  }
  free(keys), free(vals), free(corner_weld);
  double radius = 0;
  for (size_t v = 0; v < nv; ++v) {
    const double *p = soup->positions + 3 * (size_t)corner_vertex[v];
    for (int d = 0; d < 3; ++d) out->positions[3 * v + d] = p[d] - g[d];
    double r = sqrt(tsr_sq(p[0] - g[0]) + tsr_sq(p[1] - g[1]) + tsr_sq(p[2] - g[2]));
    if (r > radius) radius = r;
  }
  free(corner_vertex);
  out->n_vertices = nv;
  out->n_triangles = nt;
  memcpy(out->centroid, g, sizeof out->centroid);
  out->radius = radius;
  return TSR_OK;
nomem:
  free(keys), free(vals), free(corner_vertex), free(corner_weld);
  tsr_mesh_shape_free(out);
  return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the mesh of tile %zu", k);
}

/* Rotation about unit axis a by angle. */
static void axis_rotation(const double a[3], double angle, double R[9]) { tsr_sym_rotation(a, angle, R); }

/* The vertex farthest from the line through the origin along a (lowest index among ties). */
static size_t farthest_from_axis(const tsr_mesh_shape *m, const double a[3], double *r_out, double *h_out) {
  size_t best = 0;
  double rb = -1;
  for (size_t i = 0; i < m->n_vertices; ++i) {
    const double *p = m->positions + 3 * i;
    double h = p[0] * a[0] + p[1] * a[1] + p[2] * a[2], r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - h * h;
    if (r2 > rb + 1e-12 * (1 + rb)) rb = r2, best = i;
  }
  *r_out = sqrt(fmax(rb, 0));
  *h_out = m->positions[3 * best] * a[0] + m->positions[3 * best + 1] * a[1] + m->positions[3 * best + 2] * a[2];
  return best;
}

/* Turns about B's axis that bring A's farthest-from-axis vertex onto B's vertices of the same
 * radius and height: candidates K = R(b, φ) M for a map M that already aligns the axes. */
static int azimuth_candidates(const tsr_mesh_shape *A, const tsr_mesh_shape *B, const double M[9], const double b[3], double tol,
                              double (*out)[9], int cap) {
  double a[3]; /* A's axis: M^T b */
  a[0] = M[0] * b[0] + M[3] * b[1] + M[6] * b[2];
  a[1] = M[1] * b[0] + M[4] * b[1] + M[7] * b[2];
  a[2] = M[2] * b[0] + M[5] * b[1] + M[8] * b[2];
  double r0, h0;
  size_t i0 = farthest_from_axis(A, a, &r0, &h0);
  const double *p0 = A->positions + 3 * i0;
  double q0[3] = {M[0] * p0[0] + M[1] * p0[1] + M[2] * p0[2], M[3] * p0[0] + M[4] * p0[1] + M[5] * p0[2],
                  M[6] * p0[0] + M[7] * p0[1] + M[8] * p0[2]};
  double h = q0[0] * b[0] + q0[1] * b[1] + q0[2] * b[2];
  double u[3] = {q0[0] - h * b[0], q0[1] - h * b[1], q0[2] - h * b[2]};
  int n = 0;
  for (size_t j = 0; j < B->n_vertices && n < cap; ++j) {
    const double *w = B->positions + 3 * j;
    double hw = w[0] * b[0] + w[1] * b[1] + w[2] * b[2];
    double v[3] = {w[0] - hw * b[0], w[1] - hw * b[1], w[2] - hw * b[2]};
    double rw = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (fabs(hw - h) > 2 * tol || fabs(rw - r0) > 2 * tol || rw <= 0) continue;
    double cr[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double phi = atan2(cr[0] * b[0] + cr[1] * b[1] + cr[2] * b[2], u[0] * v[0] + u[1] * v[1] + u[2] * v[2]);
    double R[9], K[9];
    axis_rotation(b, phi, R);
    tsr_sym_mul(R, M, K);
    memcpy(out[n++], K, sizeof K);
  }
  return n;
}

/* Candidate maps from the two farthest non-collinear vertices (for shapes whose moments give
 * no fixed direction, e.g. a sphere-like shape's mesh). */
static int vertex_pair_candidates(const tsr_mesh_shape *A, const tsr_mesh_shape *B, double tol, double (*out)[9], int cap) {
  size_t a1 = 0;
  double r1 = -1;
  for (size_t i = 0; i < A->n_vertices; ++i) {
    const double *p = A->positions + 3 * i;
    double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (r > r1 + 1e-12 * (1 + r1)) r1 = r, a1 = i;
  }
  const double *p1 = A->positions + 3 * a1;
  size_t a2 = SIZE_MAX;
  double r2 = -1;
  for (size_t i = 0; i < A->n_vertices; ++i) {
    const double *p = A->positions + 3 * i;
    double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    double c = (p[0] * p1[0] + p[1] * p1[1] + p[2] * p1[2]) / (r * r1 + 1e-300);
    if (fabs(c) < 0.9 && r > r2 + 1e-12 * (1 + r2)) r2 = r, a2 = i;
  }
  if (a2 == SIZE_MAX || r1 <= 0) return 0;
  const double *p2 = A->positions + 3 * a2;
  double d12 = sqrt(tsr_sq(p1[0] - p2[0]) + tsr_sq(p1[1] - p2[1]) + tsr_sq(p1[2] - p2[2]));
  /* frames: columns u, w, u x w from (p1, p2) */
  double FA[9], FAt[9];
  {
    double u[3] = {p1[0] / r1, p1[1] / r1, p1[2] / r1}, w[3];
    double d = p2[0] * u[0] + p2[1] * u[1] + p2[2] * u[2];
    for (int k = 0; k < 3; ++k) w[k] = p2[k] - d * u[k];
    double wn = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int k = 0; k < 3; ++k) w[k] /= wn;
    double x[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (int r = 0; r < 3; ++r) FA[3 * r] = u[r], FA[3 * r + 1] = w[r], FA[3 * r + 2] = x[r];
    transpose3(FA, FAt);
  }
  int n = 0;
  for (size_t j1 = 0; j1 < B->n_vertices && n < cap; ++j1) {
    const double *q1 = B->positions + 3 * j1;
    double s1 = sqrt(q1[0] * q1[0] + q1[1] * q1[1] + q1[2] * q1[2]);
    if (fabs(s1 - r1) > 2 * tol) continue;
    for (size_t j2 = 0; j2 < B->n_vertices && n < cap; ++j2) {
      const double *q2 = B->positions + 3 * j2;
      double s2 = sqrt(q2[0] * q2[0] + q2[1] * q2[1] + q2[2] * q2[2]);
      if (j2 == j1 || fabs(s2 - r2) > 2 * tol) continue;
      double e12 = sqrt(tsr_sq(q1[0] - q2[0]) + tsr_sq(q1[1] - q2[1]) + tsr_sq(q1[2] - q2[2]));
      if (fabs(e12 - d12) > 4 * tol) continue;
      double u[3] = {q1[0] / s1, q1[1] / s1, q1[2] / s1}, w[3];
      double d = q2[0] * u[0] + q2[1] * u[1] + q2[2] * u[2];
      for (int k = 0; k < 3; ++k) w[k] = q2[k] - d * u[k];
      double wn = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      if (wn <= 0) continue;
      for (int k = 0; k < 3; ++k) w[k] /= wn;
      double x[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      for (int handed = -1; handed <= 1 && n < cap; handed += 2) {
        double FB[9];
        for (int r = 0; r < 3; ++r) FB[3 * r] = u[r], FB[3 * r + 1] = w[r], FB[3 * r + 2] = handed * x[r];
        tsr_sym_mul(FB, FAt, out[n++]);
      }
    }
  }
  return n;
}

/* Whether K = T·G for a seed T = tries[coset_of[c]] whose coset T·G was tried whole: the
 * elements of a finite tsr_symmetry form a group (tessera/symmetry.h: the closure of the kept
 * generators), so K·G' = T·G·G' is in T·G, and K offers no map that was not tried. "=" is
 * tight: no vertex of the representative moves by more than a twentieth of the tolerance
 * between K·G' and the tried T·G·G' (an entry of the difference moves a point at radius r by
 * at most √3 r times it), so a map that matches within the tolerance has a tried twin that
 * matches within it too unless the match is that close to the edge. Seeds of an exact input
 * agree that well; those of a rounded one (from vertices moved by the rounding) may not, and
 * are then tried as before. */
static int in_tried_coset(const class_data *cd, double (*tries)[9], const int *coset_of, int n_cosets, const double K[9],
                          double tol) {
  if (!cd->n_elements || !(cd->mesh.radius > 0)) return 0;
  double same = 0.05 * tol / (sqrt(3.0) * cd->mesh.radius);
  for (int c = 0; c < n_cosets; ++c) {
    const double *T = tries[coset_of[c]];
    double D[9]; /* T^T K: the element K would be T times */
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) D[3 * i + j] = T[i] * K[j] + T[3 + i] * K[3 + j] + T[6 + i] * K[6 + j];
    for (size_t g = 0; g < cd->n_elements; ++g) {
      const double *E = cd->elements[g];
      int close = 1;
      for (int e = 0; e < 9 && close; ++e) close = fabs(D[e] - E[e]) <= same;
      if (close) return 1;
    }
  }
  return 0;
}

/* All maps to try for representative -> member, most likely first: the seeds from the moment
 * labels (and their turns about a lone axis), then each seed times each group element. */
static int mesh_try(const class_data *cd, const tsr_mesh_shape *B, const tsr_mesh_index *Bi, const double M[9],
                    double tol, relation *r) {
  double dev = tsr_mesh_match(&cd->mesh, B, Bi, M, tol, NULL, NULL);
  if (dev < 0) return 0;
  r->kind = REL_MESH;
  memcpy(r->M, M, 9 * sizeof(double));
  r->value = dev;
  return 1;
}

/* Surface check of M (rep -> member) with d_A, building the member's BVH on demand. */
static int surface_try(class_data *cd, const tsr_soup *soup, const tsr_tiles *tiles, uint32_t member, const double gB[3],
                       member_surface *ms, const double M[9], double tol, tsr_device *dev, double *d_out) {
  if (!ms->have_bvh) {
    size_t b = tiles->tile_offsets[member], e = tiles->tile_offsets[member + 1];
    if (tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, tiles->tile_triangles + b, e - b,
                      gB, NULL, &ms->bvh, NULL))
      return 0;
    ms->have_bvh = 1;
    ms->points = distinct_points(ms->bvh.points, ms->bvh.n_points, &ms->n_points);
    if (!ms->points) ms->n_points = 0;
  }
  const tsr_bvh *bB = &ms->bvh;
  const double *pB = ms->points ? ms->points : bB->points, *pA = cd->surface_points ? cd->surface_points : cd->bvh.points;
  size_t nB = ms->points ? ms->n_points : bB->n_points, nA = cd->surface_points ? cd->n_surface_points : cd->bvh.n_points;
  double J[12] = {M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8], 0, 0, 0};
  /* cheap rejection first, both ways */
  if (!tsr_transform_fits(bB, pA, nA, J, tol, 64)) return 0;
  double inv[12];
  if (tsr_isometry_inverse(J, inv) || !tsr_transform_fits(&cd->bvh, pB, nB, inv, tol, 64)) return 0;
  double d;
  if (tsr_isometry_distances(dev, &cd->bvh, pA, nA, bB, pB, nB, J, 1, &d, NULL)) return 0;
  *d_out = d;
  return d <= tol;
}

/* Sum of |p|^2 over a mesh's (centred) vertices: invariant under the maps of tsr_mesh_match. */
static double mesh_norm2(const tsr_mesh_shape *S) {
  double sum = 0;
  for (size_t i = 0; i < 3 * S->n_vertices; ++i) sum += S->positions[i] * S->positions[i];
  return sum;
}

/* `tol`: the member's own tile tolerance (tsr_tile_tolerance), what a match must meet for it;
 * the candidate maps are derived at the representative's (cd->tol), as for every member */
static void relate(class_data *cd, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m, uint32_t member,
                   double eps, double tol, tsr_device *dev, relation *r) {
  memset(r, 0, sizeof *r);
  const double *gB = m->centroid + 3 * (size_t)member;
  tsr_mesh_shape B;
  tsr_mesh_index *Bi = NULL;
  if (tsr_tile_mesh_shape(soup, tiles, member, gB, &B, NULL)) return;
  if (tsr_mesh_index_build(&B, tol, &Bi, NULL)) {
    tsr_mesh_shape_free(&B);
    return;
  }
  const double *cA = m->coeffs + (size_t)cd->rep * m->n_coeffs, *cB = m->coeffs + (size_t)member * m->n_coeffs;
  double label_tol = fmax(1e-9, 10 * eps), angle_tol = fmax(1e-6, 10 * eps);
  enum { CAP = 256, TRIES = 4096 };
  double (*cand)[9] = malloc(sizeof(double[9]) * CAP);
  double (*tries)[9] = malloc(sizeof(double[9]) * TRIES);
  int n_tries = 0;
  int *coset_of = malloc(sizeof(int) * TRIES), n_cosets = 0; /* the seeds whose cosets were tried whole */
  int same_counts = cd->mesh.n_vertices == B.n_vertices && cd->mesh.n_triangles == B.n_triangles;
  if (same_counts) { /* no map can make the meshes coincide when their radii differ */
    double *rB = sorted_radii(&B);
    same_counts = radii_compatible(cd->sorted_radii, rB, B.n_vertices, tol);
    free(rB);
  }
  /* every candidate map rep -> member: seeds from the labels of each informative order (turned
   * about a lone axis by the vertices), then from the farthest vertices. Each order's seeds are
   * tried on the meshes as soon as they exist, and the later orders are not derived once a map
   * under which the meshes coincide is found (the tries run in the same order either way). */
  int tried = 0;
  for (int oi = 0; oi <= cd->n_informative && cand && tries && coset_of && r->kind != REL_MESH; ++oi) {
    int n_axes = 0, n;
    if (oi < cd->n_informative) {
      n = tsr_isometry_candidates_labelled(cA, cd->labels[oi], cd->n_labels[oi], cB, cd->informative[oi], label_tol, angle_tol,
                                           cand, CAP, &n_axes);
    } else {
      n = vertex_pair_candidates(&cd->mesh, &B, cd->tol, cand, CAP);
      n_axes = 2;
      if (cd->group.continuous == 2 && n < CAP) { /* spherical: any rotation maps the surfaces */
        static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        memcpy(cand[n++], I, sizeof I);
      }
    }
    for (int i = 0; i < n && n_tries < TRIES; ++i) {
      if (n_axes == 1) { /* only the axis is fixed: turns about it from the vertices, and the seed */
        double e3[3] = {cd->group.principal_axis[0], cd->group.principal_axis[1], cd->group.principal_axis[2]}, b[3];
        if (e3[0] * e3[0] + e3[1] * e3[1] + e3[2] * e3[2] < 0.5) memcpy(e3, cd->group.frame + 6, sizeof e3);
        for (int k = 0; k < 3; ++k) b[k] = cand[i][3 * k] * e3[0] + cand[i][3 * k + 1] * e3[1] + cand[i][3 * k + 2] * e3[2];
        /* the vertices farthest from the axis are corners of the surface, kept by re-meshing */
        n_tries += azimuth_candidates(&cd->mesh, &B, cand[i], b, cd->tol, tries + n_tries, TRIES - n_tries);
      }
      if (n_tries < TRIES) memcpy(tries[n_tries++], cand[i], sizeof cand[i]);
    }
    /* 1. a map under which the meshes coincide: a seed, or a seed times a symmetry of the rep.
     * A seed already of the form T·G for a seed T tried before (G in the group) offers the
     * same maps, T·G·G' = T·G'', so it is skipped: the turns about a lone axis that the
     * vertices propose are such multiples of each other, and without this the work would be
     * seeds x |G| ~ |G|^2 for a high-order tube instead of |G|. */
    for (; tried < n_tries && same_counts && r->kind != REL_MESH; ++tried) {
      int k = tried;
      if (in_tried_coset(cd, tries, coset_of, n_cosets, tries[k], tol)) continue;
      if (cd->n_elements && n_cosets < TRIES) coset_of[n_cosets++] = k;
      if (mesh_try(cd, &B, Bi, tries[k], tol, r)) break;
      for (size_t g = 1; g < cd->n_elements && r->kind != REL_MESH; ++g) {
        double K[9];
        tsr_sym_mul(tries[k], cd->elements[g], K);
        mesh_try(cd, &B, Bi, K, tol, r);
      }
    }
  }
  /* canonical choice: a proper map whenever one exists. Any other map rep -> member is M·G
   * with G in the rep's group, so an improper M has a proper alternative only through an
   * improper G; for a mesh match the mesh must still coincide (G may not be a mesh symmetry) */
  if (r->kind == REL_MESH && det3(r->M) < 0) {
    for (size_t g = 1; g < cd->n_elements; ++g) {
      if (det3(cd->elements[g]) > 0) continue;
      double K[9];
      relation alt;
      tsr_sym_mul(r->M, cd->elements[g], K);
      if (mesh_try(cd, &B, Bi, K, tol, &alt)) {
        *r = alt;
        break;
      }
    }
  }
  /* 2. otherwise a map verified on the surfaces: a congruent copy with another mesh */
  if (r->kind != REL_MESH) {
    member_surface ms = {0};
    for (int k = 0; k < n_tries; ++k) {
      double d;
      if (surface_try(cd, soup, tiles, member, gB, &ms, tries[k], tol, dev, &d)) {
        r->kind = REL_SURFACE;
        memcpy(r->M, tries[k], sizeof r->M);
        r->value = d;
        for (size_t g = 1; det3(r->M) < 0 && g < cd->n_elements; ++g) { /* proper when possible */
          double K[9];
          if (det3(cd->elements[g]) > 0) continue;
          tsr_sym_mul(tries[k], cd->elements[g], K);
          if (surface_try(cd, soup, tiles, member, gB, &ms, K, tol, dev, &d)) memcpy(r->M, K, sizeof r->M), r->value = d;
        }
        break;
      }
    }
    if (ms.have_bvh) tsr_bvh_free(&ms.bvh);
    free(ms.points);
  }
  free(cand), free(tries), free(coset_of);
  tsr_mesh_index_free(Bi);
  tsr_mesh_shape_free(&B);
}

static void class_data_free(class_data *cd) {
  tsr_mesh_shape_free(&cd->mesh);
  tsr_mesh_index_free(cd->index);
  tsr_symmetry_free(&cd->group);
  free(cd->elements);
  for (int i = 0; i < 8; ++i) free(cd->labels[i]);
  if (cd->have_bvh) tsr_bvh_free(&cd->bvh);
  free(cd->surface_points);
  free(cd->sorted_radii);
  memset(cd, 0, sizeof *cd);
}

/* Everything about a class representative: its mesh, index, group and surface BVH. */
static tsr_status class_data_init(class_data *cd, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m,
                                  uint32_t rep, int has_members, double eps, double floor, tsr_device *dev, tsr_error *err) {
  memset(cd, 0, sizeof *cd);
  cd->rep = rep;
  const double *g = m->centroid + 3 * (size_t)rep;
  double diag = tsr_tile_diagonal(&tiles->info[rep]);
  cd->tol = fmax(tsr_tile_tolerance(tiles, rep, eps, floor, NULL), 1e-300);
  cd->diag = diag;
  tsr_status st = tsr_tile_mesh_shape(soup, tiles, rep, g, &cd->mesh, err);
  if (!st) st = tsr_mesh_index_build(&cd->mesh, cd->tol, &cd->index, err);
  if (st) return st;
  if (!(m->area[rep] > 0)) return TSR_OK; /* zero-area tile: a class of its own, no group */
  size_t b = tiles->tile_offsets[rep], e = tiles->tile_offsets[rep + 1];
  /* the group serves the maps of the members (Property 4) and the report; a budget keeps loose
   * tolerances, where a small tile has many ε-symmetries, from dominating the run */
  tsr_symmetry_options so = {.tolerance = fmin(0.5, cd->tol / fmax(diag, 1e-300)), .max_order = 2 * m->P, .max_candidates = 3000};
  st = tsr_symmetry_detect(soup, tiles->tile_triangles + b, e - b, tiles->degenerate, m, rep, &so, dev, &cd->group, err);
  if (st) return st;
  if (!cd->group.continuous) {
    cd->elements = tsr_alloc_array(cd->group.n_elements, sizeof *cd->elements);
    if (!cd->elements) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
    for (size_t i = 0; i < cd->group.n_elements; ++i) memcpy(cd->elements[i], cd->group.elements[i].matrix, sizeof cd->elements[i]);
    cd->n_elements = cd->group.n_elements;
  }
  for (int p = 1; p <= m->P; ++p)
    if (tsr_moment_anisotropy(m->coeffs + (size_t)rep * m->n_coeffs, p) > 1e-10) cd->informative[cd->n_informative++] = p;
  /* the representative's side of every seed, derived once for all members (relate() uses the
   * same label tolerance) */
  double label_tol = fmax(1e-9, 10 * (cd->tol / fmax(cd->diag, 1e-300)));
  for (int oi = 0; oi < cd->n_informative && has_members; ++oi) {
    cd->labels[oi] = tsr_alloc_array(TSR_ISOMETRY_MAX_LABELS, sizeof *cd->labels[oi]);
    if (!cd->labels[oi]) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
    cd->n_labels[oi] = tsr_isometry_labels(m->coeffs + (size_t)rep * m->n_coeffs, cd->informative[oi], label_tol, cd->labels[oi],
                                           TSR_ISOMETRY_MAX_LABELS);
  }
  st = tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, tiles->tile_triangles + b, e - b, g,
                     NULL, &cd->bvh, err);
  if (!st) {
    cd->have_bvh = 1;
    cd->surface_points = distinct_points(cd->bvh.points, cd->bvh.n_points, &cd->n_surface_points);
    cd->sorted_radii = sorted_radii(&cd->mesh);
  }
  return st;
}

/* The descriptor tolerance of each tile of a file rounded to a few decimals or digits
 * (frame_floor > 0): 10 x max(ε, frame_floor / d), d its bounding-box diagonal. The
 * descriptor's features (log area, log radial moments, harmonic energies) are relative
 * measures, moved by about frame_floor / d by that rounding; a class tolerance below it splits
 * copies at the descriptor that the isometry stage would have verified. A looser descriptor
 * only costs verification (every descriptor class is verified), never a wrong instance. NULL
 * otherwise (or out of memory: the uniform tolerance then). Float32 and full-precision inputs
 * keep the uniform 10 ε: on the Conference room a per-tile tolerance from float32's spacing
 * finds nine times fewer classes, and the scene level's Γ is then twenty times larger. */
static double *descriptor_tolerances(const tsr_tiles *tiles, double eps, double frame_floor) {
  if (!(frame_floor > 0) || !tiles->n_tiles) return NULL;
  double *tol = tsr_alloc_array(tiles->n_tiles, sizeof(double));
  if (!tol) return NULL;
  for (size_t k = 0; k < tiles->n_tiles; ++k) {
    const tsr_tile_info *t = &tiles->info[k];
    double d = tsr_tile_diagonal(t);
    tol[k] = 10 * (d > 0 ? fmax(eps, frame_floor / d) : eps);
  }
  return tol;
}

/* The state of tsr_instancing_compute, so that it reads as its steps. Groups are lists of tiles
 * still to be verified against their first member: the descriptor classes first, then the
 * tiles each verification split off, appended. */
typedef struct instancing_run {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_moments *m;
  tsr_instancing_options o;
  double eps;
  int threads;
  tsr_instancing *out;
  size_t *gofs, n_groups, cap_groups; /* group g: gmem[gofs[g] .. gofs[g + 1]) */
  uint32_t *gmem;
  size_t n_gmem, cap_gmem;
  size_t cap_classes, cap_meshes;
  tsr_error *err;
} instancing_run;

/* The mesh variants of one class (at most 256): their stored mesh, the map from the
 * representative, and what rejects a tile cheaply (an isometry keeps every |p|, so a tile whose
 * sum of |p|^2 differs by more than its vertices can move under the tolerance is no instance of
 * that variant; most are rejected so) */
enum { MAX_VARIANTS = 256 };
typedef struct variant_set {
  double M[MAX_VARIANTS][9];
  size_t mesh[MAX_VARIANTS];
  tsr_mesh_shape *shape; /* MAX_VARIANTS, built once each (variant 0 is the representative's: not built) */
  double norm2[MAX_VARIANTS];
  double *radii[MAX_VARIANTS]; /* each variant's sorted vertex radii (radii_compatible) */
  int n;
} variant_set;

/* Step 1: the descriptor classes, the first groups, the result's arrays. */
static tsr_status instancing_setup(instancing_run *R) {
  tsr_instancing *out = R->out;
  const tsr_instancing_options *o = &R->o;
  double tau = o->class_tolerance > 0 ? o->class_tolerance : 10 * R->eps;
  size_t nt = R->tiles->n_tiles;
  out->tolerance = R->eps;
  out->floor = o->floor;
  out->frame_floor = o->frame_floor;
  out->match = o->match;
  out->n_tiles = nt;
  out->input_triangles = R->soup->n_triangles;
  double t0 = tsr_now();
  double *shape_tol = o->class_tolerance > 0 ? NULL : descriptor_tolerances(R->tiles, R->eps, o->frame_floor);
  tsr_class_options co = {.max_order = R->m->P < 4 ? 2 * R->m->P : 8, .tolerance = tau, .shape_tolerance = shape_tol};
  tsr_status st = tsr_classes_build(R->m, &co, &out->descriptor, R->err);
  free(shape_tol);
  if (st) return st;
  out->time_classes_s = tsr_now() - t0;
  out->tiles = tsr_calloc_array(nt, sizeof *out->tiles);
  R->cap_groups = out->descriptor.n_classes + 16;
  R->gofs = tsr_alloc_array(R->cap_groups + 1, sizeof(size_t));
  R->cap_gmem = 2 * nt + 1;
  R->gmem = tsr_alloc_array(R->cap_gmem, sizeof(uint32_t)); /* members of every group, appended */
  R->cap_classes = 16, R->cap_meshes = 16;
  out->class_rep = tsr_alloc_array(R->cap_classes, sizeof(uint32_t));
  out->class_group = tsr_calloc_array(R->cap_classes, sizeof(tsr_symmetry));
  out->meshes = tsr_alloc_array(R->cap_meshes, sizeof *out->meshes);
  if (!out->tiles || !R->gofs || !R->gmem || !out->class_rep || !out->class_group || !out->meshes)
    return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory for instancing");
  R->gofs[0] = 0;
  for (size_t k = 0; k < out->descriptor.n_classes; ++k) {
    for (size_t i = out->descriptor.class_offsets[k]; i < out->descriptor.class_offsets[k + 1]; ++i)
      R->gmem[R->n_gmem++] = out->descriptor.class_members[i];
    R->gofs[++R->n_groups] = R->n_gmem;
  }
  return TSR_OK;
}

/* Step 2A: each group's representative (parallel over groups, each on a single-threaded C path). */
static tsr_status batch_representatives(instancing_run *R, class_data *cds, size_t done, size_t nb) {
  tsr_status first = TSR_OK;
  tsr_error first_err = {0};
  #pragma omp parallel num_threads(R->threads)
  {
    tsr_device *cpu = NULL;
    tsr_device_options dopt = {.kind = TSR_DEVICE_CPU, .threads = 1};
    tsr_error e;
    tsr_status mine = tsr_device_open(&dopt, &cpu, &e);
    #pragma omp for schedule(dynamic, 1)
    for (size_t g = 0; g < nb; ++g) {
      if (mine) continue;
      tsr_status s = class_data_init(&cds[g], R->soup, R->tiles, R->m, R->gmem[R->gofs[done + g]],
                                     R->gofs[done + g + 1] - R->gofs[done + g] > 1, R->eps, R->o.floor, cpu, &e);
      if (s) {
        #pragma omp critical
        if (!first) first = s, first_err = e;
      }
    }
    if (mine) {
      #pragma omp critical
      if (!first) first = mine, first_err = e;
    }
    tsr_device_close(cpu);
  }
  if (first && R->err) *R->err = first_err;
  return first;
}

/* Step 2B: the relation of every member to its group's representative (parallel over members). */
static void batch_relations(instancing_run *R, class_data *cds, relation *rel, size_t done, size_t end) {
  const tsr_moments *m = R->m;
  size_t base = R->gofs[done], n_members = R->gofs[end] - base;
  #pragma omp parallel num_threads(R->threads)
  {
    tsr_device *cpu = NULL;
    tsr_device_options dopt = {.kind = TSR_DEVICE_CPU, .threads = 1};
    tsr_device_open(&dopt, &cpu, NULL);
    #pragma omp for schedule(dynamic, 4)
    for (size_t i = 0; i < n_members; ++i) {
      size_t pos = base + i;
      size_t g = done;
      while (R->gofs[g + 1] <= pos) ++g; /* groups are few per batch relative to members */
      if (pos == R->gofs[g]) {           /* the representative itself */
        rel[i].kind = REL_MESH;
        double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        memcpy(rel[i].M, I, sizeof I);
        continue;
      }
      class_data *cd = &cds[g - done];
      uint32_t member = R->gmem[pos];
      if (!(m->area[cd->rep] > 0) || !(m->area[member] > 0)) continue; /* zero-area: no congruence */
      /* area is an exact invariant: a cheap test before any map is sought (a vertex moved by
       * tol changes the area by at most about tol x the perimeter, < 8 tol x diagonal) */
      double aA = m->area[cd->rep], aB = m->area[member];
      double tol_member = fmax(tsr_tile_tolerance(R->tiles, member, R->eps, R->o.floor, NULL), 1e-300);
      if (fabs(aA - aB) > 8 * fmax(cd->tol, tol_member) * cd->diag + 1e-12 * aA) continue;
      relate(cd, R->soup, R->tiles, m, member, cd->tol / fmax(cd->diag, 1e-300), tol_member, cpu, &rel[i]);
    }
    tsr_device_close(cpu);
  }
}

/* An earlier variant whose mesh the re-meshed tile is an instance of: maps rep_v -> tile are
 * r->M · G · M_v^-1 for G in the class group, matched at this tile's own tolerance. Returns the
 * variant (mesh_M, dev set), -1 when none, -3 on an error (R->err set). */
static int find_variant(instancing_run *R, const class_data *cd, const variant_set *vs, const relation *r, uint32_t tile,
                        double mesh_M[9], double *dev) {
  double tol_tile = fmax(tsr_tile_tolerance(R->tiles, tile, R->eps, R->o.floor, NULL), 1e-300);
  tsr_mesh_shape B;
  tsr_mesh_index *Bi = NULL;
  if (tsr_tile_mesh_shape(R->soup, R->tiles, tile, R->m->centroid + 3 * (size_t)tile, &B, R->err) ||
      tsr_mesh_index_build(&B, tol_tile, &Bi, R->err)) {
    tsr_mesh_shape_free(&B);
    return -3;
  }
  double norm2_B = mesh_norm2(&B), slack = (double)B.n_vertices * (2 * B.radius + tol_tile) * tol_tile * (1 + 1e-9) + 1e-12 * norm2_B + 1e-300;
  double *radii_B = NULL;
  int found = -1;
  for (int v = 1; v < vs->n && found < 0; ++v) {
    const tsr_mesh_shape *V = &vs->shape[v];
    if (V->n_vertices != B.n_vertices || V->n_triangles != B.n_triangles || fabs(vs->norm2[v] - norm2_B) > slack) continue;
    if (!radii_B) radii_B = sorted_radii(&B);
    if (!radii_compatible(vs->radii[v], radii_B, B.n_vertices, tol_tile)) continue; /* no map can match them */
    double Mvt[9];
    transpose3(vs->M[v], Mvt);
    size_t ne = cd->n_elements ? cd->n_elements : 1;
    for (size_t pass_e = 0; pass_e < 2 * ne && found < 0; ++pass_e) { /* proper maps first */
      size_t e = pass_e % ne;
      if (cd->n_elements && (det3(cd->elements[e]) * det3(r->M) > 0) != (pass_e < ne)) continue;
      double K[9], T[9];
      if (cd->n_elements)
        tsr_sym_mul(r->M, cd->elements[e], T);
      else
        memcpy(T, r->M, sizeof T);
      tsr_sym_mul(T, Mvt, K);
      double d = tsr_mesh_match(V, &B, Bi, K, tol_tile, NULL, NULL);
      if (d >= 0) found = v, memcpy(mesh_M, K, 9 * sizeof *mesh_M), *dev = d;
    }
  }
  free(radii_B);
  tsr_mesh_index_free(Bi);
  tsr_mesh_shape_free(&B);
  return found;
}

/* One member of class cls: its class map, and the stored mesh it is drawn from (the
 * representative's, an earlier variant's, or a new one). Returns TSR_OK; errors: memory. */
static tsr_status place_member(instancing_run *R, const class_data *cd, variant_set *vs, uint32_t cls, uint32_t tile,
                               const relation *r) {
  tsr_instancing *out = R->out;
  tsr_tile_instance *ti = &out->tiles[tile];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ti->cls = cls;
  memcpy(ti->class_M, r->M, sizeof ti->class_M);
  int found = -1;
  double mesh_M[9], dev = 0;
  ti->distance = r->value;
  if (r->kind == REL_MESH || R->o.match == TSR_MATCH_SURFACE) {
    /* the representative's own mesh; in surface mode the surface is what is stored: an
     * instance of the representative's mesh by the verified map */
    if (r->kind != REL_MESH) out->n_remeshed_copies++;
    found = 0;
    memcpy(mesh_M, r->M, sizeof mesh_M);
    dev = r->value;
  } else {
    out->n_remeshed_copies++;
    found = find_variant(R, cd, vs, r, tile, mesh_M, &dev);
    if (found == -3) return TSR_ERR_MEMORY;
    if (found < 0 && vs->n < MAX_VARIANTS) { /* a new mesh variant, stored as it is */
      found = vs->n;
      memcpy(mesh_M, I, sizeof I);
      dev = 0;
    } else if (found < 0) { /* too many variants: store the tile by itself */
      found = -2;
      memcpy(mesh_M, I, sizeof I);
    }
  }
  if (found == vs->n || found == -2 || (found == 0 && vs->n == 0)) { /* new stored mesh */
    if (tsr_grow((void **)&out->meshes, &R->cap_meshes, out->n_meshes + 1, sizeof *out->meshes))
      return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
    out->meshes[out->n_meshes] = (tsr_stored_mesh){.tile = tile, .cls = cls, .n_instances = 0};
    if (found >= 0 && vs->n < MAX_VARIANTS) {
      int n = vs->n;
      if (n > 0 && tsr_tile_mesh_shape(R->soup, R->tiles, tile, R->m->centroid + 3 * (size_t)tile, &vs->shape[n], R->err))
        return TSR_ERR_MEMORY;
      vs->norm2[n] = n > 0 ? mesh_norm2(&vs->shape[n]) : 0;
      vs->radii[n] = n > 0 ? sorted_radii(&vs->shape[n]) : NULL;
      memcpy(vs->M[n], r->M, sizeof vs->M[n]);
      vs->mesh[n] = out->n_meshes;
      ++vs->n;
    }
    ti->mesh = (uint32_t)out->n_meshes++;
  } else {
    ti->mesh = (uint32_t)vs->mesh[found];
  }
  out->meshes[ti->mesh].n_instances++;
  memcpy(ti->M, mesh_M, sizeof ti->M);
  ti->proper = det3(mesh_M) > 0;
  ti->deviation = dev;
  if (!ti->proper) out->n_mirrored++;
  if (det3(ti->class_M) < 0) out->n_mirror_copies++;
  return TSR_OK;
}

/* Step 2C, one group: a new class with the representative's group, its members placed in tile
 * order, the members not congruent after all split off as a new group. */
static tsr_status decide_group(instancing_run *R, class_data *cd, const relation *rel, size_t g, size_t base) {
  tsr_instancing *out = R->out;
  if (tsr_grow((void **)&out->class_rep, &R->cap_classes, out->n_classes + 1, sizeof(uint32_t)))
    return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
  tsr_symmetry *ng = realloc(out->class_group, R->cap_classes * sizeof *ng);
  if (!ng) return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
  out->class_group = ng;
  uint32_t cls = (uint32_t)out->n_classes++;
  out->class_rep[cls] = cd->rep;
  out->class_group[cls] = cd->group;
  memset(&cd->group, 0, sizeof cd->group); /* moved */
  variant_set *vs = calloc(1, sizeof *vs);
  if (vs) vs->shape = calloc(MAX_VARIANTS, sizeof *vs->shape);
  if (!vs || !vs->shape) return free(vs), tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
  size_t split_start = R->n_gmem;
  tsr_status st = TSR_OK;
  for (size_t pos = R->gofs[g]; pos < R->gofs[g + 1] && !st; ++pos) {
    uint32_t tile = R->gmem[pos];
    const relation *r = &rel[pos - base];
    memcpy(out->tiles[tile].t, R->m->centroid + 3 * (size_t)tile, sizeof out->tiles[tile].t);
    if (r->kind == REL_NONE) { /* not congruent after all: to a class of its own */
      if (tsr_grow((void **)&R->gmem, &R->cap_gmem, R->n_gmem + 1, sizeof(uint32_t))) {
        st = tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
        break;
      }
      R->gmem[R->n_gmem++] = tile;
      out->n_descriptor_splits++;
      continue;
    }
    st = place_member(R, cd, vs, cls, tile, r);
  }
  for (int v = 0; v < vs->n; ++v) tsr_mesh_shape_free(&vs->shape[v]), free(vs->radii[v]);
  free(vs->shape), free(vs);
  if (st) return st;
  if (R->n_gmem > split_start) { /* the split-off tiles form a group of their own */
    if (tsr_grow((void **)&R->gofs, &R->cap_groups, R->n_groups + 2, sizeof(size_t)))
      return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
    R->gofs[++R->n_groups] = R->n_gmem;
  }
  return TSR_OK;
}

/* Step 2: the groups known now, verified as one batch (representatives, relations, decisions);
 * the groups they split off make the next batch. */
static tsr_status verify_batch(instancing_run *R, size_t done, size_t end) {
  tsr_instancing *out = R->out;
  size_t nb = end - done;
  class_data *cds = tsr_calloc_array(nb, sizeof *cds);
  relation *rel = tsr_calloc_array(R->gofs[end] - R->gofs[done] + 1, sizeof *rel);
  if (!cds || !rel) {
    free(cds), free(rel);
    return tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory for instancing");
  }
  double ta = tsr_now();
  tsr_status st = batch_representatives(R, cds, done, nb);
  out->time_groups_s += tsr_now() - ta;
  double tb = tsr_now();
  if (!st) batch_relations(R, cds, rel, done, end);
  out->time_isometries_s += tsr_now() - tb;
  double tc = tsr_now(); /* decisions in tile order: classes, variants, splits */
  for (size_t g = done; g < end && !st; ++g) st = decide_group(R, &cds[g - done], rel, g, R->gofs[done]);
  out->time_variants_s += tsr_now() - tc;
  for (size_t g = 0; g < nb; ++g) class_data_free(&cds[g]);
  free(cds), free(rel);
  return st;
}

/* Step 3: the stored meshes' geometry and the largest corner deviation. */
static tsr_status store_geometry(instancing_run *R) {
  tsr_instancing *out = R->out;
  tsr_status st = TSR_OK;
  out->shapes = tsr_calloc_array(out->n_meshes, sizeof *out->shapes);
  if (!out->shapes) st = tsr_error_set(R->err, TSR_ERR_MEMORY, "out of memory");
  for (size_t i = 0; i < out->n_meshes && !st; ++i) {
    uint32_t tile = out->meshes[i].tile;
    st = tsr_tile_mesh_shape(R->soup, R->tiles, tile, R->m->centroid + 3 * (size_t)tile, &out->shapes[i], R->err);
    out->stored_triangles += out->shapes[i].n_triangles;
  }
  if (st) return st;
  /* surface matching: re-meshed instances have no corner correspondence to measure */
  out->max_deviation = R->o.match == TSR_MATCH_SURFACE ? 0 : tsr_instancing_deviation(R->soup, R->tiles, out, 0, NULL, NULL);
  return TSR_OK;
}

tsr_status tsr_instancing_compute(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m,
                                  const tsr_instancing_options *options, tsr_device *device, tsr_instancing *out,
                                  tsr_error *err) {
  instancing_run R = {.soup = soup, .tiles = tiles, .m = m, .out = out, .err = err};
  if (options) R.o = *options;
  memset(out, 0, sizeof *out);
  R.eps = R.o.tolerance > 0 ? R.o.tolerance : 1e-6;
  R.threads = R.o.threads > 0 ? R.o.threads : tsr_device_threads(device);
  tsr_status st = instancing_setup(&R);
  for (size_t done = 0; !st && done < R.n_groups;) { /* each batch: every group known now */
    size_t end = R.n_groups;
    st = verify_batch(&R, done, end);
    done = end;
  }
  free(R.gofs), free(R.gmem);
  if (!st) st = store_geometry(&R);
  if (st) tsr_instancing_free(out);
  return st;
}

tsr_status tsr_instancing_tile_group(const tsr_instancing *in, size_t k, tsr_symmetry *out, tsr_error *err) {
  const tsr_tile_instance *ti = &in->tiles[k];
  const tsr_symmetry *G = &in->class_group[ti->cls];
  *out = *G;
  out->elements = NULL;
  if (G->n_elements) {
    out->elements = tsr_alloc_array(G->n_elements, sizeof *out->elements);
    if (!out->elements) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
  }
  double Mt[9];
  transpose3(ti->class_M, Mt);
  for (size_t i = 0; i < G->n_elements; ++i) {
    tsr_sym_element *e = &out->elements[i];
    *e = G->elements[i];
    if (e->kind <= TSR_SYM_ROTOREFLECTION) {
      double T[9], MGMt[9];
      tsr_sym_mul(ti->class_M, G->elements[i].matrix, T);
      tsr_sym_mul(T, Mt, MGMt);
      /* not in place: classify clears *e before it copies the matrix in */
      tsr_sym_classify(MGMt, e); /* axis sign canonical in the new frame */
      e->distance = G->elements[i].distance;
    } else {
      apply3(ti->class_M, G->elements[i].axis, e->axis);
    }
  }
  apply3(ti->class_M, G->principal_axis, out->principal_axis);
  double F[9];
  tsr_sym_mul(G->frame, Mt, F); /* rows e_i -> M e_i */
  memcpy(out->frame, F, sizeof F);
  memcpy(out->centroid, ti->t, sizeof out->centroid);
  return TSR_OK;
}

int tsr_instancing_in_place(const tsr_instancing *in, size_t k) {
  const tsr_tile_instance *ti = &in->tiles[k];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  return in->meshes[ti->mesh].n_instances == 1 && in->meshes[ti->mesh].tile == k && !memcmp(ti->M, I, sizeof I) &&
         !tsr_instancing_mesh_compressed(in, ti->mesh);
}

double tsr_instancing_deviation(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, int flat,
                                const tsr_encoding *enc, size_t *n_reconstructed) {
  double dev[2];
  const tsr_encoding *encs[1] = {enc};
  tsr_instancing_deviations(soup, tiles, in, encs, 1, dev, n_reconstructed, NULL);
  return dev[flat ? 1 : 0];
}

/* The part mesh i is written as in the file of encoding enc, NULL when it is written whole. */
static const tsr_mesh_part *written_part(const tsr_instancing *in, uint32_t mesh, const tsr_encoding *enc) {
  if (!tsr_instancing_mesh_compressed(in, mesh) || (enc && enc->whole && enc->whole[mesh])) return NULL;
  return &in->parts[mesh];
}

/* Positions as the file stores them: a copy of shape->positions, each encoded (NULL on OOM). */
static double *encoded_positions(const tsr_mesh_shape *shape, const tsr_encoding *enc) {
  double *q = tsr_alloc_array(3 * shape->n_vertices + 3, sizeof(double));
  if (!q) return NULL;
  for (size_t v = 0; v < shape->n_vertices; ++v) {
    memcpy(q + 3 * v, shape->positions + 3 * v, 3 * sizeof(double));
    if (enc && enc->position) enc->position(q + 3 * v, enc->user);
  }
  return q;
}

/* The local position of every corner of stored mesh S as the instanced files draw it, before
 * the tile's transform: 9 doubles per triangle. A mesh written whole stores its vertices
 * (encoded once each: formatting and parsing a number costs far more than the rest, and corners
 * share vertices about six times over); a mesh written as a part (part != NULL) draws triangle
 * j from its source triangle's corner in the part's (or the fixed triangles') stored mesh under
 * its element of K, both as the file encodes them (the element a transform with no
 * translation): what the writers store, not S's own positions. NULL when out of memory, and
 * for a re-meshed part (its triangles are not S's: the deviation is then INFINITY). */
static double *drawn_corners(const tsr_mesh_shape *S, const tsr_mesh_part *part, const tsr_encoding *enc) {
  if (part && part->remeshed) return NULL; /* new triangles: no corner of S to compare (surface mode only) */
  double *corners = tsr_alloc_array(9 * S->n_triangles + 9, sizeof(double));
  double *q_of = encoded_positions(part ? &part->part_shape : S, enc);
  double *q_fixed = part ? encoded_positions(&part->fixed_shape, enc) : NULL;
  double (*K)[9] = part ? tsr_alloc_array(part->n_elements, sizeof *K) : NULL;
  if (!q_of || !corners || (part && (!K || !q_fixed))) {
    free(q_of), free(corners), free(K), free(q_fixed);
    return NULL;
  }
  for (size_t e = 0; part && e < part->n_elements; ++e) {
    double t[3] = {0, 0, 0};
    memcpy(K[e], part->elements[e], sizeof K[e]);
    if (e && enc && enc->transform) enc->transform(K[e], t, enc->user); /* the identity is no transform */
  }
  for (size_t j = 0; j < S->n_triangles; ++j) {
    for (int c = 0; c < 3; ++c) {
      double *out = corners + 9 * j + 3 * c;
      if (!part) {
        memcpy(out, q_of + 3 * (size_t)S->triangles[3 * j + c], 3 * sizeof(double));
        continue;
      }
      size_t row = part->row[part->source[j]], cc = part->corner_of[3 * j + c];
      const double *p = row < part->n_part ? q_of + 3 * (size_t)part->part_shape.triangles[3 * row + cc]
                                           : q_fixed + 3 * (size_t)part->fixed_shape.triangles[3 * (row - part->n_part) + cc];
      const double *M = K[part->element[j]];
      for (int r = 0; r < 3; ++r) out[r] = M[3 * r] * p[0] + M[3 * r + 1] * p[1] + M[3 * r + 2] * p[2];
    }
  }
  free(q_of), free(K), free(q_fixed);
  return corners;
}

/* The largest corner error of one tile reproduced from S (corner c of S's triangle i is soup
 * corner corner_map[3i+c] of soup triangle B->soup_triangle[tri_map[i]]; NULL maps: S is B
 * itself) under q = M p + t with the numbers as `enc` stores them; `world`: S holds positions
 * relative to t and the file stores p + t; `part`: S is written as that part (NULL: whole). */
static double tile_error(const tsr_soup *soup, const tsr_mesh_shape *S, const tsr_mesh_part *part, const tsr_mesh_shape *B,
                         const uint32_t *tri_map, const uint8_t *corner_map, const double M[9], const double t[3], int world,
                         const tsr_encoding *enc) {
  double Me[9], te[3], worst = 0;
  memcpy(Me, M, sizeof Me), memcpy(te, t, sizeof te);
  if (enc && enc->transform && !world) enc->transform(Me, te, enc->user);
  double *q_of = NULL, *corners = NULL;
  if (world) { /* the flat file (and a tile in place) stores world positions */
    q_of = tsr_alloc_array(3 * S->n_vertices + 3, sizeof(double));
    if (!q_of) return INFINITY;
    for (size_t v = 0; v < S->n_vertices; ++v) {
      double *q = q_of + 3 * v;
      for (int r = 0; r < 3; ++r) q[r] = S->positions[3 * v + r] + t[r];
      if (enc && enc->position) enc->position(q, enc->user);
    }
  } else if (!(corners = drawn_corners(S, part, enc))) {
    return INFINITY;
  }
  for (size_t i = 0; i < S->n_triangles; ++i) {
    uint32_t soup_t = B->soup_triangle[tri_map ? tri_map[i] : i];
    for (int c = 0; c < 3; ++c) {
      double q[3];
      if (world) {
        memcpy(q, q_of + 3 * (size_t)S->triangles[3 * i + c], sizeof q);
      } else {
        const double *p = corners + 9 * i + 3 * c;
        for (int r = 0; r < 3; ++r) q[r] = Me[3 * r] * p[0] + Me[3 * r + 1] * p[1] + Me[3 * r + 2] * p[2] + te[r];
      }
      const double *orig = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)soup_t + (corner_map ? corner_map[3 * i + c] : c)];
      double e = sqrt(tsr_sq(q[0] - orig[0]) + tsr_sq(q[1] - orig[1]) + tsr_sq(q[2] - orig[2]));
      if (e > worst) worst = e;
    }
  }
  free(q_of), free(corners);
  return worst;
}

void tsr_instancing_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                               const tsr_encoding *const *encs, size_t n_enc, double *dev, size_t *n_reconstructed,
                               double *per_tile) {
  enum { MAX_ENC = 8 };
  double worst[2 * MAX_ENC] = {0};
  if (n_enc > MAX_ENC) n_enc = MAX_ENC;
  size_t count = 0;
  int threads = omp_get_max_threads();
  #pragma omp parallel num_threads(threads)
  {
    double local[2 * MAX_ENC] = {0};
    size_t local_count = 0;
    #pragma omp for schedule(dynamic, 16) nowait
    for (size_t k = 0; k < in->n_tiles; ++k) {
      const tsr_tile_instance *ti = &in->tiles[k];
      tsr_mesh_shape B;
      static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      double mine[2 * MAX_ENC] = {0}; /* this tile's errors */
      if (tsr_tile_mesh_shape(soup, tiles, k, ti->t, &B, NULL)) {
        for (size_t e = 0; e < 2 * n_enc; ++e) local[e] = INFINITY;
        if (per_tile)
          for (size_t e = 0; e < 2 * n_enc; ++e) per_tile[2 * n_enc * k + e] = INFINITY;
        continue;
      }
      /* the flat files store each tile's own mesh in order: no correspondence to find; a tile
       * in place is stored the same way in the instanced files, so its error is the same */
      int in_place = tsr_instancing_in_place(in, k);
      for (size_t e = 0; e < n_enc; ++e) {
        double flat_error = tile_error(soup, &B, NULL, &B, NULL, NULL, I, ti->t, 1, encs[e]);
        mine[2 * e + 1] = flat_error;
        if (in_place) mine[2 * e] = flat_error;
      }
      if (in_place) {
        local_count += B.n_triangles;
      } else {
        /* the correspondence is re-derived with a generous tolerance, once for every encoding;
         * the errors below are the measurement */
        const tsr_mesh_shape *S = &in->shapes[ti->mesh];
        double tol = fmax(1e-9 * (1 + B.radius), 16 * ti->deviation + 1e-12 * (1 + B.radius));
        uint32_t *tri_map = tsr_alloc_array(S->n_triangles + 1, sizeof(uint32_t));
        uint8_t *corner_map = tsr_alloc_array(3 * S->n_triangles + 3, 1);
        tsr_mesh_index *Bi = NULL;
        double d = -1;
        if (tri_map && corner_map && !tsr_mesh_index_build(&B, tol, &Bi, NULL))
          d = tsr_mesh_match(S, &B, Bi, ti->M, tol, tri_map, corner_map);
        if (d < 0) {
          for (size_t e = 0; e < n_enc; ++e) mine[2 * e] = INFINITY; /* the instance does not reproduce the tile */
        } else {
          for (size_t e = 0; e < n_enc; ++e)
            mine[2 * e] = tile_error(soup, S, written_part(in, ti->mesh, encs[e]), &B, tri_map, corner_map, ti->M, ti->t, 0,
                                     encs[e]);
          local_count += S->n_triangles;
        }
        free(tri_map), free(corner_map);
        tsr_mesh_index_free(Bi);
      }
      for (size_t e = 0; e < 2 * n_enc; ++e) local[e] = fmax(local[e], mine[e]);
      if (per_tile) memcpy(per_tile + 2 * n_enc * k, mine, 2 * n_enc * sizeof(double));
      tsr_mesh_shape_free(&B);
    }
    #pragma omp critical(tsr_deviation_reduce)
    {
      for (size_t e = 0; e < 2 * n_enc; ++e) worst[e] = fmax(worst[e], local[e]);
      count += local_count;
    }
  }
  memcpy(dev, worst, 2 * n_enc * sizeof(double));
  if (n_reconstructed) *n_reconstructed = count;
}

size_t tsr_instancing_placed_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                        uint32_t own_tile, uint32_t input_tile, const double (*A)[9], const double (*b)[3],
                                        const tsr_encoding *const *encs, size_t n_enc, double *dev) {
  enum { MAX_ENC = 8 };
  if (n_enc > MAX_ENC) n_enc = MAX_ENC;
  for (size_t e = 0; e < n_enc; ++e) dev[e] = INFINITY;
  if (!n_enc || own_tile >= in->n_tiles || input_tile >= in->n_tiles) return 0;
  const tsr_tile_instance *ti = &in->tiles[own_tile];
  int world = tsr_instancing_in_place(in, own_tile);
  /* the drawn copy's exact map from the stored (centred) mesh: x -> (A M) p + (A t + b) */
  double Mc[9], tc[3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      Mc[3 * r + c] = A[0][3 * r] * ti->M[c] + A[0][3 * r + 1] * ti->M[3 + c] + A[0][3 * r + 2] * ti->M[6 + c];
    tc[r] = A[0][3 * r] * ti->t[0] + A[0][3 * r + 1] * ti->t[1] + A[0][3 * r + 2] * ti->t[2] + b[0][r];
  }
  tsr_mesh_shape S_own = {0}, B = {0};
  const tsr_mesh_shape *S = &in->shapes[ti->mesh];
  if (world) { /* written as the tile's own positions: its mesh centred on its centroid, M = I */
    if (tsr_tile_mesh_shape(soup, tiles, own_tile, ti->t, &S_own, NULL)) return 0;
    S = &S_own;
  }
  /* the input tile centred where the copy's centre lands, so that the match needs only Mc */
  if (tsr_tile_mesh_shape(soup, tiles, input_tile, tc, &B, NULL)) {
    tsr_mesh_shape_free(&S_own);
    return 0;
  }
  /* the correspondence only: generous (4 tile tolerances); the corner errors below are the measure */
  double tol = fmax(1e-9 * (1 + B.radius), 4 * tsr_tile_tolerance(tiles, input_tile, in->tolerance, in->floor, NULL));
  uint32_t *tri_map = tsr_alloc_array(S->n_triangles + 1, sizeof(uint32_t));
  uint8_t *corner_map = tsr_alloc_array(3 * S->n_triangles + 3, 1);
  double *q_of = tsr_alloc_array(3 * S->n_vertices + 3, sizeof(double));
  tsr_mesh_index *Bi = NULL;
  double d = -1;
  if (tri_map && corner_map && q_of && S->n_triangles == B.n_triangles && !tsr_mesh_index_build(&B, tol, &Bi, NULL))
    d = tsr_mesh_match(S, &B, Bi, Mc, tol, tri_map, corner_map);
  size_t rebuilt = 0;
  if (d >= 0) {
    rebuilt = S->n_triangles;
    for (size_t e = 0; e < n_enc; ++e) {
      const tsr_encoding *enc = encs ? encs[e] : NULL;
      double Me[9], te[3];
      memcpy(Me, ti->M, sizeof Me), memcpy(te, ti->t, sizeof te);
      if (enc && enc->transform && !world) enc->transform(Me, te, enc->user);
      double *corners = world ? NULL : drawn_corners(S, written_part(in, ti->mesh, enc), enc);
      if (world) {
        for (size_t v = 0; v < S->n_vertices; ++v) {
          double q[3], *w = q_of + 3 * v;
          for (int r = 0; r < 3; ++r) q[r] = S->positions[3 * v + r] + ti->t[r];
          if (enc && enc->position) enc->position(q, enc->user);
          for (int r = 0; r < 3; ++r) w[r] = A[e][3 * r] * q[0] + A[e][3 * r + 1] * q[1] + A[e][3 * r + 2] * q[2] + b[e][r];
        }
      } else if (!corners) {
        continue; /* out of memory: dev[e] stays INFINITY */
      }
      double worst = 0;
      for (size_t i = 0; i < S->n_triangles; ++i) {
        uint32_t soup_t = B.soup_triangle[tri_map[i]];
        for (int c = 0; c < 3; ++c) {
          double w[3];
          if (world) {
            memcpy(w, q_of + 3 * (size_t)S->triangles[3 * i + c], sizeof w);
          } else { /* the stored corner under the tile's transform, then the path's */
            const double *p = corners + 9 * i + 3 * c;
            double q[3];
            for (int r = 0; r < 3; ++r) q[r] = Me[3 * r] * p[0] + Me[3 * r + 1] * p[1] + Me[3 * r + 2] * p[2] + te[r];
            for (int r = 0; r < 3; ++r) w[r] = A[e][3 * r] * q[0] + A[e][3 * r + 1] * q[1] + A[e][3 * r + 2] * q[2] + b[e][r];
          }
          const double *orig = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)soup_t + corner_map[3 * i + c]];
          double err = sqrt(tsr_sq(w[0] - orig[0]) + tsr_sq(w[1] - orig[1]) + tsr_sq(w[2] - orig[2]));
          if (err > worst) worst = err;
        }
      }
      free(corners);
      dev[e] = worst;
    }
  }
  free(tri_map), free(corner_map), free(q_of);
  tsr_mesh_index_free(Bi);
  tsr_mesh_shape_free(&B);
  tsr_mesh_shape_free(&S_own);
  return rebuilt;
}

double tsr_tile_tolerance(const tsr_tiles *tiles, size_t k, double epsilon, double tolerance_floor, const tsr_rounding *rounding) {
  const tsr_tile_info *ti = &tiles->info[k];
  double d = tsr_tile_diagonal(ti);
  double tol = fmax(epsilon * d, tolerance_floor);
  if (rounding) /* see the header: 1 for the stored positions, 8 per rounded rigid map, and what welding moved */
    tol += fmax(rounding->unit, 0x1p-52) * rounding->magnitude * (1.0 + 8.0 * (double)rounding->transforms) +
           (rounding->welded > 0 ? rounding->welded : 0);
  return tol;
}
