/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The matching of single tiles under an isometry (thesis §8.3.4, "Patterns generation", after
 * Mitra et al. 2006), used by the reference components and by the patterns' instance search.
 *
 * A tile x of class c is described by its centroid and its pose points: the class map M_x
 * applied to the orbit, under the representative's group, of one generic point at half the
 * representative's diagonal (finite groups up to 48 elements; an orbit is invariant under the
 * group, so the points do not depend on which of the tile's maps M_x is), or to the axis end
 * points c ± r u for revolution tiles and groups of more than 48 elements (both ends when the
 * group flips the axis), or the centroid alone for spherical tiles. An isometry carries x onto
 * y when x and y are of one class and every pose point of x lands within the tolerance on one of
 * y's. Candidates are found through a grid of centroids. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tile_matcher.h"
#include "util.h"
#include "vec3.h"

enum { MAX_ANCHOR_ORDER = 48 };

/* ---- context ----------------------------------------------------------------------------- */

static uint64_t cell_key_of(int64_t x, int64_t y, int64_t z) {
  return ((uint64_t)(x & 0x1fffff) << 42) | ((uint64_t)(y & 0x1fffff) << 21) | (uint64_t)(z & 0x1fffff);
}

static uint64_t key_of_tile(const double *centroid, double cell, uint32_t x) {
  const double *p = centroid + 3 * (size_t)x;
  return cell_key_of((int64_t)floor(p[0] / cell), (int64_t)floor(p[1] / cell), (int64_t)floor(p[2] / cell));
}

typedef struct keyed { uint64_t key; uint32_t tile; } keyed;
static int keyed_cmp(const void *a, const void *b) {
  const keyed *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return x->tile < y->tile ? -1 : x->tile > y->tile;
}

void tsr_tile_matcher_free(tsr_tile_matcher *c) {
  free(c->centroid);
  free(c->tol);
  free(c->pose_off);
  free(c->pose);
  free(c->axis_point);
  free(c->axis_point2);
  free(c->finite_anchor);
  free(c->class_order);
  free(c->mult_off);
  free(c->mult);
  free(c->class_off);
  free(c->class_tiles);
  free(c->adj_off);
  free(c->adj);
  free(c->cell_key);
  free(c->cell_start);
  free(c->cell_tiles);
  free(c->stamp);
  free((void *)c->cls);
  memset(c, 0, sizeof *c);
}

static int group_flips_axis(const tsr_symmetry *g) {
  if (!strcmp(g->group, "Dinfh")) return 1;
  if (g->continuous) return 0;
  for (size_t e = 0; e < g->n_elements; ++e) {
    double v[3];
    mat3_vec(g->elements[e].matrix, g->principal_axis, v);
    if (v[0] * g->principal_axis[0] + v[1] * g->principal_axis[1] + v[2] * g->principal_axis[2] < -0.5) return 1;
  }
  return 0;
}

/* Each tile's class, centroid and tolerance (factor x its own, *max_tol the largest), and the
 * tiles grouped by class. */
static int classes_and_tolerances(tsr_tile_matcher *c, uint32_t *cls, const tsr_tiles *tiles, const tsr_instancing *in,
                                  double factor, double *max_tol) {
  size_t n = c->n_tiles;
  for (size_t x = 0; x < n; ++x) {
    cls[x] = in->tiles[x].cls;
    memcpy(c->centroid + 3 * x, in->tiles[x].t, 3 * sizeof(double));
    double base = tsr_tile_tolerance(tiles, x, in->tolerance, in->floor, NULL);
    if (!(base > 0)) base = 1e-12 * (tiles->diagonal > 0 ? tiles->diagonal : 1);
    c->tol[x] = factor * base;
    if (c->tol[x] > *max_tol) *max_tol = c->tol[x];
    c->class_off[cls[x] + 1]++;
  }
  for (size_t k = 0; k < c->n_classes; ++k) c->class_off[k + 1] += c->class_off[k];
  size_t *fill = calloc(c->n_classes + 1, sizeof *fill);
  if (!fill) return -1;
  for (size_t x = 0; x < n; ++x) c->class_tiles[c->class_off[cls[x]] + fill[cls[x]]++] = (uint32_t)x;
  free(fill);
  return 0;
}

/* pose points: how many each tile has (pose_off), and the classes whose finite group anchors
 * them */
