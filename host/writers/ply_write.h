/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Binary little-endian PLY output (double vertices, int32 triangle lists, optional per-face
 * RGB), written atomically. Used by `tessera tiles --export-tiles` and the scene generator. */
#ifndef TSR_PLY_WRITE_H
#define TSR_PLY_WRITE_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

typedef struct tsr_ply_mesh {
  size_t n_vertices;
  const double *positions;     /* 3*n_vertices */
  size_t n_triangles;
  const uint32_t *triangles;   /* 3*n_triangles */
  const uint8_t *face_rgb;     /* 3*n_triangles, or NULL for no colour */
  int float_positions;         /* nonzero: store float32 instead of float64 */
  const char *comment;         /* optional header comment (one line) */
} tsr_ply_mesh;

tsr_status tsr_write_ply(const char *path, const tsr_ply_mesh *mesh, tsr_error *err);

#endif
