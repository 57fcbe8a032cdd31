/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — tile-level instancing: verified congruence classes, the isometry of every tile from
 * its class representative, and the set of distinct meshes a lossless instanced scene stores
 * (thesis §4.5.2–4.5.3, §5.1).
 *
 * 1. Descriptor classes (tessera/classes.h) propose congruent tiles.
 * 2. The representative (first tile) of each class gets its symmetry group (tessera/symmetry.h).
 * 3. Every other member gets seed isometries from labelled moment directions
 *    (tessera/isometry.h) and, by Property 4, all maps seed·G for G in the representative's group.
 *    A map under which the representative's triangles land one to one on the member's (within
 *    the tolerance) makes the member an *instance* of the representative's mesh; otherwise a map
 *    verified on the surfaces (d_A <= tolerance) makes it a congruent copy with a different mesh
 *    (a re-meshed copy), stored as a mesh *variant* of the class (or an instance of an earlier
 *    variant); a member no map verifies for starts a class of its own (a descriptor false
 *    positive, thesis Table 4.10).
 *    With TSR_MATCH_SURFACE a re-meshed copy is instead an instance of the representative's
 *    mesh by its verified map: one stored mesh per verified class (thesis §5.1).
 * 4. Stored meshes are kept in the frame of their representative tile, centred on its centroid.
 *
 * The result is deterministic: classes, variants and representatives follow tile order whatever
 * the thread count. */
#ifndef TESSERA_INSTANCING_H
#define TESSERA_INSTANCING_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "tessera/classes.h"
#include "tessera/device.h"
#include "tessera/isometry.h"
#include "tessera/moments.h"
#include "tessera/soup.h"
#include "tessera/symmetry.h"
#include "tessera/symmetry_parts.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a stored mesh must share with the tiles that are its instances. */
typedef enum tsr_match_mode {
  TSR_MATCH_MESH = 0,    /* the same mesh (vertices and triangles): lossless, the default; a class
                            with re-meshed members stores one mesh per distinct triangulation */
  TSR_MATCH_SURFACE = 1  /* the same surface (thesis §4.5, §5.1): every verified class stores one
                            mesh, its representative's, and every member is an instance of it by
                            the verified isometry; checked by tsr_instancing_surface_distances */
} tsr_match_mode;

typedef struct tsr_instancing_options {
  double tolerance;        /* ε, relative to each tile's bounding-box diagonal; 0 = 1e-6 */
  double class_tolerance;  /* descriptor τ; 0 = 10 ε, and 10 max(ε, frame_floor / d) for a tile of diagonal d */
  double floor;            /* absolute tolerance floor (the input's precision, e.g. 4 x tsr_soup_quantum);
                              each tile's tolerance is max(ε x its diagonal, floor) */
  double frame_floor;      /* the floor when it comes from a decimal rounding of the file (4 x
                              tsr_soup_decimal_quantum), else 0: the scene level then measures the
                              tiles' frames to that precision (tsr_ls_frame_epsilon) */
  int threads;             /* 0 = the device's */
  tsr_match_mode match;    /* 0 = TSR_MATCH_MESH */
} tsr_instancing_options;

typedef struct tsr_tile_instance {
  uint32_t cls;            /* verified congruence class */
  uint32_t mesh;           /* stored mesh this tile is an instance of */
  double M[9];             /* maps the stored mesh (centred) onto the tile: q = M p + t */
  double t[3];             /* the tile's centroid */
  double class_M[9];       /* maps the class representative (centred) onto the tile (centred) */
  int proper;              /* det M > 0; 0 for a mirrored copy */
  double deviation;        /* largest vertex deviation of the mesh match (absolute); with
                              TSR_MATCH_SURFACE, for a tile whose mesh is not its stored mesh's
                              (no vertex correspondence exists), the d_A of M instead */
  double distance;         /* d_A of class_M on the surfaces when the meshes differ, else = deviation */
} tsr_tile_instance;

typedef struct tsr_stored_mesh {
  uint32_t tile;           /* the tile whose geometry is stored */
  uint32_t cls;
  size_t n_instances;
} tsr_stored_mesh;

