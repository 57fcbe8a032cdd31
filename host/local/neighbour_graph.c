/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The neighbourhood graph G_N of a scene (thesis §8.1): one vertex per tile coloured by its
 * congruence class, an edge where two tiles' surfaces come within δ.
 *
 * The thesis prunes the distance computations with Quinlan's sphere trees (1994); here two
 * levels of axis-aligned box trees do the same job:
 *  1. a tree over the tiles' boxes: each tile's box enlarged by δ is queried against it, which
 *     gives the candidate pairs whose boxes come within δ (O(n log n + k));
 *  2. a tree over the triangles of each tile in a candidate pair (built once, bounds in float rounded
 *     outward so pruning stays conservative, 16 bytes a triangle instead of the ~100 of
 *     tessera/distance.h's tsr_bvh, which also stores corners, points and a grid): each
 *     candidate pair is decided by a dual traversal of its two trees, node pairs farther than δ
 *     pruned, stopping at the first triangle pair within δ.
 * Triangle pairs are measured exactly (tri_distance.c). The result is the sorted edge set, so
 * it does not depend on the thread count. */
#include <float.h>
#include <math.h>
#include <omp.h>
#include <string.h>

#include "tessera/scene.h"
#include "util.h"

enum { LEAF_ITEMS = 4 };

typedef struct box_node {
  float lo[3], hi[3];
  uint32_t first; /* inner: first child (children first, first+1); leaf: first item in perm */
  uint32_t count; /* 0 for an inner node */
} box_node;

/* A box tree over `n` items whose boxes are lo/hi (3 doubles each, indexed by item); perm
 * receives the items in leaf order, nodes at most 2n-1. Returns the node count. */
typedef struct {
  const double *lo, *hi;
  uint32_t *perm;
  box_node *nodes;
  size_t n_nodes;
  double *centre; /* 3 per position in perm (scratch, permuted with it) */
} tree_build;

static float round_down(double v) {
  float f = (float)v;
  if ((double)f > v) f = nextafterf(f, -INFINITY);
  return f;
}
static float round_up(double v) {
  float f = (float)v;
  if ((double)f < v) f = nextafterf(f, INFINITY);
  return f;
}

static void swap_items(tree_build *b, size_t i, size_t j) {
  uint32_t t = b->perm[i];
  b->perm[i] = b->perm[j], b->perm[j] = t;
  for (int d = 0; d < 3; ++d) {
    double c = b->centre[3 * i + d];
    b->centre[3 * i + d] = b->centre[3 * j + d], b->centre[3 * j + d] = c;
  }
}

/* Partial sort of [first, last) by centre along axis so position k holds the k-th (Hoare
 * quickselect; ties broken by item id so the tree does not depend on the input order's luck). */
static int centre_less(const tree_build *b, size_t i, size_t j, int axis) {
  double ci = b->centre[3 * i + axis], cj = b->centre[3 * j + axis];
  return ci < cj || (ci == cj && b->perm[i] < b->perm[j]);
}
static void select_kth(tree_build *b, size_t first, size_t last, size_t k, int axis) {
  while (last - first > 1) {
    size_t mid = first + (last - first) / 2;
    /* median of three as pivot, moved to last-1 */
    size_t a = first, c = last - 1;
    if (centre_less(b, mid, a, axis)) swap_items(b, mid, a);
    if (centre_less(b, c, a, axis)) swap_items(b, c, a);
    if (centre_less(b, mid, c, axis)) swap_items(b, mid, c);
    /* now c holds the median of the three */
    size_t store = first;
    for (size_t i = first; i < last - 1; ++i)
      if (centre_less(b, i, last - 1, axis)) swap_items(b, i, store++);
    swap_items(b, store, last - 1);
    if (store == k) return;
    if (k < store)
      last = store;
    else
      first = store + 1;
  }
}

static void build_node(tree_build *b, size_t node, size_t first, size_t last) {
  box_node *nd = &b->nodes[node];
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = first; i < last; ++i) {
    uint32_t it = b->perm[i];
    for (int d = 0; d < 3; ++d) {
      if (b->lo[3 * (size_t)it + d] < lo[d]) lo[d] = b->lo[3 * (size_t)it + d];
      if (b->hi[3 * (size_t)it + d] > hi[d]) hi[d] = b->hi[3 * (size_t)it + d];
      double c = b->centre[3 * i + d];
      if (c < clo[d]) clo[d] = c;
      if (c > chi[d]) chi[d] = c;
    }
  }
  for (int d = 0; d < 3; ++d) nd->lo[d] = round_down(lo[d]), nd->hi[d] = round_up(hi[d]);
  if (last - first <= LEAF_ITEMS) {
    nd->first = (uint32_t)first, nd->count = (uint32_t)(last - first);
    return;
  }
  int axis = 0;
  for (int d = 1; d < 3; ++d)
    if (chi[d] - clo[d] > chi[axis] - clo[axis]) axis = d;
  size_t mid = first + (last - first) / 2;
  select_kth(b, first, last, mid, axis);
  size_t child = b->n_nodes;
  b->n_nodes += 2;
  nd->first = (uint32_t)child, nd->count = 0;
  build_node(b, child, first, mid);
  build_node(b, child + 1, mid, last);
}

