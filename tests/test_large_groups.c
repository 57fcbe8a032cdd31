/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tiles with large symmetry groups (closed thick-walled N-gon tubes, D_Nh of order 4N) and
 * files written with few significant digits, through the object and scene levels:
 *
 *  1. tsr_soup_quantum of files written with D significant digits (printf %.Dg) is the step of
 *     their coarsest numbers, of fixed-decimals files the decimal step, of full precision ~0;
 *  2. tsr_mesh_match of a tube onto itself under each of the 4N elements of D_Nh and under
 *     random rotations agrees with a brute force (nearest vertex by a scan, oriented triangle
 *     sets compared); a tube whose quads are all split the same way round matches under
 *     exactly its 2N rotations;
 *  3. chairs (a subdivided box on four tube legs, one chair mirrored) at full precision and with
 *     7 significant digits: the tubes form one class of group order 4N; the local symmetries
 *     with the large-group rule (transform_space.c, large_group_join.c) are those of every map
 *     in Γ (all_maps), cluster by cluster wherever a cluster holds a pair of a small group, and
 *     the closed patterns are the same; the rounded file gives the same component classes and
 *     closed patterns as the exact one (Γ's units follow the tiles' precision);
 *  4. a bound on Γ below what the tubes need leaves their class out, without an error.
 * Fresh random placements every run (TESSERA_TEST_SEED replays). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/isometry.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "tessera/tessera.h"

/* ---- 1. the quantum of few-digit files ------------------------------------------------------ */
static void test_quantum(tsr_rng *rng) {
  enum { N = 3000 };
  double *pos = malloc(3 * N * sizeof(double));
  char buf[64];
  for (int D = 4; D <= 8; ++D) { /* 3 digits of numbers up to 50 are a step of 0.1: a lattice, not a rounding (tsr_soup_quantum) */
    double coarsest = 0;
    for (int i = 0; i < 3 * N; ++i) {
      double v = (tsr_rng_uniform(rng) < 0.5 ? -1 : 1) * pow(10.0, tsr_rng_range(rng, -3, 1.7));
      snprintf(buf, sizeof buf, "%.*g", D, v);
      pos[i] = strtod(buf, NULL);
      snprintf(buf, sizeof buf, "%.*e", D - 1, pos[i]); /* d.ddd e±XX: the exponent of the last digit */
      int ex = atoi(strchr(buf, 'e') + 1);
      double step = pow(10.0, ex - (D - 1));
      if (step > coarsest) coarsest = step;
    }
    tsr_soup s = {.n_vertices = N, .positions = pos};
    double q = tsr_soup_quantum(&s);
    CHECK(tsr_close(q, coarsest, 0, 1e-9), "%d significant digits: quantum %.17g, expected the coarsest step %.17g", D, q,
          coarsest);
  }
  for (int k = 2; k <= 6; ++k) { /* fixed decimals: the decimal step, as before */
    for (int i = 0; i < 3 * N; ++i) {
      snprintf(buf, sizeof buf, "%.*f", k, tsr_rng_range(rng, -40, 40));
      pos[i] = strtod(buf, NULL);
    }
    tsr_soup s = {.n_vertices = N, .positions = pos};
    double q = tsr_soup_quantum(&s);
    CHECK(tsr_close(q, pow(10.0, -k), 0, 1e-9), "%d decimals: quantum %.17g, expected %.0e", k, q, pow(10.0, -k));
  }
  for (int i = 0; i < 3 * N; ++i) pos[i] = tsr_rng_range(rng, -40, 40); /* full precision */
  tsr_soup s = {.n_vertices = N, .positions = pos};
  double q = tsr_soup_quantum(&s);
  CHECK(q < 1e-12, "full precision: quantum %.3g, expected ~1e-14", q);
  free(pos);
}

/* ---- a closed thick-walled tube: rings (r1, 0), (r1, h), (r0, h), (r0, 0), the quads between
 * consecutive rings split along (ring a, i) - (ring a+1, i+1) when chiral, alternately when not */