typedef struct tsr_instancing {
  size_t n_tiles;
  tsr_tile_instance *tiles;   /* n_tiles */
  size_t n_classes;
  uint32_t *class_rep;        /* n_classes: representative tile */
  tsr_symmetry *class_group;  /* n_classes: group of the representative */
  size_t n_meshes;
  tsr_stored_mesh *meshes;
  tsr_mesh_shape *shapes;     /* n_meshes: the stored geometry (centred on meshes[i].tile's centroid) */
  size_t input_triangles, stored_triangles;
  size_t n_mirrored;          /* tiles placed by an improper map (det M < 0) in the output */
  size_t n_mirror_copies;     /* tiles that are mirror images of their class representative: no
                                 proper map exists (proper maps are preferred whenever one does) */
  size_t n_remeshed_copies, n_descriptor_splits;
  double max_deviation;       /* over all tiles, recomputed from the soup (see tsr_instancing_deviation);
                                 TSR_MATCH_SURFACE: 0, not computed (a re-meshed instance has no corner
                                 correspondence; see tsr_instancing_surface_distances) */
  tsr_match_mode match;       /* the mode the instancing was computed with */
  double tolerance;           /* ε used */
  double floor;               /* absolute tolerance floor used */
  double frame_floor;         /* the options' frame_floor */
  tsr_mesh_part *parts;       /* NULL, or n_meshes: how each stored mesh is written (a part under a
                                 subgroup of its symmetries, tessera/symmetry_parts.h; n_elements 1:
                                 whole); set by tsr_instancing_symmetry_parts, dropped by every
                                 function that renumbers the meshes */
  tsr_classes descriptor;     /* the descriptor classes before verification */
  double time_classes_s, time_groups_s, time_isometries_s, time_variants_s;
} tsr_instancing;

/* How the numbers a file stores are rounded, for the tolerance a check allows a tile. `unit`: the
 * relative rounding of every stored number (X3D with D significant digits: 0.5 x 10^(1-D); glTF
 * float32: 2^-24; a check in double precision: 2^-53; never taken below 2^-52, the double
 * arithmetic of the writer and of the check); `magnitude`: a bound on |x| of every position,
 * local coordinate and translation the drawn copy's numbers hold; `transforms`: the rounded rigid
 * maps composed on the way (0 for a tile written in world coordinates, 1 for a tile instance,
 * 1 + the arcs of its path through a hierarchy); `welded`: the largest distance between an input
 * corner of the tile and the position its welded vertex is stored at (tsr_tile_mesh_shape keeps
 * one position per welded vertex, the first; a chain of near-duplicate vertices can move a corner
 * by more than the weld tolerance), added as it is: what the stages compare is the welded mesh. */
typedef struct tsr_rounding {
  double unit;
  double magnitude;
  unsigned transforms;
  double welded;
} tsr_rounding;
#define TSR_ROUNDING_X3D(digits) (0.5 * pow(10.0, 1 - (digits)))
#define TSR_ROUNDING_FLOAT32 0x1p-24
#define TSR_ROUNDING_DOUBLE 0x1p-53

/* The one tolerance rule of a tile (docs/tolerances.md, "Tile tolerance"): what instancing
 * accepts for tile k (the hierarchy's arcs and the local symmetries too) and what the check of
 * the written files allows it,
 *     tau_k = max(epsilon x d_k, tolerance_floor) + rounding + welded,
 * d_k the tile's bounding-box diagonal (tiles->info must be measured). rounding = 0 when
 * `rounding` is NULL (acceptance, in double precision; welded 0), else unit x magnitude x (1 + 8 transforms):
 * a stored position is off by at most unit x |p|; a rounded rigid map moves a point x by at most
 * 6 unit |x| through its rotation (X3D: the axis and the angle <= pi each rounded, pi + 2 + slack;
 * glTF: a float32 quaternion, 2) plus unit |t| through its translation, and the rotations of the
 * maps composed after it keep that error's length. */
double tsr_tile_tolerance(const tsr_tiles *tiles, size_t k, double epsilon, double tolerance_floor, const tsr_rounding *rounding);

/* Instancing of the tiles of a soup (tiles->info and per-tile moments `m` must be computed).
 * Errors: TSR_ERR_MEMORY, TSR_ERR_OPENCL, and those of the symmetry stage. */
tsr_status tsr_instancing_compute(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m,
                                  const tsr_instancing_options *options, tsr_device *device, tsr_instancing *out,
                                  tsr_error *err);
