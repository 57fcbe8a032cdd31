/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Convex hull of a small point set as planar polygon faces, each triangulated around its centre.
 *
 * Brute-force plane enumeration: a plane through three input points is a face plane when no
 * point lies more than the tolerance on its outer side. Coplanar points within the tolerance
 * are gathered into one face, whose corners are the 2D convex hull of those points (Andrew's
 * monotone chain, A. M. Andrew, IPL 9(5), 1979) — so a square face is one square, not two
 * triangles chosen by the order of the points, and a symmetric point set gives a mesh with the
 * same symmetry. O(n^3) plane candidates, each checked against all points with an early exit;
 * fine for the few hundred points this is meant for. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

typedef struct hull_face {
  double normal[3]; /* unit, outward */
  double offset;    /* normal . p for points p on the face */
} hull_face;

typedef struct planar_point {
  double u, v;
  uint32_t index;
} planar_point;

static int compare_planar(const void *pa, const void *pb) {
  const planar_point *a = pa, *b = pb;
  if (a->u != b->u) return a->u < b->u ? -1 : 1;
  if (a->v != b->v) return a->v < b->v ? -1 : 1;
  return 0;
}

static double cross2(const planar_point *o, const planar_point *a, const planar_point *b) {
  return (a->u - o->u) * (b->v - o->v) - (a->v - o->v) * (b->u - o->u);
}

/* Counter-clockwise strict corners of the 2D hull of pts[0..n) (sorted in place); returns the
 * count written to `corners`. Points within eps of a hull edge are not corners. */
static size_t planar_hull(planar_point *pts, size_t n, double eps, uint32_t *corners, planar_point *work) {
  qsort(pts, n, sizeof *pts, compare_planar);
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) { /* lower chain */
    while (k >= 2 && cross2(&work[k - 2], &work[k - 1], &pts[i]) <= eps) --k;
    work[k++] = pts[i];
  }
  for (size_t i = n - 1, lower = k + 1; i-- > 0;) { /* upper chain */
    while (k >= lower && cross2(&work[k - 2], &work[k - 1], &pts[i]) <= eps) --k;
    work[k++] = pts[i];
  }
  if (k > 1) --k; /* the last point repeats the first */
  for (size_t i = 0; i < k; ++i) corners[i] = work[i].index;
  return k;
}

