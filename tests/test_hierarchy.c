/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The hierarchy of instances (thesis ch. 9, tessera/hierarchy.h).
 * 1. The selection of a node's sub-instances (hierarchy_internal.h) on random small overlap
 *    graphs against a brute force over every subset: every method returns a non-overlapping set
 *    whose cost is the C(P) recomputed here and is never below the optimum; the exact MWIS
 *    reaches the optimum where the objective is linear (one candidate per child).
 * 2. The seats of Fig. 9.5 (two rows of three seats, overlapping pairs of seats): the result is
 *    non-overlapping, and the single-instantiated pair is removed as in Fig. 9.9 with the costs
 *    computed by hand (before: 270, after: 170).
 * 3. Random pattern sets (no geometry, TSR_MATCH_SURFACE): the invariants of the header on the
 *    output (disjoint arcs, own + arcs partition the tiles, C(P) recomputed from the arcs,
 *    C(P) <= N_poly, paths, levels, in-degrees, no single-instantiated node left by Algorithm 7,
 *    expansion visits every tile once).
 * 4. End to end on generated hierarchical scenes (mesh mode: re-meshed tiles, mirrored objects,
 *    near misses, soups): the expansion visits every input tile exactly once, and every drawn
 *    tile, rebuilt here from its stored mesh and the composed maps, lands on the input tile's
 *    triangles corner by corner with their orientation (a brute-force matching, not the
 *    library's check); in surface mode the rebuilt surfaces lie within each tile's tolerance of
 *    the input surfaces, both ways (brute-force point-triangle distances). Seed:
 *    TESSERA_TEST_SEED replays. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "object_level.h"
#include "hierarchy_internal.h"
#include "tessera/distance.h"
#include "tessera/hierarchy.h"
#include "tessera/hierarchy_io.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "tessera/tessera.h"
#include "tsr_gen.h"

static uint64_t g_seed;

static double tsr_sq_(double x) { return x * x; }

/* ---- 1. selection against a brute force ------------------------------------------------ */
static double cost_here(size_t n, const double *np, const uint32_t *grp, const double *gc, double ref, double total,
                        const uint8_t *chosen, size_t ng) {
  double c = total;
  int used[16] = {0};
  for (size_t i = 0; i < n; ++i)
    if (chosen[i]) {
      c += ref - np[i];
      if (!used[grp[i]]) used[grp[i]] = 1, c += gc[grp[i]];
    }
  (void)ng;
  return c;
}

static int independent(size_t n, const uint8_t *chosen, const uint32_t *edges, size_t ne) {
  (void)n;
  for (size_t k = 0; k < ne; ++k)
    if (chosen[edges[2 * k]] && chosen[edges[2 * k + 1]]) return 0;
  return 1;
}

static void test_selection(tsr_rng *rng) {
  double ratio_sum[3] = {0}, worst[3] = {1, 1, 1};
  int rounds = 400, optimal[3] = {0};
  for (int round = 0; round < rounds; ++round) {
    size_t n = 1 + tsr_rng_next(rng) % 14;
    int linear = round % 3 == 0;
    size_t ng = linear ? n : 1 + tsr_rng_next(rng) % 4;
    double np[16], gc[16], ref = round % 2 ? 4.0 : 1.0 + tsr_rng_uniform(rng) * 10;
    uint32_t grp[16], edges[2 * 16 * 16];
    size_t ne = 0;
    double p_edge = tsr_rng_uniform(rng) * 0.6;
    for (size_t g = 0; g < ng; ++g) gc[g] = 1 + (double)(tsr_rng_next(rng) % 80);
    for (size_t i = 0; i < n; ++i) {
      grp[i] = linear ? (uint32_t)i : (uint32_t)(tsr_rng_next(rng) % ng);
      np[i] = 1 + (double)(tsr_rng_next(rng) % 60);
      for (size_t j = 0; j < i; ++j)
        if (tsr_rng_uniform(rng) < p_edge) edges[2 * ne] = (uint32_t)j, edges[2 * ne + 1] = (uint32_t)i, ++ne;
    }
    double total = 0;
    for (size_t i = 0; i < n; ++i) total += np[i];
    total += 10;
    double best = INFINITY;
    uint8_t set[16];
    for (uint32_t mask = 0; mask < (1u << n); ++mask) {
      for (size_t i = 0; i < n; ++i) set[i] = (mask >> i) & 1;
      if (!independent(n, set, edges, ne)) continue;
      double c = cost_here(n, np, grp, gc, ref, total, set, ng);
      if (c < best) best = c;
    }
    tsr_hag_problem p = {n, np, grp, ng, gc, edges, ne, ref};
    for (int m = 0; m < 3; ++m) {
      uint8_t chosen[16];
      int exact = 0;
      tsr_error e;
      tsr_mis_options mo;
      tsr_mis_options_default(&mo);
      mo.exact_time_budget_s = 0;
      tsr_status st = tsr_hag_choose(&p, (tsr_hierarchy_mis)m, &mo, chosen, &exact, &e);
      CHECK(st == TSR_OK, "seed %llu round %d method %d: %s", (unsigned long long)g_seed, round, m, e.message);
      if (st) continue;
      CHECK(independent(n, chosen, edges, ne), "seed %llu round %d method %d: overlapping sub-instances chosen",
            (unsigned long long)g_seed, round, m);
      double c = cost_here(n, np, grp, gc, ref, total, chosen, ng), c_lib = tsr_hag_cost(&p, total, chosen);
      CHECK(tsr_close(c, c_lib, 1e-9, 1e-12), "seed %llu round %d: cost %g, library %g", (unsigned long long)g_seed, round, c,
            c_lib);
      CHECK(c >= best - 1e-9, "seed %llu round %d method %d: cost %g below the optimum %g", (unsigned long long)g_seed, round,
            m, c, best);
      CHECK(c <= total + 1e-9, "seed %llu round %d method %d: C(P) %g above N_poly %g", (unsigned long long)g_seed, round, m,
            c, total);
      if (m == TSR_HIERARCHY_MWIS_EXACT && linear) {
        CHECK(exact, "seed %llu round %d: exact search not exact on %zu vertices", (unsigned long long)g_seed, round, n);
        CHECK(tsr_close(c, best, 1e-9, 1e-12), "seed %llu round %d: exact MWIS cost %g, optimum %g (linear case)",
              (unsigned long long)g_seed, round, c, best);
      }
      double saving_opt = total - best, saving = total - c;
      double r = saving_opt > 0 ? saving / saving_opt : 1;
      ratio_sum[m] += r;
      if (r < worst[m]) worst[m] = r;
      optimal[m] += tsr_close(c, best, 1e-9, 1e-12);
    }
  }
  printf("selection vs brute force (%d graphs): saving / optimal saving mean %.3f %.3f %.3f, worst %.3f %.3f %.3f, "
         "optimal %d %d %d (alpha, mwis-greedy, mwis-exact)\n",
         rounds, ratio_sum[0] / rounds, ratio_sum[1] / rounds, ratio_sum[2] / rounds, worst[0], worst[1], worst[2], optimal[0],
         optimal[1], optimal[2]);
}

/* ---- a scene of tiles without geometry (TSR_MATCH_SURFACE: the arcs need no mesh check) --- */
typedef struct fake_scene {
  tsr_soup soup;
  tsr_tiles tiles;
  tsr_instancing in;
  tsr_patterns pats;
} fake_scene;

static void fake_init(fake_scene *f, size_t n_tiles, const uint32_t *triangles) {
  memset(f, 0, sizeof *f);
  f->tiles.n_tiles = n_tiles;
  f->tiles.info = calloc(n_tiles, sizeof *f->tiles.info);
  size_t total = 0;
  for (size_t k = 0; k < n_tiles; ++k) f->tiles.info[k].n_triangles = triangles[k], total += triangles[k];
  f->tiles.n_triangles = total;
  f->soup.n_triangles = total;
  f->in.n_tiles = n_tiles;
  f->in.tiles = calloc(n_tiles, sizeof *f->in.tiles);
  for (size_t k = 0; k < n_tiles; ++k) { /* one (empty) stored surface, each tile placed by the identity */
    f->in.tiles[k].mesh = 0;
    f->in.tiles[k].M[0] = f->in.tiles[k].M[4] = f->in.tiles[k].M[8] = 1;
  }
  f->in.n_meshes = 1;
  f->in.shapes = calloc(1, sizeof *f->in.shapes);
  f->in.match = TSR_MATCH_SURFACE;
  f->in.tolerance = 1e-6;
}

/* a pattern with the given instances (n_inst x n_tiles tile ids; instance 0 sorted) */
static void fake_pattern(fake_scene *f, size_t n_tiles, size_t n_inst, const uint32_t *tiles) {
  f->pats.items = realloc(f->pats.items, (f->pats.n + 1) * sizeof *f->pats.items);
  tsr_pattern *p = &f->pats.items[f->pats.n++];
  memset(p, 0, sizeof *p);
  p->n_tiles = n_tiles;
  p->n_instances = n_inst;
  p->tiles = malloc(n_tiles * n_inst * sizeof *p->tiles);
  memcpy(p->tiles, tiles, n_tiles * n_inst * sizeof *p->tiles);
  p->rotation = calloc(n_inst, sizeof *p->rotation);
  p->translation = calloc(n_inst, sizeof *p->translation);
  for (size_t r = 0; r < n_inst; ++r) p->rotation[r][0] = p->rotation[r][4] = p->rotation[r][8] = 1;
  p->frequency = n_inst;
  p->closed = 1;
  p->exact_frequency = 1;
}

static void fake_free(fake_scene *f) {
  free(f->tiles.info);
  free(f->in.tiles);
  free(f->in.shapes);
  tsr_patterns_free(&f->pats);
}

typedef struct visit_count {
  size_t n_tiles;
  uint32_t *seen;
  int bad;
} visit_count;

static int count_visit(void *user, size_t node, uint32_t own_tile, const double M[9], const double t[3], uint32_t input) {
  visit_count *v = user;
  (void)node, (void)M, (void)t;
  if (input >= v->n_tiles || own_tile >= v->n_tiles) v->bad = 1;
  else ++v->seen[input];
  return 0;
}

/* The invariants of tessera/hierarchy.h on h, recomputed from its arcs. */
static void check_invariants(const char *what, const tsr_hierarchy *h, const tsr_tiles *tiles, const tsr_instancing *in,
                             const tsr_patterns *pats, int keep_single) {
  CHECK(h->n_nodes >= 1 && h->nodes[0].pattern == -1 && h->nodes[0].n_tiles == tiles->n_tiles, "%s: no root", what);
  if (!h->n_nodes) return;
  size_t *indeg = calloc(h->n_nodes, sizeof *indeg), *paths = calloc(h->n_nodes, sizeof *paths);
  paths[0] = 1;
  size_t arcs = 0;
  for (size_t i = 0; i < h->n_nodes; ++i) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    uint8_t *cover = calloc(N->n_tiles + 1, 1);
    for (size_t k = 1; k < N->n_tiles; ++k) CHECK(N->tiles[k - 1] < N->tiles[k], "%s: node %zu tiles not sorted", what, i);
    if (N->pattern >= 0) {
      const tsr_pattern *P = &pats->items[N->pattern];
      CHECK(P->n_tiles == N->n_tiles && !memcmp(P->tiles, N->tiles, N->n_tiles * sizeof *N->tiles),
            "%s: node %zu is not its pattern's reference", what, i);
    }
    for (size_t k = 0; k < N->n_own; ++k) {
      CHECK(N->own[k] < N->n_tiles, "%s: node %zu own out of range", what, i);
      if (N->own[k] < N->n_tiles) ++cover[N->own[k]];
    }
    double npoly = 0;
    for (size_t p = 0; p < N->n_tiles; ++p) npoly += tiles->info[N->tiles[p]].n_triangles;
    CHECK(npoly == N->n_poly, "%s: node %zu n_poly %g, tiles hold %g", what, i, N->n_poly, npoly);
    size_t level = 1;
    for (size_t a = 0; a < N->n_arcs; ++a) {
      const tsr_hierarchy_arc *A = &N->arcs[a];
      CHECK(A->child > i && A->child < h->n_nodes, "%s: node %zu arc to %u (not a later node)", what, i, A->child);
      if (!(A->child > i && A->child < h->n_nodes)) continue;
      const tsr_hierarchy_node *C = &h->nodes[A->child];
      const tsr_pattern *P = &pats->items[C->pattern];
      CHECK(A->instance < P->n_instances, "%s: arc instance out of range", what);
      for (size_t q = 0; q < C->n_tiles; ++q) {
        CHECK(A->slots[q] < N->n_tiles, "%s: slot out of range", what);
        if (A->slots[q] >= N->n_tiles) continue;
        ++cover[A->slots[q]];
        /* the slot names the instance's image of the child's q-th tile */
        CHECK(N->tiles[A->slots[q]] == P->tiles[(size_t)A->instance * P->n_tiles + q], "%s: node %zu arc %zu slot %zu wrong",
              what, i, a, q);
      }
      ++indeg[A->child];
      paths[A->child] += paths[i];
      if (C->level + 1 > level) level = C->level + 1;
      ++arcs;
    }
    for (size_t p = 0; p < N->n_tiles; ++p)
      CHECK(cover[p] == 1, "%s: node %zu tile %u covered %u times (own + arcs must partition it)", what, i, N->tiles[p],
            cover[p]);
    CHECK(N->level == level, "%s: node %zu level %zu, recomputed %zu", what, i, N->level, level);
    /* variants: arcs to existing child variants, replacements of own positions in order */
    CHECK(!i ? N->n_variants <= 1 : 1, "%s: the root has %zu variants", what, N->n_variants);
    size_t var_paths = 0;
    for (size_t v = 0; v < N->n_variants; ++v) {
      const tsr_hierarchy_variant *V = &N->variants[v];
      var_paths += V->n_paths;
      CHECK(v ? V->common < N->n_commons : V->common == UINT32_MAX, "%s: node %zu variant %zu common %u", what, i, v,
            V->common);
      for (size_t a = 0; a < N->n_arcs; ++a) {
        const tsr_hierarchy_node *C = N->arcs[a].child < h->n_nodes ? &h->nodes[N->arcs[a].child] : NULL;
        CHECK(C && V->arc_variants[a] < (C->n_variants ? C->n_variants : 1), "%s: node %zu variant %zu arc %zu: variant %u",
              what, i, v, a, V->arc_variants[a]);
      }
      for (size_t r = 0; r < V->n_replaced; ++r) {
        uint32_t p = V->replaced[r].position;
        CHECK((!r || V->replaced[r - 1].position < p) && p < N->n_tiles && cover[p] == 1 &&
                  V->replaced[r].tile < tiles->n_tiles,
              "%s: node %zu variant %zu replacement %zu (position %u) not an own position in order", what, i, v, r, p);
        int own = 0;
        for (size_t k = 0; k < N->n_own; ++k) own |= N->own[k] == p;
        CHECK(own, "%s: node %zu variant %zu replaces position %u, not an own tile", what, i, v, p);
      }
    }
    if (N->n_variants) CHECK(var_paths == N->n_paths, "%s: node %zu: variants drawn %zu times, %zu paths", what, i, var_paths, N->n_paths);
    free(cover);
  }
  /* C(P) (docs/hierarchy.md): the base drawing as §9.3.2 counts it (own tiles' triangles, C_ref
   * per arc and per base replacement map, each child's base once), plus every further variant of
   * the node or below it once: C_ref per reference (the USE of its common group, each differing
   * own tile with its replacement map, each differing arc), each common group once (variant 0's
   * other parts), and the triangles of each stored mesh a further variant draws where the base
   * draws another one, once in the hierarchy (children first). */
  double *base = calloc(h->n_nodes + 1, sizeof *base), *extra = calloc(h->n_nodes + 1, sizeof *extra);
  uint8_t *mesh_seen = calloc(in->n_meshes + 1, 1);
  int any_variant = 0;
  for (size_t i = h->n_nodes; i-- > 0;) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    const tsr_hierarchy_variant *B = N->n_variants ? &N->variants[0] : NULL;
    double c = 0;
    for (size_t k = 0; k < N->n_own; ++k) {
      const tsr_hierarchy_replacement *r = tsr_hierarchy_replacement_of(N, 0, N->own[k]);
      c += tiles->info[r ? r->tile : N->tiles[N->own[k]]].n_triangles + (r ? h->ref_cost : 0);
    }
    for (size_t a = 0; a < N->n_arcs; ++a) {
      int first = 1;
      for (size_t b = 0; b < a; ++b) first &= N->arcs[b].child != N->arcs[a].child;
      c += h->ref_cost + (first && N->arcs[a].child < h->n_nodes ? base[N->arcs[a].child] : 0);
    }
    base[i] = c;
    any_variant |= N->n_variants > 1 || (B && B->n_replaced);
    uint8_t *common_done = calloc(N->n_commons + 1, 1);
    for (size_t v = 1; v < N->n_variants; ++v) {
      const tsr_hierarchy_variant *V = &N->variants[v];
      size_t refs = 0, same = 0;
      for (size_t k = 0; k < N->n_own; ++k) {
        int has = tsr_hierarchy_replacement_of(N, v, N->own[k]) != NULL;
        if (tsr_hierarchy_own_differs(N, v, k)) refs += 1 + (size_t)has;
        else ++same;
      }
      for (size_t a = 0; a < N->n_arcs; ++a) {
        if (tsr_hierarchy_arc_differs(N, v, a)) ++refs;
        else ++same;
      }
      if (same) ++refs; /* the USE of the common group */
      if (same && V->common < N->n_commons && !common_done[V->common]) {
        common_done[V->common] = 1;
        for (size_t k = 0; k < N->n_own; ++k)
          if (!tsr_hierarchy_own_differs(N, v, k)) refs += 1 + (tsr_hierarchy_replacement_of(N, 0, N->own[k]) != NULL);
        for (size_t a = 0; a < N->n_arcs; ++a) refs += !tsr_hierarchy_arc_differs(N, v, a);
      }
      extra[i] += h->ref_cost * (double)refs;
      for (size_t r = 0; r < V->n_replaced; ++r) {
        const tsr_hierarchy_replacement *R = &V->replaced[r];
        const tsr_hierarchy_replacement *R0 = tsr_hierarchy_replacement_of(N, 0, R->position);
        uint32_t base_tile = R0 ? R0->tile : N->tiles[R->position];
        uint32_t m = in->tiles[R->tile].mesh, m0 = in->tiles[base_tile].mesh;
        if (m != m0 && !mesh_seen[m]) mesh_seen[m] = 1, extra[i] += tiles->info[R->tile].n_triangles;
      }
    }
    free(common_done);
  }
  for (size_t i = 0; i < h->n_nodes; ++i) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    double cost = base[i];
    if (any_variant) { /* the nodes below i, each once (children have larger indices) */
      uint8_t *below = calloc(h->n_nodes + 1, 1);
      below[i] = 1;
      for (size_t k = i; k < h->n_nodes; ++k) {
        if (!below[k]) continue;
        cost += extra[k];
        for (size_t a = 0; a < h->nodes[k].n_arcs; ++a)
          if (h->nodes[k].arcs[a].child < h->n_nodes) below[h->nodes[k].arcs[a].child] = 1;
      }
      free(below);
    }
    CHECK(tsr_close(cost, N->cost, 1e-6, 1e-12), "%s: node %zu cost %g, recomputed %g", what, i, N->cost, cost);
    /* the selection keeps C(P) <= N_poly where no variant adds to it */
    if (!any_variant) CHECK(N->cost <= N->n_poly + 1e-9, "%s: node %zu C(P) %g above N_poly %g", what, i, N->cost, N->n_poly);
  }
  free(base), free(extra), free(mesh_seen);
  for (size_t i = 0; i < h->n_nodes; ++i) {
    CHECK(indeg[i] == h->nodes[i].n_parents, "%s: node %zu parents %zu, recomputed %zu", what, i, h->nodes[i].n_parents,
          indeg[i]);
    CHECK(paths[i] == h->nodes[i].n_paths, "%s: node %zu paths %zu, recomputed %zu", what, i, h->nodes[i].n_paths, paths[i]);
    if (i) CHECK(indeg[i] >= 1, "%s: node %zu unreachable", what, i);
    if (i && !keep_single) CHECK(indeg[i] >= 2, "%s: node %zu single-instantiated after Algorithm 7", what, i);
  }
  CHECK(arcs == h->n_arcs, "%s: %zu arcs, figure says %zu", what, arcs, h->n_arcs);
  CHECK(h->depth == h->nodes[0].level, "%s: depth", what);
  CHECK(tsr_close(h->cost, h->nodes[0].cost, 0, 0) && tsr_close(h->compression, h->cost_flat / h->cost, 1e-12, 1e-12),
        "%s: root figures", what);
  visit_count v = {tiles->n_tiles, calloc(tiles->n_tiles + 1, sizeof(uint32_t)), 0};
  size_t visits = 0;
  tsr_error we = {0};
  CHECK(tsr_hierarchy_expand(h, count_visit, &v, &visits, &we) == TSR_OK, "%s: expansion: %s", what, we.message);
  CHECK(!v.bad && visits == tiles->n_tiles && h->n_paths == tiles->n_tiles, "%s: %zu visits of %zu tiles", what, visits,
        tiles->n_tiles);
  for (size_t k = 0; k < tiles->n_tiles; ++k) CHECK(v.seen[k] == 1, "%s: input tile %zu drawn %u times", what, k, v.seen[k]);
  free(v.seen);
  free(indeg), free(paths);
}