static int pose_layout(tsr_tile_matcher *c, const tsr_instancing *in) {
  size_t n = c->n_tiles, total = 0;
  for (size_t x = 0; x < n; ++x) {
    const tsr_symmetry *gr = &in->class_group[c->cls[x]];
    size_t np = 1;
    if (!gr->continuous && gr->n_elements >= 1 && gr->n_elements <= MAX_ANCHOR_ORDER) np = gr->n_elements;
    else if (gr->continuous != 2) np = group_flips_axis(gr) ? 2 : 1;
    c->pose_off[x] = total;
    total += np;
  }
  c->pose_off[n] = total;
  c->pose = malloc((3 * total + 1) * sizeof(double));
  if (!c->pose) return -1;
  for (size_t k = 0; k < c->n_classes; ++k) {
    const tsr_symmetry *gr = &in->class_group[k];
    if (!gr->continuous && gr->n_elements >= 1 && gr->n_elements <= MAX_ANCHOR_ORDER) {
      c->finite_anchor[k] = 1;
      c->class_order[k] = (int)gr->n_elements;
    }
  }
  return 0;
}

/* multiplication tables of the finite groups: pose_match's fast path predicts which pose point
   of y each pose point of x lands on */
static int multiplication_tables(tsr_tile_matcher *c, const tsr_instancing *in) {
  c->mult_off = calloc(c->n_classes + 1, sizeof *c->mult_off);
  if (!c->mult_off) return -1;
  for (size_t k = 0; k < c->n_classes; ++k)
    c->mult_off[k + 1] = c->mult_off[k] + (c->finite_anchor[k] ? (size_t)c->class_order[k] * (size_t)c->class_order[k] : 0);
  c->mult = malloc(c->mult_off[c->n_classes] + 1);
  if (!c->mult) return -1;
  for (size_t k = 0; k < c->n_classes; ++k) {
    if (!c->finite_anchor[k]) continue;
    const tsr_symmetry *gr = &in->class_group[k];
    size_t m = (size_t)c->class_order[k];
    int8_t *tab = c->mult + c->mult_off[k];
    for (size_t a = 0; a < m; ++a)
      for (size_t b = 0; b < m; ++b) {
        double P[9];
        mat3_mul(gr->elements[a].matrix, gr->elements[b].matrix, P);
        int found = -1;
        for (size_t e = 0; e < m && found < 0; ++e) {
          double d = 0;
          for (int i = 0; i < 9; ++i) d = fmax(d, fabs(P[i] - gr->elements[e].matrix[i]));
          if (d < 1e-6) found = (int)e;
        }
        tab[a * m + b] = (int8_t)found;
      }
  }
  return 0;
}

/* Each tile's pose points and axis end points (see the header comment). */
static void place_pose_points(tsr_tile_matcher *c, const tsr_tiles *tiles, const tsr_instancing *in) {
  for (size_t x = 0; x < c->n_tiles; ++x) {
    uint32_t k = c->cls[x];
    const tsr_symmetry *gr = &in->class_group[k];
    const tsr_tile_instance *ti = &in->tiles[x];
    uint32_t rep = in->class_rep[k];
    double r = 0.5 * dist3(tiles->info[rep].bbox_min, tiles->info[rep].bbox_max);
    double *P = c->pose + 3 * c->pose_off[x];
    double u[3] = {0, 0, 0};
    mat3_vec(ti->class_M, gr->principal_axis, u);
    for (int i = 0; i < 3; ++i) {
      c->axis_point[3 * x + i] = ti->t[i] + r * u[i];
      c->axis_point2[3 * x + i] = ti->t[i] - r * u[i];
    }
    if (c->finite_anchor[k]) {
      /* a generic point: no element of a finite point group fixes it */
      const double gp[3] = {0.2672612419124244 * r, 0.5345224838248488 * r, 0.8017837257372732 * r};
      for (size_t e = 0; e < gr->n_elements; ++e) {
        double v[3], w[3];
        mat3_vec(gr->elements[e].matrix, gp, v);
        mat3_vec(ti->class_M, v, w);
        for (int i = 0; i < 3; ++i) P[3 * e + i] = ti->t[i] + w[i];
      }
    } else if (gr->continuous == 2) {
      memcpy(P, ti->t, 3 * sizeof(double));
      memcpy(c->axis_point + 3 * x, ti->t, 3 * sizeof(double));
      memcpy(c->axis_point2 + 3 * x, ti->t, 3 * sizeof(double));
    } else {
      memcpy(P, c->axis_point + 3 * x, 3 * sizeof(double));
      if (c->pose_off[x + 1] - c->pose_off[x] == 2) memcpy(P + 3, c->axis_point2 + 3 * x, 3 * sizeof(double));
      else memcpy(c->axis_point2 + 3 * x, c->axis_point + 3 * x, 3 * sizeof(double));
    }
  }
}

