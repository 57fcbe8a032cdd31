/* SPDX-License-Identifier: GPL-3.0-or-later */
/* report_html_probe IN OUTDIR: the parts of report.html that `analyze` does not feed yet
 * (patterns, hierarchy, the HAG's SVG) and its argument errors, for tests/test_report.sh.
 * Runs tiles, moments, instancing, local symmetries and the patterns of the symmetry method
 * (thesis §8.3.4) on IN (tsr_analyze), builds a two-level hierarchy by hand from the pattern with the most
 * disjoint instances (root -> one arc per chosen instance -> the pattern's node, which
 * draws all its tiles; the other tiles are the root's own), and writes
 *   OUTDIR/report.html  with patterns, hierarchy and a small SVG (id "hag-probe");
 *   OUTDIR/report.json  the fields of analyze's report.json that tests/browser/report_check.js reads;
 *   OUTDIR/truth.json   what the page must say: per tile the drawing node and depth (from the
 *                       chosen instances directly, not through the arcs' slots), the pattern count.
 * Before that it checks that bad arguments (tile counts that differ, a slot or pattern tile out
 * of range) fail with TSR_ERR_ARGUMENT and leave no file. Exit 0 on success, 1 on failure,
 * 77 when the scene has no pattern with two disjoint instances. Prints the write time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "json_out.h"
#include "tessera/patterns.h"
#include "tessera/report_html.h"
#include "tessera/scene.h"
#include "tessera/tessera.h"
#include "util.h"

static int failed = 0;
static void expect(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "report_html_probe: FAIL: %s\n", what);
    failed = 1;
  }
}

static void write_report_json(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in) {
  FILE *fp = fopen(path, "w");
  if (!fp) {
    expect(0, "cannot write report.json");
    return;
  }
  tsr_json j;
  tsr_json_init(&j, fp, 1);
  tsr_json_object(&j);
  tsr_json_key(&j, "input");
  tsr_json_object(&j);
  tsr_json_knumber(&j, "diagonal", tiles->diagonal);
  tsr_json_kint(&j, "triangles", (int64_t)soup->n_triangles);
  tsr_json_object_end(&j);
  tsr_json_key(&j, "meshes");
  tsr_json_array(&j);
  for (size_t i = 0; i < in->n_meshes; ++i) tsr_json_int(&j, (int64_t)in->meshes[i].tile);
  tsr_json_array_end(&j);
  tsr_json_key(&j, "tiles");
  tsr_json_array(&j);
  for (size_t k = 0; k < in->n_tiles; ++k) {
    const tsr_tile_instance *ti = &in->tiles[k];
    tsr_json_object(&j);
    tsr_json_kint(&j, "class", ti->cls);
    tsr_json_kint(&j, "mesh", ti->mesh);
    tsr_json_kbool(&j, "mirrored", !ti->proper);
    tsr_json_kvec3(&j, "centroid", ti->t);
    tsr_json_key(&j, "mesh_transform");
    tsr_json_array(&j);
    for (int r = 0; r < 3; ++r) tsr_json_vec3(&j, ti->M + 3 * r);
    tsr_json_array_end(&j);
    tsr_json_kstring(&j, "group", in->class_group[ti->cls].group[0] ? in->class_group[ti->cls].group : "C1");
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
  tsr_json_object_end(&j);
  expect(fclose(fp) == 0, "report.json write");
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: report_html_probe IN OUTDIR\n");
    return 2;
  }
  const char *outdir = argv[2];
  tsr_soup soup = {0};
  tsr_device *dev = NULL;
  tsr_error e;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  tsr_load_options lopt = {0};
  /* the chain through the patterns (tessera/analyze.h, its tolerance rule included), the stored
   * meshes whole */
  tsr_analyze_options ao = {.last = TSR_STAGE_PATTERNS, .symmetry_compression_off = 1};
  tsr_analysis an = {0};
  if (tsr_device_open(&dopt, &dev, &e) || tsr_soup_load(&soup, argv[1], &lopt, &e) || tsr_analyze(&soup, &ao, dev, &an, &e)) {
    fprintf(stderr, "report_html_probe: %s\n", e.message);
    return 1;
  }
  /* the prefix stops at the patterns (TSR_STAGE_HIERARCHY, 0, is the chain's last stage) */
  expect(!an.has_hierarchy && !an.hierarchy.n_nodes, "tsr_analyze through TSR_STAGE_PATTERNS built the hierarchy");
  /* the stages' results, freed one by one below */
  tsr_tiles tiles = an.tiles;
  tsr_moments m = an.moments;
  tsr_instancing in = an.instancing;
  tsr_local_symmetries ls = an.local;
  tsr_patterns pats = an.patterns;
  size_t nt = in.n_tiles;
  /* the pattern of >= 2 tiles with the most disjoint instances (greedy, in order), then the most tiles:
   * some tiles then usually stay the root's own */
  uint8_t *used = calloc(nt + 1, 1);
  size_t best = SIZE_MAX, best_n = 0;
  uint32_t *chosen = calloc(1, sizeof(uint32_t) * (nt + 1)), n_chosen = 0;
  for (size_t i = 0; i < pats.n; ++i) {
    const tsr_pattern *p = &pats.items[i];
    if (p->n_tiles < 2) continue;
    memset(used, 0, nt);
    size_t n = 0;
    for (size_t r = 0; r < p->n_instances; ++r) {
      int free_ = 1;
      for (size_t q = 0; q < p->n_tiles; ++q) free_ &= !used[p->tiles[r * p->n_tiles + q]];
      if (!free_) continue;
      for (size_t q = 0; q < p->n_tiles; ++q) used[p->tiles[r * p->n_tiles + q]] = 1;
      n++;
    }
    if (n >= 2 && (best == SIZE_MAX || n > best_n || (n == best_n && p->n_tiles > pats.items[best].n_tiles))) best = i, best_n = n;
  }
  if (best == SIZE_MAX) {
    fprintf(stderr, "report_html_probe: no pattern with two disjoint instances in %s\n", argv[1]);
    return 77;
  }
  const tsr_pattern *p = &pats.items[best];
  memset(used, 0, nt);
  for (size_t r = 0; r < p->n_instances; ++r) {
    int free_ = 1;
    for (size_t q = 0; q < p->n_tiles; ++q) free_ &= !used[p->tiles[r * p->n_tiles + q]];
    if (!free_) continue;
    for (size_t q = 0; q < p->n_tiles; ++q) used[p->tiles[r * p->n_tiles + q]] = 1;
    chosen[n_chosen++] = (uint32_t)r;
  }
  expect(n_chosen == best_n, "greedy choice repeats");

  /* the hierarchy: node 0 the root (all tiles), node 1 the pattern (its reference's tiles) */
  tsr_hierarchy_node nodes[2];
  memset(nodes, 0, sizeof nodes);
  uint32_t *root_tiles = malloc(sizeof(uint32_t) * nt), *root_own = malloc(sizeof(uint32_t) * nt);
  uint32_t *child_own = malloc(sizeof(uint32_t) * p->n_tiles);
  tsr_hierarchy_arc *arcs = calloc(n_chosen, sizeof *arcs);
  size_t n_root_own = 0;
  for (size_t k = 0; k < nt; ++k) {
    root_tiles[k] = (uint32_t)k;
    if (!used[k]) root_own[n_root_own++] = (uint32_t)k;
  }
  for (size_t q = 0; q < p->n_tiles; ++q) child_own[q] = (uint32_t)q;
  for (size_t a = 0; a < n_chosen; ++a) {
    size_t r = chosen[a];
    arcs[a].child = 1;
    arcs[a].instance = (uint32_t)r;
    memcpy(arcs[a].M, p->rotation[r], sizeof arcs[a].M);
    memcpy(arcs[a].t, p->translation[r], sizeof arcs[a].t);
    arcs[a].slots = malloc(sizeof(uint32_t) * p->n_tiles);
    for (size_t q = 0; q < p->n_tiles; ++q) arcs[a].slots[q] = p->tiles[r * p->n_tiles + q]; /* root positions = tile ids */
  }
  nodes[0] = (tsr_hierarchy_node){.pattern = -1, .n_tiles = nt, .tiles = root_tiles, .n_own = n_root_own, .own = root_own,
                                   .n_arcs = n_chosen, .arcs = arcs, .n_paths = 1, .level = 2};
  nodes[1] = (tsr_hierarchy_node){.pattern = (int64_t)best, .n_tiles = p->n_tiles, .tiles = p->tiles, .n_own = p->n_tiles,
                                   .own = child_own, .n_parents = n_chosen, .n_paths = n_chosen, .level = 1};
  tsr_hierarchy h = {.n_nodes = 2, .nodes = nodes, .depth = 2, .n_arcs = n_chosen, .n_paths = nt, .compression = 1};

  const tsr_report_timing timings[] = {{"tiles", tiles.time_weld_s + tiles.time_connect_s}, {"patterns", pats.time_instances_s}};
  const tsr_report_compression comp[] = {{"triangles", (double)in.input_triangles, (double)in.stored_triangles}};
  const tsr_report_tolerance tols[] = {{"ε", in.tolerance}};
  const char *svg = "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"hag-probe\" width=\"60\" "
                    "height=\"20\"><rect width=\"60\" height=\"20\" fill=\"#cde\"/></svg>";
  char *cmd = tsr_report_command_line("report_html_probe", argc - 1, argv + 1);
  tsr_report_html_input ri = {.title = argv[1], .soup = &soup, .tiles = &tiles, .instancing = &in, .patterns = &pats,
                              .hierarchy = &h, .hierarchy_svg = svg, .timings = timings, .n_timings = 2, .compression = comp,
                              .n_compression = 1, .tolerances = tols, .n_tolerances = 1, .command_line = cmd};
  char path[4096];
  snprintf(path, sizeof path, "%s/report.html", outdir);
  unlink(path);

  /* bad arguments: an error, and no file */
  {
    tsr_instancing bad = in;
    bad.n_tiles = nt - 1;
    tsr_report_html_input r2 = ri;
    r2.instancing = &bad;
    expect(tsr_write_report_html(path, &r2, &e) == TSR_ERR_ARGUMENT && strstr(e.message, path), "instancing with a different tile count accepted");
    expect(access(path, F_OK) != 0, "file left by a failed write (tile count)");
    uint32_t keep = arcs[0].slots[0];
    arcs[0].slots[0] = (uint32_t)nt;
    expect(tsr_write_report_html(path, &ri, &e) == TSR_ERR_ARGUMENT, "slot out of range accepted");
    expect(access(path, F_OK) != 0, "file left by a failed write (slot)");
    arcs[0].slots[0] = keep;
    uint32_t keep_t = pats.items[0].tiles[0];
    pats.items[0].tiles[0] = (uint32_t)nt + 5;
    expect(tsr_write_report_html(path, &ri, &e) == TSR_ERR_ARGUMENT, "pattern tile out of range accepted");
    expect(access(path, F_OK) != 0, "file left by a failed write (pattern)");
    pats.items[0].tiles[0] = keep_t;
  }
  double t0 = tsr_now();
  if (tsr_write_report_html(path, &ri, &e)) {
    fprintf(stderr, "report_html_probe: %s\n", e.message);
    return 1;
  }
  printf("report_html_probe: %zu tiles, %zu patterns (pattern %zu: %zu tiles, %u disjoint instances chosen), "
         "report.html written in %.3f s\n",
         nt, pats.n, best, p->n_tiles, n_chosen, tsr_now() - t0);
  snprintf(path, sizeof path, "%s/report.json", outdir);
  write_report_json(path, &soup, &tiles, &in);
  snprintf(path, sizeof path, "%s/truth.json", outdir);
  FILE *fp = fopen(path, "w");
  if (fp) {
    tsr_json j;
    tsr_json_init(&j, fp, 1);
    tsr_json_object(&j);
    tsr_json_kint(&j, "patterns", (int64_t)pats.n);
    tsr_json_kint(&j, "pattern", (int64_t)best);
    tsr_json_key(&j, "tile_node");
    tsr_json_array(&j);
    for (size_t k = 0; k < nt; ++k) tsr_json_int(&j, used[k] ? 1 : 0);
    tsr_json_array_end(&j);
    tsr_json_key(&j, "tile_depth");
    tsr_json_array(&j);
    for (size_t k = 0; k < nt; ++k) tsr_json_int(&j, used[k] ? 1 : 0);
    tsr_json_array_end(&j);
    tsr_json_object_end(&j);
    expect(fclose(fp) == 0, "truth.json write");
  } else {
    expect(0, "cannot write truth.json");
  }
  for (size_t a = 0; a < n_chosen; ++a) free(arcs[a].slots);
  free(arcs), free(root_tiles), free(root_own), free(child_own), free(used), free(chosen), free(cmd);
  tsr_patterns_free(&pats);
  tsr_local_symmetries_free(&ls);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  tsr_device_close(dev);
  return failed;
}
