/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tiles: maximal sets of edge-connected triangles (thesis ch. 2, Definition 1 and §2.1).
 *
 * The thesis inserts the vertices into a k-d tree to find coincident vertices and then
 * propagates connectivity between polygons that share an edge. Here: weld.c merges vertices
 * (exact spatial hash), every edge is filed under its lower welded endpoint so that the
 * triangles sharing an edge meet in one bucket, and a lock-free union-find (links always point
 * from the larger index to the smaller, so the partition and the numbering do not depend on
 * thread scheduling) joins them. Degenerate triangles are handled as documented in
 * include/tessera/tiles.h (a vertex -> triangle incidence list finds their neighbours). */
#include <math.h>
#include <omp.h>
#include <string.h>

#include "tessera/tiles.h"
#include "util.h"
#include "weld.h"

/* ---- concurrent union-find on uint32 parents (roots change only by CAS from self) ---- */
static inline uint32_t cuf_find(uint32_t *parent, uint32_t x) {
  for (;;) {
    uint32_t p = __atomic_load_n(&parent[x], __ATOMIC_RELAXED);
    if (p == x) return x;
    uint32_t gp = __atomic_load_n(&parent[p], __ATOMIC_RELAXED);
    if (gp != p) __atomic_compare_exchange_n(&parent[x], &p, gp, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED);
    x = gp;
  }
}
static inline void cuf_union(uint32_t *parent, uint32_t a, uint32_t b) {
  for (;;) {
    a = cuf_find(parent, a);
    b = cuf_find(parent, b);
    if (a == b) return;
    if (a < b) {
      uint32_t t = a;
      a = b;
      b = t;
    }
    uint32_t expected = a; /* link the larger root under the smaller one */
    if (__atomic_compare_exchange_n(&parent[a], &expected, b, 0, __ATOMIC_ACQ_REL, __ATOMIC_RELAXED)) return;
  }
}

/* k-th smallest of a[0..n) (quickselect; reorders a). */
static double select_kth(double *a, size_t n, size_t k) {
  size_t lo = 0, hi = n - 1;
  while (lo < hi) {
    double pivot = a[lo + (hi - lo) / 2];
    size_t i = lo, j = hi;
    while (i <= j) {
      while (a[i] < pivot) ++i;
      while (a[j] > pivot) --j;
      if (i <= j) {
        double t = a[i];
        a[i] = a[j], a[j] = t;
        ++i;
        if (j == 0) break;
        --j;
      }
    }
    if (k <= j)
      hi = j;
    else if (k >= i)
      lo = i;
    else
      break;
  }
  return a[k];
}

/* The default weld tolerance: 1e-6 of the diagonal, but never more than a tenth of the
 * shortest edge of the 1 % shortest-edged triangles. Large scenes often hold details below
 * 1e-6 of their diagonal (the Conference room has edges of 1.5e-3 in a 3270 diagonal), and a
 * fixed fraction would weld them away; duplicated vertices are identical or differ by
 * rounding, far below any edge. */
static double default_tolerance(const tsr_soup *soup, double diag, int threads) {
  size_t nt = soup->n_triangles, n = 0;
  double *shortest = tsr_alloc_array(nt, sizeof(double));
  double tol = 1e-6 * diag;
  if (!shortest) return tol;
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t *tri = soup->triangles + 3 * t;
    double m = INFINITY;
    for (int e = 0; e < 3; ++e) {
      const double *a = soup->positions + 3 * (size_t)tri[e], *b = soup->positions + 3 * (size_t)tri[(e + 1) % 3];
      double d2 = tsr_sq(a[0] - b[0]) + tsr_sq(a[1] - b[1]) + tsr_sq(a[2] - b[2]);
      if (d2 > 0 && d2 < m) m = d2;
    }
    if (isfinite(m)) shortest[n++] = m;
  }
  (void)threads;
  if (n) {
    double q = sqrt(select_kth(shortest, n, n / 100));
    if (0.1 * q < tol) tol = 0.1 * q;
  }
  free(shortest);
  return tol;
}

static int is_zero_area(const double *p0, const double *p1, const double *p2) {
  double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
  double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
  double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
  double l2 = (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]) * (e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
  return c2 <= 1e-24 * l2; /* |e1 x e2| <= 1e-12 |e1||e2|: sine of the angle below 1e-12 */
}

/* Triangles incident to each welded vertex, in ascending triangle order (CSR). Only
 * triangles with include[t] == want are listed. */
