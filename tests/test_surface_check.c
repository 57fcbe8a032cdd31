/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Surface instancing (TSR_MATCH_SURFACE) and its check (tessera/surface_check.h) on generated
 * scenes with re-meshed and mirrored copies:
 *  - one stored mesh per verified class, the verified classes equal to the truth's congruence
 *    classes, every tile an instance of its class's mesh (mirrored exactly for the mirror
 *    images of chiral shapes); TSR_MATCH_MESH on the same scene stores one mesh per distinct
 *    triangulation (the CAD example: 6, then 1);
 *  - tsr_instancing_surface_distances in double precision equals a brute-force two-sided
 *    distance written here (every vertex against every triangle, own closest-point code), and
 *    every encoding stays within ε x the scene's diagonal;
 *  - the check can fail: one instance moved by 1e-3 of the diagonal is measured at that shift.
 * Fresh seed each run (printed on failure; TESSERA_TEST_SEED replays). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/export.h"
#include "tessera/instancing.h"
#include "tessera/surface_check.h"
#include "tsr_gen.h"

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

static uint64_t truth_class(const tsr_gen_scene *sc, uint32_t copy) {
  const tsr_gen_scene_copy *c = &sc->copies[copy];
  if (c->variant == TSR_GEN_ORIGINAL || c->variant == TSR_GEN_REMESHED) return c->shape;
  return (1ull << 40) + copy;
}

/* ---- the brute-force reference: own closest point on a triangle (barycentric clamping by
 * regions of the three edges), no BVH */
static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static double segment_distance(const double *p, const double *a, const double *b) {
  double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  double ee = dot(e, e), s = ee > 0 ? dot(ap, e) / ee : 0;
  s = s < 0 ? 0 : s > 1 ? 1 : s;
  double d[3] = {ap[0] - s * e[0], ap[1] - s * e[1], ap[2] - s * e[2]};
  return sqrt(dot(d, d));
}

static double brute_triangle_distance(const double *p, const double *a, const double *b, const double *c) {
  double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2], ab[0] * ac[1] - ab[1] * ac[0]};
  double nn = dot(n, n);
  if (nn > 1e-24 * dot(ab, ab) * dot(ac, ac)) {
    /* barycentric coordinates of the projection: inside when all three are >= 0 */
    double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double d00 = dot(ab, ab), d01 = dot(ab, ac), d11 = dot(ac, ac), d20 = dot(ap, ab), d21 = dot(ap, ac);
    double den = d00 * d11 - d01 * d01, v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    if (v >= 0 && w >= 0 && v + w <= 1) return fabs(dot(ap, n)) / sqrt(nn);
  }
  double d1 = segment_distance(p, a, b), d2 = segment_distance(p, b, c), d3 = segment_distance(p, c, a);
  return fmin(d1, fmin(d2, d3));
}

/* max over points of the distance to the nearest of the triangles (corners 9 doubles each) */
static double one_sided(const double *pts, size_t np, const double *tris, size_t nt) {
  double worst = 0;
  for (size_t i = 0; i < np; ++i) {
    double best = INFINITY;
    for (size_t t = 0; t < nt && best > 0; ++t)
      best = fmin(best, brute_triangle_distance(pts + 3 * i, tris + 9 * t, tris + 9 * t + 3, tris + 9 * t + 6));
    worst = fmax(worst, best);
  }
  return worst;
}

