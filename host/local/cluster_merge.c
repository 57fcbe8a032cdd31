/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Joining the rarer groups of pairs of mean shift's clusters (thesis App. C "modes merged",
 * §8.3.4 and §8.3.5).
 *
 * Mean shift with a flat kernel puts two points about a bandwidth h apart in one mode or in two
 * depending on the points around them: a third point between them joins them. The translations
 * of Γ are measured at one origin, so two pairs of one local symmetry whose tiles lie far from
 * it are apart by their frames' rotation error times that distance, which can reach h while
 * both pairs pass the tile-level test of one fitted map. Which pairs of a component C onto a
 * component C' end in one mode then depends on which other pairs were mapped: the reference
 * mapping (reference_components.c) and the thesis's all-pairs mapping, which hold other
 * points, cut them differently (on Conference: 2 pairs of C onto C' in one all-pairs mode
 * through a third pair, in two reference modes; 2 pairs in one reference mode that all-pairs
 * sent to modes whose consensus rejected them).
 *
 * So what mean shift leaves in groups too small to count is joined by the test that defines a
 * local symmetry's support. The pool: every cluster cut into its groups (its pairs from one C
 * onto one C', with the cluster's map) of fewer than min_pairs pairs, and every pair that no
 * consensus kept (a cluster of its own map). In order (proper first, more pairs first, then by
 * first pair), each piece A looks up the later pieces of its own (C, C') within 3h of it in Γ (a
 * grid on the translations, cell 3 eps_t; rotations within 3 eps_q) and, until it takes nothing
 * more: refits one map to the centroids of all of them at once, dropping the pair furthest beyond
 * its tolerance until the rest pass (tsr_ls_pair_excess, the test of tsr_ls_pair_supported), and
 * takes every piece whose pairs all stay, provided its own do; then takes each remaining piece
 * whose pairs its map supports as it is. The pieces that reach min_pairs become local symmetries
 * of their own; the clusters they were cut from are left as they are. On Conference this makes
 * the two mappings' groups of at least σ pairs the same, all of them
 * (tests/check_reference_mapping.py). The cost is one grid lookup per piece and a refit over the
 * pairs of its neighbours. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "util.h"
#include "vec3.h"

static int pair_less(const uint32_t a[2], const uint32_t b[2]) {
  return a[0] != b[0] ? a[0] < b[0] : a[1] < b[1];
}

/* the sorted union of two sorted pair lists into u (room for na + nb); returns its size */
static size_t pair_union(const uint32_t (*a)[2], size_t na, const uint32_t (*b)[2], size_t nb, uint32_t (*u)[2]) {
  size_t i = 0, j = 0, k = 0;
  while (i < na || j < nb) {
    const uint32_t *x;
    if (j == nb || (i < na && pair_less(a[i], b[j])))
      x = a[i++];
    else if (i == na || pair_less(b[j], a[i]))
      x = b[j++];
    else
      x = a[i++], ++j;
    u[k][0] = x[0], u[k][1] = x[1], ++k;
  }
  return k;
}

static int all_supported(const tsr_tiles *tiles, const tsr_instancing *in, const double K[9], const double t[3],
                         const uint32_t (*p)[2], size_t n) {
  for (size_t k = 0; k < n; ++k)
    if (!tsr_ls_pair_supported(tiles, in, K, t, p[k][0], p[k][1])) return 0;
  return 1;
}

/* A takes B's pairs (the sorted union; B's map is not used) and B is emptied: 0, -1 out of memory */
static int join_piece(tsr_local_symmetry *A, tsr_local_symmetry *B) {
  uint32_t(*u)[2] = tsr_alloc_array(A->n_pairs + B->n_pairs, sizeof *u);
  if (!u) return -1;
  size_t n = pair_union((const uint32_t(*)[2])A->pairs, A->n_pairs, (const uint32_t(*)[2])B->pairs, B->n_pairs, u);
  free(A->pairs), free(B->pairs);
  A->pairs = u, A->n_pairs = n;
  B->pairs = NULL, B->n_pairs = 0;
  return 0;
}

typedef struct {
  uint32_t (*u)[2];
  double (*a)[3], (*b)[3];
  uint8_t *use, *whole; /* per pair: kept by the fit; per candidate: every pair kept */
  uint32_t *owner;      /* per pair: its candidate (UINT32_MAX for A's own) */
  size_t cap;
} scratch;

