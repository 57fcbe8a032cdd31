/* SPDX-License-Identifier: GPL-3.0-or-later */
/* OFF (Object File Format) reader.
 *
 * Follows the Geomview OFF description (Geomview manual, "OFF Files"; the Princeton Shape
 * Benchmark uses the same format):
 *   [ST][C][N][4][n]OFF      header keyword (optional)
 *   [Ndim]                   only with the n prefix
 *   NVertices NFaces [NEdges]
 *   x y z [...]              one vertex per line
 *   n i0 ... i(n-1) [colour] one face per line, 0-based indices
 * - Only the first coordinates of a vertex line are used: the values that follow (normal N,
 *   colour C, texture ST, or any per-vertex extension) are ignored, so all variants read the
 *   same way. With the 4 prefix a vertex is homogeneous (x y z w) and is divided by w, as the
 *   manual defines it; nOFF is read when Ndim is 3 (4nOFF: 3 + w) and refused
 *   (TSR_ERR_UNSUPPORTED) for other dimensions. The colour after a face's indices is ignored.
 * - `#` starts a comment anywhere; blank lines are skipped. The counts may share the
 *   keyword's line. NEdges may be missing.
 * - Binary OFF (`OFF BINARY`) is refused with TSR_ERR_UNSUPPORTED.
 * Errors name the line: missing or malformed numbers (TSR_ERR_FORMAT), counts the file
 * cannot hold (TSR_ERR_TRUNCATED, checked against the file size before allocating), indices
 * out of range (TSR_ERR_RANGE), NaN/Inf or w = 0 (TSR_ERR_NONFINITE). Data after the last
 * face is ignored. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "load_common.h"
#include "numparse.h"
#include "util.h"

typedef struct off_reader {
  const char *path, *data, *p, *end;
  tsr_error *err;
  const char *line, *line_end; /* current content line, comment removed */
} off_reader;

#define OFF_FAIL(st, at, ...) tsr_text_error(r->err, (st), r->path, r->data, (size_t)((at) - r->data), __VA_ARGS__)

/* Advances to the next line with content. 0 at the end of the file; -1 (error set) on binary
 * data. */
static int next_line(off_reader *r, tsr_status *st) {
  while (r->p < r->end) {
    const char *nl = memchr(r->p, '\n', (size_t)(r->end - r->p));
    const char *line = r->p, *line_end = nl ? nl : r->end;
    r->p = nl ? nl + 1 : r->end;
    const char *hash = memchr(line, '#', (size_t)(line_end - line));
    const char *content_end = hash ? hash : line_end;
    for (const char *q = line; q < line_end; ++q)
      if (tsr_is_binary_byte(*q)) {
        *st = OFF_FAIL(TSR_ERR_FORMAT, q, "binary data (byte 0x%02x); not an OFF text file", (unsigned char)*q);
        return -1;
      }
    const char *first = tsr_skip_blanks(line, content_end);
    if (first == content_end) continue;
    r->line = first, r->line_end = content_end;
    return 1;
  }
  return 0;
}

/* Next token of the current line, or NULL. */
static const char *line_token(off_reader *r, const char **tok_end) {
  const char *p = tsr_skip_blanks(r->line, r->line_end);
  if (p == r->line_end) return NULL;
  const char *q = p;
  while (q < r->line_end && !tsr_is_blank(*q)) ++q;
  r->line = q;
  *tok_end = q;
  return p;
}

/* Next token, moving to the next content line when the current one is used up (header). */
static const char *any_token(off_reader *r, const char **tok_end, tsr_status *st) {
  for (;;) {
    const char *t = line_token(r, tok_end);
    if (t) return t;
    int rc = next_line(r, st);
    if (rc <= 0) return NULL;
  }
}

static int parse_count(const char *p, const char *end, uint64_t *out) {
  int64_t v;
  if (tsr_parse_int64(p, end, &v) != end || v < 0) return 0;
  *out = (uint64_t)v;
  return 1;
}

/* Parses a header keyword [ST][C][N][4][n]OFF; 0 when tok is not one. */
static int parse_keyword(const char *p, const char *end, int *homogeneous, int *ndim) {
  if (end - p < 3 || memcmp(end - 3, "OFF", 3) != 0) return 0;
  end -= 3;
  if (end - p >= 2 && p[0] == 'S' && p[1] == 'T') p += 2;
  if (p < end && *p == 'C') ++p;
  if (p < end && *p == 'N') ++p;
  if (p < end && *p == '4') *homogeneous = 1, ++p;
  if (p < end && *p == 'n') *ndim = 1, ++p;
  return p == end;
}

/* The header: the optional keyword (refusing binary OFF), nOFF's dimension and the vertex and
 * face counts, checked against the bytes that follow; *dim: numbers per vertex line. */
