/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mean shift in Γ = R³ × RP³ (thesis §8.3.4, Appendix C: the flat mean of the Epanechnikov
 * kernel; Comaniciu & Meer 2002). One work-item per point: its iterate is shifted to the mean of
 * the input points within h (dist² = mu_t |Δt|² + mu_q θ², θ = 4 asin(|q − s q_i| / 2), s the
 * sign aligning q_i with q) until the step is below the convergence distance or max_it steps
 * were taken. The C reference is shift_point() in host/solvers/meanshift.c; both perform the same
 * operations in the same order (FP contraction off).
 *
 * Layout: pts 2 double4 per point (t xyz 0, q wxyz), sorted by (cell key, coordinates); keys
 * the n_cells sorted cell keys (x | y << 21 | z << 42 of floor((t − lo) / cell)); starts
 * n_cells + 1 offsets into pts. grid = (lo xyz, cell); metric = (mu_t, mu_q, h², conv²).
 * Work-item g shifts point first + g; out_pos[2 g], [2 g + 1] its converged record, out_steps[g] its
 * number of steps (negative when it stopped at max_it). */
#pragma OPENCL FP_CONTRACT OFF

#define AXIS_CELLS 2097152.0

inline ulong cell_coord(double v, double lo, double cell) {
  double f = floor((v - lo) / cell);
  if (f < 0.0) f = 0.0;
  if (f > AXIS_CELLS - 1.0) f = AXIS_CELLS - 1.0;
  return (ulong)f;
}

/* host/solvers/meanshift.c in_ball: whether dist2_t + mu_q θ² ≤ h2, from the bounds
 * 4x ≤ θ = 4 asin x ≤ 4x / sqrt(1 − x²) (x = |qa − s qb| / 2) with asin only near the edge;
 * *sign aligns qb with qa. Same operations, same order as the C reference. */
inline int in_ball(double4 qa, double4 qb, double dist2_t, double mu_q, double h2, double *sign) {
  double dot = qa.x * qb.x + qa.y * qb.y + qa.z * qb.z + qa.w * qb.w;
  double s = dot < 0.0 ? -1.0 : 1.0;
  double d0 = qa.x - s * qb.x, d1 = qa.y - s * qb.y, d2 = qa.z - s * qb.z, d3 = qa.w - s * qb.w;
  double c2 = 0.0;
  c2 += d0 * d0;
  c2 += d1 * d1;
  c2 += d2 * d2;
  c2 += d3 * d3;
  *sign = s;
  double x2 = 0.25 * c2;
  double lower = mu_q * (16.0 * x2);
  if (dist2_t + lower * (1.0 - 1e-12) > h2) return 0;
  if (x2 < 0.5) {
    double upper = lower / (1.0 - x2);
    if (dist2_t + upper * (1.0 + 1e-12) <= h2) return 1;
  }
  double half_chord = sqrt(x2);
  if (half_chord > 1.0) half_chord = 1.0;
  double theta = 4.0 * asin(half_chord);
  return !(dist2_t + mu_q * (theta * theta) > h2);
}

/* host/solvers/meanshift.c rotation_angle. */
inline double rotation_angle(double4 qa, double4 qb) {
  double dot = qa.x * qb.x + qa.y * qb.y + qa.z * qb.z + qa.w * qb.w;
  double s = dot < 0.0 ? -1.0 : 1.0;
  double d0 = qa.x - s * qb.x, d1 = qa.y - s * qb.y, d2 = qa.z - s * qb.z, d3 = qa.w - s * qb.w;
  double c2 = 0.0;
  c2 += d0 * d0;
  c2 += d1 * d1;
  c2 += d2 * d2;
  c2 += d3 * d3;
  double half_chord = 0.5 * sqrt(c2);
  if (half_chord > 1.0) half_chord = 1.0;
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

__kernel void meanshift_shift(__global const double4 *pts, __global const ulong *keys, __global const uint *starts,
                              ulong n_cells, double4 grid, double4 metric, int max_it, ulong first, uint count,
                              __global double4 *out_pos, __global int *out_steps) {
  size_t gid = get_global_id(0);
  if (gid >= count) return;
  const double mu_t = metric.x, mu_q = metric.y, h2 = metric.z, conv2 = metric.w;
  double4 xt = pts[2 * (first + gid)], xq = pts[2 * (first + gid) + 1];
  int result;
  for (int it = 1;; ++it) {
    double st0 = 0.0, st1 = 0.0, st2 = 0.0, sq0 = 0.0, sq1 = 0.0, sq2 = 0.0, sq3 = 0.0;
    uint n_in = 0;
    long cx = (long)cell_coord(xt.x, grid.x, grid.w), cy = (long)cell_coord(xt.y, grid.y, grid.w),
         cz = (long)cell_coord(xt.z, grid.z, grid.w);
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
          double4 rt = pts[2 * (size_t)j];
          double d0 = rt.x - xt.x, d1 = rt.y - xt.y, d2 = rt.z - xt.z;
          double dist2 = mu_t * (d0 * d0 + d1 * d1 + d2 * d2);
          if (dist2 > h2) continue;
          double4 rq = pts[2 * (size_t)j + 1];
          double s;
          if (!in_ball(xq, rq, dist2, mu_q, h2, &s)) continue;
          st0 += rt.x, st1 += rt.y, st2 += rt.z;
          sq0 += s * rq.x, sq1 += s * rq.y, sq2 += s * rq.z, sq3 += s * rq.w;
          ++n_in;
        }
      }
    if (n_in == 0) {
      result = it;
      break;
    }
    double inv = 1.0 / (double)n_in;
    double4 yt = (double4)(st0 * inv, st1 * inv, st2 * inv, 0.0), yq;
    double nq = sqrt(sq0 * sq0 + sq1 * sq1 + sq2 * sq2 + sq3 * sq3);
    if (nq > 1e-300) yq = (double4)(sq0 / nq, sq1 / nq, sq2 / nq, sq3 / nq);
    else yq = xq;
    double e0 = xt.x - yt.x, e1 = xt.y - yt.y, e2 = xt.z - yt.z;
    double theta = rotation_angle(xq, yq);
    double step2 = mu_t * (e0 * e0 + e1 * e1 + e2 * e2) + mu_q * (theta * theta);
    xt = yt, xq = yq;
    if (step2 < conv2) {
      result = it;
      break;
    }
    if (it >= max_it) {
      result = -it;
      break;
    }
  }
  out_pos[2 * gid] = xt;
  out_pos[2 * gid + 1] = xq;
  out_steps[gid] = result;
}
