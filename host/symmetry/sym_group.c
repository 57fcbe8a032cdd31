/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Isometries as group elements (thesis §3.1.3: axis and angle of direct and indirect vector
 * isometries; §3.1.5 symmetry groups): classification of a matrix, closure of a set of
 * verified elements under composition, and the Schoenflies name of the result (the standard
 * classification of the finite point groups; e.g. Cotton, "Chemical Applications of Group
 * Theory", ch. 3). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sym_group.h"
#include "util.h"

double tsr_sym_det(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

void tsr_sym_mul(const double A[9], const double B[9], double C[9]) {
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(C, T, sizeof T);
}

void tsr_sym_rotation(const double axis[3], double angle, double R[9]) {
  double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = cos(angle), s = sin(angle), t = 1 - c;
  R[0] = t * x * x + c, R[1] = t * x * y - s * z, R[2] = t * x * z + s * y;
  R[3] = t * x * y + s * z, R[4] = t * y * y + c, R[5] = t * y * z - s * x;
  R[6] = t * x * z - s * y, R[7] = t * y * z + s * x, R[8] = t * z * z + c;
}

void tsr_sym_mirror(const double normal[3], double M[9]) {
  double n = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  double u[3] = {normal[0] / n, normal[1] / n, normal[2] / n};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = (i == j) - 2 * u[i] * u[j];
}

void tsr_sym_rotoreflection(const double axis[3], double angle, double M[9]) {
  double R[9], S[9];
  tsr_sym_rotation(axis, angle, R);
  tsr_sym_mirror(axis, S);
  tsr_sym_mul(S, R, M);
}

/* power/fold ≈ x in [0,1) within tol, fold <= 100000 (continued fractions). */
static void rational(double x, double tol, int *power, int *fold) {
  *power = 0, *fold = 0;
  if (x < tol || x > 1 - tol) {
    *power = 0, *fold = 1;
    return;
  }
  long h0 = 0, h1 = 1, k0 = 1, k1 = 0;
  double r = x;
  for (int it = 0; it < 40; ++it) {
    long a = (long)floor(r);
    long h2 = a * h1 + h0, k2 = a * k1 + k0;
    if (k2 > 100000) break;
    h0 = h1, h1 = h2, k0 = k1, k1 = k2;
    if (fabs((double)h1 / (double)k1 - x) < tol) {
      *power = (int)h1, *fold = (int)k1;
      return;
    }
    double frac = r - (double)a;
    if (frac < 1e-15) break;
    r = 1.0 / frac;
  }
}

static int canonical_axis(double a[3]) {
  for (int k = 0; k < 3; ++k)
    if (fabs(a[k]) > 1e-9) {
      if (a[k] < 0) {
        a[0] = -a[0], a[1] = -a[1], a[2] = -a[2];
        return 1;
      }
      return 0;
    }
  return 0;
}

void tsr_sym_classify(const double M[9], tsr_sym_element *e) { tsr_sym_classify_tol(M, 1e-8, e); }

void tsr_sym_classify_tol(const double M[9], double tol, tsr_sym_element *e) {
  memset(e, 0, sizeof *e);
  memcpy(e->matrix, M, 9 * sizeof(double));
  int improper = tsr_sym_det(M) < 0;
  double Q[9];
  for (int i = 0; i < 9; ++i) Q[i] = improper ? -M[i] : M[i];
  double c = 0.5 * (Q[0] + Q[4] + Q[8] - 1);
  c = c > 1 ? 1 : (c < -1 ? -1 : c);
  double axis[3] = {Q[7] - Q[5], Q[2] - Q[6], Q[3] - Q[1]};
  double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  /* atan2 of (sin, cos): acos alone loses half the digits near 0 and π */
  double b = atan2(0.5 * an, c);
  if (b > 1e-7 && an > 1e-7 * 2) {
    for (int k = 0; k < 3; ++k) axis[k] /= an;
    /* near π the antisymmetric part is small: take the axis from Q + I, signed by it */
    if (b > M_PI - 1e-3) {
      double S[9];
      for (int i = 0; i < 9; ++i) S[i] = 0.5 * (Q[i] + Q[i % 3 * 3 + i / 3]) + (i % 4 == 0 ? 1 : 0);
      int best = 0;
      for (int j = 1; j < 3; ++j)
        if (S[4 * j] > S[4 * best]) best = j;
      double u[3] = {S[3 * best], S[3 * best + 1], S[3 * best + 2]};
      double un = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      double sgn = (u[0] * axis[0] + u[1] * axis[1] + u[2] * axis[2]) < 0 ? -1 : 1;
      for (int k = 0; k < 3; ++k) axis[k] = sgn * u[k] / un;
    }
  } else if (b > 1e-7) { /* b ≈ π exactly: symmetric Q, axis from Q + I */
    double S[9];
    for (int i = 0; i < 9; ++i) S[i] = Q[i] + (i % 4 == 0 ? 1 : 0);
    int best = 0;
    for (int j = 1; j < 3; ++j)
      if (S[4 * j] > S[4 * best]) best = j;
    double un = sqrt(S[3 * best] * S[3 * best] + S[3 * best + 1] * S[3 * best + 1] + S[3 * best + 2] * S[3 * best + 2]);
    for (int k = 0; k < 3; ++k) axis[k] = S[3 * best + k] / un;
  } else {
    axis[0] = 0, axis[1] = 0, axis[2] = 1;
  }
  double angle; /* of the element: rotation angle, or rotoreflection angle α = π + b */
  /* b within the matching tolerance (tol turns) of 0 or π is the identity / inversion / mirror:
   * products of elements measured on a rounded shape carry angles off by about the tolerance */
  double snap = fmax(1e-7, 2 * M_PI * tol);
  if (!improper) {
    if (b <= snap) {
      e->kind = TSR_SYM_IDENTITY;
      e->fold = 1;
      return;
    }
    e->kind = TSR_SYM_ROTATION;
    angle = b;
  } else {
    if (b <= snap) {
      e->kind = TSR_SYM_INVERSION;
      e->angle = M_PI;
      e->fold = 2, e->power = 1;
      return;
    }
    angle = M_PI + b;
    if (fabs(b - M_PI) < snap) {
      e->kind = TSR_SYM_MIRROR;
      canonical_axis(axis);
      memcpy(e->axis, axis, sizeof axis);
      e->fold = 1;
      return;
    }
    e->kind = TSR_SYM_ROTOREFLECTION;
  }
  if (canonical_axis(axis)) angle = 2 * M_PI - angle;
  angle = fmod(angle, 2 * M_PI);
  if (angle < 0) angle += 2 * M_PI;
  memcpy(e->axis, axis, sizeof axis);
  e->angle = angle;
  rational(angle / (2 * M_PI), tol, &e->power, &e->fold);
}

int tsr_sym_equal(const double A[9], const double B[9], double tol) {
  for (int i = 0; i < 9; ++i)
    if (fabs(A[i] - B[i]) > tol) return 0;
  return 1;
}

void tsr_sym_reorthonormalize(double M[9]) {
  double d = tsr_sym_det(M);
  double inv_t[9] = {(M[4] * M[8] - M[5] * M[7]) / d, (M[5] * M[6] - M[3] * M[8]) / d, (M[3] * M[7] - M[4] * M[6]) / d,
                     (M[2] * M[7] - M[1] * M[8]) / d, (M[0] * M[8] - M[2] * M[6]) / d, (M[1] * M[6] - M[0] * M[7]) / d,
                     (M[1] * M[5] - M[2] * M[4]) / d, (M[2] * M[3] - M[0] * M[5]) / d, (M[0] * M[4] - M[1] * M[3]) / d};
  for (int i = 0; i < 9; ++i) M[i] = 0.5 * (M[i] + inv_t[i]);
}

tsr_status tsr_sym_close(tsr_sym_element **elements, size_t *n, size_t *cap, size_t max_elements, size_t n_generators,
                         const size_t *generators, tsr_sym_verify_fn verify, void *user, int stop_on_failure,
                         double same_tol, int *closed, tsr_error *err) {
  *closed = 1;
  double G[64][9];
  size_t ng = n_generators < 64 ? n_generators : 64;
  for (size_t g = 0; g < ng; ++g) memcpy(G[g], (*elements)[generators[g]].matrix, sizeof G[g]);
  for (size_t i = 0; i < *n; ++i) {
    for (size_t g = 0; g < ng; ++g) {
      double P[9];
      tsr_sym_mul((*elements)[i].matrix, G[g], P);
      tsr_sym_reorthonormalize(P);
      int known = 0;
      for (size_t k = 0; k < *n && !known; ++k) known = tsr_sym_equal((*elements)[k].matrix, P, same_tol);
      if (known) continue;
      if (*n >= max_elements) {
        *closed = 0;
        return TSR_OK;
      }
      double dist = 0;
      if (!verify(P, &dist, user)) {
        *closed = 0;
        if (stop_on_failure) return TSR_OK;
        continue;
      }
      for (size_t k = 0; k < *n && !known; ++k) known = tsr_sym_equal((*elements)[k].matrix, P, same_tol);
      if (known) continue; /* refined onto an element already listed */
      if (tsr_grow((void **)elements, cap, *n + 1, sizeof **elements))
        return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory closing a symmetry group");
      tsr_sym_classify_tol(P, same_tol / (2 * M_PI) > 1e-8 ? same_tol / (2 * M_PI) : 1e-8, &(*elements)[*n]);
      (*elements)[*n].distance = dist;
      ++*n;
    }
  }
  return TSR_OK;
}

/* ---- naming ---------------------------------------------------------------------------- */
typedef struct {
  double axis[3];
  int order;      /* highest fold of a rotation about it */
  int rotoref;    /* highest fold n of a rotoreflection S_n about it (angle 2π/n) */
} axis_info;

/* Least common multiple of two folds on one axis. Elements classified under a loose
 * tolerance can carry folds that no finite cyclic group holds together (25 and 138695382
 * on a finely tessellated round tile); their lcm would overflow and means nothing, so past
 * TSR_FOLD_LCM_CAP the larger fold is kept instead. */
#define TSR_FOLD_LCM_CAP 100000
static int lcm(int a, int b) {
  long long x = a, y = b;
  while (y) {
    long long t = x % y;
    x = y, y = t;
  }
  if (!x) return 0;
  long long l = (long long)a / x * b;
  return l > TSR_FOLD_LCM_CAP ? (a > b ? a : b) : (int)l;
}

int tsr_schoenflies_order(const char *name) {
  if (!strcmp(name, "C1")) return 1;
  if (!strcmp(name, "Cs") || !strcmp(name, "Ci")) return 2;
  if (!strcmp(name, "T")) return 12;
  if (!strcmp(name, "Td") || !strcmp(name, "Th") || !strcmp(name, "O")) return 24;
  if (!strcmp(name, "Oh")) return 48;
  if (!strcmp(name, "I")) return 60;
  if (!strcmp(name, "Ih")) return 120;
  if (strstr(name, "inf") || !strcmp(name, "K") || !strcmp(name, "Kh")) return 0;
  int n = 0;
  char suffix[8] = "";
  if (name[0] == 'S' && sscanf(name + 1, "%d", &n) == 1) return n;
  if ((name[0] == 'C' || name[0] == 'D') && sscanf(name + 1, "%d%7s", &n, suffix) >= 1) {
    if (name[0] == 'C') return suffix[0] ? 2 * n : n;
    return suffix[0] ? 4 * n : 2 * n;
  }
  return -1;
}

int tsr_symmetry_name(const tsr_sym_element *el, size_t n, char name[16], double principal[3]) {
  return tsr_symmetry_name_tol(el, n, 1e-6, name, principal);
}

int tsr_symmetry_name_tol(const tsr_sym_element *el, size_t n, double tol, char name[16], double principal[3]) {
  double same = 1 - 0.5 * tol * tol; /* cosine of the angle under which two axes are one */
  axis_info axes[512];
  int na = 0, mirrors = 0, inversion = 0;
  double mirror_normals[512][3];
  int nm = 0;
  for (size_t i = 0; i < n; ++i) {
    const tsr_sym_element *e = &el[i];
    if (e->kind == TSR_SYM_INVERSION) inversion = 1;
    if (e->kind == TSR_SYM_MIRROR) {
      ++mirrors;
      if (nm < 512) memcpy(mirror_normals[nm++], e->axis, 3 * sizeof(double));
    }
    if (e->kind != TSR_SYM_ROTATION && e->kind != TSR_SYM_ROTOREFLECTION) continue;
    int k = -1;
    for (int j = 0; j < na; ++j)
      if (fabs(axes[j].axis[0] * e->axis[0] + axes[j].axis[1] * e->axis[1] + axes[j].axis[2] * e->axis[2]) > same) k = j;
    if (k < 0) {
      if (na == 512) continue;
      k = na++;
      memcpy(axes[k].axis, e->axis, 3 * sizeof(double));
      axes[k].order = 1, axes[k].rotoref = 0;
    }
    if (e->kind == TSR_SYM_ROTATION && e->fold > 0) axes[k].order = lcm(axes[k].order, e->fold);
    if (e->kind == TSR_SYM_ROTOREFLECTION && e->fold > axes[k].rotoref) axes[k].rotoref = e->fold;
  }
  int high = 0, has5 = 0, has4 = 0;
  for (int j = 0; j < na; ++j) {
    if (axes[j].order >= 3) ++high;
    if (axes[j].order % 5 == 0) has5 = 1;
    if (axes[j].order % 4 == 0) has4 = 1;
  }
  int improper = mirrors || inversion;
  for (int j = 0; j < na; ++j) improper |= axes[j].rotoref > 0;
  if (principal) principal[0] = principal[1] = principal[2] = 0;
  if (high >= 2) {
    if (has5) snprintf(name, 16, "%s", improper ? "Ih" : "I");
    else if (has4) snprintf(name, 16, "%s", improper ? "Oh" : "O");
    else snprintf(name, 16, "%s", inversion ? "Th" : (mirrors ? "Td" : "T"));
    for (int j = 0; j < na && principal; ++j)
      if (axes[j].order == (has5 ? 5 : has4 ? 4 : 3) || (has5 && axes[j].order % 5 == 0)) {
        memcpy(principal, axes[j].axis, 3 * sizeof(double));
        break;
      }
    return tsr_schoenflies_order(name);
  }
  /* principal axis: highest order; among equals prefer one carrying a rotoreflection S_2n */
  int p = -1;
  for (int j = 0; j < na; ++j) {
    if (axes[j].order < 2) continue;
    if (p < 0 || axes[j].order > axes[p].order ||
        (axes[j].order == axes[p].order && axes[j].rotoref == 2 * axes[j].order && axes[p].rotoref != 2 * axes[p].order))
      p = j;
  }
  if (p < 0) {
    snprintf(name, 16, "%s", mirrors ? "Cs" : (inversion ? "Ci" : "C1"));
    if (principal && mirrors) memcpy(principal, mirror_normals[0], 3 * sizeof(double));
    return tsr_schoenflies_order(name);
  }
  const double *a = axes[p].axis;
  int order = axes[p].order, perp_c2 = 0, sigma_h = 0, sigma_v = 0;
  for (int j = 0; j < na; ++j)
    if (j != p && axes[j].order % 2 == 0 && fabs(axes[j].axis[0] * a[0] + axes[j].axis[1] * a[1] + axes[j].axis[2] * a[2]) < tol)
      ++perp_c2;
  for (int j = 0; j < nm; ++j) {
    double d = fabs(mirror_normals[j][0] * a[0] + mirror_normals[j][1] * a[1] + mirror_normals[j][2] * a[2]);
    if (d > same) sigma_h = 1;
    else if (d < tol) ++sigma_v;
  }
  if (principal) memcpy(principal, a, 3 * sizeof(double));
  if (perp_c2 > 0)
    snprintf(name, 16, "D%d%s", order, sigma_h ? "h" : (sigma_v ? "d" : ""));
  else if (sigma_h)
    snprintf(name, 16, "C%dh", order);
  else if (sigma_v)
    snprintf(name, 16, "C%dv", order);
  else if (axes[p].rotoref == 2 * order)
    snprintf(name, 16, "S%d", 2 * order);
  else
    snprintf(name, 16, "C%d", order);
  return tsr_schoenflies_order(name);
}
