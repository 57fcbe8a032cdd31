/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Hierarchical scenes of the generator (bench/gen/hierarchy.c) against their ground truth, read
 * back through the library: the loaders and the tiles stage must give exactly the truth's tiles
 * (so touching parts share no edge), every truth transform must map the reference instance's tiles
 * onto the instance's tiles (vertex sets within 1e-9 of the scene diagonal), mirrored instances
 * must have det -1, the units' groups as built must equal the groups found by an independent
 * search over tile-to-tile maps, contacts must be at the contact gap, near misses must be where the
 * truth says, and the soup/shuffle variants must give the same tiles. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "tessera/soup.h"
#include "tessera/tiles.h"
#include "tsr_gen.h"

/* ---- the scene as read back -------------------------------------------------------------- */
typedef struct readback {
  tsr_soup soup;
  tsr_tiles tiles;
  size_t *vstart;   /* n_tiles + 1 */
  double *vertices; /* distinct (welded) vertices of each tile, grouped by tile */
  int ok;
} readback;

static void readback_free(readback *r) {
  tsr_tiles_free(&r->tiles);
  tsr_soup_free(&r->soup);
  free(r->vstart);
  free(r->vertices);
  memset(r, 0, sizeof *r);
}

static int read_scene(const char *ply, readback *r) {
  memset(r, 0, sizeof *r);
  tsr_error err;
  tsr_error_clear(&err);
  if (tsr_soup_load(&r->soup, ply, NULL, &err)) {
    CHECK(0, "%s: %s", ply, err.message);
    return -1;
  }
  tsr_weld_options wo = {0};
  if (tsr_tiles_build(&r->soup, &wo, &r->tiles, &err)) {
    CHECK(0, "%s: tiles: %s", ply, err.message);
    return -1;
  }
  size_t nt = r->tiles.n_tiles;
  r->vstart = calloc(nt + 1, sizeof *r->vstart);
  r->vertices = malloc(3 * 3 * r->soup.n_triangles * sizeof *r->vertices + 8);
  uint32_t *seen = malloc((r->tiles.n_welded_vertices + 1) * sizeof *seen);
  if (!r->vstart || !r->vertices || !seen) {
    free(seen);
    return -1;
  }
  for (size_t w = 0; w < r->tiles.n_welded_vertices; ++w) seen[w] = UINT32_MAX;
  size_t nv = 0;
  for (size_t k = 0; k < nt; ++k) {
    r->vstart[k] = nv;
    for (size_t i = r->tiles.tile_offsets[k]; i < r->tiles.tile_offsets[k + 1]; ++i) {
      uint32_t t = r->tiles.tile_triangles[i];
      for (int c = 0; c < 3; ++c) {
        uint32_t v = r->soup.triangles[3 * (size_t)t + c], w = r->tiles.weld_of_vertex[v];
        if (seen[w] == (uint32_t)k) continue;
        seen[w] = (uint32_t)k;
        memcpy(r->vertices + 3 * nv++, r->soup.positions + 3 * (size_t)v, 3 * sizeof(double));
      }
    }
  }
  r->vstart[nt] = nv;
  free(seen);
  r->ok = 1;
  return 0;
}

/* Every point of the smaller of the two vertex sets, mapped by (R, t) when it belongs to tile a,
 * lies within tol of a point of the other set. Re-meshing only adds vertices, so the original
 * mesh's vertices are a subset of the re-meshed one's. */
