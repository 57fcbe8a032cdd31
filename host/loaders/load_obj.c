/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Wavefront OBJ reader.
 *
 * Follows "Object Files (.obj)", Appendix B1 of the Wavefront Advanced Visualizer manual
 * (polygonal subset):
 * - `v x y z [w]` — a vertex; only x y z are used. Further numbers on the line (w, or the
 *   widespread `r g b` colour extension) are accepted and ignored; anything else is an error.
 * - `f` (and the old `fo`) with corners `v`, `v/vt`, `v//vn` or `v/vt/vn`; indices are 1-based,
 *   negative ones are relative to the vertices defined so far (-1 = the last one). vt and vn
 *   are checked for syntax only. A positive index may name a vertex defined later in the
 *   file (it must be below the file's vertex count).
 * - `o name` and `g name...` start a new mesh named by the rest of the line; faces are
 *   numbered from 0 within each mesh.
 * - `l` (a polyline) and `p` (points, one per index) are counted as skipped primitives, as
 *   are the free-form statements `curv curv2 surf`; `vt vn vp s usemtl mtllib usemap maplib
 *   lod bevel c_interp d_interp shadow_obj trace_obj ctech stech cstype deg bmat step parm trim
 *   hole scrv sp end con mg call csh res` are accepted and ignored.
 * - A statement of any other keyword (exporters' extensions: `vc`, `Kd` lines from a material
 *   pasted in, ...) is skipped, as Assimp and Blender skip it, with one warning for the file
 *   that names the first such line and counts the others.
 * - `#` starts a comment that runs to the end of the physical line; outside comments a
 *   backslash at the end of a line continues the statement on the next line (as the
 *   appendix specifies).
 * Rejected, with "PATH:LINE: what": malformed numbers or corners, NUL and
 * other control bytes (a binary file), index 0 or out of range (TSR_ERR_RANGE), NaN/Inf
 * coordinates (TSR_ERR_NONFINITE).
 *
 * Speed: the mapped file is cut at line boundaries into chunks that worker threads parse
 * independently. A first, cheap parallel pass counts the vertex lines and the triangles of
 * each chunk (corners per face statement), so every chunk knows how many vertices and
 * triangles precede it: it writes both straight into the final arrays (no concatenation, no
 * second copy of the output) and resolves relative indices and range checks while parsing.
 * Polygons are triangulated once all positions are known (a polygon may use vertices of
 * another chunk). Then the face numbering and the meshes are stitched across chunk
 * boundaries. Line numbers are computed only when an error is reported. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "load_common.h"
#include "numparse.h"
#include "util.h"

/* ---- lexical helpers ------------------------------------------------------------------ */

/* The newline at nl ends a line whose physical part starts at seg: is it a continuation
 * (backslash, optional CR, newline) outside a comment? */
static int ends_with_continuation(const char *seg, const char *nl) {
  const char *b = nl;
  if (b > seg && b[-1] == '\r') --b;
  if (!(b > seg && b[-1] == '\\')) return 0;
  return memchr(seg, '#', (size_t)(b - 1 - seg)) == NULL;
}

/* If p starts a continuation ("\\\n" or "\\\r\n"), the position after it, else NULL. */
static inline const char *continuation_end(const char *p, const char *end) {
  if (p + 1 < end && p[1] == '\n') return p + 2;
  if (p + 2 < end && p[1] == '\r' && p[2] == '\n') return p + 3;
  return NULL;
}

/* Skips blanks and line continuations (never a real newline). */
static inline const char *skip_blanks_cont(const char *p, const char *end) {
  for (;;) {
    while (p < end && tsr_is_blank(*p)) ++p;
    if (p < end && *p == '\\') {
      const char *q = continuation_end(p, end);
      if (q) {
        p = q;
        continue;
      }
    }
    return p;
  }
}

/* The newline (or end) that ends the statement starting at p. */
static const char *logical_line_end(const char *p, const char *end) {
  const char *seg = p;
  for (;;) {
    const char *nl = memchr(seg, '\n', (size_t)(end - seg));
    if (!nl) return end;
    if (!ends_with_continuation(seg, nl)) return nl;
    seg = nl + 1;
  }
}

/* As logical_line_end, but stops at the first binary byte, stored in *bad. */
static const char *statement_end_checked(const char *p, const char *end, const char **bad) {
  const char *seg = p;
  for (const char *q = p; q < end; ++q) {
    if (*q == '\n') {
      if (!ends_with_continuation(seg, q)) return q;
      seg = q + 1;
    } else if (tsr_is_binary_byte(*q)) {
      *bad = q;
      return q;
    }
  }
  return end;
}

/* End of the physical line (a comment), stopping at the first binary byte. */
static const char *comment_end_checked(const char *p, const char *end, const char **bad) {
  for (const char *q = p; q < end; ++q) {
    if (*q == '\n') return q;
    if (tsr_is_binary_byte(*q)) {
      *bad = q;
      return q;
    }
  }
  return end;
}

/* Can a number or corner end at q? */
static inline int at_token_end(const char *q, const char *end) {
  if (q == end) return 1;
  char c = *q;
  return tsr_is_blank(c) || c == '\n' || c == '#' || (c == '\\' && continuation_end(q, end));
}

/* A decimal integer with optional sign (faces). NULL when none or when it exceeds 2^62. */
static inline const char *parse_index(const char *p, const char *end, int64_t *out) {
  int neg = 0;
  if (p < end && (*p == '-' || *p == '+')) {
    neg = *p == '-';
    ++p;
  }
  if (p >= end || (unsigned)(*p - '0') > 9) return NULL;
  uint64_t v = 0;
  while (p < end && (unsigned)(*p - '0') <= 9) {
    if (v > (UINT64_C(1) << 58)) return NULL;
    v = v * 10 + (uint64_t)(*p - '0');
    ++p;
  }
  *out = neg ? -(int64_t)v : (int64_t)v;
  return p;
}

static int keyword_is(const char *kw, size_t len, const char *word) {
  size_t n = strlen(word);
  return len == n && memcmp(kw, word, n) == 0;
}

/* Statements that carry no triangle and are ignored. */
static int ignored_keyword(const char *kw, size_t len) {
  static const char *const words[] = {"vt", "vn", "vp", "s", "usemtl", "mtllib", "usemap", "maplib", "lod",
                                      "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj", "ctech",
                                      "stech", "cstype", "deg", "bmat", "step", "parm", "trim", "hole", "scrv",
                                      "sp", "end", "con", "mg", "call", "csh", "res"};
  for (size_t i = 0; i < sizeof words / sizeof *words; ++i)
    if (keyword_is(kw, len, words[i])) return 1;
  return 0;
}

/* Free-form curves and surfaces: not triangles, counted like lines. */
static int curve_keyword(const char *kw, size_t len) {
  return keyword_is(kw, len, "curv") || keyword_is(kw, len, "curv2") || keyword_is(kw, len, "surf");
}

/* ---- one chunk ------------------------------------------------------------------------- */

typedef struct obj_mark {
  size_t first_triangle; /* in the chunk's sink */
  size_t name_begin, name_end;
} obj_mark;

typedef struct obj_chunk {
  size_t begin, end;      /* byte range; begin is a line start */
  size_t n_vertex_lines;  /* counted by the first pass */
  size_t n_face_triangles; /* counted by the first pass: sum of max(corners - 2, 0) */
  size_t vertex_base;     /* vertices in earlier chunks */
  size_t triangle_base;   /* triangles in earlier chunks */
  size_t n_vertices;      /* parsed by the second pass (must equal n_vertex_lines) */
  tsr_tri_sink sink;      /* borrows its slice of the file's triangle arrays */
  uint32_t *corners;
  size_t corners_capacity;
  obj_mark *marks;
  size_t n_marks, marks_capacity;
  uint64_t faces_before_first_mark; /* faces that continue the previous chunk's mesh */
  uint64_t faces_in_mesh;           /* faces since the last mark (or the chunk start) */
  tsr_status status;
  size_t error_offset;
  char error[512];
  size_t n_unknown;             /* statements of unknown keywords, skipped */
  size_t first_unknown_offset;  /* the first one's keyword */
  char first_unknown[40];
} obj_chunk;

typedef struct obj_file {
  const char *data;
  size_t size;
  size_t n_vertices; /* whole file */
  double *positions;
} obj_file;

/* Byte classes for counting corners: 0 part of a token, 1 blank, 2 end of the statement's
 * text (newline, comment), 3 backslash (maybe a continuation). */
static const unsigned char corner_class[256] = {[' '] = 1, ['\t'] = 1, ['\r'] = 1, ['\f'] = 1, ['\v'] = 1,
                                                ['\n'] = 2, ['#'] = 2,  ['\\'] = 3};

/* Counts the corners of the face statement whose corners start at p, with the parser's
 * tokenization (tokens separated by blanks and continuations, ended by the newline or a
 * comment), and returns where the statement's text stops: its newline, a '#', or the end. */
static const char *count_corners(const char *p, const char *end, size_t *n_corners) {
  size_t n = 0;
  unsigned after_blank = 1; /* a token starts where a non-blank follows a blank */
  for (; p < end; ++p) {
    unsigned k = corner_class[(unsigned char)*p];
    if (k >= 2) {
      if (k == 2) break;
      const char *q = continuation_end(p, end);
      if (q) { /* a continuation separates tokens like a blank */
        p = q - 1;
        after_blank = 1;
        continue;
      }
      k = 0; /* a lone backslash is part of a token */
    }
    n += (k == 0) & after_blank;
    after_blank = k;
  }
  *n_corners = n;
  return p;
}

/* Pass 1: the vertex lines of a chunk and the triangles its faces will give, so that every
 * chunk can write its vertices and triangles straight to their final place. */
static void count_chunk(const char *p, const char *end, size_t *n_vertices, size_t *n_triangles) {
  size_t nv = 0, nt = 0;
  while (p < end) {
    p = skip_blanks_cont(p, end);
    if (p == end) break;
    /* the keyword ends as parse_chunk's does: at a blank, the newline, a comment or a continuation */
    if (p[0] == 'v' && at_token_end(p + 1, end)) {
      ++nv;
    } else if (p[0] == 'f' && (at_token_end(p + 1, end) || (p[1] == 'o' && at_token_end(p + 2, end)))) {
      size_t n;
      p = count_corners(p + (p + 1 < end && p[1] == 'o' ? 2 : 1), end, &n);
      if (n >= 3) nt += n - 2;
      if (p < end && *p == '\n') { /* the statement's end, continuations included */
        ++p;
        continue;
      }
    }
    p = logical_line_end(p, end);
    if (p < end) ++p;
  }
  *n_vertices = nv, *n_triangles = nt;
}

#define CHUNK_FAIL(st, at, ...)                                            \
  do {                                                                     \
    ch->status = (st);                                                     \
    ch->error_offset = (size_t)((at) - data);                              \
    snprintf(ch->error, sizeof ch->error, __VA_ARGS__);                    \
    return;                                                                \
  } while (0)

/* The first binary byte of the token at p, or NULL: a malformed token in a binary file is
 * reported as binary data, which says more. */
static const char *binary_in_token(const char *p, const char *end) {
  for (; p < end && !tsr_is_blank(*p) && *p != '\n'; ++p)
    if (tsr_is_binary_byte(*p)) return p;
  return NULL;
}

/* Fails on a malformed token: "binary data" when it holds a control byte, else the message. */
#define TOKEN_FAIL(at, ...)                                                                          \
  do {                                                                                               \
    const char *bin_ = binary_in_token((at), end);                                                   \
    if (bin_) CHUNK_FAIL(TSR_ERR_FORMAT, bin_, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bin_); \
    tsr_describe_token(tok, sizeof tok, (at), end, 32);                                              \
    CHUNK_FAIL(TSR_ERR_FORMAT, (at), __VA_ARGS__);                                                   \
  } while (0)

static void parse_chunk(const obj_file *f, obj_chunk *ch) {
  const char *data = f->data, *p = data + ch->begin, *end = data + ch->end;
  double *positions = f->positions + 3 * ch->vertex_base;
  char tok[64];
  while (p < end) {
    p = skip_blanks_cont(p, end);
    if (p == end) break;
    if (*p == '\n') {
      ++p;
      continue;
    }
    const char *bad = NULL;
    if (*p == '#') {
      p = comment_end_checked(p, end, &bad);
      if (bad) CHUNK_FAIL(TSR_ERR_FORMAT, bad, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bad);
      continue;
    }
    /* the keyword, up to a blank, the newline, a comment or a continuation (count_chunk reads the
     * same): a keyword that ran into a '#' or a continuation saw the statement end elsewhere than
     * count_chunk, "internal error: face corners miscounted" or "chunk miscounted" (fuzz_load_obj) */
    const char *kw = p;
    while (!at_token_end(p, end)) ++p;
    size_t kwlen = (size_t)(p - kw);

    if (kwlen == 1 && kw[0] == 'v') {
      double xyz[3];
      for (int k = 0; k < 3; ++k) {
        p = skip_blanks_cont(p, end);
        const char *q = tsr_parse_number(p, end, &xyz[k]);
        if (!q || !at_token_end(q, end)) {
          if (p == end || *p == '\n' || *p == '#')
            CHUNK_FAIL(TSR_ERR_FORMAT, kw, "vertex has %d coordinate%s, needs 3", k, k == 1 ? "" : "s");
          TOKEN_FAIL(p, "malformed vertex coordinate '%s'", tok);
        }
        if (!isfinite(xyz[k])) {
          tsr_describe_token(tok, sizeof tok, p, end, 32);
          CHUNK_FAIL(TSR_ERR_NONFINITE, p, "vertex %zu has a non-finite coordinate '%s'",
                     ch->vertex_base + ch->n_vertices + 1, tok);
        }
        p = q;
      }
      for (;;) { /* w, or r g b: numbers, ignored */
        p = skip_blanks_cont(p, end);
        if (p == end || *p == '\n' || *p == '#') break;
        double ignored;
        const char *q = tsr_parse_number(p, end, &ignored);
        if (!q || !at_token_end(q, end)) {
          TOKEN_FAIL(p, "unexpected '%s' after the vertex coordinates", tok);
        }
        p = q;
      }
      if (ch->n_vertices >= ch->n_vertex_lines)
        CHUNK_FAIL(TSR_ERR_FORMAT, kw, "internal error: vertex lines miscounted");
      double *dst = positions + 3 * ch->n_vertices++;
      dst[0] = xyz[0], dst[1] = xyz[1], dst[2] = xyz[2];
    } else if ((kwlen == 1 && kw[0] == 'f') || keyword_is(kw, kwlen, "fo")) {
      size_t n = 0;
      uint64_t defined = ch->vertex_base + ch->n_vertices; /* vertices before this line */
      for (;;) {
        p = skip_blanks_cont(p, end);
        if (p == end || *p == '\n' || *p == '#') break;
        int64_t v, ignored;
        const char *q = parse_index(p, end, &v);
        if (q && q < end && *q == '/') {
          ++q;
          if (q < end && *q == '/') { /* v//vn */
            q = parse_index(q + 1, end, &ignored);
          } else { /* v/vt or v/vt/vn */
            q = parse_index(q, end, &ignored);
            if (q && q < end && *q == '/') q = parse_index(q + 1, end, &ignored);
          }
        }
        if (!q || !at_token_end(q, end)) {
          TOKEN_FAIL(p, "malformed face corner '%s'", tok);
        }
        uint64_t index;
        if (v > 0) {
          if ((uint64_t)v > f->n_vertices)
            CHUNK_FAIL(TSR_ERR_RANGE, p, "face index %lld out of range (file has %zu vertices)", (long long)v,
                       f->n_vertices);
          index = (uint64_t)v - 1;
        } else if (v < 0) {
          if ((uint64_t)(-v) > defined)
            CHUNK_FAIL(TSR_ERR_RANGE, p, "relative face index %lld reaches before the first vertex (%llu defined so far)",
                       (long long)v, (unsigned long long)defined);
          index = defined - (uint64_t)(-v);
        } else {
          CHUNK_FAIL(TSR_ERR_RANGE, p, "face index 0 out of range (OBJ indices start at 1)");
        }
        if (n == ch->corners_capacity && tsr_grow((void **)&ch->corners, &ch->corners_capacity, n + 1, sizeof *ch->corners))
          CHUNK_FAIL(TSR_ERR_MEMORY, kw, "out of memory");
        ch->corners[n++] = (uint32_t)index;
        p = q;
      }
      if (ch->faces_in_mesh >= UINT32_MAX)
        CHUNK_FAIL(TSR_ERR_RANGE, kw, "more than 2^32-1 faces in one mesh");
      uint32_t face = (uint32_t)ch->faces_in_mesh++;
      if (n >= 3 && ch->sink.n_triangles + (n - 2) > ch->sink.capacity)
        CHUNK_FAIL(TSR_ERR_FORMAT, kw, "internal error: face corners miscounted");
      int rc = n == 3 ? tsr_tri_sink_triangle(&ch->sink, ch->corners[0], ch->corners[1], ch->corners[2], face)
                      : tsr_tri_sink_face(&ch->sink, ch->corners, n, face, NULL);
      if (rc) CHUNK_FAIL(TSR_ERR_MEMORY, kw, "out of memory");
    } else if ((kwlen == 1 && (kw[0] == 'o' || kw[0] == 'g'))) {
      const char *name = skip_blanks_cont(p, end);
      p = statement_end_checked(name, end, &bad);
      if (bad) CHUNK_FAIL(TSR_ERR_FORMAT, bad, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bad);
      const char *name_end = p;
      while (name_end > name && tsr_is_blank(name_end[-1])) --name_end;
      if (tsr_grow((void **)&ch->marks, &ch->marks_capacity, ch->n_marks + 1, sizeof *ch->marks))
        CHUNK_FAIL(TSR_ERR_MEMORY, kw, "out of memory");
      if (ch->n_marks == 0) ch->faces_before_first_mark = ch->faces_in_mesh;
      ch->marks[ch->n_marks++] = (obj_mark){ch->sink.n_triangles, (size_t)(name - data), (size_t)(name_end - data)};
      ch->faces_in_mesh = 0;
    } else if (kwlen == 1 && kw[0] == 'p') {
      for (;;) { /* every index is one point */
        p = skip_blanks_cont(p, end);
        if (p == end || *p == '\n' || *p == '#') break;
        int64_t ignored;
        const char *q = parse_index(p, end, &ignored);
        if (!q || !at_token_end(q, end)) {
          TOKEN_FAIL(p, "malformed point index '%s'", tok);
        }
        ch->sink.n_skipped_primitives++;
        p = q;
      }
    } else if ((kwlen == 1 && kw[0] == 'l') || curve_keyword(kw, kwlen) || ignored_keyword(kw, kwlen)) {
      if ((kwlen == 1 && kw[0] == 'l') || curve_keyword(kw, kwlen)) ch->sink.n_skipped_primitives++;
      p = statement_end_checked(p, end, &bad);
      if (bad) CHUNK_FAIL(TSR_ERR_FORMAT, bad, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bad);
    } else {
      for (const char *q = kw; q < kw + kwlen; ++q)
        if (tsr_is_binary_byte(*q))
          CHUNK_FAIL(TSR_ERR_FORMAT, q, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*q);
      if (!ch->n_unknown++) {
        tsr_describe_token(ch->first_unknown, sizeof ch->first_unknown, kw, end, 32);
        ch->first_unknown_offset = (size_t)(kw - data);
      }
      p = statement_end_checked(p, end, &bad);
      if (bad) CHUNK_FAIL(TSR_ERR_FORMAT, bad, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bad);
    }
    /* p is at the statement's newline, inside a trailing comment, or at the end */
    if (p < end && *p == '#') {
      p = comment_end_checked(p, end, &bad);
      if (bad) CHUNK_FAIL(TSR_ERR_FORMAT, bad, "binary data (byte 0x%02x); not an OBJ text file", (unsigned char)*bad);
    }
    if (p < end) ++p; /* the newline */
  }
}

/* ---- the whole file -------------------------------------------------------------------- */

/* Is the newline at nl a continuation? (Finds its physical line's start.) */
static int newline_continues(const char *data, const char *nl) {
  const char *b = nl;
  if (b > data && b[-1] == '\r') --b;
  if (!(b > data && b[-1] == '\\')) return 0; /* the common case: no walk back */
  const char *seg = nl;
  while (seg > data && seg[-1] != '\n') --seg;
  return ends_with_continuation(seg, nl);
}

/* Byte offset of the first line start at or after `at`. */
static size_t next_line_start(const char *data, size_t size, size_t at) {
  const char *end = data + size;
  const char *p = data + at;
  for (;;) {
    const char *nl = memchr(p, '\n', (size_t)(end - p));
    if (!nl) return size;
    if (!newline_continues(data, nl)) return (size_t)(nl + 1 - data);
    p = nl + 1;
  }
}

/* Copies a mesh name, joining continued lines with a space. Returns NULL on OOM. */
static char *clean_name(const char *p, const char *end, size_t *len) {
  char *s = malloc((size_t)(end - p) + 1);
  if (!s) return NULL;
  size_t w = 0;
  while (p < end) {
    const char *q = *p == '\\' ? continuation_end(p, end) : NULL;
    if (q) {
      s[w++] = ' ';
      p = q;
    } else {
      s[w++] = *p++;
    }
  }
  while (w && tsr_is_blank(s[w - 1])) --w;
  s[w] = '\0';
  *len = w;
  return s;
}

static void free_chunks(obj_chunk *chunks, size_t n) {
  if (!chunks) return;
  for (size_t c = 0; c < n; ++c) {
    tsr_tri_sink_free(&chunks[c].sink);
    free(chunks[c].corners);
    free(chunks[c].marks);
  }
  free(chunks);
}

enum { OBJ_MIN_PARALLEL_CHUNK = 1 << 20, OBJ_CHUNKS_PER_THREAD = 8 };

/* How many chunks a file of `size` bytes is read in: chunk_bytes each when given, else one, or
 * OBJ_CHUNKS_PER_THREAD a thread of at least OBJ_MIN_PARALLEL_CHUNK bytes. */
static size_t chunk_count(size_t size, int threads, size_t chunk_bytes) {
  size_t n_chunks;
  if (chunk_bytes) {
    n_chunks = size / chunk_bytes + 1;
  } else if (threads == 1 || size < 2 * (size_t)OBJ_MIN_PARALLEL_CHUNK) {
    n_chunks = 1;
  } else {
    n_chunks = (size_t)threads * OBJ_CHUNKS_PER_THREAD;
    if (n_chunks > size / OBJ_MIN_PARALLEL_CHUNK) n_chunks = size / OBJ_MIN_PARALLEL_CHUNK;
  }
  if (n_chunks < 1) n_chunks = 1;
  if (n_chunks > size) n_chunks = size ? size : 1;
  return n_chunks;
}

/* The chunks' byte ranges, each ending at a line start; the number used (boundaries can
 * coincide; one empty chunk for an empty file). */
static size_t chunk_boundaries(const char *data, size_t size, obj_chunk *chunks, size_t n_chunks) {
  size_t used = 0; /* chunks actually used: boundaries can coincide */
  for (size_t c = 0, begin = 0; c < n_chunks && begin < size; ++c) {
    size_t end = c + 1 == n_chunks ? size : next_line_start(data, size, (size_t)((double)size * (double)(c + 1) / (double)n_chunks));
    if (end <= begin) continue;
    chunks[used].begin = begin;
    chunks[used].end = end;
    ++used;
    begin = end;
  }
  if (used == 0) used = 1; /* size 0: one empty chunk */
  return used;
}

/* Pass 1: vertex lines and triangles per chunk; the soup's arrays allocated, each chunk's sink
 * a slice of them. */
static tsr_status count_and_allocate(obj_file *file, obj_chunk *chunks, size_t used, int threads, const char *path,
                                     tsr_soup *out, tsr_error *err) {
  const char *data = file->data;
  #pragma omp parallel for num_threads(threads) schedule(dynamic, 1) if (used > 1)
  for (size_t c = 0; c < used; ++c)
    count_chunk(data + chunks[c].begin, data + chunks[c].end, &chunks[c].n_vertex_lines, &chunks[c].n_face_triangles);
  size_t n_vertices = 0, n_triangles = 0;
  for (size_t c = 0; c < used; ++c) {
    chunks[c].vertex_base = n_vertices;
    chunks[c].triangle_base = n_triangles;
    n_vertices += chunks[c].n_vertex_lines;
    n_triangles += chunks[c].n_face_triangles;
  }
  file->n_vertices = n_vertices;
  if (n_vertices > UINT32_MAX)
    return tsr_error_set(err, TSR_ERR_RANGE, "%s: %zu vertices; at most 2^32-1 are supported", path, n_vertices);
  file->positions = tsr_alloc_array(n_vertices, 3 * sizeof(double));
  out->positions = file->positions;
  if (!file->positions) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  out->n_vertices = n_vertices;
  out->triangles = tsr_alloc_array(n_triangles, 3 * sizeof(uint32_t));
  out->face_index = tsr_alloc_array(n_triangles, sizeof(uint32_t));
  if (!out->triangles || !out->face_index) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  out->n_triangles = n_triangles;
  for (size_t c = 0; c < used; ++c) {
    tsr_tri_sink *sink = &chunks[c].sink;
    sink->borrowed = 1;
    sink->triangles = out->triangles + 3 * chunks[c].triangle_base;
    sink->face_index = out->face_index + chunks[c].triangle_base;
    sink->capacity = chunks[c].n_face_triangles;
  }
  return TSR_OK;
}

/* One warning for the statements of unknown keywords: the first one's line, the count; -1 when
 * out of memory. */
static int warn_unknown_keywords(const obj_chunk *chunks, size_t used, const char *path, const char *data, tsr_soup *out) {
  size_t n_unknown = 0, first_chunk = used;
  for (size_t c = 0; c < used; ++c)
    if (chunks[c].n_unknown) {
      if (first_chunk == used) first_chunk = c;
      n_unknown += chunks[c].n_unknown;
    }
  if (!n_unknown) return 0;
  tsr_error w;
  char more[80] = "";
  if (n_unknown > 1) snprintf(more, sizeof more, " (%zu statements of unknown keywords in all)", n_unknown);
  tsr_text_error(&w, TSR_ERR_FORMAT, path, data, chunks[first_chunk].first_unknown_offset,
                 "unknown keyword '%s': the statement is skipped%s", chunks[first_chunk].first_unknown, more);
  return tsr_soup_warn(out, w.message) ? -1 : 0;
}

/* Stitch: face numbers of meshes that span chunks (face_carry[c]: what chunk c's first mesh
 * continues from), mesh records. */
static tsr_status stitch_meshes(const obj_chunk *chunks, size_t used, const char *path, const char *data,
                                uint64_t *face_carry, tsr_soup *out, tsr_error *err) {
  uint64_t carry = 0;
  size_t mesh_capacity = 0;
  int stitch_failed = tsr_soup_push_mesh(out, &mesh_capacity, "", 0, 0);
  for (size_t c = 0; c < used && !stitch_failed; ++c) {
    const obj_chunk *ch = &chunks[c];
    face_carry[c] = carry;
    uint64_t continuing = ch->n_marks ? ch->faces_before_first_mark : ch->faces_in_mesh;
    if (carry + continuing > (uint64_t)UINT32_MAX + 1)
      return tsr_text_error(err, TSR_ERR_RANGE, path, data, ch->begin, "more than 2^32-1 faces in one mesh");
    carry = ch->n_marks ? ch->faces_in_mesh : carry + ch->faces_in_mesh;
    for (size_t m = 0; m < ch->n_marks && !stitch_failed; ++m) {
      size_t len;
      char *name = clean_name(data + ch->marks[m].name_begin, data + ch->marks[m].name_end, &len);
      stitch_failed = !name || tsr_soup_push_mesh(out, &mesh_capacity, name, len,
                                                 ch->triangle_base + ch->marks[m].first_triangle);
      free(name);
    }
    out->n_polygons += ch->sink.n_polygons;
    out->n_skipped_primitives += ch->sink.n_skipped_primitives;
  }
  if (stitch_failed) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  return TSR_OK;
}

/* Triangulate polygons (all positions are known now) and renumber the faces that continue
 * the previous chunk's mesh, in place; 1 when out of memory. */
static int resolve_chunks(obj_chunk *chunks, size_t used, const double *positions, const uint64_t *face_carry,
                          int threads) {
  int resolve_failed = 0;
  #pragma omp parallel for num_threads(threads) schedule(dynamic, 1) if (used > 1) reduction(| : resolve_failed)
  for (size_t c = 0; c < used; ++c) {
    obj_chunk *ch = &chunks[c];
    if (tsr_tri_sink_resolve(&ch->sink, positions)) resolve_failed = 1;
    size_t first_mark = ch->n_marks ? ch->marks[0].first_triangle : ch->sink.n_triangles;
    uint32_t add = (uint32_t)face_carry[c];
    if (add)
      for (size_t t = 0; t < first_mark; ++t) ch->sink.face_index[t] += add;
  }
  return resolve_failed;
}

tsr_status tsr_load_obj_chunked(const char *path, const char *data, size_t size, int threads, size_t chunk_bytes,
                                tsr_soup *out, tsr_error *err) {
  if (threads < 1) threads = 1;
  size_t n_chunks = chunk_count(size, threads, chunk_bytes);
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  obj_chunk *chunks = tsr_calloc_array(n_chunks, sizeof *chunks);
  if (!chunks) {
    tsr_soup_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  size_t used = chunk_boundaries(data, size, chunks, n_chunks);

  /* Pass 1: vertex lines and triangles per chunk. */
  obj_file file = {data, size, 0, NULL};
  st = count_and_allocate(&file, chunks, used, threads, path, out, err);
  if (st) goto fail;

  /* Pass 2: parse, each chunk into its own slice. */
  #pragma omp parallel for num_threads(threads) schedule(dynamic, 1) if (used > 1)
  for (size_t c = 0; c < used; ++c) parse_chunk(&file, &chunks[c]);
  for (size_t c = 0; c < used; ++c) { /* the first failing chunk holds the file's first error */
    if (chunks[c].status) {
      st = tsr_text_error(err, chunks[c].status, path, data, chunks[c].error_offset, "%s", chunks[c].error);
      goto fail;
    }
    if (chunks[c].n_vertices != chunks[c].n_vertex_lines || chunks[c].sink.n_triangles != chunks[c].n_face_triangles) {
      st = tsr_text_error(err, TSR_ERR_FORMAT, path, data, chunks[c].begin, "internal error: chunk miscounted");
      goto fail;
    }
  }

  if (warn_unknown_keywords(chunks, used, path, data, out)) goto oom;

  /* Stitch: face numbers of meshes that span chunks, mesh records. */
  uint64_t *face_carry = tsr_alloc_array(used, sizeof *face_carry);
  if (!face_carry) goto oom;
  st = stitch_meshes(chunks, used, path, data, face_carry, out, err);
  if (st) {
    free(face_carry);
    goto fail;
  }

  /* Triangulate polygons and renumber the faces that continue the previous chunk's mesh. */
  int resolve_failed = resolve_chunks(chunks, used, file.positions, face_carry, threads);
  free(face_carry);
  if (resolve_failed) goto oom;
  tsr_soup_close_meshes(out);
  free_chunks(chunks, n_chunks);
  return TSR_OK;

oom:
  st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
fail:
  free_chunks(chunks, n_chunks);
  tsr_soup_free(out);
  return st;
}

tsr_status tsr_load_obj(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err) {
  return tsr_load_obj_chunked(path, data, size, threads, 0, out, err);
}