typedef struct {
  size_t *offsets; /* n_welded+1 */
  uint32_t *items;
} incidence;

static int build_incidence(const uint32_t *corners, const uint8_t *flags, int want_degenerate, size_t n_tri,
                           size_t n_welded, incidence *inc) {
  inc->offsets = tsr_calloc_array(n_welded + 1, sizeof(size_t));
  if (!inc->offsets) return -1;
  size_t total = 0;
  for (size_t t = 0; t < n_tri; ++t) {
    if ((flags[t] != 0) != want_degenerate) continue;
    for (int k = 0; k < 3; ++k) inc->offsets[corners[3 * t + k] + 1]++;
    total += 3;
  }
  for (size_t v = 0; v < n_welded; ++v) inc->offsets[v + 1] += inc->offsets[v];
  inc->items = tsr_alloc_array(total, sizeof(uint32_t));
  size_t *fill = tsr_alloc_array(n_welded, sizeof(size_t));
  if (!inc->items || !fill) {
    free(fill);
    return -1;
  }
  memcpy(fill, inc->offsets, n_welded * sizeof(size_t));
  for (size_t t = 0; t < n_tri; ++t) {
    if ((flags[t] != 0) != want_degenerate) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = corners[3 * t + k];
      /* a repeated corner lists the triangle twice; harmless for the edge search */
      inc->items[fill[v]++] = (uint32_t)t;
    }
  }
  free(fill);
  return 0;
}

static void free_incidence(incidence *inc) {
  free(inc->offsets);
  free(inc->items);
  memset(inc, 0, sizeof *inc);
}

static inline int has_corner(const uint32_t *corners, uint32_t t, uint32_t v) {
  const uint32_t *c = corners + 3 * (size_t)t;
  return c[0] == v || c[1] == v || c[2] == v;
}

/* One undirected edge {lo, hi} of a triangle, filed under its lower welded endpoint. */
typedef struct {
  uint32_t hi, tri;
} edge_entry;

static int edge_entry_cmp(const void *a, const void *b) {
  const edge_entry *x = a, *y = b;
  if (x->hi != y->hi) return x->hi < y->hi ? -1 : 1;
  return (x->tri > y->tri) - (x->tri < y->tri);
}

/* Joins the pairs of triangles of one vertex's edge list that share the other endpoint. */
static void join_vertex_edges(edge_entry *L, size_t k, uint32_t *parent) {
  if (k < 2) return;
  if (k <= 24) { /* the usual vertex: compare all pairs in cache */
    for (size_t i = 0; i < k; ++i)
      for (size_t j = i + 1; j < k; ++j)
        if (L[i].hi == L[j].hi) cuf_union(parent, L[i].tri, L[j].tri);
  } else { /* a fan apex or a vertex shared by many tiles: sort its list, join equal runs */
    qsort(L, k, sizeof *L, edge_entry_cmp);
    for (size_t i = 1; i < k; ++i)
      if (L[i].hi == L[i - 1].hi) cuf_union(parent, L[i - 1].tri, L[i].tri);
  }
}

enum { SPAN_BITS = 11, VERTEX_SPAN = 1 << SPAN_BITS };

/* One pass over the edges of the non-degenerate triangles, in `slices` ranges of triangles:
 * entries == NULL counts each slice's edges per bucket of VERTEX_SPAN vertices into
 * offset[slice * nb + bucket]; otherwise each edge takes the slot offset[...]++ (the counts
 * turned into write positions) with its lower endpoint's place in the bucket in low[]. */
static void file_edges(const uint32_t *corners, const uint8_t *degenerate, size_t nt, int slices, size_t nb,
                       uint32_t *offset, edge_entry *entries, uint16_t *low) {
  #pragma omp parallel for num_threads(slices) schedule(static, 1)
  for (int s = 0; s < slices; ++s) {
    uint32_t *at = offset + (size_t)s * nb;
    for (size_t t = nt * (size_t)s / (size_t)slices; t < nt * (size_t)(s + 1) / (size_t)slices; ++t) {
      if (degenerate[t]) continue;
      const uint32_t *c = corners + 3 * t;
      for (int e = 0; e < 3; ++e) {
        uint32_t a = c[e], b = c[(e + 1) % 3], lo = a < b ? a : b;
        if (!entries) {
          at[lo >> SPAN_BITS]++;
        } else {
          uint32_t slot = at[lo >> SPAN_BITS]++;
          entries[slot] = (edge_entry){a < b ? b : a, (uint32_t)t};
          low[slot] = (uint16_t)(lo & (VERTEX_SPAN - 1));
        }
      }
    }
  }
}

