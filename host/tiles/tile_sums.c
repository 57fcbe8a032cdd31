/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Tile statistics (thesis ch. 2, Table 2.2 reports tiles; the area and centroid are the
 * order-0/1 surface moments every later stage is centred on). The OpenCL kernel is
 * kernels/tile_sums.cl; this file holds its C reference, the dispatch and tsr_tiles_measure. */
#include <math.h>
#include <omp.h>
#include <string.h>

#include "cl_runtime.h"
#include "tessera/tiles.h"
#include "tile_sums.h"
#include "util.h"

/* One triangle's area and area * (centroid - o): the term every sum below adds up. */
static inline void triangle_term(const tsr_mesh_view *mesh, uint32_t t, const double *o, double w[4]) {
  const uint32_t *tv = mesh->triangles + 3 * (size_t)t;
  double p[3][3];
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < 3; ++d) p[k][d] = mesh->positions[3 * (size_t)tv[k] + d] - o[d];
  double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
  double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double a = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  w[0] = a;
  for (int d = 0; d < 3; ++d) w[1 + d] = a * (p[0][d] + p[1][d] + p[2][d]) / 3.0;
}

void tsr_tile_sums_reference(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan, const double *origin,
                             int threads, double *out) {
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(static)
  for (size_t c = 0; c < plan->n_chunks; ++c) {
    const double *o = origin + 3 * (size_t)plan->chunk_shape[c];
    double s[4] = {0, 0, 0, 0};
    for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
      double w[4];
      triangle_term(mesh, plan->items[plan->chunk_first[c] + i], o, w);
      for (int k = 0; k < 4; ++k) s[k] += w[k];
    }
    for (int k = 0; k < 4; ++k) out[4 * c + k] = s[k];
  }
}

void tsr_triangle_terms_reference(const tsr_mesh_view *mesh, const uint32_t *shape_of_triangle, const double *origin,
                                  int threads, double *terms) {
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(static)
  for (size_t t = 0; t < mesh->n_triangles; ++t) {
    uint32_t s = shape_of_triangle[t];
    if (s == UINT32_MAX)
      terms[4 * t] = terms[4 * t + 1] = terms[4 * t + 2] = terms[4 * t + 3] = 0.0;
    else
      triangle_term(mesh, (uint32_t)t, origin + 3 * (size_t)s, terms + 4 * t);
  }
}

void tsr_chunk_term_sums_reference(const double *terms, const tsr_chunk_plan *plan, int threads, double *out) {
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(static)
  for (size_t c = 0; c < plan->n_chunks; ++c) {
    double s[4] = {0, 0, 0, 0};
    for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
      const double *w = terms + 4 * (size_t)plan->items[plan->chunk_first[c] + i];
      for (int k = 0; k < 4; ++k) s[k] += w[k];
    }
    for (int k = 0; k < 4; ++k) out[4 * c + k] = s[k];
  }
}

/* shape_of_triangle for a plan whose shapes share no triangle and cover at least half of the
 * soup (then the two-step sums read the soup in order); NULL otherwise, or without memory. */
static uint32_t *disjoint_shapes(const tsr_mesh_view *mesh, const tsr_chunk_plan *plan, int threads) {
  if (plan->n_items < mesh->n_triangles / 2 || mesh->n_triangles > UINT32_MAX) return NULL;
  uint32_t *shape_of = tsr_alloc_array(mesh->n_triangles, sizeof(uint32_t));
  if (!shape_of) return NULL;
  memset(shape_of, 0xff, mesh->n_triangles * sizeof(uint32_t));
  int shared = 0;
  #pragma omp parallel for num_threads(tsr_threads(threads)) schedule(static) reduction(| : shared)
  for (size_t c = 0; c < plan->n_chunks; ++c)
    for (uint32_t i = 0; i < plan->chunk_count[c]; ++i) {
      uint32_t t = plan->items[plan->chunk_first[c] + i];
      shared |= __atomic_exchange_n(&shape_of[t], plan->chunk_shape[c], __ATOMIC_RELAXED) != UINT32_MAX;
    }
  if (shared) {
    free(shape_of);
    return NULL;
  }
  return shape_of;
}