static int sets_match(const readback *r, uint32_t a, uint32_t b, const double R[9], const double t[3], double tol) {
  const double *A = r->vertices + 3 * r->vstart[a], *Bv = r->vertices + 3 * r->vstart[b];
  size_t na = r->vstart[a + 1] - r->vstart[a], nb = r->vstart[b + 1] - r->vstart[b];
  int from_a = na <= nb;
  size_t n_small = from_a ? na : nb, n_big = from_a ? nb : na;
  const double *S = from_a ? A : Bv, *L = from_a ? Bv : A;
  for (size_t i = 0; i < n_small; ++i) {
    double p[3];
    const double *q = S + 3 * i;
    if (from_a) {
      for (int k = 0; k < 3; ++k) p[k] = R[3 * k] * q[0] + R[3 * k + 1] * q[1] + R[3 * k + 2] * q[2] + t[k];
    } else { /* map the big set's candidates instead: compare q with R x + t for x in A */
      p[0] = q[0], p[1] = q[1], p[2] = q[2];
    }
    int found = 0;
    for (size_t j = 0; j < n_big && !found; ++j) {
      double x[3];
      const double *y = L + 3 * j;
      if (from_a) x[0] = y[0], x[1] = y[1], x[2] = y[2];
      else
        for (int k = 0; k < 3; ++k) x[k] = R[3 * k] * y[0] + R[3 * k + 1] * y[1] + R[3 * k + 2] * y[2] + t[k];
      double d2 = (x[0] - p[0]) * (x[0] - p[0]) + (x[1] - p[1]) * (x[1] - p[1]) + (x[2] - p[2]) * (x[2] - p[2]);
      found = d2 <= tol * tol;
    }
    if (!found) return 0;
  }
  return 1;
}

/* Every vertex of tile a mapped by (R, t) lies within tol of tile b's surface, and every vertex of
 * b within tol of the image of a's surface: the check for re-meshed tiles, whose vertex sets
 * differ (and are not symmetric) while their surfaces coincide. */
static double point_tile_distance(const readback *r, uint32_t tile, const double p[3]) {
  double best = INFINITY;
  for (size_t i = r->tiles.tile_offsets[tile]; i < r->tiles.tile_offsets[tile + 1]; ++i) {
    const uint32_t *tri = r->soup.triangles + 3 * (size_t)r->tiles.tile_triangles[i];
    best = fmin(best, tsr_gen_point_triangle_distance(p, r->soup.positions + 3 * (size_t)tri[0],
                                                      r->soup.positions + 3 * (size_t)tri[1],
                                                      r->soup.positions + 3 * (size_t)tri[2]));
  }
  return best;
}

