/* SPDX-License-Identifier: GPL-3.0-or-later */
/* hierarchy.json, hierarchy.dot and hierarchy.svg: the hierarchy of instances of thesis ch. 9
 * (tessera/hierarchy.h) as data (docs/schema/hierarchy.schema.json) and as a drawing of the
 * HAG (Fig. 9.11, 9.12), rendered by Graphviz. All writes go through host/common/atomic_file.c. */
#include <errno.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "atomic_file.h"
#include "json_out.h"
#include "tessera/hierarchy_io.h"
#include "vec3.h"

extern char **environ;

static void write_transform(tsr_json *j, const double M[9], const double t[3]) {
  tsr_json_array(j);
  for (int i = 0; i < 3; ++i) {
    tsr_json_array(j);
    for (int k = 0; k < 3; ++k) tsr_json_number(j, M[3 * i + k]);
    tsr_json_number(j, t[i]);
    tsr_json_array_end(j);
  }
  tsr_json_array_end(j);
}


tsr_status tsr_hierarchy_write_json(const char *path, const tsr_hierarchy *h, const tsr_patterns *pats,
                                    const char *input, int with_tiles, tsr_error *err) {
  if (!path || !h || !h->n_nodes) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: nothing to write to %s", path ? path : "(null)");
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  tsr_json j;
  tsr_json_init(&j, f.fp, 3);
  tsr_json_object(&j);
  tsr_json_kstring(&j, "format", "tessera.hierarchy");
  tsr_json_kint(&j, "format_version", 1);
  tsr_json_kstring(&j, "tessera_version", TESSERA_VERSION_STRING);
  if (input) tsr_json_kstring(&j, "input", input);
  size_t refs = 0;
  for (size_t i = 0; i < h->n_nodes; ++i) refs += h->nodes[i].n_paths * h->nodes[i].n_arcs;
  tsr_json_key(&j, "figures");
  tsr_json_object(&j);
  tsr_json_kint(&j, "depth", (int64_t)h->depth);
  tsr_json_kint(&j, "nodes", (int64_t)h->n_nodes);
  tsr_json_kint(&j, "arcs", (int64_t)h->n_arcs);
  tsr_json_kint(&j, "references", (int64_t)refs);
  tsr_json_kint(&j, "drawn_tiles", (int64_t)h->n_paths);
  tsr_json_kint(&j, "removed_single", (int64_t)h->n_removed_single);
  tsr_json_kint(&j, "inexact_selections", (int64_t)h->n_inexact);
  tsr_json_knumber(&j, "ref_cost", h->ref_cost);
  tsr_json_knumber(&j, "cost_flat", h->cost_flat);
  tsr_json_knumber(&j, "cost", h->cost);
  tsr_json_knumber(&j, "compression", h->compression);
  tsr_json_knumber(&j, "stored_cost", h->stored_cost);
  tsr_json_knumber(&j, "stored_compression", h->stored_compression);
  tsr_json_knumber(&j, "time_s", h->time_s);
  if (h->n_variants || h->variant_cost != 0) { /* only where some instance draws a tile from another stored mesh */
    tsr_json_knumber(&j, "variant_cost", h->variant_cost);
    tsr_json_kint(&j, "variants", (int64_t)h->n_variants);
    tsr_json_kint(&j, "replaced_tiles", (int64_t)h->n_replaced);
  }
  tsr_json_object_end(&j);
  tsr_json_key(&j, "nodes");
  tsr_json_array(&j);
  for (size_t i = 0; i < h->n_nodes; ++i) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    tsr_json_object(&j);
    tsr_json_kint(&j, "id", (int64_t)i);
    tsr_json_key(&j, "pattern");
    if (N->pattern < 0) tsr_json_null(&j);
    else tsr_json_int(&j, N->pattern);
    if (pats && N->pattern >= 0 && (size_t)N->pattern < pats->n) {
      tsr_json_kint(&j, "frequency", (int64_t)pats->items[N->pattern].frequency);
      tsr_json_kint(&j, "pattern_instances", (int64_t)pats->items[N->pattern].n_instances);
    }
    tsr_json_kint(&j, "tiles", (int64_t)N->n_tiles);
    tsr_json_kint(&j, "own", (int64_t)N->n_own);
    tsr_json_knumber(&j, "n_poly", N->n_poly);
    tsr_json_knumber(&j, "cost", N->cost);
    tsr_json_kint(&j, "level", (int64_t)N->level);
    tsr_json_kint(&j, "parents", (int64_t)N->n_parents);
    tsr_json_kint(&j, "paths", (int64_t)N->n_paths);
    if (with_tiles) {
      tsr_json_key(&j, "reference_tiles");
      tsr_json_array(&j);
      for (size_t p = 0; p < N->n_tiles; ++p) tsr_json_int(&j, N->tiles[p]);
      tsr_json_array_end(&j);
      tsr_json_key(&j, "own_tiles");
      tsr_json_array(&j);
      for (size_t k = 0; k < N->n_own; ++k) tsr_json_int(&j, N->tiles[N->own[k]]);
      tsr_json_array_end(&j);
    }
    tsr_json_key(&j, "arcs");
    tsr_json_array(&j);
    for (size_t a = 0; a < N->n_arcs; ++a) {
      const tsr_hierarchy_arc *A = &N->arcs[a];
      tsr_json_object(&j);
      tsr_json_kint(&j, "child", A->child);
      tsr_json_kint(&j, "instance", A->instance);
      tsr_json_kbool(&j, "mirrored", det3(A->M) < 0);
      tsr_json_key(&j, "transform");
      write_transform(&j, A->M, A->t);
      if (with_tiles) {
        tsr_json_key(&j, "tiles");
        tsr_json_array(&j);
        for (size_t q = 0; q < h->nodes[A->child].n_tiles; ++q) tsr_json_int(&j, N->tiles[A->slots[q]]);
        tsr_json_array_end(&j);
      }
      tsr_json_object_end(&j);
    }
    tsr_json_array_end(&j);
    if (N->n_variants > 1 || (N->n_variants && N->variants[0].n_replaced)) { /* variant 0: the base drawing */
      tsr_json_key(&j, "variants");
      tsr_json_array(&j);
      for (size_t v = 0; v < N->n_variants; ++v) {
        const tsr_hierarchy_variant *V = &N->variants[v];
        tsr_json_object(&j);
        tsr_json_kint(&j, "paths", (int64_t)V->n_paths);
        tsr_json_key(&j, "arc_variants");
        tsr_json_array(&j);
        for (size_t a = 0; a < N->n_arcs; ++a) tsr_json_int(&j, tsr_hierarchy_arc_variant(N, v, a));
        tsr_json_array_end(&j);
        tsr_json_key(&j, "replaced");
        tsr_json_array(&j);
        for (size_t r = 0; r < V->n_replaced; ++r) {
          tsr_json_object(&j);
          tsr_json_kint(&j, "position", V->replaced[r].position);
          tsr_json_kint(&j, "tile", V->replaced[r].tile);
          tsr_json_key(&j, "transform");
          write_transform(&j, V->replaced[r].M, V->replaced[r].t);
          tsr_json_object_end(&j);
        }
        tsr_json_array_end(&j);
        tsr_json_object_end(&j);
      }
      tsr_json_array_end(&j);
    }
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
  tsr_json_object_end(&j);
  fputc('\n', f.fp);
  return tsr_atomic_commit(&f, err);
}

