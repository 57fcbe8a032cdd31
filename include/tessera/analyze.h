/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The pipeline in one call: tiles -> moments -> classes, groups and isometries (instancing) ->
 * local symmetries -> patterns -> the hierarchy of instances (thesis ch. 2-9), or a prefix of it.
 * Every command of the CLI that runs the chain or a prefix of it (analyze, hierarchy, patterns,
 * local-symmetries, symmetry, crosscheck), the benches and the tests call it; so may any program. Writing the outputs and checking them stays with the caller
 * (tessera/export.h, tessera/hierarchy_io.h). host/pipeline/analyze.c. */
#ifndef TESSERA_ANALYZE_H
#define TESSERA_ANALYZE_H

#include "tessera/device.h"
#include "tessera/hierarchy.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How far the chain runs (each stage needs the ones before it). */
typedef enum tsr_pipeline_stage {
  TSR_STAGE_HIERARCHY = 0, /* the default: the whole chain */
  TSR_STAGE_TILES = 1,     /* tiles, measured */
  TSR_STAGE_MOMENTS = 2,
  TSR_STAGE_INSTANCING = 3, /* congruence classes, symmetry groups, isometries: the object level */
  TSR_STAGE_LOCAL_SYMMETRIES = 4,
  TSR_STAGE_PATTERNS = 5
} tsr_pipeline_stage;

/* Zero-initialised, every field means its default. */
typedef struct tsr_analyze_options {
  tsr_pipeline_stage last;           /* 0: through the hierarchy */
  tsr_weld_options weld;             /* tessera/tiles.h; zero: the defaults there */
  int moment_order;                  /* 2P, even, 2..10; 0 = 8 */
  tsr_instancing_options instancing; /* tessera/instancing.h. The tolerance rule is applied to it
                                        (tsr_instancing_tolerances): floor and frame_floor come from
                                        the input's number format, ε is never below 4x the input
                                        transforms' rigidity. threads 0: the device's. */
  tsr_local_symmetry_options local;  /* tessera/scene.h; threads 0: the device's */
  tsr_pattern_options patterns;      /* tessera/patterns.h; sigma 0: local.sigma */
  tsr_hierarchy_options hierarchy;   /* tessera/hierarchy.h */
  int mirrors_copy;                  /* nonzero: mirrored instances drawn from mirrored twins by proper
                                        maps, and no improper arc (tsr_instancing_copy_mirrors) */
  int symmetry_compression_off;      /* 0 (auto, the default): once the chain has run through the
                                        instancing, every stored mesh whose own symmetries pay is
                                        written as a part under a subgroup of them
                                        (tsr_instancing_symmetry_parts, reference cost
                                        hierarchy.ref_cost or its default; mesh mode only: with
                                        TSR_MATCH_SURFACE nothing is done; with mirrors_copy from
                                        rotations only); nonzero: never */
  /* called before each stage starts (stage: the one starting; `what` a phrase saying what is done so
     far and what starts), e.g. to print progress; may be NULL */
  void (*on_stage)(tsr_pipeline_stage stage, const char *what, void *user);
  void *user;
} tsr_analyze_options;

/* Every stage's result (zeroed where the chain stopped before it), owned; tsr_analysis_free. */
typedef struct tsr_analysis {
  tsr_tiles tiles;
  tsr_moments moments;
  tsr_instancing instancing;
  tsr_local_symmetries local;
  tsr_patterns patterns;
  tsr_hierarchy hierarchy;
  int has_hierarchy;                  /* the hierarchy was built */
  tsr_instancing_options instancing_used; /* the instancing options after the tolerance rule */
  size_t mirrors_copied, mirror_twins; /* mirrors_copy: the tiles made proper, the twins stored */
  size_t compressed_meshes;            /* stored meshes written as a part (instancing.parts) */
  /* wall seconds per stage: tiles, moments, instancing, local symmetries, patterns, hierarchy,
   * symmetry compression */
  double seconds[7];
} tsr_analysis;

/* The tolerance rule of the object level (docs/tolerances.md): copies in a file written at limited
 * precision differ by a few quanta whatever their size (floor = 4 tsr_soup_quantum, frame_floor =
 * 4 tsr_soup_decimal_quantum), and copies placed by transforms that are rigid only to δ differ
 * from rigid copies by up to δ times their extent (ε >= 4 δ). Sets those fields of *io. */
void tsr_instancing_tolerances(const tsr_soup *soup, tsr_instancing_options *io);

/* Runs the chain on `soup` (loaded, tessera/soup.h) through options->last (NULL: defaults) on
 * `device` (NULL: the C reference paths). *out is zeroed first and gets every stage's result up
 * to the last one run; on failure the stages done so far stay in *out (free it either way).
 * Errors: those of each stage's function (TSR_ERR_MEMORY, TSR_ERR_OPENCL, TSR_ERR_ARGUMENT,
 * TSR_ERR_RANGE, ...), with the stage's message. */
tsr_status tsr_analyze(const tsr_soup *soup, const tsr_analyze_options *options, tsr_device *device, tsr_analysis *out,
                       tsr_error *err);
void tsr_analysis_free(tsr_analysis *a);

#ifdef __cplusplus
}
#endif
#endif
