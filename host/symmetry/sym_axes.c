/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Candidate symmetry axes (thesis §4.4.1): the axes of the symmetries of a shape zero the
 * gradient of every moment function M^{2p} (Theorem 8). The thesis refines an icosahedron
 * where |∇M|² is small and then descends; here the sphere is sampled once on a geodesic grid
 * (icosahedron refined 4 times), every local minimum of |∇M|² over the grid seeds Newton's
 * method on the sphere for the critical points of the degree-2p polynomial G_p that equals
 * M^{2p} on the unit sphere (exact analytic gradient and Hessian, so the axis is found to
 * the precision of the coefficients), and duplicates are merged. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "poly3.h"
#include "sym_axes.h"
#include "tessera/moments.h"
#include "util.h"
#include "vec3.h"

/* ---- geodesic grids ------------------------------------------------------------------ */
static tsr_geodesic_grid g_grids[6];
static pthread_once_t g_grid_once = PTHREAD_ONCE_INIT;

static void normalize(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0) v[0] /= n, v[1] /= n, v[2] /= n;
}

static void build_grids(void) {
  const double phi = (1 + sqrt(5.0)) / 2;
  size_t cap_v = 10242, cap_f = 20480;
  double *v = malloc(3 * cap_v * sizeof(double));
  int *f = malloc(3 * cap_f * sizeof(int)), *nf = malloc(3 * cap_f * sizeof(int));
  double base[12][3] = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0}, {0, -1, phi}, {0, 1, phi},
                        {0, -1, -phi}, {0, 1, -phi}, {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  static const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                   {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  int nv = 12, nfaces = 20;
  for (int i = 0; i < 12; ++i) {
    memcpy(v + 3 * i, base[i], sizeof base[i]);
    normalize(v + 3 * i);
  }
  memcpy(f, faces, sizeof faces);
  for (int level = 0; level <= 5; ++level) {
    /* record this level: copy directions and neighbours from the face list */
    tsr_geodesic_grid *g = &g_grids[level];
    double *dirs = malloc(3 * (size_t)nv * sizeof(double));
    memcpy(dirs, v, 3 * (size_t)nv * sizeof(double));
    int *deg = calloc((size_t)nv + 1, sizeof(int));
    for (int t = 0; t < nfaces; ++t)
      for (int k = 0; k < 3; ++k) deg[f[3 * t + k] + 1] += 2; /* each corner sees two neighbours */
    for (int i = 0; i < nv; ++i) deg[i + 1] += deg[i];
    int *nb = malloc((size_t)deg[nv] * sizeof(int)), *fill = malloc((size_t)nv * sizeof(int));
    memcpy(fill, deg, (size_t)nv * sizeof(int));
    for (int t = 0; t < nfaces; ++t)
      for (int k = 0; k < 3; ++k) {
        int a = f[3 * t + k];
        nb[fill[a]++] = f[3 * t + (k + 1) % 3];
        nb[fill[a]++] = f[3 * t + (k + 2) % 3];
      }
    free(fill);
    g->n = nv, g->dirs = dirs, g->nbr_offsets = deg, g->nbrs = nb;
    if (level == 5) break;
    /* subdivide 4:1 with a midpoint table keyed by the edge */
    int *mid_key = malloc(sizeof(int) * 6 * (size_t)nfaces * 2), n_mid = 0;
    int nnf = 0;
    for (int t = 0; t < nfaces; ++t) {
      int c[3] = {f[3 * t], f[3 * t + 1], f[3 * t + 2]}, m[3];
      for (int e = 0; e < 3; ++e) {
        int a = c[e], b = c[(e + 1) % 3], lo = a < b ? a : b, hi = a < b ? b : a, found = -1;
        for (int i = 0; i < n_mid; ++i)
          if (mid_key[3 * i] == lo && mid_key[3 * i + 1] == hi) {
            found = mid_key[3 * i + 2];
            break;
          }
        if (found < 0) {
          double *p = v + 3 * (size_t)nv;
          for (int d = 0; d < 3; ++d) p[d] = v[3 * lo + d] + v[3 * hi + d];
          normalize(p);
          found = nv++;
          mid_key[3 * n_mid] = lo, mid_key[3 * n_mid + 1] = hi, mid_key[3 * n_mid + 2] = found, ++n_mid;
        }
        m[e] = found;
      }
      int sub[4][3] = {{c[0], m[0], m[2]}, {c[1], m[1], m[0]}, {c[2], m[2], m[1]}, {m[0], m[1], m[2]}};
      memcpy(nf + 3 * nnf, sub, sizeof sub);
      nnf += 4;
    }
    free(mid_key);
    memcpy(f, nf, 3 * (size_t)nnf * sizeof(int));
    nfaces = nnf;
  }
  free(v), free(f), free(nf);
}

const tsr_geodesic_grid *tsr_geodesic(int level) {
  pthread_once(&g_grid_once, build_grids);
  if (level < 0) level = 0;
  if (level > 5) level = 5;
  return &g_grids[level];
}

/* ---- monomial gradients on the grids, for sampling |∇G| fast ----------------------------- */
/* table[level][degree/2]: for each grid direction, the gradients (x, y, z rows) of every
 * monomial of that degree: ∇G at the direction is then three dot products. Levels 3 and 4. */
static double *g_gradients[6][6];
static pthread_once_t g_gradients_once = PTHREAD_ONCE_INIT;

static void build_gradient_tables(void) {
  for (int level = 3; level <= 4; ++level) {
    const tsr_geodesic_grid *grid = tsr_geodesic(level);
    for (int d = 2; d <= 10; d += 2) {
      int nm = tsr_mono_count(d);
      double *t = malloc((size_t)grid->n * 3 * nm * sizeof(double));
      if (!t) continue;
      double *mono = calloc((size_t)nm, sizeof(double));
      for (int i = 0; i < grid->n; ++i)
        for (int k = 0; k < nm; ++k) {
          memset(mono, 0, (size_t)nm * sizeof(double));
          mono[k] = 1;
          double gr[3];
          tsr_poly_eval_derivs(mono, d, grid->dirs + 3 * i, gr, NULL);
          for (int c = 0; c < 3; ++c) t[(size_t)i * 3 * nm + (size_t)c * nm + k] = gr[c];
        }
      free(mono);
      g_gradients[level][d / 2] = t;
    }
  }
}

static const double *gradient_table(int level, int degree) {
  if (level < 3 || level > 4 || degree < 2 || degree > 10) return NULL;
  pthread_once(&g_gradients_once, build_gradient_tables);
  return g_gradients[level][degree / 2];
}

/* ---- moment functions on the sphere --------------------------------------------------- */
double tsr_moment_mean(const double *coeffs, int p) { return coeffs[tsr_moment_index(p, 0, 0)] / sqrt(4 * M_PI); }

double tsr_moment_anisotropy(const double *coeffs, int p) {
  double c00 = coeffs[tsr_moment_index(p, 0, 0)], e = 0;
  for (int l = 1; l <= p; ++l)
    for (int m = -2 * l; m <= 2 * l; ++m) e += tsr_sq(coeffs[tsr_moment_index(p, l, m)]);
  return c00 > 0 ? sqrt(e) / c00 : 0.0;
}

static void tangent_basis(const double d[3], double t1[3], double t2[3]) {
  double a[3] = {0, 0, 0};
  int k = fabs(d[0]) < fabs(d[1]) ? (fabs(d[0]) < fabs(d[2]) ? 0 : 2) : (fabs(d[1]) < fabs(d[2]) ? 1 : 2);
  a[k] = 1;
  t1[0] = a[1] * d[2] - a[2] * d[1], t1[1] = a[2] * d[0] - a[0] * d[2], t1[2] = a[0] * d[1] - a[1] * d[0];
  normalize(t1);
  t2[0] = d[1] * t1[2] - d[2] * t1[1], t2[1] = d[2] * t1[0] - d[0] * t1[2], t2[2] = d[0] * t1[1] - d[1] * t1[0];
}


/* Riemannian gradient (2) and Hessian (2x2) of G at unit d in basis (t1, t2), scaled by 1/s. */
static double riemann(const double *poly, int deg, const double d[3], double s, double t1[3], double t2[3], double g[2],
                      double H[4]) {
  double grad[3], hess[9];
  double val = tsr_poly_eval_derivs(poly, deg, d, grad, hess);
  tangent_basis(d, t1, t2);
  double radial = dot3(d, grad);
  g[0] = dot3(t1, grad) / s, g[1] = dot3(t2, grad) / s;
  double ht1[3], ht2[3];
  for (int i = 0; i < 3; ++i) {
    ht1[i] = hess[3 * i] * t1[0] + hess[3 * i + 1] * t1[1] + hess[3 * i + 2] * t1[2];
    ht2[i] = hess[3 * i] * t2[0] + hess[3 * i + 1] * t2[1] + hess[3 * i + 2] * t2[2];
  }
  H[0] = (dot3(t1, ht1) - radial) / s, H[1] = dot3(t1, ht2) / s;
  H[2] = H[1], H[3] = (dot3(t2, ht2) - radial) / s;
  return val;
}

/* Solves H x = -g with a pseudo-inverse (small eigenvalues dropped: degenerate directions
 * such as a circle of critical points), H symmetric 2x2. */
static void solve2(const double H[4], const double g[2], double x[2], double *lmin, double *lmax) {
  double a = H[0], b = H[1], c = H[3];
  double half = 0.5 * (a - c), disc = sqrt(half * half + b * b);
  double l1 = 0.5 * (a + c) + disc, l2 = 0.5 * (a + c) - disc; /* l1 >= l2 */
  double v1[2];
  if (fabs(b) > 1e-300) {
    v1[0] = l1 - c, v1[1] = b;
    double n = sqrt(v1[0] * v1[0] + v1[1] * v1[1]);
    v1[0] /= n, v1[1] /= n;
  } else {
    v1[0] = a >= c ? 1 : 0, v1[1] = a >= c ? 0 : 1;
  }
  double v2[2] = {-v1[1], v1[0]};
  double big = fmax(fabs(l1), fabs(l2)), cut = 1e-9 * big;
  double p1 = v1[0] * g[0] + v1[1] * g[1], p2 = v2[0] * g[0] + v2[1] * g[1];
  double y1 = fabs(l1) > cut ? -p1 / l1 : 0, y2 = fabs(l2) > cut ? -p2 / l2 : 0;
  x[0] = y1 * v1[0] + y2 * v2[0], x[1] = y1 * v1[1] + y2 * v2[1];
  *lmin = l2, *lmax = l1;
}

static void canonical_sign(double d[3]) {
  for (int k = 0; k < 3; ++k)
    if (fabs(d[k]) > 1e-12) {
      if (d[k] < 0) d[0] = -d[0], d[1] = -d[1], d[2] = -d[2];
      return;
    }
}

double tsr_moment_gradient_residual(const double *coeffs, int p, const double d[3]) {
  double poly[66], t1[3], t2[3], g[2], H[4];
  tsr_moment_polynomial(coeffs, p, poly);
  double s = fabs(tsr_moment_mean(coeffs, p));
  if (!(s > 0)) return 0;
  riemann(poly, 2 * p, d, s, t1, t2, g, H);
  return sqrt(g[0] * g[0] + g[1] * g[1]);
}

int tsr_moment_critical_points(const double *coeffs, int p, tsr_critical_dir *out, int cap) {
  return tsr_moment_critical_points_level(coeffs, p, 4, out, cap);
}

int tsr_moment_critical_points_level(const double *coeffs, int p, int level, tsr_critical_dir *out, int cap) {
  double poly[66];
  tsr_moment_polynomial(coeffs, p, poly);
  double s = fabs(tsr_moment_mean(coeffs, p));
  if (!(s > 0)) return 0;
  const tsr_geodesic_grid *grid = tsr_geodesic(level);
  double *f = malloc((size_t)grid->n * sizeof(double));
  if (!f) return 0;
  const double *table = gradient_table(level, 2 * p);
  int nm = tsr_mono_count(2 * p);
  for (int i = 0; i < grid->n; ++i) {
    const double *d = grid->dirs + 3 * i;
    double gr[3] = {0, 0, 0};
    if (table) { /* ∇G from the precomputed monomial gradients at this direction */
      const double *row = table + (size_t)i * 3 * nm;
      for (int k = 0; k < nm; ++k) gr[0] += poly[k] * row[k], gr[1] += poly[k] * row[nm + k], gr[2] += poly[k] * row[2 * nm + k];
    } else {
      tsr_poly_eval_derivs(poly, 2 * p, d, gr, NULL);
    }
    double radial = dot3(gr, d);
    double t[3] = {gr[0] - radial * d[0], gr[1] - radial * d[1], gr[2] - radial * d[2]};
    f[i] = dot3(t, t) / (s * s);
  }
  int n = 0;
  for (int i = 0; i < grid->n; ++i) {
    int is_min = 1;
    for (int k = grid->nbr_offsets[i]; k < grid->nbr_offsets[i + 1] && is_min; ++k) {
      int j = grid->nbrs[k];
      if (f[j] < f[i] || (f[j] == f[i] && j < i)) is_min = 0;
    }
    if (!is_min) continue;
    double d[3] = {grid->dirs[3 * i], grid->dirs[3 * i + 1], grid->dirs[3 * i + 2]};
    double t1[3], t2[3], g[2], H[4], x[2], lmin = 0, lmax = 0, res = 1;
    for (int it = 0; it < 60; ++it) {
      riemann(poly, 2 * p, d, s, t1, t2, g, H);
      res = sqrt(g[0] * g[0] + g[1] * g[1]);
      if (res < 1e-15) break;
      solve2(H, g, x, &lmin, &lmax);
      double step = sqrt(x[0] * x[0] + x[1] * x[1]);
      if (step > 0.2) x[0] *= 0.2 / step, x[1] *= 0.2 / step;
      for (int k = 0; k < 3; ++k) d[k] += x[0] * t1[k] + x[1] * t2[k];
      normalize(d);
      if (step < 1e-16) break;
    }
    riemann(poly, 2 * p, d, s, t1, t2, g, H);
    res = sqrt(g[0] * g[0] + g[1] * g[1]);
    if (res > 1e-9) continue; /* did not converge to a critical point */
    solve2(H, g, x, &lmin, &lmax);
    canonical_sign(d);
    int dup = -1;
    for (int k = 0; k < n; ++k)
      if (fabs(dot3(out[k].dir, d)) > cos(1e-7)) {
        dup = k;
        break;
      }
    double big = fmax(fabs(lmin), fabs(lmax)), cut = 1e-6 * fmax(big, 1e-300);
    int kind = (fabs(lmin) < cut || fabs(lmax) < cut) ? 2 : (lmin > 0 ? -1 : (lmax < 0 ? 1 : 0));
    if (dup >= 0) {
      if (res < out[dup].residual) memcpy(out[dup].dir, d, sizeof d), out[dup].residual = res;
      continue;
    }
    if (n == cap) break;
    memcpy(out[n].dir, d, sizeof d);
    out[n].value = tsr_poly_eval(poly, 2 * p, d);
    out[n].p = p;
    out[n].kind = kind;
    out[n].residual = res;
    ++n;
  }
  free(f);
  return n;
}

double tsr_refine_common_critical(const double *coeffs, const int *orders, int n_orders, double d[3]) {
  double polys[8][66], scale[8];
  for (int i = 0; i < n_orders && i < 8; ++i) {
    tsr_moment_polynomial(coeffs, orders[i], polys[i]);
    scale[i] = fabs(tsr_moment_mean(coeffs, orders[i]));
  }
  double worst = 0;
  for (int it = 0; it < 30; ++it) {
    double JtJ[4] = {0, 0, 0, 0}, Jtr[2] = {0, 0}, t1[3], t2[3];
    worst = 0;
    for (int i = 0; i < n_orders && i < 8; ++i) {
      double g[2], H[4];
      riemann(polys[i], 2 * orders[i], d, scale[i], t1, t2, g, H);
      worst = fmax(worst, sqrt(g[0] * g[0] + g[1] * g[1]));
      /* residual g, Jacobian H (symmetric) */
      JtJ[0] += H[0] * H[0] + H[2] * H[2], JtJ[1] += H[0] * H[1] + H[2] * H[3];
      JtJ[3] += H[1] * H[1] + H[3] * H[3];
      Jtr[0] += H[0] * g[0] + H[2] * g[1], Jtr[1] += H[1] * g[0] + H[3] * g[1];
    }
    JtJ[2] = JtJ[1];
    if (worst < 1e-15) break;
    double x[2], lmin, lmax;
    solve2(JtJ, Jtr, x, &lmin, &lmax);
    double step = sqrt(x[0] * x[0] + x[1] * x[1]);
    if (step > 0.05) x[0] *= 0.05 / step, x[1] *= 0.05 / step;
    double trial[3];
    for (int k = 0; k < 3; ++k) trial[k] = d[k] + x[0] * t1[k] + x[1] * t2[k];
    normalize(trial);
    /* accept only if it does not make things worse */
    double w2 = 0;
    for (int i = 0; i < n_orders && i < 8; ++i) {
      double g[2], H[4], u1[3], u2[3];
      riemann(polys[i], 2 * orders[i], trial, scale[i], u1, u2, g, H);
      w2 = fmax(w2, sqrt(g[0] * g[0] + g[1] * g[1]));
    }
    if (w2 > worst) break;
    memcpy(d, trial, 3 * sizeof(double));
    if (step < 1e-16) break;
  }
  canonical_sign(d);
  return worst;
}

/* ---- the quadratic form of M^2 ----------------------------------------------------------- */
void tsr_sym_eigen3(const double A[9], double w[3], double V[9]) {
  double Q[9];
  memcpy(Q, A, sizeof Q);
  double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(V, I, sizeof I);
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = Q[1] * Q[1] + Q[2] * Q[2] + Q[5] * Q[5], diag = Q[0] * Q[0] + Q[4] * Q[4] + Q[8] * Q[8];
    if (off <= 1e-32 * diag) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        double apq = Q[3 * p + q];
        if (fabs(apq) < 1e-300) continue;
        double theta = 0.5 * atan2(2 * apq, Q[3 * q + q] - Q[3 * p + p]), c = cos(theta), s = sin(theta);
        for (int k = 0; k < 3; ++k) {
          double a = Q[3 * k + p], b = Q[3 * k + q];
          Q[3 * k + p] = c * a - s * b, Q[3 * k + q] = s * a + c * b;
        }
        for (int k = 0; k < 3; ++k) {
          double a = Q[3 * p + k], b = Q[3 * q + k];
          Q[3 * p + k] = c * a - s * b, Q[3 * q + k] = s * a + c * b;
        }
        for (int k = 0; k < 3; ++k) {
          double a = V[3 * k + p], b = V[3 * k + q];
          V[3 * k + p] = c * a - s * b, V[3 * k + q] = s * a + c * b;
        }
      }
  }
  w[0] = Q[0], w[1] = Q[4], w[2] = Q[8];
}
