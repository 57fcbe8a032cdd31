/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Round shapes and their facet errors: UV sphere, thick tube, closed cylinder, geodesic sphere
 * (icosahedron subdivided 4:1 with midpoints pushed to the sphere), and the asymmetric blob (a
 * geodesic sphere with smooth random radial bumps, checked to have no symmetry).
 *
 * Every quad is split around its centre, not along a diagonal, so the triangle set keeps the
 * full D_sh. Facet errors: for a convex polyhedron whose vertices lie on the unit sphere, the
 * Hausdorff distance to the sphere is max over mesh points of (1 - |p|) = 1 - min over triangles
 * of their distance to the centre (each sphere point's ray meets the mesh closer than that), which
 * is computed exactly per triangle. For the cylinder and the tube it is the sagitta
 * R (1 - cos(pi/s)) of the outer wall (the inner wall's R0 (1 - cos(pi/s)) is smaller, and the
 * flat caps and annuli lie in the true planes). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

static const double C2_X[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};

/* D_sh about z with a 2-fold axis along x. */
static void dnh_group(int s, tsr_gen_symmetry *sym) {
  char name[8];
  snprintf(name, sizeof name, "D%dh", s);
  tsr_gen_symmetry_init(sym, name, 4 * s);
  double cn[9], zaxis[3] = {0, 0, 1};
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / s, cn);
  tsr_gen_symmetry_add(sym, cn);
  tsr_gen_symmetry_add(sym, C2_X);
  tsr_gen_symmetry_add(sym, MIRROR_Z);
}

static uint32_t circle(tsr_gen_builder *b, int s, double radius, double z) {
  uint32_t first = (uint32_t)b->mesh.n_vertices;
  for (int j = 0; j < s; ++j) {
    double a = 2.0 * M_PI * j / s;
    tsr_gen_builder_vertex(b, radius * cos(a), radius * sin(a), z);
  }
  return first;
}

/* Hausdorff distance between a convex mesh inscribed in the sphere of radius r and that sphere,
 * relative to the mesh's diagonal (see the file comment). */
static double sphere_facet_error(const tsr_gen_mesh *m, double r) {
  const double origin[3] = {0, 0, 0};
  double worst = 0.0;
  for (size_t t = 0; t < m->n_triangles; ++t) {
    const uint32_t *tri = m->triangles + 3 * t;
    double d = tsr_gen_point_triangle_distance(origin, m->positions + 3 * (size_t)tri[0],
                                               m->positions + 3 * (size_t)tri[1], m->positions + 3 * (size_t)tri[2]);
    worst = fmax(worst, r - d);
  }
  for (size_t v = 0; v < m->n_vertices; ++v) { /* vertices off the sphere (none by construction) */
    const double *p = m->positions + 3 * v;
    worst = fmax(worst, fabs(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - r));
  }
  return worst / tsr_gen_mesh_diagonal(m);
}

int tsr_gen_uv_sphere(int segments, int rings, tsr_gen_mesh *out, tsr_gen_symmetry *sym,
                      double *facet_error) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || segments < 3 || segments > 9999 || rings < 3 || rings > 9999) return TSR_GEN_EARG;
  tsr_gen_builder b = {0};
  const int s = segments;
  uint32_t north = tsr_gen_builder_vertex(&b, 0, 0, 1);
  uint32_t first_ring = (uint32_t)b.mesh.n_vertices;
  for (int i = 1; i < rings; ++i) {
    double theta = M_PI * i / rings;
    circle(&b, s, sin(theta), cos(theta));
  }
  uint32_t south = tsr_gen_builder_vertex(&b, 0, 0, -1);
  for (int j = 0; j < s; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % s);
    uint32_t top = first_ring, last = first_ring + (uint32_t)((rings - 2) * s);
    tsr_gen_builder_triangle(&b, top + j0, top + j1, north);
    tsr_gen_builder_triangle(&b, last + j1, last + j0, south);
    for (int i = 0; i + 1 < rings - 1; ++i) {
      uint32_t up = first_ring + (uint32_t)(i * s), down = up + (uint32_t)s;
      /* Each band quad is an isosceles trapezoid, hence planar: its centre lies on it. */
      tsr_gen_builder_quad(&b, down + j0, down + j1, up + j1, up + j0);
    }
  }
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  dnh_group(s, sym);
  if (facet_error) *facet_error = sphere_facet_error(out, 1.0);
  return TSR_GEN_OK;
}

