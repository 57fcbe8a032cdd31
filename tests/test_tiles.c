/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tiles: welding semantics, edge connectivity, degenerate triangles, statistics and
 * determinism (thread count, vertex order). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "mesh_soup.h"
#include "tessera/tiles.h"
#include "util.h"
#include "weld.h"

/* A soup built by hand: every triangle gets its own three vertices unless shared below. */
typedef struct {
  tsr_soup soup;
  size_t cap_v, cap_t;
} builder;

static uint32_t add_vertex(builder *b, double x, double y, double z) {
  tsr_soup *s = &b->soup;
  if (s->n_vertices + 1 > b->cap_v) {
    b->cap_v = b->cap_v ? 2 * b->cap_v : 64;
    s->positions = realloc(s->positions, 3 * b->cap_v * sizeof(double));
  }
  s->positions[3 * s->n_vertices] = x, s->positions[3 * s->n_vertices + 1] = y, s->positions[3 * s->n_vertices + 2] = z;
  return (uint32_t)s->n_vertices++;
}
static void add_triangle(builder *b, uint32_t i, uint32_t j, uint32_t k) {
  tsr_soup *s = &b->soup;
  if (s->n_triangles + 1 > b->cap_t) {
    b->cap_t = b->cap_t ? 2 * b->cap_t : 64;
    s->triangles = realloc(s->triangles, 3 * b->cap_t * sizeof(uint32_t));
    s->face_index = realloc(s->face_index, b->cap_t * sizeof(uint32_t));
  }
  s->triangles[3 * s->n_triangles] = i, s->triangles[3 * s->n_triangles + 1] = j, s->triangles[3 * s->n_triangles + 2] = k;
  s->face_index[s->n_triangles] = (uint32_t)s->n_triangles;
  s->n_triangles++;
}
static void add_free_triangle(builder *b, const double p[9]) {
  uint32_t i = add_vertex(b, p[0], p[1], p[2]), j = add_vertex(b, p[3], p[4], p[5]), k = add_vertex(b, p[6], p[7], p[8]);
  add_triangle(b, i, j, k);
}

/* Cube of side `side` centred at c, rotated by R, as 12 triangles with unshared vertices. */
static void add_cube(builder *b, const double c[3], double side, const double R[9]) {
  static const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  double v[8][3];
  for (int i = 0; i < 8; ++i) {
    double l[3] = {((i >> 0) & 1) - 0.5, ((i >> 1) & 1) - 0.5, ((i >> 2) & 1) - 0.5};
    for (int d = 0; d < 3; ++d) v[i][d] = c[d] + side * (R[3 * d] * l[0] + R[3 * d + 1] * l[1] + R[3 * d + 2] * l[2]);
  }
  for (int f = 0; f < 6; ++f) {
    const int *q = quads[f];
    double t1[9], t2[9];
    for (int d = 0; d < 3; ++d) {
      t1[d] = v[q[0]][d], t1[3 + d] = v[q[1]][d], t1[6 + d] = v[q[2]][d];
      t2[d] = v[q[0]][d], t2[3 + d] = v[q[2]][d], t2[6 + d] = v[q[3]][d];
    }
    add_free_triangle(b, t1);
    add_free_triangle(b, t2);
  }
}

