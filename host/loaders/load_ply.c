/* SPDX-License-Identifier: GPL-3.0-or-later */
/* PLY (Stanford polygon file format) reader.
 *
 * Follows Greg Turk's "The PLY Polygon File Format" as published by Paul Bourke
 * (paulbourke.net/dataformats/ply/):
 * - Header: `ply`, `format ascii|binary_little_endian|binary_big_endian 1.0`, `comment ...`,
 *   `obj_info ...`, `element <name> <count>`, `property <type> <name>`,
 *   `property list <count type> <item type> <name>`, `end_header`. Lines may end in CRLF;
 *   blank header lines are tolerated.
 * - Types: char/int8, uchar/uint8, short/int16, ushort/uint16, int/int32, uint/uint32,
 *   float/float32, double/float64; binary data of either byte order is converted exactly
 *   (every type converts to double without rounding).
 * - The `vertex` element's x, y, z may have any scalar type and sit at any property position;
 *   the `face` element's list `vertex_indices` (or `vertex_index`) gives the corners; every
 *   other property and element (lists included) is skipped. `edge` elements are counted as
 *   skipped primitives. Faces are numbered in file order from 0 and may come before the
 *   vertices.
 * - ASCII data is read as a stream of numbers; every value must be a number of its
 *   property's type.
 * Rejected: a header that is not PLY or has an unknown keyword/type, a missing vertex element
 * or x/y/z, a face element without vertex_indices, float list counts or indices
 * (TSR_ERR_FORMAT); counts the file cannot hold, checked against the file size before
 * anything is allocated, and data that ends early (TSR_ERR_TRUNCATED with the byte offset);
 * negative or too large indices (TSR_ERR_RANGE naming the face); NaN/Inf coordinates
 * (TSR_ERR_NONFINITE). Bytes after the last element are ignored. Errors in the header and in
 * ASCII data name the line, errors in binary data the byte offset. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "load_common.h"
#include "numparse.h"
#include "util.h"

typedef enum ply_type {
  PLY_INT8 = 0,
  PLY_UINT8,
  PLY_INT16,
  PLY_UINT16,
  PLY_INT32,
  PLY_UINT32,
  PLY_FLOAT32,
  PLY_FLOAT64
} ply_type;

static const struct {
  const char *name;
  ply_type type;
} ply_type_names[] = {{"char", PLY_INT8},     {"int8", PLY_INT8},     {"uchar", PLY_UINT8},    {"uint8", PLY_UINT8},
                      {"short", PLY_INT16},   {"int16", PLY_INT16},   {"ushort", PLY_UINT16},  {"uint16", PLY_UINT16},
                      {"int", PLY_INT32},     {"int32", PLY_INT32},   {"uint", PLY_UINT32},    {"uint32", PLY_UINT32},
                      {"float", PLY_FLOAT32}, {"float32", PLY_FLOAT32}, {"double", PLY_FLOAT64}, {"float64", PLY_FLOAT64}};

static const size_t ply_type_size[] = {1, 1, 2, 2, 4, 4, 4, 8};

static int is_integer_type(ply_type t) { return t < PLY_FLOAT32; }

typedef enum { PLY_ASCII, PLY_LITTLE_ENDIAN, PLY_BIG_ENDIAN } ply_format;

typedef struct ply_property {
  const char *name;
  size_t name_len;
  int is_list;
  ply_type type;       /* scalar type, or the type of a list's items */
  ply_type count_type; /* lists only */
} ply_property;

typedef struct ply_element {
  const char *name;
  size_t name_len;
  uint64_t count;
  ply_property *props;
  size_t n_props, props_capacity;
} ply_element;

typedef struct ply_reader {
  const char *path;
  const char *data;
  size_t size;
  tsr_error *err;
  ply_format format;
  int swap; /* binary data in the other byte order than this machine's */
  ply_element *elements;
  size_t n_elements, elements_capacity;
  size_t data_offset;
  ptrdiff_t vertex_element, face_element;
  size_t xyz[3];     /* property numbers of x, y, z in the vertex element */
  size_t face_list;  /* property number of vertex_indices in the face element */
  int vertices_read; /* positions are known (faces after vertices can triangulate at once) */
  tsr_soup *out;
  tsr_tri_sink sink;
  uint32_t *corners;
  size_t corners_capacity;
  int threads;
} ply_reader;

static int name_is(const char *s, size_t len, const char *word) {
  size_t n = strlen(word);
  return len == n && memcmp(s, word, n) == 0;
}

/* ---- header ----------------------------------------------------------------------------- */

/* Splits a header line into at most `max` blank-separated tokens. */
static size_t split_tokens(const char *p, const char *end, const char **tok, size_t *len, size_t max) {
  size_t n = 0;
  for (;;) {
    p = tsr_skip_blanks(p, end);
    if (p == end) return n;
    const char *q = p;
    while (q < end && !tsr_is_blank(*q)) ++q;
    if (n < max) {
      tok[n] = p;
      len[n] = (size_t)(q - p);
    }
    ++n;
    p = q;
  }
}

