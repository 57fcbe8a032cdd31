/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Bounding-volume hierarchy over a set of triangles for exact point-to-surface distances
 * (the verification distance of thesis §4.4.3, eq. 4.8; see tessera/distance.h).
 *
 * Method: top-down build with the binned surface-area heuristic (I. Wald, "On fast
 * Construction of SAH-based Bounding Volume Hierarchies", IEEE RT 2007: centroid bins along
 * each axis, cost C_node + sum_child A(child)/A(node) x C_tri x n(child)), leaves of at most
 * max_leaf triangles. Object-median splits (sorted by centroid along the widest centroid axis,
 * ties broken by position in the input list) replace the SAH when it finds no split (all
 * centroids equal in every axis, or zero-area bounds) and whenever a branch gets close to
 * TSR_BVH_MAX_DEPTH: a median split halves the count, so a node with n triangles needs
 * ceil(log2(ceil(n / max_leaf))) more levels, and the builder switches to medians as soon as
 * that number would no longer fit in the levels left. That is what guarantees the depth bound
 * the kernel's fixed traversal stack relies on; it is checked again at the end.
 *
 * Layout: children of a node are allocated as a pair (c, c+1), so a node stores only its first
 * child; leaves store a range of the leaf-order triangle array, whose corners are copied
 * contiguously (9 doubles per triangle) so a leaf is read as one block. Deterministic: a
 * single thread, no randomness, total orders everywhere. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/distance.h"
#include "util.h"

typedef struct {
  double key;
  uint32_t index;
} sort_key;

typedef struct {
  const double *lo, *hi, *cen; /* per included triangle: box and centroid (3 each) */
  uint32_t *perm;              /* current order of the included triangles */
  double *bounds;              /* 6 per node */
  uint32_t *info;              /* 2 per node */
  size_t n_nodes, cap_nodes;
  int max_leaf, bins, depth;
  sort_key *scratch; /* median splits */
} build_ctx;

static double half_area(const double lo[3], const double hi[3]) {
  double dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  return dx * dy + dy * dz + dz * dx;
}

static void box_empty(double lo[3], double hi[3]) {
  for (int d = 0; d < 3; ++d) lo[d] = INFINITY, hi[d] = -INFINITY;
}
static void box_grow(double lo[3], double hi[3], const double *blo, const double *bhi) {
  for (int d = 0; d < 3; ++d) {
    if (blo[d] < lo[d]) lo[d] = blo[d];
    if (bhi[d] > hi[d]) hi[d] = bhi[d];
  }
}

/* Levels a median-split subtree of n triangles needs below its root. */
static int levels_needed(size_t n, size_t leaf) {
  size_t m = (n + leaf - 1) / leaf; /* leaves at least */
  int k = 0;
  while (((size_t)1 << k) < m) ++k;
  return k;
}

static int cmp_key(const void *pa, const void *pb) {
  const sort_key *a = pa, *b = pb;
  if (a->key < b->key) return -1;
  if (a->key > b->key) return 1;
  return (a->index > b->index) - (a->index < b->index);
}

/* Object median along the widest axis of the centroid bounds; returns the split position. */
static size_t median_split(build_ctx *c, size_t begin, size_t end, const double clo[3], const double chi[3]) {
  int axis = 0;
  for (int d = 1; d < 3; ++d)
    if (chi[d] - clo[d] > chi[axis] - clo[axis]) axis = d;
  size_t n = end - begin;
  for (size_t i = 0; i < n; ++i) {
    uint32_t t = c->perm[begin + i];
    c->scratch[i].key = c->cen[3 * (size_t)t + axis];
    c->scratch[i].index = t;
  }
  qsort(c->scratch, n, sizeof *c->scratch, cmp_key);
  for (size_t i = 0; i < n; ++i) c->perm[begin + i] = c->scratch[i].index;
  return begin + n / 2;
}

static int bin_of(double x, double cmin, double scale, int bins) {
  int b = (int)((x - cmin) * scale);
  if (b < 0) b = 0;
  if (b >= bins) b = bins - 1;
  return b;
}

