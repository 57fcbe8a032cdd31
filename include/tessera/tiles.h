/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — tiles: maximal edge-connected triangle sets (thesis ch. 2, Definition 1).
 *
 * Vertices closer than the weld tolerance are merged (an exact spatial hash, then the
 * transitive closure of the "closer than tolerance" relation by union-find, so the result
 * does not depend on vertex order or thread count). Two triangles are connected when they
 * share an edge of welded vertices. Degenerate triangles (two welded corners equal, or zero
 * area) connect nothing: each is attached to the tile of the lowest-numbered non-degenerate
 * triangle it shares an edge with; one that shares none follows the nearest attached
 * degenerate triangle it is edge-connected to through degenerate triangles (breadth-first);
 * the rest form zero-area tiles with the degenerate triangles edge-connected to them. They are counted and kept in every
 * output; those of zero area in the input are excluded from every integral (slivers that only
 * welding made degenerate keep their area, TSR_DEGENERATE_SLIVER).
 *
 * Tiles are numbered by their lowest triangle index, triangles inside a tile stay in input
 * order: the numbering is a pure function of the soup and the tolerance. */
#ifndef TESSERA_TILES_H
#define TESSERA_TILES_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/soup.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Weld tolerance. Zero-initialised: the default, 1e-6 of the bounding-box diagonal but never
 * more than 1/10 of the 1st-percentile shortest triangle edge (details of large scenes can be
 * smaller than 1e-6 of their diagonal; duplicated vertices differ by rounding at most). */
typedef struct tsr_weld_options {
  double tolerance; /* > 0: the tolerance as given; 0: the default above */
  int absolute;     /* nonzero: tolerance is a length in scene units, else relative to the diagonal */
  int exact;        /* nonzero: weld only bitwise-identical positions (tolerance ignored) */
  int threads;      /* 0 = all cores */
} tsr_weld_options;

/* Flags in tsr_tiles.degenerate. */
enum {
  TSR_DEGENERATE_REPEATED = 1, /* two corners weld to the same vertex */
  TSR_DEGENERATE_ZERO_AREA = 2, /* distinct corners but |e1 x e2| <= 1e-12 |e1| |e2| */
  TSR_DEGENERATE_SLIVER = 4    /* with REPEATED: the input corners differ and span a (tiny)
                                  area. Connects nothing, but keeps that area in the integrals,
                                  which are of the input surface: dropping a sliver would move
                                  the moments of a finely meshed tile by more than its own
                                  symmetry tolerance when the weld tolerance is scene-relative */
};

/* Whether a triangle with these flags is left out of the integrals (area, moments). */
static inline int tsr_degenerate_excluded(uint8_t flags) { return flags && !(flags & TSR_DEGENERATE_SLIVER); }

typedef struct tsr_tile_info {
  uint32_t n_triangles;  /* every triangle of the tile, degenerate ones included */
  uint32_t n_degenerate;
  double area;           /* sum of the areas of the triangles not excluded (tsr_degenerate_excluded) */
  double centroid[3];    /* area-weighted centroid; vertex mean for a zero-area tile */
  double bbox_min[3];    /* bounds of the tile's vertices */
  double bbox_max[3];
} tsr_tile_info;

/* The length of the tile's bounding-box diagonal: the size every tile tolerance is relative to
 * (max(ε x it, floor), tessera/instancing.h). Needs <math.h>'s sqrt. */
static inline double tsr_tile_diagonal(const tsr_tile_info *ti) {
  double x = ti->bbox_max[0] - ti->bbox_min[0], y = ti->bbox_max[1] - ti->bbox_min[1], z = ti->bbox_max[2] - ti->bbox_min[2];
  return sqrt(x * x + y * y + z * z);
}

typedef struct tsr_tiles {
  size_t n_triangles;        /* == soup->n_triangles */
  size_t n_tiles;
  uint32_t *tile_of_triangle;/* n_triangles */
  size_t *tile_offsets;      /* n_tiles+1: tile k owns tile_triangles[tile_offsets[k] .. [k+1]) */
  uint32_t *tile_triangles;  /* n_triangles, grouped by tile, ascending inside a tile */
  uint32_t *weld_of_vertex;  /* soup->n_vertices: welded vertex id (ids are 0..n_welded-1) */
  size_t n_welded_vertices;
  uint8_t *degenerate;       /* n_triangles, TSR_DEGENERATE_* flags (0 = regular) */
  size_t n_degenerate;
  size_t n_degenerate_repeated;
  size_t n_degenerate_zero_area;
  double weld_tolerance;     /* the absolute tolerance used (0 for exact) */
  double diagonal;           /* bounding-box diagonal of the soup */
  tsr_tile_info *info;       /* n_tiles, filled by tsr_tiles_measure (NULL before) */
  double time_weld_s, time_connect_s, time_measure_s; /* wall time per step */
} tsr_tiles;

/* Welds and splits the soup into tiles. `tiles` is overwritten (free it first if reused).
 * Errors: TSR_ERR_EMPTY (no triangle, or every triangle degenerate — the message says how
 * many), TSR_ERR_NONFINITE (bad tolerance), TSR_ERR_RANGE (more than 2^32/3 - 1 triangles:
 * edges are counted in 32 bits), TSR_ERR_MEMORY. */
tsr_status tsr_tiles_build(const tsr_soup *soup, const tsr_weld_options *options, tsr_tiles *tiles,
                           tsr_error *err);

/* Fills tiles->info: triangle counts and bounds on the host, area and centroid with the
 * tile-sums kernel on an OpenCL device or its C reference (tile_sums.c) otherwise.
 * Results agree between the two within 1e-12 relative (documented in docs/tolerances.md). */
tsr_status tsr_tiles_measure(const tsr_soup *soup, tsr_tiles *tiles, tsr_device *device,
                             tsr_error *err);

void tsr_tiles_free(tsr_tiles *tiles);

#ifdef __cplusplus
}
#endif
#endif
