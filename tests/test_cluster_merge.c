/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The joining of mean shift's rarer groups of pairs (host/local/cluster_merge.c).
 *
 * On a generated hierarchical scene (fresh seed, printed) the pipeline gives the tiles, their
 * classes and the components of the reduced graph; a local symmetry T with a group of k >= 3
 * pairs from one component C onto one C' is then taken apart into k single pairs, each given
 * its own map: T turned about that pair's own source centroid by a small random rotation, so
 * that each map supports its pair but not the others (checked) — what mean shift leaves when
 * it cuts a group into modes. The reference answer is known by construction:
 *  - the k pieces, in any order, come back as one local symmetry holding exactly the k pairs,
 *    its map within the tolerance of T on every pair (the refit path of the merge);
 *  - with min_pairs = k + 1 they are dropped;
 *  - a piece with T's own map but a pair that T does not support (the source tile carried onto
 *    another tile of its class in C') is not joined;
 *  - when half of the pairs are put in another component pair (a relabelled component array)
 *    the two halves are not joined to each other, and with no components at all they are. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "local_symmetries_internal.h"
#include "object_level.h"
#include "tessera/instancing.h"
#include "tessera/meanshift.h"
#include "tessera/moments.h"
#include "tessera/scene.h"
#include "tessera/tessera.h"
#include "tsr_gen.h"

static void apply3(const double M[9], const double v[3], double w[3]) {
  for (int k = 0; k < 3; ++k) w[k] = M[3 * k] * v[0] + M[3 * k + 1] * v[1] + M[3 * k + 2] * v[2];
}