/* Best binned-SAH split of [begin, end): fills *axis, *split_bin (left = bins <= split_bin)
 * and returns its cost relative to the node (C_node + sum A_child/A_node n_child), or
 * INFINITY when no axis can be split. */
static double sah_split(build_ctx *c, size_t begin, size_t end, const double nlo[3], const double nhi[3],
                        const double clo[3], const double chi[3], int *axis, int *split_bin) {
  enum { MAXB = 64 };
  const int B = c->bins;
  double area = half_area(nlo, nhi);
  if (!(area > 0)) return INFINITY;
  double best = INFINITY;
  for (int d = 0; d < 3; ++d) {
    double ext = chi[d] - clo[d];
    if (!(ext > 0)) continue;
    double scale = (double)B / ext;
    size_t count[MAXB] = {0};
    double blo[MAXB][3], bhi[MAXB][3];
    for (int b = 0; b < B; ++b) box_empty(blo[b], bhi[b]);
    for (size_t i = begin; i < end; ++i) {
      uint32_t t = c->perm[i];
      int b = bin_of(c->cen[3 * (size_t)t + d], clo[d], scale, B);
      count[b]++;
      box_grow(blo[b], bhi[b], c->lo + 3 * (size_t)t, c->hi + 3 * (size_t)t);
    }
    double right_area[MAXB];
    size_t right_count[MAXB];
    double rlo[3], rhi[3];
    box_empty(rlo, rhi);
    size_t rc = 0;
    for (int b = B - 1; b > 0; --b) {
      box_grow(rlo, rhi, blo[b], bhi[b]);
      rc += count[b];
      right_area[b] = rc ? half_area(rlo, rhi) : 0.0;
      right_count[b] = rc;
    }
    double llo[3], lhi[3];
    box_empty(llo, lhi);
    size_t lc = 0;
    for (int b = 0; b < B - 1; ++b) {
      box_grow(llo, lhi, blo[b], bhi[b]);
      lc += count[b];
      size_t r = right_count[b + 1];
      if (lc == 0 || r == 0) continue;
      double cost = 1.0 + (half_area(llo, lhi) * (double)lc + right_area[b + 1] * (double)r) / area;
      if (cost < best) best = cost, *axis = d, *split_bin = b;
    }
  }
  return best;
}

static size_t partition_bins(build_ctx *c, size_t begin, size_t end, int axis, int split_bin, const double clo[3],
                             const double chi[3]) {
  double scale = (double)c->bins / (chi[axis] - clo[axis]);
  size_t i = begin, j = end;
  while (i < j) {
    uint32_t t = c->perm[i];
    if (bin_of(c->cen[3 * (size_t)t + axis], clo[axis], scale, c->bins) <= split_bin) {
      ++i;
    } else {
      --j;
      c->perm[i] = c->perm[j];
      c->perm[j] = t;
    }
  }
  return i;
}

