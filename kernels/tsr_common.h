/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Definitions shared by every tessera kernel; prepended to each program's source.
 *
 * Kernels process chunks of triangles (see host/tiles/chunks.h). On CPU devices one work-item
 * handles TSR_VW triangles at a time in explicit vector registers (doubleN), which makes the
 * SIMD use independent of the OpenCL compiler's auto-vectorizer; on GPUs TSR_VW is 1 and
 * each work-item is scalar. The host passes -DTSR_VW=<lanes>. */
#ifndef TSR_COMMON_H
#define TSR_COMMON_H

#pragma OPENCL EXTENSION cl_khr_fp64 : enable

#ifndef TSR_VW
#define TSR_VW 1
#endif

#define TSR_CAT_(a, b) a##b
#define TSR_CAT(a, b) TSR_CAT_(a, b)

#if TSR_VW == 1
typedef double realv;
#define TSR_VLOAD(p) (*(p))
#define TSR_VSTORE(v, p) (*(p) = (v))
inline double tsr_hsum(realv v) { return v; }
#else
typedef TSR_CAT(double, TSR_VW) realv;
#define TSR_VLOAD(p) TSR_CAT(vload, TSR_VW)(0, (p))
#define TSR_VSTORE(v, p) TSR_CAT(vstore, TSR_VW)((v), 0, (p))
/* Lanes added in a fixed order: lane 0 + lane 1 + ... */
inline double tsr_hsum(realv v) {
  double a[TSR_VW];
  TSR_VSTORE(v, a);
  double s = 0.0;
  for (int i = 0; i < TSR_VW; ++i) s += a[i];
  return s;
}
#endif

/* Gathers the corners of up to TSR_VW triangles of a chunk, relative to `origin`, into
 * lane arrays. Lanes past the end of the chunk get a zero triangle, which contributes 0 to
 * every surface integral (its area is 0). */
inline void tsr_gather_triangles(__global const double *pos, __global const uint *tri, __global const uint *items,
                                 uint first, uint count, uint block, double3 origin, double ax[TSR_VW],
                                 double ay[TSR_VW], double az[TSR_VW], double bx[TSR_VW], double by[TSR_VW],
                                 double bz[TSR_VW], double cx[TSR_VW], double cy[TSR_VW], double cz[TSR_VW]) {
  for (int j = 0; j < TSR_VW; ++j) {
    uint k = block + (uint)j;
    int valid = k < count;
    uint t = items[first + (valid ? k : 0u)];
    double m = valid ? 1.0 : 0.0;
    uint ia = tri[3 * t], ib = tri[3 * t + 1], ic = tri[3 * t + 2];
    ax[j] = m * (pos[3 * ia] - origin.x), ay[j] = m * (pos[3 * ia + 1] - origin.y), az[j] = m * (pos[3 * ia + 2] - origin.z);
    bx[j] = m * (pos[3 * ib] - origin.x), by[j] = m * (pos[3 * ib + 1] - origin.y), bz[j] = m * (pos[3 * ib + 2] - origin.z);
    cx[j] = m * (pos[3 * ic] - origin.x), cy[j] = m * (pos[3 * ic + 1] - origin.y), cz[j] = m * (pos[3 * ic + 2] - origin.z);
  }
}

#endif