/* Builds the tree of items[0..n) (n >= 1) into nodes (2n-1 room) and perm (n). */
static size_t build_tree(const double *lo, const double *hi, const uint32_t *items, size_t n, box_node *nodes,
                         uint32_t *perm, double *centre_scratch) {
  tree_build b = {lo, hi, perm, nodes, 1, centre_scratch};
  for (size_t i = 0; i < n; ++i) {
    perm[i] = items ? items[i] : (uint32_t)i;
    for (int d = 0; d < 3; ++d)
      centre_scratch[3 * i + d] = 0.5 * (lo[3 * (size_t)perm[i] + d] + hi[3 * (size_t)perm[i] + d]);
  }
  build_node(&b, 0, 0, n);
  return b.n_nodes;
}

static double box_distance2(const float alo[3], const float ahi[3], const float blo[3], const float bhi[3]) {
  double s = 0;
  for (int d = 0; d < 3; ++d) {
    double g = (double)blo[d] - (double)ahi[d], h = (double)alo[d] - (double)bhi[d];
    if (h > g) g = h;
    if (g > 0) s += g * g;
  }
  return s;
}

static void triangle_corners(const tsr_soup *soup, uint32_t t, double c[9]) {
  for (int k = 0; k < 3; ++k) memcpy(c + 3 * k, soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)t + k], 3 * sizeof(double));
}

/* the exact distance only (the brute-force reference) */
static int within_exact(const tsr_soup *soup, uint32_t ta, uint32_t tb, double delta, size_t *tests) {
  double a[9], b[9];
  triangle_corners(soup, ta, a);
  triangle_corners(soup, tb, b);
  ++*tests;
  return tsr_triangle_triangle_distance(a, b, NULL, NULL) <= delta;
}

/* Per-tile triangle trees, stored back to back. */
typedef struct {
  size_t *node_offset;  /* n_tiles+1 */
  box_node *nodes;
  uint32_t *perm;       /* soup triangle ids in leaf order, at tile_offsets */
} tile_trees;

/* 1 when every corner of b lies farther than delta (with a rounding margin) on one side of the
   plane of a; 0 when not, or when a has no plane (zero area) */
static int beyond_plane(const double a[9], const double b[9], double delta) {
  double u[3], v[3], n[3];
  for (int d = 0; d < 3; ++d) u[d] = a[3 + d] - a[d], v[d] = a[6 + d] - a[d];
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0)) return 0;
  double scale = 0;
  for (int k = 0; k < 9; ++k) scale = fmax(scale, fabs(a[k])), scale = fmax(scale, fabs(b[k]));
  double lim = delta * (1 + 1e-9) + 1e-12 * scale;
  int above = 0, below = 0;
  for (int k = 0; k < 3; ++k) {
    double h = (n[0] * (b[3 * k] - a[0]) + n[1] * (b[3 * k + 1] - a[1]) + n[2] * (b[3 * k + 2] - a[2])) / len;
    above += h > lim, below += h < -lim;
  }
  return above == 3 || below == 3;
}

