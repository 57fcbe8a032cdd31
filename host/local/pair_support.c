/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The tile-level test of a map on a tile pair (thesis §8.3.4), shared by the clustering
 * (local_symmetries.c), the merge of leftovers (cluster_merge.c), the large-group join
 * (large_group_join.c), the reference components and the transformation space: each tile's
 * tolerance and frame scale, Horn's closed-form fit of a map to point pairs (1987: the rotation
 * is the top eigenvector of a 4x4 symmetric matrix), and whether a map carries tile i onto tile j
 * within the pair's tolerance (centroids within τ_i + τ_j, frames within a quarter of that at
 * the tile's radius; for revolution tiles the axes), plus the centroid grid the joins look
 * candidates up in. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "util.h"
#include "vec3.h"

#define tile_tol tsr_ls_tile_tolerance

double tsr_ls_tile_tolerance(const tsr_tiles *tiles, const tsr_instancing *in, uint32_t k) {
  return tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, NULL); /* the one rule (tessera/instancing.h) */
}

double tsr_ls_tile_radius(const tsr_tiles *tiles, uint32_t k) {
  const tsr_tile_info *tf = &tiles->info[k];
  return 0.5 * tsr_tile_diagonal(tf);
}

static int cmp_double_asc(const void *x, const void *y) {
  double a = *(const double *)x, b = *(const double *)y;
  return (a > b) - (a < b);
}

double tsr_ls_frame_epsilon(const tsr_tiles *tiles, const tsr_instancing *in, double eps) {
  if (!(in->frame_floor > 0) || !tiles->n_tiles) return eps;
  size_t *members = tsr_calloc_array(in->n_classes + 1, sizeof(size_t));
  double *diag = tsr_alloc_array(tiles->n_tiles, sizeof(double));
  size_t n = 0;
  if (members && diag) {
    for (size_t k = 0; k < tiles->n_tiles; ++k) ++members[in->tiles[k].cls];
    for (size_t k = 0; k < tiles->n_tiles; ++k)
      if (tiles->info[k].area > 0 && members[in->tiles[k].cls] > 1) diag[n++] = tsr_tile_diagonal(&tiles->info[k]);
  }
  double out = eps;
  if (n) {
    qsort(diag, n, sizeof *diag, cmp_double_asc);
    double d = diag[n / 10]; /* nine tiles in ten are at least this large */
    if (d > 0 && in->frame_floor / d > out) out = in->frame_floor / d;
  }
  free(members), free(diag);
  return out;
}