int tsr_gen_convex_hull(const double *points, size_t n, double tolerance, tsr_gen_mesh *out) {
  if (out) memset(out, 0, sizeof *out);
  if (!points || !out || n < 4 || n > 512 || !(tolerance > 0 && tolerance <= 1e-3)) return TSR_GEN_EARG;
  double scale = 0.0;
  for (size_t i = 0; i < 3 * n; ++i) {
    if (!isfinite(points[i])) return TSR_GEN_EARG;
    scale = fmax(scale, fabs(points[i]));
  }
  if (!(scale > 0)) return TSR_GEN_EARG;
  const double tol = tolerance * scale;

  size_t face_cap = 64, n_faces = 0;
  hull_face *faces = malloc(face_cap * sizeof *faces);
  planar_point *pts = malloc(n * sizeof *pts), *work = malloc((2 * n + 1) * sizeof *work);
  uint32_t *corners = malloc(n * sizeof *corners);
  tsr_gen_builder b = {0};
  int rc = TSR_GEN_OK;
  if (!faces || !pts || !work || !corners) {
    rc = TSR_GEN_ENOMEM;
    goto done;
  }
  for (size_t i = 0; i < n; ++i)
    tsr_gen_builder_vertex(&b, points[3 * i], points[3 * i + 1], points[3 * i + 2]);

  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t k = j + 1; k < n; ++k) {
        const double *p = points + 3 * i, *q = points + 3 * j, *r = points + 3 * k;
        /* A triple on a face found already adds nothing. */
        int known = 0;
        for (size_t f = 0; f < n_faces && !known; ++f) {
          const hull_face *h = &faces[f];
          known = fabs(h->normal[0] * p[0] + h->normal[1] * p[1] + h->normal[2] * p[2] - h->offset) <= tol &&
                  fabs(h->normal[0] * q[0] + h->normal[1] * q[1] + h->normal[2] * q[2] - h->offset) <= tol &&
                  fabs(h->normal[0] * r[0] + h->normal[1] * r[1] + h->normal[2] * r[2] - h->offset) <= tol;
        }
        if (known) continue;
        double e1[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, e2[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
        double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
        /* Nearly collinear triples give planes no better than the tolerance: skip them. */
        if (!(len > tol * scale)) continue;
        for (int c = 0; c < 3; ++c) nrm[c] /= len;
        double off = nrm[0] * p[0] + nrm[1] * p[1] + nrm[2] * p[2];
        int above = 0, below = 0;
        for (size_t m = 0; m < n && !(above && below); ++m) {
          double s = nrm[0] * points[3 * m] + nrm[1] * points[3 * m + 1] + nrm[2] * points[3 * m + 2] - off;
          above |= s > tol;
          below |= s < -tol;
        }
        if (above && below) continue;
        if (!above && !below) { /* every point on one plane: a flat set has no hull */
          rc = TSR_GEN_EARG;
          goto done;
        }
        if (above) { /* all points below -n: the outward normal is -n */
          for (int c = 0; c < 3; ++c) nrm[c] = -nrm[c];
          off = -off;
        }
        if (n_faces == face_cap) {
          hull_face *bigger = realloc(faces, 2 * face_cap * sizeof *faces);
          if (!bigger) {
            rc = TSR_GEN_ENOMEM;
            goto done;
          }
          faces = bigger, face_cap *= 2;
        }
        hull_face *h = &faces[n_faces++];
        memcpy(h->normal, nrm, sizeof nrm);
        h->offset = off;

        /* The face polygon: 2D hull of the points on the plane, in a basis (u, v) with
         * u x v = outward normal, so counter-clockwise in (u, v) is counter-clockwise from
         * outside. */
        double u[3], helper[3] = {0, 0, 0};
        int smallest = fabs(nrm[0]) < fabs(nrm[1]) ? (fabs(nrm[0]) < fabs(nrm[2]) ? 0 : 2) : (fabs(nrm[1]) < fabs(nrm[2]) ? 1 : 2);
        helper[smallest] = 1.0;
        u[0] = helper[1] * nrm[2] - helper[2] * nrm[1];
        u[1] = helper[2] * nrm[0] - helper[0] * nrm[2];
        u[2] = helper[0] * nrm[1] - helper[1] * nrm[0];
        double ulen = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int c = 0; c < 3; ++c) u[c] /= ulen;
        double v[3] = {nrm[1] * u[2] - nrm[2] * u[1], nrm[2] * u[0] - nrm[0] * u[2], nrm[0] * u[1] - nrm[1] * u[0]};
        size_t on = 0;
        for (size_t m = 0; m < n; ++m) {
          const double *s = points + 3 * m;
          if (fabs(nrm[0] * s[0] + nrm[1] * s[1] + nrm[2] * s[2] - off) > tol) continue;
          pts[on].u = u[0] * s[0] + u[1] * s[1] + u[2] * s[2];
          pts[on].v = v[0] * s[0] + v[1] * s[1] + v[2] * s[2];
          pts[on].index = (uint32_t)m;
          ++on;
        }
        size_t nc = planar_hull(pts, on, tol * scale, corners, work);
        if (nc < 3) {
          rc = TSR_GEN_EFAIL;
          goto done;
        }
        tsr_gen_builder_polygon(&b, nc, corners);
      }
  if (n_faces < 4) rc = TSR_GEN_EARG;

done:
  free(faces), free(pts), free(work), free(corners);
  if (rc) {
    tsr_gen_builder_free(&b);
    return rc;
  }
  rc = tsr_gen_builder_finish(&b, out);
  if (!rc && !(tsr_gen_mesh_volume(out) > 0)) {
    tsr_gen_mesh_free(out);
    rc = TSR_GEN_EFAIL;
  }
  return rc;
}
