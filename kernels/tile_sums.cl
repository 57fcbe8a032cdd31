/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Per-tile area and area-weighted centroid sums (thesis ch. 2 tile statistics; the order-0
 * and order-1 surface moments). One work-item per chunk; the C reference is
 * tsr_tile_sums_reference() in host/tile_sums.c.
 *
 * out[4*c + 0] = sum of triangle areas in chunk c
 * out[4*c + 1..3] = sum of area * (triangle centroid - origin of the chunk's shape) */
__kernel void tile_sums(__global const double *pos, __global const uint *tri, __global const uint *items,
                        __global const uint *chunk_first, __global const uint *chunk_count,
                        __global const uint *chunk_shape, __global const double *shape_origin, uint n_chunks,
                        __global double *out) {
  uint c = (uint)get_global_id(0);
  if (c >= n_chunks) return;
  uint first = chunk_first[c], count = chunk_count[c], shape = chunk_shape[c];
  double3 o = (double3)(shape_origin[3 * shape], shape_origin[3 * shape + 1], shape_origin[3 * shape + 2]);
  realv area = 0.0, sx = 0.0, sy = 0.0, sz = 0.0;
  for (uint b = 0; b < count; b += TSR_VW) {
    double ax[TSR_VW], ay[TSR_VW], az[TSR_VW], bx[TSR_VW], by[TSR_VW], bz[TSR_VW], cx[TSR_VW], cy[TSR_VW], cz[TSR_VW];
    tsr_gather_triangles(pos, tri, items, first, count, b, o, ax, ay, az, bx, by, bz, cx, cy, cz);
    realv Ax = TSR_VLOAD(ax), Ay = TSR_VLOAD(ay), Az = TSR_VLOAD(az);
    realv Bx = TSR_VLOAD(bx), By = TSR_VLOAD(by), Bz = TSR_VLOAD(bz);
    realv Cx = TSR_VLOAD(cx), Cy = TSR_VLOAD(cy), Cz = TSR_VLOAD(cz);
    realv e1x = Bx - Ax, e1y = By - Ay, e1z = Bz - Az, e2x = Cx - Ax, e2y = Cy - Ay, e2z = Cz - Az;
    realv nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    realv a = 0.5 * sqrt(nx * nx + ny * ny + nz * nz);
    area += a;
    realv w = a * (1.0 / 3.0);
    sx += w * (Ax + Bx + Cx);
    sy += w * (Ay + By + Cy);
    sz += w * (Az + Bz + Cz);
  }
  out[4 * c] = tsr_hsum(area);
  out[4 * c + 1] = tsr_hsum(sx);
  out[4 * c + 2] = tsr_hsum(sy);
  out[4 * c + 3] = tsr_hsum(sz);
}

/* The same sums in two steps, for shapes that share no triangle (tiles): the C references are
 * tsr_triangle_terms_reference() and tsr_chunk_term_sums_reference() in host/tile_sums.c.
 * Step 1 reads the soup in triangle order, one work-item per triangle, where the one-step
 * kernel reads a shuffled soup's triangles tile by tile, a cache miss per corner; step 2 then
 * reads one 32-byte term per triangle.
 *
 * terms[4*t + 0] = area of triangle t; terms[4*t + 1..3] = area * (centroid - origin of t's
 * shape); zeros for a triangle of no shape (shape_of_triangle[t] = 0xffffffff). */
__kernel void triangle_terms(__global const double *pos, __global const uint *tri, __global const uint *shape_of_triangle,
                             __global const double *shape_origin, uint n_triangles, __global double *terms) {
  uint t = (uint)get_global_id(0);
  if (t >= n_triangles) return;
  uint s = shape_of_triangle[t];
  __global double *w = terms + 4 * (size_t)t; /* 4 t passes 2^32 for more than 2^30 triangles */
  if (s == 0xffffffffu) {
    w[0] = w[1] = w[2] = w[3] = 0.0;
    return;
  }
  double3 o = (double3)(shape_origin[3 * (size_t)s], shape_origin[3 * (size_t)s + 1], shape_origin[3 * (size_t)s + 2]);
  size_t i0 = 3 * (size_t)tri[3 * (size_t)t], i1 = 3 * (size_t)tri[3 * (size_t)t + 1], i2 = 3 * (size_t)tri[3 * (size_t)t + 2];
  double3 A = (double3)(pos[i0], pos[i0 + 1], pos[i0 + 2]) - o;
  double3 B = (double3)(pos[i1], pos[i1 + 1], pos[i1 + 2]) - o;
  double3 C = (double3)(pos[i2], pos[i2 + 1], pos[i2 + 2]) - o;
  double3 n = cross(B - A, C - A);
  double a = 0.5 * sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
  double3 m = a * (A + B + C) / 3.0;
  w[0] = a;
  w[1] = m.x;
  w[2] = m.y;
  w[3] = m.z;
}

/* out[4*c + k] = sum of terms[4*t + k] over chunk c's triangles t, in the chunk's order. */
__kernel void chunk_term_sums(__global const double *terms, __global const uint *items, __global const uint *chunk_first,
                              __global const uint *chunk_count, uint n_chunks, __global double *out) {
  uint c = (uint)get_global_id(0);
  if (c >= n_chunks) return;
  uint first = chunk_first[c], count = chunk_count[c];
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (uint i = 0; i < count; ++i) {
    __global const double *w = terms + 4 * (size_t)items[first + i];
    s0 += w[0];
    s1 += w[1];
    s2 += w[2];
    s3 += w[3];
  }
  __global double *dst = out + 4 * (size_t)c;
  dst[0] = s0;
  dst[1] = s1;
  dst[2] = s2;
  dst[3] = s3;
}
