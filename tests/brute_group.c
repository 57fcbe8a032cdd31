/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Brute-force point group of a vertex set (and its triangles): see brute_group.h. Plain math
 * only (frames, nearest neighbours in a sorted cell grid, a 3x3 polar decomposition); nothing
 * from the library's symmetry stage. Point groups and their Schoenflies names: e.g.
 * F. A. Cotton, Chemical Applications of Group Theory, 3rd ed., 1990, ch. 3. */
#include "brute_group.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- small linear algebra ----------------------------------------------------------------- */
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double norm3(const double a[3]) { return sqrt(dot3(a, a)); }
static void cross3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}
static void mat_vec(const double M[9], const double v[3], double r[3]) {
  for (int i = 0; i < 3; ++i) r[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
}
static double det3(const double M[9]) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

/* Orthonormal frame (columns e1, e2, e3 = e1 x e2) from two non-collinear vectors. */
static void frame_of(const double a[3], const double b[3], double F[9]) {
  double e1[3], e2[3], e3[3], la = norm3(a);
  for (int k = 0; k < 3; ++k) e1[k] = a[k] / la;
  double d = dot3(b, e1);
  for (int k = 0; k < 3; ++k) e2[k] = b[k] - d * e1[k];
  double l2 = norm3(e2);
  for (int k = 0; k < 3; ++k) e2[k] /= l2;
  cross3(e1, e2, e3);
  for (int k = 0; k < 3; ++k) F[3 * k] = e1[k], F[3 * k + 1] = e2[k], F[3 * k + 2] = e3[k];
}

/* Orthogonal polar factor of H (nonsingular) by Newton's iteration Q <- (Q + Q^-T) / 2; the
 * determinant's sign is kept. Returns -1 when H is (nearly) singular. */
static int polar_factor(const double H[9], double Q[9]) {
  memcpy(Q, H, 9 * sizeof *Q);
  for (int it = 0; it < 100; ++it) {
    double d = det3(Q);
    if (!(fabs(d) > 1e-300)) return -1;
    /* Q^-T = cofactor matrix / det */
    double C[9] = {Q[4] * Q[8] - Q[5] * Q[7], Q[5] * Q[6] - Q[3] * Q[8], Q[3] * Q[7] - Q[4] * Q[6],
                   Q[2] * Q[7] - Q[1] * Q[8], Q[0] * Q[8] - Q[2] * Q[6], Q[1] * Q[6] - Q[0] * Q[7],
                   Q[1] * Q[5] - Q[2] * Q[4], Q[2] * Q[3] - Q[0] * Q[5], Q[0] * Q[4] - Q[1] * Q[3]};
    double change = 0;
    for (int k = 0; k < 9; ++k) {
      double q = 0.5 * (Q[k] + C[k] / d);
      change = fmax(change, fabs(q - Q[k]));
      Q[k] = q;
    }
    if (change < 1e-15) break;
  }
  return 0;
}

/* ---- nearest vertex: points sorted by grid cell ------------------------------------------- */
typedef struct cell_grid {
  double h;
  size_t n;
  int64_t (*key)[3]; /* sorted cell coordinates */
  uint32_t *index;   /* vertex of each sorted entry */
  const double *q;
} cell_grid;

static int compare_cells(const int64_t a[3], const int64_t b[3]) {
  for (int k = 0; k < 3; ++k)
    if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
  return 0;
}

static const cell_grid *sort_grid; /* qsort has no context argument; the finder is not reentrant */
static int compare_entries(const void *pa, const void *pb) {
  uint32_t a = *(const uint32_t *)pa, b = *(const uint32_t *)pb;
  int64_t ka[3], kb[3];
  for (int k = 0; k < 3; ++k) {
    ka[k] = (int64_t)floor(sort_grid->q[3 * a + k] / sort_grid->h);
    kb[k] = (int64_t)floor(sort_grid->q[3 * b + k] / sort_grid->h);
  }
  int c = compare_cells(ka, kb);
  return c ? c : (a < b ? -1 : a > b);
}

static int grid_build(cell_grid *g, const double *q, size_t n, double h) {
  g->h = h, g->n = n, g->q = q;
  g->key = malloc(n * sizeof *g->key);
  g->index = malloc(n * sizeof *g->index);
  if (!g->key || !g->index) return -1;
  for (size_t i = 0; i < n; ++i) g->index[i] = (uint32_t)i;
  sort_grid = g;
  qsort(g->index, n, sizeof *g->index, compare_entries);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) g->key[i][k] = (int64_t)floor(q[3 * g->index[i] + k] / h);
  return 0;
}