static int parse_type(const char *s, size_t len, ply_type *t) {
  for (size_t i = 0; i < sizeof ply_type_names / sizeof *ply_type_names; ++i)
    if (name_is(s, len, ply_type_names[i].name)) {
      *t = ply_type_names[i].type;
      return 1;
    }
  return 0;
}

static int parse_count(const char *s, size_t len, uint64_t *out) {
  if (!len || len > 19) return 0;
  uint64_t v = 0;
  for (size_t i = 0; i < len; ++i) {
    if (s[i] < '0' || s[i] > '9') return 0;
    v = v * 10 + (uint64_t)(s[i] - '0');
  }
  *out = v;
  return 1;
}

#define HEADER_FAIL(st, at, ...) tsr_text_error(r->err, (st), r->path, r->data, (size_t)((at) - r->data), __VA_ARGS__)

static tsr_status parse_header(ply_reader *r) {
  const char *data = r->data, *end = data + r->size, *p = data;
  int have_format = 0;
  char tok_text[64];
  if (!(r->size >= 4 && memcmp(data, "ply\n", 4) == 0) && !(r->size >= 5 && memcmp(data, "ply\r\n", 5) == 0))
    return HEADER_FAIL(TSR_ERR_FORMAT, data, "not a PLY file (no 'ply' magic line)");
  for (size_t line_no = 0;; ++line_no) {
    const char *nl = memchr(p, '\n', (size_t)(end - p));
    if (!nl) return HEADER_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(data, end), "file ends inside the PLY header (no end_header)");
    const char *line_end = nl;
    if (line_end > p && line_end[-1] == '\r') --line_end;
    for (const char *q = p; q < line_end; ++q)
      if (tsr_is_binary_byte(*q))
        return HEADER_FAIL(TSR_ERR_FORMAT, q, "binary data (byte 0x%02x) in the PLY header", (unsigned char)*q);
    const char *tok[6];
    size_t len[6];
    size_t n = split_tokens(p, line_end, tok, len, 6);
    if (line_no == 0) {
      /* the magic line, checked above */
    } else if (n == 0) {
      /* blank line: tolerated */
    } else if (name_is(tok[0], len[0], "comment") || name_is(tok[0], len[0], "obj_info")) {
      /* ignored */
    } else if (name_is(tok[0], len[0], "format")) {
      if (n != 3) return HEADER_FAIL(TSR_ERR_FORMAT, p, "format line needs a format and a version");
      if (name_is(tok[1], len[1], "ascii")) r->format = PLY_ASCII;
      else if (name_is(tok[1], len[1], "binary_little_endian")) r->format = PLY_LITTLE_ENDIAN;
      else if (name_is(tok[1], len[1], "binary_big_endian")) r->format = PLY_BIG_ENDIAN;
      else {
        tsr_describe_token(tok_text, sizeof tok_text, tok[1], line_end, 32);
        return HEADER_FAIL(TSR_ERR_FORMAT, tok[1], "unknown PLY format '%s'", tok_text);
      }
      if (!name_is(tok[2], len[2], "1.0") && !name_is(tok[2], len[2], "1")) {
        tsr_describe_token(tok_text, sizeof tok_text, tok[2], line_end, 32);
        return HEADER_FAIL(TSR_ERR_UNSUPPORTED, tok[2], "unsupported PLY version '%s'", tok_text);
      }
      have_format = 1;
    } else if (name_is(tok[0], len[0], "element")) {
      if (n != 3) return HEADER_FAIL(TSR_ERR_FORMAT, p, "element line needs a name and a count");
      uint64_t count;
      if (!parse_count(tok[2], len[2], &count)) {
        tsr_describe_token(tok_text, sizeof tok_text, tok[2], line_end, 32);
        return HEADER_FAIL(TSR_ERR_FORMAT, tok[2], "malformed element count '%s'", tok_text);
      }
      if (tsr_grow((void **)&r->elements, &r->elements_capacity, r->n_elements + 1, sizeof *r->elements))
        return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
      ply_element *e = &r->elements[r->n_elements++];
      memset(e, 0, sizeof *e);
      e->name = tok[1], e->name_len = len[1], e->count = count;
    } else if (name_is(tok[0], len[0], "property")) {
      if (!r->n_elements) return HEADER_FAIL(TSR_ERR_FORMAT, p, "property before any element");
      ply_element *e = &r->elements[r->n_elements - 1];
      ply_property prop = {0};
      if (n >= 2 && name_is(tok[1], len[1], "list")) {
        if (n != 5) return HEADER_FAIL(TSR_ERR_FORMAT, p, "list property needs a count type, an item type and a name");
        if (!parse_type(tok[2], len[2], &prop.count_type) || !parse_type(tok[3], len[3], &prop.type)) {
          size_t bad = parse_type(tok[2], len[2], &prop.count_type) ? 3 : 2;
          tsr_describe_token(tok_text, sizeof tok_text, tok[bad], line_end, 32);
          return HEADER_FAIL(TSR_ERR_FORMAT, tok[bad], "unknown PLY type '%s'", tok_text);
        }
        if (!is_integer_type(prop.count_type))
          return HEADER_FAIL(TSR_ERR_FORMAT, tok[2], "list count type must be an integer type");
        prop.is_list = 1;
        prop.name = tok[4], prop.name_len = len[4];
      } else {
        if (n != 3) return HEADER_FAIL(TSR_ERR_FORMAT, p, "property line needs a type and a name");
        if (!parse_type(tok[1], len[1], &prop.type)) {
          tsr_describe_token(tok_text, sizeof tok_text, tok[1], line_end, 32);
          return HEADER_FAIL(TSR_ERR_FORMAT, tok[1], "unknown PLY type '%s'", tok_text);
        }
        prop.name = tok[2], prop.name_len = len[2];
      }
      if (tsr_grow((void **)&e->props, &e->props_capacity, e->n_props + 1, sizeof *e->props))
        return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
      e->props[e->n_props++] = prop;
    } else if (name_is(tok[0], len[0], "end_header")) {
      if (n != 1) return HEADER_FAIL(TSR_ERR_FORMAT, p, "unexpected text after end_header");
      r->data_offset = (size_t)(nl + 1 - data);
      break;
    } else {
      /* A line without a keyword of the format (Blender 2.47 writes "Created by Blender3D 247 -
       * www.blender.org" with no `comment`): Assimp and Blender read such a line as a comment,
       * and so does this reader, with a warning. A malformed element or property line, where
       * what follows depends on it, stays an error. */
      tsr_error w;
      tsr_describe_token(tok_text, sizeof tok_text, tok[0], line_end, 32);
      tsr_text_error(&w, TSR_ERR_FORMAT, r->path, r->data, (size_t)(tok[0] - r->data),
                     "unknown PLY header keyword '%s': the line is read as a comment", tok_text);
      if (tsr_soup_warn(r->out, w.message)) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
    }
    p = nl + 1;
  }
  if (!have_format) return HEADER_FAIL(TSR_ERR_FORMAT, data, "PLY header has no format line");
  int host_big = 0;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  host_big = 1;
