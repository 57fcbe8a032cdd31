/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The constructive symmetry algorithm: A. Martinet, "Structuring 3D Geometry based on Symmetry
 * and Instancing Information", PhD thesis, INPG 2007, §4.5.3 (algorithm for assembled objects),
 * §4.5.4 (step-by-step example) and Property 4 (eq. 4.11). See tessera/constructive.h.
 *
 * The thesis narrows, tile pair by tile pair, the set of isometries compatible with the tiles
 * mapped so far, storing it as vectors and their images. Here the same search is organised
 * around the first two tiles that fix an isometry: once two non-parallel vectors and their
 * images are chosen there are only two isometries left (proper and improper), so the recursion
 * reduces to enumerating the images of two anchors and then following one branch, tile by tile,
 * until a tile has no image (pruned) or every tile is mapped (a symmetry). When no two anchors
 * exist, Property 4 on a tile with a finite group gives the candidates, and when every tile is
 * round about one line the group is continuous. */
#include "tessera/constructive.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sym_group.h"
#include "util.h"
#include "vec3.h"

enum { ANCHOR_OFFSET = 0, ANCHOR_AXIS = 1 };

typedef struct {
  size_t n;             /* tiles taking part */
  const uint32_t *ids;  /* n: tile ids */
  double (*o)[3];       /* n: offsets g_k - g */
  double *r;            /* n: radius bound of each tile (its bounding-box diagonal) */
  uint32_t *cls;        /* n: class */
  size_t *cls_first;    /* per class (n_classes + 1): start in by_class */
  uint32_t *by_class;   /* n: local indices grouped by class */
  uint32_t *image;      /* n: scratch, the image of each tile under the candidate */
  uint8_t *used;        /* n: scratch */
  const tsr_instancing *in;
  double tol;           /* absolute */
  size_t tile_tests;
} problem;

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
static void transpose3(const double M[9], double T[9]) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T[3 * c + r] = M[3 * r + c];
}
static double max_abs_diff(const double A[9], const double B[9]) {
  double d = 0;
  for (int i = 0; i < 9; ++i) d = fmax(d, fabs(A[i] - B[i]));
  return d;
}

static const tsr_symmetry *group_of(const problem *p, size_t i) { return &p->in->class_group[p->cls[i]]; }

/* Whether X (rep frame to rep frame) belongs to the representative's group G; *err gets the
 * entrywise distance to the element it matched (finite), or the axis error (continuous). */
static int group_contains(const tsr_symmetry *G, const double X[9], double mtol, double *err) {
  if (!G->continuous) {
    double best = INFINITY;
    for (size_t e = 0; e < G->n_elements; ++e) best = fmin(best, max_abs_diff(X, G->elements[e].matrix));
    if (G->n_elements == 0) { /* no group computed (C1): the identity only */
      static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      best = max_abs_diff(X, I);
    }
    *err = best;
    return best <= mtol;
  }
  int improper = det3(X) < 0;
  if (G->continuous == 2) { /* spherical: every rotation; improper ones when the group has any */
    *err = 0;
    if (!improper) return 1;
    for (size_t e = 0; e < G->n_elements; ++e)
      if (G->elements[e].kind == TSR_SYM_MIRROR || G->elements[e].kind == TSR_SYM_INVERSION ||
          G->elements[e].kind == TSR_SYM_ROTOREFLECTION)
        return 1;
    return 0;
  }
  /* axial: X must fix the axis a or reverse it; which of the four cosets it is in decides */
  const double *a = G->principal_axis;
  double Xa[3];
  apply3(X, a, Xa);
  double fix = fmax(fmax(fabs(Xa[0] - a[0]), fabs(Xa[1] - a[1])), fabs(Xa[2] - a[2]));
  double flip = fmax(fmax(fabs(Xa[0] + a[0]), fabs(Xa[1] + a[1])), fabs(Xa[2] + a[2]));
  int fixes = fix <= mtol, flips = flip <= mtol;
  *err = fmin(fix, flip);
  if (!fixes && !flips) return 0;
  if (fixes && !improper) return 1; /* a rotation about the axis: the revolution */
  for (size_t e = 0; e < G->n_elements; ++e) {
    tsr_sym_kind k = G->elements[e].kind;
    if (fixes && improper && k == TSR_SYM_MIRROR_PENCIL) return 1;
    if (flips && !improper && k == TSR_SYM_HALF_TURN_FAN) return 1;
    if (flips && improper && (k == TSR_SYM_INVERSION || (k == TSR_SYM_MIRROR && fabs(dot3(G->elements[e].axis, a)) > 0.5) ||
                              k == TSR_SYM_ROTOREFLECTION))
      return 1;
  }
  return 0;
}