static void grid_free(cell_grid *g) { free(g->key), free(g->index); }

/* Nearest vertex to x within radius r (r <= h), or -1. */
static long grid_nearest(const cell_grid *g, const double x[3], double r) {
  int64_t c[3];
  for (int k = 0; k < 3; ++k) c[k] = (int64_t)floor(x[k] / g->h);
  long best = -1;
  double best_d2 = r * r;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        int64_t t[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
        size_t lo = 0, hi = g->n; /* first entry >= t */
        while (lo < hi) {
          size_t mid = (lo + hi) / 2;
          if (compare_cells(g->key[mid], t) < 0) lo = mid + 1;
          else hi = mid;
        }
        for (size_t e = lo; e < g->n && !compare_cells(g->key[e], t); ++e) {
          const double *p = g->q + 3 * g->index[e];
          double d2 = (p[0] - x[0]) * (p[0] - x[0]) + (p[1] - x[1]) * (p[1] - x[1]) + (p[2] - x[2]) * (p[2] - x[2]);
          if (d2 <= best_d2) best_d2 = d2, best = (long)g->index[e];
        }
      }
  return best;
}

/* ---- triangles as sorted keys ------------------------------------------------------------- */
static uint64_t triangle_key(uint32_t a, uint32_t b, uint32_t c) {
  uint32_t t;
  if (a > b) t = a, a = b, b = t;
  if (b > c) t = b, b = c, c = t;
  if (a > b) t = a, a = b, b = t;
  return ((uint64_t)a << 42) | ((uint64_t)b << 21) | (uint64_t)c;
}
static int compare_u64(const void *pa, const void *pb) {
  uint64_t a = *(const uint64_t *)pa, b = *(const uint64_t *)pb;
  return a < b ? -1 : a > b;
}

/* ---- shells of equal radius --------------------------------------------------------------- */
typedef struct radius_entry {
  double r;
  uint32_t v;
} radius_entry;
static int compare_radius(const void *pa, const void *pb) {
  const radius_entry *a = pa, *b = pb;
  if (a->r != b->r) return a->r < b->r ? -1 : 1;
  return a->v < b->v ? -1 : a->v > b->v;
}

/* ---- the search --------------------------------------------------------------------------- */
typedef struct search {
  size_t n;
  const double *q; /* centred positions */
  double tol, match_radius;
  cell_grid grid;
  uint64_t *tri_keys;
  size_t n_tri;
  const uint32_t *triangles;
  uint32_t *perm, *hit; /* scratch */
  uint32_t *perms;      /* accepted permutations, order x n */
  double (*mats)[9];
  double *errors;       /* largest vertex displacement of each accepted element */
  int order, capacity;
  double max_error;
} search;

/* Correspondence of M: nearest vertex of each M q_i within r, a bijection, else -1. */
static int correspondence(search *s, const double M[9], double r, uint32_t stamp) {
  for (size_t i = 0; i < s->n; ++i) {
    double x[3];
    mat_vec(M, s->q + 3 * i, x);
    long j = grid_nearest(&s->grid, x, r);
    if (j < 0 || s->hit[j] == stamp) return -1;
    s->hit[j] = stamp;
    s->perm[i] = (uint32_t)j;
  }
  return 0;
}

