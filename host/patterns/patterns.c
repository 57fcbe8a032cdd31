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

/* What the steps of tsr_patterns_finish share: the candidates, the positions of the σ-frequent
 * ones in size order, and the sub-patterns of each. */
typedef struct finish_ctx {
  tsr_pattern *cand;
  size_t n, n_tiles;
  uint32_t *keep; /* keep[0..m): the σ-frequent candidates, by size then sorted reference */
  size_t m;
  size_t *ref_off; /* each candidate's sorted reference at sref + ref_off[i] */
  uint32_t *sref;
  uint32_t *stamp; /* per tile: the last pattern position + 1 whose reference holds it */
  uint32_t **sub;  /* sub[b][0..n_sub[b]): positions a < b whose pattern lies inside b's, increasing */
  size_t *n_sub;
  uint8_t *closed, *maximal;
  uint32_t *pos; /* position -> index in the output, UINT32_MAX when not listed */
  tsr_error *err;
} finish_ctx;

/* The σ-frequent candidates (the others are freed) in size order, with sorted references. */
static tsr_status keep_frequent(finish_ctx *f, int sigma) {
  size_t total = 0;
  for (size_t i = 0; i < f->n; ++i) {
    f->ref_off[i] = total;
    memcpy(f->sref + total, f->cand[i].tiles, f->cand[i].n_tiles * sizeof *f->sref);
    qsort(f->sref + total, f->cand[i].n_tiles, sizeof *f->sref, cmp_u32);
    total += f->cand[i].n_tiles;
    if (f->cand[i].frequency >= (size_t)sigma) f->keep[f->m++] = (uint32_t)i;
    else tsr_pattern_free_one(&f->cand[i]);
  }
  pattern_order order = {f->cand, f->sref, f->ref_off};
  qsort_r(f->keep, f->m, sizeof *f->keep, pattern_cmp, &order);
  f->sub = calloc(f->m + 1, sizeof *f->sub);
  f->n_sub = calloc(f->m + 1, sizeof *f->n_sub);
  if (!f->sub || !f->n_sub) return tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
  return TSR_OK;
}

/* The instances of the kept patterns indexed by their lowest tile (CSR: low[low_off[x] ..
 * low_off[x + 1]) for tile x; low_off has n_tiles + 2 entries, zeroed). */
static void index_by_lowest_tile(const finish_ctx *f, size_t *low_off, low_entry *low) {
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t a = 0; a < f->m; ++a) {
      const tsr_pattern *P1 = &f->cand[f->keep[a]];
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
      for (size_t x = 0; x < f->n_tiles; ++x) low_off[x + 2] += low_off[x + 1];
  }
}

/* sub[b]: the positions a whose pattern has an instance inside the reference of b's. */
static tsr_status sub_patterns_of(finish_ctx *f, size_t b, const size_t *low_off, const low_entry *low,
                                  uint32_t *amark) {
  tsr_status st = TSR_OK;
  const tsr_pattern *P2 = &f->cand[f->keep[b]];
  uint32_t mark = (uint32_t)b + 1;
  for (size_t q = 0; q < P2->n_tiles; ++q) f->stamp[P2->tiles[q]] = mark;
  size_t cap = 0;
  uint64_t sig = tile_signature(P2->tiles, P2->n_tiles);
  for (size_t q = 0; q < P2->n_tiles && !st; ++q) {
    uint32_t x = P2->tiles[q];
    for (size_t e = low_off[x]; e < low_off[x + 1]; ++e) {
      const low_entry *le = &low[e];
      if (le->k >= P2->n_tiles || (le->sig & ~sig) || amark[le->a] == mark) continue;
      uint32_t a = le->a, r = le->r;
      const tsr_pattern *P1 = &f->cand[f->keep[a]];
      size_t t = 0;
      while (t < P1->n_tiles && f->stamp[P1->tiles[(size_t)r * P1->n_tiles + t]] == mark) ++t;
      if (t < P1->n_tiles) continue;
      amark[a] = mark;
      if (f->n_sub[b] == cap) {
        cap = cap ? 2 * cap : 8;
        uint32_t *sb = realloc(f->sub[b], cap * sizeof *sb);
        if (!sb) {
          st = tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
          break;
        }
        f->sub[b] = sb;
      }
      f->sub[b][f->n_sub[b]++] = a;
    }
  }
  if (f->n_sub[b]) qsort(f->sub[b], f->n_sub[b], sizeof *f->sub[b], cmp_u32); /* increasing */
  return st;
}

/* inclusions: P (position a) inside P' (position b > a, larger): some instance of P lies inside
   the reference of P'. Such an instance has its lowest tile in the reference, so the instances
   are indexed by their lowest tile and only those under the reference's tiles are tried. */
static tsr_status find_inclusions(finish_ctx *f) {
  tsr_status st = TSR_OK;
  size_t *low_off = calloc(f->n_tiles + 2, sizeof *low_off);
  size_t n_inst = 0;
  for (size_t a = 0; a < f->m; ++a) n_inst += f->cand[f->keep[a]].n_instances;
  low_entry *low = malloc((n_inst + 1) * sizeof *low);
  uint32_t *amark = calloc(f->m + 1, sizeof *amark);
  if (!low_off || !low || !amark) st = tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
  if (!st) index_by_lowest_tile(f, low_off, low);
  for (size_t b = 0; b < f->m && !st; ++b) st = sub_patterns_of(f, b, low_off, low, amark);
  free(low_off);
  free(low);
  free(amark);
  return st;
}

/* closed and maximal: a pattern inside another is not maximal, and not closed when their
 * frequencies agree. */
