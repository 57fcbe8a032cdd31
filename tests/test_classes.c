/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Congruence descriptor and classes: invariance of D_{2p} under rotations and mirrors, and
 * 100 % precision and recall of the classes on generated scenes (copies under random rigid
 * motions and mirrors, some re-meshed, plus near misses: a 1 % bump or 1 % scale), measured
 * against the generator's ground truth. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "mesh_soup.h"
#include "tessera/classes.h"
#include "tessera/moments.h"
#include "tessera/tiles.h"
#include "util.h"

static tsr_device *g_dev;

static void test_invariance(tsr_rng *rng) {
  tsr_gen_mesh blob;
  CHECK(tsr_gen_blob(tsr_rng_next(rng), 3, &blob, NULL, NULL) == TSR_GEN_OK, "blob");
  tsr_soup s;
  tsr_test_soup_from_mesh(&blob, &s);
  tsr_moments m0;
  tsr_error e;
  tsr_moments_options mo = {.max_order = 10};
  CHECK(tsr_moments_of_soup(&s, NULL, &mo, g_dev, &m0, &e) == TSR_OK, "moments: %s", e.message);
  double d0[20], d1[20], f0[32], f1[32];
  tsr_descriptor(m0.coeffs, 5, d0);
  tsr_descriptor_features(m0.coeffs, m0.area[0], 5, f0);
  for (int trial = 0; trial < 8; ++trial) {
    double R[9], t[3] = {tsr_rng_range(rng, -9, 9), tsr_rng_range(rng, -9, 9), tsr_rng_range(rng, -9, 9)};
    tsr_rng_rotation(rng, R);
    if (trial & 1)
      for (int j = 0; j < 3; ++j) R[3 + j] = -R[3 + j]; /* reflection */
    tsr_soup s2;
    tsr_test_soup_from_mesh(&blob, &s2);
    tsr_test_soup_transform(&s2, R, t);
    tsr_moments m1;
    CHECK(tsr_moments_of_soup(&s2, NULL, &mo, g_dev, &m1, &e) == TSR_OK, "moments: %s", e.message);
    tsr_descriptor(m1.coeffs, 5, d1);
    tsr_descriptor_features(m1.coeffs, m1.area[0], 5, f1);
    for (size_t i = 0; i < tsr_descriptor_size(5); ++i)
      CHECK(tsr_close(d1[i], d0[i], 1e-24 * d0[0], 1e-11), "%s: descriptor component %zu %.17g vs %.17g",
            trial & 1 ? "reflection" : "rotation", i, d1[i], d0[i]);
    double fd = 0;
    for (size_t i = 0; i < tsr_feature_size(5); ++i) fd += tsr_sq(f1[i] - f0[i]);
    CHECK(sqrt(fd) < 1e-11, "feature distance after an isometry %.3g", sqrt(fd));
    tsr_moments_free(&m1);
    tsr_soup_free(&s2);
  }
  /* ... and not invariant under a 1 % scale: features move by ~0.01 */
  tsr_gen_mesh big;
  tsr_gen_mesh_copy(&blob, &big);
  tsr_gen_scale(&big, 1.01);
  tsr_soup s3;
  tsr_test_soup_from_mesh(&big, &s3);
  tsr_moments m3;
  CHECK(tsr_moments_of_soup(&s3, NULL, &mo, g_dev, &m3, &e) == TSR_OK, "moments: %s", e.message);
  tsr_descriptor_features(m3.coeffs, m3.area[0], 5, f1);
  double fd = 0;
  for (size_t i = 0; i < tsr_feature_size(5); ++i) fd += tsr_sq(f1[i] - f0[i]);
  CHECK(sqrt(fd) > 1e-3, "a 1%% scale moved the features by only %.3g", sqrt(fd));
  tsr_moments_free(&m3), tsr_moments_free(&m0);
  tsr_soup_free(&s3), tsr_soup_free(&s);
  tsr_gen_mesh_free(&big), tsr_gen_mesh_free(&blob);
}

/* Ground-truth class of a copy: (shape, congruent variant) for originals and re-meshed copies,
 * a class of its own for each near miss. */
static uint64_t truth_key(const tsr_gen_scene *sc, uint32_t copy) {
  const tsr_gen_scene_copy *c = &sc->copies[copy];
  if (c->variant == TSR_GEN_ORIGINAL || c->variant == TSR_GEN_REMESHED) return c->shape;
  return (1ull << 40) + copy;
}