/* Builds node `node` (depth = nodes on the path from the root, root = 1) over [begin, end). */
static void build_node(build_ctx *c, size_t node, size_t begin, size_t end, int depth) {
  double nlo[3], nhi[3], clo[3], chi[3];
  box_empty(nlo, nhi);
  box_empty(clo, chi);
  for (size_t i = begin; i < end; ++i) {
    uint32_t t = c->perm[i];
    box_grow(nlo, nhi, c->lo + 3 * (size_t)t, c->hi + 3 * (size_t)t);
    box_grow(clo, chi, c->cen + 3 * (size_t)t, c->cen + 3 * (size_t)t);
  }
  for (int d = 0; d < 3; ++d) c->bounds[6 * node + d] = nlo[d], c->bounds[6 * node + 3 + d] = nhi[d];
  if (depth > c->depth) c->depth = depth;
  size_t n = end - begin, leaf = (size_t)c->max_leaf;
  int remaining = TSR_BVH_MAX_DEPTH - depth; /* levels still allowed below this node */
  int forced = n <= 1 || levels_needed(n, leaf) + 1 >= remaining;
  size_t mid = begin;
  if (!forced) {
    int axis = 0, split_bin = 0;
    double cost = sah_split(c, begin, end, nlo, nhi, clo, chi, &axis, &split_bin);
    if (n <= leaf && !(cost < (double)n)) {
      mid = begin; /* leaf: cheaper than any split */
    } else if (cost < INFINITY) {
      mid = partition_bins(c, begin, end, axis, split_bin, clo, chi);
    } else if (n > leaf) {
      mid = median_split(c, begin, end, clo, chi);
    }
  } else if (n > leaf) {
    mid = median_split(c, begin, end, clo, chi);
  }
  if (mid == begin || mid == end) { /* leaf */
    c->info[2 * node] = (uint32_t)begin;
    c->info[2 * node + 1] = (uint32_t)n;
    return;
  }
  size_t child = c->n_nodes;
  c->n_nodes += 2; /* a binary tree with at most n leaves: never more than 2n-1 nodes */
  c->info[2 * node] = (uint32_t)child;
  c->info[2 * node + 1] = 0;
  build_node(c, child, begin, mid, depth + 1);
  build_node(c, child + 1, mid, end, depth + 1);
}

void tsr_bvh_free(tsr_bvh *b) {
  if (!b) return;
  free(b->bounds), free(b->info), free(b->corners), free(b->triangle_ids), free(b->points), free(b->point_vertex);
  free(b->grid_slots), free(b->grid_tris);
  memset(b, 0, sizeof *b);
}

/* Ascending order of n 32-bit values: LSD radix sort, four passes of 8 bits (a comparison sort
 * of the 3n corner ids was a tenth of a tile's BVH build). 0, or -1 without memory. */
static int sort_u32(uint32_t *v, size_t n) {
  uint32_t *tmp = tsr_alloc_array(n + 1, sizeof *tmp);
  if (!tmp) return -1;
  uint32_t *src = v, *dst = tmp;
  for (int shift = 0; shift < 32; shift += 8) {
    size_t count[257] = {0};
    for (size_t i = 0; i < n; ++i) count[((src[i] >> shift) & 0xff) + 1]++;
    for (int d = 1; d <= 256; ++d) count[d] += count[d - 1];
    for (size_t i = 0; i < n; ++i) dst[count[(src[i] >> shift) & 0xff]++] = src[i];
    uint32_t *t = src;
    src = dst, dst = t;
  }
  free(tmp); /* an even number of passes: the result is back in v */
  return 0;
}

/* ---- the probe grid (see tsr_bvh in tessera/distance.h) ------------------------------------ */
enum { GRID_MIN_TRIANGLES = 256, GRID_MAX_BOX_CELLS = 1 << 16, GRID_ENTRIES_PER_TRIANGLE = 64 };
#define GRID_AXIS_CELLS 2097152.0 /* 2^21 */
/* Cell size over the square root of the mean triangle area. Larger cells list more triangles
 * each, smaller ones list every triangle in more cells; 3 builds the grid of a 230 000-triangle
 * blob in about 0.1 s (1 took 0.4 s) and answers the probes of a re-meshed cube as fast. */
#define GRID_CELL_SCALE 3.0

/* Cell range of triangle i's bounding box along each axis and its number of cells; 0 when the
 * box has more than GRID_MAX_BOX_CELLS cells (such a triangle is left to the traversal). */
static size_t grid_span(const tsr_bvh *b, size_t i, int64_t lo[3], int64_t hi[3]) {
  const double *t = b->corners + 9 * i;
  size_t cells = 1;
  for (int d = 0; d < 3; ++d) {
    double mn = fmin(t[d], fmin(t[3 + d], t[6 + d])), mx = fmax(t[d], fmax(t[3 + d], t[6 + d]));
    double a = floor((mn - b->grid_lo[d]) / b->grid_cell), z = floor((mx - b->grid_lo[d]) / b->grid_cell);
    if (!(a >= 0) || !(z < GRID_AXIS_CELLS) || z - a >= GRID_MAX_BOX_CELLS) return 0;
    lo[d] = (int64_t)a, hi[d] = (int64_t)z;
    cells *= (size_t)(hi[d] - lo[d] + 1);
    if (cells > GRID_MAX_BOX_CELLS) return 0;
  }
  return cells;
}