/* adjacency: each tile's neighbours in g, sorted (CSR in adj_off, adj) */
static int adjacency(tsr_tile_matcher *c, const tsr_neighbour_graph *g) {
  size_t n = c->n_tiles;
  for (size_t e = 0; e < g->n_edges; ++e) {
    c->adj_off[g->edges[e][0] + 1]++;
    c->adj_off[g->edges[e][1] + 1]++;
  }
  for (size_t x = 0; x < n; ++x) c->adj_off[x + 1] += c->adj_off[x];
  c->adj = malloc((c->adj_off[n] + 1) * sizeof(uint32_t));
  size_t *fill = calloc(n + 1, sizeof *fill);
  if (!c->adj || !fill) {
    free(fill);
    return -1;
  }
  for (size_t e = 0; e < g->n_edges; ++e) { /* edges sorted by (a, b): lists come out sorted */
    uint32_t a = g->edges[e][0], b = g->edges[e][1];
    c->adj[c->adj_off[a] + fill[a]++] = b;
  }
  for (size_t e = 0; e < g->n_edges; ++e) {
    uint32_t a = g->edges[e][0], b = g->edges[e][1];
    c->adj[c->adj_off[b] + fill[b]++] = a;
  }
  free(fill);
  return 0;
}

/* centroid grid: cells of twice the largest tolerance, the tiles sorted by cell key */
static int centroid_grid(tsr_tile_matcher *c, const tsr_tiles *tiles, double max_tol) {
  size_t n = c->n_tiles;
  c->cell = 2 * max_tol > 0 ? 2 * max_tol : 1;
  if (tiles->diagonal > 0 && c->cell < tiles->diagonal * 1e-9) c->cell = tiles->diagonal * 1e-9;
  keyed *kk = malloc((n + 1) * sizeof *kk);
  if (!kk) return -1;
  for (size_t x = 0; x < n; ++x) kk[x] = (keyed){key_of_tile(c->centroid, c->cell, (uint32_t)x), (uint32_t)x};
  qsort(kk, n, sizeof *kk, keyed_cmp);
  c->cell_tiles = malloc((n + 1) * sizeof(uint32_t));
  c->cell_key = malloc((n + 1) * sizeof(uint64_t));
  c->cell_start = malloc((n + 2) * sizeof(size_t));
  if (!c->cell_tiles || !c->cell_key || !c->cell_start) {
    free(kk);
    return -1;
  }
  size_t m = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!i || kk[i].key != kk[i - 1].key) {
      c->cell_key[m] = kk[i].key;
      c->cell_start[m++] = i;
    }
    c->cell_tiles[i] = kk[i].tile;
  }
  c->cell_start[m] = n;
  c->n_cells = m;
  free(kk);
  return 0;
}

tsr_status tsr_tile_matcher_init(tsr_tile_matcher *c, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_neighbour_graph *g, double factor, tsr_error *err) {
  memset(c, 0, sizeof *c);
  size_t n = tiles->n_tiles;
  if (in->n_tiles != n || (g && g->n_tiles != n))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "patterns: tiles, instancing and graph sizes differ");
  if (!(factor > 0)) factor = 4;
  c->factor = factor;
  c->n_tiles = n;
  c->n_classes = in->n_classes;
  c->in = in;
  uint32_t *cls = malloc((n ? n : 1) * sizeof *cls);
  c->cls = cls;
  c->centroid = malloc((3 * n + 1) * sizeof *c->centroid);
  c->tol = malloc((n + 1) * sizeof *c->tol);
  c->axis_point = malloc((3 * n + 1) * sizeof(double));
  c->axis_point2 = malloc((3 * n + 1) * sizeof(double));
  c->finite_anchor = calloc(c->n_classes + 1, 1);
  c->class_order = calloc(c->n_classes + 1, sizeof(int));
  c->class_off = calloc(c->n_classes + 2, sizeof(size_t));
  c->class_tiles = malloc((n + 1) * sizeof(uint32_t));
  c->pose_off = calloc(n + 1, sizeof(size_t));
  c->adj_off = calloc(n + 2, sizeof(size_t));
  c->stamp = calloc(n + 1, sizeof(uint32_t));
  if (!cls || !c->centroid || !c->tol || !c->axis_point || !c->axis_point2 || !c->finite_anchor ||
      !c->class_order || !c->class_off || !c->class_tiles || !c->pose_off || !c->adj_off || !c->stamp)
    goto nomem;
  c->eps = in->tolerance; /* the lever arm of an anchor map adds ε per unit of distance */
  double max_tol = 0;
  if (classes_and_tolerances(c, cls, tiles, in, factor, &max_tol) || pose_layout(c, in) || multiplication_tables(c, in))
    goto nomem;
  place_pose_points(c, tiles, in);
  if ((g && adjacency(c, g)) || centroid_grid(c, tiles, max_tol)) goto nomem;
  return TSR_OK;
