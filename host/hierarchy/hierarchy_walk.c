/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The one walk of the hierarchy of instances (thesis Definition 20: every path from the root to
 * a node is one instance of it): depth first from the root, own tiles then arcs in order,
 * composing the arcs' maps (as each encoding writes them) and following their slots down to the
 * input tile every drawn tile stands for, every index checked on the way. The expansion, the
 * lossless check, the placements and the report are its visits. Also the node accessors
 * (replacements, arc variants) and tsr_hierarchy_free. */
#include <stdlib.h>
#include <string.h>

#include "tessera/hierarchy.h"
#include "util.h"
#include "vec3.h"

const tsr_hierarchy_replacement *tsr_hierarchy_replacement_of(const tsr_hierarchy_node *N, size_t variant,
                                                               uint32_t position) {
  if (!N || variant >= N->n_variants) return NULL;
  const tsr_hierarchy_variant *V = &N->variants[variant];
  size_t lo = 0, hi = V->n_replaced; /* sorted by position */
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (V->replaced[mid].position < position) lo = mid + 1;
    else hi = mid;
  }
  return lo < V->n_replaced && V->replaced[lo].position == position ? &V->replaced[lo] : NULL;
}

uint32_t tsr_hierarchy_arc_variant(const tsr_hierarchy_node *N, size_t variant, size_t arc) {
  if (!N || variant >= N->n_variants || arc >= N->n_arcs || !N->variants[variant].arc_variants) return 0;
  return N->variants[variant].arc_variants[arc];
}

int tsr_hierarchy_own_differs(const tsr_hierarchy_node *N, size_t variant, size_t k) {
  if (!N || !variant || variant >= N->n_variants || k >= N->n_own) return 0;
  const tsr_hierarchy_replacement *a = tsr_hierarchy_replacement_of(N, variant, N->own[k]);
  const tsr_hierarchy_replacement *b = tsr_hierarchy_replacement_of(N, 0, N->own[k]);
  if (!a || !b) return a != b;
  return a->tile != b->tile || memcmp(a->M, b->M, sizeof a->M) || memcmp(a->t, b->t, sizeof a->t);
}

int tsr_hierarchy_arc_differs(const tsr_hierarchy_node *N, size_t variant, size_t arc) {
  if (!N || !variant || variant >= N->n_variants) return 0;
  return tsr_hierarchy_arc_variant(N, variant, arc) != tsr_hierarchy_arc_variant(N, 0, arc);
}

enum { MAX_MAPS = 8 };

typedef struct walk_state {
  const tsr_hierarchy *h;
  const tsr_encoding *const *encs;
  size_t n_maps;
  tsr_hierarchy_draw_visit visit;
  void *user;
  tsr_error *err;
  tsr_status st;
  int stopped;
} walk_state;

/* The path's maps (A, b) after the map (M, t), each as its encoding writes it. */
static void compose_encoded(const walk_state *w, const double (*A)[9], const double (*b)[3], const double M[9],
                            const double t[3], double (*A2)[9], double (*b2)[3]) {
  for (size_t e = 0; e < w->n_maps; ++e) {
    double Me[9], te[3];
    memcpy(Me, M, sizeof Me), memcpy(te, t, sizeof te);
    const tsr_encoding *enc = w->encs ? w->encs[e] : NULL;
    if (enc && enc->transform) enc->transform(Me, te, enc->user);
    affine_compose(A[e], b[e], Me, te, A2[e], b2[e]);
  }
}

static int fail(walk_state *w, tsr_status st, const char *what, size_t node, size_t index, size_t bound) {
  w->st = tsr_error_set(w->err, st, "hierarchy: node %zu: %s %zu out of range (%zu)", node, what, index, bound);
  return -1;
}

/* input[p]: the input tile that position p of node `ni` stands for on this path. Returns 0 to go
 * on, nonzero once the walk ends (stopped by the visit, or failed with w->st set). */