/* d(k) of every tile by brute force, exact double precision; the largest */
static double brute_surface_distance(const tsr_soup *s, const tsr_tiles *tiles, const tsr_instancing *in) {
  double worst = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_instance *ti = &in->tiles[k];
    const tsr_mesh_shape *S = &in->shapes[ti->mesh];
    size_t b = tiles->tile_offsets[k], nt = tiles->tile_offsets[k + 1] - b;
    double *tile_tris = malloc(9 * nt * sizeof(double)), *inst_pts = malloc(3 * S->n_vertices * sizeof(double));
    double *inst_tris = malloc(9 * S->n_triangles * sizeof(double));
    for (size_t i = 0; i < nt; ++i)
      for (int c = 0; c < 3; ++c)
        memcpy(tile_tris + 9 * i + 3 * c, s->positions + 3 * (size_t)s->triangles[3 * (size_t)tiles->tile_triangles[b + i] + c],
               3 * sizeof(double));
    for (size_t v = 0; v < S->n_vertices; ++v) {
      const double *p = S->positions + 3 * v;
      for (int r = 0; r < 3; ++r)
        inst_pts[3 * v + r] = ti->M[3 * r] * p[0] + ti->M[3 * r + 1] * p[1] + ti->M[3 * r + 2] * p[2] + ti->t[r];
    }
    for (size_t i = 0; i < S->n_triangles; ++i)
      for (int c = 0; c < 3; ++c) memcpy(inst_tris + 9 * i + 3 * c, inst_pts + 3 * (size_t)S->triangles[3 * i + c], 3 * sizeof(double));
    /* tile vertices: every corner (each soup triangle has its own three vertices here) */
    double d = fmax(one_sided(inst_pts, S->n_vertices, tile_tris, nt), one_sided(tile_tris, 3 * nt, inst_tris, S->n_triangles));
    worst = fmax(worst, d);
    free(tile_tris), free(inst_pts), free(inst_tris);
  }
  return worst;
}