static void try_map(search *s, const double M0[9], uint32_t *stamp) {
  if (correspondence(s, M0, s->match_radius, ++*stamp)) return;
  for (int k = 0; k < s->order; ++k)
    if (!memcmp(s->perms + (size_t)k * s->n, s->perm, s->n * sizeof *s->perm)) return;
  /* least-squares orthogonal map of this correspondence */
  double H[9] = {0}, M[9];
  for (size_t i = 0; i < s->n; ++i) {
    const double *x = s->q + 3 * i, *y = s->q + 3 * s->perm[i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) H[3 * a + b] += y[a] * x[b];
  }
  if (polar_factor(H, M)) return;
  /* the definition: every vertex within tol of its image, the same permutation */
  double err = 0;
  for (size_t i = 0; i < s->n; ++i) {
    double x[3];
    mat_vec(M, s->q + 3 * i, x);
    const double *y = s->q + 3 * s->perm[i];
    double d = sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
    if (!(d <= s->tol)) return;
    err = fmax(err, d);
  }
  for (size_t t = 0; t < s->n_tri; ++t) {
    const uint32_t *v = s->triangles + 3 * t;
    uint64_t key = triangle_key(s->perm[v[0]], s->perm[v[1]], s->perm[v[2]]);
    if (!bsearch(&key, s->tri_keys, s->n_tri, sizeof key, compare_u64)) return;
  }
  if (s->order == s->capacity) {
    int cap = s->capacity ? 2 * s->capacity : 64;
    uint32_t *p = realloc(s->perms, (size_t)cap * s->n * sizeof *p);
    if (!p) return;
    s->perms = p;
    double(*m)[9] = realloc(s->mats, (size_t)cap * sizeof *m);
    if (!m) return;
    s->mats = m;
    double *e = realloc(s->errors, (size_t)cap * sizeof *e);
    if (!e) return;
    s->errors = e;
    s->capacity = cap;
  }
  memcpy(s->perms + (size_t)s->order * s->n, s->perm, s->n * sizeof *s->perm);
  memcpy(s->mats[s->order], M, sizeof M[0] * 9);
  s->errors[s->order] = err;
  ++s->order;
  s->max_error = fmax(s->max_error, err);
}

/* ---- closure ------------------------------------------------------------------------------
 * Near the tolerance, the maps accepted one by one need not form a group (two elements within
 * tol compose to one that is not). The group reported is then the closed subset left after
 * dropping the worst element (largest displacement) until the rest is closed under composition;
 * a finite closed set containing the identity is a group. */
static uint64_t perm_hash(const uint32_t *p, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

typedef struct hashed_perm {
  uint64_t hash;
  int index;
} hashed_perm;
static int compare_hashed(const void *pa, const void *pb) {
  const hashed_perm *a = pa, *b = pb;
  if (a->hash != b->hash) return a->hash < b->hash ? -1 : 1;
  return a->index - b->index;
}

/* 1 when {perms[k] : alive[k]} is closed under composition. */
static int is_closed(const search *s, const uint8_t *alive, uint32_t *work) {
  const size_t n = s->n;
  hashed_perm *table = malloc((size_t)s->order * sizeof *table);
  if (!table) return 0;
  int m = 0;
  for (int k = 0; k < s->order; ++k)
    if (alive[k]) table[m].hash = perm_hash(s->perms + (size_t)k * n, n), table[m].index = k, ++m;
  qsort(table, (size_t)m, sizeof *table, compare_hashed);
  int closed = 1;
  for (int a = 0; a < s->order && closed; ++a) {
    if (!alive[a]) continue;
    const uint32_t *pa = s->perms + (size_t)a * n;
    for (int b = 0; b < s->order && closed; ++b) {
      if (!alive[b]) continue;
      const uint32_t *pb = s->perms + (size_t)b * n;
      for (size_t i = 0; i < n; ++i) work[i] = pa[pb[i]]; /* a after b */
      uint64_t h = perm_hash(work, n);
      int lo = 0, hi = m; /* first entry with hash >= h */
      while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (table[mid].hash < h) lo = mid + 1;
        else hi = mid;
      }
      int found = 0;
      for (int e = lo; e < m && table[e].hash == h && !found; ++e)
        found = !memcmp(s->perms + (size_t)table[e].index * n, work, n * sizeof *work);
      closed = found;
    }
  }
  free(table);
  return closed;
}

