/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Re-meshing a symmetric tile to a fundamental region of a subgroup of its symmetries (thesis
 * §5.2, "symmetric re-meshing"; tessera/symmetry_parts.h, tsr_mesh_region_compute).
 *
 * With --match surface a stored mesh need only match its tiles' surfaces, so every element of
 * the tile's verified group G can rebuild it, not only those its triangulation respects. For a
 * subgroup K of G and a point p0 that no element of K but the identity fixes, the Dirichlet
 * cone of p0's orbit,
 *     D = { x : |x - p0| <= |x - g p0| for every g in K } = { x : x·(g p0 - p0) <= 0 },
 * is bounded by planes through the origin (|g p0| = |p0|: K fixes the centre), and its images
 * g D tile space with disjoint interiors (D's image under g is the cone of g p0). The region R
 * is the mesh clipped to D, each triangle clipped against every plane in turn (a convex
 * polygon stays convex; the corner order, hence the winding, is kept) and fanned back into
 * triangles, welded, and every flat patch re-meshed from its outline (planar_merge.c): the
 * triangles the cost counts are those. Then K R = union of g (S ∩ D), and g (S ∩ D) = g S ∩ g D is within K's
 * verification distance of S ∩ g D: K R covers S to that distance. The surface check of the
 * written files decides (tessera/surface_check.h); where it fails, the mesh is written whole.
 *
 * For a reflection subgroup D is a chamber between mirrors whatever p0; for rotations its walls
 * are the bisectors between p0 and its images, so p0 is chosen among a few seeds (generic
 * directions and points beside the mesh's own vertices) for the fewest triangles. The subgroup
 * is the one of least cost = region triangles + ref_cost x (|K| - 1) (subgroup_search.c).
 *
 * Work bound: plane tests are counted; past WORK_BUDGET for one mesh a candidate subgroup is no
 * longer costed (the best so far stands), so the work per mesh is bounded and the result is a
 * function of the mesh alone. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_edges.h"
#include "planar_merge.h"
#include "subgroup_search.h"
#include "tessera/distance.h"
#include "sym_group.h"
#include "tessera/instancing.h"
#include "tessera/symmetry_parts.h"
#include "util.h"
#include "vec3.h"

enum { N_SEEDS = 16, SEARCH_SEEDS = 4, MAX_ELEMENTS = 4096 }; /* seeds; elements of G used at most */
static const double WORK_BUDGET = 268435456.0; /* 2^28 plane tests per mesh */

typedef struct {
  const tsr_mesh_shape *S;
  const tsr_matrix_group *g;
  double eps;                 /* rounding: corners this close are one, a turn this small is none */
  double snap;                /* a corner this close to a wall is on it (tol / 4): not cut */
  double plane_eps;           /* a corner this close to a patch's plane is in it (tol / 4) */
  double seeds[N_SEEDS][3];
  size_t n_seeds;
  double (*normals)[3];       /* scratch: the walls of the cone (room for |G|) */
  double *poly, *next;        /* scratch polygons (room for 3 + |G| corners) */
  double *dist;               /* scratch: a polygon's corner distances to a wall */
  double work;                /* plane tests so far */
  double merged_whole;        /* the mesh's own triangles once its flat patches are re-meshed */
  /* the region's triangles (region_triangles appends them) */
  double *corners;            /* 9 per region triangle */
  uint32_t *source;           /* the triangle of S each one was cut from */
  size_t n_out, cap_out;
  int oom;
} region_ctx;


/* The walls of K's cone about p: unit normals of g p - p, nearest images first (their walls are
 * the ones a triangle outside D meets first). 0 walls when an element but the identity (nearly)
 * fixes p: p is no seed for K. */
static size_t cone_walls(region_ctx *c, const size_t *members, size_t k, const double p[3]) {
  size_t n = 0;
  double scale = sqrt(dot3(p, p));
  for (size_t i = 1; i < k; ++i) {
    const double *M = c->g->M[members[i]];
    double q[3], w[3];
    for (int r = 0; r < 3; ++r) q[r] = M[3 * r] * p[0] + M[3 * r + 1] * p[1] + M[3 * r + 2] * p[2];
    for (int r = 0; r < 3; ++r) w[r] = q[r] - p[r];
    double len = sqrt(dot3(w, w));
    if (!(len > 1e-6 * scale)) return 0;
    size_t j = n++;
    /* insertion by length (stored in the slot's magnitude until the end) */
    while (j > 0 && sqrt(dot3(c->normals[j - 1], c->normals[j - 1])) > len) {
      memcpy(c->normals[j], c->normals[j - 1], sizeof c->normals[j]);
      --j;
    }
    memcpy(c->normals[j], w, sizeof w);
  }
  for (size_t i = 0; i < n; ++i) {
    double len = sqrt(dot3(c->normals[i], c->normals[i]));
    for (int r = 0; r < 3; ++r) c->normals[i][r] /= len;
  }
  return n;
}

/* Triangle t of S clipped to the cone of walls[0..n): the number of corners left in c->poly
 * (0 when nothing of area is left). */
static size_t clip_triangle(region_ctx *c, size_t t, size_t n_walls) {
  const tsr_mesh_shape *S = c->S;
  size_t m = 3;
  for (int k = 0; k < 3; ++k) memcpy(c->poly + 3 * k, S->positions + 3 * (size_t)S->triangles[3 * t + k], 3 * sizeof(double));
  for (size_t w = 0; w < n_walls; ++w) {
    const double *nrm = c->normals[w];
    double *d = c->dist;
    double hi = -INFINITY, lo = INFINITY;
    for (size_t i = 0; i < m; ++i) {
      d[i] = dot3(nrm, c->poly + 3 * i);
      hi = fmax(hi, d[i]), lo = fmin(lo, d[i]);
    }
    c->work += 1;
    /* the snap decides whether the wall cuts the piece at all; a piece it cuts is cut exactly
     * (a corner counted inside while beyond the wall would fold the piece over the wall) */
    if (hi <= c->snap) continue;  /* inside this wall (or on it) */
    if (lo >= -c->snap) return 0; /* outside: in another element's cone */
    size_t out = 0;
    for (size_t i = 0; i < m; ++i) {
      size_t j = (i + 1) % m;
      int in_i = d[i] <= c->eps, in_j = d[j] <= c->eps;
      if (in_i) memcpy(c->next + 3 * out++, c->poly + 3 * i, 3 * sizeof(double));
      if (in_i != in_j) {
        double s = d[i] / (d[i] - d[j]);
        for (int r = 0; r < 3; ++r) c->next[3 * out + r] = c->poly[3 * i + r] + s * (c->poly[3 * j + r] - c->poly[3 * i + r]);
        ++out;
      }
    }
    double *swap = c->poly;
    c->poly = c->next, c->next = swap;
    m = out;
    if (m < 3) return 0;
  }
  return m;
}

/* Twice the area of triangle a b c. */
static double area2(const double *a, const double *b, const double *cc) {
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]};
  double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return sqrt(x * x + y * y + z * z);
}

