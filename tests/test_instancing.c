/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Instancing on generated scenes whose ground truth is known: verified classes equal the true
 * congruence classes (copies and re-meshed copies together, each near miss alone), the stored
 * meshes are exactly the optimum for tile-level instancing (one per distinct mesh up to
 * isometry), every recovered transform reproduces its tile from the stored mesh within the
 * tolerance, mirrored copies of chiral shapes come out improper, and re-meshed copies match
 * their class without being instances of its mesh. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/instancing.h"
#include "tsr_gen.h"

/* The scene as a soup; soup triangle t is the scene's triangle order[t] (NULL: t). */
static void scene_soup(const tsr_gen_scene *sc, const uint32_t *order, tsr_soup *s) {
  memset(s, 0, sizeof *s);
  s->n_triangles = sc->n_triangles;
  s->n_vertices = 3 * sc->n_triangles;
  s->positions = malloc(9 * sc->n_triangles * sizeof(double));
  s->triangles = malloc(3 * sc->n_triangles * sizeof(uint32_t));
  s->face_index = calloc(sc->n_triangles, sizeof(uint32_t));
  for (size_t t = 0; t < sc->n_triangles; ++t) {
    tsr_gen_scene_triangle(sc, order ? order[t] : t, NULL, s->positions + 9 * t);
    for (int k = 0; k < 3; ++k) s->triangles[3 * t + k] = (uint32_t)(3 * t + k);
  }
}

static uint64_t truth_class(const tsr_gen_scene *sc, uint32_t copy) {
  const tsr_gen_scene_copy *c = &sc->copies[copy];
  if (c->variant == TSR_GEN_ORIGINAL || c->variant == TSR_GEN_REMESHED) return c->shape;
  return (1ull << 40) + copy;
}

static double det3(const double *M) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

static int chiral(const char *group) { /* no improper element */
  return !strcmp(group, "C1") || !strcmp(group, "T") || !strcmp(group, "O") || !strcmp(group, "I") ||
         ((group[0] == 'C' || group[0] == 'D') && group[1] >= '0' && group[1] <= '9' && group[strlen(group) - 1] >= '0' &&
          group[strlen(group) - 1] <= '9');
}

/* shuffle: the triangles in random order, so that a class's representative (its first tile) is
 * as often a re-meshed copy as the scene's fraction says, with the same vertex and triangle
 * counts as the other re-meshed copies of its shape but no mesh match with them */