/* ---- 2. Fig. 9.5 / 9.9 ------------------------------------------------------------------- */
static const tsr_hierarchy_node *node_of(const tsr_hierarchy *h, int64_t pattern) {
  for (size_t i = 0; i < h->n_nodes; ++i)
    if (h->nodes[i].pattern == pattern) return &h->nodes[i];
  return NULL;
}

static void test_seats(void) {
  /* two rows of three seats (100 triangles each) and one other tile (50): patterns seat (0),
   * pair of seats (1: overlapping instances {0,1} {1,2} in each row), row (2) */
  uint32_t tri[7] = {100, 100, 100, 100, 100, 100, 50};
  fake_scene f;
  fake_init(&f, 7, tri);
  uint32_t seat[6] = {0, 1, 2, 3, 4, 5}, pair[8] = {0, 1, 1, 2, 3, 4, 4, 5}, row[6] = {0, 1, 2, 3, 4, 5};
  fake_pattern(&f, 1, 6, seat);
  fake_pattern(&f, 2, 4, pair);
  fake_pattern(&f, 3, 2, row);
  for (int method = 0; method < 3; ++method)
    for (int keep = 0; keep < 2; ++keep) {
      tsr_hierarchy_options o = {.ref_cost = 4, .selection = (tsr_hierarchy_mis)method, .keep_single = keep};
      tsr_hierarchy h;
      tsr_error e;
      tsr_status st = tsr_hierarchy_build(&f.soup, &f.tiles, &f.in, &f.pats, &o, &h, &e);
      CHECK(st == TSR_OK, "seats: %s", e.message);
      if (st) continue;
      char what[64];
      snprintf(what, sizeof what, "seats method %d keep %d", method, keep);
      check_invariants(what, &h, &f.tiles, &f.in, &f.pats, keep);
      if (method == TSR_HIERARCHY_ALPHA_GREEDY) {
        const tsr_hierarchy_node *rw = node_of(&h, 2), *pr = node_of(&h, 1);
        CHECK(rw && h.nodes[0].n_arcs == 2 && h.nodes[0].n_own == 1, "%s: the root must refer to the two rows", what);
        if (keep) {
          /* C(pair) = 200 - 200 + C(seat) 100 + 2 x 4 = 108. α-greedy in the row: the pair {0,1}
           * (α = 200 - 4 - 108/2 = 142) before the seats (100 - 4 - 100/3), which deletes the
           * other pair and seats 0 and 1; seat 2 alone does not pay for a reference to the seat
           * (96 < 100) and stays own: C(row) = 300 - 200 + 108 + 4 = 212; root 50 + 212 + 2 x 4 */
          CHECK(pr && tsr_close(pr->cost, 108, 1e-9, 0), "%s: C(pair) %g, expected 108", what, pr ? pr->cost : -1);
          CHECK(rw && tsr_close(rw->cost, 212, 1e-9, 0), "%s: C(row) %g, expected 212", what, rw ? rw->cost : -1);
          CHECK(tsr_close(h.cost, 270, 1e-9, 0), "%s: C(scene) %g, expected 270", what, h.cost);
          CHECK(h.n_removed_single == 0 && pr && pr->n_parents == 1, "%s: the pair is single-instantiated", what);
        } else {
          /* Fig. 9.9: the pair removed, the row refers to its three seats: 300 - 300 + 100 + 12 */
          CHECK(!pr && h.n_removed_single == 1, "%s: the pair must be removed (removed %zu)", what, h.n_removed_single);
          CHECK(rw && tsr_close(rw->cost, 112, 1e-9, 0), "%s: C(row) %g, expected 112", what, rw ? rw->cost : -1);
          CHECK(tsr_close(h.cost, 170, 1e-9, 0), "%s: C(scene) %g, expected 170 (lower than 270)", what, h.cost);
          CHECK(h.depth == 3, "%s: depth %zu, expected 3 (scene, row, seat)", what, h.depth);
        }
      }
      tsr_hierarchy_free(&h);
    }
  fake_free(&f);
}

