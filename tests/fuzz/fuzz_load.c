/* SPDX-License-Identifier: GPL-3.0-or-later */
/* libFuzzer harness for the native scene parsers (OBJ, PLY, STL, OFF; Assimp is not fuzzed
 * here). Each input is written to a temporary file under every native extension in turn and
 * loaded through the public tsr_soup_load with the native loader. Beyond the sanitizers'
 * findings, the harness aborts when
 * - a failure's message does not start with the path, spans lines or reports an internal
 *   error, or the status and err->status disagree;
 * - a successful soup breaks its invariants (meshes covering the triangles in order,
 *   indices in range, finite positions);
 * - the OBJ parser cut into small chunks and run on two threads (the parallel path) gives a
 *   different result than the one-chunk parse: same status and message, or the same soup.
 * Seed corpus: tests/fuzz/make_corpus.sh DIR. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "load_common.h"
#include "tessera/soup.h"

static char dir[256];

static void remove_dir(void) { rmdir(dir); }

int LLVMFuzzerInitialize(int *argc, char ***argv) {
  (void)argc, (void)argv;
  struct stat st;
  const char *base = stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) ? "/dev/shm" : "/tmp";
  snprintf(dir, sizeof dir, "%s/tsr_fuzz_XXXXXX", base);
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    abort();
  }
  atexit(remove_dir); /* every input file is unlinked after use, so the folder is empty */
  return 0;
}

static void fail(const char *what, const char *detail) {
  fprintf(stderr, "fuzz_load: %s: %s\n", what, detail);
  abort();
}

static void check_error(const char *path, tsr_status st, const tsr_error *err) {
  if (err->status != st) fail("status and err->status differ", err->message);
  if (strncmp(err->message, path, strlen(path)) != 0) fail("message does not start with the path", err->message);
  if (strchr(err->message, '\n')) fail("message has a newline", err->message);
  /* (quoted input tokens never hold a space, so this cannot come from the input) */
  if (strstr(err->message, ": internal error:")) fail("internal error", err->message);
}

static void check_soup(const tsr_soup *s) {
  size_t next = 0;
  for (size_t m = 0; m < s->n_meshes; ++m) {
    if (s->meshes[m].first_triangle != next || s->meshes[m].n_triangles == 0) fail("meshes", "gap, overlap or empty mesh");
    if (!s->meshes[m].name) fail("meshes", "NULL name");
    next += s->meshes[m].n_triangles;
  }
  if (next != s->n_triangles) fail("meshes", "do not cover the triangles");
  for (size_t i = 0; i < 3 * s->n_triangles; ++i)
    if (s->triangles[i] >= s->n_vertices) fail("triangles", "index out of range");
  for (size_t i = 0; i < 3 * s->n_vertices; ++i)
    if (!(s->positions[i] - s->positions[i] == 0)) fail("positions", "not finite");
}

static int same_soup(const tsr_soup *a, const tsr_soup *b) {
  if (a->n_vertices != b->n_vertices || a->n_triangles != b->n_triangles || a->n_meshes != b->n_meshes ||
      a->n_polygons != b->n_polygons || a->n_skipped_primitives != b->n_skipped_primitives)
    return 0;
  if (a->n_vertices && memcmp(a->positions, b->positions, 3 * a->n_vertices * sizeof(double))) return 0;
  if (a->n_triangles && (memcmp(a->triangles, b->triangles, 3 * a->n_triangles * sizeof(uint32_t)) ||
                         memcmp(a->face_index, b->face_index, a->n_triangles * sizeof(uint32_t))))
    return 0;
  for (size_t m = 0; m < a->n_meshes; ++m)
    if (strcmp(a->meshes[m].name, b->meshes[m].name) || a->meshes[m].first_triangle != b->meshes[m].first_triangle ||
        a->meshes[m].n_triangles != b->meshes[m].n_triangles)
      return 0;
  return 1;
}

/* The chunked OBJ parse must equal the one-chunk parse, success or failure alike. */
static void obj_differential(const char *path, const uint8_t *data, size_t size) {
  tsr_soup one, many;
  tsr_error e1, e2;
  memset(&one, 0, sizeof one), memset(&many, 0, sizeof many);
  memset(&e1, 0, sizeof e1), memset(&e2, 0, sizeof e2);
  size_t chunk = 1 + (size ? data[size / 2] % 48 : 0);
  tsr_status s1 = tsr_load_obj_chunked(path, (const char *)data, size, 1, size + 1, &one, &e1);
  tsr_status s2 = tsr_load_obj_chunked(path, (const char *)data, size, 2, chunk, &many, &e2);
  if (s1 != s2) fail("chunked OBJ parse: status differs", s1 ? e1.message : e2.message);
  if (s1) {
    if (strcmp(e1.message, e2.message)) fail("chunked OBJ parse: message differs", e2.message);
    check_error(path, s1, &e1);
  } else {
    if (!same_soup(&one, &many)) fail("chunked OBJ parse", "soup differs from the one-chunk parse");
    check_soup(&one);
  }
  tsr_soup_free(&one);
  tsr_soup_free(&many);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static const char *const extensions[] = {"obj", "ply", "stl", "off"};
  for (size_t i = 0; i < sizeof extensions / sizeof *extensions; ++i) {
    char path[512];
    snprintf(path, sizeof path, "%s/input.%s", dir, extensions[i]);
    FILE *f = fopen(path, "wb");
    if (!f) fail("cannot write", path);
    if (size && fwrite(data, 1, size, f) != size) fail("cannot write", path);
    fclose(f);
    tsr_soup soup;
    memset(&soup, 0, sizeof soup);
    tsr_error err;
    memset(&err, 0, sizeof err);
    tsr_load_options options = {TSR_LOADER_NATIVE, 1};
    tsr_status st = tsr_soup_load(&soup, path, &options, &err);
    if (st) check_error(path, st, &err);
    else check_soup(&soup);
    tsr_soup_free(&soup);
    unlink(path);
  }
  char path[512];
  snprintf(path, sizeof path, "%s/memory.obj", dir);
  obj_differential(path, data, size);
  return 0;
}
