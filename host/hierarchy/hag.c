/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The Hierarchical Assembly Graph from the pattern graph (thesis §9.1, §9.2.1, Definitions
 * 20-21, Fig. 9.4), made usable (§9.3: Property 9, the ray-tracing cost, Algorithm 7).
 *
 * Nodes: the root (the whole scene, frequency 1) and one node per σ-frequent *closed* pattern,
 * as the thesis builds its HAG from the frequent closed patterns (§9.2.1); a non-closed pattern
 * has the frequency of a pattern containing it, so its instances would only ever be
 * single-instantiated sub-instances of that pattern, which Algorithm 7 removes anyway.
 *
 * Candidate sub-instances of a node X: every instance of a smaller live pattern lying in X's
 * reference instance, listed by decreasing pattern size, so the arcs of the transitive
 * reduction (the largest sub-patterns) come first, then the other inclusions (§9.2.1 steps 1
 * and 2). The thesis marks an instance lying inside one already used as used (Fig. 9.4: the
 * chairs' legs are no arcs of the table holding the chairs); here that follows from the
 * non-overlap selection (an instance inside another overlaps it), so every one is listed and
 * the selection chooses: a sub-instance inside a candidate the selection drops (one of two
 * overlapping pairs of seats, Fig. 9.5) can still be used. Exact duplicates (a symmetric pattern
 * lists one instance per self-map, on the same tiles) are listed once.
 *
 * Losslessness (TSR_MATCH_MESH): every tile of a candidate is drawn as the child draws it (its
 * stored mesh under the composed map, following the child's own arcs) moved by the arc's map;
 * it must use the same stored mesh as the input tile and land on it: the composed linear part,
 * relative to the tile's own instancing map M_b, is G = M_b^T M', and G must map the stored mesh
 * onto itself as a mesh (tsr_mesh_match; the identity within the tolerance is the fast path)
 * with deviation(G) + |t' - t_b| + deviation(b) <= the tile's tolerance (max(ε x diagonal,
 * floor)), which bounds the distance of every rebuilt corner from the input corner. With
 * TSR_MATCH_SURFACE (one stored mesh per class) G must instead be a symmetry of the stored
 * surface (tsr_symmetry_fits at its vertices, both ways, within the budget left by the tile's
 * own d_A), or else the moved stored surface and the input tile are measured against each
 * other directly (every vertex of each within the tile's tolerance of the other's surface), so
 * the rebuilt surface lies within the tile's tolerance of the input surface (d_A at vertices).
 *
 * Nodes are computed children first (increasing size, the root last): candidates, their overlap
 * graph, the selection (hierarchy_cost.c), the cost C(P). Algorithm 7 then removes, in reverse
 * topological order, the first node of in-degree 1 (counted over the arcs of nodes reachable
 * from the root) and recomputes every node above it, until none is left; nodes no path reaches
 * are dropped. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hierarchy_internal.h"
#include "tessera/distance.h"
#include "tessera/hierarchy.h"
#include "util.h"
#include "vec3.h"

#define NONE UINT32_MAX

typedef struct work_node {
  int64_t pattern;        /* -1 root */
  size_t n_tiles;
  uint32_t *tiles;        /* sorted reference tiles (owned) */
  double n_poly;
  int alive;
  /* the last computation */
  size_t n_arcs;
  tsr_hierarchy_arc *arcs; /* child = work node index */
  double cost;
  int exact;
  double (*dM)[9];        /* per position: the map from its stored mesh to this node's frame */
  double (*dt)[3];
  uint32_t *dmesh;
  uint32_t *cover_arc;    /* per position: the arc drawing it, NONE for an own tile */
  uint32_t *cover_q;      /* per position under an arc: its position in the child */
  uint32_t *base_src;     /* per own position: the tile the base drawing draws (mesh mode: the
                             instances' most common mesh there), NONE for the reference tile */
  double (*base_S)[12];   /* its map into this node's frame (row-major 3x3, then the translation) */
  size_t n_own;
  size_t in_degree, n_paths, level;
  int reachable;
  /* variants (mesh mode), built top-down once the HAG is final */
  size_t n_var, cap_var;
  tsr_hierarchy_variant *var;
  uint64_t *var_hash;
  size_t n_commons;
  double variant_refs;    /* references of the further variants and their common groups */
  double thesis_cost;     /* C(P) of §9.3.2 on the reference tiles (no variants), < 0: = cost */
} work_node;

typedef struct anchor_entry {
  uint32_t node, instance;
} anchor_entry;

typedef struct hag_work {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  const tsr_patterns *pats;
  tsr_hierarchy_options opt;
  size_t n;               /* work nodes; order: increasing size, root last */
  work_node *nodes;
  size_t *anchor_off;     /* per tile: instances whose first tile it is */
  anchor_entry *anchors;
  uint32_t *pos;          /* per tile: position in the node being computed, NONE elsewhere */
  uint32_t *mis;          /* scratch: a candidate's positions its child's base drawing misses */
  double *tile_tol;               /* per tile: max(ε x its diagonal, floor) */
  tsr_mesh_index **mesh_index; /* per stored mesh, built on demand (mesh mode) */
  tsr_bvh *mesh_bvh;           /* per stored mesh, built on demand (surface mode) */
  /* per tile, built on demand by mesh_lands: the input tile's mesh centred on its centroid and
   * its index (mesh mode) */
  tsr_mesh_shape *tile_mesh;
  tsr_mesh_index **tile_index;
} hag_work;

/* Surface mode, measured directly: every vertex of the stored mesh under (M, t) within tol of
 * the input tile's surface and every input vertex within tol of the moved stored surface (the
 * tile's own map and the composed one may each sit up to the tolerance off a faceted tile's
 * continuous symmetry, which the bound through G counts twice). */
static int surface_lands(hag_work *w, uint32_t b, uint32_t mesh, const double M[9], const double t[3], double tol) {
  const tsr_tiles *T = w->tiles;
  const tsr_soup *soup = w->soup;
  const tsr_mesh_shape *S = &w->in->shapes[mesh];
  size_t lo = T->tile_offsets[b], n = T->tile_offsets[b + 1] - lo;
  tsr_bvh tb = {0};
  double *pts = tsr_alloc_array(9 * n + 3, sizeof *pts);
  int ok = 0;
  if (pts && !tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, T->tile_triangles + lo, n,
                            NULL, NULL, &tb, NULL)) {
    double A[12], inv[12];
    memcpy(A, M, 9 * sizeof *A);
    memcpy(A + 9, t, 3 * sizeof *A);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        memcpy(pts + 9 * i + 3 * c, soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)T->tile_triangles[lo + i] + c],
               3 * sizeof *pts);
    ok = tsr_transform_fits(&tb, S->positions, S->n_vertices, A, tol, 0) && !tsr_isometry_inverse(A, inv) &&
         tsr_transform_fits(&w->mesh_bvh[mesh], pts, 3 * n, inv, tol, 0);
  }
  tsr_bvh_free(&tb);
  free(pts);
  return ok;
}

/* Whether the tile b, drawn from stored mesh `mesh` by q = M p + t, lands on the input tile. */
/* Mesh mode, measured directly: the stored mesh under q = M p + t matched vertex by vertex
 * (and triangle by triangle, orientation included) with the input tile b, every corner within
 * tol. The test above bounds the same error by deviation(G) + |t - t_b| + deviation(b), the sum
 * of three errors that a file rounded to a few digits makes each a good part of the tolerance:
 * on such a file most arcs failed the bound although their drawn corners lay within it. */
static int mesh_lands(hag_work *w, uint32_t b, uint32_t mesh, const double M[9], const double t[3], double tol) {
  const tsr_mesh_shape *S = &w->in->shapes[mesh];
  const tsr_tile_instance *ti = &w->in->tiles[b];
  tsr_mesh_shape *B = &w->tile_mesh[b];
  if (!w->tile_index[b]) { /* B centred on the tile's centroid: the copy is matched under M, t - t_b */
    if (tsr_tile_mesh_shape(w->soup, w->tiles, b, ti->t, B, NULL)) return 0;
    if (tsr_mesh_index_build(B, fmax(tol, 1e-300), &w->tile_index[b], NULL)) {
      tsr_mesh_shape_free(B);
      return 0;
    }
  }
  if (S->n_triangles != B->n_triangles) return 0;
  /* q = M p + t against B's p_b - t_b: the copy placed by t - t_b in B's coordinates */
  double dt[3] = {t[0] - ti->t[0], t[1] - ti->t[1], t[2] - ti->t[2]};
  double d = tsr_mesh_match_placed(S, B, w->tile_index[b], M, dt, tol, NULL, NULL);
  return d >= 0 && d <= tol;
}