tsr_status tsr_hierarchy_write_dot(const char *path, const tsr_hierarchy *h, tsr_error *err) {
  if (!path || !h || !h->n_nodes) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: nothing to write to %s", path ? path : "(null)");
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  FILE *fp = f.fp;
  fprintf(fp, "digraph hag {\n  rankdir=TB;\n  node [shape=box, fontname=\"Helvetica\", fontsize=10];\n"
              "  edge [fontname=\"Helvetica\", fontsize=9];\n");
  for (size_t i = 0; i < h->n_nodes; ++i) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    if (N->pattern < 0)
      fprintf(fp, "  n%zu [label=\"scene\\n%zu tiles, %.0f triangles\\ncost %.6g (1 : %.3g)\", style=bold];\n", i,
              N->n_tiles, N->n_poly, N->cost, h->compression);
    else
      fprintf(fp, "  n%zu [label=\"pattern %lld\\n%zu tiles, %zu instances\\ncost %.6g\"];\n", i, (long long)N->pattern,
              N->n_tiles, N->n_paths, N->cost);
  }
  /* one edge per (parent, child) pair: arcs of a node are grouped by child (children by size) */
  for (size_t i = 0; i < h->n_nodes; ++i) {
    const tsr_hierarchy_node *N = &h->nodes[i];
    for (size_t a = 0; a < N->n_arcs;) {
      size_t b = a, mirrored = 0;
      while (b < N->n_arcs && N->arcs[b].child == N->arcs[a].child) mirrored += det3(N->arcs[b].M) < 0, ++b;
      if (mirrored)
        fprintf(fp, "  n%zu -> n%u [label=\"%zu (%zu mirrored)\"];\n", i, N->arcs[a].child, b - a, mirrored);
      else
        fprintf(fp, "  n%zu -> n%u [label=\"%zu\"];\n", i, N->arcs[a].child, b - a);
      a = b;
    }
  }
  fprintf(fp, "}\n");
  return tsr_atomic_commit(&f, err);
}

tsr_status tsr_hierarchy_render_svg(const char *dot_path, const char *svg_path, tsr_error *err) {
  if (!dot_path || !svg_path) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy: no dot or svg path");
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, svg_path, err);
  if (st) return st;
  fflush(f.fp);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fileno(f.fp), STDOUT_FILENO);
  char *args[] = {"dot", "-Tsvg", (char *)dot_path, NULL};
  pid_t pid;
  int rc = posix_spawnp(&pid, "dot", &fa, NULL, args, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc) {
    tsr_atomic_abort(&f);
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "%s: cannot run Graphviz 'dot' (%s): install the Debian package graphviz",
                         svg_path, strerror(rc));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status)) {
    tsr_atomic_abort(&f);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
      return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "%s: Graphviz 'dot' not found: install the Debian package graphviz", svg_path);
    return tsr_error_set(err, TSR_ERR_IO, "%s: 'dot -Tsvg %s' failed (status %d)", svg_path, dot_path,
                         WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  }
  /* dot wrote through the shared descriptor: move our stream to the end before the commit */
  fseek(f.fp, 0, SEEK_END);
  return tsr_atomic_commit(&f, err);
}