static void run(const char *label, tsr_gen_scene *sc, size_t want_mesh_meshes, tsr_device *dev) {
  tsr_soup s;
  scene_soup(sc, &s);
  tsr_tiles tiles;
  tsr_error e;
  CHECK(tsr_tiles_build(&s, NULL, &tiles, &e) == TSR_OK, "%s: tiles: %s", label, e.message);
  CHECK(tsr_tiles_measure(&s, &tiles, dev, &e) == TSR_OK, "%s: measure: %s", label, e.message);
  CHECK(tiles.n_tiles == sc->n_copies, "%s: %zu tiles for %zu copies", label, tiles.n_tiles, sc->n_copies);
  tsr_moments m;
  tsr_moments_options mo = {.max_order = 8};
  CHECK(tsr_moments_of_tiles(&s, &tiles, &mo, dev, &m, &e) == TSR_OK, "%s: moments: %s", label, e.message);
  uint32_t *copy_of = malloc(tiles.n_tiles * sizeof(uint32_t));
  for (size_t k = 0; k < tiles.n_tiles; ++k) copy_of[k] = sc->triangle_copy[tiles.tile_triangles[tiles.tile_offsets[k]]];
  size_t n_truth = 0;
  for (size_t a = 0; a < tiles.n_tiles; ++a) { /* classes of the truth: count the first tile of each */
    int first = 1;
    for (size_t b = 0; b < a && first; ++b) first = truth_class(sc, copy_of[a]) != truth_class(sc, copy_of[b]);
    n_truth += (size_t)first;
  }
  double tol = 1e-6 * tiles.diagonal;

  tsr_instancing in_mesh, in;
  tsr_instancing_options mesh_opt = {.match = TSR_MATCH_MESH}, surf_opt = {.match = TSR_MATCH_SURFACE};
  CHECK(tsr_instancing_compute(&s, &tiles, &m, &mesh_opt, dev, &in_mesh, &e) == TSR_OK, "%s: mesh: %s", label, e.message);
  CHECK(tsr_instancing_compute(&s, &tiles, &m, &surf_opt, dev, &in, &e) == TSR_OK, "%s: surface: %s", label, e.message);
  if (want_mesh_meshes)
    CHECK(in_mesh.n_meshes == want_mesh_meshes, "%s: match mesh stores %zu meshes, expected %zu", label, in_mesh.n_meshes,
          want_mesh_meshes);
  CHECK(in.match == TSR_MATCH_SURFACE && in_mesh.match == TSR_MATCH_MESH, "%s: mode not recorded", label);
  CHECK(in.n_classes == n_truth && in.n_meshes == n_truth, "%s: match surface: %zu classes, %zu meshes; the truth has %zu classes",
        label, in.n_classes, in.n_meshes, n_truth);
  size_t mirror_images = 0;
  for (size_t k = 0; k < tiles.n_tiles; ++k) {
    const tsr_tile_instance *ti = &in.tiles[k];
    CHECK(in.meshes[ti->mesh].cls == ti->cls, "%s: tile %zu of class %u uses mesh %u of class %u", label, k, ti->cls, ti->mesh,
          in.meshes[ti->mesh].cls);
    CHECK(ti->cls == in_mesh.tiles[k].cls, "%s: tile %zu: class %u with surface, %u with mesh", label, k, ti->cls,
          in_mesh.tiles[k].cls);
    CHECK(!memcmp(ti->M, ti->class_M, sizeof ti->M), "%s: tile %zu is not placed by its verified class map", label, k);
    mirror_images += in.tiles[k].proper == 0;
  }
  CHECK(in.n_mirrored == mirror_images && in.n_mirrored == in.n_mirror_copies,
        "%s: %zu improper placements, %zu mirror-image copies", label, in.n_mirrored, in.n_mirror_copies);

  /* the library's measure against the brute force, then every encoding within the bound */
  tsr_encoding x3d, glb;
  int digits = 9;
  tsr_x3d_encoding(&digits, &x3d);
  tsr_glb_encoding(&glb);
  const tsr_encoding *encs[3] = {NULL, &x3d, &glb};
  tsr_surface_distance sd[3];
  CHECK(tsr_instancing_surface_distances(&s, &tiles, &in, encs, 3, dev, sd, &e) == TSR_OK, "%s: check: %s", label, e.message);
  double brute = brute_surface_distance(&s, &tiles, &in);
  CHECK(fabs(sd[0].max_distance - brute) <= 1e-12 * tiles.diagonal, "%s: surface distance %.17g, brute force %.17g", label,
        sd[0].max_distance, brute);
  for (int c = 0; c < 3; ++c)
    CHECK(sd[c].max_distance <= tol && sd[c].tiles == tiles.n_tiles, "%s: encoding %d: d_A %.3g > bound %.3g (%zu tiles)", label,
          c, sd[c].max_distance, tol, sd[c].tiles);
  /* and the check fails when an instance is misplaced: shift one by 1e-3 of the diagonal */
  size_t k = tiles.n_tiles / 2;
  double shift = 1e-3 * tiles.diagonal;
  in.tiles[k].t[0] += shift;
  tsr_surface_distance moved;
  CHECK(tsr_instancing_surface_distances(&s, &tiles, &in, encs, 1, dev, &moved, &e) == TSR_OK, "%s: check: %s", label, e.message);
  CHECK(moved.max_distance >= 0.5 * shift && moved.max_distance <= shift * (1 + 1e-9) + sd[0].max_distance && moved.worst_tile == k,
        "%s: tile %zu moved by %.3g measured %.3g at tile %zu", label, k, shift, moved.max_distance, moved.worst_tile);
  in.tiles[k].t[0] -= shift;
  /* mesh mode on the same scene: its lossless instances pass the surface check too */
  tsr_surface_distance sm;
  CHECK(tsr_instancing_surface_distances(&s, &tiles, &in_mesh, encs, 1, dev, &sm, &e) == TSR_OK && sm.max_distance <= tol,
        "%s: match mesh: surface distance %.3g > %.3g", label, sm.max_distance, tol);

  tsr_instancing_free(&in);
  tsr_instancing_free(&in_mesh);
  free(copy_of);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&s);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *dev;
  tsr_error e;
  tsr_device_options o = {.kind = TSR_DEVICE_AUTO};
  CHECK(tsr_device_open(&o, &dev, &e) == TSR_OK, "device: %s", e.message);
  /* the CAD example: one chiral part, 10 copies, 6 triangulations, 3 mirror images */
  tsr_gen_cad_options co = {.copies = 10, .triangulations = 6, .mirrored = 3, .seed = tsr_rng_next(&rng)};
  tsr_gen_scene sc;
  CHECK(tsr_gen_cad_scene_build(&co, &sc) == TSR_GEN_OK, "cad scene");
  run("cad", &sc, 6, dev);
  tsr_gen_scene_free(&sc);
  /* many shapes, half the copies re-meshed, 40 % mirrored, near misses */
  tsr_gen_scene_options so;
  tsr_gen_scene_options_default(&so);
  so.target_triangles = 8000, so.n_shapes = 5, so.mirrored_fraction = 0.4, so.remeshed_fraction = 0.5, so.n_near_miss = 2;
  so.seed = tsr_rng_next(&rng);
  CHECK(tsr_gen_scene_build(&so, &sc) == TSR_GEN_OK, "scene");
  run("scene", &sc, 0, dev);
  tsr_gen_scene_free(&sc);
  tsr_device_close(dev);
  return tsr_test_finish();
}