static tsr_status mark_closed_maximal(finish_ctx *f) {
  f->closed = malloc(f->m + 1);
  f->maximal = malloc(f->m + 1);
  if (!f->closed || !f->maximal) return tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
  memset(f->closed, 1, f->m + 1);
  memset(f->maximal, 1, f->m + 1);
  for (size_t b = 0; b < f->m; ++b)
    for (size_t s = 0; s < f->n_sub[b]; ++s) {
      uint32_t a = f->sub[b][s];
      f->maximal[a] = 0;
      if (f->cand[f->keep[a]].frequency == f->cand[f->keep[b]].frequency) f->closed[a] = 0;
    }
  return TSR_OK;
}

/* direct sub-patterns among the listed ones: a listed sub-pattern a of b such that no listed
   c with a ⊂ c ⊂ b (their output indices into P->includes). */
static tsr_status direct_inclusions(finish_ctx *f, size_t b, tsr_pattern *P) {
  uint32_t *inc = malloc((f->n_sub[b] + 1) * sizeof *inc);
  if (!inc) return tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
  /* a is not direct when a listed c of b's holds it; the largest c are tried first (they
     hold most), and only those larger than a can */
  size_t ni = 0;
  for (size_t s = 0; s < f->n_sub[b]; ++s) {
    uint32_t a = f->sub[b][s];
    if (f->pos[a] == UINT32_MAX) continue;
    int direct = 1;
    for (size_t u = f->n_sub[b]; u-- > 0 && direct;) {
      uint32_t c2 = f->sub[b][u];
      if (f->cand[f->keep[c2]].n_tiles <= f->cand[f->keep[a]].n_tiles) break; /* positions follow sizes */
      if (f->pos[c2] == UINT32_MAX || !f->n_sub[c2]) continue;
      if (bsearch(&a, f->sub[c2], f->n_sub[c2], sizeof a, cmp_u32)) direct = 0;
    }
    if (direct) inc[ni++] = f->pos[a];
  }
  P->includes = inc;
  P->n_includes = ni;
  return TSR_OK;
}

/* output: the counts, each listed pattern's place and its direct inclusions. */
static tsr_status list_patterns(finish_ctx *f, const tsr_pattern_options *o, tsr_patterns *out, size_t *n_out) {
  tsr_status st = TSR_OK;
  f->pos = malloc((f->m + 1) * sizeof *f->pos);
  out->items = calloc(f->m + 1, sizeof *out->items);
  if (!f->pos || !out->items) return tsr_error_set(f->err, TSR_ERR_MEMORY, "patterns: out of memory");
  for (size_t b = 0; b < f->m; ++b) {
    out->n_frequent++;
    out->n_closed += f->closed[b];
    out->n_maximal += f->maximal[b];
    f->pos[b] = UINT32_MAX;
    if (o->closed_only && !f->closed[b]) continue;
    f->pos[b] = (uint32_t)(*n_out)++;
  }
  for (size_t b = 0; b < f->m && !st; ++b) {
    tsr_pattern *P = &f->cand[f->keep[b]];
    P->closed = f->closed[b];
    P->maximal = f->maximal[b];
    if (!P->exact_frequency) out->n_inexact++;
    if (f->pos[b] == UINT32_MAX) continue;
    st = direct_inclusions(f, b, P);
  }
  return st;
}

tsr_status tsr_patterns_finish(tsr_pattern *cand, size_t n, const tsr_pattern_options *o, int frequencies_known,
                               tsr_patterns *out, tsr_error *err) {
  tsr_status st = TSR_OK;
  int sigma = o->sigma > 0 ? o->sigma : 2;
  tsr_mis_options mis = o->mis;
  if (!mis.exact_max_vertices && !(mis.exact_time_budget_s > 0)) tsr_mis_options_default(&mis);
  finish_ctx f = {.cand = cand, .n = n, .err = err};
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < cand[i].n_instances * cand[i].n_tiles; ++j)
      if (cand[i].tiles[j] + (size_t)1 > f.n_tiles) f.n_tiles = cand[i].tiles[j] + (size_t)1;
  double t0 = tsr_now();
  if (!frequencies_known)
    for (size_t i = 0; i < n && !st; ++i) st = tsr_pattern_frequency(&cand[i], f.n_tiles, &mis, err);
  double t1 = tsr_now();
  f.keep = malloc((n + 1) * sizeof *f.keep);
  f.ref_off = malloc((n + 1) * sizeof *f.ref_off);
  size_t total = 0;
  for (size_t i = 0; i < n; ++i) total += cand[i].n_tiles;
  f.sref = malloc((total + 1) * sizeof *f.sref);
  f.stamp = calloc(f.n_tiles + 1, sizeof *f.stamp);
  if (!st && (!f.keep || !f.ref_off || !f.sref || !f.stamp)) st = tsr_error_set(err, TSR_ERR_MEMORY, "patterns: out of memory");
  if (!st) st = keep_frequent(&f, sigma);
  if (!st) st = find_inclusions(&f);
  /* closed, maximal, direct inclusions */
  if (!st) st = mark_closed_maximal(&f);
  size_t n_out = 0;
  if (!st) st = list_patterns(&f, o, out, &n_out);
  size_t m = f.m;
  if (!st) {
    for (size_t b = 0; b < m; ++b) {
      if (f.pos[b] != UINT32_MAX) out->items[f.pos[b]] = cand[f.keep[b]];
      else tsr_pattern_free_one(&cand[f.keep[b]]);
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
  if (f.sub)
    for (size_t b = 0; b < m; ++b) free(f.sub[b]);
  free(f.sub);
  free(f.n_sub);
  free(f.closed);
  free(f.maximal);
  free(f.pos);
  free(f.keep);
  free(f.ref_off);
  free(f.sref);
  free(f.stamp);
  free(cand);
  return st;
}
