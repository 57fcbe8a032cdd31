/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera hierarchy IN --json OUT.json [--dot F] [--svg F] [--ref-cost C] [--keep-single]
 * [--selection alpha|mwis-greedy|mwis-exact] [--with-tiles]` + the options of patterns and
 * local-symmetries: the hierarchy of instances of thesis ch. 9 (tessera/hierarchy.h) built on
 * the closed patterns of the symmetry method, written as hierarchy.json
 * (docs/schema/hierarchy.schema.json), the HAG as Graphviz dot and its SVG drawing. Nothing is
 * written unless everything succeeded; each file goes through a temporary file. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "tessera/hierarchy.h"
#include "tessera/hierarchy_io.h"
#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/scene.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera hierarchy IN --json OUT.json [--dot F.dot] [--svg F.svg] [--ref-cost C] [--keep-single]\n"
          "                         [--selection alpha|mwis-greedy|mwis-exact] [--with-tiles]\n"
          "                         [--sigma S] [--neighbour-distance D] [--tolerance T] [--no-reduction] [options]\n"
          "  The hierarchy of instances (thesis ch. 9): the HAG of the closed patterns, non-overlapping,\n"
          "  costed for ray tracing, single-instantiated patterns removed (Algorithm 7).\n"
          "  --ref-cost C       cost of one reference (transform) in triangles (default %g)\n"
          "  --keep-single      keep the single-instantiated patterns (skip Algorithm 7)\n"
          "  --selection M      alpha (the alpha-greedy of 9.3.2, default), mwis-greedy (minimum weighted\n"
          "                     degree, 9.3.1) or mwis-exact (Cliquer on small overlap graphs)\n"
          "  --with-tiles       list every node's tiles and every arc's tiles in the JSON\n"
          "  --dot F, --svg F   the HAG drawn (Graphviz dot; the SVG is rendered by Debian's dot)\n"
          "%s",
          TSR_HIERARCHY_DEFAULT_REF_COST, cli_common_help);
}

int cmd_hierarchy(int argc, char **argv) {
  cli_options o = {0};
  const char *json = NULL, *dot = NULL, *svg = NULL;
  int with_tiles = 0;
  tsr_local_symmetry_options lo = {0};
  tsr_instancing_options io = {0};
  tsr_pattern_options po = {0};
  tsr_hierarchy_options ho = {0};
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &o);
    if (r == 0) r = cli_scene_option(argc, argv, &i, &lo, &io);
    if (r == 0) r = cli_hierarchy_option(argc, argv, &i, &ho);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return CLI_OK;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      json = argv[++i];
    } else if (!strcmp(a, "--dot") && i + 1 < argc) {
      dot = argv[++i];
    } else if (!strcmp(a, "--svg") && i + 1 < argc) {
      svg = argv[++i];
    } else if (!strcmp(a, "--with-tiles")) {
      with_tiles = 1;
    } else if (cli_positional("hierarchy", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  po.sigma = lo.sigma;
  if (!o.input || !json) {
    cli_error(!o.input ? "hierarchy: no input file" : "hierarchy: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  double t0 = tsr_now();
  tsr_soup soup = {0};
  tsr_analysis a;
  memset(&a, 0, sizeof a);
  tsr_device *dev = NULL;
  tsr_error e;
  int rc = cli_open_device(&o, &dev);
  /* the whole chain: local symmetries, patterns by the symmetry method, the hierarchy */
  tsr_analyze_options ao = cli_scene_chain(&o, TSR_STAGE_HIERARCHY, &io, &lo);
  ao.patterns = po, ao.hierarchy = ho;
  if (!rc) rc = cli_analysis(&o, dev, &ao, &soup, &a, NULL);
  const tsr_tiles *tiles = &a.tiles;
  const tsr_patterns *pats = &a.patterns;
  const tsr_hierarchy *h = &a.hierarchy;
  /* the drawing first (into a temporary dot when only the SVG is asked for), the JSON last */
  char *dot_tmp = NULL;
  if (!rc && svg && !dot) {
    size_t n = strlen(svg) + 48;
    dot_tmp = malloc(n);
    if (dot_tmp) snprintf(dot_tmp, n, "%s.%d.dot", svg, (int)getpid());
  }
  const char *dot_path = dot ? dot : dot_tmp;
  if (!rc && dot_path && tsr_hierarchy_write_dot(dot_path, h, &e)) rc = cli_fail(&e);
  if (!rc && svg && tsr_hierarchy_render_svg(dot_path, svg, &e)) rc = cli_fail(&e);
  if (dot_tmp) unlink(dot_tmp);
  free(dot_tmp);
  if (!rc && tsr_hierarchy_write_json(json, h, pats, o.input, with_tiles, &e)) rc = cli_fail(&e);
  if (rc) { /* all or nothing */
    if (dot) unlink(dot);
    if (svg) unlink(svg);
  }
  if (!rc && !o.quiet)
    printf("%s: %zu tiles, %zu closed patterns, hierarchy of %zu nodes, depth %zu, %zu arcs, %zu removed single, "
           "compression 1 : %.3f (C_ref %g), hierarchy %.3f s (local symmetries %.3f s, patterns %.3f s), total %.3f s\n",
           o.input, tiles->n_tiles, pats->n_closed, h->n_nodes, h->depth, h->n_arcs, h->n_removed_single, h->compression,
           h->ref_cost, h->time_s, a.seconds[3], a.seconds[4], tsr_now() - t0);
  tsr_analysis_free(&a);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