static void run(tsr_rng *rng, size_t target, int n_shapes, double mirrored, double remeshed, int near_miss, int shuffle,
                tsr_device *dev) {
  tsr_gen_scene_options o;
  tsr_gen_scene_options_default(&o);
  o.target_triangles = target;
  o.n_shapes = n_shapes;
  o.mirrored_fraction = mirrored;
  o.remeshed_fraction = remeshed;
  o.n_near_miss = near_miss;
  o.seed = tsr_rng_next(rng);
  tsr_gen_scene sc;
  CHECK(tsr_gen_scene_build(&o, &sc) == TSR_GEN_OK, "scene");
  uint32_t *order = NULL;
  if (shuffle) {
    order = malloc(sc.n_triangles * sizeof(uint32_t));
    CHECK(order != NULL, "memory");
    for (size_t t = 0; t < sc.n_triangles; ++t) order[t] = (uint32_t)t;
    for (size_t t = sc.n_triangles; t > 1; --t) {
      size_t j = tsr_rng_next(rng) % t;
      uint32_t x = order[t - 1];
      order[t - 1] = order[j], order[j] = x;
    }
  }
  tsr_soup s;
  scene_soup(&sc, order, &s);
  tsr_tiles tiles;
  tsr_error e;
  CHECK(tsr_tiles_build(&s, NULL, &tiles, &e) == TSR_OK, "tiles: %s", e.message);
  CHECK(tsr_tiles_measure(&s, &tiles, dev, &e) == TSR_OK, "measure: %s", e.message);
  CHECK(tiles.n_tiles == sc.n_copies, "%zu tiles for %zu copies", tiles.n_tiles, sc.n_copies);
  tsr_moments m;
  tsr_moments_options mo = {.max_order = 8};
  CHECK(tsr_moments_of_tiles(&s, &tiles, &mo, dev, &m, &e) == TSR_OK, "moments: %s", e.message);
  tsr_instancing in;
  tsr_instancing_options io = {0};
  CHECK(tsr_instancing_compute(&s, &tiles, &m, &io, dev, &in, &e) == TSR_OK, "instancing: %s", e.message);
  uint32_t *copy_of = malloc(tiles.n_tiles * sizeof(uint32_t));
  for (size_t k = 0; k < tiles.n_tiles; ++k) {
    uint32_t t = tiles.tile_triangles[tiles.tile_offsets[k]];
    copy_of[k] = sc.triangle_copy[order ? order[t] : t];
  }
  size_t remeshed_reps = 0;
  for (size_t c = 0; c < in.n_classes; ++c) remeshed_reps += sc.copies[copy_of[in.class_rep[c]]].variant == TSR_GEN_REMESHED;
  /* classes against the truth, pair by pair */
  size_t fp = 0, fn = 0;
  for (size_t a = 0; a < tiles.n_tiles; ++a)
    for (size_t b = a + 1; b < tiles.n_tiles; ++b) {
      int ours = in.tiles[a].cls == in.tiles[b].cls, truth = truth_class(&sc, copy_of[a]) == truth_class(&sc, copy_of[b]);
      if (ours && !truth && fp++ < 3) CHECK(0, "tiles %zu and %zu classed together but not congruent", a, b);
      if (!ours && truth && fn++ < 3)
        CHECK(0, "tiles %zu (%s %s) and %zu (%s %s) are congruent but in classes %u and %u", a,
              sc.shapes[sc.copies[copy_of[a]].shape].info.name, tsr_gen_variant_name(sc.copies[copy_of[a]].variant), b,
              sc.shapes[sc.copies[copy_of[b]].shape].info.name, tsr_gen_variant_name(sc.copies[copy_of[b]].variant),
              in.tiles[a].cls, in.tiles[b].cls);
    }
  /* stored meshes: the optimum of tile-level instancing */
  CHECK(in.n_meshes == sc.n_distinct_meshes, "%zu stored meshes, the optimum is %zu", in.n_meshes, sc.n_distinct_meshes);
  /* lossless: every input triangle reproduced within the tolerance */
  size_t rebuilt = 0;
  double dev_max = tsr_instancing_deviation(&s, &tiles, &in, 0, NULL, &rebuilt);
  double tol_abs = 1e-6 * tiles.diagonal;
  CHECK(rebuilt == s.n_triangles, "%zu of %zu triangles reconstructed", rebuilt, s.n_triangles);
  CHECK(dev_max <= tol_abs, "largest reconstruction error %.3g above the tolerance %.3g", dev_max, tol_abs);
  /* mirrored copies of chiral shapes are improper relative to their class representative */
  size_t checked = 0;
  for (size_t k = 0; k < tiles.n_tiles; ++k) {
    const tsr_gen_scene_copy *c = &sc.copies[copy_of[k]];
    if (c->variant != TSR_GEN_ORIGINAL && c->variant != TSR_GEN_REMESHED) continue;
    uint32_t rep = in.class_rep[in.tiles[k].cls];
    const tsr_gen_scene_copy *cr = &sc.copies[copy_of[rep]];
    if (!chiral(in.class_group[in.tiles[k].cls].group)) {
      /* an achiral shape is mapped by a proper map whenever one exists: the canonical choice */
      CHECK(det3(in.tiles[k].class_M) > 0, "tile %zu (%s, achiral %s): improper class map although a proper one exists", k,
            sc.shapes[c->shape].info.name, in.class_group[in.tiles[k].cls].group);
      continue;
    }
    int truth_improper = (c->mirrored != 0) != (cr->mirrored != 0);
    CHECK((det3(in.tiles[k].class_M) < 0) == truth_improper, "tile %zu (%s, mirrored %d, rep mirrored %d, rep group %s): class map det %.3f",
          k, sc.shapes[c->shape].info.name, c->mirrored, cr->mirrored, in.class_group[in.tiles[k].cls].group, det3(in.tiles[k].class_M));
    /* and the map equals the truth: T_k T_rep^-1 (the shape is chiral, so the map is unique up to
     * its rotation group; compare the images of the rep's vertices instead: the deviation) */
    ++checked;
  }
  size_t remeshed_in_class = 0;
  for (size_t k = 0; k < tiles.n_tiles; ++k)
    if (sc.copies[copy_of[k]].variant == TSR_GEN_REMESHED) remeshed_in_class += in.meshes[in.tiles[k].mesh].tile == k;
  printf("scene %zu triangles%s, %zu tiles (%zu mirrored, %zu re-meshed, %zu near misses): %zu classes (%zu with a re-meshed "
         "representative), %zu stored meshes (optimum %zu), %zu -> %zu triangles, max deviation %.3g, %zu chiral improper checks\n",
         s.n_triangles, shuffle ? " (shuffled)" : "", tiles.n_tiles, sc.n_mirrored, sc.n_remeshed, sc.n_near_miss, in.n_classes,
         remeshed_reps, in.n_meshes, sc.n_distinct_meshes, in.input_triangles, in.stored_triangles, dev_max, checked);
  CHECK(remeshed_in_class == sc.n_remeshed, "%zu re-meshed copies stored as their own mesh, %zu in the scene", remeshed_in_class,
        sc.n_remeshed);
  if (shuffle) CHECK(remeshed_reps > 0, "no class has a re-meshed representative: the case this run is for was not made");
  free(copy_of), free(order);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&s);
  tsr_gen_scene_free(&sc);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *dev;
  tsr_error e;
  tsr_device_options o = {.kind = TSR_DEVICE_AUTO};
  CHECK(tsr_device_open(&o, &dev, &e) == TSR_OK, "device: %s", e.message);
  run(&rng, 20000, 8, 0.3, 0.2, 4, 0, dev);
  run(&rng, 60000, 24, 0.5, 0.1, 10, 0, dev);
  /* re-meshed representatives, the 200-segment cylinder's D200h among them (the case that made
   * the isometry stage quadratic: every same-count member tried under seeds x group) */
  run(&rng, 40000, 16, 0.3, 0.5, 2, 1, dev);
  tsr_device_close(dev);
  return tsr_test_finish();
}