typedef struct {
  size_t nv, nt;
  double *p;   /* 3 nv */
  uint32_t *t; /* 3 nt */
} mesh;

static void tube(int N, int chiral, double r0, double r1, double h, mesh *m) {
  m->nv = 4 * (size_t)N, m->nt = 8 * (size_t)N;
  m->p = malloc(3 * m->nv * sizeof(double)), m->t = malloc(3 * m->nt * sizeof(uint32_t));
  const double rr[4] = {r1, r1, r0, r0}, zz[4] = {-h / 2, h / 2, h / 2, -h / 2};
  for (int ring = 0; ring < 4; ++ring)
    for (int i = 0; i < N; ++i) {
      double a = 2 * M_PI * i / N;
      double *q = m->p + 3 * (ring * N + i);
      q[0] = rr[ring] * cos(a), q[1] = rr[ring] * sin(a), q[2] = zz[ring];
    }
  size_t k = 0;
  for (int ring = 0; ring < 4; ++ring) {
    int nr = (ring + 1) % 4;
    for (int i = 0; i < N; ++i) {
      uint32_t a = (uint32_t)(ring * N + i), b = (uint32_t)(ring * N + (i + 1) % N), c = (uint32_t)(nr * N + (i + 1) % N),
               d = (uint32_t)(nr * N + i);
      if (chiral || i % 2 == 0) { /* diagonal a-c */
        uint32_t t1[3] = {a, b, c}, t2[3] = {a, c, d};
        memcpy(m->t + 3 * k++, t1, sizeof t1), memcpy(m->t + 3 * k++, t2, sizeof t2);
      } else { /* diagonal b-d */
        uint32_t t1[3] = {a, b, d}, t2[3] = {b, c, d};
        memcpy(m->t + 3 * k++, t1, sizeof t1), memcpy(m->t + 3 * k++, t2, sizeof t2);
      }
    }
  }
}

static void mesh_free(mesh *m) { free(m->p), free(m->t); }

/* the 4N elements of D_Nh about z: rotations by 2πk/N, half-turns about horizontal axes at
 * angle πk/N, and each of those times the mirror z -> -z */
static void dnh_element(int N, int e, double G[9]) {
  int k = e % (2 * N), improper = e >= 2 * N;
  double R[9];
  if (k < N) {
    double a = 2 * M_PI * k / N, c = cos(a), s = sin(a);
    double T[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, T, sizeof T);
  } else {
    double a = M_PI * (k - N) / N, c = cos(2 * a), s = sin(2 * a); /* half-turn about (cos a, sin a, 0) */
    double T[9] = {c, s, 0, s, -c, 0, 0, 0, -1};
    memcpy(R, T, sizeof T);
  }
  memcpy(G, R, sizeof R);
  if (improper)
    for (int c = 0; c < 3; ++c) G[6 + c] = -G[6 + c];
}

static int tri_cmp(const void *x, const void *y) {
  const uint32_t *a = x, *b = y;
  for (int k = 0; k < 3; ++k)
    if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
  return 0;
}

/* canonical rotation of an oriented triangle: smallest index first */
static void canon(uint32_t t[3]) {
  while (t[0] > t[1] || t[0] > t[2]) {
    uint32_t x = t[0];
    t[0] = t[1], t[1] = t[2], t[2] = x;
  }
}

