/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Filling the transformation space Γ = R³ × RP³ (thesis §8.3.2–8.3.3, Algorithms 3 and 4,
 * Theorem 9), with the reduction of §8.3.5.
 *
 * For two congruent tiles i, j with class maps M_i, M_j from the representative (centred) and
 * centroids p_i, p_j, every isometry mapping i onto j is K = M_j G M_i^T for G in the
 * representative's group (Property 4; Algorithm 4's "all frames of T_i times all frames of T_j"
 * reduces to this), with translation t = p_j − K p_i (Algorithm 3, line 3). Proper K go to Γ⁺
 * as (t, q(K)); improper K to Γ⁻ as (t, q(−K)) — −K is a rotation because det K = −1 in 3-D.
 * The reverse map of Algorithm 3 is the map of the ordered pair (j, i), which is generated as
 * such when both tiles are in one component; across components only CC_a ⇝ CC_b, b > a, is
 * generated (§8.3.5: the reverse direction holds the same information).
 *
 * Translations are of the maps in coordinates centred on the scene's bounding-box centre, so
 * their size (and rounding) is that of the scene, not of its distance from the origin.
 *
 * Continuous groups are kept analytic (tsr_continuous_pair): the maps of a revolution pair are
 * the curve C_ij(t) of Theorem 9 (every rotation taking the axis v_i to v_j, translation
 * p_j − R p_i), those of a spherical pair every rotation with its translation on the sphere of
 * centre p_j and radius |p_i|; local_symmetries.c joins them to the discrete clusters. */
#include <math.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "tessera/scene.h"
#include "util.h"
#include "vec3.h"


void tsr_quaternion_from_matrix(const double R[9], double q[4]) {
  double tr = R[0] + R[4] + R[8];
  double w, x, y, z;
  if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
    w = 0.5 * sqrt(fmax(0, 1 + tr));
    double f = 0.25 / w;
    x = (R[7] - R[5]) * f, y = (R[2] - R[6]) * f, z = (R[3] - R[1]) * f;
  } else if (R[0] >= R[4] && R[0] >= R[8]) {
    x = 0.5 * sqrt(fmax(0, 1 + R[0] - R[4] - R[8]));
    double f = 0.25 / x;
    w = (R[7] - R[5]) * f, y = (R[1] + R[3]) * f, z = (R[2] + R[6]) * f;
  } else if (R[4] >= R[8]) {
    y = 0.5 * sqrt(fmax(0, 1 - R[0] + R[4] - R[8]));
    double f = 0.25 / y;
    w = (R[2] - R[6]) * f, x = (R[1] + R[3]) * f, z = (R[5] + R[7]) * f;
  } else {
    z = 0.5 * sqrt(fmax(0, 1 - R[0] - R[4] + R[8]));
    double f = 0.25 / z;
    w = (R[3] - R[1]) * f, x = (R[2] + R[6]) * f, y = (R[5] + R[7]) * f;
  }
  double n = sqrt(w * w + x * x + y * y + z * z);
  q[0] = w / n, q[1] = x / n, q[2] = y / n, q[3] = z / n;
  /* canonical sign: w > 0, or the first non-zero component positive */
  int k = 0;
  while (k < 3 && q[k] == 0) ++k;
  if (q[k] < 0)
    for (int i = 0; i < 4; ++i) q[i] = -q[i];
}

void tsr_matrix_from_quaternion(const double q[4], double R[9]) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

void tsr_transform_space_free(tsr_transform_space *s) {
  if (!s) return;
  free(s->proper), free(s->improper), free(s->proper_pair), free(s->improper_pair), free(s->continuous);
  free(s->excluded_classes);
  memset(s, 0, sizeof *s);
}

static int has_kind(const tsr_symmetry *g, tsr_sym_kind k) {
  for (size_t i = 0; i < g->n_elements; ++i)
    if (g->elements[i].kind == k) return 1;
  return 0;
}

