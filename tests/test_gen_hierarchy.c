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

#include <cjson/cJSON.h>

#include "brute_group.h"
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

static int cmp_pair(const void *a, const void *b) {
  const uint32_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return (x[1] > y[1]) - (x[1] < y[1]);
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

/* Does (R, t) map the tile set `from` (n) onto the tile set `tiles` (n), tile by tile with equal shapes? */
static int maps_set_onto(const tsr_gen_hierarchy *h, const readback *r, const uint32_t *from, const uint32_t *tiles,
                         size_t n, const double R[9], const double t[3], double tol) {
  char *used = calloc(n ? n : 1, 1);
  int ok = used != NULL;
  for (size_t i = 0; ok && i < n; ++i) {
    int found = 0;
    for (size_t j = 0; j < n && !found; ++j) {
      if (used[j] || h->tiles[tiles[j]].shape != h->tiles[from[i]].shape) continue;
      /* quick rejection on the tiles' centres (the images of their meshes' centroids) */
      double c[3], d2 = 0;
      tsr_gen_mat_vec(R, h->scene.copies[from[i]].translation, c);
      for (int k = 0; k < 3; ++k) c[k] += t[k] - h->scene.copies[tiles[j]].translation[k], d2 += c[k] * c[k];
      if (d2 > 1e-12 * h->diagonal * h->diagonal) continue;
      if (tiles_match(h, r, from[i], tiles[j], R, t, tol)) found = 1, used[j] = 1;
    }
    ok = found;
  }
  free(used);
  return ok;
}

static int maps_set_onto_itself(const tsr_gen_hierarchy *h, const readback *r, const uint32_t *tiles, size_t n,
                                const double R[9], const double t[3], double tol) {
  return maps_set_onto(h, r, tiles, tiles, n, R, t, tol);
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

/* The written OUT.hierarchy.json holds what the in-memory truth holds (the numbers round-trip
 * exactly: 17 significant digits). */
static void check_json(const char *what, const tsr_gen_hierarchy *h, const char *path) {
  size_t size = 0;
  uint8_t *text = read_file(path, &size);
  cJSON *j = text ? cJSON_Parse((const char *)text) : NULL;
  free(text);
  CHECK(j != NULL, "%s: %s does not parse", what, path);
  if (!j) return;
  const cJSON *tiles = cJSON_GetObjectItem(j, "tiles"), *units = cJSON_GetObjectItem(j, "units");
  const cJSON *pats = cJSON_GetObjectItem(j, "closed_patterns"), *contacts = cJSON_GetObjectItem(j, "contacts");
  const cJSON *nodes = cJSON_GetObjectItem(j, "hierarchy"), *nms = cJSON_GetObjectItem(j, "near_misses");
  CHECK(cJSON_GetArraySize(tiles) == (int)h->n_tiles && cJSON_GetArraySize(units) == (int)h->n_units &&
            cJSON_GetArraySize(pats) == (int)h->n_patterns && cJSON_GetArraySize(contacts) == (int)h->n_contacts &&
            cJSON_GetArraySize(nodes) == (int)h->n_nodes && cJSON_GetArraySize(nms) == (int)h->n_near_miss,
        "%s: %s: array sizes differ from the truth", what, path);
  size_t bad = 0;
  for (size_t k = 0; k < h->n_tiles && cJSON_GetArraySize(tiles) == (int)h->n_tiles; ++k) {
    const cJSON *t = cJSON_GetArrayItem(tiles, (int)k);
    bad += cJSON_GetObjectItem(t, "id")->valuedouble != (double)k;
    bad += cJSON_GetObjectItem(t, "shape")->valuedouble != h->tiles[k].shape;
    bad += cJSON_GetObjectItem(t, "triangles")->valuedouble != (double)h->scene.meshes[h->scene.copies[k].mesh].mesh.n_triangles;
    bad += cJSON_IsTrue(cJSON_GetObjectItem(t, "remeshed")) != (h->tiles[k].remeshed != 0);
    bad += cJSON_IsTrue(cJSON_GetObjectItem(t, "near_miss")) != (h->tiles[k].near_miss != 0);
    const cJSON *g = cJSON_GetObjectItem(t, "group");
    bad += h->tiles[k].group == UINT32_MAX ? !cJSON_IsNull(g) : g->valuedouble != h->tiles[k].group;
  }
  for (size_t u = 0; u < h->n_units && cJSON_GetArraySize(units) == (int)h->n_units; ++u) {
    const tsr_gen_hier_unit *U = &h->units[u];
    const cJSON *ju = cJSON_GetArrayItem(units, (int)u), *inst = cJSON_GetObjectItem(ju, "instances");
    bad += strcmp(cJSON_GetObjectItem(ju, "name")->valuestring, U->name) != 0;
    bad += cJSON_GetArraySize(cJSON_GetObjectItem(ju, "symmetry")) != U->n_symmetries;
    if (cJSON_GetArraySize(inst) != (int)U->n_instances) {
      ++bad;
      continue;
    }
    for (size_t i = 0; i < U->n_instances; ++i) {
      const cJSON *ji = cJSON_GetArrayItem(inst, (int)i), *T = cJSON_GetObjectItem(ji, "transform");
      const cJSON *jt = cJSON_GetObjectItem(ji, "tiles");
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) {
          double v = cJSON_GetArrayItem(cJSON_GetArrayItem(T, r), c)->valuedouble;
          double want = c < 3 ? U->instances[i].rotation[3 * r + c] : U->instances[i].translation[r];
          bad += v != want;
        }
      bad += cJSON_IsTrue(cJSON_GetObjectItem(ji, "mirrored")) != (U->instances[i].mirrored != 0);
      bad += cJSON_GetArraySize(jt) != (int)U->tiles_per_instance;
      for (size_t r = 0; r < U->tiles_per_instance && cJSON_GetArraySize(jt) == (int)U->tiles_per_instance; ++r)
        bad += cJSON_GetArrayItem(jt, (int)r)->valuedouble != U->tiles[i * U->tiles_per_instance + r];
    }
  }
  for (size_t p = 0; p < h->n_patterns && cJSON_GetArraySize(pats) == (int)h->n_patterns; ++p) {
    const cJSON *jp = cJSON_GetArrayItem(pats, (int)p);
    bad += cJSON_GetObjectItem(jp, "frequency")->valuedouble != (double)h->patterns[p].frequency;
    bad += cJSON_GetObjectItem(jp, "tiles")->valuedouble != (double)h->patterns[p].n_tiles;
    bad += cJSON_GetArraySize(cJSON_GetObjectItem(jp, "includes")) != (int)h->patterns[p].n_includes;
  }
  CHECK(bad == 0, "%s: %s: %zu values differ from the in-memory truth", what, path, bad);
  cJSON_Delete(j);
}

/* ---- contacts computed for a neighbour distance ------------------------------------------
 * The test's own distances (not the generator's): between segments as the smallest of the four
 * endpoint-to-segment distances and, when it lies inside both, the common perpendicular; between
 * triangles the smallest of those over edge pairs and of the corner-to-triangle distances. */
static double point_segment(const double p[3], const double a[3], const double b[3]) {
  double ab[3], ap[3], L = 0, t = 0;
  for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ap[k] = p[k] - a[k], L += ab[k] * ab[k], t += ab[k] * ap[k];
  t = L > 0 ? fmin(1, fmax(0, t / L)) : 0;
  double d2 = 0;
  for (int k = 0; k < 3; ++k) d2 += (a[k] + t * ab[k] - p[k]) * (a[k] + t * ab[k] - p[k]);
  return sqrt(d2);
}

static double segments(const double a[3], const double b[3], const double c[3], const double d[3]) {
  double best = fmin(fmin(point_segment(a, c, d), point_segment(b, c, d)), fmin(point_segment(c, a, b), point_segment(d, a, b)));
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], v[k] = d[k] - c[k], w[k] = a[k] - c[k];
  double uu = 0, uv = 0, vv = 0, uw = 0, vw = 0;
  for (int k = 0; k < 3; ++k) uu += u[k] * u[k], uv += u[k] * v[k], vv += v[k] * v[k], uw += u[k] * w[k], vw += v[k] * w[k];
  double det = uu * vv - uv * uv;
  if (det > 1e-14 * uu * vv) {
    double s = (uv * vw - vv * uw) / det, t = (uu * vw - uv * uw) / det;
    if (s > 0 && s < 1 && t > 0 && t < 1) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (w[k] + s * u[k] - t * v[k]) * (w[k] + s * u[k] - t * v[k]);
      best = fmin(best, sqrt(d2));
    }
  }
  return best;
}