/* brute force: does G map the mesh onto itself, vertices within tol and oriented triangles? */
static int brute_self_match(const mesh *m, const double G[9], double tol) {
  uint32_t *vmap = malloc(m->nv * sizeof(uint32_t));
  int ok = 1;
  for (size_t i = 0; i < m->nv && ok; ++i) {
    const double *p = m->p + 3 * i;
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = G[3 * r] * p[0] + G[3 * r + 1] * p[1] + G[3 * r + 2] * p[2];
    size_t best = SIZE_MAX;
    for (size_t j = 0; j < m->nv; ++j) {
      const double *w = m->p + 3 * j;
      if (sqrt((q[0] - w[0]) * (q[0] - w[0]) + (q[1] - w[1]) * (q[1] - w[1]) + (q[2] - w[2]) * (q[2] - w[2])) <= tol) best = j;
    }
    if (best == SIZE_MAX) ok = 0;
    else vmap[i] = (uint32_t)best;
  }
  double det = G[0] * (G[4] * G[8] - G[5] * G[7]) - G[1] * (G[3] * G[8] - G[5] * G[6]) + G[2] * (G[3] * G[7] - G[4] * G[6]);
  uint32_t *a = malloc(3 * m->nt * sizeof(uint32_t)), *b = malloc(3 * m->nt * sizeof(uint32_t));
  for (size_t t = 0; t < m->nt && ok; ++t) {
    const uint32_t *c = m->t + 3 * t;
    uint32_t x[3] = {c[0], c[1], c[2]};
    uint32_t y[3] = {vmap[c[0]], det < 0 ? vmap[c[2]] : vmap[c[1]], det < 0 ? vmap[c[1]] : vmap[c[2]]};
    canon(x), canon(y);
    memcpy(a + 3 * t, x, sizeof x), memcpy(b + 3 * t, y, sizeof y);
  }
  if (ok) {
    qsort(a, m->nt, 3 * sizeof(uint32_t), tri_cmp), qsort(b, m->nt, 3 * sizeof(uint32_t), tri_cmp);
    ok = !memcmp(a, b, 3 * m->nt * sizeof(uint32_t));
  }
  free(vmap), free(a), free(b);
  return ok;
}

static void test_tube_matches(tsr_rng *rng) {
  for (int chiral = 0; chiral <= 1; ++chiral)
    for (int N = 12; N <= 40; N += 28) {
      mesh m;
      tube(N, chiral, 0.04, 0.05, 0.5, &m);
      tsr_mesh_shape S = {.n_vertices = m.nv, .positions = m.p, .n_triangles = m.nt, .triangles = m.t};
      double tol = 1e-9;
      tsr_mesh_index *ix = NULL;
      tsr_error e;
      CHECK(!tsr_mesh_index_build(&S, tol, &ix, &e), "index: %s", e.message);
      if (!ix) {
        mesh_free(&m);
        continue;
      }
      int matches = 0;
      for (int el = 0; el < 4 * N; ++el) {
        double G[9];
        dnh_element(N, el, G);
        int lib = tsr_mesh_match(&S, &S, ix, G, tol, NULL, NULL) >= 0, ref = brute_self_match(&m, G, tol);
        CHECK(lib == ref, "N %d chiral %d element %d: tsr_mesh_match says %d, the brute force %d", N, chiral, el, lib, ref);
        matches += lib;
      }
      if (chiral) CHECK(matches == 2 * N, "chiral tube N %d: %d self-matches, expected its %d rotations", N, matches, 2 * N);
      for (int k = 0; k < 8; ++k) { /* random rotations are no symmetry */
        double R[9];
        tsr_rng_rotation(rng, R);
        int lib = tsr_mesh_match(&S, &S, ix, R, tol, NULL, NULL) >= 0;
        CHECK(lib == brute_self_match(&m, R, tol), "N %d: random rotation decided differently", N);
      }
      tsr_mesh_index_free(ix);
      /* the struct does not own m's arrays */
      mesh_free(&m);
    }
}

/* ---- 3. chairs on tube legs ------------------------------------------------------------------ */
typedef struct {
  FILE *fp;
  size_t nv;
  int digits;
} obj_writer;

/* writes mesh m under x -> R (s ⊙ x) + t (s a per-axis scale), mirrored when det R < 0 (winding
 * reversed so that the surface stays outward), as soup triangles */