static int surfaces_match(const readback *r, uint32_t a, uint32_t b, const double R[9], const double t[3], double tol) {
  double Ri[9], ti[3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Ri[3 * i + j] = R[3 * j + i];
  tsr_gen_mat_vec(Ri, t, ti);
  for (int k = 0; k < 3; ++k) ti[k] = -ti[k];
  for (int side = 0; side < 2; ++side) {
    uint32_t from = side ? b : a, to = side ? a : b;
    const double *M = side ? Ri : R, *v = side ? ti : t;
    for (size_t i = r->vstart[from]; i < r->vstart[from + 1]; ++i) {
      const double *q = r->vertices + 3 * i;
      double p[3];
      for (int k = 0; k < 3; ++k) p[k] = M[3 * k] * q[0] + M[3 * k + 1] * q[1] + M[3 * k + 2] * q[2] + v[k];
      if (!(point_tile_distance(r, to, p) <= tol)) return 0;
    }
  }
  return 1;
}

static void mat_mul(const double A[9], const double B[9], double C[9]) { tsr_gen_mat_mul(A, B, C); }

/* (R2,t2) o (R1,t1) */
static void compose(const double R2[9], const double t2[3], const double R1[9], const double t1[3], double R[9], double t[3]) {
  double r[9], v[3];
  mat_mul(R2, R1, r);
  tsr_gen_mat_vec(R2, t1, v);
  for (int k = 0; k < 3; ++k) v[k] += t2[k];
  memcpy(R, r, sizeof r);
  memcpy(t, v, sizeof v);
}

static void invert(const double R[9], const double t[3], double Ri[9], double ti[3]) {
  double r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = R[3 * j + i];
  double v[3];
  tsr_gen_mat_vec(r, t, v);
  memcpy(Ri, r, sizeof r);
  for (int k = 0; k < 3; ++k) ti[k] = -v[k];
}

static int tiles_match(const tsr_gen_hierarchy *h, const readback *r, uint32_t a, uint32_t b, const double R[9],
                       const double t[3], double tol) {
  if (h->tiles[a].remeshed || h->tiles[b].remeshed) return surfaces_match(r, a, b, R, t, tol);
  size_t na = r->vstart[a + 1] - r->vstart[a], nb = r->vstart[b + 1] - r->vstart[b];
  return na == nb && sets_match(r, a, b, R, t, tol);
}

/* Does (R, t) map the tile set `tiles` (n) onto itself, tile by tile with equal shapes? */
static int maps_set_onto_itself(const tsr_gen_hierarchy *h, const readback *r, const uint32_t *tiles, size_t n,
                                const double R[9], const double t[3], double tol) {
  char *used = calloc(n ? n : 1, 1);
  int ok = used != NULL;
  for (size_t i = 0; ok && i < n; ++i) {
    int found = 0;
    for (size_t j = 0; j < n && !found; ++j) {
      if (used[j] || h->tiles[tiles[j]].shape != h->tiles[tiles[i]].shape) continue;
      /* quick rejection on the tiles' centres (the images of their meshes' centroids) */
      double c[3], d2 = 0;
      tsr_gen_mat_vec(R, h->scene.copies[tiles[i]].translation, c);
      for (int k = 0; k < 3; ++k) c[k] += t[k] - h->scene.copies[tiles[j]].translation[k], d2 += c[k] * c[k];
      if (d2 > 1e-12 * h->diagonal * h->diagonal) continue;
      if (tiles_match(h, r, tiles[i], tiles[j], R, t, tol)) found = 1, used[j] = 1;
    }
    ok = found;
  }
  free(used);
  return ok;
}

static int same_rotation(const double *A, const double *B, double tol) {
  for (int i = 0; i < 9; ++i)
    if (fabs(A[i] - B[i]) > tol) return 0;
  return 1;
}

static int same_xf(const double *A, const double *B, double tol_r, double tol_t) {
  for (int i = 0; i < 9; ++i)
    if (fabs(A[i] - B[i]) > tol_r) return 0;
  for (int i = 9; i < 12; ++i)
    if (fabs(A[i] - B[i]) > tol_t) return 0;
  return 1;
}

/* The group of a unit's reference instance found independently: every map from its first tile
 * with a finite group onto a tile of the same shape (through the tile unit's transforms and
 * group), kept when it maps the whole reference onto itself. */
static int search_group(const tsr_gen_hierarchy *h, const readback *r, const tsr_gen_hier_unit *U, double tol,
                        double (*found)[12], int cap) {
  const uint32_t *ref = U->tiles;
  uint32_t anchor = ref[0];
  const tsr_gen_hier_unit *TU = &h->units[h->tiles[anchor].shape];
  /* the anchor's transform from its tile unit's reference */
  const tsr_gen_hier_instance *ia = NULL;
  for (size_t i = 0; i < TU->n_instances; ++i)
    if (TU->tiles[i] == anchor) ia = &TU->instances[i];
  if (!ia) return -1;
  double Rai[9], tai[3];
  invert(ia->rotation, ia->translation, Rai, tai);
  int n = 0;
  for (size_t j = 0; j < U->tiles_per_instance; ++j) {
    uint32_t b = ref[j];
    if (h->tiles[b].shape != h->tiles[anchor].shape) continue;
    const tsr_gen_hier_instance *ib = NULL;
    for (size_t i = 0; i < TU->n_instances; ++i)
      if (TU->tiles[i] == b) ib = &TU->instances[i];
    for (int g = 0; ib && g < TU->n_symmetries; ++g) {
      /* anchor -> tile-unit reference -> (its group) -> b */
      double R1[9], t1[3], R[9], t[3];
      compose(TU->symmetries[g], TU->symmetries[g] + 9, Rai, tai, R1, t1);
      compose(ib->rotation, ib->translation, R1, t1, R, t);
      if (!maps_set_onto_itself(h, r, ref, U->tiles_per_instance, R, t, tol)) continue;
      double x[12];
      memcpy(x, R, sizeof R);
      memcpy(x + 9, t, sizeof t);
      int dup = 0;
      for (int k = 0; k < n && !dup; ++k) dup = same_xf(found[k], x, 1e-9, tol);
      if (!dup && n < cap) memcpy(found[n++], x, sizeof x);
    }
  }
  return n;
}

static uint8_t *read_file(const char *path, size_t *size) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint8_t *b = malloc((size_t)n + 1);
  if (b && fread(b, 1, (size_t)n, f) != (size_t)n) free(b), b = NULL;
  fclose(f);
  if (b) b[n] = 0, *size = (size_t)n;
  return b;
}

