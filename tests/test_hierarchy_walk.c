/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The one walk of the hierarchy (tsr_hierarchy_walk, host/hierarchy/hierarchy_walk.c; thesis
 * Definition 20: every path from the root is one instance) against a reference written here:
 * an explicit-stack expansion of random hand-built hierarchies (nodes with own tiles, arcs with
 * slots and maps, variants with replacements), with one map unencoded and one through an
 * encoding that rounds what it writes. Then every kind of broken index, one at a time, must give
 * TSR_ERR_ARGUMENT naming the node (never a crash: the sanitizer build runs this too), a cycle
 * must be found, and a visit that stops must stop the walk there. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/hierarchy.h"

static size_t rng_below(tsr_rng *r, size_t n) { return n ? (size_t)(tsr_rng_next(r) % n) : 0; }

enum { MAX_NODES = 24, MAX_DRAWS = 100000 };

typedef struct draw_rec {
  size_t node;
  uint32_t position, tile, input;
  double M[2][9], t[2][3];
} draw_rec;

typedef struct recorder {
  draw_rec *d;
  size_t n, stop_after;
} recorder;

static void random_map(tsr_rng *r, double M[9], double t[3]) {
  double R[9];
  tsr_rng_rotation(r, R);
  int mirror = tsr_rng_uniform(r) < 0.3;
  for (int k = 0; k < 9; ++k) M[k] = mirror && k < 3 ? -R[k] : R[k];
  for (int k = 0; k < 3; ++k) t[k] = 10 * tsr_rng_uniform(r) - 5;
}

/* the encoding under test: every written map rounded to 1/64 */
static void round_map(double M[9], double t[3], void *user) {
  (void)user;
  for (int k = 0; k < 9; ++k) M[k] = round(M[k] * 64) / 64;
  for (int k = 0; k < 3; ++k) t[k] = round(t[k] * 64) / 64;
}

/* a random valid hierarchy: leaves at the highest indices, the root (node 0) last; every node's
 * positions are split between its own tiles and its arcs' slots */
static void build(tsr_rng *r, tsr_hierarchy *h, size_t n_nodes) {
  memset(h, 0, sizeof *h);
  h->n_nodes = n_nodes;
  h->nodes = calloc(n_nodes, sizeof *h->nodes);
  for (size_t i = n_nodes; i-- > 0;) {
    tsr_hierarchy_node *N = &h->nodes[i];
    size_t n_arcs = i == n_nodes - 1 ? 0 : rng_below(r, i ? 3 : 4) + (i == 0);
    size_t n_own = rng_below(r, 3) + (n_arcs == 0);
    N->arcs = calloc(n_arcs + 1, sizeof *N->arcs);
    size_t pos = 0;
    for (size_t a = 0; a < n_arcs; ++a) {
      tsr_hierarchy_arc *A = &N->arcs[a];
      A->child = (uint32_t)(i + 1 + rng_below(r, n_nodes - 1 - i));
      const tsr_hierarchy_node *C = &h->nodes[A->child];
      A->slots = malloc((C->n_tiles + 1) * sizeof *A->slots);
      for (size_t q = 0; q < C->n_tiles; ++q) A->slots[q] = (uint32_t)(pos + C->n_tiles - 1 - q); /* reversed */
      pos += C->n_tiles;
      random_map(r, A->M, A->t);
    }
    N->n_arcs = n_arcs;
    N->n_own = n_own;
    N->own = malloc((n_own + 1) * sizeof *N->own);
    for (size_t k = 0; k < n_own; ++k) N->own[k] = (uint32_t)(pos + k);
    N->n_tiles = pos + n_own;
    N->tiles = malloc((N->n_tiles + 1) * sizeof *N->tiles);
    /* variants: 0 (none), or 1..3 with random child variants and replaced own positions */
    N->n_variants = rng_below(r, 4);
    N->variants = calloc(N->n_variants + 1, sizeof *N->variants);
    for (size_t v = 0; v < N->n_variants; ++v) {
      tsr_hierarchy_variant *V = &N->variants[v];
      V->arc_variants = calloc(n_arcs + 1, sizeof *V->arc_variants);
      for (size_t a = 0; a < n_arcs; ++a) {
        size_t cv = h->nodes[N->arcs[a].child].n_variants;
        V->arc_variants[a] = cv ? (uint32_t)rng_below(r, cv) : 0;
      }
      V->replaced = calloc(n_own + 1, sizeof *V->replaced);
      for (size_t k = 0; k < n_own; ++k)
        if (tsr_rng_uniform(r) < 0.5) {
          tsr_hierarchy_replacement *p = &V->replaced[V->n_replaced++];
          p->position = N->own[k]; /* own positions are increasing: sorted */
          random_map(r, p->M, p->t);
        }
    }
  }
  /* tile ids: the root's are the input tiles 0..n-1 (a permutation), the others any of them */
  size_t n = h->nodes[0].n_tiles;
  for (size_t q = 0; q < n; ++q) h->nodes[0].tiles[q] = (uint32_t)q;
  for (size_t q = n; q-- > 1;) { /* shuffle */
    size_t j = rng_below(r, q + 1);
    uint32_t x = h->nodes[0].tiles[q];
    h->nodes[0].tiles[q] = h->nodes[0].tiles[j], h->nodes[0].tiles[j] = x;
  }
  for (size_t i = 1; i < n_nodes; ++i)
    for (size_t q = 0; q < h->nodes[i].n_tiles; ++q) h->nodes[i].tiles[q] = (uint32_t)rng_below(r, n);
  for (size_t i = 0; i < n_nodes; ++i)
    for (size_t v = 0; v < h->nodes[i].n_variants; ++v)
      for (size_t k = 0; k < h->nodes[i].variants[v].n_replaced; ++k)
        h->nodes[i].variants[v].replaced[k].tile = (uint32_t)rng_below(r, n);
}

