/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Frequencies, the pattern graph and closed patterns (thesis §8.1.2, §8.2.1, §8.3.4 "Filtering
 * frequent closed patterns", Algorithm 5).
 *
 * Frequency (Definition 13): the size of a maximum independent set of the overlap graph of the
 * instances (one vertex per instance, an edge where two share a tile), through
 * tessera/independent_set.h (exact within its budget, greedy beyond; the flag is kept).
 * Pattern graph: P ⊂ P' iff an instance of P lies inside the reference instance of P' (§8.1.2),
 * reduced to its direct inclusions, under a root of frequency 1 for the whole scene. Algorithm 5
 * deletes a child whose frequency equals its parent's; on the reduced graph with frequencies that
 * never grow along inclusions this is: P is closed iff no σ-frequent P' ⊃ P has Freq(P') =
 * Freq(P) (Definition 18), which is what is computed. Maximal (Definition 17): no σ-frequent
 * pattern contains it. */
#include <stdlib.h>
#include <string.h>

#include "patterns_internal.h"
#include "util.h"

void tsr_pattern_free_one(tsr_pattern *p) {
  free(p->tiles);
  free(p->rotation);
  free(p->translation);
  free(p->includes);
  memset(p, 0, sizeof *p);
}

void tsr_patterns_free(tsr_patterns *p) {
  if (!p) return;
  for (size_t i = 0; i < p->n; ++i) tsr_pattern_free_one(&p->items[i]);
  free(p->items);
  memset(p, 0, sizeof *p);
}

tsr_status tsr_patterns_of_classes(const tsr_tile_matcher *c, tsr_pattern **out, size_t *n, tsr_error *err) {
  *out = NULL;
  *n = 0;
  tsr_pattern *p = calloc(c->n_classes + 1, sizeof *p);
  if (!p) return tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  for (size_t k = 0; k < c->n_classes; ++k) {
    size_t m = c->class_off[k + 1] - c->class_off[k];
    p[k].n_tiles = 1;
    p[k].n_instances = m;
    p[k].tiles = malloc((m + 1) * sizeof(uint32_t));
    p[k].rotation = malloc((m + 1) * sizeof *p[k].rotation);
    p[k].translation = malloc((m + 1) * sizeof *p[k].translation);
    if (!p[k].tiles || !p[k].rotation || !p[k].translation) {
      for (size_t q = 0; q <= k; ++q) tsr_pattern_free_one(&p[q]);
      free(p);
      return tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
    }
    uint32_t a = c->class_tiles[c->class_off[k]];
    const double *Ma = c->in->tiles[a].class_M, *ca = c->centroid + 3 * (size_t)a;
    for (size_t r = 0; r < m; ++r) {
      uint32_t x = c->class_tiles[c->class_off[k] + r];
      const double *Mx = c->in->tiles[x].class_M;
      double *R = p[k].rotation[r], *t = p[k].translation[r];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R[3 * i + j] = Mx[3 * i] * Ma[3 * j] + Mx[3 * i + 1] * Ma[3 * j + 1] + Mx[3 * i + 2] * Ma[3 * j + 2];
      for (int i = 0; i < 3; ++i) t[i] = c->centroid[3 * (size_t)x + i] - (R[3 * i] * ca[0] + R[3 * i + 1] * ca[1] + R[3 * i + 2] * ca[2]);
      p[k].tiles[r] = x;
    }
  }
  *out = p;
  *n = c->n_classes;
  return TSR_OK;
}