static int has_improper(const tsr_symmetry *g) {
  for (size_t i = 0; i < g->n_elements; ++i) {
    tsr_sym_kind k = g->elements[i].kind;
    if (k == TSR_SYM_MIRROR || k == TSR_SYM_INVERSION || k == TSR_SYM_ROTOREFLECTION || k == TSR_SYM_MIRROR_PENCIL) return 1;
  }
  return 0;
}

typedef struct {
  uint32_t cls, comp, tile;
} member;

static int member_cmp(const void *x, const void *y) {
  const member *a = x, *b = y;
  if (a->cls != b->cls) return a->cls < b->cls ? -1 : 1;
  if (a->comp != b->comp) return a->comp < b->comp ? -1 : 1;
  return a->tile < b->tile ? -1 : a->tile > b->tile;
}

static int push_point(tsr_gamma_point **pts, uint32_t (**pairs)[2], size_t *n, size_t *cap, const double K[9],
                      const double pi[3], const double pj[3], uint32_t i, uint32_t j, int improper) {
  if (*n == *cap) {
    size_t c = *cap;
    if (tsr_grow((void **)pts, &c, *n + 1, sizeof **pts)) return -1;
    size_t c2 = *cap;
    if (tsr_grow((void **)pairs, &c2, *n + 1, sizeof **pairs)) return -1;
    *cap = c < c2 ? c : c2;
  }
  tsr_gamma_point *p = &(*pts)[*n];
  for (int r = 0; r < 3; ++r) p->t[r] = pj[r] - (K[3 * r] * pi[0] + K[3 * r + 1] * pi[1] + K[3 * r + 2] * pi[2]);
  double R[9];
  for (int k = 0; k < 9; ++k) R[k] = improper ? -K[k] : K[k];
  tsr_quaternion_from_matrix(R, p->q);
  (*pairs)[*n][0] = i, (*pairs)[*n][1] = j;
  ++*n;
  return 0;
}

/* growing arrays of one fill */
typedef struct {
  tsr_transform_space *out;
  size_t cap_p, cap_i, cap_c, max_points;
  /* the neighbours' test for large groups (NULL: every map of every pair) */
  const tsr_tiles *tiles;
  const size_t *adj_off;  /* CSR of G_N: the neighbours of tile k are adj[adj_off[k] .. adj_off[k + 1]) */
  const uint32_t *adj;
  const uint8_t *excluded; /* per class: left out of Γ (the bound was reached with it) */
  uint32_t over_class;     /* the class whose pair reached the bound (TSR_ERR_RANGE) */
} fill_state;

/* Whether x -> K x + t (world coordinates) maps some neighbour c of i onto a neighbour d of j
 * of c's class, as a cluster's pair (tsr_ls_pair_supported); -1 when i and j have no pair of
 * congruent neighbours at all (nothing to test). */
static int neighbours_agree(const fill_state *fs, const tsr_instancing *in, uint32_t i, uint32_t j, const double K[9],
                            const double t[3]) {
  int tested = 0;
  for (size_t a = fs->adj_off[i]; a < fs->adj_off[i + 1]; ++a)
    for (size_t b = fs->adj_off[j]; b < fs->adj_off[j + 1]; ++b) {
      uint32_t c = fs->adj[a], d = fs->adj[b];
      if (in->tiles[c].cls != in->tiles[d].cls) continue;
      tested = 1;
      if (tsr_ls_pair_supported(fs->tiles, in, K, t, c, d)) return 1;
    }
  return tested ? 0 : -1;
}

/* The maps of the ordered pair i -> j of congruent tiles (class group G): every M_j G M_i^T
 * (Property 4), or only the one closest to the rotation `near` (when not NULL), plus the
 * reverse maps j -> i when `reverse`; a continuous group gives tsr_continuous_pair entries. */