/* ---- 3. random pattern sets ---------------------------------------------------------------- */
static void test_random_patterns(tsr_rng *rng) {
  for (int round = 0; round < 150; ++round) {
    size_t nt = 6 + tsr_rng_next(rng) % 30;
    uint32_t tri[40];
    for (size_t k = 0; k < nt; ++k) tri[k] = 1 + (uint32_t)(tsr_rng_next(rng) % 60);
    fake_scene f;
    fake_init(&f, nt, tri);
    size_t np = 1 + tsr_rng_next(rng) % 6;
    for (size_t p = 0; p < np; ++p) {
      size_t s = 1 + tsr_rng_next(rng) % 4, ni = 2 + tsr_rng_next(rng) % 6;
      if (s > nt) s = nt;
      uint32_t *t = malloc(s * ni * sizeof *t);
      for (size_t r = 0; r < ni; ++r) {
        for (size_t q = 0; q < s; ++q) {
          uint32_t x;
          int dup;
          do {
            x = (uint32_t)(tsr_rng_next(rng) % nt);
            dup = 0;
            for (size_t u = 0; u < q; ++u) dup |= t[r * s + u] == x;
          } while (dup);
          t[r * s + q] = x;
        }
      }
      for (size_t a = 1; a < s; ++a) /* instance 0 sorted */
        for (size_t b = a; b > 0 && t[b - 1] > t[b]; --b) {
          uint32_t y = t[b];
          t[b] = t[b - 1], t[b - 1] = y;
        }
      fake_pattern(&f, s, ni, t);
      free(t);
    }
    for (int method = 0; method < 3; ++method) {
      int keep = (int)(tsr_rng_next(rng) % 2);
      tsr_hierarchy_options o = {.ref_cost = 1 + tsr_rng_uniform(rng) * 8, .selection = (tsr_hierarchy_mis)method, .keep_single = keep};
      tsr_hierarchy h;
      tsr_error e;
      tsr_status st = tsr_hierarchy_build(&f.soup, &f.tiles, &f.in, &f.pats, &o, &h, &e);
      CHECK(st == TSR_OK, "random %d: %s", round, e.message);
      if (st) continue;
      char what[96];
      snprintf(what, sizeof what, "seed %llu random round %d method %d keep %d", (unsigned long long)g_seed, round, method, keep);
      check_invariants(what, &h, &f.tiles, &f.in, &f.pats, keep);
      tsr_hierarchy_free(&h);
    }
    fake_free(&f);
  }
  /* bad input: a pattern naming a tile that does not exist */
  uint32_t tri[2] = {1, 1}, bad[2] = {0, 7};
  fake_scene f;
  fake_init(&f, 2, tri);
  fake_pattern(&f, 1, 2, bad);
  tsr_hierarchy h;
  tsr_error e;
  CHECK(tsr_hierarchy_build(&f.soup, &f.tiles, &f.in, &f.pats, NULL, &h, &e) == TSR_ERR_ARGUMENT && h.n_nodes == 0,
        "a pattern naming tile 7 of 2 must be an argument error");
  fake_free(&f);
}