/* Checks the candidate L on every tile, one after the other (a failing tile ends the branch).
 * Returns 1 with *distance = the largest vertex displacement bound when every tile maps. */
static int check_candidate(problem *p, const double L[9], double *distance) {
  memset(p->used, 0, p->n);
  double worst = 0;
  for (size_t k = 0; k < p->n; ++k) {
    double Lo[3];
    apply3(L, p->o[k], Lo);
    const tsr_tile_instance *tk = &p->in->tiles[p->ids[k]];
    double Mk_inv[9];
    transpose3(tk->class_M, Mk_inv);
    int found = 0;
    uint32_t c = p->cls[k];
    for (size_t q = p->cls_first[c]; q < p->cls_first[c + 1] && !found; ++q) {
      uint32_t j = p->by_class[q];
      if (p->used[j]) continue;
      ++p->tile_tests;
      double dt = fmax(fmax(fabs(Lo[0] - p->o[j][0]), fabs(Lo[1] - p->o[j][1])), fabs(Lo[2] - p->o[j][2]));
      if (dt > p->tol) continue;
      /* X = M_j^-1 L M_k maps the representative onto itself */
      const tsr_tile_instance *tj = &p->in->tiles[p->ids[j]];
      double Mj_inv[9], T[9], X[9], merr;
      transpose3(tj->class_M, Mj_inv);
      tsr_sym_mul(L, tk->class_M, T);
      tsr_sym_mul(Mj_inv, T, X);
      double mtol = (p->tol - dt) / (2 * fmax(p->r[k], 1e-300));
      if (!group_contains(group_of(p, k), X, mtol, &merr)) continue;
      found = 1;
      p->used[j] = 1;
      p->image[k] = j;
      worst = fmax(worst, dt + 2 * merr * p->r[k]);
    }
    if (!found) return 0;
  }
  *distance = worst;
  return 1;
}

typedef struct {
  tsr_sym_element *el;
  size_t n, cap, max;
  double same_tol;
  int overflow;
} element_set;

static int add_element(element_set *s, const double L[9], double distance) {
  for (size_t i = 0; i < s->n; ++i)
    if (tsr_sym_equal(s->el[i].matrix, L, s->same_tol)) {
      if (distance < s->el[i].distance) s->el[i].distance = distance;
      return 0;
    }
  if (s->n >= s->max) {
    s->overflow = 1;
    return 0;
  }
  if (tsr_grow((void **)&s->el, &s->cap, s->n + 1, sizeof *s->el)) return -1;
  tsr_sym_element *e = &s->el[s->n++];
  memset(e, 0, sizeof *e);
  tsr_sym_classify_tol(L, fmax(1e-8, s->same_tol / (2 * M_PI)), e);
  memcpy(e->matrix, L, sizeof e->matrix);
  e->distance = distance;
  return 0;
}

/* Orthonormal frame (rows) from two non-parallel vectors: e1 along u, e2 in the plane of u, v. */
static void frame2(const double u[3], const double v[3], double F[9]) {
  double nu = norm3(u), e1[3] = {u[0] / nu, u[1] / nu, u[2] / nu}, e3[3], e2[3];
  cross3(e1, v, e3);
  double n3 = norm3(e3);
  for (int i = 0; i < 3; ++i) e3[i] /= n3;
  cross3(e3, e1, e2);
  memcpy(F, e1, sizeof e1), memcpy(F + 3, e2, sizeof e2), memcpy(F + 6, e3, sizeof e3);
}