/* The convex polygon c->poly[0..m) as a fan of triangles of area, appended to the region and
 * counted. Corners that lie on the line of their neighbours (the walls leave such) are
 * dropped first, so that a polygon of m corners gives m - 2 triangles. */
static size_t fan(region_ctx *c, size_t m, uint32_t source) {
  double min_area2 = c->eps * (c->eps + 2 * c->S->radius);
  /* a wall through a corner gives that corner twice (the crossing and the corner itself), and
   * walls along an edge leave corners on a line: drop them until every corner turns */
  size_t kept = m;
  memcpy(c->next, c->poly, 3 * m * sizeof(double));
  for (int changed = 1; changed && kept >= 3;) {
    changed = 0;
    for (size_t i = 0; i < kept && kept >= 3; ++i) {
      const double *prev = c->next + 3 * ((i + kept - 1) % kept), *cur = c->next + 3 * i, *nx = c->next + 3 * ((i + 1) % kept);
      if (area2(prev, cur, nx) > min_area2 && dist3(prev, cur) > c->eps) continue;
      memmove(c->next + 3 * i, c->next + 3 * (i + 1), 3 * (kept - i - 1) * sizeof(double));
      --kept, --i, changed = 1;
    }
  }
  if (kept < 3) return 0;
  size_t n = 0;
  for (size_t i = 1; i + 1 < kept; ++i) {
    const double *a = c->next, *b = c->next + 3 * i, *d = c->next + 3 * (i + 1);
    if (area2(a, b, d) <= min_area2) continue;
    ++n;
    if (c->n_out == c->cap_out) {
      size_t cap = c->cap_out;
      if (tsr_grow((void **)&c->corners, &cap, c->n_out + 1, 9 * sizeof(double)) ||
          tsr_grow((void **)&c->source, &c->cap_out, c->n_out + 1, sizeof(uint32_t))) {
        c->oom = 1;
        return n;
      }
    }
    double *o = c->corners + 9 * c->n_out;
    memcpy(o, a, 3 * sizeof(double)), memcpy(o + 3, b, 3 * sizeof(double)), memcpy(o + 6, d, 3 * sizeof(double));
    c->source[c->n_out++] = source;
  }
  return n;
}

/* The triangles of the region of K about seed p, appended to c->corners / c->source (SIZE_MAX
 * when p is no seed for K). */
static size_t region_triangles(region_ctx *c, const size_t *members, size_t k, const double p[3]) {
  size_t n_walls = cone_walls(c, members, k, p);
  if (!n_walls) return SIZE_MAX;
  size_t count = 0;
  for (size_t t = 0; t < c->S->n_triangles; ++t) {
    size_t m = clip_triangle(c, t, n_walls);
    if (m >= 3) count += fan(c, m, (uint32_t)t);
  }
  return count;
}