nomem:
  tsr_tile_matcher_free(c);
  return tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory for the matching context");
}

/* ---- matching ---------------------------------------------------------------------------- */

/* |a - b| <= tol, as dist3(a, b) <= tol computes it (the same sum, the square root taken only
   where the squares are too close to decide) */
static int within(const double a[3], const double b[3], double tol) {
  double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  double d2 = x * x + y * y + z * z, t2 = tol * tol;
  if (d2 > t2 * (1 + 1e-9)) return 0;
  if (d2 < t2 * (1 - 1e-9)) return 1;
  return sqrt(d2) <= tol;
}

/* Every pose point of x, mapped, lies within tol of one of y's. For a finite group the point of
   element e lands on y's point of h G_e when T carries x onto y (h found from the identity's
   point, the tables give the index): that point is tried first, the full scan follows only
   when it misses, so the answer is the scan's. */
int tsr_tile_matcher_pose_match(const tsr_tile_matcher *c, const double R[9], const double t[3], uint32_t x, uint32_t y,
                      double tol) {
  size_t nx = c->pose_off[x + 1] - c->pose_off[x], ny = c->pose_off[y + 1] - c->pose_off[y];
  if (nx != ny) return 0;
  const double *PX = c->pose + 3 * c->pose_off[x], *PY = c->pose + 3 * c->pose_off[y];
  uint32_t k = c->cls[x];
  const int8_t *tab = c->finite_anchor[k] && (size_t)c->class_order[k] == nx ? c->mult + c->mult_off[k] : NULL;
  size_t h = SIZE_MAX;
  for (size_t i = 0; i < nx; ++i) {
    double q[3];
    affine_apply(R, t, PX + 3 * i, q);
    if (tab && h != SIZE_MAX) {
      int j = tab[h * nx + i];
      if (j >= 0 && within(q, PY + 3 * (size_t)j, tol)) continue;
    }
    size_t j = 0;
    while (j < ny && !within(q, PY + 3 * j, tol)) ++j;
    if (j == ny) return 0;
    if (i == 0) h = j; /* element 0 is the identity: h = G_j */
  }
  return 1;
}

static size_t find_cell(const tsr_tile_matcher *c, uint64_t key) {
  size_t lo = 0, hi = c->n_cells;
  while (lo < hi) {
    size_t mid = (lo + hi) / 2;
    if (c->cell_key[mid] < key) lo = mid + 1;
    else hi = mid;
  }
  return lo < c->n_cells && c->cell_key[lo] == key ? lo : SIZE_MAX;
}

uint32_t tsr_tile_matcher_image(const tsr_tile_matcher *c, const double R[9], const double t[3], uint32_t x,
                              double lever, const uint8_t *used) {
  double p[3];
  affine_apply(R, t, c->centroid + 3 * (size_t)x, p);
  double tol = c->tol[x] + c->eps * lever;
  int64_t lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = (int64_t)floor((p[i] - tol) / c->cell);
    hi[i] = (int64_t)floor((p[i] + tol) / c->cell);
    if (hi[i] - lo[i] > 4) return UINT32_MAX; /* cannot happen with the cell at twice the largest tolerance
                                                 unless the lever is huge: refuse rather than scan */
  }
  uint32_t best = UINT32_MAX;
  for (int64_t a = lo[0]; a <= hi[0]; ++a)
    for (int64_t b = lo[1]; b <= hi[1]; ++b)
      for (int64_t d = lo[2]; d <= hi[2]; ++d) {
        size_t ci = find_cell(c, cell_key_of(a, b, d));
        if (ci == SIZE_MAX) continue;
        for (size_t i = c->cell_start[ci]; i < c->cell_start[ci + 1]; ++i) {
          uint32_t y = c->cell_tiles[i];
          if (y >= best || c->cls[y] != c->cls[x] || (used && used[y])) continue;
          if (!within(p, c->centroid + 3 * (size_t)y, tol)) continue;
          if (!tsr_tile_matcher_pose_match(c, R, t, x, y, tol)) continue;
          best = y;
        }
      }
  return best;
}