static int scratch_reserve(scratch *s, size_t n) {
  if (n <= s->cap) return 0;
  size_t cap = s->cap ? s->cap : 64;
  while (cap < n) cap *= 2;
  void *u = realloc(s->u, cap * sizeof *s->u);
  if (u) s->u = u;
  void *a = realloc(s->a, cap * sizeof *s->a);
  if (a) s->a = a;
  void *b = realloc(s->b, cap * sizeof *s->b);
  if (b) s->b = b;
  void *use = realloc(s->use, cap);
  if (use) s->use = use;
  void *whole = realloc(s->whole, cap);
  if (whole) s->whole = whole;
  void *owner = realloc(s->owner, cap * sizeof *s->owner);
  if (owner) s->owner = owner;
  if (!u || !a || !b || !use || !whole || !owner) return -1;
  s->cap = cap;
  return 0;
}

static void scratch_free(scratch *s) {
  free(s->u), free(s->a), free(s->b), free(s->use), free(s->whole), free(s->owner);
}

static int u32_less(const void *x, const void *y) {
  uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
  return a < b ? -1 : a > b;
}

/* qsort_r order of tile pairs by the components (ctx: per tile) of both ends, then the tiles */
static int pair_group_cmp(const void *x, const void *y, void *ctx) {
  const uint32_t *a = x, *b = y, *comp = ctx;
  uint32_t ga = comp[a[0]], gb = comp[b[0]];
  if (ga != gb) return ga < gb ? -1 : 1;
  ga = comp[a[1]], gb = comp[b[1]];
  if (ga != gb) return ga < gb ? -1 : 1;
  if (a[0] != b[0]) return a[0] < b[0] ? -1 : 1;
  return a[1] < b[1] ? -1 : a[1] > b[1];
}

/* every cluster cut into one per pair of components (comp i, comp j) of its pairs, each with
   the cluster's map; out->items replaced */
static tsr_status split_by_components(const uint32_t *component, tsr_local_symmetries *out, tsr_error *err) {
  size_t n = out->n, m = 0;
  for (size_t k = 0; k < n; ++k) {
    tsr_local_symmetry *ls = &out->items[k];
    qsort_r(ls->pairs, ls->n_pairs, sizeof *ls->pairs, pair_group_cmp, (void *)component);
    for (size_t p = 0; p < ls->n_pairs; ++p)
      m += !p || component[ls->pairs[p][0]] != component[ls->pairs[p - 1][0]] ||
           component[ls->pairs[p][1]] != component[ls->pairs[p - 1][1]];
  }
  tsr_local_symmetry *items = tsr_calloc_array(m + 1, sizeof *items);
  if (!items) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory splitting %zu clusters", n);
  size_t w = 0;
  tsr_status st = TSR_OK;
  for (size_t k = 0; k < n; ++k) {
    tsr_local_symmetry *ls = &out->items[k];
    for (size_t p = 0; p < ls->n_pairs && !st;) {
      size_t e = p + 1;
      while (e < ls->n_pairs && component[ls->pairs[e][0]] == component[ls->pairs[p][0]] &&
             component[ls->pairs[e][1]] == component[ls->pairs[p][1]])
        ++e;
      tsr_local_symmetry *it = &items[w];
      *it = *ls;
      it->n_pairs = e - p, it->n_joined = 0, it->joined = NULL;
      it->pairs = tsr_alloc_array(e - p, sizeof *it->pairs);
      if (!it->pairs) {
        st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory splitting %zu clusters", n);
        break;
      }
      memcpy(it->pairs, ls->pairs + p, (e - p) * sizeof *it->pairs); /* (i, j) order within a group */
      ++w;
      p = e;
    }
  }
  for (size_t k = 0; k < n; ++k) free(out->items[k].pairs), free(out->items[k].joined);
  free(out->items);
  out->items = items, out->n = w;
  return st;
}

/* A and every live candidate piece at once: the map refitted to all their centroids (Horn,
   relative to origin as in Γ, for conditioning; the rotation kept when they are collinear), the
   pair furthest beyond its tolerance (tsr_ls_pair_excess) dropped and the fit repeated until every
   kept pair passes, as a mode's consensus does in local_symmetries.c. When all of A's pairs are
   kept, A takes every piece all of whose pairs are, and the map. Pieces that one map supports
   only together (a group cut apart, each pair with its own slightly turned map: two centroids fix
   no rotation) are joined so, whatever their order. Returns the pieces taken, -1 out of memory. */
