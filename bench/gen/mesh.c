/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Basic machinery of the generator: the random number generator (xoshiro256** of Blackman and
 * Vigna, seeded through splitmix64), 3x3 matrix helpers, the triangle mesh container and its
 * measures (area, signed volume, area-weighted centroid), point-to-triangle distance (Ericson,
 * Real-Time Collision Detection, 2005, Section 5.1.5), the mesh builder, and group closure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

const char *tsr_gen_strerror(int code) {
  switch (code) {
  case TSR_GEN_OK: return "success";
  case TSR_GEN_EARG: return "invalid argument";
  case TSR_GEN_ENOMEM: return "out of memory";
  case TSR_GEN_EFAIL: return "internal construction check failed";
  }
  return "unknown error";
}

/* ---- random numbers ---------------------------------------------------------------------- */
static uint64_t rotl64(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t splitmix_next(uint64_t *state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

uint64_t tsr_gen_mix_seed(uint64_t seed, uint64_t stream) {
  uint64_t state = seed ^ (stream * 0xD1B54A32D192ED03ull);
  splitmix_next(&state);
  return splitmix_next(&state);
}

void tsr_gen_rng_seed(tsr_gen_rng *r, uint64_t seed) {
  uint64_t state = seed;
  for (int i = 0; i < 4; ++i) r->s[i] = splitmix_next(&state);
}

uint64_t tsr_gen_rng_next(tsr_gen_rng *r) {
  uint64_t *s = r->s;
  uint64_t result = rotl64(s[1] * 5, 7) * 9;
  uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl64(s[3], 45);
  return result;
}

double tsr_gen_rng_uniform(tsr_gen_rng *r) { return (double)(tsr_gen_rng_next(r) >> 11) * 0x1.0p-53; }

double tsr_gen_rng_range(tsr_gen_rng *r, double lo, double hi) {
  return lo + (hi - lo) * tsr_gen_rng_uniform(r);
}

uint64_t tsr_gen_rng_below(tsr_gen_rng *r, uint64_t n) {
  if (n <= 1) return 0;
  if (n <= UINT32_MAX) {
    /* Lemire's multiply-and-shift with rejection (ACM TOMACS 2019): exactly uniform and, unlike
     * a modulo, almost never divides — the scene shuffle calls this once per triangle. */
    uint32_t bound = (uint32_t)n;
    uint64_t m = (tsr_gen_rng_next(r) >> 32) * bound;
    uint32_t low = (uint32_t)m;
    if (low < bound) {
      uint32_t threshold = (uint32_t)(0u - bound) % bound;
      while (low < threshold) {
        m = (tsr_gen_rng_next(r) >> 32) * bound;
        low = (uint32_t)m;
      }
    }
    return m >> 32;
  }
  /* Rejection of the top partial range keeps the result exactly uniform. */
  uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x;
  do x = tsr_gen_rng_next(r);
  while (x >= limit);
  return x % n;
}

void tsr_gen_rng_unit_vector(tsr_gen_rng *r, double v[3]) {
  /* Archimedes: z uniform in [-1,1] and a uniform azimuth give a uniform point on the sphere. */
  double z = tsr_gen_rng_range(r, -1.0, 1.0);
  double phi = tsr_gen_rng_range(r, 0.0, 2.0 * M_PI);
  double s = sqrt(fmax(0.0, 1.0 - z * z));
  v[0] = s * cos(phi), v[1] = s * sin(phi), v[2] = z;
}

void tsr_gen_rng_rotation(tsr_gen_rng *r, double R[9]) {
  /* Shoemake's uniform random unit quaternion (Graphics Gems III). */
  double u1 = tsr_gen_rng_uniform(r), u2 = tsr_gen_rng_uniform(r), u3 = tsr_gen_rng_uniform(r);
  double a = sqrt(1.0 - u1), b = sqrt(u1);
  double w = a * sin(2.0 * M_PI * u2), x = a * cos(2.0 * M_PI * u2);
  double y = b * sin(2.0 * M_PI * u3), z = b * cos(2.0 * M_PI * u3);
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

/* ---- matrices ---------------------------------------------------------------------------- */
void tsr_gen_mat_identity(double M[9]) {
  for (int i = 0; i < 9; ++i) M[i] = (i % 4 == 0) ? 1.0 : 0.0;
}

void tsr_gen_mat_mul(const double A[9], const double B[9], double AB[9]) {
  double r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(AB, r, sizeof r);
}

void tsr_gen_mat_vec(const double M[9], const double v[3], double Mv[3]) {
  double r[3];
  for (int i = 0; i < 3; ++i) r[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
  memcpy(Mv, r, sizeof r);
}

double tsr_gen_mat_det(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
         M[2] * (M[3] * M[7] - M[4] * M[6]);
}

void tsr_gen_mat_rotation(const double axis[3], double angle, double R[9]) {
  double len = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / len, y = axis[1] / len, z = axis[2] / len;
  double c = cos(angle), s = sin(angle), t = 1.0 - c;
  R[0] = t * x * x + c, R[1] = t * x * y - s * z, R[2] = t * x * z + s * y;
  R[3] = t * x * y + s * z, R[4] = t * y * y + c, R[5] = t * y * z - s * x;
  R[6] = t * x * z - s * y, R[7] = t * y * z + s * x, R[8] = t * z * z + c;
}

void tsr_gen_mat_reflection(const double normal[3], double M[9]) {
  double len2 = normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = (i == j ? 1.0 : 0.0) - 2.0 * normal[i] * normal[j] / len2;
}

/* ---- meshes ------------------------------------------------------------------------------ */
void tsr_gen_mesh_free(tsr_gen_mesh *m) {
  if (!m) return;
  free(m->positions);
  free(m->triangles);
  memset(m, 0, sizeof *m);
}

static void *alloc_array(size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) return NULL;
  return malloc(n * size > 0 ? n * size : 1);
}

int tsr_gen_mesh_copy(const tsr_gen_mesh *src, tsr_gen_mesh *dst) {
  memset(dst, 0, sizeof *dst);
  double *p = alloc_array(src->n_vertices, 3 * sizeof(double));
  uint32_t *t = alloc_array(src->n_triangles, 3 * sizeof(uint32_t));
  if (!p || !t) {
    free(p), free(t);
    return TSR_GEN_ENOMEM;
  }
  if (src->n_vertices) memcpy(p, src->positions, src->n_vertices * 3 * sizeof(double));
  if (src->n_triangles) memcpy(t, src->triangles, src->n_triangles * 3 * sizeof(uint32_t));
  dst->positions = p, dst->triangles = t;
  dst->n_vertices = src->n_vertices, dst->n_triangles = src->n_triangles;
  return TSR_GEN_OK;
}

int tsr_gen_mesh_append(tsr_gen_mesh *dst, const tsr_gen_mesh *src) {
  size_t nv = dst->n_vertices + src->n_vertices, nt = dst->n_triangles + src->n_triangles;
  if (nv > UINT32_MAX || nv < dst->n_vertices || nt < dst->n_triangles) return TSR_GEN_ENOMEM;
  if (nv > SIZE_MAX / (3 * sizeof(double)) || nt > SIZE_MAX / (3 * sizeof(uint32_t))) return TSR_GEN_ENOMEM;
  double *p = realloc(dst->positions, (nv ? nv : 1) * 3 * sizeof(double));
  if (!p) return TSR_GEN_ENOMEM;
  dst->positions = p;
  uint32_t *t = realloc(dst->triangles, (nt ? nt : 1) * 3 * sizeof(uint32_t));
  if (!t) return TSR_GEN_ENOMEM; /* positions grew but n_vertices did not: dst still consistent */
  dst->triangles = t;
  if (src->n_vertices) memcpy(p + 3 * dst->n_vertices, src->positions, src->n_vertices * 3 * sizeof(double));
  uint32_t offset = (uint32_t)dst->n_vertices;
  for (size_t i = 0; i < 3 * src->n_triangles; ++i) t[3 * dst->n_triangles + i] = src->triangles[i] + offset;
  dst->n_vertices = nv, dst->n_triangles = nt;
  return TSR_GEN_OK;
}

void tsr_gen_mesh_flip(tsr_gen_mesh *m) {
  for (size_t i = 0; i < m->n_triangles; ++i) {
    uint32_t *t = m->triangles + 3 * i;
    uint32_t k = t[1];
    t[1] = t[2], t[2] = k;
  }
}

void tsr_gen_mesh_transform(tsr_gen_mesh *m, const double M[9], const double t[3]) {
  for (size_t i = 0; i < m->n_vertices; ++i) {
    double *p = m->positions + 3 * i;
    tsr_gen_mat_vec(M, p, p);
    if (t) p[0] += t[0], p[1] += t[1], p[2] += t[2];
  }
  if (tsr_gen_mat_det(M) < 0) tsr_gen_mesh_flip(m);
}

static void triangle_corners(const tsr_gen_mesh *m, size_t i, const double **a, const double **b,
                             const double **c) {
  const uint32_t *t = m->triangles + 3 * i;
  *a = m->positions + 3 * (size_t)t[0];
  *b = m->positions + 3 * (size_t)t[1];
  *c = m->positions + 3 * (size_t)t[2];
}

static double triangle_area(const double *a, const double *b, const double *c) {
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

double tsr_gen_mesh_area(const tsr_gen_mesh *m) {
  double sum = 0.0;
  for (size_t i = 0; i < m->n_triangles; ++i) {
    const double *a, *b, *c;
    triangle_corners(m, i, &a, &b, &c);
    sum += triangle_area(a, b, c);
  }
  return sum;
}

double tsr_gen_mesh_volume(const tsr_gen_mesh *m) {
  double sum = 0.0;
  for (size_t i = 0; i < m->n_triangles; ++i) {
    const double *a, *b, *c;
    triangle_corners(m, i, &a, &b, &c);
    sum += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
           a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return sum / 6.0;
}

void tsr_gen_mesh_centroid(const tsr_gen_mesh *m, double c[3]) {
  double sum[3] = {0, 0, 0}, area = 0.0;
  for (size_t i = 0; i < m->n_triangles; ++i) {
    const double *p, *q, *r;
    triangle_corners(m, i, &p, &q, &r);
    double w = triangle_area(p, q, r);
    area += w;
    for (int k = 0; k < 3; ++k) sum[k] += w * (p[k] + q[k] + r[k]) / 3.0;
  }
  for (int k = 0; k < 3; ++k) c[k] = area > 0 ? sum[k] / area : 0.0;
}

void tsr_gen_mesh_center(tsr_gen_mesh *m) {
  /* Two passes: the second removes the rounding left by the first, which matters when the
   * shape sits far from the origin (the tests ask for 1e-12 x diagonal). */
  for (int pass = 0; pass < 2; ++pass) {
    double c[3];
    tsr_gen_mesh_centroid(m, c);
    for (size_t i = 0; i < m->n_vertices; ++i)
      for (int k = 0; k < 3; ++k) m->positions[3 * i + k] -= c[k];
  }
}

void tsr_gen_mesh_bounds(const tsr_gen_mesh *m, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = 0.0;
  for (size_t i = 0; i < m->n_vertices; ++i)
    for (int k = 0; k < 3; ++k) {
      double x = m->positions[3 * i + k];
      if (i == 0 || x < lo[k]) lo[k] = x;
      if (i == 0 || x > hi[k]) hi[k] = x;
    }
}

double tsr_gen_mesh_diagonal(const tsr_gen_mesh *m) {
  double lo[3], hi[3];
  tsr_gen_mesh_bounds(m, lo, hi);
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
              (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

double tsr_gen_mesh_radius(const tsr_gen_mesh *m) {
  double r2 = 0.0;
  for (size_t i = 0; i < m->n_vertices; ++i) {
    const double *p = m->positions + 3 * i;
    r2 = fmax(r2, p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  }
  return sqrt(r2);
}

/* ---- distances --------------------------------------------------------------------------- */
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

double tsr_gen_point_triangle_distance(const double p[3], const double a[3], const double b[3],
                                       const double c[3]) {
  double ab[3], ac[3], ap[3], q[3];
  for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
  double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    memcpy(q, a, sizeof q);
    goto done;
  }
  double bp[3];
  for (int k = 0; k < 3; ++k) bp[k] = p[k] - b[k];
  double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    memcpy(q, b, sizeof q);
    goto done;
  }
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double v = d1 / (d1 - d3);
    for (int k = 0; k < 3; ++k) q[k] = a[k] + v * ab[k];
    goto done;
  }
  double cp[3];
  for (int k = 0; k < 3; ++k) cp[k] = p[k] - c[k];
  double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    memcpy(q, c, sizeof q);
    goto done;
  }
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double w = d2 / (d2 - d6);
    for (int k = 0; k < 3; ++k) q[k] = a[k] + w * ac[k];
    goto done;
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (int k = 0; k < 3; ++k) q[k] = b[k] + w * (c[k] - b[k]);
    goto done;
  }
  {
    double sum = va + vb + vc;
    if (!(sum > 0)) { /* degenerate (zero-area) triangle: nearest of its three edges */
      double best = INFINITY;
      const double *e[3][2] = {{a, b}, {b, c}, {c, a}};
      for (int i = 0; i < 3; ++i) {
        double d[3], pp[3], len2 = 0, t = 0;
        for (int k = 0; k < 3; ++k) d[k] = e[i][1][k] - e[i][0][k], pp[k] = p[k] - e[i][0][k];
        len2 = dot3(d, d);
        if (len2 > 0) t = fmin(1.0, fmax(0.0, dot3(pp, d) / len2));
        double r2 = 0;
        for (int k = 0; k < 3; ++k) r2 += (pp[k] - t * d[k]) * (pp[k] - t * d[k]);
        best = fmin(best, sqrt(r2));
      }
      return best;
    }
    double v = vb / sum, w = vc / sum;
    for (int k = 0; k < 3; ++k) q[k] = a[k] + ab[k] * v + ac[k] * w;
  }
done:
  return sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
}

double tsr_gen_point_mesh_distance(const double p[3], const tsr_gen_mesh *m) {
  double best = INFINITY;
  for (size_t i = 0; i < m->n_triangles; ++i) {
    const double *a, *b, *c;
    triangle_corners(m, i, &a, &b, &c);
    best = fmin(best, tsr_gen_point_triangle_distance(p, a, b, c));
  }
  return best;
}

/* Closest points of the segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection,
 * 5.1.9: minimise over the two parameters, clamping one and re-solving the other). */
double tsr_gen_segment_segment_distance(const double p1[3], const double q1[3], const double p2[3], const double q2[3]) {
  double d1[3], d2[3], r[3];
  for (int k = 0; k < 3; ++k) d1[k] = q1[k] - p1[k], d2[k] = q2[k] - p2[k], r[k] = p1[k] - p2[k];
  double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
  double s, t;
  if (a <= 0 && e <= 0) s = t = 0;
  else if (a <= 0) s = 0, t = fmin(1, fmax(0, f / e));
  else {
    double c = dot3(d1, r);
    if (e <= 0) t = 0, s = fmin(1, fmax(0, -c / a));
    else {
      double b = dot3(d1, d2), denom = a * e - b * b;
      s = denom > 0 ? fmin(1, fmax(0, (b * f - c * e) / denom)) : 0;
      t = (b * s + f) / e;
      if (t < 0) t = 0, s = fmin(1, fmax(0, -c / a));
      else if (t > 1) t = 1, s = fmin(1, fmax(0, (b - c) / a));
    }
  }
  double d2sum = 0;
  for (int k = 0; k < 3; ++k) {
    double x = p1[k] + d1[k] * s - (p2[k] + d2[k] * t);
    d2sum += x * x;
  }
  return sqrt(d2sum);
}

/* Two disjoint triangles are closest either at a corner of one and a point of the other, or at
 * two points inside edges: the minimum of 6 point-triangle and 9 edge-edge distances. */
double tsr_gen_triangle_triangle_distance(const double *const A[3], const double *const B[3]) {
  double best = INFINITY;
  for (int i = 0; i < 3; ++i) {
    best = fmin(best, tsr_gen_point_triangle_distance(A[i], B[0], B[1], B[2]));
    best = fmin(best, tsr_gen_point_triangle_distance(B[i], A[0], A[1], A[2]));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      best = fmin(best, tsr_gen_segment_segment_distance(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3]));
  return best;
}

/* Corners of every triangle of m placed by (R, t), and their bounding boxes. */
static int placed_triangles(const tsr_gen_mesh *m, const double R[9], const double t[3], double **corners, double **boxes) {
  size_t n = m->n_triangles;
  *corners = malloc((n ? n : 1) * 9 * sizeof **corners);
  *boxes = malloc((n ? n : 1) * 6 * sizeof **boxes);
  if (!*corners || !*boxes) return TSR_GEN_ENOMEM;
  for (size_t i = 0; i < n; ++i) {
    double *c = *corners + 9 * i, *bx = *boxes + 6 * i;
    for (int k = 0; k < 3; ++k) {
      tsr_gen_mat_vec(R, m->positions + 3 * (size_t)m->triangles[3 * i + k], c + 3 * k);
      for (int j = 0; j < 3; ++j) c[3 * k + j] += t[j];
    }
    for (int j = 0; j < 3; ++j) {
      bx[j] = fmin(c[j], fmin(c[3 + j], c[6 + j]));
      bx[3 + j] = fmax(c[j], fmax(c[3 + j], c[6 + j]));
    }
  }
  return TSR_GEN_OK;
}

int tsr_gen_placed_mesh_distance(const tsr_gen_mesh *a, const double Ra[9], const double ta[3], const tsr_gen_mesh *b,
                                 const double Rb[9], const double tb[3], double cutoff, double *distance) {
  if (!a || !b || !Ra || !ta || !Rb || !tb || !distance) return TSR_GEN_EARG;
  double *ca = NULL, *ba = NULL, *cb = NULL, *bb = NULL;
  int rc = placed_triangles(a, Ra, ta, &ca, &ba);
  if (!rc) rc = placed_triangles(b, Rb, tb, &cb, &bb);
  double best = INFINITY;
  for (size_t i = 0; !rc && i < a->n_triangles; ++i)
    for (size_t j = 0; j < b->n_triangles; ++j) {
      const double *x = ba + 6 * i, *y = bb + 6 * j;
      double gap2 = 0;
      for (int k = 0; k < 3; ++k) {
        double g = fmax(0.0, fmax(y[k] - x[3 + k], x[k] - y[3 + k]));
        gap2 += g * g;
      }
      double bound = fmin(best, cutoff);
      if (gap2 > bound * bound) continue;
      const double *A[3] = {ca + 9 * i, ca + 9 * i + 3, ca + 9 * i + 6}, *B[3] = {cb + 9 * j, cb + 9 * j + 3, cb + 9 * j + 6};
      best = fmin(best, tsr_gen_triangle_triangle_distance(A, B));
    }
  free(ca), free(ba), free(cb), free(bb);
  *distance = best;
  return rc;
}

/* ---- builder ----------------------------------------------------------------------------- */
static int grow(void **p, size_t *cap, size_t need, size_t elem) {
  if (need <= *cap) return 0;
  size_t c = *cap ? *cap : 64;
  while (c < need) {
    if (c > SIZE_MAX / 2) return -1;
    c *= 2;
  }
  if (c > SIZE_MAX / elem) return -1;
  void *q = realloc(*p, c * elem);
  if (!q) return -1;
  *p = q, *cap = c;
  return 0;
}

uint32_t tsr_gen_builder_vertex(tsr_gen_builder *b, double x, double y, double z) {
  if (b->failed) return 0;
  if (b->mesh.n_vertices >= UINT32_MAX ||
      grow((void **)&b->mesh.positions, &b->vertex_capacity, b->mesh.n_vertices + 1, 3 * sizeof(double))) {
    b->failed = 1;
    return 0;
  }
  double *p = b->mesh.positions + 3 * b->mesh.n_vertices;
  p[0] = x, p[1] = y, p[2] = z;
  return (uint32_t)b->mesh.n_vertices++;
}

void tsr_gen_builder_triangle(tsr_gen_builder *b, uint32_t i, uint32_t j, uint32_t k) {
  if (b->failed) return;
  if (grow((void **)&b->mesh.triangles, &b->triangle_capacity, b->mesh.n_triangles + 1, 3 * sizeof(uint32_t))) {
    b->failed = 1;
    return;
  }
  uint32_t *t = b->mesh.triangles + 3 * b->mesh.n_triangles++;
  t[0] = i, t[1] = j, t[2] = k;
}

void tsr_gen_builder_polygon(tsr_gen_builder *b, size_t n, const uint32_t *corners) {
  if (b->failed || n < 3) return;
  if (n == 3) {
    tsr_gen_builder_triangle(b, corners[0], corners[1], corners[2]);
    return;
  }
  tsr_gen_builder_fan(b, n, corners);
}

void tsr_gen_builder_quad(tsr_gen_builder *b, uint32_t a, uint32_t c1, uint32_t c2, uint32_t d) {
  uint32_t corners[4] = {a, c1, c2, d};
  tsr_gen_builder_fan(b, 4, corners);
}

void tsr_gen_builder_fan(tsr_gen_builder *b, size_t n, const uint32_t *corners) {
  if (b->failed || n < 3) return;
  double c[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k] += b->mesh.positions[3 * (size_t)corners[i] + k];
  uint32_t centre = tsr_gen_builder_vertex(b, c[0] / (double)n, c[1] / (double)n, c[2] / (double)n);
  for (size_t i = 0; i < n; ++i) tsr_gen_builder_triangle(b, corners[i], corners[(i + 1) % n], centre);
}

int tsr_gen_builder_finish(tsr_gen_builder *b, tsr_gen_mesh *out) {
  memset(out, 0, sizeof *out);
  if (b->failed) {
    tsr_gen_builder_free(b);
    return TSR_GEN_ENOMEM;
  }
  *out = b->mesh;
  memset(b, 0, sizeof *b);
  return TSR_GEN_OK;
}

int tsr_gen_builder_finish_shape(tsr_gen_builder *b, tsr_gen_mesh *out) {
  int rc = tsr_gen_builder_finish(b, out);
  if (rc) return rc;
  if (!(tsr_gen_mesh_volume(out) > 0)) {
    tsr_gen_mesh_free(out);
    return TSR_GEN_EFAIL;
  }
  tsr_gen_mesh_center(out);
  return TSR_GEN_OK;
}

void tsr_gen_builder_free(tsr_gen_builder *b) {
  tsr_gen_mesh_free(&b->mesh);
  memset(b, 0, sizeof *b);
}

/* ---- groups ------------------------------------------------------------------------------ */
void tsr_gen_symmetry_init(tsr_gen_symmetry *sym, const char *name, int order) {
  if (!sym) return;
  memset(sym, 0, sizeof *sym);
  snprintf(sym->name, sizeof sym->name, "%s", name);
  sym->order = order;
}

void tsr_gen_symmetry_add(tsr_gen_symmetry *sym, const double M[9]) {
  if (!sym || sym->n_generators >= 4) return;
  memcpy(sym->generators[sym->n_generators++], M, 9 * sizeof(double));
}

static int same_matrix(const double A[9], const double B[9], double tol) {
  for (int i = 0; i < 9; ++i)
    if (fabs(A[i] - B[i]) > tol) return 0;
  return 1;
}

int tsr_gen_group_elements(const tsr_gen_symmetry *s, double (*elements)[9], int capacity) {
  if (!s || !elements || capacity < 1 || s->n_generators < 0 || s->n_generators > 4) return TSR_GEN_EARG;
  int n = 1;
  tsr_gen_mat_identity(elements[0]);
  /* Breadth-first closure under left multiplication by the generators: in a finite group this
   * reaches every product of generators, i.e. the whole generated group. */
  for (int i = 0; i < n; ++i)
    for (int g = 0; g < s->n_generators; ++g) {
      double h[9];
      tsr_gen_mat_mul(s->generators[g], elements[i], h);
      int known = 0;
      for (int j = 0; j < n && !known; ++j) known = same_matrix(h, elements[j], 1e-9);
      if (known) continue;
      if (n == capacity) return TSR_GEN_EARG;
      memcpy(elements[n++], h, sizeof h);
    }
  return n;
}
