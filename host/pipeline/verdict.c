/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The scene files of an analysis and their verdict (tessera/verdict.h): the four files written
 * in parallel, then every tile measured in every file (the corner deviations of tessera/export.h
 * and tessera/hierarchy.h in mesh mode, the two-sided surface distance of tessera/surface_check.h
 * in surface mode; through the hierarchy when there is one, thesis ch. 9 Definition 20) and held
 * to its own tolerance with the rounding of the file's numbers (docs/tolerances.md). Tiles that
 * miss are repaired: the symmetry parts they are drawn from written whole again, then the tiles
 * written flat and the hierarchy rebuilt, and everything written and checked once more. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/export.h"
#include "tessera/verdict.h"
#include "util.h"

/* The check through the hierarchy (every path from the root expanded, thesis Definition 20):
 * --match mesh: every drawn tile against its input tile corner by corner, each arc's transform
 * as each file writes it (tsr_hierarchy_deviations); --match surface: the two-sided surface
 * distance of every input tile's drawn copy (tsr_hierarchy_placements: the own tile's stored
 * mesh under the composed map, every transform encoded as the file writes it). Both: every input
 * tile drawn exactly once. Both walk the hierarchy by tsr_hierarchy_walk, which checks every index. */
static tsr_status hierarchy_check(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h,
                           const tsr_encoding *x3d, const tsr_encoding *glb, int surface, tsr_device *dev, tsr_verdict *f,
                           double *per_tile, tsr_error *e) {
  const tsr_encoding *encs[3] = {NULL, x3d, glb};
  double devs[3];
  size_t rebuilt = 0;
  for (size_t i = 0; i < 3 * in->n_tiles; ++i) per_tile[i] = INFINITY; /* a tile not measured fails */
  if (tsr_hierarchy_tile_deviations(soup, tiles, in, h, encs, 3, devs, surface ? NULL : per_tile, &rebuilt, &f->drawn_tiles,
                                    &f->covered, e))
    return e->status;
  if (!surface) {
    f->dev_exact = devs[0], f->dev_x3d[0] = devs[1], f->dev_glb[0] = devs[2];
    f->rebuilt_x3d = f->rebuilt_glb = rebuilt;
    return 0;
  }
  if (!f->covered) return 0; /* reported by the caller */
  tsr_instancing placed = *in;
  placed.tiles = tsr_alloc_array(in->n_tiles + 1, sizeof(tsr_tile_instance));
  if (!placed.tiles) return tsr_error_set(e, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  tsr_status rc = TSR_OK;
  for (int k = 0; k < 3 && !rc; ++k) {
    tsr_encoding positions = {0};
    if (encs[k]) /* the placements carry the encoded transforms; a symmetry part's own are this file's */
      positions.position = encs[k]->position, positions.user = encs[k]->user, positions.whole = encs[k]->whole,
      positions.part_transform = encs[k]->transform;
    const tsr_encoding *pe[1] = {encs[k] ? &positions : NULL};
    if (tsr_hierarchy_placements(in, h, encs[k], placed.tiles, e) ||
        tsr_instancing_surface_tile_distances(soup, tiles, &placed, pe, 1, dev, &f->surf[k], per_tile + in->n_tiles * (size_t)k, e))
      rc = e->status;
  }
  free(placed.tiles);
  return rc;
}

/* ---- the check of the written files, tile by tile, and its fallback ------------------------
 * Every tile is held to its own tolerance (tsr_tile_tolerance: what instancing accepted it at,
 * plus the rounding of the numbers as each file stores them), in every file. Tiles that miss it
 * are written flat (tsr_instancing_uninstance), the hierarchy is built again without sharing
 * them, everything is written and checked again. */

static const char *const slot_name[TSR_VERDICT_SLOTS] = {"double precision", "flat (double precision)", "scene.x3d", "flat.x3d",
                                                    "scene.glb", "flat.glb"};

/* The four scene files into the private directory (the writers share only read-only inputs; the
 * flat X3D, the largest, first). An error is reported for the first file in the order below. */
static tsr_status write_scene_files(const char *tmpdir, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_hierarchy *h, const tsr_write_options *wo, int digits, tsr_device *dev,
                                    tsr_verdict *f, tsr_error *e) {
  char path[4][8300];
  const char *names[4] = {"scene.x3d", "flat.x3d", "scene.glb", "flat.glb"};
  for (int i = 0; i < 4; ++i) snprintf(path[i], sizeof path[i], "%s/%s", tmpdir, names[i]);
  tsr_export_options xo = {.digits = digits, .hierarchy = h, .no_colors = wo->no_colors, .gpu_instancing = wo->gpu_instancing};
  tsr_export_options xf = {.digits = digits, .flat = 1, .no_colors = wo->no_colors};
  static const int job_order[4] = {1, 0, 3, 2};
  tsr_status job_st[4] = {TSR_OK, TSR_OK, TSR_OK, TSR_OK};
  tsr_error job_err[4];
  memset(job_err, 0, sizeof job_err);
  int writers = tsr_device_threads(dev) < 4 ? tsr_device_threads(dev) : 4; /* --threads 1 writes one at a time */
  #pragma omp parallel for num_threads(writers) schedule(dynamic, 1)
  for (int k = 0; k < 4; ++k) {
    int i = job_order[k];
    const tsr_export_options *xopt = (i == 0 || i == 2) ? &xo : &xf;
    if (i < 2)
      job_st[i] = tsr_write_x3d(path[i], soup, tiles, in, xopt, &f->x3d_bytes[i], &job_err[i]);
    else
      job_st[i] = tsr_write_glb(path[i], soup, tiles, in, xopt, &f->glb_bytes[i - 2], &job_err[i]);
  }
  for (int i = 0; i < 4; ++i)
    if (job_st[i]) return *e = job_err[i], job_st[i];
  return 0;
}

/* Measures every tile in every file: dev[TSR_VERDICT_SLOTS k + 2e (+ 1 flat)] for e = exact, X3D, GLB;
 * the instanced slots hold corner deviations (mesh) or the surface distance d(k) (surface), through
 * the hierarchy when there is one. Fills the file-wide figures of f as before. */
static tsr_status measure_tiles(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h,
                         int *digits, tsr_device *dev, tsr_verdict *f, double *dev_tile, tsr_error *e) {
  int surface = in->match == TSR_MATCH_SURFACE;
  size_t n = in->n_tiles;
  tsr_encoding x3d = {0}, glb = {0}; /* every member set: the surface check reads part_transform */
  tsr_x3d_encoding(digits, &x3d);
  tsr_glb_encoding(&glb);
  /* scene.glb writes whole the parts that its repeated nodes would make larger (as the writer) */
  unsigned char *glb_whole = in->parts ? tsr_alloc_array(in->n_meshes + 1, 1) : NULL;
  if (in->parts && (!glb_whole || tsr_glb_whole_meshes(in, h, glb_whole, e))) {
    free(glb_whole);
    if (!glb_whole) tsr_error_set(e, TSR_ERR_MEMORY, "check: out of memory");
    return e->status;
  }
  glb.whole = glb_whole;
  const tsr_encoding *encs[TSR_VERDICT_ENCODINGS] = {NULL, &x3d, &glb};
  double devs[TSR_VERDICT_SLOTS];
  tsr_instancing_deviations(soup, tiles, in, encs, TSR_VERDICT_ENCODINGS, devs, &f->rebuilt_x3d, dev_tile);
  f->rebuilt_glb = f->rebuilt_x3d; /* one correspondence serves both files */
  f->dev_exact = surface ? in->max_deviation : devs[0]; /* surface: not a corner correspondence (0) */
  f->dev_x3d[0] = devs[2], f->dev_x3d[1] = devs[3], f->dev_glb[0] = devs[4], f->dev_glb[1] = devs[5];
  double *per = tsr_alloc_array(n * TSR_VERDICT_ENCODINGS + 1, sizeof(double));
  if (!per) return free(glb_whole), tsr_error_set(e, TSR_ERR_MEMORY, "check: out of memory");
  tsr_status rc = TSR_OK;
  if (h) rc = hierarchy_check(soup, tiles, in, h, &x3d, &glb, surface, dev, f, per, e);
  else if (surface) {
    if (tsr_instancing_surface_tile_distances(soup, tiles, in, encs, TSR_VERDICT_ENCODINGS, dev, f->surf, per, e)) rc = e->status;
  }
  /* the instanced slots: through the hierarchy, or the surface distances */
  if (!rc && (h || surface))
    for (size_t k = 0; k < n; ++k)
      for (int c = 0; c < TSR_VERDICT_ENCODINGS; ++c)
        dev_tile[TSR_VERDICT_SLOTS * k + 2 * c] = surface && h ? per[n * (size_t)c + k] : per[TSR_VERDICT_ENCODINGS * k + (size_t)c];
  free(per), free(glb_whole);
  return rc;
}

/* |x| of the tile's farthest bounding-box corner from the origin: a bound on its coordinates */
static double tile_magnitude(const tsr_tile_info *ti) {
  double s = 0;
  for (int d = 0; d < 3; ++d) s += tsr_sq(fmax(fabs(ti->bbox_min[d]), fabs(ti->bbox_max[d])));
  return sqrt(s);
}

/* Each tile against its own tolerance in each slot (the rounding of the slot's file: a tile in
 * world coordinates, an instance under one map, or a copy under 1 + arcs maps whose numbers stay
 * within twice the scene's coordinates plus the tile's size; tessera/instancing.h). */
static void judge_tiles(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h, int digits,
                        const double *dev_tile, uint8_t *failed, tsr_verdict *f) {
  const double unit[TSR_VERDICT_ENCODINGS] = {TSR_ROUNDING_DOUBLE, TSR_ROUNDING_X3D(digits), TSR_ROUNDING_FLOAT32};
  double scene = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) scene = fmax(scene, tile_magnitude(&tiles->info[k]));
  f->n_failed = 0, f->worst_ratio = 0, f->check_tolerance = 0, f->worst_slot = 0, f->worst_tile = 0;
  f->worst_dev = 0, f->worst_tol = 0, f->max_welded = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_info *ti = &tiles->info[k];
    double x = tile_magnitude(ti), d = tsr_tile_diagonal(ti);
    /* what welding moved this tile's corners: the flat file's error in double precision (it
     * stores the welded positions in world coordinates, so nothing else is in it but ulps) */
    double welded = dev_tile[TSR_VERDICT_SLOTS * k + 1];
    if (!isfinite(welded)) welded = 0; /* the tile could not be measured: it fails below */
    f->max_welded = fmax(f->max_welded, welded);
    failed[k] = 0;
    for (int s = 0; s < TSR_VERDICT_SLOTS; ++s) {
      int flat = s & 1;
      tsr_rounding r = {.unit = unit[s / 2], .magnitude = flat ? x : h ? 2 * scene + d : x + d,
                        .transforms = flat ? 0u : (h ? (unsigned)h->depth : 1u) + (in->parts ? 1u : 0u), .welded = welded};
      double tol = tsr_tile_tolerance(tiles, k, in->tolerance, in->floor, &r), dv = dev_tile[TSR_VERDICT_SLOTS * k + (size_t)s];
      double ratio = tol > 0 ? dv / tol : (dv > 0 ? INFINITY : 0);
      f->check_tolerance = fmax(f->check_tolerance, tol);
      if (!(dv <= tol)) failed[k] = 1, ratio = isnan(ratio) ? INFINITY : ratio;
      if (ratio > f->worst_ratio || (k == 0 && s == 0))
        f->worst_ratio = ratio, f->worst_tile = k, f->worst_slot = s, f->worst_dev = dv, f->worst_tol = tol;
    }
    f->n_failed += failed[k];
  }
}