#endif
  r->swap = r->format != PLY_ASCII && (r->format == PLY_BIG_ENDIAN) != host_big;

  /* Roles of the elements. */
  r->vertex_element = r->face_element = -1;
  for (size_t i = 0; i < r->n_elements; ++i) {
    ply_element *e = &r->elements[i];
    if (name_is(e->name, e->name_len, "vertex")) {
      if (r->vertex_element >= 0) return HEADER_FAIL(TSR_ERR_FORMAT, data, "PLY header has two vertex elements");
      r->vertex_element = (ptrdiff_t)i;
      static const char *const axis[3] = {"x", "y", "z"};
      for (int k = 0; k < 3; ++k) {
        size_t j = 0;
        while (j < e->n_props && !name_is(e->props[j].name, e->props[j].name_len, axis[k])) ++j;
        if (j == e->n_props)
          return HEADER_FAIL(TSR_ERR_FORMAT, e->name, "vertex element has no property '%s'", axis[k]);
        if (e->props[j].is_list)
          return HEADER_FAIL(TSR_ERR_FORMAT, e->props[j].name, "vertex property '%s' is a list", axis[k]);
        r->xyz[k] = j;
      }
    } else if (name_is(e->name, e->name_len, "face")) {
      if (r->face_element >= 0) return HEADER_FAIL(TSR_ERR_FORMAT, data, "PLY header has two face elements");
      r->face_element = (ptrdiff_t)i;
      size_t j = 0;
      while (j < e->n_props && !name_is(e->props[j].name, e->props[j].name_len, "vertex_indices") &&
             !name_is(e->props[j].name, e->props[j].name_len, "vertex_index"))
        ++j;
      if (j == e->n_props)
        return HEADER_FAIL(TSR_ERR_FORMAT, e->name, "face element has no vertex_indices list");
      if (!e->props[j].is_list)
        return HEADER_FAIL(TSR_ERR_FORMAT, e->props[j].name, "face property vertex_indices is not a list");
      if (!is_integer_type(e->props[j].type))
        return HEADER_FAIL(TSR_ERR_FORMAT, e->props[j].name, "vertex_indices must have an integer item type");
      r->face_list = j;
    }
  }
  if (r->vertex_element < 0) return HEADER_FAIL(TSR_ERR_FORMAT, data, "PLY header has no vertex element");
  if (r->elements[r->vertex_element].count > UINT32_MAX)
    return HEADER_FAIL(TSR_ERR_RANGE, r->elements[r->vertex_element].name, "%llu vertices; at most 2^32-1 are supported",
                       (unsigned long long)r->elements[r->vertex_element].count);
  if (r->face_element >= 0 && r->elements[r->face_element].count > (uint64_t)UINT32_MAX + 1)
    return HEADER_FAIL(TSR_ERR_RANGE, r->elements[r->face_element].name, "%llu faces; at most 2^32 are supported",
                       (unsigned long long)r->elements[r->face_element].count);
  return TSR_OK;
}

/* Refuses counts the file cannot hold before anything is allocated from them: every binary
 * element needs its scalars and list counts, every ASCII value at least one digit and a
 * separator. */
