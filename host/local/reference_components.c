/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Congruence classes of the components CC_i of the reduced graph (thesis §8.3.5, extended).
 *
 * The thesis maps CC_i ⇝ CC_j for j >= i, which still maps every pair of congruent tiles once
 * (and so grows as the square of the class sizes: 13.5 M mappings for LBXStudio). Most
 * components of a scene with repeated objects are copies of one another: the chairs of a
 * room, its tables with their chairs. A map between tiles of two components says nothing that
 * the same map between the components' references does not, once the components' own
 * congruences are known (reference_mapping in transform_space.c). This file finds them.
 *
 * Components are bucketed by a signature that congruent components share (tile count, the
 * multiset of the tiles' verified classes, the multiset of the labels of their kept edges, both
 * hashed additively so that no order enters), then, in each bucket in component order, every
 * component not yet placed becomes a reference and every later unplaced one is matched against
 * it: an anchor tile of the reference with the smallest finite group, each tile b of its class
 * in the candidate and each element G of the group give S = M_b G M_a^T (Property 4), accepted
 * when S carries every tile of the reference onto a distinct congruent tile of the candidate
 * (tsr_tile_matcher_image: centroid and pose points within the tolerance) and, refitted to the
 * centroids, every pair passes the tile-level test of a local symmetry's supporting pairs
 * (copy_map_exact; else the conjugation of local_symmetries.c does not hold). A one-tile component
 * with a continuous group matches any other one-tile component of its class (its class map);
 * larger components made only of continuous tiles are left as their own references (correct,
 * only less reduced). The cost is linear in the tiles for copies that match their bucket's
 * first reference. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_symmetries_internal.h"
#include "tile_matcher.h"
#include "sym_group.h"
#include "util.h"

static uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

typedef struct {
  uint64_t h1, h2;
  uint32_t k, comp;
} signature;

static int sig_cmp(const void *x, const void *y) {
  const signature *a = x, *b = y;
  if (a->k != b->k) return a->k < b->k ? -1 : 1;
  if (a->h1 != b->h1) return a->h1 < b->h1 ? -1 : 1;
  if (a->h2 != b->h2) return a->h2 < b->h2 ? -1 : 1;
  return a->comp < b->comp ? -1 : a->comp > b->comp;
}

void tsr_component_classes_free(tsr_component_classes *c) {
  if (!c) return;
  free(c->comp_off), free(c->comp_tiles), free(c->ref), free(c->second), free(c->corr), free(c->rot), free(c->trans);
  memset(c, 0, sizeof *c);
}

static void mat_mul_bt(const double A[9], const double B[9], double C[9]) { /* A B^T */
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
}

/* Tries S = (R, t) on reference component r onto candidate component c; on success writes the
 * correspondence into img (reference order) and returns 1. used: scratch flags, left clear. */
static int try_component_map(const tsr_tile_matcher *pc, const tsr_component_classes *cc, uint32_t r, uint32_t c,
                             uint32_t anchor, const double R[9], const double t[3], uint8_t *used, uint32_t *img) {
  size_t k = cc->comp_off[r + 1] - cc->comp_off[r], q;
  const uint32_t *mem = cc->comp_tiles + cc->comp_off[r];
  const double *ca = pc->centroid + 3 * (size_t)anchor;
  for (q = 0; q < k; ++q) {
    const double *cx = pc->centroid + 3 * (size_t)mem[q];
    double lever = sqrt(tsr_sq(cx[0] - ca[0]) + tsr_sq(cx[1] - ca[1]) + tsr_sq(cx[2] - ca[2]));
    uint32_t y = tsr_tile_matcher_image(pc, R, t, mem[q], lever, used);
    if (y == UINT32_MAX || cc->comp[y] != c) break;
    used[y] = 1;
    img[q] = y;
  }
  for (size_t s = 0; s < q; ++s) used[img[s]] = 0;
  return q == k;
}

/* The copy map as the local-symmetry stage sees it: (R, t) refitted to the k centroid pairs
 * (x, img x) and accepted only when every pair passes the clusters' tile-level test
 * (tsr_ls_pair_supported) and the pair's own maps in Γ (M_y G M_x^T, from the tiles' frames)
 * are within max_gap of R (tsr_ls_pair_rotation_gap). The conjugation argument of
 * local_symmetries.c needs S_c to carry the tiles' frames, not only their centroids: the
 * points of C ⇝ C' in Γ are those of R ⇝ R' conjugated only up to that gap, and mean shift
 * splits what differs by its bandwidth. tsr_tile_matcher_image alone accepts more (its tolerance
 * grows with the lever from the anchor): on the Conference room four copies whose tiles'
 * frames are off by 4e-5 to 1e-3 (nearly symmetric tiles, or halves of a part turned against
 * each other) while the others are within 1.5e-5; those copies are not one local symmetry of
 * the all-pairs mapping either. Rejected copies become references of their own: correct, only
 * less reduced. 1 and (R, t) replaced on success. */
