/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Kernel vs C reference: point-to-surface distances (kernels/distance.cl against
 * tsr_point_distance_reference, thesis §4.4.3 eq. 4.8) on random meshes of random sizes (a
 * few triangles to ~50 000): blobs and re-meshed blobs, random soups with ~10 % degenerate
 * triangles (repeated corners, collinear corners, points), clustered soups, and a geometric
 * sequence that forces the depth guard of the builder. Query points are mesh vertices,
 * points near the surface and points spread around it; transforms are random rotations and
 * mirrors with translations, plus the identity. Fresh seed each run (printed on failure); the
 * device output is poisoned (TESSERA_CL_POISON) so an element the kernel does not write is NaN
 * and fails; every element is compared with an absolute + relative tolerance. Also
 * tsr_max_distance and tsr_symmetry_distances on the device against the C path, with the
 * batch size (TESSERA_DISTANCE_BATCH) varied so several launches and a partial last one run. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "opencl_test.h"
#include "tessera/distance.h"
#include "tsr_gen.h"

typedef struct {
  double *pos;
  size_t nv;
  uint32_t *tri;
  size_t nt;
  const char *kind;
} soup;

static void soup_free(soup *s) { free(s->pos), free(s->tri), memset(s, 0, sizeof *s); }

static void from_mesh(tsr_gen_mesh *m, soup *s) {
  s->nv = m->n_vertices, s->nt = m->n_triangles, s->pos = m->positions, s->tri = m->triangles;
  memset(m, 0, sizeof *m); /* ownership moves to the soup (both are malloc'd) */
}

/* nt small triangles around random centres (uniform or in a few clusters), some long ones,
 * ~10 % degenerate, ~20 % of the corners shared with earlier triangles. */
static void random_soup(tsr_rng *r, size_t nt, double scale, int clustered, soup *s) {
  s->nt = nt, s->nv = 3 * nt;
  s->pos = malloc(3 * s->nv * sizeof(double));
  s->tri = malloc(3 * nt * sizeof(uint32_t));
  double size = scale / cbrt((double)nt) * 2, centres[8][3];
  for (int k = 0; k < 8; ++k)
    for (int d = 0; d < 3; ++d) centres[k][d] = scale * tsr_rng_range(r, -1, 1);
  for (size_t t = 0; t < nt; ++t) {
    double c[3], big = tsr_rng_uniform(r) < 0.01 ? 30 : 1;
    int k = (int)(tsr_rng_next(r) % 8);
    for (int d = 0; d < 3; ++d)
      c[d] = clustered ? centres[k][d] + 0.05 * scale * tsr_rng_normal(r) : scale * tsr_rng_range(r, -1, 1);
    for (int v = 0; v < 3; ++v)
      for (int d = 0; d < 3; ++d) s->pos[9 * t + 3 * v + d] = c[d] + big * size * tsr_rng_range(r, -1, 1);
    for (int v = 0; v < 3; ++v) s->tri[3 * t + v] = (uint32_t)(3 * t + v);
    double u = tsr_rng_uniform(r);
    if (u < 0.03) s->tri[3 * t + 2] = s->tri[3 * t];
    else if (u < 0.05) s->tri[3 * t + 1] = s->tri[3 * t + 2] = s->tri[3 * t];
    else if (u < 0.10) {
      double l = tsr_rng_range(r, -0.5, 1.5);
      for (int d = 0; d < 3; ++d) s->pos[9 * t + 6 + d] = s->pos[9 * t + d] + l * (s->pos[9 * t + 3 + d] - s->pos[9 * t + d]);
    } else if (u < 0.3 && t > 0) s->tri[3 * t + 1] = s->tri[3 * (tsr_rng_next(r) % t)];
  }
}

static void geometric_soup(size_t nt, soup *s) {
  s->nt = nt, s->nv = 3 * nt;
  s->pos = malloc(3 * s->nv * sizeof(double));
  s->tri = malloc(3 * nt * sizeof(uint32_t));
  for (size_t t = 0; t < nt; ++t) {
    double x = pow(1.1, (double)t), w = 0.2 * x;
    double c[9] = {x, 0, 0, x + w, w, 0, x, 0.5 * w, w};
    memcpy(s->pos + 9 * t, c, sizeof c);
    for (int k = 0; k < 3; ++k) s->tri[3 * t + k] = (uint32_t)(3 * t + k);
  }
}