static tsr_status check_counts_fit(ply_reader *r) {
  int ascii = r->format == PLY_ASCII;
  uint64_t available = r->size - r->data_offset + (ascii ? 1 : 0); /* the last value needs no separator */
  uint64_t needed = 0;
  for (size_t i = 0; i < r->n_elements; ++i) {
    const ply_element *e = &r->elements[i];
    uint64_t per = 0; /* bytes each instance needs at the very least */
    for (size_t j = 0; j < e->n_props; ++j) {
      const ply_property *pr = &e->props[j];
      per += ascii ? 2 : ply_type_size[pr->is_list ? pr->count_type : pr->type];
    }
    if (per == 0) continue;
    if (e->count > (available - needed) / per) {
      const char *what = "the header promises %llu '%.*s' elements of at least %llu bytes each, but only %llu bytes "
                         "follow the header (truncated)";
      int name_len = (int)(e->name_len < 64 ? e->name_len : 64);
      unsigned long long count = (unsigned long long)e->count, bytes = (unsigned long long)(ascii ? per / 2 : per);
      unsigned long long after = (unsigned long long)(r->size - r->data_offset);
      if (ascii) return tsr_text_error(r->err, TSR_ERR_TRUNCATED, r->path, r->data, r->size, what, count, name_len, e->name, bytes, after);
      return tsr_binary_error(r->err, TSR_ERR_TRUNCATED, r->path, r->size, what, count, name_len, e->name, bytes, after);
    }
    needed += e->count * per;
  }
  return TSR_OK;
}

/* ---- binary data ------------------------------------------------------------------------ */

static inline uint64_t load_bits(const unsigned char *p, size_t n, int swap) {
  switch (n) {
  case 1: return p[0];
  case 2: {
    uint16_t v;
    memcpy(&v, p, 2);
    return swap ? __builtin_bswap16(v) : v;
  }
  case 4: {
    uint32_t v;
    memcpy(&v, p, 4);
    return swap ? __builtin_bswap32(v) : v;
  }
  default: {
    uint64_t v;
    memcpy(&v, p, 8);
    return swap ? __builtin_bswap64(v) : v;
  }
  }
}

static inline double binary_double(const unsigned char *p, ply_type t, int swap) {
  uint64_t b = load_bits(p, ply_type_size[t], swap);
  switch (t) {
  case PLY_INT8: return (double)(int8_t)(uint8_t)b;
  case PLY_UINT8: return (double)(uint8_t)b;
  case PLY_INT16: return (double)(int16_t)(uint16_t)b;
  case PLY_UINT16: return (double)(uint16_t)b;
  case PLY_INT32: return (double)(int32_t)(uint32_t)b;
  case PLY_UINT32: return (double)(uint32_t)b;
  case PLY_FLOAT32: {
    uint32_t u = (uint32_t)b;
    float f;
    memcpy(&f, &u, 4);
    return (double)f;
  }
  default: {
    double d;
    memcpy(&d, &b, 8);
    return d;
  }
  }
}

/* Integer types only (the header guarantees it for counts and indices). */
static inline int64_t binary_int(const unsigned char *p, ply_type t, int swap) {
  uint64_t b = load_bits(p, ply_type_size[t], swap);
  switch (t) {
  case PLY_INT8: return (int8_t)(uint8_t)b;
  case PLY_INT16: return (int16_t)(uint16_t)b;
  case PLY_INT32: return (int32_t)(uint32_t)b;
  default: return (int64_t)b;
  }
}

#define BIN_FAIL(st, offset, ...) tsr_binary_error(r->err, (st), r->path, (size_t)(offset), __VA_ARGS__)

static const char *element_label(const ply_reader *r, size_t e) {
  return (ptrdiff_t)e == r->vertex_element ? "vertex" : (ptrdiff_t)e == r->face_element ? "face" : "element";
}

/* Adds a face read from either encoding. */
static tsr_status emit_face(ply_reader *r, size_t n, uint64_t face_number) {
  const double *positions = r->vertices_read ? r->out->positions : NULL;
  int rc = n == 3 ? tsr_tri_sink_triangle(&r->sink, r->corners[0], r->corners[1], r->corners[2], (uint32_t)face_number)
                  : tsr_tri_sink_face(&r->sink, r->corners, n, (uint32_t)face_number, positions);
  if (rc) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  return TSR_OK;
}

static int reserve_corners(ply_reader *r, uint64_t n) {
  if (n > SIZE_MAX / sizeof(uint32_t)) return -1;
  return tsr_grow((void **)&r->corners, &r->corners_capacity, (size_t)n, sizeof *r->corners);
}

/* The x/y/z of count fixed-size vertices of `stride` bytes from at, in parallel: the first touch
 * of the positions array (the kernel zeroes its pages) is a large part of loading a big file;
 * the first non-finite vertex is the one reported. */