static int welded_region(const region_ctx *c, double **pos, size_t *nv, uint32_t **tri, uint32_t **src, size_t *n);
static void unit_normal(const tsr_mesh_shape *S, size_t t, double n[3]);

/* The triangles the region of K about seed p stores once its flat patches are re-meshed
 * (SIZE_MAX when p is no seed for K, or out of memory: c->oom). */
static size_t stored_triangles(region_ctx *c, const size_t *members, size_t k, const double p[3]) {
  c->n_out = 0;
  if (region_triangles(c, members, k, p) == SIZE_MAX || c->oom) return SIZE_MAX;
  double *pos;
  uint32_t *tri, *src;
  size_t nv, n;
  if (welded_region(c, &pos, &nv, &tri, &src, &n)) {
    c->oom = 1;
    return SIZE_MAX;
  }
  c->work += 16.0 * (double)c->n_out; /* the weld's sort and the patches, in plane tests */
  free(pos), free(tri), free(src);
  return n;
}

/* tsr_subgroup_search's costing: the fewest stored triangles over the seeds. */
static double region_cost(void *user, const size_t *members, size_t k, double bound) {
  region_ctx *c = user;
  if (c->work > WORK_BUDGET || c->oom) return INFINITY;
  /* K's copies of the region re-mesh the whole mesh, which then takes about merged_whole
   * triangles: a region under K holds about 1/|K| of them at least (a heuristic bound: the
   * re-meshing is not optimal, so it only orders the search) */
  if (c->merged_whole / (double)k >= bound) return INFINITY;
  double best = INFINITY;
  /* the search tries the first SEARCH_SEEDS seeds; the subgroup it picks gets them all */
  for (size_t s = 0; s < c->n_seeds && s < SEARCH_SEEDS; ++s) {
    size_t n = stored_triangles(c, members, k, c->seeds[s]);
    if (n != SIZE_MAX && (double)n < best) best = (double)n;
  }
  return best;
}

/* The seeds: generic directions at the mesh's radius, then points just beside vertices spread
 * over the mesh (a rotation's walls then pass between vertices, often along edges). */
static void make_seeds(region_ctx *c) {
  static const double generic[3][3] = {{0.5741, 0.3217, 0.7529}, {-0.2873, 0.8461, 0.4489}, {0.6623, -0.6151, 0.4279}};
  const tsr_mesh_shape *S = c->S;
  double r = S->radius > 0 ? S->radius : 1;
  c->n_seeds = 0;
  for (int i = 0; i < 3; ++i, ++c->n_seeds)
    for (int k = 0; k < 3; ++k) c->seeds[c->n_seeds][k] = r * generic[i][k];
  size_t nv = S->n_vertices, want = N_SEEDS - c->n_seeds;
  /* large meshes: fewer seeds (each costs a pass over the triangles) */
  if (S->n_triangles > 20000) want = 2;
  for (size_t i = 0; i < want && nv; ++i) {
    const double *v = S->positions + 3 * (i * nv / want);
    const double *gdir = generic[i % 3];
    double len = sqrt(dot3(v, v));
    if (!(len > 1e-6 * r)) continue;
    for (int k = 0; k < 3; ++k) c->seeds[c->n_seeds][k] = v[k] + 0.01 * r * gdir[k];
    ++c->n_seeds;
  }
}

/* Welds the region's corners (equal after rounding to a grid far finer than the tolerance: the
 * walls cut a shared edge at the same point from either side, up to rounding) into part_shape. */
typedef struct {
  double x, y, z;
  size_t corner;
} corner_key;
static int cmp_corner(const void *a, const void *b) {
  const corner_key *p = a, *q = b;
  if (p->x != q->x) return p->x < q->x ? -1 : 1;
  if (p->y != q->y) return p->y < q->y ? -1 : 1;
  if (p->z != q->z) return p->z < q->z ? -1 : 1;
  return p->corner < q->corner ? -1 : p->corner > q->corner;
}

static int uf_find(uint32_t *parent, uint32_t x) {
  while (parent[x] != x) parent[x] = parent[parent[x]], x = parent[x];
  return (int)x;
}


/* The region's corners welded (equal after rounding to a grid of 64e-9 of the mesh's size: the
 * walls cut a shared edge at the same point from either side, up to rounding): *pos (3 per
 * vertex, each at the first corner of its class, in corner order) and *tri (3 per triangle).
 * 0, or -1 when out of memory. */
