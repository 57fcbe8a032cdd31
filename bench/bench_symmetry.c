/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Symmetry benchmark (thesis ch. 4, host/symmetry):
 *  1. time per shape vs triangle count, per stage (thesis Tables 4.6 and 4.16);
 *  2. the 48 elements of a 40 000-triangle cube;
 *  3. robustness (thesis Fig. 4.4): angular error of the mirror axis vs vertex noise 0–1 % of
 *     the longest bounding-box side and vs 0–5 % deleted triangles, on three models with one
 *     mirror plane; table on stdout and an SVG plot.
 *   bench_symmetry [--device cpu|opencl] [--svg OUT.svg] [--quick] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tessera/symmetry.h"
#include "tessera/tiles.h"
#include "mesh_soup.h"
#include "tsr_gen.h"
#include "util.h"

static void timing_row(const char *name, size_t nt, const tsr_symmetry *s, double total) {
  printf("| %-28s | %9zu | %-6s | %5d | %8.3f | %8.3f | %8.3f | %8.3f | %8.3f | %8.3f |\n", name, nt, s->group, s->order,
         s->time_moments_s, s->time_axes_s, s->time_parameters_s, s->time_verification_s, s->time_group_s, total);
}

static void time_shape(const char *name, tsr_gen_mesh *m, double tol, tsr_device *dev) {
  tsr_soup s;
  tsr_test_soup_from_mesh(m, &s);
  tsr_symmetry sym;
  tsr_error e;
  tsr_symmetry_options o = {.tolerance = tol};
  double t0 = tsr_now();
  if (tsr_symmetry_detect(&s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e)) {
    printf("| %-28s | error: %s\n", name, e.message);
  } else {
    timing_row(name, s.n_triangles, &sym, tsr_now() - t0);
    tsr_symmetry_free(&sym);
  }
  tsr_soup_free(&s);
}

/* A mirror-symmetric test model: a geodesic sphere (symmetric under x -> -x, vertex for
 * vertex) displaced radially by bump pairs placed symmetrically about the plane x = 0 with
 * distinct heights, so its only symmetry is that mirror and the ground-truth normal is x. */
static int mirrored_blob(uint64_t seed, int level, tsr_gen_mesh *out) {
  tsr_gen_mesh g;
  if (tsr_gen_geodesic_sphere(level, &g, NULL, NULL)) return -1;
  tsr_gen_rng r;
  tsr_gen_rng_seed(&r, seed);
  double centre[4][3], height[4] = {0.12, 0.19, 0.26, 0.33}, width[4];
  for (int k = 0; k < 4; ++k) {
    tsr_gen_rng_unit_vector(&r, centre[k]);
    centre[k][0] = 0.25 + 0.7 * fabs(centre[k][0]); /* away from the mirror plane */
    double n = sqrt(tsr_sq(centre[k][0]) + tsr_sq(centre[k][1]) + tsr_sq(centre[k][2]));
    for (int q = 0; q < 3; ++q) centre[k][q] /= n;
    width[k] = tsr_gen_rng_range(&r, 0.35, 0.6);
  }
  for (size_t v = 0; v < g.n_vertices; ++v) {
    double *p = g.positions + 3 * v, rad = 1;
    for (int k = 0; k < 4; ++k)
      for (int side = -1; side <= 1; side += 2) {
        double d2 = tsr_sq(p[0] - side * centre[k][0]) + tsr_sq(p[1] - centre[k][1]) + tsr_sq(p[2] - centre[k][2]);
        rad += height[k] * exp(-d2 / (width[k] * width[k]));
      }
    for (int q = 0; q < 3; ++q) p[q] *= rad;
  }
  tsr_gen_mesh_center(&g);
  *out = g;
  return 0;
}

/* Noise on a copy: each corner of each triangle moved independently (a soup, like the thesis'
 * per-polygon perturbation) by `noise` x longest bounding-box side in a random direction; or
 * `deleted` of the triangles removed. Returns the angle between the detected mirror normal
 * nearest to `truth` and `truth`, or NaN when no mirror is found. */
