/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Assimp run in a child process, so that a file it cannot survive becomes a one-line error.
 *
 * Why: Assimp (a system library, 5.2 on Debian 12) is not hardened against hostile files. A few
 * minutes of libFuzzer on mutated glTF find dozens of inputs that make it dereference NULL or
 * ask for 64 GiB (bench/RESULTS.md, "Fuzzing"); tessera cannot fix Assimp, and a tool meant for
 * batches of unknown files must not die with the first bad one. So tsr_load_assimp runs in a
 * fork()ed child, which streams the resulting soup back through a pipe; a child that dies (a
 * signal, or the sanitizers' exit status) is reported as "Assimp crashed while reading it".
 *
 * The stream (native byte order, the two ends are one binary): a header of sizes, then the
 * positions, triangles and face indices, then each mesh (file index, first triangle, name) and
 * each warning; or, on an error Assimp reported normally, the status and its message. Every size
 * the parent reads is checked against what it can allocate, and the soup is validated again by
 * tsr_soup_load like any loader's (indices in range, finite coordinates).
 *
 * The child writes with write(2) only and ends with _exit(2): no atexit handler, no stdio
 * buffer of the parent's is flushed twice, and the leak checker does not judge Assimp's
 * half-built scene. Its stderr goes to /dev/null (a sanitizer's report of Assimp's fault is not
 * tessera's message). fork() copies only the calling thread; the child takes no lock but
 * malloc's, which glibc makes safe across fork. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "loaders.h"

enum { STREAM_MAGIC = 0x54535231u /* "TSR1" */ };

typedef struct stream_header {
  uint32_t magic;
  uint32_t status; /* tsr_status of the child's load */
  uint64_t n_vertices, n_triangles, n_meshes, n_warnings, n_polygons, n_skipped_primitives;
  double source_quantum, transform_rigidity;
} stream_header;

/* ---- the child's side ---- */

static int write_all(int fd, const void *data, size_t size) {
  const char *p = data;
  while (size) {
    ssize_t n = write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return -1;
    p += n, size -= (size_t)n;
  }
  return 0;
}

static int write_string(int fd, const char *s) {
  uint64_t len = s ? strlen(s) : 0;
  return write_all(fd, &len, sizeof len) || write_all(fd, s ? s : "", len);
}

static int write_soup(int fd, const tsr_soup *s) {
  stream_header h = {STREAM_MAGIC, TSR_OK, s->n_vertices, s->n_triangles, s->n_meshes, s->n_warnings,
                     s->n_polygons, s->n_skipped_primitives, s->source_quantum, s->transform_rigidity};
  if (write_all(fd, &h, sizeof h) || write_all(fd, s->positions, 3 * s->n_vertices * sizeof *s->positions) ||
      write_all(fd, s->triangles, 3 * s->n_triangles * sizeof *s->triangles) ||
      write_all(fd, s->face_index, s->n_triangles * sizeof *s->face_index))
    return -1;
  for (size_t i = 0; i < s->n_meshes; ++i) {
    uint64_t fields[2] = {s->meshes[i].first_triangle, s->meshes[i].n_triangles};
    if (write_all(fd, fields, sizeof fields) || write_string(fd, s->meshes[i].name)) return -1;
  }
  for (size_t i = 0; i < s->n_warnings; ++i)
    if (write_string(fd, s->warnings[i])) return -1;
  return 0;
}

static void run_child(int fd, const char *path) {
  int devnull = open("/dev/null", O_WRONLY);
  if (devnull >= 0) dup2(devnull, STDERR_FILENO), close(devnull);
  tsr_soup soup;
  tsr_error err = {0};
  tsr_status st = tsr_load_assimp(path, &soup, &err);
  int failed;
  if (st) {
    stream_header h = {STREAM_MAGIC, (uint32_t)st, 0, 0, 0, 0, 0, 0, 0, 0};
    failed = write_all(fd, &h, sizeof h) || write_string(fd, err.message);
  } else {
    failed = write_soup(fd, &soup);
  }
  _exit(failed ? 3 : 0);
}

/* ---- the parent's side ---- */

/* 0 when all `size` bytes were read, -1 on an early end of the stream. */
static int read_all(int fd, void *data, size_t size) {
  char *p = data;
  while (size) {
    ssize_t n = read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return -1;
    p += n, size -= (size_t)n;
  }
  return 0;
}

/* An array of n elements of `elem` bytes read from the stream into a new block; NULL with *oom
 * set when it cannot be allocated, NULL alone when the stream ends early. */
static void *read_array(int fd, uint64_t n, size_t elem, int *oom) {
  if (n == 0) return NULL;
  if (n > SIZE_MAX / elem) {
    *oom = 1;
    return NULL;
  }
  void *p = malloc((size_t)n * elem);
  if (!p) {
    *oom = 1;
    return NULL;
  }
  if (read_all(fd, p, (size_t)n * elem)) {
    free(p);
    return NULL;
  }
  return p;
}

static char *read_string(int fd, int *oom) {
  uint64_t len;
  if (read_all(fd, &len, sizeof len)) return NULL;
  if (len >= SIZE_MAX) {
    *oom = 1;
    return NULL;
  }
  char *s = malloc((size_t)len + 1);
  if (!s) {
    *oom = 1;
    return NULL;
  }
  if (len && read_all(fd, s, (size_t)len)) {
    free(s);
    return NULL;
  }
  s[len] = 0;
  return s;
}

typedef enum read_outcome { READ_SOUP, READ_ERROR, READ_SHORT, READ_OOM } read_outcome;

/* Reads the child's stream into `out` (a single-file soup, still empty) or, for an
 * error the child reported, into `err`. Leaves the pipe drained or abandoned; never blocks on a
 * child that is gone (its end of the pipe closes with it). */
static read_outcome read_result(int fd, tsr_soup *out, tsr_error *err) {
  stream_header h;
  int oom = 0;
  if (read_all(fd, &h, sizeof h) || h.magic != STREAM_MAGIC) return READ_SHORT;
  if (h.status != TSR_OK) {
    char *message = read_string(fd, &oom);
    if (!message) return oom ? READ_OOM : READ_SHORT;
    tsr_error_set(err, (tsr_status)h.status, "%s", message);
    free(message);
    return READ_ERROR;
  }
  if (h.n_vertices > SIZE_MAX / 3 || h.n_triangles > SIZE_MAX / 3) return READ_OOM;
  out->source_quantum = h.source_quantum;
  out->transform_rigidity = h.transform_rigidity;
  out->n_polygons = (size_t)h.n_polygons;
  out->n_skipped_primitives = (size_t)h.n_skipped_primitives;
  if ((h.n_vertices && !(out->positions = read_array(fd, 3 * h.n_vertices, sizeof *out->positions, &oom))) ||
      (h.n_triangles && !(out->triangles = read_array(fd, 3 * h.n_triangles, sizeof *out->triangles, &oom))) ||
      (h.n_triangles && !(out->face_index = read_array(fd, h.n_triangles, sizeof *out->face_index, &oom))))
    return oom ? READ_OOM : READ_SHORT;
  out->n_vertices = (size_t)h.n_vertices;
  out->n_triangles = (size_t)h.n_triangles;
  if (h.n_meshes > h.n_triangles) return READ_SHORT; /* meshes hold at least one triangle each */
  if (h.n_meshes && !(out->meshes = calloc((size_t)h.n_meshes, sizeof *out->meshes))) return READ_OOM;
  for (uint64_t i = 0; i < h.n_meshes; ++i) {
    uint64_t fields[2];
    if (read_all(fd, fields, sizeof fields)) return READ_SHORT;
    tsr_mesh_source *m = &out->meshes[i];
    if (!(m->name = read_string(fd, &oom))) return oom ? READ_OOM : READ_SHORT;
    out->n_meshes = (size_t)i + 1;
    m->file_index = 0;
    m->first_triangle = (size_t)fields[0];
    m->n_triangles = (size_t)fields[1];
    size_t expected = i ? out->meshes[i - 1].first_triangle + out->meshes[i - 1].n_triangles : 0;
    if (m->first_triangle != expected || m->n_triangles == 0 || m->n_triangles > out->n_triangles - expected)
      return READ_SHORT;
  }
  if (out->n_triangles && (!out->n_meshes || out->meshes[out->n_meshes - 1].first_triangle +
                                                     out->meshes[out->n_meshes - 1].n_triangles != out->n_triangles))
    return READ_SHORT;
  if (h.n_warnings && !(out->warnings = calloc((size_t)h.n_warnings, sizeof *out->warnings))) return READ_OOM;
  for (uint64_t i = 0; i < h.n_warnings; ++i) {
    if (!(out->warnings[i] = read_string(fd, &oom))) return oom ? READ_OOM : READ_SHORT;
    out->n_warnings = (size_t)i + 1;
  }
  return READ_SOUP;
}

tsr_status tsr_load_assimp_isolated(const char *path, tsr_soup *out, tsr_error *err) {
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  int fds[2];
  if (pipe(fds)) {
    tsr_soup_free(out);
    return tsr_error_set(err, TSR_ERR_IO, "%s: cannot start the Assimp importer process: pipe: %s", path,
                         strerror(errno));
  }
  pid_t child = fork();
  if (child < 0) {
    int e = errno;
    close(fds[0]), close(fds[1]);
    tsr_soup_free(out);
    return tsr_error_set(err, TSR_ERR_IO, "%s: cannot start the Assimp importer process: fork: %s", path,
                         strerror(e));
  }
  if (child == 0) {
    close(fds[0]);
    run_child(fds[1], path); /* never returns */
  }
  close(fds[1]);
  read_outcome outcome = read_result(fds[0], out, err);
  close(fds[0]); /* a child still writing (the parent gave up) gets EPIPE or SIGPIPE and ends */
  int wstatus = 0;
  pid_t waited;
  do waited = waitpid(child, &wstatus, 0);
  while (waited < 0 && errno == EINTR);
  /* With SIGCHLD ignored by the host program the child is reaped at once (ECHILD): the stream
   * alone then tells whether it finished. */
  int child_ok = waited < 0 ? (outcome == READ_SOUP || outcome == READ_ERROR)
                            : (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
  if (outcome == READ_OOM) {
    tsr_soup_free(out);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  if (child_ok && outcome == READ_SOUP) return TSR_OK;
  tsr_soup_free(out);
  if (child_ok && outcome == READ_ERROR) return err ? err->status : TSR_ERR_FORMAT;
  if (waited >= 0 && WIFSIGNALED(wstatus))
    return tsr_error_set(err, TSR_ERR_FORMAT,
                         "%s: Assimp crashed while reading it (signal %d, %s): the file is malformed or beyond "
                         "what Assimp handles",
                         path, WTERMSIG(wstatus), WTERMSIG(wstatus) == SIGKILL ? "killed, perhaps out of memory"
                                                                                : strsignal(WTERMSIG(wstatus)));
  if (waited >= 0 && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) != 0)
    return tsr_error_set(err, TSR_ERR_FORMAT,
                         "%s: Assimp crashed while reading it (its process exited with status %d): the file is "
                         "malformed or beyond what Assimp handles",
                         path, WEXITSTATUS(wstatus));
  return tsr_error_set(err, TSR_ERR_FORMAT, "%s: the Assimp importer process ended without a result", path);
}