/* Joins the non-degenerate triangles that share an edge. Every edge is filed under its lower
 * endpoint, so that all the triangles of all the edges at a vertex can be compared in cache:
 * in a shuffled soup the triangles around a vertex sit far apart, and walking their corners
 * one by one was a cache miss per look (10 s on 12.7 M triangles). The edges are filed in two
 * steps, each reading or writing memory in order: first into buckets of VERTEX_SPAN
 * consecutive vertices (a few thousand sequential output streams), then each bucket, which
 * fits the cache, by vertex (a counting sort). Union-find links larger roots under smaller
 * ones, so the partition depends neither on the order of the unions nor on the thread count. */
static int join_edge_neighbours(const uint32_t *corners, const uint8_t *degenerate, size_t nt, size_t n_welded,
                                int threads, uint32_t *parent) {
  const size_t nb = (n_welded + VERTEX_SPAN - 1) / VERTEX_SPAN;
  const int slices = threads;
  uint32_t *offset = tsr_calloc_array((size_t)slices * nb + 1, sizeof(uint32_t)); /* [slice][bucket] */
  uint32_t *start = tsr_alloc_array(nb + 1, sizeof(uint32_t));
  if (!offset || !start) {
    free(offset), free(start);
    return -1;
  }
  file_edges(corners, degenerate, nt, threads, nb, offset, NULL, NULL); /* count */
  uint32_t total = 0; /* at most 3 nt < 2^32 (checked by the caller) */
  for (size_t b = 0; b < nb; ++b) {
    start[b] = total;
    for (int s = 0; s < slices; ++s) {
      uint32_t c = offset[(size_t)s * nb + b];
      offset[(size_t)s * nb + b] = total;
      total += c;
    }
  }
  start[nb] = total;
  edge_entry *entries = tsr_alloc_array((size_t)total + 1, sizeof *entries);
  uint16_t *low = tsr_alloc_array((size_t)total + 1, sizeof *low); /* lower endpoint within its bucket */
  int oom = !entries || !low;
  if (!oom) {
    file_edges(corners, degenerate, nt, threads, nb, offset, entries, low); /* fill */
    #pragma omp parallel num_threads(threads) reduction(| : oom)
    {
      edge_entry *sorted = NULL;
      size_t cap = 0;
      uint32_t first[VERTEX_SPAN + 1];
      #pragma omp for schedule(dynamic, 4)
      for (size_t b = 0; b < nb; ++b) {
        size_t m = start[b + 1] - start[b];
        if (m < 2 || oom) continue;
        if (tsr_grow((void **)&sorted, &cap, m, sizeof *sorted)) {
          oom = 1;
          continue;
        }
        const edge_entry *E = entries + start[b];
        const uint16_t *W = low + start[b];
        memset(first, 0, sizeof first);
        for (size_t i = 0; i < m; ++i) first[W[i] + 1]++;
        for (size_t v = 0; v < VERTEX_SPAN; ++v) first[v + 1] += first[v];
        for (size_t i = 0; i < m; ++i) sorted[first[W[i]]++] = E[i]; /* first[v] ends at v's end */
        /* the unions read parent[] at random (triangles sharing an edge lie anywhere in a
         * shuffled soup): their entries are prefetched AHEAD edges early */
        enum { AHEAD = 48 };
        for (size_t i = 0; i < m && i < AHEAD; ++i) __builtin_prefetch(&parent[sorted[i].tri], 1);
        for (size_t v = 0, from = 0; v < VERTEX_SPAN; ++v) {
          for (size_t i = from + AHEAD; i < first[v] + AHEAD && i < m; ++i) __builtin_prefetch(&parent[sorted[i].tri], 1);
          join_vertex_edges(sorted + from, first[v] - from, parent);
          from = first[v];
        }
      }
      free(sorted);
    }
  }
  free(entries), free(low), free(offset), free(start);
  return oom ? -1 : 0;
}

/* The weld tolerance the options ask for: none when exact, else absolute, relative to the
 * diagonal, or the default. */
