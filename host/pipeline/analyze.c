/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The pipeline in one call (tessera/analyze.h): the thesis's chain, each stage its own module,
 *   tiles (ch. 2) -> moments (§4.3) -> classes, groups, isometries (§4.4-4.5, ch. 5)
 *   -> local symmetries (ch. 8, Algorithm 3) -> patterns (§8.4) -> hierarchy (ch. 9),
 * and the one tolerance rule the object level applies to the input's number format. The CLI's
 * commands, the benches and the tests run the chain through here so that they cannot drift
 * apart; what is written and how it is checked stays with the caller. */
#include <stdio.h>
#include <string.h>

#include "tessera/analyze.h"
#include "util.h"

void tsr_instancing_tolerances(const tsr_soup *soup, tsr_instancing_options *io) {
  /* copies in a file written at limited precision differ by a few quanta whatever their size */
  io->floor = 4 * tsr_soup_quantum(soup);
  io->frame_floor = 4 * tsr_soup_decimal_quantum(soup); /* a decimal rounding: the frames' precision (tsr_ls_frame_epsilon) */
  /* copies placed by transforms that are rigid only to δ differ from rigid copies by up to δ
   * times their extent: ε is never taken below 4 δ (as the floor is 4 quanta) */
  double eps = io->tolerance > 0 ? io->tolerance : 1e-6;
  if (4 * soup->transform_rigidity > eps) io->tolerance = 4 * soup->transform_rigidity;
}

static void announce(const tsr_analyze_options *o, tsr_pipeline_stage stage, const char *what) {
  if (o->on_stage) o->on_stage(stage, what, o->user);
}

/* the chain's order: TSR_STAGE_HIERARCHY (0, the default) is its last stage */
static int stage_rank(tsr_pipeline_stage stage) { return stage == TSR_STAGE_HIERARCHY ? TSR_STAGE_PATTERNS + 1 : (int)stage; }

static int runs(const tsr_analyze_options *o, tsr_pipeline_stage stage) { return stage_rank(stage) <= stage_rank(o->last); }