int tsr_gen_tube(int segments, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *facet_error) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || segments < 3 || segments > 9999) return TSR_GEN_EARG;
  const int s = segments;
  const double outer = 1.0, inner = 0.6, half = 1.5;
  tsr_gen_builder b = {0};
  uint32_t ob = circle(&b, s, outer, -half), ot = circle(&b, s, outer, half);
  uint32_t ib = circle(&b, s, inner, -half), it = circle(&b, s, inner, half);
  for (int j = 0; j < s; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % s);
    tsr_gen_builder_quad(&b, ob + j0, ob + j1, ot + j1, ot + j0); /* outer wall, faces out */
    tsr_gen_builder_quad(&b, ib + j1, ib + j0, it + j0, it + j1); /* inner wall, faces the axis */
    tsr_gen_builder_quad(&b, ot + j0, ot + j1, it + j1, it + j0); /* top annulus, faces +z */
    tsr_gen_builder_quad(&b, ob + j1, ob + j0, ib + j0, ib + j1); /* bottom annulus, faces -z */
  }
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  dnh_group(s, sym);
  if (facet_error) *facet_error = outer * (1.0 - cos(M_PI / s)) / tsr_gen_mesh_diagonal(out);
  return TSR_GEN_OK;
}

int tsr_gen_cylinder(int segments, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *facet_error) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || segments < 3 || segments > 9999) return TSR_GEN_EARG;
  const int s = segments;
  const double radius = 1.0, half = 1.25;
  tsr_gen_builder b = {0};
  uint32_t bot = circle(&b, s, radius, -half), top = circle(&b, s, radius, half);
  for (int j = 0; j < s; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % s);
    tsr_gen_builder_quad(&b, bot + j0, bot + j1, top + j1, top + j0);
  }
  uint32_t *c = malloc((size_t)s * sizeof *c);
  if (!c) {
    tsr_gen_builder_free(&b);
    return TSR_GEN_ENOMEM;
  }
  for (int j = 0; j < s; ++j) c[j] = top + (uint32_t)j;
  tsr_gen_builder_fan(&b, (size_t)s, c);
  for (int j = 0; j < s; ++j) c[j] = bot + (uint32_t)(s - 1 - j);
  tsr_gen_builder_fan(&b, (size_t)s, c);
  free(c);
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  dnh_group(s, sym);
  if (facet_error) *facet_error = radius * (1.0 - cos(M_PI / s)) / tsr_gen_mesh_diagonal(out);
  return TSR_GEN_OK;
}

/* ---- geodesic sphere --------------------------------------------------------------------- */
typedef struct edge_slot {
  uint64_t key;  /* (min vertex << 32) | max vertex */
  uint32_t slot; /* 3 * triangle + edge */
} edge_slot;

static int compare_edge_slot(const void *pa, const void *pb) {
  const edge_slot *a = pa, *b = pb;
  if (a->key != b->key) return a->key < b->key ? -1 : 1;
  return a->slot < b->slot ? -1 : (a->slot > b->slot);
}

/* One 4:1 subdivision with the edge midpoints projected to the unit sphere. */
static int subdivide(tsr_gen_mesh *m) {
  size_t nt = m->n_triangles, ne = 3 * nt;
  edge_slot *edges = malloc(ne * sizeof *edges);
  uint32_t *mid = malloc(ne * sizeof *mid);
  double *pos = malloc((m->n_vertices + ne / 2 + 1) * 3 * sizeof *pos);
  uint32_t *tri = malloc(4 * nt * 3 * sizeof *tri);
  if (!edges || !mid || !pos || !tri) {
    free(edges), free(mid), free(pos), free(tri);
    return TSR_GEN_ENOMEM;
  }
  for (size_t t = 0; t < nt; ++t)
    for (int e = 0; e < 3; ++e) {
      uint64_t a = m->triangles[3 * t + e], b = m->triangles[3 * t + (e + 1) % 3];
      edges[3 * t + e].key = a < b ? (a << 32 | b) : (b << 32 | a);
      edges[3 * t + e].slot = (uint32_t)(3 * t + (size_t)e);
    }
  qsort(edges, ne, sizeof *edges, compare_edge_slot);
  memcpy(pos, m->positions, m->n_vertices * 3 * sizeof *pos);
  size_t nv = m->n_vertices;
  for (size_t i = 0; i < ne; ++i) {
    if (i == 0 || edges[i].key != edges[i - 1].key) {
      uint32_t a = (uint32_t)(edges[i].key >> 32), b = (uint32_t)edges[i].key;
      double p[3], len = 0;
      for (int k = 0; k < 3; ++k) p[k] = pos[3 * (size_t)a + k] + pos[3 * (size_t)b + k], len += p[k] * p[k];
      len = sqrt(len);
      for (int k = 0; k < 3; ++k) pos[3 * nv + k] = p[k] / len;
      ++nv;
    }
    mid[edges[i].slot] = (uint32_t)(nv - 1);
  }
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t *c = m->triangles + 3 * t;
    uint32_t ab = mid[3 * t], bc = mid[3 * t + 1], ca = mid[3 * t + 2];
    uint32_t quads[4][3] = {{c[0], ab, ca}, {c[1], bc, ab}, {c[2], ca, bc}, {ab, bc, ca}};
    memcpy(tri + 12 * t, quads, sizeof quads);
  }
  free(edges), free(mid);
  free(m->positions), free(m->triangles);
  m->positions = pos, m->triangles = tri;
  m->n_vertices = nv, m->n_triangles = 4 * nt;
  return TSR_GEN_OK;
}