static int weld(const region_ctx *c, double **pos, size_t *nv, uint32_t **tri) {
  size_t nc = 3 * c->n_out;
  double grid = 64e-9 * (1 + c->S->radius);
  corner_key *keys = tsr_alloc_array(nc + 1, sizeof *keys);
  uint32_t *vertex_of = tsr_alloc_array(nc + 1, sizeof(uint32_t)), *number = tsr_alloc_array(nc + 1, sizeof(uint32_t));
  *pos = tsr_alloc_array(3 * nc + 3, sizeof(double));
  *tri = tsr_alloc_array(nc + 1, sizeof(uint32_t));
  *nv = 0;
  if (!keys || !vertex_of || !number || !*pos || !*tri) {
    free(keys), free(vertex_of), free(number), free(*pos), free(*tri);
    *pos = NULL, *tri = NULL;
    return -1;
  }
  for (size_t i = 0; i < nc; ++i) {
    const double *q = c->corners + 3 * i;
    keys[i] = (corner_key){nearbyint(q[0] / grid), nearbyint(q[1] / grid), nearbyint(q[2] / grid), i};
  }
  qsort(keys, nc, sizeof *keys, cmp_corner);
  for (size_t i = 0; i < nc;) {
    size_t j = i;
    while (j < nc && keys[j].x == keys[i].x && keys[j].y == keys[i].y && keys[j].z == keys[i].z) ++j;
    for (size_t x = i; x < j; ++x) vertex_of[keys[x].corner] = (uint32_t)keys[i].corner; /* the class's first corner */
    i = j;
  }
  for (size_t i = 0; i < nc; ++i) number[i] = UINT32_MAX;
  for (size_t i = 0; i < nc; ++i) {
    uint32_t rep = vertex_of[i];
    if (number[rep] == UINT32_MAX) {
      number[rep] = (uint32_t)*nv;
      memcpy(*pos + 3 * *nv, c->corners + 3 * (size_t)rep, 3 * sizeof(double));
      ++*nv;
    }
    (*tri)[i] = number[rep];
  }
  free(keys), free(vertex_of), free(number);
  return 0;
}

/* The current region (c->corners, c->source) welded and its flat patches re-meshed
 * (tsr_planar_merge): *pos / *nv / *tri / *src / *n. 0, or -1 when out of memory. */
static int welded_region(const region_ctx *c, double **pos, size_t *nv, uint32_t **tri, uint32_t **src, size_t *n) {
  uint32_t *t0 = NULL;
  *tri = NULL, *src = NULL, *n = 0;
  if (weld(c, pos, nv, &t0)) return -1;
  *tri = tsr_alloc_array(3 * c->n_out + 3, sizeof(uint32_t));
  *src = tsr_alloc_array(c->n_out + 1, sizeof(uint32_t));
  size_t m = *tri && *src ? tsr_planar_merge(*pos, *nv, t0, c->source, c->n_out, c->plane_eps, c->plane_eps, *tri, *src) : SIZE_MAX;
  free(t0);
  if (m == SIZE_MAX) {
    free(*pos), free(*tri), free(*src);
    *pos = NULL, *tri = NULL, *src = NULL;
    return -1;
  }
  *n = m;
  return 0;
}

static int build_part_shape(region_ctx *c, tsr_mesh_part *p) {
  tsr_mesh_shape *P = &p->part_shape;
  memset(P, 0, sizeof *P);
  memcpy(P->centroid, c->S->centroid, sizeof P->centroid);
  double *pos = NULL;
  uint32_t *tri = NULL, *src = NULL;
  size_t nv = 0, n = 0;
  if (welded_region(c, &pos, &nv, &tri, &src, &n)) return -1;
  /* only the vertices the triangles use, in order of first use */
  uint32_t *number = tsr_alloc_array(nv + 1, sizeof(uint32_t));
  P->positions = tsr_alloc_array(3 * nv + 3, sizeof(double));
  P->triangles = tsr_alloc_array(3 * n + 3, sizeof(uint32_t));
  P->soup_triangle = tsr_alloc_array(n + 1, sizeof(uint32_t));
  p->part = tsr_alloc_array(n + 1, sizeof(uint32_t));
  tsr_edge *edges = tsr_alloc_array(3 * n + 1, sizeof *edges);
  uint32_t *parent = tsr_alloc_array(n + 1, sizeof(uint32_t));
  if (!number || !P->positions || !P->triangles || !P->soup_triangle || !p->part || !edges || !parent) {
    free(pos), free(tri), free(src), free(number), free(edges), free(parent);
    return -1;
  }
  for (size_t v = 0; v < nv; ++v) number[v] = UINT32_MAX;
  for (size_t i = 0; i < 3 * n; ++i) {
    uint32_t v = tri[i];
    if (number[v] == UINT32_MAX) {
      number[v] = (uint32_t)P->n_vertices;
      memcpy(P->positions + 3 * P->n_vertices, pos + 3 * (size_t)v, 3 * sizeof(double));
      double rr = sqrt(dot3(pos + 3 * (size_t)v, pos + 3 * (size_t)v));
      if (rr > P->radius) P->radius = rr;
      P->n_vertices++;
    }
    P->triangles[i] = number[v];
  }
  P->n_triangles = n;
  p->n_part = n;
  for (size_t t = 0; t < n; ++t) {
    p->part[t] = src[t];
    P->soup_triangle[t] = c->S->soup_triangle ? c->S->soup_triangle[src[t]] : src[t];
  }
  free(pos), free(tri), free(src), free(number);
  /* the edge-connected pieces: triangles sharing an edge of two welded vertices */
  size_t ne = tsr_sorted_edges(P->triangles, n, edges);
  for (size_t t = 0; t < n; ++t) parent[t] = (uint32_t)t;
  for (size_t i = 1; i < ne; ++i)
    if (edges[i].a == edges[i - 1].a && edges[i].b == edges[i - 1].b) {
      int x = uf_find(parent, edges[i].t), y = uf_find(parent, edges[i - 1].t);
      if (x != y) parent[x < y ? y : x] = (uint32_t)(x < y ? x : y);
    }
  p->n_pieces = 0;
  for (size_t t = 0; t < n; ++t) p->n_pieces += uf_find(parent, (uint32_t)t) == (int)t;
  free(edges), free(parent);
  return 0;
}

