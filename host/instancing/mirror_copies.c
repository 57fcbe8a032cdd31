/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mirrored copies stored as meshes of their own (tessera/instancing.h,
 * tsr_instancing_copy_mirrors; `analyze --mirrors copy`). Some engines mishandle instances placed
 * by a negative-determinant matrix (lightmapping, culling, instancing batches), so every tile
 * placed by an improper map M (det -1) is instead drawn from a mirrored twin of its stored mesh
 * by a proper one. The twin of stored mesh i is the geometry of the first tile k placed
 * improperly from i, in place (its own triangles, centred on its centroid, identity map); any
 * other such tile j of i is then M_j M_k^T (det +1) of it, because both are images of the same
 * stored mesh: tile j = M_j s + t_j and tile k = M_k s + t_k give tile j = M_j M_k^T (tile k -
 * t_k) + t_j. Corners keep their order, so the lossless check of the written files runs
 * unchanged. The class structure (classes, groups, class maps, which say that a tile is a mirror
 * image) is a fact about the shapes and is kept; only what is written changes. Thesis §5.1: the
 * instanced output; the twin is a second stored copy, counted in stored_triangles. */
#include <stdlib.h>
#include <string.h>

#include "stored_meshes.h"
#include "tessera/instancing.h"
#include "util.h"

tsr_status tsr_instancing_copy_mirrors(const tsr_soup *soup, const tsr_tiles *tiles, const double *centroids,
                                       tsr_instancing *in, size_t *n_twins, tsr_error *err) {
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  size_t n_old = in->n_meshes, nt = in->n_tiles, n_new = 0;
  if (n_twins) *n_twins = 0;
  uint32_t *first = tsr_alloc_array(n_old + 1, sizeof *first); /* per stored mesh: its first improper tile */
  if (!first) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while copying mirrored instances");
  for (size_t i = 0; i < n_old; ++i) first[i] = UINT32_MAX;
  for (size_t k = 0; k < nt; ++k) {
    const tsr_tile_instance *ti = &in->tiles[k];
    if (!ti->proper && first[ti->mesh] == UINT32_MAX) first[ti->mesh] = (uint32_t)k, ++n_new;
  }
  if (!n_new) {
    free(first);
    return TSR_OK;
  }
  tsr_stored_mesh *meshes = tsr_alloc_array(n_old + n_new, sizeof *meshes);
  tsr_mesh_shape *shapes = tsr_calloc_array(n_old + n_new, sizeof *shapes);
  uint32_t *twin = tsr_alloc_array(n_old + 1, sizeof *twin), *renumber = tsr_alloc_array(n_old + n_new, sizeof *renumber);
  double *k0_map = tsr_alloc_array(10 * n_old + 1, sizeof *k0_map); /* per mesh: M and deviation of its first improper tile */
  if (!meshes || !shapes || !twin || !renumber || !k0_map) {
    free(first), free(meshes), free(shapes), free(twin), free(renumber), free(k0_map);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while copying mirrored instances");
  }
  memcpy(meshes, in->meshes, n_old * sizeof *meshes);
  memcpy(shapes, in->shapes, n_old * sizeof *shapes);
  /* the twins first, so that a failure leaves `in` as it was */
  size_t next = n_old;
  for (size_t i = 0; i < n_old; ++i) {
    twin[i] = UINT32_MAX;
    if (first[i] == UINT32_MAX) continue;
    uint32_t k = first[i];
    tsr_status st = tsr_tile_mesh_shape(soup, tiles, k, centroids + 3 * (size_t)k, &shapes[next], err);
    if (st) {
      for (size_t j = n_old; j < next; ++j) tsr_mesh_shape_free(&shapes[j]);
      free(first), free(meshes), free(shapes), free(twin), free(renumber), free(k0_map);
      return st;
    }
    meshes[next] = (tsr_stored_mesh){.tile = k, .cls = meshes[i].cls, .n_instances = 0};
    twin[i] = (uint32_t)next++;
  }
  /* each improper tile onto its mesh's twin; the twin's own tile in place. Tile k0's map and
   * deviation are read from a copy: it is converted first (the lowest index of its mesh). */
  for (size_t i = 0; i < n_old; ++i)
    if (first[i] != UINT32_MAX) memcpy(k0_map + 10 * i, in->tiles[first[i]].M, 9 * sizeof(double)), k0_map[10 * i + 9] = in->tiles[first[i]].deviation;
  for (size_t k = 0; k < nt; ++k) {
    tsr_tile_instance *ti = &in->tiles[k];
    if (ti->proper) continue;
    uint32_t i = ti->mesh, k0 = first[i];
    double M[9];
    if (k == k0) memcpy(M, I, sizeof M);
    else {
      const double *A = ti->M, *B = k0_map + 10 * i; /* M = A B^T */
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) M[3 * r + c] = A[3 * r] * B[3 * c] + A[3 * r + 1] * B[3 * c + 1] + A[3 * r + 2] * B[3 * c + 2];
    }
    memcpy(ti->M, M, sizeof M);
    /* tile k's own geometry in place: exact; tile j off the twin by at most its deviation from
     * the stored mesh plus tile k's (the correspondence search needs the bound) */
    if (k == k0) memcpy(ti->t, centroids + 3 * k, sizeof ti->t), ti->deviation = 0;
    else ti->deviation += k0_map[10 * i + 9];
    ti->mesh = twin[i];
    ti->proper = 1;
    meshes[i].n_instances--, meshes[twin[i]].n_instances++;
  }
  /* a mesh left without instances (all were mirrored: its own stored tile is a mirror image of
   * the representative) is dropped; the others keep their order */
  tsr_instancing_adopt_meshes(soup, tiles, in, meshes, shapes, n_old + n_new, renumber);
  in->n_mirrored = 0;
  if (n_twins) *n_twins = n_new;
  free(first), free(twin), free(renumber), free(k0_map);
  return TSR_OK;
}
