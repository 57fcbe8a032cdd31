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
 * Hierarchical (options->hierarchy, tessera/hierarchy.h; thesis ch. 9): every HAG node below the
 * root is a pattern written once and referred to by every instance of it.
 *  - X3D: the first occurrence of node k (depth first, arcs in order, so every DEF precedes its
 *    USEs in document order) is a `Group DEF='P<k>'` holding the node's own tiles (as in the
 *    one-level file: Transform of the tile's isometry + Shape DEF/USE of its stored mesh) and its
 *    arcs, each a `Transform` of the arc's (M, t) (mirrored by scale '1 1 -1' when det M < 0, as
 *    above) holding the child's `Group DEF` or `Group USE`. The root's content is the Scene's.
 *  - glTF: a node has one parent, so the node tree is repeated for every path while the meshes
 *    are shared. With gpu_instancing, the non-mirrored instances of one stored mesh among the
 *    own tiles of one HAG node (2 or more) become a single node using EXT_mesh_gpu_instancing
 *    (TRANSLATION, ROTATION, SCALE accessors, written once per HAG node and shared by its
 *    copies); the same applies to the root of a one-level scene.
 * Presentation (both formats): a headlight, a viewpoint framing the scene's bounding box (X3D
 * `NavigationInfo headlight='true' type='"EXAMINE" "ANY"'`, a `Viewpoint` on the +z side of the
 * box's centre looking down -z, far enough that the bounding sphere fits the 45 degree field of
 * view; glTF: a perspective camera node placed the same way), and one material per congruence
 * class whose colour is a hash of the class id (tsr_export_class_colour: the same colour for a
 * class in X3D and glTF), or plain grey with no_colors. X3D writes each class's Appearance once
 * (DEF 'C<class>') and USEs it after.
 *
 * Numbers: X3D writes `digits` significant decimal digits (default 9); glTF stores float32
 * positions (relative to each mesh's centroid for the instanced file) and float32 transforms.
 * Files are written to a temporary name and renamed when complete. */
#ifndef TESSERA_EXPORT_H
#define TESSERA_EXPORT_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/hierarchy.h"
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
  const tsr_hierarchy *hierarchy; /* NULL: one level of tile instances; else the HAG (not with flat) */
  int no_colors;      /* nonzero: every shape plain grey instead of a colour per class */
  int gpu_instancing; /* glTF only: EXT_mesh_gpu_instancing for repeated leaves (see above) */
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
 * tsr_write_glb stores them (float32). Every member of *enc is set (whole and part_transform
 * NULL). */
void tsr_x3d_encoding(const int *digits, tsr_encoding *enc);
void tsr_glb_encoding(tsr_encoding *enc);

/* Which meshes that in->parts writes as a part tsr_write_glb writes whole (whole[i] = 1; the
 * others 0; n_meshes entries, caller-owned): glTF nodes have one parent, so every drawn copy of
 * a part repeats |K| (+ 1) child nodes, and a mesh drawn often stores more bytes as a part than
 * whole. Compares the bytes of both (positions 12 per vertex, indices, the extra mesh's JSON,
 * ~64 per repeated node) over the copies drawn (through h when not NULL: the own tile's mesh
 * of each input tile, tsr_hierarchy_placements). Errors: TSR_ERR_MEMORY, and those of
 * tsr_hierarchy_placements. Set the result as the GLB encoding's `whole` for the check. */
tsr_status tsr_glb_whole_meshes(const tsr_instancing *in, const tsr_hierarchy *h, unsigned char *whole, tsr_error *err);

/* The colour of congruence class `cls` (linear RGB in [0, 1]): hue, saturation and value from a
 * hash of the class id, so a class keeps its colour from run to run and in both formats;
 * no_colors gives the plain grey (0.7, 0.7, 0.7). */
void tsr_export_class_colour(uint32_t cls, int no_colors, double rgb[3]);

/* The viewpoint both writers use: the centre of the bounding box of every soup vertex that a
 * triangle uses, and a position on the +z side at the distance where the bounding sphere
 * fills the vertical field of view `fov` (radians). Returns the sphere's radius (0 for an
 * empty soup: then centre = 0 and position = (0, 0, 10)). */
double tsr_export_viewpoint(const tsr_soup *soup, double fov, double centre[3], double position[3]);

#ifdef __cplusplus
}
#endif
#endif