static tsr_status read_binary_vertices(ply_reader *r, const ply_element *e, size_t at, size_t stride) {
  const unsigned char *d = (const unsigned char *)r->data;
  size_t off[3] = {0, 0, 0};
  ply_type type[3];
  for (int k = 0; k < 3; ++k) {
    for (size_t j = 0; j < r->xyz[k]; ++j) off[k] += ply_type_size[e->props[j].type];
    type[k] = e->props[r->xyz[k]].type;
  }
  double *dst = r->out->positions;
  const size_t count = (size_t)e->count;
  size_t first_bad = SIZE_MAX;
  #pragma omp parallel for num_threads(count >= 65536 ? r->threads : 1) schedule(static) reduction(min : first_bad)
  for (size_t v = 0; v < count; ++v) {
    const unsigned char *base = d + at + v * stride;
    for (int k = 0; k < 3; ++k) {
      double x = binary_double(base + off[k], type[k], r->swap);
      if (!isfinite(x) && v < first_bad) first_bad = v;
      dst[3 * v + k] = x;
    }
  }
  if (first_bad != SIZE_MAX)
    for (int k = 0; k < 3; ++k) {
      const unsigned char *at_k = d + at + first_bad * stride + off[k];
      double x = binary_double(at_k, type[k], r->swap);
      if (!isfinite(x))
        return BIN_FAIL(TSR_ERR_NONFINITE, (size_t)(at_k - d), "vertex %zu has a non-finite coordinate (%g)", first_bad, x);
    }
  return TSR_OK;
}

/* Every face of the element a triangle with a uchar count and 32-bit indices in this machine's
 * byte order means fixed 13-byte records: filled in parallel, optimistically; 1 when that held
 * (and *pos advanced), 0 when the element must be read again from the start, one face at a time
 * (a polygon, a bad index). */
static int read_triangle_records(ply_reader *r, const ply_element *e, size_t at, uint32_t sign_bits, size_t *pos) {
  const unsigned char *d = (const unsigned char *)r->data;
  uint64_t n_vertices = r->out->n_vertices;
  const size_t count = (size_t)e->count;
  int all_triangles = 1;
  #pragma omp parallel for num_threads(r->threads) schedule(static) reduction(& : all_triangles)
  for (size_t i = 0; i < count; ++i) {
    const unsigned char *f = d + at + 13 * i;
    uint32_t v[3];
    memcpy(v, f + 1, 12);
    int ok = f[0] == 3 && v[0] < n_vertices && v[1] < n_vertices && v[2] < n_vertices && !((v[0] | v[1] | v[2]) & sign_bits);
    all_triangles &= ok;
    uint32_t *t = r->sink.triangles + 3 * i;
    t[0] = v[0], t[1] = v[1], t[2] = v[2];
    r->sink.face_index[i] = (uint32_t)i;
  }
  if (!all_triangles) return 0;
  r->sink.n_triangles = count;
  *pos = at + 13 * count;
  return 1;
}

/* Face i of a face element that is nothing but its corner list (count type ct, index type it),
 * read with every check from *at, which it advances. */
static tsr_status read_binary_face(ply_reader *r, const ply_element *e, uint64_t i, ply_type ct, ply_type it, size_t *at_io) {
  const unsigned char *d = (const unsigned char *)r->data;
  size_t size = r->size, at = *at_io;
  size_t csz = ply_type_size[ct], isz = ply_type_size[it];
  uint64_t n_vertices = r->out->n_vertices;
  if (size - at < csz)
    return BIN_FAIL(TSR_ERR_TRUNCATED, at, "file ends inside face %llu of %llu (truncated)", (unsigned long long)i,
                    (unsigned long long)e->count);
  int64_t count = binary_int(d + at, ct, r->swap);
  if (count < 0)
    return BIN_FAIL(TSR_ERR_FORMAT, at, "face %llu has a negative corner count (%lld)", (unsigned long long)i,
                    (long long)count);
  if ((uint64_t)count > (size - at - csz) / isz)
    return BIN_FAIL(TSR_ERR_TRUNCATED, at, "file ends inside face %llu of %llu (%lld corners; truncated)",
                    (unsigned long long)i, (unsigned long long)e->count, (long long)count);
  at += csz;
  if (count == 3) {
    int64_t a = binary_int(d + at, it, r->swap), b = binary_int(d + at + isz, it, r->swap),
            c = binary_int(d + at + 2 * isz, it, r->swap);
    if ((uint64_t)a >= n_vertices || (uint64_t)b >= n_vertices || (uint64_t)c >= n_vertices) {
      int k = (uint64_t)a >= n_vertices ? 0 : (uint64_t)b >= n_vertices ? 1 : 2;
      return BIN_FAIL(TSR_ERR_RANGE, at + (size_t)k * isz, "face %llu uses vertex index %lld but the file has %llu vertices",
                      (unsigned long long)i, (long long)(k == 0 ? a : k == 1 ? b : c), (unsigned long long)n_vertices);
    }
    if (tsr_tri_sink_triangle(&r->sink, (uint32_t)a, (uint32_t)b, (uint32_t)c, (uint32_t)i))
      return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  } else {
    if (reserve_corners(r, (uint64_t)count)) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
    for (int64_t k = 0; k < count; ++k) {
      int64_t index = binary_int(d + at + (size_t)k * isz, it, r->swap);
      if ((uint64_t)index >= n_vertices)
        return BIN_FAIL(TSR_ERR_RANGE, at + (size_t)k * isz, "face %llu uses vertex index %lld but the file has %llu vertices",
                        (unsigned long long)i, (long long)index, (unsigned long long)n_vertices);
      r->corners[k] = (uint32_t)index;
    }
    tsr_status st = emit_face(r, (size_t)count, i);
    if (st) return st;
  }
  *at_io = at + (size_t)count * isz;
  return TSR_OK;
}

