/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Exact segment–segment and triangle–triangle distances, for the neighbourhood graph (thesis
 * §8.1). The triangle–triangle distance follows the classic decomposition (e.g. Ericson,
 * "Real-Time Collision Detection", §5.1.9 and §5.2.x; Larsen et al. 1999 for the argument):
 * two closed triangles either intersect — then some edge of one meets the other, which a
 * sign test of tetrahedron volumes detects — or their closest pair involves a corner of one
 * and the face of the other, or an edge of each. So the distance is 0 on intersection, else
 * the minimum of the 6 corner–triangle distances (tsr_point_triangle_distance, tessera/
 * distance.h) and the 9 edge–edge distances. Coplanar overlaps are found by those distances
 * too (an overlap puts a corner inside the other triangle or makes two edges cross, distance
 * 0), so the sign test only has to be right in the generic case. */
#include <math.h>
#include <string.h>

#include "tessera/distance.h"
#include "tessera/scene.h"
#include "vec3.h"

static void sub3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[0] - b[0], c[1] = a[1] - b[1], c[2] = a[2] - b[2];
}
static double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
static void lerp3(const double a[3], const double d[3], double s, double out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = a[k] + s * d[k];
}

/* distance from point p to segment ab (closest point into c) */
static double point_segment(const double p[3], const double a[3], const double b[3], double c[3]) {
  double d[3], r[3];
  sub3(b, a, d);
  sub3(p, a, r);
  double dd = dot3(d, d), s = dd > 0 ? clamp01(dot3(r, d) / dd) : 0;
  lerp3(a, d, s, c);
  return dist3(p, c);
}

double tsr_segment_segment_distance(const double p0[3], const double p1[3], const double q0[3], const double q1[3],
                                    double cp[3], double cq[3]) {
  double d1[3], d2[3], r[3], bp[3], bq[3];
  sub3(p1, p0, d1);
  sub3(q1, q0, d2);
  sub3(p0, q0, r);
  double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
  double best;
  if (a > 0 && e > 0) {
    double c = dot3(d1, r), b = dot3(d1, d2), denom = a * e - b * b;
    double s = denom > 0 ? clamp01((b * f - c * e) / denom) : 0, t = (b * s + f) / e;
    if (t < 0)
      t = 0, s = clamp01(-c / a);
    else if (t > 1)
      t = 1, s = clamp01((b - c) / a);
    lerp3(p0, d1, s, bp);
    lerp3(q0, d2, t, bq);
    best = dist3(bp, bq);
  } else {
    best = INFINITY;
  }
  /* the four end points against the other segment: exact for points and parallel segments,
     and a guard against the cancellation in denom for nearly parallel ones */
  double c[3];
  double d = point_segment(p0, q0, q1, c);
  if (d < best) best = d, memcpy(bp, p0, sizeof bp), memcpy(bq, c, sizeof bq);
  d = point_segment(p1, q0, q1, c);
  if (d < best) best = d, memcpy(bp, p1, sizeof bp), memcpy(bq, c, sizeof bq);
  d = point_segment(q0, p0, p1, c);
  if (d < best) best = d, memcpy(bp, c, sizeof bp), memcpy(bq, q0, sizeof bq);
  d = point_segment(q1, p0, p1, c);
  if (d < best) best = d, memcpy(bp, c, sizeof bp), memcpy(bq, q1, sizeof bq);
  if (cp) memcpy(cp, bp, sizeof bp);
  if (cq) memcpy(cq, bq, sizeof bq);
  return best;
}

/* 6 x the signed volume of the tetrahedron (a, b, c, d) */
static double orient(const double a[3], const double b[3], const double c[3], const double d[3]) {
  double u[3], v[3], w[3];
  sub3(b, a, u);
  sub3(c, a, v);
  sub3(d, a, w);
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* Whether segment pq crosses triangle abc (generic position; boundary cases may go either way,
   they are at distance ~0 and found by the distances). On a crossing, x = the crossing point. */
static int segment_crosses(const double p[3], const double q[3], const double a[3], const double b[3], const double c[3],
                           double x[3]) {
  double op = orient(a, b, c, p), oq = orient(a, b, c, q);
  if ((op > 0 && oq > 0) || (op < 0 && oq < 0) || (op == 0 && oq == 0)) return 0;
  double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  if (!((s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0))) return 0;
  double s = op / (op - oq), d[3];
  sub3(q, p, d);
  lerp3(p, d, s, x);
  /* nearly coplanar configurations give signs of rounding noise: accept the crossing only when
     the point found lies on both (within rounding of their size); otherwise the distances
     decide */
  double scale = dist3(p, q) + dist3(a, b) + dist3(a, c) + dist3(b, c);
  double eps = 1e-12 * scale;
  double on_seg[3];
  return point_segment(x, p, q, on_seg) <= eps && tsr_point_triangle_distance(x, a, b, c, NULL) <= eps;
}

double tsr_triangle_triangle_distance(const double a[9], const double b[9], double cp[3], double cq[3]) {
  const double *A[3] = {a, a + 3, a + 6}, *B[3] = {b, b + 3, b + 6};
  double x[3];
  for (int e = 0; e < 3; ++e) {
    if (segment_crosses(A[e], A[(e + 1) % 3], B[0], B[1], B[2], x) ||
        segment_crosses(B[e], B[(e + 1) % 3], A[0], A[1], A[2], x)) {
      if (cp) memcpy(cp, x, sizeof x);
      if (cq) memcpy(cq, x, sizeof x);
      return 0;
    }
  }
  double best = INFINITY, bp[3] = {0, 0, 0}, bq[3] = {0, 0, 0}, c[3], c2[3];
  for (int k = 0; k < 3; ++k) {
    double d = tsr_point_triangle_distance(A[k], B[0], B[1], B[2], c);
    if (d < best) best = d, memcpy(bp, A[k], sizeof bp), memcpy(bq, c, sizeof bq);
    d = tsr_point_triangle_distance(B[k], A[0], A[1], A[2], c);
    if (d < best) best = d, memcpy(bp, c, sizeof bp), memcpy(bq, B[k], sizeof bq);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = tsr_segment_segment_distance(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3], c, c2);
      if (d < best) best = d, memcpy(bp, c, sizeof bp), memcpy(bq, c2, sizeof bq);
    }
  if (cp) memcpy(cp, bp, sizeof bp);
  if (cq) memcpy(cq, bq, sizeof bq);
  return best;
}
