/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The pairs of large-group tiles joined to the local symmetries (thesis §8.3.4, Property 4).
 *
 * The transformation space keeps, of the |G| maps of a tile pair whose class has a large finite
 * group (more than TSR_LARGE_GROUP_ORDER elements: tubes, prisms, wheels), only those that some
 * pair of their neighbours agrees with (transform_space.c). A cluster that other pairs make
 * can still carry such a pair by a map the filter dropped (a chair map carries each leg onto a
 * leg of the other chair whatever the leg's neighbours), and the thesis counts that pair as a
 * supporting pair of the cluster. So every local symmetry T is tried on the large-group tiles
 * of the components its pairs start from: T p_i is looked up in a grid of the centroids of the
 * large-group tiles, and a tile j of i's class there joins T as the pair (i, j) when the mapping
 * generates that pair (the reference mapping only maps inside a reference, onto its second
 * copy and between references; all-pairs every pair) and T supports it exactly as a cluster's
 * pair (tsr_ls_pair_supported: centroids within τ_i + τ_j, and T within the same bound of one
 * of the pair's |G| maps on the tile's points). The cost is O(local symmetries × large-group
 * tiles) grid lookups, the same as the continuous join (local_symmetries.c), instead of |G|
 * points per pair in Γ. */
#include <math.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "tessera/scene.h"
#include "util.h"

static int pair_less(const uint32_t a[2], const uint32_t b[2]) { return a[0] != b[0] ? a[0] < b[0] : a[1] < b[1]; }

static int pair_cmp(const void *x, const void *y) {
  const uint32_t *a = x, *b = y;
  return pair_less(a, b) ? -1 : pair_less(b, a);
}

/* Whether the mapping generates the pair of components (ci, cj) (cc NULL: all-pairs, every pair). */
static int mapped(const tsr_component_classes *cc, uint32_t ci, uint32_t cj) {
  if (!cc) return 1;
  int ref_i = cc->ref[ci] == ci, ref_j = cc->ref[cj] == cj;
  if (!ref_i) return 0;
  return ci == cj || cj == cc->second[ci] || (ref_j && ci != cj);
}

static int has_pair(const tsr_local_symmetry *ls, size_t n_sorted, uint32_t i, uint32_t j) {
  size_t lo = 0, hi = n_sorted;
  const uint32_t key[2] = {i, j};
  while (lo < hi) { /* pairs are sorted */
    size_t mid = (lo + hi) / 2;
    if (pair_less(ls->pairs[mid], key)) lo = mid + 1;
    else hi = mid;
  }
  return lo < n_sorted && ls->pairs[lo][0] == i && ls->pairs[lo][1] == j;
}

tsr_status tsr_ls_join_large_groups(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_component_classes *cc,
                                    const uint32_t *component, tsr_local_symmetries *out, tsr_error *err) {
  size_t nt = tiles->n_tiles, m = 0;
  if (!out->n || !nt) return TSR_OK;
  uint8_t *large = tsr_calloc_array(nt + 1, 1);
  if (!large) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the large-group join");
  double cell = 0;
  for (size_t k = 0; k < nt; ++k) {
    const tsr_symmetry *G = &in->class_group[in->tiles[k].cls];
    if (G->continuous || G->n_elements <= TSR_LARGE_GROUP_ORDER || !(tiles->info[k].area > 0)) continue;
    large[k] = 1, ++m;
    double t = 2 * tsr_ls_tile_tolerance(tiles, in, (uint32_t)k); /* τ_i + τ_j for one class */
    if (t > cell) cell = t;
  }
  if (!m || !(cell > 0)) {
    free(large);
    return TSR_OK;
  }
  /* the grid's keys hold 2^20 cells each side of 0 per axis: a cell too small for the
   * coordinates would clamp every far tile into one boundary cell */
  double reach = 0;
  for (size_t k = 0; k < nt; ++k)
    if (large[k])
      for (int d = 0; d < 3; ++d) reach = fmax(reach, fabs(in->tiles[k].t[d]));
  cell = fmax(cell, reach / (1 << 19));
  tsr_ls_cell_entry *grid = tsr_alloc_array(m, sizeof *grid);
  uint32_t *list = tsr_alloc_array(m, sizeof(uint32_t));
  if (!grid || !list) {
    free(large), free(grid), free(list);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the large-group join");
  }
  size_t n = 0;
  for (size_t k = 0; k < nt; ++k)
    if (large[k]) grid[n].key = tsr_ls_cell_key(in->tiles[k].t, cell), grid[n].item = (uint32_t)k, list[n++] = (uint32_t)k;
  qsort(grid, m, sizeof *grid, tsr_ls_cell_cmp);
  /* with a reference mapping a symmetry's maps are between the references and their copies,
   * not the whole scene's: its candidates are the large-group tiles of the components its pairs
   * start from (per-component lists, as the continuous join has them) */
  size_t n_comp = cc ? cc->n_components : 0;
  size_t *comp_off = cc ? tsr_calloc_array(n_comp + 2, sizeof(size_t)) : NULL;
  uint32_t *comp_list = cc ? tsr_alloc_array(m, sizeof(uint32_t)) : NULL, *cand = cc ? tsr_alloc_array(m, sizeof(uint32_t)) : NULL;
  uint32_t *mark = cc ? tsr_calloc_array(n_comp + 1, sizeof(uint32_t)) : NULL;
  if (cc && (!comp_off || !comp_list || !cand || !mark)) {
    free(large), free(grid), free(list), free(comp_off), free(comp_list), free(cand), free(mark);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the large-group join");
  }
  if (cc) {
    for (size_t a = 0; a < m; ++a) ++comp_off[component[list[a]] + 2];
    for (size_t c = 0; c < n_comp; ++c) comp_off[c + 2] += comp_off[c + 1];
    for (size_t a = 0; a < m; ++a) comp_list[comp_off[component[list[a]] + 1]++] = list[a]; /* tile order kept */
  }
  tsr_status st = TSR_OK;
  for (size_t s = 0; s < out->n && !st; ++s) {
    tsr_local_symmetry *ls = &out->items[s];
    size_t n_old = ls->n_pairs, cap = n_old, n_cand = m;
    const uint32_t *candidates = list;
    if (cc) {
      n_cand = 0;
      for (size_t p = 0; p < n_old; ++p) {
        uint32_t c = component[ls->pairs[p][0]];
        if (mark[c] == s + 1) continue;
        mark[c] = (uint32_t)(s + 1);
        for (size_t q = comp_off[c]; q < comp_off[c + 1]; ++q) cand[n_cand++] = comp_list[q];
      }
      candidates = cand;
    }
    for (size_t a = 0; a < n_cand && !st; ++a) {
      uint32_t i = candidates[a];
      double q[3];
      for (int r = 0; r < 3; ++r)
        q[r] = ls->rotation[3 * r] * in->tiles[i].t[0] + ls->rotation[3 * r + 1] * in->tiles[i].t[1] +
               ls->rotation[3 * r + 2] * in->tiles[i].t[2] + ls->translation[r];
      size_t begin[27], end[27];
      tsr_ls_cell_ranges(grid, m, q, cell, begin, end);
      for (int rg = 0; rg < 27 && !st; ++rg)
        for (size_t g = begin[rg]; g < end[rg] && !st; ++g) {
          uint32_t j = grid[g].item;
          if (j == i || in->tiles[j].cls != in->tiles[i].cls || !mapped(cc, component[i], component[j])) continue;
          /* (i, j) is met once here: each candidate i once (one component each), each j in one cell */
          if (has_pair(ls, n_old, i, j) || !tsr_ls_pair_supported(tiles, in, ls->rotation, ls->translation, i, j)) continue;
          if (tsr_grow((void **)&ls->pairs, &cap, ls->n_pairs + 1, sizeof *ls->pairs)) {
            st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the large-group join");
            break;
          }
          ls->pairs[ls->n_pairs][0] = i, ls->pairs[ls->n_pairs][1] = j;
          ++ls->n_pairs;
        }
    }
    if (ls->n_pairs > n_old) qsort(ls->pairs, ls->n_pairs, sizeof *ls->pairs, pair_cmp);
  }
  free(large), free(grid), free(list), free(comp_off), free(comp_list), free(cand), free(mark);
  return st;
}
