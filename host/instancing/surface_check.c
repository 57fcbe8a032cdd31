/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The surface check of an instanced scene (thesis §4.4.3 eq. 4.8 applied to the written
 * instances, §5.1 instancing "whatever the tessellation"; see tessera/surface_check.h).
 *
 * Every stored mesh goes into one BVH per encoding (its vertices as the writer prints them,
 * centred), every input tile into one BVH (origin: its centroid). A transformed instance is then
 * the mesh BVH under J = the transform as the file encodes it, taken to the tile's frame, and its
 * two one-sided terms are one tsr_isometry_distances call (J v against the tile, J^-1 u against
 * the mesh). J is orthogonal to double precision (the writers encode the rotation as a
 * quaternion or axis-angle, rebuilt normalised), so J^-1 = J^T adds only rounding. A tile in
 * place is written in world coordinates: its encoded copy gets a BVH of its own and both terms
 * are tsr_max_distance under the identity. It is the d_A the verification bounded, now on the
 * numbers a reader gets.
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

/* The BVHs of stored mesh i as each encoding stores its positions (centred; NULL encoding:
 * exact), built once and shared by every tile that is a transformed instance of it. A mesh the
 * file writes as a symmetry part is the surface the part draws under its elements
 * (tsr_mesh_part_drawn_shape), each number as that file writes it. */
static tsr_status mesh_bvhs(const tsr_instancing *in, size_t i, const tsr_encoding *const *encs, size_t n_enc, tsr_bvh *out,
                            tsr_error *err) {
  const tsr_mesh_shape *S = &in->shapes[i];
  double *q = tsr_alloc_array(3 * S->n_vertices + 3, sizeof(double));
  if (!q) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the surface check of mesh %zu", i);
  tsr_status st = TSR_OK;
  for (size_t c = 0; c < n_enc && !st; ++c) {
    const tsr_encoding *enc = encs[c];
    if (tsr_instancing_mesh_compressed(in, i) && !(enc && enc->whole && enc->whole[i])) {
      tsr_mesh_shape drawn;
      st = tsr_mesh_part_drawn_shape(&in->parts[i], enc ? enc->position : NULL,
                                     enc ? (enc->part_transform ? enc->part_transform : enc->transform) : NULL,
                                     enc ? enc->user : NULL, &drawn, err);
      if (!st)
        st = tsr_bvh_build(drawn.positions, drawn.n_vertices, drawn.triangles, drawn.n_triangles, NULL, 0, NULL, NULL, &out[c], err);
      tsr_mesh_shape_free(&drawn);
      continue;
    }
    memcpy(q, S->positions, 3 * S->n_vertices * sizeof(double));
    if (encs[c] && encs[c]->position)
      for (size_t v = 0; v < S->n_vertices; ++v) encs[c]->position(q + 3 * v, encs[c]->user);
    st = tsr_bvh_build(q, S->n_vertices, S->triangles, S->n_triangles, NULL, 0, NULL, NULL, &out[c], err);
  }
  free(q);
  return st;
}

/* d(k) of tile k for each encoding into d[0..n_enc). A transformed instance is measured as
 * max(max_v dist(J v, tile), max_u dist(J^-1 u, mesh)) with J = the encoded transform taken to
 * the tile's frame (tsr_isometry_distances; the writers' encoded rotations are built from a
 * normalised quaternion, orthogonal to double precision, so J^-1 = J^T is exact to rounding);
 * a tile in place is written in world coordinates like the flat file, and its encoded copy is
 * measured directly under the identity. */