static void scene_soup(const tsr_gen_scene *sc, tsr_soup *s) {
  memset(s, 0, sizeof *s);
  s->n_triangles = sc->n_triangles;
  s->n_vertices = 3 * sc->n_triangles;
  s->positions = malloc(9 * sc->n_triangles * sizeof(double));
  s->triangles = malloc(3 * sc->n_triangles * sizeof(uint32_t));
  s->face_index = calloc(sc->n_triangles, sizeof(uint32_t));
  for (size_t t = 0; t < sc->n_triangles; ++t) {
    tsr_gen_scene_triangle(sc, t, NULL, s->positions + 9 * t);
    for (int k = 0; k < 3; ++k) s->triangles[3 * t + k] = (uint32_t)(3 * t + k);
  }
}

static void test_scene(tsr_rng *rng, size_t target, int n_shapes, int near_miss) {
  tsr_gen_scene_options o;
  tsr_gen_scene_options_default(&o);
  o.target_triangles = target;
  o.n_shapes = n_shapes;
  o.mirrored_fraction = 0.3;
  o.remeshed_fraction = 0.3;
  o.n_near_miss = near_miss;
  o.seed = tsr_rng_next(rng);
  tsr_gen_scene sc;
  CHECK(tsr_gen_scene_build(&o, &sc) == TSR_GEN_OK, "scene");
  tsr_soup s;
  scene_soup(&sc, &s); /* a pure soup: every triangle has its own vertices */
  tsr_tiles tiles;
  tsr_error e;
  CHECK(tsr_tiles_build(&s, NULL, &tiles, &e) == TSR_OK, "tiles: %s", e.message);
  CHECK(tiles.n_tiles == sc.n_copies, "%zu tiles for %zu copies", tiles.n_tiles, sc.n_copies);
  uint32_t *copy_of_tile = malloc(tiles.n_tiles * sizeof(uint32_t));
  for (size_t k = 0; k < tiles.n_tiles; ++k) {
    copy_of_tile[k] = sc.triangle_copy[tiles.tile_triangles[tiles.tile_offsets[k]]];
    for (size_t i = tiles.tile_offsets[k]; i < tiles.tile_offsets[k + 1]; ++i)
      if (sc.triangle_copy[tiles.tile_triangles[i]] != copy_of_tile[k]) {
        CHECK(0, "tile %zu mixes copies", k);
        break;
      }
  }
  tsr_moments m;
  tsr_moments_options mo = {.max_order = 8};
  CHECK(tsr_moments_of_tiles(&s, &tiles, &mo, g_dev, &m, &e) == TSR_OK, "moments: %s", e.message);
  tsr_classes c;
  CHECK(tsr_classes_build(&m, NULL, &c, &e) == TSR_OK, "classes: %s", e.message);
  /* pair counting: tp = pairs together in both, fp = together only in ours, fn = only in truth */
  double tp = 0, fp = 0, fn = 0;
  for (size_t a = 0; a < tiles.n_tiles; ++a)
    for (size_t b = a + 1; b < tiles.n_tiles; ++b) {
      int ours = c.class_of[a] == c.class_of[b];
      int truth = truth_key(&sc, copy_of_tile[a]) == truth_key(&sc, copy_of_tile[b]);
      tp += ours && truth, fp += ours && !truth, fn += !ours && truth;
      if (ours != truth && fp + fn < 4) {
        const tsr_gen_scene_copy *ca = &sc.copies[copy_of_tile[a]], *cb = &sc.copies[copy_of_tile[b]];
        CHECK(0, "tiles %zu (%s %s%s) and %zu (%s %s%s): classes %u/%u but truth says %s", a, sc.shapes[ca->shape].info.name,
              tsr_gen_variant_name(ca->variant), ca->mirrored ? " mirrored" : "", b, sc.shapes[cb->shape].info.name,
              tsr_gen_variant_name(cb->variant), cb->mirrored ? " mirrored" : "", c.class_of[a], c.class_of[b],
              truth ? "congruent" : "not congruent");
      }
    }
  double precision = tp + fp > 0 ? tp / (tp + fp) : 1, recall = tp + fn > 0 ? tp / (tp + fn) : 1;
  printf("scene of %zu triangles, %zu copies (%zu mirrored, %zu re-meshed, %zu near misses): %zu classes, precision %.4f, recall %.4f\n",
         sc.n_triangles, sc.n_copies, sc.n_mirrored, sc.n_remeshed, sc.n_near_miss, c.n_classes, precision, recall);
  CHECK(precision == 1.0 && recall == 1.0, "precision %.6f recall %.6f", precision, recall);
  tsr_classes_free(&c);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&s);
  free(copy_of_tile);
  tsr_gen_scene_free(&sc);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_error e;
  tsr_device_options o = {.kind = TSR_DEVICE_AUTO};
  CHECK(tsr_device_open(&o, &g_dev, &e) == TSR_OK, "device: %s", e.message);
  test_invariance(&rng);
  test_scene(&rng, 20000, 8, 6);
  test_scene(&rng, 60000, 24, 20);
  tsr_device_close(g_dev);
  return tsr_test_finish();
}