#ifdef TESSERA_HAVE_OPENCL
static tsr_status tile_sums_opencl(tsr_cl *cl, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                   const double *origin, double *out, tsr_error *err) {
  cl_kernel k = NULL;
  cl_mem b[8] = {0};
  tsr_status st = tsr_cl_kernel(cl, "tile_sums", "", "tile_sums", &k, err);
  if (!st) st = tsr_cl_buffer_in(cl, mesh->positions, 3 * mesh->n_vertices * sizeof(double), &b[0], err);
  if (!st) st = tsr_cl_buffer_in(cl, mesh->triangles, 3 * mesh->n_triangles * sizeof(uint32_t), &b[1], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->items, plan->n_items * sizeof(uint32_t), &b[2], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_first, plan->n_chunks * sizeof(uint32_t), &b[3], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_count, plan->n_chunks * sizeof(uint32_t), &b[4], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_shape, plan->n_chunks * sizeof(uint32_t), &b[5], err);
  if (!st) st = tsr_cl_buffer_in(cl, origin, 3 * plan->n_shapes * sizeof(double), &b[6], err);
  if (!st) st = tsr_cl_buffer_out(cl, 4 * plan->n_chunks * sizeof(double), &b[7], err);
  cl_uint n = (cl_uint)plan->n_chunks;
  if (!st)
    st = tsr_cl_set_args(k, err, sizeof(cl_mem), &b[0], sizeof(cl_mem), &b[1], sizeof(cl_mem), &b[2], sizeof(cl_mem),
                         &b[3], sizeof(cl_mem), &b[4], sizeof(cl_mem), &b[5], sizeof(cl_mem), &b[6], sizeof(cl_uint), &n,
                         sizeof(cl_mem), &b[7], (size_t)0);
  if (!st) st = tsr_cl_launch_1d(cl, k, n, 64, "tile_sums", err);
  if (!st) st = tsr_cl_read(cl, b[7], 4 * plan->n_chunks * sizeof(double), out, "tile_sums", err);
  for (int i = 0; i < 8; ++i)
    if (b[i]) clReleaseMemObject(b[i]);
  if (k) clReleaseKernel(k);
  return st;
}

static tsr_status tile_sums_two_step_opencl(tsr_cl *cl, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                                            const uint32_t *shape_of, const double *origin, double *out, tsr_error *err) {
  cl_kernel k1 = NULL, k2 = NULL;
  cl_mem b[9] = {0};
  tsr_status st = tsr_cl_kernel(cl, "tile_sums", "", "triangle_terms", &k1, err);
  if (!st) st = tsr_cl_kernel(cl, "tile_sums", "", "chunk_term_sums", &k2, err);
  if (!st) st = tsr_cl_buffer_in(cl, mesh->positions, 3 * mesh->n_vertices * sizeof(double), &b[0], err);
  if (!st) st = tsr_cl_buffer_in(cl, mesh->triangles, 3 * mesh->n_triangles * sizeof(uint32_t), &b[1], err);
  if (!st) st = tsr_cl_buffer_in(cl, shape_of, mesh->n_triangles * sizeof(uint32_t), &b[2], err);
  if (!st) st = tsr_cl_buffer_in(cl, origin, 3 * plan->n_shapes * sizeof(double), &b[3], err);
  if (!st) st = tsr_cl_buffer_out(cl, 4 * mesh->n_triangles * sizeof(double), &b[4], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->items, plan->n_items * sizeof(uint32_t), &b[5], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_first, plan->n_chunks * sizeof(uint32_t), &b[6], err);
  if (!st) st = tsr_cl_buffer_in(cl, plan->chunk_count, plan->n_chunks * sizeof(uint32_t), &b[7], err);
  if (!st) st = tsr_cl_buffer_out(cl, 4 * plan->n_chunks * sizeof(double), &b[8], err);
  cl_uint nt = (cl_uint)mesh->n_triangles, nc = (cl_uint)plan->n_chunks;
  if (!st)
    st = tsr_cl_set_args(k1, err, sizeof(cl_mem), &b[0], sizeof(cl_mem), &b[1], sizeof(cl_mem), &b[2], sizeof(cl_mem), &b[3],
                         sizeof(cl_uint), &nt, sizeof(cl_mem), &b[4], (size_t)0);
  if (!st)
    st = tsr_cl_set_args(k2, err, sizeof(cl_mem), &b[4], sizeof(cl_mem), &b[5], sizeof(cl_mem), &b[6], sizeof(cl_mem), &b[7],
                         sizeof(cl_uint), &nc, sizeof(cl_mem), &b[8], (size_t)0);
  if (!st) st = tsr_cl_launch_1d(cl, k1, nt, 64, "triangle_terms", err);
  if (!st) st = tsr_cl_launch_1d(cl, k2, nc, 64, "chunk_term_sums", err);
  if (!st) st = tsr_cl_read(cl, b[8], 4 * plan->n_chunks * sizeof(double), out, "chunk_term_sums", err);
  for (int i = 0; i < 9; ++i)
    if (b[i]) clReleaseMemObject(b[i]);
  if (k1) clReleaseKernel(k1);
  if (k2) clReleaseKernel(k2);
  return st;
}
#endif