static double perturbed_mirror_error(const tsr_gen_mesh *m, const double truth[3], double noise, double deleted, uint64_t seed,
                                     tsr_device *dev) {
  tsr_gen_rng r;
  tsr_gen_rng_seed(&r, seed);
  double lo[3], hi[3];
  tsr_gen_mesh_bounds(m, lo, hi);
  double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
  tsr_soup s = {0};
  s.positions = malloc(9 * m->n_triangles * sizeof(double));
  s.triangles = malloc(3 * m->n_triangles * sizeof(uint32_t));
  s.face_index = calloc(m->n_triangles, sizeof(uint32_t));
  for (size_t t = 0; t < m->n_triangles; ++t) {
    if (tsr_gen_rng_uniform(&r) < deleted) continue;
    for (int k = 0; k < 3; ++k) {
      const double *p = m->positions + 3 * (size_t)m->triangles[3 * t + k];
      double d[3];
      tsr_gen_rng_unit_vector(&r, d);
      double amp = noise * longest * tsr_gen_rng_uniform(&r);
      for (int q = 0; q < 3; ++q) s.positions[3 * s.n_vertices + q] = p[q] + amp * d[q];
      s.triangles[3 * s.n_triangles + k] = (uint32_t)s.n_vertices++;
    }
    s.n_triangles++;
  }
  double diag = sqrt(tsr_sq(hi[0] - lo[0]) + tsr_sq(hi[1] - lo[1]) + tsr_sq(hi[2] - lo[2]));
  /* accept what the noise can explain: three times its amplitude, plus what deletion leaves uncovered */
  double tol = fmax(1e-4, (3.0 * noise * longest) / diag + 0.6 * deleted);
  tsr_symmetry_options o = {.tolerance = fmin(tol, 0.2), .max_order = 8};
  tsr_symmetry sym;
  tsr_error e;
  double best = NAN;
  if (tsr_symmetry_detect(&s, NULL, 0, NULL, NULL, 0, &o, dev, &sym, &e) == TSR_OK) {
    for (size_t i = 0; i < sym.n_elements; ++i) {
      if (sym.elements[i].kind != TSR_SYM_MIRROR) continue;
      const double *a = sym.elements[i].axis;
      double c = fabs(a[0] * truth[0] + a[1] * truth[1] + a[2] * truth[2]);
      double ang = acos(fmin(1.0, c));
      if (isnan(best) || ang < best) best = ang;
    }
    tsr_symmetry_free(&sym);
  }
  tsr_soup_free(&s);
  return best;
}

/* perturbed_mirror_error averaged over `draws` draws (seeds seed, seed+1, ...), NaN draws left
 * out; NaN when every draw failed. */
static double mean_mirror_error(const tsr_gen_mesh *m, const double truth[3], double noise, double del, uint64_t seed,
                                int draws, tsr_device *dev) {
  double sum = 0;
  int n = 0;
  for (int d = 0; d < draws; ++d) {
    double a = perturbed_mirror_error(m, truth, noise, del, seed + (uint64_t)d, dev);
    if (!isnan(a)) sum += a, ++n;
  }
  return n ? sum / n : NAN;
}