/* ---- orientation: an element may rebuild the surface only if it keeps its fronts ----------
 * The surface check measures unsigned distances, so an element that maps the surface onto
 * itself but a front onto a back (a mesh whose halves are wound against each other) would pass
 * it and draw faces the wrong way round. An element is kept when it carries the normal of each
 * of up to ORIENTATION_SAMPLES triangles (spread over the mesh) onto the side of the triangle
 * nearest the image of its centroid: g n · n' > -1/2 (an opposite front gives about -1, a crease
 * beside the nearest point rarely below 0). Under the glTF winding rule a mirror drawn with its
 * corners as stored shows the front g n, as a rotation does. */
enum { ORIENTATION_SAMPLES = 256, GRID_MAX_CELLS = 64 };

typedef struct {
  double lo[3], h;
  int n[3];
  size_t *first;   /* cells + 1 offsets */
  uint32_t *items; /* triangles by cell */
} triangle_grid;

static void unit_normal(const tsr_mesh_shape *S, size_t t, double n[3]) {
  const double *a = S->positions + 3 * (size_t)S->triangles[3 * t], *b = S->positions + 3 * (size_t)S->triangles[3 * t + 1],
               *c = S->positions + 3 * (size_t)S->triangles[3 * t + 2];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  double len = sqrt(dot3(n, n));
  for (int r = 0; r < 3; ++r) n[r] = len > 0 ? n[r] / len : 0;
}

static void cell_range(const triangle_grid *g, const double lo[3], const double hi[3], int a[3], int b[3]) {
  for (int d = 0; d < 3; ++d) {
    a[d] = (int)floor((lo[d] - g->lo[d]) / g->h), b[d] = (int)floor((hi[d] - g->lo[d]) / g->h);
    if (a[d] < 0) a[d] = 0;
    if (b[d] > g->n[d] - 1) b[d] = g->n[d] - 1;
  }
}

static int grid_build(const tsr_mesh_shape *S, triangle_grid *g) {
  memset(g, 0, sizeof *g);
  double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int d = 0; d < 3; ++d) g->lo[d] = INFINITY;
  for (size_t v = 0; v < S->n_vertices; ++v)
    for (int d = 0; d < 3; ++d) g->lo[d] = fmin(g->lo[d], S->positions[3 * v + d]), hi[d] = fmax(hi[d], S->positions[3 * v + d]);
  double ext = fmax(hi[0] - g->lo[0], fmax(hi[1] - g->lo[1], hi[2] - g->lo[2]));
  double cells = fmin(GRID_MAX_CELLS, fmax(1, ceil(cbrt((double)S->n_triangles))));
  g->h = ext > 0 ? ext / cells : 1;
  size_t total = 1;
  for (int d = 0; d < 3; ++d) g->n[d] = 1 + (int)((hi[d] - g->lo[d]) / g->h), total *= (size_t)g->n[d];
  g->first = tsr_calloc_array(total + 2, sizeof(size_t));
  if (!g->first) return -1;
  for (int pass = 0; pass < 2; ++pass) {
    size_t *fill = NULL;
    if (pass) {
      for (size_t c = 0; c < total; ++c) g->first[c + 1] += g->first[c];
      g->items = tsr_alloc_array(g->first[total] + 1, sizeof(uint32_t));
      fill = tsr_alloc_array(total + 1, sizeof(size_t));
      if (!g->items || !fill) {
        free(fill);
        return -1;
      }
      memcpy(fill, g->first, total * sizeof(size_t));
    }
    for (size_t t = 0; t < S->n_triangles; ++t) {
      double lo[3] = {INFINITY, INFINITY, INFINITY}, up[3] = {-INFINITY, -INFINITY, -INFINITY};
      for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 3; ++d) {
          double x = S->positions[3 * (size_t)S->triangles[3 * t + (size_t)k] + (size_t)d];
          lo[d] = fmin(lo[d], x), up[d] = fmax(up[d], x);
        }
      int a[3], b[3];
      cell_range(g, lo, up, a, b);
      for (int x = a[0]; x <= b[0]; ++x)
        for (int y = a[1]; y <= b[1]; ++y)
          for (int z = a[2]; z <= b[2]; ++z) {
            size_t c = ((size_t)z * (size_t)g->n[1] + (size_t)y) * (size_t)g->n[0] + (size_t)x;
            if (pass) g->items[fill[c]++] = (uint32_t)t;
            else g->first[c + 1]++;
          }
    }
    free(fill);
  }
  return 0;
}

