/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mean shift in Γ = R³ × RP³ (thesis §8.3.4, Appendix C: the flat mean of the Epanechnikov
 * kernel; Comaniciu & Meer 2002). One work-item per point: its iterate is shifted to the mean of
 * the input points within h (dist² = mu_t |Δt|² + mu_q θ², θ = 4 asin(|q − s q_i| / 2), s the
 * sign aligning q_i with q) until the step is below the convergence distance or max_it steps
 * were taken. The C reference is shift_point() in host/scene/meanshift.c; both perform the same
 * operations in the same order (FP contraction off).
 *
 * Layout: pts 8 doubles per point (t xyz, q wxyz, 0), sorted by (cell key, coordinates); keys
 * the n_cells sorted cell keys (x | y << 21 | z << 42 of floor((t − lo) / cell)); starts
 * n_cells + 1 offsets into pts. grid = (lo xyz, cell); metric = (mu_t, mu_q, h², conv²).
 * Work-item g shifts point first + g; out_pos[8 g ..] its converged record, out_steps[g] its
 * number of steps (negative when it stopped at max_it). */
#pragma OPENCL FP_CONTRACT OFF

#define AXIS_CELLS 2097152.0

inline ulong cell_coord(double v, double lo, double cell) {
  double f = floor((v - lo) / cell);
  if (f < 0.0) f = 0.0;
  if (f > AXIS_CELLS - 1.0) f = AXIS_CELLS - 1.0;
  return (ulong)f;
}

inline double rotation_angle(const double *qa, const double *qb, double *sign) {
  double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  double s = dot < 0.0 ? -1.0 : 1.0;
  double c2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    double d = qa[k] - s * qb[k];
    c2 += d * d;
  }
  double half_chord = 0.5 * sqrt(c2);
  if (half_chord > 1.0) half_chord = 1.0;
  *sign = s;
  return 4.0 * asin(half_chord);
}

inline ulong lower_bound(__global const ulong *keys, ulong n, ulong key) {
  ulong lo = 0, hi = n;
  while (lo < hi) {
    ulong mid = lo + (hi - lo) / 2;
    if (keys[mid] < key) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

__kernel void meanshift_shift(__global const double *pts, __global const ulong *keys, __global const uint *starts,
                              ulong n_cells, double4 grid, double4 metric, int max_it, ulong first, uint count,
                              __global double *out_pos, __global int *out_steps) {
  size_t gid = get_global_id(0);
  if (gid >= count) return;
  const double mu_t = metric.x, mu_q = metric.y, h2 = metric.z, conv2 = metric.w;
  double x[8];
  for (int k = 0; k < 8; ++k) x[k] = pts[8 * (first + gid) + k];
  int result;
  for (int it = 1;; ++it) {
    double st0 = 0.0, st1 = 0.0, st2 = 0.0, sq[4] = {0.0, 0.0, 0.0, 0.0};
    uint n_in = 0;
    long cx = (long)cell_coord(x[0], grid.x, grid.w), cy = (long)cell_coord(x[1], grid.y, grid.w),
         cz = (long)cell_coord(x[2], grid.z, grid.w);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        long ry = cy + dy, rz = cz + dz;
        if (ry < 0 || rz < 0 || ry >= (long)AXIS_CELLS || rz >= (long)AXIS_CELLS) continue;
        long x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < (long)AXIS_CELLS ? cx + 1 : cx;
        ulong base = (ulong)ry << 21 | (ulong)rz << 42;
        ulong k0 = base | (ulong)x0, k1 = base | (ulong)x1;
        ulong c = lower_bound(keys, n_cells, k0), e = c;
        while (e < n_cells && keys[e] <= k1) ++e;
        uint a = starts[c], b = starts[e];
        for (uint j = a; j < b; ++j) {
          double r[7];
          for (int k = 0; k < 7; ++k) r[k] = pts[8 * (size_t)j + k];
          double d0 = r[0] - x[0], d1 = r[1] - x[1], d2 = r[2] - x[2];
          double dist2 = mu_t * (d0 * d0 + d1 * d1 + d2 * d2);
          if (dist2 > h2) continue;
          double s, theta = rotation_angle(x + 3, r + 3, &s);
          dist2 += mu_q * (theta * theta);
          if (dist2 > h2) continue;
          st0 += r[0], st1 += r[1], st2 += r[2];
          sq[0] += s * r[3], sq[1] += s * r[4], sq[2] += s * r[5], sq[3] += s * r[6];
          ++n_in;
        }
      }
    if (n_in == 0) {
      result = it;
      break;
    }
    double y[8];
    double inv = 1.0 / (double)n_in;
    y[0] = st0 * inv, y[1] = st1 * inv, y[2] = st2 * inv;
    double nq = sqrt(sq[0] * sq[0] + sq[1] * sq[1] + sq[2] * sq[2] + sq[3] * sq[3]);
    if (nq > 1e-300) {
      for (int k = 0; k < 4; ++k) y[3 + k] = sq[k] / nq;
    } else {
      for (int k = 0; k < 4; ++k) y[3 + k] = x[3 + k];
    }
    y[7] = 0.0;
    double e0 = x[0] - y[0], e1 = x[1] - y[1], e2 = x[2] - y[2], s;
    double theta = rotation_angle(x + 3, y + 3, &s);
    double step2 = mu_t * (e0 * e0 + e1 * e1 + e2 * e2) + mu_q * (theta * theta);
    for (int k = 0; k < 8; ++k) x[k] = y[k];
    if (step2 < conv2) {
      result = it;
      break;
    }
    if (it >= max_it) {
      result = -it;
      break;
    }
  }
  for (int k = 0; k < 8; ++k) out_pos[8 * gid + k] = x[k];
  out_steps[gid] = result;
}