static int within(const tsr_soup *soup, uint32_t ta, uint32_t tb, double delta, size_t *tests) {
  double a[9], b[9];
  triangle_corners(soup, ta, a);
  triangle_corners(soup, tb, b);
  /* the two triangles' boxes first (exact in double): most leaf pairs end here */
  double g2 = 0;
  for (int d = 0; d < 3; ++d) {
    double alo = fmin(a[d], fmin(a[3 + d], a[6 + d])), ahi = fmax(a[d], fmax(a[3 + d], a[6 + d]));
    double blo = fmin(b[d], fmin(b[3 + d], b[6 + d])), bhi = fmax(b[d], fmax(b[3 + d], b[6 + d]));
    double gap = fmax(blo - ahi, alo - bhi);
    if (gap > 0) g2 += gap * gap;
  }
  if (g2 > delta * delta) return 0;
  /* then the planes of both: a triangle whose corners all lie farther than delta on one side of
     the other's plane is farther than delta from it (the half-space beyond is convex). A margin
     of 1e-12 of the coordinates' size covers the rounding of the normal and the dot products. */
  if (beyond_plane(a, b, delta) || beyond_plane(b, a, delta)) return 0;
  ++*tests;
  return tsr_triangle_triangle_distance(a, b, NULL, NULL) <= delta;
}

/* Dual traversal of the trees of tiles A and B: 1 when some triangle pair is within delta. */
static int tiles_within(const tsr_soup *soup, const tile_trees *tt, const size_t *toff, uint32_t A, uint32_t B,
                        double delta, size_t *tests) {
  const box_node *na = tt->nodes + tt->node_offset[A], *nb = tt->nodes + tt->node_offset[B];
  const uint32_t *pa = tt->perm + toff[A], *pb = tt->perm + toff[B];
  double d2 = delta * delta * (1 + 1e-9) + DBL_MIN;
  uint32_t stack[2 * 256];
  int sp = 0;
  stack[sp++] = 0, stack[sp++] = 0;
  while (sp) {
    uint32_t ib = stack[--sp], ia = stack[--sp];
    const box_node *x = &na[ia], *y = &nb[ib];
    if (box_distance2(x->lo, x->hi, y->lo, y->hi) > d2) continue;
    if (x->count && y->count) {
      for (uint32_t i = 0; i < x->count; ++i)
        for (uint32_t j = 0; j < y->count; ++j)
          if (within(soup, pa[x->first + i], pb[y->first + j], delta, tests)) return 1;
      continue;
    }
    /* descend the larger inner node (or the only one) */
    int split_a;
    if (!x->count && !y->count) {
      double ea = 0, eb = 0;
      for (int d = 0; d < 3; ++d) ea += (double)x->hi[d] - x->lo[d], eb += (double)y->hi[d] - y->lo[d];
      split_a = ea >= eb;
    } else {
      split_a = !x->count;
    }
    if (sp + 4 > (int)(sizeof stack / sizeof stack[0])) {
      /* never with median-split trees (depth <= 32 each); if it were, the brute force over the
         two tiles is still exact */
      for (size_t i = 0; i < toff[A + 1] - toff[A]; ++i)
        for (size_t j = 0; j < toff[B + 1] - toff[B]; ++j)
          if (within(soup, pa[i], pb[j], delta, tests)) return 1;
      return 0;
    }
    /* the nearer child pair is popped first: a pair within delta, when there is one, is met
       sooner and ends the search */
    uint32_t c0a, c0b, c1a, c1b;
    if (split_a)
      c0a = x->first, c1a = x->first + 1, c0b = c1b = ib;
    else
      c0a = c1a = ia, c0b = y->first, c1b = y->first + 1;
    double d0 = box_distance2(na[c0a].lo, na[c0a].hi, nb[c0b].lo, nb[c0b].hi);
    double d1 = box_distance2(na[c1a].lo, na[c1a].hi, nb[c1b].lo, nb[c1b].hi);
    if (d1 <= d2) {
      if (d0 <= d2 && d0 <= d1) {
        stack[sp++] = c1a, stack[sp++] = c1b;
        stack[sp++] = c0a, stack[sp++] = c0b;
      } else {
        if (d0 <= d2) stack[sp++] = c0a, stack[sp++] = c0b;
        stack[sp++] = c1a, stack[sp++] = c1b;
      }
    } else if (d0 <= d2) {
      stack[sp++] = c0a, stack[sp++] = c0b;
    }
  }
  return 0;
}

