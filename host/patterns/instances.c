/* SPDX-License-Identifier: GPL-3.0-or-later */
/* From local symmetries to instances (thesis §8.3.4, "Patterns generation", after Mitra et al.
 * 2006): the matching of tile sets under isometries and the growth of instance pairs.
 *
 * A tile x of class c is described by its centroid and its pose points: the class map M_x
 * applied to the orbit, under the representative's group, of one generic point at half the
 * representative's diagonal (finite groups up to 48 elements; an orbit is invariant under the
 * group, so the points do not depend on which of the tile's maps M_x is), or to the axis end
 * points c ± r u for revolution tiles and groups of more than 48 elements (both ends when the
 * group flips the axis), or the centroid alone for spherical tiles. An isometry carries x onto
 * y when x and y are of one class and every pose point of x lands within the tolerance on one of
 * y's. Candidate isometries between tile sets come from an anchor tile with a finite group
 * (T = M_b G M_a^T for every tile b of its class and every element G, Property 4) or, when the
 * set has none, from frames of three labelled points (centroids and axis points). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "patterns_internal.h"
#include "tile_matcher.h"
#include "util.h"
#include "vec3.h"

/* ---- tile-set hash table ----------------------------------------------------------------- */

static uint64_t set_hash(const uint32_t *s, size_t k) {
  uint64_t h = 1469598103934665603ull ^ (uint64_t)k;
  for (size_t i = 0; i < k; ++i) {
    h ^= s[i];
    h *= 1099511628211ull;
    h ^= h >> 29;
  }
  return h;
}

void tsr_set_table_free(tsr_set_table *t) {
  free(t->arena);
  free(t->off);
  free(t->len);
  free(t->value);
  free(t->slot);
  memset(t, 0, sizeof *t);
}

static int entry_equal(const tsr_set_table *t, size_t e, const uint32_t *s, size_t k) {
  return t->len[e] == k && !memcmp(t->arena + t->off[e], s, k * sizeof *s);
}

uint32_t tsr_set_table_get(const tsr_set_table *t, const uint32_t *s, size_t k) {
  if (!t->n_slots) return UINT32_MAX;
  size_t m = t->n_slots - 1;
  for (size_t h = set_hash(s, k) & m;; h = (h + 1) & m) {
    uint32_t e = t->slot[h];
    if (!e) return UINT32_MAX;
    if (entry_equal(t, e - 1, s, k)) return t->value[e - 1];
  }
}

static int rehash(tsr_set_table *t, size_t n_slots) {
  uint32_t *slot = calloc(n_slots, sizeof *slot);
  if (!slot) return -1;
  for (size_t e = 0; e < t->n; ++e) {
    size_t h = set_hash(t->arena + t->off[e], t->len[e]) & (n_slots - 1);
    while (slot[h]) h = (h + 1) & (n_slots - 1);
    slot[h] = (uint32_t)(e + 1);
  }
  free(t->slot);
  t->slot = slot;
  t->n_slots = n_slots;
  return 0;
}

int tsr_set_table_put(tsr_set_table *t, const uint32_t *s, size_t k, uint32_t value) {
  if (tsr_set_table_get(t, s, k) != UINT32_MAX) return 0;
  if (2 * (t->n + 1) > t->n_slots && rehash(t, t->n_slots ? 2 * t->n_slots : 64)) return -1;
  if (t->n == t->cap) {
    size_t cap = t->cap ? 2 * t->cap : 64;
    size_t *off = realloc(t->off, cap * sizeof *off);
    if (off) t->off = off;
    uint32_t *len = realloc(t->len, cap * sizeof *len);
    if (len) t->len = len;
    uint32_t *val = realloc(t->value, cap * sizeof *val);
    if (val) t->value = val;
    if (!off || !len || !val) return -1;
    t->cap = cap;
  }
  if (t->arena_n + k > t->arena_cap) {
    size_t cap = t->arena_cap ? t->arena_cap : 256;
    while (cap < t->arena_n + k) cap *= 2;
    uint32_t *a = realloc(t->arena, cap * sizeof *a);
    if (!a) return -1;
    t->arena = a;
    t->arena_cap = cap;
  }
  memcpy(t->arena + t->arena_n, s, k * sizeof *s);
  t->off[t->n] = t->arena_n;
  t->len[t->n] = (uint32_t)k;
  t->value[t->n] = value;
  t->arena_n += k;
  size_t m = t->n_slots - 1, h = set_hash(s, k) & m;
  while (t->slot[h]) h = (h + 1) & m;
  t->slot[h] = (uint32_t)(t->n + 1);
  t->n++;
  return 1;
}

