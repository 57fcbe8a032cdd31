/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Vertex welding (internal; used by tiles.c). */
#ifndef TSR_WELD_H
#define TSR_WELD_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

/* Computes weld_of_vertex[v] for every v < n_vertices: two vertices get the same id when a
 * chain of vertices joins them, each link shorter than or equal to `tolerance` (Euclidean).
 * tolerance == 0 welds bitwise-equal positions only (+0.0 and -0.0 are equal). Ids are
 * numbered 0..*n_welded-1 in order of the lowest vertex index of each group, so the result
 * is independent of thread count and of the order in which pairs are found.
 * Returns TSR_ERR_MEMORY on allocation failure. */
tsr_status tsr_weld_vertices(const double *positions, size_t n_vertices, double tolerance, int threads,
                             uint32_t *weld_of_vertex, size_t *n_welded, tsr_error *err);

/* Union-find over 32-bit indices: parent[i] == i for roots; union keeps the smaller index as
 * root, so the root of a set is always its smallest member. */
static inline uint32_t tsr_uf_find(uint32_t *parent, uint32_t i) {
  uint32_t r = i;
  while (parent[r] != r) r = parent[r];
  while (parent[i] != r) { /* path compression */
    uint32_t next = parent[i];
    parent[i] = r;
    i = next;
  }
  return r;
}
static inline void tsr_uf_union(uint32_t *parent, uint32_t a, uint32_t b) {
  a = tsr_uf_find(parent, a);
  b = tsr_uf_find(parent, b);
  if (a == b) return;
  if (a < b)
    parent[b] = a;
  else
    parent[a] = b;
}

#endif
