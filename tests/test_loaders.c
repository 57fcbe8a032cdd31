/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Scene-file parsers: round trips through every native format, native vs Assimp, glTF node
 * transforms and instancing, the parallel OBJ path, and the triangulator.
 *
 * Every input is written at run time into tsr_test_tmpdir() from a random mesh (seeded by
 * tsr_test_seed(), printed on failure). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "load_common.h"
#include "tessera/soup.h"
#include "triangulate.h"

/* ---- small utilities --------------------------------------------------------------------- */

typedef struct buf {
  char *data;
  size_t len, cap;
} buf;

static void buf_need(buf *b, size_t more) {
  if (b->len + more + 1 <= b->cap) return;
  size_t cap = b->cap ? b->cap : 4096;
  while (cap < b->len + more + 1) cap *= 2;
  b->data = realloc(b->data, cap);
  if (!b->data) abort();
  b->cap = cap;
}
static void buf_add(buf *b, const void *p, size_t n) {
  buf_need(b, n);
  memcpy(b->data + b->len, p, n);
  b->len += n;
  b->data[b->len] = '\0';
}
static void buf_printf(buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void buf_printf(buf *b, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  buf_need(b, (size_t)n);
  va_start(ap, fmt);
  vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
  va_end(ap);
  b->len += (size_t)n;
}
static void put_bytes(buf *b, uint64_t v, int n, int big) {
  unsigned char x[8];
  for (int i = 0; i < n; ++i) x[big ? n - 1 - i : i] = (unsigned char)(v >> (8 * i));
  buf_add(b, x, (size_t)n);
}
static void put_f32(buf *b, float f, int big) {
  uint32_t u;
  memcpy(&u, &f, 4);
  put_bytes(b, u, 4, big);
}
static void put_f64(buf *b, double d, int big) {
  uint64_t u;
  memcpy(&u, &d, 8);
  put_bytes(b, u, 8, big);
}

static void write_file(const char *path, const buf *b) {
  FILE *f = fopen(path, "wb");
  if (!f) {
    fprintf(stderr, "cannot write %s\n", path);
    exit(1);
  }
  if (b->len) fwrite(b->data, 1, b->len, f);
  fclose(f);
}

static char *tmp_path(const char *name) {
  static char paths[64][512];
  static int next = 0;
  char *p = paths[next++ % 64];
  snprintf(p, 512, "%s/%s", tsr_test_tmpdir(), name);
  return p;
}

/* x rounded to float. Not inlined: GCC 12.2 -O3 -march=native (AVX-512) can drop an inline
 * (double)(float)x when it vectorizes the loop around it. */
__attribute__((noinline)) static double round_to_float(double x) {
  volatile float f = (float)x;
  return f;
}

static tsr_rng rng;
static uint64_t rnd(uint64_t n) { return tsr_rng_next(&rng) % n; }

/* ---- the random source mesh --------------------------------------------------------------- */

typedef struct src_mesh {
  size_t nv;
  double *pos;
  size_t nf;
  size_t *start; /* face f: corners[start[f] .. start[f+1]) */
  uint32_t *corners;
  size_t n_groups;
  size_t group_first[8]; /* first face of each OBJ group */
  char group_name[8][32];
  int group_is_o[8];
} src_mesh;

static size_t face_size(const src_mesh *m, size_t f) { return m->start[f + 1] - m->start[f]; }

/* Random positions (full double precision), triangles, non-planar quads, planar non-convex
 * pentagons on fresh vertices, and a few 2-corner faces (skipped primitives). The first
 * third of the faces only uses the first half of the vertices, so the OBJ writer can define
 * that half first and use negative indices relative to it. */
static void make_mesh(src_mesh *m) {
  memset(m, 0, sizeof *m);
  size_t base_nv = 20 + rnd(60), nf = 30 + rnd(60);
  size_t cap_v = base_nv + 5 * nf, cap_c = 5 * nf;
  m->pos = malloc(3 * cap_v * sizeof(double));
  m->start = malloc((nf + 1) * sizeof(size_t));
  m->corners = malloc(cap_c * sizeof(uint32_t));
  for (size_t i = 0; i < 3 * base_nv; ++i) m->pos[i] = tsr_rng_range(&rng, -10, 10);
  m->nv = base_nv;
  size_t half = base_nv / 2, nc = 0;
  for (size_t f = 0; f < nf; ++f) {
    m->start[f] = nc;
    int early = f < nf / 3;
    size_t range = early ? half : base_nv;
    uint64_t kind = rnd(20);
    size_t n = kind < 10 ? 3 : kind < 15 ? 4 : kind < 19 ? 5 : 2;
    if (early && n == 5) n = 4;
    if (n == 5) {
      /* a planar chevron (non-convex) in a random plane, starting at a random corner */
      static const double shape[5][2] = {{0, 0}, {2, 1}, {4, 0}, {4, 3}, {0, 3}};
      double R[9], c[3], s = tsr_rng_range(&rng, 0.5, 2);
      tsr_rng_rotation(&rng, R);
      for (int k = 0; k < 3; ++k) c[k] = tsr_rng_range(&rng, -8, 8);
      size_t first = m->nv, rot = rnd(5);
      for (int i = 0; i < 5; ++i) {
        const double *q = shape[(i + rot) % 5];
        for (int k = 0; k < 3; ++k) m->pos[3 * m->nv + k] = c[k] + s * (R[3 * k] * q[0] + R[3 * k + 1] * q[1]);
        m->nv++;
      }
      for (int i = 0; i < 5; ++i) m->corners[nc++] = (uint32_t)(first + (size_t)i);
    } else {
      for (size_t i = 0; i < n; ++i) {
        uint32_t v;
        int dup;
        do { /* distinct corners */
          v = (uint32_t)rnd(range);
          dup = 0;
          for (size_t j = m->start[f]; j < nc; ++j) dup |= m->corners[j] == v;
        } while (dup);
        m->corners[nc++] = v;
      }
    }
  }
  m->start[nf] = nc;
  m->nf = nf;
  /* OBJ groups: faces before the first group belong to the unnamed mesh */
  m->n_groups = 4;
  size_t cuts[3] = {nf / 3 + 1, nf / 2 + rnd(5), nf - 4};
  m->group_first[0] = 0, m->group_first[1] = cuts[0], m->group_first[2] = cuts[1], m->group_first[3] = cuts[2];
  snprintf(m->group_name[0], 32, "%s", "");
  snprintf(m->group_name[1], 32, "%s", "Alpha");
  snprintf(m->group_name[2], 32, "%s", "beta gamma");
  snprintf(m->group_name[3], 32, "%s", "delta_4");
  m->group_is_o[1] = 1, m->group_is_o[2] = 0, m->group_is_o[3] = 1;
}

static void free_mesh(src_mesh *m) {
  free(m->pos), free(m->start), free(m->corners);
  memset(m, 0, sizeof *m);
}

/* ---- what a loader must return ----------------------------------------------------------- */

typedef struct expected {
  size_t nv;
  double *pos;
  size_t nt;
  uint32_t *tri, *face;
  size_t n_meshes;
  char names[16][64];
  size_t first[16], count[16];
  size_t n_polygons, n_skipped;
} expected;

static void free_expected(expected *e) {
  free(e->pos), free(e->tri), free(e->face);
  memset(e, 0, sizeof *e);
}

/* Expected triangles of the mesh with positions `pos` (possibly rounded to float), faces
 * numbered from the first face of their group (group_first == NULL: one mesh). */
static void expect_mesh(expected *e, const src_mesh *m, const double *pos, int grouped) {
  memset(e, 0, sizeof *e);
  e->nv = m->nv;
  e->pos = malloc(3 * m->nv * sizeof(double));
  memcpy(e->pos, pos, 3 * m->nv * sizeof(double));
  e->tri = malloc(3 * 3 * m->start[m->nf] * sizeof(uint32_t));
  e->face = malloc(3 * m->start[m->nf] * sizeof(uint32_t));
  tsr_triangulator tr;
  memset(&tr, 0, sizeof tr);
  uint32_t local[3 * 8];
  size_t g = 0, group_face0 = 0;
  size_t group_tri0 = 0;
  for (size_t f = 0; f < m->nf; ++f) {
    if (grouped)
      while (g + 1 < m->n_groups && f == m->group_first[g + 1]) {
        /* close group g (a group without triangles leaves no mesh) */
        if (e->nt > group_tri0) {
          snprintf(e->names[e->n_meshes], 64, "%s", m->group_name[g]);
          e->first[e->n_meshes] = group_tri0, e->count[e->n_meshes] = e->nt - group_tri0;
          e->n_meshes++;
        }
        ++g;
        group_face0 = f, group_tri0 = e->nt;
      }
    size_t n = face_size(m, f);
    const uint32_t *c = m->corners + m->start[f];
    uint32_t number = (uint32_t)(f - group_face0);
    if (n < 3) {
      e->n_skipped++;
      continue;
    }
    if (n > 3) e->n_polygons++;
    tsr_triangulate(&tr, pos, c, n, local);
    for (size_t t = 0; t < n - 2; ++t) {
      for (int k = 0; k < 3; ++k) e->tri[3 * e->nt + k] = c[local[3 * t + k]];
      e->face[e->nt++] = number;
    }
  }
  if (e->nt > group_tri0) {
    snprintf(e->names[e->n_meshes], 64, "%s", grouped ? m->group_name[g] : "");
    e->first[e->n_meshes] = group_tri0, e->count[e->n_meshes] = e->nt - group_tri0;
    e->n_meshes++;
  }
  tsr_triangulator_free(&tr);
}

static void check_soup(const char *what, const tsr_soup *s, const expected *e) {
  CHECK(s->n_vertices == e->nv, "%s: %zu vertices, expected %zu", what, s->n_vertices, e->nv);
  CHECK(s->n_triangles == e->nt, "%s: %zu triangles, expected %zu", what, s->n_triangles, e->nt);
  CHECK(s->n_polygons == e->n_polygons, "%s: n_polygons %zu, expected %zu", what, s->n_polygons, e->n_polygons);
  CHECK(s->n_skipped_primitives == e->n_skipped, "%s: n_skipped %zu, expected %zu", what, s->n_skipped_primitives,
        e->n_skipped);
  CHECK(s->n_files == 1, "%s: %zu files", what, s->n_files);
  if (s->n_vertices == e->nv) {
    size_t bad = 0;
    for (size_t i = 0; i < 3 * e->nv; ++i)
      if (s->positions[i] != e->pos[i] && bad++ < 3)
        CHECK(0, "%s: coordinate %zu is %.17g, expected %.17g", what, i, s->positions[i], e->pos[i]);
  }
  if (s->n_triangles == e->nt) {
    size_t bad = 0;
    for (size_t t = 0; t < e->nt; ++t) {
      int same = s->face_index[t] == e->face[t];
      for (int k = 0; k < 3; ++k) same &= s->triangles[3 * t + k] == e->tri[3 * t + k];
      if (!same && bad++ < 3)
        CHECK(0, "%s: triangle %zu is (%u %u %u) face %u, expected (%u %u %u) face %u", what, t, s->triangles[3 * t],
              s->triangles[3 * t + 1], s->triangles[3 * t + 2], s->face_index[t], e->tri[3 * t], e->tri[3 * t + 1],
              e->tri[3 * t + 2], e->face[t]);
    }
  }
  CHECK(s->n_meshes == e->n_meshes, "%s: %zu meshes, expected %zu", what, s->n_meshes, e->n_meshes);
  for (size_t i = 0; i < s->n_meshes && i < e->n_meshes; ++i) {
    CHECK(strcmp(s->meshes[i].name, e->names[i]) == 0, "%s: mesh %zu named '%s', expected '%s'", what, i,
          s->meshes[i].name, e->names[i]);
    CHECK(s->meshes[i].first_triangle == e->first[i] && s->meshes[i].n_triangles == e->count[i],
          "%s: mesh %zu covers [%zu,+%zu), expected [%zu,+%zu)", what, i, s->meshes[i].first_triangle,
          s->meshes[i].n_triangles, e->first[i], e->count[i]);
    CHECK(s->meshes[i].file_index == 0, "%s: mesh %zu file %u", what, i, s->meshes[i].file_index);
  }
}

static int load(const char *path, tsr_loader loader, int threads, tsr_soup *s) {
  memset(s, 0, sizeof *s);
  tsr_load_options opt = {loader, threads, 0};
  tsr_error err;
  tsr_status st = tsr_soup_load(s, path, &opt, &err);
  CHECK(st == TSR_OK, "loading %s (%s): %s", path, loader == TSR_LOADER_ASSIMP ? "assimp" : "native",
        st ? err.message : "");
  return st == TSR_OK;
}

/* ---- writers ------------------------------------------------------------------------------ */

static void corner_text(buf *b, uint32_t v, size_t defined, int allow_negative) {
  long long index = (long long)v + 1;
  if (allow_negative && v < defined && rnd(2)) index = (long long)v - (long long)defined;
  switch (rnd(4)) {
  case 0: buf_printf(b, " %lld", index); break;
  case 1: buf_printf(b, " %lld/1", index); break;
  case 2: buf_printf(b, " %lld//1", index); break;
  default: buf_printf(b, " %lld/1/1", index); break;
  }
}

/* OBJ with groups, negative indices, every corner form, w and colour extras, comments and
 * (extra_primitives) points and lines; CRLF line ends when crlf. */
static void write_obj(buf *b, const src_mesh *m, int crlf, int extra_primitives) {
  const char *nl = crlf ? "\r\n" : "\n";
  buf_printf(b, "# tessera loader test%s%svt 0.5 0.5%svn 0 0 1%s", nl, nl, nl, nl);
  /* The first half of the vertices, then the leading faces that only use them (with
   * negative indices relative to that half), then the other vertices and faces. */
  size_t half = m->nv / 2, early_end = 0;
  while (early_end < m->nf) {
    uint32_t mx = 0;
    for (size_t i = m->start[early_end]; i < m->start[early_end + 1]; ++i) mx = m->corners[i] > mx ? m->corners[i] : mx;
    if (mx >= half) break;
    ++early_end;
  }
  size_t defined = 0;
  for (; defined < half; ++defined) {
    const double *p = m->pos + 3 * defined;
    switch (rnd(3)) {
    case 0: buf_printf(b, "v %.17g %.17g %.17g%s", p[0], p[1], p[2], nl); break;
    case 1: buf_printf(b, "v  %.17g\t%.17g %.17g 1.0%s", p[0], p[1], p[2], nl); break;
    default: buf_printf(b, "v %.17g %.17g %.17g 0.5 0.25 1%s", p[0], p[1], p[2], nl); break;
    }
  }
  size_t g = 1;
  for (size_t f = 0; f < m->nf; ++f) {
    if (f == early_end) {
      for (; defined < m->nv; ++defined) {
        const double *p = m->pos + 3 * defined;
        buf_printf(b, "v %.17g %.17g %.17g%s", p[0], p[1], p[2], nl);
      }
      buf_printf(b, "%s# second half of the vertices done%s", nl, nl);
    }
    while (g < m->n_groups && f == m->group_first[g]) {
      buf_printf(b, "%s %s%s", m->group_is_o[g] ? "o" : "g", m->group_name[g], nl);
      if (rnd(2)) buf_printf(b, "usemtl material_%zu%s", g, nl);
      ++g;
    }
    if (extra_primitives && f == 5) buf_printf(b, "l 1 2 3%sp 1 2%ss off%s", nl, nl, nl);
    buf_printf(b, "f");
    for (size_t i = m->start[f]; i < m->start[f + 1]; ++i) corner_text(b, m->corners[i], defined, 1);
    buf_printf(b, "%s", nl);
  }
  if (defined < m->nv) { /* every face was early: define the rest anyway */
    for (; defined < m->nv; ++defined) {
      const double *p = m->pos + 3 * defined;
      buf_printf(b, "v %.17g %.17g %.17g%s", p[0], p[1], p[2], nl);
    }
  }
}

typedef struct ply_variant {
  const char *format; /* ascii, binary_little_endian, binary_big_endian */
  int xyz_double;
  int faces_first;  /* the face element before the vertex element */
  int index_signed; /* list uchar int (1) or list int uint (0) */
  int crlf;
  int keywordless; /* a header line without a keyword, as Blender 2.47 writes: a comment, warned */
} ply_variant;

/* PLY with extra vertex properties of every type around x y z, an extra element with a list
 * property, a face colour after the corner list and (in some variants) a texcoord list
 * before it. */
static void write_ply(buf *b, const src_mesh *m, const ply_variant *v) {
  const char *nl = v->crlf ? "\r\n" : "\n";
  int ascii = strcmp(v->format, "ascii") == 0, big = strcmp(v->format, "binary_big_endian") == 0;
  const char *ct = v->index_signed ? "uchar" : "int", *it = v->index_signed ? "int" : "uint";
  const char *xyz = v->xyz_double ? "double" : "float";
  int texcoord = v->faces_first;
  buf_printf(b, "ply%sformat %s 1.0%scomment written by test_loaders%sobj_info random mesh%s", nl, v->format, nl, nl, nl);
  if (v->keywordless) buf_printf(b, "Created by Blender3D 247 - www.blender.org, source file: ''%s", nl);
  char vertex_header[1024], face_header[512];
  snprintf(vertex_header, sizeof vertex_header,
           "element vertex %zu%sproperty uchar flags%sproperty double quality%sproperty short s16%sproperty %s x%s"
           "property ushort u16%sproperty %s y%sproperty %s z%sproperty char c8%sproperty int i32%s"
           "property uint u32%sproperty float f32%s",
           m->nv, nl, nl, nl, nl, xyz, nl, nl, xyz, nl, xyz, nl, nl, nl, nl, nl);
  snprintf(face_header, sizeof face_header, "element face %zu%s%sproperty list %s %s vertex_indices%sproperty uchar red%s",
           m->nf, nl, texcoord ? (v->crlf ? "property list uchar float texcoord\r\n" : "property list uchar float texcoord\n") : "",
           ct, it, nl, nl);
  if (v->faces_first) buf_printf(b, "%s", face_header);
  buf_printf(b, "%s", vertex_header);
  buf_printf(b, "element material 2%sproperty float ambient%sproperty list uchar int tags%s", nl, nl, nl);
  if (!v->faces_first) buf_printf(b, "%s", face_header);
  buf_printf(b, "end_header%s", nl);
  for (int pass = 0; pass < 3; ++pass) {
    int which = v->faces_first ? (pass == 0 ? 2 : pass == 1 ? 0 : 1) : pass; /* 0 vertex 1 material 2 face */
    if (which == 0) {
      for (size_t i = 0; i < m->nv; ++i) {
        const double *p = m->pos + 3 * i;
        int s16 = (int)rnd(60000) - 30000;
        if (ascii) {
          if (v->xyz_double)
            buf_printf(b, "%u %.17g %d %.17g %u %.17g %.17g %d %d %u %.9g\n", (unsigned)rnd(256), tsr_rng_uniform(&rng),
                       s16, p[0], (unsigned)rnd(65536), p[1], p[2], (int)rnd(256) - 128, (int)rnd(1000) - 500,
                       (unsigned)rnd(4000000000u), round_to_float(tsr_rng_uniform(&rng)));
          else
            buf_printf(b, "%u %.17g %d %.17g %u %.17g %.17g %d %d %u %.9g\n", (unsigned)rnd(256), tsr_rng_uniform(&rng), s16,
                       round_to_float(p[0]), (unsigned)rnd(65536), round_to_float(p[1]), round_to_float(p[2]),
                       (int)rnd(256) - 128, (int)rnd(1000) - 500, (unsigned)rnd(4000000000u),
                       round_to_float(tsr_rng_uniform(&rng)));
        } else {
          /* Assimp 5.2 skips white space after end_header even in binary files, so the
           * first data byte must not look like white space when Assimp reads the file too */
          put_bytes(b, i == 0 ? 'A' + rnd(26) : rnd(256), 1, big);
          put_f64(b, tsr_rng_uniform(&rng), big);
          put_bytes(b, (uint64_t)(int64_t)s16, 2, big);
          if (v->xyz_double) put_f64(b, p[0], big); else put_f32(b, (float)p[0], big);
          put_bytes(b, rnd(65536), 2, big);
          if (v->xyz_double) put_f64(b, p[1], big), put_f64(b, p[2], big);
          else put_f32(b, (float)p[1], big), put_f32(b, (float)p[2], big);
          put_bytes(b, rnd(256), 1, big);
          put_bytes(b, (uint64_t)(int64_t)((int)rnd(1000) - 500), 4, big);
          put_bytes(b, rnd(4000000000u), 4, big);
          put_f32(b, (float)tsr_rng_uniform(&rng), big);
        }
      }
    } else if (which == 1) {
      for (int i = 0; i < 2; ++i) {
        unsigned n_tags = (unsigned)rnd(4);
        if (ascii) {
          buf_printf(b, "%.9g %u", 0.25 * i, n_tags);
          for (unsigned k = 0; k < n_tags; ++k) buf_printf(b, " %d", (int)rnd(100) - 50);
          buf_printf(b, "\n");
        } else {
          put_f32(b, 0.25f * (float)i, big);
          put_bytes(b, n_tags, 1, big);
          for (unsigned k = 0; k < n_tags; ++k) put_bytes(b, (uint64_t)(int64_t)((int)rnd(100) - 50), 4, big);
        }
      }
    } else {
      for (size_t f = 0; f < m->nf; ++f) {
        size_t n = face_size(m, f);
        if (ascii) {
          if (texcoord) buf_printf(b, "2 0.5 0.25 ");
          buf_printf(b, "%zu", n);
          for (size_t i = m->start[f]; i < m->start[f + 1]; ++i) buf_printf(b, " %u", m->corners[i]);
          buf_printf(b, " %u\n", (unsigned)rnd(256));
        } else {
          if (texcoord) put_bytes(b, 2, 1, big), put_f32(b, 0.5f, big), put_f32(b, 0.25f, big);
          put_bytes(b, n, v->index_signed ? 1 : 4, big);
          for (size_t i = m->start[f]; i < m->start[f + 1]; ++i) put_bytes(b, m->corners[i], 4, big);
          put_bytes(b, rnd(256), 1, big);
        }
      }
    }
  }
}

typedef struct off_variant {
  const char *keyword; /* OFF COFF NOFF 4OFF "" (no keyword) */
  int counts_on_keyword_line;
  int comments; /* comments and colours (Assimp's OFF importer takes neither) */
} off_variant;

static void write_off(buf *b, const src_mesh *m, const off_variant *v) {
  int homogeneous = strcmp(v->keyword, "4OFF") == 0;
  if (*v->keyword) buf_printf(b, "%s%s", v->keyword, v->counts_on_keyword_line ? " " : v->comments ? "\n# a comment line\n\n" : "\n");
  buf_printf(b, "%zu %zu %zu%s\n", m->nv, m->nf, (size_t)0, v->comments ? "   # counts" : "");
  for (size_t i = 0; i < m->nv; ++i) {
    const double *p = m->pos + 3 * i;
    if (homogeneous) /* x y z scaled by w = 2: exact in binary floating point */
      buf_printf(b, "%.17g %.17g %.17g 2\n", 2 * p[0], 2 * p[1], 2 * p[2]);
    else if (strcmp(v->keyword, "COFF") == 0)
      buf_printf(b, "%.17g %.17g %.17g 255 128 0 255\n", p[0], p[1], p[2]);
    else if (strcmp(v->keyword, "NOFF") == 0)
      buf_printf(b, "%.17g %.17g %.17g 0 0 1\n", p[0], p[1], p[2]);
    else
      buf_printf(b, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
    if (i == 3 && v->comments) buf_printf(b, "# comment between vertices\n");
  }
  for (size_t f = 0; f < m->nf; ++f) {
    buf_printf(b, "%zu ", face_size(m, f));
    for (size_t i = m->start[f]; i < m->start[f + 1]; ++i) buf_printf(b, " %u", m->corners[i]);
    if (f % 3 == 0 && v->comments) buf_printf(b, "  255 0 0");
    if (f % 5 == 0 && v->comments) buf_printf(b, " # colour");
    buf_printf(b, "\n");
  }
}

/* STL from the expected triangles: every triangle gets fresh vertices. */
static void write_stl(buf *b, const expected *e, int binary, double *fresh_pos, size_t split) {
  if (binary) {
    char header[80];
    memset(header, ' ', sizeof header);
    memcpy(header, "solid but really binary", 23); /* must still be read as binary */
    buf_add(b, header, 80);
    put_bytes(b, e->nt, 4, 0);
  }
  for (size_t t = 0; t < e->nt; ++t) {
    if (!binary && (t == 0 || t == split)) {
      if (t) buf_printf(b, "endsolid part_one\n");
      buf_printf(b, "solid %s\n", t ? "part two" : "part_one");
    }
    if (binary) {
      for (int k = 0; k < 3; ++k) put_f32(b, 0.0f, 0);
    } else {
      buf_printf(b, "  facet normal 0 0 %s\n    outer loop\n", t % 7 ? "1" : "nan");
    }
    for (int c = 0; c < 3; ++c) {
      const double *p = e->pos + 3 * e->tri[3 * t + c];
      double *dst = fresh_pos + 9 * t + 3 * c;
      if (binary) {
        for (int k = 0; k < 3; ++k) {
          put_f32(b, (float)p[k], 0);
          dst[k] = round_to_float(p[k]);
        }
      } else {
        buf_printf(b, "      vertex %.17g %.17g %.17g\n", p[0], p[1], p[2]);
        for (int k = 0; k < 3; ++k) dst[k] = p[k];
      }
    }
    if (binary) put_bytes(b, 0, 2, 0);
    else buf_printf(b, "    endloop\n  endfacet\n");
  }
  if (!binary) buf_printf(b, "endsolid part two\n");
}

/* ---- comparing triangle multisets (native vs Assimp) ------------------------------------ */

typedef struct tri_key {
  double v[9];
} tri_key;

static int cmp_point(const double *a, const double *b) {
  for (int k = 0; k < 3; ++k)
    if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
  return 0;
}
static int cmp_key(const void *pa, const void *pb) {
  const tri_key *a = pa, *b = pb;
  for (int k = 0; k < 9; ++k)
    if (a->v[k] != b->v[k]) return a->v[k] < b->v[k] ? -1 : 1;
  return 0;
}

/* Each triangle as its three corner positions sorted, the list sorted: independent of
 * vertex sharing, triangle order, corner rotation and winding. The positions are not rounded
 * to float first: each loader gives every copy of a vertex the same value, so the two sorted
 * lists line up unless two different vertices lie within a float rounding of each other
 * (which random data never does), and the comparison below allows for the rounding. (Also,
 * GCC 12.2 at -O3 -march=native on AVX-512 machines miscompiles the (double)(float)x this
 * loop used to do: its SLP vectorizer drops the conversion.) */
static tri_key *triangle_keys(const tsr_soup *s) {
  tri_key *keys = malloc((s->n_triangles ? s->n_triangles : 1) * sizeof *keys);
  for (size_t t = 0; t < s->n_triangles; ++t) {
    double p[3][3];
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) p[c][k] = s->positions[3 * s->triangles[3 * t + c] + k];
    for (int i = 0; i < 3; ++i) /* sort the three points */
      for (int j = i + 1; j < 3; ++j)
        if (cmp_point(p[j], p[i]) < 0) {
          double tmp[3];
          memcpy(tmp, p[i], sizeof tmp), memcpy(p[i], p[j], sizeof tmp), memcpy(p[j], tmp, sizeof tmp);
        }
    memcpy(keys[t].v, p, sizeof keys[t].v);
  }
  qsort(keys, s->n_triangles, sizeof *keys, cmp_key);
  return keys;
}

/* Number of triangles whose keys differ (beyond a float tolerance) between a and b. */
static size_t compare_triangle_sets(const char *what, const tsr_soup *a, const tsr_soup *b, int report) {
  if (a->n_triangles != b->n_triangles) {
    if (report)
      CHECK(0, "%s: native has %zu triangles, Assimp %zu", what, a->n_triangles, b->n_triangles);
    return a->n_triangles > b->n_triangles ? a->n_triangles - b->n_triangles : b->n_triangles - a->n_triangles;
  }
  tri_key *ka = triangle_keys(a), *kb = triangle_keys(b);
  size_t bad = 0;
  for (size_t t = 0; t < a->n_triangles; ++t) {
    int same = 1;
    for (int k = 0; k < 9; ++k) same &= tsr_close(ka[t].v[k], kb[t].v[k], 1e-6, 1e-6);
    if (!same) {
      if (report && bad < 3)
        CHECK(0, "%s: sorted triangle %zu differs: native (%g %g %g ...) Assimp (%g %g %g ...)", what, t, ka[t].v[0],
              ka[t].v[1], ka[t].v[2], kb[t].v[0], kb[t].v[1], kb[t].v[2]);
      ++bad;
    }
  }
  free(ka), free(kb);
  return bad;
}

static void compare_with_assimp(const char *path) {
  tsr_soup native, assimp;
  if (load(path, TSR_LOADER_NATIVE, 1, &native) && load(path, TSR_LOADER_ASSIMP, 1, &assimp)) {
    compare_triangle_sets(path, &native, &assimp, 1);
    tsr_soup_free(&assimp);
  }
  tsr_soup_free(&native);
}

/* ---- 1 + 2: round trips, native vs Assimp ----------------------------------------------- */

static void soups_identical(const char *what, const tsr_soup *a, const tsr_soup *b) {
  int same = a->n_vertices == b->n_vertices && a->n_triangles == b->n_triangles && a->n_meshes == b->n_meshes &&
             a->n_polygons == b->n_polygons && a->n_skipped_primitives == b->n_skipped_primitives;
  CHECK(same, "%s: counts differ (v %zu/%zu t %zu/%zu m %zu/%zu p %zu/%zu s %zu/%zu)", what, a->n_vertices, b->n_vertices,
        a->n_triangles, b->n_triangles, a->n_meshes, b->n_meshes, a->n_polygons, b->n_polygons, a->n_skipped_primitives,
        b->n_skipped_primitives);
  if (!same) return;
  CHECK(memcmp(a->positions, b->positions, 3 * a->n_vertices * sizeof(double)) == 0, "%s: positions differ", what);
  CHECK(memcmp(a->triangles, b->triangles, 3 * a->n_triangles * sizeof(uint32_t)) == 0, "%s: triangles differ", what);
  CHECK(memcmp(a->face_index, b->face_index, a->n_triangles * sizeof(uint32_t)) == 0, "%s: face indices differ", what);
  for (size_t i = 0; i < a->n_meshes; ++i)
    CHECK(!strcmp(a->meshes[i].name, b->meshes[i].name) && a->meshes[i].first_triangle == b->meshes[i].first_triangle &&
              a->meshes[i].n_triangles == b->meshes[i].n_triangles,
          "%s: mesh %zu differs ('%s' %zu+%zu vs '%s' %zu+%zu)", what, i, a->meshes[i].name, a->meshes[i].first_triangle,
          a->meshes[i].n_triangles, b->meshes[i].name, b->meshes[i].first_triangle, b->meshes[i].n_triangles);
}

static void test_obj(const src_mesh *m, int round) {
  char name[64];
  snprintf(name, sizeof name, "mesh_%d.obj", round);
  const char *path = tmp_path(name);
  buf b = {0};
  write_obj(&b, m, round % 2, 1);
  write_file(path, &b);
  expected e;
  expect_mesh(&e, m, m->pos, 1);
  e.n_skipped += 1 + 2; /* "l 1 2 3" and "p 1 2" */
  tsr_soup s;
  if (load(path, TSR_LOADER_NATIVE, 1, &s)) check_soup(path, &s, &e);

  /* The chunked (parallel) path must give exactly the single-chunk result. */
  for (int trial = 0; trial < 6; ++trial) {
    size_t chunk = 1 + rnd(trial < 3 ? 64 : 2000);
    int threads = 1 + (int)rnd(3);
    tsr_soup c;
    memset(&c, 0, sizeof c);
    tsr_error err;
    tsr_status st = tsr_load_obj_chunked(path, b.data, b.len, threads, chunk, &c, &err);
    CHECK(st == TSR_OK, "chunked OBJ parse (chunk %zu, %d threads): %s", chunk, threads, st ? err.message : "");
    if (!st) {
      char what[128];
      snprintf(what, sizeof what, "%s chunk %zu threads %d", path, chunk, threads);
      soups_identical(what, &s, &c);
    }
    tsr_soup_free(&c);
  }
  tsr_soup_free(&s);
  free_expected(&e);

  /* The same geometry without forward references or extras, against Assimp. */
  buf a = {0};
  write_obj(&a, m, 0, 0);
  snprintf(name, sizeof name, "mesh_%d_assimp.obj", round);
  path = tmp_path(name);
  write_file(path, &a);
  compare_with_assimp(path);
  free(a.data);
  free(b.data);
}

static void test_ply(const src_mesh *m, int round) {
  static const ply_variant variants[] = {
      {"ascii", 1, 0, 1, 0, 0},
      {"ascii", 0, 1, 0, 1, 1},
      {"binary_little_endian", 0, 0, 1, 0, 1},
      {"binary_little_endian", 1, 1, 0, 1, 0},
      {"binary_big_endian", 1, 0, 0, 0, 0},
      {"binary_big_endian", 0, 1, 1, 0, 1},
  };
  double *rounded = malloc(3 * m->nv * sizeof(double));
  for (size_t i = 0; i < 3 * m->nv; ++i) rounded[i] = round_to_float(m->pos[i]);
  for (size_t vi = 0; vi < sizeof variants / sizeof *variants; ++vi) {
    const ply_variant *v = &variants[vi];
    char name[96];
    snprintf(name, sizeof name, "mesh_%d_%s_%s_%zu.ply", round, v->format, v->xyz_double ? "double" : "float", vi);
    const char *path = tmp_path(name);
    buf b = {0};
    write_ply(&b, m, v);
    write_file(path, &b);
    free(b.data);
    expected e;
    expect_mesh(&e, m, v->xyz_double ? m->pos : rounded, 0);
    tsr_soup s;
    if (load(path, TSR_LOADER_NATIVE, 1, &s)) {
      check_soup(path, &s, &e);
      /* the keyword-less line (line 5: after ply, format, comment, obj_info) is one warning that
       * names the file, the line and its first word; a valid header gives none */
      CHECK(s.n_warnings == (size_t)v->keywordless, "%s: %zu warnings, expected %d", path, s.n_warnings, v->keywordless);
      if (v->keywordless && s.n_warnings == 1)
        CHECK(strstr(s.warnings[0], path) && strstr(s.warnings[0], ":5:") && strstr(s.warnings[0], "'Created'") &&
                  strstr(s.warnings[0], "comment"),
              "%s: warning '%s'", path, s.warnings[0]);
    }
    tsr_soup_free(&s);
    free_expected(&e);
    /* Assimp's PLY importer does not take every layout (faces before vertices, lists
     * before vertex_indices); compare on the conventional ones. */
    if (!v->faces_first) compare_with_assimp(path);
  }
  free(rounded);
}

static void test_off(const src_mesh *m, int round) {
  static const off_variant variants[] = {{"OFF", 0, 0}, {"OFF", 0, 1}, {"COFF", 0, 1}, {"NOFF", 1, 1},
                                         {"4OFF", 0, 1}, {"", 0, 1},     {"OFF", 1, 1}};
  for (size_t vi = 0; vi < sizeof variants / sizeof *variants; ++vi) {
    char name[64];
    snprintf(name, sizeof name, "mesh_%d_%zu.off", round, vi);
    const char *path = tmp_path(name);
    buf b = {0};
    write_off(&b, m, &variants[vi]);
    write_file(path, &b);
    free(b.data);
    expected e;
    expect_mesh(&e, m, m->pos, 0);
    tsr_soup s;
    if (load(path, TSR_LOADER_NATIVE, 1, &s)) check_soup(path, &s, &e);
    tsr_soup_free(&s);
    free_expected(&e);
    if (vi == 0) compare_with_assimp(path);
  }
}

static void test_stl(const src_mesh *m, int round) {
  expected tri;
  expect_mesh(&tri, m, m->pos, 0);
  for (int binary = 0; binary < 2; ++binary) {
    char name[64];
    snprintf(name, sizeof name, "mesh_%d_%s.stl", round, binary ? "binary" : "ascii");
    const char *path = tmp_path(name);
    double *fresh = malloc(9 * (tri.nt ? tri.nt : 1) * sizeof(double));
    size_t split = tri.nt / 2;
    buf b = {0};
    write_stl(&b, &tri, binary, fresh, split);
    write_file(path, &b);
    free(b.data);
    expected e;
    memset(&e, 0, sizeof e);
    e.nv = 3 * tri.nt, e.pos = fresh, e.nt = tri.nt;
    e.tri = malloc(3 * tri.nt * sizeof(uint32_t) + 1);
    e.face = malloc(tri.nt * sizeof(uint32_t) + 1);
    for (size_t t = 0; t < tri.nt; ++t) {
      for (int k = 0; k < 3; ++k) e.tri[3 * t + k] = (uint32_t)(3 * t + (size_t)k);
      e.face[t] = (uint32_t)(binary || t < split ? t : t - split);
    }
    if (binary) {
      e.n_meshes = 1, e.first[0] = 0, e.count[0] = tri.nt;
    } else {
      e.n_meshes = 2;
      snprintf(e.names[0], 64, "part_one"), snprintf(e.names[1], 64, "part two");
      e.first[0] = 0, e.count[0] = split, e.first[1] = split, e.count[1] = tri.nt - split;
    }
    tsr_soup s;
    if (load(path, TSR_LOADER_NATIVE, 1, &s)) check_soup(path, &s, &e);
    tsr_soup_free(&s);
    free_expected(&e);
    compare_with_assimp(path);
  }
  free_expected(&tri);
}

/* A multi-megabyte OBJ takes the real parallel path (several chunks, two threads). */
static void test_big_obj(void) {
  src_mesh m;
  make_mesh(&m);
  buf b = {0};
  buf_printf(&b, "# big\n");
  size_t copies = 0, written_v = 0;
  while (b.len < (size_t)5 << 20) {
    buf_printf(&b, "o copy_%zu\n", copies);
    for (size_t i = 0; i < m.nv; ++i) buf_printf(&b, "v %.17g %.17g %.17g\n", m.pos[3 * i], m.pos[3 * i + 1], m.pos[3 * i + 2]);
    written_v += m.nv;
    for (size_t f = 0; f < m.nf; ++f) {
      buf_printf(&b, "f");
      for (size_t i = m.start[f]; i < m.start[f + 1]; ++i) {
        if (copies % 2) buf_printf(&b, " %lld", (long long)m.corners[i] - (long long)m.nv);
        else buf_printf(&b, " %zu", written_v - m.nv + m.corners[i] + 1);
      }
      buf_printf(&b, "\n");
    }
    ++copies;
  }
  const char *path = tmp_path("big.obj");
  write_file(path, &b);
  tsr_soup one, two;
  if (load(path, TSR_LOADER_NATIVE, 1, &one) && load(path, TSR_LOADER_NATIVE, 2, &two)) {
    soups_identical("big OBJ, 1 vs 2 threads", &one, &two);
    CHECK(one.n_meshes == copies, "big OBJ: %zu meshes, expected %zu", one.n_meshes, copies);
    CHECK(one.n_vertices == written_v, "big OBJ: %zu vertices, expected %zu", one.n_vertices, written_v);
    /* every copy is the same mesh shifted by its vertex base */
    size_t per = one.n_meshes ? one.meshes[0].n_triangles : 0, bad = 0;
    for (size_t c = 1; c < one.n_meshes && bad < 3; ++c) {
      const tsr_mesh_source *mc = &one.meshes[c];
      if (mc->n_triangles != per) { ++bad; CHECK(0, "big OBJ copy %zu has %zu triangles", c, mc->n_triangles); continue; }
      for (size_t t = 0; t < per; ++t) {
        size_t a = one.meshes[0].first_triangle + t, z = mc->first_triangle + t;
        int same = one.face_index[a] == one.face_index[z];
        for (int k = 0; k < 3; ++k) same &= one.triangles[3 * z + k] == one.triangles[3 * a + k] + (uint32_t)(c * m.nv);
        if (!same && bad++ < 3) CHECK(0, "big OBJ copy %zu triangle %zu differs from copy 0", c, t);
      }
    }
  }
  tsr_soup_free(&one), tsr_soup_free(&two);
  free(b.data);
  free_mesh(&m);
}

/* ---- shared models: native vs Assimp ---------------------------------------------------- */

static void test_shared_models(void) {
  static const char *const models[] = {"models/spot.obj.xz", "models/suzanne.obj.xz", "models/teapot.obj.xz",
                                       "models/libigl_fertility.off.xz", "scenes/scrub_pine.obj.xz"};
  for (size_t i = 0; i < sizeof models / sizeof *models; ++i) {
    char path[4096];
    int rc = tsr_test_shared(models[i], path, sizeof path);
    if (rc == 0) {
      printf("shared data absent: skipping the comparison on %s\n", models[i]);
      continue;
    }
    CHECK(rc == 1, "cannot prepare shared model %s", models[i]);
    if (rc != 1) continue;
    tsr_soup native, assimp;
    if (load(path, TSR_LOADER_NATIVE, 0, &native) && load(path, TSR_LOADER_ASSIMP, 1, &assimp)) {
      /* The native parser keeps every face; Assimp's OBJ importer keeps them too when no
       * post-processing is asked for, so the triangle multisets must agree exactly (within
       * float rounding). */
      CHECK(native.n_triangles > 0, "%s: no triangles", models[i]);
      compare_triangle_sets(models[i], &native, &assimp, 1);
      printf("%s: %zu vertices, %zu triangles (%zu polygons), %zu meshes; Assimp %zu triangles\n", models[i],
             native.n_vertices, native.n_triangles, native.n_polygons, native.n_meshes, assimp.n_triangles);
      tsr_soup_free(&assimp);
    }
    tsr_soup_free(&native);
  }
}

/* ---- 3: glTF node transforms and instancing ---------------------------------------------- */

static void base64(buf *out, const unsigned char *p, size_t n) {
  static const char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (size_t i = 0; i < n; i += 3) {
    uint32_t v = (uint32_t)p[i] << 16 | (i + 1 < n ? (uint32_t)p[i + 1] << 8 : 0) | (i + 2 < n ? p[i + 2] : 0);
    char q[4] = {abc[v >> 18 & 63], abc[v >> 12 & 63], i + 1 < n ? abc[v >> 6 & 63] : '=', i + 2 < n ? abc[v & 63] : '='};
    buf_add(out, q, 4);
  }
}

/* Column-vector 4x4 (row-major storage) from glTF translation, rotation (x y z w), scale. */
static void trs_matrix(const double t[3], const double q[4], const double s[3], double m[16]) {
  double x = q[0], y = q[1], z = q[2], w = q[3];
  double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                 2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                 2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[4 * r + c] = R[3 * r + c] * s[c];
    m[4 * r + 3] = t[r];
  }
  m[12] = m[13] = m[14] = 0, m[15] = 1;
}
static void mat_mul(const double a[16], const double b[16], double o[16]) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[4 * r + k] * b[4 * k + c];
      o[4 * r + c] = s;
    }
}
static void transform(const double m[16], const double p[3], double o[3]) {
  for (int r = 0; r < 3; ++r) o[r] = m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3];
}

