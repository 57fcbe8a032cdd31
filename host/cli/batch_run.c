/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera batch`: one input. The input's bytes are checksummed; when
 * OUTDIR/NAME/.tessera-batch.json records the same path, size, checksum, tessera version and
 * result-changing options, and the outputs are all there, the input is skipped and its earlier
 * record reused. Otherwise `tessera analyze PATH -o OUTDIR/NAME OPTIONS --quiet` runs in a child
 * process (posix_spawn of this executable), so a crash or an out-of-memory kill of one input ends
 * only that child: its status, its last line on stderr and its peak memory (wait4's ru_maxrss)
 * become the record. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "atomic_file.h"
#include "batch.h"
#include "tessera/tessera.h"
#include "util.h"

extern char **environ;

static const char *const OUTPUT_FILES[] = {"report.json", "scene.x3d", "flat.x3d", "scene.glb", "flat.glb"};
#define RECORD_FILE ".tessera-batch.json"

static void set_item(cJSON *o, const char *key, cJSON *v) {
  if (!v) return;
  if (cJSON_GetObjectItemCaseSensitive(o, key)) cJSON_ReplaceItemInObjectCaseSensitive(o, key, v);
  else cJSON_AddItemToObject(o, key, v);
}
static void set_number(cJSON *o, const char *key, double v) { set_item(o, key, cJSON_CreateNumber(v)); }
static void set_string(cJSON *o, const char *key, const char *s) { set_item(o, key, s ? cJSON_CreateString(s) : cJSON_CreateNull()); }

void batch_record_status(cJSON *record, const char *status, const char *error) {
  set_string(record, "status", status);
  set_string(record, "error", error);
}

/* Every key of a record, in the order of the schema, null until known. */
static cJSON *new_record(const batch_context *ctx, const batch_input *input) {
  cJSON *r = cJSON_CreateObject();
  if (!r) return NULL;
  cJSON_AddStringToObject(r, "input", input->given);
  cJSON_AddStringToObject(r, "path", input->path);
  cJSON_AddStringToObject(r, "name", input->name);
  static const char *const null_keys[] = {"status", "error", "bytes", "checksum", "mtime", "triangles", "tiles",
                                          "classes", "stored_meshes", "patterns", "compression", "timing_s",
                                          "wall_s", "peak_memory_bytes"};
  for (size_t i = 0; i < sizeof null_keys / sizeof *null_keys; ++i) cJSON_AddNullToObject(r, null_keys[i]);
  cJSON_AddNumberToObject(r, "rank", ctx->rank);
  return r;
}

static char *path_in(const char *a, const char *b, const char *c) {
  size_t n = strlen(a) + strlen(b) + (c ? strlen(c) : 0) + 3;
  char *p = malloc(n);
  if (p) snprintf(p, n, c ? "%s/%s/%s" : "%s/%s", a, b, c ? c : "");
  return p;
}

static cJSON *read_json(const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  char *buf = NULL;
  size_t n = 0, cap = 0;
  for (;;) {
    if (cap - n < 65536) {
      size_t nc = cap ? 2 * cap : 1 << 20;
      char *b = realloc(buf, nc);
      if (!b) {
        free(buf);
        fclose(fp);
        return NULL;
      }
      buf = b, cap = nc;
    }
    size_t r = fread(buf + n, 1, cap - n, fp);
    n += r;
    if (r == 0) break;
  }
  fclose(fp);
  cJSON *j = buf ? cJSON_ParseWithLength(buf, n) : NULL;
  free(buf);
  return j;
}

static void format_checksum(uint64_t sum, char out[32]) { snprintf(out, 32, "fnv1a64x4:%016llx", (unsigned long long)sum); }

static void format_mtime(const struct timespec *t, char out[48]) {
  struct tm tm;
  time_t s = t->tv_sec;
  gmtime_r(&s, &tm);
  size_t k = strftime(out, 48, "%Y-%m-%dT%H:%M:%S", &tm);
  snprintf(out + k, 48 - k, ".%09ldZ", (long)t->tv_nsec);
}

static int outputs_present(const batch_context *ctx, const batch_input *input) {
  for (size_t i = 0; i < sizeof OUTPUT_FILES / sizeof *OUTPUT_FILES; ++i) {
    char *p = path_in(ctx->outdir, input->name, OUTPUT_FILES[i]);
    int ok = p && access(p, F_OK) == 0;
    free(p);
    if (!ok) return 0;
  }
  return 1;
}

/* The earlier record of an unchanged input (a copy, status "skipped"), or NULL. */
static cJSON *earlier_record(const batch_context *ctx, const batch_input *input, const char *checksum, int64_t bytes) {
  char *p = path_in(ctx->outdir, input->name, RECORD_FILE);
  if (!p) return NULL;
  cJSON *saved = read_json(p);
  cJSON *result = NULL;
  if (saved) {
    const cJSON *path = cJSON_GetObjectItemCaseSensitive(saved, "path");
    const cJSON *size = cJSON_GetObjectItemCaseSensitive(saved, "bytes");
    const cJSON *sum = cJSON_GetObjectItemCaseSensitive(saved, "checksum");
    const cJSON *version = cJSON_GetObjectItemCaseSensitive(saved, "tessera_version");
    const cJSON *options = cJSON_GetObjectItemCaseSensitive(saved, "options");
    const cJSON *rec = cJSON_GetObjectItemCaseSensitive(saved, "record");
    int same = cJSON_IsString(path) && !strcmp(path->valuestring, input->path) && cJSON_IsNumber(size) &&
               size->valuedouble == (double)bytes && cJSON_IsString(sum) && !strcmp(sum->valuestring, checksum) &&
               cJSON_IsString(version) && !strcmp(version->valuestring, TESSERA_VERSION_STRING) && options &&
               cJSON_Compare(options, ctx->record_options, 1) && cJSON_IsObject(rec) && outputs_present(ctx, input);
    if (same) result = cJSON_Duplicate(rec, 1);
    else unlink(p); /* stale: the input, the options or the outputs changed */
    cJSON_Delete(saved);
  }
  free(p);
  if (result) {
    batch_record_status(result, "skipped", NULL);
    set_number(result, "rank", ctx->rank);
  }
  return result;
}

int batch_start(const batch_context *ctx, const batch_input *input, size_t index, batch_child *child, cJSON **record) {
  memset(child, 0, sizeof *child);
  child->pid = -1;
  child->err_fd = -1;
  child->index = index;
  cJSON *r = new_record(ctx, input);
  if (!r) return -1;
  *record = r;
  if (input->error) {
    batch_record_status(r, "failed", input->error);
    return 0;
  }
  int e = batch_checksum_file(input->path, &child->checksum, &child->bytes, &child->mtime);
  if (e) {
    char msg[4400];
    snprintf(msg, sizeof msg, "%s: %s", input->path, strerror(e));
    batch_record_status(r, "failed", msg);
    return 0;
  }
  char sum[32], mtime[48];
  format_checksum(child->checksum, sum);
  format_mtime(&child->mtime, mtime);
  set_number(r, "bytes", (double)child->bytes);
  set_string(r, "checksum", sum);
  set_string(r, "mtime", mtime);
  cJSON *earlier = earlier_record(ctx, input, sum, child->bytes);
  if (earlier) {
    cJSON_Delete(r);
    *record = earlier;
    return 0;
  }
  /* the child: analyze PATH -o OUTDIR/NAME OPTIONS... [--threads T] --quiet */
  char *dir = path_in(ctx->outdir, input->name, NULL);
  char threads[16];
  snprintf(threads, sizeof threads, "%d", ctx->child_threads);
  size_t argc = 0;
  char **argv = malloc((size_t)(ctx->n_forward + 10) * sizeof *argv);
  if (!dir || !argv) {
    free(dir), free(argv);
    batch_record_status(r, "failed", "out of memory");
    return 0;
  }
  argv[argc++] = (char *)ctx->exe;
  argv[argc++] = "analyze";
  argv[argc++] = input->path;
  argv[argc++] = "-o";
  argv[argc++] = dir;
  for (int i = 0; i < ctx->n_forward; ++i) argv[argc++] = ctx->forward[i];
  if (ctx->child_threads > 0) argv[argc++] = "--threads", argv[argc++] = threads;
  argv[argc++] = "--quiet";
  argv[argc] = NULL;
  if (ctx->verbose) {
    fprintf(stderr, "tessera: batch: rank %d runs", ctx->rank);
    for (size_t i = 0; i < argc; ++i) fprintf(stderr, " %s", argv[i]);
    fputc('\n', stderr);
  }
  child->err_fd = memfd_create("tessera-batch-stderr", MFD_CLOEXEC);
  if (child->err_fd < 0) {
    FILE *t = tmpfile();
    child->err_fd = t ? fcntl(fileno(t), F_DUPFD_CLOEXEC, 3) : -1;
    if (t) fclose(t);
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  if (child->err_fd >= 0) posix_spawn_file_actions_adddup2(&fa, child->err_fd, 2);
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
  posix_spawn_file_actions_addclosefrom_np(&fa, 3); /* nothing of ours (MPI sockets, other children's files) leaks */
#endif
  child->t0 = tsr_now();
  int se = posix_spawn(&child->pid, ctx->exe, &fa, NULL, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  free(argv);
  free(dir);
  if (se) {
    char msg[512];
    snprintf(msg, sizeof msg, "%s: cannot start tessera analyze: %s", input->path, strerror(se));
    batch_record_status(r, "failed", msg);
    if (child->err_fd >= 0) close(child->err_fd);
    child->err_fd = -1;
    child->pid = -1;
    return 0;
  }
  child->record = r;
  *record = NULL;
  return 1;
}

/* The last non-empty line the child wrote on stderr, without the "tessera: " prefix. */
static void last_line(int fd, char *out, size_t cap) {
  out[0] = 0;
  if (fd < 0) return;
  off_t size = lseek(fd, 0, SEEK_END);
  if (size <= 0) return;
  char buf[8192];
  off_t from = size > (off_t)sizeof buf - 1 ? size - (off_t)(sizeof buf - 1) : 0;
  ssize_t n = pread(fd, buf, (size_t)(size - from), from);
  if (n <= 0) return;
  buf[n] = 0;
  for (ssize_t i = 0; i < n; ++i)
    if (buf[i] == 0) buf[i] = ' ';
  while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r' || buf[n - 1] == ' ')) buf[--n] = 0;
  char *s = strrchr(buf, '\n');
  s = s ? s + 1 : buf;
  if (!strncmp(s, "tessera: ", 9)) s += 9;
  size_t len = strlen(s) < cap - 1 ? strlen(s) : cap - 1; /* a very long message is cut */
  memcpy(out, s, len);
  out[len] = 0;
}

static const cJSON *item(const cJSON *o, const char *a, const char *b) {
  const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, a);
  return b ? cJSON_GetObjectItemCaseSensitive(x, b) : x;
}

static void copy_number(cJSON *r, const char *key, const cJSON *v) {
  if (cJSON_IsNumber(v)) set_number(r, key, v->valuedouble);
}

/* The figures of OUTDIR/NAME/report.json into the record: 0, or -1 when it cannot be read. */
static int read_report(const batch_context *ctx, const batch_input *input, cJSON *r) {
  char *p = path_in(ctx->outdir, input->name, "report.json");
  cJSON *rep = p ? read_json(p) : NULL;
  free(p);
  if (!cJSON_IsObject(rep)) {
    cJSON_Delete(rep);
    return -1;
  }
  copy_number(r, "triangles", item(rep, "input", "triangles"));
  copy_number(r, "tiles", item(rep, "figures", "tiles"));
  copy_number(r, "classes", item(rep, "figures", "classes"));
  copy_number(r, "stored_meshes", item(rep, "figures", "stored_meshes"));
  /* patterns: a "patterns" list or count in the report, when analyze writes one */
  const cJSON *pat = item(rep, "patterns", NULL);
  if (!pat) pat = item(rep, "figures", "patterns");
  if (cJSON_IsArray(pat)) set_number(r, "patterns", cJSON_GetArraySize(pat));
  else copy_number(r, "patterns", pat);
  cJSON *c = cJSON_CreateObject();
  const cJSON *tc = item(rep, "figures", "triangle_compression");
  const cJSON *x3d = item(item(rep, "figures", "x3d"), "ratio", NULL);
  const cJSON *glb = item(item(rep, "figures", "glb"), "ratio", NULL);
  cJSON_AddItemToObject(c, "triangles", cJSON_IsNumber(tc) ? cJSON_CreateNumber(tc->valuedouble) : cJSON_CreateNull());
  cJSON_AddItemToObject(c, "x3d", cJSON_IsNumber(x3d) ? cJSON_CreateNumber(x3d->valuedouble) : cJSON_CreateNull());
  cJSON_AddItemToObject(c, "glb", cJSON_IsNumber(glb) ? cJSON_CreateNumber(glb->valuedouble) : cJSON_CreateNull());
  set_item(r, "compression", c);
  const cJSON *t = item(rep, "timing_s", NULL);
  if (cJSON_IsObject(t)) set_item(r, "timing_s", cJSON_Duplicate(t, 1));
  cJSON_Delete(rep);
  return 0;
}

static void write_record_file(const batch_context *ctx, const batch_input *input, const batch_child *child, const cJSON *r) {
  char *p = path_in(ctx->outdir, input->name, RECORD_FILE);
  cJSON *saved = cJSON_CreateObject();
  char sum[32], mtime[48];
  format_checksum(child->checksum, sum);
  format_mtime(&child->mtime, mtime);
  cJSON_AddStringToObject(saved, "format", "tessera.batch-record");
  cJSON_AddNumberToObject(saved, "format_version", 1);
  cJSON_AddStringToObject(saved, "tessera_version", TESSERA_VERSION_STRING);
  cJSON_AddStringToObject(saved, "path", input->path);
  cJSON_AddNumberToObject(saved, "bytes", (double)child->bytes);
  cJSON_AddStringToObject(saved, "mtime", mtime);
  cJSON_AddStringToObject(saved, "checksum", sum);
  cJSON_AddItemToObject(saved, "options", cJSON_Duplicate(ctx->record_options, 1));
  cJSON_AddItemToObject(saved, "record", cJSON_Duplicate(r, 1));
  char *text = cJSON_Print(saved);
  cJSON_Delete(saved);
  tsr_atomic_file af;
  tsr_error e;
  /* without the record the input simply runs again next time: a warning, not a failure */
  if (!p || !text || tsr_atomic_open(&af, p, &e)) {
    fprintf(stderr, "tessera: batch: %s: cannot write the resume record\n", p ? p : input->name);
  } else {
    fputs(text, af.fp);
    fputc('\n', af.fp);
    if (tsr_atomic_commit(&af, &e)) fprintf(stderr, "tessera: batch: %s\n", e.message);
  }
  free(text);
  free(p);
}

/* Resident memory of a running process in bytes (/proc/PID/statm), or -1 when unknown. Resident,
 * not virtual: a sanitizer build reserves terabytes of address space it never touches. */
static double resident_bytes(pid_t pid) {
  char path[64];
  snprintf(path, sizeof path, "/proc/%d/statm", (int)pid);
  FILE *fp = fopen(path, "r");
  if (!fp) return -1;
  unsigned long long size = 0, resident = 0;
  int ok = fscanf(fp, "%llu %llu", &size, &resident) == 2;
  fclose(fp);
  return ok ? (double)resident * (double)sysconf(_SC_PAGESIZE) : -1;
}

/* What a child killed by a signal left: analyze writes into OUTDIR/NAME/.tessera-tmp-PID and
 * moves the files into place only when all are complete, so a killed one leaves that folder
 * (flat: analyze writes no subfolders there). Removed, so that no partial output remains. */
static void remove_partial_output(const batch_context *ctx, const batch_input *input, pid_t pid) {
  char dir[4096];
  if (snprintf(dir, sizeof dir, "%s/%s/.tessera-tmp-%d", ctx->outdir, input->name, (int)pid) >= (int)sizeof dir) return;
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  char file[4400];
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && snprintf(file, sizeof file, "%s/%s", dir, e->d_name) < (int)sizeof file)
      unlink(file);
  closedir(d);
  rmdir(dir);
}

/* The limits of a running child: kills it (once) when it is over --timeout or --max-memory. */
static void enforce_limits(const batch_context *ctx, batch_child *child) {
  if (child->stopped[0]) return;
  double ran = tsr_now() - child->t0, rss = ctx->max_memory > 0 ? resident_bytes(child->pid) : -1;
  if (ctx->timeout_s > 0 && ran > ctx->timeout_s)
    snprintf(child->stopped, sizeof child->stopped, "timeout: stopped after %.1f s (--timeout %g)", ran, ctx->timeout_s);
  else if (ctx->max_memory > 0 && rss > ctx->max_memory)
    snprintf(child->stopped, sizeof child->stopped, "memory: stopped at %.0f MB resident (--max-memory %.0f)", rss / 1048576.0,
             ctx->max_memory);
  if (child->stopped[0]) kill(child->pid, SIGKILL);
}

int batch_child_poll(const batch_context *ctx, const batch_input *input, batch_child *child, int block, cJSON **record) {
  int status = 0;
  struct rusage ru;
  memset(&ru, 0, sizeof ru);
  pid_t w = wait4(child->pid, &status, block ? 0 : WNOHANG, &ru);
  if (w == 0) enforce_limits(ctx, child);
  if (w == 0 || (w < 0 && errno == EINTR)) return 0;
  cJSON *r = child->record;
  child->record = NULL;
  set_number(r, "wall_s", tsr_now() - child->t0);
  if (w > 0 && WIFSIGNALED(status)) remove_partial_output(ctx, input, child->pid);
  char line[2048], msg[2600];
  last_line(child->err_fd, line, sizeof line);
  if (child->err_fd >= 0) close(child->err_fd);
  child->err_fd = -1;
  child->pid = -1;
  if (w < 0) {
    snprintf(msg, sizeof msg, "%s: lost the analyze process: %s", input->path, strerror(errno));
    batch_record_status(r, "failed", msg);
  } else {
    set_number(r, "peak_memory_bytes", (double)ru.ru_maxrss * 1024.0);
    if (child->stopped[0]) { /* batch's own limit, whatever the child managed to do before */
      snprintf(msg, sizeof msg, "%s: %s", input->path, child->stopped);
      batch_record_status(r, "failed", msg);
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      if (read_report(ctx, input, r) == 0) {
        batch_record_status(r, "ok", NULL);
        write_record_file(ctx, input, child, r);
      } else {
        snprintf(msg, sizeof msg, "%s: analyze succeeded but %s/%s/report.json cannot be read", input->path, ctx->outdir,
                 input->name);
        batch_record_status(r, "failed", msg);
      }
    } else if (WIFEXITED(status)) {
      if (line[0]) batch_record_status(r, "failed", line);
      else {
        snprintf(msg, sizeof msg, "%s: analyze exited with status %d", input->path, WEXITSTATUS(status));
        batch_record_status(r, "failed", msg);
      }
    } else {
      int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
      snprintf(msg, sizeof msg, "%s: analyze was killed by signal %d (%s)%s%s%s", input->path, sig, strsignal(sig),
               sig == SIGKILL ? ", perhaps out of memory" : "", line[0] ? "; its last message: " : "", line);
      batch_record_status(r, "failed", msg);
    }
  }
  *record = r;
  return 1;
}
