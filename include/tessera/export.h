/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — instanced and flat scene output (thesis §5.1: compression measured as X3D size).
 *
 * Instanced: every stored mesh is written once, in the frame of its representative tile (centred
 * on that tile's centroid), and every tile is that mesh under its isometry q = M p + t.
 *  - X3D 3.3 (XML encoding): the first use of a mesh is a `Shape DEF`, later ones `Shape USE`,
 *    each inside a `Transform` with translation t, rotation (axis-angle) R and, for a mirrored
 *    copy, scale "1 1 -1" where M = R·diag(1,1,-1) (X3D applies scale, then rotation, then
 *    translation).
 *  - glTF 2.0 binary (.glb): one mesh per stored mesh shared by every node that uses it; each
 *    node has translation, rotation (unit quaternion x,y,z,w) and scale (1,1,±1). A node whose
 *    transform has a negative determinant is a mirrored copy; glTF renderers then reverse the
 *    front-face winding (glTF 2.0 §3.7.4).
 *  - A tile that is the only user of its mesh (tsr_instancing_in_place) is written in world
 *    coordinates without a transform, exactly as in the flat file: instancing never makes a
 *    file larger than its flat reference by more than the DEF names.
 * Flat: the same tiles, each as its own mesh in world coordinates, with the same number format:
 * the like-with-like baseline for the size ratios.
 *
 * Numbers: X3D writes `digits` significant decimal digits (default 9); glTF stores float32
 * positions (relative to each mesh's centroid for the instanced file) and float32 transforms.
 * Files are written to a temporary name and renamed when complete. */
#ifndef TESSERA_EXPORT_H
#define TESSERA_EXPORT_H

#include <stddef.h>

#include "tessera/instancing.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tsr_export_options {
  int digits;  /* significant digits in X3D, 1..17; 0 = 9 */
  int flat;    /* nonzero: write the flat (uninstanced) version */
} tsr_export_options;

/* Writes the scene as X3D; `in` gives the instancing (required unless options->flat). On
 * success *bytes (may be NULL) gets the file size. Errors: TSR_ERR_IO, TSR_ERR_MEMORY. */
tsr_status tsr_write_x3d(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err);
/* Writes the scene as glTF 2.0 binary (.glb). */
tsr_status tsr_write_glb(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err);

/* The rotation R and the mirror flag of an isometry M (det ±1): M = R for det +1 and
 * M = R·diag(1,1,-1) otherwise. axis_angle gets (x, y, z, angle), quat (x, y, z, w). */
void tsr_isometry_decompose(const double M[9], double R[9], int *mirrored, double axis_angle[4], double quat[4]);

/* The encodings of the two writers (for tsr_instancing_deviation): positions and transforms
 * as tsr_write_x3d prints them with `*digits` digits (digits must outlive the encoding), and as
 * tsr_write_glb stores them (float32). */
void tsr_x3d_encoding(const int *digits, tsr_encoding *enc);
void tsr_glb_encoding(tsr_encoding *enc);

#ifdef __cplusplus
}
#endif
#endif