static const float gltf_positions[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 2, 0}, {0, 1, 3}};
static const uint16_t gltf_indices[6] = {0, 1, 2, 0, 2, 3};

static void gltf_json(buf *j, const char *buffer_json) {
  double h = sqrt(0.5);
  buf_printf(j,
             "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
             "\"nodes\":["
             "{\"name\":\"Root\",\"translation\":[1,2,3],\"children\":[1,2]},"
             "{\"name\":\"Left\",\"translation\":[-2,0,0.5],\"rotation\":[%.17g,0,0,%.17g],\"scale\":[2,2,2],\"mesh\":0},"
             "{\"name\":\"Right\",\"translation\":[3,0,0],\"scale\":[-1,1,1],\"mesh\":0}],"
             "\"meshes\":[{\"name\":\"Shape\",\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":4}]}],"
             "\"accessors\":["
             "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,2,3]},"
             "{\"bufferView\":1,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48,\"target\":34962},"
             "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12,\"target\":34963}],"
             "\"buffers\":[%s]}",
             h, h, buffer_json);
}

/* Assimp in its child process (the default) and in this one hand out the same soup, field by
 * field: the stream between them loses nothing (host/loaders/load_assimp_isolated.c). */
static void check_same_in_process(const char *path, const tsr_soup *isolated) {
  tsr_soup s;
  memset(&s, 0, sizeof s);
  tsr_load_options opt = {TSR_LOADER_ASSIMP, 1, 1};
  tsr_error err;
  tsr_status st = tsr_soup_load(&s, path, &opt, &err);
  CHECK(st == TSR_OK, "loading %s with Assimp in process: %s", path, st ? err.message : "");
  if (st) return;
  const tsr_soup *a = isolated;
  CHECK(a->n_vertices == s.n_vertices && a->n_triangles == s.n_triangles && a->n_meshes == s.n_meshes &&
            a->n_files == s.n_files && a->n_polygons == s.n_polygons &&
            a->n_skipped_primitives == s.n_skipped_primitives && a->n_warnings == s.n_warnings &&
            a->source_quantum == s.source_quantum && a->transform_rigidity == s.transform_rigidity,
        "%s: the isolated Assimp load differs from the in-process one in its sizes or precision", path);
  if (a->n_vertices == s.n_vertices && a->n_triangles == s.n_triangles) {
    CHECK(!memcmp(a->positions, s.positions, 3 * s.n_vertices * sizeof *s.positions) &&
              !memcmp(a->triangles, s.triangles, 3 * s.n_triangles * sizeof *s.triangles) &&
              !memcmp(a->face_index, s.face_index, s.n_triangles * sizeof *s.face_index),
          "%s: the isolated Assimp load differs from the in-process one in its arrays", path);
  }
  for (size_t i = 0; i < a->n_meshes && i < s.n_meshes; ++i)
    CHECK(!strcmp(a->meshes[i].name, s.meshes[i].name) && a->meshes[i].first_triangle == s.meshes[i].first_triangle &&
              a->meshes[i].n_triangles == s.meshes[i].n_triangles && a->meshes[i].file_index == s.meshes[i].file_index,
          "%s: mesh %zu differs between the isolated and the in-process Assimp load", path, i);
  for (size_t i = 0; i < a->n_warnings && i < s.n_warnings; ++i)
    CHECK(!strcmp(a->warnings[i], s.warnings[i]), "%s: warning %zu differs: '%s' / '%s'", path, i, a->warnings[i],
          s.warnings[i]);
  tsr_soup_free(&s);
}