static tsr_status read_off_header(off_reader *r, int *homogeneous_out, int *dim_out, uint64_t *nv_out, uint64_t *nf_out) {
  tsr_status st = TSR_OK;
  const char *tok = NULL, *tok_end = NULL;
  char text[64];
  int rc = next_line(r, &st);
  if (rc < 0) return st;
  if (rc == 0) return OFF_FAIL(TSR_ERR_EMPTY, tsr_eof_position(r->data, r->end), "no OFF header");
  int homogeneous = 0, has_ndim = 0;
  const char *header = r->line;
  tok = line_token(r, &tok_end);
  if (parse_keyword(tok, tok_end, &homogeneous, &has_ndim)) {
    const char *save = r->line, *next_end;
    const char *next = line_token(r, &next_end);
    if (next && next_end - next == 6 && memcmp(next, "BINARY", 6) == 0)
      return OFF_FAIL(TSR_ERR_UNSUPPORTED, header, "binary OFF is not supported (convert it to ASCII OFF)");
    r->line = save;
  } else {
    r->line = header; /* the keyword is optional: this line holds the counts */
  }
  const char *at = header;
  int dim = 3;
  if (has_ndim) {
    uint64_t ndim;
    if (!(tok = any_token(r, &tok_end, &st))) return st ? st : OFF_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(r->data, r->end), "file ends before the dimension of nOFF");
    if (!parse_count(tok, tok_end, &ndim)) {
      tsr_describe_token(text, sizeof text, tok, tok_end, 32);
      return OFF_FAIL(TSR_ERR_FORMAT, tok, "malformed nOFF dimension '%s'", text);
    }
    if (ndim != 3)
      return OFF_FAIL(TSR_ERR_UNSUPPORTED, tok, "nOFF with %llu-dimensional vertices; only 3-D is supported",
                      (unsigned long long)ndim);
  }
  if (homogeneous) dim = 4;
  uint64_t counts[2];
  for (int k = 0; k < 2; ++k) {
    if (!(tok = any_token(r, &tok_end, &st)))
      return st ? st : OFF_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(r->data, r->end), "file ends before the vertex and face counts");
    if (!parse_count(tok, tok_end, &counts[k])) {
      tsr_describe_token(text, sizeof text, tok, tok_end, 32);
      return OFF_FAIL(TSR_ERR_FORMAT, tok, "malformed %s count '%s'", k ? "face" : "vertex", text);
    }
    at = tok;
  }
  uint64_t nv = counts[0], nf = counts[1];
  /* NEdges (optional) and anything else on the counts line are ignored. */
  if (nv > UINT32_MAX) return OFF_FAIL(TSR_ERR_RANGE, at, "%llu vertices; at most 2^32-1 are supported", (unsigned long long)nv);
  if (nf > (uint64_t)UINT32_MAX + 1) return OFF_FAIL(TSR_ERR_RANGE, at, "%llu faces; at most 2^32 are supported", (unsigned long long)nf);
  /* A vertex line needs dim numbers and separators, a face line at least "0\n". */
  uint64_t room = (uint64_t)(r->end - r->p) + 1;
  if (nv > room / (2 * (uint64_t)dim) || nf > (room - nv * 2 * (uint64_t)dim) / 2)
    return OFF_FAIL(TSR_ERR_TRUNCATED, at, "the counts promise %llu vertices and %llu faces but only %llu bytes follow (truncated)",
                    (unsigned long long)nv, (unsigned long long)nf, (unsigned long long)(room - 1));
  *homogeneous_out = homogeneous, *dim_out = dim, *nv_out = nv, *nf_out = nf;
  return TSR_OK;
}

/* The nv vertex lines into out->positions (homogeneous ones divided by w). */
static tsr_status read_off_vertices(off_reader *r, tsr_soup *out, uint64_t nv, int dim, int homogeneous) {
  tsr_status st = TSR_OK;
  const char *tok = NULL, *tok_end = NULL;
  char text[64];
  out->positions = tsr_alloc_array((size_t)nv, 3 * sizeof(double));
  if (!out->positions) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  out->n_vertices = (size_t)nv;
  for (uint64_t v = 0; v < nv; ++v) {
    int rc = next_line(r, &st);
    if (rc < 0) return st;
    if (rc == 0)
      return OFF_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(r->data, r->end), "file ends after %llu of %llu vertices (truncated)", (unsigned long long)v,
                      (unsigned long long)nv);
    const char *line = r->line;
    double x[4] = {0, 0, 0, 1};
    for (int k = 0; k < dim; ++k) {
      tok = line_token(r, &tok_end);
      if (!tok) return OFF_FAIL(TSR_ERR_FORMAT, line, "vertex %llu has %d coordinates, needs %d", (unsigned long long)v, k, dim);
      if (tsr_parse_number(tok, tok_end, &x[k]) != tok_end) {
        tsr_describe_token(text, sizeof text, tok, tok_end, 32);
        return OFF_FAIL(TSR_ERR_FORMAT, tok, "malformed coordinate '%s' of vertex %llu", text, (unsigned long long)v);
      }
    }
    double *dst = out->positions + 3 * v;
    for (int k = 0; k < 3; ++k) {
      dst[k] = homogeneous ? x[k] / x[3] : x[k];
      if (!isfinite(dst[k]))
        return OFF_FAIL(TSR_ERR_NONFINITE, line, "vertex %llu has a non-finite coordinate%s", (unsigned long long)v,
                        homogeneous ? " (or w = 0)" : "");
    }
  }
  return TSR_OK;
}