tsr_status tsr_pattern_frequency(tsr_pattern *p, size_t n_tiles, const tsr_mis_options *mis, tsr_error *err) {
  size_t m = p->n_instances, k = p->n_tiles;
  if (m <= 1 || k == 0) {
    p->frequency = m;
    p->exact_frequency = 1;
    return TSR_OK;
  }
  /* instances per tile, then every pair sharing a tile is an edge */
  size_t *off = calloc(n_tiles + 1, sizeof *off);
  uint32_t *lst = malloc(m * k * sizeof *lst);
  uint32_t *edges = NULL;
  size_t ne = 0, ce = 0;
  tsr_status st = TSR_OK;
  if (!off || !lst) goto nomem;
  for (size_t i = 0; i < m * k; ++i) off[p->tiles[i] + 1]++;
  for (size_t x = 0; x < n_tiles; ++x) off[x + 1] += off[x];
  {
    size_t *fill = calloc(n_tiles + 1, sizeof *fill);
    if (!fill) goto nomem;
    for (size_t r = 0; r < m; ++r)
      for (size_t q = 0; q < k; ++q) {
        uint32_t x = p->tiles[r * k + q];
        lst[off[x] + fill[x]++] = (uint32_t)r;
      }
    free(fill);
  }
  for (size_t x = 0; x < n_tiles; ++x)
    for (size_t a = off[x]; a < off[x + 1]; ++a)
      for (size_t b = a + 1; b < off[x + 1]; ++b) {
        if (ne == ce) {
          ce = ce ? 2 * ce : 256;
          uint32_t *e = realloc(edges, 2 * ce * sizeof *e);
          if (!e) goto nomem;
          edges = e;
        }
        edges[2 * ne] = lst[a];
        edges[2 * ne + 1] = lst[b];
        ++ne;
      }
  {
    tsr_mis_graph *g = NULL;
    st = tsr_mis_graph_create(m, edges, ne, NULL, &g, err);
    if (!st) {
      tsr_mis_result res = {0};
      st = tsr_mis_solve(g, mis, &res, err);
      if (!st) {
        p->frequency = res.count;
        p->exact_frequency = res.exact;
      }
      tsr_mis_result_free(&res);
    }
    tsr_mis_graph_destroy(g);
  }
  free(off);
  free(lst);
  free(edges);
  return st;
nomem:
  free(off);
  free(lst);
  free(edges);
  return tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory for an overlap graph");
}

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return x < y ? -1 : x > y;
}

/* order: by size, then by the sorted reference */
typedef struct pattern_order {
  const tsr_pattern *items;
  const uint32_t *sorted_ref; /* each pattern's reference sorted, at ref_off[pattern] */
  const size_t *ref_off;
} pattern_order;
static int pattern_cmp(const void *x, const void *y, void *ctx) {
  const pattern_order *o = ctx;
  uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
  const tsr_pattern *p = &o->items[a], *q = &o->items[b];
  if (p->n_tiles != q->n_tiles) return p->n_tiles < q->n_tiles ? -1 : 1;
  for (size_t i = 0; i < p->n_tiles; ++i) {
    uint32_t u = o->sorted_ref[o->ref_off[a] + i], v = o->sorted_ref[o->ref_off[b] + i];
    if (u != v) return u < v ? -1 : 1;
  }
  return a < b ? -1 : a > b;
}

/* An instance of the index of tsr_patterns_finish: pattern position, instance, size and a 64-bit
   signature of its tiles (a set inside another has its bits among the other's). */
typedef struct low_entry {
  uint32_t a, r, k;
  uint64_t sig;
} low_entry;

static uint64_t tile_signature(const uint32_t *t, size_t k) {
  uint64_t s = 0;
  for (size_t i = 0; i < k; ++i) s |= (uint64_t)1 << ((t[i] * 2654435761u) >> 26);
  return s;
}