typedef struct {
  size_t tile;   /* local index */
  int kind;      /* ANCHOR_OFFSET or ANCHOR_AXIS */
  double v[3];   /* world vector (offset, or unit axis in world axes) */
} anchor;

/* The anchor vector of tile j of the same kind as a (the image candidate), in world axes. */
static int anchor_image(const problem *p, const anchor *a, size_t j, double v[3]) {
  if (a->kind == ANCHOR_OFFSET) {
    memcpy(v, p->o[j], 3 * sizeof(double));
    return norm3(v) > p->tol;
  }
  const tsr_symmetry *G = group_of(p, j);
  if (G->continuous != 1) return 0;
  apply3(p->in->tiles[p->ids[j]].class_M, G->principal_axis, v);
  return 1;
}

static int tile_anchor(const problem *p, size_t k, int kind, anchor *a) {
  a->tile = k, a->kind = kind;
  return anchor_image(p, a, k, a->v);
}

/* Candidates from the images of two non-parallel anchors. */
static tsr_status by_anchor_pairs(problem *p, const anchor *A, const anchor *B, element_set *out, size_t *n_candidates) {
  double F[9];
  frame2(A->v, B->v, F);
  double lenA = norm3(A->v), lenB = norm3(B->v), cosAB = dot3(A->v, B->v);
  uint32_t ca = p->cls[A->tile], cb = p->cls[B->tile];
  int signsA = A->kind == ANCHOR_AXIS ? 2 : 1, signsB = B->kind == ANCHOR_AXIS ? 2 : 1;
  for (size_t qa = p->cls_first[ca]; qa < p->cls_first[ca + 1]; ++qa) {
    size_t ja = p->by_class[qa];
    double va0[3];
    if (!anchor_image(p, A, ja, va0) || fabs(norm3(va0) - lenA) > p->tol) continue;
    for (size_t qb = p->cls_first[cb]; qb < p->cls_first[cb + 1]; ++qb) {
      size_t jb = p->by_class[qb];
      if (A->tile != B->tile && ja == jb) continue; /* distinct tiles have distinct images */
      if (A->tile == B->tile && ja != jb) continue; /* the same tile has one image */
      double vb0[3];
      if (!anchor_image(p, B, jb, vb0) || fabs(norm3(vb0) - lenB) > p->tol) continue;
      for (int sa = 0; sa < signsA; ++sa)
        for (int sb = 0; sb < signsB; ++sb) {
          double va[3], vb[3];
          for (int i = 0; i < 3; ++i) va[i] = sa ? -va0[i] : va0[i], vb[i] = sb ? -vb0[i] : vb0[i];
          /* lengths and angle must be preserved */
          if (fabs(dot3(va, vb) - cosAB) > p->tol * (lenA + lenB) + 1e-12 * lenA * lenB) continue;
          double Fp[9];
          frame2(va, vb, Fp);
          for (int mirror = 0; mirror < 2; ++mirror) {
            /* L = Fp^T diag(1,1,±1) F maps A.v to va, B.v to vb */
            double D[9], T[9], L[9], FpT[9];
            memcpy(D, F, sizeof D);
            if (mirror)
              for (int i = 6; i < 9; ++i) D[i] = -D[i];
            transpose3(Fp, FpT);
            tsr_sym_mul(FpT, D, T);
            memcpy(L, T, sizeof L);
            ++*n_candidates;
            double d;
            if (check_candidate(p, L, &d) && add_element(out, L, d)) return TSR_ERR_MEMORY;
          }
        }
    }
  }
  return TSR_OK;
}