/* The fallback: the failing tiles written flat, the hierarchy built again around them (a flat
 * tile has a mesh of its own, so no arc can draw it from another tile). */
static tsr_status fall_back_flat(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments *m, const uint8_t *failed,
                          tsr_instancing *in, const tsr_patterns *pats, const tsr_hierarchy_options *ho, tsr_hierarchy *hier,
                          int use_hierarchy, tsr_verdict *f, tsr_error *e) {
  size_t n_taken = 0;
  if (tsr_instancing_uninstance(soup, tiles, m->centroid, failed, in, &n_taken, e)) return e->status;
  f->flat_tiles += n_taken;
  for (size_t k = 0; k < in->n_tiles; ++k) f->flat_mask[k] |= failed[k];
  if (!use_hierarchy) return 0;
  tsr_hierarchy_free(hier);
  if (tsr_hierarchy_build(soup, tiles, in, pats, ho, hier, e)) return e->status;
  return 0;
}

/* Writes whole again every stored mesh written as a symmetry part from which a failed tile is
 * drawn (through a hierarchy: its own tile's mesh, tsr_hierarchy_placements); returns how many.
 * A corner drawn from a part is off by the self-map's deviation plus the instance's, which can
 * pass the tile's tolerance where the instance alone did not. */
static size_t drop_failed_parts(tsr_instancing *in, const tsr_hierarchy *h, const uint8_t *failed) {
  if (!in->parts) return 0;
  tsr_tile_instance *placed = h ? tsr_alloc_array(in->n_tiles + 1, sizeof *placed) : NULL;
  tsr_error e;
  if (placed && tsr_hierarchy_placements(in, h, NULL, placed, &e)) free(placed), placed = NULL;
  size_t dropped = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) {
    if (!failed[k]) continue;
    uint32_t mesh = placed ? placed[k].mesh : in->tiles[k].mesh;
    if (tsr_instancing_mesh_compressed(in, mesh)) tsr_instancing_drop_part(in, mesh), ++dropped;
    if (h && !placed) { /* the drawing mesh unknown: every part goes */
      for (size_t i = 0; i < in->n_meshes; ++i)
        if (tsr_instancing_mesh_compressed(in, i)) tsr_instancing_drop_part(in, i), ++dropped;
      break;
    }
  }
  free(placed);
  return dropped;
}

