/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — a scene loaded as a polygon soup.
 *
 * Whatever the input format, tessera sees a list of triangles in world space: every node
 * transform is applied, every instance is flattened into its own copy, polygons are
 * triangulated, positions are kept in double precision. Nothing is merged, dropped or
 * reordered: vertices the file shares stay shared, degenerate faces stay (they are flagged
 * later by the tiles stage), and every triangle records where it came from (file, mesh,
 * face index within that mesh).
 *
 * Formats: OBJ, PLY (ascii, binary little and big endian), STL (ascii, binary) and OFF are
 * read by tessera's own parsers (fast, exact decimal-to-double conversion, multi-threaded
 * for large OBJ); glTF 2.0 (.gltf/.glb) and every other format Assimp reads go through
 * Assimp's C API with no post-processing (its node graph is flattened here). */
#ifndef TESSERA_SOUP_H
#define TESSERA_SOUP_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One mesh of the input (an OBJ object/group, a PLY/STL/OFF file, an Assimp mesh used by a
 * node — a mesh used by k nodes appears k times, once per flattened instance). */
typedef struct tsr_mesh_source {
  char *name;              /* owned; never NULL ("" when the file gives no name) */
  uint32_t file_index;     /* index into tsr_soup.files */
  size_t first_triangle;   /* this mesh's triangles are [first_triangle, first_triangle+n_triangles) */
  size_t n_triangles;
} tsr_mesh_source;

typedef struct tsr_soup {
  size_t n_vertices;
  double *positions;       /* 3*n_vertices, world space, owned */
  size_t n_triangles;
  uint32_t *triangles;     /* 3*n_triangles indices into positions, owned */
  uint32_t *face_index;    /* n_triangles: the face of its mesh this triangle came from, owned */
  size_t n_meshes;
  tsr_mesh_source *meshes; /* owned; sorted by first_triangle, covering every triangle once */
  size_t n_files;
  char **files;            /* owned paths as given to the loader */
  size_t n_polygons;       /* source faces with more than 3 corners (triangulated on load) */
  size_t n_skipped_primitives; /* points and lines in the file, ignored */
  size_t n_warnings;
  char **warnings;         /* owned, n_warnings one-line messages naming the file and line of
                              what the loader accepted although it is not strictly valid (a PLY
                              header line without a keyword, read as a comment) */
  /* What the loader knows of the precision of the positions that the numbers in `positions`
   * do not show (both 0 when there is nothing to add; tsr_soup_append keeps the larger):
   * source_quantum: the spacing of the number format the loader read the coordinates in, at
   *   their magnitude before any node transform (Assimp hands out float32: a mesh instanced by
   *   transforms is float32 data moved by doubles, no longer float32 values in world space);
   * transform_rigidity: the largest departure from rigidity of the linear part of an
   *   instance's composed node transform, max |sigma_i - 1| over its singular values (float32
   *   matrices composed over several levels, or printed with few digits, are rigid only to
   *   ~1e-7..1e-5): a copy placed by such a transform differs from a rigid copy by up to
   *   transform_rigidity x its distance from its own centroid. */
  double source_quantum;
  double transform_rigidity;
} tsr_soup;

typedef enum tsr_loader {
  TSR_LOADER_AUTO = 0,  /* tessera's own parser where one exists, Assimp otherwise */
  TSR_LOADER_NATIVE,    /* tessera's own parser only (error for other formats) */
  TSR_LOADER_ASSIMP     /* Assimp for every format (positions pass through Assimp's float) */
} tsr_loader;

typedef struct tsr_load_options {
  tsr_loader loader;    /* default TSR_LOADER_AUTO */
  int threads;          /* worker threads for parsing; 0 = all cores */
  int assimp_in_process; /* 0 (default): Assimp reads the file in a child process, so that a
                            file it crashes on (it is not hardened: a fuzzer finds such glTF in
                            minutes) is a TSR_ERR_FORMAT "Assimp crashed while reading it"
                            instead of the end of the caller; 1: in this process (the fuzzer,
                            which must see Assimp's faults and cover the code after it) */
} tsr_load_options;

/* Loads `path` and appends its triangles to `soup` (which must be zero-initialised or
 * hold an earlier load). The format is taken from the content where it has a signature
 * (PLY, OFF, binary glTF, binary STL) and from the extension otherwise; a file whose
 * content contradicts its extension is an error (a .gltf must be a JSON object with an
 * asset.version of 1.x or 2.x, a .glb start with its "glTF" header and a JSON chunk like it:
 * Assimp would otherwise try its other importers on the bytes). On failure the soup is left exactly as it
 * was and `err` names the file and, where it makes sense, the line or byte offset.
 * Errors: TSR_ERR_IO, TSR_ERR_FORMAT, TSR_ERR_TRUNCATED, TSR_ERR_RANGE (face index out of
 * range), TSR_ERR_NONFINITE (NaN/Inf coordinate), TSR_ERR_EMPTY (no triangle at all),
 * TSR_ERR_MEMORY, TSR_ERR_UNSUPPORTED. */
tsr_status tsr_soup_load(tsr_soup *soup, const char *path, const tsr_load_options *options,
                         tsr_error *err);

/* Frees everything the soup owns and zeroes it. Safe on a zeroed soup. */
void tsr_soup_free(tsr_soup *soup);

/* Axis-aligned bounds of the vertices used by triangles (min[3], max[3]); zeros if none. */
void tsr_soup_bounds(const tsr_soup *soup, double min[3], double max[3]);

/* The precision of the input coordinates, as an absolute length, estimated from a sample of
 * them: the decimal step when they were written with a fixed number of decimals (10^-k) or of
 * significant digits (the step of the coarsest numbers: tsr_soup_decimal_quantum), or the
 * float32 spacing at the largest coordinate when they are float32 values (directly, or printed
 * in decimal from float32 — then the float spacing is the real precision), whichever is larger;
 * ~1e-16 of the largest coordinate for full double precision; never less than
 * soup->source_quantum (the loader's own knowledge). Copies of one object in such a file
 * differ by up to a few quanta, whatever the object's size. */
double tsr_soup_quantum(const tsr_soup *soup);
/* The quantum when it is the step of a decimal rounding of the file (a fixed number of
 * decimals, or of significant digits: printf's %.Dg, read as the step of the coarsest numbers;
 * taken for a rounding only when most numbers use all D digits), else 0 (float32 spacing, the
 * loader's own quantum, or full precision). */
double tsr_soup_decimal_quantum(const tsr_soup *soup);

/* Index of the mesh triangle t came from (binary search in soup->meshes). */
size_t tsr_soup_mesh_of_triangle(const tsr_soup *soup, size_t t);

#ifdef __cplusplus
}
#endif
#endif
