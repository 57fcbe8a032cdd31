/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The surface check of an instanced scene (thesis §4.4.3 eq. 4.8 applied to the written
 * instances, §5.1 instancing "whatever the tessellation"; see tessera/surface_check.h).
 *
 * For every tile the input tile's triangles go into one BVH (origin: the tile's centroid) and,
 * for every encoding, the instance as the file stores it into another (its vertices encoded as
 * the writer prints them, then placed by the encoded transform, relative to the same centroid).
 * The two one-sided terms are tsr_max_distance of each side's vertices to the other side's
 * surface under the identity: the measure never inverts a rounded (slightly non-orthogonal)
 * transform, and it is the same d_A the verification bounded, now on the numbers a reader gets.
 *
 * Work split: tiles in parallel, each on a single-threaded C path (results are pure functions
 * of the tile), and on an OpenCL device the large tiles one after the other on the device. The
 * maximum and the tile reaching it are reduced in tile order, so nothing depends on scheduling. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/distance.h"
#include "tessera/surface_check.h"
#include "util.h"

enum { MAX_ENCODINGS = 8, DEVICE_MIN_TRIANGLES = 8192 };

static const double IDENTITY12[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};

/* d(k) of tile k for each encoding into d[0..n_enc). */
static tsr_status tile_distance(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, size_t k,
                                const tsr_encoding *const *encs, size_t n_enc, tsr_device *dev, double *d, tsr_error *err) {
  const tsr_tile_instance *ti = &in->tiles[k];
  const tsr_mesh_shape *S = &in->shapes[ti->mesh];
  size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
  tsr_bvh tile_bvh, inst_bvh;
  tsr_status st = tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, tiles->tile_triangles + b,
                                e - b, ti->t, NULL, &tile_bvh, err);
  if (st) return st;
  double *q = tsr_alloc_array(3 * S->n_vertices + 3, sizeof(double));
  if (!q) {
    tsr_bvh_free(&tile_bvh);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the surface check of tile %zu", k);
  }
  /* a tile in place is written in world coordinates, like the flat file */
  int in_place = tsr_instancing_in_place(in, k);
  for (size_t c = 0; c < n_enc && !st; ++c) {
    const tsr_encoding *enc = encs[c];
    double M[9], t[3];
    memcpy(M, ti->M, sizeof M), memcpy(t, ti->t, sizeof t);
    if (!in_place && enc && enc->transform) enc->transform(M, t, enc->user);
    for (size_t v = 0; v < S->n_vertices; ++v) {
      double p[3], *w = q + 3 * v;
      memcpy(p, S->positions + 3 * v, sizeof p);
      if (in_place) {
        for (int r = 0; r < 3; ++r) w[r] = p[r] + ti->t[r];
        if (enc && enc->position) enc->position(w, enc->user);
        for (int r = 0; r < 3; ++r) w[r] -= ti->t[r];
      } else {
        if (enc && enc->position) enc->position(p, enc->user);
        for (int r = 0; r < 3; ++r) w[r] = M[3 * r] * p[0] + M[3 * r + 1] * p[1] + M[3 * r + 2] * p[2] + (t[r] - ti->t[r]);
      }
    }
    st = tsr_bvh_build(q, S->n_vertices, S->triangles, S->n_triangles, NULL, 0, NULL, NULL, &inst_bvh, err);
    if (st) break;
    double d_inst = 0, d_tile = 0; /* instance vertices to the tile, tile vertices to the instance */
    st = tsr_max_distance(dev, &tile_bvh, inst_bvh.points, inst_bvh.n_points, IDENTITY12, 1, &d_inst, err);
    if (!st) st = tsr_max_distance(dev, &inst_bvh, tile_bvh.points, tile_bvh.n_points, IDENTITY12, 1, &d_tile, err);
    tsr_bvh_free(&inst_bvh);
    d[c] = fmax(d_inst, d_tile);
  }
  free(q);
  tsr_bvh_free(&tile_bvh);
  if (st && err) {
    char msg[sizeof err->message];
    memcpy(msg, err->message, sizeof msg);
    msg[sizeof msg - 1] = 0;
    tsr_error_set(err, st, "surface check of tile %zu: %s", k, msg);
  }
  return st;
}

tsr_status tsr_instancing_surface_distances(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                            const tsr_encoding *const *encs, size_t n_enc, tsr_device *device,
                                            tsr_surface_distance *out, tsr_error *err) {
  if (!soup || !tiles || !in || !out || (n_enc && !encs) || n_enc > MAX_ENCODINGS)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "surface check: bad arguments");
  size_t nt = in->n_tiles;
  for (size_t c = 0; c < n_enc; ++c) memset(&out[c], 0, sizeof out[c]);
  double *d = tsr_alloc_array(nt * (n_enc ? n_enc : 1) + 1, sizeof(double));
  if (!d) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the surface check");
  int use_device = tsr_device_is_opencl(device);
  /* tile order decides which error is reported: the lowest failing tile of each pass */
  tsr_status first = TSR_OK;
  size_t first_tile = SIZE_MAX;
  tsr_error first_err;
  memset(&first_err, 0, sizeof first_err);
  for (size_t i = 0; i < nt * n_enc; ++i) d[i] = NAN; /* every tile is measured below, or the call fails */
  int threads = tsr_device_threads(device);
  if (threads < 1) threads = 1;
  #pragma omp parallel num_threads(threads)
  {
    tsr_device *cpu = NULL;
    tsr_device_options dopt = {.kind = TSR_DEVICE_CPU, .threads = 1};
    tsr_error e;
    tsr_status mine = tsr_device_open(&dopt, &cpu, &e);
    #pragma omp for schedule(dynamic, 8)
    for (size_t k = 0; k < nt; ++k) {
      size_t n_tile = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k], n_inst = in->shapes[in->tiles[k].mesh].n_triangles;
      if (use_device && (n_tile >= DEVICE_MIN_TRIANGLES || n_inst >= DEVICE_MIN_TRIANGLES)) continue; /* below */
      tsr_status s = mine ? mine : tile_distance(soup, tiles, in, k, encs, n_enc, cpu, d + k * n_enc, &e);
      if (s) {
        #pragma omp critical(tsr_surface_check_error)
        if (k < first_tile) first = s, first_tile = k, first_err = e;
      }
    }
    tsr_device_close(cpu);
  }
  for (size_t k = 0; use_device && !first && k < nt; ++k) {
    size_t n_tile = tiles->tile_offsets[k + 1] - tiles->tile_offsets[k], n_inst = in->shapes[in->tiles[k].mesh].n_triangles;
    if (n_tile >= DEVICE_MIN_TRIANGLES || n_inst >= DEVICE_MIN_TRIANGLES) {
      tsr_status s = tile_distance(soup, tiles, in, k, encs, n_enc, device, d + k * n_enc, &first_err);
      if (s) first = s;
    }
  }
  if (first) {
    free(d);
    if (err) *err = first_err;
    return first;
  }
  for (size_t c = 0; c < n_enc; ++c) {
    tsr_surface_distance *o = &out[c];
    o->tiles = nt;
    for (size_t k = 0; k < nt; ++k) {
      double x = d[k * n_enc + c];
      if (isnan(x)) x = INFINITY; /* never hidden by a comparison */
      if (k == 0 || x > o->max_distance) o->max_distance = x, o->worst_tile = k;
      if (!tsr_instancing_in_place(in, k)) o->instances++;
    }
  }
  free(d);
  return TSR_OK;
}
