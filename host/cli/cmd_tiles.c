/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera tiles IN --json OUT.json [--export-tiles OUT.ply] [--per-triangle]`:
 * load, weld, split into tiles, measure, and write the tile table (docs/schema/tiles.schema.json). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "ply_write.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera tiles IN [--json OUT.json] [--export-tiles OUT.ply] [--per-triangle] [options]\n"
          "  Splits the soup IN into tiles (maximal edge-connected triangle sets) and writes the tile table.\n"
          "  --json OUT.json         tile table (default: summary on stdout only)\n"
          "  --export-tiles OUT.ply  the soup with one colour per tile, for viewing\n"
          "  --per-triangle          also write the tile of every triangle into the JSON\n"
          "%s",
          cli_common_help);
}

/* A colour per tile: golden-ratio hue steps, so neighbouring ids get distinct hues. */
static void tile_colour(uint32_t id, uint8_t rgb[3]) {
  double h = fmod(0.1 + 0.6180339887498949 * id, 1.0) * 6.0, s = 0.55 + 0.35 * ((id * 7919u) % 3) / 2.0, v = 0.95;
  int i = (int)h;
  double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i % 6) {
  case 0: r = v, g = t, b = p; break;
  case 1: r = q, g = v, b = p; break;
  case 2: r = p, g = v, b = t; break;
  case 3: r = p, g = q, b = v; break;
  case 4: r = t, g = p, b = v; break;
  default: r = v, g = p, b = q; break;
  }
  rgb[0] = (uint8_t)lround(255 * r), rgb[1] = (uint8_t)lround(255 * g), rgb[2] = (uint8_t)lround(255 * b);
}

static tsr_status write_tiles_json(const char *path, const cli_options *o, const tsr_soup *soup, const tsr_tiles *t,
                                   const tsr_device *dev, double load_s, double total_s, int per_triangle,
                                   tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  tsr_json j;
  cli_json_begin(&j, f.fp, 2, "tessera.tiles");
  tsr_json_key(&j, "input");
  tsr_json_object(&j);
  cli_json_input_summary(&j, soup);
  tsr_json_kint(&j, "polygons_triangulated", (int64_t)soup->n_polygons);
  tsr_json_kint(&j, "skipped_primitives", (int64_t)soup->n_skipped_primitives);
  double mn[3], mx[3];
  tsr_soup_bounds(soup, mn, mx);
  tsr_json_kvec3(&j, "bbox_min", mn);
  tsr_json_kvec3(&j, "bbox_max", mx);
  tsr_json_knumber(&j, "diagonal", t->diagonal);
  tsr_json_object_end(&j);
  tsr_json_key(&j, "weld");
  tsr_json_object(&j);
  tsr_json_kstring(&j, "mode", o->weld.exact ? "exact" : (o->weld.absolute ? "absolute" : "relative"));
  tsr_json_knumber(&j, "tolerance", t->weld_tolerance);
  tsr_json_kint(&j, "welded_vertices", (int64_t)t->n_welded_vertices);
  tsr_json_object_end(&j);
  tsr_json_key(&j, "degenerate");
  tsr_json_object(&j);
  tsr_json_kint(&j, "total", (int64_t)t->n_degenerate);
  tsr_json_kint(&j, "repeated_vertex", (int64_t)t->n_degenerate_repeated);
  tsr_json_kint(&j, "zero_area", (int64_t)t->n_degenerate_zero_area);
  tsr_json_object_end(&j);
  tsr_json_kstring(&j, "device", tsr_device_description(dev));
  tsr_json_key(&j, "timing_s");
  tsr_json_object(&j);
  tsr_json_knumber(&j, "load", load_s);
  tsr_json_knumber(&j, "weld", t->time_weld_s);
  tsr_json_knumber(&j, "connect", t->time_connect_s);
  tsr_json_knumber(&j, "measure", t->time_measure_s);
  tsr_json_knumber(&j, "total", total_s);
  tsr_json_object_end(&j);
  tsr_json_kint(&j, "peak_memory_bytes", (int64_t)tsr_peak_rss());
  tsr_json_kint(&j, "tile_count", (int64_t)t->n_tiles);
  tsr_json_key(&j, "tiles");
  tsr_json_array(&j);
  for (size_t k = 0; k < t->n_tiles; ++k) {
    const tsr_tile_info *ti = &t->info[k];
    tsr_json_object(&j);
    tsr_json_kint(&j, "id", (int64_t)k);
    tsr_json_kint(&j, "triangles", ti->n_triangles);
    tsr_json_kint(&j, "degenerate", ti->n_degenerate);
    tsr_json_knumber(&j, "area", ti->area);
    tsr_json_kvec3(&j, "centroid", ti->centroid);
    tsr_json_kvec3(&j, "bbox_min", ti->bbox_min);
    tsr_json_kvec3(&j, "bbox_max", ti->bbox_max);
    tsr_json_kint(&j, "first_triangle", t->tile_triangles[t->tile_offsets[k]]);
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
  if (per_triangle) {
    tsr_json_key(&j, "tile_of_triangle");
    tsr_json_array(&j);
    for (size_t i = 0; i < t->n_triangles; ++i) tsr_json_int(&j, t->tile_of_triangle[i]);
    tsr_json_array_end(&j);
  }
  tsr_json_object_end(&j);
  return tsr_atomic_commit(&f, err);
}

int cmd_tiles(int argc, char **argv) {
  cli_memory_keep(); /* per-triangle stages only: reuse freed arrays (cli_common.c) */
  cli_options o = {0};
  const char *json = NULL, *export_ply = NULL;
  int per_triangle = 0;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int r = cli_common_option(argc, argv, &i, &o);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return CLI_OK;
    } else if (!strcmp(a, "--json") && i + 1 < argc) {
      json = argv[++i];
    } else if (!strcmp(a, "--export-tiles") && i + 1 < argc) {
      export_ply = argv[++i];
    } else if (!strcmp(a, "--per-triangle")) {
      per_triangle = 1;
    } else if (cli_positional("tiles", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!o.input) {
    cli_error("tiles: no input file");
    usage(stderr);
    return CLI_USAGE;
  }
  double t0 = tsr_now(), load_s = 0;
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_device *dev = NULL;
  tsr_error e;
  int rc = cli_open_device(&o, &dev);
  if (!rc) rc = cli_load(&o, &soup, &load_s);
  if (!rc && tsr_tiles_build(&soup, &o.weld, &tiles, &e)) rc = cli_fail(&e);
  if (!rc && tsr_tiles_measure(&soup, &tiles, dev, &e)) rc = cli_fail(&e);
  double total_s = tsr_now() - t0;
  if (!rc) {
    cli_verbose(&o, "weld %.3f s, connect %.3f s, measure %.3f s", tiles.time_weld_s, tiles.time_connect_s,
                tiles.time_measure_s);
    if (!o.quiet)
      printf("%s: %zu triangles, %zu tiles, %zu degenerate triangles (%zu repeated-vertex, %zu zero-area), weld tolerance %.3g, %.3f s\n",
             o.input, soup.n_triangles, tiles.n_tiles, tiles.n_degenerate, tiles.n_degenerate_repeated,
             tiles.n_degenerate_zero_area, tiles.weld_tolerance, total_s);
    if (json && write_tiles_json(json, &o, &soup, &tiles, dev, load_s, total_s, per_triangle, &e)) rc = cli_fail(&e);
  }
  if (!rc && export_ply) {
    uint8_t *rgb = tsr_alloc_array(3 * soup.n_triangles, 1);
    if (!rgb) {
      cli_error("%s: out of memory", export_ply);
      rc = CLI_FAIL;
    } else {
      for (size_t t = 0; t < soup.n_triangles; ++t) tile_colour(tiles.tile_of_triangle[t], rgb + 3 * t);
      tsr_ply_mesh m = {soup.n_vertices, soup.positions, soup.n_triangles, soup.triangles, rgb, 1, "tessera tiles: one colour per tile"};
      if (tsr_write_ply(export_ply, &m, &e)) rc = cli_fail(&e);
      free(rgb);
    }
  }
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