static int tile_lands(hag_work *w, uint32_t b, uint32_t mesh, const double M[9], const double t[3]) {
  const tsr_tile_instance *ti = &w->in->tiles[b];
  int surface = w->in->match == TSR_MATCH_SURFACE;
  if (mesh != ti->mesh) return 0;
  double tol = w->tile_tol[b];
  double dt = sqrt(tsr_sq(t[0] - ti->t[0]) + tsr_sq(t[1] - ti->t[1]) + tsr_sq(t[2] - ti->t[2]));
  /* what the tile's own map already spends: its mesh deviation, or (surface mode) its d_A */
  double budget = tol - dt - (surface ? fmax(ti->deviation, ti->distance) : ti->deviation);
  if (!(budget >= 0)) return !surface && mesh_lands(w, b, mesh, M, t, tol);
  /* G = M_b^T M: the composed map relative to the tile's own one */
  double Mbt[9], G[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Mbt[3 * i + j] = ti->M[3 * j + i];
  mat3_mul(Mbt, M, G);
  const tsr_mesh_shape *S = &w->in->shapes[mesh];
  double off = 0;
  for (int k = 0; k < 9; ++k) off += tsr_sq(G[k] - (k % 4 == 0 ? 1.0 : 0.0));
  if (sqrt(off) * S->radius <= budget) return 1; /* every vertex moves by at most |G - I| r */
  if (surface) { /* G must be a symmetry of the stored surface (two-sided, at its vertices) */
    if (!w->mesh_bvh[mesh].n_triangles &&
        tsr_bvh_build(S->positions, S->n_vertices, S->triangles, S->n_triangles, NULL, 0, NULL, NULL, &w->mesh_bvh[mesh], NULL))
      return 0;
    double A[12] = {G[0], G[1], G[2], G[3], G[4], G[5], G[6], G[7], G[8], 0, 0, 0};
    if (tsr_symmetry_fits(&w->mesh_bvh[mesh], S->positions, S->n_vertices, A, budget, 0)) return 1;
    return surface_lands(w, b, mesh, M, t, tol);
  }
  /* a symmetry of the stored mesh (a box placed by a different element of its group) */
  if (!w->mesh_index[mesh]) {
    if (tsr_mesh_index_build(S, fmax(tol, 1e-300), &w->mesh_index[mesh], NULL)) return 0;
  }
  double d = tsr_mesh_match(S, S, w->mesh_index[mesh], G, budget, NULL, NULL);
  if (d >= 0 && d <= budget) return 1;
  return mesh_lands(w, b, mesh, M, t, tol);
}

typedef struct candidate {
  uint32_t child, instance;
  uint32_t *slots;
  double n_poly;
} candidate;

static int candidate_order(const void *a, const void *b, void *ctx) {
  const candidate *x = a, *y = b;
  const hag_work *w = ctx;
  size_t nx = w->nodes[x->child].n_tiles, ny = w->nodes[y->child].n_tiles;
  if (nx != ny) return nx > ny ? -1 : 1;
  if (x->child != y->child) return x->child < y->child ? -1 : 1;
  return x->instance < y->instance ? -1 : x->instance > y->instance;
}

/* a portable stable sort of the small candidate lists (insertion into a merge sort) */
static void sort_candidates(candidate *c, size_t n, hag_work *w, candidate *tmp) {
  if (n < 2) return;
  size_t h = n / 2;
  sort_candidates(c, h, w, tmp);
  sort_candidates(c + h, n - h, w, tmp);
  size_t i = 0, j = h, k = 0;
  while (i < h && j < n) tmp[k++] = candidate_order(&c[j], &c[i], w) < 0 ? c[j++] : c[i++];
  while (i < h) tmp[k++] = c[i++];
  while (j < n) tmp[k++] = c[j++];
  memcpy(c, tmp, n * sizeof *c);
}

static void variants_free(work_node *X) {
  for (size_t v = 0; v < X->n_var; ++v) free(X->var[v].arc_variants), free(X->var[v].replaced);
  free(X->var), free(X->var_hash);
  X->var = NULL, X->var_hash = NULL, X->n_var = X->cap_var = 0;
}

static void node_clear(work_node *X) {
  for (size_t a = 0; a < X->n_arcs; ++a) free(X->arcs[a].slots);
  free(X->arcs);
  X->arcs = NULL;
  X->n_arcs = 0;
}

static tsr_status oom(tsr_error *err) { return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy: out of memory"); }

static int mesh_order(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return x < y ? -1 : x > y;
}

/* The stored mesh most of X's instances have at position p (ties: the reference tile's, then the
 * lowest); the root's is its tile's own. `m`: scratch of n_instances entries. */
static uint32_t majority_mesh(const hag_work *w, const work_node *X, size_t p, uint32_t *m) {
  uint32_t ref_mesh = w->in->tiles[X->tiles[p]].mesh;
  if (X->pattern < 0 || !m) return ref_mesh;
  const tsr_pattern *P = &w->pats->items[X->pattern];
  for (size_t r = 0; r < P->n_instances; ++r) m[r] = w->in->tiles[P->tiles[r * P->n_tiles + p]].mesh;
  qsort(m, P->n_instances, sizeof *m, mesh_order);
  uint32_t best = ref_mesh;
  size_t best_n = 0;
  for (size_t r = 0; r < P->n_instances; ++r) best_n += m[r] == ref_mesh;
  for (size_t r = 0, k; r < P->n_instances; r = k) {
    for (k = r; k < P->n_instances && m[k] == m[r]; ++k) {}
    if (k - r > best_n) best = m[r], best_n = k - r;
  }
  return best;
}

/* Mesh mode: each own position of a pattern node is drawn by the mesh most of the pattern's
 * instances store there (ties: the reference tile's, then the lowest mesh), taken from the first
 * instance that has it and carried into the node's frame by that instance's inverse map. A
 * re-meshed reference tile would otherwise make every other instance a variant. */
static void base_drawing(hag_work *w, work_node *X) {
  for (size_t p = 0; p < X->n_tiles; ++p) X->base_src[p] = NONE;
  if (X->pattern < 0 || w->in->match == TSR_MATCH_SURFACE) return;
  const tsr_pattern *P = &w->pats->items[X->pattern];
  uint32_t *m = tsr_alloc_array(P->n_instances + 1, sizeof *m);
  if (!m) return; /* the reference tiles then: still lossless, only costlier */
  for (size_t p = 0; p < X->n_tiles; ++p) {
    if (X->cover_arc[p] != NONE) continue;
    uint32_t ref_mesh = w->in->tiles[X->tiles[p]].mesh, best = majority_mesh(w, X, p, m);
    if (best == ref_mesh) continue;
    for (size_t r = 0; r < P->n_instances; ++r) {
      uint32_t tile = P->tiles[r * P->n_tiles + p];
      if (w->in->tiles[tile].mesh != best) continue;
      if (w->opt.proper_only && det3(P->rotation[r]) < 0) continue; /* its map would be improper */
      /* S = T_r^-1: the instance's tile, seen from the reference instance */
      const double *R = P->rotation[r], *t = P->translation[r];
      double *S = X->base_S[p];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) S[3 * i + j] = R[3 * j + i];
      mat3_vec(S, t, S + 9);
      for (int i = 0; i < 3; ++i) S[9 + i] = -S[9 + i];
      const tsr_tile_instance *ti = &w->in->tiles[tile];
      mat3_mul(S, ti->M, X->dM[p]);
      mat3_vec(S, ti->t, X->dt[p]);
      for (int i = 0; i < 3; ++i) X->dt[p][i] += S[9 + i];
      X->dmesh[p] = best;
      X->base_src[p] = tile;
      break;
    }
  }
  free(m);
}

/* The scratch of compute_node, shared by its steps. */
typedef struct node_work {
  candidate *c, *tmp; /* the candidates (c[0..nc)) and sort scratch */
  size_t nc, cap;
  uint32_t *major; /* per position, X's instances' most common mesh (made when first needed) */
  uint32_t *cover_head, *cover_next, *cover_cand; /* per position: list of kept candidates covering it */
  size_t n_cover, cover_cap;
  uint8_t *keep;
  uint32_t *kept_child;
  uint32_t *edges; /* the overlap graph, pairs of candidates */
  size_t ne, ecap;
  uint32_t *group, *child_of;
  double *npoly, *gcost;
  uint8_t *chosen;
} node_work;

/* nw->major: per position of X, the mesh most of its instances have there. */
static tsr_status majority_meshes(const hag_work *w, const work_node *X, node_work *nw, tsr_error *err) {
  nw->major = tsr_alloc_array(X->n_tiles + 1, sizeof *nw->major);
  uint32_t *scratch = tsr_alloc_array(w->pats->items[X->pattern].n_instances + 1, sizeof *scratch);
  if (!nw->major || !scratch) {
    free(scratch);
    return oom(err);
  }
  for (size_t q = 0; q < X->n_tiles; ++q) nw->major[q] = majority_mesh(w, X, q, scratch);
  free(scratch);
  return TSR_OK;
}

/* Instance r of child node y as a candidate of X when it lies inside X's reference (w->pos) and
 * lands losslessly (mesh mode: with its missed tiles drawn by a variant). */
static tsr_status try_candidate(hag_work *w, work_node *X, node_work *nw, uint32_t y, uint32_t r, tsr_error *err) {
  const work_node *Y = &w->nodes[y];
  if (!Y->alive || Y->n_tiles >= X->n_tiles) return TSR_OK;
  const tsr_pattern *P = &w->pats->items[Y->pattern];
  if (w->opt.proper_only && det3(P->rotation[r]) < 0) return TSR_OK; /* --mirrors copy: no improper arc */
  const uint32_t *it = P->tiles + (size_t)r * P->n_tiles;
  int inside = 1;
  for (size_t q = 0; q < P->n_tiles && inside; ++q) inside = w->pos[it[q]] != NONE;
  if (!inside) return TSR_OK;
  const double *R = P->rotation[r], *t = P->translation[r];
  /* mesh mode: a tile the child's base drawing does not reproduce is drawn by a variant
   * from the input tile's own stored mesh (lossless by construction), at a cost */
  int mesh_mode = w->in->match != TSR_MATCH_SURFACE;
  size_t n_mis = 0;
  for (size_t q = 0; q < P->n_tiles && (mesh_mode || !n_mis); ++q) {
    double M2[9], t2[3];
    mat3_mul(R, Y->dM[q], M2);
    mat3_vec(R, Y->dt[q], t2);
    for (int i = 0; i < 3; ++i) t2[i] += t[i];
    if (!tile_lands(w, it[q], Y->dmesh[q], M2, t2)) w->mis[n_mis++] = (uint32_t)q;
  }
  if (n_mis && !mesh_mode) return TSR_OK;
  if (tsr_grow((void **)&nw->c, &nw->cap, nw->nc + 1, sizeof *nw->c)) return oom(err);
  candidate *cd = &nw->c[nw->nc++];
  cd->child = y, cd->instance = r, cd->n_poly = 0;
  cd->slots = NULL; /* freed by the caller even when majority_meshes fails below */
  for (size_t q = 0; q < P->n_tiles; ++q) cd->n_poly += w->tiles->info[it[q]].n_triangles; /* n_i: its own triangles */
  /* The references the variant needs (its common group's USE, a copy and a map per
   * replaced own tile, an arc per level above a miss) are not charged here. Charged to n_i,
   * they raised C(child) at every level above (each parent pays them again through its
   * child's cost) until a child's instances no longer paid for it (drop_unpaid), and mesh
   * mode lost whole pattern levels that surface mode keeps: on 13 generated scenes with 20%
   * re-meshed copies, as few as 11 of 20 re-meshed tiles stayed under a pattern node (all
   * 20 in surface mode), and the exact cost was higher on 6, lower on 3 (at most 3.5%). The
   * variants are counted exactly once built (variant_costs). */
  /* a missed tile of another triangulation saves nothing under the arc where X, drawing it
   * as an own tile, would draw that very mesh (X's instances mostly have it there, or X is
   * the scene and the arc would draw nothing of the child's base): it is stored in the
   * variant instead */
  for (size_t j = 0; j < n_mis; ++j) {
    uint32_t b = it[w->mis[j]], mesh = w->in->tiles[b].mesh;
    if (mesh == Y->dmesh[w->mis[j]]) continue;
    if (X->pattern >= 0 && !nw->major) {
      tsr_status st = majority_meshes(w, X, nw, err);
      if (st) return st;
    }
    if (X->pattern < 0 ? n_mis == P->n_tiles : nw->major[w->pos[b]] == mesh) cd->n_poly -= w->tiles->info[b].n_triangles;
  }
  cd->slots = tsr_alloc_array(P->n_tiles, sizeof(uint32_t));
  if (!cd->slots) return oom(err);
  for (size_t q = 0; q < P->n_tiles; ++q) cd->slots[q] = w->pos[it[q]];
  return TSR_OK;
}

/* 2. one candidate per tile set: a symmetric pattern lists one instance per self-map; the kept
 * ones are compacted to the front (their index = the order used in the cover lists) */
static tsr_status one_candidate_per_tile_set(const hag_work *w, const work_node *X, node_work *nw, tsr_error *err) {
  candidate *c = nw->c;
  for (size_t p = 0; p < X->n_tiles; ++p) nw->cover_head[p] = NONE;
  size_t nk = 0;
  for (size_t i = 0; i < nw->nc; ++i) {
    size_t m = w->nodes[c[i].child].n_tiles;
    int used = 0;
    for (uint32_t e = nw->cover_head[c[i].slots[0]]; e != NONE && !used; e = nw->cover_next[e]) {
      uint32_t d = nw->cover_cand[e];
      if (nw->kept_child[d] != c[i].child) continue; /* same child, same size: contained = equal */
      int all = 1;
      for (size_t q = 1; q < m && all; ++q) {
        int found = 0;
        for (uint32_t f = nw->cover_head[c[i].slots[q]]; f != NONE && !found; f = nw->cover_next[f])
          found = nw->cover_cand[f] == d;
        all = found;
      }
      used = all;
    }
    if (used) continue;
    nw->keep[i] = 1;
    nw->kept_child[nk] = c[i].child;
    if (tsr_grow((void **)&nw->cover_next, &nw->cover_cap, nw->n_cover + m, sizeof *nw->cover_next) ||
        !(nw->cover_cand = realloc(nw->cover_cand, nw->cover_cap * sizeof *nw->cover_cand)))
      return oom(err);
    for (size_t q = 0; q < m; ++q) {
      uint32_t s = c[i].slots[q];
      nw->cover_cand[nw->n_cover] = (uint32_t)nk;
      nw->cover_next[nw->n_cover] = nw->cover_head[s];
      nw->cover_head[s] = (uint32_t)nw->n_cover++;
    }
    ++nk;
  }
  /* compact the kept candidates (their index = nk order used in the cover lists) */
  size_t j = 0;
  for (size_t i = 0; i < nw->nc; ++i) {
    if (nw->keep[i]) c[j++] = c[i];
    else free(c[i].slots);
  }
  nw->nc = j;
  return TSR_OK;
}

/* 3. the overlap graph: candidates sharing a tile */
static tsr_status overlap_graph(const work_node *X, node_work *nw, tsr_error *err) {
  for (size_t p = 0; p < X->n_tiles; ++p)
    for (uint32_t e = nw->cover_head[p]; e != NONE; e = nw->cover_next[e])
      for (uint32_t f = nw->cover_next[e]; f != NONE; f = nw->cover_next[f]) {
        if (tsr_grow((void **)&nw->edges, &nw->ecap, 2 * nw->ne + 2, sizeof *nw->edges)) return oom(err);
        nw->edges[2 * nw->ne] = nw->cover_cand[e], nw->edges[2 * nw->ne + 1] = nw->cover_cand[f], ++nw->ne;
      }
  return TSR_OK;
}

/* 4. selection (hierarchy_cost.c): nw->chosen, X's cost and exactness */
static tsr_status select_candidates(hag_work *w, work_node *X, node_work *nw, tsr_error *err) {
  size_t nc = nw->nc;
  const candidate *c = nw->c;
  nw->group = tsr_alloc_array(nc + 1, sizeof *nw->group);
  nw->child_of = tsr_alloc_array(nc + 1, sizeof *nw->child_of);
  nw->npoly = tsr_alloc_array(nc + 1, sizeof *nw->npoly);
  nw->gcost = tsr_alloc_array(nc + 1, sizeof *nw->gcost);
  nw->chosen = calloc(nc + 1, 1);
  if (!nw->group || !nw->child_of || !nw->npoly || !nw->gcost || !nw->chosen) return oom(err);
  size_t ng = 0;
  for (size_t i = 0; i < nc; ++i) {
    if (i == 0 || c[i].child != c[i - 1].child)
      nw->child_of[ng] = c[i].child, nw->gcost[ng] = w->nodes[c[i].child].cost, ++ng;
    nw->group[i] = (uint32_t)(ng - 1);
    nw->npoly[i] = c[i].n_poly;
  }
  tsr_hag_problem prob = {.n = nc, .n_poly = nw->npoly, .group = nw->group, .n_groups = ng, .group_cost = nw->gcost,
                          .edges = nw->edges, .n_edges = nw->ne, .ref_cost = w->opt.ref_cost};
  int exact = 1;
  tsr_status st = tsr_hag_choose(&prob, w->opt.selection, &w->opt.mis, nw->chosen, &exact, err);
  if (st) return st;
  X->exact = exact;
  X->cost = tsr_hag_cost(&prob, X->n_poly, nw->chosen);
  return TSR_OK;
}

/* 5. arcs, and the drawn map of every position */
static tsr_status arcs_and_drawn_maps(hag_work *w, work_node *X, node_work *nw, tsr_error *err) {
  candidate *c = nw->c;
  size_t na = 0;
  for (size_t i = 0; i < nw->nc; ++i) na += nw->chosen[i] != 0;
  X->arcs = calloc(na + 1, sizeof *X->arcs);
  if (!X->arcs) return oom(err);
  for (size_t p = 0; p < X->n_tiles; ++p) {
    const tsr_tile_instance *ti = &w->in->tiles[X->tiles[p]];
    memcpy(X->dM[p], ti->M, sizeof X->dM[p]);
    memcpy(X->dt[p], ti->t, sizeof X->dt[p]);
    X->dmesh[p] = ti->mesh;
    X->cover_arc[p] = NONE;
    X->cover_q[p] = 0;
  }
  for (size_t i = 0; i < nw->nc; ++i) {
    if (!nw->chosen[i]) continue;
    const work_node *Y = &w->nodes[c[i].child];
    const tsr_pattern *P = &w->pats->items[Y->pattern];
    tsr_hierarchy_arc *a = &X->arcs[X->n_arcs++];
    a->child = c[i].child;
    a->instance = c[i].instance;
    memcpy(a->M, P->rotation[c[i].instance], sizeof a->M);
    memcpy(a->t, P->translation[c[i].instance], sizeof a->t);
    a->slots = c[i].slots;
    c[i].slots = NULL;
    for (size_t q = 0; q < Y->n_tiles; ++q) {
      uint32_t s = a->slots[q];
      mat3_mul(a->M, Y->dM[q], X->dM[s]);
      mat3_vec(a->M, Y->dt[q], X->dt[s]);
      for (int k = 0; k < 3; ++k) X->dt[s][k] += a->t[k];
      X->dmesh[s] = Y->dmesh[q];
      X->cover_arc[s] = (uint32_t)(X->n_arcs - 1);
      X->cover_q[s] = (uint32_t)q;
    }
  }
  X->n_own = 0;
  for (size_t p = 0; p < X->n_tiles; ++p) X->n_own += X->cover_arc[p] == NONE;
  base_drawing(w, X);
  return TSR_OK;
}

/* Candidates, selection, arcs, drawn maps and cost of node x (its children computed). */
static tsr_status compute_node(hag_work *w, size_t x, tsr_error *err) {
  work_node *X = &w->nodes[x];
  node_clear(X);
  for (size_t p = 0; p < X->n_tiles; ++p) w->pos[X->tiles[p]] = (uint32_t)p;
  node_work nw = {0};
  tsr_status st = TSR_OK;
  /* 1. every instance of a smaller live pattern inside X's reference that lands losslessly */
  for (size_t p = 0; p < X->n_tiles && !st; ++p) {
    uint32_t tile = X->tiles[p];
    for (size_t k = w->anchor_off[tile]; k < w->anchor_off[tile + 1] && !st; ++k)
      st = try_candidate(w, X, &nw, w->anchors[k].node, w->anchors[k].instance, err);
  }
  for (size_t p = 0; p < X->n_tiles; ++p) w->pos[X->tiles[p]] = NONE;
  if (st) goto done;
  nw.tmp = tsr_alloc_array(nw.nc + 1, sizeof *nw.tmp);
  nw.cover_head = tsr_alloc_array(X->n_tiles + 1, sizeof *nw.cover_head);
  nw.keep = calloc(nw.nc + 1, 1);
  nw.kept_child = tsr_alloc_array(nw.nc + 1, sizeof *nw.kept_child);
  if (!nw.tmp || !nw.cover_head || !nw.keep || !nw.kept_child) {
    st = oom(err);
    goto done;
  }
  sort_candidates(nw.c, nw.nc, w, nw.tmp);
  st = one_candidate_per_tile_set(w, X, &nw, err);
  if (!st) st = overlap_graph(X, &nw, err);
  if (!st) st = select_candidates(w, X, &nw, err);
  if (!st) st = arcs_and_drawn_maps(w, X, &nw, err);
done:
  free(nw.major);
  for (size_t i = 0; i < nw.nc; ++i) free(nw.c[i].slots);
  free(nw.c), free(nw.tmp), free(nw.cover_head), free(nw.cover_next), free(nw.cover_cand), free(nw.edges);
  free(nw.group), free(nw.child_of), free(nw.npoly), free(nw.gcost), free(nw.chosen), free(nw.keep), free(nw.kept_child);
  return st;
}

/* in-degree (arcs from reachable nodes), paths and levels; nodes ordered children first */
static void reach(hag_work *w) {
  for (size_t i = 0; i < w->n; ++i) w->nodes[i].in_degree = 0, w->nodes[i].n_paths = 0, w->nodes[i].reachable = 0;
  work_node *root = &w->nodes[w->n - 1];
  root->reachable = 1, root->n_paths = 1;
  for (size_t i = w->n; i-- > 0;) {
    work_node *X = &w->nodes[i];
    if (!X->reachable) continue;
    for (size_t a = 0; a < X->n_arcs; ++a) {
      work_node *Y = &w->nodes[X->arcs[a].child];
      Y->reachable = 1;
      Y->in_degree++;
      Y->n_paths += X->n_paths;
    }
  }
  for (size_t i = 0; i < w->n; ++i) {
    work_node *X = &w->nodes[i];
    X->level = 1;
    for (size_t a = 0; a < X->n_arcs; ++a) {
      size_t l = w->nodes[X->arcs[a].child].level + 1;
      if (l > X->level) X->level = l;
    }
  }
}

/* ---- variants (mesh mode): built top-down along every path once the HAG is final ---------- */

static uint64_t hash_mix(uint64_t h, uint64_t x) {
  h ^= x + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
  return h * 0xBF58476D1CE4E5B9ull;
}

/* the composition (A, a) o (M, t): x -> A (M x + t) + a */
static void compose_map(const double A[9], const double a[3], const double M[9], const double t[3], double AM[9], double c[3]) {
  mat3_mul(A, M, AM);
  mat3_vec(A, t, c);
  for (int i = 0; i < 3; ++i) c[i] += a[i];
}

/* the inverse of an isometry (A, a): (A^T, -A^T a) */
static void invert_map(const double A[9], const double a[3], double Ai[9], double ai[3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Ai[3 * i + j] = A[3 * j + i];
  mat3_vec(Ai, a, ai);
  for (int i = 0; i < 3; ++i) ai[i] = -ai[i];
}

/* whether the drawing of tile `src` (its stored mesh under its isometry), moved by (S, s) into the
 * node's frame and by the path map (A, a) to world, lands on input tile b */
static int drawing_lands(hag_work *w, uint32_t b, uint32_t src, const double S[9], const double s[3], const double A[9],
                         const double a[3]) {
  const tsr_tile_instance *ts = &w->in->tiles[src];
  double AS[9], as[3], M[9], t[3];
  compose_map(A, a, S, s, AS, as);
  compose_map(AS, as, ts->M, ts->t, M, t);
  return tile_lands(w, b, ts->mesh, M, t);
}

/* The variant of node x that draws the instance whose position p stands for input tile
 * input[p], placed by the path map (A, a): found among the variants built so far, or added.
 * A position whose reference tile lands on its input tile is drawn by it (so identical instances
 * share the base); one that does not is drawn from the input tile's stored mesh, through that
 * mesh's stored tile, by the map that puts it where the input tile is. Returns the variant index,
 * or NONE when out of memory. */
static uint32_t resolve_variant(hag_work *w, uint32_t x, const uint32_t *input, const double A[9], const double a[3], size_t depth) {
  work_node *X = &w->nodes[x];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  uint32_t *arc_var = tsr_alloc_array(X->n_arcs + 1, sizeof *arc_var);
  tsr_hierarchy_replacement *rep = tsr_alloc_array(X->n_own + 1, sizeof *rep);
  uint32_t result = NONE;
  if (!arc_var || !rep || depth > w->n) goto done;
  for (size_t k = 0; k < X->n_arcs; ++k) {
    const tsr_hierarchy_arc *arc = &X->arcs[k];
    const work_node *C = &w->nodes[arc->child];
    uint32_t *child_input = tsr_alloc_array(C->n_tiles + 1, sizeof *child_input);
    if (!child_input) goto done;
    for (size_t q = 0; q < C->n_tiles; ++q) child_input[q] = input[arc->slots[q]];
    double A2[9], a2[3];
    compose_map(A, a, arc->M, arc->t, A2, a2);
    arc_var[k] = resolve_variant(w, arc->child, child_input, A2, a2, depth + 1);
    free(child_input);
    if (arc_var[k] == NONE) goto done;
  }
  size_t n_rep = 0;
  uint64_t hash = hash_mix(0, X->n_arcs);
  for (size_t k = 0; k < X->n_arcs; ++k) hash = hash_mix(hash, arc_var[k]);
  for (size_t p = 0; p < X->n_tiles; ++p) {
    if (X->cover_arc[p] != NONE) continue;
    uint32_t b = input[p];
    if (X->base_src[p] != NONE) { /* the base draws another instance's tile here */
      const double *S = X->base_S[p];
      if (drawing_lands(w, b, X->base_src[p], S, S + 9, A, a)) {
        tsr_hierarchy_replacement *r = &rep[n_rep++];
        r->position = (uint32_t)p, r->tile = X->base_src[p];
        memcpy(r->M, S, sizeof r->M), memcpy(r->t, S + 9, sizeof r->t);
        hash = hash_mix(hash, ((uint64_t)p << 32) | w->in->tiles[r->tile].mesh);
        continue;
      }
    } else if (drawing_lands(w, b, X->tiles[p], I, zero, A, a)) {
      continue;
    }
    /* drawn from b's stored mesh through the tile that stores it: S = A^-1 T_b T_src^-1 */
    uint32_t mesh = w->in->tiles[b].mesh, src = w->in->meshes[mesh].tile;
    const tsr_tile_instance *tb = &w->in->tiles[b], *ts = &w->in->tiles[src];
    double Ai[9], ai[3], Si[9], si[3], U[9], u[3];
    invert_map(A, a, Ai, ai);
    invert_map(ts->M, ts->t, Si, si);
    compose_map(Ai, ai, tb->M, tb->t, U, u);
    tsr_hierarchy_replacement *r = &rep[n_rep++];
    r->position = (uint32_t)p, r->tile = src;
    compose_map(U, u, Si, si, r->M, r->t);
    hash = hash_mix(hash, ((uint64_t)p << 32) | mesh);
  }
  /* an existing variant with the same structure whose replacements land here too */
  for (size_t v = 0; v < X->n_var && result == NONE; ++v) {
    const tsr_hierarchy_variant *V = &X->var[v];
    if (X->var_hash[v] != hash || V->n_replaced != n_rep) continue;
    int same = !X->n_arcs || !memcmp(V->arc_variants, arc_var, X->n_arcs * sizeof *arc_var);
    for (size_t j = 0; j < n_rep && same; ++j) {
      const tsr_hierarchy_replacement *r = &V->replaced[j];
      same = r->position == rep[j].position && w->in->tiles[r->tile].mesh == w->in->tiles[rep[j].tile].mesh &&
             drawing_lands(w, input[r->position], r->tile, r->M, r->t, A, a);
    }
    if (same) result = (uint32_t)v;
  }
  if (result == NONE) {
    if (tsr_grow((void **)&X->var, &X->cap_var, X->n_var + 1, sizeof *X->var) ||
        !(X->var_hash = realloc(X->var_hash, X->cap_var * sizeof *X->var_hash)))
      goto done;
    tsr_hierarchy_variant *V = &X->var[X->n_var];
    V->arc_variants = arc_var, arc_var = NULL;
    V->n_replaced = n_rep;
    V->replaced = rep, rep = NULL;
    V->n_paths = 0;
    X->var_hash[X->n_var] = hash;
    result = (uint32_t)X->n_var++;
  }
  X->var[result].n_paths++;
done:
  free(arc_var), free(rep);
  return result;
}

/* The variants of every reachable node: variant 0 is the base (reference tiles, children's
 * variant 0), then whatever the paths from the root need, in depth-first order. */
static tsr_status build_variants(hag_work *w, tsr_error *err) {
  for (size_t i = 0; i < w->n; ++i) {
    work_node *X = &w->nodes[i];
    variants_free(X);
    /* the root's single path builds its one variant (its arcs may draw any child variant) */
    if (!X->reachable || i + 1 == w->n) continue;
    X->var = calloc(1, sizeof *X->var);
    X->var_hash = calloc(1, sizeof *X->var_hash);
    if (!X->var || !X->var_hash) return oom(err);
    X->var[0].arc_variants = calloc(X->n_arcs + 1, sizeof(uint32_t));
    X->var[0].replaced = calloc(X->n_own + 1, sizeof *X->var[0].replaced);
    if (!X->var[0].arc_variants || !X->var[0].replaced) return oom(err);
    X->n_var = X->cap_var = 1;
    uint64_t hash = hash_mix(0, X->n_arcs);
    for (size_t k = 0; k < X->n_arcs; ++k) hash = hash_mix(hash, 0);
    for (size_t p = 0; p < X->n_tiles; ++p) { /* the base drawing's own positions from other tiles */
      if (X->cover_arc[p] != NONE || X->base_src[p] == NONE) continue;
      tsr_hierarchy_replacement *r = &X->var[0].replaced[X->var[0].n_replaced++];
      r->position = (uint32_t)p, r->tile = X->base_src[p];
      memcpy(r->M, X->base_S[p], sizeof r->M), memcpy(r->t, X->base_S[p] + 9, sizeof r->t);
      hash = hash_mix(hash, ((uint64_t)p << 32) | w->in->tiles[r->tile].mesh);
    }
    X->var_hash[0] = hash;
  }
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  work_node *R = &w->nodes[w->n - 1];
  if (w->in->match == TSR_MATCH_SURFACE) { /* no replacements: every path draws variant 0 */
    R->var = calloc(1, sizeof *R->var);
    if (!R->var || !(R->var[0].arc_variants = calloc(R->n_arcs + 1, sizeof(uint32_t)))) return oom(err);
    R->n_var = R->cap_var = 1;
    for (size_t i = 0; i < w->n; ++i)
      if (w->nodes[i].reachable) w->nodes[i].var[0].n_paths = w->nodes[i].n_paths;
    return TSR_OK;
  }
  uint32_t v = resolve_variant(w, (uint32_t)(w->n - 1), R->tiles, I, zero, 0);
  if (v == NONE) return oom(err);
  if (R->var[0].n_replaced) /* the root's reference is the scene: its own tiles are the input tiles */
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: the scene's own drawing does not land on its own tiles");
  return TSR_OK;
}

/* The parts (own positions in increasing order, then arcs) variant v of X draws otherwise than
 * variant 0: differs[0..n_own + n_arcs); returns how many. Replacements compare exactly. */
static size_t variant_differs(const work_node *X, size_t v, uint8_t *differs) {
  const tsr_hierarchy_variant *V = &X->var[v], *B = &X->var[0];
  size_t n = 0, k = 0, i = 0, j = 0;
  for (size_t p = 0; p < X->n_tiles; ++p) {
    if (X->cover_arc[p] != NONE) continue;
    const tsr_hierarchy_replacement *a = NULL, *b = NULL;
    while (i < V->n_replaced && V->replaced[i].position < p) ++i;
    while (j < B->n_replaced && B->replaced[j].position < p) ++j;
    if (i < V->n_replaced && V->replaced[i].position == p) a = &V->replaced[i];
    if (j < B->n_replaced && B->replaced[j].position == p) b = &B->replaced[j];
    int d = (!a || !b) ? a != b : (a->tile != b->tile || memcmp(a->M, b->M, sizeof a->M) || memcmp(a->t, b->t, sizeof a->t));
    differs[k++] = (uint8_t)d;
    n += (size_t)d;
  }
  for (size_t a = 0; a < X->n_arcs; ++a) {
    int d = V->arc_variants[a] != B->arc_variants[a];
    differs[k++] = (uint8_t)d;
    n += (size_t)d;
  }
  return n;
}

/* Variants >= 1 with the same differing parts share one common group (variant 0's other parts). */
static tsr_status assign_commons(hag_work *w, tsr_error *err) {
  for (size_t i = 0; i < w->n; ++i) {
    work_node *X = &w->nodes[i];
    X->n_commons = 0;
    if (X->n_var) X->var[0].common = NONE;
    if (X->n_var < 2) continue;
    size_t m = X->n_own + X->n_arcs;
    uint8_t *sig = tsr_alloc_array((X->n_var + 1) * (m + 1), 1);
    uint64_t *sig_hash = tsr_alloc_array(X->n_var + 1, sizeof *sig_hash);
    uint32_t *first = tsr_alloc_array(X->n_var + 1, sizeof *first); /* per common: its first variant */
    if (!sig || !sig_hash || !first) {
      free(sig), free(sig_hash), free(first);
      return oom(err);
    }
    for (size_t v = 1; v < X->n_var; ++v) {
      uint8_t *d = sig + v * (m + 1);
      variant_differs(X, v, d);
      uint64_t h = hash_mix(0, m);
      for (size_t k = 0; k < m; ++k) h = hash_mix(h, d[k]);
      sig_hash[v] = h;
      uint32_t c = NONE;
      for (size_t e = 0; e < X->n_commons && c == NONE; ++e) {
        uint32_t u = first[e];
        if (sig_hash[u] == h && !memcmp(sig + (size_t)u * (m + 1), d, m)) c = (uint32_t)e;
      }
      if (c == NONE) c = (uint32_t)X->n_commons, first[X->n_commons++] = (uint32_t)v;
      X->var[v].common = c;
    }
    free(sig), free(sig_hash), free(first);
  }
  return TSR_OK;
}

/* The exact costs once the variants are known (children first). C(P) of §9.3.2 on the base
 * drawing (own tiles' triangles, C_ref per arc, each child's C once), plus the further variants
 * of P and of every node below it, each counted once (a variant is stored once, however many
 * parents reach it): C_ref per reference of its group (own tiles, replacement maps, arcs) and the
 * triangles of each stored mesh a replacement draws that is not its position's base mesh, once
 * in the whole hierarchy (each distinct triangulation is stored once). */
static tsr_status variant_costs(hag_work *w, tsr_error *err) {
  int any = 0; /* without further variants the selection's costs are exact (and kept bit for bit) */
  for (size_t i = 0; i < w->n; ++i) {
    if (w->nodes[i].n_var) any |= w->nodes[i].var[0].n_replaced > 0;
    for (size_t v = 1; v < w->nodes[i].n_var; ++v) any |= w->nodes[i].var[v].n_paths > 0;
  }
  if (!any) return TSR_OK;
  uint8_t *mesh_seen = calloc(w->in->n_meshes + 1, 1), *child_seen = calloc(w->n + 1, 1), *below = calloc(w->n + 1, 1);
  double *base = calloc(w->n + 1, sizeof *base), *extra = calloc(w->n + 1, sizeof *extra);
  double *thesis = calloc(w->n + 1, sizeof *thesis);
  tsr_status st = TSR_OK;
  if (!mesh_seen || !child_seen || !below || !base || !extra || !thesis) {
    st = oom(err);
    goto done;
  }
  for (size_t i = 0; i < w->n; ++i) {
    work_node *X = &w->nodes[i];
    if (!X->reachable) continue;
    double c = 0;
    for (size_t p = 0; p < X->n_tiles; ++p) /* the base drawing's own tiles */
      if (X->cover_arc[p] == NONE)
        c += (double)w->tiles->info[X->base_src[p] != NONE ? X->base_src[p] : X->tiles[p]].n_triangles;
    c += w->opt.ref_cost * (double)(X->n_arcs + (X->n_var ? X->var[0].n_replaced : 0)); /* arcs, base replacement maps */
    double th = w->opt.ref_cost * (double)X->n_arcs; /* the same on the reference tiles */
    for (size_t p = 0; p < X->n_tiles; ++p)
      if (X->cover_arc[p] == NONE) th += (double)w->tiles->info[X->tiles[p]].n_triangles;
    for (size_t k = 0; k < X->n_arcs; ++k)
      if (!child_seen[X->arcs[k].child])
        child_seen[X->arcs[k].child] = 1, c += base[X->arcs[k].child], th += thesis[X->arcs[k].child];
    for (size_t k = 0; k < X->n_arcs; ++k) child_seen[X->arcs[k].child] = 0;
    base[i] = c;
    thesis[i] = th;
    X->thesis_cost = th;
    /* further variants: a USE of the common group, then the differing parts (an own tile, with
     * the map of its replacement where it has one; an arc); each common group once */
    double refs = 0, e = 0;
    size_t m = X->n_own + X->n_arcs;
    uint8_t *d = X->n_var > 1 ? tsr_alloc_array(m + 1, 1) : NULL, *common_done = X->n_commons ? calloc(X->n_commons, 1) : NULL;
    if ((X->n_var > 1 && !d) || (X->n_commons && !common_done)) {
      free(d), free(common_done);
      st = oom(err);
      goto done;
    }
    for (size_t v = 1; v < X->n_var; ++v) {
      const tsr_hierarchy_variant *V = &X->var[v];
      if (!V->n_paths) continue;
      size_t nd = variant_differs(X, v, d), k = 0, own_rep = 0, own_rep0 = 0;
      for (size_t j = 0, p = 0; p < X->n_tiles; ++p) { /* replacement maps among the own parts */
        if (X->cover_arc[p] != NONE) continue;
        while (j < V->n_replaced && V->replaced[j].position < p) ++j;
        int has = j < V->n_replaced && V->replaced[j].position == p, has0 = 0;
        for (size_t q = 0; q < X->var[0].n_replaced && !has0; ++q) has0 = X->var[0].replaced[q].position == p;
        if (d[k]) own_rep += (size_t)has;
        else own_rep0 += (size_t)has0;
        ++k;
      }
      refs += (double)(nd + own_rep + (nd < m ? 1 : 0));
      if (nd < m && !common_done[V->common]) common_done[V->common] = 1, refs += (double)(m - nd + own_rep0);
      for (size_t j = 0; j < V->n_replaced; ++j) {
        const tsr_hierarchy_replacement *r = &V->replaced[j];
        uint32_t mesh = w->in->tiles[r->tile].mesh;
        if (mesh != X->dmesh[r->position] && !mesh_seen[mesh])
          mesh_seen[mesh] = 1, e += (double)w->tiles->info[r->tile].n_triangles;
      }
    }
    free(d), free(common_done);
    X->variant_refs = refs;
    extra[i] = e + w->opt.ref_cost * refs;
  }
  for (size_t i = 0; i < w->n; ++i) {
    work_node *X = &w->nodes[i];
    if (!X->reachable) continue;
    /* the nodes below X (children have lower indices): marked from X down */
    memset(below, 0, w->n);
    below[i] = 1;
    double e = 0;
    for (size_t k = i + 1; k-- > 0;) {
      if (!below[k]) continue;
      e += extra[k];
      for (size_t a = 0; a < w->nodes[k].n_arcs; ++a) below[w->nodes[k].arcs[a].child] = 1;
    }
    X->cost = base[i] + e;
  }
done:
  free(mesh_seen), free(child_seen), free(below), free(base), free(extra), free(thesis);
  return st;
}

static void work_free(hag_work *w) {
  for (size_t i = 0; i < w->n; ++i) {
    node_clear(&w->nodes[i]);
    free(w->nodes[i].tiles), free(w->nodes[i].dM), free(w->nodes[i].dt), free(w->nodes[i].dmesh);
    free(w->nodes[i].cover_arc), free(w->nodes[i].cover_q), free(w->nodes[i].base_src), free(w->nodes[i].base_S);
    variants_free(&w->nodes[i]);
  }
  free(w->nodes);
  free(w->anchor_off), free(w->anchors), free(w->pos), free(w->mis), free(w->tile_tol);
  if (w->mesh_index)
    for (size_t m = 0; m < w->in->n_meshes; ++m) tsr_mesh_index_free(w->mesh_index[m]);
  free(w->mesh_index);
  if (w->tile_index)
    for (size_t k = 0; k < w->in->n_tiles; ++k)
      if (w->tile_index[k]) tsr_mesh_index_free(w->tile_index[k]), tsr_mesh_shape_free(&w->tile_mesh[k]);
  free(w->tile_index), free(w->tile_mesh);
  if (w->mesh_bvh)
    for (size_t m = 0; m < w->in->n_meshes; ++m) tsr_bvh_free(&w->mesh_bvh[m]);
  free(w->mesh_bvh);
}

static int node_size_order(const void *a, const void *b, void *ctx) {
  const hag_work *w = ctx;
  const work_node *x = a, *y = b;
  (void)w;
  if (x->pattern < 0 || y->pattern < 0) return (x->pattern < 0) - (y->pattern < 0);
  if (x->n_tiles != y->n_tiles) return x->n_tiles < y->n_tiles ? -1 : 1;
  return x->pattern < y->pattern ? -1 : x->pattern > y->pattern;
}

static void sort_nodes(work_node *v, size_t n, hag_work *w) {
  for (size_t i = 1; i < n; ++i) { /* insertion sort: patterns are few */
    work_node x = v[i];
    size_t j = i;
    while (j > 0 && node_size_order(&v[j - 1], &x, w) > 0) v[j] = v[j - 1], --j;
    v[j] = x;
  }
}

static tsr_status export_result(hag_work *w, tsr_hierarchy *out, tsr_error *err) {
  /* output order: root, then reachable nodes by decreasing size (parents before children) */
  uint32_t *index_of = tsr_alloc_array(w->n, sizeof *index_of);
  if (!index_of) return oom(err);
  size_t n_out = 0;
  for (size_t i = w->n; i-- > 0;) index_of[i] = w->nodes[i].reachable ? (uint32_t)n_out++ : NONE;
  out->nodes = calloc(n_out, sizeof *out->nodes);
  if (!out->nodes) {
    free(index_of);
    return oom(err);
  }
  out->n_nodes = n_out;
  for (size_t i = w->n; i-- > 0;) {
    work_node *X = &w->nodes[i];
    if (index_of[i] == NONE) continue;
    tsr_hierarchy_node *N = &out->nodes[index_of[i]];
    N->pattern = X->pattern;
    N->n_tiles = X->n_tiles;
    N->tiles = X->tiles;
    X->tiles = NULL;
    N->n_arcs = X->n_arcs;
    N->arcs = X->arcs;
    X->arcs = NULL;
    X->n_arcs = 0;
    for (size_t a = 0; a < N->n_arcs; ++a) N->arcs[a].child = index_of[N->arcs[a].child];
    N->own = tsr_alloc_array(N->n_tiles + 1, sizeof *N->own);
    if (!N->own) {
      free(index_of);
      return oom(err);
    }
    N->n_parents = X->in_degree;
    N->n_paths = X->n_paths;
    N->level = X->level;
    N->n_poly = X->n_poly;
    N->cost = X->cost;
    N->n_variants = X->n_var;
    N->n_commons = X->n_commons;
    N->variants = X->var;
    X->var = NULL, X->n_var = X->cap_var = 0;
    for (size_t v = 1; v < N->n_variants; ++v)
      if (N->variants[v].n_paths) out->n_variants++, out->n_replaced += N->variants[v].n_replaced;
    if (!X->exact) ++out->n_inexact;
    out->n_arcs += N->n_arcs;
  }
  /* own tiles: the positions no arc covers (children's sizes are known now) */
  for (size_t k = 0; k < n_out; ++k) {
    tsr_hierarchy_node *N = &out->nodes[k];
    uint8_t *covered = calloc(N->n_tiles + 1, 1);
    if (!covered) {
      free(index_of);
      return oom(err);
    }
    for (size_t a = 0; a < N->n_arcs; ++a) {
      const tsr_hierarchy_arc *A = &N->arcs[a];
      for (size_t q = 0; q < out->nodes[A->child].n_tiles; ++q) covered[A->slots[q]] = 1;
    }
    N->n_own = 0;
    for (size_t p = 0; p < N->n_tiles; ++p)
      if (!covered[p]) N->own[N->n_own++] = (uint32_t)p;
    free(covered);
  }
  /* output node -> work node (for the variants' references below) */
  uint32_t *k_work = tsr_alloc_array(n_out + 1, sizeof *k_work);
  if (!k_work) {
    free(index_of);
    return oom(err);
  }
  for (size_t i = 0; i < w->n; ++i)
    if (index_of[i] != NONE) k_work[index_of[i]] = (uint32_t)i;
  free(index_of);
  size_t paths = 0;
  for (size_t k = 0; k < n_out; ++k) paths += out->nodes[k].n_paths * out->nodes[k].n_own;
  out->n_paths = paths;
  out->depth = out->nodes[0].level;
  out->cost = out->nodes[0].cost;
  { /* what the variants add to the root's C(P) */
    const work_node *R = &w->nodes[w->n - 1];
    out->variant_cost = R->thesis_cost >= 0 ? R->cost - R->thesis_cost : 0;
  }
  out->cost_flat = (double)w->soup->n_triangles;
  out->compression = out->cost > 0 ? out->cost_flat / out->cost : 0;
  { /* the storage of the written files: every node once, own tiles as references to the
     * tile-level stored meshes, each distinct mesh's triangles once */
    uint8_t *mesh_used = calloc(w->in->n_meshes + 1, 1);
    if (!mesh_used) {
      free(k_work);
      return oom(err);
    }
    double stored = 0;
    for (size_t k = 0; k < n_out; ++k) {
      const tsr_hierarchy_node *N = &out->nodes[k];
      stored += out->ref_cost * (double)(N->n_arcs + N->n_own);
      for (size_t q = 0; q < N->n_own; ++q) {
        const tsr_hierarchy_replacement *r0 = tsr_hierarchy_replacement_of(N, 0, N->own[q]); /* the base drawing's tile */
        uint32_t tile = r0 ? r0->tile : N->tiles[N->own[q]], mesh = w->in->tiles[tile].mesh;
        if (!w->in->meshes || mesh >= w->in->n_meshes) { /* no stored mesh recorded: the tile itself */
          stored += (double)w->tiles->info[tile].n_triangles;
          continue;
        }
        if (mesh_used[mesh]) continue;
        mesh_used[mesh] = 1;
        stored += (double)w->tiles->info[w->in->meshes[mesh].tile].n_triangles;
      }
      if (N->n_variants) stored += w->opt.ref_cost * (double)N->variants[0].n_replaced; /* base replacement maps */
      stored += w->opt.ref_cost * w->nodes[k_work[k]].variant_refs; /* further variants, their common groups */
      for (size_t v = 1; v < N->n_variants; ++v) {
        const tsr_hierarchy_variant *V = &N->variants[v];
        if (!V->n_paths) continue;
        for (size_t j = 0; j < V->n_replaced; ++j) {
          uint32_t mesh = w->in->tiles[V->replaced[j].tile].mesh;
          if (mesh < w->in->n_meshes && !mesh_used[mesh])
            mesh_used[mesh] = 1, stored += (double)w->tiles->info[w->in->meshes[mesh].tile].n_triangles;
        }
      }
    }
    free(mesh_used);
    free(k_work);
    out->stored_cost = stored;
    out->stored_compression = stored > 0 ? out->cost_flat / stored : 0;
  }
  return TSR_OK;
}

tsr_status tsr_hierarchy_build(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                               const tsr_patterns *pats, const tsr_hierarchy_options *options, tsr_hierarchy *out,
                               tsr_error *err) {
  if (out) memset(out, 0, sizeof *out);
  if (!soup || !tiles || !in || !pats || !out)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: NULL argument");
  if (tiles->n_tiles != in->n_tiles || tiles->n_triangles != soup->n_triangles || !tiles->info)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: the tiles (%zu), instancing (%zu) and soup (%zu triangles) differ",
                         tiles->n_tiles, in->n_tiles, soup->n_triangles);
  for (size_t p = 0; p < pats->n; ++p)
    for (size_t k = 0; k < pats->items[p].n_tiles * pats->items[p].n_instances; ++k)
      if (pats->items[p].tiles[k] >= tiles->n_tiles)
        return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: pattern %zu names tile %u of %zu", p,
                             pats->items[p].tiles[k], tiles->n_tiles);
  double t0 = tsr_now();
  hag_work w = {.soup = soup, .tiles = tiles, .in = in, .pats = pats};
  w.opt = options ? *options : (tsr_hierarchy_options){0};
  if (!(w.opt.ref_cost > 0)) w.opt.ref_cost = TSR_HIERARCHY_DEFAULT_REF_COST;
  if (w.opt.mis.exact_max_vertices == 0 && w.opt.mis.exact_time_budget_s == 0) {
    tsr_mis_greedy_rule rule = w.opt.mis.greedy_rule;
    tsr_mis_options_default(&w.opt.mis);
    w.opt.mis.greedy_rule = rule;
  }
  size_t nt = tiles->n_tiles;
  tsr_status st = TSR_OK;
  size_t n_closed = 0;
  for (size_t p = 0; p < pats->n; ++p) n_closed += pats->items[p].closed != 0;
  w.nodes = calloc(n_closed + 1, sizeof *w.nodes);
  w.pos = tsr_alloc_array(nt + 1, sizeof *w.pos);
  w.mis = tsr_alloc_array(nt + 1, sizeof *w.mis);
  w.tile_tol = tsr_alloc_array(nt + 1, sizeof *w.tile_tol);
  w.anchor_off = calloc(nt + 2, sizeof *w.anchor_off);
  w.mesh_index = calloc(in->n_meshes + 1, sizeof *w.mesh_index);
  w.tile_mesh = calloc(in->n_tiles + 1, sizeof *w.tile_mesh);
  w.tile_index = calloc(in->n_tiles + 1, sizeof *w.tile_index);
  w.mesh_bvh = calloc(in->n_meshes + 1, sizeof *w.mesh_bvh);
  if (!w.nodes || !w.pos || !w.mis || !w.tile_tol || !w.anchor_off || !w.mesh_index || !w.mesh_bvh || !w.tile_mesh ||
      !w.tile_index) {
    st = oom(err);
    goto fail;
  }
  for (size_t k = 0; k < nt; ++k) {
    w.tile_tol[k] = tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, NULL); /* as instancing accepts */
    w.pos[k] = NONE;
  }
  /* the work nodes: closed patterns, then the root; sorted children first */
  for (size_t p = 0; p < pats->n; ++p) {
    const tsr_pattern *P = &pats->items[p];
    if (!P->closed) continue;
    work_node *X = &w.nodes[w.n++];
    X->pattern = (int64_t)p;
    X->n_tiles = P->n_tiles;
    X->tiles = tsr_alloc_array(P->n_tiles + 1, sizeof *X->tiles);
    if (!X->tiles) {
      st = oom(err);
      goto fail;
    }
    memcpy(X->tiles, P->tiles, P->n_tiles * sizeof *X->tiles);
  }
  {
    work_node *R = &w.nodes[w.n++];
    R->pattern = -1;
    R->n_tiles = nt;
    R->tiles = tsr_alloc_array(nt + 1, sizeof *R->tiles);
    if (!R->tiles) {
      st = oom(err);
      goto fail;
    }
    for (size_t k = 0; k < nt; ++k) R->tiles[k] = (uint32_t)k;
  }
  sort_nodes(w.nodes, w.n, &w);
  for (size_t i = 0; i < w.n; ++i) {
    work_node *X = &w.nodes[i];
    X->alive = 1;
    X->thesis_cost = -1;
    X->n_poly = 0;
    for (size_t p = 0; p < X->n_tiles; ++p) X->n_poly += tiles->info[X->tiles[p]].n_triangles;
    X->dM = tsr_alloc_array(X->n_tiles + 1, sizeof *X->dM);
    X->dt = tsr_alloc_array(X->n_tiles + 1, sizeof *X->dt);
    X->dmesh = tsr_alloc_array(X->n_tiles + 1, sizeof *X->dmesh);
    X->cover_arc = tsr_alloc_array(X->n_tiles + 1, sizeof *X->cover_arc);
    X->cover_q = tsr_alloc_array(X->n_tiles + 1, sizeof *X->cover_q);
    X->base_src = tsr_alloc_array(X->n_tiles + 1, sizeof *X->base_src);
    X->base_S = tsr_alloc_array(X->n_tiles + 1, sizeof *X->base_S);
    if (!X->dM || !X->dt || !X->dmesh || !X->cover_arc || !X->cover_q || !X->base_src || !X->base_S) {
      st = oom(err);
      goto fail;
    }
  }
  /* instances indexed by their first tile */
  size_t n_anchor = 0;
  for (size_t i = 0; i + 1 < w.n; ++i) {
    const tsr_pattern *P = &pats->items[w.nodes[i].pattern];
    for (size_t r = 0; r < P->n_instances; ++r) ++w.anchor_off[P->tiles[r * P->n_tiles] + 1];
    n_anchor += P->n_instances;
  }
  for (size_t k = 0; k < nt; ++k) w.anchor_off[k + 1] += w.anchor_off[k];
  w.anchors = tsr_alloc_array(n_anchor + 1, sizeof *w.anchors);
  size_t *fill = tsr_alloc_array(nt + 1, sizeof *fill);
  if (!w.anchors || !fill) {
    free(fill);
    st = oom(err);
    goto fail;
  }
  memcpy(fill, w.anchor_off, nt * sizeof *fill);
  for (size_t i = 0; i + 1 < w.n; ++i) {
    const tsr_pattern *P = &pats->items[w.nodes[i].pattern];
    for (size_t r = 0; r < P->n_instances; ++r)
      w.anchors[fill[P->tiles[r * P->n_tiles]]++] = (anchor_entry){(uint32_t)i, (uint32_t)r};
  }
  free(fill);
  /* every node, children first */
  for (size_t i = 0; i < w.n && !st; ++i) st = compute_node(&w, i, err);
  if (st) goto fail;
  reach(&w);
  /* Algorithm 7: the first single-instantiated node in reverse topological order, removed,
   * and the nodes above it recomputed, until none is left */
  while (!w.opt.keep_single) {
    size_t v = w.n;
    for (size_t i = 0; i + 1 < w.n; ++i)
      if (w.nodes[i].alive && w.nodes[i].reachable && w.nodes[i].in_degree == 1) {
        v = i;
        break;
      }
    if (v == w.n) break;
    w.nodes[v].alive = 0;
    node_clear(&w.nodes[v]);
    ++out->n_removed_single;
    for (size_t i = v + 1; i < w.n && !st; ++i)
      if (w.nodes[i].alive && w.nodes[i].n_tiles > w.nodes[v].n_tiles) st = compute_node(&w, i, err);
    if (st) goto fail;
    reach(&w);
  }
  st = build_variants(&w, err);
  if (!st) st = assign_commons(&w, err);
  if (!st && w.in->match != TSR_MATCH_SURFACE) st = variant_costs(&w, err);
  if (st) goto fail;
  size_t removed = out->n_removed_single;
  st = export_result(&w, out, err);
  if (st) goto fail;
  out->n_removed_single = removed;
  out->ref_cost = w.opt.ref_cost;
  work_free(&w);
  out->time_s = tsr_now() - t0;
  return TSR_OK;
fail:
  work_free(&w);
  tsr_hierarchy_free(out);
  return st;
}
