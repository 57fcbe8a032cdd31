/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Generalized even moments (thesis §4.1–4.3, eq. 4.4–4.5, appendix A for S_p^l).
 *
 * Per shape: area and centroid (tile-sums kernel), then the integrals of every monomial s^α
 * of degree 2..2P with s measured from the centroid (moments kernel, exact Gauss rule of
 * degree 2P), then C^{2p} = T_p · I^{2p} with the constant matrices
 *   T_p[(l,m), α] = S_p^l sqrt(4π/(4l+1)) · [x^α] ( |x|^{2(p-l)} R_{2l}^m(x) ),
 * which is eq. 4.5 after the addition theorem D^{0,m}_{2l}(R_s) = sqrt(4π/(4l+1)) Y_{2l}^m(ŝ).
 * The reduction order is fixed by the chunk plan (see chunks.h). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "chunks.h"
#include "cl_runtime.h"
#include "moments_internal.h"
#include "poly3.h"
#include "tessera/moments.h"
#include "tessera/sh.h"
#include "tile_sums.h"
#include "tsr_monomials.h"
#include "tsr_quadrature.h"
#include "util.h"

/* ---- constant tables -------------------------------------------------------------------- */
static double *g_basis[TSR_MOMENT_MAX_P + 1]; /* rows (l,m) of |x|^{2(p-l)} R_{2l}^m, n_p x n_p */
static double *g_transform[TSR_MOMENT_MAX_P + 1];
static pthread_once_t g_tables_once = PTHREAD_ONCE_INIT;

static int order_size(int p) { return (p + 1) * (2 * p + 1); }

static void build_tables(void) {
  for (int p = 1; p <= TSR_MOMENT_MAX_P; ++p) {
    int n = order_size(p);
    g_basis[p] = calloc((size_t)n * n, sizeof(double));
    g_transform[p] = calloc((size_t)n * n, sizeof(double));
    for (int l = 0; l <= p; ++l) {
      double scale = tsr_sin_power_coefficient(p, l) * sqrt(4.0 * M_PI / (4.0 * l + 1.0));
      for (int m = -2 * l; m <= 2 * l; ++m) {
        int row = l * (2 * l - 1) + m + 2 * l;
        tsr_poly_mul_r2(tsr_solid_harmonic(2 * l, m), 2 * l, p - l, g_basis[p] + (size_t)row * n);
        for (int c = 0; c < n; ++c) g_transform[p][(size_t)row * n + c] = scale * g_basis[p][(size_t)row * n + c];
      }
    }
  }
}

static void tables(void) { pthread_once(&g_tables_once, build_tables); }

void tsr_moments_from_monomials(int P, const double *mono, double *coeffs) {
  tables();
  for (int p = 1; p <= P; ++p) {
    int n = order_size(p);
    size_t off = tsr_moment_count(p - 1);
    const double *T = g_transform[p];
    for (int r = 0; r < n; ++r) {
      double s = 0;
      for (int c = 0; c < n; ++c) s += T[(size_t)r * n + c] * mono[off + c];
      coeffs[off + r] = s;
    }
  }
}

void tsr_moment_polynomial(const double *coeffs, int p, double *poly) {
  tables();
  int n = order_size(p);
  size_t off = tsr_moment_count(p - 1);
  memset(poly, 0, (size_t)n * sizeof(double));
  for (int r = 0; r < n; ++r) {
    double c = coeffs[off + r];
    if (c == 0) continue;
    for (int k = 0; k < n; ++k) poly[k] += c * g_basis[p][(size_t)r * n + k];
  }
}

double tsr_moment_value(const double *coeffs, int p, const double omega[3]) {
  double y[(2 * TSR_MOMENT_MAX_P + 1) * (2 * TSR_MOMENT_MAX_P + 1)];
  tsr_sh_eval(2 * p, omega, y);
  double v = 0;
  for (int l = 0; l <= p; ++l)
    for (int m = -2 * l; m <= 2 * l; ++m) v += coeffs[tsr_moment_index(p, l, m)] * y[tsr_sh_index(2 * l, m)];
  return v;
}