static tsr_status add_pair(fill_state *fs, const tsr_instancing *in, const tsr_symmetry *G, uint32_t i, uint32_t j,
                           int reverse, const double *near, tsr_error *err) {
  tsr_transform_space *out = fs->out;
  if (fs->excluded && fs->excluded[in->tiles[i].cls]) return TSR_OK;
  size_t order = G->continuous ? 1 : (G->n_elements ? G->n_elements : 1);
  ++out->reduced_pairs;
  out->reduced_mappings += near ? 1 : order;
  const tsr_tile_instance *ti = &in->tiles[i], *tj = &in->tiles[j];
  double pi[3], pj[3];
  for (int d = 0; d < 3; ++d) pi[d] = ti->t[d] - out->origin[d], pj[d] = tj->t[d] - out->origin[d];
  if (G->continuous) {
    for (int rev = 0; rev <= reverse; ++rev) {
      if (tsr_grow((void **)&out->continuous, &fs->cap_c, out->n_continuous + 1, sizeof *out->continuous))
        return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the continuous pairs");
      tsr_continuous_pair *c = &out->continuous[out->n_continuous++];
      c->i = rev ? j : i, c->j = rev ? i : j;
      c->kind = G->continuous == 2 ? TSR_CONTINUOUS_SPHERICAL : TSR_CONTINUOUS_REVOLUTION;
      c->both_signs = G->continuous == 1 && has_kind(G, TSR_SYM_HALF_TURN_FAN);
      c->proper = 1;
      c->improper = has_improper(G);
    }
    return TSR_OK;
  }
  if (out->n_proper + out->n_improper + 2 * order > fs->max_points) {
    fs->over_class = ti->cls; /* the caller leaves the class out and fills again */
    return tsr_error_set(err, TSR_ERR_RANGE, "the transformation space would hold more than %zu points (%zu tile pairs so far)",
                         fs->max_points, out->reduced_pairs);
  }
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  int filtered = fs->adj_off && order > TSR_LARGE_GROUP_ORDER;
  size_t best = SIZE_MAX;
  double best_d = INFINITY, Kbest[9];
  for (size_t g = 0; g < order; ++g) {
    const double *Gm = G->n_elements ? G->elements[g].matrix : I;
    double MG[9], K[9];
    /* K = M_j G M_i^T */
    for (int r = 0; r < 3; ++r)
      for (int c2 = 0; c2 < 3; ++c2)
        MG[3 * r + c2] = tj->class_M[3 * r] * Gm[c2] + tj->class_M[3 * r + 1] * Gm[3 + c2] + tj->class_M[3 * r + 2] * Gm[6 + c2];
    for (int r = 0; r < 3; ++r)
      for (int c2 = 0; c2 < 3; ++c2)
        K[3 * r + c2] = MG[3 * r] * ti->class_M[3 * c2] + MG[3 * r + 1] * ti->class_M[3 * c2 + 1] +
                        MG[3 * r + 2] * ti->class_M[3 * c2 + 2];
    if (near) { /* keep the element closest to the given map */
      double d = 0;
      for (int q = 0; q < 9; ++q) d += (K[q] - near[q]) * (K[q] - near[q]);
      if (d < best_d) best_d = d, best = g, memcpy(Kbest, K, sizeof K);
      if (g + 1 < order) continue;
      memcpy(K, Kbest, sizeof K);
    }
    (void)best;
    if (!near && filtered) { /* a large group: only the maps some neighbour pair agrees with */
      double tw[3];
      for (int r = 0; r < 3; ++r) tw[r] = tj->t[r] - (K[3 * r] * ti->t[0] + K[3 * r + 1] * ti->t[1] + K[3 * r + 2] * ti->t[2]);
      int agree = neighbours_agree(fs, in, i, j, K, tw);
      if (agree < 0) filtered = 0; /* no congruent neighbours: every map, as for a small group */
      else if (!agree) {
        ++out->filtered_mappings;
        continue;
      }
    }
    int improper = det3(K) < 0;
    int rc = improper ? push_point(&out->improper, &out->improper_pair, &out->n_improper, &fs->cap_i, K, pi, pj, i, j, 1)
                      : push_point(&out->proper, &out->proper_pair, &out->n_proper, &fs->cap_p, K, pi, pj, i, j, 0);
    if (!rc && reverse) { /* K^-1 = K^T, t~ = p_i - K^T p_j = -K^T t */
      double KT[9];
      for (int r = 0; r < 3; ++r)
        for (int c2 = 0; c2 < 3; ++c2) KT[3 * r + c2] = K[3 * c2 + r];
      rc = improper ? push_point(&out->improper, &out->improper_pair, &out->n_improper, &fs->cap_i, KT, pj, pi, j, i, 1)
                    : push_point(&out->proper, &out->proper_pair, &out->n_proper, &fs->cap_p, KT, pj, pi, j, i, 0);
    }
    if (rc)
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for %zu points of the transformation space",
                           out->n_proper + out->n_improper);
  }
  return TSR_OK;
}