void tsr_neighbour_graph_free(tsr_neighbour_graph *g) {
  if (!g) return;
  free(g->colour);
  free(g->edges);
  memset(g, 0, sizeof *g);
}

static tsr_status start_graph(const tsr_tiles *tiles, const uint32_t *colour, double delta, tsr_neighbour_graph *out,
                              tsr_error *err) {
  memset(out, 0, sizeof *out);
  if (!(delta >= 0) || !isfinite(delta))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "neighbour distance must be a finite number >= 0, got %g", delta);
  out->n_tiles = tiles->n_tiles;
  out->colour = tsr_alloc_array(tiles->n_tiles + 1, sizeof(uint32_t));
  if (!out->colour) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the neighbourhood graph");
  for (size_t k = 0; k < tiles->n_tiles; ++k) out->colour[k] = colour ? colour[k] : 0;
  out->delta = delta;
  return TSR_OK;
}

static int edge_cmp(const void *a, const void *b) {
  const uint32_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return x[1] < y[1] ? -1 : x[1] > y[1];
}

tsr_status tsr_neighbour_graph_brute_force(const tsr_soup *soup, const tsr_tiles *tiles, const uint32_t *colour,
                                           double delta, tsr_neighbour_graph *out, tsr_error *err) {
  double t0 = tsr_now();
  tsr_status st = start_graph(tiles, colour, delta, out, err);
  if (st) return st;
  size_t cap = 0;
  for (size_t a = 0; a < tiles->n_tiles; ++a)
    for (size_t b = a + 1; b < tiles->n_tiles; ++b) {
      int hit = 0;
      for (size_t i = tiles->tile_offsets[a]; !hit && i < tiles->tile_offsets[a + 1]; ++i)
        for (size_t j = tiles->tile_offsets[b]; !hit && j < tiles->tile_offsets[b + 1]; ++j)
          hit = within_exact(soup, tiles->tile_triangles[i], tiles->tile_triangles[j], delta, &out->n_triangle_tests);
      ++out->n_candidate_pairs;
      if (!hit) continue;
      if (tsr_grow((void **)&out->edges, &cap, out->n_edges + 1, sizeof *out->edges)) {
        tsr_neighbour_graph_free(out);
        return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the neighbourhood graph");
      }
      out->edges[out->n_edges][0] = (uint32_t)a, out->edges[out->n_edges][1] = (uint32_t)b;
      ++out->n_edges;
    }
  out->time_s = tsr_now() - t0;
  return TSR_OK;
}

typedef struct { /* per thread: tile pairs (the candidates, then the edges) and triangle tests */
  uint32_t (*edges)[2];
  size_t n, cap;
  size_t tests;
  int failed;
} edge_list;

/* What the steps of tsr_neighbour_graph_build share. */
typedef struct graph_build {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  double delta;
  int nthreads;
  double *tlo, *thi;  /* triangle boxes, indexed by soup triangle id */
  double *klo, *khi;  /* tile boxes, enlarged by delta on the low side */
  tile_trees tt;
  box_node *tile_nodes;
  uint32_t *tile_perm;
  double *scratch;
  edge_list *lists;   /* one a thread */
  uint32_t (*cand)[2]; /* candidate tile pairs (a < b): boxes within delta */
  size_t n_cand;
  uint8_t *cand_within, *needs_tree;
  size_t max_tile;    /* triangles in the largest tile */
} graph_build;