void tsr_moments_rotate(int P, const double *coeffs, const double R[9], double *out) {
  double Rp[9];
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  for (int i = 0; i < 9; ++i) Rp[i] = det < 0 ? -R[i] : R[i]; /* even degrees: -1 acts as identity */
  double D[2197]; /* tsr_sh_rotation_size(10) = 1771 */
  tsr_sh_rotation(2 * P, Rp, D);
  for (int p = 1; p <= P; ++p)
    for (int l = 0; l <= p; ++l) {
      int L = 2 * l, n = 2 * L + 1, off = tsr_sh_rotation_offset(L);
      size_t base = tsr_moment_index(p, l, -L);
      for (int i = 0; i < n; ++i) {
        double s = 0;
        for (int j = 0; j < n; ++j) s += D[off + i * n + j] * coeffs[base + j];
        out[base + i] = s;
      }
    }
}

/* ---- C reference of kernels/moments.cl ---------------------------------------------------- */
static void rule_for(int P, const double (**rule)[3], int *nq) {
  switch (P <= 1 ? 1 : P) {
  case 1: *rule = tsr_quad_deg2, *nq = 3; break;
  case 2: *rule = tsr_quad_deg4, *nq = 6; break;
  case 3: *rule = tsr_quad_deg6, *nq = 12; break;
  case 4: *rule = tsr_quad_deg8, *nq = 16; break;
  default: *rule = tsr_quad_deg10, *nq = 25; break;
  }
}

void tsr_triangle_monomials(int P, const double a[3], const double b[3], const double c[3], double *acc) {
  const double(*rule)[3];
  int nq;
  rule_for(P, &rule, &nq);
  int nmon = TSR_MONO_COUNT(P);
  double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  double mono[TSR_MONO_TOTAL];
  for (int q = 0; q < nq; ++q) {
    double p[3];
    for (int d = 0; d < 3; ++d) p[d] = a[d] + rule[q][0] * e1[d] + rule[q][1] * e2[d];
    double wa = rule[q][2] * area;
    mono[0] = p[0] * p[0], mono[1] = p[0] * p[1], mono[2] = p[0] * p[2];
    mono[3] = p[1] * p[1], mono[4] = p[1] * p[2], mono[5] = p[2] * p[2];
    for (int k = 6; k < nmon; ++k) mono[k] = mono[TSR_MONO_KIND[k] == 0 ? 0 : TSR_MONO_KIND[k] == 1 ? 3 : 5] * mono[TSR_MONO_SRC[k]];
    for (int k = 0; k < nmon; ++k) acc[k] += wa * mono[k];
  }
}

void tsr_moment_monomials_reference(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan, const double *origin, int P,
                                    size_t chunk_begin, size_t chunk_end, int threads, double *out) {
  int nmon = TSR_MONO_COUNT(P);
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(dynamic, 64)
  for (size_t c = chunk_begin; c < chunk_end; ++c) {
    double *acc = out + (c - chunk_begin) * (size_t)nmon;
    memset(acc, 0, (size_t)nmon * sizeof(double));
    const double *o = origin + 3 * (size_t)plan->chunk_shape[c];
    for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
      const uint32_t *tv = mesh->triangles + 3 * (size_t)plan->items[plan->chunk_first[c] + i];
      double v[3][3];
      for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 3; ++d) v[k][d] = mesh->positions[3 * (size_t)tv[k] + d] - o[d];
      tsr_triangle_monomials(P, v[0], v[1], v[2], acc);
    }
  }
}

/* ---- device dispatch ---------------------------------------------------------------------- */
/* Adds the chunk partials [begin, end) into the per-shape sums, chunk by chunk in order. */
static void accumulate(const tsr_chunk_plan *plan, size_t begin, size_t end, int nmon, const double *partial, double *sums) {
  for (size_t c = begin; c < end; ++c) {
    double *dst = sums + (size_t)plan->chunk_shape[c] * nmon;
    const double *src = partial + (c - begin) * (size_t)nmon;
    for (int k = 0; k < nmon; ++k) dst[k] += src[k];
  }
}

#ifdef TESSERA_HAVE_OPENCL /* used by the OpenCL path only */
/* Whether the plan's triangles lie scattered over the soup: of up to 4096 sampled pairs of
 * consecutive items, more than an eighth have first corners more than 64 vertices apart.
 * TESSERA_MOMENTS_GATHER=always|never overrides (tests run both paths). */
