/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Bad input through the public tsr_soup_load: every failure must come back as the right
 * status with a one-line message that starts with the path and names the line (text
 * formats) or byte offset (binary formats), and must leave the caller's soup untouched.
 * Also: huge header counts are refused before anything is allocated, and a file with ten
 * million degenerate faces loads quickly (degeneracy is the tiles stage's business). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "tessera/soup.h"
#include "util.h"

#if defined(__SANITIZE_ADDRESS__)
#define UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNDER_ASAN 1
#endif
#endif
#ifndef UNDER_ASAN
#define UNDER_ASAN 0
#endif

static tsr_rng rng;
static tsr_soup good; /* holds a valid load; every failing load must leave it as it is */

typedef struct buf {
  char *data;
  size_t len, cap;
} buf;
static void buf_add(buf *b, const void *p, size_t n) {
  if (b->len + n + 1 > b->cap) {
    size_t cap = b->cap ? b->cap : 1024;
    while (cap < b->len + n + 1) cap *= 2;
    b->data = realloc(b->data, cap);
    if (!b->data) abort();
    b->cap = cap;
  }
  memcpy(b->data + b->len, p, n);
  b->len += n;
  b->data[b->len] = '\0';
}
static void buf_printf(buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void buf_printf(buf *b, const char *fmt, ...) {
  char tmp[4096];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  buf_add(b, tmp, (size_t)n);
}
static void put_le(buf *b, uint64_t v, int n) {
  unsigned char x[8];
  for (int i = 0; i < n; ++i) x[i] = (unsigned char)(v >> (8 * i));
  buf_add(b, x, (size_t)n);
}
static void put_f32(buf *b, float f) {
  uint32_t u;
  memcpy(&u, &f, 4);
  put_le(b, u, 4);
}

static const char *path_of(const char *name) {
  static char p[8][512];
  static int next;
  char *s = p[next++ % 8];
  snprintf(s, 512, "%s/%s", tsr_test_tmpdir(), name);
  return s;
}

static void write_bytes(const char *path, const void *data, size_t len) {
  FILE *f = fopen(path, "wb");
  if (!f) {
    fprintf(stderr, "cannot write %s\n", path);
    exit(1);
  }
  if (len) fwrite(data, 1, len, f);
  fclose(f);
}

/* Where the message must point: a line, a byte offset, or only the path. */
enum { AT_PATH = -1, AT_OFFSET = -2, AT_ANY_LINE = -3 };

static void check_message(const char *path, const tsr_error *err, int where, const char *needle) {
  const char *m = err->message;
  size_t n = strlen(path);
  CHECK(strncmp(m, path, n) == 0, "%s: message does not start with the path: '%s'", path, m);
  CHECK(!strchr(m, '\n') && !strchr(m, '\r'), "%s: message has a line break: '%s'", path, m);
  CHECK(strlen(m) > n + 3, "%s: message says nothing: '%s'", path, m);
  if (where >= 1) {
    char prefix[600];
    snprintf(prefix, sizeof prefix, "%s:%d: ", path, where);
    CHECK(strncmp(m, prefix, strlen(prefix)) == 0, "%s: message should start with '%s': '%s'", path, prefix, m);
  } else if (where == AT_OFFSET) {
    char prefix[600];
    snprintf(prefix, sizeof prefix, "%s: offset ", path);
    CHECK(strncmp(m, prefix, strlen(prefix)) == 0, "%s: message should name a byte offset: '%s'", path, m);
  } else if (where == AT_ANY_LINE) {
    const char *p = m + n;
    int ok = *p == ':' && p[1] >= '0' && p[1] <= '9';
    for (p += 1; ok && *p >= '0' && *p <= '9'; ++p) {
    }
    CHECK(ok && *p == ':', "%s: message should name a line: '%s'", path, m);
  }
  if (needle) CHECK(strstr(m, needle) != NULL, "%s: message lacks '%s': '%s'", path, needle, m);
}

/* Loads `path` on top of the good soup and checks the failure. */
static void expect_failure_at(const char *path, tsr_loader loader, int threads, tsr_status want, int where,
                              const char *needle) {
  tsr_load_options opt = {loader, threads, 0};
  tsr_error err;
  memset(&err, 0, sizeof err);
  size_t nv = good.n_vertices, nt = good.n_triangles, nm = good.n_meshes, nf = good.n_files;
  const double *pos = good.positions;
  tsr_status st = tsr_soup_load(&good, path, &opt, &err);
  CHECK(st == want, "%s: status %s, expected %s (%s)", path, tsr_status_name(st), tsr_status_name(want), err.message);
  if (st == TSR_OK) return;
  CHECK(err.status == st, "%s: err.status %s but returned %s", path, tsr_status_name(err.status), tsr_status_name(st));
  check_message(path, &err, where, needle);
  CHECK(good.n_vertices == nv && good.n_triangles == nt && good.n_meshes == nm && good.n_files == nf &&
            good.positions == pos,
        "%s: the soup changed on failure", path);
}

static void expect_failure(const char *name, const void *data, size_t len, tsr_status want, int where,
                           const char *needle) {
  const char *path = path_of(name);
  write_bytes(path, data, len);
  expect_failure_at(path, TSR_LOADER_AUTO, 1, want, where, needle);
  unlink(path);
}

static void expect_text_failure(const char *name, const char *text, tsr_status want, int where, const char *needle) {
  expect_failure(name, text, strlen(text), want, where, needle);
}

/* ---- binary builders -------------------------------------------------------------------- */

/* Binary little-endian PLY: nv vertices (float x y z), faces of three int indices. */
static void ply_binary(buf *b, size_t nv, const float *xyz, size_t nf, const int32_t *idx) {
  buf_printf(b, "ply\nformat binary_little_endian 1.0\nelement vertex %zu\nproperty float x\nproperty float y\n"
                "property float z\nelement face %zu\nproperty list uchar int vertex_indices\nend_header\n",
             nv, nf);
  for (size_t i = 0; i < 3 * nv; ++i) put_f32(b, xyz[i]);
  for (size_t f = 0; f < nf; ++f) {
    put_le(b, 3, 1);
    for (int k = 0; k < 3; ++k) put_le(b, (uint32_t)idx[3 * f + (size_t)k], 4);
  }
}

static void stl_binary(buf *b, uint32_t header_count, size_t n, const float *xyz) {
  char header[80];
  memset(header, 0, sizeof header);
  memcpy(header, "solid binary", 12);
  buf_add(b, header, 80);
  put_le(b, header_count, 4);
  for (size_t t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) put_f32(b, 0);
    for (int k = 0; k < 9; ++k) put_f32(b, xyz[9 * t + (size_t)k]);
    put_le(b, 0, 2);
  }
}

/* ---- cases ------------------------------------------------------------------------------- */

static void test_generic(void) {
  expect_failure_at(path_of("does_not_exist.obj"), TSR_LOADER_AUTO, 1, TSR_ERR_IO, AT_PATH, "cannot open");
  const char *dir = path_of("a_directory.obj");
  mkdir(dir, 0755);
  expect_failure_at(dir, TSR_LOADER_AUTO, 1, TSR_ERR_IO, AT_PATH, NULL);
  rmdir(dir);
  static const char *const exts[] = {"obj", "ply", "stl", "off", "gltf", "glb"};
  for (size_t i = 0; i < sizeof exts / sizeof *exts; ++i) {
    char name[32];
    snprintf(name, sizeof name, "empty.%s", exts[i]);
    expect_failure(name, "", 0, TSR_ERR_EMPTY, AT_PATH, "empty");
  }
  /* content contradicting the extension */
  expect_text_failure("really_ply.obj", "ply\nformat ascii 1.0\nend_header\n", TSR_ERR_FORMAT, AT_PATH, "PLY");
  expect_text_failure("really_off.stl", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", TSR_ERR_FORMAT, AT_PATH, "OFF");
  expect_text_failure("really_obj.ply", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_FORMAT, 1, "not a PLY");
  expect_text_failure("really_obj.off", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_FORMAT, 1, NULL);
  /* the native loader has no glTF parser; broken JSON never reaches Assimp */
  const char *gltf = path_of("broken.gltf");
  write_bytes(gltf, "{\"asset\": {\"version\": \"2.0\"", 27);
  expect_failure_at(gltf, TSR_LOADER_NATIVE, 1, TSR_ERR_UNSUPPORTED, AT_PATH, NULL);
  expect_failure_at(gltf, TSR_LOADER_AUTO, 1, TSR_ERR_FORMAT, AT_PATH, "not a JSON object");
  expect_failure_at(gltf, TSR_LOADER_ASSIMP, 1, TSR_ERR_FORMAT, AT_PATH, "not a JSON object");
  unlink(gltf);
  /* a file named glTF that is not, refused before Assimp, which would try every other importer on
   * it: fuzz_load_gltf's input that Assimp 5.2's ASE parser, claiming it by its token, read past
   * its buffer with (heap-buffer-overflow in strncmp, as .gltf and as .glb) */
  const char ase[] = "s*3dindexarrayexport{ae\0c";
  expect_failure("ase.gltf", ase, sizeof ase - 1, TSR_ERR_FORMAT, AT_PATH, "not a JSON object");
  expect_failure("ase.glb", ase, sizeof ase - 1, TSR_ERR_FORMAT, AT_PATH, "no 'glTF' header");
  expect_text_failure("ase_json.gltf", "{\"*3DSMAX_ASCIIEXPORT\": 200}", TSR_ERR_FORMAT, AT_PATH, "asset.version");
  expect_text_failure("version3.gltf", "{\"asset\": {\"version\": \"3.0\"}}", TSR_ERR_FORMAT, AT_PATH, "asset.version");
  expect_text_failure("array.gltf", "[{\"asset\": {\"version\": \"2.0\"}}]", TSR_ERR_FORMAT, AT_PATH, "not a JSON object");
  expect_text_failure("really_ply.gltf", "ply\nformat ascii 1.0\nend_header\n", TSR_ERR_FORMAT, AT_PATH, "PLY");
  /* .glb: header "glTF", version 2, length; chunk 0 (length, "JSON") */
  const char json[] = "{\"asset\":{\"version\":\"2.0\"}}   ";
  unsigned char glb[12 + 8 + sizeof json - 1];
  memcpy(glb, "glTF\2\0\0\0", 8);
  uint32_t total = (uint32_t)sizeof glb, chunk = (uint32_t)(sizeof json - 1);
  memcpy(glb + 8, &total, 4), memcpy(glb + 12, &chunk, 4), memcpy(glb + 16, "JSON", 4), memcpy(glb + 20, json, chunk);
  glb[4] = 3;
  expect_failure("version3.glb", glb, sizeof glb, TSR_ERR_FORMAT, AT_PATH, "version");
  glb[4] = 2, memcpy(glb + 16, "BIN", 4);
  expect_failure("bin_first.glb", glb, sizeof glb, TSR_ERR_FORMAT, AT_PATH, "not JSON");
  memcpy(glb + 16, "JSON", 4), chunk += 1, memcpy(glb + 12, &chunk, 4);
  expect_failure("long_chunk.glb", glb, sizeof glb, TSR_ERR_FORMAT, AT_PATH, "past the end");
  chunk -= 1, memcpy(glb + 12, &chunk, 4), glb[20] = '[';
  expect_failure("broken_chunk.glb", glb, sizeof glb, TSR_ERR_FORMAT, AT_PATH, "JSON object");
  /* a glTF header with a valid JSON chunk passes the check and reaches Assimp ("GLTF: No scene") */
  glb[20] = '{';
  expect_failure("no_scene.glb", glb, sizeof glb, TSR_ERR_FORMAT, AT_PATH, "Assimp");
  /* binary garbage under every extension */
  for (int round = 0; round < 8; ++round) {
    unsigned char junk[700];
    for (size_t i = 0; i < sizeof junk; ++i) junk[i] = (unsigned char)tsr_rng_next(&rng);
    junk[0] = 0x01; /* no accidental signature */
    expect_failure("junk.obj", junk, sizeof junk, TSR_ERR_FORMAT, AT_ANY_LINE, NULL);
    expect_failure("junk.ply", junk, sizeof junk, TSR_ERR_FORMAT, 1, "not a PLY");
    expect_failure("junk.off", junk, sizeof junk, TSR_ERR_FORMAT, AT_ANY_LINE, NULL);
    /* 700 != 84 + 50 n whatever n the header holds */
    uint32_t n;
    memcpy(&n, junk + 80, 4);
    expect_failure("junk.stl", junk, sizeof junk, (uint64_t)84 + 50ull * n > 700 ? TSR_ERR_TRUNCATED : TSR_ERR_FORMAT,
                   AT_OFFSET, NULL);
  }
}

static void test_obj(void) {
  expect_text_failure("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# c\nf 1 2 4\n", TSR_ERR_RANGE, 6, "out of range");
  expect_text_failure("range_neg.obj", "v 0 0 0\nv 1 0 0\nf -3 1 2\nv 0 1 0\n", TSR_ERR_RANGE, 3, "before the first vertex");
  expect_text_failure("range_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", TSR_ERR_RANGE, 4, "index 0");
  expect_text_failure("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", TSR_ERR_NONFINITE, 3, "vertex 3");
  expect_text_failure("inf.obj", "v 0 0 0\nv 1 -inf 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_NONFINITE, 2, "non-finite");
  expect_text_failure("overflow.obj", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 1e999\r\nf 1 2 3\r\n", TSR_ERR_NONFINITE, 3, NULL);
  expect_text_failure("short_vertex.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_FORMAT, 2, "coordinate");
  expect_text_failure("truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1", TSR_ERR_FORMAT, 3, NULL);
  /* a coordinate is never taken from the next line */
  expect_text_failure("split_vertex.obj", "v\n0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_FORMAT, 1, "0 coordinates");
  expect_text_failure("split_vertex2.obj", "v 0 0 0\nv 1 0\n 0\nv 0 1 0\nf 1 2 3\n", TSR_ERR_FORMAT, 2, "2 coordinates");
  expect_text_failure("bad_number.obj", "v 0 0 0\nv 1 0 0\nv 0 1.5.2 0\nf 1 2 3\n", TSR_ERR_FORMAT, 3, "malformed");
  expect_text_failure("bad_corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", TSR_ERR_FORMAT, 4, "corner");
  /* an unknown keyword is skipped with a warning (test_loaders); one in a file without faces
   * leaves an empty input, an error */
  expect_text_failure("keyword_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nbogus 1 2 3\n", TSR_ERR_EMPTY, AT_PATH, "no triangles");
  const char nul[] = "v 0 0 0\nv 1 0 0\n# fine\nv 0 1\0 0\nf 1 2 3\n";
  expect_failure("nul.obj", nul, sizeof nul - 1, TSR_ERR_FORMAT, 4, "binary");
  const char ctl[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\n# comment with \x01 byte\nf 1 2 3\n";
  expect_failure("control.obj", ctl, sizeof ctl - 1, TSR_ERR_FORMAT, 4, "binary");
  expect_text_failure("no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", TSR_ERR_EMPTY, AT_PATH, "no triangles");
  expect_text_failure("only_lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\np 1\nf 1 2\n", TSR_ERR_EMPTY, AT_PATH,
                      "points/lines");
  /* a continued line keeps the line numbers of the physical lines */
  expect_text_failure("continued.obj", "v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nf 1 2 \\\n 9\n", TSR_ERR_RANGE, 6, NULL);
  /* a keyword ends at a comment or a continuation, as the pass that counts the vertices and
   * triangles reads it (fuzz_load_obj: "\\" then a continuation hid the face from the count,
   * "internal error: face corners miscounted"; "a#b \\" continued the statement for the parse
   * but not for the count, "internal error: chunk miscounted"; "v\\" + newline was no vertex) */
  expect_text_failure("keyword_cont.obj", "\\\\\nf 5 6 7\nv\nv\nv\nv\nv\nv\nv", TSR_ERR_FORMAT, 3, "vertex has 0 coordinates");
  expect_text_failure("keyword_hash.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\na#b \\\nf 1 2 4\n", TSR_ERR_RANGE, 5, "out of range");
  expect_text_failure("vertex_cont.obj", "v 0 0 0\nv 1 0 0\nv\\\n 0 1 0\nf 1 2 4\n", TSR_ERR_RANGE, 5, "file has 3 vertices");

  /* The parallel path (several chunks, two threads) names the right line. */
  buf b = {0};
  size_t bad_line = 0, line = 0;
  for (size_t i = 0; b.len < ((size_t)6 << 20); ++i) {
    buf_printf(&b, "v %zu.25 %zu.5 0.125\n", i, i % 1000);
    ++line;
    if (i >= 3) {
      buf_printf(&b, "f -1 -2 -3\n");
      ++line;
    }
    if (b.len > ((size_t)4 << 20) && !bad_line) {
      buf_printf(&b, "f 1 2 %zu\n", (size_t)1 << 40); /* out of range, deep in the file */
      bad_line = ++line;
    }
  }
  buf_printf(&b, "v 0 0 nan\n"); /* a later error must not win */
  const char *path = path_of("big_bad.obj");
  write_bytes(path, b.data, b.len);
  expect_failure_at(path, TSR_LOADER_AUTO, 2, TSR_ERR_RANGE, (int)bad_line, "out of range");
  expect_failure_at(path, TSR_LOADER_AUTO, 1, TSR_ERR_RANGE, (int)bad_line, "out of range");
  unlink(path);
  free(b.data);
}

static const char *ply_ascii_header =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

static void test_ply(void) {
  char text[2048];
  snprintf(text, sizeof text, "%s0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", ply_ascii_header);
  expect_text_failure("range.ply", text, TSR_ERR_RANGE, 13, "face 0");
  snprintf(text, sizeof text, "%s0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", ply_ascii_header);
  expect_text_failure("negative.ply", text, TSR_ERR_RANGE, 13, "-1");
  snprintf(text, sizeof text, "%s0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", ply_ascii_header);
  expect_text_failure("inf.ply", text, TSR_ERR_NONFINITE, 11, "vertex 1");
  snprintf(text, sizeof text, "%s0 0 0\n1 0 0\n0 1 0\n3 0 1\n", ply_ascii_header);
  expect_text_failure("truncated_ascii.ply", text, TSR_ERR_TRUNCATED, 13, "face 0");
  snprintf(text, sizeof text, "%s0 0 0\n1 0 0\n0 1 x\n3 0 1 2\n", ply_ascii_header);
  expect_text_failure("bad_number.ply", text, TSR_ERR_FORMAT, 12, "malformed");
  expect_text_failure("no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", TSR_ERR_TRUNCATED, 3, "end_header");
  expect_text_failure("no_format.ply", "ply\nelement vertex 0\nend_header\n", TSR_ERR_FORMAT, 1, "format");
  expect_text_failure("bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
                      TSR_ERR_FORMAT, 4, "float128");
  /* an unknown keyword is a comment (with a warning, test_loaders), a malformed element or
   * property line stays an error */
  expect_text_failure("element_no_count.ply", "ply\nformat ascii 1.0\nelement vertex\nend_header\n", TSR_ERR_FORMAT, 3,
                      "element line");
  expect_text_failure("element_bad_count.ply", "ply\nformat ascii 1.0\nelement vertex three\nend_header\n", TSR_ERR_FORMAT, 3,
                      "three");
  expect_text_failure("property_no_name.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n",
                      TSR_ERR_FORMAT, 4, "property line");
  expect_text_failure("keywordless_only.ply", "ply\nformat ascii 1.0\nelemental vertex 1\nend_header\n", TSR_ERR_FORMAT, AT_PATH,
                      "vertex");
  expect_text_failure("list_x.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\n"
                      "property float z\nend_header\n1 0 0 0\n",
                      TSR_ERR_FORMAT, 4, "list");
  expect_text_failure("no_z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
                      TSR_ERR_FORMAT, 3, "'z'");
  expect_text_failure("no_indices.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int corners\nend_header\n0 0 0\n0\n",
                      TSR_ERR_FORMAT, 7, "vertex_indices");
  expect_text_failure("float_indices.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n0\n",
                      TSR_ERR_FORMAT, 8, "integer");
  expect_text_failure("no_faces.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n",
                      TSR_ERR_EMPTY, AT_PATH, "no triangles");
  expect_text_failure("version.ply", "ply\nformat ascii 2.0\nend_header\n", TSR_ERR_UNSUPPORTED, 2, "version");
  /* an ASCII list longer than the file can hold */
  expect_text_failure("long_list.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                      "2000000000 0 1 2\n",
                      TSR_ERR_TRUNCATED, 13, NULL);

  float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  int32_t idx[6] = {0, 1, 2, 2, 1, 7};
  buf b = {0};
  ply_binary(&b, 3, tri, 2, idx);
  expect_failure("range_binary.ply", b.data, b.len, TSR_ERR_RANGE, AT_OFFSET, "face 1");
  size_t full = b.len;
  idx[5] = -5;
  b.len = 0;
  ply_binary(&b, 3, tri, 2, idx);
  expect_failure("negative_binary.ply", b.data, b.len, TSR_ERR_RANGE, AT_OFFSET, "-5");
  idx[5] = 0;
  b.len = 0;
  ply_binary(&b, 3, tri, 2, idx);
  for (size_t cut = 1; cut < 20; cut += 3)
    expect_failure("truncated_binary.ply", b.data, full - cut, TSR_ERR_TRUNCATED, AT_OFFSET, "truncated");
  expect_failure("truncated_vertices.ply", b.data, full - 2 * 13 - 8, TSR_ERR_TRUNCATED, AT_OFFSET, NULL);
  tri[4] = NAN;
  b.len = 0;
  ply_binary(&b, 3, tri, 2, idx);
  expect_failure("nan_binary.ply", b.data, b.len, TSR_ERR_NONFINITE, AT_OFFSET, "vertex 1");
  free(b.data);
}

/* Large binary PLYs take the parallel paths (fixed-size vertex records, all-triangle faces):
 * the error must still name the first bad vertex or face, and a polygon among the triangles
 * must load exactly as on one thread. */
static void test_ply_parallel(void) {
  enum { NV = 70000, NF = 70000 };
  float *xyz = malloc(3 * NV * sizeof(float));
  int32_t *idx = malloc(3 * NF * sizeof(int32_t));
  for (size_t i = 0; i < 3 * NV; ++i) xyz[i] = (float)tsr_rng_range(&rng, -1, 1);
  for (size_t i = 0; i < 3 * NF; ++i) idx[i] = (int32_t)(tsr_rng_next(&rng) % NV);
  size_t bad_vertex = 1000 + tsr_rng_next(&rng) % (NV - 2000);
  buf b = {0};
  xyz[3 * bad_vertex + 1] = NAN, xyz[3 * (NV - 3) + 2] = INFINITY; /* the first one is reported */
  ply_binary(&b, NV, xyz, NF, idx);
  const char *path = path_of("parallel_nan.ply");
  char needle[64];
  snprintf(needle, sizeof needle, "vertex %zu ", bad_vertex);
  write_bytes(path, b.data, b.len);
  expect_failure_at(path, TSR_LOADER_AUTO, 2, TSR_ERR_NONFINITE, AT_OFFSET, needle);
  xyz[3 * bad_vertex + 1] = 0, xyz[3 * (NV - 3) + 2] = 0;
  size_t bad_face = 1000 + tsr_rng_next(&rng) % (NF - 2000);
  idx[3 * bad_face + 2] = NV + 5;
  b.len = 0;
  ply_binary(&b, NV, xyz, NF, idx);
  path = path_of("parallel_range.ply");
  snprintf(needle, sizeof needle, "face %zu ", bad_face);
  write_bytes(path, b.data, b.len);
  expect_failure_at(path, TSR_LOADER_AUTO, 2, TSR_ERR_RANGE, AT_OFFSET, needle);
  idx[3 * bad_face + 2] = 0;
  /* a quad in the middle: the parallel triangle path must give way to the general one */
  size_t quad = 1000 + tsr_rng_next(&rng) % (NF - 2000);
  b.len = 0;
  ply_binary(&b, NV, xyz, NF, idx);
  buf q = {0}; /* face `quad` replaced by a 4-corner record */
  size_t at = b.len - 13 * (size_t)(NF - quad);
  buf_add(&q, b.data, at);
  put_le(&q, 4, 1);
  for (int k = 0; k < 4; ++k) put_le(&q, (uint32_t)(k * 7 + 1), 4);
  buf_add(&q, b.data + at + 13, b.len - at - 13);
  free(b.data);
  b = q;
  path = path_of("parallel_quad.ply");
  write_bytes(path, b.data, b.len);
  tsr_soup one = {0}, two = {0};
  tsr_error e;
  tsr_load_options o1 = {TSR_LOADER_AUTO, 1, 0}, o2 = {TSR_LOADER_AUTO, 2, 0};
  CHECK(tsr_soup_load(&one, path, &o1, &e) == TSR_OK, "%s", e.message);
  CHECK(tsr_soup_load(&two, path, &o2, &e) == TSR_OK, "%s", e.message);
  CHECK(one.n_triangles == NF + 1 && two.n_triangles == NF + 1 && two.n_polygons == 1, "quad file: %zu and %zu triangles",
        one.n_triangles, two.n_triangles);
  if (one.n_triangles == two.n_triangles && one.n_vertices == two.n_vertices) {
    CHECK(!memcmp(one.triangles, two.triangles, 3 * one.n_triangles * sizeof(uint32_t)) &&
              !memcmp(one.face_index, two.face_index, one.n_triangles * sizeof(uint32_t)) &&
              !memcmp(one.positions, two.positions, 3 * one.n_vertices * sizeof(double)),
          "quad file: 1 and 2 threads load different soups");
    CHECK(two.face_index[quad] == quad && two.face_index[quad + 1] == quad && two.face_index[NF] == NF - 1,
          "quad file: face indices around the quad wrong");
  }
  tsr_soup_free(&one), tsr_soup_free(&two);
  free(b.data), free(xyz), free(idx);
}

static void test_stl(void) {
  float tri[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
  buf b = {0};
  stl_binary(&b, 10, 2, tri);
  expect_failure("truncated.stl", b.data, b.len, TSR_ERR_TRUNCATED, AT_OFFSET, "10 triangles");
  b.len = 0;
  stl_binary(&b, 1, 2, tri);
  expect_failure("trailing.stl", b.data, b.len, TSR_ERR_FORMAT, AT_OFFSET, "1 triangles");
  b.len = 0;
  tri[13] = INFINITY;
  stl_binary(&b, 2, 2, tri);
  expect_failure("inf.stl", b.data, b.len, TSR_ERR_NONFINITE, AT_OFFSET, "triangle 1");
  b.len = 0;
  stl_binary(&b, 0, 0, tri);
  expect_failure("zero.stl", b.data, b.len, TSR_ERR_EMPTY, AT_PATH, "no triangles");
  b.len = 0;
  stl_binary(&b, 1000000000u, 0, tri); /* a huge count in a tiny file allocates nothing */
  buf_add(&b, "0123456789abcdef", 16);
  expect_failure("huge.stl", b.data, b.len, TSR_ERR_TRUNCATED, AT_OFFSET, "1000000000 triangles");
  free(b.data);
  expect_text_failure("tiny.stl", "abc", TSR_ERR_TRUNCATED, AT_OFFSET, "too short");
  const char *facet = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  char text[1024];
  snprintf(text, sizeof text, "%sfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n", facet);
  expect_text_failure("truncated_ascii.stl", text, TSR_ERR_TRUNCATED, 12, "truncated");
  snprintf(text, sizeof text, "%sfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex 0 1 0\n", facet);
  expect_text_failure("nan_ascii.stl", text, TSR_ERR_NONFINITE, 12, "non-finite");
  snprintf(text, sizeof text, "%sfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvortex 1 0 0\n", facet);
  expect_text_failure("keyword_ascii.stl", text, TSR_ERR_FORMAT, 12, "vortex");
  expect_text_failure("empty_solid.stl", "solid nothing\nendsolid nothing\n", TSR_ERR_EMPTY, AT_PATH, "no triangles");
}

static void test_off(void) {
  expect_text_failure("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", TSR_ERR_RANGE, 6, "face 0");
  expect_text_failure("negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", TSR_ERR_RANGE, 6, "-1");
  /* fewer bytes than the counts need: refused at the counts line, before allocating */
  expect_text_failure("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", TSR_ERR_TRUNCATED, 2, "truncated");
  expect_text_failure("truncated.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n               \n", TSR_ERR_TRUNCATED, 5,
                      "2 of 3 vertices");
  expect_text_failure("truncated_faces.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", TSR_ERR_TRUNCATED, 6, "1 of 2 faces");
  expect_text_failure("nan.off", "OFF\n3 1 0\n0 0 0\n# c\nnan 0 0\n0 1 0\n3 0 1 2\n", TSR_ERR_NONFINITE, 5, "vertex 1");
  expect_text_failure("w_zero.off", "4OFF\n3 1 0\n0 0 0 1\n1 0 0 0\n0 1 0 1\n3 0 1 2\n", TSR_ERR_NONFINITE, 4, "w = 0");
  expect_text_failure("short_face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", TSR_ERR_FORMAT, 6, NULL);
  expect_text_failure("bad_vertex.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", TSR_ERR_FORMAT, 4, "vertex 1");
  expect_text_failure("binary.off", "OFF BINARY\n\x00\x00\x00\x03", TSR_ERR_UNSUPPORTED, 1, "binary OFF");
  expect_text_failure("ndim.off", "nOFF\n4\n3 1 0\n0 0 0 0\n1 0 0 0\n0 1 0 0\n3 0 1 2\n", TSR_ERR_UNSUPPORTED, 2, "4-dimensional");
  expect_text_failure("no_faces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", TSR_ERR_EMPTY, AT_PATH, "no triangles");
  expect_text_failure("huge.off", "OFF\n1000000000 1000000000 0\n0 0 0\n", TSR_ERR_TRUNCATED, 2, "truncated");
  expect_text_failure("no_counts.off", "OFF\n# nothing\n", TSR_ERR_TRUNCATED, AT_ANY_LINE, "counts");
  expect_text_failure("bad_counts.off", "OFF\n3 x 0\n", TSR_ERR_FORMAT, 2, "face count");
}

/* Header counts far beyond the file size must be refused before allocating: run with the
 * address space limited to 1 GiB, where an allocation sized from such a count fails (and
 * would surface as TSR_ERR_MEMORY instead of the expected status). ASan reserves a huge
 * shadow address space, so the limit is only applied without it. */
static void huge_count_cases(void) {
  expect_text_failure("huge_vertices.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\n"
                      "property double y\nproperty double z\nend_header\n0123456789",
                      TSR_ERR_TRUNCATED, AT_OFFSET, "4000000000");
  expect_text_failure("too_many_vertices.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\nproperty double x\n"
                      "property double y\nproperty double z\nend_header\n0123456789",
                      TSR_ERR_RANGE, 3, "5000000000");
  expect_text_failure("huge_faces.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 2000000000\nproperty list uchar int vertex_indices\nend_header\n"
                      "000000000000000000000000000000000000",
                      TSR_ERR_TRUNCATED, AT_OFFSET, "2000000000");
  expect_text_failure("huge_ascii.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3000000000\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n0 0 0\n",
                      TSR_ERR_TRUNCATED, AT_ANY_LINE, "3000000000");
  expect_text_failure("huge_other.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement blob 4000000000000\nproperty list int int data\nend_header\n"
                      "000000000000000000000000000000000000000000000000",
                      TSR_ERR_TRUNCATED, AT_OFFSET, "blob");
  expect_text_failure("huge.off", "OFF\n4000000000 4000000000 0\n0 0 0\n", TSR_ERR_TRUNCATED, 2, NULL);
  expect_text_failure("huge_faces.off", "OFF\n3 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", TSR_ERR_TRUNCATED, 2, NULL);
}

static void test_huge_counts(void) {
  if (UNDER_ASAN) {
    huge_count_cases();
    return;
  }
  fflush(stdout), fflush(stderr);
  pid_t pid = fork();
  if (pid == 0) {
    struct rlimit lim = {(rlim_t)1 << 30, (rlim_t)1 << 30};
    setrlimit(RLIMIT_AS, &lim);
    huge_count_cases();
    _exit(tsr_test_failures ? 1 : 0);
  }
  int status = 0;
  CHECK(pid > 0 && waitpid(pid, &status, 0) == pid, "fork failed");
  CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "huge-count cases failed under a 1 GiB address-space limit");
}

/* Ten million degenerate faces (0,0,0) on three vertices: loads, and fast (about 0.6 s
 * here, 1.2 s under ASan+UBSan, so the full count is used in every build). */
static void test_many_degenerate_faces(void) {
  size_t n = 10000000;
  const char *path = path_of("degenerate.ply");
  FILE *f = fopen(path, "wb");
  CHECK(f != NULL, "cannot write %s", path);
  if (!f) return;
  fprintf(f, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face %zu\nproperty list uchar int vertex_indices\nend_header\n", n);
  float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  fwrite(v, sizeof v, 1, f);
  enum { PER_BLOCK = 1 << 16 };
  unsigned char *block = calloc(PER_BLOCK, 13);
  for (size_t i = 0; i < PER_BLOCK; ++i) block[13 * i] = 3; /* count 3, indices 0 0 0 */
  for (size_t done = 0; done < n; done += PER_BLOCK) fwrite(block, 13, n - done < PER_BLOCK ? n - done : PER_BLOCK, f);
  free(block);
  fclose(f);
  tsr_soup s;
  memset(&s, 0, sizeof s);
  tsr_error err;
  tsr_load_options opt = {TSR_LOADER_AUTO, 0, 0};
  double t0 = tsr_now();
  tsr_status st = tsr_soup_load(&s, path, &opt, &err);
  double dt = tsr_now() - t0;
  CHECK(st == TSR_OK, "%s: %s", path, st ? err.message : "");
  CHECK(s.n_triangles == n, "%s: %zu triangles, expected %zu", path, s.n_triangles, n);
  CHECK(s.n_vertices == 3, "%s: %zu vertices", path, s.n_vertices);
  if (s.n_triangles == n) CHECK(s.face_index[n - 1] == n - 1 && s.triangles[3 * n - 1] == 0, "%s: last face wrong", path);
  /* a guard against a quadratic path (10^7 faces would take hours), not a speed test: the
   * bound is loose because the machine may be shared (speed is measured in bench/) */
  CHECK(dt < (UNDER_ASAN ? 120 : 60), "%s: loading %zu degenerate faces took %.2f s", path, n, dt);
  printf("%zu degenerate faces loaded in %.2f s\n", n, dt);
  tsr_soup_free(&s);
  unlink(path);
}

/* Files Assimp crashes on (tests/data/assimp_crashers/README.md): Assimp runs in a child process,
 * so each is a one-line format error and the soup is left as it was. Without the child process
 * this test dies with the first of them. */
static void test_assimp_crashers(void) {
  const char *source = getenv("TESSERA_SOURCE_DIR");
  if (!source) {
    printf("TESSERA_SOURCE_DIR unset: the Assimp crashers are not tried\n");
    return;
  }
  static const char *const names[] = {"segv_a.glb", "segv_b.glb", "huge_alloc.glb"};
  for (size_t i = 0; i < sizeof names / sizeof *names; ++i) {
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/data/assimp_crashers/%s", source, names[i]);
    expect_failure_at(path, TSR_LOADER_AUTO, 1, TSR_ERR_FORMAT, AT_PATH, "Assimp");
  }
}

int main(void) {
  tsr_rng_seed(&rng, tsr_test_seed());
  tsr_test_tmpdir(); /* created once, before the fork, so the child writes there too */
  /* first, before any OpenMP team exists (the check forks) */
  test_huge_counts();
  char ok[512];
  snprintf(ok, sizeof ok, "%s", path_of("good.off"));
  write_bytes(ok, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 36);
  tsr_error err;
  tsr_status st = tsr_soup_load(&good, ok, NULL, &err);
  CHECK(st == TSR_OK, "good.off: %s", st ? err.message : "");
  test_generic();
  test_obj();
  test_ply();
  test_ply_parallel();
  test_stl();
  test_off();
  test_many_degenerate_faces();
  test_assimp_crashers();
  tsr_soup_free(&good);
  unlink(ok);
  rmdir(tsr_test_tmpdir());
  return tsr_test_finish();
}
