/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mesh variants: re-meshing that keeps the surface but breaks the mesh's symmetry (the situation
 * of Martinet's thesis, Fig. 4.1 and Fig. 7b: symmetry search must not depend on the
 * tessellation), and near misses for congruence tests (a local outward bump, a uniform scale).
 *
 * Re-meshing applies random edge splits (2 -> 4 triangles around a new point on the edge) and
 * point splits (1 -> 3 around a new interior point). A hash table of directed edges -> triangle
 * finds the triangle on the other side of an edge; split edges never reappear (every new edge
 * has the new vertex as an end), so their entries are simply marked dead. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

#define DEAD UINT32_MAX
#define EMPTY_KEY UINT64_MAX

typedef struct edge_table {
  uint64_t *keys;    /* (from << 32) | to, EMPTY_KEY when unused */
  uint32_t *values;  /* triangle using the directed edge, DEAD once the edge is split */
  size_t mask;
} edge_table;

static size_t edge_hash(uint64_t key) {
  key ^= key >> 33;
  key *= 0xFF51AFD7ED558CCDull;
  key ^= key >> 33;
  key *= 0xC4CEB9FE1A85EC53ull;
  key ^= key >> 33;
  return (size_t)key;
}

static uint64_t edge_key(uint32_t from, uint32_t to) { return (uint64_t)from << 32 | to; }

static size_t edge_slot(const edge_table *t, uint64_t key) {
  size_t i = edge_hash(key) & t->mask;
  while (t->keys[i] != EMPTY_KEY && t->keys[i] != key) i = (i + 1) & t->mask;
  return i;
}

/* Sets key -> value. Returns 1 if the key was present already. */
static int edge_set(edge_table *t, uint32_t from, uint32_t to, uint32_t value) {
  uint64_t key = edge_key(from, to);
  size_t i = edge_slot(t, key);
  int present = t->keys[i] == key;
  t->keys[i] = key;
  t->values[i] = value;
  return present;
}

static uint32_t edge_get(const edge_table *t, uint32_t from, uint32_t to) {
  uint64_t key = edge_key(from, to);
  size_t i = edge_slot(t, key);
  return t->keys[i] == key ? t->values[i] : DEAD;
}

int tsr_gen_remesh(tsr_gen_mesh *mesh, uint64_t seed, size_t n_splits) {
  if (!mesh || mesh->n_triangles == 0) return TSR_GEN_EARG;
  if (n_splits == 0) return TSR_GEN_OK;
  const size_t nv0 = mesh->n_vertices, nt0 = mesh->n_triangles;
  if (n_splits > (size_t)UINT32_MAX - nv0 || n_splits > ((size_t)UINT32_MAX - 1 - nt0) / 2) return TSR_GEN_ENOMEM;
  const size_t nv = nv0 + n_splits, nt = nt0 + 2 * n_splits;
  size_t max_keys = 3 * nt0 + 8 * n_splits, cap = 16;
  while (cap < 2 * max_keys) cap *= 2;

  double *pos = NULL;
  uint32_t *tri = NULL;
  edge_table table = {0};
  if (nv <= SIZE_MAX / (3 * sizeof *pos) && nt <= SIZE_MAX / (3 * sizeof *tri) && cap <= SIZE_MAX / sizeof(uint64_t)) {
    pos = malloc(nv * 3 * sizeof *pos);
    tri = malloc(nt * 3 * sizeof *tri);
    table.keys = malloc(cap * sizeof *table.keys);
    table.values = malloc(cap * sizeof *table.values);
  }
  if (!pos || !tri || !table.keys || !table.values) {
    free(pos), free(tri), free(table.keys), free(table.values);
    return TSR_GEN_ENOMEM;
  }
  table.mask = cap - 1;
  memset(table.keys, 0xFF, cap * sizeof *table.keys);
  memcpy(pos, mesh->positions, nv0 * 3 * sizeof *pos);
  memcpy(tri, mesh->triangles, nt0 * 3 * sizeof *tri);
  for (size_t t = 0; t < nt0; ++t)
    for (int e = 0; e < 3; ++e) {
      uint32_t a = tri[3 * t + e], b = tri[3 * t + (e + 1) % 3];
      if (a >= nv0 || b >= nv0 || a == b || edge_set(&table, a, b, (uint32_t)t)) {
        /* An index out of range, a degenerate corner pair, or a directed edge used twice
         * (inconsistent orientation or a non-manifold edge): no well-defined neighbour. */
        free(pos), free(tri), free(table.keys), free(table.values);
        return TSR_GEN_EARG;
      }
    }

  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, tsr_gen_mix_seed(seed, 0x5E5E));
  size_t cur_v = nv0, cur_t = nt0;
  for (size_t s = 0; s < n_splits; ++s) {
    uint32_t t = (uint32_t)tsr_gen_rng_below(&rng, cur_t);
    uint32_t *T = tri + 3 * (size_t)t;
    int edge_split = (tsr_gen_rng_next(&rng) >> 63) != 0;
    uint32_t m = (uint32_t)cur_v;
    double *pm = pos + 3 * (size_t)m;
    if (edge_split) {
      int e = (int)tsr_gen_rng_below(&rng, 3);
      uint32_t a = T[e], b = T[(e + 1) % 3], c = T[(e + 2) % 3];
      uint32_t u = edge_get(&table, b, a);
      double lambda = tsr_gen_rng_range(&rng, 0.2, 0.8);
      if (u != DEAD) {
        for (int k = 0; k < 3; ++k) pm[k] = (1.0 - lambda) * pos[3 * (size_t)a + k] + lambda * pos[3 * (size_t)b + k];
        uint32_t *U = tri + 3 * (size_t)u, d = U[0] + U[1] + U[2] - a - b; /* U's third corner */
        uint32_t t1 = (uint32_t)cur_t, t2 = (uint32_t)cur_t + 1;
        T[0] = a, T[1] = m, T[2] = c;
        tri[3 * (size_t)t1] = m, tri[3 * (size_t)t1 + 1] = b, tri[3 * (size_t)t1 + 2] = c;
        U[0] = b, U[1] = m, U[2] = d;
        tri[3 * (size_t)t2] = m, tri[3 * (size_t)t2 + 1] = a, tri[3 * (size_t)t2 + 2] = d;
        edge_set(&table, a, b, DEAD);
        edge_set(&table, b, a, DEAD);
        edge_set(&table, a, m, t), edge_set(&table, m, c, t);
        edge_set(&table, m, b, t1), edge_set(&table, b, c, t1), edge_set(&table, c, m, t1);
        edge_set(&table, b, m, u), edge_set(&table, m, d, u);
        edge_set(&table, m, a, t2), edge_set(&table, a, d, t2), edge_set(&table, d, m, t2);
        cur_v += 1, cur_t += 2;
        continue;
      }
      /* A boundary edge has one side only: split the triangle at a point instead, so that
       * every split adds exactly two triangles. */
    }
    uint32_t a = T[0], b = T[1], c = T[2];
    double w[3], sum = 0;
    for (int k = 0; k < 3; ++k) w[k] = tsr_gen_rng_uniform(&rng) + 1e-3, sum += w[k];
    for (int k = 0; k < 3; ++k) w[k] = 0.1 + 0.7 * w[k] / sum;
    for (int k = 0; k < 3; ++k)
      pm[k] = w[0] * pos[3 * (size_t)a + k] + w[1] * pos[3 * (size_t)b + k] + w[2] * pos[3 * (size_t)c + k];
    uint32_t t1 = (uint32_t)cur_t, t2 = (uint32_t)cur_t + 1;
    T[0] = a, T[1] = b, T[2] = m;
    tri[3 * (size_t)t1] = b, tri[3 * (size_t)t1 + 1] = c, tri[3 * (size_t)t1 + 2] = m;
    tri[3 * (size_t)t2] = c, tri[3 * (size_t)t2 + 1] = a, tri[3 * (size_t)t2 + 2] = m;
    edge_set(&table, b, m, t), edge_set(&table, m, a, t);
    edge_set(&table, b, c, t1), edge_set(&table, c, m, t1), edge_set(&table, m, b, t1);
    edge_set(&table, c, a, t2), edge_set(&table, a, m, t2), edge_set(&table, m, c, t2);
    cur_v += 1, cur_t += 2;
  }
  free(table.keys), free(table.values);
  free(mesh->positions), free(mesh->triangles);
  mesh->positions = pos, mesh->triangles = tri;
  mesh->n_vertices = nv, mesh->n_triangles = nt;
  return TSR_GEN_OK;
}

