/* SPDX-License-Identifier: GPL-3.0-or-later */
/* STL (stereolithography) reader.
 *
 * Follows the format as defined by 3D Systems ("StereoLithography Interface Specification",
 * 1989/1995; summarised in Marshall Burns, "Automated Fabrication", section 6.5):
 * - Binary: an 80-byte header (free text, ignored), a little-endian uint32 triangle count n,
 *   then n records of 50 bytes: normal (3 float32, ignored), three vertices (3 float32 each),
 *   a uint16 attribute byte count (ignored). The file must be exactly 84 + 50 n bytes;
 *   shorter is TSR_ERR_TRUNCATED, longer is TSR_ERR_FORMAT. That size test, not the header
 *   text, decides binary vs ASCII: many binary files start their header with "solid".
 * - ASCII: `solid [name]`, then facets `facet normal nx ny nz` / `outer loop` /
 *   `vertex x y z` (three of them) / `endloop` / `endfacet`, then `endsolid [name]`. Several
 *   solids give several meshes named by their `solid` lines; facets are numbered from 0 in
 *   each solid. Keywords are matched case-insensitively (some exporters write upper case).
 *   A loop with other than three vertices is kept as a polygon (fewer than three: skipped
 *   primitive). A missing final `endsolid` after a complete facet is tolerated.
 * Every triangle gets three fresh vertices (STL shares none). Normals are not used, so they
 * may be anything numeric (exporters write NaN normals for degenerate facets); a NaN/Inf
 * vertex coordinate is TSR_ERR_NONFINITE. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "load_common.h"
#include "numparse.h"
#include "util.h"

enum { STL_HEADER = 80, STL_PREFIX = 84, STL_RECORD = 50 };

static float le_float(const unsigned char *p) {
  uint32_t u;
  memcpy(&u, p, 4);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  u = __builtin_bswap32(u);
#endif
  float f;
  memcpy(&f, &u, 4);
  return f;
}

static uint32_t le_u32(const unsigned char *p) {
  uint32_t u;
  memcpy(&u, p, 4);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  u = __builtin_bswap32(u);
#endif
  return u;
}

static tsr_status load_binary(const char *path, const char *data, size_t n, int threads, tsr_soup *out,
                              tsr_error *err) {
  if (n > UINT32_MAX / 3)
    return tsr_binary_error(err, TSR_ERR_RANGE, path, STL_HEADER, "%zu triangles need more than 2^32-1 vertices", n);
  double *positions = tsr_alloc_array(n, 9 * sizeof(double));
  uint32_t *triangles = tsr_alloc_array(n, 3 * sizeof(uint32_t));
  uint32_t *faces = tsr_alloc_array(n, sizeof(uint32_t));
  if (!positions || !triangles || !faces) {
    free(positions), free(triangles), free(faces);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  const unsigned char *records = (const unsigned char *)data + STL_PREFIX;
  int nonfinite = 0;
  #pragma omp parallel for num_threads(threads) schedule(static) reduction(| : nonfinite) if (n > 65536)
  for (size_t t = 0; t < n; ++t) {
    const unsigned char *vertex = records + t * STL_RECORD + 12; /* after the normal */
    double *dst = positions + 9 * t;
    for (int k = 0; k < 9; ++k) {
      dst[k] = le_float(vertex + 4 * k);
      nonfinite |= !isfinite(dst[k]);
    }
    uint32_t first = (uint32_t)(3 * t);
    triangles[3 * t] = first, triangles[3 * t + 1] = first + 1, triangles[3 * t + 2] = first + 2;
    faces[t] = (uint32_t)t;
  }
  if (nonfinite) {
    for (size_t i = 0; i < 9 * n; ++i)
      if (!isfinite(positions[i])) {
        size_t t = i / 9, offset = STL_PREFIX + t * STL_RECORD + 12 + 4 * (i % 9);
        double value = positions[i];
        free(positions), free(triangles), free(faces);
        return tsr_binary_error(err, TSR_ERR_NONFINITE, path, offset, "triangle %zu has a non-finite coordinate (%g)",
                                t, value);
      }
  }
  out->positions = positions, out->n_vertices = 3 * n;
  out->triangles = triangles, out->face_index = faces, out->n_triangles = n;
  size_t mesh_capacity = 0;
  if (tsr_soup_push_mesh(out, &mesh_capacity, "", 0, 0)) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  tsr_soup_close_meshes(out);
  return TSR_OK;
}

/* ---- ASCII ------------------------------------------------------------------------------ */

typedef struct stl_text {
  const char *path, *data, *p, *end;
  tsr_error *err;
  tsr_soup *out;
  size_t vertex_capacity, mesh_capacity;
  tsr_tri_sink sink;
} stl_text;