/* Keeps the largest closed subset found by dropping worst elements; returns 1 when nothing had
 * to be dropped. Compacts perms, mats and errors. */
static int close_group(search *s, uint32_t *work) {
  uint8_t *alive = malloc((size_t)s->order);
  if (!alive) return 0;
  memset(alive, 1, (size_t)s->order);
  int dropped = 0, identity = -1;
  for (int k = 0; k < s->order && identity < 0; ++k) {
    const uint32_t *p = s->perms + (size_t)k * s->n;
    size_t i = 0;
    while (i < s->n && p[i] == i) ++i;
    if (i == s->n) identity = k;
  }
  while (!is_closed(s, alive, work)) {
    int worst = -1;
    for (int k = 0; k < s->order; ++k) /* never the identity */
      if (k != identity && alive[k] && (worst < 0 || s->errors[k] > s->errors[worst])) worst = k;
    if (worst < 0) break;
    alive[worst] = 0, dropped = 1;
  }
  int m = 0;
  for (int k = 0; k < s->order; ++k) {
    if (!alive[k]) continue;
    if (m != k) {
      memmove(s->perms + (size_t)m * s->n, s->perms + (size_t)k * s->n, s->n * sizeof *s->perms);
      memcpy(s->mats[m], s->mats[k], sizeof s->mats[k]);
      s->errors[m] = s->errors[k];
    }
    ++m;
  }
  s->order = m;
  s->max_error = 0;
  for (int k = 0; k < m; ++k) s->max_error = fmax(s->max_error, s->errors[k]);
  free(alive);
  return !dropped;
}

/* Order of permutation k (lcm of its cycle lengths). */
static long perm_order(const search *s, int k, uint8_t *seen) {
  const uint32_t *p = s->perms + (size_t)k * s->n;
  memset(seen, 0, s->n);
  long l = 1;
  for (size_t i = 0; i < s->n; ++i) {
    if (seen[i]) continue;
    long len = 0;
    for (size_t j = i; !seen[j]; j = p[j]) seen[j] = 1, ++len;
    long a = l, b = len;
    while (b) {
      long t = a % b;
      a = b, b = t;
    }
    l = l / a * len;
    if (l > 1000000) return l;
  }
  return l;
}

/* Axis of a proper rotation R (unit): from its antisymmetric part, or for a half-turn from the
 * largest column of R + I. */
