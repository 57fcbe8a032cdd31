/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The lossless check through the hierarchy (thesis ch. 9, Definition 20: every path from the root
 * is one instance), and the placement of every input tile's drawn copy, both as visits of the one
 * walk (tsr_hierarchy_walk, hierarchy_walk.c). The check collects every drawn copy with its
 * composed maps as each file writes them, then measures the copies in parallel and reduces in
 * walk order, so the result does not depend on the thread count. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/hierarchy.h"
#include "util.h"
#include "vec3.h"

enum { MAX_ENC = 8 };

/* one drawn copy: tile `own`'s stored mesh standing for input tile `input`, placed by the path's
 * composed maps as each encoding writes them */
typedef struct {
  uint32_t own, input;
  double A[MAX_ENC][9], b[MAX_ENC][3];
} placed_job;

typedef struct {
  size_t n_enc, n_tiles;
  uint32_t *visits; /* per input tile */
  placed_job *jobs;
  size_t n_jobs, cap_jobs;
  int nomem;
} job_list;

static int collect_job(void *user, const tsr_hierarchy_draw *d) {
  job_list *w = user;
  if (tsr_grow((void **)&w->jobs, &w->cap_jobs, w->n_jobs + 1, sizeof *w->jobs)) return w->nomem = 1, 1;
  placed_job *job = &w->jobs[w->n_jobs++];
  job->own = d->tile, job->input = d->input;
  memcpy(job->A, d->M, w->n_enc * sizeof *d->M), memcpy(job->b, d->t, w->n_enc * sizeof *d->t);
  w->visits[d->input]++;
  return 0;
}

tsr_status tsr_hierarchy_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_hierarchy *h, const tsr_encoding *const *encs, size_t n_enc, double *dev,
                                    size_t *n_reconstructed, size_t *n_drawn, int *covered, tsr_error *err) {
  return tsr_hierarchy_tile_deviations(soup, tiles, in, h, encs, n_enc, dev, NULL, n_reconstructed, n_drawn, covered, err);
}

tsr_status tsr_hierarchy_tile_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                         const tsr_hierarchy *h, const tsr_encoding *const *encs, size_t n_enc, double *dev,
                                         double *per_tile, size_t *n_reconstructed, size_t *n_drawn, int *covered,
                                         tsr_error *err) {
  if (!n_enc || n_enc > MAX_ENC || !h->n_nodes || h->nodes[0].n_tiles != in->n_tiles)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy check: %zu encodings, root of %zu tiles for %zu",
                         n_enc, h->n_nodes ? h->nodes[0].n_tiles : 0, in->n_tiles);
  job_list w = {.n_enc = n_enc, .n_tiles = in->n_tiles};
  w.visits = calloc(in->n_tiles + 1, sizeof(uint32_t));
  if (!w.visits) return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  tsr_status st = tsr_hierarchy_walk(h, encs, n_enc, collect_job, &w, NULL, err);
  if (!st && w.nomem) st = tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  /* the measurements are independent: in parallel, reduced in job order (max and sum: the
   * result does not depend on the thread count) */
  double *job_dev = st ? NULL : tsr_alloc_array(w.n_jobs * MAX_ENC + 1, sizeof(double));
  size_t *job_rebuilt = st ? NULL : tsr_alloc_array(w.n_jobs + 1, sizeof(size_t));
  if (!st && (!job_dev || !job_rebuilt)) st = tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  if (!st) {
    #pragma omp parallel for schedule(dynamic, 4)
    for (size_t j = 0; j < w.n_jobs; ++j)
      job_rebuilt[j] = tsr_instancing_placed_deviations(soup, tiles, in, w.jobs[j].own, w.jobs[j].input,
                                                        (const double (*)[9])w.jobs[j].A, (const double (*)[3])w.jobs[j].b,
                                                        encs, n_enc, job_dev + MAX_ENC * j);
  }
  double worst[MAX_ENC] = {0};
  size_t rebuilt = 0;
  if (per_tile) /* a tile no path draws keeps INFINITY */
    for (size_t i = 0; i < in->n_tiles * n_enc; ++i) per_tile[i] = INFINITY;
  for (size_t j = 0; !st && j < w.n_jobs; ++j) {
    for (size_t e = 0; e < n_enc; ++e) {
      double d = job_dev[MAX_ENC * j + e];
      worst[e] = fmax(worst[e], d);
      if (per_tile) { /* the first copy drawn for the input tile, or the worst of several */
        double *slot = &per_tile[(size_t)w.jobs[j].input * n_enc + e];
        *slot = w.visits[w.jobs[j].input] > 1 ? INFINITY : d;
      }
    }
    rebuilt += job_rebuilt[j];
  }
  free(job_dev), free(job_rebuilt), free(w.jobs);
  int once = 1;
  for (size_t k = 0; k < in->n_tiles; ++k) once &= w.visits[k] == 1;
  free(w.visits);
  if (st) return st;
  for (size_t e = 0; e < n_enc; ++e) dev[e] = worst[e];
  if (n_reconstructed) *n_reconstructed = rebuilt;
  if (n_drawn) *n_drawn = w.n_jobs;
  if (covered) *covered = once;
  return TSR_OK;
}

/* ---- placements: each input tile's drawn copy as one encoded map ------------------------- */

typedef struct {
  const tsr_instancing *in;
  const tsr_encoding *enc;
  tsr_tile_instance *out;
  uint32_t *visits;
} placer;

static int place_copy(void *user, const tsr_hierarchy_draw *d) {
  placer *p = user;
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double *Ar = d->M[0], *br = d->t[0]; /* the path's map, after the replacement's where there is one */
  const tsr_tile_instance *ti = &p->in->tiles[d->tile];
  double M[9], t[3];
  memcpy(M, ti->M, sizeof M), memcpy(t, ti->t, sizeof t);
  int world = tsr_instancing_in_place(p->in, d->tile);
  if (!world && p->enc && p->enc->transform) p->enc->transform(M, t, p->enc->user);
  tsr_tile_instance *o = &p->out[d->input];
  *o = p->in->tiles[d->input];
  o->mesh = ti->mesh;
  affine_compose(Ar, br, M, t, o->M, o->t);
  if (world && !memcmp(Ar, I, sizeof I) && br[0] == 0 && br[1] == 0 && br[2] == 0) memcpy(o->M, I, sizeof I);
  o->proper = det3(o->M) > 0;
  p->visits[d->input]++;
  return 0;
}

tsr_status tsr_hierarchy_placements(const tsr_instancing *in, const tsr_hierarchy *h, const tsr_encoding *enc,
                                    tsr_tile_instance *out, tsr_error *err) {
  if (!h->n_nodes || h->nodes[0].n_tiles != in->n_tiles)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy placements: the root does not hold the %zu tiles", in->n_tiles);
  placer p = {.in = in, .enc = enc, .out = out};
  p.visits = calloc(in->n_tiles + 1, sizeof(uint32_t));
  if (!p.visits) return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy placements: out of memory");
  const tsr_encoding *encs[1] = {enc};
  tsr_status st = tsr_hierarchy_walk(h, encs, 1, place_copy, &p, NULL, err);
  size_t not_once = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) not_once += p.visits[k] != 1;
  free(p.visits);
  if (st) return st;
  if (not_once) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy placements: %zu input tiles not drawn exactly once", not_once);
  return TSR_OK;
}