typedef struct found_list {
  uint32_t *tiles;
  double (*rot)[9];
  double (*trans)[3];
  size_t n, cap, k;
  tsr_set_table seen;
  uint32_t *sorted;
  uint8_t *used;
  size_t max;
  int overflow, nomem;
} found_list;

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return x < y ? -1 : x > y;
}

static void append_instance(found_list *f, size_t k, const double R[9], const double t[3]);

/* Tries (R, t) on the reference; appends the image when it is a new tile set. strict: every
 * centroid must also land within the tile's own tolerance (not factor times it), for maps fitted
 * to many tile pairs, which may split a near miss between the tiles they were fitted to. */
static void try_map_as(tsr_tile_matcher *c, const uint32_t *ref, size_t k, uint32_t anchor, const double R[9],
                       const double t[3], int strict, found_list *f);
static void try_map(tsr_tile_matcher *c, const uint32_t *ref, size_t k, uint32_t anchor, const double R[9],
                    const double t[3], found_list *f) {
  try_map_as(c, ref, k, anchor, R, t, 0, f);
}

static void try_map_as(tsr_tile_matcher *c, const uint32_t *ref, size_t k, uint32_t anchor, const double R[9],
                       const double t[3], int strict, found_list *f) {
  if (f->overflow || f->nomem) return;
  uint32_t *ord = f->sorted + k;
  size_t q;
  const double *ca = c->centroid + 3 * (size_t)anchor;
  for (q = 0; q < k; ++q) {
    uint32_t y = tsr_tile_matcher_image(c, R, t, ref[q], dist3(c->centroid + 3 * (size_t)ref[q], ca), f->used);
    if (y == UINT32_MAX) break;
    ord[q] = y;
    f->used[y] = 1;
  }
  for (size_t r = 0; r < q; ++r) f->used[ord[r]] = 0;
  if (q < k) return;
  for (q = 0; strict && q < k; ++q) {
    double p[3];
    const double *x = c->centroid + 3 * (size_t)ref[q];
    affine_apply(R, t, x, p);
    if (dist3(p, c->centroid + 3 * (size_t)ord[q]) > c->tol[ref[q]] / c->factor + c->eps * dist3(x, ca)) return;
  }
  append_instance(f, k, R, t);
}

/* Appends the tile set in f->sorted[k .. 2k) (correspondence order), placed by (R, t), when it
 * is a new set. */
static void append_instance(found_list *f, size_t k, const double R[9], const double t[3]) {
  uint32_t *img = f->sorted, *ord = f->sorted + k;
  memcpy(img, ord, k * sizeof *img);
  qsort(img, k, sizeof *img, cmp_u32);
  int put = tsr_set_table_put(&f->seen, img, k, (uint32_t)f->n);
  if (put < 0) {
    f->nomem = 1;
    return;
  }
  if (!put) return;
  if (f->n == f->max) {
    f->overflow = 1;
    return;
  }
  if (f->n == f->cap) {
    size_t cap = f->cap ? 2 * f->cap : 16;
    uint32_t *tl = realloc(f->tiles, cap * k * sizeof *tl);
    if (tl) f->tiles = tl;
    double(*ro)[9] = realloc(f->rot, cap * sizeof *ro);
    if (ro) f->rot = ro;
    double(*tr)[3] = realloc(f->trans, cap * sizeof *tr);
    if (tr) f->trans = tr;
    if (!tl || !ro || !tr) {
      f->nomem = 1;
      return;
    }
    f->cap = cap;
  }
  memcpy(f->tiles + f->n * k, ord, k * sizeof *ord);
  memcpy(f->rot[f->n], R, sizeof f->rot[0]);
  memcpy(f->trans[f->n], t, sizeof f->trans[0]);
  f->n++;
}