static void put(obj_writer *w, const mesh *m, const double s[3], const double R[9], const double t[3]) {
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  for (size_t k = 0; k < m->nt; ++k) {
    uint32_t c[3] = {m->t[3 * k], m->t[3 * k + 1], m->t[3 * k + 2]};
    if (det < 0) {
      uint32_t x = c[1];
      c[1] = c[2], c[2] = x;
    }
    for (int v = 0; v < 3; ++v) {
      const double *p = m->p + 3 * c[v];
      double a[3] = {s[0] * p[0], s[1] * p[1], s[2] * p[2]}, q[3];
      for (int r = 0; r < 3; ++r) q[r] = R[3 * r] * a[0] + R[3 * r + 1] * a[1] + R[3 * r + 2] * a[2] + t[r];
      fprintf(w->fp, "v %.*g %.*g %.*g\n", w->digits, q[0], w->digits, q[1], w->digits, q[2]);
    }
    fprintf(w->fp, "f %zu %zu %zu\n", w->nv + 1, w->nv + 2, w->nv + 3);
    w->nv += 3;
  }
}

/* a unit box centred at 0, each face a K x K grid of quads split along one diagonal */
static void box(int K, mesh *m) {
  m->nv = 0, m->nt = 12 * (size_t)K * K;
  m->p = malloc(3 * 6 * (K + 1) * (K + 1) * sizeof(double)), m->t = malloc(3 * m->nt * sizeof(uint32_t));
  size_t nt = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      int u = (axis + 1) % 3, w = (axis + 2) % 3;
      if (sgn < 0) { int x = u; u = w, w = x; }
      size_t base = m->nv;
      for (int i = 0; i <= K; ++i)
        for (int j = 0; j <= K; ++j) {
          double *q = m->p + 3 * m->nv++;
          q[axis] = 0.5 * sgn, q[u] = -0.5 + (double)i / K, q[w] = -0.5 + (double)j / K;
        }
      for (int i = 0; i < K; ++i)
        for (int j = 0; j < K; ++j) {
          uint32_t a = (uint32_t)(base + i * (K + 1) + j), b = a + (uint32_t)(K + 1), c = b + 1, d = a + 1;
          uint32_t t1[3] = {a, b, c}, t2[3] = {a, c, d};
          memcpy(m->t + 3 * nt++, t1, sizeof t1), memcpy(m->t + 3 * nt++, t2, sizeof t2);
        }
    }
}

/* n_chairs chairs (a 1 x 1 x 0.12 seat of 3 x 3 cells on four tubes) at random placements, the
 * last one mirrored; returns the written path's success */
static int write_chairs(const char *path, int N, int n_chairs, int digits, uint64_t seed) {
  FILE *fp = fopen(path, "w");
  if (!fp) return 0;
  obj_writer w = {fp, 0, digits};
  mesh leg, seat;
  tube(N, 1, 0.04, 0.05, 0.5, &leg);
  box(3, &seat);
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  for (int c = 0; c < n_chairs; ++c) {
    double R[9], t[3] = {6.0 * c - 6, tsr_rng_range(&rng, -2, 2), tsr_rng_range(&rng, -2, 2)};
    tsr_rng_rotation(&rng, R);
    if (c == n_chairs - 1)
      for (int k = 0; k < 3; ++k) R[3 * k] = -R[3 * k]; /* R diag(-1, 1, 1): mirrored */
    const double one[3] = {1, 1, 1}, seat_s[3] = {1, 1, 0.12};
    for (int l = 0; l < 4; ++l) { /* legs from z = -0.5 to 0, seat from 1e-5 above */
      double lx = l & 1 ? 0.38 : -0.38, ly = l & 2 ? 0.38 : -0.38, local[3] = {lx, ly, -0.25}, q[3];
      for (int r = 0; r < 3; ++r) q[r] = R[3 * r] * local[0] + R[3 * r + 1] * local[1] + R[3 * r + 2] * local[2] + t[r];
      put(&w, &leg, one, R, q);
    }
    double local[3] = {0, 0, 0.06 + 1e-5}, q[3];
    for (int r = 0; r < 3; ++r) q[r] = R[3 * r] * local[0] + R[3 * r + 1] * local[1] + R[3 * r + 2] * local[2] + t[r];
    put(&w, &seat, seat_s, R, q);
  }
  mesh_free(&leg), mesh_free(&seat);
  return fclose(fp) == 0;
}

typedef struct {
  tsr_soup soup;
  tsr_tiles tiles;
  tsr_moments m;
  tsr_instancing in;
} object_level;