int tsr_gen_geodesic_sphere(int level, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *facet_error) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || level < 0 || level > 8) return TSR_GEN_EARG;
  int rc = tsr_gen_icosahedron(out, sym);
  if (rc) return rc;
  for (int l = 0; l < level; ++l)
    if ((rc = subdivide(out))) {
      tsr_gen_mesh_free(out);
      return rc;
    }
  tsr_gen_mesh_center(out);
  if (facet_error) *facet_error = sphere_facet_error(out, 1.0);
  return TSR_GEN_OK;
}

/* ---- asymmetric blob --------------------------------------------------------------------- */
/* Nearest-surface queries on a uniform grid of triangle bounding boxes: exact distances, with
 * cells searched in growing Chebyshev shells until no unvisited cell can hold a closer point. */
typedef struct tri_grid {
  const tsr_gen_mesh *mesh;
  double lo[3], cell;
  int dim[3];
  uint32_t *start; /* dim^3 + 1 offsets into items */
  uint32_t *items;
} tri_grid;

static void grid_free(tri_grid *g) {
  free(g->start), free(g->items);
  memset(g, 0, sizeof *g);
}

static void tri_cell_range(const tri_grid *g, size_t t, int c0[3], int c1[3]) {
  const uint32_t *tri = g->mesh->triangles + 3 * t;
  for (int k = 0; k < 3; ++k) {
    double a = g->mesh->positions[3 * (size_t)tri[0] + k], b = g->mesh->positions[3 * (size_t)tri[1] + k],
           c = g->mesh->positions[3 * (size_t)tri[2] + k];
    double mn = fmin(a, fmin(b, c)), mx = fmax(a, fmax(b, c));
    c0[k] = (int)floor((mn - g->lo[k]) / g->cell);
    c1[k] = (int)floor((mx - g->lo[k]) / g->cell);
    c0[k] = c0[k] < 0 ? 0 : (c0[k] >= g->dim[k] ? g->dim[k] - 1 : c0[k]);
    c1[k] = c1[k] < 0 ? 0 : (c1[k] >= g->dim[k] ? g->dim[k] - 1 : c1[k]);
  }
}

static int grid_build(tri_grid *g, const tsr_gen_mesh *m, double margin) {
  memset(g, 0, sizeof *g);
  g->mesh = m;
  double lo[3], hi[3];
  tsr_gen_mesh_bounds(m, lo, hi);
  double ext = 0;
  for (int k = 0; k < 3; ++k) {
    lo[k] -= margin, hi[k] += margin;
    ext = fmax(ext, hi[k] - lo[k]);
  }
  int n = (int)ceil(cbrt((double)m->n_triangles) * 1.5);
  n = n < 1 ? 1 : (n > 96 ? 96 : n);
  g->cell = ext / n;
  for (int k = 0; k < 3; ++k) {
    g->lo[k] = lo[k];
    g->dim[k] = (int)ceil((hi[k] - lo[k]) / g->cell);
    if (g->dim[k] < 1) g->dim[k] = 1;
  }
  size_t cells = (size_t)g->dim[0] * g->dim[1] * g->dim[2];
  g->start = calloc(cells + 1, sizeof *g->start);
  if (!g->start) return -1;
  size_t total = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t t = 0; t < m->n_triangles; ++t) {
      int c0[3], c1[3];
      tri_cell_range(g, t, c0, c1);
      for (int x = c0[0]; x <= c1[0]; ++x)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int z = c0[2]; z <= c1[2]; ++z) {
            size_t cell = ((size_t)x * g->dim[1] + y) * g->dim[2] + z;
            if (pass == 0) g->start[cell + 1]++;
            else g->items[g->start[cell]++] = (uint32_t)t;
          }
    }
    if (pass == 0) {
      for (size_t c = 0; c < cells; ++c) g->start[c + 1] += g->start[c];
      total = g->start[cells];
      g->items = malloc((total ? total : 1) * sizeof *g->items);
      if (!g->items) return -1;
    } else { /* the fill advanced each start to the next cell's: shift back */
      for (size_t c = cells; c > 0; --c) g->start[c] = g->start[c - 1];
      g->start[0] = 0;
    }
  }
  return 0;
}