static void frame_from(const double p0[3], const double p1[3], const double *p2, double F[9]) {
  double e1[3], e2[3], e3[3];
  double l = dist3(p1, p0);
  for (int i = 0; i < 3; ++i) e1[i] = (p1[i] - p0[i]) / l;
  if (p2) {
    double v[3], d = 0;
    for (int i = 0; i < 3; ++i) v[i] = p2[i] - p0[i];
    for (int i = 0; i < 3; ++i) d += v[i] * e1[i];
    for (int i = 0; i < 3; ++i) e2[i] = v[i] - d * e1[i];
  } else {
    int m = fabs(e1[0]) < fabs(e1[1]) ? (fabs(e1[0]) < fabs(e1[2]) ? 0 : 2) : (fabs(e1[1]) < fabs(e1[2]) ? 1 : 2);
    double a[3] = {0, 0, 0}, d;
    a[m] = 1;
    d = a[0] * e1[0] + a[1] * e1[1] + a[2] * e1[2];
    for (int i = 0; i < 3; ++i) e2[i] = a[i] - d * e1[i];
  }
  double l2 = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
  for (int i = 0; i < 3; ++i) e2[i] /= l2;
  e3[0] = e1[1] * e2[2] - e1[2] * e2[1];
  e3[1] = e1[2] * e2[0] - e1[0] * e2[2];
  e3[2] = e1[0] * e2[1] - e1[1] * e2[0];
  for (int i = 0; i < 3; ++i) {
    F[i] = e1[i];
    F[3 + i] = e2[i];
    F[6 + i] = e3[i];
  }
}

/* R = Fq^T diag(1,1,s) Fp, t = q0 - R p0 */
static void frames_map(const double Fp[9], const double Fq[9], int s, const double p0[3], const double q0[3],
                       double R[9], double t[3]) {
  double D[9];
  memcpy(D, Fp, sizeof D);
  if (s < 0)
    for (int i = 6; i < 9; ++i) D[i] = -D[i];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[3 * i + j] = Fq[i] * D[j] + Fq[3 + i] * D[3 + j] + Fq[6 + i] * D[6 + j];
  double v[3];
  mat3_vec(R, p0, v);
  for (int i = 0; i < 3; ++i) t[i] = q0[i] - v[i];
}

/* labelled points of a continuous-only set: centroid (role 0) and axis points (role 1) */
static const double *point_of(const tsr_tile_matcher *c, uint32_t x, int role) {
  return role == 0 ? c->centroid + 3 * (size_t)x : role == 1 ? c->axis_point + 3 * (size_t)x : c->axis_point2 + 3 * (size_t)x;
}

tsr_status tsr_pattern_search(tsr_tile_matcher *c, const uint32_t *ref, size_t k, size_t max_instances,
                              tsr_pattern *out, tsr_error *err) {
  return tsr_pattern_search_with(c, ref, k, max_instances, NULL, NULL, 0, out, err);
}

