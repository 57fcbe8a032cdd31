/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Mean shift in Γ = R³ × RP³, the C reference (host/solvers/meanshift.c; thesis §8.3.4, App. C):
 * - the metric against an independent evaluation (the angle of the relative rotation matrix);
 * - clouds of known centres (noise 0.05 h, or 0.4 h per part so that iterates take several
 *   steps; both signs of q mixed; centres near θ = π, where the canonical sign of q is fragile)
 *   plus isolated outliers: one mode per centre, found with the right support and position, every point labelled with its centre's mode; outliers alone;
 * - every converged position checked against a brute-force flat mean shift (all points scanned,
 *   no grid) run from the same start;
 * - merging: two centres closer than merge_radius but farther than h apart are one mode; with a
 *   smaller merge radius two;
 * - order independence: a random permutation of the input (and random sign flips of q) gives
 *   the same modes, bit for bit, and the permuted labels;
 * - thread counts 1 and N give identical results;
 * - bad input: non-unit or non-finite quaternion, bad options.
 * Fresh seed each run (printed on failure; TESSERA_TEST_SEED replays). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "tessera/device.h"
#include "tessera/meanshift.h"

static double tsr_sq(double x) { return x * x; }

static void random_unit_quaternion(tsr_rng *r, double q[4]) {
  double n;
  do {
    n = 0;
    for (int k = 0; k < 4; ++k) q[k] = tsr_rng_normal(r), n += q[k] * q[k];
  } while (n < 1e-6);
  n = sqrt(n);
  for (int k = 0; k < 4; ++k) q[k] /= n;
}

static void quat_mul(const double a[4], const double b[4], double r[4]) {
  r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static void quat_to_matrix(const double q[4], double R[9]) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

/* q perturbed by a rotation of angle `angle` about a random axis; sign flipped at random. */
static void perturb(tsr_rng *r, const double q[4], double angle, double out[4]) {
  double axis[3], n = 0;
  for (int d = 0; d < 3; ++d) axis[d] = tsr_rng_normal(r), n += axis[d] * axis[d];
  n = sqrt(n);
  double dq[4] = {cos(angle / 2), sin(angle / 2) * axis[0] / n, sin(angle / 2) * axis[1] / n, sin(angle / 2) * axis[2] / n};
  quat_mul(dq, q, out);
  if (tsr_rng_uniform(r) < 0.5)
    for (int k = 0; k < 4; ++k) out[k] = -out[k];
}

/* Independent θ: the angle of R_a^T R_b from its trace. */
static double angle_by_matrix(const double qa[4], const double qb[4]) {
  double A[9], B[9], tr = 0;
  quat_to_matrix(qa, A), quat_to_matrix(qb, B);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) tr += A[3 * k + i] * B[3 * k + i];
  double c = (tr - 1) / 2;
  c = c > 1 ? 1 : c < -1 ? -1 : c;
  return acos(c);
}

/* Brute-force flat mean shift from x (every point scanned in input order; the sum is formed
 * with the same alignment rule but an independent membership test by the matrix angle). */
static void brute_shift(const tsr_gamma_point *p, size_t n, const tsr_meanshift_options *o, tsr_gamma_point *x) {
  double h = o->bandwidth, conv = o->convergence > 0 ? o->convergence : 1e-3 * h;
  int cap = o->max_iterations > 0 ? o->max_iterations : 100;
  for (int it = 0; it < cap; ++it) {
    double st[3] = {0}, sq[4] = {0};
    size_t c = 0;
    for (size_t i = 0; i < n; ++i) {
      double dt2 = 0;
      for (int d = 0; d < 3; ++d) dt2 += tsr_sq(p[i].t[d] - x->t[d]);
      double th = angle_by_matrix(x->q, p[i].q);
      if (o->mu_t * dt2 + o->mu_q * th * th > h * h) continue;
      double dot = 0;
      for (int k = 0; k < 4; ++k) dot += p[i].q[k] * x->q[k];
      double s = dot < 0 ? -1 : 1;
      for (int d = 0; d < 3; ++d) st[d] += p[i].t[d];
      for (int k = 0; k < 4; ++k) sq[k] += s * p[i].q[k];
      ++c;
    }
    if (!c) return;
    tsr_gamma_point y;
    double nq = sqrt(sq[0] * sq[0] + sq[1] * sq[1] + sq[2] * sq[2] + sq[3] * sq[3]);
    for (int d = 0; d < 3; ++d) y.t[d] = st[d] / (double)c;
    for (int k = 0; k < 4; ++k) y.q[k] = sq[k] / nq;
    double step2 = tsr_gamma_distance2(x, &y, o->mu_t, o->mu_q);
    *x = y;
    if (step2 < conv * conv) return;
  }
}