/* Jacobi eigen-decomposition of a symmetric 4x4 matrix: eigenvalues in w, vectors in V's columns */
static void jacobi4(double A[4][4], double w[4], double V[4][4]) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) V[i][j] = i == j;
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) off += A[i][j] * A[i][j];
    if (off < 1e-300) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        if (A[p][q] == 0) continue;
        double theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
        double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
        double c = 1 / sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {
          double akp = A[k][p], akq = A[k][q];
          A[k][p] = c * akp - s * akq, A[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 4; ++k) {
          double apk = A[p][k], aqk = A[q][k];
          A[p][k] = c * apk - s * aqk, A[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 4; ++k) {
          double vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - s * vkq, V[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < 4; ++i) w[i] = A[i][i];
}

/* Least-squares map x -> sgn R x + t (R a rotation, sgn = +1 proper, −1 improper) taking the
 * points a[k] onto b[k] for the k with use[k]; R kept (only t fitted) when the a[k] are nearly
 * collinear. Horn 1987 on the targets sgn·b. */
void tsr_ls_fit_map(const double (*a)[3], const double (*b)[3], const uint8_t *use, size_t n, int sgn, double K[9],
                    double t[3]) {
  double ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0};
  size_t m = 0;
  for (size_t k = 0; k < n; ++k)
    if (use[k]) {
      for (int d = 0; d < 3; ++d) ca[d] += a[k][d], cb[d] += sgn * b[k][d];
      ++m;
    }
  if (!m) return;
  for (int d = 0; d < 3; ++d) ca[d] /= m, cb[d] /= m;
  double S[3][3] = {{0}}, C[3][3] = {{0}};
  for (size_t k = 0; k < n; ++k) {
    if (!use[k]) continue;
    double x[3], y[3];
    for (int d = 0; d < 3; ++d) x[d] = a[k][d] - ca[d], y[d] = sgn * b[k][d] - cb[d];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) S[i][j] += x[i] * y[j], C[i][j] += x[i] * x[j];
  }
  /* spread of the sources: collinear when the second eigenvalue of their covariance is tiny */
  double A4[4][4] = {{C[0][0], C[0][1], C[0][2], 0}, {C[1][0], C[1][1], C[1][2], 0}, {C[2][0], C[2][1], C[2][2], 0}, {0, 0, 0, 0}};
  double w[4], V[4][4];
  jacobi4(A4, w, V);
  double e[3] = {w[0], w[1], w[2]};
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (e[j] > e[i]) {
        double x = e[i];
        e[i] = e[j], e[j] = x;
      }
  int rotation_fixed = e[1] > 1e-6 * e[0] && e[0] > 0;
  if (rotation_fixed) {
    double N[4][4] = {
        {S[0][0] + S[1][1] + S[2][2], S[1][2] - S[2][1], S[2][0] - S[0][2], S[0][1] - S[1][0]},
        {S[1][2] - S[2][1], S[0][0] - S[1][1] - S[2][2], S[0][1] + S[1][0], S[2][0] + S[0][2]},
        {S[2][0] - S[0][2], S[0][1] + S[1][0], -S[0][0] + S[1][1] - S[2][2], S[1][2] + S[2][1]},
        {S[0][1] - S[1][0], S[2][0] + S[0][2], S[1][2] + S[2][1], -S[0][0] - S[1][1] + S[2][2]}};
    jacobi4(N, w, V);
    int best = 0;
    for (int i = 1; i < 4; ++i)
      if (w[i] > w[best]) best = i;
    double q[4] = {V[0][best], V[1][best], V[2][best], V[3][best]}, R[9];
    double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; ++i) q[i] /= nq;
    tsr_matrix_from_quaternion(q, R);
    for (int k = 0; k < 9; ++k) K[k] = sgn * R[k];
  }
  /* t from the centroids: sgn b̄ = R ā + sgn t  =>  t = b̄_orig − K ā */
  double Ka[3];
  apply3(K, ca, Ka);
  for (int d = 0; d < 3; ++d) t[d] = sgn * cb[d] - Ka[d];
}

double tsr_ls_pair_rotation_gap(const tsr_instancing *in, const double K[9], uint32_t i, uint32_t j) {
  const tsr_tile_instance *ti = &in->tiles[i], *tj = &in->tiles[j];
  const tsr_symmetry *G = &in->class_group[ti->cls];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  size_t order = G->n_elements ? G->n_elements : 1;
  double best = INFINITY;
  for (size_t g = 0; g < order; ++g) {
    const double *Gm = G->n_elements ? G->elements[g].matrix : I;
    double MG[9], Kg[9], d = 0;
    for (int r = 0; r < 3; ++r) /* M_j G */
      for (int c = 0; c < 3; ++c)
        MG[3 * r + c] = tj->class_M[3 * r] * Gm[c] + tj->class_M[3 * r + 1] * Gm[3 + c] + tj->class_M[3 * r + 2] * Gm[6 + c];
    for (int r = 0; r < 3; ++r) /* (M_j G) M_i^T */
      for (int c = 0; c < 3; ++c)
        Kg[3 * r + c] = MG[3 * r] * ti->class_M[3 * c] + MG[3 * r + 1] * ti->class_M[3 * c + 1] + MG[3 * r + 2] * ti->class_M[3 * c + 2];
    for (int q = 0; q < 9; ++q) d += tsr_sq(K[q] - Kg[q]);
    if (d < best) best = d;
  }
  return sqrt(best);
}

double tsr_ls_pair_excess(const tsr_tiles *tiles, const tsr_instancing *in, const double K[9], const double t[3],
                          uint32_t i, uint32_t j) {
  const tsr_tile_instance *ti = &in->tiles[i], *tj = &in->tiles[j];
  double tol = tile_tol(tiles, in, i) + tile_tol(tiles, in, j), x[3];
  apply3(K, ti->t, x);
  double r = sqrt(tsr_sq(x[0] + t[0] - tj->t[0]) + tsr_sq(x[1] + t[1] - tj->t[1]) + tsr_sq(x[2] + t[2] - tj->t[2]));
  double g = 0.25 * tsr_ls_pair_rotation_gap(in, K, i, j) * tsr_ls_tile_radius(tiles, i);
  return (r > g ? r : g) / tol;
}