static void test_shared_edge_and_vertex(void) {
  builder b = {0};
  /* two triangles sharing an edge, written with separate vertex copies */
  add_free_triangle(&b, (double[]){0, 0, 0, 1, 0, 0, 0, 1, 0});
  add_free_triangle(&b, (double[]){1, 0, 0, 1, 1, 0, 0, 1, 0});
  /* a third touching the first only at the origin */
  add_free_triangle(&b, (double[]){0, 0, 0, -1, 0, 0, 0, -1, 0});
  tsr_tiles t;
  tsr_error e;
  CHECK(tsr_tiles_build(&b.soup, NULL, &t, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t.n_tiles == 2, "edge-sharing pair + vertex-touching triangle: expected 2 tiles, got %zu", t.n_tiles);
  CHECK(t.tile_of_triangle[0] == 0 && t.tile_of_triangle[1] == 0 && t.tile_of_triangle[2] == 1,
        "tile labels %u %u %u", t.tile_of_triangle[0], t.tile_of_triangle[1], t.tile_of_triangle[2]);
  CHECK(t.n_welded_vertices == 6, "welded vertices %zu, expected 6", t.n_welded_vertices);
  tsr_tiles_free(&t);
  tsr_soup_free(&b.soup);
}

static void test_tolerance(void) {
  /* diagonal of the scene is ~ sqrt(2)*10; default tolerance is 1e-6 of that */
  for (int absolute = 0; absolute < 2; ++absolute)
    for (int trial = 0; trial < 2; ++trial) {
      builder b = {0};
      add_free_triangle(&b, (double[]){0, 0, 0, 1, 0, 0, 0, 1, 0});
      add_free_triangle(&b, (double[]){10, 10, 0, 11, 10, 0, 10, 11, 0}); /* far away: sets the diagonal */
      double diag = sqrt(11.0 * 11.0 * 2.0);
      double tol = absolute ? 1e-4 : 1e-6 * diag;
      double off = trial == 0 ? 0.4 * tol : 1.5 * tol; /* per-axis offset along x and y: |d| = off*sqrt2 */
      add_free_triangle(&b, (double[]){1 + off, off, 0, 1 + off, 1, 0, off, 1 + off, 0});
      tsr_weld_options o = {0};
      if (absolute) o.tolerance = 1e-4, o.absolute = 1;
      tsr_tiles t;
      tsr_error e;
      CHECK(tsr_tiles_build(&b.soup, &o, &t, &e) == TSR_OK, "build: %s", e.message);
      size_t want = trial == 0 ? 2 : 3;
      CHECK(t.n_tiles == want, "absolute=%d offset=%.3g tol: expected %zu tiles, got %zu", absolute, off / tol, want, t.n_tiles);
      CHECK(tsr_close(t.weld_tolerance, tol, 0, 1e-12), "tolerance used %.17g, expected %.17g", t.weld_tolerance, tol);
      tsr_tiles_free(&t);
      tsr_soup_free(&b.soup);
    }
  /* the default never welds beyond a tenth of the (1st-percentile) shortest edge: a scene of
   * diagonal ~14 made of triangles with 1e-7 edges gets tolerance 1e-8, not 1.4e-5 */
  {
    builder b = {0};
    add_free_triangle(&b, (double[]){10, 10, 0, 11, 10, 0, 10, 11, 0});
    for (int i = 0; i < 200; ++i) {
      double x = 0.01 * i, h = 1e-7;
      add_free_triangle(&b, (double[]){x, 0, 0, x + h, 0, 0, x, h, 0});
      /* a neighbour sharing the edge up to 0.3e-8 (welds) or 3e-8 (does not) */
      double off = (i & 1) ? 3e-8 : 0.3e-8;
      add_free_triangle(&b, (double[]){x + h + off, 0, 0, x + h, h, 0, x, h + off, 0});
    }
    tsr_tiles t;
    tsr_error e;
    CHECK(tsr_tiles_build(&b.soup, NULL, &t, &e) == TSR_OK, "build: %s", e.message);
    CHECK(tsr_close(t.weld_tolerance, 1e-8, 0, 1e-6), "default tolerance %.3g, expected 1e-8 (a tenth of the shortest edges)",
          t.weld_tolerance);
    CHECK(t.n_tiles == 1 + 100 + 200, "expected 301 tiles (100 welded pairs), got %zu", t.n_tiles);
    tsr_tiles_free(&t);
    tsr_soup_free(&b.soup);
  }
  /* exact welding: a 1e-12 offset keeps the vertices apart */
  builder b = {0};
  add_free_triangle(&b, (double[]){0, 0, 0, 1, 0, 0, 0, 1, 0});
  add_free_triangle(&b, (double[]){1 + 1e-12, 0, 0, 1, 1, 0, 0, 1, 0});
  tsr_weld_options o = {.exact = 1};
  tsr_tiles t;
  tsr_error e;
  CHECK(tsr_tiles_build(&b.soup, &o, &t, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t.n_tiles == 2, "exact weld: expected 2 tiles, got %zu", t.n_tiles);
  tsr_tiles_free(&t);
  o.exact = 0;
  CHECK(tsr_tiles_build(&b.soup, &o, &t, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t.n_tiles == 1, "default weld: expected 1 tile, got %zu", t.n_tiles);
  tsr_tiles_free(&t);
  tsr_soup_free(&b.soup);
}

/* Brute force: the partition of "linked by a chain of pairs closer than tol". */
static void test_weld_against_brute_force(tsr_rng *rng) {
  for (int trial = 0; trial < 20; ++trial) {
    size_t n = 50 + tsr_rng_next(rng) % 400;
    double tol = 1e-3;
    double *p = malloc(3 * n * sizeof(double));
    for (size_t i = 0; i < n; ++i) {
      if (i > 0 && tsr_rng_uniform(rng) < 0.6) { /* near an earlier point: distance ~ tol */
        size_t j = tsr_rng_next(rng) % i;
        double r = tol * tsr_rng_range(rng, 0.0, 2.0);
        double d[3] = {tsr_rng_normal(rng), tsr_rng_normal(rng), tsr_rng_normal(rng)};
        double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; ++k) p[3 * i + k] = p[3 * j + k] + (tsr_rng_uniform(rng) < 0.2 ? 0 : r * d[k] / l);
      } else {
        for (int k = 0; k < 3; ++k) p[3 * i + k] = tsr_rng_range(rng, -0.05, 0.05);
      }
    }
    uint32_t *parent = malloc(n * sizeof(uint32_t));
    for (size_t i = 0; i < n; ++i) parent[i] = (uint32_t)i;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        double d2 = tsr_sq(p[3 * i] - p[3 * j]) + tsr_sq(p[3 * i + 1] - p[3 * j + 1]) + tsr_sq(p[3 * i + 2] - p[3 * j + 2]);
        if (d2 <= tol * tol) tsr_uf_union(parent, (uint32_t)i, (uint32_t)j);
      }
    uint32_t *w = malloc(n * sizeof(uint32_t));
    size_t nw = 0;
    tsr_error e;
    for (int threads = 1; threads <= 2; ++threads) {
      CHECK(tsr_weld_vertices(p, n, tol, threads, w, &nw, &e) == TSR_OK, "weld: %s", e.message);
      size_t groups = 0;
      for (size_t i = 0; i < n; ++i) groups += tsr_uf_find(parent, (uint32_t)i) == i;
      CHECK(nw == groups, "trial %d: %zu welded ids, brute force has %zu groups", trial, nw, groups);
      for (size_t i = 0; i < n; ++i)
        for (size_t j = i + 1; j < n; ++j) {
          int same_bf = tsr_uf_find(parent, (uint32_t)i) == tsr_uf_find(parent, (uint32_t)j);
          if (same_bf != (w[i] == w[j])) {
            CHECK(0, "trial %d threads %d: vertices %zu and %zu welded=%d, brute force=%d", trial, threads, i, j, w[i] == w[j], same_bf);
            i = n;
            break;
          }
        }
      /* ids in order of first appearance */
      uint32_t next = 0;
      for (size_t i = 0; i < n; ++i) {
        if (w[i] == next) ++next;
        CHECK(w[i] < next, "id %u at vertex %zu appears before id %u", w[i], i, next);
      }
    }
    free(p), free(parent), free(w);
  }
}

/* Exact merging at a size where the vertices are partitioned into hundreds of buckets
 * processed in two rounds (more than 2 M vertices): copies of a pool of distinct points
 * (x = the pool index), spread at random, some with -0.0 for +0.0, must get the ids of
 * their pool points in order of first appearance, with no tolerance and with a tolerance far
 * below the points' spacing. */
static void test_exact_merge_large(tsr_rng *rng) {
  size_t n = 2200000 + tsr_rng_next(rng) % 100000, pool = n / 4;
  double *p = malloc(3 * n * sizeof(double));
  uint32_t *of = malloc(n * sizeof(uint32_t)), *expect = malloc(n * sizeof(uint32_t)), *id = malloc(pool * sizeof(uint32_t));
  uint32_t *w = malloc(n * sizeof(uint32_t));
  for (size_t i = 0; i < n; ++i) {
    size_t k = tsr_rng_next(rng) % pool;
    of[i] = (uint32_t)k;
    uint64_t h = (uint64_t)k * 0x9e3779b97f4a7c15ull;
    p[3 * i] = (double)k;
    p[3 * i + 1] = (h >> 40) % 3 == 0 ? 0.0 : (double)(h >> 11) * 0x1p-53;
    p[3 * i + 2] = (double)((h >> 20) % 1000) / 7.0;
    if (p[3 * i + 1] == 0.0 && tsr_rng_uniform(rng) < 0.5) p[3 * i + 1] = -0.0;
  }
  memset(id, 0xff, pool * sizeof(uint32_t));
  uint32_t next = 0;
  for (size_t i = 0; i < n; ++i) {
    if (id[of[i]] == UINT32_MAX) id[of[i]] = next++;
    expect[i] = id[of[i]];
  }
  for (int pass = 0; pass < 3; ++pass) {
    int threads = pass == 0 ? 1 : 2;
    double tol = pass == 2 ? 1e-9 : 0.0;
    size_t nw = 0;
    tsr_error e;
    CHECK(tsr_weld_vertices(p, n, tol, threads, w, &nw, &e) == TSR_OK, "weld: %s", e.message);
    size_t wrong = 0;
    for (size_t i = 0; i < n; ++i) wrong += w[i] != expect[i];
    CHECK(nw == next && wrong == 0, "exact merge of %zu vertices (threads %d, tolerance %g): %zu ids (expected %u), %zu vertices wrong",
          n, threads, tol, nw, next, wrong);
  }
  free(p), free(of), free(expect), free(id), free(w);
}

static void test_degenerate(void) {
  builder b = {0};
  uint32_t v0 = add_vertex(&b, 0, 0, 0), v1 = add_vertex(&b, 1, 0, 0), v2 = add_vertex(&b, 0, 1, 0);
  uint32_t v3 = add_vertex(&b, 1, 1, 0), v4 = add_vertex(&b, 0.5, 0, 0);
  add_triangle(&b, v0, v1, v1); /* 0: repeated, shares edge v0-v1 with triangle 2 */
  add_triangle(&b, v0, v4, v1); /* 1: zero area (collinear), shares edge v0-v1 */
  add_triangle(&b, v0, v1, v2); /* 2: regular */
  add_triangle(&b, v1, v3, v2); /* 3: regular, edge v1-v2 with 2 */
  uint32_t w0 = add_vertex(&b, 5, 5, 5), w1 = add_vertex(&b, 6, 5, 5), w2 = add_vertex(&b, 7, 5, 5);
  add_triangle(&b, w0, w1, w2); /* 4: isolated zero-area triangle -> own tile */
  add_triangle(&b, w0, w0, w0); /* 5: a point; no edge at all -> own tile */
  tsr_tiles t;
  tsr_error e;
  CHECK(tsr_tiles_build(&b.soup, NULL, &t, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t.n_degenerate == 4 && t.n_degenerate_repeated == 2 && t.n_degenerate_zero_area == 2,
        "degenerate counts %zu (%zu repeated, %zu zero area)", t.n_degenerate, t.n_degenerate_repeated, t.n_degenerate_zero_area);
  CHECK(t.degenerate[0] == TSR_DEGENERATE_REPEATED && t.degenerate[1] == TSR_DEGENERATE_ZERO_AREA && !t.degenerate[2],
        "flags %d %d %d", t.degenerate[0], t.degenerate[1], t.degenerate[2]);
  CHECK(t.n_tiles == 3, "expected 3 tiles, got %zu", t.n_tiles);
  CHECK(t.tile_of_triangle[0] == 0 && t.tile_of_triangle[1] == 0 && t.tile_of_triangle[2] == 0 && t.tile_of_triangle[3] == 0,
        "degenerate triangles attached to their neighbour's tile");
  CHECK(t.tile_of_triangle[4] == 1 && t.tile_of_triangle[5] == 2, "isolated degenerates: tiles %u %u", t.tile_of_triangle[4],
        t.tile_of_triangle[5]);
  tsr_device *dev;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&dopt, &dev, &e) == TSR_OK, "device: %s", e.message);
  CHECK(tsr_tiles_measure(&b.soup, &t, dev, &e) == TSR_OK, "measure: %s", e.message);
  CHECK(t.info[0].n_triangles == 4 && t.info[0].n_degenerate == 2, "tile 0: %u triangles, %u degenerate", t.info[0].n_triangles,
        t.info[0].n_degenerate);
  CHECK(tsr_close(t.info[0].area, 1.0, 0, 1e-14), "tile 0 area %.17g (degenerates excluded)", t.info[0].area);
  CHECK(tsr_close(t.info[0].centroid[0], 0.5, 1e-15, 1e-14) && tsr_close(t.info[0].centroid[1], 0.5, 1e-15, 1e-14),
        "tile 0 centroid %g %g", t.info[0].centroid[0], t.info[0].centroid[1]);
  CHECK(t.info[1].area == 0 && tsr_close(t.info[1].centroid[0], 6, 0, 1e-14), "zero-area tile: area %g, centroid x %g",
        t.info[1].area, t.info[1].centroid[0]);
  tsr_device_close(dev);
  tsr_tiles_free(&t);
  tsr_soup_free(&b.soup);

  /* only degenerate triangles: an error that says how many */
  builder c = {0};
  for (int i = 0; i < 5; ++i) {
    uint32_t a = add_vertex(&c, i, 0, 0);
    add_triangle(&c, a, a, a);
  }
  c.soup.n_files = 1;
  c.soup.files = malloc(sizeof(char *));
  c.soup.files[0] = strdup("all-degenerate.ply");
  CHECK(tsr_tiles_build(&c.soup, NULL, &t, &e) == TSR_ERR_EMPTY, "all-degenerate soup must fail");
  CHECK(strstr(e.message, "all-degenerate.ply") && strstr(e.message, "all 5 triangles are degenerate"), "message: %s", e.message);
  tsr_soup_free(&c.soup);
}