tsr_status tsr_tile_sums(tsr_device *device, const tsr_mesh_view *mesh, const tsr_chunk_plan *plan,
                         const double *origin, double *out, tsr_error *err) {
  int threads = tsr_device_threads(device);
  uint32_t *shape_of = disjoint_shapes(mesh, plan, threads);
  double *terms = NULL;
  tsr_status st = TSR_OK;
#ifdef TESSERA_HAVE_OPENCL
  if (tsr_device_is_opencl(device)) {
    if (shape_of && 4 * mesh->n_triangles * sizeof(double) <= device->cl.max_alloc)
      st = tile_sums_two_step_opencl(&device->cl, mesh, plan, shape_of, origin, out, err);
    else
      st = tile_sums_opencl(&device->cl, mesh, plan, origin, out, err);
    free(shape_of);
    return st;
  }
#endif
  if (shape_of) terms = tsr_alloc_array(mesh->n_triangles, 4 * sizeof(double));
  if (terms) {
    tsr_triangle_terms_reference(mesh, shape_of, origin, threads, terms);
    tsr_chunk_term_sums_reference(terms, plan, threads, out);
  } else {
    tsr_tile_sums_reference(mesh, plan, origin, threads, out);
  }
  free(terms), free(shape_of);
  return st;
}

/* Counts, degenerate counts and bounding boxes of every tile. Min and max do not depend on the
 * order they are taken in, so the soup is streamed in triangle order into per-thread boxes
 * (reading a shuffled soup tile by tile is a cache miss per triangle), unless the tiles are
 * so many that per-thread boxes would cost more memory than the soup's corner indices. */
static void measure_bounds(const tsr_soup *soup, tsr_tiles *tiles, int threads) {
  size_t nk = tiles->n_tiles, nt = tiles->n_triangles;
  double *box = NULL;
  uint32_t *ndeg = NULL;
  if ((double)nk * (double)threads * 52.0 <= 12.0 * (double)nt + 65536.0) {
    box = tsr_alloc_array((size_t)threads * nk, 6 * sizeof(double));
    ndeg = tsr_calloc_array((size_t)threads * nk, sizeof(uint32_t));
  }
  if (box && ndeg) {
    #pragma omp parallel num_threads(threads)
    {
      int me = omp_get_thread_num();
      double *B = box + (size_t)me * nk * 6;
      uint32_t *D = ndeg + (size_t)me * nk;
      for (size_t k = 0; k < nk; ++k)
        for (int d = 0; d < 3; ++d) B[6 * k + d] = INFINITY, B[6 * k + 3 + d] = -INFINITY;
      #pragma omp for schedule(static)
      for (size_t t = 0; t < nt; ++t) {
        size_t k = tiles->tile_of_triangle[t];
        D[k] += tiles->degenerate[t] != 0;
        double *bk = B + 6 * k;
        for (int c = 0; c < 3; ++c) {
          const double *p = soup->positions + 3 * (size_t)soup->triangles[3 * t + c];
          for (int d = 0; d < 3; ++d) {
            if (p[d] < bk[d]) bk[d] = p[d];
            if (p[d] > bk[3 + d]) bk[3 + d] = p[d];
          }
        }
      }
    }
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t k = 0; k < nk; ++k) {
      tsr_tile_info *ti = &tiles->info[k];
      ti->n_triangles = (uint32_t)(tiles->tile_offsets[k + 1] - tiles->tile_offsets[k]);
      ti->n_degenerate = 0;
      for (int d = 0; d < 3; ++d) ti->bbox_min[d] = INFINITY, ti->bbox_max[d] = -INFINITY;
      for (int th = 0; th < threads; ++th) {
        const double *bk = box + ((size_t)th * nk + k) * 6;
        ti->n_degenerate += ndeg[(size_t)th * nk + k];
        for (int d = 0; d < 3; ++d) {
          ti->bbox_min[d] = fmin(ti->bbox_min[d], bk[d]);
          ti->bbox_max[d] = fmax(ti->bbox_max[d], bk[3 + d]);
        }
      }
    }
  } else {
    #pragma omp parallel for num_threads(threads) schedule(dynamic, 256)
    for (size_t k = 0; k < nk; ++k) {
      tsr_tile_info *ti = &tiles->info[k];
      size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
      ti->n_triangles = (uint32_t)(e - b);
      ti->n_degenerate = 0;
      for (int d = 0; d < 3; ++d) ti->bbox_min[d] = INFINITY, ti->bbox_max[d] = -INFINITY;
      for (size_t i = b; i < e; ++i) {
        uint32_t t = tiles->tile_triangles[i];
        ti->n_degenerate += tiles->degenerate[t] != 0;
        for (int c = 0; c < 3; ++c) {
          const double *p = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)t + c];
          for (int d = 0; d < 3; ++d) {
            ti->bbox_min[d] = fmin(ti->bbox_min[d], p[d]);
            ti->bbox_max[d] = fmax(ti->bbox_max[d], p[d]);
          }
        }
      }
    }
  }
  free(box), free(ndeg);
}

