/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The polygon soup container: ownership, appending, validation, bounds. */
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <errno.h>

#include "loaders.h"
#include "util.h"

void tsr_soup_free(tsr_soup *soup) {
  if (!soup) return;
  free(soup->positions);
  free(soup->triangles);
  free(soup->face_index);
  for (size_t i = 0; i < soup->n_meshes; ++i) free(soup->meshes[i].name);
  free(soup->meshes);
  for (size_t i = 0; i < soup->n_files; ++i) free(soup->files[i]);
  free(soup->files);
  for (size_t i = 0; i < soup->n_warnings; ++i) free(soup->warnings[i]);
  free(soup->warnings);
  memset(soup, 0, sizeof *soup);
}

static char *dup_n(const char *s, size_t n) {
  char *d = malloc(n + 1);
  if (!d) return NULL;
  if (n) memcpy(d, s, n);
  d[n] = '\0';
  return d;
}

tsr_status tsr_soup_warn(tsr_soup *soup, const char *message) {
  char **w = realloc(soup->warnings, (soup->n_warnings + 1) * sizeof *w);
  if (!w) return TSR_ERR_MEMORY;
  soup->warnings = w;
  if (!(w[soup->n_warnings] = dup_n(message, strlen(message)))) return TSR_ERR_MEMORY;
  ++soup->n_warnings;
  return TSR_OK;
}