static void check_gltf_soup(const char *path) {
  tsr_soup s;
  if (!load(path, TSR_LOADER_AUTO, 1, &s)) return;
  check_same_in_process(path, &s);
  double h = sqrt(0.5);
  double root[16], left[16], right[16], wl[16], wr[16];
  trs_matrix((double[]){1, 2, 3}, (double[]){0, 0, 0, 1}, (double[]){1, 1, 1}, root);
  trs_matrix((double[]){-2, 0, 0.5}, (double[]){h, 0, 0, h}, (double[]){2, 2, 2}, left);
  trs_matrix((double[]){3, 0, 0}, (double[]){0, 0, 0, 1}, (double[]){-1, 1, 1}, right);
  mat_mul(root, left, wl);
  mat_mul(root, right, wr);
  CHECK(s.n_meshes == 2, "%s: %zu mesh instances, expected 2", path, s.n_meshes);
  CHECK(s.n_triangles == 4, "%s: %zu triangles, expected 4", path, s.n_triangles);
  for (size_t i = 0; i < s.n_meshes && i < 2; ++i) {
    const tsr_mesh_source *ms = &s.meshes[i];
    int is_left = strstr(ms->name, "Left") != NULL, is_right = strstr(ms->name, "Right") != NULL;
    CHECK(is_left != is_right, "%s: mesh name '%s' names neither instance", path, ms->name);
    CHECK(strstr(ms->name, "Shape") != NULL, "%s: mesh name '%s' lacks the mesh name", path, ms->name);
    CHECK(ms->n_triangles == 2, "%s: instance '%s' has %zu triangles", path, ms->name, ms->n_triangles);
    const double *world = is_left ? wl : wr;
    for (size_t t = 0; t < ms->n_triangles && t < 2; ++t) {
      size_t tt = ms->first_triangle + t;
      CHECK(s.face_index[tt] == t, "%s: '%s' triangle %zu has face index %u", path, ms->name, t, s.face_index[tt]);
      for (int c = 0; c < 3; ++c) {
        /* a mirrored instance has its winding reversed: (a,b,c) -> (a,c,b) */
        int src_corner = is_right && c ? 3 - c : c;
        double p[3] = {gltf_positions[gltf_indices[3 * t + (size_t)src_corner]][0],
                       gltf_positions[gltf_indices[3 * t + (size_t)src_corner]][1],
                       gltf_positions[gltf_indices[3 * t + (size_t)src_corner]][2]},
               q[3];
        transform(world, p, q);
        const double *got = s.positions + 3 * s.triangles[3 * tt + (size_t)c];
        for (int k = 0; k < 3; ++k)
          CHECK(tsr_close(got[k], q[k], 1e-5, 1e-5), "%s: '%s' triangle %zu corner %d axis %d is %g, expected %g", path,
                ms->name, t, c, k, got[k], q[k]);
      }
    }
  }
  tsr_soup_free(&s);
}