static long absorb_consensus(const tsr_tiles *tiles, const tsr_instancing *in, const double origin[3],
                             tsr_local_symmetry *A, tsr_local_symmetries *out, const uint32_t *cand, size_t n_cand,
                             uint8_t *alive, scratch *s) {
  size_t n = A->n_pairs;
  for (size_t c = 0; c < n_cand; ++c)
    if (alive[cand[c]]) n += out->items[cand[c]].n_pairs;
  if (n == A->n_pairs) return 0;
  if (scratch_reserve(s, n > n_cand ? n : n_cand)) return -1;
  size_t m = 0;
  for (size_t q = 0; q < A->n_pairs; ++q) s->u[m][0] = A->pairs[q][0], s->u[m][1] = A->pairs[q][1], s->owner[m++] = UINT32_MAX;
  for (size_t c = 0; c < n_cand; ++c) {
    if (!alive[cand[c]]) continue;
    const tsr_local_symmetry *b = &out->items[cand[c]];
    for (size_t q = 0; q < b->n_pairs; ++q) s->u[m][0] = b->pairs[q][0], s->u[m][1] = b->pairs[q][1], s->owner[m++] = (uint32_t)c;
  }
  for (size_t k = 0; k < m; ++k) {
    for (int d = 0; d < 3; ++d)
      s->a[k][d] = in->tiles[s->u[k][0]].t[d] - origin[d], s->b[k][d] = in->tiles[s->u[k][1]].t[d] - origin[d];
    s->use[k] = 1;
  }
  double K[9], trel[3], t[3], Ko[3];
  memcpy(K, A->rotation, sizeof K);
  apply3(K, origin, Ko);
  for (int d = 0; d < 3; ++d) trel[d] = A->translation[d] + Ko[d] - origin[d];
  for (size_t round = 0; round < m; ++round) {
    tsr_ls_fit_map((const double(*)[3])s->a, (const double(*)[3])s->b, s->use, m, A->proper ? 1 : -1, K, trel);
    apply3(K, origin, Ko);
    for (int d = 0; d < 3; ++d) t[d] = trel[d] + origin[d] - Ko[d]; /* in the input's coordinates */
    size_t worst = SIZE_MAX;
    double worst_excess = 1;
    for (size_t k = 0; k < m; ++k) {
      if (!s->use[k]) continue;
      double x = tsr_ls_pair_excess(tiles, in, K, t, s->u[k][0], s->u[k][1]);
      if (x > worst_excess) worst_excess = x, worst = k;
    }
    if (worst == SIZE_MAX) break;
    s->use[worst] = 0;
  }
  for (size_t k = 0; k < A->n_pairs; ++k)
    if (!s->use[k]) return 0; /* A's own pairs are not all kept: not this map */
  memset(s->whole, 1, n_cand);
  for (size_t k = A->n_pairs; k < m; ++k) /* a piece with a pair dropped stays out */
    if (!s->use[k]) s->whole[s->owner[k]] = 0;
  long absorbed = 0;
  for (size_t c = 0; c < n_cand; ++c) {
    if (!alive[cand[c]] || !s->whole[c]) continue;
    if (join_piece(A, &out->items[cand[c]])) return -1;
    alive[cand[c]] = 0;
    ++absorbed;
  }
  if (absorbed) memcpy(A->rotation, K, sizeof K), memcpy(A->translation, t, sizeof t);
  return absorbed;
}

/* one pass: each live item, in order, absorbs the later live ones within reach (of its own
   component pair only when same_group) that one map supports with it */
