/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Expanding the hierarchy of instances (thesis Definition 20: every path from the root to a
 * node is one instance of it): depth first from the root, arcs in order, composing the arcs'
 * maps and following their slots down to the input tile every drawn tile stands for. */
#include <stdlib.h>
#include <string.h>

#include "tessera/hierarchy.h"

typedef struct expand_state {
  const tsr_hierarchy *h;
  tsr_hierarchy_visit visit;
  void *user;
  size_t count;
  int stop;
} expand_state;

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

static void compose(const double M[9], const double t[3], const double B[9], const double c[3], double M2[9], double t2[3]) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) M2[3 * i + j] = M[3 * i] * B[j] + M[3 * i + 1] * B[3 + j] + M[3 * i + 2] * B[6 + j];
    t2[i] = M[3 * i] * c[0] + M[3 * i + 1] * c[1] + M[3 * i + 2] * c[2] + t[i];
  }
}

/* input[p]: the input tile position p of node `node` stands for on this path */
static void expand(expand_state *s, size_t node, size_t variant, const double M[9], const double t[3], const uint32_t *input) {
  const tsr_hierarchy_node *N = &s->h->nodes[node];
  for (size_t k = 0; k < N->n_own && !s->stop; ++k) {
    ++s->count;
    const tsr_hierarchy_replacement *r = tsr_hierarchy_replacement_of(N, variant, N->own[k]);
    if (r) {
      double M2[9], t2[3];
      compose(M, t, r->M, r->t, M2, t2);
      if (s->visit && s->visit(s->user, node, r->tile, M2, t2, input[N->own[k]])) s->stop = 1;
    } else if (s->visit && s->visit(s->user, node, N->tiles[N->own[k]], M, t, input[N->own[k]])) {
      s->stop = 1;
    }
  }
  for (size_t a = 0; a < N->n_arcs && !s->stop; ++a) {
    const tsr_hierarchy_arc *A = &N->arcs[a];
    const tsr_hierarchy_node *C = &s->h->nodes[A->child];
    double M2[9], t2[3];
    compose(M, t, A->M, A->t, M2, t2);
    uint32_t *in2 = malloc((C->n_tiles + 1) * sizeof *in2);
    if (!in2) {
      s->stop = 1;
      return;
    }
    for (size_t q = 0; q < C->n_tiles; ++q) in2[q] = input[A->slots[q]];
    expand(s, A->child, tsr_hierarchy_arc_variant(N, variant, a), M2, t2, in2);
    free(in2);
  }
}

size_t tsr_hierarchy_expand(const tsr_hierarchy *h, tsr_hierarchy_visit visit, void *user) {
  if (!h || !h->n_nodes) return 0;
  expand_state s = {h, visit, user, 0, 0};
  const tsr_hierarchy_node *R = &h->nodes[0];
  uint32_t *input = malloc((R->n_tiles + 1) * sizeof *input);
  if (!input) return 0;
  memcpy(input, R->tiles, R->n_tiles * sizeof *input);
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  expand(&s, 0, 0, I, zero, input);
  free(input);
  return s.count;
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