tsr_status tsr_pattern_search_with(tsr_tile_matcher *c, const uint32_t *ref, size_t k, size_t max_instances,
                                   const double (*extra_R)[9], const double (*extra_t)[3], size_t n_extra,
                                   tsr_pattern *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  found_list f = {0};
  f.k = k;
  f.max = max_instances ? max_instances : ((size_t)1 << 20);
  f.sorted = malloc(2 * k * sizeof *f.sorted);
  f.used = calloc(c->n_tiles + 1, 1);
  if (!f.sorted || !f.used) f.nomem = 1;
  /* the reference itself is instance 0, under the identity. Not matched: the lowest unused
     tile within the tolerance of each reference tile could be another one (a near-duplicate
     copy closer than the tolerance), and the greedy assignment could then fail on the very
     set that founded the pattern */
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, Z[3] = {0, 0, 0};
  if (!f.nomem) {
    memcpy(f.sorted + k, ref, k * sizeof *ref);
    append_instance(&f, k, I, Z);
  }
  /* anchor: the tile with the smallest finite group */
  uint32_t anchor = UINT32_MAX;
  for (size_t q = 0; q < k; ++q) {
    uint32_t x = ref[q], kx = c->cls[x];
    if (c->finite_anchor[kx] && (anchor == UINT32_MAX || c->class_order[kx] < c->class_order[c->cls[anchor]] ||
                                 (c->class_order[kx] == c->class_order[c->cls[anchor]] &&
                                  c->class_off[kx + 1] - c->class_off[kx] <
                                      c->class_off[c->cls[anchor] + 1] - c->class_off[c->cls[anchor]])))
      anchor = x;
  }
  if (anchor != UINT32_MAX) {
    uint32_t ka = c->cls[anchor];
    const tsr_symmetry *gr = &c->in->class_group[ka];
    const double *Ma = c->in->tiles[anchor].class_M;
    for (size_t i = c->class_off[ka]; i < c->class_off[ka + 1] && !f.nomem && !f.overflow; ++i) {
      uint32_t b = c->class_tiles[i];
      const double *Mb = c->in->tiles[b].class_M;
      for (size_t e = 0; e < gr->n_elements; ++e) {
        double MG[9], R[9], t[3], v[3];
        mat3_mul(Mb, gr->elements[e].matrix, MG);
        mat3_mul_bt(MG, Ma, R);
        mat3_vec(R, c->centroid + 3 * (size_t)anchor, v);
        for (int j = 0; j < 3; ++j) t[j] = c->centroid[3 * (size_t)b + j] - v[j];
        try_map(c, ref, k, anchor, R, t, &f);
      }
    }
  } else {
    /* frames of labelled points: p0 the first tile's centroid, p1 the farthest point, p2 the
       farthest from the line p0 p1 */
    uint32_t x0 = ref[0];
    const double *p0 = c->centroid + 3 * (size_t)x0;
    size_t q1 = SIZE_MAX, q2 = SIZE_MAX;
    int r1 = 0, r2 = 0;
    double d1 = c->tol[x0], d2 = 0;
    for (size_t q = 0; q < k; ++q)
      for (int role = 0; role < 3; ++role) {
        double d = dist3(point_of(c, ref[q], role), p0);
        if (d > d1) {
          d1 = d;
          q1 = q;
          r1 = role;
        }
      }
    if (q1 == SIZE_MAX) {
      for (size_t i = c->class_off[c->cls[x0]]; i < c->class_off[c->cls[x0] + 1]; ++i) {
        uint32_t b = c->class_tiles[i];
        double t[3];
        for (int j = 0; j < 3; ++j) t[j] = c->centroid[3 * (size_t)b + j] - p0[j];
        try_map(c, ref, k, x0, I, t, &f);
      }
    } else {
      const double *p1 = point_of(c, ref[q1], r1);
      d2 = c->tol[x0];
      double u[3];
      for (int j = 0; j < 3; ++j) u[j] = (p1[j] - p0[j]) / d1;
      for (size_t q = 0; q < k; ++q)
        for (int role = 0; role < 3; ++role) {
          const double *p = point_of(c, ref[q], role);
          double v[3], a = 0;
          for (int j = 0; j < 3; ++j) v[j] = p[j] - p0[j];
          for (int j = 0; j < 3; ++j) a += v[j] * u[j];
          for (int j = 0; j < 3; ++j) v[j] -= a * u[j];
          double d = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
          if (d > d2) {
            d2 = d;
            q2 = q;
            r2 = role;
          }
        }
      const double *p2 = q2 == SIZE_MAX ? NULL : point_of(c, ref[q2], r2);
      double Fp[9];
      frame_from(p0, p1, p2, Fp);
      double tol = c->tol[x0] + c->eps * d1 + c->tol[ref[q1]];
      double d01 = d1, d02 = p2 ? dist3(p2, p0) : 0, d12 = p2 ? dist3(p2, p1) : 0;
      uint32_t k0 = c->cls[x0], k1 = c->cls[ref[q1]], k2 = p2 ? c->cls[ref[q2]] : 0;
      for (size_t i0 = c->class_off[k0]; i0 < c->class_off[k0 + 1] && !f.nomem && !f.overflow; ++i0) {
        const double *s0 = c->centroid + 3 * (size_t)c->class_tiles[i0];
        for (size_t i1 = c->class_off[k1]; i1 < c->class_off[k1 + 1]; ++i1)
        for (int v1 = r1 ? 1 : 0; v1 <= (r1 ? 2 : 0); ++v1) { /* an axis may flip: either end */
          const double *s1 = point_of(c, c->class_tiles[i1], v1);
          if (fabs(dist3(s0, s1) - d01) > tol) continue;
          if (!p2) {
            double Fq[9], R[9], t[3];
            frame_from(s0, s1, NULL, Fq);
            for (int s = 1; s >= -1; s -= 2) {
              frames_map(Fp, Fq, s, p0, s0, R, t);
              try_map(c, ref, k, x0, R, t, &f);
            }
            continue;
          }
          for (size_t i2 = c->class_off[k2]; i2 < c->class_off[k2 + 1]; ++i2)
          for (int v2 = r2 ? 1 : 0; v2 <= (r2 ? 2 : 0); ++v2) {
            const double *s2 = point_of(c, c->class_tiles[i2], v2);
            if (fabs(dist3(s0, s2) - d02) > tol || fabs(dist3(s1, s2) - d12) > tol) continue;
            double Fq[9], R[9], t[3];
            frame_from(s0, s1, s2, Fq);
            for (int s = 1; s >= -1; s -= 2) {
              frames_map(Fp, Fq, s, p0, s0, R, t);
              try_map(c, ref, k, x0, R, t, &f);
            }
          }
        }
      }
    }
  }
  /* then the maps that grew the reference (local symmetries, fitted to many tile pairs): a map
     from one anchor's frame is off by that frame's error times the lever, which on a file with
     few digits exceeds the tolerance across a large pattern (a whole row of furniture groups).
     Held to each tile's own tolerance: a fitted map can split a near miss (a chair moved off its
     table by 10 ε) between the tiles, within the matcher's factor for each */
  for (size_t x = 0; x < n_extra && !f.nomem && !f.overflow; ++x) try_map_as(c, ref, k, ref[0], extra_R[x], extra_t[x], 1, &f);
  free(f.sorted);
  free(f.used);
  tsr_set_table_free(&f.seen);
  if (f.nomem || f.overflow) {
    free(f.tiles);
    free(f.rot);
    free(f.trans);
    if (f.nomem) return tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory for the instances");
    return tsr_error_set(err, TSR_ERR_RANGE, "patterns: a pattern of %zu tiles has more than %zu instances", k, f.max);
  }
  out->n_tiles = k;
  out->n_instances = f.n;
  out->tiles = f.tiles;
  out->rotation = f.rot;
  out->translation = f.trans;
  return TSR_OK;
}