/* Candidates from the maps of one tile with a finite group (Property 4). */
static tsr_status by_tile_maps(problem *p, size_t a, element_set *out, size_t *n_candidates) {
  const tsr_symmetry *G = group_of(p, a);
  uint32_t ca = p->cls[a];
  const tsr_tile_instance *ta = &p->in->tiles[p->ids[a]];
  double Ma_inv[9];
  transpose3(ta->class_M, Ma_inv);
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  size_t ne = G->n_elements ? G->n_elements : 1;
  for (size_t q = p->cls_first[ca]; q < p->cls_first[ca + 1]; ++q) {
    size_t j = p->by_class[q];
    const tsr_tile_instance *tj = &p->in->tiles[p->ids[j]];
    for (size_t e = 0; e < ne; ++e) {
      double T[9], L[9], Lo[3];
      tsr_sym_mul(G->n_elements ? G->elements[e].matrix : I, Ma_inv, T);
      tsr_sym_mul(tj->class_M, T, L);
      apply3(L, p->o[a], Lo);
      if (fmax(fmax(fabs(Lo[0] - p->o[j][0]), fabs(Lo[1] - p->o[j][1])), fabs(Lo[2] - p->o[j][2])) > p->tol) continue;
      ++*n_candidates;
      double d;
      if (check_candidate(p, L, &d) && add_element(out, L, d)) return TSR_ERR_MEMORY;
    }
  }
  return TSR_OK;
}

/* Every anchor on the line u (or none): every tile is round about u (or spherical). The group
 * holds the revolution about u (all rotations when there is no line and every tile is
 * spherical); one representative of each other coset decides the rest. Elements are laid out
 * as tsr_symmetry_detect lays out continuous groups: identity, the families, the mirror normal
 * to the axis and the inversion. Writes the name. */
static tsr_status continuous_group(problem *p, const double *u, element_set *out, size_t *n_candidates,
                                   tsr_sym_element extra[4], size_t *n_extra, char name[16]) {
  *n_extra = 0;
  double axis[3] = {0, 0, 1};
  if (u) {
    double nu = norm3(u);
    for (int i = 0; i < 3; ++i) axis[i] = u[i] / nu;
  }
  double perp[3], tmp[3] = {1, 0, 0};
  if (fabs(axis[0]) > 0.6) tmp[0] = 0, tmp[1] = 1;
  cross3(axis, tmp, perp);
  double np = norm3(perp);
  for (int i = 0; i < 3; ++i) perp[i] /= np;
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double Inv[9] = {-1, 0, 0, 0, -1, 0, 0, 0, -1}, R[9], d, di;
  snprintf(name, 16, "C1");
  if (add_element(out, I, 0)) return TSR_ERR_MEMORY;
  /* an irrational turn: every rotation (about the axis) must pass */
  tsr_sym_rotation(u ? axis : perp, 1.0, R);
  ++*n_candidates;
  if (!check_candidate(p, R, &d)) return TSR_OK; /* not round after all: the identity only */
  if (!u) { /* spherical */
    tsr_sym_rotation(axis, 1.0, R); /* and about a second axis */
    ++*n_candidates;
    if (!check_candidate(p, R, &d)) return TSR_OK;
    tsr_sym_element *e = &extra[(*n_extra)++];
    memset(e, 0, sizeof *e);
    e->kind = TSR_SYM_ALL_ROTATIONS;
    memcpy(e->matrix, I, sizeof I);
    ++*n_candidates;
    int kh = check_candidate(p, Inv, &di);
    if (kh && add_element(out, Inv, di)) return TSR_ERR_MEMORY;
    snprintf(name, 16, "%s", kh ? "Kh" : "K");
    return TSR_OK;
  }
  double Mv[9], H[9], Mh[9], dh, dv, dhalf;
  tsr_sym_mirror(perp, Mv);        /* a mirror containing the axis */
  tsr_sym_rotation(perp, M_PI, H); /* a half-turn perpendicular to it */
  tsr_sym_mirror(axis, Mh);        /* the mirror normal to it */
  *n_candidates += 3;
  int sigma_v = check_candidate(p, Mv, &dv), fan = check_candidate(p, H, &dhalf), sigma_h = check_candidate(p, Mh, &dh);
  tsr_sym_kind kinds[3] = {TSR_SYM_REVOLUTION, TSR_SYM_MIRROR_PENCIL, TSR_SYM_HALF_TURN_FAN};
  int present[3] = {1, sigma_v, fan};
  for (int k = 0; k < 3; ++k) {
    if (!present[k]) continue;
    tsr_sym_element *e = &extra[(*n_extra)++];
    memset(e, 0, sizeof *e);
    e->kind = kinds[k];
    memcpy(e->axis, axis, sizeof axis);
    memcpy(e->matrix, I, sizeof I);
  }
  if (sigma_h && (add_element(out, Mh, dh) || add_element(out, Inv, dh))) return TSR_ERR_MEMORY;
  snprintf(name, 16, "%s", sigma_h ? (fan ? "Dinfh" : "Cinfh") : (sigma_v ? "Cinfv" : (fan ? "Dinf" : "Cinf")));
  return TSR_OK;
}