static void test_gltf(void) {
  buf bin = {0};
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) put_f32(&bin, gltf_positions[i][k], 0);
  for (int i = 0; i < 6; ++i) put_bytes(&bin, gltf_indices[i], 2, 0);
  /* .gltf with a data URI */
  buf uri = {0}, json = {0};
  buf_printf(&uri, "{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,", bin.len);
  base64(&uri, (const unsigned char *)bin.data, bin.len);
  buf_printf(&uri, "\"}");
  gltf_json(&json, uri.data);
  const char *gltf = tmp_path("scene.gltf");
  write_file(gltf, &json);
  check_gltf_soup(gltf);
  /* .glb: header, JSON chunk (space padded), BIN chunk (zero padded) */
  buf j2 = {0}, glb = {0};
  char buffer_json[64];
  snprintf(buffer_json, sizeof buffer_json, "{\"byteLength\":%zu}", bin.len);
  gltf_json(&j2, buffer_json);
  while (j2.len % 4) buf_add(&j2, " ", 1);
  size_t bin_len = (bin.len + 3) / 4 * 4;
  put_bytes(&glb, 0x46546C67u, 4, 0);
  put_bytes(&glb, 2, 4, 0);
  put_bytes(&glb, 12 + 8 + j2.len + 8 + bin_len, 4, 0);
  put_bytes(&glb, j2.len, 4, 0);
  put_bytes(&glb, 0x4E4F534Au, 4, 0);
  buf_add(&glb, j2.data, j2.len);
  put_bytes(&glb, bin_len, 4, 0);
  put_bytes(&glb, 0x004E4942u, 4, 0);
  buf_add(&glb, bin.data, bin.len);
  while (glb.len % 4) buf_add(&glb, "", 1);
  const char *glb_path = tmp_path("scene.glb");
  write_file(glb_path, &glb);
  check_gltf_soup(glb_path);
  free(bin.data), free(uri.data), free(json.data), free(j2.data), free(glb.data);
}

