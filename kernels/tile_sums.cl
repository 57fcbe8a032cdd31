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