static tsr_status tile_distance(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in, size_t k,
                                const tsr_encoding *const *encs, size_t n_enc, const tsr_bvh *mesh_bvh, tsr_device *dev, double *d,
                                tsr_error *err) {
  const tsr_tile_instance *ti = &in->tiles[k];
  const tsr_mesh_shape *S = &in->shapes[ti->mesh];
  size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
  tsr_bvh tile_bvh, inst_bvh;
  tsr_status st = tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, tiles->tile_triangles + b,
                                e - b, ti->t, NULL, &tile_bvh, err);
  if (st) return st;
  if (!tsr_instancing_in_place(in, k)) {
    for (size_t c = 0; c < n_enc && !st; ++c) {
      const tsr_encoding *enc = encs[c];
      double M[9], t[3];
      memcpy(M, ti->M, sizeof M), memcpy(t, ti->t, sizeof t);
      if (enc && enc->transform) enc->transform(M, t, enc->user);
      double J[12] = {M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8], t[0] - ti->t[0], t[1] - ti->t[1], t[2] - ti->t[2]};
      const tsr_bvh *X = &mesh_bvh[c];
      st = tsr_isometry_distances(dev, X, X->points, X->n_points, &tile_bvh, tile_bvh.points, tile_bvh.n_points, J, 1, &d[c], err);
    }
  } else {
    double *q = tsr_alloc_array(3 * S->n_vertices + 3, sizeof(double));
    if (!q) st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
    for (size_t c = 0; c < n_enc && !st; ++c) {
      const tsr_encoding *enc = encs[c];
      for (size_t v = 0; v < S->n_vertices; ++v) {
        double *w = q + 3 * v;
        for (int r = 0; r < 3; ++r) w[r] = S->positions[3 * v + r] + ti->t[r];
        if (enc && enc->position) enc->position(w, enc->user);
        for (int r = 0; r < 3; ++r) w[r] -= ti->t[r];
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
  }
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
  return tsr_instancing_surface_tile_distances(soup, tiles, in, encs, n_enc, device, out, NULL, err);
}

tsr_status tsr_instancing_surface_tile_distances(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                                 const tsr_encoding *const *encs, size_t n_enc, tsr_device *device,
                                                 tsr_surface_distance *out, double *per_tile, tsr_error *err) {
  if (!soup || !tiles || !in || !out || (n_enc && !encs) || n_enc > MAX_ENCODINGS)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "surface check: bad arguments");
  size_t nt = in->n_tiles;
  for (size_t c = 0; c < n_enc; ++c) memset(&out[c], 0, sizeof out[c]);
  double *d = tsr_alloc_array(nt * (n_enc ? n_enc : 1) + 1, sizeof(double));
  if (!d) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the surface check");
  int use_device = tsr_device_is_opencl(device);
  /* order decides which error is reported: the lowest failing mesh, else the lowest failing tile */
  tsr_status first = TSR_OK;
  size_t first_tile = SIZE_MAX;
  tsr_error first_err;
  memset(&first_err, 0, sizeof first_err);
  for (size_t i = 0; i < nt * n_enc; ++i) d[i] = NAN; /* every tile is measured below, or the call fails */
  int threads = tsr_device_threads(device);
  if (threads < 1) threads = 1;
  /* the stored meshes' BVHs, once per encoding (not for a mesh whose one user is in place) */
  size_t nm = in->n_meshes, ne = n_enc ? n_enc : 1;
  tsr_bvh *mesh_bvh = tsr_calloc_array(nm * ne + 1, sizeof(tsr_bvh));
  if (!mesh_bvh) {
    free(d);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the surface check");
  }
  #pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (size_t i = 0; i < nm; ++i) {
    if (in->meshes[i].n_instances == 1 && tsr_instancing_in_place(in, in->meshes[i].tile)) continue;
    tsr_error e;
    tsr_status s = mesh_bvhs(in, i, encs, n_enc, mesh_bvh + i * ne, &e);
    if (s) {
      #pragma omp critical(tsr_surface_check_error)
      if (i < first_tile) first = s, first_tile = i, first_err = e;
    }
  }
  int mesh_failed = first != TSR_OK; /* a mesh failure is reported before any tile's */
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
      if (mesh_failed) continue;
      tsr_status s = mine ? mine : tile_distance(soup, tiles, in, k, encs, n_enc, mesh_bvh + in->tiles[k].mesh * ne, cpu, d + k * n_enc, &e);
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
      tsr_status s = tile_distance(soup, tiles, in, k, encs, n_enc, mesh_bvh + in->tiles[k].mesh * ne, device, d + k * n_enc, &first_err);
      if (s) first = s;
    }
  }
  for (size_t i = 0; i < nm * ne; ++i) tsr_bvh_free(&mesh_bvh[i]);
  free(mesh_bvh);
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
      if (per_tile) per_tile[k * n_enc + c] = x;
      if (!tsr_instancing_in_place(in, k)) o->instances++;
    }
  }
  free(d);
  return TSR_OK;
}