/* The tiles with area (into ids[0..*m)), their composite centroid g and the diagonal of their
 * bounds. */
static tsr_status tiles_with_area(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *subset, size_t n,
                                  uint32_t *ids, size_t *m_out, double g[3], double *diag, tsr_error *err) {
  double area = 0, mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
  size_t m = 0;
  for (size_t i = 0; i < n; ++i) {
    uint32_t k = subset ? subset[i] : (uint32_t)i;
    if (k >= in->n_tiles) return tsr_error_set(err, TSR_ERR_ARGUMENT, "constructive: tile %u out of range", k);
    const tsr_tile_info *ti = &tiles->info[k];
    if (!(ti->area > 0)) continue;
    ids[m++] = k;
    area += ti->area;
    for (int c = 0; c < 3; ++c) {
      g[c] += ti->area * in->tiles[k].t[c];
      mn[c] = fmin(mn[c], ti->bbox_min[c]);
      mx[c] = fmax(mx[c], ti->bbox_max[c]);
    }
  }
  *m_out = m;
  if (!m) return tsr_error_set(err, TSR_ERR_ARGUMENT, "constructive: no tile with area");
  for (int c = 0; c < 3; ++c) g[c] /= area;
  *diag = sqrt(tsr_sq(mx[0] - mn[0]) + tsr_sq(mx[1] - mn[1]) + tsr_sq(mx[2] - mn[2]));
  return TSR_OK;
}

/* Each tile's offset from g, radius bound and class, and the tiles grouped by class. */
static tsr_status fill_problem(problem *p, const tsr_tiles *tiles, const double g[3], tsr_error *err) {
  const tsr_instancing *in = p->in;
  for (size_t i = 0; i < p->n; ++i) {
    const tsr_tile_info *ti = &tiles->info[p->ids[i]];
    for (int c = 0; c < 3; ++c) p->o[i][c] = in->tiles[p->ids[i]].t[c] - g[c];
    p->r[i] = tsr_tile_diagonal(ti);
    p->cls[i] = in->tiles[p->ids[i]].cls;
    p->cls_first[p->cls[i] + 1]++;
  }
  for (size_t c = 0; c < in->n_classes; ++c) p->cls_first[c + 1] += p->cls_first[c];
  size_t *fill = tsr_alloc_array(in->n_classes + 1, sizeof(size_t));
  if (!fill) return tsr_error_set(err, TSR_ERR_MEMORY, "constructive: out of memory");
  memcpy(fill, p->cls_first, (in->n_classes + 1) * sizeof(size_t));
  for (size_t i = 0; i < p->n; ++i) p->by_class[fill[p->cls[i]]++] = (uint32_t)i;
  free(fill);
  return TSR_OK;
}

/* the anchors: offsets first (their images are exact vectors), then axes of round tiles; the
 * first anchor from the smallest class keeps the number of image pairs low; the second is the
 * least parallel to the first, smallest class on ties */
static void choose_anchors(const problem *p, anchor *A, anchor *B, int *have_a, int *have_b) {
  size_t best_size = SIZE_MAX;
  for (int kind = 0; kind < 2 && !*have_a; ++kind)
    for (size_t i = 0; i < p->n; ++i) {
      anchor a;
      size_t size = p->cls_first[p->cls[i] + 1] - p->cls_first[p->cls[i]];
      if (size < best_size && tile_anchor(p, i, kind, &a)) *A = a, *have_a = 1, best_size = size;
    }
  if (!*have_a) return;
  double best_sin = 0;
  for (int kind = 0; kind < 2; ++kind)
    for (size_t i = 0; i < p->n; ++i) {
      anchor b;
      if (!tile_anchor(p, i, kind, &b)) continue;
      double c[3];
      cross3(A->v, b.v, c);
      double s = norm3(c) / (norm3(A->v) * norm3(b.v));
      /* parallel within what the tolerance resolves at this length */
      if (s * norm3(b.v) <= 4 * p->tol || s * norm3(A->v) <= 4 * p->tol) continue;
      if (s > best_sin * 1.0001) *B = b, *have_b = 1, best_sin = s;
    }
}

