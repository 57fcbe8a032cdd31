/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared machinery of the scene parsers (see load_common.h). */
#include "load_common.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "util.h"

int tsr_tri_sink_reserve(tsr_tri_sink *s, size_t more) {
  if (more > SIZE_MAX - s->n_triangles) return -1;
  size_t need = s->n_triangles + more;
  if (need <= s->capacity) return 0;
  if (s->borrowed) return -1;
  size_t cap = s->capacity ? s->capacity : 256;
  while (cap < need) {
    if (cap > SIZE_MAX / 2) return -1;
    cap *= 2;
  }
  if (cap > SIZE_MAX / (3 * sizeof(uint32_t))) return -1;
  uint32_t *t = realloc(s->triangles, cap * 3 * sizeof(uint32_t));
  if (!t) return -1;
  s->triangles = t;
  uint32_t *f = realloc(s->face_index, cap * sizeof(uint32_t));
  if (!f) return -1; /* triangles stays valid (larger); capacity unchanged */
  s->face_index = f;
  s->capacity = cap;
  return 0;
}

/* Triangulates corners[0..n) into the n-2 slots starting at `slot`. */
static int triangulate_into(tsr_tri_sink *s, size_t slot, const uint32_t *corners, size_t n,
                            const double *positions) {
  uint32_t *out = s->triangles + 3 * slot;
  if (tsr_triangulate(&s->triangulator, positions, corners, n, out)) return -1;
  for (size_t i = 0; i < 3 * (n - 2); ++i) out[i] = corners[out[i]];
  return 0;
}

int tsr_tri_sink_face(tsr_tri_sink *s, const uint32_t *corners, size_t n, uint32_t face, const double *positions) {
  if (n < 3) {
    s->n_skipped_primitives++;
    return 0;
  }
  if (n == 3) return tsr_tri_sink_triangle(s, corners[0], corners[1], corners[2], face);
  s->n_polygons++;
  if (tsr_tri_sink_reserve(s, n - 2)) return -1;
  size_t slot = s->n_triangles;
  for (size_t i = 0; i < n - 2; ++i) s->face_index[slot + i] = face;
  if (positions) {
    if (triangulate_into(s, slot, corners, n, positions)) return -1;
  } else {
    if (tsr_grow((void **)&s->pending, &s->pending_capacity, s->n_pending + 1, sizeof *s->pending)) return -1;
    if (n > SIZE_MAX - s->n_pending_corners ||
        tsr_grow((void **)&s->pending_corners, &s->pending_corners_capacity, s->n_pending_corners + n,
                 sizeof *s->pending_corners))
      return -1;
    memcpy(s->pending_corners + s->n_pending_corners, corners, n * sizeof *corners);
    s->pending[s->n_pending++] = (tsr_pending_polygon){slot, s->n_pending_corners, n};
    s->n_pending_corners += n;
    /* placeholder until resolved: a degenerate triangle on the polygon's first corner */
    for (size_t i = 0; i < 3 * (n - 2); ++i) s->triangles[3 * slot + i] = corners[0];
  }
  s->n_triangles += n - 2;
  return 0;
}

int tsr_tri_sink_resolve(tsr_tri_sink *s, const double *positions) {
  for (size_t i = 0; i < s->n_pending; ++i) {
    const tsr_pending_polygon *p = &s->pending[i];
    if (triangulate_into(s, p->first_triangle, s->pending_corners + p->first_corner, p->n_corners, positions))
      return -1;
  }
  free(s->pending);
  free(s->pending_corners);
  s->pending = NULL, s->pending_corners = NULL;
  s->n_pending = s->pending_capacity = s->n_pending_corners = s->pending_corners_capacity = 0;
  return 0;
}

void tsr_tri_sink_free(tsr_tri_sink *s) {
  if (!s->borrowed) {
    free(s->triangles);
    free(s->face_index);
  }
  free(s->pending);
  free(s->pending_corners);
  tsr_triangulator_free(&s->triangulator);
  memset(s, 0, sizeof *s);
}

void tsr_tri_sink_move_to_soup(tsr_tri_sink *s, tsr_soup *out) {
  out->triangles = s->triangles;
  out->face_index = s->face_index;
  out->n_triangles = s->n_triangles;
  out->n_polygons += s->n_polygons;
  out->n_skipped_primitives += s->n_skipped_primitives;
  s->triangles = NULL, s->face_index = NULL;
  tsr_tri_sink_free(s);
}

size_t tsr_line_of_offset(const char *data, size_t offset) {
  size_t line = 1;
  const char *p = data, *end = data + offset;
  while (p < end) {
    const char *nl = memchr(p, '\n', (size_t)(end - p));
    if (!nl) break;
    ++line;
    p = nl + 1;
  }
  return line;
}

tsr_status tsr_text_error(tsr_error *err, tsr_status status, const char *path, const char *data, size_t offset,
                          const char *fmt, ...) {
  char what[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  return tsr_error_set(err, status, "%s:%zu: %s", path, tsr_line_of_offset(data, offset), what);
}

tsr_status tsr_binary_error(tsr_error *err, tsr_status status, const char *path, size_t offset, const char *fmt,
                            ...) {
  char what[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  return tsr_error_set(err, status, "%s: offset %zu: %s", path, offset, what);
}

void tsr_describe_token(char *buf, size_t size, const char *p, const char *end, size_t max) {
  size_t w = 0;
  if (!size) return;
  for (size_t i = 0; p + i < end && i < max && w + 5 < size; ++i) {
    unsigned char c = (unsigned char)p[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') break;
    if (c >= 0x21 && c < 0x7f && c != '\'') {
      buf[w++] = (char)c;
    } else {
      snprintf(buf + w, size - w, "\\x%02x", c);
      w += 4;
    }
  }
  buf[w] = '\0';
}