/* Whether triangle i may meet cell (x, y, z): the cell's centre within the radius of the cell's
 * circumscribed sphere (a slightly generous test: a listed cell that the triangle misses only
 * costs one triangle test; a long sliver across a face is listed in the cells along it, not in
 * every cell of its box). Every point of the triangle is in a cell that lists it. */
static int grid_cell_meets(const tsr_bvh *b, size_t i, int64_t x, int64_t y, int64_t z) {
  const double *t = b->corners + 9 * i;
  double h = b->grid_cell, c[3] = {b->grid_lo[0] + ((double)x + 0.5) * h, b->grid_lo[1] + ((double)y + 0.5) * h,
                                   b->grid_lo[2] + ((double)z + 0.5) * h};
  return tsr_point_triangle_distance(c, t, t + 3, t + 6, NULL) <= 0.8660254037844387 * h * (1 + 1e-9);
}

/* The slot of `key` in a table of 2*cap words (key, then count << 32 | first), or the empty
 * slot where it belongs. */
static size_t grid_slot(const uint64_t *slots, size_t cap, uint64_t key) {
  size_t s = (size_t)tsr_grid_hash(key) & (cap - 1);
  while (slots[2 * s] != UINT64_MAX && slots[2 * s] != key) s = (s + 1) & (cap - 1);
  return s;
}

typedef struct {
  uint64_t order; /* the cell in a compact row-major numbering, for sorting */
  uint64_t key;   /* the cell's key (tessera/distance.h) */
  uint32_t tri;
} grid_entry;

/* LSD radix sort by `order` (11 bits a pass over the low `bits` bits); stable, so a cell's
 * triangles stay in leaf order. */
static int grid_sort(grid_entry *e, size_t n, int bits) {
  grid_entry *tmp = tsr_alloc_array(n, sizeof *tmp);
  if (!tmp) return -1;
  grid_entry *src = e, *dst = tmp;
  for (int shift = 0; shift < bits; shift += 11) {
    size_t count[2049] = {0};
    for (size_t i = 0; i < n; ++i) count[((src[i].order >> shift) & 2047) + 1]++;
    for (int d = 1; d <= 2048; ++d) count[d] += count[d - 1];
    for (size_t i = 0; i < n; ++i) dst[count[(src[i].order >> shift) & 2047]++] = src[i];
    grid_entry *t = src;
    src = dst, dst = t;
  }
  if (src != e) memcpy(e, src, n * sizeof *e);
  free(tmp);
  return 0;
}

/* Builds the grid of a finished BVH (deterministic: triangles in leaf order). Cells are a few
 * times the size of an average triangle (GRID_CELL_SCALE), so a cell lists a few tens of
 * triangles; a triangle whose box covers at most 8 cells is listed in all of them, a larger one
 * only in the cells it passes near. The (cell, triangle) entries are sorted by cell, so each
 * cell's list is one run, and the table has twice as many slots as cells (a probe usually reads
 * one 16-byte slot). Without memory the BVH simply has no grid. */