static tsr_status merge_pass(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *component,
                             const double origin[3], double reach_t, double reach_q, int same_group,
                             tsr_local_symmetries *out, uint8_t *alive, tsr_error *err) {
  size_t n = out->n;
  tsr_ls_cell_entry *grid = tsr_alloc_array(n + 1, sizeof *grid);
  double(*pos)[3] = tsr_alloc_array(n + 1, sizeof *pos);
  uint32_t *cand = NULL;
  size_t n_cand = 0, cap_cand = 0, m = 0;
  scratch s = {0};
  tsr_status st = TSR_OK;
  if (!grid || !pos) goto nomem;
  for (size_t k = 0; k < n; ++k) { /* t' = t + K o − o: the translation in Γ's coordinates */
    const tsr_local_symmetry *ls = &out->items[k];
    double Ko[3];
    apply3(ls->rotation, origin, Ko);
    for (int d = 0; d < 3; ++d) pos[k][d] = ls->translation[d] + Ko[d] - origin[d];
    if (alive[k]) grid[m].key = tsr_ls_cell_key(pos[k], reach_t), grid[m].item = (uint32_t)k, ++m;
  }
  qsort(grid, m, sizeof *grid, tsr_ls_cell_cmp);
  for (size_t A = 0; A < n; ++A) {
    if (!alive[A]) continue;
    tsr_local_symmetry *a = &out->items[A];
    n_cand = 0;
    size_t begin[27], end[27];
    tsr_ls_cell_ranges(grid, m, pos[A], reach_t, begin, end);
    for (int rg = 0; rg < 27; ++rg)
      for (size_t g = begin[rg]; g < end[rg]; ++g) {
        uint32_t B = grid[g].item;
        const tsr_local_symmetry *b = &out->items[B];
        if (B <= A || !alive[B] || b->proper != a->proper) continue;
        if (same_group && component &&
            (component[b->pairs[0][0]] != component[a->pairs[0][0]] ||
             component[b->pairs[0][1]] != component[a->pairs[0][1]]))
          continue;
        double dt = 0, dq = 0;
        for (int d = 0; d < 3; ++d) dt += tsr_sq(pos[A][d] - pos[B][d]);
        for (int q = 0; q < 9; ++q) dq += tsr_sq(a->rotation[q] - b->rotation[q]);
        if (sqrt(dt) > reach_t || sqrt(dq) > reach_q) continue;
        if (tsr_grow((void **)&cand, &cap_cand, n_cand + 1, sizeof *cand)) goto nomem;
        cand[n_cand++] = B;
      }
    if (!n_cand) continue;
    qsort(cand, n_cand, sizeof *cand, u32_less); /* the visiting order, whatever the cells' */
    for (int changed = 1; changed;) { /* until A takes nothing more: its map improves as it grows */
      long r = absorb_consensus(tiles, in, origin, a, out, cand, n_cand, alive, &s);
      if (r < 0) goto nomem;
      changed = r > 0;
      for (size_t c = 0; c < n_cand; ++c) { /* the rest, one by one, under A's map as it is */
        tsr_local_symmetry *b = &out->items[cand[c]];
        if (!alive[cand[c]] || !all_supported(tiles, in, a->rotation, a->translation, (const uint32_t(*)[2])b->pairs, b->n_pairs))
          continue;
        if (join_piece(a, b)) goto nomem;
        alive[cand[c]] = 0;
        changed = 1;
      }
    }
  }
  goto done;
nomem:
  st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory merging %zu clusters", n);
done:
  free(grid), free(pos), free(cand);
  scratch_free(&s);
  return st;
}

tsr_status tsr_ls_merge_leftovers(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *component,
                                  const double origin[3], double eps_t, double eps_q, int min_pairs,
                                  tsr_local_symmetries *left, tsr_local_symmetries *out, size_t *cap, tsr_error *err) {
  if (!left->n) return TSR_OK;
  tsr_status st = component ? split_by_components(component, left, err) : TSR_OK;
  if (st) return st;
  qsort(left->items, left->n, sizeof *left->items, tsr_ls_item_cmp);
  uint8_t *alive = tsr_alloc_array(left->n + 1, 1);
  if (!alive) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory merging %zu clusters", left->n);
  /* the pieces of min_pairs pairs or more are in out already (their clusters'): only the rarer
     ones are joined */
  for (size_t k = 0; k < left->n; ++k) alive[k] = !component || left->items[k].n_pairs < (size_t)min_pairs;
  const double reach_t = 3 * eps_t, reach_q = 3 * sqrt(2.0) * eps_q; /* 3h; |ΔK|_F ≈ √2 θ */
  st = merge_pass(tiles, in, component, origin, reach_t, reach_q, 1, left, alive, err);
  for (size_t k = 0; k < left->n && !st; ++k) {
    tsr_local_symmetry *ls = &left->items[k];
    if (!alive[k] || ls->n_pairs < (size_t)(min_pairs > 0 ? min_pairs : 1)) continue;
    if (tsr_grow((void **)&out->items, cap, out->n + 1, sizeof *out->items)) {
      st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the local symmetries");
      break;
    }
    out->items[out->n++] = *ls;
    ls->pairs = NULL, ls->joined = NULL, ls->n_pairs = 0;
  }
  free(alive);
  return st;
}