/* ---- 4: triangulation ----------------------------------------------------------------------- */

static double area2d(const double *xy, size_t n) {
  double a = 0;
  for (size_t i = 0; i < n; ++i) {
    const double *p = xy + 2 * i, *q = xy + 2 * ((i + 1) % n);
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

static int inside_polygon(const double *xy, size_t n, double x, double y) {
  int in = 0;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const double *a = xy + 2 * i, *b = xy + 2 * j;
    if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0]) in = !in;
  }
  return in;
}

/* Places a 2-D polygon in 3-D with a random rotation and offset. */
static void place(const double *xy, size_t n, double *xyz) {
  double R[9], c[3];
  tsr_rng_rotation(&rng, R);
  for (int k = 0; k < 3; ++k) c[k] = tsr_rng_range(&rng, -100, 100);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = c[k] + R[3 * k] * xy[2 * i] + R[3 * k + 1] * xy[2 * i + 1];
}

/* A simple polygon must be tiled exactly: n-2 triangles, all with the polygon's winding,
 * centroids inside, areas summing to the polygon's area. */
static void check_tiling(const char *what, const double *xy, size_t n) {
  double *xyz = malloc(3 * n * sizeof(double));
  uint32_t *out = malloc(3 * (n - 2) * sizeof(uint32_t));
  place(xy, n, xyz);
  tsr_triangulator tr;
  memset(&tr, 0, sizeof tr);
  CHECK(tsr_triangulate(&tr, xyz, NULL, n, out) == 0, "%s: triangulation failed", what);
  double total = 0, polygon = area2d(xy, n);
  size_t bad = 0;
  for (size_t t = 0; t < n - 2; ++t) {
    const uint32_t *c = out + 3 * t;
    if (c[0] >= n || c[1] >= n || c[2] >= n || c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) {
      CHECK(0, "%s: triangle %zu has corners %u %u %u", what, t, c[0], c[1], c[2]);
      ++bad;
      continue;
    }
    double tri[6] = {xy[2 * c[0]], xy[2 * c[0] + 1], xy[2 * c[1]], xy[2 * c[1] + 1], xy[2 * c[2]], xy[2 * c[2] + 1]};
    double a = area2d(tri, 3) * (polygon < 0 ? -1 : 1); /* > 0: same winding as the polygon */
    if (a < -1e-9 * fabs(polygon) && bad++ < 3) CHECK(0, "%s: triangle %zu has the wrong winding (area %g)", what, t, a);
    double cx = (tri[0] + tri[2] + tri[4]) / 3, cy = (tri[1] + tri[3] + tri[5]) / 3;
    if (a > 1e-12 && !inside_polygon(xy, n, cx, cy) && bad++ < 3) CHECK(0, "%s: triangle %zu lies outside", what, t);
    total += a;
  }
  CHECK(tsr_close(total, fabs(polygon), 1e-9, 1e-9), "%s: triangles cover %.17g, polygon area %.17g", what, total,
        fabs(polygon));
  tsr_triangulator_free(&tr);
  free(xyz), free(out);
}