static void shuffle_triangles(tsr_soup *s, tsr_rng *rng) {
  for (size_t i = s->n_triangles; i > 1; --i) {
    size_t j = tsr_rng_next(rng) % i;
    for (int k = 0; k < 3; ++k) {
      uint32_t tmp = s->triangles[3 * (i - 1) + k];
      s->triangles[3 * (i - 1) + k] = s->triangles[3 * j + k];
      s->triangles[3 * j + k] = tmp;
    }
  }
}

static void test_cubes(tsr_rng *rng) {
  builder b = {0};
  int n_cubes = 30 + (int)(tsr_rng_next(rng) % 50);
  double (*centre)[3] = malloc((size_t)n_cubes * sizeof *centre);
  double *side = malloc((size_t)n_cubes * sizeof *side);
  for (int c = 0; c < n_cubes; ++c) {
    double R[9];
    tsr_rng_rotation(rng, R);
    centre[c][0] = 10.0 * (c % 7) + tsr_rng_range(rng, -1, 1);
    centre[c][1] = 10.0 * (c / 7) + tsr_rng_range(rng, -1, 1);
    centre[c][2] = tsr_rng_range(rng, -1000, 1000);
    side[c] = tsr_rng_range(rng, 0.5, 3.0);
    add_cube(&b, centre[c], side[c], R);
  }
  shuffle_triangles(&b.soup, rng);
  tsr_tiles t1, t2;
  tsr_error e;
  tsr_weld_options o1 = {.threads = 1}, o2 = {.threads = 2};
  CHECK(tsr_tiles_build(&b.soup, &o1, &t1, &e) == TSR_OK, "build: %s", e.message);
  CHECK(tsr_tiles_build(&b.soup, &o2, &t2, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t1.n_tiles == (size_t)n_cubes, "%d cubes gave %zu tiles", n_cubes, t1.n_tiles);
  CHECK(t1.n_tiles == t2.n_tiles && !memcmp(t1.tile_of_triangle, t2.tile_of_triangle, t1.n_triangles * sizeof(uint32_t)),
        "tiles differ between 1 and 2 threads");
  /* tiles numbered by lowest triangle */
  for (size_t k = 0; k + 1 < t1.n_tiles; ++k)
    CHECK(t1.tile_triangles[t1.tile_offsets[k]] < t1.tile_triangles[t1.tile_offsets[k + 1]], "tile %zu out of order", k);
  tsr_device *dev;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&dopt, &dev, &e) == TSR_OK, "device: %s", e.message);
  CHECK(tsr_tiles_measure(&b.soup, &t1, dev, &e) == TSR_OK, "measure: %s", e.message);
  int matched = 0;
  for (size_t k = 0; k < t1.n_tiles; ++k) {
    CHECK(t1.info[k].n_triangles == 12, "tile %zu has %u triangles", k, t1.info[k].n_triangles);
    for (int c = 0; c < n_cubes; ++c) {
      double d2 = tsr_sq(t1.info[k].centroid[0] - centre[c][0]) + tsr_sq(t1.info[k].centroid[1] - centre[c][1]) +
                  tsr_sq(t1.info[k].centroid[2] - centre[c][2]);
      if (d2 < 1e-18 * (1 + tsr_sq(centre[c][2]))) {
        ++matched;
        CHECK(tsr_close(t1.info[k].area, 6 * side[c] * side[c], 0, 1e-13), "cube %d area %.17g, expected %.17g", c,
              t1.info[k].area, 6 * side[c] * side[c]);
      }
    }
  }
  CHECK(matched == n_cubes, "%d of %d cube centroids recovered", matched, n_cubes);

  /* vertex order does not change the tiles */
  size_t nv = b.soup.n_vertices;
  uint32_t *perm = malloc(nv * sizeof(uint32_t));
  for (size_t i = 0; i < nv; ++i) perm[i] = (uint32_t)i;
  for (size_t i = nv; i > 1; --i) {
    size_t j = tsr_rng_next(rng) % i;
    uint32_t tmp = perm[i - 1];
    perm[i - 1] = perm[j];
    perm[j] = tmp;
  }
  double *np = malloc(3 * nv * sizeof(double));
  for (size_t i = 0; i < nv; ++i) memcpy(np + 3 * perm[i], b.soup.positions + 3 * i, 3 * sizeof(double));
  memcpy(b.soup.positions, np, 3 * nv * sizeof(double));
  for (size_t i = 0; i < 3 * b.soup.n_triangles; ++i) b.soup.triangles[i] = perm[b.soup.triangles[i]];
  tsr_tiles t3;
  CHECK(tsr_tiles_build(&b.soup, NULL, &t3, &e) == TSR_OK, "build: %s", e.message);
  CHECK(t3.n_tiles == t1.n_tiles && !memcmp(t1.tile_of_triangle, t3.tile_of_triangle, t1.n_triangles * sizeof(uint32_t)),
        "tiles changed when the vertex array was permuted");
  free(perm), free(np), free(centre), free(side);
  tsr_tiles_free(&t1), tsr_tiles_free(&t2), tsr_tiles_free(&t3);
  tsr_device_close(dev);
  tsr_soup_free(&b.soup);
}