/* The common face layout (nothing but the corner list): a tight loop. */
static tsr_status read_binary_face_lists(ply_reader *r, const ply_element *e, size_t *pos) {
  const unsigned char *d = (const unsigned char *)r->data;
  size_t size = r->size, at = *pos;
  const ply_property *list = &e->props[r->face_list];
  uint64_t n_vertices = r->out->n_vertices;
  ply_type ct = list->count_type, it = list->type;
  /* uchar counts and 32-bit indices in this machine's byte order (what nearly every writer
   * produces): triangles are copied with one 12-byte load and one range test */
  int direct = ct == PLY_UINT8 && (it == PLY_INT32 || it == PLY_UINT32) && !r->swap;
  uint32_t sign_bits = it == PLY_INT32 ? UINT32_C(0x80000000) : 0;
  if (direct && r->sink.n_triangles == 0 && e->count >= 65536 && e->count <= (size - at) / 13 &&
      e->count <= r->sink.capacity && e->count <= UINT32_MAX && read_triangle_records(r, e, at, sign_bits, pos))
    return TSR_OK;
  for (uint64_t i = 0; i < e->count; ++i) {
    if (direct && at < size && d[at] == 3 && size - at > 12 && r->sink.n_triangles < r->sink.capacity) {
      uint32_t v[3];
      memcpy(v, d + at + 1, 12);
      if (v[0] < n_vertices && v[1] < n_vertices && v[2] < n_vertices && !((v[0] | v[1] | v[2]) & sign_bits)) {
        uint32_t *t = r->sink.triangles + 3 * r->sink.n_triangles;
        t[0] = v[0], t[1] = v[1], t[2] = v[2];
        r->sink.face_index[r->sink.n_triangles++] = (uint32_t)i;
        at += 13;
        continue;
      } /* else: the general code below reports the bad index */
    }
    tsr_status st = read_binary_face(r, e, i, ct, it, &at);
    if (st) return st;
  }
  *pos = at;
  return TSR_OK;
}

/* List property pr of instance i (which starts at `start`) from *at: the corners when it is the
 * face list (into r->corners, *n_corners), else skipped. */
static tsr_status read_binary_list(ply_reader *r, const ply_element *e, size_t ei, const ply_property *pr, uint64_t i,
                                   size_t start, size_t *at_io, size_t *n_corners) {
  const unsigned char *d = (const unsigned char *)r->data;
  size_t size = r->size, at = *at_io;
  const char *label = element_label(r, ei);
  int is_face = (ptrdiff_t)ei == r->face_element;
  uint64_t n_vertices = r->out->n_vertices;
  size_t csz = ply_type_size[pr->count_type], isz = ply_type_size[pr->type];
  if (size - at < csz)
    return BIN_FAIL(TSR_ERR_TRUNCATED, start, "file ends inside %s %llu of %llu (truncated)", label,
                    (unsigned long long)i, (unsigned long long)e->count);
  int64_t count = binary_int(d + at, pr->count_type, r->swap);
  if (count < 0)
    return BIN_FAIL(TSR_ERR_FORMAT, at, "%s %llu has a negative list length (%lld)", label, (unsigned long long)i,
                    (long long)count);
  at += csz;
  if ((uint64_t)count > (size - at) / isz)
    return BIN_FAIL(TSR_ERR_TRUNCATED, start, "file ends inside %s %llu of %llu (list of %lld items; truncated)",
                    label, (unsigned long long)i, (unsigned long long)e->count, (long long)count);
  if (is_face && pr == &e->props[r->face_list]) {
    if (reserve_corners(r, (uint64_t)count)) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
    for (int64_t c = 0; c < count; ++c) {
      int64_t index = binary_int(d + at + (size_t)c * isz, pr->type, r->swap);
      if (index < 0 || (uint64_t)index >= n_vertices)
        return BIN_FAIL(TSR_ERR_RANGE, at + (size_t)c * isz, "face %llu uses vertex index %lld but the file has %llu vertices",
                        (unsigned long long)i, (long long)index, (unsigned long long)n_vertices);
      r->corners[c] = (uint32_t)index;
    }
    *n_corners = (size_t)count;
  }
  *at_io = at + (size_t)count * isz;
  return TSR_OK;
}

