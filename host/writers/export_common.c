/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Helpers shared by the scene writers: isometry decomposition, the encodings of the files (what a
 * reader gets back, used to measure the lossless reconstruction exactly as written), the class
 * colours and the viewpoint, and the lossless check through the hierarchy (thesis ch. 9,
 * Definition 20: every path from the root is one instance). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/export.h"
#include "util.h"
#include "vec3.h"


void tsr_isometry_decompose(const double M[9], double R[9], int *mirrored, double aa[4], double quat[4]) {
  *mirrored = det3(M) < 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[3 * i + j] = M[3 * i + j] * ((*mirrored && j == 2) ? -1 : 1); /* R = M·diag(1,1,-1) */
  /* quaternion (Shepperd: the largest diagonal term keeps it stable) */
  double tr = R[0] + R[4] + R[8], w, x, y, z;
  if (tr > 0) {
    double s = sqrt(tr + 1) * 2;
    w = 0.25 * s, x = (R[7] - R[5]) / s, y = (R[2] - R[6]) / s, z = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    double s = sqrt(1 + R[0] - R[4] - R[8]) * 2;
    w = (R[7] - R[5]) / s, x = 0.25 * s, y = (R[1] + R[3]) / s, z = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    double s = sqrt(1 + R[4] - R[0] - R[8]) * 2;
    w = (R[2] - R[6]) / s, x = (R[1] + R[3]) / s, y = 0.25 * s, z = (R[5] + R[7]) / s;
  } else {
    double s = sqrt(1 + R[8] - R[0] - R[4]) * 2;
    w = (R[3] - R[1]) / s, x = (R[2] + R[6]) / s, y = (R[5] + R[7]) / s, z = 0.25 * s;
  }
  double n = sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  if (quat) quat[0] = x, quat[1] = y, quat[2] = z, quat[3] = w;
  if (aa) {
    double s = sqrt(x * x + y * y + z * z);
    double angle = 2 * atan2(s, w);
    if (s < 1e-300) aa[0] = 0, aa[1] = 0, aa[2] = 1, aa[3] = 0;
    else aa[0] = x / s, aa[1] = y / s, aa[2] = z / s, aa[3] = angle;
  }
}


static void quat_matrix(double x, double y, double z, double w, double R[9]) {
  double n = sqrt(x * x + y * y + z * z + w * w);
  x /= n, y /= n, z /= n, w /= n;
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

static void x3d_position(double p[3], void *user) {
  int d = *(const int *)user;
  for (int k = 0; k < 3; ++k) p[k] = tsr_round_digits(p[k], d);
}
static void x3d_transform(double M[9], double t[3], void *user) {
  int d = *(const int *)user, mirrored;
  double R[9], aa[4];
  tsr_isometry_decompose(M, R, &mirrored, aa, NULL);
  for (int k = 0; k < 4; ++k) aa[k] = tsr_round_digits(aa[k], d);
  for (int k = 0; k < 3; ++k) t[k] = tsr_round_digits(t[k], d);
  double s = sin(aa[3] / 2), n = sqrt(aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2]);
  if (n > 0) quat_matrix(aa[0] / n * s, aa[1] / n * s, aa[2] / n * s, cos(aa[3] / 2), R);
  else quat_matrix(0, 0, 0, 1, R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = R[3 * i + j] * ((mirrored && j == 2) ? -1 : 1);
}

void tsr_x3d_encoding(const int *digits, tsr_encoding *enc) {
  enc->position = x3d_position;
  enc->transform = x3d_transform;
  enc->user = (void *)digits;
  enc->whole = NULL; /* X3D writes every part as one (a Group DEF, USEd by every copy) */
}

/* float32 rounding through a volatile store, so no optimiser can drop the conversion */
static double to_float(double x) {
  volatile float f = (float)x;
  return (double)f;
}
static void glb_position(double p[3], void *user) {
  (void)user;
  for (int k = 0; k < 3; ++k) p[k] = to_float(p[k]);
}
static void glb_transform(double M[9], double t[3], void *user) {
  (void)user;
  int mirrored;
  double R[9], q[4];
  tsr_isometry_decompose(M, R, &mirrored, NULL, q);
  for (int k = 0; k < 4; ++k) q[k] = to_float(q[k]);
  for (int k = 0; k < 3; ++k) t[k] = to_float(t[k]);
  quat_matrix(q[0], q[1], q[2], q[3], R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[3 * i + j] = R[3 * i + j] * ((mirrored && j == 2) ? -1 : 1);
}

void tsr_glb_encoding(tsr_encoding *enc) {
  enc->position = glb_position;
  enc->transform = glb_transform;
  enc->user = NULL;
  enc->whole = NULL; /* the caller sets tsr_glb_whole_meshes' flags where meshes have parts */
}

/* ---- presentation: class colours and the viewpoint ---------------------------------------- */

static double hash_unit(uint64_t x) { /* splitmix64 finaliser: well-spread bits for consecutive ids */
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  return (double)(x >> 11) / 9007199254740992.0;
}

void tsr_export_class_colour(uint32_t cls, int no_colors, double rgb[3]) {
  if (no_colors) {
    rgb[0] = rgb[1] = rgb[2] = 0.7;
    return;
  }
  /* saturation and value kept in a band where a headlit shape is neither washed out nor dark */
  double h = 6 * hash_unit(2 * (uint64_t)cls), s = 0.45 + 0.4 * hash_unit(2 * (uint64_t)cls + 1), v = 0.85;
  int i = (int)h % 6;
  double f = h - floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const double table[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  for (int k = 0; k < 3; ++k) rgb[k] = table[i][k];
}

double tsr_export_viewpoint(const tsr_soup *soup, double fov, double centre[3], double position[3]) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t c = 0; c < 3 * soup->n_triangles; ++c) {
    const double *p = soup->positions + 3 * (size_t)soup->triangles[c];
    for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], p[k]), hi[k] = fmax(hi[k], p[k]);
  }
  if (!soup->n_triangles) {
    centre[0] = centre[1] = centre[2] = 0;
    position[0] = position[1] = 0, position[2] = 10;
    return 0;
  }
  double r = 0;
  for (int k = 0; k < 3; ++k) centre[k] = 0.5 * (lo[k] + hi[k]), r += tsr_sq(hi[k] - lo[k]);
  r = 0.5 * sqrt(r);
  if (!(r > 0)) r = 1;
  /* the sphere of radius r seen under the half angle fov/2: distance r / sin(fov/2) */
  double dist = r / sin(0.5 * fov);
  position[0] = centre[0], position[1] = centre[1], position[2] = centre[2] + dist;
  return r;
}

