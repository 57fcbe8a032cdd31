/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the check of a surface-instanced scene (`analyze --match surface`): every instance,
 * as a file stores it, lies on its input tile's surface and covers it, within a bound.
 *
 * With TSR_MATCH_SURFACE (tessera/instancing.h) a re-meshed copy is written as an instance of its
 * class representative's mesh, so the output no longer reproduces its triangles and the lossless
 * corner check (tsr_instancing_deviations) does not apply. What must hold instead is the thesis'
 * congruence criterion (§4.4.3, eq. 4.8, the d_A of the verification) between the instance and
 * the tile it stands for:
 *
 *   d(k) = max( max over the instance's vertices v of dist(v, surface of tile k),
 *               max over tile k's vertices u of dist(u, surface of the instance) )
 *
 * where the instance is the stored mesh under its transform with the numbers as the file stores
 * them (tsr_encoding: X3D decimal digits, glTF float32), exactly as a reader rebuilds it. Both
 * terms are measured by the library's exact point-to-surface distance (tessera/distance.h:
 * tsr_bvh_build, tsr_isometry_distances, tsr_max_distance) in the tile's frame (positions
 * relative to its centroid); each stored mesh's BVH is built once per encoding and shared by
 * its instances. The encoded transforms are orthogonal to double precision (rebuilt from a
 * normalised quaternion), so inverting them adds only rounding. */
#ifndef TESSERA_SURFACE_CHECK_H
#define TESSERA_SURFACE_CHECK_H

#include <stddef.h>

#include "tessera/device.h"
#include "tessera/instancing.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tsr_surface_distance {
  double max_distance;  /* max over every tile of d(k) */
  size_t worst_tile;    /* a tile where it is reached (the lowest id among ties) */
  size_t tiles;         /* tiles measured: every tile of the scene */
  size_t instances;     /* of which written as a transformed stored mesh (not in place) */
} tsr_surface_distance;

/* d(k) above for every tile k of the instancing `in` (computed in either match mode; in-place
 * tiles are measured as the file stores them, in world coordinates), for each encoding
 * encs[e] (NULL = exact double precision), e < n_enc: out[e] gets the maximum over the tiles.
 * Tiles are measured in parallel with the device's threads on the C path; on an OpenCL device
 * the tiles with at least 8192 triangles (input or stored) run on the device (one tile at a time;
 * small tiles would be dominated by launch costs). The result does not depend on the thread
 * count or the device (the kernel and the C reference give the same distances).
 * Errors: TSR_ERR_MEMORY, TSR_ERR_OPENCL, TSR_ERR_NONFINITE (an encoded position or transform is
 * not finite), with the tile named in the message. */
tsr_status tsr_instancing_surface_distances(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                            const tsr_encoding *const *encs, size_t n_enc, tsr_device *device,
                                            tsr_surface_distance *out, tsr_error *err);
/* The same, and per_tile (may be NULL; n_tiles x n_enc, caller-owned) gets every tile's d(k):
 * per_tile[n_enc k + e] (INFINITY where it is not finite). */
tsr_status tsr_instancing_surface_tile_distances(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                                 const tsr_encoding *const *encs, size_t n_enc, tsr_device *device,
                                                 tsr_surface_distance *out, double *per_tile, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