static double weld_tolerance(const tsr_soup *soup, const tsr_weld_options *opt, double diag, int threads) {
  if (opt->exact) return 0.0;
  if (opt->tolerance > 0) return opt->absolute ? opt->tolerance : opt->tolerance * diag;
  return default_tolerance(soup, diag, threads);
}

/* Welded corners of every triangle and its degenerate flags (repeated welded vertex, sliver,
 * zero area), with the counts in tiles. */
static void classify_triangles(const tsr_soup *soup, tsr_tiles *tiles, uint32_t *corners, int threads) {
  size_t nt = soup->n_triangles, n_rep = 0, n_zero = 0;
  #pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : n_rep, n_zero)
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t *tri = soup->triangles + 3 * t;
    uint32_t a = tiles->weld_of_vertex[tri[0]], b = tiles->weld_of_vertex[tri[1]], c = tiles->weld_of_vertex[tri[2]];
    corners[3 * t] = a, corners[3 * t + 1] = b, corners[3 * t + 2] = c;
    uint8_t f = 0;
    if (a == b || b == c || a == c) {
      f = TSR_DEGENERATE_REPEATED;
      if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] &&
          !is_zero_area(soup->positions + 3 * (size_t)tri[0], soup->positions + 3 * (size_t)tri[1],
                        soup->positions + 3 * (size_t)tri[2]))
        f |= TSR_DEGENERATE_SLIVER;
      ++n_rep;
    } else if (is_zero_area(soup->positions + 3 * (size_t)tri[0], soup->positions + 3 * (size_t)tri[1],
                            soup->positions + 3 * (size_t)tri[2])) {
      f = TSR_DEGENERATE_ZERO_AREA;
      ++n_zero;
    }
    tiles->degenerate[t] = f;
  }
  tiles->n_degenerate_repeated = n_rep;
  tiles->n_degenerate_zero_area = n_zero;
  tiles->n_degenerate = n_rep + n_zero;
}

/* attach[t]: the lowest non-degenerate edge neighbour of each degenerate triangle t (or, when
 * it collapsed to one welded vertex, the lowest triangle there); UINT32_MAX where none. */
static void attach_to_edge_neighbours(const tsr_tiles *tiles, const uint32_t *corners, const incidence *inc,
                                      int threads, uint32_t *attach) {
  size_t nt = tiles->n_triangles;
  #pragma omp parallel for num_threads(threads) schedule(dynamic, 4096)
  for (size_t t = 0; t < nt; ++t) {
    attach[t] = UINT32_MAX;
    if (!tiles->degenerate[t]) continue;
    for (int e = 0; e < 3; ++e) {
      uint32_t a = corners[3 * t + e], b = corners[3 * t + (e + 1) % 3];
      if (a == b) continue;
      for (size_t i = inc->offsets[a]; i < inc->offsets[a + 1]; ++i) {
        uint32_t u = inc->items[i];
        if (u < attach[t] && has_corner(corners, u, b)) attach[t] = u;
      }
    }
    /* collapsed to one welded vertex: no edge at all; the lowest triangle at that vertex */
    uint32_t a = corners[3 * t];
    if (attach[t] == UINT32_MAX && a == corners[3 * t + 1] && a == corners[3 * t + 2] && inc->offsets[a] < inc->offsets[a + 1])
      attach[t] = inc->items[inc->offsets[a]];
  }
}

/* Degenerate triangles with only degenerate edge neighbours follow the nearest attached
 * one (breadth-first from the attached ones, in index order: sequential, so the result does
 * not depend on the thread count): a sliver chain stays part of its tile, and each
 * degenerate triangle joins one tile only, so no chain ever merges two tiles. */
static int spread_attachment(const tsr_tiles *tiles, const uint32_t *corners, const incidence *dinc, uint32_t *attach) {
  size_t nt = tiles->n_triangles;
  uint32_t *queue = tsr_alloc_array(tiles->n_degenerate + 1, sizeof(uint32_t));
  if (!queue) return -1;
  size_t qh = 0, qt = 0;
  for (size_t t = 0; t < nt; ++t)
    if (tiles->degenerate[t] && attach[t] != UINT32_MAX) queue[qt++] = (uint32_t)t;
  while (qh < qt) {
    uint32_t t = queue[qh++];
    for (int e = 0; e < 3; ++e) {
      uint32_t a = corners[3 * (size_t)t + e], b = corners[3 * (size_t)t + (e + 1) % 3];
      if (a == b) continue;
      for (size_t i = dinc->offsets[a]; i < dinc->offsets[a + 1]; ++i) {
        uint32_t u = dinc->items[i];
        if (u != t && attach[u] == UINT32_MAX && has_corner(corners, u, b)) attach[u] = attach[t], queue[qt++] = u;
      }
    }
  }
  free(queue);
  return 0;
}