static void test_triangulation(void) {
  tsr_triangulator tr;
  memset(&tr, 0, sizeof tr);
  /* convex polygons give the fan from corner 0 */
  for (int trial = 0; trial < 50; ++trial) {
    size_t n = 4 + rnd(30);
    double xy[2 * 40], xyz[3 * 40];
    uint32_t out[3 * 40];
    double phase = tsr_rng_uniform(&rng), rx = tsr_rng_range(&rng, 0.5, 5), ry = tsr_rng_range(&rng, 0.5, 5);
    for (size_t i = 0; i < n; ++i) {
      double a = 2 * M_PI * ((double)i + phase) / (double)n;
      xy[2 * i] = rx * cos(a), xy[2 * i + 1] = ry * sin(a);
    }
    place(xy, n, xyz);
    tsr_triangulate(&tr, xyz, NULL, n, out);
    int fan = 1;
    for (size_t t = 0; t < n - 2; ++t) fan &= out[3 * t] == 0 && out[3 * t + 1] == t + 1 && out[3 * t + 2] == t + 2;
    CHECK(fan, "convex %zu-gon: not the fan from corner 0 (first triangle %u %u %u)", n, out[0], out[1], out[2]);
    /* clockwise input: still the fan, in the input's winding */
    for (size_t i = 0; i < n / 2; ++i)
      for (int k = 0; k < 2; ++k) {
        double tmp = xy[2 * i + k];
        xy[2 * i + k] = xy[2 * (n - 1 - i) + k], xy[2 * (n - 1 - i) + k] = tmp;
      }
    place(xy, n, xyz);
    tsr_triangulate(&tr, xyz, NULL, n, out);
    fan = 1;
    for (size_t t = 0; t < n - 2; ++t) fan &= out[3 * t] == 0 && out[3 * t + 1] == t + 1 && out[3 * t + 2] == t + 2;
    CHECK(fan, "clockwise convex %zu-gon: not the fan from corner 0", n);
  }
  /* indexed corners */
  {
    double pos[3 * 6] = {9, 9, 9, 0, 0, 0, 9, 9, 9, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    uint32_t corners[4] = {1, 3, 4, 5}, out[6];
    tsr_triangulate(&tr, pos, corners, 4, out);
    CHECK(out[0] == 0 && out[1] == 1 && out[2] == 2 && out[3] == 0 && out[4] == 2 && out[5] == 3,
          "indexed square: got %u %u %u / %u %u %u", out[0], out[1], out[2], out[3], out[4], out[5]);
  }
  /* non-convex: L-shape, star, chevron, comb, random star-shaped polygons */
  static const double L[] = {0, 0, 2, 0, 2, 1, 1, 1, 1, 3, 0, 3};
  check_tiling("L-shape", L, 6);
  static const double L_rot[] = {1, 1, 1, 3, 0, 3, 0, 0, 2, 0, 2, 1}; /* starts at the reflex corner */
  check_tiling("L-shape from its reflex corner", L_rot, 6);
  double star[2 * 10];
  for (int i = 0; i < 10; ++i) {
    double a = M_PI * i / 5, r = i % 2 ? 0.4 : 1.0;
    star[2 * i] = r * cos(a), star[2 * i + 1] = r * sin(a);
  }
  check_tiling("star", star, 10);
  static const double chevron[] = {0, 0, 2, 1, 4, 0, 4, 3, 0, 3};
  check_tiling("chevron", chevron, 5);
  double comb[2 * 42];
  size_t nc = 0;
  for (int i = 0; i < 10; ++i) { /* teeth */
    comb[2 * nc] = 2 * i, comb[2 * nc + 1] = 0, ++nc;
    comb[2 * nc] = 2 * i + 1, comb[2 * nc + 1] = 5, ++nc;
  }
  comb[2 * nc] = 20, comb[2 * nc + 1] = 0, ++nc;
  comb[2 * nc] = 20, comb[2 * nc + 1] = -1, ++nc;
  comb[2 * nc] = 0, comb[2 * nc + 1] = -1, ++nc;
  check_tiling("comb (clockwise)", comb, nc);
  for (int trial = 0; trial < 200; ++trial) {
    size_t n = 4 + rnd(60);
    double *xy = malloc(2 * n * sizeof(double)), *ang = malloc(n * sizeof(double));
    /* jittered angles: every gap is below pi, so the polygon is star-shaped around the
     * origin, hence simple */
    for (size_t i = 0; i < n; ++i) ang[i] = ((double)i + 0.9 * tsr_rng_uniform(&rng)) / (double)n;
    for (size_t i = 0; i < n; ++i) {
      double r = tsr_rng_range(&rng, 0.2, 1.0);
      xy[2 * i] = r * cos(2 * M_PI * ang[i]), xy[2 * i + 1] = r * sin(2 * M_PI * ang[i]);
    }
    char what[64];
    snprintf(what, sizeof what, "random star-shaped %zu-gon", n);
    check_tiling(what, xy, n);
    free(xy), free(ang);
  }
  /* degenerate and self-intersecting input: terminates with n-2 triangles of valid corners */
  {
    double pts[3 * 64];
    uint32_t out[3 * 64];
    for (int trial = 0; trial < 300; ++trial) {
      size_t n = 4 + rnd(60);
      int kind = trial % 4;
      for (size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) {
          double v = tsr_rng_range(&rng, -1, 1);
          if (kind == 0) v = k == 0 ? (double)i : 0;            /* collinear */
          if (kind == 1) v = 1.5;                               /* all the same point */
          if (kind == 2 && k == 2) v = 0;                       /* random planar: self-intersecting */
          if (kind == 3 && i % 3 == 0) v = pts[k];              /* repeated corners */
          pts[3 * i + (size_t)k] = v;
        }
      for (size_t i = 0; i < 3 * (n - 2); ++i) out[i] = UINT32_MAX;
      CHECK(tsr_triangulate(&tr, pts, NULL, n, out) == 0, "degenerate kind %d: failed", kind);
      size_t bad = 0;
      for (size_t i = 0; i < 3 * (n - 2); ++i) bad += out[i] >= n;
      CHECK(bad == 0, "degenerate kind %d, n %zu: %zu invalid corners", kind, n, bad);
    }
    double bowtie[] = {0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0};
    tsr_triangulate(&tr, bowtie, NULL, 4, out);
    CHECK(out[0] < 4 && out[5] < 4, "bow-tie: bad output");
    double nanpts[] = {0, 0, 0, NAN, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, NAN, 0};
    tsr_triangulate(&tr, nanpts, NULL, 5, out);
    CHECK(out[8] < 5, "NaN corners: bad output");
  }
  /* large polygons stay fast: a 200000-gon circle (fan) and a 20000-corner star */
  {
    size_t n = 200000;
    double *xyz = malloc(3 * n * sizeof(double));
    uint32_t *out = malloc(3 * n * sizeof(uint32_t));
    for (size_t i = 0; i < n; ++i) {
      double a = 2 * M_PI * (double)i / (double)n;
      xyz[3 * i] = cos(a), xyz[3 * i + 1] = sin(a), xyz[3 * i + 2] = 0;
    }
    double t0 = (double)clock() / CLOCKS_PER_SEC;
    tsr_triangulate(&tr, xyz, NULL, n, out);
    int fan = 1;
    for (size_t t = 0; t < n - 2; ++t) fan &= out[3 * t] == 0 && out[3 * t + 1] == t + 1;
    CHECK(fan, "200000-gon: not a fan");
    size_t m = 20000;
    for (size_t i = 0; i < m; ++i) {
      double a = 2 * M_PI * (double)i / (double)m, r = i % 2 ? 0.9 : 1.0;
      xyz[3 * i] = r * cos(a), xyz[3 * i + 1] = r * sin(a), xyz[3 * i + 2] = 0;
    }
    tsr_triangulate(&tr, xyz, NULL, m, out);
    double dt = (double)clock() / CLOCKS_PER_SEC - t0;
    CHECK(dt < 20, "large polygons took %.1f s", dt);
    free(xyz), free(out);
  }
  tsr_triangulator_free(&tr);
}

/* Removes the generated files when everything passed (kept for inspection otherwise). */
static void remove_tmpdir(void) {
  const char *dir = tsr_test_tmpdir();
  if (tsr_test_failures) {
    fprintf(stderr, "generated inputs kept in %s\n", dir);
    return;
  }
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) unlink(tmp_path(e->d_name));
  closedir(d);
  rmdir(dir);
}