/* The triangle of S nearest q among those whose boxes meet the cells within `reach` of q
 * (SIZE_MAX: none). A point on the surface lies in the boxes of the triangles under it, so a
 * small reach finds them; a wider one is the fallback. */
static size_t grid_nearest_within(const tsr_mesh_shape *S, const triangle_grid *g, const double q[3], double reach) {
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) lo[d] = q[d] - reach, hi[d] = q[d] + reach;
  int a[3], b[3];
  cell_range(g, lo, hi, a, b);
  size_t best = SIZE_MAX;
  double best_d = INFINITY;
  for (int x = a[0]; x <= b[0]; ++x)
    for (int y = a[1]; y <= b[1]; ++y)
      for (int z = a[2]; z <= b[2]; ++z) {
        size_t c = ((size_t)z * (size_t)g->n[1] + (size_t)y) * (size_t)g->n[0] + (size_t)x;
        for (size_t i = g->first[c]; i < g->first[c + 1]; ++i) {
          size_t t = g->items[i];
          const uint32_t *tri = S->triangles + 3 * t;
          double d = tsr_point_triangle_distance(q, S->positions + 3 * (size_t)tri[0], S->positions + 3 * (size_t)tri[1],
                                                 S->positions + 3 * (size_t)tri[2], NULL);
          if (d < best_d || (d == best_d && t < best)) best_d = d, best = t;
        }
      }
  return best;
}
static size_t grid_nearest(const tsr_mesh_shape *S, const triangle_grid *g, const double q[3]) {
  size_t t = grid_nearest_within(S, g, q, 1e-3 * g->h);
  return t != SIZE_MAX ? t : grid_nearest_within(S, g, q, g->h);
}

static int keeps_fronts(const tsr_mesh_shape *S, const triangle_grid *g, const double M[9]) {
  size_t n = S->n_triangles, samples = n < ORIENTATION_SAMPLES ? n : ORIENTATION_SAMPLES;
  for (size_t i = 0; i < samples; ++i) {
    size_t t = i * n / samples;
    double nrm[3], c[3] = {0, 0, 0}, q[3], gn[3], other[3];
    unit_normal(S, t, nrm);
    if (dot3(nrm, nrm) == 0) continue;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) c[d] += S->positions[3 * (size_t)S->triangles[3 * t + (size_t)k] + (size_t)d] / 3;
    for (int r = 0; r < 3; ++r) {
      q[r] = M[3 * r] * c[0] + M[3 * r + 1] * c[1] + M[3 * r + 2] * c[2];
      gn[r] = M[3 * r] * nrm[0] + M[3 * r + 1] * nrm[1] + M[3 * r + 2] * nrm[2];
    }
    size_t u = grid_nearest(S, g, q);
    if (u == SIZE_MAX) continue; /* nothing near: the surface check will judge the element */
    unit_normal(S, u, other);
    if (dot3(gn, other) < -0.5) return 0;
  }
  return 1;
}

static int is_continuous_family(tsr_sym_kind k) { return k > TSR_SYM_ROTOREFLECTION; }