static void scene_origin(const tsr_tiles *tiles, double origin[3]) {
  size_t nt = tiles->n_tiles;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t k = 0; k < nt; ++k)
    for (int d = 0; d < 3; ++d) {
      if (tiles->info[k].bbox_min[d] < lo[d]) lo[d] = tiles->info[k].bbox_min[d];
      if (tiles->info[k].bbox_max[d] > hi[d]) hi[d] = tiles->info[k].bbox_max[d];
    }
  for (int d = 0; d < 3; ++d) origin[d] = nt ? 0.5 * (lo[d] + hi[d]) : 0;
}

static tsr_status fill_all_pairs(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_edge_labels *labels,
                                 fill_state *fsp, tsr_error *err) {
  tsr_transform_space *out = fsp->out;
  size_t nt = tiles->n_tiles;
  scene_origin(tiles, out->origin);
  member *mem = tsr_alloc_array(nt + 1, sizeof *mem);
  if (!mem) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the transformation space");
  size_t nm = 0;
  for (size_t k = 0; k < nt; ++k) {
    if (!(tiles->info[k].area > 0)) continue;
    mem[nm].cls = in->tiles[k].cls, mem[nm].comp = labels ? labels->component[k] : 0, mem[nm].tile = (uint32_t)k;
    ++nm;
  }
  qsort(mem, nm, sizeof *mem, member_cmp);
  fill_state fs = *fsp;
  tsr_status st = TSR_OK;
  for (size_t s = 0; s < nm && !st;) {
    size_t e = s;
    while (e < nm && mem[e].cls == mem[s].cls) ++e;
    const tsr_symmetry *G = &in->class_group[mem[s].cls];
    size_t n = e - s, order = G->continuous ? 1 : (G->n_elements ? G->n_elements : 1);
    out->basic_pairs += n * (n - 1);
    out->basic_mappings += n * (n - 1) * order;
    for (size_t a = s; a < e && !st; ++a)
      for (size_t b = s; b < e && !st; ++b) {
        if (a == b) continue;
        /* CC_a ⇝ CC_b for comp(a) <= comp(b) only; across components the reverse maps are
           added from the forward ones (Algorithm 3, lines 7-9 and 12-14) */
        int reverse = labels && mem[b].comp > mem[a].comp;
        if (labels && mem[b].comp < mem[a].comp) continue;
        st = add_pair(&fs, in, G, mem[a].tile, mem[b].tile, reverse, NULL, err);
      }
    s = e;
  }
  free(mem);
  *fsp = fs;
  return st;
}

typedef struct {
  uint32_t cls, comp, tile, role; /* role 0: a tile of a reference component, 1: of its second copy */
} ref_member;

static int ref_member_cmp(const void *x, const void *y) {
  const ref_member *a = x, *b = y;
  if (a->cls != b->cls) return a->cls < b->cls ? -1 : 1;
  if (a->role != b->role) return a->role < b->role ? -1 : 1;
  if (a->comp != b->comp) return a->comp < b->comp ? -1 : 1;
  return a->tile < b->tile ? -1 : a->tile > b->tile;
}