int tsr_ls_pair_supported(const tsr_tiles *tiles, const tsr_instancing *in, const double K[9], const double t[3],
                          uint32_t i, uint32_t j) {
  const tsr_tile_instance *ti = &in->tiles[i], *tj = &in->tiles[j];
  if (ti->cls != tj->cls) return 0;
  const tsr_symmetry *G = &in->class_group[ti->cls];
  if (!G->continuous) return tsr_ls_pair_excess(tiles, in, K, t, i, j) <= 1;
  double tol = tile_tol(tiles, in, i) + tile_tol(tiles, in, j), x[3];
  apply3(K, ti->t, x);
  if (sqrt(tsr_sq(x[0] + t[0] - tj->t[0]) + tsr_sq(x[1] + t[1] - tj->t[1]) + tsr_sq(x[2] + t[2] - tj->t[2])) > tol)
    return 0;
  double rad = tsr_ls_tile_radius(tiles, i);
  if (G->continuous == 2) return 1; /* a sphere: any rotation (join_continuous's test) */
  /* revolution: the axes, as join_continuous tests them */
  double vi[3], vj[3], dm = 0, dp = 0;
  apply3(ti->class_M, G->principal_axis, vi), apply3(K, vi, vi);
  apply3(tj->class_M, G->principal_axis, vj);
  for (int d = 0; d < 3; ++d) dm += tsr_sq(vi[d] - vj[d]), dp += tsr_sq(vi[d] + vj[d]);
  double ang_tol = rad > 0 ? tol / rad : 1e-6;
  int both = 0;
  for (size_t e = 0; e < G->n_elements; ++e) both |= G->elements[e].kind == TSR_SYM_HALF_TURN_FAN;
  return sqrt(dm) <= ang_tol || (both && sqrt(dp) <= ang_tol);
}

int tsr_ls_index_pair_cmp(const void *x, const void *y) { /* (i, j) only */
  const uint32_t *a = x, *b = y;
  if (a[0] != b[0]) return a[0] < b[0] ? -1 : 1;
  return a[1] < b[1] ? -1 : a[1] > b[1];
}

int tsr_ls_item_cmp(const void *x, const void *y) {
  const tsr_local_symmetry *a = x, *b = y;
  if (a->proper != b->proper) return a->proper ? -1 : 1;
  if (a->n_pairs != b->n_pairs) return a->n_pairs > b->n_pairs ? -1 : 1;
  /* then by the first supporting pair (unique per cluster once pairs are disjoint) */
  if (a->n_pairs && b->n_pairs) {
    int c = tsr_ls_index_pair_cmp(a->pairs, b->pairs);
    if (c) return c;
  }
  for (int k = 0; k < 3; ++k)
    if (a->translation[k] != b->translation[k]) return a->translation[k] < b->translation[k] ? -1 : 1;
  return 0;
}

uint64_t tsr_ls_cell_key(const double p[3], double cell) {
  uint64_t k = 0;
  for (int d = 0; d < 3; ++d) {
    int64_t c = (int64_t)floor(p[d] / cell) + (1 << 20);
    if (c < 0) c = 0;
    if (c >= (1 << 21)) c = (1 << 21) - 1;
    k |= (uint64_t)c << (21 * d);
  }
  return k;
}
int tsr_ls_cell_cmp(const void *x, const void *y) {
  const tsr_ls_cell_entry *a = x, *b = y;
  if (a->key != b->key) return a->key < b->key ? -1 : 1;
  return a->item < b->item ? -1 : a->item > b->item;
}
void tsr_ls_cell_ranges(const tsr_ls_cell_entry *grid, size_t m, const double p[3], double cell, size_t begin[27],
                        size_t end[27]) {
  int64_t c0[3];
  for (int d = 0; d < 3; ++d) c0[d] = (int64_t)floor(p[d] / cell);
  int r = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz, ++r) {
        double probe[3] = {(c0[0] + dx + 0.5) * cell, (c0[1] + dy + 0.5) * cell, (c0[2] + dz + 0.5) * cell};
        uint64_t key = tsr_ls_cell_key(probe, cell);
        size_t lo = 0, hi = m;
        while (lo < hi) {
          size_t mid = (lo + hi) / 2;
          if (grid[mid].key < key)
            lo = mid + 1;
          else
            hi = mid;
        }
        begin[r] = lo;
        while (lo < m && grid[lo].key == key) ++lo;
        end[r] = lo;
      }
}
