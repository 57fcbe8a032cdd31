/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Polygon triangulation by ear clipping.
 *
 * Method: G. H. Meisters, "Polygons have ears", American Mathematical Monthly 82(6),
 * 648-651 (1975) — every simple polygon with more than three corners has two
 * non-overlapping ears, so repeatedly cutting off an ear triangulates it — implemented as in
 * D. Eberly, "Triangulation by Ear Clipping" (Geometric Tools, 2002, rev. 2015): only reflex
 * corners can lie inside a candidate ear, so only they are tested, and a corner's convexity
 * changes only when a neighbour is clipped. The polygon is first projected on the plane of its
 * Newell normal (M. E. Newell's method; see F. Tampieri, "Newell's Method for Computing the
 * Plane Equation of a Polygon", Graphics Gems III, 1992), dropping the normal's dominant axis,
 * which is exact for planar polygons and a sensible least-squares plane for slightly
 * non-planar ones.
 *
 * Choices:
 * - The ear search starts at corner 1 and, after each clip, continues at the corner after the
 *   ear, always emitting (prev, ear, next). On a convex polygon every candidate is an ear, so
 *   the output is exactly the fan from corner 0: (0,1,2), (0,2,3), ...
 * - Flat corners (collinear with their neighbours) are never ears and count as blockers, and a
 *   blocker on an ear's boundary rejects it (inclusive test), so no zero-area ear is cut while a
 *   proper one exists. A blocker at the same position as one of the ear's corners (the two
 *   copies of a bridge vertex) does not block.
 * - When no ear exists (self-intersecting, degenerate or zero-area polygon) or the work spent
 *   exceeds a budget linear in n (a pathological polygon with many reflex corners in a hostile
 *   file must not cost O(n^3)), what is left is finished with a fan. Every input therefore
 *   terminates with n-2 triangles and every corner sequence is kept. */
#include "triangulate.h"

#include <math.h>
#include <stdlib.h>

#include "util.h"

enum { CORNER_CONVEX = 0, CORNER_REFLEX = 1, CORNER_CLIPPED = 2 };

/* Ear tests allowed per corner before giving up on the ear search (see above). Generous:
 * real polygons need a handful per corner. */
enum { WORK_PER_CORNER = 1024 };

void tsr_triangulator_free(tsr_triangulator *t) {
  if (!t) return;
  free(t->uv);
  free(t->prev);
  free(t->next);
  free(t->reflex);
  free(t->state);
  memset(t, 0, sizeof *t);
}

static int reserve(tsr_triangulator *t, size_t n) {
  if (n <= t->capacity) return 0;
  if (n > UINT32_MAX) return -1;
  size_t cap = t->capacity ? t->capacity : 64;
  while (cap < n) cap *= 2;
  if (cap > UINT32_MAX) cap = UINT32_MAX;
  double *uv = tsr_alloc_array(cap, 2 * sizeof(double));
  uint32_t *prev = tsr_alloc_array(cap, sizeof(uint32_t));
  uint32_t *next = tsr_alloc_array(cap, sizeof(uint32_t));
  uint32_t *reflex = tsr_alloc_array(cap, 3 * sizeof(uint32_t));
  unsigned char *state = tsr_alloc_array(cap, 1);
  if (!uv || !prev || !next || !reflex || !state) {
    free(uv), free(prev), free(next), free(reflex), free(state);
    return -1;
  }
  tsr_triangulator_free(t);
  t->uv = uv, t->prev = prev, t->next = next, t->reflex = reflex, t->state = state;
  t->capacity = cap;
  return 0;
}