/* Any element with lists, one instance at a time, every property in turn. */
static tsr_status read_binary_instances(ply_reader *r, size_t ei, size_t *pos) {
  const ply_element *e = &r->elements[ei];
  const unsigned char *d = (const unsigned char *)r->data;
  size_t size = r->size, at = *pos;
  int is_vertex = (ptrdiff_t)ei == r->vertex_element, is_face = (ptrdiff_t)ei == r->face_element;
  const char *label = element_label(r, ei);
  for (uint64_t i = 0; i < e->count; ++i) {
    size_t start = at;
    size_t n_corners = 0;
    double xyz[3] = {0, 0, 0};
    for (size_t j = 0; j < e->n_props; ++j) {
      const ply_property *pr = &e->props[j];
      if (!pr->is_list) {
        size_t sz = ply_type_size[pr->type];
        if (size - at < sz)
          return BIN_FAIL(TSR_ERR_TRUNCATED, start, "file ends inside %s %llu of %llu (truncated)", label,
                          (unsigned long long)i, (unsigned long long)e->count);
        if (is_vertex)
          for (int k = 0; k < 3; ++k)
            if (r->xyz[k] == j) xyz[k] = binary_double(d + at, pr->type, r->swap);
        at += sz;
        continue;
      }
      tsr_status st = read_binary_list(r, e, ei, pr, i, start, &at, &n_corners);
      if (st) return st;
    }
    if (is_vertex) {
      for (int k = 0; k < 3; ++k)
        if (!isfinite(xyz[k]))
          return BIN_FAIL(TSR_ERR_NONFINITE, start, "vertex %llu has a non-finite coordinate (%g)", (unsigned long long)i,
                          xyz[k]);
      memcpy(r->out->positions + 3 * i, xyz, sizeof xyz);
    }
    if (is_face) {
      tsr_status st = emit_face(r, n_corners, i);
      if (st) return st;
    }
  }
  *pos = at;
  return TSR_OK;
}

/* Any element, one instance at a time: x/y/z of vertices and the corner list of faces are
 * taken, everything else skipped. *pos advances over the element's data. */
static tsr_status read_binary_element(ply_reader *r, size_t ei, size_t *pos) {
  const ply_element *e = &r->elements[ei];
  size_t size = r->size, at = *pos;
  int is_vertex = (ptrdiff_t)ei == r->vertex_element, is_face = (ptrdiff_t)ei == r->face_element;
  const char *label = element_label(r, ei);
  int all_scalar = 1;
  size_t stride = 0;
  for (size_t j = 0; j < e->n_props; ++j) {
    if (e->props[j].is_list) all_scalar = 0;
    else stride += ply_type_size[e->props[j].type];
  }
  if (all_scalar) {
    /* Fixed-size instances: the whole element is checked at once, and skipped in O(1). */
    if (stride && e->count > (size - at) / stride) {
      uint64_t whole = (size - at) / stride;
      return BIN_FAIL(TSR_ERR_TRUNCATED, at + whole * stride, "file ends inside %s %llu of %llu (truncated)", label,
                      (unsigned long long)whole, (unsigned long long)e->count);
    }
    if (is_vertex) {
      tsr_status st = read_binary_vertices(r, e, at, stride);
      if (st) return st;
    }
    *pos = at + (size_t)e->count * stride;
    return TSR_OK;
  }
  if (is_face && e->n_props == 1) return read_binary_face_lists(r, e, pos);
  return read_binary_instances(r, ei, pos);
}

/* ---- ASCII data ------------------------------------------------------------------------- */

typedef struct ascii_cursor {
  const char *p, *end;
} ascii_cursor;

/* Next blank/newline-separated token, or 0 at the end of the data. */
static int next_token(ascii_cursor *c, const char **tok, const char **tok_end) {
  const char *p = tsr_skip_space(c->p, c->end);
  if (p == c->end) {
    c->p = p;
    return 0;
  }
  const char *q = p;
  while (q < c->end && !tsr_is_blank(*q) && *q != '\n') ++q;
  *tok = p, *tok_end = q;
  c->p = q;
  return 1;
}

#define TEXT_FAIL(st, at, ...) tsr_text_error(r->err, (st), r->path, r->data, (size_t)((at) - r->data), __VA_ARGS__)

/* Reads one value of type t; integers must be written as integers. */
static tsr_status ascii_value(ply_reader *r, ascii_cursor *c, ply_type t, const char *label, uint64_t i,
                              uint64_t count, double *as_double, int64_t *as_int) {
  const char *tok, *tok_end;
  char text[64];
  if (!next_token(c, &tok, &tok_end))
    return TEXT_FAIL(TSR_ERR_TRUNCATED, tsr_eof_position(r->data, c->end), "file ends inside %s %llu of %llu (truncated)", label,
                     (unsigned long long)i, (unsigned long long)count);
  const char *stop;
  if (is_integer_type(t)) {
    int64_t v = 0;
    stop = tsr_parse_int64(tok, tok_end, &v);
    if (stop == tok_end) {
      if (as_int) *as_int = v;
      if (as_double) *as_double = (double)v;
      return TSR_OK;
    }
  } else {
    double v = 0;
    stop = tsr_parse_number(tok, tok_end, &v);
    if (stop == tok_end) {
      if (as_double) *as_double = v;
      return TSR_OK;
    }
  }
  tsr_describe_token(text, sizeof text, tok, tok_end, 32);
  return TEXT_FAIL(TSR_ERR_FORMAT, tok, "malformed %s value '%s' in %s %llu", is_integer_type(t) ? "integer" : "number",
                   text, label, (unsigned long long)i);
}

