/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Kernel vs C reference: mean shift in Γ = R³ × RP³ (kernels/meanshift.cl against shift_point in
 * host/solvers/meanshift.c; thesis §8.3.4, App. C) on random clouds of random sizes (1 to ~20 000
 * points): a few hundred to a few clusters of random spread (from 0.01 h to 2 h, so iterates
 * take one to many steps), uniform background noise, exact duplicates, rotations near θ = π,
 * both signs of q, scales from 1e-3 to 1e3 and origins far from the points. Fresh seed each
 * run (printed on failure); the device outputs are poisoned (TESSERA_CL_POISON) so an element
 * the kernel does not write is NaN and fails; converged positions are compared with an absolute
 * + relative tolerance, labels, supports and the number of modes must be identical, modes close.
 * The batch size (TESSERA_MEANSHIFT_BATCH) is varied so several launches and a partial last one
 * run. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "opencl_test.h"
#include "tessera/meanshift.h"

static void random_unit_quaternion(tsr_rng *r, double q[4]) {
  double n;
  do {
    n = 0;
    for (int k = 0; k < 4; ++k) q[k] = tsr_rng_normal(r), n += q[k] * q[k];
  } while (n < 1e-6);
  n = sqrt(n);
  for (int k = 0; k < 4; ++k) q[k] /= n;
}

static void random_cloud(tsr_rng *r, size_t n, double eps_t, double eps_q, tsr_gamma_point *p) {
  size_t n_centres = 1 + tsr_rng_next(r) % 300;
  double spread = pow(10.0, tsr_rng_range(r, -2, log10(2.0))), span = eps_t * pow(10.0, tsr_rng_range(r, 0.5, 2.5));
  double origin[3];
  for (int d = 0; d < 3; ++d) origin[d] = tsr_rng_uniform(r) < 0.3 ? 1e3 * span * tsr_rng_normal(r) : 0;
  tsr_gamma_point *c = malloc(n_centres * sizeof *c);
  for (size_t k = 0; k < n_centres; ++k) {
    for (int d = 0; d < 3; ++d) c[k].t[d] = origin[d] + span * tsr_rng_range(r, -1, 1);
    random_unit_quaternion(r, c[k].q);
    if (k % 7 == 3) { /* near θ = π */
      c[k].q[0] = 1e-4 * tsr_rng_normal(r);
      double nn = 0;
      for (int q = 0; q < 4; ++q) nn += c[k].q[q] * c[k].q[q];
      for (int q = 0; q < 4; ++q) c[k].q[q] /= sqrt(nn);
    }
  }
  double noise_fraction = tsr_rng_uniform(r) < 0.3 ? 0 : tsr_rng_range(r, 0, 0.3);
  for (size_t i = 0; i < n; ++i) {
    if (i > 0 && tsr_rng_uniform(r) < 0.05) { /* exact duplicate */
      p[i] = p[tsr_rng_next(r) % i];
    } else if (tsr_rng_uniform(r) < noise_fraction) {
      for (int d = 0; d < 3; ++d) p[i].t[d] = origin[d] + span * tsr_rng_range(r, -1.2, 1.2);
      random_unit_quaternion(r, p[i].q);
    } else {
      const tsr_gamma_point *ck = c + tsr_rng_next(r) % n_centres;
      for (int d = 0; d < 3; ++d) p[i].t[d] = ck->t[d] + spread * eps_t * tsr_rng_normal(r) / sqrt(3.0);
      double q[4], nn = 0;
      for (int k = 0; k < 4; ++k) q[k] = ck->q[k] + 0.5 * spread * eps_q * tsr_rng_normal(r) / 2.0, nn += q[k] * q[k];
      for (int k = 0; k < 4; ++k) p[i].q[k] = q[k] / sqrt(nn);
    }
    if (tsr_rng_uniform(r) < 0.5)
      for (int k = 0; k < 4; ++k) p[i].q[k] = -p[i].q[k];
  }
  free(c);
}

/* The largest |t| coordinate: the scale of the rounding in the translation sums. */
static double max_abs_t(const tsr_gamma_point *p, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) m = fmax(m, fabs(p[i].t[d]));
  return m;
}