/* 1. the tiles' boxes: tiles->info's (the min and max of the same corners, so the same
   numbers) or, when it is absent, from their triangles */
static void tile_boxes(graph_build *g) {
  const tsr_tiles *tiles = g->tiles;
  size_t nt = tiles->n_tiles;
  double delta = g->delta;
  g->max_tile = 0;
  for (size_t k = 0; k < nt; ++k)
    if (tiles->tile_offsets[k + 1] - tiles->tile_offsets[k] > g->max_tile) g->max_tile = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k];
#pragma omp parallel for num_threads(g->nthreads) schedule(dynamic, 64)
  for (size_t k = 0; k < nt; ++k) {
    size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    if (tiles->info) {
      memcpy(lo, tiles->info[k].bbox_min, sizeof lo), memcpy(hi, tiles->info[k].bbox_max, sizeof hi);
      b = e;
    }
    for (size_t i = b; i < e; ++i) {
      double c[9];
      triangle_corners(g->soup, tiles->tile_triangles[i], c);
      for (int d = 0; d < 3; ++d) {
        lo[d] = fmin(lo[d], fmin(c[d], fmin(c[3 + d], c[6 + d])));
        hi[d] = fmax(hi[d], fmax(c[d], fmax(c[3 + d], c[6 + d])));
      }
    }
    for (int d = 0; d < 3; ++d) g->klo[3 * k + d] = lo[d] - delta, g->khi[3 * k + d] = hi[d];
  }
}

/* The tiles b > a whose enlarged boxes overlap a's, appended to L (L->failed when out of memory). */
static void query_tile_tree(const graph_build *g, size_t a, edge_list *L) {
  const double *klo = g->klo, *khi = g->khi;
  float qlo[3], qhi[3];
  for (int d = 0; d < 3; ++d) qlo[d] = round_down(klo[3 * a + d]), qhi[d] = round_up(khi[3 * a + d]);
  uint32_t stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp && !L->failed) {
    const box_node *nd = &g->tile_nodes[stack[--sp]];
    int overlap = 1;
    for (int d = 0; d < 3; ++d)
      if (nd->lo[d] > qhi[d] || nd->hi[d] < qlo[d]) overlap = 0;
    if (!overlap) continue;
    if (!nd->count) {
      stack[sp++] = nd->first, stack[sp++] = nd->first + 1;
      continue;
    }
    for (uint32_t i = 0; i < nd->count; ++i) {
      uint32_t b = g->tile_perm[nd->first + i];
      if (b <= a) continue;
      int ov = 1;
      for (int d = 0; d < 3; ++d)
        if (klo[3 * (size_t)b + d] > khi[3 * a + d] || khi[3 * (size_t)b + d] < klo[3 * a + d]) ov = 0;
      if (!ov) continue;
      if (tsr_grow((void **)&L->edges, &L->cap, L->n + 1, sizeof *L->edges)) {
        L->failed = 1;
        break;
      }
      L->edges[L->n][0] = (uint32_t)a, L->edges[L->n][1] = b;
      ++L->n;
    }
  }
}

/* 2. the candidate pairs: the tile tree over boxes enlarged by delta on the low side only (two
   enlarged boxes overlap iff the original boxes are within delta on every axis); gathered
   from the threads' lists into g->cand, in thread order */