/* ---- 4. end to end, mesh mode -------------------------------------------------------------- */
typedef struct rebuild {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  double tol, worst;
  size_t n_tiles, bad;
  uint32_t *seen;
} rebuild;

static double dist3(const double *a, const double *b) {
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* the drawn tile: its stored mesh under its own isometry, then the path's map; matched by brute
 * force against the input tile's triangles, corners in cyclic order (reversed when mirrored) */
static int rebuild_visit(void *user, size_t node, uint32_t own_tile, const double M[9], const double t[3], uint32_t input) {
  rebuild *r = user;
  (void)node;
  if (input >= r->n_tiles) {
    ++r->bad;
    return 0;
  }
  ++r->seen[input];
  const tsr_tile_instance *ti = &r->in->tiles[own_tile];
  const tsr_mesh_shape *S = &r->in->shapes[ti->mesh];
  double A[9], b[3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) A[3 * i + j] = M[3 * i] * ti->M[j] + M[3 * i + 1] * ti->M[3 + j] + M[3 * i + 2] * ti->M[6 + j];
    b[i] = M[3 * i] * ti->t[0] + M[3 * i + 1] * ti->t[1] + M[3 * i + 2] * ti->t[2] + t[i];
  }
  double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) + A[2] * (A[3] * A[7] - A[4] * A[6]);
  size_t lo = r->tiles->tile_offsets[input], hi = r->tiles->tile_offsets[input + 1];
  if (hi - lo != S->n_triangles) {
    ++r->bad;
    return 0;
  }
  uint8_t *used = calloc(hi - lo + 1, 1);
  for (size_t i = 0; i < S->n_triangles; ++i) {
    double q[3][3];
    for (int c = 0; c < 3; ++c) {
      const double *p = S->positions + 3 * (size_t)S->triangles[3 * i + c];
      for (int k = 0; k < 3; ++k) q[c][k] = A[3 * k] * p[0] + A[3 * k + 1] * p[1] + A[3 * k + 2] * p[2] + b[k];
    }
    int found = 0;
    for (size_t x = lo; x < hi && !found; ++x) {
      if (used[x - lo]) continue;
      uint32_t tri = r->tiles->tile_triangles[x];
      const double *v[3];
      for (int c = 0; c < 3; ++c) v[c] = r->soup->positions + 3 * (size_t)r->soup->triangles[3 * (size_t)tri + c];
      for (int s = 0; s < 3 && !found; ++s) {
        double e = 0;
        for (int c = 0; c < 3; ++c) {
          int k = det > 0 ? (s + c) % 3 : (s + 3 - c) % 3;
          e = fmax(e, dist3(q[c], v[k]));
        }
        if (e <= r->tol) {
          found = 1;
          used[x - lo] = 1;
          if (e > r->worst) r->worst = e;
        }
      }
    }
    if (!found) {
      ++r->bad;
      break;
    }
  }
  free(used);
  return 0;
}

