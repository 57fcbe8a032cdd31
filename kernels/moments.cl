/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Generalized moments (thesis §4.3): per chunk, the integrals over its triangles of every
 * monomial s^α of even degree 2..2P, s measured from the shape's centroid, by a symmetric
 * Gauss rule of degree 2P (kernels/tsr_quadrature.h). The integrand of every coefficient
 * C^{2p}_{2l,m} is a homogeneous polynomial of degree 2p, i.e. a combination of these
 * monomials, so the rule is exact up to rounding; the host turns the monomial integrals of
 * each shape into spherical-harmonic coefficients (host/moments.c). C reference:
 * tsr_moment_monomials_reference() in host/moments.c.
 *
 * Build options: -DTSR_MOMENT_P=P (1..5), -DTSR_VW=lanes.
 * out[(c - chunk_base) * NMON + k] = sum over the triangles of chunk c of the integral of
 * monomial k (layout of kernels/tsr_monomials.h). */
#ifndef TSR_MOMENT_P
#define TSR_MOMENT_P 5
#endif
#define NMON TSR_MONO_COUNT(TSR_MOMENT_P)

#if TSR_MOMENT_P <= 1
#define QRULE tsr_quad_deg2
#elif TSR_MOMENT_P == 2
#define QRULE tsr_quad_deg4
#elif TSR_MOMENT_P == 3
#define QRULE tsr_quad_deg6
#elif TSR_MOMENT_P == 4
#define QRULE tsr_quad_deg8
#else
#define QRULE tsr_quad_deg10
#endif
#define NQ TSR_QUAD_POINTS(2 * TSR_MOMENT_P)

__kernel void moment_monomials(__global const double *pos, __global const uint *tri, __global const uint *items,
                               __global const uint *chunk_first, __global const uint *chunk_count,
                               __global const uint *chunk_shape, __global const double *shape_origin,
                               uint chunk_base, uint n_chunks, __global double *out) {
  uint local_chunk = (uint)get_global_id(0);
  if (local_chunk >= n_chunks) return;
  uint c = chunk_base + local_chunk;
  uint first = chunk_first[c], count = chunk_count[c], shape = chunk_shape[c];
  double3 o = (double3)(shape_origin[3 * shape], shape_origin[3 * shape + 1], shape_origin[3 * shape + 2]);
  realv acc[NMON];
#pragma unroll
  for (int k = 0; k < NMON; ++k) acc[k] = 0.0;
  for (uint b = 0; b < count; b += TSR_VW) {
    double ax[TSR_VW], ay[TSR_VW], az[TSR_VW], bx[TSR_VW], by[TSR_VW], bz[TSR_VW], cx[TSR_VW], cy[TSR_VW], cz[TSR_VW];
    tsr_gather_triangles(pos, tri, items, first, count, b, o, ax, ay, az, bx, by, bz, cx, cy, cz);
    realv Ax = TSR_VLOAD(ax), Ay = TSR_VLOAD(ay), Az = TSR_VLOAD(az);
    realv e1x = TSR_VLOAD(bx) - Ax, e1y = TSR_VLOAD(by) - Ay, e1z = TSR_VLOAD(bz) - Az;
    realv e2x = TSR_VLOAD(cx) - Ax, e2y = TSR_VLOAD(cy) - Ay, e2z = TSR_VLOAD(cz) - Az;
    realv nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    realv area = 0.5 * sqrt(nx * nx + ny * ny + nz * nz);
#pragma unroll
    for (int q = 0; q < NQ; ++q) {
      realv px = fma(QRULE[q][1], e2x, fma(QRULE[q][0], e1x, Ax));
      realv py = fma(QRULE[q][1], e2y, fma(QRULE[q][0], e1y, Ay));
      realv pz = fma(QRULE[q][1], e2z, fma(QRULE[q][0], e1z, Az));
      realv wa = QRULE[q][2] * area;
      realv mono[NMON];
      mono[0] = px * px, mono[1] = px * py, mono[2] = px * pz, mono[3] = py * py, mono[4] = py * pz, mono[5] = pz * pz;
#pragma unroll
      for (int k = 6; k < NMON; ++k)
        mono[k] = (TSR_MONO_KIND[k] == 0 ? mono[0] : TSR_MONO_KIND[k] == 1 ? mono[3] : mono[5]) * mono[TSR_MONO_SRC[k]];
#pragma unroll
      for (int k = 0; k < NMON; ++k) acc[k] = fma(wa, mono[k], acc[k]);
    }
  }
  __global double *dst = out + (size_t)local_chunk * NMON;
#pragma unroll
  for (int k = 0; k < NMON; ++k) dst[k] = tsr_hsum(acc[k]);
}

/* CPU variant: one triangle at a time per work-item, the monomials of each degree in the
 * 8 lanes of double8 vectors (kernels/tsr_moments_cpu.h, generated), so the per-chunk sums
 * stay in registers. Same arguments and output as moment_monomials. min_vector_width(512)
 * lets the x86 back end use 512-bit registers where it would otherwise prefer 256. */
__kernel __attribute__((min_vector_width(512))) void moment_monomials_cpu(
    __global const double *pos, __global const uint *tri, __global const uint *items, __global const uint *chunk_first,
    __global const uint *chunk_count, __global const uint *chunk_shape, __global const double *shape_origin,
    uint chunk_base, uint n_chunks, __global double *out) {
  uint local_chunk = (uint)get_global_id(0);
  if (local_chunk >= n_chunks) return;
  uint c = chunk_base + local_chunk;
  uint first = chunk_first[c], count = chunk_count[c], shape = chunk_shape[c];
  double8 O = (double8)(shape_origin[3 * shape], shape_origin[3 * shape + 1], shape_origin[3 * shape + 2], 0, 0, 0, 0, 0);
  TSR_CPU_DECLARE_ACC
  for (uint i = 0; i < count; ++i) {
    uint t = items[first + i];
    uint ia = 3 * tri[3 * t], ib = 3 * tri[3 * t + 1], ic = 3 * tri[3 * t + 2];
    double8 A = (double8)(pos[ia], pos[ia + 1], pos[ia + 2], 0, 0, 0, 0, 0) - O;
    double8 E1 = (double8)(pos[ib], pos[ib + 1], pos[ib + 2], 0, 0, 0, 0, 0) - O - A;
    double8 E2 = (double8)(pos[ic], pos[ic + 1], pos[ic + 2], 0, 0, 0, 0, 0) - O - A;
    double nx = E1.s1 * E2.s2 - E1.s2 * E2.s1, ny = E1.s2 * E2.s0 - E1.s0 * E2.s2, nz = E1.s0 * E2.s1 - E1.s1 * E2.s0;
    double area = 0.5 * sqrt(nx * nx + ny * ny + nz * nz);
#pragma unroll
    for (int q = 0; q < NQ; ++q) {
      double8 P = fma((double8)(QRULE[q][1]), E2, fma((double8)(QRULE[q][0]), E1, A));
      double8 WA = (double8)(QRULE[q][2] * area);
      TSR_CPU_POINT_BODY(P, WA)
    }
  }
  __global double *dst = out + (size_t)local_chunk * NMON;
  TSR_CPU_STORE(dst)
}