static void mat_mul(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* rotation by angle a about the unit axis u (Rodrigues) */
static void axis_angle(const double u[3], double a, double R[9]) {
  double c = cos(a), s = sin(a), C = 1 - c;
  double x = u[0], y = u[1], z = u[2];
  double M[9] = {c + x * x * C,     x * y * C - z * s, x * z * C + y * s, y * x * C + z * s, c + y * y * C,
                 y * z * C - x * s, z * x * C - y * s, z * y * C + x * s, c + z * z * C};
  memcpy(R, M, sizeof M);
}

typedef struct {
  uint32_t i, j;
  double K[9], t[3];
} piece;

static size_t g_stray_tests, g_split_tests; /* how often parts 3 and 4 found something to test */

/* the leftover list of the given pieces, in the order given */
static void make_left(tsr_local_symmetries *left, const piece *p, size_t n, int proper) {
  memset(left, 0, sizeof *left);
  left->items = calloc(n + 1, sizeof *left->items);
  for (size_t k = 0; k < n; ++k) {
    tsr_local_symmetry *ls = &left->items[k];
    ls->proper = proper;
    memcpy(ls->rotation, p[k].K, sizeof ls->rotation);
    memcpy(ls->translation, p[k].t, sizeof ls->translation);
    ls->n_pairs = 1;
    ls->pairs = malloc(sizeof *ls->pairs);
    ls->pairs[0][0] = p[k].i, ls->pairs[0][1] = p[k].j;
  }
  left->n = n;
}

static void free_list(tsr_local_symmetries *s) {
  for (size_t k = 0; k < s->n; ++k) free(s->items[k].pairs), free(s->items[k].joined);
  free(s->items);
  memset(s, 0, sizeof *s);
}

typedef struct {
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  double origin[3], eps_t, eps_q;
} scene_ctx;

/* runs the merge on the pieces; out receives what it keeps */
static tsr_status run_merge(const scene_ctx *s, const uint32_t *component, const piece *p, size_t n, int proper,
                            int min_pairs, tsr_local_symmetries *out) {
  tsr_local_symmetries left;
  make_left(&left, p, n, proper);
  memset(out, 0, sizeof *out);
  size_t cap = 0;
  tsr_error e;
  tsr_status st =
      tsr_ls_merge_leftovers(s->tiles, s->in, component, s->origin, s->eps_t, s->eps_q, min_pairs, &left, out, &cap, &e);
  if (st) fprintf(stderr, "merge: %s\n", e.message);
  free_list(&left);
  return st;
}

static int has_pair(const tsr_local_symmetry *ls, uint32_t i, uint32_t j) {
  for (size_t k = 0; k < ls->n_pairs; ++k)
    if (ls->pairs[k][0] == i && ls->pairs[k][1] == j) return 1;
  return 0;
}

static void test_group(const scene_ctx *s, const uint32_t *component, const tsr_local_symmetry *T, const uint32_t (*g)[2],
                       size_t k, tsr_rng *rng, uint64_t seed) {
  const tsr_tiles *tiles = s->tiles;
  const tsr_instancing *in = s->in;
  piece *p = calloc(k + 1, sizeof *p);
  /* each pair's own map: T ∘ (a turn by δ about p_i), δ = 2 τ_i / r_i (the pair still passes the
     tile-level test, 0.25 √2 δ r_i <= τ_i + τ_j; tiles a lever of more than r_i / 2 away do not) */
  for (size_t q = 0; q < k; ++q) {
    uint32_t i = g[q][0];
    double u[3], nu = 0;
    for (int d = 0; d < 3; ++d) u[d] = tsr_rng_normal(rng), nu += u[d] * u[d];
    for (int d = 0; d < 3; ++d) u[d] /= sqrt(nu);
    double delta = 2 * tsr_ls_tile_tolerance(tiles, in, i) / tsr_ls_tile_radius(tiles, i), Rd[9], pi[3], x[3];
    axis_angle(u, delta, Rd);
    memcpy(pi, in->tiles[i].t, sizeof pi);
    mat_mul(T->rotation, Rd, p[q].K);
    /* x ↦ K (Rd (x − p_i) + p_i) + t = (K Rd) x + K (p_i − Rd p_i) + t */
    double Rp[3], d3[3];
    apply3(Rd, pi, Rp);
    for (int d = 0; d < 3; ++d) d3[d] = pi[d] - Rp[d];
    apply3(T->rotation, d3, x);
    for (int d = 0; d < 3; ++d) p[q].t[d] = x[d] + T->translation[d];
    p[q].i = i, p[q].j = g[q][1];
    CHECK(tsr_ls_pair_supported(tiles, in, p[q].K, p[q].t, p[q].i, p[q].j), "seed %llu: a piece's own map must support its pair",
          (unsigned long long)seed);
  }
  int others_fail = 0; /* the pieces' maps must not support each other (else the test is weak) */
  for (size_t q = 1; q < k; ++q) others_fail |= !tsr_ls_pair_supported(tiles, in, p[0].K, p[0].t, p[q].i, p[q].j);
  CHECK(others_fail, "seed %llu: the first piece's map supports every pair: no refit exercised", (unsigned long long)seed);

  /* 1. joined back, whatever the order */
  for (int order = 0; order < 3; ++order) {
    if (order) /* a random permutation */
      for (size_t q = k - 1; q > 0; --q) {
        size_t r = (size_t)(tsr_rng_uniform(rng) * (q + 1));
        piece x = p[q];
        p[q] = p[r], p[r] = x;
      }
    tsr_local_symmetries out;
    CHECK(run_merge(s, component, p, k, T->proper, 2, &out) == TSR_OK, "merge failed");
    CHECK(out.n == 1, "seed %llu order %d: %zu local symmetries from one group cut in %zu pieces", (unsigned long long)seed,
          order, out.n, k);
    if (out.n >= 1) {
      const tsr_local_symmetry *m = &out.items[0];
      CHECK(m->n_pairs == k, "seed %llu: %zu pairs joined of %zu", (unsigned long long)seed, m->n_pairs, k);
      for (size_t q = 0; q < k; ++q) {
        CHECK(has_pair(m, p[q].i, p[q].j), "seed %llu: pair (%u, %u) lost", (unsigned long long)seed, p[q].i, p[q].j);
        CHECK(tsr_ls_pair_supported(tiles, in, m->rotation, m->translation, p[q].i, p[q].j),
              "seed %llu: the joined map does not support (%u, %u)", (unsigned long long)seed, p[q].i, p[q].j);
      }
      for (size_t q = 1; q < m->n_pairs; ++q)
        CHECK(m->pairs[q - 1][0] < m->pairs[q][0] || (m->pairs[q - 1][0] == m->pairs[q][0] && m->pairs[q - 1][1] < m->pairs[q][1]),
              "pairs not sorted");
      CHECK(m->proper == T->proper, "sign changed");
    }
    free_list(&out);
  }
  /* 2. fewer pairs than min_pairs: dropped */
  {
    tsr_local_symmetries out;
    CHECK(run_merge(s, component, p, k, T->proper, (int)k + 1, &out) == TSR_OK, "merge failed");
    CHECK(out.n == 0, "seed %llu: %zu kept below min_pairs", (unsigned long long)seed, out.n);
    free_list(&out);
  }
  /* 3. a pair T does not support, with T's own map: not joined */
  {
    uint32_t i = p[0].i, wrong = UINT32_MAX;
    for (size_t y = 0; y < tiles->n_tiles && wrong == UINT32_MAX; ++y)
      if (y != p[0].j && y != i && component[y] == component[p[0].j] && in->tiles[y].cls == in->tiles[i].cls &&
          !tsr_ls_pair_supported(tiles, in, T->rotation, T->translation, i, (uint32_t)y))
        wrong = (uint32_t)y;
    if (wrong != UINT32_MAX) { /* with the pair's own map (its class maps) and the sign of T */
      piece *q2 = calloc(k + 2, sizeof *q2);
      memcpy(q2, p, k * sizeof *p);
      q2[k] = p[0];
      const double *Mi = in->tiles[i].class_M, *My = in->tiles[wrong].class_M;
      double Kw[9], x[3];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) Kw[3 * r + c] = My[3 * r] * Mi[3 * c] + My[3 * r + 1] * Mi[3 * c + 1] + My[3 * r + 2] * Mi[3 * c + 2];
      memcpy(q2[k].K, Kw, sizeof Kw);
      apply3(Kw, in->tiles[i].t, x);
      for (int d = 0; d < 3; ++d) q2[k].t[d] = in->tiles[wrong].t[d] - x[d];
      q2[k].j = wrong;
      int sign_ok = (Kw[0] * (Kw[4] * Kw[8] - Kw[5] * Kw[7]) - Kw[1] * (Kw[3] * Kw[8] - Kw[5] * Kw[6]) +
                     Kw[2] * (Kw[3] * Kw[7] - Kw[4] * Kw[6]) > 0) == (T->proper != 0);
      if (sign_ok) {
        tsr_local_symmetries out;
        ++g_stray_tests;
        CHECK(run_merge(s, component, q2, k + 1, T->proper, 2, &out) == TSR_OK, "merge failed");
        for (size_t m = 0; m < out.n; ++m)
          CHECK(!has_pair(&out.items[m], i, wrong), "seed %llu: the unsupported pair (%u, %u) was joined",
                (unsigned long long)seed, i, wrong);
        CHECK(out.n == 1 && out.items[0].n_pairs == k, "seed %llu: the group not joined back beside a stray pair",
              (unsigned long long)seed);
        free_list(&out);
      }
      free(q2);
    }
  }
  /* 4. half the pairs' source tiles moved to a new component (C onto C', C != C'): the pieces
        fall in two component pairs, each comes back on its own, never joined to the other; with
        no components at all, one local symmetry again */
  if (k >= 6 && component[p[0].i] != component[p[0].j]) { /* two groups of 3 pieces or more (two
       pieces alone fix no rotation from their centroids, and each map here is turned by 2 τ / r) */
    uint32_t *comp2 = malloc(tiles->n_tiles * sizeof *comp2), fresh = 0;
    for (size_t x = 0; x < tiles->n_tiles; ++x) comp2[x] = component[x], fresh = component[x] + 1 > fresh ? component[x] + 1 : fresh;
    for (size_t q = 0; q < k / 2; ++q) comp2[p[q].i] = fresh;
    size_t expect = 0; /* component pairs holding 2 pieces or more */
    for (size_t q = 0; q < k; ++q) {
      size_t same = 0, first = 1;
      for (size_t r = 0; r < k; ++r)
        if (comp2[p[r].i] == comp2[p[q].i] && comp2[p[r].j] == comp2[p[q].j]) {
          ++same;
          if (r < q) first = 0;
        }
      expect += first && same >= 2;
    }
    tsr_local_symmetries out;
    ++g_split_tests;
    CHECK(run_merge(s, comp2, p, k, T->proper, 2, &out) == TSR_OK, "merge failed");
    CHECK(out.n == expect, "seed %llu: %zu local symmetries from %zu component pairs of 2 pieces or more",
          (unsigned long long)seed, out.n, expect);
    for (size_t m = 0; m < out.n; ++m) {
      const uint32_t *p0 = out.items[m].pairs[0];
      for (size_t q = 0; q < out.items[m].n_pairs; ++q)
        CHECK(comp2[out.items[m].pairs[q][0]] == comp2[p0[0]] && comp2[out.items[m].pairs[q][1]] == comp2[p0[1]],
              "seed %llu: two component pairs joined", (unsigned long long)seed);
    }
    free_list(&out);
    CHECK(run_merge(s, NULL, p, k, T->proper, 2, &out) == TSR_OK, "merge failed");
    CHECK(out.n == 1 && out.items[0].n_pairs == k, "seed %llu: without components %zu local symmetries",
          (unsigned long long)seed, out.n);
    free_list(&out);
    free(comp2);
  }
  free(p);
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  printf("test_cluster_merge: seed %llu (TESSERA_TEST_SEED replays)\n", (unsigned long long)seed);
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  tsr_device_options dop = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  tsr_error e;
  CHECK(tsr_device_open(&dop, &dev, &e) == TSR_OK, "device: %s", e.message);
  tsr_gen_hierarchy_options go;
  tsr_gen_hierarchy_options_default(&go);
  go.levels = 2, go.chairs = 2, go.n_near_miss = 0, go.target_triangles = 1500, go.mirrored_fraction = 0.5,
  go.remeshed_fraction = 0, go.seed = seed % 1000000;
  char path[1024];
  snprintf(path, sizeof path, "%s/scene.ply", tsr_test_tmpdir());
  tsr_soup soup;
  tsr_tiles tiles;
  tsr_moments m;
  tsr_instancing in;
  tsr_local_symmetries ls = {0};
  tsr_status st = tsr_test_object_level(&go, path, dev, &soup, &tiles, &m, &in, &e);
  tsr_local_symmetry_options lo = {0};
  if (!st) st = tsr_local_symmetries_compute(&soup, &tiles, &in, &lo, dev, &ls, &e);
  CHECK(st == TSR_OK, "pipeline: %s", e.message);
  size_t tested = 0;
  if (!st) {
    scene_ctx s = {&tiles, &in, {0, 0, 0}, 0, 0};
    for (size_t x = 0; x < tiles.n_tiles; ++x)
      for (int d = 0; d < 3; ++d) s.origin[d] += in.tiles[x].t[d] / (double)tiles.n_tiles;
    tsr_meanshift_options mso;
    CHECK(tsr_meanshift_options_from_scene(in.tolerance, tiles.diagonal, &mso, &e) == TSR_OK, "%s", e.message);
    s.eps_t = mso.bandwidth / sqrt(mso.mu_t), s.eps_q = mso.bandwidth / sqrt(mso.mu_q);
    const uint32_t *comp = ls.labels.component;
    /* the largest group of each of the first local symmetries with one of 3 pairs or more */
    for (size_t c = 0; c < ls.n && tested < 6; ++c) {
      const tsr_local_symmetry *T = &ls.items[c];
      size_t best = 0, best_n = 0;
      for (size_t a = 0; a < T->n_pairs; ++a) {
        size_t n = 0;
        for (size_t q = 0; q < T->n_pairs; ++q)
          n += comp[T->pairs[q][0]] == comp[T->pairs[a][0]] && comp[T->pairs[q][1]] == comp[T->pairs[a][1]];
        if (n > best_n) best_n = n, best = a;
      }
      if (best_n < 3) continue;
      uint32_t(*g)[2] = calloc(best_n, sizeof *g);
      size_t k = 0;
      for (size_t q = 0; q < T->n_pairs; ++q)
        if (comp[T->pairs[q][0]] == comp[T->pairs[best][0]] && comp[T->pairs[q][1]] == comp[T->pairs[best][1]] &&
            !in.class_group[in.tiles[T->pairs[q][0]].cls].continuous)
          g[k][0] = T->pairs[q][0], g[k][1] = T->pairs[q][1], ++k;
      if (k >= 3) test_group(&s, comp, T, (const uint32_t(*)[2])g, k, &rng, seed), ++tested;
      free(g);
    }
  }
  CHECK(tested > 0, "seed %llu: no local symmetry with a group of 3 pairs to test", (unsigned long long)seed);
  printf("test_cluster_merge: %zu groups taken apart and joined back (%zu beside a stray pair, %zu split in two)\n",
         tested, g_stray_tests, g_split_tests);
  CHECK(g_split_tests > 0, "seed %llu: no group of 6 pairs between two components to split", (unsigned long long)seed);
  tsr_local_symmetries_free(&ls);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return tsr_test_finish();
}