static double tile_distance(const readback *r, uint32_t a, uint32_t b, double cutoff) {
  double best = INFINITY;
  const tsr_tiles *T = &r->tiles;
  for (size_t i = T->tile_offsets[a]; i < T->tile_offsets[a + 1]; ++i) {
    const uint32_t *ta = r->soup.triangles + 3 * (size_t)T->tile_triangles[i];
    const double *A[3] = {r->soup.positions + 3 * (size_t)ta[0], r->soup.positions + 3 * (size_t)ta[1], r->soup.positions + 3 * (size_t)ta[2]};
    double alo[3], ahi[3];
    for (int k = 0; k < 3; ++k) alo[k] = fmin(A[0][k], fmin(A[1][k], A[2][k])), ahi[k] = fmax(A[0][k], fmax(A[1][k], A[2][k]));
    for (size_t j = T->tile_offsets[b]; j < T->tile_offsets[b + 1]; ++j) {
      const uint32_t *tb = r->soup.triangles + 3 * (size_t)T->tile_triangles[j];
      const double *B[3] = {r->soup.positions + 3 * (size_t)tb[0], r->soup.positions + 3 * (size_t)tb[1], r->soup.positions + 3 * (size_t)tb[2]};
      double gap2 = 0;
      for (int k = 0; k < 3; ++k) {
        double lo = fmin(B[0][k], fmin(B[1][k], B[2][k])), hi = fmax(B[0][k], fmax(B[1][k], B[2][k]));
        double g = fmax(0, fmax(lo - ahi[k], alo[k] - hi));
        gap2 += g * g;
      }
      double bound = fmin(best, cutoff);
      if (gap2 > bound * bound) continue;
      for (int x = 0; x < 3; ++x) {
        best = fmin(best, tsr_gen_point_triangle_distance(A[x], B[0], B[1], B[2]));
        best = fmin(best, tsr_gen_point_triangle_distance(B[x], A[0], A[1], A[2]));
        for (int y = 0; y < 3; ++y) best = fmin(best, segments(A[x], A[(x + 1) % 3], B[y], B[(y + 1) % 3]));
      }
    }
  }
  return best;
}

/* The truth's contacts for a neighbour distance nd are exactly the tile pairs of the file within
 * nd: every listed pair within max_contact_distance (<= nd), every other pair at least
 * min_separation (> nd) apart (pairs whose boxes are farther than 2 nd apart are that far). */