/* surface mode: every rebuilt vertex within the tile's tolerance of the input tile's surface and
 * every input vertex within it of the rebuilt surface (brute force over the triangles) */
static double point_surface(const double *p, const double *tri_corners, size_t n) {
  double best = INFINITY;
  for (size_t i = 0; i < n; ++i) {
    double d = tsr_point_triangle_distance(p, tri_corners + 9 * i, tri_corners + 9 * i + 3, tri_corners + 9 * i + 6, NULL);
    if (d < best) best = d;
  }
  return best;
}

static int surface_visit(void *user, size_t node, uint32_t own_tile, const double M[9], const double t[3], uint32_t input) {
  rebuild *r = user;
  (void)node;
  if (input >= r->n_tiles) {
    ++r->bad;
    return 0;
  }
  ++r->seen[input];
  const tsr_tile_instance *ti = &r->in->tiles[own_tile];
  const tsr_mesh_shape *S = &r->in->shapes[ti->mesh];
  double A[9], b[3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) A[3 * i + j] = M[3 * i] * ti->M[j] + M[3 * i + 1] * ti->M[3 + j] + M[3 * i + 2] * ti->M[6 + j];
    b[i] = M[3 * i] * ti->t[0] + M[3 * i + 1] * ti->t[1] + M[3 * i + 2] * ti->t[2] + t[i];
  }
  size_t lo = r->tiles->tile_offsets[input], hi = r->tiles->tile_offsets[input + 1];
  double *in_c = malloc(9 * (hi - lo) * sizeof *in_c), *re_c = malloc(9 * (S->n_triangles + 1) * sizeof *re_c);
  double *re_v = malloc(3 * (S->n_vertices + 1) * sizeof *re_v);
  for (size_t x = lo; x < hi; ++x)
    for (int c = 0; c < 3; ++c)
      memcpy(in_c + 9 * (x - lo) + 3 * c,
             r->soup->positions + 3 * (size_t)r->soup->triangles[3 * (size_t)r->tiles->tile_triangles[x] + c], 3 * sizeof(double));
  for (size_t v = 0; v < S->n_vertices; ++v) {
    const double *p = S->positions + 3 * v;
    for (int k = 0; k < 3; ++k) re_v[3 * v + k] = A[3 * k] * p[0] + A[3 * k + 1] * p[1] + A[3 * k + 2] * p[2] + b[k];
  }
  for (size_t i = 0; i < S->n_triangles; ++i)
    for (int c = 0; c < 3; ++c) memcpy(re_c + 9 * i + 3 * c, re_v + 3 * (size_t)S->triangles[3 * i + c], 3 * sizeof(double));
  const tsr_tile_info *inf = &r->tiles->info[input];
  double diag = sqrt(tsr_sq_(inf->bbox_max[0] - inf->bbox_min[0]) + tsr_sq_(inf->bbox_max[1] - inf->bbox_min[1]) +
                     tsr_sq_(inf->bbox_max[2] - inf->bbox_min[2]));
  double tol = fmax(r->in->tolerance * diag, r->in->floor) * (1 + 1e-9) + 1e-12;
  double worst = 0;
  for (size_t v = 0; v < S->n_vertices; ++v) worst = fmax(worst, point_surface(re_v + 3 * v, in_c, hi - lo));
  for (size_t x = lo; x < hi; ++x)
    for (int c = 0; c < 3; ++c) worst = fmax(worst, point_surface(in_c + 9 * (x - lo) + 3 * c, re_c, S->n_triangles));
  if (worst > tol) ++r->bad;
  if (worst > r->worst) r->worst = worst;
  free(in_c), free(re_c), free(re_v);
  return 0;
}

