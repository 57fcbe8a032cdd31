/* SPDX-License-Identifier: GPL-3.0-or-later */
/* One CAD-like part repeated with several triangulations (the case of Martinet's thesis §5.1:
 * congruent objects are instances whatever their tessellation; the example is a part
 * repeated ten times with six distinct triangulations).
 *
 * The part is a 4 x 2 x 1 block with one corner chamfered by a plane of unequal intercepts
 * (0.9, 0.5, 0.3): every symmetry of the block moves that corner, so the part has no symmetry
 * at all (C1) and is chiral — a mirrored copy is a mirror image that no rotation reproduces.
 * Its faces are planar polygons, so every re-meshing (tsr_gen_remesh: edge and point splits
 * inside the faces) keeps exactly the same surface: triangulation 0 is the hull's own
 * (each face fanned around its centre), triangulation i > 0 gets 6 + 4 i random splits with a
 * seed of its own. Copy c uses triangulation c mod T; K of the N copies, spread evenly, are
 * mirrored; every copy gets a uniformly random rotation and copies sit on a line 3 part radii
 * apart, so no two can touch. The triangles are shuffled with a random starting corner each,
 * as tsr_gen_scene_build does, and the scene is written with tsr_gen_scene_write (truth files
 * included). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

static int cad_part(tsr_gen_mesh *out) {
  const double hx = 2, hy = 1, hz = 0.5, a = 0.9, b = 0.5, c = 0.3;
  double pts[3 * 10];
  size_t n = 0;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      for (int sz = -1; sz <= 1; sz += 2) {
        if (sx > 0 && sy > 0 && sz > 0) continue; /* the chamfered corner */
        pts[3 * n] = sx * hx, pts[3 * n + 1] = sy * hy, pts[3 * n + 2] = sz * hz, ++n;
      }
  const double cut[3][3] = {{hx - a, hy, hz}, {hx, hy - b, hz}, {hx, hy, hz - c}};
  for (int k = 0; k < 3; ++k, ++n) memcpy(pts + 3 * n, cut[k], sizeof cut[k]);
  int rc = tsr_gen_convex_hull(pts, n, 1e-9, out);
  if (!rc) tsr_gen_mesh_center(out);
  return rc;
}

int tsr_gen_cad_scene_build(const tsr_gen_cad_options *options, tsr_gen_scene *out) {
  if (!options || !out) return TSR_GEN_EARG;
  tsr_gen_cad_options o = *options;
  memset(out, 0, sizeof *out);
  if (o.copies < 1 || o.copies > 100000 || o.triangulations < 1 || o.triangulations > 1000 || o.mirrored < 0 ||
      o.mirrored > o.copies)
    return TSR_GEN_EARG;
  tsr_gen_scene *s = out;
  s->seed = o.seed;
  s->soup = o.soup != 0;
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, tsr_gen_mix_seed(o.seed, 0xCAD));
  int rc = TSR_GEN_OK;
  uint64_t *packed = NULL;
  s->n_shapes = 1;
  s->shapes = calloc(1, sizeof *s->shapes);
  s->meshes = calloc((size_t)o.triangulations, sizeof *s->meshes);
  s->copies = calloc((size_t)o.copies, sizeof *s->copies);
  if (!s->shapes || !s->meshes || !s->copies) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  memcpy(s->shapes[0].info.name, "cad_part", sizeof "cad_part");
  tsr_gen_symmetry_init(&s->shapes[0].info.symmetry, "C1", 1);
  s->shapes[0].scale = 1;
  for (int i = 0; i < o.triangulations; ++i) {
    tsr_gen_scene_mesh *m = &s->meshes[i];
    if (i == 0) {
      rc = cad_part(&m->mesh);
    } else {
      rc = tsr_gen_mesh_copy(&s->meshes[0].mesh, &m->mesh);
      if (!rc) rc = tsr_gen_remesh(&m->mesh, tsr_gen_mix_seed(o.seed, 0xCAD000 + (uint64_t)i), 6 + 4 * (size_t)i);
    }
    s->n_meshes++; /* freed by tsr_gen_scene_free even when incomplete */
    if (rc) goto fail;
    m->shape = 0;
    m->variant = i ? TSR_GEN_REMESHED : TSR_GEN_ORIGINAL;
  }
  double radius = tsr_gen_mesh_radius(&s->meshes[0].mesh);
  s->spacing = 3 * radius;
  size_t total = 0, n_vertices = 0;
  for (int c = 0; c < o.copies; ++c) {
    tsr_gen_scene_copy *cp = &s->copies[c];
    cp->mesh = (uint32_t)(c % o.triangulations);
    cp->shape = 0;
    cp->variant = s->meshes[cp->mesh].variant;
    /* K of N mirrored, spread evenly: copy c when floor((c+1)K/N) > floor(cK/N) */
    cp->mirrored = (c + 1) * o.mirrored / o.copies > c * o.mirrored / o.copies;
    tsr_gen_rng_rotation(&rng, cp->rotation);
    if (cp->mirrored)
      for (int r = 0; r < 3; ++r) cp->rotation[3 * r] = -cp->rotation[3 * r];
    cp->translation[0] = s->spacing * ((double)c - 0.5 * (o.copies - 1));
    cp->translation[1] = tsr_gen_rng_range(&rng, -0.25, 0.25) * radius;
    cp->translation[2] = tsr_gen_rng_range(&rng, -0.25, 0.25) * radius;
    cp->first_vertex = n_vertices;
    n_vertices += s->meshes[cp->mesh].mesh.n_vertices;
    total += s->meshes[cp->mesh].mesh.n_triangles;
    s->n_mirrored += (size_t)cp->mirrored;
    s->n_remeshed += cp->variant == TSR_GEN_REMESHED;
  }
  s->n_copies = (size_t)o.copies;
  s->n_distinct_meshes = (size_t)(o.triangulations < o.copies ? o.triangulations : o.copies);
  s->n_triangles = total;
  s->n_vertices = s->soup ? 3 * total : n_vertices;
  packed = malloc(total * sizeof *packed);
  s->triangle_rotation = malloc(total);
  s->triangle_copy = malloc(total * sizeof *s->triangle_copy);
  s->triangle_local = malloc(total * sizeof *s->triangle_local);
  if (!packed || !s->triangle_rotation || !s->triangle_copy || !s->triangle_local) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  size_t t = 0;
  for (size_t c = 0; c < s->n_copies; ++c)
    for (size_t l = 0; l < s->meshes[s->copies[c].mesh].mesh.n_triangles; ++l) packed[t++] = (uint64_t)c << 32 | l;
  for (size_t i = total; i > 1; --i) { /* Fisher-Yates */
    size_t j = (size_t)tsr_gen_rng_below(&rng, i);
    uint64_t x = packed[i - 1];
    packed[i - 1] = packed[j], packed[j] = x;
  }
  for (size_t i = 0; i < total; ++i) {
    s->triangle_rotation[i] = (uint8_t)tsr_gen_rng_below(&rng, 3);
    s->triangle_copy[i] = (uint32_t)(packed[i] >> 32);
    s->triangle_local[i] = (uint32_t)packed[i];
  }
  free(packed);
  return TSR_GEN_OK;
fail:
  free(packed);
  tsr_gen_scene_free(s);
  return rc;
}