static void build_grid(tsr_bvh *b) {
  size_t n = b->n_triangles;
  if (n < GRID_MIN_TRIANGLES || n > UINT32_MAX / GRID_ENTRIES_PER_TRIANGLE) return;
  double *tri_area = tsr_alloc_array(n, sizeof(double));
  if (!tri_area) return;
  double area = 0, extent = 0;
  for (size_t i = 0; i < n; ++i) {
    const double *t = b->corners + 9 * i;
    double e1[3] = {t[3] - t[0], t[4] - t[1], t[5] - t[2]}, e2[3] = {t[6] - t[0], t[7] - t[1], t[8] - t[2]};
    double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    tri_area[i] = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    area += tri_area[i];
  }
  for (int d = 0; d < 3; ++d) extent = fmax(extent, b->hi[d] - b->lo[d]);
  double cell = GRID_CELL_SCALE * sqrt(area / (double)n);
  if (!(cell > 0) || !isfinite(cell)) cell = extent / cbrt((double)n);
  cell = fmax(cell, extent / (GRID_AXIS_CELLS / 2));
  if (!(cell > 0) || !isfinite(cell)) {
    free(tri_area);
    return;
  }
  uint64_t dims[3];
  int bits = 0;
  for (int d = 0; d < 3; ++d) {
    b->grid_lo[d] = b->lo[d] - 0.5 * cell;
    dims[d] = (uint64_t)floor((b->hi[d] - b->grid_lo[d]) / cell) + 1;
  }
  b->grid_cell = cell;
  for (uint64_t all = dims[0] * dims[1] * dims[2]; bits < 64 && (all >> bits); ++bits) {
  }
  /* 1. the entries, triangle by triangle, within the budget */
  size_t budget = GRID_ENTRIES_PER_TRIANGLE * n, ne = 0, cap_e = 0;
  grid_entry *e = NULL;
  int failed = 0;
  for (size_t i = 0; i < n && !failed && ne <= budget; ++i) {
    int64_t lo[3], hi[3];
    size_t box = grid_span(b, i, lo, hi);
    if (!box) continue;
    if (tsr_grow((void **)&e, &cap_e, ne + box, sizeof *e)) {
      failed = 1;
      break;
    }
    for (int64_t x = lo[0]; x <= hi[0]; ++x)
      for (int64_t y = lo[1]; y <= hi[1]; ++y)
        for (int64_t z = lo[2]; z <= hi[2]; ++z) {
          if (box > 8 && !grid_cell_meets(b, i, x, y, z)) continue;
          e[ne].order = ((uint64_t)x * dims[1] + (uint64_t)y) * dims[2] + (uint64_t)z;
          e[ne].key = (uint64_t)x | (uint64_t)y << 21 | (uint64_t)z << 42;
          e[ne].tri = (uint32_t)i;
          ++ne;
        }
  }
  if (failed || !ne || grid_sort(e, ne, bits)) {
    free(e), free(tri_area);
    return;
  }
  /* 2. the table and the lists */
  size_t n_cells = 0;
  for (size_t i = 0; i < ne; ++i) n_cells += i == 0 || e[i].order != e[i - 1].order;
  size_t cap = 16;
  while (cap < 2 * n_cells) cap <<= 1;
  uint64_t *slots = tsr_alloc_array(2 * cap, sizeof(uint64_t));
  uint32_t *tris = tsr_alloc_array(ne, sizeof(uint32_t));
  if (!slots || !tris) {
    free(slots), free(tris), free(e), free(tri_area);
    return;
  }
  for (size_t k = 0; k < cap; ++k) slots[2 * k] = UINT64_MAX, slots[2 * k + 1] = 0;
  for (size_t i = 0; i < ne;) {
    size_t j = i;
    while (j < ne && e[j].order == e[i].order) tris[j] = e[j].tri, ++j;
    /* larger triangles first: a point on the surface lies in one with a chance that grows with
     * its area, and the probe stops at the first within reach (insertion sort: runs are short;
     * ties keep leaf order) */
    for (size_t q = i + 1; q < j; ++q) {
      uint32_t v = tris[q];
      size_t k = q;
      for (; k > i && tri_area[tris[k - 1]] < tri_area[v]; --k) tris[k] = tris[k - 1];
      tris[k] = v;
    }
    size_t s = grid_slot(slots, cap, e[i].key);
    slots[2 * s] = e[i].key, slots[2 * s + 1] = (uint64_t)(j - i) << 32 | (uint64_t)i;
    i = j;
  }
  free(e), free(tri_area);
  b->grid_cap = cap;
  b->grid_slots = slots;
  b->grid_tris = tris;
  b->n_grid_entries = ne;
}

