/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Triangulation of one polygon of a polygon soup (see triangulate.c for the method).
 *
 * The loaders call this for every face with more than three corners. The result is always
 * n-2 triangles given as local corner numbers (0..n-1), in the polygon's own winding, so a
 * triangle keeps the face it came from and the vertices the file shares stay shared. */
#ifndef TSR_TRIANGULATE_H
#define TSR_TRIANGULATE_H

#include <stddef.h>
#include <stdint.h>

/* Reusable workspace (one per thread). Zero-initialise it, free it with
 * tsr_triangulator_free. */
typedef struct tsr_triangulator {
  size_t capacity;       /* corners the arrays below can hold */
  double *uv;            /* 2*capacity: corners projected on the polygon's plane */
  uint32_t *prev, *next; /* the ring of corners not clipped yet */
  uint32_t *reflex;      /* 3*capacity: corners that may block an ear (lazily pruned) */
  unsigned char *state;  /* per corner: convex, reflex-or-flat, clipped */
} tsr_triangulator;

void tsr_triangulator_free(tsr_triangulator *t);

/* Triangulates the polygon whose corner i lies at positions + 3*corners[i] (or
 * positions + 3*i when corners is NULL), n >= 3. Writes 3*(n-2) local corner numbers to
 * out. A convex polygon gives the fan from corner 0: (0,1,2), (0,2,3), ...; a simple
 * non-convex planar polygon gives triangles that tile it exactly; a degenerate or
 * self-intersecting polygon (where no ear can be found) is finished with a fan, so every
 * input terminates with n-2 triangles. Returns 0, or -1 when the workspace cannot be
 * allocated (n too large for memory). */
int tsr_triangulate(tsr_triangulator *t, const double *positions, const uint32_t *corners, size_t n,
                    uint32_t *out);

#endif
