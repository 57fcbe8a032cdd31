/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Moment kernels' host side (internal; used by moments.c, the symmetry stage and tests). */
#ifndef TSR_MOMENTS_INTERNAL_H
#define TSR_MOMENTS_INTERNAL_H

#include "chunks.h"
#include "tessera/device.h"
#include "tile_sums.h"

/* Adds to acc[TSR_MONO_COUNT(P)] the integrals over triangle (a,b,c) of every monomial of
 * even degree 2..2P (positions already relative to the chosen origin). */
void tsr_triangle_monomials(int P, const double a[3], const double b[3], const double c[3], double *acc);

/* C reference of kernels/moments.cl for chunks [chunk_begin, chunk_end): writes
 * TSR_MONO_COUNT(P) doubles per chunk into out, monomials relative to origin[3*shape]. */
void tsr_moment_monomials_reference(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan, const double *origin, int P,
                                    size_t chunk_begin, size_t chunk_end, int threads, double *out);

/* Per-shape monomial integrals (sums[n_shapes * TSR_MONO_COUNT(P)]) on the device. */
tsr_status tsr_moment_monomials(tsr_device *device, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                const double *origin, int P, double *sums, tsr_error *err);

#endif
