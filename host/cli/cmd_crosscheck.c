/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera crosscheck IN [--json OUT.json] [--margin-scale S]`: every kernel
 * stage run on the chosen OpenCL device and on its C reference for the same input, compared
 * element by element against the margins of docs/tolerances.md ("Cross-check margins"):
 *
 *   tile sums   the per-chunk area and area-weighted centroid sums of tsr_tiles_measure
 *               (host/tiles/tile_sums.c, kernels/tile_sums.cl; thesis ch. 2 tile statistics)
 *   moments     the per-tile monomial integrals of every order 2..10 (host/moments/moments.c,
 *               kernels/moments.cl; thesis §4.3), about the tiles' centroids as the moment stage
 *   distances   point-to-surface distances and d_A of the verification (host/symmetry/distance.c,
 *               kernels/distance.cl; thesis §4.4.3 eq. 4.8) for the largest tiles and their
 *               group elements plus pseudo-random isometries
 *   mean shift  the mean shift in Γ = R³ × RP³ (host/solvers/meanshift.c, kernels/meanshift.cl;
 *               thesis §8.3.4, App. C) over the input's transformation space Γ± (every map
 *               between congruent tiles), or, when that is empty, over a cloud of clusters drawn
 *               from a seed derived from the input's coordinates (the output says which)
 *
 * Each element passes when |device − reference| < s · (abs + rel · |reference|), strictly, with
 * s the margin scale (1; --margin-scale or TESSERA_CROSSCHECK_MARGIN_SCALE): s = 0 fails every
 * stage, which is how the test drives the failure path. Discrete outputs (mean-shift labels,
 * supports, mode counts) must be identical. Exit codes: 0 every stage within its margins, 1 a
 * stage outside (one line per stage on stderr) or bad input, 2 usage error or no OpenCL device. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "chunks.h"
#include "cli.h"
#include "json_out.h"
#include "moments_internal.h"
#include "tessera/distance.h"
#include "tessera/instancing.h"
#include "tessera/meanshift.h"
#include "tessera/moments.h"
#include "tessera/scene.h"
#include "tile_sums.h"
#include "util.h"

#define UNIT_ROUNDOFF 0x1p-53
_Static_assert(TSR_MOMENT_MAX_P == 5, "the warm-up buffer holds the monomials of P = 5");
/* the margins of docs/tolerances.md, "Cross-check margins" */
#define SUMS_ABS 1e-13      /* × the chunk's error scale Σ S_t */
#define SUMS_REL 1e-12
#define DIST_ABS 1e-12      /* × (diagonal + |query point|) */
#define DIST_REL 1e-12
#define SHIFT_ABS 1e-12     /* translations × (diagonal + max |t|); quaternion components × 1 */
#define SHIFT_REL 1e-12
enum { DIST_TILES = 8, DIST_RANDOM = 4, DIST_MAX_POINTS = 20000, DIST_MAX_GROUP = 48, SHIFT_MAX_POINTS = 50000,
       CLOUD_POINTS = 4000, SPACE_MAX_POINTS = 1 << 24 };

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera crosscheck IN [--json OUT.json] [--margin-scale S] [options]\n"
          "  Runs every kernel stage (tile sums, moments, verification distances, mean shift) on the OpenCL\n"
          "  device and on the C reference for the same input, and prints per stage the largest absolute and\n"
          "  relative difference, the margin (docs/tolerances.md) and both times. Exit code 1 when a\n"
          "  difference is outside its margin, 2 without an OpenCL device.\n"
          "  --json OUT.json         the comparison (docs/schema/crosscheck.schema.json)\n"
          "  --margin-scale S        multiply every margin by S >= 0 (default 1; 0 fails every stage)\n"
          "  --tolerance T           symmetry tolerance of the instancing that gives the group elements and\n"
          "                          the transformation space (default 1e-6)\n"
          "%s",
          cli_common_help);
}

/* One stage's comparison. */
typedef struct stage {
  const char *name, *margin_text;
  double margin_abs_factor, margin_rel;
  size_t n, identical, outside, mismatches; /* mismatches: discrete outputs that differ */
  double max_abs, max_rel, worst_ratio;     /* worst_ratio: max |Δ| / (abs + rel |ref|), unscaled */
  double device_s, reference_s;
  char note[160];                           /* what the stage compared */
  char first_outside[200];
} stage;

static void stage_init(stage *s, const char *name, const char *margin_text, double abs_factor, double rel) {
  memset(s, 0, sizeof *s);
  s->name = name, s->margin_text = margin_text, s->margin_abs_factor = abs_factor, s->margin_rel = rel;
}

/* Compares one element: `abs_margin` is the element's absolute margin (already × its scale). */
static void stage_compare(stage *s, double dev, double ref, double abs_margin, double scale, const char *what, size_t index) {
  double d = fabs(dev - ref), allowed = abs_margin + s->margin_rel * fabs(ref);
  s->n++;
  if (dev == ref) s->identical++;
  if (!(d <= s->max_abs)) s->max_abs = d; /* NaN sticks */
  if (ref != 0 && !(d / fabs(ref) <= s->max_rel)) s->max_rel = d / fabs(ref);
  double ratio = d == 0 ? 0 : (allowed > 0 ? d / allowed : INFINITY);
  if (!(ratio <= s->worst_ratio)) s->worst_ratio = ratio;
  if (!(d < scale * allowed)) {
    if (!s->outside++)
      snprintf(s->first_outside, sizeof s->first_outside, "%s %zu: device %.17g, reference %.17g, margin %.3g", what, index,
               dev, ref, scale * allowed);
  }
}

static int stage_pass(const stage *s) { return s->outside == 0 && s->mismatches == 0; }

/* splitmix64: the deterministic pseudo-random numbers of this command (candidate isometries,
 * the fallback cloud), seeded from the input's coordinates */
static uint64_t mix_next(uint64_t *x) {
  uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static double mix_uniform(uint64_t *x) { return (double)(mix_next(x) >> 11) * 0x1p-53; }
static double mix_normal(uint64_t *x) {
  double u = mix_uniform(x), v = mix_uniform(x);
  return sqrt(-2 * log(u > 0 ? u : 0x1p-53)) * cos(2 * M_PI * v);
}
static void mix_quaternion(uint64_t *x, double q[4]) {
  double n = 0;
  do {
    n = 0;
    for (int k = 0; k < 4; ++k) q[k] = mix_normal(x), n += q[k] * q[k];
  } while (n < 1e-6);
  n = sqrt(n);
  for (int k = 0; k < 4; ++k) q[k] /= n;
}

static uint64_t input_seed(const tsr_soup *soup) {
  uint64_t h = 0x243f6a8885a308d3ull;
  size_t step = soup->n_vertices > 4096 ? soup->n_vertices / 4096 : 1;
  for (size_t i = 0; i < soup->n_vertices; i += step) {
    uint64_t bits;
    for (int d = 0; d < 3; ++d) {
      memcpy(&bits, soup->positions + 3 * i + d, sizeof bits);
      h ^= bits;
      h = mix_next(&h);
    }
  }
  return h ^ soup->n_triangles;
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* The rounding scale of one triangle's area term, its corners taken relative to `o`: the corners
 * carry u·r, the edges u·(2r + |e|), so the doubled area u·(|e1||e2| + 2r(|e1| + |e2|)). *r_out
 * receives r = the largest corner distance from o. */
static double area_scale(const tsr_mesh_view *m, uint32_t t, const double o[3], double *r_out) {
  double v[3][3], r = 0;
  for (int k = 0; k < 3; ++k) {
    const double *p = m->positions + 3 * (size_t)m->triangles[3 * (size_t)t + k];
    for (int d = 0; d < 3; ++d) v[k][d] = p[d] - o[d];
    r = fmax(r, norm3(v[k]));
  }
  double e1[3], e2[3];
  for (int d = 0; d < 3; ++d) e1[d] = v[1][d] - v[0][d], e2[d] = v[2][d] - v[0][d];
  double l1 = norm3(e1), l2 = norm3(e2);
  *r_out = r;
  return 0.5 * l1 * l2 + r * (l1 + l2);
}

/* ---- tile sums ---------------------------------------------------------------------------- */
static tsr_status check_tile_sums(tsr_device *cl, tsr_device *cpu, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                  const double *origin, double scale, stage *s, tsr_error *err) {
  stage_init(s, "tile sums", "1e-13 x sum of S_t over the chunk + 1e-12 |ref|", SUMS_ABS, SUMS_REL);
  size_t n = 4 * plan->n_chunks;
  double *dev = tsr_alloc_array(n + 1, sizeof(double)), *ref = tsr_alloc_array(n + 1, sizeof(double));
  tsr_status st = (!dev || !ref) ? tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for tile sums") : TSR_OK;
  if (!st) {
    for (size_t i = 0; i < n; ++i) dev[i] = ref[i] = NAN;
    double t = tsr_now();
    st = tsr_tile_sums(cl, mesh, plan, origin, dev, err);
    s->device_s = tsr_now() - t;
  }
  if (!st) {
    double t = tsr_now();
    st = tsr_tile_sums(cpu, mesh, plan, origin, ref, err);
    s->reference_s = tsr_now() - t;
  }
  if (!st) {
    for (size_t c = 0; c < plan->n_chunks; ++c) {
      const double *o = origin + 3 * (size_t)plan->chunk_shape[c];
      double sa = 0, sm = 0;
      for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
        double r, a = area_scale(mesh, plan->items[plan->chunk_first[c] + i], o, &r);
        sa += a, sm += a * r;
      }
      stage_compare(s, dev[4 * c], ref[4 * c], SUMS_ABS * sa, scale, "chunk area", c);
      for (int d = 1; d < 4; ++d) stage_compare(s, dev[4 * c + d], ref[4 * c + d], SUMS_ABS * sm, scale, "chunk moment", c);
    }
    snprintf(s->note, sizeof s->note, "%zu chunks of %zu tiles, 4 sums each", plan->n_chunks, plan->n_shapes);
  }
  free(dev), free(ref);
  return st;
}

/* ---- moments ------------------------------------------------------------------------------ */
static tsr_status check_moments(tsr_device *cl, tsr_device *cpu, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                const double *centroid, double scale, stage *s, tsr_error *err) {
  stage_init(s, "moments", "max(1e-13, 4u n_c) x sum of S_t r_t^d over the tile + 1e-12 |ref|", SUMS_ABS, SUMS_REL);
  const int P = TSR_MOMENT_MAX_P;
  size_t nmon = tsr_moment_count(P), n = plan->n_shapes * nmon;
  double *dev = tsr_alloc_array(n + 1, sizeof(double)), *ref = tsr_alloc_array(n + 1, sizeof(double));
  tsr_status st = (!dev || !ref) ? tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for moments") : TSR_OK;
  if (!st) {
    for (size_t i = 0; i < n; ++i) dev[i] = ref[i] = NAN;
    double t = tsr_now();
    st = tsr_moment_monomials(cl, mesh, plan, centroid, P, dev, err);
    s->device_s = tsr_now() - t;
  }
  if (!st) {
    double t = tsr_now();
    st = tsr_moment_monomials(cpu, mesh, plan, centroid, P, ref, err);
    s->reference_s = tsr_now() - t;
  }
  if (!st) {
    for (size_t k = 0; k < plan->n_shapes; ++k) {
      double sc[2 * TSR_MOMENT_MAX_P + 1] = {0};
      const double *o = centroid + 3 * k;
      for (size_t c = plan->shape_chunks[k]; c < plan->shape_chunks[k + 1]; ++c)
        for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
          double r, a = area_scale(mesh, plan->items[plan->chunk_first[c] + i], o, &r);
          for (int d = 2; d <= 2 * P; d += 2) sc[d] += a * pow(r, d);
        }
      /* the host adds the shape's n_c chunk partials: each addition may round by u of the sum */
      double n_c = (double)(plan->shape_chunks[k + 1] - plan->shape_chunks[k]);
      double factor = fmax(SUMS_ABS, 4 * UNIT_ROUNDOFF * n_c);
      for (size_t m = 0, d = 2, in_degree = 0; m < nmon; ++m) {
        if (in_degree == (d + 1) * (d + 2) / 2) d += 2, in_degree = 0;
        ++in_degree;
        stage_compare(s, dev[k * nmon + m], ref[k * nmon + m], factor * sc[d], scale, "tile monomial", k * nmon + m);
      }
    }
    snprintf(s->note, sizeof s->note, "%zu tiles, %zu monomial integrals each (orders 2..%d)", plan->n_shapes, nmon, 2 * P);
  }
  free(dev), free(ref);
  return st;
}

/* ---- verification distances --------------------------------------------------------------- */
static void random_isometry(uint64_t *x, double A[12]) {
  double q[4], R[9];
  mix_quaternion(x, q);
  tsr_matrix_from_quaternion(q, R);
  if (mix_uniform(x) < 0.5)
    for (int k = 0; k < 9; k += 3) R[k] = -R[k]; /* a mirror: det -1 */
  memcpy(A, R, sizeof R);
  A[9] = A[10] = A[11] = 0;
}

static int by_size_desc(const void *a, const void *b, void *tiles) {
  const tsr_tiles *t = tiles;
  uint32_t i = *(const uint32_t *)a, j = *(const uint32_t *)b;
  size_t ni = t->tile_offsets[i + 1] - t->tile_offsets[i], nj = t->tile_offsets[j + 1] - t->tile_offsets[j];
  return ni != nj ? (ni < nj ? 1 : -1) : (i > j) - (i < j);
}

static tsr_status check_distances(tsr_device *cl, tsr_device *cpu, const tsr_soup *soup, const tsr_tiles *tiles,
                                  const tsr_instancing *in, uint64_t seed, double scale, stage *s, tsr_error *err) {
  stage_init(s, "distances", "1e-12 x (diagonal + |query|) + 1e-12 |ref|", DIST_ABS, DIST_REL);
  /* the largest tiles with area (ties: lowest id) */
  uint32_t *order = tsr_alloc_array(tiles->n_tiles + 1, sizeof(uint32_t));
  if (!order) return tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for distances");
  size_t n_order = 0;
  for (size_t k = 0; k < tiles->n_tiles; ++k)
    if (tiles->info[k].area > 0) order[n_order++] = (uint32_t)k;
  qsort_r(order, n_order, sizeof *order, by_size_desc, (void *)tiles);
  size_t n_tiles = n_order < DIST_TILES ? n_order : DIST_TILES, n_transforms_total = 0;
  tsr_status st = TSR_OK;
  for (size_t q = 0; q < n_tiles && !st; ++q) {
    uint32_t k = order[q];
    tsr_bvh b;
    st = tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles,
                       tiles->tile_triangles + tiles->tile_offsets[k], tiles->tile_offsets[k + 1] - tiles->tile_offsets[k],
                       tiles->info[k].centroid, NULL, &b, err);
    if (st) break;
    /* candidates: the identity, the tile's finite group elements (verified: distances ~0), and
     * pseudo-random rotations and mirrors (rejected: distances of the order of the shape) */
    double A[12 * (1 + DIST_MAX_GROUP + DIST_RANDOM)];
    size_t nA = 0;
    static const double I[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    memcpy(A, I, sizeof I), nA = 1;
    tsr_symmetry g = {0};
    if (tsr_instancing_tile_group(in, k, &g, err) == TSR_OK) {
      for (size_t e = 1; e < g.n_elements && nA < 1 + DIST_MAX_GROUP; ++e)
        if (g.elements[e].kind < TSR_SYM_REVOLUTION) {
          memcpy(A + 12 * nA, g.elements[e].matrix, 9 * sizeof(double));
          A[12 * nA + 9] = A[12 * nA + 10] = A[12 * nA + 11] = 0;
          ++nA;
        }
      tsr_symmetry_free(&g);
    }
    for (int r = 0; r < DIST_RANDOM; ++r) random_isometry(&seed, A + 12 * nA++);
    /* query points: the tile's vertices, every j-th of them above DIST_MAX_POINTS */
    size_t step = b.n_points > DIST_MAX_POINTS ? (b.n_points + DIST_MAX_POINTS - 1) / DIST_MAX_POINTS : 1;
    size_t np = (b.n_points + step - 1) / step;
    double *pts = tsr_alloc_array(3 * np + 3, sizeof(double));
    double *dev = tsr_alloc_array(np * nA + 2 * nA, sizeof(double)), *ref = tsr_alloc_array(np * nA + 2 * nA, sizeof(double));
    if (!pts || !dev || !ref) st = tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for distances");
    if (!st) {
      for (size_t i = 0; i < np; ++i) memcpy(pts + 3 * i, b.points + 3 * i * step, 3 * sizeof(double));
      size_t total = np * nA;
      for (size_t i = 0; i < total + nA; ++i) dev[i] = ref[i] = NAN;
      double t = tsr_now();
      st = tsr_point_distance(cl, &b, pts, np, A, nA, dev, err);
      if (!st) st = tsr_symmetry_distances(cl, &b, pts, np, A, nA, dev + total, err);
      s->device_s += tsr_now() - t;
      if (!st) {
        t = tsr_now();
        st = tsr_point_distance(cpu, &b, pts, np, A, nA, ref, err);
        if (!st) st = tsr_symmetry_distances(cpu, &b, pts, np, A, nA, ref + total, err);
        s->reference_s += tsr_now() - t;
      }
      if (!st) {
        for (size_t j = 0; j < nA; ++j)
          for (size_t i = 0; i < np; ++i) {
            /* the query point is M p (t = 0) */
            const double *M = A + 12 * j, *p = pts + 3 * i;
            double mp[3];
            for (int r = 0; r < 3; ++r) mp[r] = M[3 * r] * p[0] + M[3 * r + 1] * p[1] + M[3 * r + 2] * p[2];
            stage_compare(s, dev[j * np + i], ref[j * np + i], DIST_ABS * (b.diagonal + norm3(mp)), scale,
                          "point distance", j * np + i);
          }
        double pmax = 0;
        for (size_t i = 0; i < np; ++i) pmax = fmax(pmax, norm3(pts + 3 * i));
        for (size_t j = 0; j < nA; ++j)
          stage_compare(s, dev[total + j], ref[total + j], DIST_ABS * (b.diagonal + pmax), scale, "d_A of candidate", j);
        n_transforms_total += nA;
      }
    }
    free(pts), free(dev), free(ref);
    tsr_bvh_free(&b);
  }
  snprintf(s->note, sizeof s->note, "the %zu largest tiles, %zu candidate isometries (identity, group elements, %d random each)",
           n_tiles, n_transforms_total, DIST_RANDOM);
  free(order);
  return st;
}

/* ---- mean shift --------------------------------------------------------------------------- */
static void compare_meanshift(stage *s, const tsr_meanshift_result *dev, const tsr_meanshift_result *ref, double t_scale,
                              double scale) {
  for (size_t i = 0; i < ref->n_points && i < dev->n_points; ++i) {
    for (int d = 0; d < 3; ++d)
      stage_compare(s, dev->converged[i].t[d], ref->converged[i].t[d], SHIFT_ABS * t_scale, scale, "converged t of point", i);
    for (int k = 0; k < 4; ++k)
      stage_compare(s, dev->converged[i].q[k], ref->converged[i].q[k], SHIFT_ABS, scale, "converged q of point", i);
    if (dev->label[i] != ref->label[i]) s->mismatches++;
  }
  if (dev->n_points != ref->n_points || dev->n_modes != ref->n_modes || dev->iterations != ref->iterations ||
      dev->capped != ref->capped)
    s->mismatches++;
  for (size_t m = 0; m < ref->n_modes && m < dev->n_modes; ++m) s->mismatches += dev->support[m] != ref->support[m];
}

static tsr_status meanshift_side(tsr_device *cl, tsr_device *cpu, const tsr_gamma_point *p, size_t n,
                                 const tsr_meanshift_options *mo, double diagonal, double scale, stage *s, tsr_error *err) {
  if (n == 0) return TSR_OK;
  double tmax = 0;
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) tmax = fmax(tmax, fabs(p[i].t[d]));
  tsr_meanshift_result dev = {0}, ref = {0};
  double t = tsr_now();
  tsr_status st = tsr_meanshift(cl, p, n, mo, &dev, err);
  s->device_s += tsr_now() - t;
  if (!st) {
    t = tsr_now();
    st = tsr_meanshift(cpu, p, n, mo, &ref, err);
    s->reference_s += tsr_now() - t;
  }
  if (!st) compare_meanshift(s, &dev, &ref, diagonal + tmax, scale);
  tsr_meanshift_result_free(&dev), tsr_meanshift_result_free(&ref);
  return st;
}

/* Every j-th point when there are more than SHIFT_MAX_POINTS (a deterministic subsample). */
static size_t subsample_step(size_t n) { return n > SHIFT_MAX_POINTS ? (n + SHIFT_MAX_POINTS - 1) / SHIFT_MAX_POINTS : 1; }

static tsr_status check_meanshift(tsr_device *cl, tsr_device *cpu, const tsr_tiles *tiles, const tsr_instancing *in,
                                  uint64_t seed, double scale, stage *s, char *source, size_t source_size, tsr_error *err) {
  stage_init(s, "mean shift", "t: 1e-12 x (diagonal + max |t|), q: 1e-12; + 1e-12 |ref|; labels, supports, modes equal",
             SHIFT_ABS, SHIFT_REL);
  double D = tiles->diagonal > 0 ? tiles->diagonal : 1;
  tsr_meanshift_options mo;
  tsr_status st = tsr_meanshift_options_from_scene(in->tolerance > 0 ? in->tolerance : 1e-6, D, &mo, err);
  if (st) return st;
  tsr_transform_space ts;
  /* every ordered pair of congruent tiles (no edge-label reduction): quadratic in the class
   * sizes, so capped; above the cap the cloud below stands in (the note says so) */
  st = tsr_transform_space_fill(tiles, in, NULL, NULL, SPACE_MAX_POINTS, &ts, err);
  if (st) return st;
  int too_large = ts.n_excluded_classes > 0 && ts.n_proper + ts.n_improper == 0; /* every class over the cap */
  size_t n_space = ts.n_proper + ts.n_improper;
  tsr_gamma_point *buf = NULL;
  if (n_space > 0) {
    size_t cap = (ts.n_proper > ts.n_improper ? ts.n_proper : ts.n_improper) + 1;
    buf = tsr_alloc_array(cap, sizeof *buf);
    if (!buf) st = tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for the mean shift");
    size_t used = 0;
    for (int side = 0; side < 2 && !st; ++side) {
      const tsr_gamma_point *p = side ? ts.improper : ts.proper;
      size_t n = side ? ts.n_improper : ts.n_proper, step = subsample_step(n), m = 0;
      for (size_t i = 0; i < n; i += step) buf[m++] = p[i];
      used += m;
      st = meanshift_side(cl, cpu, buf, m, &mo, D, scale, s, err);
    }
    snprintf(source, source_size, "transformation space");
    snprintf(s->note, sizeof s->note, "the transformation space: %zu of %zu points (%zu proper, %zu improper maps)", used, n_space,
             ts.n_proper, ts.n_improper);
  } else {
    /* no congruent tiles: clusters of random spread (0.01 to 2 bandwidths) around random centres
     * in the scene's box, with background noise, from the input's seed */
    double eps_t = 1 / sqrt(mo.mu_t), eps_q = 1 / sqrt(mo.mu_q);
    buf = tsr_alloc_array(CLOUD_POINTS, sizeof *buf);
    if (!buf) st = tsr_error_set(err, TSR_ERR_MEMORY, "crosscheck: out of memory for the mean shift");
    if (!st) {
      uint64_t x = seed;
      enum { CENTRES = 40 };
      tsr_gamma_point c[CENTRES];
      for (int k = 0; k < CENTRES; ++k) {
        for (int d = 0; d < 3; ++d) c[k].t[d] = 50 * eps_t * (2 * mix_uniform(&x) - 1);
        mix_quaternion(&x, c[k].q);
      }
      for (size_t i = 0; i < CLOUD_POINTS; ++i) {
        if (mix_uniform(&x) < 0.1) {
          for (int d = 0; d < 3; ++d) buf[i].t[d] = 60 * eps_t * (2 * mix_uniform(&x) - 1);
          mix_quaternion(&x, buf[i].q);
          continue;
        }
        const tsr_gamma_point *ck = c + mix_next(&x) % CENTRES;
        double spread = pow(10.0, -2 + 2.3 * mix_uniform(&x)), nq = 0, q[4];
        for (int d = 0; d < 3; ++d) buf[i].t[d] = ck->t[d] + spread * eps_t * mix_normal(&x) / sqrt(3.0);
        for (int k = 0; k < 4; ++k) q[k] = ck->q[k] + 0.25 * spread * eps_q * mix_normal(&x), nq += q[k] * q[k];
        for (int k = 0; k < 4; ++k) buf[i].q[k] = q[k] / sqrt(nq);
      }
      st = meanshift_side(cl, cpu, buf, CLOUD_POINTS, &mo, D, scale, s, err);
    }
    snprintf(source, source_size, "random cloud");
    snprintf(s->note, sizeof s->note, "the transformation space is %s: a cloud of %d points in 40 clusters, seed %016llx",
             too_large ? "above 2^24 points" : "empty", CLOUD_POINTS, (unsigned long long)seed);
  }
  free(buf);
  tsr_transform_space_free(&ts);
  return st;
}

/* ---- the command -------------------------------------------------------------------------- */
static void print_stage(const stage *s, double scale) {
  printf("%-10s %9zu values  max |d| %-9.3g max rel %-9.3g worst %-9.3g of margin (x%g)  device %8.4f s  reference %8.4f s  %s\n",
         s->name, s->n, s->max_abs, s->max_rel, s->worst_ratio, scale, s->device_s, s->reference_s,
         stage_pass(s) ? "ok" : "OUTSIDE");
}

static tsr_status write_json(const char *path, const cli_options *o, const tsr_soup *soup, const tsr_device *cl,
                             const tsr_device *cpu, double scale, const char *ms_source, const stage *st, int n_st,
                             double total_s, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status r = tsr_atomic_open(&f, path, err);
  if (r) return r;
  tsr_json j;
  cli_json_begin(&j, f.fp, 3, "tessera.crosscheck");
  tsr_json_kstring(&j, "input", o->input);
  tsr_json_kint(&j, "triangles", (int64_t)soup->n_triangles);
  tsr_json_kstring(&j, "device", tsr_device_description(cl));
  tsr_json_kstring(&j, "reference", tsr_device_description(cpu));
  tsr_json_knumber(&j, "margin_scale", scale);
  tsr_json_kstring(&j, "meanshift_points", ms_source);
  int pass = 1;
  tsr_json_key(&j, "stages");
  tsr_json_array(&j);
  for (int k = 0; k < n_st; ++k) {
    const stage *s = &st[k];
    pass &= stage_pass(s);
    tsr_json_object(&j);
    tsr_json_kstring(&j, "name", s->name);
    tsr_json_kstring(&j, "compared", s->note);
    tsr_json_kint(&j, "values", (int64_t)s->n);
    tsr_json_kint(&j, "identical", (int64_t)s->identical);
    tsr_json_knumber(&j, "max_abs_difference", s->max_abs);
    tsr_json_knumber(&j, "max_rel_difference", s->max_rel);
    tsr_json_kstring(&j, "margin", s->margin_text);
    tsr_json_knumber(&j, "margin_abs_factor", s->margin_abs_factor);
    tsr_json_knumber(&j, "margin_rel", s->margin_rel);
    tsr_json_knumber(&j, "worst_fraction_of_margin", s->worst_ratio);
    tsr_json_kint(&j, "outside", (int64_t)s->outside);
    tsr_json_kint(&j, "discrete_mismatches", (int64_t)s->mismatches);
    tsr_json_knumber(&j, "device_s", s->device_s);
    tsr_json_knumber(&j, "reference_s", s->reference_s);
    tsr_json_kbool(&j, "pass", stage_pass(s));
    tsr_json_object_end(&j);
  }
  tsr_json_array_end(&j);
  tsr_json_kbool(&j, "pass", pass);
  tsr_json_knumber(&j, "total_s", total_s);
  tsr_json_object_end(&j);
  return tsr_atomic_commit(&f, err);
}

/* The margin scale: a finite number >= 0. 0 on success, -1 after printing the error. */
static int parse_scale(const char *from, const char *v, double *out) {
  char *end = NULL;
  double x = strtod(v, &end);
  if (!v[0] || *end || !(x >= 0) || !isfinite(x)) {
    cli_error("crosscheck: %s expects a finite number >= 0, got '%s'", from, v);
    return -1;
  }
  *out = x;
  return 0;
}

/* The command line of crosscheck. */
typedef struct crosscheck_args {
  cli_options o;
  const char *json;
  double scale, tolerance;
} crosscheck_args;

/* 1. The arguments: CLI_OK to run, CLI_USAGE after printing the error, -1 after the help. */
static int parse_args(int argc, char **argv, crosscheck_args *a) {
  memset(a, 0, sizeof *a);
  a->scale = 1;
  const char *env = getenv("TESSERA_CROSSCHECK_MARGIN_SCALE");
  if (env && *env && parse_scale("TESSERA_CROSSCHECK_MARGIN_SCALE", env, &a->scale)) return CLI_USAGE;
  for (int i = 0; i < argc; ++i) {
    const char *v = argv[i];
    int r = cli_common_option(argc, argv, &i, &a->o);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(v, "-h") || !strcmp(v, "--help")) {
      usage(stdout);
      return -1;
    } else if (!strcmp(v, "--json") && i + 1 < argc) {
      a->json = argv[++i];
    } else if (!strcmp(v, "--margin-scale") && i + 1 < argc) {
      if (parse_scale("--margin-scale", argv[++i], &a->scale)) return CLI_USAGE;
    } else if (!strcmp(v, "--tolerance") && i + 1 < argc) {
      char *end;
      a->tolerance = strtod(argv[++i], &end);
      if (*end || !(a->tolerance > 0 && a->tolerance < 1)) {
        cli_error("crosscheck: --tolerance expects a number in (0, 1), got '%s'", argv[i]);
        return CLI_USAGE;
      }
    } else if (cli_positional("crosscheck", v, &a->o, usage)) {
      return CLI_USAGE;
    }
  }
  if (!a->o.input) {
    cli_error("crosscheck: no input file");
    usage(stderr);
    return CLI_USAGE;
  }
  if (a->o.device.kind == TSR_DEVICE_CPU) {
    cli_error("crosscheck: compares an OpenCL device with the C reference; --device cpu leaves nothing to compare");
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* 2. The OpenCL device (CLI_USAGE without one) and the C reference. */
static int open_devices(const cli_options *o, tsr_device **cl, tsr_device **cpu) {
  tsr_error e;
  tsr_device_options dopt = o->device;
  dopt.kind = TSR_DEVICE_OPENCL;
  if (tsr_device_open(&dopt, cl, &e)) {
    cli_error("crosscheck: no OpenCL device to compare with the C reference (%s)", e.message);
    return CLI_USAGE;
  }
  tsr_device_options copt = o->device;
  copt.kind = TSR_DEVICE_CPU;
  if (tsr_device_open(&copt, cpu, &e)) {
    tsr_device_close(*cl);
    return cli_fail(&e);
  }
  return CLI_OK;
}

/* What the tile-sum and moment kernels are given: per tile the origin of the sums and the
 * centroid, and the chunk plan. */
typedef struct kernel_inputs {
  tsr_mesh_view mesh;
  tsr_chunk_plan plan;
  double *origin, *centroid;
} kernel_inputs;

/* 4. The kernels' inputs from the measured tiles. */
static int plan_tiles(const tsr_soup *soup, const tsr_tiles *tiles, kernel_inputs *k) {
  tsr_error e;
  k->origin = tsr_alloc_array(3 * tiles->n_tiles, sizeof(double));
  k->centroid = tsr_alloc_array(3 * tiles->n_tiles, sizeof(double));
  if (!k->origin || !k->centroid) {
    tsr_error_set(&e, TSR_ERR_MEMORY, "crosscheck: out of memory");
    return cli_fail(&e);
  }
  /* as tsr_tiles_measure: sums about each tile's first vertex, chunks of 64 */
  for (size_t t = 0; t < tiles->n_tiles; ++t) {
    const double *v = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)tiles->tile_triangles[tiles->tile_offsets[t]]];
    memcpy(k->origin + 3 * t, v, 3 * sizeof(double));
    memcpy(k->centroid + 3 * t, tiles->info[t].centroid, 3 * sizeof(double));
  }
  if (tsr_chunk_plan_build(tiles->n_tiles, tiles->tile_offsets, tiles->tile_triangles, tiles->degenerate, 64, &k->plan, &e))
    return cli_fail(&e);
  return CLI_OK;
}

/* 5. The tile-sum and moment programs built (or loaded) once, outside the timings. */
static int warm_up_sums(tsr_device *cl, const kernel_inputs *k) {
  tsr_error e;
  int rc = CLI_OK;
  tsr_chunk_plan one = {0};
  size_t off[2] = {0, 1};
  double warm[4 + 5 * (4 * 25 + 15 * 5 + 17) / 6]; /* 4 sums, or the monomials of P = 5 */
  double *sums = tsr_alloc_array(4 * k->plan.n_chunks + 4, sizeof(double));
  if (!sums) {
    tsr_error_set(&e, TSR_ERR_MEMORY, "crosscheck: out of memory");
    rc = cli_fail(&e);
  } else if (k->plan.n_items > 0 && !tsr_chunk_plan_build(1, off, k->plan.items, NULL, 64, &one, &e)) {
    /* the tile sums on the whole plan: the one- or two-step kernels it takes */
    if (tsr_tile_sums(cl, &k->mesh, &k->plan, k->origin, sums, &e) ||
        tsr_moment_monomials(cl, &k->mesh, &one, k->origin, TSR_MOMENT_MAX_P, warm, &e))
      rc = cli_fail(&e);
    tsr_chunk_plan_free(&one);
  }
  free(sums);
  return rc;
}

/* 6. A one-point warm-up of the distance and mean-shift programs. */
static int warm_up_search(tsr_device *cl, const tsr_soup *soup, const tsr_chunk_plan *plan) {
  tsr_error e;
  int rc = CLI_OK;
  double p[3] = {0, 0, 0}, I[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, d;
  tsr_bvh b;
  uint32_t first = plan->n_items ? plan->items[0] : 0;
  if (!tsr_bvh_build(soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles, &first, 1, NULL, NULL, &b, &e)) {
    if (tsr_point_distance(cl, &b, p, 1, I, 1, &d, &e) || tsr_symmetry_distances(cl, &b, b.points, 1, I, 1, &d, &e)) rc = cli_fail(&e);
    tsr_bvh_free(&b);
  }
  tsr_gamma_point g = {{0, 0, 0}, {1, 0, 0, 0}};
  tsr_meanshift_options mso;
  tsr_meanshift_result r = {0};
  if (!rc && !tsr_meanshift_options_for(1, 1, &mso, &e)) {
    if (tsr_meanshift(cl, &g, 1, &mso, &r, &e)) rc = cli_fail(&e);
    tsr_meanshift_result_free(&r);
  }
  return rc;
}

enum { N_STAGES = 4 };

/* 8. Every stage on stdout (unless quiet) and in the JSON; one error line naming every failing
 * stage and the first value outside its margin. CLI_OK when every stage passed. */
static int report(const crosscheck_args *a, const tsr_soup *soup, const tsr_device *cl, const tsr_device *cpu, const stage *st,
                  const char *ms_source, double t0) {
  tsr_error e;
  int rc = CLI_OK, pass = 1;
  for (int k = 0; k < N_STAGES; ++k) pass &= stage_pass(&st[k]);
  if (!a->o.quiet) {
    printf("crosscheck %s: %s against %s, margins x%g (docs/tolerances.md)\n", a->o.input, tsr_device_description(cl),
           tsr_device_description(cpu), a->scale);
    for (int k = 0; k < N_STAGES; ++k) print_stage(&st[k], a->scale);
    printf("mean shift points: %s\n", st[3].note);
  }
  if (a->json && write_json(a->json, &a->o, soup, cl, cpu, a->scale, ms_source, st, N_STAGES, tsr_now() - t0, &e)) rc = cli_fail(&e);
  if (rc || pass) return rc;
  /* one line: every failing stage by name, the first value outside its margin */
  char line[1024];
  size_t len = 0;
  const stage *first = NULL;
  for (int k = 0; k < N_STAGES; ++k)
    if (!stage_pass(&st[k])) {
      if (!first) first = &st[k];
      len += (size_t)snprintf(line + len, len < sizeof line ? sizeof line - len : 0, "%s'%s' (%zu of %zu values outside, %zu discrete mismatches)",
                              len ? ", " : "", st[k].name, st[k].outside, st[k].n, st[k].mismatches);
      if (len >= sizeof line) len = sizeof line - 1;
    }
  cli_error("crosscheck: %s: outside the margins (x%g): %s; first: %s", a->o.input, a->scale, line,
            first->outside ? first->first_outside : "labels, supports or mode counts differ");
  return CLI_FAIL;
}

int cmd_crosscheck(int argc, char **argv) {
  crosscheck_args a;
  int rc = parse_args(argc, argv, &a);
  if (rc) return rc < 0 ? CLI_OK : rc;
  double t0 = tsr_now();
  tsr_error e;
  tsr_device *cl = NULL, *cpu = NULL;
  rc = open_devices(&a.o, &cl, &cpu);
  if (rc) return rc;
  tsr_soup soup = {0};
  tsr_analysis an;
  kernel_inputs k = {0};
  stage st[N_STAGES];
  memset(st, 0, sizeof st);
  char ms_source[32] = "";
  /* 3. the host stages (load, weld, tiles, the instancing that gives the groups and Γ) on the C
   * path, so both kernel runs see the same inputs */
  tsr_instancing_options io = {.tolerance = a.tolerance};
  tsr_analyze_options ao = cli_scene_chain(&a.o, TSR_STAGE_INSTANCING, &io, NULL);
  rc = cli_analysis(&a.o, cpu, &ao, &soup, &an, NULL);
  const tsr_tiles *tiles = &an.tiles;
  const tsr_instancing *in = &an.instancing;
  k.mesh = (tsr_mesh_view){soup.positions, soup.n_vertices, soup.triangles, soup.n_triangles};
  if (!rc) rc = plan_tiles(&soup, tiles, &k);
  if (!rc) rc = warm_up_sums(cl, &k);
  /* 7. the kernel stages, each on the device and on the C reference */
  if (!rc && check_tile_sums(cl, cpu, &k.mesh, &k.plan, k.origin, a.scale, &st[0], &e)) rc = cli_fail(&e);
  if (!rc && check_moments(cl, cpu, &k.mesh, &k.plan, k.centroid, a.scale, &st[1], &e)) rc = cli_fail(&e);
  uint64_t seed = rc ? 0 : input_seed(&soup);
  if (!rc) rc = warm_up_search(cl, &soup, &k.plan);
  if (!rc && check_distances(cl, cpu, &soup, tiles, in, seed, a.scale, &st[2], &e)) rc = cli_fail(&e);
  if (!rc && check_meanshift(cl, cpu, tiles, in, seed, a.scale, &st[3], ms_source, sizeof ms_source, &e)) rc = cli_fail(&e);
  if (!rc) rc = report(&a, &soup, cl, cpu, st, ms_source, t0);
  free(k.origin), free(k.centroid);
  tsr_chunk_plan_free(&k.plan);
  tsr_analysis_free(&an);
  tsr_soup_free(&soup);
  tsr_device_close(cl);
  tsr_device_close(cpu);
  return rc;
}