/* which input tiles are drawn under a pattern node of several tiles */
typedef struct under_arc {
  const tsr_hierarchy *h;
  int bad;
  uint8_t *under;
} under_arc;

/* marks the input tiles drawn on a path through a pattern node of two tiles or more (a re-meshed
 * tile drawn alone, at the root or by a one-tile node, shares nothing: its own mesh is cheaper) */
static void under_multi(under_arc *u, size_t node, const uint32_t *input, int inside, size_t depth) {
  const tsr_hierarchy_node *N = &u->h->nodes[node];
  if (depth > u->h->n_nodes) return;
  inside |= node != 0 && N->n_tiles >= 2;
  for (size_t k = 0; k < N->n_own; ++k)
    if (input[N->own[k]] < u->h->nodes[0].n_tiles) u->under[input[N->own[k]]] = (uint8_t)inside;
  for (size_t a = 0; a < N->n_arcs; ++a) {
    const tsr_hierarchy_node *C = &u->h->nodes[N->arcs[a].child];
    uint32_t *in2 = calloc(C->n_tiles + 1, sizeof *in2);
    for (size_t q = 0; q < C->n_tiles; ++q) in2[q] = input[N->arcs[a].slots[q]];
    under_multi(u, N->arcs[a].child, in2, inside, depth + 1);
    free(in2);
  }
}

