/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shapes triangulated the way CAD exporters do it: quads split along one diagonal instead of
 * around an added centre vertex, so the triangle set may have fewer symmetries than the surface.
 * Used for the furniture parts of the hierarchical scenes (hierarchy.c): a closed thick-walled
 * N-gon tube, a closed N-gon prism (fan or strip caps) and a box with K x K subdivided faces.
 *
 * Groups (standard point groups, Schoenflies names): every builder returns both the group of the
 * surface (the polyhedron as a point set) and the group of the mesh (the maps that take the
 * vertex set and the triangle set onto themselves). Why each mesh group is what it is:
 *  - chiral tube / prism sides: every side quad is split along the diagonal from its corner at
 *    (angle k, bottom) to (angle k+1, top), one helical sense. A rotation about z keeps the sense;
 *    a half-turn about a horizontal axis reverses both the angle and the height, which keeps it
 *    too; a mirror or rotoreflection reverses exactly one of them, which turns the sense over.
 *    The annuli are split the same way (top: inner k to outer k+1; bottom: the half-turn image),
 *    so the mesh group is the rotation subgroup D_N (order 2N) of the surface's D_Nh (4N).
 *  - grid box: the cell diagonals of a face all run the same way, "rising" in the face's cyclic
 *    coordinates (x: (y,z), y: (z,x), z: (x,y)) on the +x/+y/+z faces and "falling" on the
 *    opposite faces. A half-turn about a coordinate axis maps every face onto itself or onto its
 *    opposite in a way that keeps this rule; a mirror across a coordinate plane flips the
 *    diagonals of the faces perpendicular to the plane and cannot be one (for odd K already the
 *    middle cell would have to keep its diagonal); the inversion maps a face onto its opposite
 *    without turning its diagonals; and for a square cross-section (ax == ay) the mirrors across
 *    x = y and x = -y keep the rule. Mesh group D2 (order 4), or D2d (order 8) when ax == ay.
 *  - strip caps: a zig-zag strip 0, 1, N-1, 2, N-2, ... keeps no mirror of the N-gon (its
 *    chords {k, N-k} and {N-k, k+1} are not mirrored into each other) and, for even N, the
 *    half-turn k -> k + N/2 (it maps the chords {k, N-k} and {N-k, k+1} onto chords of the same
 *    kinds), which turns into the half-turn about z; with the half-turn about x that maps the top
 *    strip onto the bottom one: D2 for even N, C2 for odd N.
 * Each builder checks its mesh group's generators on the mesh (TSR_GEN_EFAIL otherwise). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

static const double C2_X[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
static const double C2_Y[9] = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
static const double MIRROR_X[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double MIRROR_Y[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
static const double MIRROR_XY[9] = {0, 1, 0, 1, 0, 0, 0, 0, 1}; /* across the plane x = y */

static void rotation_z(int n, double R[9]) {
  const double z[3] = {0, 0, 1};
  tsr_gen_mat_rotation(z, 2.0 * M_PI / n, R);
}

/* D_N (the rotations: N-fold about z, the half-turn about x) or D_Nh (and the mirror z). */
static void dihedral(int n, int with_mirror, tsr_gen_symmetry *sym) {
  char name[8];
  snprintf(name, sizeof name, with_mirror ? "D%dh" : "D%d", n);
  tsr_gen_symmetry_init(sym, name, (with_mirror ? 4 : 2) * n);
  double cn[9];
  rotation_z(n, cn);
  tsr_gen_symmetry_add(sym, cn);
  tsr_gen_symmetry_add(sym, C2_X);
  if (with_mirror) tsr_gen_symmetry_add(sym, MIRROR_Z);
}

/* ---- does M map the mesh onto itself? ---------------------------------------------------- */
typedef struct by_x {
  double x;
  uint32_t v;
} by_x;

static int cmp_by_x(const void *a, const void *b) {
  const by_x *p = a, *q = b;
  return p->x < q->x ? -1 : p->x > q->x ? 1 : (p->v > q->v) - (p->v < q->v);
}

static int cmp_triple(const void *a, const void *b) {
  const uint32_t *p = a, *q = b;
  for (int k = 0; k < 3; ++k)
    if (p[k] != q[k]) return p[k] < q[k] ? -1 : 1;
  return 0;
}

static void sort3(uint32_t t[3]) {
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2 - i; ++j)
      if (t[j] > t[j + 1]) {
        uint32_t x = t[j];
        t[j] = t[j + 1], t[j + 1] = x;
      }
}

int tsr_gen_mesh_has_symmetry(const tsr_gen_mesh *m, const double M[9], double tolerance) {
  if (!m || !M || !(tolerance > 0)) return TSR_GEN_EARG;
  size_t nv = m->n_vertices, nt = m->n_triangles;
  by_x *sorted = malloc((nv ? nv : 1) * sizeof *sorted);
  uint32_t *image = malloc((nv ? nv : 1) * sizeof *image);
  uint32_t *tris = malloc((nt ? nt : 1) * 3 * sizeof *tris);
  int result = 1;
  if (!sorted || !image || !tris) {
    result = TSR_GEN_ENOMEM;
    goto done;
  }
  for (size_t v = 0; v < nv; ++v) sorted[v].x = m->positions[3 * v], sorted[v].v = (uint32_t)v;
  qsort(sorted, nv, sizeof *sorted, cmp_by_x);
  for (size_t v = 0; v < nv && result == 1; ++v) {
    double p[3];
    tsr_gen_mat_vec(M, m->positions + 3 * v, p);
    size_t lo = 0, hi = nv; /* first sorted entry with x >= p[0] - tolerance */
    while (lo < hi) {
      size_t mid = (lo + hi) / 2;
      if (sorted[mid].x < p[0] - tolerance) lo = mid + 1;
      else hi = mid;
    }
    uint32_t found = UINT32_MAX;
    for (size_t i = lo; i < nv && sorted[i].x <= p[0] + tolerance && found == UINT32_MAX; ++i) {
      const double *q = m->positions + 3 * (size_t)sorted[i].v;
      if (fabs(q[1] - p[1]) <= tolerance && fabs(q[2] - p[2]) <= tolerance) found = sorted[i].v;
    }
    if (found == UINT32_MAX) result = 0;
    image[v] = found;
  }
  if (result != 1) goto done;
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) tris[3 * t + k] = m->triangles[3 * t + k];
    sort3(tris + 3 * t);
  }
  qsort(tris, nt, 3 * sizeof *tris, cmp_triple);
  for (size_t t = 0; t < nt && result == 1; ++t) {
    uint32_t q[3];
    for (int k = 0; k < 3; ++k) q[k] = image[m->triangles[3 * t + k]];
    sort3(q);
    if (!bsearch(q, tris, nt, 3 * sizeof *tris, cmp_triple)) result = 0;
  }
done:
  free(sorted), free(image), free(tris);
  return result;
}