void tsr_instancing_free(tsr_instancing *in);

/* How a file encodes geometry, for measuring what a writer really stores: `position` rounds a
 * stored-mesh position (centred), `transform` rounds an instance transform (M, t) in place,
 * both as the file writes them. NULL members (or a NULL encoding) mean exact. */
typedef struct tsr_encoding {
  void (*position)(double p[3], void *user);
  void (*transform)(double M[9], double t[3], void *user);
  void *user;
  const unsigned char *whole; /* NULL, or n_meshes flags: the file writes mesh i whole although
                                 in->parts writes it as a part (tsr_glb_whole_meshes) */
  void (*part_transform)(double M[9], double t[3], void *user); /* NULL: `transform`; else how the file
                                 writes the transforms that draw a part under its elements (for a
                                 caller whose `transform` is NULL because it composed the instance
                                 transforms itself, tsr_hierarchy_placements) */
} tsr_encoding;

/* The symmetry group of tile k (about its own centroid, world axes): its class
 * representative's group carried over by the class map M (elements M G M^T, axes M a).
 * out is freed with tsr_symmetry_free. Errors: TSR_ERR_MEMORY. */
tsr_status tsr_instancing_tile_group(const tsr_instancing *in, size_t k, tsr_symmetry *out, tsr_error *err);

/* Whether tile k is the only user of its stored mesh, placed by the identity, and that mesh is
 * written whole (not as a part, tsr_instancing_mesh_compressed): the writers then
 * store it in world coordinates exactly as the flat file does (a transform would only add bytes
 * and a rounding step), and tsr_instancing_deviation measures it that way. */
int tsr_instancing_in_place(const tsr_instancing *in, size_t k);

/* The largest distance between an input triangle corner and its reconstruction from the stored
 * meshes and instance transforms as `enc` encodes them, over every triangle of every tile
 * (INFINITY when an instance does not reproduce its tile). *n_reconstructed (may be NULL)
 * counts the triangles reconstructed: the soup's triangle count when none is missing or extra.
 * With flat != 0 every tile is its own mesh with the identity transform (the flat export). */
double tsr_instancing_deviation(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, int flat,
                                const tsr_encoding *enc, size_t *n_reconstructed);
/* The same for several encodings in one pass over the tiles (each correspondence is derived
 * once): dev[2e] instanced and dev[2e+1] flat for encs[e] (NULL = exact), e < n_enc <= 8.
 * *n_reconstructed (may be NULL) as above, for the instanced output. per_tile (may be NULL;
 * n_tiles x 2 n_enc, caller-owned) gets each tile's own errors in the same layout:
 * per_tile[2 n_enc k + 2e] instanced, + 1 flat (INFINITY where the tile is not reproduced). */
void tsr_instancing_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                               const tsr_encoding *const *encs, size_t n_enc, double *dev, size_t *n_reconstructed,
                               double *per_tile);

/* One drawn copy of a hierarchy (tessera/hierarchy.h): tile `own_tile`'s stored mesh under its
 * isometry (or, for a tile in place, its own world positions), carried by the path map
 * x -> A x + b, compared corner by corner with input tile `input_tile`. For each encoding
 * encs[e] (NULL = exact) the stored positions and the tile's transform are encoded as that file
 * writes them and A[e], b[e] is the path map as the file's arcs compose it (the caller encodes
 * each arc); dev[e] gets the largest corner distance. The correspondence is derived once, with
 * the exact map A[0] (encs[0] should be NULL). Returns the triangles reproduced, or 0 (every
 * dev[e] INFINITY) when the copy does not reproduce the input tile one to one with the same
 * orientation (glTF winding rule). n_enc <= 8. */
size_t tsr_instancing_placed_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                        uint32_t own_tile, uint32_t input_tile, const double (*A)[9], const double (*b)[3],
                                        const tsr_encoding *const *encs, size_t n_enc, double *dev);