/* A closed mesh refined until welding collapses slivers and whole triangles (every corner
 * within the weld tolerance): still one tile, and its area is the exact area of the surface
 * (slivers keep their area in the integrals; only zero-area triangles are left out). */
static void test_refined_slivers(tsr_rng *rng) {
  tsr_gen_mesh m;
  tsr_gen_symmetry sym;
  CHECK(tsr_gen_cube(&m, &sym) == TSR_GEN_OK, "cube");
  CHECK(tsr_gen_remesh(&m, tsr_rng_next(rng), 20000) == TSR_GEN_OK, "remesh");
  /* a second cube far away makes the (scene-relative) weld tolerance collapse more */
  tsr_gen_mesh far;
  CHECK(tsr_gen_cube(&far, &sym) == TSR_GEN_OK, "cube");
  double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, away[3] = {40, 0, 0};
  tsr_gen_mesh_transform(&far, I, away);
  tsr_gen_mesh_append(&m, &far);
  tsr_gen_mesh_free(&far);
  tsr_soup s;
  tsr_test_soup_from_mesh(&m, &s);
  tsr_tiles t;
  tsr_error e;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  tsr_device *dev = NULL;
  CHECK(tsr_device_open(&dopt, &dev, &e) == TSR_OK, "device");
  if (tsr_tiles_build(&s, NULL, &t, &e) == TSR_OK) {
    CHECK(t.n_tiles == 2, "refined cube and a cube: %zu tiles (%zu degenerate triangles after welding at %.3g)", t.n_tiles, t.n_degenerate,
          t.weld_tolerance);
    CHECK(tsr_tiles_measure(&s, &t, dev, &e) == TSR_OK, "measure: %s", e.message);
    /* circumradius 1: side 2/sqrt(3), area 6 side^2 = 8 */
    double area = t.info[0].area;
    CHECK(fabs(area - 8.0) <= 1e-12 * 8, "refined cube: area %.17g, exact 8 (%zu degenerate)", area, t.n_degenerate);
    printf("refined cube: %zu triangles, %zu degenerate after welding, %zu tile(s), area error %.3g\n", s.n_triangles,
           t.n_degenerate, t.n_tiles, fabs(area - 8.0));
    tsr_tiles_free(&t);
  } else {
    CHECK(0, "tiles: %s", e.message);
  }
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&m);
  /* 12 cones, each refined with its own seed: welding collapses whole triangles to one vertex
   * (they have no edge left) and they must stay with their cone */
  tsr_gen_assembly a;
  CHECK(tsr_gen_assembly_icosahedral(&a) == TSR_GEN_OK, "assembly");
  memset(&m, 0, sizeof m);
  uint64_t seed = tsr_rng_next(rng);
  for (size_t i = 0; i < a.n_parts; ++i) {
    CHECK(tsr_gen_remesh(&a.parts[i], seed + i, 5000) == TSR_GEN_OK, "remesh");
    tsr_gen_mesh_append(&m, &a.parts[i]);
  }
  tsr_gen_assembly_free(&a);
  tsr_test_soup_from_mesh(&m, &s);
  if (tsr_tiles_build(&s, NULL, &t, &e) == TSR_OK) {
    CHECK(t.n_tiles == 12, "12 refined cones: %zu tiles (%zu degenerate after welding at %.3g)", t.n_tiles, t.n_degenerate,
          t.weld_tolerance);
    printf("12 refined cones: %zu triangles, %zu degenerate after welding, %zu tiles\n", s.n_triangles, t.n_degenerate, t.n_tiles);
    tsr_tiles_free(&t);
  } else {
    CHECK(0, "tiles: %s", e.message);
  }
  tsr_device_close(dev);
  tsr_soup_free(&s);
  tsr_gen_mesh_free(&m);
}

