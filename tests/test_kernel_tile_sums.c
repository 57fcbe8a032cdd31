/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Kernel vs C reference: tile sums (area and area-weighted centroid) on random meshes of
 * random sizes. Fresh seed each run (printed on failure); the device output is poisoned
 * (TESSERA_CL_POISON) so an element the kernel does not write fails; every element is
 * compared with an absolute + relative tolerance. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "chunks.h"
#include "opencl_test.h"
#include "tile_sums.h"

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *cl = tsr_test_open_opencl();
  if (!cl) return tsr_test_finish_no_opencl();
  tsr_device *cpu;
  tsr_error e;
  tsr_device_options copt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&copt, &cpu, &e) == TSR_OK, "cpu device: %s", e.message);
  for (int trial = 0; trial < 25; ++trial) {
    size_t n_shapes = 1 + tsr_rng_next(&rng) % 60;
    size_t nt = 0;
    size_t *offsets = malloc((n_shapes + 1) * sizeof(size_t));
    offsets[0] = 0;
    for (size_t s = 0; s < n_shapes; ++s) {
      size_t k = (tsr_rng_uniform(&rng) < 0.3) ? 1 + tsr_rng_next(&rng) % 5 : 1 + tsr_rng_next(&rng) % 700;
      offsets[s + 1] = offsets[s] + k;
      nt += k;
    }
    size_t nv = nt + 2 + tsr_rng_next(&rng) % (2 * nt + 1);
    double scale = pow(10.0, tsr_rng_range(&rng, -3, 4)), shift = pow(10.0, tsr_rng_range(&rng, -2, 5));
    double *pos = malloc(3 * nv * sizeof(double));
    for (size_t i = 0; i < 3 * nv; ++i) pos[i] = shift + scale * tsr_rng_range(&rng, -1, 1);
    uint32_t *tri = malloc(3 * nt * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * nt; ++i) tri[i] = (uint32_t)(tsr_rng_next(&rng) % nv);
    /* every third trial, the last shape also takes some triangles of the others: shapes that
     * share triangles take the one-step kernel, the others the two-step one */
    int overlap = trial % 3 == 2;
    size_t extra = overlap ? 1 + tsr_rng_next(&rng) % 50 : 0;
    uint32_t *members = malloc((nt + extra) * sizeof(uint32_t));
    for (size_t i = 0; i < nt; ++i) members[i] = (uint32_t)i;
    for (size_t i = nt; i > 1; --i) { /* shapes own random triangles */
      size_t j = tsr_rng_next(&rng) % i;
      uint32_t t = members[i - 1];
      members[i - 1] = members[j];
      members[j] = t;
    }
    for (size_t i = 0; i < extra; ++i) members[nt + i] = (uint32_t)(tsr_rng_next(&rng) % nt);
    offsets[n_shapes] += extra;
    uint8_t *degenerate = calloc(nt, 1);
    for (size_t i = 0; i < nt; ++i) degenerate[i] = tsr_rng_uniform(&rng) < 0.05;
    uint32_t chunk = (uint32_t)(1 + tsr_rng_next(&rng) % 100);
    tsr_chunk_plan plan;
    CHECK(tsr_chunk_plan_build(n_shapes, offsets, members, degenerate, chunk, &plan, &e) == TSR_OK, "plan: %s", e.message);
    double *origin = malloc(3 * n_shapes * sizeof(double));
    for (size_t i = 0; i < 3 * n_shapes; ++i) origin[i] = shift + scale * tsr_rng_range(&rng, -1, 1);
    double *ref = malloc(4 * plan.n_chunks * sizeof(double) + 8), *dev = malloc(4 * plan.n_chunks * sizeof(double) + 8);
    for (size_t i = 0; i < 4 * plan.n_chunks; ++i) ref[i] = dev[i] = NAN;
    tsr_mesh_view mesh = {pos, nv, tri, nt};
    tsr_tile_sums_reference(&mesh, &plan, origin, 1 + trial % 2, ref);
    CHECK(tsr_tile_sums(cl, &mesh, &plan, origin, dev, &e) == TSR_OK, "kernel: %s", e.message);
    /* the C path (two steps when the shapes are disjoint) adds the same terms in the same
     * order as the one-step reference: equal bit for bit */
    double *cpu_out = malloc(4 * plan.n_chunks * sizeof(double) + 8);
    for (size_t i = 0; i < 4 * plan.n_chunks; ++i) cpu_out[i] = NAN;
    CHECK(tsr_tile_sums(cpu, &mesh, &plan, origin, cpu_out, &e) == TSR_OK, "cpu: %s", e.message);
    CHECK(!memcmp(cpu_out, ref, 4 * plan.n_chunks * sizeof(double)), "trial %d (%s shapes): the C path differs from the reference",
          trial, overlap ? "overlapping" : "disjoint");
    free(cpu_out);
    size_t bad = 0;
    for (size_t c = 0; c < plan.n_chunks; ++c) {
      /* sums of up to `chunk` terms of size ~ scale^2 (area) and scale^3 (moment) */
      double tol_a = 1e-13 * scale * scale * plan.chunk_count[c], tol_m = 1e-13 * scale * scale * scale * 4 * plan.chunk_count[c];
      for (int k = 0; k < 4; ++k)
        if (!tsr_close(dev[4 * c + k], ref[4 * c + k], k ? tol_m : tol_a, 1e-12) && bad++ < 5)
          CHECK(0, "trial %d chunk %zu/%zu component %d: kernel %.17g, reference %.17g", trial, c, plan.n_chunks, k,
                dev[4 * c + k], ref[4 * c + k]);
    }
    tsr_chunk_plan_free(&plan);
    free(offsets), free(pos), free(tri), free(members), free(degenerate), free(origin), free(ref), free(dev);
  }
  tsr_device_close(cl);
  tsr_device_close(cpu);
  return tsr_test_finish();
}
