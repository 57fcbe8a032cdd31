/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Kernel vs C reference: moment monomial integrals (kernels/moments.cl vs
 * tsr_moment_monomials_reference) for every order 2P = 2..10 on random meshes of random
 * sizes, random shape memberships and chunk sizes. Fresh seed each run (printed on failure);
 * the device output buffer is poisoned (NaN) so a partial the kernel does not write turns the
 * shape's sum into NaN and fails; every monomial of every shape is compared with an absolute
 * tolerance scaled by Σ |e1||e2|/2 |s|^d plus a relative one. Both kernel variants run: the
 * CPU one (monomials across lanes) and the GPU one (one triangle per work-item, here with
 * TSR_VW lanes of triangles), each fed both ways (corners gathered per launch, or the soup read
 * in place: TESSERA_MOMENTS_GATHER). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "chunks.h"
#include "moments_internal.h"
#include "opencl_test.h"
#include "tsr_monomials.h"

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *cl = tsr_test_open_opencl();
  if (!cl) return tsr_test_finish_no_opencl();
  tsr_device *cpu;
  tsr_error e;
  tsr_device_options copt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&copt, &cpu, &e) == TSR_OK, "cpu device: %s", e.message);
  for (int trial = 0; trial < 20; ++trial) {
    int P = 1 + (trial / 2) % 5;
    int nmon = TSR_MONO_COUNT(P);
    size_t n_shapes = 1 + tsr_rng_next(&rng) % 40, nt = 0;
    size_t *offsets = malloc((n_shapes + 1) * sizeof(size_t));
    offsets[0] = 0;
    for (size_t s = 0; s < n_shapes; ++s) {
      size_t k = tsr_rng_uniform(&rng) < 0.3 ? 1 + tsr_rng_next(&rng) % 7 : 1 + tsr_rng_next(&rng) % 900;
      offsets[s + 1] = offsets[s] + k;
      nt += k;
    }
    if (nt == 0 || nt > (1u << 26)) continue; /* cannot happen; tells the compiler the sizes are sane */
    size_t nv = nt + 3;
    double scale = pow(10.0, tsr_rng_range(&rng, -2, 3)), shift = pow(10.0, tsr_rng_range(&rng, -1, 4));
    double *pos = malloc(3 * nv * sizeof(double));
    for (size_t i = 0; i < 3 * nv; ++i) pos[i] = shift + scale * tsr_rng_range(&rng, -1, 1);
    uint32_t *tri = calloc(3 * nt, sizeof(uint32_t)), *members = calloc(nt, sizeof(uint32_t));
    for (size_t i = 0; i < 3 * nt; ++i) tri[i] = (uint32_t)(tsr_rng_next(&rng) % nv);
    for (size_t i = 0; i < nt; ++i) members[i] = (uint32_t)(tsr_rng_next(&rng) % nt); /* shapes may share triangles */
    uint8_t *degenerate = calloc(nt, 1);
    for (size_t i = 0; i < nt; ++i) degenerate[i] = tsr_rng_uniform(&rng) < 0.03;
    tsr_chunk_plan plan;
    CHECK(tsr_chunk_plan_build(n_shapes, offsets, members, degenerate, (uint32_t)(1 + tsr_rng_next(&rng) % 130), &plan, &e) == TSR_OK,
          "plan: %s", e.message);
    double *origin = malloc(3 * n_shapes * sizeof(double));
    for (size_t i = 0; i < 3 * n_shapes; ++i) origin[i] = shift + scale * tsr_rng_range(&rng, -0.5, 0.5);
    double *ref = malloc(n_shapes * (size_t)nmon * sizeof(double)), *dev = malloc(n_shapes * (size_t)nmon * sizeof(double));
    for (size_t i = 0; i < n_shapes * (size_t)nmon; ++i) ref[i] = dev[i] = NAN;
    tsr_mesh_view mesh = {pos, nv, tri, nt};
    CHECK(tsr_moment_monomials(cpu, &mesh, &plan, origin, P, ref, &e) == TSR_OK, "reference: %s", e.message);
    const char *variant = (trial & 1) ? "lanes" : "cpu";
    setenv("TESSERA_MOMENTS_KERNEL", variant, 1);
    /* both ways of feeding the kernel: triangles gathered per launch, or read in place */
    setenv("TESSERA_MOMENTS_GATHER", (trial & 2) ? "never" : "always", 1);
    CHECK(tsr_moment_monomials(cl, &mesh, &plan, origin, P, dev, &e) == TSR_OK, "kernel: %s", e.message);
    /* scale of each shape and degree: Σ |e1||e2|/2 · max|v - o|^d */
    size_t bad = 0;
    for (size_t s = 0; s < n_shapes; ++s) {
      double sc[11] = {0};
      for (size_t c = plan.shape_chunks[s]; c < plan.shape_chunks[s + 1]; ++c)
        for (uint32_t i = 0; i < plan.chunk_count[c]; ++i) {
          const uint32_t *tv = tri + 3 * (size_t)plan.items[plan.chunk_first[c] + i];
          double r = 0, v[3][3];
          for (int k = 0; k < 3; ++k) {
            for (int d = 0; d < 3; ++d) v[k][d] = pos[3 * (size_t)tv[k] + d] - origin[3 * s + d];
            r = fmax(r, sqrt(v[k][0] * v[k][0] + v[k][1] * v[k][1] + v[k][2] * v[k][2]));
          }
          double e1[3], e2[3];
          for (int d = 0; d < 3; ++d) e1[d] = v[1][d] - v[0][d], e2[d] = v[2][d] - v[0][d];
          /* the area's rounding error is relative to |e1| |e2|, not to the area: a triangle with
           * two equal corners has area 0 in one path and a few ulps of |e1|^2 where the kernel
           * contracts the cross product into FMAs; so the scale is |e1| |e2| / 2, not the area */
          double a = 0.5 * sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]) * sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
          for (int d = 2; d <= 10; d += 2) sc[d] += a * pow(r, d);
        }
      for (int k = 0, d = 2, in_degree = 0; k < nmon; ++k) {
        if (in_degree == (d + 1) * (d + 2) / 2) d += 2, in_degree = 0;
        ++in_degree;
        double a = dev[s * nmon + k], b = ref[s * nmon + k];
        if (!tsr_close(a, b, 1e-13 * sc[d], 1e-12) && bad++ < 5)
          CHECK(0, "trial %d P=%d (%s kernel) shape %zu monomial %d (degree %d): kernel %.17g, reference %.17g", trial, P,
                variant, s, k, d, a, b);
      }
    }
    tsr_chunk_plan_free(&plan);
    free(offsets), free(pos), free(tri), free(members), free(degenerate), free(origin), free(ref), free(dev);
  }
  tsr_device_close(cl);
  tsr_device_close(cpu);
  return tsr_test_finish();
}