typedef struct {
  tsr_gamma_point *p;
  size_t n;
  int *truth; /* centre of each point, -1 for outliers */
  size_t n_centres;
  tsr_gamma_point *centre;
  size_t *count;
} cloud;

static void cloud_free(cloud *c) { free(c->p), free(c->truth), free(c->centre), free(c->count), memset(c, 0, sizeof *c); }

/* n_centres centres, well separated (≥ 4 h apart in the metric), each with 1 + a random number
 * of points, noise of at most `noise` h in each part; n_out outliers far from everything. eps_t
 * and eps_q: the tolerances (mu = 1 / eps², h = 1). */
static void make_cloud(tsr_rng *r, size_t n_centres, size_t max_per, size_t n_out, double eps_t, double eps_q, double noise, cloud *c) {
  memset(c, 0, sizeof *c);
  c->n_centres = n_centres;
  c->centre = calloc(n_centres, sizeof *c->centre);
  c->count = calloc(n_centres, sizeof *c->count);
  size_t total = n_out;
  for (size_t k = 0; k < n_centres; ++k) c->count[k] = (noise > 0.1 ? 10 : 2) + tsr_rng_next(r) % max_per, total += c->count[k];
  c->p = malloc(total * sizeof *c->p), c->truth = malloc(total * sizeof *c->truth);
  tsr_meanshift_options o;
  tsr_error e;
  tsr_meanshift_options_for(eps_t, eps_q, &o, &e);
  double span = 20 * eps_t * cbrt((double)n_centres + n_out);
  for (size_t k = 0; k < n_centres; ++k) {
    for (int attempt = 0;; ++attempt) {
      for (int d = 0; d < 3; ++d) c->centre[k].t[d] = span * tsr_rng_range(r, -1, 1);
      random_unit_quaternion(r, c->centre[k].q);
      if (k % 5 == 1) { /* a rotation by nearly π: w ~ 0, q and -q both near the canonical boundary */
        c->centre[k].q[0] = 1e-3 * tsr_rng_normal(r);
        double nn = 0;
        for (int q = 0; q < 4; ++q) nn += c->centre[k].q[q] * c->centre[k].q[q];
        for (int q = 0; q < 4; ++q) c->centre[k].q[q] /= sqrt(nn);
      }
      int ok = 1;
      for (size_t m = 0; m < k && ok; ++m) ok = tsr_gamma_distance2(&c->centre[k], &c->centre[m], o.mu_t, o.mu_q) > 16;
      if (ok || attempt > 1000) break;
    }
  }
  size_t i = 0;
  for (size_t k = 0; k < n_centres; ++k)
    for (size_t m = 0; m < c->count[k]; ++m, ++i) {
      double dir[3], nn = 0;
      for (int d = 0; d < 3; ++d) dir[d] = tsr_rng_normal(r), nn += dir[d] * dir[d];
      double rad = noise * eps_t * tsr_rng_uniform(r) / sqrt(nn);
      for (int d = 0; d < 3; ++d) c->p[i].t[d] = c->centre[k].t[d] + rad * dir[d];
      perturb(r, c->centre[k].q, noise * eps_q * tsr_rng_uniform(r), c->p[i].q);
      c->truth[i] = (int)k;
    }
  for (size_t m = 0; m < n_out; ++m, ++i) { /* outliers: ≥ 4 h from every centre and each other */
    for (int attempt = 0;; ++attempt) {
      for (int d = 0; d < 3; ++d) c->p[i].t[d] = span * tsr_rng_range(r, -1, 1);
      random_unit_quaternion(r, c->p[i].q);
      int ok = 1;
      for (size_t k = 0; k < n_centres && ok; ++k) ok = tsr_gamma_distance2(&c->p[i], &c->centre[k], o.mu_t, o.mu_q) > 16;
      for (size_t j = total - n_out; j < i && ok; ++j) ok = tsr_gamma_distance2(&c->p[i], &c->p[j], o.mu_t, o.mu_q) > 16;
      if (ok || attempt > 1000) break;
    }
    c->truth[i] = -1;
  }
  c->n = total;
}