tsr_status tsr_soup_init_single(tsr_soup *out, const char *path, tsr_error *err) {
  memset(out, 0, sizeof *out);
  out->files = malloc(sizeof *out->files);
  if (!out->files) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  out->files[0] = dup_n(path, strlen(path));
  if (!out->files[0]) {
    free(out->files);
    out->files = NULL;
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  out->n_files = 1;
  return TSR_OK;
}

int tsr_soup_push_mesh(tsr_soup *s, size_t *cap, const char *name, size_t name_len, size_t first_triangle) {
  /* A mesh that received no triangle yet is renamed instead of kept empty. */
  if (s->n_meshes && s->meshes[s->n_meshes - 1].first_triangle == first_triangle) {
    char *nm = dup_n(name ? name : "", name ? name_len : 0);
    if (!nm) return -1;
    free(s->meshes[s->n_meshes - 1].name);
    s->meshes[s->n_meshes - 1].name = nm;
    return 0;
  }
  if (tsr_grow((void **)&s->meshes, cap, s->n_meshes + 1, sizeof *s->meshes)) return -1;
  tsr_mesh_source *m = &s->meshes[s->n_meshes];
  m->name = dup_n(name ? name : "", name ? name_len : 0);
  if (!m->name) return -1;
  m->file_index = 0;
  m->first_triangle = first_triangle;
  m->n_triangles = 0;
  if (s->n_meshes) {
    tsr_mesh_source *prev = &s->meshes[s->n_meshes - 1];
    prev->n_triangles = first_triangle - prev->first_triangle;
  }
  s->n_meshes++;
  return 0;
}

void tsr_soup_close_meshes(tsr_soup *s) {
  size_t w = 0;
  for (size_t i = 0; i < s->n_meshes; ++i) {
    size_t end = (i + 1 < s->n_meshes) ? s->meshes[i + 1].first_triangle : s->n_triangles;
    s->meshes[i].n_triangles = end - s->meshes[i].first_triangle;
    if (s->meshes[i].n_triangles == 0) {
      free(s->meshes[i].name);
      continue;
    }
    s->meshes[w++] = s->meshes[i];
  }
  s->n_meshes = w;
}

tsr_status tsr_soup_append(tsr_soup *dst, tsr_soup *src, tsr_error *err) {
  if (dst->n_triangles == 0 && dst->n_vertices == 0 && dst->n_files == 0) {
    *dst = *src;
    memset(src, 0, sizeof *src);
    return TSR_OK;
  }
  const char *name = src->n_files ? src->files[0] : "input";
  if (dst->n_vertices + src->n_vertices > UINT32_MAX)
    return tsr_error_set(err, TSR_ERR_RANGE, "%s: more than 2^32-1 vertices in all inputs", name);
  size_t nv = dst->n_vertices + src->n_vertices, nt = dst->n_triangles + src->n_triangles;
  size_t nm = dst->n_meshes + src->n_meshes, nf = dst->n_files + src->n_files;
  double *pos = tsr_alloc_array(3 * nv, sizeof(double));
  uint32_t *tri = tsr_alloc_array(3 * nt, sizeof(uint32_t));
  uint32_t *face = tsr_alloc_array(nt, sizeof(uint32_t));
  tsr_mesh_source *meshes = tsr_alloc_array(nm, sizeof *meshes);
  char **files = tsr_alloc_array(nf, sizeof *files);
  char **warnings = tsr_alloc_array(dst->n_warnings + src->n_warnings + 1, sizeof *warnings);
  if (!pos || !tri || !face || !meshes || !files || !warnings) {
    free(pos), free(tri), free(face), free(meshes), free(files), free(warnings);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory while appending", name);
  }
  memcpy(pos, dst->positions, 3 * dst->n_vertices * sizeof(double));
  memcpy(pos + 3 * dst->n_vertices, src->positions, 3 * src->n_vertices * sizeof(double));
  memcpy(tri, dst->triangles, 3 * dst->n_triangles * sizeof(uint32_t));
  for (size_t i = 0; i < 3 * src->n_triangles; ++i)
    tri[3 * dst->n_triangles + i] = src->triangles[i] + (uint32_t)dst->n_vertices;
  memcpy(face, dst->face_index, dst->n_triangles * sizeof(uint32_t));
  memcpy(face + dst->n_triangles, src->face_index, src->n_triangles * sizeof(uint32_t));
  memcpy(meshes, dst->meshes, dst->n_meshes * sizeof *meshes);
  for (size_t i = 0; i < src->n_meshes; ++i) {
    meshes[dst->n_meshes + i] = src->meshes[i];
    meshes[dst->n_meshes + i].first_triangle += dst->n_triangles;
    meshes[dst->n_meshes + i].file_index += (uint32_t)dst->n_files;
  }
  memcpy(files, dst->files, dst->n_files * sizeof *files);
  memcpy(files + dst->n_files, src->files, src->n_files * sizeof *files);
  free(dst->positions), free(dst->triangles), free(dst->face_index), free(dst->meshes), free(dst->files);
  free(src->positions), free(src->triangles), free(src->face_index), free(src->meshes), free(src->files);
  dst->positions = pos, dst->triangles = tri, dst->face_index = face, dst->meshes = meshes, dst->files = files;
  dst->n_vertices = nv, dst->n_triangles = nt, dst->n_meshes = nm, dst->n_files = nf;
  if (dst->n_warnings) memcpy(warnings, dst->warnings, dst->n_warnings * sizeof *warnings);
  if (src->n_warnings) memcpy(warnings + dst->n_warnings, src->warnings, src->n_warnings * sizeof *warnings);
  free(dst->warnings), free(src->warnings);
  dst->warnings = warnings, dst->n_warnings += src->n_warnings;
  dst->n_polygons += src->n_polygons;
  dst->n_skipped_primitives += src->n_skipped_primitives;
  if (src->source_quantum > dst->source_quantum) dst->source_quantum = src->source_quantum;
  if (src->transform_rigidity > dst->transform_rigidity) dst->transform_rigidity = src->transform_rigidity;
  memset(src, 0, sizeof *src);
  return TSR_OK;
}

tsr_status tsr_soup_validate(const tsr_soup *s, const char *path, tsr_error *err) {
  for (size_t v = 0; v < s->n_vertices; ++v)
    for (int k = 0; k < 3; ++k)
      if (!isfinite(s->positions[3 * v + k]))
        return tsr_error_set(err, TSR_ERR_NONFINITE, "%s: vertex %zu has a non-finite coordinate (%g)", path,
                             v, s->positions[3 * v + k]);
  for (size_t t = 0; t < s->n_triangles; ++t)
    for (int k = 0; k < 3; ++k)
      if (s->triangles[3 * t + k] >= s->n_vertices)
        return tsr_error_set(err, TSR_ERR_RANGE, "%s: triangle %zu uses vertex %u but there are %zu vertices",
                             path, t, s->triangles[3 * t + k], s->n_vertices);
  return TSR_OK;
}

void tsr_soup_bounds(const tsr_soup *soup, double mn[3], double mx[3]) {
  for (int k = 0; k < 3; ++k) mn[k] = mx[k] = 0.0;
  if (!soup->n_triangles) return;
  for (int k = 0; k < 3; ++k) mn[k] = INFINITY, mx[k] = -INFINITY;
  /* Bounds of the vertices used by triangles: unused vertices must not inflate the
   * diagonal that relative tolerances are measured against. */
  #pragma omp parallel
  {
    double lmn[3] = {INFINITY, INFINITY, INFINITY}, lmx[3] = {-INFINITY, -INFINITY, -INFINITY};
    #pragma omp for schedule(static) nowait
    for (size_t i = 0; i < 3 * soup->n_triangles; ++i) {
      const double *p = soup->positions + 3 * (size_t)soup->triangles[i];
      for (int k = 0; k < 3; ++k) {
        if (p[k] < lmn[k]) lmn[k] = p[k];
        if (p[k] > lmx[k]) lmx[k] = p[k];
      }
    }
    #pragma omp critical
    for (int k = 0; k < 3; ++k) {
      if (lmn[k] < mn[k]) mn[k] = lmn[k];
      if (lmx[k] > mx[k]) mx[k] = lmx[k];
    }
  }
}

size_t tsr_soup_mesh_of_triangle(const tsr_soup *soup, size_t t) {
  size_t lo = 0, hi = soup->n_meshes;
  while (hi - lo > 1) {
    size_t mid = lo + (hi - lo) / 2;
    if (soup->meshes[mid].first_triangle <= t)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

tsr_status tsr_map_file(const char *path, tsr_mapped_file *file, tsr_error *err) {
  memset(file, 0, sizeof *file);
  file->fd = -1;
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return tsr_error_set(err, TSR_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  struct stat st;
  if (fstat(fd, &st) != 0) {
    int e = errno;
    close(fd);
    return tsr_error_set(err, TSR_ERR_IO, "%s: cannot stat: %s", path, strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    close(fd);
    return tsr_error_set(err, TSR_ERR_IO, "%s: is a directory", path);
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    return tsr_error_set(err, TSR_ERR_IO, "%s: not a regular file", path);
  }
  file->fd = fd;
  file->size = (size_t)st.st_size;
  if (file->size == 0) {
    file->data = "";
    return TSR_OK;
  }
  /* populated up front: one read-ahead in the kernel instead of a fault per 4 KiB page */
  void *m = mmap(NULL, file->size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  if (m == MAP_FAILED) {
    int e = errno;
    close(fd);
    file->fd = -1;
    return tsr_error_set(err, TSR_ERR_IO, "%s: cannot map %zu bytes: %s", path, file->size, strerror(e));
  }
  madvise(m, file->size, MADV_SEQUENTIAL);
  file->map_base = m;
  file->map_size = file->size;
  file->data = m;
  return TSR_OK;
}

void tsr_unmap_file(tsr_mapped_file *file) {
  if (file->map_base) munmap(file->map_base, file->map_size);
  if (file->fd >= 0) close(file->fd);
  memset(file, 0, sizeof *file);
  file->fd = -1;
}

/* Whether |v| is a multiple of 10^(floor(log10|v|) - D + 1), i.e. has at most D significant
 * digits; *step gets that power of ten. log10 may round across a power of ten, so the exponent
 * above is tried too. r < 10^D <= 10^8: the division's rounding is below 1e-7, a digit more is
 * >= 0.1. */
static int has_digits(double v, int D, double *step) {
  double st = pow(10.0, floor(log10(v)) - D + 1), r = v / st;
  if (fabs(r - nearbyint(r)) <= 1e-6 + 1e-12 * r) return *step = st, 1;
  st *= 10, r = v / st;
  if (r >= 1 && fabs(r - nearbyint(r)) <= 1e-6 + 1e-12 * r) return *step = st, 1;
  return 0;
}

/* The step of a file written with a fixed number D of significant digits (printf's %.Dg, what
 * many exporters and C++ streams write): x is then a multiple of 10^(floor(log10|x|) - D + 1),
 * so values below 1 carry more decimals than the large ones and no single decimal step fits
 * them all but the finest. The smallest D (1..8) for which every sample is such a multiple
 * gives the step of the largest sample, the precision of the file's coarsest numbers, where
 * copies of one object differ most. A rounding to D digits leaves about nine numbers in ten
 * with all D of them (the last is 0 one time in ten); numbers that are short because they are
 * exact (1.6, 0.25, a hand-written or shortest-round-trip file) mostly need fewer, so D is
 * taken for a rounding only when at least half the samples need all D digits. 0 when no D up
 * to 8 fits, or they are not a rounding (full precision). */
static double significant_digits_step(const double *x, size_t samples, size_t stride) {
  for (int D = 1; D <= 8; ++D) {
    double coarsest = 0, step;
    size_t nonzero = 0, full = 0;
    int fits = 1;
    for (size_t s = 0; s < samples && fits; ++s) {
      double v = fabs(x[s * stride]);
      if (v == 0 || !isfinite(v)) continue;
      ++nonzero;
      if (!has_digits(v, D, &step)) fits = 0;
      else if (step > coarsest) coarsest = step;
      if (fits && (D == 1 || !has_digits(v, D - 1, &step))) ++full;
    }
    if (fits) return 2 * full >= nonzero ? coarsest : 0;
  }
  return 0;
}

/* The quantum (tsr_soup_quantum) and, in *decimal_out, the decimal step when that is what sets it. */
static double soup_precision(const tsr_soup *soup, double *decimal_out) {
  *decimal_out = 0;
  size_t n = 3 * soup->n_vertices;
  if (n == 0) return 0;
  size_t samples = n < 30000 ? n : 30000, stride = n / samples;
  double maxabs = 0;
  for (size_t i = 0; i < n; ++i) maxabs = fmax(maxabs, fabs(soup->positions[i]));
  /* decimal step: the smallest k for which every sample is a multiple of 10^-k */
  int k_found = -1;
  for (int k = 0; k <= 12 && k_found < 0; ++k) {
    double scale = pow(10.0, k), worst = 0;
    for (size_t s = 0; s < samples; ++s) {
      double x = soup->positions[s * stride] * scale;
      if (fabs(x) > 1e15) {
        worst = 1;
        break;
      }
      worst = fmax(worst, fabs(x - nearbyint(x)));
    }
    if (worst < 1e-6) k_found = k;
  }
  double decimal = k_found >= 0 ? pow(10.0, -k_found) : 0;
  /* a step that is coarse next to the coordinates is a lattice the data lies on (a grid-aligned
   * model written at full precision), not a rounding of the file */
  if (decimal > 1e-3 * maxabs) decimal = 0;
  double significant = significant_digits_step(soup->positions, samples, stride);
  if (significant > 1e-3 * maxabs) significant = 0;
  if (significant > decimal) decimal = significant;
  /* float32: every sample within half a decimal step (or exactly) of a float32 value */
  int is_float = 1;
  for (size_t s = 0; s < samples && is_float; ++s) {
    double x = soup->positions[s * stride];
    volatile float f = (float)x;
    double d = fabs((double)f - x);
    is_float = decimal > 0 ? d <= 0.51 * decimal : d == 0; /* 0.51: the decimal rounding itself */
  }
  double fspacing = 0;
  if (is_float && maxabs > 0) {
    int e;
    frexp(maxabs, &e); /* maxabs = m 2^e, 0.5 <= m < 1: float spacing there is 2^(e-24) */
    fspacing = ldexp(1.0, e - 24);
  }
  double q = fmax(fmax(decimal, fspacing), soup->source_quantum);
  if (decimal > 0 && decimal >= q) *decimal_out = decimal;
  return q > 0 ? q : 1e-16 * maxabs;
}

double tsr_soup_quantum(const tsr_soup *soup) {
  double decimal;
  return soup_precision(soup, &decimal);
}

double tsr_soup_decimal_quantum(const tsr_soup *soup) {
  double decimal;
  soup_precision(soup, &decimal);
  return decimal;
}