static void make_shape(tsr_rng *r, int trial, soup *s, double *scale) {
  /* log-uniform size from 4 to 50 000 triangles */
  size_t target = (size_t)exp(tsr_rng_range(r, log(4.0), log(50000.0)));
  *scale = pow(10.0, tsr_rng_range(r, -2, 3));
  int kind = trial % 5;
  if (kind == 0 || kind == 1) { /* blob of the nearest level, re-meshed up to the target */
    int level = 1;
    while (level < 6 && 20u * (1u << (2 * (level + 1))) <= target) ++level;
    tsr_gen_mesh m;
    CHECK(tsr_gen_blob(tsr_rng_next(r), level, &m, NULL, NULL) == TSR_GEN_OK, "blob");
    if (kind == 1 && target > m.n_triangles)
      CHECK(tsr_gen_remesh(&m, tsr_rng_next(r), (target - m.n_triangles) / 2) == TSR_GEN_OK, "remesh");
    tsr_gen_scale(&m, *scale);
    from_mesh(&m, s);
    s->kind = kind ? "re-meshed blob" : "blob";
  } else if (kind == 4 && trial % 10 == 4) {
    geometric_soup(300 + tsr_rng_next(r) % 400, s);
    *scale = s->pos[3 * s->nv - 3];
    s->kind = "geometric";
  } else {
    random_soup(r, target, *scale, kind == 3, s);
    s->kind = kind == 3 ? "clustered soup" : "random soup";
  }
}

static void random_transform(tsr_rng *r, double scale, double T[12]) {
  double R[9];
  tsr_rng_rotation(r, R);
  if (tsr_rng_uniform(r) < 0.4)
    for (int k = 0; k < 9; k += 3) R[k] = -R[k]; /* mirror: det -1 */
  memcpy(T, R, sizeof R);
  for (int d = 0; d < 3; ++d) T[9 + d] = tsr_rng_uniform(r) < 0.3 ? 0 : 0.2 * scale * tsr_rng_normal(r);
}