static double grid_distance(const tri_grid *g, const double p[3]) {
  int c[3], inside = 1;
  for (int k = 0; k < 3; ++k) {
    double f = (p[k] - g->lo[k]) / g->cell;
    if (f < 0 || f >= g->dim[k]) inside = 0;
    c[k] = (int)floor(f);
  }
  if (!inside) return tsr_gen_point_mesh_distance(p, g->mesh);
  double best = INFINITY;
  int max_shell = g->dim[0] + g->dim[1] + g->dim[2];
  for (int s = 0; s <= max_shell; ++s) {
    /* Every point of a cell in shell s is at least (s - 1) * cell away from p. */
    if ((s - 1) * g->cell > best) break;
    for (int x = c[0] - s; x <= c[0] + s; ++x) {
      if (x < 0 || x >= g->dim[0]) continue;
      for (int y = c[1] - s; y <= c[1] + s; ++y) {
        if (y < 0 || y >= g->dim[1]) continue;
        for (int z = c[2] - s; z <= c[2] + s; ++z) {
          if (z < 0 || z >= g->dim[2]) continue;
          if (abs(x - c[0]) != s && abs(y - c[1]) != s && abs(z - c[2]) != s) continue;
          size_t cell = ((size_t)x * g->dim[1] + y) * g->dim[2] + z;
          for (uint32_t i = g->start[cell]; i < g->start[cell + 1]; ++i) {
            const uint32_t *tri = g->mesh->triangles + 3 * (size_t)g->items[i];
            double d = tsr_gen_point_triangle_distance(p, g->mesh->positions + 3 * (size_t)tri[0],
                                                       g->mesh->positions + 3 * (size_t)tri[1],
                                                       g->mesh->positions + 3 * (size_t)tri[2]);
            if (d < best) best = d;
          }
        }
      }
    }
  }
  return best;
}

/* Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations: A = V diag(w) V^T,
 * eigenvectors in the columns of V. */
static void symmetric_eigen(const double A_in[9], double w[3], double V[9]) {
  double A[9];
  memcpy(A, A_in, sizeof A);
  tsr_gen_mat_identity(V);
  for (int sweep = 0; sweep < 64; ++sweep) {
    double off = fabs(A[1]) + fabs(A[2]) + fabs(A[5]);
    double scale = fabs(A[0]) + fabs(A[4]) + fabs(A[8]);
    if (off <= 1e-18 * scale) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        double apq = A[3 * p + q];
        if (apq == 0) continue;
        double theta = (A[3 * q + q] - A[3 * p + p]) / (2 * apq);
        double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
        double c = 1 / sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) { /* A <- A J */
          double akp = A[3 * k + p], akq = A[3 * k + q];
          A[3 * k + p] = c * akp - s * akq, A[3 * k + q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) { /* A <- J^T A */
          double apk = A[3 * p + k], aqk = A[3 * q + k];
          A[3 * p + k] = c * apk - s * aqk, A[3 * q + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          double vkp = V[3 * k + p], vkq = V[3 * k + q];
          V[3 * k + p] = c * vkp - s * vkq, V[3 * k + q] = s * vkp + c * vkq;
        }
      }
  }
  w[0] = A[0], w[1] = A[4], w[2] = A[8];
}

/* Second moments of the surface about the origin: integral of p p^T dA (exact per triangle:
 * A/12 (a a^T + b b^T + c c^T + s s^T), s = a + b + c). */
static void surface_second_moment(const tsr_gen_mesh *m, double S[9]) {
  memset(S, 0, 9 * sizeof *S);
  for (size_t t = 0; t < m->n_triangles; ++t) {
    const double *v[3];
    for (int i = 0; i < 3; ++i) v[i] = m->positions + 3 * (size_t)m->triangles[3 * t + i];
    double u[3], w[3], n[3], s[3];
    for (int k = 0; k < 3; ++k) u[k] = v[1][k] - v[0][k], w[k] = v[2][k] - v[0][k], s[k] = v[0][k] + v[1][k] + v[2][k];
    n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
    double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        S[3 * i + j] += area / 12.0 * (v[0][i] * v[0][j] + v[1][i] * v[1][j] + v[2][i] * v[2][j] + s[i] * s[j]);
  }
}

