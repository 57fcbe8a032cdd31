/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Internal to host/instancing: the last step shared by the passes that rewrite which stored
 * meshes the tiles use (uninstance.c, mirror_copies.c). */
#ifndef TSR_STORED_MESHES_H
#define TSR_STORED_MESHES_H
#include "tessera/instancing.h"

/* Makes meshes[0..n_all) and shapes (caller-allocated, the tiles' mesh indices already pointing
 * into them) the instancing's stored meshes: a mesh without instances is dropped (its shape
 * freed), the others keep their order; the tiles are renumbered through `renumber` (n_all
 * entries, scratch), `in` takes ownership of both arrays and frees its old ones (not their
 * shapes: those moved), and stored_triangles and (mesh mode) max_deviation are recomputed.
 * Cannot fail. */
void tsr_instancing_adopt_meshes(const tsr_soup *soup, const tsr_tiles *tiles, tsr_instancing *in, tsr_stored_mesh *meshes,
                                 tsr_mesh_shape *shapes, size_t n_all, uint32_t *renumber);
#endif
