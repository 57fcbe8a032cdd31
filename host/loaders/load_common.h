/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared machinery of the native format parsers (load_obj.c, load_ply.c, load_stl.c,
 * load_off.c) and the Assimp adapter (load_assimp.c): a growing triangle list that keeps
 * every face's index, triangulates polygons (now, or later when the vertex positions are
 * not known yet), and error reports that name the line or byte offset. */
#ifndef TSR_LOAD_COMMON_H
#define TSR_LOAD_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "loaders.h"
#include "numparse.h"
#include "triangulate.h"

/* A polygon whose triangulation waits for the vertex positions (OBJ chunks parsed in
 * parallel, PLY files that list faces before vertices). Its n-2 triangle slots are reserved
 * in file order and filled by tsr_tri_sink_resolve. */
typedef struct tsr_pending_polygon {
  size_t first_triangle; /* slot of its first triangle in the sink */
  size_t first_corner;   /* its corners in tsr_tri_sink.pending_corners */
  size_t n_corners;
} tsr_pending_polygon;

typedef struct tsr_tri_sink {
  uint32_t *triangles;   /* 3 per triangle, indices into the file's vertices */
  uint32_t *face_index;  /* 1 per triangle */
  size_t n_triangles, capacity;
  uint32_t *pending_corners;
  size_t n_pending_corners, pending_corners_capacity;
  tsr_pending_polygon *pending;
  size_t n_pending, pending_capacity;
  size_t n_polygons;           /* faces with more than 3 corners */
  size_t n_skipped_primitives; /* faces with fewer than 3 corners, points, lines */
  tsr_triangulator triangulator;
  int borrowed; /* triangles/face_index point into a caller's array of exactly `capacity`
                   triangles: never grown, never freed */
} tsr_tri_sink;

/* Ensures room for `more` triangles. 0, or -1 on OOM/overflow (or, borrowed, when they do
 * not fit). */
int tsr_tri_sink_reserve(tsr_tri_sink *s, size_t more);

static inline int tsr_tri_sink_triangle(tsr_tri_sink *s, uint32_t a, uint32_t b, uint32_t c, uint32_t face) {
  if (s->n_triangles == s->capacity && tsr_tri_sink_reserve(s, 1)) return -1;
  uint32_t *t = s->triangles + 3 * s->n_triangles;
  t[0] = a, t[1] = b, t[2] = c;
  s->face_index[s->n_triangles++] = face;
  return 0;
}

/* Adds one source face with n corners (indices already validated). Fewer than 3 corners:
 * counted as a skipped primitive. More than 3: counted in n_polygons and triangulated with
 * `positions` (3 doubles per vertex), or reserved for tsr_tri_sink_resolve when positions is
 * NULL. 0, or -1 on OOM. */
int tsr_tri_sink_face(tsr_tri_sink *s, const uint32_t *corners, size_t n, uint32_t face, const double *positions);

/* Triangulates every pending polygon now that the positions are known. 0, or -1 on OOM. */
int tsr_tri_sink_resolve(tsr_tri_sink *s, const double *positions);

void tsr_tri_sink_free(tsr_tri_sink *s);

/* Moves the sink's triangles into `out` (a single-file soup from tsr_soup_init_single whose
 * positions are already set) and frees the rest of the sink. */
void tsr_tri_sink_move_to_soup(tsr_tri_sink *s, tsr_soup *out);

/* 1-based line number of byte `offset` of data (counts the newlines before it). Used only
 * when reporting an error, so the hot loops never track lines. */
size_t tsr_line_of_offset(const char *data, size_t offset);

/* Where "the file ends" is reported in a text file: its last byte, so the message names the
 * last line rather than the empty one after the final newline. */
static inline const char *tsr_eof_position(const char *data, const char *end) { return end > data ? end - 1 : end; }

/* "PATH:LINE: what" for text formats (line computed from the byte offset). */
/* Adds a copy of `message` to soup->warnings; TSR_ERR_MEMORY when it cannot (host/loaders/soup.c). */
tsr_status tsr_soup_warn(tsr_soup *soup, const char *message);
tsr_status tsr_text_error(tsr_error *err, tsr_status status, const char *path, const char *data, size_t offset,
                          const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;

/* "PATH: offset N: what" for binary formats. */
tsr_status tsr_binary_error(tsr_error *err, tsr_status status, const char *path, size_t offset, const char *fmt,
                            ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* A byte that has no business in a text scene file: control characters other than tab,
 * newline, carriage return, form feed, vertical tab; and DEL. */
static inline int tsr_is_binary_byte(char ch) {
  unsigned char c = (unsigned char)ch;
  return (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v') || c == 0x7f;
}

/* tsr_parse_double that refuses to start at white space: its strtod fallback would skip
 * blanks and even newlines, silently taking a number from the next line. */
static inline const char *tsr_parse_number(const char *p, const char *end, double *out) {
  if (p >= end || tsr_is_blank(*p) || *p == '\n') return NULL;
  return tsr_parse_double(p, end, out);
}

/* Writes a printable rendering of at most `max` bytes of a token into buf (for messages). */
void tsr_describe_token(char *buf, size_t size, const char *p, const char *end, size_t max);

/* OBJ parsing with an explicit chunk size, for tests and the fuzzer: chunks of about
 * `chunk_bytes` bytes (at line boundaries) are parsed as in the parallel path even for small
 * files, so the stitching of chunks can be checked against a one-chunk parse. chunk_bytes 0
 * picks the size used by tsr_load_obj. */
tsr_status tsr_load_obj_chunked(const char *path, const char *data, size_t size, int threads, size_t chunk_bytes,
                                tsr_soup *out, tsr_error *err);

#endif