/* Takes the tiles with take_out[k] != 0 (n_tiles entries) out of instancing: each gets a stored
 * mesh of its own (its geometry centred on centroids[3k..3k+2], the identity map, in place), so
 * the writers store it exactly as the flat files do; meshes left without instances are dropped
 * (the others keep their order and are renumbered), a kept mesh whose stored tile was taken out
 * is named after its first remaining instance, and n_mirrored, stored_triangles and (mesh mode)
 * max_deviation are updated. Classes, groups and class maps are kept. *n_taken (may be NULL)
 * gets the count. The fallback of `analyze` when a written file misses a tile's tolerance
 * (host/instancing/uninstance.c). Errors: TSR_ERR_MEMORY; on failure `in` is unchanged. */
tsr_status tsr_instancing_uninstance(const tsr_soup *soup, const tsr_tiles *tiles, const double *centroids,
                                     const uint8_t *take_out, tsr_instancing *in, size_t *n_taken, tsr_error *err);

/* Makes every tile placed by an improper map (det M < 0) a proper instance of a mirrored twin of
 * its stored mesh (`analyze --mirrors copy`, host/instancing/mirror_copies.c): the twin of mesh i
 * is the geometry of i's first improper tile in place (centred on centroids[3k..3k+2], identity
 * map), and i's other improper tiles are placed from it by M_j M_k^T. Corners keep their order,
 * so the output stays lossless. A mesh left without instances is dropped (the others keep their
 * order and are renumbered); n_mirrored becomes 0, stored_triangles and (mesh mode)
 * max_deviation are updated; classes, groups and class maps are kept. *n_twins (may be NULL)
 * gets the number of twins stored. Call it before tsr_hierarchy_build, with the hierarchy option
 * proper_only set, so that no arc is improper either. Errors: TSR_ERR_MEMORY; on failure `in`
 * is unchanged. */
tsr_status tsr_instancing_copy_mirrors(const tsr_soup *soup, const tsr_tiles *tiles, const double *centroids,
                                       tsr_instancing *in, size_t *n_twins, tsr_error *err);

/* Symmetry-based compression (thesis §5.1, tessera/symmetry_parts.h): in->parts[i] for every
 * stored mesh i, from the verified group of the tile it stores (tsr_instancing_tile_group), with
 * as self-map tolerance the smallest tile tolerance of its instances (tsr_tile_tolerance). A
 * corner drawn from the part is off by the self-map's deviation plus the instance's (and the
 * arcs' through a hierarchy), which may pass the tile's tolerance: the caller's check must then
 * write that mesh whole again (tsr_instancing_drop_part). With reference
 * cost ref_cost (> 0), from its
 * rotations only when proper_only is nonzero (--mirrors copy: no transform with det < 0). Replaces any
 * earlier parts. With TSR_MATCH_SURFACE a mesh may instead be re-meshed to a fundamental
 * region of its whole group (tsr_mesh_region_compute), whichever costs less, where the surface
 * the region draws is within what the instances leave of the tolerance (each tile's tolerance
 * less its instance's deviation or d_A; tsr_mesh_part_surface_distance); the surface check
 * (tessera/surface_check.h) measures what the files draw from it. *n_compressed (may be NULL) gets the
 * meshes written as a part. Errors: TSR_ERR_MEMORY, TSR_ERR_ARGUMENT; on failure in->parts is
 * NULL. */
tsr_status tsr_instancing_symmetry_parts(const tsr_tiles *tiles, tsr_instancing *in, double ref_cost, int proper_only,
                                         int threads, size_t *n_compressed, tsr_error *err);
/* Writes stored mesh i whole again (its part freed; stored_triangles updated). For a mesh whose
 * drawn copies miss their tolerance once written as a part (analyze's check does this before it
 * writes any tile flat). No-op when i is not compressed. */
void tsr_instancing_drop_part(tsr_instancing *in, size_t i);
/* Frees in->parts and sets it NULL (every mesh written whole). */
void tsr_instancing_drop_parts(tsr_instancing *in);
/* Whether stored mesh i is written as a part under more than the identity. */
int tsr_instancing_mesh_compressed(const tsr_instancing *in, size_t i);
/* The triangles the instanced files store for mesh i (its part and fixed triangles, or all). */
size_t tsr_instancing_mesh_stored_triangles(const tsr_instancing *in, size_t i);

/* The centred mesh of a tile (distinct welded vertices, every triangle including degenerate ones). */
tsr_status tsr_tile_mesh_shape(const tsr_soup *soup, const tsr_tiles *tiles, size_t tile, const double centroid[3],
                               tsr_mesh_shape *out, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
