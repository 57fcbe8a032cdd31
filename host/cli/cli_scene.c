/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The options of the scene-level commands (local-symmetries, patterns): thesis §8.1 (the
 * neighbourhood distance δ), §8.3.5 (σ and the reduction) and the symmetry tolerance ε. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "tessera/hierarchy.h"
#include "util.h"

int cli_scene_option(int argc, char **argv, int *i, tsr_local_symmetry_options *lo, tsr_instancing_options *io) {
  const char *a = argv[*i];
  int has_value = *i + 1 < argc;
  char *end = NULL;
  if (!strcmp(a, "--no-reduction")) {
    lo->no_reduction = 1;
    return 1;
  }
  if (!has_value) return 0;
  const char *v = argv[*i + 1];
  if (!strcmp(a, "--neighbour-distance")) {
    double d = strtod(v, &end);
    if (end == v || *end || !(d > 0 && d < 1)) {
      cli_error("--neighbour-distance expects a number in (0, 1), got '%s'", v);
      return -1;
    }
    lo->neighbour_distance = d;
  } else if (!strcmp(a, "--mapping")) {
    if (!strcmp(v, "reference"))
      lo->mapping = TSR_MAPPING_REFERENCE;
    else if (!strcmp(v, "all-pairs"))
      lo->mapping = TSR_MAPPING_ALL_PAIRS;
    else {
      cli_error("--mapping expects reference or all-pairs, got '%s'", v);
      return -1;
    }
  } else if (!strcmp(a, "--sigma")) {
    long s = strtol(v, &end, 10);
    if (*end || end == v || s < 2 || s > 1000000) {
      cli_error("--sigma expects an integer >= 2, got '%s'", v);
      return -1;
    }
    lo->sigma = (int)s;
  } else if (!strcmp(a, "--max-transform-points")) {
    long long n = strtoll(v, &end, 10);
    if (end == v || *end || n < 1) {
      cli_error("--max-transform-points expects an integer >= 1, got '%s'", v);
      return -1;
    }
    lo->max_points = (size_t)n;
  } else if (!strcmp(a, "--tolerance")) {
    double t = strtod(v, &end);
    if (end == v || *end || !(t > 0 && t < 1)) {
      cli_error("--tolerance expects a number in (0, 1), got '%s'", v);
      return -1;
    }
    io->tolerance = t;
  } else {
    return 0;
  }
  ++*i;
  return 1;
}

int cli_analysis(const cli_options *o, tsr_device *dev, const tsr_analyze_options *ao, tsr_soup *soup, tsr_analysis *a,
                 double *load_s) {
  double t_load = 0;
  memset(a, 0, sizeof *a);
  int rc = cli_load(o, soup, &t_load);
  if (load_s) *load_s = t_load;
  if (rc) return rc;
  tsr_analyze_options run = *ao;
  run.weld = o->weld;
  tsr_error e;
  cli_memory_keep(); /* the tiles' transient arrays (cli_common.c) */
  run.on_stage = cli_release_after_tiles;
  tsr_status st = tsr_analyze(soup, &run, dev, a, &e);
  cli_memory_release();
  return st ? cli_fail(&e) : CLI_OK;
}

tsr_analyze_options cli_scene_chain(const cli_options *o, tsr_pipeline_stage last, const tsr_instancing_options *io,
                                    const tsr_local_symmetry_options *lo) {
  /* the object level as computed, every mesh whole (no symmetry compression: nothing here writes it) */
  tsr_analyze_options ao = {.last = last, .moment_order = 8, .instancing = *io, .symmetry_compression_off = 1};
  ao.instancing.threads = o->device.threads;
  if (lo) ao.local = *lo;
  ao.local.threads = o->device.threads;
  return ao;
}

int cli_hierarchy_option(int argc, char **argv, int *i, tsr_hierarchy_options *ho) {
  const char *a = argv[*i];
  if (!strcmp(a, "--keep-single")) {
    ho->keep_single = 1;
    return 1;
  }
  if (*i + 1 >= argc) return 0;
  const char *v = argv[*i + 1];
  char *end = NULL;
  if (!strcmp(a, "--ref-cost")) {
    ho->ref_cost = strtod(v, &end);
    if (*end || end == v || !(ho->ref_cost > 0 && ho->ref_cost < 1e12)) {
      cli_error("--ref-cost expects a number of triangles > 0, got '%s'", v);
      return -1;
    }
  } else if (!strcmp(a, "--selection")) {
    if (!strcmp(v, "alpha")) ho->selection = TSR_HIERARCHY_ALPHA_GREEDY;
    else if (!strcmp(v, "mwis-greedy")) ho->selection = TSR_HIERARCHY_MWIS_GREEDY;
    else if (!strcmp(v, "mwis-exact")) ho->selection = TSR_HIERARCHY_MWIS_EXACT;
    else {
      cli_error("--selection expects alpha, mwis-greedy or mwis-exact, got '%s'", v);
      return -1;
    }
  } else {
    return 0;
  }
  ++*i;
  return 1;
}