static void check_geometric_contacts(const char *what, const tsr_gen_hierarchy *h, const readback *r) {
  const double nd = h->neighbour_distance, slack = 4 * h->rounding + 1e-12 * h->diagonal;
  CHECK(h->max_contact_distance <= nd && h->min_separation > nd, "%s: listed pairs up to %g, others from %g, nd %g", what,
        h->max_contact_distance, h->min_separation, nd);
  size_t n = h->n_tiles, bad_listed = 0, bad_unlisted = 0, listed_seen = 0;
  double *lo = malloc(3 * n * sizeof *lo), *hi = malloc(3 * n * sizeof *hi);
  for (size_t t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) lo[3 * t + k] = INFINITY, hi[3 * t + k] = -INFINITY;
    for (size_t v = r->vstart[t]; v < r->vstart[t + 1]; ++v)
      for (int k = 0; k < 3; ++k)
        lo[3 * t + k] = fmin(lo[3 * t + k], r->vertices[3 * v + k]), hi[3 * t + k] = fmax(hi[3 * t + k], r->vertices[3 * v + k]);
  }
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b) {
      double g2 = 0;
      for (int k = 0; k < 3; ++k) {
        double g = fmax(0, fmax(lo[3 * b + k] - hi[3 * a + k], lo[3 * a + k] - hi[3 * b + k]));
        g2 += g * g;
      }
      uint32_t key[2] = {a, b};
      int listed = bsearch(key, h->contacts, h->n_contacts, sizeof *h->contacts, cmp_pair) != NULL;
      if (g2 > 4 * nd * nd) {
        bad_listed += listed;
        continue;
      }
      double d = tile_distance(r, a, b, 2 * nd);
      if (listed) listed_seen++, bad_listed += !(d <= h->max_contact_distance + slack);
      else bad_unlisted += !(d >= fmin(h->min_separation, 2 * nd) - slack && d > nd);
    }
  free(lo), free(hi);
  CHECK(bad_listed == 0 && listed_seen == h->n_contacts, "%s: %zu of %zu listed pairs farther than %g", what, bad_listed,
        h->n_contacts, h->max_contact_distance);
  CHECK(bad_unlisted == 0, "%s: %zu unlisted pairs within the neighbour distance %g (or below min_separation %g)", what,
        bad_unlisted, nd, h->min_separation);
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
  /* positions written with D digits differ from the exact ones by up to `rounding` a coordinate:
   * two rounded copies of a point by up to 2 sqrt(3) of it */
  double tol = 1e-9 * h->diagonal + 4 * h->rounding;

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
    /* say which truth tiles the tiles stage joined (a weld across a contact, typically) */
    uint32_t *first = calloc(r.tiles.n_tiles + 1, sizeof *first);
    int shown = 0;
    for (size_t t = 0; first && t < s->n_triangles && shown < 3; ++t) {
      uint32_t k = r.tiles.tile_of_triangle[t], truth = s->triangle_copy[t];
      if (!first[k]) first[k] = truth + 1;
      else if (first[k] != truth + 1) {
        fprintf(stderr, "%s: truth tiles %u (shape %u) and %u (shape %u) form one tile\n", what, first[k] - 1,
                h->tiles[first[k] - 1].shape, truth, h->tiles[truth].shape);
        first[k] = truth + 1, ++shown;
      }
    }
    free(first);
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
        if (U->level == TSR_GEN_HIER_PART) ids_wrong += tb->part_unit != u || tb->part_instance != i;
        if (U->level == TSR_GEN_HIER_TILE) ids_wrong += tb->shape_instance != i || tb->shape != u;
        if (U->level == TSR_GEN_HIER_OBJECT) ids_wrong += tb->object_unit != u || tb->object_instance != i;
        if (U->level == TSR_GEN_HIER_GROUP) ids_wrong += tb->group_unit != u || tb->group_instance != i;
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

  /* the pattern graph's sub-instances: inside the pattern's reference, disjoint, and the image of
   * the sub-pattern's reference under their transform */
  size_t bad_sub = 0;
  for (size_t p = 0; p < h->n_patterns; ++p) {
    const tsr_gen_hier_pattern *P = &h->patterns[p];
    char *in_ref = calloc(h->n_tiles, 1), *used = calloc(h->n_tiles, 1);
    for (size_t i = 0; i < P->n_tiles; ++i) in_ref[P->tiles[i]] = 1;
    size_t at_xf = 0, at_tiles = 0;
    for (size_t k = 0; k < P->n_includes; ++k) {
      const tsr_gen_hier_pattern *Q = &h->patterns[P->includes[k]];
      for (uint32_t i = 0; i < P->include_counts[k]; ++i, ++at_xf) {
        const uint32_t *sub = P->include_tiles + at_tiles;
        at_tiles += Q->n_tiles;
        for (size_t j = 0; j < Q->n_tiles; ++j) {
          bad_sub += !in_ref[sub[j]];
          bad_sub += used[sub[j]]; /* the sub-instances of one include are disjoint */
          used[sub[j]] = 1;
        }
        bad_sub += !maps_set_onto(h, &r, Q->tiles, sub, Q->n_tiles, P->include_transforms[at_xf],
                                  P->include_transforms[at_xf] + 9, tol);
      }
      memset(used, 0, h->n_tiles);
    }
    free(in_ref), free(used);
  }
  CHECK(bad_sub == 0, "%s: %zu faults in the pattern graph's sub-instances", what, bad_sub);

  /* the construction hierarchy: every node's children partition its reference instance's tiles
   * (the root's: all tiles), and the levels step down one at a time */
  for (size_t k = 0; k < h->n_nodes; ++k) {
    const tsr_gen_hier_node *N = &h->nodes[k];
    uint32_t *count = calloc(h->n_tiles, sizeof *count);
    const tsr_gen_hier_unit *U = N->unit == UINT32_MAX ? NULL : &h->units[N->unit];
    size_t covered = 0;
    int levels_ok = 1;
    for (size_t a = 0; a < N->n_arcs; ++a) {
      const tsr_gen_hier_unit *C = &h->units[N->arcs[a].child];
      if (U) levels_ok &= C->level == U->level - 1;
      for (size_t i = 0; i < N->arcs[a].count; ++i)
        for (size_t j = 0; j < C->tiles_per_instance; ++j) count[C->tiles[N->arcs[a].instances[i] * C->tiles_per_instance + j]]++, covered++;
    }
    size_t want = U ? U->tiles_per_instance : h->n_tiles, bad = 0;
    if (U)
      for (size_t j = 0; j < U->tiles_per_instance; ++j) bad += count[U->tiles[j]] != 1;
    else
      for (size_t j = 0; j < h->n_tiles; ++j) bad += count[j] != 1;
    CHECK(covered == want && bad == 0 && levels_ok, "%s: hierarchy node %s: children cover %zu tiles of %zu, %zu wrong",
          what, U ? U->name : "scene", covered, want, bad);
    free(count);
  }

  if (h->neighbour_distance > 0) check_geometric_contacts(what, h, &r);
  /* contacts: the two tiles are the contact gap apart (closest vertex to the other's surface) */
  size_t bad_contacts = 0;
  for (size_t c = 0; c < h->n_contacts && !(h->neighbour_distance > 0); ++c) {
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
  size_t flagged = 0, per_chair = 0;
  for (size_t k = 0; k < h->n_tiles; ++k) flagged += h->tiles[k].near_miss;
  for (size_t u = 0; u < h->n_units; ++u)
    if (!strcmp(h->units[u].name, "chair")) per_chair = h->units[u].tiles_per_instance;
  CHECK(flagged == h->n_near_miss * per_chair, "%s: %zu near-miss tiles flagged, expected %zu per near miss", what,
        flagged, per_chair);

  readback_free(&r);
  snprintf(path, sizeof path, "%s.hierarchy.json", base);
  check_json(what, h, path);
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

/* ---- brute force of the closed patterns on small scenes ----------------------------------
 * Independent of the generator's rule: G_N from the file (tile pairs closer than delta, the
 * distance taken from every vertex of one tile to the other's triangles), every connected tile set
 * of every component enumerated (Wernicke's ESU: each connected induced subgraph exactly once),
 * sets grouped by congruence with the generator's exact placements and shape groups (a map from
 * one anchor tile to each same-shape tile through each element of the shape's group, kept when it
 * maps every tile onto a tile of the other set with the same shape and an element of its group),
 * the frequency of each class as the exact maximum independent set of its overlap graph, closed =
 * no one-tile extension with the same frequency (a superset with the same frequency contains one:
 * frequencies only drop when tiles are added). */
#define BF_MAX_COMP 32

typedef struct bf_record {
  uint32_t comp, mask;
  int size;
  uint64_t shapes; /* 6 bits per shape: its count in the set */
  double spread;   /* sum of squared distances between the tiles' centres */
  uint32_t cls;
} bf_record;

typedef struct bf_state {
  const tsr_gen_hierarchy *h;
  size_t n_comp;
  uint32_t (*tiles)[BF_MAX_COMP]; /* component -> tile ids */
  int *comp_size;
  uint32_t (*adj)[BF_MAX_COMP];   /* component -> local adjacency masks */
  bf_record *rec;
  size_t n_rec, cap_rec;
  double (*group)[9];             /* all shapes' group elements, concatenated */
  int group_first[16], group_order[16];
  int overflow;
} bf_state;

static void bf_emit(bf_state *st, uint32_t comp, uint32_t mask) {
  if (st->n_rec == st->cap_rec) {
    size_t cap = st->cap_rec ? 2 * st->cap_rec : 4096;
    bf_record *r = realloc(st->rec, cap * sizeof *r);
    if (!r) {
      st->overflow = 1;
      return;
    }
    st->rec = r, st->cap_rec = cap;
  }
  bf_record *r = &st->rec[st->n_rec++];
  memset(r, 0, sizeof *r);
  r->comp = comp, r->mask = mask, r->size = __builtin_popcount(mask);
  for (int i = 0; i < st->comp_size[comp]; ++i) {
    if (!(mask >> i & 1)) continue;
    uint32_t a = st->tiles[comp][i];
    r->shapes += (uint64_t)1 << (6 * st->h->tiles[a].shape);
    for (int j = i + 1; j < st->comp_size[comp]; ++j) {
      if (!(mask >> j & 1)) continue;
      const double *p = st->h->scene.copies[a].translation, *q = st->h->scene.copies[st->tiles[comp][j]].translation;
      r->spread += (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
    }
  }
}

static void bf_extend(bf_state *st, uint32_t comp, uint32_t sub, uint32_t ext, int v) {
  bf_emit(st, comp, sub);
  uint32_t nsub = 0;
  for (int i = 0; i < st->comp_size[comp]; ++i)
    if (sub >> i & 1) nsub |= st->adj[comp][i];
  while (ext) {
    int w = __builtin_ctz(ext);
    ext &= ext - 1;
    uint32_t excl = st->adj[comp][w] & ~sub & ~nsub & ~((2u << v) - 1); /* > v only */
    bf_extend(st, comp, sub | 1u << w, ext | excl, v);
  }
}

static void xf_of_tile(const tsr_gen_hierarchy *h, uint32_t t, double R[9], double v[3]) {
  memcpy(R, h->scene.copies[t].rotation, 9 * sizeof(double));
  memcpy(v, h->scene.copies[t].translation, 3 * sizeof(double));
}

static int bf_in_group(const bf_state *st, uint32_t shape, const double Q[9]) {
  for (int g = 0; g < st->group_order[shape]; ++g)
    if (same_rotation(st->group[st->group_first[shape] + g], Q, 1e-9)) return 1;
  return 0;
}

static int bf_congruent(const bf_state *st, const bf_record *A, const bf_record *B) {
  const tsr_gen_hierarchy *h = st->h;
  uint32_t ta[BF_MAX_COMP], tb[BF_MAX_COMP];
  int na = 0, nb = 0;
  for (int i = 0; i < st->comp_size[A->comp]; ++i)
    if (A->mask >> i & 1) ta[na++] = st->tiles[A->comp][i];
  for (int i = 0; i < st->comp_size[B->comp]; ++i)
    if (B->mask >> i & 1) tb[nb++] = st->tiles[B->comp][i];
  if (na != nb) return 0;
  /* anchor: a tile of A whose shape is rarest in A */
  int anchor = 0, best = 99;
  for (int i = 0; i < na; ++i) {
    int count = (int)(A->shapes >> (6 * h->tiles[ta[i]].shape) & 63);
    if (count < best) best = count, anchor = i;
  }
  uint32_t sa = h->tiles[ta[anchor]].shape;
  double Ra[9], va[3], Rai[9], vai[3];
  xf_of_tile(h, ta[anchor], Ra, va);
  invert(Ra, va, Rai, vai);
  for (int j = 0; j < nb; ++j) {
    if (h->tiles[tb[j]].shape != sa) continue;
    double Rb[9], vb[3];
    xf_of_tile(h, tb[j], Rb, vb);
    for (int g = 0; g < st->group_order[sa]; ++g) {
      const double *G = st->group[st->group_first[sa] + g];
      const double zero[3] = {0, 0, 0};
      double R1[9], t1[3], M[9], m[3];
      compose(G, zero, Rai, vai, R1, t1);
      compose(Rb, vb, R1, t1, M, m);
      uint32_t used = 0;
      int ok = 1;
      for (int x = 0; x < na && ok; ++x) {
        double Rx[9], vx[3], c[3];
        xf_of_tile(h, ta[x], Rx, vx);
        tsr_gen_mat_vec(M, vx, c);
        for (int k = 0; k < 3; ++k) c[k] += m[k];
        int found = 0;
        for (int y = 0; y < nb && !found; ++y) {
          if (used >> y & 1 || h->tiles[tb[y]].shape != h->tiles[ta[x]].shape) continue;
          double Ry[9], vy[3];
          xf_of_tile(h, tb[y], Ry, vy);
          double d2 = (c[0] - vy[0]) * (c[0] - vy[0]) + (c[1] - vy[1]) * (c[1] - vy[1]) + (c[2] - vy[2]) * (c[2] - vy[2]);
          if (d2 > 1e-14) continue;
          /* W_y^-1 M W_x must be an element of the shape's group (its rotation part; the
           * centres already agree) */
          double Ryi[9], vyi[3], P[9], p[3], Q[9], q[3];
          invert(Ry, vy, Ryi, vyi);
          compose(M, m, Rx, vx, P, p);
          compose(Ryi, vyi, P, p, Q, q);
          if (bf_in_group(st, h->tiles[tb[y]].shape, Q)) found = 1, used |= 1u << y;
        }
        ok = found;
      }
      if (ok) return 1;
    }
  }
  return 0;
}

static int cmp_record(const void *a, const void *b) {
  const bf_record *x = a, *y = b;
  if (x->size != y->size) return x->size < y->size ? -1 : 1;
  if (x->shapes != y->shapes) return x->shapes < y->shapes ? -1 : 1;
  if (x->spread != y->spread) return x->spread < y->spread ? -1 : 1;
  if (x->comp != y->comp) return x->comp < y->comp ? -1 : 1;
  return x->mask < y->mask ? -1 : x->mask > y->mask;
}

static int cmp_record_set(const void *a, const void *b) {
  const bf_record *x = *(const bf_record *const *)a, *y = *(const bf_record *const *)b;
  if (x->comp != y->comp) return x->comp < y->comp ? -1 : 1;
  return x->mask < y->mask ? -1 : x->mask > y->mask;
}

static uint32_t uf_find(uint32_t *parent, uint32_t i) {
  while (parent[i] != i) parent[i] = parent[parent[i]], i = parent[i];
  return i;
}

/* exact maximum independent set of a graph of n <= 64 vertices (adjacency bit masks): some
 * maximum set holds the minimum-degree vertex v or one of its neighbours */
static int mis(const uint64_t *adj, uint64_t cand) {
  if (!cand) return 0;
  int v = -1, best_degree = 99;
  for (uint64_t c = cand; c; c &= c - 1) {
    int u = __builtin_ctzll(c), d = __builtin_popcountll(adj[u] & cand);
    if (d < best_degree) best_degree = d, v = u;
  }
  int best = 0;
  uint64_t choices = (adj[v] & cand) | (uint64_t)1 << v;
  for (uint64_t c = choices; c; c &= c - 1) {
    int u = __builtin_ctzll(c);
    int got = 1 + mis(adj, cand & ~adj[u] & ~((uint64_t)1 << u));
    if (got > best) best = got;
  }
  return best;
}

static const bf_record *bf_lookup(bf_record *const *by_set, size_t n, uint32_t comp, uint32_t mask) {
  bf_record key = {0};
  key.comp = comp, key.mask = mask;
  const bf_record *kp = &key;
  bf_record *const *hit = bsearch(&kp, by_set, n, sizeof *by_set, cmp_record_set);
  return hit ? *hit : NULL;
}

static void check_closed_patterns(const char *what, const tsr_gen_hierarchy *h, const char *base) {
  char ply[600];
  snprintf(ply, sizeof ply, "%s.ply", base);
  tsr_error err;
  tsr_error_clear(&err);
  CHECK(tsr_gen_hierarchy_write(h, ply, 0, &err) == TSR_OK, "%s: write: %s", what, err.message);
  readback r;
  if (read_scene(ply, &r) || !r.ok || r.tiles.n_tiles != h->n_tiles) {
    CHECK(0, "%s: cannot read the scene back", what);
    readback_free(&r);
    return;
  }
  const size_t n = h->n_tiles;
  const double delta = 1e-3; /* between the contact gap and the separation of non-touching tiles */
  CHECK(h->contact_gap < delta && h->min_separation > delta, "%s: delta %g not between the gap %g and %g", what, delta,
        h->contact_gap, h->min_separation);
  /* G_N from the file */
  double *lo = malloc(3 * n * sizeof *lo), *hi = malloc(3 * n * sizeof *hi);
  uint32_t *parent = malloc(n * sizeof *parent);
  uint32_t (*edges)[2] = malloc((n * 8 + 8) * sizeof *edges);
  size_t n_edges = 0, cap_edges = n * 8 + 8;
  for (size_t k = 0; k < n; ++k) {
    parent[k] = (uint32_t)k;
    for (int c = 0; c < 3; ++c) lo[3 * k + c] = INFINITY, hi[3 * k + c] = -INFINITY;
    for (size_t v = r.vstart[k]; v < r.vstart[k + 1]; ++v)
      for (int c = 0; c < 3; ++c) lo[3 * k + c] = fmin(lo[3 * k + c], r.vertices[3 * v + c]), hi[3 * k + c] = fmax(hi[3 * k + c], r.vertices[3 * v + c]);
  }
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        double gap = fmax(0.0, fmax(lo[3 * b + c] - hi[3 * a + c], lo[3 * a + c] - hi[3 * b + c]));
        d2 += gap * gap;
      }
      if (d2 > delta * delta) continue;
      double best = INFINITY;
      for (int side = 0; side < 2 && best > delta; ++side) {
        uint32_t p = (uint32_t)(side ? b : a), q = (uint32_t)(side ? a : b);
        for (size_t v = r.vstart[p]; v < r.vstart[p + 1] && best > delta; ++v) best = fmin(best, point_tile_distance(&r, q, r.vertices + 3 * v));
      }
      if (best > delta) continue;
      if (n_edges == cap_edges) {
        cap_edges *= 2;
        edges = realloc(edges, cap_edges * sizeof *edges);
      }
      edges[n_edges][0] = (uint32_t)a, edges[n_edges][1] = (uint32_t)b, n_edges++;
      uint32_t ra = uf_find(parent, (uint32_t)a), rb = uf_find(parent, (uint32_t)b);
      if (ra != rb) parent[ra] = rb;
    }
  /* the edges found are exactly the designed contacts */
  int same_edges = n_edges == h->n_contacts;
  for (size_t e = 0; same_edges && e < n_edges; ++e)
    same_edges = edges[e][0] == h->contacts[e][0] && edges[e][1] == h->contacts[e][1];
  CHECK(same_edges, "%s: G_N from the file has %zu edges, the truth %zu contacts (or other pairs)", what, n_edges, h->n_contacts);

  bf_state st;
  memset(&st, 0, sizeof st);
  st.h = h;
  uint32_t *comp_of_root = malloc(n * sizeof *comp_of_root);
  for (size_t k = 0; k < n; ++k) comp_of_root[k] = UINT32_MAX;
  st.tiles = calloc(n, sizeof *st.tiles);
  st.adj = calloc(n, sizeof *st.adj);
  st.comp_size = calloc(n, sizeof *st.comp_size);
  int *local = malloc(n * sizeof *local);
  uint32_t *comp_of = malloc(n * sizeof *comp_of);
  int too_big = 0;
  for (size_t k = 0; k < n; ++k) {
    uint32_t root = uf_find(parent, (uint32_t)k);
    if (comp_of_root[root] == UINT32_MAX) comp_of_root[root] = (uint32_t)st.n_comp++;
    uint32_t c = comp_of_root[root];
    comp_of[k] = c;
    if (st.comp_size[c] == BF_MAX_COMP) {
      too_big = 1;
      continue;
    }
    local[k] = st.comp_size[c];
    st.tiles[c][st.comp_size[c]++] = (uint32_t)k;
  }
  CHECK(!too_big, "%s: a component has more than %d tiles", what, BF_MAX_COMP);
  for (size_t e = 0; !too_big && e < n_edges; ++e) {
    uint32_t a = edges[e][0], b = edges[e][1], c = comp_of[a];
    st.adj[c][local[a]] |= 1u << local[b];
    st.adj[c][local[b]] |= 1u << local[a];
  }
  /* group elements of the shapes (in their base frames) */
  int total = 0;
  for (size_t k = 0; k < h->scene.n_shapes; ++k) total += h->scene.shapes[k].info.symmetry.order;
  st.group = malloc((size_t)total * sizeof *st.group);
  total = 0;
  for (size_t k = 0; k < h->scene.n_shapes; ++k) {
    st.group_first[k] = total;
    st.group_order[k] = tsr_gen_group_elements(&h->scene.shapes[k].info.symmetry, st.group + total,
                                               h->scene.shapes[k].info.symmetry.order);
    total += st.group_order[k] > 0 ? st.group_order[k] : 0;
  }
  for (size_t c = 0; !too_big && c < st.n_comp; ++c)
    for (int v = 0; v < st.comp_size[c]; ++v) bf_extend(&st, (uint32_t)c, 1u << v, st.adj[c][v] & ~((2u << v) - 1), v);
  CHECK(!st.overflow, "%s: out of memory in the enumeration", what);
  size_t m = st.n_rec;
  qsort(st.rec, m, sizeof *st.rec, cmp_record);
  uint32_t *cls_parent = malloc((m ? m : 1) * sizeof *cls_parent);
  for (size_t i = 0; i < m; ++i) {
    cls_parent[i] = (uint32_t)i;
    const bf_record *A = &st.rec[i];
    uint32_t tried[64];
    int n_tried = 0;
    for (size_t j = i; j-- > 0;) {
      const bf_record *B = &st.rec[j];
      if (B->size != A->size || B->shapes != A->shapes || A->spread - B->spread > 1e-9 * (1 + A->spread)) break;
      uint32_t root = uf_find(cls_parent, (uint32_t)j);
      int seen = 0;
      for (int k = 0; k < n_tried && !seen; ++k) seen = tried[k] == root;
      if (seen) continue;
      if (n_tried < 64) tried[n_tried++] = root;
      if (bf_congruent(&st, A, &st.rec[root])) {
        cls_parent[i] = root;
        break;
      }
    }
  }
  /* classes, their instances and frequencies */
  uint32_t *cls_id = malloc((m ? m : 1) * sizeof *cls_id);
  size_t n_cls = 0;
  for (size_t i = 0; i < m; ++i) cls_id[i] = UINT32_MAX;
  for (size_t i = 0; i < m; ++i) {
    uint32_t root = uf_find(cls_parent, (uint32_t)i);
    if (cls_id[root] == UINT32_MAX) cls_id[root] = (uint32_t)n_cls++;
    st.rec[i].cls = cls_id[root];
  }
  size_t *cls_start = calloc(n_cls + 1, sizeof *cls_start), *freq = calloc(n_cls ? n_cls : 1, sizeof *freq);
  uint32_t *members = malloc((m ? m : 1) * sizeof *members);
  for (size_t i = 0; i < m; ++i) cls_start[st.rec[i].cls + 1]++;
  for (size_t c = 0; c < n_cls; ++c) cls_start[c + 1] += cls_start[c];
  size_t *fill = calloc(n_cls ? n_cls : 1, sizeof *fill);
  for (size_t i = 0; i < m; ++i) members[cls_start[st.rec[i].cls] + fill[st.rec[i].cls]++] = (uint32_t)i;
  int mis_overflow = 0;
  uint32_t *by_comp = malloc((m ? m : 1) * sizeof *by_comp);
  for (size_t c = 0; c < n_cls; ++c) {
    /* instances in different components are disjoint: sum the components' maximum sets */
    size_t k0 = cls_start[c], k1 = cls_start[c + 1], f = 0;
    for (size_t i = k0; i < k1; ++i) by_comp[i] = members[i];
    for (size_t i = k0 + 1; i < k1; ++i) /* insertion sort by component */
      for (size_t j = i; j > k0 && st.rec[by_comp[j - 1]].comp > st.rec[by_comp[j]].comp; --j) {
        uint32_t x = by_comp[j];
        by_comp[j] = by_comp[j - 1], by_comp[j - 1] = x;
      }
    for (size_t a = k0; a < k1;) {
      size_t b = a;
      while (b < k1 && st.rec[by_comp[b]].comp == st.rec[by_comp[a]].comp) ++b;
      int k = (int)(b - a);
      if (k > 64) {
        mis_overflow = 1;
        k = 64;
      }
      uint64_t adj[64] = {0};
      for (int x = 0; x < k; ++x)
        for (int y = 0; y < k; ++y)
          if (x != y && (st.rec[by_comp[a + (size_t)x]].mask & st.rec[by_comp[a + (size_t)y]].mask)) adj[x] |= (uint64_t)1 << y;
      f += (size_t)mis(adj, k == 64 ? ~(uint64_t)0 : (((uint64_t)1 << k) - 1));
      a = b;
    }
    freq[c] = f;
  }
  free(by_comp);
  CHECK(!mis_overflow, "%s: more than 64 instances of a class in one component", what);
  /* closed: no one-tile extension with the same frequency */
  bf_record **by_set = malloc((m ? m : 1) * sizeof *by_set);
  for (size_t i = 0; i < m; ++i) by_set[i] = &st.rec[i];
  qsort(by_set, m, sizeof *by_set, cmp_record_set);
  char *closed = calloc(n_cls ? n_cls : 1, 1);
  size_t n_closed = 0;
  for (size_t c = 0; c < n_cls; ++c) {
    if (freq[c] < 2) continue;
    int is_closed = 1;
    for (size_t a = cls_start[c]; a < cls_start[c + 1] && is_closed; ++a) {
      const bf_record *A = &st.rec[members[a]];
      uint32_t around = 0;
      for (int i = 0; i < st.comp_size[A->comp]; ++i)
        if (A->mask >> i & 1) around |= st.adj[A->comp][i];
      around &= ~A->mask;
      for (uint32_t e = around; e && is_closed; e &= e - 1) {
        const bf_record *B = bf_lookup(by_set, m, A->comp, A->mask | 1u << __builtin_ctz(e));
        if (B && freq[B->cls] == freq[c]) is_closed = 0;
      }
    }
    closed[c] = (char)is_closed;
    n_closed += (size_t)is_closed;
  }
  if (getenv("TSR_TEST_VERBOSE"))
    printf("%s: %zu tiles, %zu components, %zu connected sets, %zu classes, %zu closed\n", what, n, st.n_comp, m, n_cls,
           n_closed);
  /* the generator's patterns are exactly the closed classes, with the same frequencies and
   * instance counts */
  CHECK(n_closed == h->n_patterns, "%s: brute force finds %zu closed patterns, the truth lists %zu", what, n_closed,
        h->n_patterns);
  char *claimed = calloc(n_cls ? n_cls : 1, 1);
  uint32_t *pattern_cls = calloc(h->n_patterns + 1, sizeof *pattern_cls);
  const bf_record **pattern_rec = calloc(h->n_patterns + 1, sizeof *pattern_rec);
  for (size_t p = 0; p < h->n_patterns; ++p) {
    const tsr_gen_hier_pattern *P = &h->patterns[p];
    uint32_t comp = comp_of[P->tiles[0]], mask = 0;
    int ok = 1;
    for (size_t i = 0; i < P->n_tiles; ++i) {
      ok &= comp_of[P->tiles[i]] == comp;
      mask |= 1u << local[P->tiles[i]];
    }
    const bf_record *R = ok ? bf_lookup(by_set, m, comp, mask) : NULL;
    CHECK(R != NULL, "%s: pattern %s: its reference tiles are not a connected set of one component", what, P->name);
    if (!R) continue;
    CHECK(closed[R->cls], "%s: pattern %s (%zu tiles, frequency %zu) is not closed by the brute force (frequency %zu)",
          what, P->name, P->n_tiles, P->frequency, freq[R->cls]);
    CHECK(freq[R->cls] == P->frequency, "%s: pattern %s: frequency %zu, brute force %zu", what, P->name, P->frequency,
          freq[R->cls]);
    size_t inst = cls_start[R->cls + 1] - cls_start[R->cls];
    CHECK(inst == P->n_instances, "%s: pattern %s: %zu instances, brute force %zu", what, P->name, P->n_instances, inst);
    CHECK(!claimed[R->cls], "%s: pattern %s listed twice", what, P->name);
    claimed[R->cls] = 1;
    pattern_cls[p] = R->cls;
    pattern_rec[p] = R;
  }
  /* the pattern graph: closed classes with an instance inside the pattern's reference instance,
   * reduced to the direct ones, with the number of disjoint such instances */
  size_t np = h->n_patterns;
  uint32_t *inc_count = calloc(np * np + 1, sizeof *inc_count); /* [p][q]: disjoint instances of q in p */
  for (size_t p = 0; p < np; ++p) {
    const bf_record *R = pattern_rec[p];
    if (!R) continue;
    for (size_t q = 0; q < np; ++q) {
      if (q == p || !pattern_rec[q]) continue;
      uint32_t ids[64];
      int k = 0;
      for (size_t i = cls_start[pattern_cls[q]]; i < cls_start[pattern_cls[q] + 1]; ++i) {
        const bf_record *Q = &st.rec[members[i]];
        if (Q->comp == R->comp && (Q->mask & ~R->mask) == 0 && Q->mask != R->mask && k < 64) ids[k++] = members[i];
      }
      uint64_t adj[64] = {0};
      for (int x = 0; x < k; ++x)
        for (int y = 0; y < k; ++y)
          if (x != y && (st.rec[ids[x]].mask & st.rec[ids[y]].mask)) adj[x] |= (uint64_t)1 << y;
      inc_count[p * np + q] = (uint32_t)mis(adj, k == 64 ? ~(uint64_t)0 : (((uint64_t)1 << k) - 1));
    }
  }
  size_t graph_wrong = 0;
  for (size_t p = 0; p < np; ++p)
    for (size_t q = 0; q < np; ++q) {
      uint32_t c = inc_count[p * np + q];
      int direct = c > 0;
      for (size_t via = 0; via < np && direct; ++via)
        if (via != p && via != q && inc_count[p * np + via] && inc_count[via * np + q]) direct = 0;
      uint32_t listed = 0;
      for (size_t k = 0; k < h->patterns[p].n_includes; ++k)
        if (h->patterns[p].includes[k] == q) listed = h->patterns[p].include_counts[k];
      if (listed != (direct ? c : 0)) {
        ++graph_wrong;
        if (getenv("TSR_TEST_VERBOSE"))
          printf("%s: %s includes %s: listed %u, brute force %u (%s)\n", what, h->patterns[p].name,
                 h->patterns[q].name, listed, c, direct ? "direct" : "indirect");
      }
    }
  CHECK(graph_wrong == 0, "%s: %zu pattern-graph arcs differ from the brute force", what, graph_wrong);
  free(inc_count);
  free(pattern_cls);
  free(pattern_rec);
  free(claimed);
  free(closed);
  free(by_set);
  free(fill);
  free(members);
  free(cls_start);
  free(freq);
  free(cls_id);
  free(cls_parent);
  free(st.group);
  free(st.rec);
  free(comp_of);
  free(local);
  free(st.comp_size);
  free(st.adj);
  free(st.tiles);
  free(comp_of_root);
  free(edges);
  free(parent);
  free(lo), free(hi);
  readback_free(&r);
  const char *suffix[] = {".ply", ".truth.bin", ".truth.json", ".hierarchy.json"};
  for (int i = 0; i < 4; ++i) {
    char path[640];
    snprintf(path, sizeof path, "%s%s", base, suffix[i]);
    unlink(path);
  }
}

