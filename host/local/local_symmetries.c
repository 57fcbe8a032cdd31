/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Local symmetries of a scene (thesis §8.3, Property 7): G_N -> edge labels -> reduced mappings
 * -> points of Γ± -> mean shift -> clusters with at least min_pairs supporting tile pairs (2 for
 * the patterns; σ for the listing of `tessera local-symmetries`), the rarer groups of pairs
 * joined across modes (cluster_merge.c) -> tiles with continuous groups joined (§8.3.4).
 *
 * Mappings. The thesis (§8.3.5) maps CC_i ⇝ CC_j, j >= i, for the components CC_i of the reduced
 * graph: every pair of congruent tiles is still mapped once, so Γ grows as the square of the
 * class sizes (1.8 M maps for the 462 tiles of a 2·10^4-triangle hierarchical scene; 13.5 M for
 * the thesis's LBXStudio). That is kept as TSR_MAPPING_ALL_PAIRS. The default,
 * TSR_MAPPING_REFERENCE, first groups the components into congruence classes
 * (reference_components.c: S_c carries the class's reference R onto component c) and maps only
 * inside each reference R, from R onto its class's second copy R', from R_a onto R_b for two
 * classes, and R onto each other copy c by S_c (one point per tile; transform_space.c).
 * Why nothing is lost. Take a map T and its pairs (i, j) from a component C onto a component C'
 * (i in C, j in C'). S_C and the matching copy map U of C' (U = S_C^-1 when C' = C, S_R' S_C'^-1
 * when C' is another copy of C's class, S_C'^-1 otherwise) are isometries that carry C onto R
 * and C' onto R, R' or R_b tile by tile, so U T S_C maps the images of those tiles exactly as T
 * maps the tiles: the same pairs, conjugated, are a cluster of the reference mapping. That
 * needs S_c to carry the tiles' frames too (the points of Γ are the pairs' own maps
 * M_j G M_i^T, not the fitted T): reference_components.c accepts a copy only when every tile's
 * own map is within a quarter of the rotation bandwidth of S_c (on the Conference room four
 * copies were off by 4e-5 to 1e-3 and split the clusters that crossed them). What the
 * patterns need from a cluster is its pairs from one component onto one other: an instance
 * pair grown from (i, j) stays inside comp(i) and comp(j) (an edge x–y it crosses and its
 * image are two edges of one label, so both are kept for σ = 2), and growing it from (S_C^-1 i,
 * U j) under U T S_C gives the conjugated instance pair, which is congruent: the same pattern.
 * So, group by group (a cluster's pairs from one component C onto one C', at least σ of them),
 * the clusters of the reference mapping are clusters of all-pairs, and every all-pairs group is
 * one of them conjugated (tests/check_reference_mapping.py checks both ways, with nothing
 * tolerated; test_patterns that the closed patterns are identical). Not compared: clusters whose
 * support only reaches σ by adding pairs of unrelated components (a translation that happens to
 * map one tile of each of several chairs onto another: the reference mapping holds only the
 * pairs between references of those), and the reverse copy maps c -> R (the inverses of S_c).
 * Mean shift's modes depend on the points around them, so the two mappings, which hold other
 * points, cut a group's pairs into modes differently: all-pairs joined 2 pairs of C onto C'
 * through a third pair that the reference mapping does not map, and the reference mapping put
 * pairs in one mode that all-pairs sent to modes whose consensus rejected them (the Conference
 * room). Hence the groups of fewer than min_pairs pairs, in every cluster and among the
 * rejected pairs, are joined where one map supports them at the tile level
 * (tsr_ls_merge_leftovers, cluster_merge.c): on Conference the two mappings then give the same
 * groups, all 3928 of them. The cost is that of the distinct components, not of their copies.
 *
 * Parameters. Γ is measured in the units of the mean shift's helper
 * (tsr_meanshift_options_from_scene: translations in eps_t = 10 ε D, rotations in eps_q = eps_t / D,
 * h = 1; docs/tolerances.md), ε the symmetry tolerance, D the scene's diagonal.
 *
 * Each cluster's map is then refitted to the centroids of its supporting pairs (Horn's
 * closed-form absolute orientation, 1987: the rotation is the top eigenvector of a 4x4
 * symmetric matrix) and every pair is checked at the tile level: |T p_i − p_j| within
 * τ_i + τ_j (τ the tiles' tolerances, tessera/instancing.h), the worst outlier dropped and
 * the fit repeated. The clustering tolerance is scene-relative (it must absorb the error of
 * the tiles' frames over the whole scene), the tile-level check separates near misses that
 * are far below it (a part moved by 10 ε of its own size). When the supporting centroids are
 * (nearly) collinear the rotation about their line is not fixed by them: the cluster's mode
 * rotation is kept and only the translation refitted.
 *
 * Continuous tiles (revolution, spherical; tsr_continuous_pair) join a local symmetry T when
 * T p_i = p_j (and T v_i = ± v_j for the axes): rather than a k-d tree over the modes queried
 * with each pair's sphere or curve of translations (Fig. 8.17), the same test is run from the
 * other side, each local symmetry's image of each continuous tile looked up in a grid of the
 * class's centroids (cell = the tolerance): O(local symmetries × continuous tiles) lookups. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "tessera/scene.h"
#include "util.h"
#include "vec3.h"

void tsr_local_symmetries_free(tsr_local_symmetries *s) {
  if (!s) return;
  tsr_neighbour_graph_free(&s->graph);
  tsr_edge_labels_free(&s->labels);
  tsr_component_classes_free(&s->classes);
  free(s->excluded_classes);
  for (size_t k = 0; k < s->n; ++k) free(s->items[k].pairs), free(s->items[k].joined);
  free(s->items);
  memset(s, 0, sizeof *s);
}

#define tile_tol tsr_ls_tile_tolerance

typedef struct {
  uint32_t i, j;
  uint32_t point; /* a point of the pair in the cluster: its own map K_ij */
} pair_t;

static int pair_cmp(const void *x, const void *y) {
  const pair_t *a = x, *b = y;
  if (a->i != b->i) return a->i < b->i ? -1 : 1;
  if (a->j != b->j) return a->j < b->j ? -1 : 1;
  return a->point < b->point ? -1 : a->point > b->point;
}

static int u32_cmp(const void *x, const void *y) {
  uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
  return a < b ? -1 : a > b;
}

#define cell_entry tsr_ls_cell_entry
#define cell_key tsr_ls_cell_key
#define cell_cmp tsr_ls_cell_cmp

/* Appends the cluster x' ↦ K x' + t of the pairs sel (k of them; ownership passes to out) in
   coordinates relative to origin, as x ↦ K x + (t + o − K o). */
static tsr_status emit_cluster(tsr_local_symmetries *out, size_t *cap, int proper, const double K[9],
                               const double t[3], const double origin[3], uint32_t (*sel)[2], size_t k,
                               tsr_error *err) {
  if (!sel || tsr_grow((void **)&out->items, cap, out->n + 1, sizeof *out->items)) {
    free(sel);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the local symmetries");
  }
  tsr_local_symmetry *ls = &out->items[out->n++];
  memset(ls, 0, sizeof *ls);
  ls->proper = proper;
  memcpy(ls->rotation, K, sizeof ls->rotation);
  double Ko[3];
  apply3(K, origin, Ko);
  for (int d = 0; d < 3; ++d) ls->translation[d] = t[d] + origin[d] - Ko[d];
  ls->n_pairs = k;
  ls->pairs = sel;
  return TSR_OK;
}

/* Appends the one pair (i, j) with the map x ↦ K x + t that carries p_i onto p_j (a point's own
   map, placed on its pair). */
static tsr_status emit_own_map(tsr_local_symmetries *list, size_t *cap, int proper, const double K[9], uint32_t i,
                               uint32_t j, const tsr_instancing *in, const double origin[3], tsr_error *err) {
  double a[3], x[3], t[3];
  for (int d = 0; d < 3; ++d) a[d] = in->tiles[i].t[d] - origin[d];
  apply3(K, a, x);
  for (int d = 0; d < 3; ++d) t[d] = in->tiles[j].t[d] - origin[d] - x[d];
  uint32_t(*sel)[2] = tsr_alloc_array(1, sizeof *sel);
  if (sel) sel[0][0] = i, sel[0][1] = j;
  return emit_cluster(list, cap, proper, K, t, origin, sel, 1, err);
}

/* What the steps of cluster_side share: one side of Γ and where its clusters go. */
typedef struct side_ctx {
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  const tsr_transform_space *ts;
  int proper, min_pairs;
  const tsr_gamma_point *pts;
  const uint32_t (*pp)[2];
  tsr_local_symmetries *out, *leftover;
  size_t *cap, *cap_left;
  tsr_error *err;
} side_ctx;

/* The distinct tile pairs of one mode and what the fit needs of each. */
typedef struct mode_pairs {
  pair_t *pairs;
  size_t np;
  double (*pa)[3], (*pb)[3]; /* the pairs' centroids relative to the origin */
  double *res, *tol, *Kp, *rad; /* residual, tolerance, own map (9 each), half diagonal */
  uint8_t *use, *done;
} mode_pairs;

static void mode_pairs_free(mode_pairs *mp) {
  free(mp->done), free(mp->Kp), free(mp->rad);
  free(mp->pairs), free(mp->pa), free(mp->pb), free(mp->res), free(mp->tol), free(mp->use);
}

/* points by mode: counting sort of the points' labels into order, mode m at start[m] */
static int points_by_mode(const tsr_meanshift_result *r, size_t n, size_t **start_out, uint32_t **order_out) {
  size_t *start = tsr_calloc_array(r->n_modes + 1, sizeof(size_t));
  uint32_t *order = tsr_alloc_array(n, sizeof(uint32_t));
  size_t *fill = NULL;
  if (start && order) {
    for (size_t k = 0; k < n; ++k) ++start[r->label[k] + 1];
    for (size_t m = 0; m < r->n_modes; ++m) start[m + 1] += start[m];
    fill = tsr_alloc_array(r->n_modes + 1, sizeof(size_t));
  }
  if (!fill) {
    free(start), free(order);
    return -1;
  }
  memcpy(fill, start, (r->n_modes + 1) * sizeof(size_t));
  for (size_t k = 0; k < n; ++k) order[fill[r->label[k]]++] = (uint32_t)k;
  free(fill);
  *start_out = start, *order_out = order;
  return 0;
}

/* The distinct pairs of the points order[b..e) with their centroids, tolerances, own maps and
 * radii; -1 when out of memory. */
static int gather_mode_pairs(const side_ctx *s, const uint32_t *order, size_t b, size_t e, mode_pairs *mp) {
  const tsr_tiles *tiles = s->tiles;
  const tsr_instancing *in = s->in;
  mp->pairs = tsr_alloc_array(e - b, sizeof *mp->pairs);
  mp->pa = tsr_alloc_array(e - b, sizeof *mp->pa), mp->pb = tsr_alloc_array(e - b, sizeof *mp->pb);
  mp->res = tsr_alloc_array(e - b, sizeof(double)), mp->tol = tsr_alloc_array(e - b, sizeof(double));
  mp->use = tsr_alloc_array(e - b, 1);
  if (!mp->pairs || !mp->pa || !mp->pb || !mp->res || !mp->tol || !mp->use) return -1;
  pair_t *pairs = mp->pairs;
  size_t np = 0;
  for (size_t k = b; k < e; ++k)
    pairs[np].i = s->pp[order[k]][0], pairs[np].j = s->pp[order[k]][1], pairs[np].point = order[k], ++np;
  qsort(pairs, np, sizeof *pairs, pair_cmp);
  size_t u = 0;
  for (size_t k = 0; k < np; ++k)
    if (!u || pairs[k].i != pairs[u - 1].i || pairs[k].j != pairs[u - 1].j) pairs[u++] = pairs[k];
  np = u;
  mp->np = np;
  mp->done = tsr_calloc_array(np + 1, 1);
  mp->Kp = tsr_alloc_array(9 * np + 9, sizeof(double)), mp->rad = tsr_alloc_array(np + 1, sizeof(double));
  if (!mp->done || !mp->Kp || !mp->rad) return -1;
  for (size_t k = 0; k < np; ++k) {
    for (int d = 0; d < 3; ++d)
      mp->pa[k][d] = in->tiles[pairs[k].i].t[d] - s->ts->origin[d], mp->pb[k][d] = in->tiles[pairs[k].j].t[d] - s->ts->origin[d];
    mp->tol[k] = tile_tol(tiles, in, pairs[k].i) + tile_tol(tiles, in, pairs[k].j);
    double Rp[9];
    tsr_matrix_from_quaternion(s->pts[pairs[k].point].q, Rp);
    for (int q = 0; q < 9; ++q) mp->Kp[9 * k + q] = s->proper ? Rp[q] : -Rp[q];
    const tsr_tile_info *tf = &tiles->info[pairs[k].i];
    mp->rad[k] = 0.5 * tsr_tile_diagonal(tf);
  }
  return 0;
}

/* The translation th that places the map Kh on pair k (x ↦ Kh (x − p_i) + p_j). */
static void placed_on_pair(const mode_pairs *mp, const double *Kh, size_t k, double th[3]) {
  double x[3];
  apply3(Kh, mp->pa[k], x);
  for (int d = 0; d < 3; ++d) th[d] = mp->pb[k][d] - x[d];
}

/* Whether pair l lies within 4x its tolerance of the hypothesis x ↦ Kh x + th (its centroid
 * and its own map). */
static int fits_hypothesis(const mode_pairs *mp, const double *Kh, const double th[3], size_t l) {
  double x[3];
  apply3(Kh, mp->pa[l], x);
  double rt = sqrt(tsr_sq(x[0] + th[0] - mp->pb[l][0]) + tsr_sq(x[1] + th[1] - mp->pb[l][1]) + tsr_sq(x[2] + th[2] - mp->pb[l][2]));
  double rot = 0;
  for (int q = 0; q < 9; ++q) rot += tsr_sq(Kh[q] - mp->Kp[9 * l + q]);
  rot = 0.25 * sqrt(rot) * mp->rad[l];
  return rt <= 4 * mp->tol[l] && rot <= 4 * mp->tol[l];
}

/* consensus start: each remaining pair's own map, placed on the pair (x ↦ K_ij (x − p_i)
   + p_j), is a hypothesis; the one with most pairs within 4x their tolerance wins (at most
   64 hypotheses, evenly spaced, lowest index on ties), and its inliers start the fit (into
   use, K and t) */
static void consensus_start(mode_pairs *mp, size_t left, double K[9], double t[3]) {
  size_t np = mp->np;
  size_t n_hyp = left < 64 ? left : 64, best_count = 0, seen = 0, pick = 0;
  uint8_t *best_use = tsr_calloc_array(np + 1, 1);
  for (size_t k = 0, h = 0; k < np && best_use && h < n_hyp; ++k) {
    if (mp->done[k]) continue;
    if ((seen++ * n_hyp) / left != h) continue; /* evenly spaced among the remaining */
    ++h;
    const double *Kh = mp->Kp + 9 * k;
    double th[3];
    placed_on_pair(mp, Kh, k, th);
    size_t count = 0;
    for (size_t l = 0; l < np; ++l) {
      if (mp->done[l]) continue;
      if (fits_hypothesis(mp, Kh, th, l)) ++count;
    }
    if (count > best_count) best_count = count, pick = k;
  }
  if (best_use && best_count) {
    const double *Kh = mp->Kp + 9 * pick;
    double th[3];
    placed_on_pair(mp, Kh, pick, th);
    for (size_t l = 0; l < np; ++l) {
      mp->use[l] = 0;
      if (mp->done[l]) continue;
      mp->use[l] = fits_hypothesis(mp, Kh, th, l);
    }
    memcpy(K, Kh, 9 * sizeof(double));
    memcpy(t, th, 3 * sizeof(double));
  }
  free(best_use);
}

/* drop the largest residual among those beyond their tolerance, refit, until none is */
static void fit_dropping_outliers(mode_pairs *mp, int proper, double K[9], double t[3]) {
  size_t np = mp->np;
  for (size_t round = 0; round < np; ++round) {
    tsr_ls_fit_map((const double(*)[3])mp->pa, (const double(*)[3])mp->pb, mp->use, np, proper ? 1 : -1, K, t);
    size_t worst = SIZE_MAX;
    double worst_res = 0;
    for (size_t k = 0; k < np; ++k) {
      if (!mp->use[k]) continue;
      double x[3];
      apply3(K, mp->pa[k], x);
      mp->res[k] = sqrt(tsr_sq(x[0] + t[0] - mp->pb[k][0]) + tsr_sq(x[1] + t[1] - mp->pb[k][1]) + tsr_sq(x[2] + t[2] - mp->pb[k][2]));
      /* and the tile's own map: a rotation off by X moves its points by up to |X| r_i */
      double rot = 0;
      for (int q = 0; q < 9; ++q) rot += tsr_sq(K[q] - mp->Kp[9 * k + q]);
      rot = 0.25 * sqrt(rot) * mp->rad[k]; /* class maps are good to ~2 ε each (d_A <= τ), so 4x slack */
      if (rot > mp->res[k]) mp->res[k] = rot;
      if (mp->res[k] > mp->tol[k] && mp->res[k] > worst_res) worst_res = mp->res[k], worst = k;
    }
    if (worst == SIZE_MAX) break;
    mp->use[worst] = 0;
  }
}

/* The kept pairs (use) as a cluster of the map x ↦ K x + t: in out (and a copy left over for its
 * pairs of rarer component pairs) with at least min_pairs pairs, else left over. */
static tsr_status emit_kept(const side_ctx *s, const mode_pairs *mp, size_t kept, const double K[9], const double t[3]) {
  tsr_status st;
  uint32_t(*sel)[2] = tsr_alloc_array(kept, sizeof *sel);
  size_t u2 = 0;
  for (size_t k = 0; k < mp->np && sel; ++k)
    if (mp->use[k]) sel[u2][0] = mp->pairs[k].i, sel[u2][1] = mp->pairs[k].j, ++u2;
  if (kept >= (size_t)s->min_pairs) { /* kept, and a copy for its pairs of rarer component pairs */
    uint32_t(*copy)[2] = tsr_alloc_array(kept, sizeof *copy);
    if (copy && sel) memcpy(copy, sel, kept * sizeof *copy);
    st = emit_cluster(s->out, s->cap, s->proper, K, t, s->ts->origin, sel, kept, s->err);
    if (!st) st = emit_cluster(s->leftover, s->cap_left, s->proper, K, t, s->ts->origin, copy, kept, s->err);
    else free(copy);
  } else {
    st = emit_cluster(s->leftover, s->cap_left, s->proper, K, t, s->ts->origin, sel, kept, s->err);
  }
  return st;
}

/* The clusters of mode m (points order[b..e), e - b > 1): the mode's map, then the fit to the
   centroids with outliers dropped; the dropped pairs are fitted again (a near miss falls in the
   cluster of its original and is its own map) */
static tsr_status cluster_mode(const side_ctx *s, const tsr_meanshift_result *r, size_t m, const uint32_t *order,
                               size_t b, size_t e) {
  tsr_status st = TSR_OK;
  mode_pairs mp = {0};
  if (gather_mode_pairs(s, order, b, e, &mp)) {
    mode_pairs_free(&mp);
    return tsr_error_set(s->err, TSR_ERR_MEMORY, "out of memory for a cluster");
  }
  size_t np = mp.np;
  double R[9];
  tsr_matrix_from_quaternion(r->modes[m].q, R);
  for (int attempt = 0; attempt < 8 && !st; ++attempt) {
    double K[9], t[3];
    for (int k = 0; k < 9; ++k) K[k] = s->proper ? R[k] : -R[k];
    memcpy(t, r->modes[m].t, sizeof t);
    size_t left = 0;
    for (size_t k = 0; k < np; ++k) mp.use[k] = !mp.done[k], left += mp.use[k];
    if (!left) break;
    consensus_start(&mp, left, K, t);
    fit_dropping_outliers(&mp, s->proper, K, t);
    size_t kept = 0;
    for (size_t k = 0; k < np; ++k) kept += mp.use[k];
    if (!kept) break;
    for (size_t k = 0; k < np; ++k)
      if (mp.use[k]) mp.done[k] = 1;
    st = emit_kept(s, &mp, kept, K, t);
  }
  /* pairs no attempt kept: each a cluster of its own map, left over with those of fewer than
     min_pairs pairs (tsr_ls_merge_leftovers) */
  for (size_t k = 0; k < np && !st; ++k)
    if (!mp.done[k])
      st = emit_own_map(s->leftover, s->cap_left, s->proper, mp.Kp + 9 * k, mp.pairs[k].i, mp.pairs[k].j, s->in,
                        s->ts->origin, s->err);
  mode_pairs_free(&mp);
  return st;
}

/* Clusters of one side of Γ into local symmetries appended to out->items. */
static tsr_status cluster_side(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_transform_space *ts,
                               int proper, tsr_device *dev, const tsr_meanshift_options *mo, int min_pairs,
                               tsr_local_symmetries *out, size_t *cap, tsr_local_symmetries *leftover, size_t *cap_left,
                               tsr_error *err) {
  size_t n = proper ? ts->n_proper : ts->n_improper;
  side_ctx s = {.tiles = tiles, .in = in, .ts = ts, .proper = proper, .min_pairs = min_pairs,
                .pts = proper ? ts->proper : ts->improper,
                .pp = proper ? (const uint32_t(*)[2])ts->proper_pair : (const uint32_t(*)[2])ts->improper_pair,
                .out = out, .leftover = leftover, .cap = cap, .cap_left = cap_left, .err = err};
  if (!n) return TSR_OK;
  tsr_meanshift_result r;
  tsr_status st = tsr_meanshift(dev, s.pts, n, mo, &r, err);
  if (st) return st;
  if (proper)
    out->n_modes_proper = r.n_modes;
  else
    out->n_modes_improper = r.n_modes;
  size_t *start = NULL;
  uint32_t *order = NULL;
  if (points_by_mode(&r, n, &start, &order)) {
    tsr_meanshift_result_free(&r);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the clusters");
  }
  for (size_t m = 0; m < r.n_modes && !st; ++m) {
    size_t b = start[m], e = start[m + 1];
    if (e - b == 1) { /* a lone point: a cluster of its own map, left over (as below, faster) */
      uint32_t k = order[b];
      double Rp[9], K[9];
      tsr_matrix_from_quaternion(s.pts[k].q, Rp);
      for (int q = 0; q < 9; ++q) K[q] = proper ? Rp[q] : -Rp[q];
      st = min_pairs <= 1 ? emit_own_map(out, cap, proper, K, s.pp[k][0], s.pp[k][1], in, ts->origin, err)
                          : emit_own_map(leftover, cap_left, proper, K, s.pp[k][0], s.pp[k][1], in, ts->origin, err);
      continue;
    }
    st = cluster_mode(&s, &r, m, order, b, e);
  }
  free(start), free(order);
  tsr_meanshift_result_free(&r);
  return st;
}

static tsr_status join_continuous(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_transform_space *ts,
                                  double cell, const tsr_component_classes *cc, tsr_local_symmetries *out,
                                  tsr_error *err) {
  if (!ts->n_continuous || !out->n) return TSR_OK;
  /* the tiles that take part, and a grid of their centroids (keyed with their class) */
  size_t nt = tiles->n_tiles, ne = 0;
  uint8_t *cont = tsr_calloc_array(nt + 1, 1);
  cell_entry *grid = NULL;
  if (!cont) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous join");
  for (size_t k = 0; k < ts->n_continuous; ++k) cont[ts->continuous[k].i] = cont[ts->continuous[k].j] = 1;
  for (size_t k = 0; k < nt; ++k) ne += cont[k];
  grid = tsr_alloc_array(ne + 1, sizeof *grid);
  uint32_t *list = tsr_alloc_array(ne + 1, sizeof(uint32_t));
  if (!grid || !list) {
    free(cont), free(grid), free(list);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous join");
  }
  size_t m = 0;
  for (size_t k = 0; k < nt; ++k)
    if (cont[k]) {
      grid[m].key = cell_key(in->tiles[k].t, cell), grid[m].item = (uint32_t)k, list[m] = (uint32_t)k;
      ++m;
    }
  qsort(grid, m, sizeof *grid, cell_cmp);
  /* reference mapping: a local symmetry's candidates are the continuous tiles of the components
     its pairs start from (its maps are between references and copies, not the whole scene's) */
  size_t *cont_off = NULL;
  uint32_t *cont_tiles = NULL, *cand = NULL, *comp_mark = NULL;
  if (cc) {
    cont_off = tsr_calloc_array(cc->n_components + 2, sizeof(size_t));
    cont_tiles = tsr_alloc_array(m + 1, sizeof(uint32_t));
    cand = tsr_alloc_array(m + 1, sizeof(uint32_t));
    comp_mark = tsr_calloc_array(cc->n_components + 1, sizeof(uint32_t));
    if (!cont_off || !cont_tiles || !cand || !comp_mark) {
      free(cont), free(grid), free(list), free(cont_off), free(cont_tiles), free(cand), free(comp_mark);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous join");
    }
    for (size_t a = 0; a < m; ++a) cont_off[cc->comp[list[a]] + 1]++;
    for (size_t c = 0; c < cc->n_components; ++c) cont_off[c + 1] += cont_off[c];
    size_t *fill = tsr_alloc_array(cc->n_components + 1, sizeof(size_t));
    if (!fill) {
      free(cont), free(grid), free(list), free(cont_off), free(cont_tiles), free(cand), free(comp_mark);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous join");
    }
    memcpy(fill, cont_off, cc->n_components * sizeof(size_t));
    for (size_t a = 0; a < m; ++a) cont_tiles[fill[cc->comp[list[a]]]++] = list[a];
    free(fill);
  }
  tsr_status st = TSR_OK;
  for (size_t s = 0; s < out->n && !st; ++s) {
    tsr_local_symmetry *ls = &out->items[s];
    size_t cap = 0, n_cand = m;
    const uint32_t *candidates = list;
    if (cc) {
      n_cand = 0;
      for (size_t p = 0; p < ls->n_pairs; ++p) {
        uint32_t c = cc->comp[ls->pairs[p][0]];
        if (comp_mark[c] == s + 1) continue;
        comp_mark[c] = (uint32_t)(s + 1);
        for (size_t q = cont_off[c]; q < cont_off[c + 1]; ++q) cand[n_cand++] = cont_tiles[q];
      }
      qsort(cand, n_cand, sizeof *cand, u32_cmp);
      candidates = cand;
    }
    for (size_t a = 0; a < n_cand && !st; ++a) {
      uint32_t i = candidates[a];
      const tsr_symmetry *G = &in->class_group[in->tiles[i].cls];
      int improper_ok = 0;
      for (size_t g = 0; g < G->n_elements; ++g) {
        tsr_sym_kind kd = G->elements[g].kind;
        if (kd == TSR_SYM_MIRROR || kd == TSR_SYM_INVERSION || kd == TSR_SYM_ROTOREFLECTION || kd == TSR_SYM_MIRROR_PENCIL)
          improper_ok = 1;
      }
      /* a copy is reached by a proper or an improper map depending on its class map; the family
         holds both determinants when the group has an improper element */
      double q[3];
      apply3(ls->rotation, in->tiles[i].t, q);
      for (int d = 0; d < 3; ++d) q[d] += ls->translation[d];
      double vi[3] = {0, 0, 0};
      if (G->continuous == 1) apply3(in->tiles[i].class_M, G->principal_axis, vi), apply3(ls->rotation, vi, vi);
      double ti = tile_tol(tiles, in, i);
      size_t begin[27], end[27];
      tsr_ls_cell_ranges(grid, m, q, cell, begin, end);
      for (int rg = 0; rg < 27; ++rg) {
        for (size_t g = begin[rg]; g < end[rg]; ++g) {
          uint32_t j = grid[g].item;
          if (j == i || in->tiles[j].cls != in->tiles[i].cls) continue;
          /* the determinant of ls must be reachable: class maps differ by det, times the group */
          int det_ij = det3(in->tiles[i].class_M) * det3(in->tiles[j].class_M) > 0 ? 1 : -1;
          int det_ls = ls->proper ? 1 : -1;
          if (det_ij != det_ls && !improper_ok) continue;
          double tj = tile_tol(tiles, in, j), tol = ti + tj;
          double dist = sqrt(tsr_sq(q[0] - in->tiles[j].t[0]) + tsr_sq(q[1] - in->tiles[j].t[1]) +
                             tsr_sq(q[2] - in->tiles[j].t[2]));
          if (dist > tol) continue;
          if (G->continuous == 1) {
            double vj[3];
            apply3(in->tiles[j].class_M, G->principal_axis, vj);
            const tsr_tile_info *tf = &tiles->info[i];
            double r = 0.5 * tsr_tile_diagonal(tf);
            double ang_tol = r > 0 ? tol / r : 1e-6;
            double dm = sqrt(tsr_sq(vi[0] - vj[0]) + tsr_sq(vi[1] - vj[1]) + tsr_sq(vi[2] - vj[2]));
            double dp = sqrt(tsr_sq(vi[0] + vj[0]) + tsr_sq(vi[1] + vj[1]) + tsr_sq(vi[2] + vj[2]));
            int both = 0;
            for (size_t e = 0; e < G->n_elements; ++e) both |= G->elements[e].kind == TSR_SYM_HALF_TURN_FAN;
            if (!(dm <= ang_tol || (both && dp <= ang_tol))) continue;
          }
          if (tsr_grow((void **)&ls->joined, &cap, ls->n_joined + 1, sizeof *ls->joined)) {
            st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous join");
            break;
          }
          ls->joined[ls->n_joined][0] = i, ls->joined[ls->n_joined][1] = j;
          ++ls->n_joined;
        }
      }
    }
    if (ls->n_joined) qsort(ls->joined, ls->n_joined, sizeof *ls->joined, tsr_ls_index_pair_cmp);
  }
  free(cont), free(grid), free(list), free(cont_off), free(cont_tiles), free(cand), free(comp_mark);
  return st;
}

tsr_status tsr_local_symmetries_compute(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                        const tsr_local_symmetry_options *options, tsr_device *device,
                                        tsr_local_symmetries *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  tsr_local_symmetry_options o = options ? *options : (tsr_local_symmetry_options){0};
  if (o.neighbour_distance < 0 || !isfinite(o.neighbour_distance))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "neighbour distance must be >= 0, got %g", o.neighbour_distance);
  double rel = o.neighbour_distance > 0 ? o.neighbour_distance : 1e-4;
  int sigma = o.sigma > 0 ? o.sigma : 2;
  int min_pairs = o.min_pairs > 0 ? o.min_pairs : 2; /* cluster support (tessera/scene.h) */
  double eps = o.tolerance > 0 ? o.tolerance : in->tolerance;
  double D = tiles->diagonal > 0 ? tiles->diagonal : 1;
  out->n_tiles = tiles->n_tiles;
  out->n_classes = in->n_classes;
  uint32_t *colour = tsr_alloc_array(tiles->n_tiles + 1, sizeof(uint32_t));
  if (!colour) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
  for (size_t k = 0; k < tiles->n_tiles; ++k) colour[k] = in->tiles[k].cls;
  double t = tsr_now();
  tsr_status st = tsr_neighbour_graph_build(soup, tiles, colour, rel * D, o.threads, &out->graph, err);
  free(colour);
  out->time_graph_s = tsr_now() - t;
  if (st) goto fail;
  t = tsr_now();
  tsr_edge_label_options lo = {.sigma = sigma};
  { /* with --no-reduction too: its components group the pairs in cluster_merge.c */
    st = tsr_edge_labels_compute(tiles, in, &out->graph, &lo, &out->labels, err);
    if (st) goto fail;
  }
  out->time_labels_s = tsr_now() - t;
  t = tsr_now();
  tsr_transform_space ts;
  int reference = !o.no_reduction && o.mapping == TSR_MAPPING_REFERENCE;
  out->mapping = reference ? TSR_MAPPING_REFERENCE : TSR_MAPPING_ALL_PAIRS;
  if (reference) {
    st = tsr_component_classes_compute(tiles, in, &out->graph, &out->labels, &out->classes, err);
    out->time_classes_s = tsr_now() - t;
    if (st) goto fail;
    st = tsr_transform_space_fill_reference(tiles, in, &out->classes, o.all_maps ? NULL : &out->graph, o.max_points, &ts, err);
  } else {
    st = tsr_transform_space_fill(tiles, in, o.no_reduction ? NULL : &out->labels, o.all_maps ? NULL : &out->graph, o.max_points, &ts, err);
  }
  out->time_points_s = tsr_now() - t;
  if (st) goto fail;
  out->basic_pairs = ts.basic_pairs, out->basic_mappings = ts.basic_mappings;
  out->reduced_pairs = ts.reduced_pairs, out->reduced_mappings = ts.reduced_mappings;
  out->n_proper_points = ts.n_proper, out->n_improper_points = ts.n_improper, out->n_continuous_pairs = ts.n_continuous;
  out->filtered_mappings = ts.filtered_mappings;
  out->n_excluded_classes = ts.n_excluded_classes, out->excluded_tiles = ts.excluded_tiles;
  out->excluded_classes = ts.excluded_classes, ts.excluded_classes = NULL; /* moved */
  tsr_meanshift_options mo;
  st = tsr_meanshift_options_from_scene(tsr_ls_frame_epsilon(tiles, in, eps), D, &mo, err);
  if (st) {
    tsr_transform_space_free(&ts);
    goto fail;
  }
  out->mu_t = mo.mu_t, out->mu_q = mo.mu_q, out->bandwidth = mo.bandwidth;
  t = tsr_now();
  size_t cap = 0, cap_left = 0;
  tsr_local_symmetries left = {0};
  st = cluster_side(tiles, in, &ts, 1, device, &mo, min_pairs, out, &cap, &left, &cap_left, err);
  if (!st) st = cluster_side(tiles, in, &ts, 0, device, &mo, min_pairs, out, &cap, &left, &cap_left, err);
  out->time_meanshift_s = tsr_now() - t;
  t = tsr_now();
  if (!st) /* the components of the reduced graph */
    st = tsr_ls_merge_leftovers(tiles, in, out->labels.component, ts.origin,
                                mo.bandwidth / sqrt(mo.mu_t), mo.bandwidth / sqrt(mo.mu_q), min_pairs, &left, out,
                                &cap, err);
  for (size_t k = 0; k < left.n; ++k) free(left.items[k].pairs), free(left.items[k].joined);
  free(left.items);
  if (!st && ts.filtered_mappings) /* the pairs whose maps Γ did not hold (transform_space.c) */
    st = tsr_ls_join_large_groups(tiles, in, reference ? &out->classes : NULL, out->labels.component, out, err);
  if (!st && out->n) qsort(out->items, out->n, sizeof *out->items, tsr_ls_item_cmp); /* items is NULL when none */
  out->time_merge_s = tsr_now() - t;
  t = tsr_now();
  if (!st) {
    double cell = 1 / sqrt(mo.mu_t); /* eps_t */
    st = join_continuous(tiles, in, &ts, cell, reference ? &out->classes : NULL, out, err);
  }
  out->time_join_s = tsr_now() - t;
  tsr_transform_space_free(&ts);
  if (st) goto fail;
  return TSR_OK;
fail:
  tsr_local_symmetries_free(out);
  return st;
}