static tsr_status fill_reference(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_component_classes *cc,
                                 fill_state *fsp, tsr_error *err) {
  tsr_transform_space *out = fsp->out;
  size_t nt = tiles->n_tiles;
  scene_origin(tiles, out->origin);
  /* basic counts, as the all-pairs fill reports them */
  {
    size_t *count = tsr_calloc_array(in->n_classes + 1, sizeof(size_t));
    if (!count) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the transformation space");
    for (size_t k = 0; k < nt; ++k)
      if (tiles->info[k].area > 0) ++count[in->tiles[k].cls];
    for (size_t c = 0; c < in->n_classes; ++c) {
      const tsr_symmetry *G = &in->class_group[c];
      size_t n = count[c], order = G->continuous ? 1 : (G->n_elements ? G->n_elements : 1);
      if (n < 2) continue;
      out->basic_pairs += n * (n - 1);
      out->basic_mappings += n * (n - 1) * order;
    }
    free(count);
  }
  ref_member *mem = tsr_alloc_array(nt + 1, sizeof *mem);
  if (!mem) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the transformation space");
  size_t nm = 0;
  for (size_t k = 0; k < nt; ++k) {
    if (!(tiles->info[k].area > 0)) continue;
    uint32_t c = cc->comp[k], r = cc->ref[c];
    if (r != c && cc->second[r] != c) continue;
    mem[nm++] = (ref_member){in->tiles[k].cls, c, (uint32_t)k, r == c ? 0u : 1u};
  }
  qsort(mem, nm, sizeof *mem, ref_member_cmp);
  fill_state fs = *fsp;
  tsr_status st = TSR_OK;
  for (size_t s = 0; s < nm && !st;) {
    size_t e = s, e0 = s; /* [s, e0): reference tiles of the class, [e0, e): second copies */
    while (e < nm && mem[e].cls == mem[s].cls) ++e;
    while (e0 < e && mem[e0].role == 0) ++e0;
    const tsr_symmetry *G = &in->class_group[mem[s].cls];
    for (size_t a = s; a < e0 && !st; ++a) {
      for (size_t b = s; b < e0 && !st; ++b) {
        if (a == b) continue;
        if (mem[a].comp == mem[b].comp) /* inside a reference: every ordered pair */
          st = add_pair(&fs, in, G, mem[a].tile, mem[b].tile, 0, NULL, err);
        else if (mem[a].comp < mem[b].comp) /* two classes: forward and reverse (Algorithm 3) */
          st = add_pair(&fs, in, G, mem[a].tile, mem[b].tile, 1, NULL, err);
      }
      /* a reference onto its class's second copy (stands for every two copies of the class) */
      for (size_t b = e0; b < e && !st; ++b)
        if (cc->ref[mem[b].comp] == mem[a].comp) st = add_pair(&fs, in, G, mem[a].tile, mem[b].tile, 0, NULL, err);
    }
    s = e;
  }
  /* every other copy: its copy map S_c from the reference, one point per tile */
  for (size_t k = 0; k < nt && !st; ++k) {
    if (!(tiles->info[k].area > 0)) continue;
    uint32_t c = cc->comp[k], r = cc->ref[c];
    if (r == c || cc->second[r] == c || cc->comp_off[r + 1] - cc->comp_off[r] < 2) continue;
    uint32_t x = cc->corr[k];
    st = add_pair(&fs, in, &in->class_group[in->tiles[x].cls], x, (uint32_t)k, 0, cc->rot[c], err);
  }
  free(mem);
  *fsp = fs;
  return st;
}