/* Without two anchors: a tile with a finite group, from the smallest class with the smallest
 * group (Property 4); else every tile is round about one line, a continuous group. */
static tsr_status search_without_anchor_pair(problem *p, const double *axis, element_set *es, size_t *n_candidates,
                                             tsr_sym_element extra[4], size_t *n_extra, char cont_name[16],
                                             const char **method) {
  size_t a = SIZE_MAX, best = SIZE_MAX;
  for (size_t i = 0; i < p->n; ++i) {
    const tsr_symmetry *G = group_of(p, i);
    if (G->continuous) continue;
    size_t cost = (p->cls_first[p->cls[i] + 1] - p->cls_first[p->cls[i]]) * (G->n_elements ? G->n_elements : 1);
    if (cost < best) best = cost, a = i;
  }
  if (a != SIZE_MAX) {
    *method = "tile maps";
    return by_tile_maps(p, a, es, n_candidates);
  }
  *method = "continuous";
  return continuous_group(p, axis, es, n_candidates, extra, n_extra, cont_name);
}

/* the result, laid out like tsr_symmetry_detect's: identity first, then (continuous groups)
 * the families, then the discrete elements; es->el moves into out */
static tsr_status lay_out_result(element_set *es, const tsr_sym_element *extra, size_t n_extra, tsr_symmetry *out,
                                 tsr_error *err) {
  for (size_t i = 1; i < es->n; ++i)
    if (es->el[i].kind == TSR_SYM_IDENTITY) {
      tsr_sym_element t = es->el[0];
      es->el[0] = es->el[i], es->el[i] = t;
    }
  if (n_extra) {
    if (tsr_grow((void **)&es->el, &es->cap, es->n + n_extra, sizeof *es->el))
      return tsr_error_set(err, TSR_ERR_MEMORY, "constructive: out of memory");
    memmove(es->el + 1 + n_extra, es->el + 1, (es->n - 1) * sizeof *es->el);
    memcpy(es->el + 1, extra, n_extra * sizeof *es->el);
    es->n += n_extra;
  }
  out->elements = es->el;
  out->n_elements = es->n;
  es->el = NULL;
  return TSR_OK;
}

/* The group's name, order and principal axis: from the families (continuous), else from the
 * census of the elements. */
static void name_group(tsr_symmetry *out, const tsr_sym_element *extra, size_t n_extra, const char *cont_name,
                       double eps) {
  out->closed = 1, out->complete = 1;
  out->continuous = n_extra ? (extra[0].kind == TSR_SYM_ALL_ROTATIONS ? 2 : 1) : 0;
  if (out->continuous) {
    snprintf(out->group, sizeof out->group, "%s", cont_name);
    if (out->continuous == 1) memcpy(out->principal_axis, extra[0].axis, sizeof out->principal_axis);
    out->order = 0;
  } else {
    /* named from the census (element orders, mirrors) as tsr_symmetry_detect does; the axis-based
     * name only when the census is no point group's, which a complete search cannot give */
    int implied = tsr_sym_group_name(out->elements, out->n_elements, out->group, out->principal_axis);
    out->order = (int)out->n_elements;
    if (implied != out->order) {
      tsr_symmetry_name_tol(out->elements, out->n_elements, fmax(1e-6, 4 * eps), out->group, out->principal_axis);
      out->closed = 0;
    }
  }
}

/* frame: e3 on the principal axis (z when none) */
static void principal_frame(tsr_symmetry *out) {
  double e3[3] = {0, 0, 1}, e1[3], tmp[3] = {1, 0, 0}, e2[3];
  if (norm3(out->principal_axis) > 0.5) memcpy(e3, out->principal_axis, sizeof e3);
  if (fabs(e3[0]) > 0.6) tmp[0] = 0, tmp[1] = 1;
  cross3(tmp, e3, e1);
  double n1 = norm3(e1);
  for (int i = 0; i < 3; ++i) e1[i] /= n1;
  cross3(e3, e1, e2);
  memcpy(out->frame, e1, sizeof e1), memcpy(out->frame + 3, e2, sizeof e2), memcpy(out->frame + 6, e3, sizeof e3);
}

