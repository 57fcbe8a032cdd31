/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera local-symmetries IN --json OUT.json [--full] [--neighbour-distance D] [--sigma S]
 * [--tolerance T] [--no-reduction]`: the local symmetries of the scene (thesis §8.3): the
 * neighbourhood graph's statistics, the mappings basic/reduced (Fig. 8.21) and one entry per
 * cluster of Γ± with at least σ supporting tile pairs. Layout:
 * docs/schema/local_symmetries.schema.json. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "local_symmetries_internal.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/scene.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera local-symmetries IN --json OUT.json [--full] [--neighbour-distance D] [--sigma S]\n"
          "                                [--tolerance T] [--no-reduction] [--mapping reference|all-pairs] [options]\n"
          "  Local symmetries of the scene (thesis 8.3): maps x -> R x + t that carry at least S tile pairs\n"
          "  of congruent tiles onto each other, from the neighbourhood graph, the reduced mappings and a\n"
          "  mean shift in the transformation space.\n"
          "  --full                  list the supporting tile pairs of every local symmetry\n"
          "  --neighbour-distance D  tiles closer than D x bounding-box diagonal are neighbours (default 1e-4)\n"
          "  --sigma S               frequency threshold, integer >= 2 (default 2)\n"
          "  --tolerance T           symmetry tolerance, relative, in (0, 1) (default 1e-6)\n"
          "  --no-reduction          map every pair of congruent tiles (the basic mappings of 8.3.5)\n"
          "  --mapping M             reference (default): map the reference of each class of congruent\n"
          "                          components, its second copy and its copy maps; all-pairs: every pair\n"
          "                          of congruent tiles of components CC_i ~> CC_j, j >= i (8.3.5)\n"
          "  --max-transform-points N  bound of the transformation space (default 2^25): classes whose\n"
          "                          maps would pass it are left out of the scene level (said on stderr)\n"
          "%s",
          cli_common_help);
}

static void write_pairs(tsr_json *j, const char *key, uint32_t (*p)[2], size_t n) {
  tsr_json_key(j, key);
  tsr_json_array(j);
  for (size_t k = 0; k < n; ++k) {
    tsr_json_array(j);
    tsr_json_int(j, p[k][0]);
    tsr_json_int(j, p[k][1]);
    tsr_json_array_end(j);
  }
  tsr_json_array_end(j);
}

/* The command line of local-symmetries. */
typedef struct ls_args {
  cli_options o;
  const char *json;
  int full;
  tsr_local_symmetry_options lo;
  tsr_instancing_options io;
} ls_args;

/* 1. The arguments: CLI_OK to run, CLI_USAGE after printing the error, -1 after the help. */
static int parse_args(int argc, char **argv, ls_args *l) {
  memset(l, 0, sizeof *l);
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &l->o);
    if (r == 0) r = cli_scene_option(argc, argv, &i, &l->lo, &l->io);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return -1;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      l->json = argv[++i];
    } else if (!strcmp(a, "--full")) {
      l->full = 1;
    } else if (cli_positional("local-symmetries", a, &l->o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!l->o.input || !l->json) {
    cli_error(!l->o.input ? "local-symmetries: no input file" : "local-symmetries: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  l->lo.min_pairs = l->lo.sigma > 0 ? l->lo.sigma : 2; /* the listing: clusters of at least σ supporting pairs */
  return CLI_OK;
}

/* The neighbourhood graph, its edge labels, and with --full every edge and tile. */
static void write_graph(tsr_json *j, const ls_args *l, const tsr_analysis *a) {
  const tsr_local_symmetries *ls = &a->local;
  tsr_json_key(j, "graph");
  tsr_json_object(j);
  tsr_json_kint(j, "tiles", (int64_t)ls->n_tiles);
  tsr_json_kint(j, "classes", (int64_t)ls->n_classes);
  tsr_json_knumber(j, "neighbour_distance", ls->graph.delta);
  tsr_json_kint(j, "edges", (int64_t)ls->graph.n_edges);
  tsr_json_kint(j, "candidate_pairs", (int64_t)ls->graph.n_candidate_pairs);
  tsr_json_kint(j, "labels", (int64_t)ls->labels.n_labels);
  tsr_json_kint(j, "kept_edges", (int64_t)(l->lo.no_reduction ? ls->graph.n_edges : ls->labels.n_kept));
  tsr_json_kint(j, "components", (int64_t)(l->lo.no_reduction ? 0 : ls->labels.n_components));
  if (l->full) { /* every edge [a, b, label] (label -1 with --no-reduction) */
    tsr_json_key(j, "edge_list");
    tsr_json_array(j);
    for (size_t k = 0; k < ls->graph.n_edges; ++k) {
      tsr_json_array(j);
      tsr_json_int(j, ls->graph.edges[k][0]);
      tsr_json_int(j, ls->graph.edges[k][1]);
      tsr_json_int(j, l->lo.no_reduction ? -1 : (int64_t)ls->labels.label[k]);
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
    /* per tile: [centroid x, y, z, tolerance τ] (the tile-level test of the pairs) */
    tsr_json_key(j, "tile_centroids");
    tsr_json_array(j);
    for (size_t k = 0; k < a->tiles.n_tiles; ++k) {
      tsr_json_array(j);
      for (int d = 0; d < 3; ++d) tsr_json_number(j, a->instancing.tiles[k].t[d]);
      tsr_json_number(j, tsr_ls_tile_tolerance(&a->tiles, &a->instancing, (uint32_t)k));
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
  }
  tsr_json_object_end(j);
}

/* The mappings basic / reduced (Fig. 8.21) and the points of the transformation space. */
static void write_mappings(tsr_json *j, const tsr_local_symmetries *ls) {
  tsr_json_key(j, "mappings");
  tsr_json_object(j);
  tsr_json_kint(j, "basic", (int64_t)ls->basic_mappings);
  tsr_json_kint(j, "reduced", (int64_t)ls->reduced_mappings);
  tsr_json_kint(j, "basic_tile_pairs", (int64_t)ls->basic_pairs);
  tsr_json_kint(j, "reduced_tile_pairs", (int64_t)ls->reduced_pairs);
  tsr_json_kint(j, "proper_points", (int64_t)ls->n_proper_points);
  tsr_json_kint(j, "improper_points", (int64_t)ls->n_improper_points);
  tsr_json_kint(j, "continuous_pairs", (int64_t)ls->n_continuous_pairs);
  tsr_json_kint(j, "modes_proper", (int64_t)ls->n_modes_proper);
  tsr_json_kint(j, "modes_improper", (int64_t)ls->n_modes_improper);
  tsr_json_kint(j, "filtered", (int64_t)ls->filtered_mappings);
  tsr_json_kint(j, "left_out_tiles", (int64_t)ls->excluded_tiles);
  tsr_json_key(j, "left_out_classes");
  tsr_json_array(j);
  for (size_t k = 0; k < ls->n_excluded_classes; ++k) tsr_json_int(j, (int64_t)ls->excluded_classes[k]);
  tsr_json_array_end(j);
  tsr_json_knumber(j, "construction_s", ls->time_labels_s + ls->time_points_s);
  tsr_json_object_end(j);
}

/* The reference mapping's component classes, and with --full their tiles and maps. */
static void write_reference_mapping(tsr_json *j, const tsr_local_symmetries *ls, int full) {
  const tsr_component_classes *cc = &ls->classes;
  tsr_json_key(j, "reference_mapping");
  tsr_json_object(j);
  tsr_json_kint(j, "components", (int64_t)cc->n_components);
  tsr_json_kint(j, "component_classes", (int64_t)cc->n_classes);
  tsr_json_kint(j, "map_tests", (int64_t)cc->n_map_tests);
  tsr_json_knumber(j, "time_s", ls->time_classes_s);
  if (full) { /* per tile: [component, the reference tile it is the image of] */
    tsr_json_key(j, "tiles");
    tsr_json_array(j);
    for (size_t k = 0; k < cc->n_tiles; ++k) {
      tsr_json_array(j);
      tsr_json_int(j, cc->comp[k]);
      tsr_json_int(j, cc->corr[k]);
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
    /* per component: [reference component, R (9, row-major), t (3)] of S: reference -> it */
    tsr_json_key(j, "component_maps");
    tsr_json_array(j);
    for (size_t c = 0; c < cc->n_components; ++c) {
      tsr_json_array(j);
      tsr_json_int(j, cc->ref[c]);
      for (int q = 0; q < 9; ++q) tsr_json_number(j, cc->rot[c][q]);
      for (int q = 0; q < 3; ++q) tsr_json_number(j, cc->trans[c][q]);
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
  }
  tsr_json_object_end(j);
}

/* The mean shift's parameters and one entry per local symmetry. */
static void write_symmetries(tsr_json *j, const tsr_local_symmetries *ls, int full) {
  tsr_json_key(j, "meanshift");
  tsr_json_object(j);
  tsr_json_knumber(j, "mu_t", ls->mu_t);
  tsr_json_knumber(j, "mu_q", ls->mu_q);
  tsr_json_knumber(j, "bandwidth", ls->bandwidth);
  tsr_json_object_end(j);
  tsr_json_key(j, "local_symmetries");
  tsr_json_array(j);
  for (size_t k = 0; k < ls->n; ++k) {
    const tsr_local_symmetry *s = &ls->items[k];
    tsr_json_object(j);
    tsr_json_kbool(j, "proper", s->proper);
    tsr_json_key(j, "rotation");
    tsr_json_array(j);
    for (int r = 0; r < 3; ++r) tsr_json_vec3(j, s->rotation + 3 * r);
    tsr_json_array_end(j);
    tsr_json_kvec3(j, "translation", s->translation);
    tsr_json_kint(j, "pairs", (int64_t)s->n_pairs);
    if (full) write_pairs(j, "tile_pairs", s->pairs, s->n_pairs);
    tsr_json_kint(j, "joined", (int64_t)s->n_joined);
    write_pairs(j, "continuous_pairs", s->joined, s->n_joined);
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
}

static void write_timing(tsr_json *j, const tsr_analysis *a, double load_s, double t0) {
  const tsr_local_symmetries *ls = &a->local;
  tsr_json_key(j, "timing_s");
  tsr_json_object(j);
  tsr_json_knumber(j, "load", load_s);
  tsr_json_knumber(j, "tiles", a->seconds[0]);
  tsr_json_knumber(j, "moments", a->seconds[1]);
  tsr_json_knumber(j, "instancing", a->seconds[2]);
  tsr_json_knumber(j, "graph", ls->time_graph_s);
  tsr_json_knumber(j, "labels", ls->time_labels_s);
  tsr_json_knumber(j, "component_classes", ls->time_classes_s);
  tsr_json_knumber(j, "points", ls->time_points_s);
  tsr_json_knumber(j, "meanshift", ls->time_meanshift_s);
  tsr_json_knumber(j, "merge", ls->time_merge_s);
  tsr_json_knumber(j, "join", ls->time_join_s);
  tsr_json_knumber(j, "total", tsr_now() - t0);
  tsr_json_object_end(j);
}

/* 3. The JSON (docs/schema/local_symmetries.schema.json), through a temporary file. */
static int write_json(const ls_args *l, const tsr_device *dev, const tsr_soup *soup, const tsr_analysis *a, double load_s,
                      double t0) {
  tsr_error e;
  tsr_atomic_file f;
  if (tsr_atomic_open(&f, l->json, &e)) return cli_fail(&e);
  const tsr_local_symmetries *ls = &a->local;
  tsr_json j;
  cli_json_begin(&j, f.fp, 3, "tessera.local_symmetries");
  tsr_json_kstring(&j, "input", l->o.input);
  tsr_json_kint(&j, "triangles", (int64_t)soup->n_triangles);
  tsr_json_knumber(&j, "tolerance", a->instancing.tolerance);
  tsr_json_knumber(&j, "diagonal", a->tiles.diagonal);
  tsr_json_kint(&j, "sigma", l->lo.sigma ? l->lo.sigma : 2);
  tsr_json_kbool(&j, "reduction", !l->lo.no_reduction);
  tsr_json_kstring(&j, "mapping", ls->mapping == TSR_MAPPING_REFERENCE ? "reference" : "all-pairs");
  tsr_json_kstring(&j, "device", tsr_device_description(dev));
  write_graph(&j, l, a);
  write_mappings(&j, ls);
  if (ls->mapping == TSR_MAPPING_REFERENCE) write_reference_mapping(&j, ls, l->full);
  write_symmetries(&j, ls, l->full);
  write_timing(&j, a, load_s, t0);
  tsr_json_object_end(&j);
  return tsr_atomic_commit(&f, &e) ? cli_fail(&e) : CLI_OK;
}

int cmd_local_symmetries(int argc, char **argv) {
  ls_args l;
  int rc = parse_args(argc, argv, &l);
  if (rc) return rc < 0 ? CLI_OK : rc;
  double t0 = tsr_now(), load_s = 0;
  tsr_soup soup = {0};
  tsr_analysis a;
  memset(&a, 0, sizeof a);
  tsr_device *dev = NULL;
  rc = cli_open_device(&l.o, &dev);
  /* 2. the chain through the local symmetries */
  tsr_analyze_options ao = cli_scene_chain(&l.o, TSR_STAGE_LOCAL_SYMMETRIES, &l.io, &l.lo);
  if (!rc) rc = cli_analysis(&l.o, dev, &ao, &soup, &a, &load_s);
  const tsr_local_symmetries *ls = &a.local;
  if (!rc && ls->n_excluded_classes)
    cli_error("%s: %zu classes (%zu tiles) left out of the local symmetries: their maps would pass the transformation "
              "space's bound of %zu points",
              l.o.input, ls->n_excluded_classes, ls->excluded_tiles, l.lo.max_points ? l.lo.max_points : (size_t)1 << 25);
  if (!rc) rc = write_json(&l, dev, &soup, &a, load_s, t0);
  if (!rc && !l.o.quiet)
    printf("%s: %zu tiles, %zu edges, mappings %zu basic / %zu reduced, %zu local symmetries, %.3f s\n", l.o.input,
           ls->n_tiles, ls->graph.n_edges, ls->basic_mappings, ls->reduced_mappings, ls->n, tsr_now() - t0);
  tsr_analysis_free(&a);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