/* Twice the signed area of the 2-D triangle (a, b, c): > 0 when counter-clockwise. */
static inline double orient(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static inline int same_point(const double *a, const double *b) { return a[0] == b[0] && a[1] == b[1]; }

typedef struct ear_state {
  tsr_triangulator *t;
  size_t n_reflex;      /* entries in t->reflex, live or not */
  size_t n_live_reflex; /* entries whose corner is still CORNER_REFLEX */
  size_t work;
} ear_state;

static int corner_state(const tsr_triangulator *t, uint32_t i) {
  const double *uv = t->uv;
  return orient(uv + 2 * t->prev[i], uv + 2 * i, uv + 2 * t->next[i]) > 0 ? CORNER_CONVEX : CORNER_REFLEX;
}

/* Recomputes corner i's convexity after a neighbour was clipped. */
static void reclassify(ear_state *es, uint32_t i) {
  tsr_triangulator *t = es->t;
  int now = corner_state(t, i);
  if (now == t->state[i]) return;
  if (t->state[i] == CORNER_REFLEX) {
    es->n_live_reflex--; /* its entry in the list is now dead; pruned lazily */
  } else {
    /* convex -> reflex happens only through rounding or on non-simple polygons; the list has
     * room for n initial entries plus two per clip */
    t->reflex[es->n_reflex++] = i;
    es->n_live_reflex++;
  }
  t->state[i] = (unsigned char)now;
}

static void prune_reflex_list(ear_state *es) {
  tsr_triangulator *t = es->t;
  size_t w = 0;
  for (size_t r = 0; r < es->n_reflex; ++r)
    if (t->state[t->reflex[r]] == CORNER_REFLEX) t->reflex[w++] = t->reflex[r];
  es->n_reflex = w;
}

static int is_ear(ear_state *es, uint32_t v) {
  tsr_triangulator *t = es->t;
  if (t->state[v] != CORNER_CONVEX) return 0;
  uint32_t ia = t->prev[v], ic = t->next[v];
  const double *a = t->uv + 2 * ia, *b = t->uv + 2 * v, *c = t->uv + 2 * ic;
  if (es->n_reflex > 2 * es->n_live_reflex + 16) prune_reflex_list(es);
  for (size_t r = 0; r < es->n_reflex; ++r) {
    uint32_t k = t->reflex[r];
    if (t->state[k] != CORNER_REFLEX || k == ia || k == ic) continue;
    es->work++;
    const double *p = t->uv + 2 * k;
    if (orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0 && !same_point(p, a) &&
        !same_point(p, b) && !same_point(p, c))
      return 0;
  }
  return 1;
}

int tsr_triangulate(tsr_triangulator *t, const double *positions, const uint32_t *corners, size_t n,
                    uint32_t *out) {
  if (n < 3) return 0;
  if (n == 3) {
    out[0] = 0, out[1] = 1, out[2] = 2;
    return 0;
  }
  if (reserve(t, n)) return -1;
#define CORNER(i) (positions + 3 * (corners ? (size_t)corners[i] : (size_t)(i)))
  /* Newell normal, relative to corner 0 to limit cancellation far from the origin. */
  const double *origin = CORNER(0);
  double normal[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const double *p = CORNER(i), *q = CORNER(i + 1 < n ? i + 1 : 0);
    double px = p[0] - origin[0], py = p[1] - origin[1], pz = p[2] - origin[2];
    double qx = q[0] - origin[0], qy = q[1] - origin[1], qz = q[2] - origin[2];
    normal[0] += (py - qy) * (pz + qz);
    normal[1] += (pz - qz) * (px + qx);
    normal[2] += (px - qx) * (py + qy);
  }
  /* Drop the dominant axis; the remaining two are taken in cyclic order so that the
   * projection keeps the orientation given by that normal component's sign. */
  int drop = 2;
  if (fabs(normal[0]) > fabs(normal[1]) && fabs(normal[0]) > fabs(normal[2])) drop = 0;
  else if (fabs(normal[1]) > fabs(normal[2])) drop = 1;
  int ku = (drop + 1) % 3, kv = (drop + 2) % 3;
  double flip = normal[drop] < 0 ? -1.0 : 1.0; /* make the polygon counter-clockwise */
  for (size_t i = 0; i < n; ++i) {
    const double *p = CORNER(i);
    t->uv[2 * i] = flip * (p[ku] - origin[ku]);
    t->uv[2 * i + 1] = p[kv] - origin[kv];
  }
#undef CORNER
  uint32_t m = (uint32_t)n;
  for (uint32_t i = 0; i < m; ++i) {
    t->prev[i] = i ? i - 1 : m - 1;
    t->next[i] = i + 1 < m ? i + 1 : 0;
  }
  ear_state es = {t, 0, 0, 0};
  for (uint32_t i = 0; i < m; ++i) {
    t->state[i] = (unsigned char)corner_state(t, i);
    if (t->state[i] == CORNER_REFLEX) t->reflex[es.n_reflex++] = i;
  }
  es.n_live_reflex = es.n_reflex;

  size_t budget = (size_t)WORK_PER_CORNER * n;
  size_t remaining = n, fails = 0, k = 0;
  uint32_t v = 1;
  while (remaining > 3 && fails < remaining && es.work < budget) {
    es.work++;
    if (is_ear(&es, v)) {
      uint32_t a = t->prev[v], c = t->next[v];
      out[k++] = a, out[k++] = v, out[k++] = c;
      t->state[v] = CORNER_CLIPPED;
      t->next[a] = c;
      t->prev[c] = a;
      remaining--;
      reclassify(&es, a);
      reclassify(&es, c);
      v = c;
      fails = 0;
    } else {
      v = t->next[v];
      fails++;
    }
  }
  /* The last triangle, or a fan over what is left when no ear could be found. */
  uint32_t anchor = t->prev[v];
  for (uint32_t b = t->next[anchor]; t->next[b] != anchor; b = t->next[b]) {
    out[k++] = anchor, out[k++] = b, out[k++] = t->next[b];
  }
  return 0;
}