static tsr_status candidate_pairs(graph_build *g, tsr_error *err) {
  size_t nt = g->tiles->n_tiles;
  int nthreads = g->nthreads;
  edge_list *lists = g->lists;
  build_tree(g->klo, g->khi, NULL, nt, g->tile_nodes, g->tile_perm, g->scratch);
#pragma omp parallel num_threads(nthreads)
  {
    edge_list *L = &lists[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 16)
    for (size_t a = 0; a < nt; ++a) {
      if (L->failed) continue;
      query_tile_tree(g, a, L);
    }
  }
  size_t n_cand = 0;
  for (int t = 0; t < nthreads; ++t) {
    if (lists[t].failed)
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the candidate pairs of the neighbourhood graph");
    n_cand += lists[t].n;
  }
  g->cand = tsr_alloc_array(n_cand + 1, sizeof *g->cand);
  g->cand_within = tsr_alloc_array(n_cand + 1, 1);
  g->needs_tree = tsr_calloc_array(nt + 1, 1);
  if (!g->cand || !g->cand_within || !g->needs_tree)
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the candidate pairs of the neighbourhood graph");
  n_cand = 0;
  for (int t = 0; t < nthreads; ++t) {
    if (lists[t].n) memcpy(g->cand + n_cand, lists[t].edges, lists[t].n * sizeof *g->cand);
    n_cand += lists[t].n;
    free(lists[t].edges), lists[t].edges = NULL, lists[t].n = lists[t].cap = 0;
  }
  g->n_cand = n_cand;
  return TSR_OK;
}

/* 3. the triangle trees of the tiles in some candidate pair only: in a scene of separate
   objects most tiles have none, and building every tree cost more than the rest */
static tsr_status triangle_trees(graph_build *g, tsr_error *err) {
  const tsr_tiles *tiles = g->tiles;
  size_t nt = tiles->n_tiles;
  for (size_t c = 0; c < g->n_cand; ++c) g->needs_tree[g->cand[c][0]] = g->needs_tree[g->cand[c][1]] = 1;
  int fail = 0;
#pragma omp parallel num_threads(g->nthreads)
  {
    double *sc = tsr_alloc_array(3 * g->max_tile + 3, sizeof(double));
    if (!sc) {
#pragma omp atomic write
      fail = 1;
    }
#pragma omp for schedule(dynamic, 16)
    for (size_t k = 0; k < nt; ++k) {
      if (!sc || !g->needs_tree[k]) continue;
      size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
      for (size_t i = b; i < e; ++i) {
        uint32_t t = tiles->tile_triangles[i];
        double c[9];
        triangle_corners(g->soup, t, c);
        for (int d = 0; d < 3; ++d) {
          g->tlo[3 * (size_t)t + d] = fmin(c[d], fmin(c[3 + d], c[6 + d]));
          g->thi[3 * (size_t)t + d] = fmax(c[d], fmax(c[3 + d], c[6 + d]));
        }
      }
      if (e > b)
        build_tree(g->tlo, g->thi, tiles->tile_triangles + b, e - b, g->tt.nodes + g->tt.node_offset[k], g->tt.perm + b, sc);
    }
    free(sc);
  }
  if (fail) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the triangle trees");
  return TSR_OK;
}

/* 4. every candidate pair decided exactly, in parallel; the edges in candidate order, sorted
   into out->edges */
static tsr_status decide_pairs(graph_build *g, tsr_neighbour_graph *out, tsr_error *err) {
  int nthreads = g->nthreads;
  size_t n_cand = g->n_cand;
  edge_list *lists = g->lists;
#pragma omp parallel num_threads(nthreads)
  {
    edge_list *L = &lists[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 16)
    for (size_t c = 0; c < n_cand; ++c)
      g->cand_within[c] =
          (uint8_t)tiles_within(g->soup, &g->tt, g->tiles->tile_offsets, g->cand[c][0], g->cand[c][1], g->delta, &L->tests);
  }
  for (size_t c = 0; c < n_cand; ++c)
    if (g->cand_within[c]) {
      if (tsr_grow((void **)&lists[0].edges, &lists[0].cap, lists[0].n + 1, sizeof *lists[0].edges)) {
        lists[0].failed = 1;
        break;
      }
      lists[0].edges[lists[0].n][0] = g->cand[c][0], lists[0].edges[lists[0].n][1] = g->cand[c][1];
      ++lists[0].n;
    }
  size_t total = 0;
  for (int t = 0; t < nthreads; ++t) {
    if (lists[t].failed) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the edges of the neighbourhood graph");
    total += lists[t].n;
    out->n_triangle_tests += lists[t].tests;
  }
  out->edges = tsr_alloc_array(total + 1, sizeof *out->edges);
  if (!out->edges) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the edges of the neighbourhood graph");
  for (int t = 0; t < nthreads; ++t) {
    if (lists[t].n) memcpy(out->edges + out->n_edges, lists[t].edges, lists[t].n * sizeof *out->edges);
    out->n_edges += lists[t].n;
  }
  qsort(out->edges, out->n_edges, sizeof *out->edges, edge_cmp);
  return TSR_OK;
}