/* Joins each degenerate triangle to its attachment; unattached ones join their unattached
 * degenerate edge neighbours. */
static void join_degenerate(const tsr_tiles *tiles, const uint32_t *corners, const incidence *dinc,
                            const uint32_t *attach, uint32_t *parent) {
  size_t nt = tiles->n_triangles;
  for (size_t t = 0; t < nt; ++t) {
    if (!tiles->degenerate[t]) continue;
    if (attach[t] != UINT32_MAX) {
      cuf_union(parent, (uint32_t)t, attach[t]);
      continue;
    }
    for (int e = 0; e < 3; ++e) { /* unattached: join unattached degenerate edge neighbours */
      uint32_t a = corners[3 * t + e], b = corners[3 * t + (e + 1) % 3];
      if (a == b) continue;
      for (size_t i = dinc->offsets[a]; i < dinc->offsets[a + 1]; ++i) {
        uint32_t u = dinc->items[i];
        if (u != t && attach[u] == UINT32_MAX && has_corner(corners, u, b)) cuf_union(parent, (uint32_t)t, u);
      }
    }
  }
}

/* Degenerate triangles: attach to the lowest non-degenerate edge neighbour (inc lists the
 * non-degenerate triangles at each welded vertex). -1 when out of memory. */
static int join_degenerate_triangles(const tsr_tiles *tiles, const uint32_t *corners, const incidence *inc,
                                     int threads, uint32_t *parent) {
  size_t nt = tiles->n_triangles;
  uint32_t *attach = tsr_alloc_array(nt, sizeof(uint32_t));
  incidence dinc = {0};
  int rc = -1;
  if (attach && !build_incidence(corners, tiles->degenerate, 1, nt, tiles->n_welded_vertices, &dinc)) {
    attach_to_edge_neighbours(tiles, corners, inc, threads, attach);
    if (!spread_attachment(tiles, corners, &dinc, attach)) {
      join_degenerate(tiles, corners, &dinc, attach, parent);
      rc = 0;
    }
  }
  free(attach);
  free_incidence(&dinc);
  return rc;
}

/* Number tiles by their lowest triangle: roots are the smallest member of each set. Frees
 * parent. -1 when out of memory. */
static int number_tiles(tsr_tiles *tiles, uint32_t *parent) {
  size_t nt = tiles->n_triangles;
  tiles->tile_of_triangle = tsr_alloc_array(nt, sizeof(uint32_t));
  if (!tiles->tile_of_triangle) {
    free(parent);
    return -1;
  }
  size_t ntiles = 0;
  for (size_t t = 0; t < nt; ++t) {
    uint32_t r = cuf_find(parent, (uint32_t)t);
    if (r == t)
      tiles->tile_of_triangle[t] = (uint32_t)ntiles++;
    else
      tiles->tile_of_triangle[t] = tiles->tile_of_triangle[r]; /* r < t: already labelled */
  }
  free(parent);
  tiles->n_tiles = ntiles;
  tiles->tile_offsets = tsr_calloc_array(ntiles + 1, sizeof(size_t));
  tiles->tile_triangles = tsr_alloc_array(nt, sizeof(uint32_t));
  if (!tiles->tile_offsets || !tiles->tile_triangles) return -1;
  for (size_t t = 0; t < nt; ++t) tiles->tile_offsets[tiles->tile_of_triangle[t] + 1]++;
  for (size_t k = 0; k < ntiles; ++k) tiles->tile_offsets[k + 1] += tiles->tile_offsets[k];
  size_t *fill = tsr_alloc_array(ntiles, sizeof(size_t));
  if (!fill) return -1;
  memcpy(fill, tiles->tile_offsets, ntiles * sizeof(size_t));
  for (size_t t = 0; t < nt; ++t) tiles->tile_triangles[fill[tiles->tile_of_triangle[t]]++] = (uint32_t)t;
  free(fill);
  return 0;
}

/* Frees what tsr_tiles_build holds and reports running out of memory. */
static tsr_status tiles_out_of_memory(tsr_tiles *tiles, const char *name, tsr_error *err) {
  tsr_tiles_free(tiles);
  return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory for tiles", name);
}