int main(int argc, char **argv) {
  const char *svg = NULL;
  int quick = 0;
  tsr_device_options dopt = {.kind = TSR_DEVICE_AUTO};
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--svg") && i + 1 < argc) svg = argv[++i];
    else if (!strcmp(argv[i], "--quick")) quick = 1;
    else if (!strcmp(argv[i], "--device") && i + 1 < argc) {
      ++i;
      dopt.kind = !strcmp(argv[i], "cpu") ? TSR_DEVICE_CPU : TSR_DEVICE_OPENCL;
    }
  }
  tsr_device *dev;
  tsr_error e;
  if (tsr_device_open(&dopt, &dev, &e)) {
    fprintf(stderr, "%s\n", e.message);
    return 1;
  }
  printf("device: %s\n\n", tsr_device_description(dev));
  printf("| shape                        | triangles | group  | order | moments  | axes     | params   | verify   | group    | total s  |\n");
  printf("|------------------------------|-----------|--------|-------|----------|----------|----------|----------|----------|----------|\n");
  /* 1. time vs size: an asymmetric blob and a mirrored one, re-meshed to N triangles */
  size_t sizes[] = {10000, 40000, 100000, 233000, 1000000};
  for (size_t i = 0; i < sizeof sizes / sizeof sizes[0] - (quick ? 2 : 0); ++i) {
    for (int mirrored = 0; mirrored < 2; ++mirrored) {
      tsr_gen_mesh m;
      int level = sizes[i] <= 20000 ? 4 : (sizes[i] <= 100000 ? 5 : 6);
      if (mirrored ? mirrored_blob(11, level, &m) : tsr_gen_blob(11, level, &m, NULL, NULL)) continue;
      if (m.n_triangles < sizes[i]) tsr_gen_remesh(&m, 5, (sizes[i] - m.n_triangles) / 2);
      char name[64];
      snprintf(name, sizeof name, "%s blob", mirrored ? "mirrored" : "asymmetric");
      time_shape(name, &m, 1e-6, dev);
      tsr_gen_mesh_free(&m);
    }
  }
  /* 2. the 40 000-triangle cube */
  tsr_gen_mesh cube;
  tsr_gen_cube(&cube, NULL);
  tsr_gen_remesh(&cube, 3, (40000 - cube.n_triangles) / 2);
  time_shape("cube, 40 000 triangles", &cube, 1e-6, dev);
  tsr_gen_mesh_free(&cube);
  tsr_gen_mesh cyl;
  double facet;
  tsr_gen_cylinder(200, &cyl, NULL, &facet);
  time_shape("cylinder 200 (D200h)", &cyl, 0.3 * facet, dev);
  tsr_gen_mesh_free(&cyl);

  /* 3. robustness, thesis Fig. 4.4 */
  printf("\nrobustness: angle (rad) between the detected mirror normal and the true one\n");
  const int n_models = 3;
  const char *model_names[3] = {"mirrored blob A", "mirrored blob B", "mirrored blob C"};
  tsr_gen_mesh models[3];
  for (int k = 0; k < n_models; ++k) mirrored_blob(21 + (uint64_t)k, 4, &models[k]);
  const double truth[3] = {1, 0, 0};
  enum { NL = 11 };
  double noise_err[3][NL], del_err[3][NL];
  printf("| noise %% | %-16s | %-16s | %-16s |\n", model_names[0], model_names[1], model_names[2]);
  printf("|---------|------------------|------------------|------------------|\n");
  for (int i = 0; i < NL; ++i) {
    double noise = 0.01 * i / (NL - 1);
    printf("| %7.2f |", 100 * noise);
    for (int k = 0; k < n_models; ++k) {
      noise_err[k][i] = mean_mirror_error(&models[k], truth, noise, 0, 100 + (uint64_t)(10 * i), quick ? 1 : 3, dev);
      printf(" %16.3g |", noise_err[k][i]);
    }
    printf("\n");
  }
  printf("\n| deleted %% | %-16s | %-16s | %-16s |\n", model_names[0], model_names[1], model_names[2]);
  printf("|-----------|------------------|------------------|------------------|\n");
  for (int i = 0; i < NL; ++i) {
    double del = 0.05 * i / (NL - 1);
    printf("| %9.2f |", 100 * del);
    for (int k = 0; k < n_models; ++k) {
      del_err[k][i] = mean_mirror_error(&models[k], truth, 0, del, 500 + (uint64_t)(10 * i), quick ? 1 : 3, dev);
      printf(" %16.3g |", del_err[k][i]);
    }
    printf("\n");
  }
  for (int k = 0; k < n_models; ++k) tsr_gen_mesh_free(&models[k]);
  if (svg) {
    FILE *f = fopen(svg, "w");
    if (f) {
      /* two panels: error vs noise, error vs deletion; log-free linear axes in milliradians */
      double ymax = 1e-9;
      for (int k = 0; k < n_models; ++k)
        for (int i = 0; i < NL; ++i) {
          if (!isnan(noise_err[k][i])) ymax = fmax(ymax, noise_err[k][i]);
          if (!isnan(del_err[k][i])) ymax = fmax(ymax, del_err[k][i]);
        }
      ymax *= 1.1e3;
      const char *colours[3] = {"#1b9e77", "#d95f02", "#7570b3"};
      fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='900' height='380' font-family='sans-serif' font-size='12'>\n");
      fprintf(f, "<rect width='900' height='380' fill='white'/>\n");
      for (int panel = 0; panel < 2; ++panel) {
        double x0 = 70 + panel * 440, y0 = 320, w = 360, h = 260;
        fprintf(f, "<line x1='%g' y1='%g' x2='%g' y2='%g' stroke='black'/>\n", x0, y0, x0 + w, y0);
        fprintf(f, "<line x1='%g' y1='%g' x2='%g' y2='%g' stroke='black'/>\n", x0, y0, x0, y0 - h);
        fprintf(f, "<text x='%g' y='%g' text-anchor='middle'>%s</text>\n", x0 + w / 2, y0 + 35,
                panel ? "deleted triangles (%)" : "vertex noise (% of the longest side)");
        fprintf(f, "<text x='%g' y='%g' text-anchor='middle' transform='rotate(-90 %g %g)'>axis error (mrad)</text>\n", x0 - 45,
                y0 - h / 2, x0 - 45, y0 - h / 2);
        for (int t = 0; t <= 4; ++t) {
          double yv = ymax * t / 4, yy = y0 - h * t / 4;
          fprintf(f, "<text x='%g' y='%g' text-anchor='end'>%.2g</text>\n", x0 - 5, yy + 4, yv);
          double xv = (panel ? 5.0 : 1.0) * t / 4, xx = x0 + w * t / 4;
          fprintf(f, "<text x='%g' y='%g' text-anchor='middle'>%.2g</text>\n", xx, y0 + 16, xv);
        }
        for (int k = 0; k < n_models; ++k) {
          fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='2' points='", colours[k]);
          for (int i = 0; i < NL; ++i) {
            double v = panel ? del_err[k][i] : noise_err[k][i];
            if (isnan(v)) continue;
            fprintf(f, "%g,%g ", x0 + w * i / (NL - 1), y0 - h * (1e3 * v) / ymax);
          }
          fprintf(f, "'/>\n");
          if (panel == 0)
            fprintf(f, "<text x='%g' y='%g' fill='%s'>%s</text>\n", x0 + 10, 50.0 + 15 * k, colours[k], model_names[k]);
        }
      }
      fprintf(f, "</svg>\n");
      fclose(f);
      printf("\nplot written to %s\n", svg);
    }
  }
  tsr_device_close(dev);
  return 0;
}