tsr_status tsr_mesh_region_compute(const tsr_mesh_shape *S, const tsr_sym_element *elements, size_t n, double tol,
                                   double ref_cost, int proper_only, tsr_mesh_part *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  out->n_elements = 1, out->n_triangles = S->n_triangles, out->n_self_maps = 1;
  strcpy(out->group, "C1");
  if (S->n_triangles < 2 || !elements || !n || !(ref_cost > 0)) return TSR_OK;
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double (*M)[9] = tsr_alloc_array(n + 1, sizeof *M);
  if (!M) return tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
  /* G: the finite elements that keep the fronts, the identity first, each once */
  size_t ng = 1;
  memcpy(M[0], I, sizeof I);
  triangle_grid grid;
  if (grid_build(S, &grid)) {
    free(M), free(grid.first), free(grid.items);
    return tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
  }
  for (size_t i = 0; i < n && ng < MAX_ELEMENTS; ++i) {
    const tsr_sym_element *e = &elements[i];
    if (is_continuous_family(e->kind) || tsr_sym_equal(e->matrix, I, 1e-9)) continue;
    if (proper_only && tsr_sym_det(e->matrix) < 0) continue;
    if (tol > 0 && e->distance > tol) continue; /* its error would not fit beside the instances' */
    int repeat = 0;
    for (size_t c = 0; c < ng && !repeat; ++c) repeat = tsr_sym_equal(e->matrix, M[c], 1e-9);
    if (!repeat && keeps_fronts(S, &grid, e->matrix)) memcpy(M[ng++], e->matrix, sizeof I);
  }
  free(grid.first), free(grid.items);
  out->n_self_maps = ng;
  tsr_status st = TSR_OK;
  tsr_matrix_group g;
  memset(&g, 0, sizeof g);
  /* a corner within a quarter of the tolerance of a wall is on it (the triangle is not cut
   * there): a file of few digits puts the vertices on a mirror plane a rounding off it, and
   * cutting would leave slivers of the next face; the copies then meet a rounding apart. A flat
   * patch's corners may lie a quarter of the tolerance off its plane, and a corner of its
   * outline as far off the line of its neighbours is dropped (the rounding of a straight edge);
   * the surface the region draws is measured afterwards (tsr_mesh_part_surface_distance) */
  double eps = 1e-9 * (1 + S->radius), quarter = fmax(eps, tol > 0 ? 0.25 * tol : 0);
  region_ctx c = {.S = S, .g = &g, .eps = eps, .snap = quarter, .plane_eps = quarter};
  size_t *best = tsr_alloc_array(ng + 1, sizeof(size_t));
  c.normals = tsr_alloc_array(ng + 1, sizeof *c.normals);
  c.poly = tsr_alloc_array(3 * (ng + 3), sizeof(double));
  c.next = tsr_alloc_array(3 * (ng + 3), sizeof(double));
  c.dist = tsr_alloc_array(ng + 3, sizeof(double));
  if (ng < 2) goto done;
  if (!best || !c.normals || !c.poly || !c.next || !c.dist || tsr_matrix_group_init(&g, (const double (*)[9])M, ng, NULL, NULL)) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
    goto done;
  }
  make_seeds(&c);
  { /* the mesh's own flat patches re-meshed: the bound of region_cost */
    uint32_t *t2 = tsr_alloc_array(3 * S->n_triangles + 3, sizeof(uint32_t)), *s2 = tsr_alloc_array(S->n_triangles + 1, sizeof(uint32_t));
    uint32_t *tags = tsr_alloc_array(S->n_triangles + 1, sizeof(uint32_t));
    size_t m = SIZE_MAX;
    if (t2 && s2 && tags) {
      for (size_t t = 0; t < S->n_triangles; ++t) tags[t] = (uint32_t)t;
      m = tsr_planar_merge(S->positions, S->n_vertices, S->triangles, tags, S->n_triangles, c.plane_eps, c.plane_eps, t2, s2);
    }
    free(t2), free(s2), free(tags);
    if (m == SIZE_MAX) {
      st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
      goto done;
    }
    c.merged_whole = (double)m;
  }
  size_t best_k = 1;
  if (tsr_subgroup_search(&g, ref_cost, (double)S->n_triangles, 1, region_cost, &c, best, &best_k, NULL)) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
    goto done;
  }
  if (c.oom) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
    goto done;
  }
  if (best_k < 2) goto done;
  /* the region of the best subgroup about its best seed (the first of the fewest triangles) */
  size_t best_seed = SIZE_MAX, best_n = SIZE_MAX;
  for (size_t s = 0; s < c.n_seeds; ++s) {
    size_t m = stored_triangles(&c, best, best_k, c.seeds[s]);
    if (m < best_n) best_n = m, best_seed = s;
  }
  if (best_seed == SIZE_MAX || !best_n) goto done;
  c.n_out = 0;
  (void)region_triangles(&c, best, best_k, c.seeds[best_seed]);
  if (c.oom) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
    goto done;
  }
  tsr_mesh_part p;
  memset(&p, 0, sizeof p);
  p.remeshed = 1;
  p.n_elements = best_k, p.n_self_maps = ng, p.n_triangles = S->n_triangles, p.n_part = c.n_out;
  p.elements = tsr_alloc_array(best_k, sizeof *p.elements);
  tsr_sym_element *named = tsr_alloc_array(best_k, sizeof *named);
  if (!p.elements || !named || build_part_shape(&c, &p)) {
    free(named);
    tsr_mesh_part_free(&p);
    st = tsr_error_set(err, TSR_ERR_MEMORY, "symmetry regions: out of memory");
    goto done;
  }
  /* every stored triangle faces the way of the mesh triangle it lies in (the distance the
   * caller measures is unsigned); a region that fails it is not used */
  for (size_t t = 0; t < p.n_part; ++t) {
    double nr[3], ns[3];
    unit_normal(&p.part_shape, t, nr);
    unit_normal(S, p.part[t], ns);
    if (dot3(nr, nr) > 0 && dot3(ns, ns) > 0 && dot3(nr, ns) < 0.5) {
      free(named);
      tsr_mesh_part_free(&p);
      goto done;
    }
  }
  for (size_t e = 0; e < best_k; ++e) {
    memcpy(p.elements[e], M[best[e]], sizeof I);
    tsr_sym_classify(M[best[e]], &named[e]);
  }
  tsr_symmetry_name(named, best_k, p.group, NULL);
  free(named);
  memcpy(p.fixed_shape.centroid, S->centroid, sizeof p.fixed_shape.centroid);
  tsr_mesh_part_free(out);
  *out = p;