/* ---- the lossless check through the hierarchy --------------------------------------------- */

enum { MAX_ENC = 8 };

/* one drawn copy: the own tile `own` of a node, standing for input tile `input`, placed by the
 * path's composed maps as each encoding writes them */
typedef struct {
  uint32_t own, input;
  double A[MAX_ENC][9], b[MAX_ENC][3];
} placed_job;

typedef struct {
  const tsr_soup *soup;
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  const tsr_hierarchy *h;
  const tsr_encoding *const *encs;
  size_t n_enc;
  size_t drawn;
  uint32_t *visits; /* per input tile */
  int bad_index;
  placed_job *jobs; /* every drawn copy, measured afterwards in parallel */
  size_t n_jobs, cap_jobs;
} hwalk;

static void compose(const double A[9], const double b[3], const double M[9], const double t[3], double AM[9], double c[3]) {
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) AM[3 * r + k] = A[3 * r] * M[k] + A[3 * r + 1] * M[3 + k] + A[3 * r + 2] * M[6 + k];
    c[r] = A[3 * r] * t[0] + A[3 * r + 1] * t[1] + A[3 * r + 2] * t[2] + b[r];
  }
}

/* input_of[q]: the input tile position q of node `ni`'s reference instance stands for on this path */
static int walk_node(hwalk *w, size_t ni, size_t variant, const uint32_t *input_of, const double (*A)[9], const double (*b)[3],
                     size_t depth) {
  const tsr_hierarchy_node *nd = &w->h->nodes[ni];
  if (depth > w->h->n_nodes) return w->bad_index = 1, -1; /* a cycle: not a DAG */
  if (variant && variant >= nd->n_variants) return w->bad_index = 1, -1;
  for (size_t k = 0; k < nd->n_own; ++k) {
    if (nd->own[k] >= nd->n_tiles || nd->tiles[nd->own[k]] >= w->in->n_tiles) return w->bad_index = 1, -1;
    uint32_t own = nd->tiles[nd->own[k]], input = input_of[nd->own[k]];
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(nd, variant, nd->own[k]);
    if (rep && rep->tile >= w->in->n_tiles) return w->bad_index = 1, -1;
    if (tsr_grow((void **)&w->jobs, &w->cap_jobs, w->n_jobs + 1, sizeof *w->jobs)) return -2;
    placed_job *job = &w->jobs[w->n_jobs++];
    job->own = rep ? rep->tile : own, job->input = input;
    if (rep) { /* drawn from another stored mesh: the replacement's Transform as written, inside the path's */
      for (size_t e = 0; e < w->n_enc; ++e) {
        double M[9], t[3];
        memcpy(M, rep->M, sizeof M), memcpy(t, rep->t, sizeof t);
        const tsr_encoding *enc = w->encs ? w->encs[e] : NULL;
        if (enc && enc->transform) enc->transform(M, t, enc->user);
        compose(A[e], b[e], M, t, job->A[e], job->b[e]);
      }
    } else {
      memcpy(job->A, A, w->n_enc * sizeof *A), memcpy(job->b, b, w->n_enc * sizeof *b);
    }
    w->drawn++;
    w->visits[input]++;
  }
  for (size_t a = 0; a < nd->n_arcs; ++a) {
    const tsr_hierarchy_arc *arc = &nd->arcs[a];
    if (arc->child >= w->h->n_nodes || arc->child == ni) return w->bad_index = 1, -1;
    const tsr_hierarchy_node *ch = &w->h->nodes[arc->child];
    uint32_t *child_input = tsr_alloc_array(ch->n_tiles + 1, sizeof(uint32_t));
    if (!child_input) return -2;
    for (size_t q = 0; q < ch->n_tiles; ++q) {
      if (arc->slots[q] >= nd->n_tiles) {
        free(child_input);
        return w->bad_index = 1, -1;
      }
      child_input[q] = input_of[arc->slots[q]];
    }
    double A2[MAX_ENC][9], b2[MAX_ENC][3];
    for (size_t e = 0; e < w->n_enc; ++e) {
      double M[9], t[3];
      memcpy(M, arc->M, sizeof M), memcpy(t, arc->t, sizeof t);
      const tsr_encoding *enc = w->encs ? w->encs[e] : NULL;
      if (enc && enc->transform) enc->transform(M, t, enc->user); /* the arc's Transform as written */
      compose(A[e], b[e], M, t, A2[e], b2[e]);
    }
    int r = walk_node(w, arc->child, tsr_hierarchy_arc_variant(nd, variant, a), child_input, (const double (*)[9])A2,
                      (const double (*)[3])b2, depth + 1);
    free(child_input);
    if (r) return r;
  }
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
  if (n_enc > MAX_ENC || !h->n_nodes || h->nodes[0].n_tiles != in->n_tiles)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy check: %zu encodings, root of %zu tiles for %zu",
                         n_enc, h->n_nodes ? h->nodes[0].n_tiles : 0, in->n_tiles);
  hwalk w = {.soup = soup, .tiles = tiles, .in = in, .h = h, .encs = encs, .n_enc = n_enc};
  w.visits = calloc(in->n_tiles + 1, sizeof(uint32_t));
  uint32_t *root_input = malloc((in->n_tiles + 1) * sizeof(uint32_t));
  if (!w.visits || !root_input) {
    free(w.visits), free(root_input);
    return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  }
  for (size_t q = 0; q < in->n_tiles; ++q) root_input[q] = h->nodes[0].tiles[q];
  double A[MAX_ENC][9], b[MAX_ENC][3];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (size_t e = 0; e < n_enc; ++e) memcpy(A[e], I, sizeof I), b[e][0] = b[e][1] = b[e][2] = 0;
  int r = walk_node(&w, 0, 0, root_input, (const double (*)[9])A, (const double (*)[3])b, 0);
  free(root_input);
  /* the measurements are independent: in parallel, reduced in job order (max and sum: the
   * result does not depend on the thread count) */
  double *job_dev = r ? NULL : tsr_alloc_array(w.n_jobs * MAX_ENC + 1, sizeof(double));
  size_t *job_rebuilt = r ? NULL : tsr_alloc_array(w.n_jobs + 1, sizeof(size_t));
  if (!r && (!job_dev || !job_rebuilt)) r = -2;
  if (!r) {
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
  for (size_t j = 0; !r && j < w.n_jobs; ++j) {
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
  if (r == -2) return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy check: out of memory");
  if (r) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy check: a node, slot or tile index out of range (or a cycle)");
  for (size_t e = 0; e < n_enc; ++e) dev[e] = worst[e];
  if (n_reconstructed) *n_reconstructed = rebuilt;
  if (n_drawn) *n_drawn = w.drawn;
  if (covered) *covered = once;
  return TSR_OK;
}

/* ---- placements: each input tile's drawn copy as one encoded map ------------------------- */

typedef struct {
  const tsr_instancing *in;
  const tsr_hierarchy *h;
  const tsr_encoding *enc;
  tsr_tile_instance *out;
  uint32_t *visits;
} placer;

static int place_node(placer *p, size_t ni, size_t variant, const uint32_t *input_of, const double A[9], const double b[3],
                      size_t depth) {
  const tsr_hierarchy_node *nd = &p->h->nodes[ni];
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (depth > p->h->n_nodes || (variant && variant >= nd->n_variants)) return -1;
  for (size_t k = 0; k < nd->n_own; ++k) {
    if (nd->own[k] >= nd->n_tiles || nd->tiles[nd->own[k]] >= p->in->n_tiles) return -1;
    uint32_t own = nd->tiles[nd->own[k]], input = input_of[nd->own[k]];
    double Ar[9], br[3]; /* the path's map, after the variant's replacement map where there is one */
    memcpy(Ar, A, sizeof Ar), memcpy(br, b, sizeof br);
    const tsr_hierarchy_replacement *rep = tsr_hierarchy_replacement_of(nd, variant, nd->own[k]);
    if (rep) {
      if (rep->tile >= p->in->n_tiles) return -1;
      double S[9], s[3];
      memcpy(S, rep->M, sizeof S), memcpy(s, rep->t, sizeof s);
      if (p->enc && p->enc->transform) p->enc->transform(S, s, p->enc->user);
      compose(A, b, S, s, Ar, br);
      own = rep->tile;
    }
    const tsr_tile_instance *ti = &p->in->tiles[own];
    double M[9], t[3];
    memcpy(M, ti->M, sizeof M), memcpy(t, ti->t, sizeof t);
    int world = tsr_instancing_in_place(p->in, own);
    if (!world && p->enc && p->enc->transform) p->enc->transform(M, t, p->enc->user);
    tsr_tile_instance *o = &p->out[input];
    *o = p->in->tiles[input];
    o->mesh = ti->mesh;
    compose(Ar, br, M, t, o->M, o->t);
    if (world && !memcmp(Ar, I, sizeof I) && br[0] == 0 && br[1] == 0 && br[2] == 0) memcpy(o->M, I, sizeof I);
    o->proper = det3(o->M) > 0;
    p->visits[input]++;
  }
  for (size_t a = 0; a < nd->n_arcs; ++a) {
    const tsr_hierarchy_arc *arc = &nd->arcs[a];
    if (arc->child >= p->h->n_nodes || arc->child == ni) return -1;
    const tsr_hierarchy_node *ch = &p->h->nodes[arc->child];
    uint32_t *child_input = tsr_alloc_array(ch->n_tiles + 1, sizeof(uint32_t));
    if (!child_input) return -2;
    int bad = 0;
    for (size_t q = 0; q < ch->n_tiles; ++q) {
      if (arc->slots[q] >= nd->n_tiles) bad = 1;
      else child_input[q] = input_of[arc->slots[q]];
    }
    double M[9], t[3], A2[9], b2[3];
    memcpy(M, arc->M, sizeof M), memcpy(t, arc->t, sizeof t);
    if (p->enc && p->enc->transform) p->enc->transform(M, t, p->enc->user);
    compose(A, b, M, t, A2, b2);
    int r = bad ? -1 : place_node(p, arc->child, tsr_hierarchy_arc_variant(nd, variant, a), child_input, A2, b2, depth + 1);
    free(child_input);
    if (r) return r;
  }
  return 0;
}

tsr_status tsr_hierarchy_placements(const tsr_instancing *in, const tsr_hierarchy *h, const tsr_encoding *enc,
                                    tsr_tile_instance *out, tsr_error *err) {
  if (!h->n_nodes || h->nodes[0].n_tiles != in->n_tiles)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy placements: the root does not hold the %zu tiles", in->n_tiles);
  placer p = {.in = in, .h = h, .enc = enc, .out = out};
  p.visits = calloc(in->n_tiles + 1, sizeof(uint32_t));
  uint32_t *root_input = malloc((in->n_tiles + 1) * sizeof(uint32_t));
  if (!p.visits || !root_input) {
    free(p.visits), free(root_input);
    return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy placements: out of memory");
  }
  for (size_t q = 0; q < in->n_tiles; ++q) root_input[q] = h->nodes[0].tiles[q] < in->n_tiles ? h->nodes[0].tiles[q] : 0;
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  int r = place_node(&p, 0, 0, root_input, I, zero, 0);
  size_t not_once = 0;
  for (size_t k = 0; k < in->n_tiles; ++k) not_once += p.visits[k] != 1;
  free(root_input), free(p.visits);
  if (r == -2) return tsr_error_set(err, TSR_ERR_MEMORY, "hierarchy placements: out of memory");
  if (r) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy placements: a node, slot or tile index out of range (or a cycle)");
  if (not_once) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy placements: %zu input tiles not drawn exactly once", not_once);
  return TSR_OK;
}