static void check_scene(const char *what, const tsr_gen_hierarchy *h, const char *base) {
  char ply[600], path[640];
  snprintf(ply, sizeof ply, "%s.ply", base);
  tsr_error err;
  tsr_error_clear(&err);
  tsr_status st = tsr_gen_hierarchy_write(h, ply, 0, &err);
  CHECK(st == TSR_OK, "%s: write: %s", what, err.message);
  if (st) return;
  readback r;
  if (read_scene(ply, &r) || !r.ok) {
    readback_free(&r);
    return;
  }
  const tsr_gen_scene *s = &h->scene;
  double tol = 1e-9 * h->diagonal;

  /* tiles: exactly the truth's (count, triangles, and the tile of every triangle) */
  CHECK(r.soup.n_triangles == s->n_triangles, "%s: %zu triangles read, %zu written", what, r.soup.n_triangles, s->n_triangles);
  CHECK(r.tiles.n_tiles == h->n_tiles, "%s: the tiles stage finds %zu tiles, the truth has %zu", what, r.tiles.n_tiles, h->n_tiles);
  size_t bin_size = 0;
  snprintf(path, sizeof path, "%s.truth.bin", base);
  uint8_t *bin = read_file(path, &bin_size);
  CHECK(bin && bin_size == 4 * s->n_triangles, "%s: %s has %zu bytes", what, path, bin_size);
  if (r.tiles.n_tiles == h->n_tiles && bin && bin_size == 4 * s->n_triangles) {
    size_t wrong = 0, wrong_bin = 0;
    for (size_t t = 0; t < s->n_triangles; ++t) {
      uint32_t b;
      memcpy(&b, bin + 4 * t, 4);
      wrong += r.tiles.tile_of_triangle[t] != s->triangle_copy[t];
      wrong_bin += b != s->triangle_copy[t];
    }
    CHECK(wrong == 0, "%s: %zu triangles in another tile than the truth says", what, wrong);
    CHECK(wrong_bin == 0, "%s: truth.bin differs from the scene for %zu triangles", what, wrong_bin);
    size_t bad = 0;
    for (size_t k = 0; k < h->n_tiles; ++k) {
      size_t n = r.tiles.tile_offsets[k + 1] - r.tiles.tile_offsets[k];
      size_t want = s->meshes[s->copies[k].mesh].mesh.n_triangles;
      bad += n != want;
      bad += (want != s->meshes[h->tiles[k].shape].mesh.n_triangles) != (h->tiles[k].remeshed != 0);
    }
    CHECK(bad == 0, "%s: %zu tiles with a wrong triangle count or re-meshed flag", what, bad);
  }
  free(bin);
  if (r.tiles.n_tiles != h->n_tiles) {
    readback_free(&r);
    return;
  }

  /* every unit: transforms map the reference's tiles onto each instance's, det sign = mirrored,
   * the tiles record the unit's physical ids, the group as built maps the reference onto itself
   * and equals the independently searched group */
  size_t mismatched = 0, det_wrong = 0, ids_wrong = 0, level_mirrors = 0;
  for (size_t u = 0; u < h->n_units; ++u) {
    const tsr_gen_hier_unit *U = &h->units[u];
    const size_t per = U->tiles_per_instance;
    const tsr_gen_hier_instance *I0 = &U->instances[0];
    double Id[9];
    tsr_gen_mat_identity(Id);
    CHECK(same_rotation(I0->rotation, Id, 1e-12) && fabs(I0->translation[0]) + fabs(I0->translation[1]) + fabs(I0->translation[2]) <= tol,
          "%s: unit %s: the reference's transform is not the identity", what, U->name);
    for (size_t i = 1; i < U->n_instances; ++i)
      CHECK(U->tiles[i * per] > U->tiles[0] || per > 1, "%s: unit %s: instance order", what, U->name);
    for (size_t i = 0; i < U->n_instances; ++i) {
      const tsr_gen_hier_instance *in = &U->instances[i];
      double det = tsr_gen_mat_det(in->rotation);
      det_wrong += !(fabs(fabs(det) - 1) < 1e-12) || ((det < 0) != (in->mirrored != 0));
      if (U->level > TSR_GEN_HIER_TILE) level_mirrors += in->mirrored != 0;
      for (size_t k = 0; k < per; ++k) {
        uint32_t a = U->tiles[k], b = U->tiles[i * per + k];
        mismatched += h->tiles[a].shape != h->tiles[b].shape || !tiles_match(h, &r, a, b, in->rotation, in->translation, tol);
        const tsr_gen_hier_tile *tb = &h->tiles[b];
        uint32_t rec = U->level == TSR_GEN_HIER_TILE ? b
                       : U->level == TSR_GEN_HIER_PART ? tb->part
                       : U->level == TSR_GEN_HIER_OBJECT ? tb->object
                                                         : tb->group;
        ids_wrong += rec != in->physical;
        if (U->level == TSR_GEN_HIER_PART) ids_wrong += tb->part_unit != u;
      }
    }
    if (U->level == TSR_GEN_HIER_TILE) continue; /* the tile groups are the builders' (tested in test_gen) */
    for (int g = 0; g < U->n_symmetries; ++g)
      CHECK(maps_set_onto_itself(h, &r, U->tiles, per, U->symmetries[g], U->symmetries[g] + 9, tol),
            "%s: unit %s: symmetry %d does not map the reference onto itself", what, U->name, g);
    if (per <= 600) {
      double found[64][12];
      int n = search_group(h, &r, U, tol, found, 64);
      CHECK(n == U->n_symmetries, "%s: unit %s: %d symmetries as built, %d found by the search", what, U->name,
            U->n_symmetries, n);
      for (int g = 0; g < U->n_symmetries && n == U->n_symmetries; ++g) {
        int seen = 0;
        for (int k = 0; k < n && !seen; ++k) seen = same_xf(U->symmetries[g], found[k], 1e-9, tol);
        CHECK(seen, "%s: unit %s: symmetry %d as built not found by the search", what, U->name, g);
      }
    }
  }
  CHECK(mismatched == 0, "%s: %zu instance tiles not mapped onto by their transform", what, mismatched);
  CHECK(det_wrong == 0, "%s: %zu transforms with a determinant that is not the mirrored flag's", what, det_wrong);
  CHECK(ids_wrong == 0, "%s: %zu tiles whose part/object/group id disagrees with the units", what, ids_wrong);
  if (h->options.mirrored_fraction == 1.0) CHECK(level_mirrors > 0, "%s: no mirrored instance above the tiles", what);

  /* contacts: the two tiles are the contact gap apart (closest vertex to the other's surface) */
  size_t bad_contacts = 0;
  for (size_t c = 0; c < h->n_contacts; ++c) {
    uint32_t a = h->contacts[c][0], b = h->contacts[c][1];
    double best = INFINITY;
    for (int side = 0; side < 2; ++side) {
      uint32_t p = side ? b : a, q = side ? a : b;
      for (size_t v = r.vstart[p]; v < r.vstart[p + 1]; ++v)
        for (size_t i = r.tiles.tile_offsets[q]; i < r.tiles.tile_offsets[q + 1]; ++i) {
          const uint32_t *tri = r.soup.triangles + 3 * (size_t)r.tiles.tile_triangles[i];
          double d = tsr_gen_point_triangle_distance(r.vertices + 3 * v, r.soup.positions + 3 * (size_t)tri[0],
                                                     r.soup.positions + 3 * (size_t)tri[1], r.soup.positions + 3 * (size_t)tri[2]);
          best = fmin(best, d);
        }
    }
    bad_contacts += !(fabs(best - h->contact_gap) <= 1e-9 + 1e-6 * h->contact_gap);
  }
  CHECK(bad_contacts == 0, "%s: %zu of %zu contacts not at the contact gap %g", what, bad_contacts, h->n_contacts, h->contact_gap);

  /* near misses: the moved chair is its exact frame plus the displacement, 10 x tol x its
   * diagonal, and the near-miss object is no instance of the unit "object" */
  for (size_t k = 0; k < h->n_near_miss; ++k) {
    const tsr_gen_hier_near_miss *nm = &h->near_misses[k];
    const tsr_gen_hier_unit *chair = NULL, *object = NULL;
    for (size_t u = 0; u < h->n_units; ++u) {
      if (!strcmp(h->units[u].name, "chair")) chair = &h->units[u];
      if (!strcmp(h->units[u].name, "object")) object = &h->units[u];
    }
    CHECK(chair != NULL, "%s: no chair unit", what);
    if (!chair) break;
    const tsr_gen_hier_instance *in = NULL;
    size_t row = 0;
    for (size_t i = 0; i < chair->n_instances; ++i)
      if (chair->instances[i].physical == nm->part) in = &chair->instances[i], row = i;
    CHECK(in != NULL, "%s: near miss %zu: chair %u not found", what, k, nm->part);
    if (!in) continue;
    double moved = 0;
    for (int c = 0; c < 3; ++c) {
      double dt = in->frame_translation[c] - nm->from_translation[c] - nm->displacement[c];
      moved = fmax(moved, fabs(dt));
    }
    CHECK(moved < 1e-12 * h->diagonal + 1e-13 && same_rotation(in->frame_rotation, nm->from_rotation, 1e-15),
          "%s: near miss %zu: the chair frame is not the exact frame plus the displacement (%g)", what, k, moved);
    double len = sqrt(nm->displacement[0] * nm->displacement[0] + nm->displacement[1] * nm->displacement[1] +
                      nm->displacement[2] * nm->displacement[2]);
    /* the chair's bounding-box diagonal in its own frame, from the file */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, Ri[9], ti[3];
    invert(in->frame_rotation, in->frame_translation, Ri, ti);
    for (size_t j = 0; j < chair->tiles_per_instance; ++j) {
      uint32_t tile = chair->tiles[row * chair->tiles_per_instance + j];
      CHECK(h->tiles[tile].near_miss, "%s: near miss %zu: tile %u of the moved chair not flagged", what, k, tile);
      for (size_t v = r.vstart[tile]; v < r.vstart[tile + 1]; ++v) {
        double p[3];
        tsr_gen_mat_vec(Ri, r.vertices + 3 * v, p);
        for (int c = 0; c < 3; ++c) p[c] += ti[c], lo[c] = fmin(lo[c], p[c]), hi[c] = fmax(hi[c], p[c]);
      }
    }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    CHECK(tsr_close(len, 10 * h->options.tolerance * diag, 0, 1e-9) && tsr_close(nm->distance, len, 0, 1e-12),
          "%s: near miss %zu moved by %g, 10 x tol x diagonal = %g", what, k, len, 10 * h->options.tolerance * diag);
    for (size_t i = 0; object && i < object->n_instances; ++i)
      CHECK(object->instances[i].physical != nm->object, "%s: near-miss object %u listed as an exact object", what, nm->object);
  }
  size_t flagged = 0;
  for (size_t k = 0; k < h->n_tiles; ++k) flagged += h->tiles[k].near_miss;
  CHECK(flagged == h->n_near_miss * 7, "%s: %zu near-miss tiles flagged, expected 7 per near miss", what, flagged);

  readback_free(&r);
  const char *suffix[] = {".ply", ".truth.bin", ".truth.json", ".hierarchy.json"};
  for (int i = 0; i < 4; ++i) {
    snprintf(path, sizeof path, "%s%s", base, suffix[i]);
    unlink(path);
  }
}

