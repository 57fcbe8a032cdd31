/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Congruence descriptor and classes (thesis §4.5.2, eq. 4.9–4.10; invariance after Kazhdan,
 * Funkhouser & Rusinkiewicz, "Rotation invariant spherical harmonic representation of 3D shape
 * descriptors", SGP 2003). Neighbours in feature space come from FLANN (single k-d tree,
 * unlimited checks: exact radius search). See tessera/classes.h for the features. */
#include <flann/flann.h>
#include <math.h>
#include <string.h>

#include "tessera/classes.h"
#include "util.h"

void tsr_descriptor(const double *coeffs, int P, double *out) {
  size_t i = 0;
  for (int k = 1; k <= P; ++k)
    for (int l = 0; l <= k; ++l) {
      double e = 0;
      for (int m = -2 * l; m <= 2 * l; ++m) e += tsr_sq(coeffs[tsr_moment_index(k, l, m)]);
      out[i++] = e;
    }
}

void tsr_descriptor_features(const double *coeffs, double area, int P, double *out) {
  size_t n = tsr_feature_size(P), i = 0;
  if (!(area > 0)) {
    memset(out, 0, n * sizeof(double));
    return;
  }
  out[i++] = log(area);
  for (int k = 1; k <= P; ++k) {
    double c00 = coeffs[tsr_moment_index(k, 0, 0)];
    out[i++] = c00 > 0 ? log(c00) / (2.0 * k + 2.0) : 0.0;
  }
  for (int k = 1; k <= P; ++k) {
    double c00 = coeffs[tsr_moment_index(k, 0, 0)];
    for (int l = 1; l <= k; ++l) {
      double e = 0;
      for (int m = -2 * l; m <= 2 * l; ++m) e += tsr_sq(coeffs[tsr_moment_index(k, l, m)]);
      out[i++] = c00 > 0 ? sqrt(e) / c00 : 0.0;
    }
  }
}

void tsr_classes_free(tsr_classes *c) {
  if (!c) return;
  free(c->class_of);
  free(c->class_offsets);
  free(c->class_members);
  free(c->features);
  memset(c, 0, sizeof *c);
}

/* class_offsets / class_members from class_of, classes numbered by first member. */
static tsr_status rebuild_csr(tsr_classes *c, tsr_error *err) {
  free(c->class_offsets);
  free(c->class_members);
  c->class_offsets = tsr_calloc_array(c->n_classes + 1, sizeof(size_t));
  c->class_members = tsr_alloc_array(c->n_shapes, sizeof(uint32_t));
  size_t *fill = tsr_alloc_array(c->n_classes + 1, sizeof(size_t));
  if (!c->class_offsets || !c->class_members || !fill) {
    free(fill);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for congruence classes");
  }
  for (size_t s = 0; s < c->n_shapes; ++s) c->class_offsets[c->class_of[s] + 1]++;
  for (size_t k = 0; k < c->n_classes; ++k) c->class_offsets[k + 1] += c->class_offsets[k];
  memcpy(fill, c->class_offsets, (c->n_classes + 1) * sizeof(size_t));
  for (size_t s = 0; s < c->n_shapes; ++s) c->class_members[fill[c->class_of[s]]++] = (uint32_t)s;
  free(fill);
  return TSR_OK;
}