tsr_status tsr_tiles_build(const tsr_soup *soup, const tsr_weld_options *options, tsr_tiles *tiles,
                           tsr_error *err) {
  tsr_weld_options opt = {0};
  if (options) opt = *options;
  memset(tiles, 0, sizeof *tiles);
  const char *name = soup->n_files ? soup->files[0] : "input";
  size_t nt = soup->n_triangles;
  if (nt == 0) return tsr_error_set(err, TSR_ERR_EMPTY, "%s: no triangles", name);
  if (nt > UINT32_MAX / 3) /* three edges a triangle, counted in 32 bits */
    return tsr_error_set(err, TSR_ERR_RANGE, "%s: too many triangles (%zu; at most %u)", name, nt, UINT32_MAX / 3);
  if (!isfinite(opt.tolerance) || opt.tolerance < 0)
    return tsr_error_set(err, TSR_ERR_NONFINITE, "weld tolerance must be a finite non-negative number");
  int threads = tsr_threads(opt.threads);
  double t0 = tsr_now();

  double mn[3], mx[3];
  tsr_soup_bounds(soup, mn, mx);
  double diag = sqrt(tsr_sq(mx[0] - mn[0]) + tsr_sq(mx[1] - mn[1]) + tsr_sq(mx[2] - mn[2]));
  double tol = weld_tolerance(soup, &opt, diag, threads);
  tiles->weld_tolerance = tol;
  tiles->diagonal = diag;
  tiles->n_triangles = nt;

  tiles->weld_of_vertex = tsr_alloc_array(soup->n_vertices, sizeof(uint32_t));
  if (!tiles->weld_of_vertex) return tiles_out_of_memory(tiles, name, err);
  tsr_status st = tsr_weld_vertices(soup->positions, soup->n_vertices, tol, threads, tiles->weld_of_vertex,
                                    &tiles->n_welded_vertices, err);
  if (st) {
    tsr_tiles_free(tiles);
    return st;
  }
  double t1 = tsr_now();
  tiles->time_weld_s = t1 - t0;
  /* allocated after the weld, whose scratch is the largest of the run (peak memory) */
  tiles->degenerate = tsr_alloc_array(nt, sizeof(uint8_t));
  uint32_t *corners = tsr_alloc_array(3 * nt, sizeof(uint32_t));
  if (!tiles->degenerate || !corners) {
    free(corners);
    return tiles_out_of_memory(tiles, name, err);
  }

  classify_triangles(soup, tiles, corners, threads);
  if (tiles->n_degenerate == nt) {
    free(corners);
    size_t n_rep = tiles->n_degenerate_repeated, n_zero = tiles->n_degenerate_zero_area;
    tsr_tiles_free(tiles);
    return tsr_error_set(err, TSR_ERR_EMPTY,
                         "%s: all %zu triangles are degenerate (%zu with repeated vertices, %zu with zero area)",
                         name, nt, n_rep, n_zero);
  }

  uint32_t *parent = tsr_alloc_array(nt, sizeof(uint32_t));
  if (!parent) {
    free(corners);
    return tiles_out_of_memory(tiles, name, err);
  }
  for (size_t t = 0; t < nt; ++t) parent[t] = (uint32_t)t;
  incidence inc = {0};
  if (join_edge_neighbours(corners, tiles->degenerate, nt, tiles->n_welded_vertices, threads, parent) ||
      (tiles->n_degenerate && build_incidence(corners, tiles->degenerate, 0, nt, tiles->n_welded_vertices, &inc)) ||
      (tiles->n_degenerate && join_degenerate_triangles(tiles, corners, &inc, threads, parent))) {
    free(parent), free(corners), free_incidence(&inc);
    return tiles_out_of_memory(tiles, name, err);
  }
  free_incidence(&inc);
  free(corners);

  if (number_tiles(tiles, parent)) return tiles_out_of_memory(tiles, name, err);
  tiles->time_connect_s = tsr_now() - t1;
  return TSR_OK;
}

void tsr_tiles_free(tsr_tiles *tiles) {
  if (!tiles) return;
  free(tiles->tile_of_triangle);
  free(tiles->tile_offsets);
  free(tiles->tile_triangles);
  free(tiles->weld_of_vertex);
  free(tiles->degenerate);
  free(tiles->info);
  memset(tiles, 0, sizeof *tiles);
}
