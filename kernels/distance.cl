/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Point-to-surface distances for the verification distance of thesis §4.4.3, eq. 4.8
 * (d_M(S,R) = max over the vertices p of S of the distance from p to the surface of R).
 * One work-item per (point, transform) pair: q = M_j p_i + t_j, then the exact distance from q
 * to the nearest triangle of the BVH built by host/bvh.c, by a stack-based traversal (nearest
 * child first, subtrees pruned by the distance to their box) and an exact closest-point test
 * per triangle after C. Ericson, "Real-Time Collision Detection" (2005), §5.1.5 (Voronoi regions
 * of vertices, edges and face; the robust variant documented in host/distance.c). The C
 * reference is tsr_point_distance_reference() in host/distance.c; both perform the same
 * operations in the same order, and contraction into FMA is disabled so they agree exactly.
 *
 * Layout (tessera/distance.h): bounds 6 doubles per node (lo xyz, hi xyz); info 2 uints per node
 * (inner: first child c, 0 — children c and c+1; leaf: first leaf-order triangle, count);
 * corners 9 doubles per leaf-order triangle. TSR_BVH_MAX_DEPTH (a build option) bounds the
 * nodes on any root-to-leaf path, hence the stack. Pair g = first_pair + global id is point
 * g mod n_points under transform g / n_points; out[global id] = its distance. With use_stop a
 * traversal ends as soon as its squared distance is <= stop2[transform] (tsr_max_distance). */
#pragma OPENCL FP_CONTRACT OFF

#ifndef TSR_BVH_MAX_DEPTH
#error "build with -DTSR_BVH_MAX_DEPTH=<n>"
#endif

#define KDEGENERATE 1e-16