static tsr_status object_level_of(const char *path, tsr_device *dev, object_level *o, tsr_error *e) {
  memset(o, 0, sizeof *o);
  /* the chain and its tolerance rule as the commands run them (tessera/analyze.h), meshes whole */
  tsr_analyze_options ao = {.last = TSR_STAGE_INSTANCING, .symmetry_compression_off = 1};
  tsr_analysis a = {0};
  tsr_status st = tsr_soup_load(&o->soup, path, NULL, e);
  if (!st) st = tsr_analyze(&o->soup, &ao, dev, &a, e);
  o->tiles = a.tiles, o->m = a.moments, o->in = a.instancing; /* freed by object_level_free */
  return st;
}

static void object_level_free(object_level *o) {
  tsr_instancing_free(&o->in), tsr_moments_free(&o->m), tsr_tiles_free(&o->tiles), tsr_soup_free(&o->soup);
}

static int same_pairs(const tsr_local_symmetry *a, const tsr_local_symmetry *b) {
  return a->n_pairs == b->n_pairs && !memcmp(a->pairs, b->pairs, a->n_pairs * sizeof *a->pairs);
}

static int pairs_inside(const tsr_local_symmetry *a, const tsr_local_symmetry *b) { /* a's pairs among b's (both sorted) */
  size_t j = 0;
  for (size_t i = 0; i < a->n_pairs; ++i) {
    while (j < b->n_pairs && (b->pairs[j][0] < a->pairs[i][0] || (b->pairs[j][0] == a->pairs[i][0] && b->pairs[j][1] < a->pairs[i][1])))
      ++j;
    if (j == b->n_pairs || b->pairs[j][0] != a->pairs[i][0] || b->pairs[j][1] != a->pairs[i][1]) return 0;
  }
  return 1;
}

static int same_map(const tsr_local_symmetry *a, const tsr_local_symmetry *b, double t_tol) {
  if (a->proper != b->proper) return 0;
  for (int k = 0; k < 9; ++k)
    if (fabs(a->rotation[k] - b->rotation[k]) > 1e-3) return 0;
  for (int k = 0; k < 3; ++k)
    if (fabs(a->translation[k] - b->translation[k]) > t_tol) return 0;
  return 1;
}

/* the closed patterns as sorted lists of sorted instance tile sets, for comparison */
static char *pattern_signature(const tsr_patterns *p) {
  size_t cap = 1 << 16, n = 0;
  char *s = calloc(cap, 1);
  char **lines = calloc(p->n + 1, sizeof *lines);
  size_t nl = 0;
  for (size_t k = 0; k < p->n; ++k) {
    const tsr_pattern *pt = &p->items[k];
    if (!pt->closed) continue;
    char *line = calloc(1 << 14, 1);
    size_t m = 0;
    m += (size_t)snprintf(line + m, (1 << 14) - m, "%zu:%zu:", pt->n_tiles, pt->frequency);
    for (size_t r = 0; r < pt->n_instances && m < (1 << 14) - 64; ++r) {
      uint32_t t[64];
      size_t nt = pt->n_tiles < 64 ? pt->n_tiles : 64;
      memcpy(t, pt->tiles + r * pt->n_tiles, nt * sizeof *t);
      for (size_t a = 1; a < nt; ++a)
        for (size_t b = a; b > 0 && t[b - 1] > t[b]; --b) { uint32_t x = t[b]; t[b] = t[b - 1], t[b - 1] = x; }
      m += (size_t)snprintf(line + m, (1 << 14) - m, "%u", t[0]);
      for (size_t a = 1; a < nt; ++a) m += (size_t)snprintf(line + m, (1 << 14) - m, ",%u", t[a]);
      m += (size_t)snprintf(line + m, (1 << 14) - m, ";");
    }
    lines[nl++] = line;
  }
  for (size_t a = 1; a < nl; ++a) /* sort the lines: the listing order is not compared */
    for (size_t b = a; b > 0 && strcmp(lines[b - 1], lines[b]) > 0; --b) { char *x = lines[b]; lines[b] = lines[b - 1], lines[b - 1] = x; }
  for (size_t a = 0; a < nl; ++a) {
    size_t len = strlen(lines[a]);
    while (n + len + 2 > cap) s = realloc(s, cap *= 2);
    memcpy(s + n, lines[a], len), n += len, s[n++] = '\n', s[n] = 0;
    free(lines[a]);
  }
  free(lines);
  return s;
}