static int scattered(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan) {
  const char *env = getenv("TESSERA_MOMENTS_GATHER");
  if (env && !strcmp(env, "always")) return 1;
  if (env && !strcmp(env, "never")) return 0;
  if (plan->n_items < 2) return 0;
  size_t samples = plan->n_items - 1 < 4096 ? plan->n_items - 1 : 4096, step = (plan->n_items - 1) / samples, far = 0;
  for (size_t k = 0; k < samples; ++k) {
    size_t j = k * step;
    int64_t a = mesh->triangles[3 * (size_t)plan->items[j]], b = mesh->triangles[3 * (size_t)plan->items[j + 1]];
    far += (a > b ? a - b : b - a) > 64;
  }
  return far * 8 > samples;
}
#endif

enum { BATCH_CHUNKS = 16384 };

tsr_status tsr_moment_monomials(tsr_device *device, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                const double *origin, int P, double *sums, tsr_error *err) {
  int nmon = TSR_MONO_COUNT(P);
  memset(sums, 0, plan->n_shapes * (size_t)nmon * sizeof(double));
  size_t batch = plan->n_chunks < BATCH_CHUNKS ? plan->n_chunks : BATCH_CHUNKS;
  double *partial = tsr_alloc_array(batch * (size_t)nmon, sizeof(double));
  if (!partial) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for moment partial sums");
  tsr_status st = TSR_OK;
#ifdef TESSERA_HAVE_OPENCL
  if (tsr_device_is_opencl(device)) {
    tsr_cl *cl = &device->cl;
    char opts[64];
    snprintf(opts, sizeof opts, "-DTSR_MOMENT_P=%d", P);
    cl_kernel k = NULL;
    cl_mem b[8] = {0};
    /* CPUs: monomials across vector lanes (registers hold the sums); GPUs: one triangle per
     * work-item. TESSERA_MOMENTS_KERNEL=lanes|cpu overrides, for benchmarks and tests. */
    const char *which = getenv("TESSERA_MOMENTS_KERNEL");
    int cpu_variant = (cl->type & CL_DEVICE_TYPE_CPU) != 0;
    if (which && !strcmp(which, "lanes")) cpu_variant = 0;
    if (which && !strcmp(which, "cpu")) cpu_variant = 1;
    st = tsr_cl_kernel(cl, "moments", opts, cpu_variant ? "moment_monomials_cpu" : "moment_monomials", &k, err);
    /* In a shuffled soup each launch gets its triangles' corners gathered in chunk order (9
     * doubles each, with an identity index: triangle j is corners 3j..3j+2, item j is triangle
     * j): there the kernel's own reads of tile-ordered triangles were a dependent cache miss
     * each, five times slower than one parallel gather on the host. A coherent soup (a sample of
     * consecutive items mostly within a few cache lines of each other) is read in place. Either
     * way the arithmetic, and so every sum, is the same. */
    int gather = scattered(mesh, plan);
    size_t max_items = 0;
    for (size_t begin = 0; gather && begin < plan->n_chunks; begin += batch) {
      size_t end = begin + batch < plan->n_chunks ? begin + batch : plan->n_chunks;
      size_t m = (size_t)plan->chunk_first[end - 1] + plan->chunk_count[end - 1] - plan->chunk_first[begin];
      if (m > max_items) max_items = m;
    }
    double *corners = gather ? tsr_alloc_array(9 * max_items + 9, sizeof(double)) : NULL;
    uint32_t *ident = gather ? tsr_alloc_array(3 * max_items + 3, sizeof(uint32_t)) : NULL;
    uint32_t *first = gather ? tsr_alloc_array(batch + 1, sizeof(uint32_t)) : NULL;
    if (!st && gather && (!corners || !ident || !first)) st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for moment batches");
    for (size_t j = 0; !st && gather && j < 3 * max_items; ++j) ident[j] = (uint32_t)j;
    if (!st && !gather) {
      st = tsr_cl_buffer_in(cl, mesh->positions, 3 * mesh->n_vertices * sizeof(double), &b[0], err);
      if (!st) st = tsr_cl_buffer_in(cl, mesh->triangles, 3 * mesh->n_triangles * sizeof(uint32_t), &b[1], err);
      if (!st) st = tsr_cl_buffer_in(cl, plan->items, plan->n_items * sizeof(uint32_t), &b[2], err);
      if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_first, plan->n_chunks * sizeof(uint32_t), &b[3], err);
      if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_count, plan->n_chunks * sizeof(uint32_t), &b[4], err);
      if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_shape, plan->n_chunks * sizeof(uint32_t), &b[5], err);
    }
    if (!st) st = tsr_cl_buffer_in(cl, origin, 3 * plan->n_shapes * sizeof(double), &b[6], err);
    if (!st) st = tsr_cl_buffer_out(cl, batch * (size_t)nmon * sizeof(double), &b[7], err);
    for (size_t begin = 0; !st && begin < plan->n_chunks; begin += batch) {
      size_t end = begin + batch < plan->n_chunks ? begin + batch : plan->n_chunks;
      cl_uint base = (cl_uint)begin, n = (cl_uint)(end - begin);
      if (gather) {
        size_t i0 = plan->chunk_first[begin], m = (size_t)plan->chunk_first[end - 1] + plan->chunk_count[end - 1] - i0;
        #pragma omp parallel for num_threads(tsr_device_threads(device)) schedule(static)
        for (size_t j = 0; j < m; ++j) {
          uint32_t t = plan->items[i0 + j];
          for (int c = 0; c < 3; ++c)
            memcpy(corners + 9 * j + 3 * c, mesh->positions + 3 * (size_t)mesh->triangles[3 * (size_t)t + c], 3 * sizeof(double));
        }
        for (size_t c = begin; c < end; ++c) first[c - begin] = (uint32_t)(plan->chunk_first[c] - i0);
        for (int i = 0; i < 6; ++i)
          if (b[i]) clReleaseMemObject(b[i]), b[i] = NULL;
        st = tsr_cl_buffer_in(cl, corners, 9 * m * sizeof(double), &b[0], err);
        if (!st) st = tsr_cl_buffer_in(cl, ident, 3 * m * sizeof(uint32_t), &b[1], err);
        if (!st) st = tsr_cl_buffer_in(cl, ident, m * sizeof(uint32_t), &b[2], err);
        if (!st) st = tsr_cl_buffer_in(cl, first, (end - begin) * sizeof(uint32_t), &b[3], err);
        if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_count + begin, (end - begin) * sizeof(uint32_t), &b[4], err);
        if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_shape + begin, (end - begin) * sizeof(uint32_t), &b[5], err);
        if (st) break;
        base = 0;
      }
      st = tsr_cl_set_args(k, err, sizeof(cl_mem), &b[0], sizeof(cl_mem), &b[1], sizeof(cl_mem), &b[2], sizeof(cl_mem),
                           &b[3], sizeof(cl_mem), &b[4], sizeof(cl_mem), &b[5], sizeof(cl_mem), &b[6], sizeof(cl_uint),
                           &base, sizeof(cl_uint), &n, sizeof(cl_mem), &b[7], (size_t)0);
      if (st) break;
      st = tsr_cl_launch_1d(cl, k, n, 16, "moment_monomials", err);
      if (!st) st = tsr_cl_read(cl, b[7], (size_t)n * nmon * sizeof(double), partial, "moment_monomials", err);
      if (st) break;
      accumulate(plan, begin, end, nmon, partial, sums);
    }
    free(corners), free(ident), free(first);
    for (int i = 0; i < 8; ++i)
      if (b[i]) clReleaseMemObject(b[i]);
    if (k) clReleaseKernel(k);
    free(partial);
    return st;
  }