static void test_closed_patterns(uint64_t seed) {
  struct {
    const char *name;
    int levels, chairs, near_miss;
  } cases[] = {
      {"bf-two-chairs", 2, 2, 2},         /* near misses at both slots: C2 object */
      {"bf-same-near-miss", 2, 2, 3},     /* two congruent near-miss objects */
      {"bf-one-chair", 2, 1, 1},          /* C1 object: the table and the chair */
      {"bf-groups", 3, 2, 1},             /* 1 x 1 groups, mirrored */
      {"bf-chairs", 1, 1, 0},
  };
  char base[512];
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    tsr_gen_hierarchy_options o;
    tsr_gen_hierarchy_options_default(&o);
    o.levels = cases[c].levels, o.chairs = cases[c].chairs, o.n_near_miss = cases[c].near_miss;
    o.rows = o.cols = 1;
    o.target_triangles = 1000, o.mirrored_fraction = 0.5, o.remeshed_fraction = 0.2, o.shuffle = 1;
    o.seed = seed + 100 + c;
    tsr_gen_hierarchy h;
    int rc = tsr_gen_hierarchy_build(&o, &h);
    CHECK(rc == TSR_GEN_OK, "%s: build: %s", cases[c].name, tsr_gen_strerror(rc));
    if (rc) continue;
    snprintf(base, sizeof base, "%s/%s", tsr_test_tmpdir(), cases[c].name);
    check_closed_patterns(cases[c].name, &h, base);
    tsr_gen_hierarchy_free(&h);
  }
}