tsr_status tsr_bvh_build(const double *positions, size_t n_vertices, const uint32_t *triangles, size_t n_triangles,
                         const uint32_t *ids, size_t n_ids, const double origin[3], const tsr_bvh_options *options,
                         tsr_bvh *out, tsr_error *err) {
  if (!out) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_bvh_build: no output");
  memset(out, 0, sizeof *out);
  if (!ids) n_ids = n_triangles;
  if (n_ids && (!positions || !triangles)) return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_bvh_build: NULL positions or triangles");
  tsr_bvh_options o = {0};
  if (options) o = *options;
  if (o.max_leaf == 0) o.max_leaf = 4;
  if (o.bins == 0) o.bins = 16;
  if (o.max_leaf < 1 || o.max_leaf > TSR_BVH_MAX_LEAF || o.bins < 2 || o.bins > 64)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "tsr_bvh_build: max_leaf %d (1..%d) or bins %d (2..64) out of range",
                         o.max_leaf, (int)TSR_BVH_MAX_LEAF, o.bins);
  if (n_ids == 0) return tsr_error_set(err, TSR_ERR_EMPTY, "tsr_bvh_build: no triangle to build a hierarchy over");
  if (n_ids > (size_t)INT32_MAX)
    return tsr_error_set(err, TSR_ERR_RANGE, "tsr_bvh_build: %zu triangles exceed the limit of %d", n_ids, (int)INT32_MAX);
  double org[3] = {0, 0, 0};
  if (origin) {
    for (int d = 0; d < 3; ++d) org[d] = origin[d];
    if (!isfinite(org[0]) || !isfinite(org[1]) || !isfinite(org[2]))
      return tsr_error_set(err, TSR_ERR_NONFINITE, "tsr_bvh_build: the origin is not finite");
  }
  size_t n = n_ids;
  double *corners = tsr_alloc_array(9 * n, sizeof(double)); /* input order first, leaf order at the end */
  double *lo = tsr_alloc_array(3 * n, sizeof(double)), *hi = tsr_alloc_array(3 * n, sizeof(double));
  double *cen = tsr_alloc_array(3 * n, sizeof(double));
  uint32_t *perm = tsr_alloc_array(n, sizeof(uint32_t));
  build_ctx c = {0};
  c.cap_nodes = 2 * n - 1;
  c.bounds = tsr_alloc_array(6 * c.cap_nodes, sizeof(double));
  c.info = tsr_alloc_array(2 * c.cap_nodes, sizeof(uint32_t));
  c.scratch = tsr_alloc_array(n, sizeof *c.scratch);
  uint32_t *verts = tsr_alloc_array(3 * n, sizeof(uint32_t));
  tsr_bvh b = {0};
  b.corners = tsr_alloc_array(9 * n, sizeof(double));
  b.triangle_ids = tsr_alloc_array(n, sizeof(uint32_t));
  tsr_status st = TSR_OK;
  if (!corners || !lo || !hi || !cen || !perm || !c.bounds || !c.info || !c.scratch || !verts || !b.corners ||
      !b.triangle_ids) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_bvh_build: out of memory for %zu triangles", n);
    goto done;
  }
  /* the corners' vertex ids first, then their positions: two passes of independent reads (the
   * triangles of a tile lie anywhere in a shuffled soup, so both miss the cache; a pass whose
   * addresses are known lets the misses overlap). Indices and values are checked as read. */
  for (size_t i = 0; i < n; ++i) {
    size_t t = ids ? ids[i] : i;
    if (t >= n_triangles) {
      st = tsr_error_set(err, TSR_ERR_RANGE, "tsr_bvh_build: triangle id %zu (entry %zu) >= %zu triangles", t, i, n_triangles);
      goto done;
    }
    for (int k = 0; k < 3; ++k) verts[3 * i + k] = triangles[3 * t + k];
  }
  for (size_t i = 0; i < n; ++i) {
    double *q = corners + 9 * i;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = verts[3 * i + k];
      if (v >= n_vertices) {
        st = tsr_error_set(err, TSR_ERR_RANGE, "tsr_bvh_build: triangle %zu uses vertex %u >= %zu vertices",
                           (size_t)(ids ? ids[i] : i), v, n_vertices);
        goto done;
      }
      const double *p = positions + 3 * (size_t)v;
      if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) {
        st = tsr_error_set(err, TSR_ERR_NONFINITE, "tsr_bvh_build: vertex %u of triangle %zu is not finite", v,
                           (size_t)(ids ? ids[i] : i));
        goto done;
      }
      for (int d = 0; d < 3; ++d) q[3 * k + d] = p[d] - org[d];
    }
    for (int d = 0; d < 3; ++d) {
      double a = q[d], bb = q[3 + d], cc = q[6 + d];
      lo[3 * i + d] = fmin(a, fmin(bb, cc));
      hi[3 * i + d] = fmax(a, fmax(bb, cc));
      cen[3 * i + d] = (a + bb + cc) / 3.0;
    }
    perm[i] = (uint32_t)i;
  }
  c.lo = lo, c.hi = hi, c.cen = cen, c.perm = perm;
  c.max_leaf = o.max_leaf, c.bins = o.bins;
  c.n_nodes = 1;
  build_node(&c, 0, 0, n, 1);
  if (c.depth > TSR_BVH_MAX_DEPTH || c.n_nodes > c.cap_nodes) { /* cannot happen: see the file comment */
    st = tsr_error_set(err, TSR_ERR_RANGE, "tsr_bvh_build: hierarchy of depth %d exceeds the bound %d", c.depth,
                       (int)TSR_BVH_MAX_DEPTH);
    goto done;
  }
  for (size_t i = 0; i < n; ++i) {
    memcpy(b.corners + 9 * i, corners + 9 * (size_t)perm[i], 9 * sizeof(double));
    b.triangle_ids[i] = ids ? ids[perm[i]] : perm[i];
  }
  /* query points: distinct vertex indices, ascending */
  if (sort_u32(verts, 3 * n)) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_bvh_build: out of memory for %zu points", 3 * n);
    goto done;
  }
  size_t np = 0;
  for (size_t i = 0; i < 3 * n; ++i)
    if (i == 0 || verts[i] != verts[i - 1]) verts[np++] = verts[i];
  b.points = tsr_alloc_array(3 * np, sizeof(double));
  b.point_vertex = tsr_alloc_array(np, sizeof(uint32_t));
  if (!b.points || !b.point_vertex) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "tsr_bvh_build: out of memory for %zu points", np);
    goto done;
  }
  for (size_t i = 0; i < np; ++i) {
    b.point_vertex[i] = verts[i];
    for (int d = 0; d < 3; ++d) b.points[3 * i + d] = positions[3 * (size_t)verts[i] + d] - org[d];
  }
  b.n_points = np;
  b.n_triangles = n;
  b.n_nodes = c.n_nodes;
  b.bounds = c.bounds, c.bounds = NULL;
  b.info = c.info, c.info = NULL;
  /* trim the node arrays to size (a failed shrink keeps the larger block) */
  double *nb = realloc(b.bounds, 6 * b.n_nodes * sizeof(double));
  if (nb) b.bounds = nb;
  uint32_t *ni = realloc(b.info, 2 * b.n_nodes * sizeof(uint32_t));
  if (ni) b.info = ni;
  for (int d = 0; d < 3; ++d) b.origin[d] = org[d], b.lo[d] = b.bounds[d], b.hi[d] = b.bounds[3 + d];
  b.diagonal = sqrt(tsr_sq(b.hi[0] - b.lo[0]) + tsr_sq(b.hi[1] - b.lo[1]) + tsr_sq(b.hi[2] - b.lo[2]));
  b.depth = c.depth;
  b.max_leaf = o.max_leaf;
  build_grid(&b);
  *out = b;
  memset(&b, 0, sizeof b);
done:
  tsr_bvh_free(&b);
  free(corners), free(lo), free(hi), free(cen), free(perm), free(c.bounds), free(c.info), free(c.scratch), free(verts);
  return st;
}