#endif
  for (size_t begin = 0; begin < plan->n_chunks; begin += batch) {
    size_t end = begin + batch < plan->n_chunks ? begin + batch : plan->n_chunks;
    tsr_moment_monomials_reference(mesh, plan, origin, P, begin, end, tsr_device_threads(device), partial);
    accumulate(plan, begin, end, nmon, partial, sums);
  }
  free(partial);
  return st;
}

/* ---- public entry points ------------------------------------------------------------------ */
void tsr_moments_free(tsr_moments *m) {
  if (!m) return;
  free(m->area);
  free(m->centroid);
  free(m->coeffs);
  free(m->monomials);
  memset(m, 0, sizeof *m);
}

tsr_status tsr_moments_compute(const tsr_soup *soup, size_t n_shapes, const size_t *offsets, const uint32_t *triangles,
                               const uint8_t *degenerate, const tsr_moments_options *options, tsr_device *device,
                               tsr_moments *out, tsr_error *err) {
  tsr_moments_options o = {0};
  if (options) o = *options;
  memset(out, 0, sizeof *out);
  int order = o.max_order ? o.max_order : 2 * TSR_MOMENT_MAX_P;
  if (order < 2 || order > 2 * TSR_MOMENT_MAX_P || (order & 1))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "moment order must be even, from 2 to %d (got %d)", 2 * TSR_MOMENT_MAX_P, order);
  int P = order / 2;
  size_t nc = tsr_moment_count(P);
  out->P = P;
  out->n_shapes = n_shapes;
  out->n_coeffs = nc;
  out->area = tsr_calloc_array(n_shapes, sizeof(double));
  out->centroid = tsr_calloc_array(3 * n_shapes, sizeof(double));
  out->coeffs = tsr_calloc_array(n_shapes * nc, sizeof(double));
  out->monomials = tsr_calloc_array(n_shapes * nc, sizeof(double));
  double *origin = tsr_alloc_array(3 * n_shapes, sizeof(double));
  if (!out->area || !out->centroid || !out->coeffs || !out->monomials || !origin) {
    free(origin);
    tsr_moments_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for moments of %zu shapes", n_shapes);
  }
  double t0 = tsr_now();
  tsr_chunk_plan plan;
  tsr_status st = tsr_chunk_plan_build(n_shapes, offsets, triangles, degenerate, o.chunk_size, &plan, err);
  if (st) {
    free(origin);
    tsr_moments_free(out);
    return st;
  }
  out->n_triangles = plan.n_items;
  /* reference point of each shape for the centroid sums: its first vertex */
  for (size_t s = 0; s < n_shapes; ++s) {
    uint32_t t = offsets[s + 1] > offsets[s] ? triangles[offsets[s]] : 0;
    const double *v = soup->n_triangles ? soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)t] : (double[3]){0, 0, 0};
    memcpy(origin + 3 * s, v, 3 * sizeof(double));
  }
  tsr_mesh_view mesh = {soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles};
  double *partial = tsr_alloc_array(4 * plan.n_chunks, sizeof(double));
  double *sums = tsr_alloc_array(n_shapes * nc, sizeof(double));
  if (!partial || !sums) st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for moments");
  if (!st) st = tsr_tile_sums(device, &mesh, &plan, origin, partial, err);
  if (!st) {
    for (size_t s = 0; s < n_shapes; ++s) {
      double a = 0, c[3] = {0, 0, 0};
      for (size_t k = plan.shape_chunks[s]; k < plan.shape_chunks[s + 1]; ++k) {
        a += partial[4 * k];
        for (int d = 0; d < 3; ++d) c[d] += partial[4 * k + 1 + d];
      }
      out->area[s] = a;
      for (int d = 0; d < 3; ++d) out->centroid[3 * s + d] = origin[3 * s + d] + (a > 0 ? c[d] / a : 0.0);
    }
    out->time_centroid_s = tsr_now() - t0;
    double t1 = tsr_now();
    st = tsr_moment_monomials(device, &mesh, &plan, out->centroid, P, sums, err);
    out->time_integrals_s = tsr_now() - t1;
  }
  if (!st) {
    double t2 = tsr_now();
    memcpy(out->monomials, sums, n_shapes * nc * sizeof(double));
    #pragma omp parallel for num_threads(tsr_device_threads(device)) schedule(static)
    for (size_t s = 0; s < n_shapes; ++s) tsr_moments_from_monomials(P, out->monomials + s * nc, out->coeffs + s * nc);
    out->time_transform_s = tsr_now() - t2;
  }
  free(partial);
  free(sums);
  free(origin);
  tsr_chunk_plan_free(&plan);
  if (st) tsr_moments_free(out);
  return st;
}

tsr_status tsr_moments_of_tiles(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_moments_options *options,
                                tsr_device *device, tsr_moments *out, tsr_error *err) {
  return tsr_moments_compute(soup, tiles->n_tiles, tiles->tile_offsets, tiles->tile_triangles, tiles->degenerate, options,
                             device, out, err);
}

tsr_status tsr_moments_of_soup(const tsr_soup *soup, const uint8_t *degenerate, const tsr_moments_options *options,
                               tsr_device *device, tsr_moments *out, tsr_error *err) {
  uint32_t *all = tsr_alloc_array(soup->n_triangles, sizeof(uint32_t));
  if (!all) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
  for (size_t t = 0; t < soup->n_triangles; ++t) all[t] = (uint32_t)t;
  size_t offsets[2] = {0, soup->n_triangles};
  tsr_status st = tsr_moments_compute(soup, 1, offsets, all, degenerate, options, device, out, err);
  free(all);
  return st;
}