/* ---- CAD-style shapes: groups by an independent brute force ------------------------------- */
/* Every undirected edge in exactly two triangles, once in each direction (closed, oriented). */
static int closed_oriented(const tsr_gen_mesh *m) {
  size_t n = 3 * m->n_triangles;
  uint64_t *e = malloc((n ? n : 1) * sizeof *e);
  if (!e) return 0;
  for (size_t t = 0; t < m->n_triangles; ++t)
    for (int k = 0; k < 3; ++k) e[3 * t + k] = (uint64_t)m->triangles[3 * t + k] << 32 | m->triangles[3 * t + (k + 1) % 3];
  int ok = 1;
  for (size_t i = 0; i < n && ok; ++i) { /* each directed edge once, its reverse once */
    uint64_t rev = (e[i] & 0xffffffffu) << 32 | e[i] >> 32;
    size_t same = 0, back = 0;
    for (size_t j = 0; j < n; ++j) same += e[j] == e[i], back += e[j] == rev;
    ok = same == 1 && back == 1;
  }
  free(e);
  return ok && tsr_gen_mesh_volume(m) > 0;
}

/* The mesh group (vertices and triangles) and the surface group (vertices alone) found by
 * tests/brute_group.c must be the builder's, by name and order. */
static void check_shape_groups(const char *what, const tsr_gen_mesh *m, const tsr_gen_symmetry *mesh_group,
                               const tsr_gen_symmetry *surface_group, brute_group *mesh_found) {
  double tol = 1e-9 * tsr_gen_mesh_diagonal(m);
  brute_group g, v;
  int rg = brute_group_find(m->positions, m->n_vertices, m->triangles, m->n_triangles, tol, &g);
  int rv = brute_group_find(m->positions, m->n_vertices, NULL, 0, tol, &v);
  CHECK(rg == 0 && rv == 0, "%s: brute force failed", what);
  if (rg || rv) return;
  CHECK(g.closed && g.order == mesh_group->order && !strcmp(g.name, mesh_group->name),
        "%s: mesh group %s (%d) by brute force, %s (%d) declared", what, g.name, g.order, mesh_group->name, mesh_group->order);
  CHECK(v.closed && v.order == surface_group->order && !strcmp(v.name, surface_group->name),
        "%s: surface group %s (%d) by brute force, %s (%d) declared", what, v.name, v.order, surface_group->name,
        surface_group->order);
  if (mesh_found) *mesh_found = g;
  else brute_group_free(&g);
  brute_group_free(&v);
}