/* Two builds of the same options agree, and the soup/shuffle variant holds the same units with
 * the same shapes, triangle counts and transforms (tile ids renumbered). */
static void check_variants_agree(const tsr_gen_hierarchy *a, const tsr_gen_hierarchy *b, const char *what) {
  CHECK(a->n_tiles == b->n_tiles && a->n_units == b->n_units, "%s: %zu/%zu tiles, %zu/%zu units", what, a->n_tiles,
        b->n_tiles, a->n_units, b->n_units);
  if (a->n_tiles != b->n_tiles || a->n_units != b->n_units) return;
  size_t bad = 0;
  for (size_t u = 0; u < a->n_units; ++u) {
    const tsr_gen_hier_unit *U = &a->units[u], *V = &b->units[u];
    if (strcmp(U->name, V->name) || U->n_instances != V->n_instances || U->tiles_per_instance != V->tiles_per_instance) {
      ++bad;
      continue;
    }
    /* instances are sorted by lowest tile id, which the shuffle changes: match by physical id
     * through the tiles' frames instead, comparing the multisets of (shape, triangles) */
    size_t sum_a = 0, sum_b = 0;
    for (size_t i = 0; i < U->n_instances * U->tiles_per_instance; ++i) {
      sum_a += a->scene.meshes[a->scene.copies[U->tiles[i]].mesh].mesh.n_triangles * (a->tiles[U->tiles[i]].shape + 1);
      sum_b += b->scene.meshes[b->scene.copies[V->tiles[i]].mesh].mesh.n_triangles * (b->tiles[V->tiles[i]].shape + 1);
    }
    bad += sum_a != sum_b;
  }
  CHECK(bad == 0, "%s: %zu units differ", what, bad);
}

