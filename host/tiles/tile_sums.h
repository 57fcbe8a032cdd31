/* SPDX-License-Identifier: GPL-3.0-or-later */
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
/* The same in two steps, for shapes that share no triangle. shape_of_triangle[t] is t's
 * shape or UINT32_MAX; terms (4*mesh->n_triangles) gets each triangle's area and area *
 * (centroid - shape_origin) (zeros for a triangle of no shape); out (4*plan->n_chunks) the
 * chunks' sums of those terms in plan order, equal bit for bit to tsr_tile_sums_reference. */
void tsr_triangle_terms_reference(const tsr_mesh_view *mesh, const uint32_t *shape_of_triangle,
                                  const double *shape_origin, int threads, double *terms);
void tsr_chunk_term_sums_reference(const double *terms, const tsr_chunk_plan *plan, int threads, double *out);
/* The same on the device (OpenCL when it is one, the reference otherwise). When the plan's
 * shapes share no triangle and cover at least half of the soup, both paths take the two
 * steps (reading the soup in triangle order; 32 bytes of scratch per triangle); otherwise
 * one step. */
tsr_status tsr_tile_sums(tsr_device *device, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                         const double *shape_origin, double *out, tsr_error *err);

#endif