done:
  tsr_matrix_group_free(&g);
  free(M), free(best), free(c.normals), free(c.poly), free(c.next), free(c.dist), free(c.corners), free(c.source);
  return st;
}

/* ---- which element draws each triangle of the mesh (report.html's colouring) ------------- */

tsr_status tsr_mesh_part_element_of(const tsr_mesh_shape *S, const tsr_mesh_part *p, uint16_t *element_of, tsr_error *err) {
  size_t n = S->n_triangles;
  if (p->n_elements < 2) {
    memset(element_of, 0, n * sizeof *element_of);
    return TSR_OK;
  }
  if (!p->remeshed) { /* the tables say it */
    for (size_t j = 0; j < n; ++j)
      element_of[j] = p->row[p->source[j]] >= p->n_part ? UINT16_MAX : (uint16_t)(p->element[j] < UINT16_MAX ? p->element[j] : UINT16_MAX - 1);
    return TSR_OK;
  }
  /* a region: the element that brings the triangle's centroid nearest to the region's surface */
  triangle_grid grid;
  if (grid_build(&p->part_shape, &grid)) {
    free(grid.first), free(grid.items);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the colouring of a symmetry region");
  }
  const tsr_mesh_shape *P = &p->part_shape;
  for (size_t j = 0; j < n; ++j) {
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) c[d] += S->positions[3 * (size_t)S->triangles[3 * j + (size_t)k] + (size_t)d] / 3;
    double best = INFINITY;
    size_t best_e = 0;
    for (size_t e = 0; e < p->n_elements; ++e) {
      const double *M = p->elements[e];
      double q[3]; /* K_e^T c: the point the element brings onto c */
      for (int r = 0; r < 3; ++r) q[r] = M[r] * c[0] + M[3 + r] * c[1] + M[6 + r] * c[2];
      size_t t = grid_nearest(P, &grid, q);
      if (t == SIZE_MAX) continue;
      const uint32_t *tri = P->triangles + 3 * t;
      double d = tsr_point_triangle_distance(q, P->positions + 3 * (size_t)tri[0], P->positions + 3 * (size_t)tri[1],
                                             P->positions + 3 * (size_t)tri[2], NULL);
      if (d < best) best = d, best_e = e;
    }
    element_of[j] = (uint16_t)(best_e < UINT16_MAX - 1 ? best_e : UINT16_MAX - 1);
  }
  free(grid.first), free(grid.items);
  return TSR_OK;
}

/* ---- how far the rebuilt surface is from the mesh ------------------------------------------ */

/* The vertices and triangle centroids of a mesh, 3 doubles each (NULL when out of memory). */
static double *sample_points(const tsr_mesh_shape *M, size_t *n) {
  *n = M->n_vertices + M->n_triangles;
  double *q = tsr_alloc_array(3 * *n + 3, sizeof(double));
  if (!q) return NULL;
  memcpy(q, M->positions, 3 * M->n_vertices * sizeof(double));
  for (size_t t = 0; t < M->n_triangles; ++t) {
    double *c = q + 3 * (M->n_vertices + t);
    c[0] = c[1] = c[2] = 0;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) c[d] += M->positions[3 * (size_t)M->triangles[3 * t + (size_t)k] + (size_t)d] / 3;
  }
  return q;
}

tsr_status tsr_mesh_part_surface_distance(const tsr_mesh_shape *S, const tsr_mesh_part *p, double *distance, tsr_error *err) {
  static const double identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  *distance = INFINITY;
  tsr_mesh_shape D;
  tsr_bvh bs, bd;
  memset(&bs, 0, sizeof bs), memset(&bd, 0, sizeof bd);
  tsr_status st = tsr_mesh_part_drawn_shape(p, NULL, NULL, NULL, &D, err);
  if (st) return st;
  size_t ns = 0, nd = 0;
  double *qs = sample_points(S, &ns), *qd = sample_points(&D, &nd), a = 0, b = 0;
  if (!qs || !qd) st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory measuring a symmetry region");
  if (!st) st = tsr_bvh_build(S->positions, S->n_vertices, S->triangles, S->n_triangles, NULL, 0, NULL, NULL, &bs, err);
  if (!st) st = tsr_bvh_build(D.positions, D.n_vertices, D.triangles, D.n_triangles, NULL, 0, NULL, NULL, &bd, err);
  if (!st) st = tsr_max_distance(NULL, &bs, qd, nd, identity, 1, &a, err); /* drawn -> mesh */
  if (!st) st = tsr_max_distance(NULL, &bd, qs, ns, identity, 1, &b, err); /* mesh -> drawn */
  if (!st) *distance = fmax(a, b);
  tsr_bvh_free(&bs), tsr_bvh_free(&bd);
  tsr_mesh_shape_free(&D);
  free(qs), free(qd);
  return st;
}
