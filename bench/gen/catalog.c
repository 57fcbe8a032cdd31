/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The catalogue of named shapes: one table entry per builder, with its parameters and defaults,
 * used by `tessera-gen shape/list` and by the scene generator's base shapes. */
#include <stdio.h>
#include <string.h>

#include "tsr_gen.h"

typedef enum shape_kind {
  K_TETRAHEDRON, K_CUBE, K_OCTAHEDRON, K_DODECAHEDRON, K_ICOSAHEDRON, K_SNUB_CUBE,
  K_PRISM, K_ANTIPRISM, K_PYRAMID, K_PROPELLER_CYCLIC, K_PROPELLER_DIHEDRAL,
  K_UV_SPHERE, K_TUBE, K_CYLINDER, K_GEODESIC, K_BLOB
} shape_kind;

enum { TAKES_N = 1, TAKES_SEGMENTS = 2, TAKES_RINGS = 4, TAKES_LEVEL = 8, TAKES_SEED = 16 };

typedef struct catalog_entry {
  const char *name;
  shape_kind kind;
  unsigned takes;
  int n, segments, rings, level; /* defaults */
  const char *help;
} catalog_entry;

static const catalog_entry catalog[] = {
    {"tetrahedron", K_TETRAHEDRON, 0, 0, 0, 0, 0, "regular tetrahedron, Td (24)"},
    {"cube", K_CUBE, 0, 0, 0, 0, 0, "cube, faces split around their centres, Oh (48)"},
    {"octahedron", K_OCTAHEDRON, 0, 0, 0, 0, 0, "regular octahedron, Oh (48)"},
    {"dodecahedron", K_DODECAHEDRON, 0, 0, 0, 0, 0, "regular dodecahedron, pentagons split around their centres, Ih (120)"},
    {"icosahedron", K_ICOSAHEDRON, 0, 0, 0, 0, 0, "regular icosahedron, Ih (120)"},
    {"snub_cube", K_SNUB_CUBE, 0, 0, 0, 0, 0, "snub cube (chiral), O (24)"},
    {"prism", K_PRISM, TAKES_N, 5, 0, 0, 0, "--n N (default 5, >= 3): n-gonal prism of height 1.6, DNh (4N)"},
    {"antiprism", K_ANTIPRISM, TAKES_N, 7, 0, 0, 0, "--n N (default 7, >= 3): n-gonal antiprism of height 1, DNd (4N)"},
    {"pyramid", K_PYRAMID, TAKES_N, 6, 0, 0, 0, "--n N (default 6, >= 3): n-gonal pyramid of height 1.2, CNv (2N)"},
    {"propeller_cyclic", K_PROPELLER_CYCLIC, TAKES_N, 3, 0, 0, 0, "--n N (default 3, >= 2): twisted N-blade propeller, CN (N)"},
    {"propeller_dihedral", K_PROPELLER_DIHEDRAL, TAKES_N, 4, 0, 0, 0, "--n N (default 4, >= 2): twisted N-blade propeller, DN (2N)"},
    {"uv_sphere", K_UV_SPHERE, TAKES_SEGMENTS | TAKES_RINGS, 0, 20, 10, 0,
     "--segments S (default 20) --rings R (default 10, >= 3): UV sphere, DSh (4S); Kh beyond the facet error"},
    {"tube", K_TUBE, TAKES_SEGMENTS, 0, 40, 0, 0, "--segments S (default 40): thick open-ended tube, DSh (4S); Dinfh beyond the facet error"},
    {"cylinder", K_CYLINDER, TAKES_SEGMENTS, 0, 200, 0, 0, "--segments S (default 200): closed cylinder, DSh (4S); Dinfh beyond the facet error"},
    {"geodesic", K_GEODESIC, TAKES_LEVEL, 0, 0, 0, 2, "--level L (default 2, 0..8): geodesic sphere, Ih (120); Kh beyond the facet error"},
    {"blob", K_BLOB, TAKES_LEVEL | TAKES_SEED, 0, 0, 0, 3, "--seed S --level L (default 3, 1..7): smooth random blob, C1 (1)"},
};

enum { CATALOG_SIZE = sizeof catalog / sizeof catalog[0] };

void tsr_gen_shape_params_default(tsr_gen_shape_params *p) {
  if (!p) return;
  memset(p, 0, sizeof *p);
  p->level = -1;
  p->seed = 1;
}

size_t tsr_gen_catalog_size(void) { return CATALOG_SIZE; }

const char *tsr_gen_catalog_name(size_t i) { return i < CATALOG_SIZE ? catalog[i].name : NULL; }