static int copy_map_exact(const tsr_tiles *tiles, const tsr_instancing *in, const uint32_t *mem, const uint32_t *img,
                          size_t k, double max_gap, double R[9], double t[3], double (*a)[3], double (*b)[3],
                          uint8_t *use) {
  for (size_t q = 0; q < k; ++q) {
    memcpy(a[q], in->tiles[mem[q]].t, sizeof a[q]);
    memcpy(b[q], in->tiles[img[q]].t, sizeof b[q]);
    use[q] = 1;
  }
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  double K[9], u[3];
  memcpy(K, R, sizeof K), memcpy(u, t, sizeof u);
  if (k > 1) tsr_ls_fit_map((const double(*)[3])a, (const double(*)[3])b, use, k, det > 0 ? 1 : -1, K, u);
  for (int pass = 0; pass < 2; ++pass) { /* the refit, else the anchor's map */
    const double *Kp = pass ? R : K, *up = pass ? t : u;
    size_t q = 0;
    while (q < k && tsr_ls_pair_supported(tiles, in, Kp, up, mem[q], img[q]) &&
           (in->class_group[in->tiles[mem[q]].cls].continuous || tsr_ls_pair_rotation_gap(in, Kp, mem[q], img[q]) <= max_gap))
      ++q;
    if (q == k) {
      if (!pass) memcpy(R, K, sizeof K), memcpy(t, u, sizeof u);
      return 1;
    }
  }
  return 0;
}