tsr_status tsr_patterns_finish(tsr_pattern *cand, size_t n, const tsr_pattern_options *o, int frequencies_known,
                               tsr_patterns *out, tsr_error *err) {
  tsr_status st = TSR_OK;
  int sigma = o->sigma > 0 ? o->sigma : 2;
  tsr_mis_options mis = o->mis;
  if (!mis.exact_max_vertices && !(mis.exact_time_budget_s > 0)) tsr_mis_options_default(&mis);
  size_t n_tiles = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < cand[i].n_instances * cand[i].n_tiles; ++j)
      if (cand[i].tiles[j] + (size_t)1 > n_tiles) n_tiles = cand[i].tiles[j] + (size_t)1;
  double t0 = tsr_now();
  if (!frequencies_known)
    for (size_t i = 0; i < n && !st; ++i) st = tsr_pattern_frequency(&cand[i], n_tiles, &mis, err);
  double t1 = tsr_now();
  uint32_t *keep = malloc((n + 1) * sizeof *keep);
  size_t *ref_off = malloc((n + 1) * sizeof *ref_off);
  size_t total = 0;
  for (size_t i = 0; i < n; ++i) total += cand[i].n_tiles;
  uint32_t *sref = malloc((total + 1) * sizeof *sref);
  uint32_t *stamp = calloc(n_tiles + 1, sizeof *stamp);
  uint32_t **sub = NULL;
  size_t *n_sub = NULL;
  if (!st && (!keep || !ref_off || !sref || !stamp)) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  size_t m = 0;
  if (!st) {
    total = 0;
    for (size_t i = 0; i < n; ++i) {
      ref_off[i] = total;
      memcpy(sref + total, cand[i].tiles, cand[i].n_tiles * sizeof *sref);
      qsort(sref + total, cand[i].n_tiles, sizeof *sref, cmp_u32);
      total += cand[i].n_tiles;
      if (cand[i].frequency >= (size_t)sigma) keep[m++] = (uint32_t)i;
      else tsr_pattern_free_one(&cand[i]);
    }
    pattern_order order = {cand, sref, ref_off};
    qsort_r(keep, m, sizeof *keep, pattern_cmp, &order);
    sub = calloc(m + 1, sizeof *sub);
    n_sub = calloc(m + 1, sizeof *n_sub);
    if (!sub || !n_sub) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  }
  /* inclusions: P (position a) inside P' (position b > a, larger): some instance of P lies inside
     the reference of P'. Such an instance has its lowest tile in the reference, so the instances
     are indexed by their lowest tile and only those under the reference's tiles are tried. */
  size_t *low_off = NULL;
  low_entry *low = NULL;
  uint32_t *amark = NULL;
  if (!st) {
    low_off = calloc(n_tiles + 2, sizeof *low_off);
    size_t n_inst = 0;
    for (size_t a = 0; a < m; ++a) n_inst += cand[keep[a]].n_instances;
    low = malloc((n_inst + 1) * sizeof *low);
    amark = calloc(m + 1, sizeof *amark);
    if (!low_off || !low || !amark) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  }
  if (!st) {
    for (int pass = 0; pass < 2; ++pass) {
      for (size_t a = 0; a < m; ++a) {
        const tsr_pattern *P1 = &cand[keep[a]];
        for (size_t r = 0; r < P1->n_instances; ++r) {
          uint32_t lo = UINT32_MAX;
          for (size_t q = 0; q < P1->n_tiles; ++q)
            if (P1->tiles[r * P1->n_tiles + q] < lo) lo = P1->tiles[r * P1->n_tiles + q];
          if (lo == UINT32_MAX) continue;
          if (!pass) low_off[lo + 2]++;
          else {
            low_entry *le = &low[low_off[lo + 1]++];
            le->a = (uint32_t)a;
            le->r = (uint32_t)r;
            le->k = (uint32_t)P1->n_tiles;
            le->sig = tile_signature(P1->tiles + r * P1->n_tiles, P1->n_tiles);
          }
        }
      }
      if (!pass)
        for (size_t x = 0; x < n_tiles; ++x) low_off[x + 2] += low_off[x + 1];
    }
  }
  for (size_t b = 0; b < m && !st; ++b) {
    const tsr_pattern *P2 = &cand[keep[b]];
    uint32_t mark = (uint32_t)b + 1;
    for (size_t q = 0; q < P2->n_tiles; ++q) stamp[P2->tiles[q]] = mark;
    size_t cap = 0;
    uint64_t sig = tile_signature(P2->tiles, P2->n_tiles);
    for (size_t q = 0; q < P2->n_tiles && !st; ++q) {
      uint32_t x = P2->tiles[q];
      for (size_t e = low_off[x]; e < low_off[x + 1]; ++e) {
        const low_entry *le = &low[e];
        if (le->k >= P2->n_tiles || (le->sig & ~sig) || amark[le->a] == mark) continue;
        uint32_t a = le->a, r = le->r;
        const tsr_pattern *P1 = &cand[keep[a]];
        size_t t = 0;
        while (t < P1->n_tiles && stamp[P1->tiles[(size_t)r * P1->n_tiles + t]] == mark) ++t;
        if (t < P1->n_tiles) continue;
        amark[a] = mark;
        if (n_sub[b] == cap) {
          cap = cap ? 2 * cap : 8;
          uint32_t *sb = realloc(sub[b], cap * sizeof *sb);
          if (!sb) {
            st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
            break;
          }
          sub[b] = sb;
        }
        sub[b][n_sub[b]++] = a;
      }
    }
    if (n_sub[b]) qsort(sub[b], n_sub[b], sizeof *sub[b], cmp_u32); /* increasing */
  }
  free(low_off);
  free(low);
  /* closed, maximal, direct inclusions */
  uint8_t *closed = NULL, *maximal = NULL;
  if (!st) {
    closed = malloc(m + 1);
    maximal = malloc(m + 1);
    if (!closed || !maximal) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
    else {
      memset(closed, 1, m + 1);
      memset(maximal, 1, m + 1);
    }
  }
  for (size_t b = 0; b < m && !st; ++b)
    for (size_t s = 0; s < n_sub[b]; ++s) {
      uint32_t a = sub[b][s];
      maximal[a] = 0;
      if (cand[keep[a]].frequency == cand[keep[b]].frequency) closed[a] = 0;
    }
  /* output */
  size_t n_out = 0;
  uint32_t *pos = NULL;
  if (!st) {
    pos = malloc((m + 1) * sizeof *pos);
    out->items = calloc(m + 1, sizeof *out->items);
    if (!pos || !out->items) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  }
  if (!st) {
    for (size_t b = 0; b < m; ++b) {
      out->n_frequent++;
      out->n_closed += closed[b];
      out->n_maximal += maximal[b];
      pos[b] = UINT32_MAX;
      if (o->closed_only && !closed[b]) continue;
      pos[b] = (uint32_t)n_out++;
    }
    for (size_t b = 0; b < m && !st; ++b) {
      tsr_pattern *P = &cand[keep[b]];
      P->closed = closed[b];
      P->maximal = maximal[b];
      if (!P->exact_frequency) out->n_inexact++;
      if (pos[b] == UINT32_MAX) continue;
      /* direct sub-patterns among the listed ones: a listed sub-pattern a of b such that no listed
         c with a ⊂ c ⊂ b */
      uint32_t *inc = malloc((n_sub[b] + 1) * sizeof *inc);
      if (!inc) {
        st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
        break;
      }
      /* a is not direct when a listed c of b's holds it; the largest c are tried first (they
         hold most), and only those larger than a can */
      size_t ni = 0;
      for (size_t s = 0; s < n_sub[b]; ++s) {
        uint32_t a = sub[b][s];
        if (pos[a] == UINT32_MAX) continue;
        int direct = 1;
        for (size_t u = n_sub[b]; u-- > 0 && direct;) {
          uint32_t c2 = sub[b][u];
          if (cand[keep[c2]].n_tiles <= cand[keep[a]].n_tiles) break; /* positions follow sizes */
          if (pos[c2] == UINT32_MAX || !n_sub[c2]) continue;
          if (bsearch(&a, sub[c2], n_sub[c2], sizeof a, cmp_u32)) direct = 0;
        }
        if (direct) inc[ni++] = pos[a];
      }
      P->includes = inc;
      P->n_includes = ni;
    }
  }
  if (!st) {
    for (size_t b = 0; b < m; ++b) {
      if (pos[b] != UINT32_MAX) out->items[pos[b]] = cand[keep[b]];
      else tsr_pattern_free_one(&cand[keep[b]]);
    }
    out->n = n_out;
    out->sigma = sigma;
    out->time_frequency_s = t1 - t0;
    out->time_graph_s = tsr_now() - t1;
  } else {
    for (size_t i = 0; i < n; ++i) tsr_pattern_free_one(&cand[i]); /* idempotent */
    free(out->items);
    memset(out, 0, sizeof *out);
  }
  if (sub)
    for (size_t b = 0; b < m; ++b) free(sub[b]);
  free(sub);
  free(n_sub);
  free(closed);
  free(maximal);
  free(pos);
  free(amark);
  free(keep);
  free(ref_off);
  free(sref);
  free(stamp);
  free(cand);
  return st;
}