/* Face line f (the current line): its corners, checked against nv, into *corners and then the
 * sink. */
static tsr_status read_off_face(off_reader *r, uint64_t f, uint64_t nv, const double *positions, uint32_t **corners,
                                size_t *corners_capacity, tsr_tri_sink *sink) {
  const char *tok = NULL, *tok_end = NULL;
  char text[64];
  const char *line = r->line;
  uint64_t n;
  tok = line_token(r, &tok_end);
  if (!parse_count(tok, tok_end, &n)) {
    tsr_describe_token(text, sizeof text, tok, tok_end, 32);
    return OFF_FAIL(TSR_ERR_FORMAT, tok, "malformed corner count '%s' of face %llu", text, (unsigned long long)f);
  }
  if (n > (uint64_t)(r->line_end - r->line) / 2)
    return OFF_FAIL(TSR_ERR_FORMAT, line, "face %llu announces %llu corners but its line is too short", (unsigned long long)f,
                    (unsigned long long)n);
  if (tsr_grow((void **)corners, corners_capacity, (size_t)n, sizeof **corners))
    return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  for (uint64_t k = 0; k < n; ++k) {
    int64_t index;
    tok = line_token(r, &tok_end);
    if (!tok)
      return OFF_FAIL(TSR_ERR_FORMAT, line, "face %llu has %llu of its %llu corners", (unsigned long long)f,
                      (unsigned long long)k, (unsigned long long)n);
    if (tsr_parse_int64(tok, tok_end, &index) != tok_end) {
      tsr_describe_token(text, sizeof text, tok, tok_end, 32);
      return OFF_FAIL(TSR_ERR_FORMAT, tok, "malformed vertex index '%s' in face %llu", text, (unsigned long long)f);
    }
    if (index < 0 || (uint64_t)index >= nv)
      return OFF_FAIL(TSR_ERR_RANGE, tok, "face %llu uses vertex index %lld but the file has %llu vertices",
                      (unsigned long long)f, (long long)index, (unsigned long long)nv);
    (*corners)[k] = (uint32_t)index;
  }
  if (tsr_tri_sink_face(sink, *corners, (size_t)n, (uint32_t)f, positions))
    return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  return TSR_OK;
}

static tsr_status read_off(off_reader *r, tsr_soup *out) {
  int homogeneous = 0, dim = 3;
  uint64_t nv = 0, nf = 0;
  tsr_status st = read_off_header(r, &homogeneous, &dim, &nv, &nf);
  if (!st) st = read_off_vertices(r, out, nv, dim, homogeneous);
  if (st) return st;

  tsr_tri_sink sink;
  memset(&sink, 0, sizeof sink);
  uint32_t *corners = NULL;
  size_t corners_capacity = 0;
  if (tsr_tri_sink_reserve(&sink, (size_t)nf)) {
    st = tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
    goto done;
  }
  for (uint64_t f = 0; f < nf; ++f) {
    int rc = next_line(r, &st);
    if (rc < 0) goto done;
    if (rc == 0) {
      st = OFF_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(r->data, r->end), "file ends after %llu of %llu faces (truncated)", (unsigned long long)f,
                    (unsigned long long)nf);
      goto done;
    }
    st = read_off_face(r, f, nv, out->positions, &corners, &corners_capacity, &sink);
    if (st) goto done;
  }
  size_t mesh_capacity = 0;
  if (tsr_soup_push_mesh(out, &mesh_capacity, "", 0, 0)) {
    st = tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
    goto done;
  }
  tsr_tri_sink_move_to_soup(&sink, out);
  tsr_soup_close_meshes(out);
done:
  free(corners);
  tsr_tri_sink_free(&sink);
  return st;
}

tsr_status tsr_load_off(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err) {
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  off_reader r = {path, data, data, data + size, err, data, data};
  st = read_off(&r, out);
  if (st) tsr_soup_free(out);
  return st;
}