tsr_status tsr_component_classes_compute(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                         const tsr_edge_labels *labels, tsr_component_classes *out, tsr_error *err) {
  memset(out, 0, sizeof *out);
  size_t nt = tiles->n_tiles, nc = labels->n_components;
  out->n_tiles = nt, out->n_components = nc, out->comp = labels->component;
  tsr_tile_matcher pc;
  tsr_status st = tsr_tile_matcher_init(&pc, tiles, in, NULL, 4, err);
  if (st) return st;
  out->comp_off = tsr_calloc_array(nc + 2, sizeof(size_t));
  out->comp_tiles = tsr_alloc_array(nt + 1, sizeof(uint32_t));
  out->ref = tsr_alloc_array(nc + 1, sizeof(uint32_t));
  out->second = tsr_alloc_array(nc + 1, sizeof(uint32_t));
  out->corr = tsr_alloc_array(nt + 1, sizeof(uint32_t));
  out->rot = tsr_alloc_array(nc + 1, sizeof *out->rot);
  out->trans = tsr_alloc_array(nc + 1, sizeof *out->trans);
  signature *sig = tsr_calloc_array(nc + 1, sizeof *sig);
  uint8_t *used = tsr_calloc_array(nt + 1, 1);
  uint32_t *img = tsr_alloc_array(nt + 1, sizeof(uint32_t));
  double(*fa)[3] = tsr_alloc_array(nt + 1, sizeof *fa), (*fb)[3] = tsr_alloc_array(nt + 1, sizeof *fb);
  uint8_t *fuse = tsr_alloc_array(nt + 1, 1);
  if (!out->comp_off || !out->comp_tiles || !out->ref || !out->second || !out->corr || !out->rot || !out->trans || !sig ||
      !used || !img || !fa || !fb || !fuse) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the classes of %zu components", nc);
    goto done;
  }
  for (size_t x = 0; x < nt; ++x) out->comp_off[labels->component[x] + 1]++;
  for (size_t c = 0; c < nc; ++c) out->comp_off[c + 1] += out->comp_off[c];
  {
    size_t *fill = tsr_alloc_array(nc + 1, sizeof(size_t));
    if (!fill) {
      st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the classes of %zu components", nc);
      goto done;
    }
    memcpy(fill, out->comp_off, nc * sizeof(size_t));
    for (size_t x = 0; x < nt; ++x) out->comp_tiles[fill[labels->component[x]]++] = (uint32_t)x; /* tile order */
    free(fill);
  }
  /* a quarter of the mean shift's rotation bandwidth eps_q (as a Frobenius distance, √2 θ) */
  double max_gap = 0;
  {
    tsr_meanshift_options mo;
    st = tsr_meanshift_options_from_scene(tsr_ls_frame_epsilon(tiles, in, in->tolerance), tiles->diagonal > 0 ? tiles->diagonal : 1,
                                          &mo, err);
    if (st) goto done;
    max_gap = 0.25 * sqrt(2.0) * mo.bandwidth / sqrt(mo.mu_q);
  }
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (size_t c = 0; c < nc; ++c) {
    sig[c].comp = (uint32_t)c;
    sig[c].k = (uint32_t)(out->comp_off[c + 1] - out->comp_off[c]);
    out->ref[c] = UINT32_MAX, out->second[c] = UINT32_MAX;
    memcpy(out->rot[c], I, sizeof I);
    memset(out->trans[c], 0, sizeof out->trans[c]);
  }
  for (size_t x = 0; x < nt; ++x) {
    sig[labels->component[x]].h1 += mix64(in->tiles[x].cls);
    out->corr[x] = (uint32_t)x;
  }
  for (size_t e = 0; e < g->n_edges; ++e)
    if (labels->kept[e]) sig[labels->component[g->edges[e][0]]].h2 += mix64((uint64_t)labels->label[e] + 0x100000000ull);
  qsort(sig, nc, sizeof *sig, sig_cmp);
  for (size_t s = 0; s < nc;) {
    size_t e = s;
    while (e < nc && sig[e].k == sig[s].k && sig[e].h1 == sig[s].h1 && sig[e].h2 == sig[s].h2) ++e;
    for (size_t a = s; a < e; ++a) {
      uint32_t r = sig[a].comp;
      if (out->ref[r] != UINT32_MAX) continue;
      out->ref[r] = r; /* a new class: the lowest unplaced component of the bucket */
      ++out->n_classes;
      size_t k = sig[a].k;
      const uint32_t *mem = out->comp_tiles + out->comp_off[r];
      uint32_t anchor = UINT32_MAX;
      for (size_t q = 0; q < k; ++q) {
        uint32_t x = mem[q], kx = pc.cls[x];
        if (!pc.finite_anchor[kx]) continue;
        if (anchor == UINT32_MAX || pc.class_order[kx] < pc.class_order[pc.cls[anchor]]) anchor = x;
      }
      if (anchor == UINT32_MAX && k > 1) continue; /* continuous tiles only: its own class */
      for (size_t b = a + 1; b < e; ++b) {
        uint32_t c = sig[b].comp;
        if (out->ref[c] != UINT32_MAX) continue;
        const uint32_t *cm = out->comp_tiles + out->comp_off[c];
        int found = 0;
        double R[9], t[3];
        if (anchor == UINT32_MAX) { /* one continuous tile: its class map */
          uint32_t x = mem[0], y = cm[0];
          if (pc.cls[x] != pc.cls[y]) continue;
          mat_mul_bt(in->tiles[y].class_M, in->tiles[x].class_M, R);
          for (int d = 0; d < 3; ++d)
            t[d] = in->tiles[y].t[d] - (R[3 * d] * in->tiles[x].t[0] + R[3 * d + 1] * in->tiles[x].t[1] +
                                        R[3 * d + 2] * in->tiles[x].t[2]);
          img[0] = y;
          found = 1;
        } else {
          const tsr_symmetry *gr = &in->class_group[pc.cls[anchor]];
          const double *Ma = in->tiles[anchor].class_M;
          for (size_t q = 0; q < k && !found; ++q) {
            uint32_t bt = cm[q];
            if (pc.cls[bt] != pc.cls[anchor]) continue;
            for (size_t el = 0; el < gr->n_elements && !found; ++el) {
              double MG[9], v[3];
              tsr_sym_mul(in->tiles[bt].class_M, gr->elements[el].matrix, MG);
              mat_mul_bt(MG, Ma, R);
              for (int d = 0; d < 3; ++d)
                v[d] = R[3 * d] * in->tiles[anchor].t[0] + R[3 * d + 1] * in->tiles[anchor].t[1] +
                       R[3 * d + 2] * in->tiles[anchor].t[2];
              for (int d = 0; d < 3; ++d) t[d] = in->tiles[bt].t[d] - v[d];
              ++out->n_map_tests;
              found = try_component_map(&pc, out, r, c, anchor, R, t, used, img) &&
                      copy_map_exact(tiles, in, mem, img, k, max_gap, R, t, fa, fb, fuse);
            }
          }
        }
        if (!found) continue;
        out->ref[c] = r;
        if (out->second[r] == UINT32_MAX || c < out->second[r]) out->second[r] = c;
        memcpy(out->rot[c], R, sizeof R);
        memcpy(out->trans[c], t, sizeof t);
        for (size_t q = 0; q < k; ++q) out->corr[img[q]] = mem[q];
      }
    }
    s = e;
  }
done:
  free(sig), free(used), free(img), free(fa), free(fb), free(fuse);
  tsr_tile_matcher_free(&pc);
  if (st) tsr_component_classes_free(out);
  return st;
}