static void rotation_axis(const double R[9], double axis[3]) {
  double w[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
  double lw = norm3(w);
  if (lw > 1e-3) {
    for (int k = 0; k < 3; ++k) axis[k] = w[k] / lw;
    return;
  }
  double best = -1;
  for (int c = 0; c < 3; ++c) {
    double col[3] = {R[c] + (c == 0), R[3 + c] + (c == 1), R[6 + c] + (c == 2)};
    double l = norm3(col);
    if (l > best) {
      best = l;
      for (int k = 0; k < 3; ++k) axis[k] = col[k] / l;
    }
  }
}

static void classify(const search *s, brute_group *g, uint8_t *seen) {
  int n_el = s->order;
  int *ord = malloc((size_t)n_el * sizeof *ord);
  double(*axis)[3] = malloc((size_t)n_el * sizeof *axis);
  int *proper = malloc((size_t)n_el * sizeof *proper);
  snprintf(g->name, sizeof g->name, "?");
  if (!ord || !axis || !proper) goto done;
  for (int k = 0; k < n_el; ++k) {
    const double *M = s->mats[k];
    long o = perm_order(s, k, seen);
    ord[k] = o > 1000000 ? 1000000 : (int)o;
    proper[k] = det3(M) > 0;
    double R[9];
    for (int e = 0; e < 9; ++e) R[e] = proper[k] ? M[e] : -M[e];
    rotation_axis(R, axis[k]);
    if (proper[k]) {
      ++g->n_proper;
      if (ord[k] > g->max_fold) g->max_fold = ord[k];
    } else {
      double tr = M[0] + M[4] + M[8];
      if (ord[k] == 2 && tr > -1) ++g->n_mirrors;
      else if (ord[k] == 2) g->inversion = 1;
      else ++g->n_rotoreflections;
    }
  }
  g->order = n_el;
  const int N = n_el, H = g->n_proper, n = g->max_fold;
  /* polyhedral: two rotation axes of order >= 3 that are not parallel */
  int first = -1, polyhedral = 0;
  for (int k = 0; k < n_el && !polyhedral; ++k) {
    if (!proper[k] || ord[k] < 3) continue;
    if (first < 0) first = k;
    else if (fabs(dot3(axis[k], axis[first])) < 0.99) polyhedral = 1;
  }
  if (polyhedral) {
    const char *base = H == 12 ? "T" : H == 24 ? "O" : H == 60 ? "I" : NULL;
    if (!base || (N != H && N != 2 * H)) goto done;
    if (N == H) snprintf(g->name, sizeof g->name, "%s", base);
    else if (H == 12 && !g->inversion) snprintf(g->name, sizeof g->name, "Td");
    else if (g->inversion) snprintf(g->name, sizeof g->name, "%sh", base);
    goto done;
  }
  if (N == 1) {
    snprintf(g->name, sizeof g->name, "C1");
    goto done;
  }
  if (n == 1) {
    if (N == 2) snprintf(g->name, sizeof g->name, "%s", g->n_mirrors ? "Cs" : "Ci");
    goto done;
  }
  double u[3] = {0, 0, 0};
  for (int k = 0; k < n_el; ++k)
    if (proper[k] && ord[k] == n) {
      memcpy(u, axis[k], sizeof u);
      break;
    }
  int sigma_h = 0, sigma_v = 0;
  for (int k = 0; k < n_el; ++k) {
    if (proper[k] || ord[k] != 2) continue;
    const double *M = s->mats[k];
    if (M[0] + M[4] + M[8] <= -1) continue; /* the inversion */
    double c = fabs(dot3(axis[k], u));
    if (c > 0.99) sigma_h = 1;
    if (c < 0.01) sigma_v = 1;
  }
  if (H == n) {
    if (N == n) snprintf(g->name, sizeof g->name, "C%d", n);
    else if (N == 2 * n && sigma_h) snprintf(g->name, sizeof g->name, "C%dh", n);
    else if (N == 2 * n && sigma_v) snprintf(g->name, sizeof g->name, "C%dv", n);
    else if (N == 2 * n) snprintf(g->name, sizeof g->name, "S%d", 2 * n);
  } else if (H == 2 * n) {
    if (N == 2 * n) snprintf(g->name, sizeof g->name, "D%d", n);
    else if (N == 4 * n && n == 2) snprintf(g->name, sizeof g->name, "%s", g->inversion ? "D2h" : "D2d");
    else if (N == 4 * n) snprintf(g->name, sizeof g->name, "D%d%s", n, sigma_h ? "h" : "d");
  }
done:
  free(ord), free(axis), free(proper);
}

int brute_group_find(const double *positions, size_t n_vertices, const uint32_t *triangles, size_t n_triangles,
                     double tol, brute_group *out) {
  if (out) memset(out, 0, sizeof *out);
  if (!positions || !out || n_vertices < 4 || n_vertices >= (1u << 21) || !(tol > 0) ||
      (n_triangles && !triangles))
    return -1;
  search s;
  memset(&s, 0, sizeof s);
  s.n = n_vertices, s.tol = tol, s.triangles = triangles, s.n_tri = n_triangles;
  double *q = malloc(3 * n_vertices * sizeof *q);
  radius_entry *rad = malloc(n_vertices * sizeof *rad);
  long *shell = malloc(n_vertices * sizeof *shell); /* shell id of each sorted entry */
  s.perm = malloc(n_vertices * sizeof *s.perm);
  s.hit = calloc(n_vertices, sizeof *s.hit);
  uint8_t *seen = malloc(n_vertices);
  if (n_triangles) s.tri_keys = malloc(n_triangles * sizeof *s.tri_keys);
  int rc = -1;
  if (!q || !rad || !shell || !s.perm || !s.hit || !seen || (n_triangles && !s.tri_keys)) goto done;
  double c[3] = {0, 0, 0};
  for (size_t i = 0; i < n_vertices; ++i)
    for (int k = 0; k < 3; ++k) c[k] += positions[3 * i + k];
  for (int k = 0; k < 3; ++k) c[k] /= (double)n_vertices;
  memcpy(out->centre, c, sizeof c);
  double rmax = 0;
  for (size_t i = 0; i < n_vertices; ++i) {
    for (int k = 0; k < 3; ++k) q[3 * i + k] = positions[3 * i + k] - c[k];
    rad[i].r = norm3(q + 3 * i), rad[i].v = (uint32_t)i;
    rmax = fmax(rmax, rad[i].r);
  }
  s.q = q;
  for (size_t t = 0; t < n_triangles; ++t) {
    for (int k = 0; k < 3; ++k)
      if (triangles[3 * t + k] >= n_vertices) goto done;
    s.tri_keys[t] = triangle_key(triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]);
  }
  if (n_triangles) qsort(s.tri_keys, n_triangles, sizeof *s.tri_keys, compare_u64);

  /* Candidate frames come from vertices that may be off by up to tol each, so the first map can
   * be off by several tol at the far vertices: match generously, then refine and judge at tol. */
  const double loose = 8.0 * tol;
  s.match_radius = fmin(16.0 * tol, 0.5 * rmax);
  if (grid_build(&s.grid, q, n_vertices, s.match_radius)) goto done;

  qsort(rad, n_vertices, sizeof *rad, compare_radius);
  long n_shells = 0;
  for (size_t i = 0; i < n_vertices; ++i) {
    if (i == 0 || rad[i].r - rad[i - 1].r > 2.0 * tol) ++n_shells;
    shell[i] = n_shells - 1;
  }
  /* shell sizes and first entries */
  long *shell_size = calloc((size_t)n_shells, sizeof *shell_size), *shell_first = malloc((size_t)n_shells * sizeof *shell_first);
  if (!shell_size || !shell_first) {
    free(shell_size), free(shell_first);
    goto done;
  }
  for (size_t i = 0; i < n_vertices; ++i) {
    if (!shell_size[shell[i]]) shell_first[shell[i]] = (long)i;
    ++shell_size[shell[i]];
  }
  /* reference a: smallest shell away from the centre (ties: the outer one) */
  long sa = -1;
  for (long k = 0; k < n_shells; ++k) {
    if (rad[shell_first[k]].r < 0.05 * rmax) continue;
    if (sa < 0 || shell_size[k] <= shell_size[sa]) sa = k;
  }
  if (sa < 0) {
    free(shell_size), free(shell_first);
    goto done;
  }
  const double *a = q + 3 * rad[shell_first[sa]].v;
  /* reference b: clear angle to a (sin >= 0.3 when possible), from the smallest shell */
  long bi = -1;
  double best_score = -1;
  for (int pass = 0; pass < 2 && bi < 0; ++pass)
    for (size_t i = 0; i < n_vertices; ++i) {
      if (rad[i].r < 0.05 * rmax) continue;
      const double *p = q + 3 * rad[i].v;
      double cr[3];
      cross3(a, p, cr);
      double sn = norm3(cr) / (norm3(a) * rad[i].r);
      if (pass == 0 && sn < 0.3) continue;
      /* pass 0: smallest shell, then the largest sin x radius; pass 1: any clear pair */
      double score = pass == 0 ? -(double)shell_size[shell[i]] * 4.0 * rmax + sn * rad[i].r : sn * rad[i].r;
      if (score > best_score) best_score = score, bi = (long)i;
    }
  {
    const double *b = q + 3 * rad[bi].v;
    double cr[3];
    cross3(a, b, cr);
    if (!(norm3(cr) > 1e-6 * rmax * rmax)) {
      free(shell_size), free(shell_first);
      goto done;
    }
    double E[9], ra = norm3(a), rb = norm3(b);
    double dab = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    frame_of(a, b, E);
    uint32_t stamp = 0;
    long sb = shell[bi];
    for (long i = shell_first[sa]; i < shell_first[sa] + shell_size[sa]; ++i) {
      const double *a2 = q + 3 * rad[i].v;
      if (fabs(norm3(a2) - ra) > loose) continue;
      for (long j = shell_first[sb]; j < shell_first[sb] + shell_size[sb]; ++j) {
        const double *b2 = q + 3 * rad[j].v;
        if (rad[j].v == rad[i].v || fabs(norm3(b2) - rb) > loose) continue;
        double d = sqrt((a2[0] - b2[0]) * (a2[0] - b2[0]) + (a2[1] - b2[1]) * (a2[1] - b2[1]) + (a2[2] - b2[2]) * (a2[2] - b2[2]));
        if (fabs(d - dab) > loose) continue;
        double F[9];
        frame_of(a2, b2, F);
        for (int hand = 0; hand < 2; ++hand) {
          double Fh[9], M[9];
          memcpy(Fh, F, sizeof Fh);
          if (hand)
            for (int r = 0; r < 3; ++r) Fh[3 * r + 2] = -Fh[3 * r + 2];
          for (int r = 0; r < 3; ++r) /* M = Fh E^T */
            for (int col = 0; col < 3; ++col)
              M[3 * r + col] = Fh[3 * r] * E[3 * col] + Fh[3 * r + 1] * E[3 * col + 1] + Fh[3 * r + 2] * E[3 * col + 2];
          ++out->n_candidates;
          try_map(&s, M, &stamp);
        }
      }
    }
  }
  free(shell_size), free(shell_first);
  if (s.order < 1) goto done; /* not even the identity: a bug or bad input */
  out->n_accepted = s.order;
  out->closed = close_group(&s, s.perm);
  classify(&s, out, seen);
  out->max_error = s.max_error;
  out->elements = s.mats;
  s.mats = NULL;
  rc = 0;
done:
  grid_free(&s.grid);
  free(q), free(rad), free(shell), free(s.perm), free(s.hit), free(seen), free(s.tri_keys), free(s.perms), free(s.mats), free(s.errors);
  if (rc) {
    size_t nc = out->n_candidates;
    memset(out, 0, sizeof *out);
    out->n_candidates = nc;
  }
  return rc;
}