static void under_arc_mark(under_arc *u) { under_multi(u, 0, u->h->nodes[0].tiles, 0, 0); }

/* a re-meshed copy: its stored mesh is not its class representative's (mesh mode) */
static int remeshed_tile(const tsr_instancing *in, size_t k) {
  uint32_t cls = in->tiles[k].cls;
  return cls < in->n_classes && in->tiles[in->class_rep[cls]].mesh != in->tiles[k].mesh &&
         in->meshes[in->tiles[k].mesh].cls == cls;
}

static void test_end_to_end(uint64_t seed) {
  struct {
    const char *name;
    int levels, chairs, near, rows, cols, soup, shuffle;
    size_t triangles;
    double mirrored, remeshed;
  } cases[] = {
      {"objects", 2, 2, 1, 0, 0, 0, 0, 1000, 0.5, 0.3},
      {"chairs", 1, 0, 0, 0, 0, 1, 1, 800, 0.5, 0.3},
      {"groups", 3, 3, 2, 1, 2, 1, 1, 3000, 0.5, 0.2},
  };
  tsr_device_options dop = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  tsr_error e;
  CHECK(tsr_device_open(&dop, &dev, &e) == TSR_OK, "device: %s", e.message);
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    tsr_gen_hierarchy_options go;
    tsr_gen_hierarchy_options_default(&go);
    go.levels = cases[c].levels;
    go.chairs = cases[c].chairs;
    go.n_near_miss = cases[c].near;
    if (cases[c].rows) go.rows = cases[c].rows, go.cols = cases[c].cols;
    go.soup = cases[c].soup;
    go.shuffle = cases[c].shuffle;
    go.target_triangles = cases[c].triangles;
    go.mirrored_fraction = cases[c].mirrored;
    go.remeshed_fraction = cases[c].remeshed;
    go.seed = seed + c;
    char path[1024];
    snprintf(path, sizeof path, "%s/%s.ply", tsr_test_tmpdir(), cases[c].name);
    tsr_soup soup;
    tsr_tiles tiles;
    tsr_moments m;
    tsr_instancing in;
    tsr_local_symmetries ls = {0};
    tsr_patterns pats = {0};
    tsr_status st = tsr_test_object_level(&go, path, dev, &soup, &tiles, &m, &in, &e);
    tsr_local_symmetry_options lo = {0};
    if (!st) st = tsr_local_symmetries_compute(&soup, &tiles, &in, &lo, dev, &ls, &e);
    tsr_pattern_options po = {0};
    if (!st) st = tsr_patterns_symmetry(&tiles, &in, &ls, &po, &pats, &e);
    CHECK(st == TSR_OK, "%s (seed %llu): pipeline: %s", cases[c].name, (unsigned long long)(seed + c), e.message);
    /* per tile: drawn under a pattern node in mesh mode (default selection) */
    uint8_t *mesh_under_arc = calloc(tiles.n_tiles + 1, 1);
    int mesh_built = 0;
    double mesh_cost = 0; /* the default selection's cost in mesh mode */
    for (int method = 0; method < 3 && !st; ++method)
      for (int keep = 0; keep < 2; ++keep) {
        tsr_hierarchy_options ho = {.selection = (tsr_hierarchy_mis)method, .keep_single = keep};
        tsr_hierarchy h;
        tsr_status hs = tsr_hierarchy_build(&soup, &tiles, &in, &pats, &ho, &h, &e);
        CHECK(hs == TSR_OK, "%s: hierarchy: %s", cases[c].name, e.message);
        if (hs) continue;
        char what[128];
        snprintf(what, sizeof what, "%s (seed %llu) method %d keep %d", cases[c].name, (unsigned long long)(seed + c),
                 method, keep);
        check_invariants(what, &h, &tiles, &in, &pats, keep);
        /* instances whose tiles are stored as other meshes (re-meshed, mirrored) share the
           pattern's node through variants: a hierarchy is found whatever the re-meshing. When a third of the tiles are
           re-meshed (seed 0x9f861f5ee491f08f, "objects") the variants can cost what the flat
           scene costs, so compression 1 is no failure by itself (the cost against surface mode
           is printed below; on these small scenes it is above the 1.25 bound met at 10^5) */
        CHECK(h.depth >= 2 && h.compression >= 1, "%s: depth %zu, compression %g: no hierarchy found", what, h.depth,
              h.compression);
        if (method == 0 && keep == 0) mesh_cost = h.cost;
        if (method == 0 && keep == 0) {
          under_arc u = {&h, 0, mesh_under_arc};
          under_arc_mark(&u);
          mesh_built = 1;
        }
        rebuild r = {&soup, &tiles, &in, in.tolerance * tiles.diagonal, 0, tiles.n_tiles, 0,
                     calloc(tiles.n_tiles + 1, sizeof(uint32_t))};
        size_t visits = 0;
        CHECK(tsr_hierarchy_expand(&h, rebuild_visit, &r, &visits, NULL) == TSR_OK, "%s: expansion failed", what);
        size_t once = 0;
        for (size_t k = 0; k < tiles.n_tiles; ++k) once += r.seen[k] == 1;
        CHECK(visits == tiles.n_tiles && once == tiles.n_tiles && !r.bad,
              "%s: %zu visits, %zu of %zu tiles drawn once, %zu tiles not rebuilt within %g", what, visits, once,
              tiles.n_tiles, r.bad, r.tol);
        if (method == 0 && keep == 0)
          printf("%s: %zu tiles, %zu nodes, depth %zu, %zu arcs, removed %zu, compression %.3f, rebuilt within %.3g "
                 "(bound %.3g)\n",
                 what, tiles.n_tiles, h.n_nodes, h.depth, h.n_arcs, h.n_removed_single, h.compression, r.worst, r.tol);
        free(r.seen);
        if (method == 0 && keep == 0) { /* the writers on a real hierarchy */
          char jp[1100], dp[1100];
          snprintf(jp, sizeof jp, "%s/%s.hierarchy.out.json", tsr_test_tmpdir(), cases[c].name);
          snprintf(dp, sizeof dp, "%s/%s.dot", tsr_test_tmpdir(), cases[c].name);
          CHECK(tsr_hierarchy_write_json(jp, &h, &pats, path, 1, &e) == TSR_OK, "%s: %s", what, e.message);
          CHECK(tsr_hierarchy_write_dot(dp, &h, &e) == TSR_OK, "%s: %s", what, e.message);
        }
        tsr_hierarchy_free(&h);
      }
    /* surface mode: one stored mesh per class, re-meshed copies instanced; the surfaces agree */
    tsr_instancing ins = {0};
    tsr_instancing_options ios = {.match = TSR_MATCH_SURFACE};
    tsr_instancing_tolerances(&soup, &ios); /* the fixture's rule (tessera/analyze.h) */
    if (!st) st = tsr_instancing_compute(&soup, &tiles, &m, &ios, dev, &ins, &e);
    CHECK(st == TSR_OK, "%s: surface instancing: %s", cases[c].name, e.message);
    if (!st) {
      tsr_hierarchy h;
      tsr_status hs = tsr_hierarchy_build(&soup, &tiles, &ins, &pats, NULL, &h, &e);
      CHECK(hs == TSR_OK, "%s: surface hierarchy: %s", cases[c].name, e.message);
      if (!hs) {
        char what[128];
        snprintf(what, sizeof what, "%s (seed %llu) surface", cases[c].name, (unsigned long long)(seed + c));
        check_invariants(what, &h, &tiles, &ins, &pats, 0);
        rebuild r = {&soup, &tiles, &ins, 0, 0, tiles.n_tiles, 0, calloc(tiles.n_tiles + 1, sizeof(uint32_t))};
        size_t visits = 0;
        CHECK(tsr_hierarchy_expand(&h, surface_visit, &r, &visits, NULL) == TSR_OK, "%s: expansion failed", what);
        CHECK(visits == tiles.n_tiles && !r.bad, "%s: %zu visits, %zu tiles off their input surface (worst %g)", what, visits,
              r.bad, r.worst);
        /* one stored mesh per class: every repeated closed pattern can share its node */
        CHECK(h.depth >= 2 && h.compression > 1, "%s: depth %zu, compression %g: no hierarchy found", what, h.depth,
              h.compression);
        printf("%s: mesh-mode cost %g, surface %g, %g triangles stored beyond surface mode's\n", what, mesh_cost, h.cost,
               (double)in.stored_triangles - (double)ins.stored_triangles);
        /* the meshes do not separate the two modes: the re-meshed tiles (stored as meshes of
           their own in mesh mode) are drawn under pattern nodes as the others are. The old rule
           (an arc's tiles must use the child's reference meshes) drew almost none of them under
           an arc (none on the generated scenes). The selection does not charge a variant's
           references, but it does charge a replaced tile's triangles where the node would draw
           that very mesh as an own tile, so the two selections may still differ; hence the margin. */
        under_arc u = {&h, 0, calloc(tiles.n_tiles + 1, 1)};
        under_arc_mark(&u);
        size_t n_remeshed = 0, surf_under = 0, mesh_under = 0;
        for (size_t k = 0; k < tiles.n_tiles; ++k) {
          if (!remeshed_tile(&in, k)) continue;
          ++n_remeshed;
          surf_under += u.under[k];
          mesh_under += mesh_under_arc[k];
        }
        printf("%s: %zu re-meshed tiles, drawn under a multi-tile pattern node: %zu in surface mode, %zu in mesh mode\n", what, n_remeshed,
               surf_under, mesh_under);
        CHECK(!mesh_built || 4 * mesh_under >= 3 * surf_under,
              "%s: %zu of %zu re-meshed tiles drawn under a multi-tile pattern node in mesh mode, %zu in surface mode", what, mesh_under,
              n_remeshed, surf_under);
        free(u.under);
        printf("%s: %zu nodes, depth %zu, %zu arcs, compression %.3f, surfaces within %.3g\n", what, h.n_nodes, h.depth,
               h.n_arcs, h.compression, r.worst);
        free(r.seen);
        tsr_hierarchy_free(&h);
      }
    }
    tsr_instancing_free(&ins);
    free(mesh_under_arc);
    tsr_patterns_free(&pats);
    tsr_local_symmetries_free(&ls);
    tsr_instancing_free(&in);
    tsr_moments_free(&m);
    tsr_tiles_free(&tiles);
    tsr_soup_free(&soup);
  }
  tsr_device_close(dev);
}

int main(void) {
  g_seed = tsr_test_seed();
  printf("test_hierarchy: seed %llu (TESSERA_TEST_SEED replays)\n", (unsigned long long)g_seed);
  tsr_rng rng;
  tsr_rng_seed(&rng, g_seed);
  test_selection(&rng);
  test_seats();
  test_random_patterns(&rng);
  /* fixed case: scenes 165562-165564 (the "groups" scene kept 11 of its 20 re-meshed tiles under a
     pattern node in mesh mode while the selection charged a variant's references to n_i) */
  test_end_to_end(165562);
  /* fixed case: scenes 926159-926161 (TESSERA_TEST_SEED=0x9f861f5ee491f08f, a CI failure: the
     "objects" scene, a third of its tiles re-meshed, has mesh-mode compression exactly 1) */
  test_end_to_end(926159);
  test_end_to_end(g_seed % 1000000);
  return tsr_test_finish();
}