/* whether the written files passed: every tile within its tolerance in every file, every
 * triangle rebuilt (mesh) or every tile measured (surface), every tile drawn once */
static int check_passed(const tsr_soup *soup, const tsr_instancing *in, const tsr_hierarchy *h, const tsr_verdict *f) {
  int covered = !h || (f->covered && f->drawn_tiles == in->n_tiles);
  if (in->match == TSR_MATCH_SURFACE) return !f->n_failed && f->surf[0].tiles == in->n_tiles && covered;
  return !f->n_failed && f->rebuilt_x3d == soup->n_triangles && f->rebuilt_glb == soup->n_triangles && covered;
}


const char *tsr_verdict_slot_name(int slot) { return slot >= 0 && slot < TSR_VERDICT_SLOTS ? slot_name[slot] : NULL; }

void tsr_verdict_free(tsr_verdict *v) {
  if (!v) return;
  free(v->flat_mask);
  memset(v, 0, sizeof *v);
}

static void step(const tsr_write_options *wo, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void step(const tsr_write_options *wo, const char *fmt, ...) {
  if (!wo->on_step) return;
  char what[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  wo->on_step(what, wo->user);
}

/* One round: the files written, every tile measured and judged (failed[k] set for those above
 * their tolerance). */
static tsr_status write_and_check(const char *dir, const tsr_soup *soup, tsr_analysis *a, const tsr_write_options *wo,
                                  int *digits, tsr_device *dev, double *dev_tile, uint8_t *failed, tsr_verdict *v,
                                  tsr_error *e) {
  const tsr_hierarchy *h = a->has_hierarchy ? &a->hierarchy : NULL;
  const tsr_instancing *in = &a->instancing;
  if (h)
    step(wo, "hierarchy of %zu nodes, depth %zu, compression 1 : %.3f; writing", h->n_nodes, h->depth, h->compression);
  else
    step(wo, "%zu classes, %zu stored meshes; writing", in->n_classes, in->n_meshes);
  double t = tsr_now();
  tsr_status st = write_scene_files(dir, soup, &a->tiles, in, h, wo, *digits, dev, v, e);
  v->export_s += tsr_now() - t;
  if (st) return st;
  step(wo, in->match == TSR_MATCH_SURFACE ? "surface check" : "lossless check");
  t = tsr_now();
  st = measure_tiles(soup, &a->tiles, in, h, digits, dev, v, dev_tile, e);
  if (!st) judge_tiles(&a->tiles, in, h, *digits, dev_tile, failed, v);
  v->check_s += tsr_now() - t;
  return st;
}

tsr_status tsr_write_checked(const char *dir, const tsr_soup *soup, tsr_analysis *a, const tsr_analyze_options *ao,
                             const tsr_write_options *wo, tsr_device *device, tsr_verdict *out, tsr_error *err) {
  static const tsr_write_options defaults = {0};
  static const tsr_analyze_options no_options = {0};
  if (!wo) wo = &defaults;
  if (!ao) ao = &no_options;
  memset(out, 0, sizeof *out);
  tsr_instancing *in = &a->instancing;
  int digits = wo->digits ? wo->digits : 9, surface = in->match == TSR_MATCH_SURFACE;
  tsr_hierarchy_options ho = ao->hierarchy;
  ho.proper_only = ao->mirrors_copy; /* the fallback's rebuild takes proper maps too, as tsr_analyze's build */
  double *dev_tile = tsr_alloc_array(in->n_tiles * TSR_VERDICT_SLOTS + 1, sizeof(double));
  uint8_t *failed = tsr_calloc_array(in->n_tiles + 1, 1);
  out->flat_mask = tsr_calloc_array(in->n_tiles + 1, 1);
  tsr_error e = {0};
  tsr_status st = dev_tile && failed && out->flat_mask ? TSR_OK
                                                         : tsr_error_set(&e, TSR_ERR_MEMORY, "check: out of memory");
  /* write, check every tile; once more with the failing tiles written flat (see fall_back_flat) */
  for (int round = 0; !st; ++round) {
    st = write_and_check(dir, soup, a, wo, &digits, device, dev_tile, failed, out, &e);
    if (st || !out->n_failed) break;
    size_t dropped = drop_failed_parts(in, a->has_hierarchy ? &a->hierarchy : NULL, failed);
    if (dropped) { /* first the symmetry parts the failing tiles are drawn from, whole again */
      out->symmetry_parts_dropped += dropped;
      step(wo, "%zu tiles miss their tolerance; %zu stored meshes written whole instead of as symmetry parts",
           out->n_failed, dropped);
      --round;
      continue;
    }
    if (round == 1) break;
    if (!out->fallback_reason[0])
      snprintf(out->fallback_reason, sizeof out->fallback_reason, "%s %.3g > tile tolerance %.3g at tile %zu in %s",
               surface && !(out->worst_slot & 1) ? "surface distance" : "deviation", out->worst_dev, out->worst_tol,
               out->worst_tile, slot_name[out->worst_slot]);
    step(wo, "%zu tiles miss their tolerance (%s); writing them flat", out->n_failed, out->fallback_reason);
    st = fall_back_flat(soup, &a->tiles, &a->moments, failed, in, &a->patterns, &ho, &a->hierarchy, a->has_hierarchy, out, &e);
  }
  free(dev_tile), free(failed);
  if (!st) out->ok = check_passed(soup, in, a->has_hierarchy ? &a->hierarchy : NULL, out);
  if (st && err) *err = e;
  return st;
}