tsr_status tsr_constructive_symmetry(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *subset, size_t n,
                                     const tsr_constructive_options *options, tsr_symmetry *out,
                                     tsr_constructive_stats *stats, tsr_error *err) {
  double t0 = tsr_now();
  memset(out, 0, sizeof *out);
  tsr_constructive_options o = {0};
  if (options) o = *options;
  double eps = o.tolerance > 0 ? o.tolerance : 1e-6;
  size_t max_el = o.max_elements ? o.max_elements : 4096;
  if (!subset) n = in->n_tiles;
  problem p = {.in = in};
  p.ids = NULL;
  uint32_t *ids = tsr_alloc_array(n + 1, sizeof(uint32_t));
  if (!ids) return tsr_error_set(err, TSR_ERR_MEMORY, "constructive: out of memory");
  /* the tiles with area, the composite centroid and bounds */
  double g[3] = {0, 0, 0}, diag = 0;
  size_t m = 0;
  tsr_status st = tiles_with_area(tiles, in, subset, n, ids, &m, g, &diag, err);
  if (st) {
    free(ids);
    return st;
  }
  p.n = m;
  p.ids = ids;
  p.tol = fmax(eps * diag, in->floor);
  p.o = tsr_alloc_array(m, sizeof *p.o);
  p.r = tsr_alloc_array(m, sizeof *p.r);
  p.cls = tsr_alloc_array(m, sizeof *p.cls);
  p.cls_first = tsr_calloc_array(in->n_classes + 2, sizeof *p.cls_first);
  p.by_class = tsr_alloc_array(m, sizeof *p.by_class);
  p.image = tsr_alloc_array(m, sizeof *p.image);
  p.used = tsr_alloc_array(m, 1);
  element_set es = {.max = max_el, .same_tol = fmax(1e-9, 4 * eps)};
  tsr_sym_element extra[4];
  size_t n_extra = 0, n_candidates = 0;
  const char *method = "anchor pairs";
  char cont_name[16] = "";
  if (!p.o || !p.r || !p.cls || !p.cls_first || !p.by_class || !p.image || !p.used) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "constructive: out of memory");
    goto done;
  }
  st = fill_problem(&p, tiles, g, err);
  if (st) goto done;
  anchor A = {0}, B = {0};
  int have_a = 0, have_b = 0;
  choose_anchors(&p, &A, &B, &have_a, &have_b);
  if (have_a && have_b)
    st = by_anchor_pairs(&p, &A, &B, &es, &n_candidates);
  else
    st = search_without_anchor_pair(&p, have_a ? A.v : NULL, &es, &n_candidates, extra, &n_extra, cont_name, &method);
  if (st) {
    tsr_error_set(err, st, "constructive: out of memory");
    goto done;
  }
  if (es.overflow) {
    st = tsr_error_set(err, TSR_ERR_RANGE, "constructive: more than %zu symmetries", max_el);
    goto done;
  }
  st = lay_out_result(&es, extra, n_extra, out, err);
  if (st) goto done;
  name_group(out, extra, n_extra, cont_name, eps);
  memcpy(out->centroid, g, sizeof g);
  out->diagonal = diag;
  out->tolerance = p.tol;
  out->n_candidates = n_candidates;
  principal_frame(out);
  out->time_group_s = tsr_now() - t0;
done:
  if (stats) {
    stats->n_tiles = m;
    stats->n_candidates = n_candidates;
    stats->n_tile_tests = p.tile_tests;
    stats->method = method;
    stats->time_s = tsr_now() - t0;
  }
  free(es.el);
  free(ids), free(p.o), free(p.r), free(p.cls), free(p.cls_first), free(p.by_class), free(p.image), free(p.used);
  if (st) tsr_symmetry_free(out);
  return st;
}