/* Edge connectivity against an independent reference (every edge of every triangle sorted
 * globally, equal edges joined) on random indexed meshes with tens of thousands of vertices
 * (so edges are filed in many vertex buckets), triangles that share only a vertex (must stay
 * apart), and fan apexes of 30-300 triangles. */
typedef struct {
  uint32_t lo, hi, tri;
} ref_edge;
static int ref_edge_cmp(const void *a, const void *b) {
  const ref_edge *x = a, *y = b;
  if (x->lo != y->lo) return x->lo < y->lo ? -1 : 1;
  if (x->hi != y->hi) return x->hi < y->hi ? -1 : 1;
  return (x->tri > y->tri) - (x->tri < y->tri);
}
static uint32_t ref_find(uint32_t *p, uint32_t x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

static void test_connectivity_against_reference(tsr_rng *rng) {
  for (int trial = 0; trial < 4; ++trial) {
    builder b = {0};
    size_t nv = 5000 + tsr_rng_next(rng) % 40000, nt = nv / 2 + tsr_rng_next(rng) % nv;
    for (size_t v = 0; v < nv; ++v) /* distinct positions: welding changes nothing */
      add_vertex(&b, tsr_rng_range(rng, -1, 1), tsr_rng_range(rng, -1, 1), tsr_rng_range(rng, -1, 1));
    for (size_t t = 0; t < nt; ++t) {
      uint32_t a, c, d;
      if (tsr_rng_uniform(rng) < 0.01) { /* around a fan apex */
        a = (uint32_t)(tsr_rng_next(rng) % 8);
      } else {
        a = (uint32_t)(tsr_rng_next(rng) % nv);
      }
      do { /* near neighbours in index order, so that edges repeat often, or one of 64 hubs
            * spread over the index range (far-apart endpoints, repeated too) */
        c = (uint32_t)((a + 1 + tsr_rng_next(rng) % 6) % nv);
        d = tsr_rng_uniform(rng) < 0.3 ? (uint32_t)(tsr_rng_next(rng) % 64 * (nv / 64))
                                       : (uint32_t)((a + nv - 1 - tsr_rng_next(rng) % 6) % nv);
      } while (c == a || d == a || c == d);
      if (tsr_rng_uniform(rng) < 0.5) add_triangle(&b, a, c, d);
      else add_triangle(&b, d, c, a);
    }
    tsr_soup *s = &b.soup;
    ref_edge *E = malloc(3 * nt * sizeof *E);
    uint32_t *p = malloc(nt * sizeof *p);
    for (size_t t = 0; t < nt; ++t) {
      p[t] = (uint32_t)t;
      for (int e = 0; e < 3; ++e) {
        uint32_t u = s->triangles[3 * t + e], w = s->triangles[3 * t + (e + 1) % 3];
        E[3 * t + e] = (ref_edge){u < w ? u : w, u < w ? w : u, (uint32_t)t};
      }
    }
    qsort(E, 3 * nt, sizeof *E, ref_edge_cmp);
    for (size_t i = 1; i < 3 * nt; ++i)
      if (E[i].lo == E[i - 1].lo && E[i].hi == E[i - 1].hi) {
        uint32_t x = ref_find(p, E[i].tri), y = ref_find(p, E[i - 1].tri);
        if (x != y) p[x > y ? x : y] = x < y ? x : y;
      }
    for (int threads = 1; threads <= 2; ++threads) {
      tsr_weld_options o = {.exact = 1, .threads = threads};
      tsr_tiles t;
      tsr_error e;
      CHECK(tsr_tiles_build(s, &o, &t, &e) == TSR_OK, "tiles: %s", e.message);
      size_t wrong = 0;
      for (size_t i = 0; i < nt && !wrong; ++i)
        for (size_t j = i + 1; j < nt && j < i + 50; ++j) /* every triangle against its index neighbours and roots */
          if ((t.tile_of_triangle[i] == t.tile_of_triangle[j]) != (ref_find(p, (uint32_t)i) == ref_find(p, (uint32_t)j))) ++wrong;
      size_t roots = 0;
      for (size_t i = 0; i < nt; ++i) {
        roots += ref_find(p, (uint32_t)i) == i;
        if (t.tile_of_triangle[i] != t.tile_of_triangle[ref_find(p, (uint32_t)i)]) ++wrong;
      }
      CHECK(wrong == 0 && roots == t.n_tiles, "trial %d threads %d (%zu vertices, %zu triangles): %zu tiles, reference %zu, %zu disagreements",
            trial, threads, nv, nt, t.n_tiles, roots, wrong);
      if (threads == 2) printf("connectivity trial %d: %zu vertices, %zu triangles, %zu tiles\n", trial, nv, nt, t.n_tiles);
      tsr_tiles_free(&t);
    }
    free(E), free(p);
    tsr_soup_free(s);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  test_shared_edge_and_vertex();
  test_tolerance();
  test_weld_against_brute_force(&rng);
  test_exact_merge_large(&rng);
  test_degenerate();
  test_cubes(&rng);
  test_connectivity_against_reference(&rng);
  test_refined_slivers(&rng);
  return tsr_test_finish();
}