/* Every generator of `sym` maps the mesh onto itself (the builders' own check). */
static int check_group(const tsr_gen_mesh *m, const tsr_gen_symmetry *sym) {
  double tol = 1e-9 * tsr_gen_mesh_diagonal(m);
  for (int g = 0; g < sym->n_generators; ++g) {
    int r = tsr_gen_mesh_has_symmetry(m, sym->generators[g], tol);
    if (r < 0) return r;
    if (!r) return TSR_GEN_EFAIL;
  }
  return TSR_GEN_OK;
}

/* The end of every builder: the mesh group checked on the mesh (out freed when it fails), then
 * both groups handed out. */
static int deliver(tsr_gen_mesh *out, const tsr_gen_symmetry *mg, const tsr_gen_symmetry *sg, tsr_gen_symmetry *mesh_group,
                   tsr_gen_symmetry *surface_group) {
  int rc = check_group(out, mg);
  if (rc) {
    tsr_gen_mesh_free(out);
    return rc;
  }
  if (mesh_group) *mesh_group = *mg;
  if (surface_group) *surface_group = *sg;
  return TSR_GEN_OK;
}

static uint32_t ring(tsr_gen_builder *b, int n, double radius, double z) {
  uint32_t first = (uint32_t)b->mesh.n_vertices;
  for (int j = 0; j < n; ++j) {
    double a = 2.0 * M_PI * j / n;
    tsr_gen_builder_vertex(b, radius * cos(a), radius * sin(a), z);
  }
  return first;
}

/* The quad a, b, c, d (counter-clockwise from outside) split along the diagonal b-d. */
static void split_bd(tsr_gen_builder *b, uint32_t q0, uint32_t q1, uint32_t q2, uint32_t q3) {
  tsr_gen_builder_triangle(b, q0, q1, q3);
  tsr_gen_builder_triangle(b, q1, q2, q3);
}

/* The quad a, b, c, d (counter-clockwise from outside) split along the diagonal a-c. */
static void split_ac(tsr_gen_builder *b, uint32_t q0, uint32_t q1, uint32_t q2, uint32_t q3) {
  tsr_gen_builder_triangle(b, q0, q1, q2);
  tsr_gen_builder_triangle(b, q0, q2, q3);
}

/* A side quad between angles j and j+1 (bottom j0, bottom j1, top j1, top j0 from outside):
 * chiral: along bottom j0 - top j1; symmetric: a fan around its centre. */