static int next_token(stl_text *s, const char **tok, size_t *len) {
  const char *p = tsr_skip_space(s->p, s->end);
  const char *q = p;
  while (q < s->end && !tsr_is_blank(*q) && *q != '\n') ++q;
  *tok = p, *len = (size_t)(q - p);
  s->p = q;
  return q > p;
}

static int token_is(const char *tok, size_t len, const char *word) {
  return len == strlen(word) && strncasecmp(tok, word, len) == 0;
}

#define STL_FAIL(st, at, ...) tsr_text_error(s->err, (st), s->path, s->data, (size_t)((at) - s->data), __VA_ARGS__)

/* Reads the next token and requires it to be `word`. */
static tsr_status expect(stl_text *s, const char *word) {
  const char *tok;
  size_t len;
  char text[64];
  if (!next_token(s, &tok, &len))
    return STL_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(s->data, s->end), "file ends where '%s' was expected (truncated)", word);
  if (!token_is(tok, len, word)) {
    tsr_describe_token(text, sizeof text, tok, s->end, 32);
    return STL_FAIL(TSR_ERR_FORMAT, tok, "expected '%s', found '%s'", word, text);
  }
  return TSR_OK;
}

static tsr_status number(stl_text *s, double *v, const char *what) {
  const char *tok;
  size_t len;
  char text[64];
  if (!next_token(s, &tok, &len))
    return STL_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(s->data, s->end), "file ends inside a %s (truncated)", what);
  if (tsr_parse_number(tok, tok + len, v) != tok + len) {
    tsr_describe_token(text, sizeof text, tok, s->end, 32);
    return STL_FAIL(TSR_ERR_FORMAT, tok, "malformed number '%s' in a %s", text, what);
  }
  return TSR_OK;
}

/* One `facet ... endfacet` (the `facet` token already read). */
static tsr_status read_facet(stl_text *s, uint32_t face) {
  tsr_status st;
  double ignored;
  if ((st = expect(s, "normal"))) return st;
  for (int k = 0; k < 3; ++k)
    if ((st = number(s, &ignored, "facet normal"))) return st;
  if ((st = expect(s, "outer")) || (st = expect(s, "loop"))) return st;
  size_t first = s->out->n_vertices;
  for (;;) {
    const char *tok;
    size_t len;
    char text[64];
    if (!next_token(s, &tok, &len)) return STL_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(s->data, s->end), "file ends inside a facet (truncated)");
    if (token_is(tok, len, "endloop")) break;
    if (!token_is(tok, len, "vertex")) {
      tsr_describe_token(text, sizeof text, tok, s->end, 32);
      return STL_FAIL(TSR_ERR_FORMAT, tok, "expected 'vertex' or 'endloop', found '%s'", text);
    }
    if (s->out->n_vertices >= UINT32_MAX)
      return STL_FAIL(TSR_ERR_RANGE, tok, "more than 2^32-1 vertices");
    if (tsr_grow((void **)&s->out->positions, &s->vertex_capacity, s->out->n_vertices + 1, 3 * sizeof(double)))
      return tsr_error_set(s->err, TSR_ERR_MEMORY, "%s: out of memory", s->path);
    double *dst = s->out->positions + 3 * s->out->n_vertices;
    for (int k = 0; k < 3; ++k) {
      const char *at = tsr_skip_space(s->p, s->end);
      if ((st = number(s, &dst[k], "vertex"))) return st;
      if (!isfinite(dst[k])) {
        tsr_describe_token(text, sizeof text, at, s->end, 32);
        return STL_FAIL(TSR_ERR_NONFINITE, at, "vertex has a non-finite coordinate '%s'", text);
      }
    }
    s->out->n_vertices++;
  }
  if ((st = expect(s, "endfacet"))) return st;
  size_t n = s->out->n_vertices - first;
  if (n == 3) {
    if (tsr_tri_sink_triangle(&s->sink, (uint32_t)first, (uint32_t)first + 1, (uint32_t)first + 2, face))
      return tsr_error_set(s->err, TSR_ERR_MEMORY, "%s: out of memory", s->path);
    return TSR_OK;
  }
  uint32_t corners_small[16];
  uint32_t *corners = n <= 16 ? corners_small : tsr_alloc_array(n, sizeof(uint32_t));
  if (!corners) return tsr_error_set(s->err, TSR_ERR_MEMORY, "%s: out of memory", s->path);
  for (size_t i = 0; i < n; ++i) corners[i] = (uint32_t)(first + i);
  int rc = tsr_tri_sink_face(&s->sink, corners, n, face, s->out->positions);
  if (corners != corners_small) free(corners);
  if (rc) return tsr_error_set(s->err, TSR_ERR_MEMORY, "%s: out of memory", s->path);
  return TSR_OK;
}

/* The rest of the current line, trimmed (a solid's name). */
static void rest_of_line(stl_text *s, const char **name, size_t *len) {
  const char *p = tsr_skip_blanks(s->p, s->end), *q = p;
  while (q < s->end && *q != '\n') ++q;
  s->p = q;
  while (q > p && tsr_is_blank(q[-1])) --q;
  *name = p, *len = (size_t)(q - p);
}

