/* SPDX-License-Identifier: GPL-3.0-or-later */
/* libFuzzer harnesses for the scene loaders, one executable per format from this source:
 *   fuzz_load_obj, fuzz_load_ply, fuzz_load_stl, fuzz_load_off (FUZZ_FORMAT_OBJ ... _OFF): the
 *     input written as input.<ext> and loaded through the public tsr_soup_load with the native
 *     loader;
 *   fuzz_load_gltf (FUZZ_FORMAT_GLTF): written as input.gltf and as input.glb and loaded with
 *     the Assimp loader (Assimp itself is a system library, not instrumented: the coverage the
 *     fuzzer sees is tessera's side of it, host/loaders/load_assimp.c and what follows);
 *   fuzz_load (none defined): every native extension in turn, as before the split.
 * Beyond the sanitizers' findings, the harness aborts when
 * - a failure's message does not start with the path, spans lines or reports an internal
 *   error, or the status and err->status disagree;
 * - a successful soup breaks its invariants (meshes covering the triangles in order,
 *   indices in range, finite positions, finite non-negative precision figures);
 * - (OBJ and fuzz_load) the OBJ parser cut into small chunks and run on two threads (the
 *   parallel path) gives a different result than the one-chunk parse: same status and message,
 *   or the same soup.
 * Seed corpora: tests/fuzz/corpus/<format>/ (docs/fuzzing.md). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "load_common.h"
#include "tessera/soup.h"

#if defined(FUZZ_FORMAT_OBJ)
#define FUZZ_NAME "fuzz_load_obj"
static const char *const extensions[] = {"obj"};
#define OBJ_DIFFERENTIAL 1
#elif defined(FUZZ_FORMAT_PLY)
#define FUZZ_NAME "fuzz_load_ply"
static const char *const extensions[] = {"ply"};
#elif defined(FUZZ_FORMAT_STL)
#define FUZZ_NAME "fuzz_load_stl"
static const char *const extensions[] = {"stl"};
#elif defined(FUZZ_FORMAT_OFF)
#define FUZZ_NAME "fuzz_load_off"
static const char *const extensions[] = {"off"};
#elif defined(FUZZ_FORMAT_GLTF)
#define FUZZ_NAME "fuzz_load_gltf"
static const char *const extensions[] = {"gltf", "glb"};
#define FUZZ_LOADER TSR_LOADER_ASSIMP
#else
#define FUZZ_NAME "fuzz_load"
static const char *const extensions[] = {"obj", "ply", "stl", "off"};
#define OBJ_DIFFERENTIAL 1
#endif
#ifndef FUZZ_LOADER
#define FUZZ_LOADER TSR_LOADER_NATIVE
#endif

#include "fuzz_common.h"

static char dir[256];

static void remove_dir(void) { rmdir(dir); }

int LLVMFuzzerInitialize(int *argc, char ***argv) {
  (void)argc, (void)argv;
  fuzz_make_dir(dir, sizeof dir);
  atexit(remove_dir); /* every input file is unlinked after use, so the folder is empty */
  return 0;
}

static void check_error(const char *path, tsr_status st, const tsr_error *err) {
  if (err->status != st) fuzz_fail("status and err->status differ", err->message);
  if (strncmp(err->message, path, strlen(path)) != 0) fuzz_fail("message does not start with the path", err->message);
  if (strchr(err->message, '\n')) fuzz_fail("message has a newline", err->message);
  /* (quoted input tokens never hold a space, so this cannot come from the input) */
  if (strstr(err->message, ": internal error:")) fuzz_fail("internal error", err->message);
}

static void check_soup(const tsr_soup *s) {
  size_t next = 0;
  for (size_t m = 0; m < s->n_meshes; ++m) {
    if (s->meshes[m].first_triangle != next || s->meshes[m].n_triangles == 0) fuzz_fail("meshes", "gap, overlap or empty mesh");
    if (!s->meshes[m].name) fuzz_fail("meshes", "NULL name");
    if (s->meshes[m].file_index >= s->n_files) fuzz_fail("meshes", "file index out of range");
    next += s->meshes[m].n_triangles;
  }
  if (next != s->n_triangles) fuzz_fail("meshes", "do not cover the triangles");
  for (size_t i = 0; i < 3 * s->n_triangles; ++i)
    if (s->triangles[i] >= s->n_vertices) fuzz_fail("triangles", "index out of range");
  for (size_t i = 0; i < 3 * s->n_vertices; ++i)
    if (!(s->positions[i] - s->positions[i] == 0)) fuzz_fail("positions", "not finite");
  /* the precision figures feed the tolerances (cli_instancing_tolerances): never NaN or infinite */
  if (!(s->source_quantum >= 0 && isfinite(s->source_quantum))) fuzz_fail("source_quantum", "negative or not finite");
  if (!(s->transform_rigidity >= 0 && isfinite(s->transform_rigidity))) fuzz_fail("transform_rigidity", "negative or not finite");
  for (size_t i = 0; i < s->n_warnings; ++i)
    if (!s->warnings[i] || strchr(s->warnings[i], '\n')) fuzz_fail("warnings", "NULL or more than one line");
}

#ifdef OBJ_DIFFERENTIAL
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
  if (s1 != s2) fuzz_fail("chunked OBJ parse: status differs", s1 ? e1.message : e2.message);
  if (s1) {
    if (strcmp(e1.message, e2.message)) fuzz_fail("chunked OBJ parse: message differs", e2.message);
    check_error(path, s1, &e1);
  } else {
    if (!same_soup(&one, &many)) fuzz_fail("chunked OBJ parse", "soup differs from the one-chunk parse");
    check_soup(&one);
  }
  tsr_soup_free(&one);
  tsr_soup_free(&many);
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  for (size_t i = 0; i < sizeof extensions / sizeof *extensions; ++i) {
    char path[512];
    snprintf(path, sizeof path, "%s/input.%s", dir, extensions[i]);
    FILE *f = fopen(path, "wb");
    if (!f) fuzz_fail("cannot write", path);
    if (size && fwrite(data, 1, size, f) != size) fuzz_fail("cannot write", path);
    fclose(f);
    tsr_soup soup;
    memset(&soup, 0, sizeof soup);
    tsr_error err;
    memset(&err, 0, sizeof err);
    /* Assimp in process, so that its faults stay findings and the code after it is covered;
     * TESSERA_FUZZ_ISOLATED=1 replays an input through the child process users get instead
     * (scripts/fuzz-long.sh does so for every finding put down to Assimp: it must end in a
     * clean error) */
    static int isolated = -1;
    if (isolated < 0) isolated = getenv("TESSERA_FUZZ_ISOLATED") && !strcmp(getenv("TESSERA_FUZZ_ISOLATED"), "1");
    tsr_load_options options = {FUZZ_LOADER, 1, !isolated};
    tsr_status st = tsr_soup_load(&soup, path, &options, &err);
    if (st) check_error(path, st, &err);
    else check_soup(&soup);
    tsr_soup_free(&soup);
    unlink(path);
  }
#ifdef OBJ_DIFFERENTIAL
  char path[512];
  snprintf(path, sizeof path, "%s/memory.obj", dir);
  obj_differential(path, data, size);
#endif
  return 0;
}