static void test_cad_shapes(uint64_t seed) {
  tsr_rng rng;
  tsr_rng_seed(&rng, seed ^ 0xCAD5);
  char what[96];
  for (int round = 0; round < 3; ++round) {
    int n = round == 0 ? 40 : round == 1 ? 12 : 12 + (int)(tsr_rng_uniform(&rng) * 89); /* 12..100 */
    double r_out = tsr_rng_range(&rng, 0.02, 2), r_in = r_out * tsr_rng_range(&rng, 0.3, 0.9), h = tsr_rng_range(&rng, 0.1, 5);
    for (int chiral = 0; chiral < 2; ++chiral) {
      tsr_gen_mesh m;
      tsr_gen_symmetry mg, sg;
      snprintf(what, sizeof what, "tube N=%d %s (seed %llu)", n, chiral ? "chiral" : "symmetric", (unsigned long long)seed);
      int rc = tsr_gen_walled_tube(n, r_out, r_in, h, chiral ? TSR_GEN_TRI_CHIRAL : TSR_GEN_TRI_SYMMETRIC, &m, &mg, &sg);
      CHECK(rc == TSR_GEN_OK, "%s: %s", what, tsr_gen_strerror(rc));
      if (rc) continue;
      CHECK(m.n_triangles == (size_t)(chiral ? 8 : 16) * n && m.n_vertices == (size_t)(chiral ? 4 : 8) * n,
            "%s: %zu triangles, %zu vertices", what, m.n_triangles, m.n_vertices);
      CHECK(closed_oriented(&m), "%s: not closed and outward", what);
      brute_group g = {0};
      check_shape_groups(what, &m, &mg, &sg, &g);
      if (chiral && g.elements) {
        /* the furniture leg: all 2N rotations of D_Nh, none of its 2N improper elements */
        CHECK(g.n_proper == 2 * n && g.order == 2 * n && g.n_mirrors == 0 && !g.inversion && g.n_rotoreflections == 0,
              "%s: %d rotations, %d elements, %d mirrors", what, g.n_proper, g.order, g.n_mirrors);
        double el[400][9];
        int got = tsr_gen_group_elements(&sg, el, 400), improper = 0, kept = 0;
        for (int e = 0; e < got; ++e) {
          int k = tsr_gen_mesh_has_symmetry(&m, el[e], 1e-9 * tsr_gen_mesh_diagonal(&m));
          improper += tsr_gen_mat_det(el[e]) < 0;
          kept += k == 1;
          CHECK(k == (tsr_gen_mat_det(el[e]) > 0), "%s: surface element %d kept %d", what, e, k);
        }
        CHECK(got == 4 * n && improper == 2 * n && kept == 2 * n, "%s: %d elements, %d improper, %d kept", what, got, improper, kept);
      }
      brute_group_free(&g);
      tsr_gen_mesh_free(&m);
    }
    for (int variant = 0; variant < 4; ++variant) {
      int chiral = variant & 1, strip = variant >> 1;
      tsr_gen_mesh m;
      tsr_gen_symmetry mg, sg;
      snprintf(what, sizeof what, "prism N=%d %s %s caps (seed %llu)", n, chiral ? "chiral" : "symmetric",
               strip ? "strip" : "fan", (unsigned long long)seed);
      int rc = tsr_gen_sided_prism(n, r_out, h, chiral ? TSR_GEN_TRI_CHIRAL : TSR_GEN_TRI_SYMMETRIC, strip, &m, &mg, &sg);
      CHECK(rc == TSR_GEN_OK, "%s: %s", what, tsr_gen_strerror(rc));
      if (rc) continue;
      size_t want = (size_t)(chiral ? 2 : 4) * n + (strip ? 2 * (size_t)(n - 2) : 2 * (size_t)n);
      CHECK(m.n_triangles == want, "%s: %zu triangles, expected %zu", what, m.n_triangles, want);
      CHECK(closed_oriented(&m), "%s: not closed and outward", what);
      check_shape_groups(what, &m, &mg, &sg, NULL);
      tsr_gen_mesh_free(&m);
    }
    for (int square = 0; square < 2; ++square) {
      int K = round == 0 ? 3 : 1 + (int)(tsr_rng_uniform(&rng) * 16);
      double ax = tsr_rng_range(&rng, 0.05, 3), ay = square ? ax : ax * tsr_rng_range(&rng, 1.1, 2), az = ax * tsr_rng_range(&rng, 0.1, 0.9);
      tsr_gen_mesh m;
      tsr_gen_symmetry mg, sg;
      snprintf(what, sizeof what, "grid box %gx%gx%g K=%d (seed %llu)", ax, ay, az, K, (unsigned long long)seed);
      int rc = tsr_gen_grid_box(ax, ay, az, K, &m, &mg, &sg);
      CHECK(rc == TSR_GEN_OK, "%s: %s", what, tsr_gen_strerror(rc));
      if (rc) continue;
      CHECK(m.n_triangles == 12 * (size_t)K * K && m.n_vertices == 6 * (size_t)K * K + 2, "%s: %zu triangles, %zu vertices",
            what, m.n_triangles, m.n_vertices);
      CHECK(closed_oriented(&m), "%s: not closed and outward", what);
      CHECK(!strcmp(mg.name, square ? "D2d" : "D2") && !strcmp(sg.name, square ? "D4h" : "D2h"), "%s: groups %s / %s", what,
            mg.name, sg.name);
      check_shape_groups(what, &m, &mg, &sg, NULL);
      tsr_gen_mesh_free(&m);
    }
  }
  tsr_gen_mesh m;
  CHECK(tsr_gen_walled_tube(12, 1, 1, 1, TSR_GEN_TRI_CHIRAL, &m, NULL, NULL) == TSR_GEN_EARG && m.positions == NULL,
        "a tube without a wall accepted");
  CHECK(tsr_gen_grid_box(1, 2, 1, 3, &m, NULL, NULL) == TSR_GEN_EARG, "a box with ax == az accepted");
  CHECK(tsr_gen_grid_box(1, 2, 3, 0, &m, NULL, NULL) == TSR_GEN_EARG, "a box with 0 divisions accepted");
  CHECK(tsr_gen_sided_prism(12, 1, 1, 7, 0, &m, NULL, NULL) == TSR_GEN_EARG, "an unknown triangulation accepted");
}