tsr_status tsr_classes_build(const tsr_moments *m, const tsr_class_options *options, tsr_classes *out, tsr_error *err) {
  tsr_class_options o = {0};
  if (options) o = *options;
  memset(out, 0, sizeof *out);
  double t0 = tsr_now();
  int P = o.max_order ? o.max_order / 2 : (m->P < 4 ? m->P : 4);
  if (P < 1 || P > m->P || (o.max_order & 1))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "descriptor order %d: must be even, 2..%d (the moments computed)", o.max_order, 2 * m->P);
  double tol = o.tolerance > 0 ? o.tolerance : 1e-5;
  if (!isfinite(tol)) return tsr_error_set(err, TSR_ERR_ARGUMENT, "class tolerance must be finite");
  size_t n = m->n_shapes, nf = tsr_feature_size(P);
  out->n_shapes = n;
  out->P = P;
  out->tolerance = tol;
  out->class_of = tsr_alloc_array(n, sizeof(uint32_t));
  out->features = tsr_alloc_array(n * nf, sizeof(double));
  if (!out->class_of || !out->features) {
    tsr_classes_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for congruence classes of %zu shapes", n);
  }
  for (size_t s = 0; s < n; ++s) tsr_descriptor_features(m->coeffs + s * m->n_coeffs, m->area[s], P, out->features + s * nf);

  /* Shapes with area are indexed; zero-area shapes are singletons. */
  size_t n_indexed = 0;
  int *index_to_shape = tsr_alloc_array(n, sizeof(int));
  double *data = tsr_alloc_array(n * nf, sizeof(double));
  if (!index_to_shape || !data) {
    free(index_to_shape), free(data);
    tsr_classes_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the descriptor index");
  }
  for (size_t s = 0; s < n; ++s) {
    out->class_of[s] = UINT32_MAX;
    if (m->area[s] > 0) {
      memcpy(data + n_indexed * nf, out->features + s * nf, nf * sizeof(double));
      index_to_shape[n_indexed++] = (int)s;
    }
  }
  struct FLANNParameters fp = DEFAULT_FLANN_PARAMETERS;
  fp.algorithm = FLANN_INDEX_KDTREE_SINGLE;
  fp.checks = FLANN_CHECKS_UNLIMITED;
  fp.sorted = 1;
  fp.log_level = FLANN_LOG_NONE;
  fp.cores = 1;
  fp.leaf_max_size = 10;
  flann_index_t index = NULL;
  if (n_indexed) {
    float speedup;
    index = flann_build_index_double(data, (int)n_indexed, (int)nf, &speedup, &fp);
    if (!index) {
      free(index_to_shape), free(data);
      tsr_classes_free(out);
      return tsr_error_set(err, TSR_ERR_MEMORY, "FLANN could not build the descriptor index");
    }
  }
  int cap = 1024;
  int *nn = tsr_alloc_array((size_t)cap, sizeof(int));
  double *dist = tsr_alloc_array((size_t)cap, sizeof(double));
  tsr_status st = (nn && dist) ? TSR_OK : tsr_error_set(err, TSR_ERR_MEMORY, "out of memory");
  size_t n_classes = 0;
  for (size_t s = 0; s < n && !st; ++s) {
    if (out->class_of[s] != UINT32_MAX) continue;
    uint32_t cls = (uint32_t)n_classes++;
    out->class_of[s] = cls;
    if (!(m->area[s] > 0)) continue;
    int found;
    double tol_s = o.shape_tolerance && o.shape_tolerance[s] > tol ? o.shape_tolerance[s] : tol;
    for (;;) { /* grow the result arrays until the radius search is complete */
      found = flann_radius_search_double(index, out->features + s * nf, nn, dist, cap, (float)(tol_s * tol_s), &fp);
      if (found < cap) break;
      cap *= 2;
      int *nn2 = realloc(nn, (size_t)cap * sizeof(int));
      if (nn2) nn = nn2;
      double *d2 = realloc(dist, (size_t)cap * sizeof(double));
      if (d2) dist = d2;
      if (!nn2 || !d2) {
        st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory in the descriptor search");
        break;
      }
    }
    if (st) break;
    for (int i = 0; i < found; ++i) {
      int other = index_to_shape[nn[i]];
      /* FLANN's radius is a float: confirm in double */
      double d2 = 0;
      for (size_t f = 0; f < nf; ++f) d2 += tsr_sq(out->features[(size_t)other * nf + f] - out->features[s * nf + f]);
      if (out->class_of[other] == UINT32_MAX && d2 <= tol_s * tol_s) out->class_of[other] = cls;
    }
  }
  free(nn), free(dist), free(index_to_shape), free(data);
  if (index) flann_free_index_double(index, &fp);
  out->n_classes = n_classes;
  if (!st) st = rebuild_csr(out, err);
  if (st) {
    tsr_classes_free(out);
    return st;
  }
  out->time_s = tsr_now() - t0;
  return TSR_OK;
}

tsr_status tsr_classes_refine(tsr_classes *c, int (*same)(uint32_t a, uint32_t b, void *user), void *user,
                              tsr_error *err) {
  uint32_t *new_class = tsr_alloc_array(c->n_shapes, sizeof(uint32_t));
  uint32_t *leaders = tsr_alloc_array(c->n_shapes, sizeof(uint32_t));
  if (!new_class || !leaders) {
    free(new_class), free(leaders);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory refining classes");
  }
  for (size_t s = 0; s < c->n_shapes; ++s) new_class[s] = UINT32_MAX;
  /* sub-classes inside each class: leaders in index order */
  for (size_t k = 0; k < c->n_classes; ++k) {
    size_t nl = 0;
    for (size_t i = c->class_offsets[k]; i < c->class_offsets[k + 1]; ++i) {
      uint32_t s = c->class_members[i];
      size_t j = 0;
      while (j < nl && !same(leaders[j], s, user)) ++j;
      if (j == nl) leaders[nl++] = s;
      new_class[s] = leaders[j]; /* temporarily: the leader's index */
    }
  }
  /* renumber by first member over the whole set */
  uint32_t *label = leaders;
  for (size_t s = 0; s < c->n_shapes; ++s) label[s] = UINT32_MAX;
  size_t n_classes = 0;
  for (size_t s = 0; s < c->n_shapes; ++s) {
    uint32_t leader = new_class[s];
    if (label[leader] == UINT32_MAX) label[leader] = (uint32_t)n_classes++;
    c->class_of[s] = label[leader];
  }
  c->n_classes = n_classes;
  free(new_class), free(leaders);
  return rebuild_csr(c, err);
}