static int same_point(const tsr_gamma_point *a, const tsr_gamma_point *b) { return memcmp(a, b, sizeof *a) == 0; }

static void check_metric(tsr_rng *r) {
  for (int k = 0; k < 2000; ++k) {
    tsr_gamma_point a, b;
    random_unit_quaternion(r, a.q);
    double ang = k % 3 == 0 ? pow(10.0, tsr_rng_range(r, -7, 0.49)) : -1;
    if (ang > 0) perturb(r, a.q, ang, b.q);
    else random_unit_quaternion(r, b.q);
    for (int d = 0; d < 3; ++d) a.t[d] = tsr_rng_normal(r), b.t[d] = tsr_rng_normal(r);
    double mu_t = pow(10.0, tsr_rng_range(r, -3, 3)), mu_q = pow(10.0, tsr_rng_range(r, -3, 3));
    double th = angle_by_matrix(a.q, b.q), dt2 = 0;
    for (int d = 0; d < 3; ++d) dt2 += tsr_sq(a.t[d] - b.t[d]);
    double want = mu_t * dt2 + mu_q * th * th, got = tsr_gamma_distance2(&a, &b, mu_t, mu_q);
    /* acos of the trace loses precision near 0 and π: compare with a margin on θ */
    double tol_th = 1e-7;
    CHECK(fabs(sqrt(got) - sqrt(want)) <= 1e-9 * sqrt(want) + sqrt(mu_q) * tol_th, "metric: %.17g vs matrix %.17g (angle %g)", got,
          want, ang);
    if (ang > 0) /* the perturbation angle is known exactly (up to rounding) */
      CHECK(tsr_close(sqrt(tsr_gamma_distance2(&a, &(tsr_gamma_point){.t = {a.t[0], a.t[1], a.t[2]}, .q = {b.q[0], b.q[1], b.q[2], b.q[3]}}, 1, 1)),
                      ang, 1e-12, 1e-8),
            "angle %.17g measured %.17g", ang,
            sqrt(tsr_gamma_distance2(&a, &(tsr_gamma_point){.t = {a.t[0], a.t[1], a.t[2]}, .q = {b.q[0], b.q[1], b.q[2], b.q[3]}}, 1, 1)));
    /* q ~ -q */
    tsr_gamma_point c = b;
    for (int q = 0; q < 4; ++q) c.q[q] = -c.q[q];
    CHECK(tsr_gamma_distance2(&a, &c, mu_t, mu_q) == got, "metric depends on the sign of q");
  }
}

static tsr_device *cpu_device(int threads) {
  tsr_device_options o = {.kind = TSR_DEVICE_CPU, .threads = threads};
  tsr_device *d = NULL;
  tsr_error e;
  CHECK(tsr_device_open(&o, &d, &e) == TSR_OK, "cpu device: %s", e.message);
  return d;
}