static void mul(const double A[9], const double b[3], const double M[9], const double t[3], double C[9], double c[3]) {
  double Cx[9], cx[3];
  for (int i = 0; i < 3; ++i) {
    cx[i] = b[i];
    for (int j = 0; j < 3; ++j) {
      Cx[3 * i + j] = 0;
      for (int k = 0; k < 3; ++k) Cx[3 * i + j] += A[3 * i + k] * M[3 * k + j];
      cx[i] += A[3 * i + j] * t[j];
    }
  }
  memcpy(C, Cx, sizeof Cx), memcpy(c, cx, sizeof cx);
}

/* the reference: an explicit stack, own tiles of a node before its arcs, arcs in order */
typedef struct frame {
  size_t node, variant;
  uint32_t *input;
  double M[2][9], t[2][3];
} frame;

static size_t reference(const tsr_hierarchy *h, draw_rec *out) {
  frame *stack = malloc(4096 * sizeof *stack);
  size_t top = 0, n = 0;
  frame f = {.node = 0, .variant = 0};
  f.input = malloc((h->nodes[0].n_tiles + 1) * sizeof *f.input);
  memcpy(f.input, h->nodes[0].tiles, h->nodes[0].n_tiles * sizeof *f.input);
  for (int e = 0; e < 2; ++e) {
    memset(f.M[e], 0, sizeof f.M[e]), memset(f.t[e], 0, sizeof f.t[e]);
    f.M[e][0] = f.M[e][4] = f.M[e][8] = 1;
  }
  stack[top++] = f;
  while (top) {
    frame F = stack[--top];
    const tsr_hierarchy_node *N = &h->nodes[F.node];
    for (size_t k = 0; k < N->n_own; ++k) {
      draw_rec *d = &out[n++];
      d->node = F.node, d->position = N->own[k], d->tile = N->tiles[N->own[k]], d->input = F.input[N->own[k]];
      const tsr_hierarchy_replacement *rep = NULL;
      if (F.variant < N->n_variants)
        for (size_t j = 0; j < N->variants[F.variant].n_replaced; ++j)
          if (N->variants[F.variant].replaced[j].position == N->own[k]) rep = &N->variants[F.variant].replaced[j];
      for (int e = 0; e < 2; ++e) {
        memcpy(d->M[e], F.M[e], sizeof d->M[e]), memcpy(d->t[e], F.t[e], sizeof d->t[e]);
        if (rep) {
          double M[9], t[3];
          memcpy(M, rep->M, sizeof M), memcpy(t, rep->t, sizeof t);
          if (e == 1) round_map(M, t, NULL);
          mul(F.M[e], F.t[e], M, t, d->M[e], d->t[e]);
        }
      }
      if (rep) d->tile = rep->tile;
    }
    for (size_t a = N->n_arcs; a-- > 0;) { /* pushed in reverse: popped in order */
      const tsr_hierarchy_arc *A = &N->arcs[a];
      const tsr_hierarchy_node *C = &h->nodes[A->child];
      frame G = {.node = A->child, .variant = F.variant < N->n_variants ? N->variants[F.variant].arc_variants[a] : 0};
      G.input = malloc((C->n_tiles + 1) * sizeof *G.input);
      for (size_t q = 0; q < C->n_tiles; ++q) G.input[q] = F.input[A->slots[q]];
      for (int e = 0; e < 2; ++e) {
        double M[9], t[3];
        memcpy(M, A->M, sizeof M), memcpy(t, A->t, sizeof t);
        if (e == 1) round_map(M, t, NULL);
        mul(F.M[e], F.t[e], M, t, G.M[e], G.t[e]);
      }
      stack[top++] = G;
    }
    free(F.input);
  }
  free(stack);
  return n;
}

