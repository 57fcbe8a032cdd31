/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Chunk plans: how the per-triangle kernels see a set of shapes (internal).
 *
 * A shape is a set of triangles (a tile, or several tiles taken as one). Its non-degenerate
 * triangles are listed contiguously in `items` and cut into chunks of at most chunk_size
 * triangles; a chunk never spans two shapes. Kernels (and their C references) produce one
 * partial result per chunk; the host adds the partials of each shape in chunk order, so
 * the reduction order is fixed by the plan, not by the device or the thread count. */
#ifndef TSR_CHUNKS_H
#define TSR_CHUNKS_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

typedef struct tsr_chunk_plan {
  size_t n_shapes;
  size_t n_items;
  uint32_t *items;        /* triangle ids grouped by shape (degenerate ones left out) */
  size_t n_chunks;
  uint32_t *chunk_first;  /* offset of the chunk's first item */
  uint32_t *chunk_count;  /* 1..chunk_size */
  uint32_t *chunk_shape;  /* shape the chunk belongs to */
  size_t *shape_chunks;   /* n_shapes+1: shape k owns chunks [shape_chunks[k], shape_chunks[k+1]) */
  uint32_t chunk_size;
} tsr_chunk_plan;

/* Builds the plan for n_shapes shapes given as CSR (shape k = shape_triangles[offsets[k] ..
 * offsets[k+1])). degenerate may be NULL (nothing excluded). Errors: TSR_ERR_MEMORY,
 * TSR_ERR_RANGE (more than 2^32-1 items). */
tsr_status tsr_chunk_plan_build(size_t n_shapes, const size_t *offsets, const uint32_t *shape_triangles,
                                const uint8_t *degenerate, uint32_t chunk_size, tsr_chunk_plan *plan,
                                tsr_error *err);
void tsr_chunk_plan_free(tsr_chunk_plan *plan);

#endif
