/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Sorted edge lists (mesh_edges.h): the adjacency every part and region of a mesh is grown or
 * counted by. */
#include <stdlib.h>

#include "mesh_edges.h"

static int cmp_edge(const void *x, const void *y) {
  const tsr_edge *p = x, *q = y;
  if (p->a != q->a) return p->a < q->a ? -1 : 1;
  if (p->b != q->b) return p->b < q->b ? -1 : 1;
  return p->t < q->t ? -1 : p->t > q->t;
}

size_t tsr_sorted_edges(const uint32_t *tri, size_t n, tsr_edge *e) {
  size_t ne = 0;
  for (size_t t = 0; t < n; ++t)
    for (int c = 0; c < 3; ++c) {
      uint32_t u = tri[3 * t + (size_t)c], v = tri[3 * t + (size_t)(c + 1) % 3];
      if (u != v) e[ne++] = (tsr_edge){u < v ? u : v, u < v ? v : u, (uint32_t)t};
    }
  qsort(e, ne, sizeof *e, cmp_edge);
  return ne;
}
