/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Test and benchmark helper: a generator mesh as a tessera soup (header only). */
#ifndef TSR_TEST_MESH_SOUP_H
#define TSR_TEST_MESH_SOUP_H

#include <stdlib.h>
#include <string.h>

#include "tessera/soup.h"
#include "tsr_gen.h"

static inline void tsr_test_soup_from_mesh(const tsr_gen_mesh *m, tsr_soup *s) {
  memset(s, 0, sizeof *s);
  s->n_vertices = m->n_vertices;
  s->positions = malloc(3 * m->n_vertices * sizeof(double) + 8);
  memcpy(s->positions, m->positions, 3 * m->n_vertices * sizeof(double));
  s->n_triangles = m->n_triangles;
  s->triangles = malloc(3 * m->n_triangles * sizeof(uint32_t) + 4);
  memcpy(s->triangles, m->triangles, 3 * m->n_triangles * sizeof(uint32_t));
  s->face_index = calloc(m->n_triangles + 1, sizeof(uint32_t));
}

/* Applies x -> M x + t to every vertex of a soup. */
static inline void tsr_test_soup_transform(tsr_soup *s, const double M[9], const double t[3]) {
  for (size_t v = 0; v < s->n_vertices; ++v) {
    double *p = s->positions + 3 * v, q[3];
    for (int i = 0; i < 3; ++i) q[i] = M[3 * i] * p[0] + M[3 * i + 1] * p[1] + M[3 * i + 2] * p[2] + t[i];
    memcpy(p, q, sizeof q);
  }
}

#endif