/* ---- the furniture scene ------------------------------------------------------------------ */
static const tsr_gen_hier_unit *find_unit(const tsr_gen_hierarchy *h, const char *name) {
  for (size_t u = 0; u < h->n_units; ++u)
    if (!strcmp(h->units[u].name, name)) return &h->units[u];
  return NULL;
}

/* The preset's counts and construction: 88464 triangles, 348 tiles, 4 shapes with the stated
 * groups (brute force on the scene's base meshes), rows x3 (the last mirrored) -> objects x12
 * -> chairs x48, and 353856 triangles for 6 rows of 8. */
static void test_furniture_preset(uint64_t seed) {
  tsr_gen_hierarchy_options o;
  tsr_gen_hierarchy_options_furniture(&o);
  o.seed = seed;
  tsr_gen_hierarchy h;
  int rc = tsr_gen_hierarchy_build(&o, &h);
  CHECK(rc == TSR_GEN_OK, "furniture: %s", tsr_gen_strerror(rc));
  if (rc) return;
  CHECK(h.scene.n_triangles == 88464 && h.n_tiles == 348 && h.scene.n_shapes == 4 && h.n_top == 3 && h.n_groups == 3 &&
            h.n_objects == 12 && h.n_parts == 60,
        "furniture: %zu triangles, %zu tiles, %zu shapes, %zu groups, %zu objects", h.scene.n_triangles, h.n_tiles,
        h.scene.n_shapes, h.n_groups, h.n_objects);
  const char *names[4] = {"seat", "back", "leg", "table_top"}, *mesh[4] = {"D2d", "D2", "D40", "D2d"},
             *surface[4] = {"D4h", "D2h", "D40h", "D4h"};
  const size_t triangles[4] = {108, 108, 320, 108};
  for (size_t k = 0; k < 4 && h.scene.n_shapes == 4; ++k) {
    const tsr_gen_mesh *m = &h.scene.meshes[k].mesh;
    CHECK(!strcmp(h.scene.shapes[k].info.name, names[k]) && m->n_triangles == triangles[k] &&
              !strcmp(h.mesh_groups[k].name, mesh[k]) && !strcmp(h.scene.shapes[k].info.symmetry.name, surface[k]),
          "furniture: shape %zu is %s, %zu triangles, %s / %s", k, h.scene.shapes[k].info.name, m->n_triangles,
          h.mesh_groups[k].name, h.scene.shapes[k].info.symmetry.name);
    char what[64];
    snprintf(what, sizeof what, "furniture shape %s", names[k]);
    check_shape_groups(what, m, &h.mesh_groups[k], &h.scene.shapes[k].info.symmetry, NULL);
  }
  const tsr_gen_hier_unit *rows = find_unit(&h, "group"), *objects = find_unit(&h, "object"), *chairs = find_unit(&h, "chair");
  const tsr_gen_hier_unit *leg = find_unit(&h, "leg"), *tables = find_unit(&h, "table");
  CHECK(rows && objects && chairs && leg && tables && h.n_units == 8, "furniture: units missing (%zu)", h.n_units);
  if (rows && objects && chairs && leg && tables) {
    CHECK(rows->n_instances == 3 && !rows->instances[0].mirrored && !rows->instances[1].mirrored && rows->instances[2].mirrored &&
              objects->n_instances == 12 && chairs->n_instances == 48 && tables->n_instances == 12 && leg->n_instances == 240,
          "furniture: %zu rows (mirrored: %d %d %d), %zu objects, %zu chairs, %zu legs", rows->n_instances,
          rows->instances[0].mirrored, rows->n_instances > 1 && rows->instances[1].mirrored,
          rows->n_instances > 2 && rows->instances[2].mirrored, objects->n_instances, chairs->n_instances, leg->n_instances);
    /* the object is chiral: its group as built is C4 (the four quarter turns), the row's C2 */
    CHECK(objects->n_symmetries == 4 && rows->n_symmetries == 2 && chairs->n_symmetries == 2 && tables->n_symmetries == 8,
          "furniture: groups of %d, %d, %d, %d elements", objects->n_symmetries, rows->n_symmetries, chairs->n_symmetries,
          tables->n_symmetries);
    for (int g = 0; g < objects->n_symmetries; ++g)
      CHECK(tsr_gen_mat_det(objects->symmetries[g]) > 0, "furniture: an improper symmetry of the object");
  }
  /* the construction hierarchy: scene -> 3 rows -> 4 objects each -> a table and 4 chairs */
  size_t bad = 0;
  for (size_t k = 0; k < h.n_nodes; ++k) {
    const tsr_gen_hier_node *N = &h.nodes[k];
    const char *name = N->unit == UINT32_MAX ? "scene" : h.units[N->unit].name;
    size_t total = 0;
    for (size_t a = 0; a < N->n_arcs; ++a) total += N->arcs[a].count;
    if (!strcmp(name, "scene")) bad += N->n_arcs != 1 || total != 3;
    if (!strcmp(name, "group")) bad += N->n_arcs != 1 || total != 4;
    if (!strcmp(name, "object")) bad += N->n_arcs != 2 || total != 5;
    if (!strcmp(name, "chair")) bad += total != 6;
  }
  CHECK(bad == 0, "furniture: %zu hierarchy nodes with the wrong children", bad);
  CHECK(!h.patterns_given && h.n_patterns == 0 && h.neighbour_distance == 0.1 && h.rounding > 0 && h.scene.digits == 6 &&
            h.scene.soup,
        "furniture: patterns %d, nd %g, rounding %g, digits %d", h.patterns_given, h.neighbour_distance, h.rounding,
        h.scene.digits);
  tsr_gen_hierarchy_free(&h);
  o.n_top = 6, o.cols = 8;
  if (tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_OK) {
    CHECK(h.scene.n_triangles == 353856 && h.n_tiles == 1392 && h.n_objects == 48, "furniture 6 x 8: %zu triangles, %zu tiles",
          h.scene.n_triangles, h.n_tiles);
    tsr_gen_hierarchy_free(&h);
  } else
    CHECK(0, "furniture 6 x 8 failed");
}