static void set_batch(tsr_rng *r, size_t total) {
  if (tsr_rng_uniform(r) < 0.5) {
    unsetenv("TESSERA_DISTANCE_BATCH");
    return;
  }
  char buf[32];
  size_t b = 1 + tsr_rng_next(r) % (total > 1 ? total : 1); /* 1 to all pairs in one launch */
  if (tsr_rng_uniform(r) < 0.2) b = 1 + tsr_rng_next(r) % 7;
  snprintf(buf, sizeof buf, "%zu", b);
  setenv("TESSERA_DISTANCE_BATCH", buf, 1);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *cl = tsr_test_open_opencl();
  if (!cl) return tsr_test_finish_no_opencl();
  tsr_device *cpu;
  tsr_error e;
  tsr_device_options copt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&copt, &cpu, &e) == TSR_OK, "cpu device: %s", e.message);
  size_t compared = 0, identical = 0;
  for (int trial = 0; trial < 20; ++trial) {
    soup s = {0};
    double scale;
    make_shape(&rng, trial, &s, &scale);
    double origin[3] = {0, 0, 0};
    if (trial % 3 == 2)
      for (int d = 0; d < 3; ++d) origin[d] = scale * tsr_rng_range(&rng, -2, 2);
    tsr_bvh_options bo = {.max_leaf = (int)(1 + tsr_rng_next(&rng) % TSR_BVH_MAX_LEAF)};
    tsr_bvh b;
    tsr_status st = tsr_bvh_build(s.pos, s.nv, s.tri, s.nt, NULL, 0, origin, trial % 2 ? &bo : NULL, &b, &e);
    CHECK(st == TSR_OK, "trial %d build: %s", trial, e.message);
    if (st != TSR_OK) {
      soup_free(&s);
      continue;
    }
    /* points: vertices, near-surface and spread; clustered around a few vertices at times */
    size_t np = 1 + tsr_rng_next(&rng) % 3000, nt = 1 + tsr_rng_next(&rng) % 8;
    if (trial % 4 == 0) nt = 1;
    double *pts = malloc(3 * np * sizeof(double));
    int clustered = trial % 3 == 0;
    for (size_t i = 0; i < np; ++i) {
      double u = tsr_rng_uniform(&rng);
      size_t v = clustered ? tsr_rng_next(&rng) % (b.n_points < 5 ? b.n_points : 5) : tsr_rng_next(&rng) % b.n_points;
      if (u < 0.35) {
        memcpy(pts + 3 * i, b.points + 3 * v, 3 * sizeof(double));
      } else if (u < 0.7) {
        double z = scale * pow(10.0, tsr_rng_range(&rng, -9, -1));
        for (int d = 0; d < 3; ++d) pts[3 * i + d] = b.points[3 * v + d] + z * tsr_rng_normal(&rng);
      } else {
        for (int d = 0; d < 3; ++d) pts[3 * i + d] = b.lo[d] + (b.hi[d] - b.lo[d]) * tsr_rng_range(&rng, -1, 2);
      }
    }
    double *T = malloc(12 * nt * sizeof(double));
    for (size_t j = 0; j < nt; ++j) {
      random_transform(&rng, b.diagonal, T + 12 * j);
      if (j == 0 && trial % 2 == 0) {
        static const double I[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
        memcpy(T, I, sizeof I);
      }
    }
    size_t total = np * nt;
    double *ref = malloc(total * sizeof(double)), *dev = malloc(total * sizeof(double));
    for (size_t g = 0; g < total; ++g) ref[g] = dev[g] = NAN;
    tsr_point_distance_reference(&b, pts, np, T, nt, 1 + trial % 2, ref);
    set_batch(&rng, total);
    CHECK(tsr_point_distance(cl, &b, pts, np, T, nt, dev, &e) == TSR_OK, "trial %d kernel: %s", trial, e.message);
    double tol_abs = 1e-12 * (b.diagonal + 1e-3 * sqrt(origin[0] * origin[0] + origin[1] * origin[1] + origin[2] * origin[2]));
    size_t bad = 0;
    for (size_t g = 0; g < total; ++g) {
      compared++;
      identical += dev[g] == ref[g];
      if (!tsr_close(dev[g], ref[g], tol_abs, 1e-12) && bad++ < 5)
        CHECK(0, "trial %d (%s, %zu triangles, depth %d) point %zu transform %zu: kernel %.17g, reference %.17g", trial,
              s.kind, s.nt, b.depth, g % np, g / np, dev[g], ref[g]);
    }
    /* max over points and d_A on the device against the C path */
    double *mref = malloc(nt * sizeof(double)), *mdev = malloc(nt * sizeof(double));
    set_batch(&rng, total);
    CHECK(tsr_max_distance(cl, &b, pts, np, T, nt, mdev, &e) == TSR_OK, "trial %d max kernel: %s", trial, e.message);
    CHECK(tsr_max_distance(cpu, &b, pts, np, T, nt, mref, &e) == TSR_OK, "trial %d max reference: %s", trial, e.message);
    for (size_t j = 0; j < nt; ++j) {
      double m = 0;
      for (size_t i = 0; i < np; ++i) m = fmax(m, ref[j * np + i]);
      CHECK(tsr_close(mdev[j], mref[j], tol_abs, 1e-12) && mref[j] == m, "trial %d transform %zu: max kernel %.17g, C %.17g, of the matrix %.17g",
            trial, j, mdev[j], mref[j], m);
    }
    size_t nv = b.n_points < 4000 ? b.n_points : 4000;
    set_batch(&rng, 2 * nv * nt);
    CHECK(tsr_symmetry_distances(cl, &b, b.points, nv, T, nt, mdev, &e) == TSR_OK, "trial %d d_A kernel: %s", trial, e.message);
    CHECK(tsr_symmetry_distances(cpu, &b, b.points, nv, T, nt, mref, &e) == TSR_OK, "trial %d d_A reference: %s", trial, e.message);
    for (size_t j = 0; j < nt; ++j)
      CHECK(tsr_close(mdev[j], mref[j], tol_abs, 1e-12), "trial %d candidate %zu: d_A kernel %.17g, C %.17g", trial, j, mdev[j],
            mref[j]);
    /* resolved d_A: exactly max(d_A, resolution) on both paths, for a resolution below, near
     * and above the true value */
    for (size_t j = 0; j < nt && j < 3; ++j) {
      double res[3] = {0.5 * mref[j], mref[j], 2 * mref[j] + 1e-300}, dr_dev, dr_ref;
      for (int q = 0; q < 3; ++q) {
        CHECK(tsr_symmetry_distance_resolved(cl, &b, b.points, nv, T + 12 * j, res[q], &dr_dev, &e) == TSR_OK &&
                  tsr_symmetry_distance_resolved(cpu, &b, b.points, nv, T + 12 * j, res[q], &dr_ref, &e) == TSR_OK,
              "resolved d_A: %s", e.message);
        double want = fmax(mref[j], res[q]);
        CHECK(tsr_close(dr_ref, want, tol_abs, 1e-12) && tsr_close(dr_dev, want, tol_abs, 1e-12),
              "trial %d candidate %zu: resolved d_A (resolution %.17g) kernel %.17g, C %.17g, expected %.17g", trial, j, res[q],
              dr_dev, dr_ref, want);
      }
    }
    free(mref), free(mdev);
    free(ref), free(dev), free(pts), free(T);
    tsr_bvh_free(&b);
    soup_free(&s);
  }
  unsetenv("TESSERA_DISTANCE_BATCH");
  printf("%zu distances compared, %zu bit-identical\n", compared, identical);
  tsr_device_close(cl);
  tsr_device_close(cpu);
  return tsr_test_finish();
}