/* G_N as adjacency lists (CSR), both directions of every edge. */
static tsr_status neighbour_lists(const tsr_neighbour_graph *g, size_t nt, size_t **off_out, uint32_t **adj_out, tsr_error *err) {
  size_t *off = tsr_calloc_array(nt + 2, sizeof(size_t));
  uint32_t *adj = tsr_alloc_array(2 * g->n_edges + 1, sizeof(uint32_t));
  if (!off || !adj) {
    free(off), free(adj);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the neighbour lists of %zu tiles", nt);
  }
  for (size_t e = 0; e < g->n_edges; ++e) ++off[g->edges[e][0] + 2], ++off[g->edges[e][1] + 2];
  for (size_t k = 0; k < nt; ++k) off[k + 2] += off[k + 1];
  for (size_t e = 0; e < g->n_edges; ++e) adj[off[g->edges[e][0] + 1]++] = g->edges[e][1], adj[off[g->edges[e][1] + 1]++] = g->edges[e][0];
  *off_out = off, *adj_out = adj;
  return TSR_OK;
}

/* One fill of either kind under the bound; when a class's pairs reach it, that class is left
 * out and Γ filled again without it, until the rest fits (each round leaves out one more
 * class, so this ends). */
static tsr_status fill_within_bound(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_edge_labels *labels,
                                    const tsr_component_classes *cc, const tsr_neighbour_graph *graph, size_t max_points,
                                    tsr_transform_space *out, tsr_error *err) {
  double t0 = tsr_now();
  memset(out, 0, sizeof *out);
  if (!max_points) max_points = (size_t)1 << 25; /* 2 GiB of points and pairs */
  size_t *adj_off = NULL;
  uint32_t *adj = NULL;
  uint8_t *excluded = tsr_calloc_array(in->n_classes + 1, 1);
  if (!excluded) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the transformation space");
  tsr_status st = graph ? neighbour_lists(graph, tiles->n_tiles, &adj_off, &adj, err) : TSR_OK;
  while (!st) {
    fill_state fs = {.out = out, .max_points = max_points, .tiles = tiles, .adj_off = adj_off, .adj = adj,
                     .excluded = excluded, .over_class = UINT32_MAX};
    st = cc ? fill_reference(tiles, in, cc, &fs, err) : fill_all_pairs(tiles, in, labels, &fs, err);
    if (st != TSR_ERR_RANGE || fs.over_class == UINT32_MAX || excluded[fs.over_class]) break;
    excluded[fs.over_class] = 1;
    double origin[3];
    memcpy(origin, out->origin, sizeof origin);
    tsr_transform_space_free(out);
    memcpy(out->origin, origin, sizeof origin);
    st = TSR_OK;
    if (err) memset(err, 0, sizeof *err);
  }
  if (!st) {
    for (size_t c = 0; c < in->n_classes; ++c) out->n_excluded_classes += excluded[c];
    if (out->n_excluded_classes) {
      out->excluded_classes = tsr_alloc_array(out->n_excluded_classes, sizeof(uint32_t));
      if (!out->excluded_classes) st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the transformation space");
      size_t n = 0;
      for (size_t c = 0; c < in->n_classes && !st; ++c)
        if (excluded[c]) out->excluded_classes[n++] = (uint32_t)c;
      for (size_t k = 0; k < tiles->n_tiles; ++k) out->excluded_tiles += excluded[in->tiles[k].cls];
    }
  }
  free(excluded), free(adj_off), free(adj);
  if (st)
    tsr_transform_space_free(out);
  else
    out->time_s = tsr_now() - t0;
  return st;
}

tsr_status tsr_transform_space_fill(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_edge_labels *labels,
                                    const tsr_neighbour_graph *graph, size_t max_points, tsr_transform_space *out,
                                    tsr_error *err) {
  return fill_within_bound(tiles, in, labels, NULL, graph, max_points, out, err);
}

tsr_status tsr_transform_space_fill_reference(const tsr_tiles *tiles, const tsr_instancing *in,
                                              const tsr_component_classes *cc, const tsr_neighbour_graph *graph,
                                              size_t max_points, tsr_transform_space *out, tsr_error *err) {
  return fill_within_bound(tiles, in, NULL, cc, graph, max_points, out, err);
}