static tsr_status analyze_chain(const tsr_soup *soup, const tsr_analyze_options *options, tsr_device *device, tsr_analysis *out,
                       tsr_error *err) {
  static const tsr_analyze_options defaults = {0};
  const tsr_analyze_options *o = options ? options : &defaults;
  memset(out, 0, sizeof *out);
  if (!soup) return tsr_error_set(err, TSR_ERR_ARGUMENT, "analyze: no soup");
  char what[256];
  tsr_status st;
  double t;

  snprintf(what, sizeof what, "%zu triangles loaded; tiles", soup->n_triangles);
  announce(o, TSR_STAGE_TILES, what);
  t = tsr_now();
  st = tsr_tiles_build(soup, &o->weld, &out->tiles, err);
  if (!st) st = tsr_tiles_measure(soup, &out->tiles, device, err);
  out->seconds[0] = tsr_now() - t;
  if (st || !runs(o, TSR_STAGE_MOMENTS)) return st;

  tsr_moments_options mo = {.max_order = o->moment_order > 0 ? o->moment_order : 8};
  snprintf(what, sizeof what, "%zu tiles; moments up to order %d", out->tiles.n_tiles, mo.max_order);
  announce(o, TSR_STAGE_MOMENTS, what);
  t = tsr_now();
  st = tsr_moments_of_tiles(soup, &out->tiles, &mo, device, &out->moments, err);
  out->seconds[1] = tsr_now() - t;
  if (st || !runs(o, TSR_STAGE_INSTANCING)) return st;

  out->instancing_used = o->instancing;
  tsr_instancing_tolerances(soup, &out->instancing_used);
  snprintf(what, sizeof what, "classes, symmetry groups and isometries (tolerance %.3g, floor %.3g from the input's precision)",
           out->instancing_used.tolerance > 0 ? out->instancing_used.tolerance : 1e-6, out->instancing_used.floor);
  announce(o, TSR_STAGE_INSTANCING, what);
  t = tsr_now();
  st = tsr_instancing_compute(soup, &out->tiles, &out->moments, &out->instancing_used, device, &out->instancing, err);
  out->seconds[2] = tsr_now() - t;
  if (st) return st;
  if (!runs(o, TSR_STAGE_LOCAL_SYMMETRIES)) {
    if (o->mirrors_copy) {
      out->mirrors_copied = out->instancing.n_mirrored;
      st = tsr_instancing_copy_mirrors(soup, &out->tiles, out->moments.centroid, &out->instancing, &out->mirror_twins, err);
    }
    return st;
  }

  snprintf(what, sizeof what, "%zu classes, %zu stored meshes; local symmetries", out->instancing.n_classes,
           out->instancing.n_meshes);
  announce(o, TSR_STAGE_LOCAL_SYMMETRIES, what);
  t = tsr_now();
  st = tsr_local_symmetries_compute(soup, &out->tiles, &out->instancing, &o->local, device, &out->local, err);
  out->seconds[3] = tsr_now() - t;
  if (st || !runs(o, TSR_STAGE_PATTERNS)) return st;

  tsr_pattern_options po = o->patterns;
  if (!po.sigma) po.sigma = o->local.sigma; /* one σ for the edge labels and the patterns */
  snprintf(what, sizeof what, "%zu local symmetries; patterns", out->local.n);
  announce(o, TSR_STAGE_PATTERNS, what);
  t = tsr_now();
  st = tsr_patterns_symmetry(&out->tiles, &out->instancing, &out->local, &po, &out->patterns, err);
  out->seconds[4] = tsr_now() - t;
  if (st || !runs(o, TSR_STAGE_HIERARCHY)) return st;

  /* --mirrors copy: after the patterns (which read the instancing as computed), before the
   * hierarchy, which then takes proper maps only */
  tsr_hierarchy_options ho = o->hierarchy;
  if (o->mirrors_copy) {
    out->mirrors_copied = out->instancing.n_mirrored;
    ho.proper_only = 1;
    st = tsr_instancing_copy_mirrors(soup, &out->tiles, out->moments.centroid, &out->instancing, &out->mirror_twins, err);
    if (st) return st;
  }
  snprintf(what, sizeof what, "%zu patterns; hierarchy of instances", out->patterns.n);
  announce(o, TSR_STAGE_HIERARCHY, what);
  t = tsr_now();
  st = tsr_hierarchy_build(soup, &out->tiles, &out->instancing, &out->patterns, &ho, &out->hierarchy, err);
  out->seconds[5] = tsr_now() - t;
  if (!st) out->has_hierarchy = 1;
  return st;
}

tsr_status tsr_analyze(const tsr_soup *soup, const tsr_analyze_options *options, tsr_device *device, tsr_analysis *out,
                       tsr_error *err) {
  tsr_status st = analyze_chain(soup, options, device, out, err);
  tsr_analyze_options o = {0};
  if (options) o = *options;
  /* symmetry-based compression (thesis §5.1) last: it changes only how the stored meshes are
   * written, which neither the patterns nor the hierarchy read */
  if (st || o.symmetry_compression_off || !out->instancing.n_tiles) return st;
  announce(&o, TSR_STAGE_HIERARCHY, "symmetry compression of the stored meshes");
  double t = tsr_now();
  double ref_cost = o.hierarchy.ref_cost > 0 ? o.hierarchy.ref_cost : TSR_HIERARCHY_DEFAULT_REF_COST;
  st = tsr_instancing_symmetry_parts(&out->tiles, &out->instancing, ref_cost, o.mirrors_copy, out->instancing_used.threads,
                                     &out->compressed_meshes, err);
  out->seconds[6] = tsr_now() - t;
  return st;
}

void tsr_analysis_free(tsr_analysis *a) {
  if (!a) return;
  tsr_hierarchy_free(&a->hierarchy);
  tsr_patterns_free(&a->patterns);
  tsr_local_symmetries_free(&a->local);
  tsr_instancing_free(&a->instancing);
  tsr_moments_free(&a->moments);
  tsr_tiles_free(&a->tiles);
  memset(a, 0, sizeof *a);
}