/* ---- growth of instance pairs along G_N (§8.3.4) ----------------------------------------- */

/* The set A grown from the supporting pair (i, j) of T: a neighbour k of A joins when T carries it
 * onto a congruent tile z, with k and z in neither instance yet (the pair of instances stays
 * disjoint: a tile that T maps onto itself, on the plane of a mirror, ends the growth there). Writes A sorted into a, returns |A| (0 when T does not carry
 * i onto j, or A = B). */
static size_t grow_pair(tsr_tile_matcher *c, const double R[9], const double t[3], uint32_t i, uint32_t j,
                        uint32_t *a, uint32_t *b, uint8_t *inA, uint8_t *inB, uint32_t *cover, uint32_t *cover_to,
                        uint32_t cover_stamp) {
  if (tsr_tile_matcher_image(c, R, t, i, 0, NULL) == UINT32_MAX) {
    /* the lowest matching tile may be another copy at the same place: accept j itself */
    if (c->cls[i] != c->cls[j]) return 0;
    double p[3];
    affine_apply(R, t, c->centroid + 3 * (size_t)i, p);
    if (dist3(p, c->centroid + 3 * (size_t)j) > c->tol[i] || !tsr_tile_matcher_pose_match(c, R, t, i, j, c->tol[i])) return 0;
  }
  size_t na = 0, nb = 0;
  a[na++] = i;
  b[nb++] = j;
  inA[i] = 1;
  inB[j] = 1;
  const double *ci = c->centroid + 3 * (size_t)i;
  for (size_t h = 0; h < na; ++h) {
    uint32_t x = a[h];
    for (size_t e = c->adj_off[x]; e < c->adj_off[x + 1]; ++e) {
      uint32_t y = c->adj[e];
      if (inA[y] || inB[y]) continue; /* the two instances stay disjoint */
      uint32_t z = tsr_tile_matcher_image(c, R, t, y, dist3(c->centroid + 3 * (size_t)y, ci), inB);
      if (z == UINT32_MAX || z == y || inA[z]) continue;
      a[na++] = y;
      b[nb++] = z;
      inA[y] = 1;
      inB[z] = 1;
    }
  }
  int same = 1;
  for (size_t h = 0; h < na; ++h) same &= inB[a[h]];
  if (cover && !same)
    for (size_t h = 0; h < na; ++h) {
      cover[a[h]] = cover_stamp;
      cover_to[a[h]] = b[h];
    }
  for (size_t h = 0; h < na; ++h) inA[a[h]] = 0;
  for (size_t h = 0; h < nb; ++h) inB[b[h]] = 0;
  if (same) return 0;
  qsort(a, na, sizeof *a, cmp_u32);
  return na;
}