static tsr_status read_ascii_element(ply_reader *r, size_t ei, ascii_cursor *c) {
  const ply_element *e = &r->elements[ei];
  int is_vertex = (ptrdiff_t)ei == r->vertex_element, is_face = (ptrdiff_t)ei == r->face_element;
  const char *label = element_label(r, ei);
  if (e->n_props == 0) return TSR_OK;
  uint64_t n_vertices = r->out->n_vertices;
  tsr_status st;
  for (uint64_t i = 0; i < e->count; ++i) {
    const char *start = tsr_skip_space(c->p, c->end);
    double xyz[3] = {0, 0, 0};
    size_t n_corners = 0;
    for (size_t j = 0; j < e->n_props; ++j) {
      const ply_property *pr = &e->props[j];
      if (!pr->is_list) {
        double v;
        if ((st = ascii_value(r, c, pr->type, label, i, e->count, &v, NULL))) return st;
        if (is_vertex)
          for (int k = 0; k < 3; ++k)
            if (r->xyz[k] == j) xyz[k] = v;
        continue;
      }
      int64_t count;
      const char *count_at = tsr_skip_space(c->p, c->end);
      if ((st = ascii_value(r, c, pr->count_type, label, i, e->count, NULL, &count))) return st;
      if (count < 0)
        return TEXT_FAIL(TSR_ERR_FORMAT, count_at, "%s %llu has a negative list length (%lld)", label,
                         (unsigned long long)i, (long long)count);
      /* every item needs at least a separator and a digit */
      if ((uint64_t)count > (uint64_t)(c->end - c->p) / 2)
        return TEXT_FAIL(TSR_ERR_TRUNCATED, count_at, "file ends inside %s %llu of %llu (list of %lld items; truncated)",
                         label, (unsigned long long)i, (unsigned long long)e->count, (long long)count);
      int is_corners = is_face && j == r->face_list;
      if (is_corners && reserve_corners(r, (uint64_t)count))
        return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
      for (int64_t k = 0; k < count; ++k) {
        int64_t index;
        const char *item_at = tsr_skip_space(c->p, c->end);
        if ((st = ascii_value(r, c, pr->type, label, i, e->count, NULL, &index))) return st;
        if (!is_corners) continue;
        if (index < 0 || (uint64_t)index >= n_vertices)
          return TEXT_FAIL(TSR_ERR_RANGE, item_at, "face %llu uses vertex index %lld but the file has %llu vertices",
                           (unsigned long long)i, (long long)index, (unsigned long long)n_vertices);
        r->corners[k] = (uint32_t)index;
      }
      if (is_corners) n_corners = (size_t)count;
    }
    if (is_vertex) {
      for (int k = 0; k < 3; ++k)
        if (!isfinite(xyz[k]))
          return TEXT_FAIL(TSR_ERR_NONFINITE, start, "vertex %llu has a non-finite coordinate (%g)",
                           (unsigned long long)i, xyz[k]);
      memcpy(r->out->positions + 3 * i, xyz, sizeof xyz);
    }
    if (is_face && (st = emit_face(r, n_corners, i))) return st;
  }
  return TSR_OK;
}

/* ---- driver ----------------------------------------------------------------------------- */

static tsr_status read_ply(ply_reader *r) {
  tsr_status st = parse_header(r);
  if (st) return st;
  if ((st = check_counts_fit(r))) return st;
  const ply_element *ve = &r->elements[r->vertex_element];
  r->out->positions = tsr_alloc_array((size_t)ve->count, 3 * sizeof(double));
  if (!r->out->positions) return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  r->out->n_vertices = (size_t)ve->count;
  if (r->face_element >= 0) {
    /* At least one triangle slot per face; the counts were checked against the file size. */
    if (tsr_tri_sink_reserve(&r->sink, (size_t)r->elements[r->face_element].count))
      return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  }
  size_t pos = r->data_offset;
  ascii_cursor cursor = {r->data + r->data_offset, r->data + r->size};
  for (size_t i = 0; i < r->n_elements; ++i) {
    st = r->format == PLY_ASCII ? read_ascii_element(r, i, &cursor) : read_binary_element(r, i, &pos);
    if (st) return st;
    if ((ptrdiff_t)i == r->vertex_element) r->vertices_read = 1;
    if (name_is(r->elements[i].name, r->elements[i].name_len, "edge"))
      r->sink.n_skipped_primitives += (size_t)r->elements[i].count;
  }
  if (tsr_tri_sink_resolve(&r->sink, r->out->positions))
    return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  size_t mesh_capacity = 0;
  if (tsr_soup_push_mesh(r->out, &mesh_capacity, "", 0, 0))
    return tsr_error_set(r->err, TSR_ERR_MEMORY, "%s: out of memory", r->path);
  tsr_tri_sink_move_to_soup(&r->sink, r->out);
  tsr_soup_close_meshes(r->out);
  return TSR_OK;
}

tsr_status tsr_load_ply(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err) {
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  ply_reader r;
  memset(&r, 0, sizeof r);
  r.path = path, r.data = data, r.size = size, r.err = err, r.out = out;
  r.threads = threads > 0 ? threads : 1;
  st = read_ply(&r);
  for (size_t i = 0; i < r.n_elements; ++i) free(r.elements[i].props);
  free(r.elements);
  free(r.corners);
  tsr_tri_sink_free(&r.sink);
  if (st) tsr_soup_free(out);
  return st;
}