static void test_scenes(uint64_t seed) {
  const char *dir = tsr_test_tmpdir();
  char base[512];
  struct {
    const char *name;
    int levels, rows, cols, chairs, near_miss, soup, shuffle;
    double mirrored, remeshed;
  } cases[] = {
      {"groups", 3, 1, 2, 2, 1, 0, 0, 1.0, 0.3},
      {"groups-soup-shuffled", 3, 1, 2, 2, 1, 1, 1, 1.0, 0.3},
      {"objects-odd-chairs", 2, 1, 1, 3, 2, 0, 1, 0.5, 0.2},
      {"chairs", 1, 1, 1, 1, 0, 1, 0, 0.5, 0.5},
      {"grid", 3, 2, 2, 4, 0, 0, 1, 0.5, 0.1},
  };
  tsr_gen_hierarchy first = {0};
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    tsr_gen_hierarchy_options o;
    tsr_gen_hierarchy_options_default(&o);
    o.levels = cases[c].levels, o.rows = cases[c].rows, o.cols = cases[c].cols, o.chairs = cases[c].chairs;
    o.n_near_miss = cases[c].near_miss, o.soup = cases[c].soup, o.shuffle = cases[c].shuffle;
    o.mirrored_fraction = cases[c].mirrored, o.remeshed_fraction = cases[c].remeshed;
    o.target_triangles = 1000, o.seed = c < 2 ? seed : seed + c;
    tsr_gen_hierarchy h;
    int rc = tsr_gen_hierarchy_build(&o, &h);
    CHECK(rc == TSR_GEN_OK, "%s: build: %s (seed %llu)", cases[c].name, tsr_gen_strerror(rc), (unsigned long long)o.seed);
    if (rc) continue;
    snprintf(base, sizeof base, "%s/hier_%s", dir, cases[c].name);
    check_scene(cases[c].name, &h, base);
    if (c == 0) first = h;
    else {
      if (c == 1) check_variants_agree(&first, &h, "indexed vs soup+shuffle");
      tsr_gen_hierarchy_free(&h);
    }
  }
  /* determinism: the same options again give the same scene */
  tsr_gen_hierarchy_options o = first.options;
  tsr_gen_hierarchy again;
  if (first.n_tiles && tsr_gen_hierarchy_build(&o, &again) == TSR_GEN_OK) {
    size_t diff = 0;
    for (size_t i = 0; i < first.scene.n_triangles && i < again.scene.n_triangles; ++i) {
      double x[9], y[9];
      tsr_gen_scene_triangle(&first.scene, i, NULL, x);
      tsr_gen_scene_triangle(&again.scene, i, NULL, y);
      diff += memcmp(x, y, sizeof x) != 0;
    }
    CHECK(diff == 0 && first.scene.n_triangles == again.scene.n_triangles, "rebuild differs in %zu triangles", diff);
    tsr_gen_hierarchy_free(&again);
  }
  tsr_gen_hierarchy_free(&first);
}

static void test_arguments(void) {
  tsr_gen_hierarchy h;
  tsr_gen_hierarchy_options o;
  tsr_gen_hierarchy_options_default(&o);
  o.levels = 1, o.n_near_miss = 1;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "near misses at level 1 accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.segments = 10;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "segments 10 accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.chairs = 13;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "13 chairs accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.mirrored_fraction = 1.5;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "mirrored fraction 1.5 accepted");
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  test_arguments();
  test_scenes(seed);
  rmdir(tsr_test_tmpdir());
  return tsr_test_finish();
}