/* Reduced furniture scenes through the whole truth check (tiles read back from the rounded soup,
 * transforms, groups by search, the hierarchy, contacts for the neighbour distance by brute
 * force), and a variant with the other parts: prism legs, strip caps, symmetric sides, a knob,
 * a square group (C4), a near miss, re-meshed tiles, exact digits, indexed and shuffled. */
static void test_furniture_scenes(uint64_t seed) {
  tsr_rng rng;
  tsr_rng_seed(&rng, seed ^ 0xF00D);
  char base[512];
  for (int c = 0; c < 3; ++c) {
    tsr_gen_hierarchy_options o;
    tsr_gen_hierarchy_options_furniture(&o);
    o.seed = seed + 500 + (uint64_t)c;
    o.leg_sides = 12, o.n_top = 2, o.cols = 2;
    const char *name = "furniture-reduced";
    if (c == 1) {
      name = "furniture-variant";
      o.leg_sides = 4 * (3 + (int)(tsr_rng_uniform(&rng) * 4)); /* 12..24 */
      o.leg_shape = TSR_GEN_LEG_PRISM, o.leg_strip_caps = 1, o.leg_triangulation = TSR_GEN_TRI_SYMMETRIC;
      o.box_divisions = 1 + (int)(tsr_rng_uniform(&rng) * 4), o.no_knob = 0;
      o.rows = 2, o.cols = 2, o.n_top = 2, o.mirrored_last = 0, o.mirrored_fraction = 1.0;
      o.n_near_miss = 1, o.remeshed_fraction = 0.2, o.digits = 0, o.soup = 0, o.shuffle = 1;
      o.part_gap = 0, o.object_gap = tsr_rng_range(&rng, 0.02, 0.09);
    } else if (c == 2) {
      /* a small neighbour distance: G_N's components are the chairs and tables, the seat-back gap
       * and the seat clearance lie beyond it */
      name = "furniture-small-distance";
      o.neighbour_distance = 5e-4, o.part_gap = 0.001, o.leg_triangulation = TSR_GEN_TRI_SYMMETRIC;
      o.levels = 2, o.cols = 1, o.n_top = 3, o.mirrored_last = 2;
    }
    tsr_gen_hierarchy h;
    int rc = tsr_gen_hierarchy_build(&o, &h);
    CHECK(rc == TSR_GEN_OK, "%s: build: %s (seed %llu)", name, tsr_gen_strerror(rc), (unsigned long long)o.seed);
    if (rc) continue;
    if (c == 2) /* 3 objects: the touching pairs only (a table's 4 legs, a chair's 4 legs; the back is 1e-3 away) */
      CHECK(h.n_contacts == 3 * (4 + 4 * 4), "%s: %zu contacts at nd 5e-4, expected %d", name, h.n_contacts, 3 * 20);
    snprintf(base, sizeof base, "%s/%s", tsr_test_tmpdir(), name);
    check_scene(name, &h, base);
    tsr_gen_hierarchy_free(&h);
  }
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
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG && h.tiles == NULL, "mirrored fraction 1.5 accepted");
  tsr_gen_hierarchy_options_furniture(&o);
  o.chairs = 3;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "pinwheel with 3 chairs accepted");
  tsr_gen_hierarchy_options_furniture(&o);
  o.leg_sides = 14;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "14-sided legs accepted (not a multiple of 4)");
  tsr_gen_hierarchy_options_furniture(&o);
  o.row_gap = 0.1;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "rows as close as the neighbour distance accepted");
  tsr_gen_hierarchy_options_furniture(&o);
  o.mirrored_last = 3;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "all top-level instances mirrored accepted");
  tsr_gen_hierarchy_options_furniture(&o);
  o.neighbour_distance = 0;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "pinwheel without a neighbour distance accepted");
  tsr_gen_hierarchy_options_furniture(&o);
  o.digits = 2;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "2 digits accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.leg_sides = 12;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "N-gon legs in the facing layout accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.remeshed_fraction = NAN;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "NaN fraction accepted");
  tsr_gen_hierarchy_options_default(&o);
  o.target_triangles = 800000000u;
  CHECK(tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_EARG, "target beyond the PLY index range accepted");
  /* a zeroed struct is valid: the defaults, nothing mirrored or re-meshed, no near miss */
  memset(&o, 0, sizeof o);
  o.target_triangles = 2000;
  if (tsr_gen_hierarchy_build(&o, &h) == TSR_GEN_OK) {
    CHECK(h.options.levels == 3 && h.options.rows == 2 && h.options.cols == 3 && h.options.chairs == 4 &&
              h.scene.n_mirrored == 0 && h.scene.n_remeshed == 0 && h.n_near_miss == 0 && h.n_groups == 2,
          "zeroed options: levels %d, %zu groups, %zu mirrored", h.options.levels, h.n_groups, h.scene.n_mirrored);
    tsr_error err;
    tsr_error_clear(&err);
    CHECK(tsr_gen_hierarchy_write(&h, "/nonexistent-dir/x.ply", 0, &err) == TSR_ERR_IO && strstr(err.message, "/nonexistent-dir/"),
          "write to a missing directory: %s", err.message);
    tsr_gen_hierarchy_free(&h);
  } else
    CHECK(0, "zeroed options rejected");
}

int main(void) {
  uint64_t seed = tsr_test_seed();
  test_arguments();
  test_cad_shapes(seed);
  test_furniture_preset(seed);
  test_furniture_scenes(seed);
  test_scenes(seed);
  test_closed_patterns(seed);
  rmdir(tsr_test_tmpdir());
  return tsr_test_finish();
}