static void compare_results(const char *what, const tsr_meanshift_result *a, const tsr_meanshift_result *b, const size_t *perm) {
  CHECK(a->n_modes == b->n_modes, "%s: %zu vs %zu modes", what, a->n_modes, b->n_modes);
  if (a->n_modes != b->n_modes) return;
  for (size_t m = 0; m < a->n_modes; ++m) {
    CHECK(same_point(&a->modes[m], &b->modes[m]) && a->support[m] == b->support[m], "%s: mode %zu differs", what, m);
  }
  size_t bad = 0;
  for (size_t i = 0; i < a->n_points; ++i) {
    size_t j = perm ? perm[i] : i; /* point i of a is point j of b */
    if ((a->label[i] != b->label[j] || !same_point(&a->converged[i], &b->converged[j])) && bad++ < 3)
      CHECK(0, "%s: point %zu: label %u vs %u", what, i, a->label[i], b->label[j]);
  }
}

int main(void) {
  tsr_rng rng;
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_error e;
  check_metric(&rng);
  tsr_device *one = cpu_device(1), *many = cpu_device(4);

  for (int trial = 0; trial < 12; ++trial) {
    double scale = pow(10.0, tsr_rng_range(&rng, -3, 3));
    double eps_t = 1e-3 * scale * pow(10.0, tsr_rng_range(&rng, -1, 1)), eps_q = pow(10.0, tsr_rng_range(&rng, -4, -1));
    size_t n_centres = 1 + tsr_rng_next(&rng) % 40, n_out = tsr_rng_next(&rng) % 30;
    cloud c;
    double noise = trial % 2 ? 0.4 : 0.05; /* per part: points within 0.57 h of their centre */
    make_cloud(&rng, n_centres, trial % 3 == 0 ? 400 : 60, n_out, eps_t, eps_q, noise, &c);
    tsr_meanshift_options o;
    CHECK(tsr_meanshift_options_for(eps_t, eps_q, &o, &e) == TSR_OK, "options: %s", e.message);
    tsr_meanshift_result r1, rn;
    CHECK(tsr_meanshift(many, c.p, c.n, &o, &rn, &e) == TSR_OK, "trial %d: %s", trial, e.message);
    CHECK(tsr_meanshift(one, c.p, c.n, &o, &r1, &e) == TSR_OK, "trial %d (1 thread): %s", trial, e.message);
    compare_results("1 vs 4 threads", &r1, &rn, NULL);
    if (trial < 3) { /* no device: the C reference, one thread */
      tsr_meanshift_result r0;
      CHECK(tsr_meanshift(NULL, c.p, c.n, &o, &r0, &e) == TSR_OK, "trial %d (no device): %s", trial, e.message);
      compare_results("no device vs 4 threads", &r0, &rn, NULL);
      tsr_meanshift_result_free(&r0);
    }
    CHECK(r1.n_modes == n_centres + n_out && r1.capped == 0, "trial %d: %zu modes for %zu centres + %zu outliers (%d capped)", trial,
          r1.n_modes, n_centres, n_out, r1.capped);
    /* each centre: one mode with the centre's support, near the centre; outliers alone */
    int *mode_of = malloc((n_centres + 1) * sizeof(int));
    for (size_t k = 0; k < n_centres; ++k) mode_of[k] = -1;
    for (size_t i = 0; i < c.n && r1.n_modes; ++i) {
      uint32_t l = r1.label[i];
      CHECK(l < r1.n_modes, "label out of range");
      if (l >= r1.n_modes) break;
      if (c.truth[i] < 0) {
        CHECK(r1.support[l] == 1 && same_point(&r1.modes[l], &r1.converged[i]), "trial %d: outlier %zu joined a mode of support %u",
              trial, i, r1.support[l]);
        continue;
      }
      int k = c.truth[i];
      if (mode_of[k] < 0) mode_of[k] = (int)l;
      CHECK(mode_of[k] == (int)l, "trial %d: centre %d split over modes %d and %u", trial, k, mode_of[k], l);
    }
    for (size_t k = 0; k < n_centres; ++k) {
      if (mode_of[k] < 0) continue;
      CHECK(r1.support[mode_of[k]] == c.count[k], "trial %d: centre %zu has %zu points, its mode %u", trial, k, c.count[k],
            r1.support[mode_of[k]]);
      /* the mode lies in the cluster's hull: within sqrt(2) noise of the centre; tight clusters: ~their mean */
      double bound = noise > 0.1 ? sqrt(2.0) * noise : 0.1;
      CHECK(tsr_gamma_distance2(&r1.modes[mode_of[k]], &c.centre[k], o.mu_t, o.mu_q) < bound * bound, "trial %d: mode %d is %g from its centre",
            trial, mode_of[k], sqrt(tsr_gamma_distance2(&r1.modes[mode_of[k]], &c.centre[k], o.mu_t, o.mu_q)));
    }
    for (size_t m = 1; m < r1.n_modes; ++m)
      CHECK(r1.support[m - 1] >= r1.support[m], "modes not sorted by support");
    free(mode_of);
    /* converged positions against the brute force */
    for (size_t s = 0; s < 30 && c.n; ++s) {
      size_t i = tsr_rng_next(&rng) % c.n;
      tsr_gamma_point x = c.p[i];
      brute_shift(c.p, c.n, &o, &x);
      double d = sqrt(tsr_gamma_distance2(&x, &r1.converged[i], o.mu_t, o.mu_q));
      CHECK(d < 2e-3, "trial %d point %zu: converged %g (metric units) from the brute force", trial, i, d);
    }
    /* a random permutation with random sign flips */
    size_t *perm = malloc(c.n * sizeof *perm);
    for (size_t i = 0; i < c.n; ++i) perm[i] = i;
    for (size_t i = c.n; i > 1; --i) {
      size_t j = tsr_rng_next(&rng) % i, t = perm[i - 1];
      perm[i - 1] = perm[j], perm[j] = t;
    }
    tsr_gamma_point *q = malloc((c.n ? c.n : 1) * sizeof *q);
    for (size_t i = 0; i < c.n; ++i) {
      q[perm[i]] = c.p[i];
      if (tsr_rng_uniform(&rng) < 0.5)
        for (int k = 0; k < 4; ++k) q[perm[i]].q[k] = -q[perm[i]].q[k];
    }
    tsr_meanshift_result rp;
    CHECK(tsr_meanshift(many, q, c.n, &o, &rp, &e) == TSR_OK, "permuted: %s", e.message);
    compare_results("permuted input", &r1, &rp, perm);
    tsr_meanshift_result_free(&rp);
    free(q), free(perm);
    tsr_meanshift_result_free(&r1), tsr_meanshift_result_free(&rn);
    cloud_free(&c);
  }

  /* merging: two tight groups 1.5 h apart (in translation only) stay two modes with the default
   * merge radius (h / 2) and become one with merge radius 2 h */
  {
    tsr_gamma_point p[40];
    for (int i = 0; i < 40; ++i) {
      p[i] = (tsr_gamma_point){.t = {(i < 20 ? 0.0 : 1.5) + 1e-3 * (i % 7), 1e-3 * (i % 5), 0}, .q = {1, 0, 0, 0}};
      if (i % 3 == 0) p[i].q[0] = -1;
    }
    tsr_meanshift_options o = {.mu_t = 1, .mu_q = 1, .bandwidth = 1};
    tsr_meanshift_result r;
    CHECK(tsr_meanshift(many, p, 40, &o, &r, &e) == TSR_OK, "merge: %s", e.message);
    CHECK(r.n_modes == 2 && r.support[0] == 20 && r.support[1] == 20 && r.label[0] != r.label[39], "merge: %zu modes (expected 2)",
          r.n_modes);
    if (r.n_modes == 2) /* equal support: sorted by position */
      CHECK(r.modes[0].t[0] < r.modes[1].t[0] && r.label[0] == 0, "equal-support modes not in lexicographic order");
    tsr_meanshift_result_free(&r);
    o.merge_radius = 2;
    CHECK(tsr_meanshift(many, p, 40, &o, &r, &e) == TSR_OK, "merge: %s", e.message);
    CHECK(r.n_modes == 1 && r.support[0] == 40, "merge radius 2 h: %zu modes (expected 1)", r.n_modes);
    if (r.n_modes == 1) CHECK(fabs(r.modes[0].t[0] - 0.75) < 0.01, "merged mode at x = %g", r.modes[0].t[0]);
    tsr_meanshift_result_free(&r);
    /* single linkage: three tight groups 0.4 apart on a line, h = 0.3 (each group its own mean
     * shift mode); merge radius 0.45 links them in a chain (the ends are 0.8 apart), 0.35 not */
    {
      tsr_gamma_point c3[30];
      for (int i = 0; i < 30; ++i) c3[i] = (tsr_gamma_point){.t = {0.4 * (i % 3) + 1e-4 * (i / 3), 0, 0}, .q = {0, 0, 0.6, 0.8}};
      tsr_meanshift_options oc = {.mu_t = 1, .mu_q = 1, .bandwidth = 0.3, .merge_radius = 0.35};
      CHECK(tsr_meanshift(many, c3, 30, &oc, &r, &e) == TSR_OK && r.n_modes == 3, "chain, merge 0.35: %zu modes (expected 3)", r.n_modes);
      tsr_meanshift_result_free(&r);
      oc.merge_radius = 0.45;
      CHECK(tsr_meanshift(many, c3, 30, &oc, &r, &e) == TSR_OK && r.n_modes == 1 && r.support[0] == 30,
            "chain, merge 0.45: %zu modes (expected 1, single linkage)", r.n_modes);
      if (r.n_modes == 1) CHECK(fabs(r.modes[0].t[0] - 0.4 - 4.5e-4) < 1e-9, "chained mode at x = %.17g", r.modes[0].t[0]);
      tsr_meanshift_result_free(&r);
    }
    /* empty input */
    CHECK(tsr_meanshift(many, NULL, 0, &o, &r, &e) == TSR_OK && r.n_modes == 0 && r.n_points == 0, "empty input");
    tsr_meanshift_result_free(&r);
  }

  /* bad input */
  {
    tsr_gamma_point p[3] = {{.t = {0, 0, 0}, .q = {1, 0, 0, 0}}, {.t = {0, 0, 0}, .q = {1, 0.1, 0, 0}}, {.t = {0, 0, 0}, .q = {1, 0, 0, 0}}};
    tsr_meanshift_options o = {.mu_t = 1, .mu_q = 1, .bandwidth = 1};
    tsr_meanshift_result r;
    CHECK(tsr_meanshift(many, p, 3, &o, &r, &e) == TSR_ERR_ARGUMENT && strstr(e.message, "point 1") && r.modes == NULL,
          "non-unit quaternion: %s", e.message);
    p[1].q[1] = 0, p[1].t[2] = NAN;
    CHECK(tsr_meanshift(many, p, 3, &o, &r, &e) == TSR_ERR_ARGUMENT && strstr(e.message, "point 1"), "NaN: %s", e.message);
    p[1].t[2] = 0;
    o.bandwidth = 0;
    CHECK(tsr_meanshift(many, p, 3, &o, &r, &e) == TSR_ERR_ARGUMENT, "zero bandwidth accepted");
    o.bandwidth = 1, o.mu_q = INFINITY;
    CHECK(tsr_meanshift(many, p, 3, &o, &r, &e) == TSR_ERR_ARGUMENT, "infinite mu_q accepted");
    o.mu_q = 1, o.max_iterations = -1;
    CHECK(tsr_meanshift(many, p, 3, &o, &r, &e) == TSR_ERR_ARGUMENT, "negative cap accepted");
    CHECK(tsr_meanshift_options_for(0, 1, &o, &e) == TSR_ERR_ARGUMENT && o.bandwidth == 0, "zero tolerance accepted");
    CHECK(tsr_meanshift_options_from_scene(1e-6, 10, &o, &e) == TSR_OK && tsr_close(o.mu_t, 1 / tsr_sq(1e-4), 0, 1e-12) &&
              tsr_close(o.mu_q, 1 / tsr_sq(1e-5), 0, 1e-12) && o.bandwidth == 1,
          "options from the scene: mu_t %g mu_q %g", o.mu_t, o.mu_q);
  }
  tsr_device_close(one), tsr_device_close(many);
  return tsr_test_finish();
}