static void set_batch(tsr_rng *r, size_t n) {
  if (tsr_rng_uniform(r) < 0.5) {
    unsetenv("TESSERA_MEANSHIFT_BATCH");
    return;
  }
  char buf[32];
  size_t b = 1 + tsr_rng_next(r) % (n > 1 ? n : 1);
  if (tsr_rng_uniform(r) < 0.2) b = 1 + tsr_rng_next(r) % 7;
  snprintf(buf, sizeof buf, "%zu", b);
  setenv("TESSERA_MEANSHIFT_BATCH", buf, 1);
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_device *cl = tsr_test_open_opencl();
  if (!cl) return tsr_test_finish_no_opencl();
  tsr_device *cpu;
  tsr_error e;
  tsr_device_options copt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&copt, &cpu, &e) == TSR_OK, "cpu device: %s", e.message);
  size_t compared = 0, identical = 0, max_iterations = 0, capped = 0;
  for (int trial = 0; trial < 16; ++trial) {
    size_t n = trial == 0 ? 1 : (size_t)exp(tsr_rng_range(&rng, log(2.0), log(20000.0)));
    double scale = pow(10.0, tsr_rng_range(&rng, -3, 3));
    double eps_t = scale * 1e-3, eps_q = pow(10.0, tsr_rng_range(&rng, -3, -0.5));
    tsr_gamma_point *p = malloc(n * sizeof *p);
    random_cloud(&rng, n, eps_t, eps_q, p);
    tsr_meanshift_options o;
    CHECK(tsr_meanshift_options_for(eps_t, eps_q, &o, &e) == TSR_OK, "options: %s", e.message);
    if (trial % 4 == 3) o.max_iterations = 1 + (int)(tsr_rng_next(&rng) % 5); /* capped paths too */
    if (trial % 5 == 4) o.merge_radius = tsr_rng_range(&rng, 0.1, 2.0);
    tsr_meanshift_result ref, dev;
    CHECK(tsr_meanshift(cpu, p, n, &o, &ref, &e) == TSR_OK, "trial %d reference: %s", trial, e.message);
    set_batch(&rng, n);
    CHECK(tsr_meanshift(cl, p, n, &o, &dev, &e) == TSR_OK, "trial %d kernel: %s", trial, e.message);
    if (ref.n_points != n || dev.n_points != n) {
      tsr_meanshift_result_free(&ref), tsr_meanshift_result_free(&dev), free(p);
      continue;
    }
    size_t bad = 0;
    double tol_t = 1e-12 * (scale + max_abs_t(p, n));
    for (size_t i = 0; i < n; ++i) {
      const tsr_gamma_point *a = &ref.converged[i], *b = &dev.converged[i];
      int ok = 1, same = 1;
      for (int d = 0; d < 3; ++d) ok &= tsr_close(a->t[d], b->t[d], tol_t, 1e-12), same &= a->t[d] == b->t[d];
      for (int k = 0; k < 4; ++k) ok &= tsr_close(a->q[k], b->q[k], 1e-12, 1e-12), same &= a->q[k] == b->q[k];
      compared++, identical += same;
      if (!ok && bad++ < 5)
        CHECK(0, "trial %d (%zu points) point %zu: kernel (%.17g %.17g %.17g | %.17g %.17g %.17g %.17g) reference (%.17g %.17g %.17g | %.17g %.17g %.17g %.17g)",
              trial, n, i, b->t[0], b->t[1], b->t[2], b->q[0], b->q[1], b->q[2], b->q[3], a->t[0], a->t[1], a->t[2], a->q[0], a->q[1],
              a->q[2], a->q[3]);
      if (ref.label[i] != dev.label[i] && bad++ < 5)
        CHECK(0, "trial %d point %zu: label kernel %u, reference %u", trial, i, dev.label[i], ref.label[i]);
    }
    CHECK(ref.n_modes == dev.n_modes && ref.iterations == dev.iterations && ref.capped == dev.capped,
          "trial %d: kernel %zu modes (%d steps, %d capped), reference %zu (%d, %d)", trial, dev.n_modes, dev.iterations, dev.capped,
          ref.n_modes, ref.iterations, ref.capped);
    for (size_t m = 0; m < ref.n_modes && m < dev.n_modes; ++m) {
      CHECK(ref.support[m] == dev.support[m] && tsr_gamma_distance2(&ref.modes[m], &dev.modes[m], o.mu_t, o.mu_q) < 1e-18,
            "trial %d mode %zu: support kernel %u reference %u, %g apart", trial, m, dev.support[m], ref.support[m],
            sqrt(tsr_gamma_distance2(&ref.modes[m], &dev.modes[m], o.mu_t, o.mu_q)));
    }
    if ((size_t)ref.iterations > max_iterations) max_iterations = (size_t)ref.iterations;
    capped += (size_t)ref.capped;
    tsr_meanshift_result_free(&ref), tsr_meanshift_result_free(&dev);
    free(p);
  }
  unsetenv("TESSERA_MEANSHIFT_BATCH");
  printf("%zu converged points compared, %zu bit-identical; up to %zu steps, %zu capped\n", compared, identical, max_iterations, capped);
  tsr_device_close(cl);
  tsr_device_close(cpu);
  return tsr_test_finish();
}