inline double dot3(double3 a, double3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double3 cross3(double3 a, double3 b) {
  return (double3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

/* Lowers *best to the squared distance from p to segment [a, b] (e = b - a, ap = p - a,
 * bp = p - b) when that is smaller. */
inline void segment_d2(double3 p, double3 a, double3 e, double3 ap, double3 bp, double *best) {
  double num = dot3(ap, e), den = dot3(e, e), d2;
  if (num <= 0.0) {
    d2 = dot3(ap, ap);
  } else if (num >= den) {
    d2 = dot3(bp, bp);
  } else {
    double t = num / den;
    double3 y = (double3)(a.x + t * e.x, a.y + t * e.y, a.z + t * e.z);
    double3 d = (double3)(p.x - y.x, p.y - y.y, p.z - y.z);
    d2 = dot3(d, d);
  }
  if (d2 < *best) *best = d2;
}

inline double triangle_d2(double3 p, double3 a, double3 b, double3 c) {
  double3 ab = b - a, bc = c - b, ca = a - c, ap = p - a, bp = p - b, cp = p - c, n;
  double lab = dot3(ab, ab), lbc = dot3(bc, bc), lca = dot3(ca, ca), lmax;
  if (lca >= lab && lca >= lbc) {
    n = cross3(ab, bc);
    lmax = lca;
  } else if (lab >= lbc) {
    n = cross3(bc, ca);
    lmax = lab;
  } else {
    n = cross3(ca, ab);
    lmax = lbc;
  }
  double nn = dot3(n, n);
  double sab = -1.0, sbc = -1.0, sca = -1.0;
  if (nn > KDEGENERATE * lmax * lmax) {
    sab = dot3(cross3(ab, ap), n);
    sbc = dot3(cross3(bc, bp), n);
    sca = dot3(cross3(ca, cp), n);
    if (sab >= 0.0 && sbc >= 0.0 && sca >= 0.0) {
      double h = dot3(ap, n);
      return h * h / nn;
    }
  }
  double best = INFINITY;
  if (sab < 0.0) segment_d2(p, a, ab, ap, bp, &best);
  if (sbc < 0.0) segment_d2(p, b, bc, bp, cp, &best);
  if (sca < 0.0) segment_d2(p, c, ca, cp, ap, &best);
  return best;
}

inline double box_d2(__global const double *bd, double3 q) {
  double ex = fmax(fmax(bd[0] - q.x, q.x - bd[3]), 0.0);
  double ey = fmax(fmax(bd[1] - q.y, q.y - bd[4]), 0.0);
  double ez = fmax(fmax(bd[2] - q.z, q.z - bd[5]), 0.0);
  double s = 0.0;
  s += ex * ex;
  s += ey * ey;
  s += ez * ez;
  return s;
}

inline double3 load3(__global const double *p) { return (double3)(p[0], p[1], p[2]); }

inline ulong grid_hash(ulong z) { /* tsr_grid_hash */
  z ^= z >> 33;
  z *= 0xff51afd7ed558ccdUL;
  z ^= z >> 33;
  z *= 0xc4ceb9fe1a85ec53UL;
  z ^= z >> 33;
  return z;
}

/* grid_probe of host/distance.c: lowers best with the triangles of q's grid cell, stopping at
 * one within stop. */
inline double grid_probe(__global const double *corners, __global const ulong *grid_slots,
                         __global const uint *grid_tris, double4 gp, ulong mask, double3 q, double best, double stop) {
  double fx = floor((q.x - gp.x) / gp.w), fy = floor((q.y - gp.y) / gp.w), fz = floor((q.z - gp.z) / gp.w);
  if (!(fx >= 0.0 && fx < 2097152.0 && fy >= 0.0 && fy < 2097152.0 && fz >= 0.0 && fz < 2097152.0)) return best;
  ulong key = (ulong)fx | ((ulong)fy << 21) | ((ulong)fz << 42);
  ulong s = grid_hash(key) & mask;
  while (grid_slots[2 * s] != 0xffffffffffffffffUL) {
    if (grid_slots[2 * s] == key) {
      ulong range = grid_slots[2 * s + 1];
      uint first = (uint)range, count = (uint)(range >> 32);
      for (uint k = 0; k < count; ++k) {
        __global const double *t = corners + 9 * (size_t)grid_tris[first + k];
        double d2 = triangle_d2(q, load3(t), load3(t + 3), load3(t + 6));
        if (d2 < best) best = d2;
        if (best <= stop) break;
      }
      break;
    }
    s = (s + 1) & mask;
  }
  return best;
}

/* grid_slots/grid_tris/gp/grid_mask: the probe grid of the BVH (tessera/distance.h),
 * used only with use_stop; grid_mask 0 = none. */
__kernel void point_distance(__global const double *bounds, __global const uint *info, __global const double *corners,
                             __global const double *points, ulong n_points, __global const double *transforms,
                             __global const double *stop2, int use_stop, ulong first_pair, uint n_pairs,
                             __global double *out, __global const ulong *grid_slots, __global const uint *grid_tris,
                             double4 gp, ulong grid_mask) {
  uint gid = (uint)get_global_id(0);
  if (gid >= n_pairs) return;
  ulong g = first_pair + (ulong)gid;
  ulong j = g / n_points, i = g - j * n_points;
  __global const double *T = transforms + 12 * j;
  double3 p = load3(points + 3 * i);
  double3 q = (double3)(T[0] * p.x + T[1] * p.y + T[2] * p.z + T[9], T[3] * p.x + T[4] * p.y + T[5] * p.z + T[10],
                        T[6] * p.x + T[7] * p.y + T[8] * p.z + T[11]);
  double stop = use_stop ? stop2[j] : -1.0;
  if (isnan(stop)) stop = -1.0;

  uint stack[TSR_BVH_MAX_DEPTH];
  double stack_d2[TSR_BVH_MAX_DEPTH];
  int sp = 0;
  uint node = 0;
  double best = INFINITY;
  int overflow = 0;
  if (use_stop && stop >= 0.0 && grid_mask != 0UL) { /* a query that may stop early: its cell first */
    best = grid_probe(corners, grid_slots, grid_tris, gp, grid_mask, q, best, stop);
    if (best <= stop) {
      out[gid] = sqrt(best);
      return;
    }
  }
  for (;;) {
    uint a0 = info[2 * node], a1 = info[2 * node + 1];
    int descend = 0;
    if (a1 == 0u) {
      uint l = a0, r = a0 + 1u;
      double dl = box_d2(bounds + 6 * (size_t)l, q), dr = box_d2(bounds + 6 * (size_t)r, q);
      if (dr < dl) {
        uint tn = l;
        l = r;
        r = tn;
        double td = dl;
        dl = dr;
        dr = td;
      }
      if (dl < best) {
        if (dr < best) {
          if (sp == TSR_BVH_MAX_DEPTH) {
            overflow = 1;
            break;
          }
          stack[sp] = r;
          stack_d2[sp] = dr;
          ++sp;
        }
        node = l;
        descend = 1;
      }
    } else {
      __global const double *t = corners + 9 * (size_t)a0;
      for (uint k = 0; k < a1; ++k, t += 9) {
        double d2 = triangle_d2(q, load3(t), load3(t + 3), load3(t + 6));
        if (d2 < best) best = d2;
      }
      if (best <= stop) break;
    }
    if (descend) continue;
    int found = 0;
    while (sp > 0) {
      --sp;
      if (stack_d2[sp] < best) {
        node = stack[sp];
        found = 1;
        break;
      }
    }
    if (!found) break;
  }
  out[gid] = overflow ? NAN : sqrt(best);
}
