/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Constructive vs single-shape symmetry (thesis §4.5.5, Table 4.14), side by side in one run on
 * the same shapes: the generator's assemblies (pliers, three spheres, 12 cones in Ih), and the
 * icosahedral assembly with its cones refined (every cone the same fine mesh: symmetric as a
 * mesh) and re-meshed (every cone its own mesh: symmetric as a surface only).
 *   bench_constructive [--device cpu|opencl] [--repeat N] [--splits N]
 * Single shape: tsr_symmetry_detect on the whole (moments up to order 10 by default). Constructive:
 * tiles, per-tile moments (order 8), instancing (classes, the representatives' groups, maps;
 * tsr_analyze through the instancing, its tolerance rule included), then tsr_constructive_symmetry. Best of N runs of each. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/analyze.h"
#include "tessera/constructive.h"
#include "tessera/instancing.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"
#include "mesh_soup.h"
#include "tsr_gen.h"
#include "util.h"

typedef struct {
  char group[16];
  double moments, axes, params, verify, group_s, total;
} single_result;

typedef struct {
  char group[16];
  double tiles, moments, tile_groups, congruency, mappings, total;
  size_t n_tiles, candidates;
} constructive_result;

static int run_single(const tsr_soup *s, tsr_device *dev, single_result *r) {
  tsr_symmetry sym;
  tsr_error e;
  tsr_symmetry_options o = {0};
  double t0 = tsr_now();
  if (tsr_symmetry_detect(s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e)) {
    fprintf(stderr, "single shape: %s\n", e.message);
    return -1;
  }
  r->total = tsr_now() - t0;
  snprintf(r->group, sizeof r->group, "%s", sym.group);
  r->moments = sym.time_moments_s, r->axes = sym.time_axes_s, r->params = sym.time_parameters_s;
  r->verify = sym.time_verification_s, r->group_s = sym.time_group_s;
  tsr_symmetry_free(&sym);
  return 0;
}

static int run_constructive(const tsr_soup *s, tsr_device *dev, constructive_result *r) {
  tsr_error e;
  tsr_analysis a;
  tsr_symmetry sym;
  tsr_constructive_stats cs;
  /* tiles, moments up to order 8, classes, groups and maps as the CLI computes them */
  tsr_analyze_options ao = {.last = TSR_STAGE_INSTANCING, .symmetry_compression_off = 1};
  double t0 = tsr_now();
  int rc = -1;
  if (tsr_analyze(s, &ao, dev, &a, &e)) goto out;
  if (tsr_constructive_symmetry(&a.tiles, &a.instancing, NULL, 0, NULL, &sym, &cs, &e)) goto out;
  r->total = tsr_now() - t0;
  r->tiles = a.seconds[0], r->moments = a.seconds[1];
  r->tile_groups = a.instancing.time_groups_s;
  r->congruency = a.instancing.time_classes_s + a.instancing.time_isometries_s + a.instancing.time_variants_s;
  r->mappings = cs.time_s;
  r->n_tiles = cs.n_tiles, r->candidates = cs.n_candidates;
  snprintf(r->group, sizeof r->group, "%s", sym.group);
  tsr_symmetry_free(&sym);
  rc = 0;
out:
  tsr_analysis_free(&a);
  if (rc) fprintf(stderr, "constructive: %s\n", e.message);
  return rc;
}

static void row(const char *name, const tsr_gen_mesh *mesh, tsr_device *dev, int repeat) {
  tsr_soup s;
  tsr_test_soup_from_mesh(mesh, &s);
  single_result best_s = {.total = INFINITY}, r1;
  constructive_result best_c = {.total = INFINITY}, r2;
  for (int i = 0; i < repeat; ++i) { /* interleaved, so drifts of a shared machine hit both */
    if (!run_single(&s, dev, &r1) && r1.total < best_s.total) best_s = r1;
    if (!run_constructive(&s, dev, &r2) && r2.total < best_c.total) best_c = r2;
  }
  printf("| %-22s | %8zu | %5zu | %-5s | %7.3f | %7.3f | %7.3f | %7.3f | %7.3f | **%7.3f** | %-5s | %7.3f | %7.3f | %7.3f | %7.4f "
         "| **%7.3f** | %6.1f |\n",
         name, s.n_triangles, best_c.n_tiles, best_s.group, best_s.moments, best_s.axes, best_s.params, best_s.verify, best_s.group_s,
         best_s.total, best_c.group, best_c.tiles + best_c.moments, best_c.tile_groups, best_c.congruency, best_c.mappings,
         best_c.total, best_s.total / best_c.total);
  fflush(stdout);
  tsr_soup_free(&s);
}

static int assembly_mesh(const char *name, size_t splits, int same_mesh, tsr_gen_mesh *out) {
  tsr_gen_assembly a;
  if (tsr_gen_assembly_by_name(name, &a)) return -1;
  memset(out, 0, sizeof *out);
  for (size_t i = 0; i < a.n_parts; ++i) {
    /* the parts are images of one part under the group, vertex for vertex: the same splits
     * keep them images (symmetric as meshes); different seeds make each its own mesh */
    if (splits) tsr_gen_remesh(&a.parts[i], same_mesh ? 7 : 7 + i, splits);
    tsr_gen_mesh_append(out, &a.parts[i]);
  }
  tsr_gen_assembly_free(&a);
  return 0;
}

int main(int argc, char **argv) {
  tsr_device_options d = {.kind = TSR_DEVICE_AUTO};
  int repeat = 3;
  size_t splits = 5000;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--device") && i + 1 < argc) {
      ++i;
      d.kind = !strcmp(argv[i], "cpu") ? TSR_DEVICE_CPU : TSR_DEVICE_OPENCL;
    } else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = atoi(argv[++i]);
    } else if (!strcmp(argv[i], "--splits") && i + 1 < argc) {
      splits = (size_t)atol(argv[++i]);
    } else {
      fprintf(stderr, "usage: bench_constructive [--device cpu|opencl] [--repeat N] [--splits N]\n");
      return 2;
    }
  }
  tsr_device *dev;
  tsr_error e;
  if (tsr_device_open(&d, &dev, &e)) {
    fprintf(stderr, "%s\n", e.message);
    return 1;
  }
  printf("device: %s; best of %d runs; times in seconds\n\n", tsr_device_description(dev), repeat);
  printf("| shape | triangles | tiles | single: group | moments | axes | params | verify | group | total | constructive: group "
         "| tiles+moments | tile groups | congruency | mappings | total | single / constructive |\n");
  printf("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|\n");
  const char *names[] = {"pliers", "three_spheres", "icosahedral"};
  for (int i = 0; i < 3; ++i) {
    tsr_gen_mesh m;
    if (assembly_mesh(names[i], 0, 1, &m)) return 1;
    row(names[i], &m, dev, repeat);
    tsr_gen_mesh_free(&m);
  }
  tsr_gen_mesh m;
  char label[64];
  if (assembly_mesh("icosahedral", splits, 1, &m)) return 1;
  snprintf(label, sizeof label, "icosahedral, fine");
  row(label, &m, dev, repeat);
  tsr_gen_mesh_free(&m);
  if (assembly_mesh("icosahedral", splits, 0, &m)) return 1;
  snprintf(label, sizeof label, "icosahedral, re-meshed");
  row(label, &m, dev, repeat);
  tsr_gen_mesh_free(&m);
  tsr_device_close(dev);
  return 0;
}