tsr_status tsr_neighbour_graph_build(const tsr_soup *soup, const tsr_tiles *tiles, const uint32_t *colour, double delta,
                                     int threads, tsr_neighbour_graph *out, tsr_error *err) {
  double t0 = tsr_now();
  tsr_status st = start_graph(tiles, colour, delta, out, err);
  if (st) return st;
  size_t nt = tiles->n_tiles, ntri = tiles->n_triangles;
  if (nt < 2) {
    out->time_s = tsr_now() - t0;
    return TSR_OK;
  }
  int nthreads = tsr_threads(threads);
  graph_build g = {.soup = soup, .tiles = tiles, .delta = delta, .nthreads = nthreads};
  g.tlo = tsr_alloc_array(3 * ntri, sizeof(double)), g.thi = tsr_alloc_array(3 * ntri, sizeof(double));
  g.klo = tsr_alloc_array(3 * nt, sizeof(double)), g.khi = tsr_alloc_array(3 * nt, sizeof(double));
  g.tt = (tile_trees){tsr_alloc_array(nt + 1, sizeof(size_t)), NULL, tsr_alloc_array(ntri + 1, sizeof(uint32_t))};
  g.tile_nodes = tsr_alloc_array(2 * nt, sizeof(box_node));
  g.tile_perm = tsr_alloc_array(nt, sizeof(uint32_t));
  g.scratch = tsr_alloc_array(3 * nt, sizeof(double));
  g.lists = tsr_calloc_array((size_t)nthreads, sizeof(edge_list));
  if (!g.tlo || !g.thi || !g.klo || !g.khi || !g.tt.node_offset || !g.tt.perm || !g.tile_nodes || !g.tile_perm ||
      !g.scratch || !g.lists) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the neighbourhood graph of %zu tiles", nt);
    goto done;
  }
  g.tt.node_offset[0] = 0;
  for (size_t k = 0; k < nt; ++k) {
    size_t n = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k];
    g.tt.node_offset[k + 1] = g.tt.node_offset[k] + (n ? 2 * n - 1 : 0);
  }
  g.tt.nodes = tsr_alloc_array(g.tt.node_offset[nt] + 1, sizeof(box_node));
  if (!g.tt.nodes) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the triangle trees of %zu triangles", ntri);
    goto done;
  }
  tile_boxes(&g);
  st = candidate_pairs(&g, err);
  if (!st) {
    out->n_candidate_pairs = g.n_cand;
    st = triangle_trees(&g, err);
  }
  if (!st) st = decide_pairs(&g, out, err);
done:
  if (g.lists)
    for (int t = 0; t < nthreads; ++t) free(g.lists[t].edges);
  free(g.lists), free(g.scratch), free(g.tile_perm), free(g.tile_nodes), free(g.tt.nodes), free(g.tt.perm),
      free(g.tt.node_offset);
  free(g.cand), free(g.cand_within), free(g.needs_tree);
  free(g.khi), free(g.klo), free(g.thi), free(g.tlo);
  if (st)
    tsr_neighbour_graph_free(out);
  else
    out->time_s = tsr_now() - t0;
  return st;
}