/* OBJ statements of keywords the format does not have are skipped, as Assimp and Blender skip
 * them: one warning naming the first one's line and counting all, the geometry unchanged; also
 * across the chunks of a parallel parse (a file of many lines, 4 threads). */
static void test_obj_unknown_keywords(void) {
  const char *path = tmp_path("unknown_keywords.obj");
  buf b = {0};
  buf_printf(&b, "# exporter extensions\nv 0 0 0\nv 1 0 0\nv 0 1 0\nfoo bar 1 2\nv 0 0 1\nf 1 2 3\nvc 1 0 0\nf 1 2 4\n");
  write_file(path, &b);
  free(b.data);
  tsr_soup s;
  if (load(path, TSR_LOADER_NATIVE, 1, &s)) {
    CHECK(s.n_triangles == 2 && s.n_vertices == 4, "%s: %zu triangles, %zu vertices", path, s.n_triangles, s.n_vertices);
    CHECK(s.n_warnings == 1 && strstr(s.warnings[0], path) && strstr(s.warnings[0], ":5:") && strstr(s.warnings[0], "'foo'") &&
              strstr(s.warnings[0], "2 statements"),
          "%s: %zu warnings, first '%s'", path, s.n_warnings, s.n_warnings ? s.warnings[0] : "");
  }
  tsr_soup_free(&s);
  /* many chunks: a grid of quads with an unknown statement every 1000 lines, the first at a
   * line drawn by the seed */
  const char *big = tmp_path("unknown_keywords_big.obj");
  size_t n = 300, first = 2 + (size_t)rnd(900), line = 0, unknown = 0;
  buf g = {0};
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j) {
      ++line;
      if (line >= first && (line - first) % 1000 == 0) {
        buf_printf(&g, "xcustom %zu\n", line);
        ++unknown, ++line;
      }
      buf_printf(&g, "v %zu %zu 0\n", i, j);
    }
  for (size_t i = 0; i + 1 < n; ++i)
    for (size_t j = 0; j + 1 < n; ++j)
      buf_printf(&g, "f %zu %zu %zu %zu\n", i * n + j + 1, (i + 1) * n + j + 1, (i + 1) * n + j + 2, i * n + j + 2);
  write_file(big, &g);
  free(g.data);
  char want_line[32], want_count[64];
  snprintf(want_line, sizeof want_line, ":%zu:", first);
  snprintf(want_count, sizeof want_count, "%zu statements", unknown);
  if (load(big, TSR_LOADER_NATIVE, 4, &s)) {
    CHECK(s.n_triangles == 2 * (n - 1) * (n - 1) && s.n_vertices == n * n, "%s: %zu triangles", big, s.n_triangles);
    CHECK(s.n_warnings == 1 && strstr(s.warnings[0], want_line) && strstr(s.warnings[0], want_count),
          "%s: warning '%s', expected line %zu and %zu statements", big, s.n_warnings ? s.warnings[0] : "", first, unknown);
  }
  tsr_soup_free(&s);
}

int main(void) {
  tsr_rng_seed(&rng, tsr_test_seed());
  test_obj_unknown_keywords();
  test_triangulation();
  for (int round = 0; round < 4; ++round) {
    src_mesh m;
    make_mesh(&m);
    test_obj(&m, round);
    test_ply(&m, round);
    test_off(&m, round);
    test_stl(&m, round);
    free_mesh(&m);
  }
  test_big_obj();
  test_gltf();
  test_shared_models();
  remove_tmpdir();
  return tsr_test_finish();
}