typedef struct set_ref { size_t off, k; uint32_t entry; } set_ref;
typedef struct grow_record { uint32_t entry, sym; } grow_record; /* a grown set and the local symmetry */
/* qsort_r order of set_ref over the arena `ctx` */
static int set_ref_cmp(const void *x, const void *y, void *ctx) {
  const set_ref *a = x, *b = y;
  const uint32_t *arena = ctx;
  if (a->k != b->k) return a->k < b->k ? -1 : 1;
  for (size_t i = 0; i < a->k; ++i) {
    uint32_t u = arena[a->off + i], v = arena[b->off + i];
    if (u != v) return u < v ? -1 : 1;
  }
  return 0;
}

tsr_status tsr_patterns_symmetry(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_local_symmetries *ls,
                                 const tsr_pattern_options *options, tsr_patterns *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  tsr_pattern_options o = options ? *options : (tsr_pattern_options){0};
  double t0 = tsr_now(), t1 = t0;
  tsr_tile_matcher c;
  tsr_status st = tsr_tile_matcher_init(&c, tiles, in, &ls->graph, o.tolerance_factor, err);
  if (st) return st;
  size_t n = c.n_tiles;
  uint32_t *a = malloc((2 * n + 1) * sizeof *a);
  uint8_t *inA = calloc(n + 1, 1), *inB = calloc(n + 1, 1);
  tsr_set_table grown = {0};
  tsr_pattern *cand = NULL;
  size_t n_cand = 0, cap_cand = 0, n_pairs = 0;
  set_ref *refs = NULL;
  tsr_set_table owner = {0};
  uint32_t *cover = NULL, *cover_to = NULL;
  grow_record *growth = NULL; /* (set, local symmetry) of each growth */
  uint32_t *grow_by = NULL;
  size_t n_grow = 0, cap_grow = 0, *grow_off = NULL;
  double (*extra_R)[9] = NULL, (*extra_t)[3] = NULL;
  if (!a || !inA || !inB) goto nomem;
  /* 1. grow every supporting pair of every local symmetry */
  /* a supporting pair already matched inside an instance pair grown for the same T would grow
     the same pair again: skipped */
  cover = calloc(n + 1, sizeof *cover);
  cover_to = calloc(n + 1, sizeof *cover_to);
  if (!cover || !cover_to) goto nomem;
  for (size_t s = 0; s < ls->n; ++s) {
    const tsr_local_symmetry *T = &ls->items[s];
    for (size_t p = 0; p < T->n_pairs; ++p) {
      ++n_pairs;
      uint32_t pi = T->pairs[p][0], pj = T->pairs[p][1];
      if (cover[pi] == (uint32_t)s + 1 && cover_to[pi] == pj) continue;
      size_t k = grow_pair(&c, T->rotation, T->translation, pi, pj, a, a + n, inA, inB, cover, cover_to, (uint32_t)s + 1);
      if (k < 2) continue;
      if (tsr_set_table_put(&grown, a, k, (uint32_t)grown.n) < 0) goto nomem;
      uint32_t entry = tsr_set_table_get(&grown, a, k);
      if (n_grow && growth[n_grow - 1].entry == entry && growth[n_grow - 1].sym == (uint32_t)s) continue; /* seen */
      if (tsr_grow((void **)&growth, &cap_grow, n_grow + 1, sizeof *growth)) goto nomem;
      growth[n_grow++] = (grow_record){entry, (uint32_t)s};
    }
  }
  /* the maps that grew each set, by set: grow_off[e] .. grow_off[e + 1] into grow_by */
  grow_off = calloc(grown.n + 2, sizeof *grow_off);
  grow_by = malloc((n_grow + 1) * sizeof *grow_by);
  extra_R = malloc((2 * n_grow + 2) * sizeof *extra_R);
  extra_t = malloc((2 * n_grow + 2) * sizeof *extra_t);
  if (!grow_off || !grow_by || !extra_R || !extra_t) goto nomem;
  for (size_t g = 0; g < n_grow; ++g) grow_off[growth[g].entry + 2]++;
  for (size_t e = 0; e < grown.n; ++e) grow_off[e + 2] += grow_off[e + 1];
  for (size_t g = 0; g < n_grow; ++g) grow_by[grow_off[growth[g].entry + 1]++] = growth[g].sym; /* in growth order */
  /* 2. distinct grown sets in canonical order; each not yet an instance of a pattern founds one,
        whose instances are searched in the whole scene (Property 8: congruent sets of any
        cluster fall into one class) */
  refs = malloc((grown.n + 1) * sizeof *refs);
  if (!refs) goto nomem;
  for (size_t e = 0; e < grown.n; ++e) refs[e] = (set_ref){grown.off[e], grown.len[e], (uint32_t)e};
  qsort_r(refs, grown.n, sizeof *refs, set_ref_cmp, (void *)grown.arena);
  st = tsr_patterns_of_classes(&c, &cand, &n_cand, err);
  if (st) goto fail;
  cap_cand = n_cand;
  for (size_t e = 0; e < grown.n; ++e) {
    const uint32_t *s = grown.arena + refs[e].off;
    size_t k = refs[e].k;
    if (tsr_set_table_get(&owner, s, k) != UINT32_MAX) continue;
    tsr_pattern p;
    size_t n_extra = 0;
    for (size_t g = grow_off[refs[e].entry]; g < grow_off[refs[e].entry + 1]; ++g, ++n_extra) {
      memcpy(extra_R[n_extra], ls->items[grow_by[g]].rotation, sizeof extra_R[0]);
      memcpy(extra_t[n_extra], ls->items[grow_by[g]].translation, sizeof extra_t[0]);
    }
    st = tsr_pattern_search_with(&c, s, k, o.max_instances, (const double (*)[9])extra_R, (const double (*)[3])extra_t,
                                 n_extra, &p, err);
    if (st) goto fail;
    /* the reference is the lowest instance (sets come in canonical order, but an instance found
       by the search may be lower than the set that founded the pattern) */
    size_t low = 0;
    uint32_t *sorted = malloc(2 * k * sizeof *sorted);
    if (!sorted) {
      tsr_pattern_free_one(&p);
      goto nomem;
    }
    for (size_t r = 0; r < p.n_instances; ++r) {
      memcpy(sorted, p.tiles + r * k, k * sizeof *sorted);
      qsort(sorted, k, sizeof *sorted, cmp_u32);
      if (r) {
        memcpy(sorted + k, p.tiles + low * k, k * sizeof *sorted);
        qsort(sorted + k, k, sizeof *sorted, cmp_u32);
        if (memcmp(sorted, sorted + k, k * sizeof *sorted) < 0) low = r;
      }
    }
    if (low) {
      memcpy(sorted, p.tiles + low * k, k * sizeof *sorted);
      qsort(sorted, k, sizeof *sorted, cmp_u32);
      /* the maps from the new reference S' = L S: each T L^-1, and L^-1 back onto S */
      double Li[9], li[3];
      for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q) Li[3 * r + q] = p.rotation[low][3 * q + r];
      mat3_vec(Li, p.translation[low], li);
      for (int r = 0; r < 3; ++r) li[r] = -li[r];
      for (size_t x = 0; x < n_extra; ++x) {
        double TR[9], Tt[3];
        affine_compose(extra_R[x], extra_t[x], Li, li, TR, Tt);
        memcpy(extra_R[x], TR, sizeof TR), memcpy(extra_t[x], Tt, sizeof Tt);
      }
      memcpy(extra_R[n_extra], Li, sizeof Li), memcpy(extra_t[n_extra], li, sizeof li);
      ++n_extra;
      tsr_pattern_free_one(&p);
      st = tsr_pattern_search_with(&c, sorted, k, o.max_instances, (const double (*)[9])extra_R,
                                   (const double (*)[3])extra_t, n_extra, &p, err);
      if (st) {
        free(sorted);
        goto fail;
      }
    }
    for (size_t r = 0; r < p.n_instances; ++r) {
      memcpy(sorted, p.tiles + r * k, k * sizeof *sorted);
      qsort(sorted, k, sizeof *sorted, cmp_u32);
      if (tsr_set_table_put(&owner, sorted, k, (uint32_t)n_cand) < 0) {
        free(sorted);
        tsr_pattern_free_one(&p);
        goto nomem;
      }
    }
    free(sorted);
    if (n_cand == cap_cand) {
      size_t cap = cap_cand ? 2 * cap_cand : 16;
      tsr_pattern *np = realloc(cand, cap * sizeof *np);
      if (!np) {
        tsr_pattern_free_one(&p);
        goto nomem;
      }
      cand = np;
      cap_cand = cap;
    }
    cand[n_cand++] = p;
  }
  t1 = tsr_now();
  goto done;
nomem:
  st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory growing the instances");
fail:
  for (size_t q = 0; q < n_cand; ++q) tsr_pattern_free_one(&cand[q]);
  free(cand);
done: /* the scratch, either way */
  free(cover);
  free(cover_to);
  free(a);
  free(inA);
  free(inB);
  free(refs);
  free(growth), free(grow_by), free(grow_off), free(extra_R), free(extra_t);
  tsr_set_table_free(&grown);
  tsr_set_table_free(&owner);
  tsr_tile_matcher_free(&c);
  if (st) return st;
  st = tsr_patterns_finish(cand, n_cand, &o, 0, out, err);
  if (st) return st;
  out->method = TSR_PATTERNS_SYMMETRY;
  out->n_candidates = n_pairs;
  out->time_instances_s = t1 - t0;
  return TSR_OK;
}