static void side_quad(tsr_gen_builder *b, int chiral, uint32_t b0, uint32_t b1, uint32_t t1, uint32_t t0) {
  if (chiral) split_ac(b, b0, b1, t1, t0);
  else tsr_gen_builder_quad(b, b0, b1, t1, t0);
}

int tsr_gen_walled_tube(int sides, double r_out, double r_in, double height, int triangulation, tsr_gen_mesh *out,
                        tsr_gen_symmetry *mesh_group, tsr_gen_symmetry *surface_group) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || sides < 3 || sides > 9999 || !(r_in > 0 && r_in < r_out && r_out < 1e6) || !(height > 0 && height < 1e6) ||
      (triangulation != TSR_GEN_TRI_SYMMETRIC && triangulation != TSR_GEN_TRI_CHIRAL))
    return TSR_GEN_EARG;
  const int n = sides, chiral = triangulation == TSR_GEN_TRI_CHIRAL;
  const double half = 0.5 * height;
  tsr_gen_builder b = {0};
  uint32_t ob = ring(&b, n, r_out, -half), ot = ring(&b, n, r_out, half);
  uint32_t ib = ring(&b, n, r_in, -half), it = ring(&b, n, r_in, half);
  for (int j = 0; j < n; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % n);
    side_quad(&b, chiral, ob + j0, ob + j1, ot + j1, ot + j0); /* outer wall, faces out */
    if (chiral) {
      split_bd(&b, ib + j1, ib + j0, it + j0, it + j1); /* inner wall: bottom j0 - top j1 */
      split_bd(&b, ot + j0, ot + j1, it + j1, it + j0); /* top annulus: inner j0 - outer j1 */
      split_bd(&b, ob + j1, ob + j0, ib + j0, ib + j1); /* bottom: the half-turn image, outer j0 - inner j1 */
    } else {
      tsr_gen_builder_quad(&b, ib + j1, ib + j0, it + j0, it + j1);
      tsr_gen_builder_quad(&b, ot + j0, ot + j1, it + j1, it + j0);
      tsr_gen_builder_quad(&b, ob + j1, ob + j0, ib + j0, ib + j1);
    }
  }
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  tsr_gen_symmetry mg, sg;
  dihedral(n, 1, &sg);
  if (chiral) dihedral(n, 0, &mg);
  else mg = sg;
  return deliver(out, &mg, &sg, mesh_group, surface_group);
}

/* Zig-zag strip over the polygon corners c[0..n-1] (counter-clockwise seen from the side the cap
 * faces): 0, 1, n-1, 2, n-2, ... */
static void strip_cap(tsr_gen_builder *b, int n, const uint32_t *c) {
  int lo = 2, hi = n - 1, prev2 = 0, prev1 = 1, take_hi = 1;
  for (int k = 2; k < n; ++k) {
    int next = take_hi ? hi-- : lo++;
    /* triangles alternate orientation along a strip: keep each counter-clockwise */
    if (take_hi) tsr_gen_builder_triangle(b, c[prev2], c[prev1], c[next]);
    else tsr_gen_builder_triangle(b, c[prev1], c[prev2], c[next]);
    prev2 = prev1, prev1 = next, take_hi = !take_hi;
  }
}

