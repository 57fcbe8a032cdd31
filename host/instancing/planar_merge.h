/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Re-meshing the planar patches of a region (internal; planar_merge.c, for the fundamental
 * regions of fundamental_region.c, thesis §5.2). */
#ifndef TSR_PLANAR_MERGE_H
#define TSR_PLANAR_MERGE_H

#include <stddef.h>
#include <stdint.h>

/* The triangles tri[0..3n) (indices into pos, 3 doubles per vertex; src[n] a tag each) with
 * every edge-connected patch of coplanar triangles (each corner within plane_eps of the patch's
 * first triangle's plane, normals the same way) whose outline is one simple loop re-triangulated
 * from that loop: corners within line_eps of the segment of their neighbours dropped, the
 * polygon cut into ears. A
 * patch is kept as it is when that would not give fewer triangles or cannot be done (holes,
 * touching loops, non-manifold edges). Writes the result to out_tri (room for 3n) and out_src
 * (room for n; a new triangle takes its patch's first triangle's tag) and returns its count
 * (<= n), or SIZE_MAX when out of memory. The area and the oriented normals are those of the
 * input, within plane_eps and line_eps; a dropped corner on a straight stretch can leave a T-junction where a
 * neighbouring patch keeps it (no gap: the corner lies on the new edge). */
size_t tsr_planar_merge(const double *pos, size_t n_vertices, const uint32_t *tri, const uint32_t *src, size_t n,
                        double plane_eps, double line_eps, uint32_t *out_tri, uint32_t *out_src);

#endif
