/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_neighbour_graph FILE [--delta D] [--threads N]: the neighbourhood graph G_N (thesis
 * §8.1) of a scene's tiles, timed alone (load and tiles are not timed): box trees + exact
 * triangle-triangle distances (host/local/neighbour_graph.c). D is relative to the diagonal
 * (default 1e-4, the command's default). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/scene.h"
#include "tessera/tiles.h"
#include "util.h"

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: bench_neighbour_graph FILE [--delta D] [--threads N]\n");
    return 2;
  }
  double rel = 1e-4;
  int threads = 0;
  for (int i = 2; i + 1 < argc; ++i) {
    if (!strcmp(argv[i], "--delta")) rel = atof(argv[++i]);
    else if (!strcmp(argv[i], "--threads")) threads = atoi(argv[++i]);
  }
  tsr_soup soup = {0};
  tsr_tiles tiles = {0};
  tsr_error e;
  if (tsr_soup_load(&soup, argv[1], NULL, &e) || tsr_tiles_build(&soup, NULL, &tiles, &e)) {
    fprintf(stderr, "bench_neighbour_graph: %s\n", e.message);
    return 1;
  }
  tsr_neighbour_graph g;
  double t = tsr_now();
  if (tsr_neighbour_graph_build(&soup, &tiles, NULL, rel * tiles.diagonal, threads, &g, &e)) {
    fprintf(stderr, "bench_neighbour_graph: %s\n", e.message);
    return 1;
  }
  double dt = tsr_now() - t;
  printf("%s: %zu triangles, %zu tiles, delta %.3g: %zu edges, %zu candidate pairs, %zu triangle tests, %.3f s\n", argv[1],
         soup.n_triangles, tiles.n_tiles, g.delta, g.n_edges, g.n_candidate_pairs, g.n_triangle_tests, dt);
  tsr_neighbour_graph_free(&g);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&soup);
  return 0;
}
