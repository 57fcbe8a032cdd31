/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The edges of a triangle list, sorted so that a triangle's neighbours across each edge lie
 * next to it (internal; symmetry_parts.c, planar_merge.c, fundamental_region.c). */
#ifndef TSR_MESH_EDGES_H
#define TSR_MESH_EDGES_H

#include <stddef.h>
#include <stdint.h>

typedef struct tsr_edge {
  uint32_t a, b, t; /* a < b: the undirected edge of two distinct vertices; t its triangle */
} tsr_edge;

/* The edges of triangles tri[0..3n) into e (room for 3n), sorted by (a, b, t); an edge whose
 * two ends are the same vertex is left out. Returns how many. */
size_t tsr_sorted_edges(const uint32_t *tri, size_t n, tsr_edge *e);

#endif
