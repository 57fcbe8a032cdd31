/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Multi-part assemblies for the constructive symmetry algorithm of Martinet's thesis (Section
 * 4.5, step-by-step example 4.5.4): the pliers of Fig. 4.12 (a C2 head and two mirror-symmetric
 * handles swapped by the head's half-turn), the three spheres of Fig. 4.11 (D3h), and an
 * icosahedral arrangement of identical parts like Fig. 4.13 (12 cones, Ih).
 *
 * The parts are placed as images of one part under elements of the whole's group, so the whole
 * is symmetric as a mesh (vertex and triangle sets), not only as a surface. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tsr_gen.h"

#define PHI 1.6180339887498948482

static const double C2_X[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
static const double MIRROR_Y[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};

void tsr_gen_assembly_free(tsr_gen_assembly *a) {
  if (!a) return;
  for (size_t i = 0; a->parts && i < a->n_parts; ++i) tsr_gen_mesh_free(&a->parts[i]);
  free(a->parts);
  free(a->part_symmetry);
  memset(a, 0, sizeof *a);
}

static int assembly_alloc(tsr_gen_assembly *a, const char *name, size_t n) {
  memset(a, 0, sizeof *a);
  snprintf(a->name, sizeof a->name, "%s", name);
  a->parts = calloc(n, sizeof *a->parts);
  a->part_symmetry = calloc(n, sizeof *a->part_symmetry);
  if (!a->parts || !a->part_symmetry) {
    tsr_gen_assembly_free(a);
    return TSR_GEN_ENOMEM;
  }
  a->n_parts = n;
  return TSR_GEN_OK;
}

/* G' = R G R^T: the element G expressed after the rotation R has been applied. */
static void conjugate(const double R[9], const double G[9], double out[9]) {
  double RT[9], tmp[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) RT[3 * i + j] = R[3 * j + i];
  tsr_gen_mat_mul(R, G, tmp);
  tsr_gen_mat_mul(tmp, RT, out);
}

/* Translates all parts so that the area-weighted centroid of their union is the origin. */
static void center_assembly(tsr_gen_assembly *a) {
  for (int pass = 0; pass < 2; ++pass) {
    double sum[3] = {0, 0, 0}, area = 0;
    for (size_t i = 0; i < a->n_parts; ++i) {
      double c[3], w = tsr_gen_mesh_area(&a->parts[i]);
      tsr_gen_mesh_centroid(&a->parts[i], c);
      for (int k = 0; k < 3; ++k) sum[k] += w * c[k];
      area += w;
    }
    double shift[3] = {-sum[0] / area, -sum[1] / area, -sum[2] / area}, I[9];
    tsr_gen_mat_identity(I);
    for (size_t i = 0; i < a->n_parts; ++i) tsr_gen_mesh_transform(&a->parts[i], I, shift);
  }
}

/* An extruded convex pentagon with five different edge lengths (so the pentagon has no 2D
 * symmetry and the solid has only the mirror z = 0), centred. */
static int handle(tsr_gen_mesh *out) {
  static const double outline[5][2] = {{0.0, 0.0}, {3.6, 0.10}, {3.7, 0.42}, {1.2, 0.62}, {0.1, 0.45}};
  const double half = 0.15;
  tsr_gen_builder b = {0};
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 5; ++k) tsr_gen_builder_vertex(&b, outline[k][0], outline[k][1], side ? half : -half);
  uint32_t top[5], bottom[5];
  for (uint32_t k = 0; k < 5; ++k) {
    top[k] = 5 + k;
    bottom[k] = 4 - k;
    uint32_t k1 = (k + 1) % 5;
    tsr_gen_builder_quad(&b, k, k1, 5 + k1, 5 + k);
  }
  tsr_gen_builder_fan(&b, 5, top);
  tsr_gen_builder_fan(&b, 5, bottom);
  return tsr_gen_builder_finish_shape(&b, out);
}

int tsr_gen_assembly_pliers(tsr_gen_assembly *out) {
  if (!out) return TSR_GEN_EARG;
  int rc = assembly_alloc(out, "pliers", 3);
  if (rc) return rc;
  /* Head: the cyclic 2-blade propeller with its axis turned from z to x. */
  static const double Z_TO_X[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  if ((rc = tsr_gen_propeller_cyclic(2, &out->parts[0], NULL))) goto fail;
  tsr_gen_mesh_transform(&out->parts[0], Z_TO_X, NULL);
  tsr_gen_symmetry_init(&out->part_symmetry[0], "C2", 2);
  tsr_gen_symmetry_add(&out->part_symmetry[0], C2_X);
  /* Handles: the first lifted off the plane z = 0, the second its image under the half-turn. */
  const double place[3] = {3.0, 0.55, 0.4};
  if ((rc = handle(&out->parts[1]))) goto fail;
  double I[9];
  tsr_gen_mat_identity(I);
  tsr_gen_mesh_transform(&out->parts[1], I, place);
  if ((rc = tsr_gen_mesh_copy(&out->parts[1], &out->parts[2]))) goto fail;
  tsr_gen_mesh_transform(&out->parts[2], C2_X, NULL);
  for (int i = 1; i <= 2; ++i) {
    /* The half-turn about x maps the normal z of the first handle's mirror to -z: the same
     * plane orientation, so both handles' mirrors are planes z = const. */
    tsr_gen_symmetry_init(&out->part_symmetry[i], "Cs", 2);
    tsr_gen_symmetry_add(&out->part_symmetry[i], MIRROR_Z);
  }
  center_assembly(out);
  tsr_gen_symmetry_init(&out->symmetry, "C2", 2);
  tsr_gen_symmetry_add(&out->symmetry, C2_X);
  return TSR_GEN_OK;
fail:
  tsr_gen_assembly_free(out);
  return rc;
}

int tsr_gen_assembly_three_spheres(int level, tsr_gen_assembly *out) {
  if (!out) return TSR_GEN_EARG;
  memset(out, 0, sizeof *out);
  if (level < 0 || level > 6) return TSR_GEN_EARG;
  int rc = assembly_alloc(out, "three_spheres", 3);
  if (rc) return rc;
  const double radius = 2.5, zaxis[3] = {0, 0, 1};
  tsr_gen_symmetry sphere;
  for (int k = 0; k < 3; ++k) {
    if ((rc = tsr_gen_geodesic_sphere(level, &out->parts[k], &sphere, NULL))) goto fail;
    double R[9], angle = 2.0 * M_PI * k / 3.0;
    double centre[3] = {radius * cos(angle), radius * sin(angle), 0.0};
    tsr_gen_mat_rotation(zaxis, angle, R);
    tsr_gen_mesh_transform(&out->parts[k], R, centre);
    tsr_gen_symmetry_init(&out->part_symmetry[k], sphere.name, sphere.order);
    for (int g = 0; g < sphere.n_generators; ++g) {
      double G[9];
      conjugate(R, sphere.generators[g], G);
      tsr_gen_symmetry_add(&out->part_symmetry[k], G);
    }
  }
  center_assembly(out);
  double c3[9];
  tsr_gen_mat_rotation(zaxis, 2.0 * M_PI / 3.0, c3);
  tsr_gen_symmetry_init(&out->symmetry, "D3h", 12);
  tsr_gen_symmetry_add(&out->symmetry, c3);
  tsr_gen_symmetry_add(&out->symmetry, MIRROR_Z);
  tsr_gen_symmetry_add(&out->symmetry, MIRROR_Y);
  return TSR_GEN_OK;
fail:
  tsr_gen_assembly_free(out);
  return rc;
}

int tsr_gen_assembly_icosahedral(tsr_gen_assembly *out) {
  if (!out) return TSR_GEN_EARG;
  enum { CONES = 12, SEGMENTS = 20 };
  int rc = assembly_alloc(out, "icosahedral", CONES);
  if (rc) return rc;
  double (*rotations)[9] = NULL;
  tsr_gen_mesh ico = {0};
  tsr_gen_symmetry ih;
  if ((rc = tsr_gen_icosahedron(&ico, &ih))) goto fail;
  /* The rotation subgroup I: Ih's generators without the inversion (the last one). */
  tsr_gen_symmetry proper = ih;
  proper.n_generators = 3;
  rotations = malloc(64 * sizeof *rotations);
  if (!rotations) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  if (tsr_gen_group_elements(&proper, rotations, 64) != 60) {
    rc = TSR_GEN_EFAIL;
    goto fail;
  }
  /* Cone 0 sits on the vertex direction v0 = (0,1,phi)/|.|. Its local frame: z_local = v0,
   * x_local = u in the plane x = 0 (an Ih mirror through v0), so the cone's mirror
   * y_local = 0 is that plane and its 20-fold rotation contains v0's 5-fold one: the cone is
   * invariant under the whole stabiliser C5v of v0, which makes the 12 images well defined. */
  double v0[3] = {0.0, 1.0, PHI}, u[3] = {0.0, PHI, -1.0};
  double len = sqrt(1.0 + PHI * PHI);
  for (int k = 0; k < 3; ++k) v0[k] /= len, u[k] /= len;
  double w[3] = {v0[1] * u[2] - v0[2] * u[1], v0[2] * u[0] - v0[0] * u[2], v0[0] * u[1] - v0[1] * u[0]};
  double F[9] = {u[0], w[0], v0[0], u[1], w[1], v0[1], u[2], w[2], v0[2]}; /* columns u, w, v0 */
  const double base_radius = 0.3, height = 0.6, distance = 1.5;
  tsr_gen_mesh cone0 = {0};
  {
    tsr_gen_builder b = {0};
    uint32_t ccw[SEGMENTS], reversed[SEGMENTS];
    for (int j = 0; j < SEGMENTS; ++j) {
      double a = 2.0 * M_PI * j / SEGMENTS;
      ccw[j] = tsr_gen_builder_vertex(&b, base_radius * cos(a), base_radius * sin(a), 0.0);
      reversed[SEGMENTS - 1 - j] = ccw[j];
    }
    uint32_t apex = tsr_gen_builder_vertex(&b, 0, 0, height);
    for (int j = 0; j < SEGMENTS; ++j) tsr_gen_builder_triangle(&b, ccw[j], ccw[(j + 1) % SEGMENTS], apex);
    tsr_gen_builder_fan(&b, SEGMENTS, reversed); /* the base, counter-clockwise seen from below */
    if ((rc = tsr_gen_builder_finish(&b, &cone0))) goto fail;
    if (!(tsr_gen_mesh_volume(&cone0) > 0)) {
      tsr_gen_mesh_free(&cone0);
      rc = TSR_GEN_EFAIL;
      goto fail;
    }
    double offset[3] = {distance * v0[0], distance * v0[1], distance * v0[2]};
    tsr_gen_mesh_transform(&cone0, F, offset);
  }
  double mirror_normal[3] = {w[0], w[1], w[2]}, mirror[9], step[9];
  tsr_gen_mat_reflection(mirror_normal, mirror);
  tsr_gen_mat_rotation(v0, 2.0 * M_PI / SEGMENTS, step);
  for (int i = 0; i < CONES; ++i) {
    /* Vertex i of the icosahedron (unit length: circumradius 1), reached from v0 by some
     * rotation of I. */
    const double *vi = ico.positions + 3 * i;
    int found = -1;
    for (int g = 0; g < 60 && found < 0; ++g) {
      double q[3];
      tsr_gen_mat_vec(rotations[g], v0, q);
      if (fabs(q[0] - vi[0]) + fabs(q[1] - vi[1]) + fabs(q[2] - vi[2]) < 1e-9) found = g;
    }
    if (found < 0) {
      tsr_gen_mesh_free(&cone0);
      rc = TSR_GEN_EFAIL;
      goto fail;
    }
    if ((rc = tsr_gen_mesh_copy(&cone0, &out->parts[i]))) {
      tsr_gen_mesh_free(&cone0);
      goto fail;
    }
    tsr_gen_mesh_transform(&out->parts[i], rotations[found], NULL);
    double G[9];
    char name[8];
    snprintf(name, sizeof name, "C%dv", SEGMENTS);
    tsr_gen_symmetry_init(&out->part_symmetry[i], name, 2 * SEGMENTS);
    conjugate(rotations[found], step, G);
    tsr_gen_symmetry_add(&out->part_symmetry[i], G);
    conjugate(rotations[found], mirror, G);
    tsr_gen_symmetry_add(&out->part_symmetry[i], G);
  }
  tsr_gen_mesh_free(&cone0);
  center_assembly(out);
  out->symmetry = ih;
  free(rotations);
  tsr_gen_mesh_free(&ico);
  return TSR_GEN_OK;
fail:
  free(rotations);
  tsr_gen_mesh_free(&ico);
  tsr_gen_assembly_free(out);
  return rc;
}

int tsr_gen_assembly_by_name(const char *name, tsr_gen_assembly *out) {
  if (!name || !out) return TSR_GEN_EARG;
  if (!strcmp(name, "pliers")) return tsr_gen_assembly_pliers(out);
  if (!strcmp(name, "three_spheres")) return tsr_gen_assembly_three_spheres(2, out);
  if (!strcmp(name, "icosahedral")) return tsr_gen_assembly_icosahedral(out);
  memset(out, 0, sizeof *out);
  return TSR_GEN_EARG;
}