static int record(void *user, const tsr_hierarchy_draw *d) {
  recorder *r = user;
  if (r->n >= MAX_DRAWS) return 1;
  draw_rec *x = &r->d[r->n++];
  x->node = d->node, x->position = d->position, x->tile = d->tile, x->input = d->input;
  for (size_t e = 0; e < d->n_maps && e < 2; ++e) memcpy(x->M[e], d->M[e], sizeof x->M[e]), memcpy(x->t[e], d->t[e], sizeof x->t[e]);
  return r->stop_after && r->n == r->stop_after;
}

/* walks h and expects TSR_ERR_ARGUMENT naming a node */
static void expect_refused(const tsr_hierarchy *h, const tsr_encoding *const *encs, const char *what, uint64_t seed) {
  recorder r = {malloc(MAX_DRAWS * sizeof(draw_rec)), 0, 0};
  tsr_error e = {0};
  tsr_status st = tsr_hierarchy_walk(h, encs, 2, record, &r, NULL, &e);
  CHECK(st == TSR_ERR_ARGUMENT && strstr(e.message, "node"), "%s: status %d, '%s' (seed %llu)", what, (int)st, e.message,
        (unsigned long long)seed);
  free(r.d);
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  tsr_encoding rounding = {.transform = round_map};
  const tsr_encoding *encs[2] = {NULL, &rounding};
  draw_rec *want = malloc(MAX_DRAWS * sizeof *want);
  recorder got = {malloc(MAX_DRAWS * sizeof(draw_rec)), 0, 0};
  size_t total = 0;
  for (int round_ = 0; round_ < 200; ++round_) {
    tsr_hierarchy h;
    build(&rng, &h, 2 + rng_below(&rng, 9));
    while (h.nodes[0].n_tiles > MAX_DRAWS / 4) tsr_hierarchy_free(&h), build(&rng, &h, 2 + rng_below(&rng, 5));
    size_t n = reference(&h, want);
    got.n = 0, got.stop_after = 0;
    tsr_error e = {0};
    int stopped = -1;
    tsr_status st = tsr_hierarchy_walk(&h, encs, 2, record, &got, &stopped, &e);
    CHECK(st == TSR_OK && !stopped, "round %d: walk: %s (seed %llu)", round_, e.message, (unsigned long long)seed);
    CHECK(got.n == n, "round %d: %zu draws, the reference %zu (seed %llu)", round_, got.n, n, (unsigned long long)seed);
    for (size_t i = 0; i < n && i < got.n; ++i) {
      const draw_rec *a = &got.d[i], *b = &want[i];
      int same = a->node == b->node && a->position == b->position && a->tile == b->tile && a->input == b->input;
      for (int e2 = 0; e2 < 2; ++e2)
        for (int k = 0; k < 12; ++k) {
          double x = k < 9 ? a->M[e2][k] : a->t[e2][k - 9], y = k < 9 ? b->M[e2][k] : b->t[e2][k - 9];
          same &= tsr_close(x, y, 1e-9, 1e-12);
        }
      CHECK(same, "round %d: draw %zu differs: node %zu/%zu tile %u/%u input %u/%u (seed %llu)", round_, i, a->node, b->node,
            a->tile, b->tile, a->input, b->input, (unsigned long long)seed);
      if (!same) break;
    }
    total += n;
    /* the unencoded expansion counts the same draws */
    size_t count = 0;
    CHECK(tsr_hierarchy_expand(&h, NULL, NULL, &count, NULL) == TSR_OK && count == n, "round %d: expand counted %zu of %zu",
          round_, count, n);
    /* a visit that stops: exactly that many draws, no error */
    if (n > 1) {
      got.n = 0, got.stop_after = 1 + rng_below(&rng, n - 1);
      st = tsr_hierarchy_walk(&h, encs, 2, record, &got, &stopped, &e);
      CHECK(st == TSR_OK && stopped == 1 && got.n == got.stop_after, "round %d: stop after %zu: %zu draws, status %d",
            round_, got.stop_after, got.n, (int)st);
    }
    /* one broken index of each kind in a node some path reaches; each is restored afterwards */
    uint8_t reach[MAX_NODES] = {1};
    for (size_t i = 0; i < h.n_nodes; ++i) /* parents before children */
      for (size_t a = 0; reach[i] && a < h.nodes[i].n_arcs; ++a) reach[h.nodes[i].arcs[a].child] = 1;
    size_t ni;
    do ni = rng_below(&rng, h.n_nodes);
    while (!reach[ni]);
    tsr_hierarchy_node *N = &h.nodes[ni];
    if (N->n_arcs) {
      size_t a = rng_below(&rng, N->n_arcs);
      tsr_hierarchy_arc *A = &N->arcs[a];
      uint32_t keep = A->child;
      A->child = (uint32_t)(h.n_nodes + rng_below(&rng, 5)), expect_refused(&h, encs, "arc child past the nodes", seed);
      A->child = (uint32_t)ni, expect_refused(&h, encs, "self-arc", seed);
      A->child = keep;
      if (h.nodes[keep].n_tiles) {
        size_t q = rng_below(&rng, h.nodes[keep].n_tiles);
        uint32_t s = A->slots[q];
        A->slots[q] = (uint32_t)(N->n_tiles + rng_below(&rng, 3)), expect_refused(&h, encs, "slot", seed);
        A->slots[q] = s;
      }
      if (N->n_variants) { /* every variant of N draws a child variant the child does not have */
        uint32_t bad = (uint32_t)(h.nodes[keep].n_variants + (h.nodes[keep].n_variants ? 0 : 1));
        uint32_t kept[4];
        for (size_t v = 0; v < N->n_variants; ++v) kept[v] = N->variants[v].arc_variants[a], N->variants[v].arc_variants[a] = bad;
        expect_refused(&h, encs, "child variant", seed);
        for (size_t v = 0; v < N->n_variants; ++v) N->variants[v].arc_variants[a] = kept[v];
      }
    }
    if (N->n_own) {
      size_t k = rng_below(&rng, N->n_own);
      uint32_t p = N->own[k];
      N->own[k] = (uint32_t)(N->n_tiles + rng_below(&rng, 3)), expect_refused(&h, encs, "own position", seed);
      N->own[k] = p;
      uint32_t t = N->tiles[p];
      N->tiles[p] = (uint32_t)(h.nodes[0].n_tiles + 1), expect_refused(&h, encs, "tile", seed);
      N->tiles[p] = t;
      if (ni == 0 && N->n_variants && N->variants[0].n_replaced) { /* the root draws its variant 0 */
        uint32_t rt = N->variants[0].replaced[0].tile;
        N->variants[0].replaced[0].tile = (uint32_t)h.nodes[0].n_tiles, expect_refused(&h, encs, "replacement tile", seed);
        N->variants[0].replaced[0].tile = rt;
      }
    }
    st = tsr_hierarchy_walk(&h, encs, 2, NULL, NULL, NULL, &e);
    CHECK(st == TSR_OK, "round %d: the restored hierarchy fails: %s", round_, e.message);
    tsr_hierarchy_free(&h);
  }
  /* a cycle: root -> A -> B -> A ..., each one position */
  tsr_hierarchy c;
  memset(&c, 0, sizeof c);
  c.n_nodes = 3;
  c.nodes = calloc(3, sizeof *c.nodes);
  for (int i = 0; i < 3; ++i) {
    tsr_hierarchy_node *N = &c.nodes[i];
    N->n_tiles = 1, N->tiles = calloc(1, sizeof *N->tiles);
    N->n_arcs = 1, N->arcs = calloc(1, sizeof *N->arcs);
    N->arcs[0].child = (uint32_t)(i == 2 ? 1 : i + 1);
    N->arcs[0].slots = calloc(1, sizeof *N->arcs[0].slots);
    N->arcs[0].M[0] = N->arcs[0].M[4] = N->arcs[0].M[8] = 1;
  }
  expect_refused(&c, encs, "a cycle", seed);
  tsr_hierarchy_free(&c);
  CHECK(tsr_hierarchy_walk(NULL, NULL, 0, record, &got, NULL, NULL) == TSR_OK, "a NULL hierarchy is no error");
  CHECK(tsr_hierarchy_walk(&c, encs, 9, record, &got, NULL, NULL) == TSR_OK, "an empty hierarchy visits nothing");
  printf("test_hierarchy_walk: 200 random hierarchies, %zu draws against the reference (seed %llu)\n", total,
         (unsigned long long)seed);
  free(want), free(got.d);
  return tsr_test_finish();
}
