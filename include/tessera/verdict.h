/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The scene files of an analysis and their verdict: writes scene.x3d, flat.x3d, scene.glb and
 * flat.glb of a tsr_analysis (tessera/analyze.h) and checks every tile of every file against its
 * own tolerance (docs/tolerances.md: what instancing accepted it at, plus the rounding of the
 * file's numbers), through the hierarchy when there is one. Tiles that miss are repaired, never
 * left: first the symmetry parts they are drawn from are written whole again, then they are
 * written flat (uninstanced) and the hierarchy is built again around them, and the files are
 * written and checked once more. The verdict says whether the files passed and, if a fallback
 * ran, which tiles it took and why. `tessera analyze` calls it; host/pipeline/verdict.c. */
#ifndef TESSERA_VERDICT_H
#define TESSERA_VERDICT_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/analyze.h"
#include "tessera/device.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/surface_check.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The check's slots: exact (double precision), X3D, GLB, each instanced (even slot) and flat
 * (odd slot). tsr_verdict_slot_name names them ("scene.x3d", "flat (double precision)", ...). */
enum { TSR_VERDICT_ENCODINGS = 3, TSR_VERDICT_SLOTS = 2 * TSR_VERDICT_ENCODINGS };
const char *tsr_verdict_slot_name(int slot); /* NULL out of range */

/* Zero-initialised, every field means its default. */
typedef struct tsr_write_options {
  int digits;          /* X3D significant digits, 3..17; 0: 9 */
  int no_colors;       /* nonzero: every class grey */
  int gpu_instancing;  /* nonzero: scene.glb uses EXT_mesh_gpu_instancing */
  /* called before each step (writing, checking, a fallback), with a phrase saying what; may be NULL */
  void (*on_step)(const char *what, void *user);
  void *user;
} tsr_write_options;

typedef struct tsr_verdict {
  int ok;                       /* the files passed: every tile within its tolerance in every slot,
                                   every input triangle rebuilt (mesh mode) or every tile measured
                                   (surface mode), every input tile drawn exactly once */
  size_t x3d_bytes[2], glb_bytes[2]; /* instanced, flat */
  double dev_exact, dev_x3d[2], dev_glb[2]; /* largest corner deviation (mesh mode), instanced and flat */
  size_t rebuilt_x3d, rebuilt_glb; /* input triangles the instanced files rebuild one to one */
  size_t drawn_tiles;           /* with a hierarchy: tiles drawn when every path is expanded */
  int covered;                  /* with a hierarchy: every input tile drawn exactly once */
  tsr_surface_distance surf[3]; /* surface mode: exact, X3D, GLB */
  /* tile by tile: the largest tile tolerance, the worst ratio of a deviation to its tile's
   * tolerance, where (tile, slot), and the tiles above their tolerance in the last round */
  double check_tolerance, worst_ratio, worst_dev, worst_tol, max_welded;
  size_t worst_tile, n_failed;
  int worst_slot;
  /* the fallback: tiles written flat and which (flat_mask: n_tiles flags, owned), why; stored
   * meshes written whole again instead of as symmetry parts */
  size_t flat_tiles;
  uint8_t *flat_mask;
  char fallback_reason[256];
  size_t symmetry_parts_dropped;
  double export_s, check_s;     /* wall seconds writing and checking, every round */
} tsr_verdict;

/* Writes the four scene files of `a` (the analysis of `soup`, run with `ao`; its instancing and
 * hierarchy may be changed by the fallback: tiles uninstanced, hierarchy rebuilt) into the
 * directory `dir` (existing; the files are created there, replacing files of those names),
 * checks them and fills *out (zeroed first; free with tsr_verdict_free). A check that fails even
 * after the fallback is no error: out->ok = 0 says so, and the caller decides (analyze then
 * writes nothing). Errors: a file that cannot be written (TSR_ERR_IO, naming it),
 * TSR_ERR_MEMORY, and those of the writers, the check and the fallback. */
tsr_status tsr_write_checked(const char *dir, const tsr_soup *soup, tsr_analysis *a, const tsr_analyze_options *ao,
                             const tsr_write_options *wo, tsr_device *device, tsr_verdict *out, tsr_error *err);
void tsr_verdict_free(tsr_verdict *v); /* NULL allowed */

#ifdef __cplusplus
}
#endif
#endif
