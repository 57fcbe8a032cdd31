/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera moments IN --json OUT.json [--order 2P] [--per-tile]`: the spherical-harmonic
 * coefficients of the generalized moments (thesis §4.3) of the whole input taken as one
 * shape, or of every tile. Layout: docs/schema/moments.schema.json. */
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "cli.h"
#include "json_out.h"
#include "tessera/classes.h"
#include "tessera/moments.h"
#include "util.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera moments IN --json OUT.json [--order 2P] [--per-tile] [options]\n"
          "  Spherical-harmonic coefficients C^{2p}_{2l,m} of the moments M^{2p}, 2p = 2..2P, measured from\n"
          "  the area-weighted centroid; the whole input as one shape, or each tile with --per-tile.\n"
          "  --order 2P   highest order, even, 2..10 (default 10)\n"
          "%s",
          cli_common_help);
}

static void write_shape(tsr_json *j, const tsr_moments *m, size_t s, int id, const char *kind) {
  tsr_json_object(j);
  if (id >= 0) tsr_json_kint(j, "tile", id);
  else tsr_json_kstring(j, "shape", kind);
  tsr_json_knumber(j, "area", m->area[s]);
  tsr_json_kvec3(j, "centroid", m->centroid + 3 * s);
  const double *c = m->coeffs + s * m->n_coeffs;
  tsr_json_key(j, "orders");
  tsr_json_array(j);
  for (int p = 1; p <= m->P; ++p) {
    tsr_json_object(j);
    tsr_json_kint(j, "order", 2 * p);
    tsr_json_key(j, "coefficients"); /* coefficients[l][m + 2l] = C^{2p}_{2l,m} */
    tsr_json_array(j);
    for (int l = 0; l <= p; ++l) {
      tsr_json_array(j);
      for (int mm = -2 * l; mm <= 2 * l; ++mm) tsr_json_number(j, c[tsr_moment_index(p, l, mm)]);
      tsr_json_array_end(j);
    }
    tsr_json_array_end(j);
    tsr_json_object_end(j);
  }
  tsr_json_array_end(j);
  double d[32];
  tsr_descriptor(c, m->P, d);
  tsr_json_key(j, "descriptor");
  tsr_json_array(j);
  for (size_t i = 0; i < tsr_descriptor_size(m->P); ++i) tsr_json_number(j, d[i]);
  tsr_json_array_end(j);
  tsr_json_object_end(j);
}

int cmd_moments(int argc, char **argv) {
  cli_memory_keep(); /* per-triangle stages only: reuse freed arrays (cli_common.c) */
  cli_options o = {0};
  const char *json = NULL;
  int per_tile = 0, order = 10;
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
    } else if (!strcmp(a, "--order") && i + 1 < argc) {
      if (cli_moment_order(argv[++i], &order)) return CLI_USAGE;
    } else if (!strcmp(a, "--per-tile")) {
      per_tile = 1;
    } else if (cli_positional("moments", a, &o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!o.input || !json) {
    cli_error(!o.input ? "moments: no input file" : "moments: --json OUT.json is required");
    usage(stderr);
    return CLI_USAGE;
  }
  double t0 = tsr_now(), load_s = 0;
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_moments m = {0};
  tsr_device *dev = NULL;
  tsr_error e;
  tsr_moments_options mo = {.max_order = order};
  int rc = cli_open_device(&o, &dev);
  if (!rc) rc = cli_load(&o, &soup, &load_s);
  /* tiles are needed for the degenerate flags in both modes */
  if (!rc && tsr_tiles_build(&soup, &o.weld, &tiles, &e)) rc = cli_fail(&e);
  if (!rc && per_tile && tsr_moments_of_tiles(&soup, &tiles, &mo, dev, &m, &e)) rc = cli_fail(&e);
  if (!rc && !per_tile && tsr_moments_of_soup(&soup, tiles.degenerate, &mo, dev, &m, &e)) rc = cli_fail(&e);
  if (!rc) {
    cli_verbose(&o, "moments of %zu shape(s), %zu triangles: centroids %.3f s, integrals %.3f s, transform %.3f s", m.n_shapes,
                m.n_triangles, m.time_centroid_s, m.time_integrals_s, m.time_transform_s);
    tsr_atomic_file f;
    if (tsr_atomic_open(&f, json, &e)) {
      rc = cli_fail(&e);
    } else {
      tsr_json j;
      cli_json_begin(&j, f.fp, 2, "tessera.moments");
      tsr_json_kstring(&j, "input", o.input);
      tsr_json_kint(&j, "triangles", (int64_t)soup.n_triangles);
      tsr_json_kint(&j, "degenerate_triangles", (int64_t)tiles.n_degenerate);
      tsr_json_kint(&j, "max_order", 2 * m.P);
      tsr_json_kstring(&j, "basis", "real spherical harmonics without Condon-Shortley phase; coefficients[l][m+2l] = C^{2p}_{2l,m}");
      tsr_json_kstring(&j, "device", tsr_device_description(dev));
      tsr_json_key(&j, "timing_s");
      tsr_json_object(&j);
      tsr_json_knumber(&j, "load", load_s);
      tsr_json_knumber(&j, "tiles", tiles.time_weld_s + tiles.time_connect_s);
      tsr_json_knumber(&j, "centroids", m.time_centroid_s);
      tsr_json_knumber(&j, "integrals", m.time_integrals_s);
      tsr_json_knumber(&j, "transform", m.time_transform_s);
      tsr_json_knumber(&j, "total", tsr_now() - t0);
      tsr_json_object_end(&j);
      tsr_json_key(&j, "shapes");
      tsr_json_array(&j);
      for (size_t s = 0; s < m.n_shapes; ++s) write_shape(&j, &m, s, per_tile ? (int)s : -1, "whole input");
      tsr_json_array_end(&j);
      tsr_json_object_end(&j);
      if (tsr_atomic_commit(&f, &e)) rc = cli_fail(&e);
    }
    if (!rc && !o.quiet) printf("%s: moments up to order %d of %zu shape(s) written to %s\n", o.input, 2 * m.P, m.n_shapes, json);
  }
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return rc;
}