static void test_chairs(tsr_device *dev, uint64_t seed) {
  const int N = 16; /* D16h: 64 elements, a large group (TSR_LARGE_GROUP_ORDER 48) */
  char exact_path[512], rounded_path[512];
  snprintf(exact_path, sizeof exact_path, "%s/chairs_exact.obj", tsr_test_tmpdir());
  snprintf(rounded_path, sizeof rounded_path, "%s/chairs_7digits.obj", tsr_test_tmpdir());
  CHECK(write_chairs(exact_path, N, 4, 17, seed) && write_chairs(rounded_path, N, 4, 7, seed), "cannot write the chairs");
  object_level ex, ro;
  tsr_error e;
  tsr_status st = object_level_of(exact_path, dev, &ex, &e);
  CHECK(!st, "object level (exact): %s", e.message);
  tsr_status st2 = object_level_of(rounded_path, dev, &ro, &e);
  CHECK(!st2, "object level (7 digits): %s", e.message);
  if (st || st2) {
    object_level_free(&ex), object_level_free(&ro);
    return;
  }
  CHECK(ex.tiles.n_tiles == 20 && ro.tiles.n_tiles == 20, "tiles %zu / %zu, expected 4 chairs x 5", ex.tiles.n_tiles,
        ro.tiles.n_tiles);
  CHECK(ex.in.n_classes == 2 && ro.in.n_classes == 2, "classes %zu (exact) / %zu (7 digits), expected the tube and the seat",
        ex.in.n_classes, ro.in.n_classes);
  uint32_t tube_cls = ex.in.tiles[0].cls;
  CHECK(ex.in.class_group[tube_cls].n_elements == 4 * (size_t)N, "the tube's group has %zu elements, expected %d",
        ex.in.class_group[tube_cls].n_elements, 4 * N);
  /* the large-group rule against every map in Γ */
  tsr_local_symmetry_options lo = {0}, lo_all = {.all_maps = 1};
  tsr_local_symmetries ls = {0}, all = {0}, lr = {0};
  CHECK(!tsr_local_symmetries_compute(&ex.soup, &ex.tiles, &ex.in, &lo, dev, &ls, &e), "local symmetries: %s", e.message);
  CHECK(!tsr_local_symmetries_compute(&ex.soup, &ex.tiles, &ex.in, &lo_all, dev, &all, &e), "all maps: %s", e.message);
  CHECK(!tsr_local_symmetries_compute(&ro.soup, &ro.tiles, &ro.in, &lo, dev, &lr, &e), "7 digits: %s", e.message);
  CHECK(ls.filtered_mappings > 0 && all.filtered_mappings == 0, "filtered maps %zu (rule) / %zu (all maps)", ls.filtered_mappings,
        all.filtered_mappings);
  CHECK(ls.n_proper_points + ls.n_improper_points < all.n_proper_points + all.n_improper_points,
        "the rule kept %zu points of %zu", ls.n_proper_points + ls.n_improper_points, all.n_proper_points + all.n_improper_points);
  double t_tol = 1e-6 * ex.tiles.diagonal;
  for (size_t a = 0; a < ls.n; ++a) { /* nothing the rule finds that every map does not */
    int found = 0;
    for (size_t b = 0; b < all.n && !found; ++b) found = same_map(&ls.items[a], &all.items[b], t_tol) && pairs_inside(&ls.items[a], &all.items[b]);
    CHECK(found, "seed %llu: local symmetry %zu (%zu pairs) of the rule is in no cluster of every map", (unsigned long long)seed,
          a, ls.items[a].n_pairs);
  }
  for (size_t b = 0; b < all.n; ++b) { /* every cluster holding a seat pair comes back whole */
    int small = 0;
    for (size_t p = 0; p < all.items[b].n_pairs && !small; ++p) small = ex.in.tiles[all.items[b].pairs[p][0]].cls != tube_cls;
    if (!small) continue;
    int found = 0;
    for (size_t a = 0; a < ls.n && !found; ++a) found = same_map(&ls.items[a], &all.items[b], t_tol) && same_pairs(&ls.items[a], &all.items[b]);
    CHECK(found, "seed %llu: the cluster %zu of every map (%zu pairs, a seat among them) is not a local symmetry of the rule",
          (unsigned long long)seed, b, all.items[b].n_pairs);
  }
  /* the same closed patterns from both, and from the rounded file */
  tsr_pattern_options po = {0};
  tsr_patterns p1 = {0}, p2 = {0}, p3 = {0};
  CHECK(!tsr_patterns_symmetry(&ex.tiles, &ex.in, &ls, &po, &p1, &e), "patterns: %s", e.message);
  CHECK(!tsr_patterns_symmetry(&ex.tiles, &ex.in, &all, &po, &p2, &e), "patterns (all maps): %s", e.message);
  CHECK(!tsr_patterns_symmetry(&ro.tiles, &ro.in, &lr, &po, &p3, &e), "patterns (7 digits): %s", e.message);
  char *s1 = pattern_signature(&p1), *s2 = pattern_signature(&p2), *s3 = pattern_signature(&p3);
  CHECK(p1.n_closed > 0, "no closed pattern (expected the chair and its legs)");
  CHECK(!strcmp(s1, s2), "seed %llu: closed patterns differ with every map:\n%s---\n%s", (unsigned long long)seed, s1, s2);
  CHECK(!strcmp(s1, s3), "seed %llu: closed patterns differ for the 7-digit file:\n%s---\n%s", (unsigned long long)seed, s1, s3);
  CHECK(ls.classes.n_classes == lr.classes.n_classes,
        "seed %llu: %zu component classes exact, %zu with 7 digits (the copies' frames must be recognised)",
        (unsigned long long)seed, ls.classes.n_classes, lr.classes.n_classes);
  free(s1), free(s2), free(s3);
  tsr_patterns_free(&p1), tsr_patterns_free(&p2), tsr_patterns_free(&p3);
  /* 4. a bound below what the tubes need: their class is left out, the seats stay */
  tsr_local_symmetry_options lb = {.max_points = 40};
  tsr_local_symmetries bounded = {0};
  st = tsr_local_symmetries_compute(&ex.soup, &ex.tiles, &ex.in, &lb, dev, &bounded, &e);
  CHECK(!st, "a bound must not fail the stage: %s", st ? e.message : "");
  if (!st) {
    CHECK(bounded.n_excluded_classes >= 1 && bounded.excluded_tiles >= 16, "left out %zu classes (%zu tiles), expected the tubes' 16",
          bounded.n_excluded_classes, bounded.excluded_tiles);
    CHECK(bounded.n_proper_points + bounded.n_improper_points <= 40, "%zu points under a bound of 40",
          bounded.n_proper_points + bounded.n_improper_points);
    for (size_t a = 0; a < bounded.n; ++a)
      for (size_t p = 0; p < bounded.items[a].n_pairs; ++p)
        for (size_t c = 0; c < bounded.n_excluded_classes; ++c)
          CHECK(ex.in.tiles[bounded.items[a].pairs[p][0]].cls != bounded.excluded_classes[c], "a left-out class in a local symmetry");
  }
  tsr_local_symmetries_free(&bounded);
  tsr_local_symmetries_free(&ls), tsr_local_symmetries_free(&all), tsr_local_symmetries_free(&lr);
  object_level_free(&ex), object_level_free(&ro);
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  test_quantum(&rng);
  test_tube_matches(&rng);
  tsr_device *dev = NULL;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  tsr_error e;
  if (tsr_device_open(&dopt, &dev, &e)) {
    CHECK(0, "device: %s", e.message);
    return tsr_test_finish();
  }
  test_chairs(dev, tsr_rng_next(&rng));
  tsr_device_close(dev);
  return tsr_test_finish();
}