/* Smallest, over the seven non-identity principal-axis D2h elements g, of
 * max over vertices of dist(g v, surface) / diagonal; -1 when the principal moments are not
 * separated enough for the D2h argument, -2 on allocation failure. */
static double blob_asymmetry(const tsr_gen_mesh *m) {
  double S[9], w[3], V[9];
  surface_second_moment(m, S);
  symmetric_eigen(S, w, V);
  double wmax = fmax(fabs(w[0]), fmax(fabs(w[1]), fabs(w[2])));
  if (fabs(w[0] - w[1]) < 1e-3 * wmax || fabs(w[1] - w[2]) < 1e-3 * wmax || fabs(w[0] - w[2]) < 1e-3 * wmax)
    return -1.0;
  double diag = tsr_gen_mesh_diagonal(m);
  tri_grid grid;
  if (grid_build(&grid, m, 0.25 * diag)) {
    grid_free(&grid);
    return -2.0;
  }
  double smallest = INFINITY;
  for (int signs = 0; signs < 7; ++signs) { /* bit k set: flip principal axis k; 7 = identity excluded */
    double D[9] = {0}, g[9], VT[9];
    for (int k = 0; k < 3; ++k) D[4 * k] = (signs >> k) & 1 ? 1.0 : -1.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) VT[3 * i + j] = V[3 * j + i];
    tsr_gen_mat_mul(V, D, g);
    tsr_gen_mat_mul(g, VT, g);
    double worst = 0.0;
    for (size_t i = 0; i < m->n_vertices; ++i) {
      double q[3];
      tsr_gen_mat_vec(g, m->positions + 3 * i, q);
      worst = fmax(worst, grid_distance(&grid, q));
    }
    smallest = fmin(smallest, worst / diag);
  }
  grid_free(&grid);
  return smallest;
}

int tsr_gen_blob(uint64_t seed, int level, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *asymmetry) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || level < 1 || level > 7) return TSR_GEN_EARG;
  tsr_gen_mesh sphere;
  int rc = tsr_gen_geodesic_sphere(level, &sphere, NULL, NULL);
  if (rc) return rc;
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, tsr_gen_mix_seed(seed, 0xB10B));
  enum { BUMPS = 5 };
  for (int attempt = 0; attempt < 100; ++attempt) {
    double centre[BUMPS][3], width[BUMPS];
    for (int k = 0; k < BUMPS; ++k) {
      /* Centres at least 40 degrees apart keep the bumps distinct features. */
      for (int tries = 0;; ++tries) {
        tsr_gen_rng_unit_vector(&rng, centre[k]);
        int ok = 1;
        for (int j = 0; j < k && ok; ++j)
          ok = centre[k][0] * centre[j][0] + centre[k][1] * centre[j][1] + centre[k][2] * centre[j][2] < cos(40.0 * M_PI / 180.0);
        if (ok || tries > 1000) break;
      }
      width[k] = tsr_gen_rng_range(&rng, 0.35, 0.6);
    }
    rc = tsr_gen_mesh_copy(&sphere, out);
    if (rc) break;
    for (size_t v = 0; v < out->n_vertices; ++v) {
      double *p = out->positions + 3 * v, r = 1.0;
      for (int k = 0; k < BUMPS; ++k) {
        double height = 0.10 + 0.06 * k; /* distinct heights: no bump can stand in for another */
        double c = p[0] * centre[k][0] + p[1] * centre[k][1] + p[2] * centre[k][2];
        r += height * exp(-2.0 * (1.0 - c) / (width[k] * width[k]));
      }
      for (int k = 0; k < 3; ++k) p[k] *= r;
    }
    tsr_gen_mesh_center(out);
    double a = blob_asymmetry(out);
    if (a == -2.0) {
      rc = TSR_GEN_ENOMEM;
      break;
    }
    if (a >= TSR_GEN_BLOB_MIN_ASYMMETRY) {
      tsr_gen_mesh_free(&sphere);
      tsr_gen_symmetry_init(sym, "C1", 1);
      if (asymmetry) *asymmetry = a;
      return TSR_GEN_OK;
    }
    tsr_gen_mesh_free(out);
  }
  tsr_gen_mesh_free(&sphere);
  tsr_gen_mesh_free(out);
  return rc ? rc : TSR_GEN_EFAIL;
}