tsr_status tsr_tiles_measure(const tsr_soup *soup, tsr_tiles *tiles, tsr_device *device, tsr_error *err) {
  double t0 = tsr_now();
  free(tiles->info);
  tiles->info = tsr_calloc_array(tiles->n_tiles, sizeof *tiles->info);
  double *origin = tsr_alloc_array(3 * tiles->n_tiles, sizeof(double));
  if (!tiles->info || !origin) {
    free(origin);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for tile statistics");
  }
  int threads = tsr_device_threads(device);
  measure_bounds(soup, tiles, threads);
  for (size_t k = 0; k < tiles->n_tiles; ++k) {
    /* a reference point inside each tile, so that the sums are taken relative to it (keeps
     * precision for tiles far from the scene origin) */
    const double *first = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)tiles->tile_triangles[tiles->tile_offsets[k]]];
    memcpy(origin + 3 * k, first, 3 * sizeof(double));
  }
  tsr_chunk_plan plan;
  tsr_status st = tsr_chunk_plan_build(tiles->n_tiles, tiles->tile_offsets, tiles->tile_triangles, tiles->degenerate, 64,
                                       &plan, err);
  if (st) {
    free(origin);
    return st;
  }
  double *partial = tsr_alloc_array(4 * plan.n_chunks, sizeof(double));
  if (!partial) {
    tsr_chunk_plan_free(&plan);
    free(origin);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for tile statistics");
  }
  tsr_mesh_view mesh = {soup->positions, soup->n_vertices, soup->triangles, soup->n_triangles};
  st = tsr_tile_sums(device, &mesh, &plan, origin, partial, err);
  if (!st) {
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t k = 0; k < tiles->n_tiles; ++k) {
      double a = 0, s[3] = {0, 0, 0};
      for (size_t c = plan.shape_chunks[k]; c < plan.shape_chunks[k + 1]; ++c) {
        a += partial[4 * c];
        for (int d = 0; d < 3; ++d) s[d] += partial[4 * c + 1 + d];
      }
      tiles->info[k].area = a;
      if (a > 0) {
        for (int d = 0; d < 3; ++d) tiles->info[k].centroid[d] = origin[3 * k + d] + s[d] / a;
      } else { /* no area: the mean of the corners */
        double mean[3] = {0, 0, 0};
        size_t b = tiles->tile_offsets[k], e = tiles->tile_offsets[k + 1];
        for (size_t i = b; i < e; ++i)
          for (int c = 0; c < 3; ++c) {
            const double *p = soup->positions + 3 * (size_t)soup->triangles[3 * (size_t)tiles->tile_triangles[i] + c];
            for (int d = 0; d < 3; ++d) mean[d] += p[d];
          }
        for (int d = 0; d < 3; ++d) tiles->info[k].centroid[d] = mean[d] / (3.0 * (double)(e - b));
      }
    }
  }
  free(partial);
  tsr_chunk_plan_free(&plan);
  free(origin);
  tiles->time_measure_s = tsr_now() - t0;
  return st;
}
