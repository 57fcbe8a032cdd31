/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Chunk plans for the per-triangle kernels (see chunks.h). */
#include <string.h>

#include "chunks.h"
#include "tessera/tiles.h"
#include "util.h"

tsr_status tsr_chunk_plan_build(size_t n_shapes, const size_t *offsets, const uint32_t *tri, const uint8_t *degenerate,
                                uint32_t chunk_size, tsr_chunk_plan *plan, tsr_error *err) {
  memset(plan, 0, sizeof *plan);
  if (chunk_size == 0) chunk_size = 64;
  plan->chunk_size = chunk_size;
  plan->n_shapes = n_shapes;
  size_t n_items = 0, n_chunks = 0;
  for (size_t s = 0; s < n_shapes; ++s) {
    size_t k = 0;
    for (size_t i = offsets[s]; i < offsets[s + 1]; ++i) k += !(degenerate && tsr_degenerate_excluded(degenerate[tri[i]]));
    n_items += k;
    n_chunks += (k + chunk_size - 1) / chunk_size;
  }
  if (n_items >= UINT32_MAX) return tsr_error_set(err, TSR_ERR_RANGE, "too many triangles for one chunk plan (%zu)", n_items);
  plan->items = tsr_alloc_array(n_items, sizeof(uint32_t));
  plan->chunk_first = tsr_alloc_array(n_chunks, sizeof(uint32_t));
  plan->chunk_count = tsr_alloc_array(n_chunks, sizeof(uint32_t));
  plan->chunk_shape = tsr_alloc_array(n_chunks, sizeof(uint32_t));
  plan->shape_chunks = tsr_alloc_array(n_shapes + 1, sizeof(size_t));
  if (!plan->items || !plan->chunk_first || !plan->chunk_count || !plan->chunk_shape || !plan->shape_chunks) {
    tsr_chunk_plan_free(plan);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for a chunk plan of %zu triangles", n_items);
  }
  size_t item = 0, chunk = 0;
  for (size_t s = 0; s < n_shapes; ++s) {
    plan->shape_chunks[s] = chunk;
    size_t start = item;
    for (size_t i = offsets[s]; i < offsets[s + 1]; ++i)
      if (!(degenerate && tsr_degenerate_excluded(degenerate[tri[i]]))) plan->items[item++] = tri[i];
    for (size_t c = start; c < item; c += chunk_size) {
      plan->chunk_first[chunk] = (uint32_t)c;
      plan->chunk_count[chunk] = (uint32_t)(item - c < chunk_size ? item - c : chunk_size);
      plan->chunk_shape[chunk] = (uint32_t)s;
      ++chunk;
    }
  }
  plan->shape_chunks[n_shapes] = chunk;
  plan->n_items = item;
  plan->n_chunks = chunk;
  return TSR_OK;
}

void tsr_chunk_plan_free(tsr_chunk_plan *plan) {
  free(plan->items);
  free(plan->chunk_first);
  free(plan->chunk_count);
  free(plan->chunk_shape);
  free(plan->shape_chunks);
  memset(plan, 0, sizeof *plan);
}