void brute_group_free(brute_group *g) {
  if (!g) return;
  free(g->elements);
  memset(g, 0, sizeof *g);
}

int brute_group_name_order(const char *name) {
  if (!name) return 0;
  static const struct {
    const char *name;
    int order;
  } fixed[] = {{"C1", 1}, {"Cs", 2}, {"Ci", 2}, {"T", 12}, {"Td", 24}, {"Th", 24},
               {"O", 24}, {"Oh", 48}, {"I", 60}, {"Ih", 120}};
  for (size_t k = 0; k < sizeof fixed / sizeof fixed[0]; ++k)
    if (!strcmp(name, fixed[k].name)) return fixed[k].order;
  char letter = name[0];
  if (letter != 'C' && letter != 'D' && letter != 'S') return 0;
  char *end;
  long n = strtol(name + 1, &end, 10);
  if (end == name + 1 || n < 1 || n > 100000) return 0;
  if (letter == 'S') return *end ? 0 : (int)n;
  if (letter == 'C') return !*end ? (int)n : (!strcmp(end, "v") || !strcmp(end, "h")) ? (int)(2 * n) : 0;
  return !*end ? (int)(2 * n) : (!strcmp(end, "h") || !strcmp(end, "d")) ? (int)(4 * n) : 0;
}