static tsr_status load_ascii(stl_text *s) {
  tsr_status st;
  for (;;) {
    const char *tok;
    size_t len;
    char text[64];
    if (!next_token(s, &tok, &len)) break; /* end of file between solids */
    if (!token_is(tok, len, "solid")) {
      tsr_describe_token(text, sizeof text, tok, s->end, 32);
      return STL_FAIL(TSR_ERR_FORMAT, tok, "expected 'solid', found '%s'", text);
    }
    const char *name;
    size_t name_len;
    rest_of_line(s, &name, &name_len);
    for (size_t i = 0; i < name_len; ++i)
      if (tsr_is_binary_byte(name[i]))
        return STL_FAIL(TSR_ERR_FORMAT, name + i, "binary data (byte 0x%02x) in a solid name", (unsigned char)name[i]);
    if (tsr_soup_push_mesh(s->out, &s->mesh_capacity, name, name_len, s->sink.n_triangles))
      return tsr_error_set(s->err, TSR_ERR_MEMORY, "%s: out of memory", s->path);
    uint64_t face = 0;
    for (;;) {
      if (!next_token(s, &tok, &len)) return TSR_OK; /* missing final endsolid: tolerated */
      if (token_is(tok, len, "endsolid")) {
        rest_of_line(s, &name, &name_len);
        break;
      }
      if (!token_is(tok, len, "facet")) {
        tsr_describe_token(text, sizeof text, tok, s->end, 32);
        return STL_FAIL(TSR_ERR_FORMAT, tok, "expected 'facet' or 'endsolid', found '%s'", text);
      }
      if (face > UINT32_MAX) return STL_FAIL(TSR_ERR_RANGE, tok, "more than 2^32 facets in one solid");
      if ((st = read_facet(s, (uint32_t)face++))) return st;
    }
  }
  return TSR_OK;
}

/* Does the file read as ASCII STL? "solid" first, no binary byte where a binary file has its
 * header and count, then a facet or an endsolid (or nothing) after the first line. */
static int looks_ascii(const char *data, size_t size) {
  const char *end = data + size, *p = tsr_skip_space(data, end);
  if ((size_t)(end - p) < 5 || strncasecmp(p, "solid", 5) != 0) return 0;
  for (size_t i = 0; i < size && i < STL_PREFIX; ++i)
    if (tsr_is_binary_byte(data[i])) return 0;
  const char *nl = memchr(p, '\n', (size_t)(end - p));
  if (!nl) return 1; /* "solid name" alone: ASCII, and empty */
  p = tsr_skip_space(nl + 1, end);
  if (p == end) return 1;
  return ((size_t)(end - p) >= 5 && strncasecmp(p, "facet", 5) == 0) ||
         ((size_t)(end - p) >= 8 && strncasecmp(p, "endsolid", 8) == 0);
}

tsr_status tsr_load_stl(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err) {
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  if (threads < 1) threads = 1;
  uint64_t expected = 0;
  int have_count = size >= STL_PREFIX;
  if (have_count) expected = STL_PREFIX + (uint64_t)STL_RECORD * le_u32((const unsigned char *)data + STL_HEADER);
  if (have_count && expected == size) {
    st = load_binary(path, data, (size_t)((size - STL_PREFIX) / STL_RECORD), threads, out, err);
  } else if (looks_ascii(data, size) || !have_count) {
    stl_text s;
    memset(&s, 0, sizeof s);
    s.path = path, s.data = data, s.p = data, s.end = data + size, s.err = err, s.out = out;
    if (!looks_ascii(data, size)) {
      st = tsr_binary_error(err, TSR_ERR_TRUNCATED, path, size,
                            "file too short for a binary STL (%zu bytes, at least 84 needed) and not ASCII STL", size);
    } else {
      st = load_ascii(&s);
      if (!st) {
        tsr_tri_sink_move_to_soup(&s.sink, out);
        tsr_soup_close_meshes(out);
      }
    }
    tsr_tri_sink_free(&s.sink);
  } else if (expected > size) {
    st = tsr_binary_error(err, TSR_ERR_TRUNCATED, path, size,
                          "binary STL header says %llu triangles (%llu bytes) but the file has %zu bytes (truncated)",
                          (unsigned long long)((expected - STL_PREFIX) / STL_RECORD), (unsigned long long)expected, size);
  } else {
    st = tsr_binary_error(err, TSR_ERR_FORMAT, path, (size_t)expected,
                          "binary STL header says %llu triangles (%llu bytes) but the file has %zu bytes",
                          (unsigned long long)((expected - STL_PREFIX) / STL_RECORD), (unsigned long long)expected, size);
  }
  if (st) tsr_soup_free(out);
  return st;
}