static int walk_node(walk_state *w, size_t ni, size_t variant, const uint32_t *input, const double (*A)[9],
                     const double (*b)[3], size_t depth) {
  const tsr_hierarchy *h = w->h;
  const tsr_hierarchy_node *N = &h->nodes[ni];
  size_t n_tiles = h->nodes[0].n_tiles;
  if (depth > h->n_nodes) {
    w->st = tsr_error_set(w->err, TSR_ERR_ARGUMENT, "hierarchy: a path through node %zu is longer than the %zu nodes (a cycle)",
                          ni, h->n_nodes);
    return -1;
  }
  if (variant && variant >= N->n_variants) return fail(w, TSR_ERR_ARGUMENT, "variant", ni, variant, N->n_variants);
  for (size_t k = 0; k < N->n_own; ++k) {
    uint32_t pos = N->own[k];
    if (pos >= N->n_tiles) return fail(w, TSR_ERR_ARGUMENT, "own position", ni, pos, N->n_tiles);
    if (N->tiles[pos] >= n_tiles) return fail(w, TSR_ERR_ARGUMENT, "tile", ni, N->tiles[pos], n_tiles);
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(N, variant, pos);
    if (rep && rep->tile >= n_tiles) return fail(w, TSR_ERR_ARGUMENT, "replacement tile", ni, rep->tile, n_tiles);
    double A2[MAX_MAPS][9], b2[MAX_MAPS][3];
    if (rep) compose_encoded(w, A, b, rep->M, rep->t, A2, b2);
    tsr_hierarchy_draw d = {.node = ni, .variant = variant, .depth = depth, .position = pos,
                            .tile = rep ? rep->tile : N->tiles[pos], .input = input[pos], .replacement = rep,
                            .n_maps = w->n_maps, .M = rep ? (const double (*)[9])A2 : A, .t = rep ? (const double (*)[3])b2 : b};
    if (w->visit && w->visit(w->user, &d)) return w->stopped = 1, 1;
  }
  for (size_t a = 0; a < N->n_arcs; ++a) {
    const tsr_hierarchy_arc *arc = &N->arcs[a];
    if (arc->child >= h->n_nodes || arc->child == ni) return fail(w, TSR_ERR_ARGUMENT, "arc child", ni, arc->child, h->n_nodes);
    const tsr_hierarchy_node *C = &h->nodes[arc->child];
    uint32_t *child_input = tsr_alloc_array(C->n_tiles + 1, sizeof(uint32_t));
    if (!child_input) {
      w->st = tsr_error_set(w->err, TSR_ERR_MEMORY, "hierarchy: out of memory for a path through node %zu", ni);
      return -1;
    }
    for (size_t q = 0; q < C->n_tiles; ++q) {
      if (arc->slots[q] >= N->n_tiles) {
        free(child_input);
        return fail(w, TSR_ERR_ARGUMENT, "arc slot", ni, arc->slots[q], N->n_tiles);
      }
      child_input[q] = input[arc->slots[q]];
    }
    double A2[MAX_MAPS][9], b2[MAX_MAPS][3];
    compose_encoded(w, A, b, arc->M, arc->t, A2, b2);
    int r = walk_node(w, arc->child, tsr_hierarchy_arc_variant(N, variant, a), child_input, (const double (*)[9])A2,
                      (const double (*)[3])b2, depth + 1);
    free(child_input);
    if (r) return r;
  }
  return 0;
}

tsr_status tsr_hierarchy_walk(const tsr_hierarchy *h, const tsr_encoding *const *encodings, size_t n_encodings,
                              tsr_hierarchy_draw_visit visit, void *user, int *stopped, tsr_error *err) {
  if (stopped) *stopped = 0;
  if (!h || !h->n_nodes) return TSR_OK;
  if (n_encodings > MAX_MAPS)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy walk: %zu encodings (at most %d)", n_encodings, (int)MAX_MAPS);
  walk_state w = {.h = h, .encs = encodings, .n_maps = n_encodings ? n_encodings : 1, .visit = visit, .user = user,
                  .err = err, .st = TSR_OK};
  const tsr_hierarchy_node *R = &h->nodes[0];
  for (size_t q = 0; q < R->n_tiles; ++q)
    if (R->tiles[q] >= R->n_tiles)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: node 0 (the root): tile %u out of range (%zu)", R->tiles[q], R->n_tiles);
  double A[MAX_MAPS][9], b[MAX_MAPS][3];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (size_t e = 0; e < w.n_maps; ++e) memcpy(A[e], I, sizeof I), b[e][0] = b[e][1] = b[e][2] = 0;
  walk_node(&w, 0, 0, R->tiles, (const double (*)[9])A, (const double (*)[3])b, 0);
  if (stopped) *stopped = w.stopped;
  return w.st;
}

typedef struct expand_state {
  tsr_hierarchy_visit visit;
  void *user;
  size_t count;
} expand_state;

static int expand_visit(void *user, const tsr_hierarchy_draw *d) {
  expand_state *s = user;
  s->count++;
  return s->visit && s->visit(s->user, d->node, d->tile, d->M[0], d->t[0], d->input);
}

tsr_status tsr_hierarchy_expand(const tsr_hierarchy *h, tsr_hierarchy_visit visit, void *user, size_t *count,
                                tsr_error *err) {
  expand_state s = {visit, user, 0};
  tsr_status st = tsr_hierarchy_walk(h, NULL, 0, expand_visit, &s, NULL, err);
  if (count) *count = s.count;
  return st;
}

void tsr_hierarchy_free(tsr_hierarchy *h) {
  if (!h) return;
  for (size_t i = 0; i < h->n_nodes; ++i) {
    tsr_hierarchy_node *N = &h->nodes[i];
    for (size_t a = 0; a < N->n_arcs; ++a) free(N->arcs[a].slots);
    for (size_t v = 0; v < N->n_variants; ++v) free(N->variants[v].arc_variants), free(N->variants[v].replaced);
    free(N->arcs), free(N->tiles), free(N->own), free(N->variants);
  }
  free(h->nodes);
  memset(h, 0, sizeof *h);
}