int tsr_gen_bump(tsr_gen_mesh *mesh, uint64_t seed, double height_fraction, double radius_fraction) {
  if (!mesh || mesh->n_triangles == 0 || !(height_fraction > 0 && height_fraction <= 0.1) ||
      !(radius_fraction > 0 && radius_fraction <= 1.0))
    return TSR_GEN_EARG;
  double *normal = calloc(mesh->n_vertices * 3, sizeof *normal);
  if (!normal) return TSR_GEN_ENOMEM;
  /* Area-weighted vertex normals: the sum of the (unnormalised) face normals around a vertex. */
  for (size_t t = 0; t < mesh->n_triangles; ++t) {
    const uint32_t *T = mesh->triangles + 3 * t;
    const double *a = mesh->positions + 3 * (size_t)T[0], *b = mesh->positions + 3 * (size_t)T[1],
                 *c = mesh->positions + 3 * (size_t)T[2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) normal[3 * (size_t)T[i] + k] += n[k];
  }
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, tsr_gen_mix_seed(seed, 0xB0B0));
  /* A corner of a random triangle: always a vertex that the surface uses. */
  size_t t = (size_t)tsr_gen_rng_below(&rng, mesh->n_triangles);
  const double *centre_ptr = mesh->positions + 3 * (size_t)mesh->triangles[3 * t + tsr_gen_rng_below(&rng, 3)];
  double centre[3] = {centre_ptr[0], centre_ptr[1], centre_ptr[2]};
  double diag = tsr_gen_mesh_diagonal(mesh);
  double radius = radius_fraction * diag, height = height_fraction * diag;
  for (size_t i = 0; i < mesh->n_vertices; ++i) {
    double *p = mesh->positions + 3 * i, *n = normal + 3 * i;
    double d = sqrt((p[0] - centre[0]) * (p[0] - centre[0]) + (p[1] - centre[1]) * (p[1] - centre[1]) +
                    (p[2] - centre[2]) * (p[2] - centre[2]));
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (d >= radius || !(len > 0)) continue;
    double f = 1.0 - (d / radius) * (d / radius);
    for (int k = 0; k < 3; ++k) p[k] += height * f * f * n[k] / len;
  }
  free(normal);
  return TSR_GEN_OK;
}

int tsr_gen_scale(tsr_gen_mesh *mesh, double factor) {
  if (!mesh || !(factor > 0 && factor <= 1e6)) return TSR_GEN_EARG;
  for (size_t i = 0; i < 3 * mesh->n_vertices; ++i) mesh->positions[i] *= factor;
  return TSR_GEN_OK;
}
