/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Helpers shared by the scene writers: isometry decomposition, the encodings of the files (what a
 * reader gets back, used to measure the lossless reconstruction exactly as written; the check
 * through the hierarchy is host/hierarchy/hierarchy_check.c), the class colours and the
 * viewpoint. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/export.h"
#include "util.h"
#include "vec3.h"


void tsr_isometry_decompose(const double M[9], double R[9], int *mirrored, double aa[4], double quat[4]) {
  *mirrored = det3(M) < 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[3 * i + j] = M[3 * i + j] * ((*mirrored && j == 2) ? -1 : 1); /* R = M·diag(1,1,-1) */
  /* quaternion (Shepperd: the largest diagonal term keeps it stable) */
  double tr = R[0] + R[4] + R[8], w, x, y, z;
  if (tr > 0) {
    double s = sqrt(tr + 1) * 2;
    w = 0.25 * s, x = (R[7] - R[5]) / s, y = (R[2] - R[6]) / s, z = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    double s = sqrt(1 + R[0] - R[4] - R[8]) * 2;
    w = (R[7] - R[5]) / s, x = 0.25 * s, y = (R[1] + R[3]) / s, z = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    double s = sqrt(1 + R[4] - R[0] - R[8]) * 2;
    w = (R[2] - R[6]) / s, x = (R[1] + R[3]) / s, y = 0.25 * s, z = (R[5] + R[7]) / s;
  } else {
    double s = sqrt(1 + R[8] - R[0] - R[4]) * 2;
    w = (R[3] - R[1]) / s, x = (R[2] + R[6]) / s, y = (R[5] + R[7]) / s, z = 0.25 * s;
  }
  double n = sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  if (quat) quat[0] = x, quat[1] = y, quat[2] = z, quat[3] = w;
  if (aa) {
    double s = sqrt(x * x + y * y + z * z);
    double angle = 2 * atan2(s, w);
    if (s < 1e-300) aa[0] = 0, aa[1] = 0, aa[2] = 1, aa[3] = 0;
    else aa[0] = x / s, aa[1] = y / s, aa[2] = z / s, aa[3] = angle;
  }
}


static void quat_matrix(double x, double y, double z, double w, double R[9]) {
  double n = sqrt(x * x + y * y + z * z + w * w);
  x /= n, y /= n, z /= n, w /= n;
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

static void x3d_position(double p[3], void *user) {
  int d = *(const int *)user;
  for (int k = 0; k < 3; ++k) p[k] = tsr_round_digits(p[k], d);
}
static void x3d_transform(double M[9], double t[3], void *user) {
  int d = *(const int *)user, mirrored;
  double R[9], aa[4];
  tsr_isometry_decompose(M, R, &mirrored, aa, NULL);
  for (int k = 0; k < 4; ++k) aa[k] = tsr_round_digits(aa[k], d);
  for (int k = 0; k < 3; ++k) t[k] = tsr_round_digits(t[k], d);
  double s = sin(aa[3] / 2), n = sqrt(aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2]);
  if (n > 0) quat_matrix(aa[0] / n * s, aa[1] / n * s, aa[2] / n * s, cos(aa[3] / 2), R);
  else quat_matrix(0, 0, 0, 1, R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = R[3 * i + j] * ((mirrored && j == 2) ? -1 : 1);
}

void tsr_x3d_encoding(const int *digits, tsr_encoding *enc) {
  enc->position = x3d_position;
  enc->transform = x3d_transform;
  enc->user = (void *)digits;
  enc->whole = NULL; /* X3D writes every part as one (a Group DEF, USEd by every copy) */
  enc->part_transform = NULL; /* its parts' transforms are written as every other */
}

/* float32 rounding through a volatile store, so no optimiser can drop the conversion */
static double to_float(double x) {
  volatile float f = (float)x;
  return (double)f;
}
static void glb_position(double p[3], void *user) {
  (void)user;
  for (int k = 0; k < 3; ++k) p[k] = to_float(p[k]);
}
static void glb_transform(double M[9], double t[3], void *user) {
  (void)user;
  int mirrored;
  double R[9], q[4];
  tsr_isometry_decompose(M, R, &mirrored, NULL, q);
  for (int k = 0; k < 4; ++k) q[k] = to_float(q[k]);
  for (int k = 0; k < 3; ++k) t[k] = to_float(t[k]);
  quat_matrix(q[0], q[1], q[2], q[3], R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = R[3 * i + j] * ((mirrored && j == 2) ? -1 : 1);
}

void tsr_glb_encoding(tsr_encoding *enc) {
  enc->position = glb_position;
  enc->transform = glb_transform;
  enc->user = NULL;
  enc->whole = NULL; /* the caller sets tsr_glb_whole_meshes' flags where meshes have parts */
  enc->part_transform = NULL;
}

/* ---- presentation: class colours and the viewpoint ---------------------------------------- */

static double hash_unit(uint64_t x) { /* splitmix64 finaliser: well-spread bits for consecutive ids */
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  return (double)(x >> 11) / 9007199254740992.0;
}

void tsr_export_class_colour(uint32_t cls, int no_colors, double rgb[3]) {
  if (no_colors) {
    rgb[0] = rgb[1] = rgb[2] = 0.7;
    return;
  }
  /* saturation and value kept in a band where a headlit shape is neither washed out nor dark */
  double h = 6 * hash_unit(2 * (uint64_t)cls), s = 0.45 + 0.4 * hash_unit(2 * (uint64_t)cls + 1), v = 0.85;
  int i = (int)h % 6;
  double f = h - floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const double table[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  for (int k = 0; k < 3; ++k) rgb[k] = table[i][k];
}

double tsr_export_viewpoint(const tsr_soup *soup, double fov, double centre[3], double position[3]) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t c = 0; c < 3 * soup->n_triangles; ++c) {
    const double *p = soup->positions + 3 * (size_t)soup->triangles[c];
    for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], p[k]), hi[k] = fmax(hi[k], p[k]);
  }
  if (!soup->n_triangles) {
    centre[0] = centre[1] = centre[2] = 0;
    position[0] = position[1] = 0, position[2] = 10;
    return 0;
  }
  double r = 0;
  for (int k = 0; k < 3; ++k) centre[k] = 0.5 * (lo[k] + hi[k]), r += tsr_sq(hi[k] - lo[k]);
  r = 0.5 * sqrt(r);
  if (!(r > 0)) r = 1;
  /* the sphere of radius r seen under the half angle fov/2: distance r / sin(fov/2) */
  double dist = r / sin(0.5 * fov);
  position[0] = centre[0], position[1] = centre[1], position[2] = centre[2] + dist;
  return r;
}
