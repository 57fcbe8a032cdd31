/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Taking tiles out of the tile-level instancing (tessera/instancing.h, tsr_instancing_uninstance):
 * the fallback of `analyze`'s check. A tile whose instanced copy misses its tolerance in a written
 * file is stored as its own mesh in place, exactly as the flat files store every tile (thesis
 * §5.1: the flat reference), so the output stays lossless and only loses that tile's sharing.
 * The class structure (classes, groups, class maps) is a fact about the shapes and is kept; only
 * what is written changes: the stored meshes, their instance counts and the tiles' maps. */
#include <stdlib.h>
#include <string.h>

#include "stored_meshes.h"
#include "tessera/instancing.h"
#include "util.h"

tsr_status tsr_instancing_uninstance(const tsr_soup *soup, const tsr_tiles *tiles, const double *centroids,
                                     const uint8_t *take_out, tsr_instancing *in, size_t *n_taken, tsr_error *err) {
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  size_t nt = in->n_tiles, n_flag = 0;
  if (n_taken) *n_taken = 0;
  for (size_t k = 0; k < nt; ++k) n_flag += take_out[k] != 0;
  if (!n_flag) return TSR_OK;
  size_t n_old = in->n_meshes, n_all = n_old + n_flag;
  tsr_stored_mesh *meshes = tsr_alloc_array(n_all, sizeof *meshes);
  tsr_mesh_shape *shapes = tsr_calloc_array(n_all, sizeof *shapes);
  uint32_t *renumber = tsr_alloc_array(n_all, sizeof *renumber);
  if (!meshes || !shapes || !renumber) {
    free(meshes), free(shapes), free(renumber);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while writing tiles uninstanced");
  }
  memcpy(meshes, in->meshes, n_old * sizeof *meshes);
  memcpy(shapes, in->shapes, n_old * sizeof *shapes);
  /* the new meshes first, so that a failure leaves `in` as it was */
  size_t next = n_old;
  for (size_t k = 0; k < nt; ++k) {
    if (!take_out[k]) continue;
    tsr_status st = tsr_tile_mesh_shape(soup, tiles, k, centroids + 3 * k, &shapes[next], err);
    if (st) {
      for (size_t i = n_old; i < next; ++i) tsr_mesh_shape_free(&shapes[i]);
      free(meshes), free(shapes), free(renumber);
      return st;
    }
    meshes[next] = (tsr_stored_mesh){.tile = (uint32_t)k, .cls = in->tiles[k].cls, .n_instances = 1};
    ++next;
  }
  next = n_old;
  for (size_t k = 0; k < nt; ++k) {
    if (!take_out[k]) continue;
    tsr_tile_instance *ti = &in->tiles[k];
    meshes[ti->mesh].n_instances--;
    if (!ti->proper) in->n_mirrored--;
    ti->mesh = (uint32_t)next++;
    memcpy(ti->M, I, sizeof I);
    memcpy(ti->t, centroids + 3 * k, sizeof ti->t);
    ti->proper = 1;
    ti->deviation = 0; /* its own geometry, in place */
  }
  /* a kept mesh whose stored tile was taken out is named after its first remaining instance
   * (the geometry is the same: the instances' maps are relative to the stored shape) */
  uint8_t *renamed = tsr_calloc_array(n_old + 1, 1);
  if (!renamed) {
    for (size_t i = n_old; i < n_all; ++i) tsr_mesh_shape_free(&shapes[i]);
    free(meshes), free(shapes), free(renumber);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while writing tiles uninstanced");
  }
  for (size_t k = 0; k < nt; ++k) {
    uint32_t i = in->tiles[k].mesh;
    if (i < n_old && take_out[meshes[i].tile] && !renamed[i]) meshes[i].tile = (uint32_t)k, renamed[i] = 1;
  }
  free(renamed);
  /* meshes nobody uses any more are dropped; the others keep their order */
  tsr_instancing_adopt_meshes(soup, tiles, in, meshes, shapes, n_all, renumber);
  free(renumber);
  if (n_taken) *n_taken = n_flag;
  return TSR_OK;
}

void tsr_instancing_adopt_meshes(const tsr_soup *soup, const tsr_tiles *tiles, tsr_instancing *in, tsr_stored_mesh *meshes,
                                 tsr_mesh_shape *shapes, size_t n_all, uint32_t *renumber) {
  tsr_instancing_drop_parts(in); /* numbered by the old meshes: computed again by the caller if wanted */
  size_t kept = 0;
  for (size_t i = 0; i < n_all; ++i) {
    if (meshes[i].n_instances == 0) {
      tsr_mesh_shape_free(&shapes[i]);
      renumber[i] = UINT32_MAX;
      continue;
    }
    renumber[i] = (uint32_t)kept;
    meshes[kept] = meshes[i], shapes[kept] = shapes[i];
    ++kept;
  }
  for (size_t k = 0; k < in->n_tiles; ++k) in->tiles[k].mesh = renumber[in->tiles[k].mesh];
  free(in->meshes), free(in->shapes);
  in->meshes = meshes, in->shapes = shapes, in->n_meshes = kept;
  in->stored_triangles = 0;
  for (size_t i = 0; i < kept; ++i) in->stored_triangles += shapes[i].n_triangles;
  if (in->match == TSR_MATCH_MESH) in->max_deviation = tsr_instancing_deviation(soup, tiles, in, 0, NULL, NULL);
}