int tsr_gen_sided_prism(int sides, double radius, double height, int triangulation, int strip_caps,
                        tsr_gen_mesh *out, tsr_gen_symmetry *mesh_group, tsr_gen_symmetry *surface_group) {
  if (out) memset(out, 0, sizeof *out);
  if (!out || sides < 3 || sides > 9999 || !(radius > 0 && radius < 1e6) || !(height > 0 && height < 1e6) ||
      (triangulation != TSR_GEN_TRI_SYMMETRIC && triangulation != TSR_GEN_TRI_CHIRAL))
    return TSR_GEN_EARG;
  const int n = sides, chiral = triangulation == TSR_GEN_TRI_CHIRAL;
  tsr_gen_builder b = {0};
  uint32_t bot = ring(&b, n, radius, -0.5 * height), top = ring(&b, n, radius, 0.5 * height);
  for (int j = 0; j < n; ++j) {
    uint32_t j0 = (uint32_t)j, j1 = (uint32_t)((j + 1) % n);
    side_quad(&b, chiral, bot + j0, bot + j1, top + j1, top + j0);
  }
  uint32_t *c = malloc((size_t)n * sizeof *c);
  if (!c) {
    tsr_gen_builder_free(&b);
    return TSR_GEN_ENOMEM;
  }
  for (int j = 0; j < n; ++j) c[j] = top + (uint32_t)j;
  if (strip_caps) strip_cap(&b, n, c);
  else tsr_gen_builder_fan(&b, (size_t)n, c);
  /* the bottom cap is the top cap's image under the half-turn about x: corner j -> -j */
  for (int j = 0; j < n; ++j) c[j] = bot + (uint32_t)((n - j) % n);
  if (strip_caps) strip_cap(&b, n, c);
  else tsr_gen_builder_fan(&b, (size_t)n, c);
  free(c);
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  tsr_gen_symmetry mg, sg;
  dihedral(n, 1, &sg);
  if (strip_caps && n % 2 == 0) { /* the strip from corner 0 to corner n/2 is kept by the half-turn about z */
    const double c2z[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
    tsr_gen_symmetry_init(&mg, "D2", 4);
    tsr_gen_symmetry_add(&mg, C2_X);
    tsr_gen_symmetry_add(&mg, c2z);
  } else if (strip_caps) {
    tsr_gen_symmetry_init(&mg, "C2", 2);
    tsr_gen_symmetry_add(&mg, C2_X);
  } else if (chiral) dihedral(n, 0, &mg);
  else mg = sg;
  return deliver(out, &mg, &sg, mesh_group, surface_group);
}

int tsr_gen_grid_box(double ax, double ay, double az, int divisions, tsr_gen_mesh *out, tsr_gen_symmetry *mesh_group,
                     tsr_gen_symmetry *surface_group) {
  if (out) memset(out, 0, sizeof *out);
  const double size[3] = {ax, ay, az};
  if (!out || divisions < 1 || divisions > 256) return TSR_GEN_EARG;
  for (int k = 0; k < 3; ++k)
    if (!(size[k] > 0 && size[k] < 1e6)) return TSR_GEN_EARG;
  if (ax == az || ay == az) return TSR_GEN_EARG; /* only x and y may be equal: no cube, one documented frame */
  const int K = divisions, G = K + 1;
  uint32_t *index = malloc((size_t)G * G * G * sizeof *index);
  if (!index) return TSR_GEN_ENOMEM;
  tsr_gen_builder b = {0};
  /* one vertex per grid point on the surface, shared by the faces that meet there */
  for (int i = 0; i < G; ++i)
    for (int j = 0; j < G; ++j)
      for (int k = 0; k < G; ++k) {
        uint32_t *at = &index[((size_t)i * G + j) * G + k];
        *at = UINT32_MAX;
        if (i == 0 || i == K || j == 0 || j == K || k == 0 || k == K)
          *at = tsr_gen_builder_vertex(&b, ax * ((double)i / K - 0.5), ay * ((double)j / K - 0.5), az * ((double)k / K - 0.5));
      }
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3; /* the face's cyclic coordinates */
    for (int side = 0; side < 2; ++side)
      for (int p = 0; p < K; ++p)
        for (int q = 0; q < K; ++q) {
          int g[4][3]; /* corners (u,v) = (p,q), (p+1,q), (p+1,q+1), (p,q+1): counter-clockwise seen from +axis */
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          uint32_t c[4];
          for (int r = 0; r < 4; ++r) {
            g[r][axis] = side ? K : 0, g[r][u] = p + du[r], g[r][v] = q + dv[r];
            c[r] = index[((size_t)g[r][0] * G + g[r][1]) * G + g[r][2]];
          }
          /* +axis face: rising diagonal (p,q)-(p+1,q+1) = c0-c2; -axis face: falling c1-c3,
           * listed clockwise from +axis, i.e. counter-clockwise from outside */
          if (side) split_ac(&b, c[0], c[1], c[2], c[3]);
          else split_ac(&b, c[3], c[2], c[1], c[0]);
        }
  }
  free(index);
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  tsr_gen_symmetry mg, sg;
  if (ax == ay) {
    double c4[9];
    rotation_z(4, c4);
    for (int i = 0; i < 9; ++i) c4[i] = round(c4[i]);
    tsr_gen_symmetry_init(&sg, "D4h", 16);
    tsr_gen_symmetry_add(&sg, c4);
    tsr_gen_symmetry_add(&sg, MIRROR_X);
    tsr_gen_symmetry_add(&sg, MIRROR_Z);
    tsr_gen_symmetry_init(&mg, "D2d", 8);
    tsr_gen_symmetry_add(&mg, C2_X);
    tsr_gen_symmetry_add(&mg, C2_Y);
    tsr_gen_symmetry_add(&mg, MIRROR_XY);
  } else {
    tsr_gen_symmetry_init(&sg, "D2h", 8);
    tsr_gen_symmetry_add(&sg, MIRROR_X);
    tsr_gen_symmetry_add(&sg, MIRROR_Y);
    tsr_gen_symmetry_add(&sg, MIRROR_Z);
    tsr_gen_symmetry_init(&mg, "D2", 4);
    tsr_gen_symmetry_add(&mg, C2_X);
    tsr_gen_symmetry_add(&mg, C2_Y);
  }
  return deliver(out, &mg, &sg, mesh_group, surface_group);
}
