/* Per-shape area and area-weighted centroid: the tile-sums kernel and its C reference
 * (internal; the public entry point is tsr_tiles_measure in tessera/tiles.h). */
#ifndef TSR_TILE_SUMS_H
#define TSR_TILE_SUMS_H

#include "chunks.h"
#include "tessera/device.h"

/* A triangle soup as the kernels read it. */
typedef struct tsr_mesh_view {
  const double *positions; /* 3*n_vertices */
  size_t n_vertices;
  const uint32_t *triangles; /* 3*n_triangles */
  size_t n_triangles;
} tsr_mesh_view;

/* Writes 4 doubles per chunk into out (4*plan->n_chunks): area, and area times (centroid -
 * shape_origin[3*shape]) summed over the chunk's triangles. */
void tsr_tile_sums_reference(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan, const double *shape_origin,
                             int threads, double *out);
/* The same on the device (OpenCL when it is one, the reference otherwise). */
tsr_status tsr_tile_sums(tsr_device *device, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                         const double *shape_origin, double *out, tsr_error *err);

#endif