const char *tsr_gen_catalog_help(size_t i) { return i < CATALOG_SIZE ? catalog[i].help : NULL; }

int tsr_gen_shape_by_name(const char *name, const tsr_gen_shape_params *params, tsr_gen_mesh *out,
                          tsr_gen_shape_info *info) {
  if (out) memset(out, 0, sizeof *out);
  if (!name || !out) return TSR_GEN_EARG;
  tsr_gen_shape_params p;
  tsr_gen_shape_params_default(&p);
  if (params) p = *params;
  const catalog_entry *e = NULL;
  for (size_t i = 0; i < CATALOG_SIZE && !e; ++i)
    if (!strcmp(catalog[i].name, name)) e = &catalog[i];
  if (!e) return TSR_GEN_EARG;
  /* A parameter the shape does not take must be left at its default, so that a typo on the
   * command line is an error rather than silently ignored. */
  if ((p.n && !(e->takes & TAKES_N)) || (p.segments && !(e->takes & TAKES_SEGMENTS)) ||
      (p.rings && !(e->takes & TAKES_RINGS)) || (p.level != -1 && !(e->takes & TAKES_LEVEL)) || (p.seed != 1 && !(e->takes & TAKES_SEED)))
    return TSR_GEN_EARG;
  int n = p.n ? p.n : e->n, segments = p.segments ? p.segments : e->segments;
  int rings = p.rings ? p.rings : e->rings, level = p.level != -1 ? p.level : e->level;

  tsr_gen_shape_info local;
  tsr_gen_shape_info *in = info ? info : &local;
  memset(in, 0, sizeof *in);
  tsr_gen_symmetry *sym = &in->symmetry;
  int rc = TSR_GEN_EARG;
  switch (e->kind) {
  case K_TETRAHEDRON: rc = tsr_gen_tetrahedron(out, sym); break;
  case K_CUBE: rc = tsr_gen_cube(out, sym); break;
  case K_OCTAHEDRON: rc = tsr_gen_octahedron(out, sym); break;
  case K_DODECAHEDRON: rc = tsr_gen_dodecahedron(out, sym); break;
  case K_ICOSAHEDRON: rc = tsr_gen_icosahedron(out, sym); break;
  case K_SNUB_CUBE: rc = tsr_gen_snub_cube(out, sym); break;
  case K_PRISM: rc = tsr_gen_prism(n, out, sym); break;
  case K_ANTIPRISM: rc = tsr_gen_antiprism(n, out, sym); break;
  case K_PYRAMID: rc = tsr_gen_pyramid(n, out, sym); break;
  case K_PROPELLER_CYCLIC: rc = tsr_gen_propeller_cyclic(n, out, sym); break;
  case K_PROPELLER_DIHEDRAL: rc = tsr_gen_propeller_dihedral(n, out, sym); break;
  case K_UV_SPHERE: rc = tsr_gen_uv_sphere(segments, rings, out, sym, &in->facet_error); break;
  case K_TUBE: rc = tsr_gen_tube(segments, out, sym, &in->facet_error); break;
  case K_CYLINDER: rc = tsr_gen_cylinder(segments, out, sym, &in->facet_error); break;
  case K_GEODESIC: rc = tsr_gen_geodesic_sphere(level, out, sym, &in->facet_error); break;
  case K_BLOB: rc = tsr_gen_blob(p.seed, level, out, sym, &in->asymmetry); break;
  }
  if (rc) {
    memset(in, 0, sizeof *in);
    return rc;
  }
  if (e->kind == K_UV_SPHERE || e->kind == K_GEODESIC) snprintf(in->round_group, sizeof in->round_group, "Kh");
  if (e->kind == K_TUBE || e->kind == K_CYLINDER) snprintf(in->round_group, sizeof in->round_group, "Dinfh");
  switch (e->kind) {
  case K_PRISM: case K_ANTIPRISM: case K_PYRAMID: case K_PROPELLER_CYCLIC: case K_PROPELLER_DIHEDRAL:
    snprintf(in->name, sizeof in->name, "%s%d", e->name, n);
    break;
  case K_UV_SPHERE: snprintf(in->name, sizeof in->name, "uv_sphere%dx%d", segments, rings); break;
  case K_TUBE: case K_CYLINDER: snprintf(in->name, sizeof in->name, "%s%d", e->name, segments); break;
  case K_GEODESIC: snprintf(in->name, sizeof in->name, "geodesic%d", level); break;
  case K_BLOB: snprintf(in->name, sizeof in->name, "blob%d-%016llx", level, (unsigned long long)p.seed); break;
  default: snprintf(in->name, sizeof in->name, "%s", e->name); break;
  }
  return TSR_GEN_OK;
}
