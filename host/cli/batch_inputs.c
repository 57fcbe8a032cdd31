/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera batch`: which files a batch runs on, the name of each one's output folder, and the
 * checksum that tells an unchanged input from a changed one.
 * Directories are walked in byte order of their entries' names, so the same tree always gives the
 * same inputs in the same order; a folder is never entered twice (device + inode of the folders on
 * the walk's stack), so symbolic-link loops end. */
#include <dirent.h>
#include <endian.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "batch.h"

/* ---- checksum ------------------------------------------------------------------------------ */
static const uint64_t FNV_OFFSET = 0xcbf29ce484222325ull, FNV_PRIME = 0x100000001b3ull;

void batch_hash_init(batch_hasher *h) {
  memset(h, 0, sizeof *h);
  for (int i = 0; i < 4; ++i) h->lane[i] = FNV_OFFSET + (uint64_t)i; /* distinct lanes: swapped words differ */
}

static void hash_block(uint64_t lane[4], const unsigned char *p) {
  for (int i = 0; i < 4; ++i) {
    uint64_t w;
    memcpy(&w, p + 8 * i, 8);
    lane[i] = (lane[i] ^ le64toh(w)) * FNV_PRIME;
  }
}

void batch_hash_update(batch_hasher *h, const void *data, size_t n) {
  const unsigned char *p = data;
  h->length += n;
  if (h->n_tail) {
    size_t take = 32 - h->n_tail < n ? 32 - h->n_tail : n;
    memcpy(h->tail + h->n_tail, p, take);
    h->n_tail += take, p += take, n -= take;
    if (h->n_tail < 32) return;
    hash_block(h->lane, h->tail);
    h->n_tail = 0;
  }
  for (; n >= 32; p += 32, n -= 32) hash_block(h->lane, p);
  memcpy(h->tail, p, n);
  h->n_tail = n;
}

uint64_t batch_hash_final(const batch_hasher *h) {
  uint64_t x = FNV_OFFSET;
  for (int i = 0; i < 4; ++i) x = (x ^ h->lane[i]) * FNV_PRIME;
  for (size_t i = 0; i < h->n_tail; ++i) x = (x ^ h->tail[i]) * FNV_PRIME;
  x = (x ^ h->length) * FNV_PRIME;
  /* avalanche (each step invertible), so nearby inputs give unrelated checksums */
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}

uint64_t batch_checksum_bytes(const void *data, size_t n) {
  batch_hasher h;
  batch_hash_init(&h);
  batch_hash_update(&h, data, n);
  return batch_hash_final(&h);
}

int batch_checksum_file(const char *path, uint64_t *sum, int64_t *bytes, struct timespec *mtime) {
  int fd = open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return errno;
  struct stat st;
  if (fstat(fd, &st) != 0) {
    int e = errno;
    close(fd);
    return e;
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    return S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
  }
  enum { CHUNK = 4 << 20 };
  unsigned char *buf = malloc(CHUNK);
  if (!buf) {
    close(fd);
    return ENOMEM;
  }
  batch_hasher h;
  batch_hash_init(&h);
  int err = 0;
  for (;;) {
    ssize_t r = read(fd, buf, CHUNK);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      err = errno;
      break;
    }
    if (r == 0) break;
    batch_hash_update(&h, buf, (size_t)r);
  }
  free(buf);
  close(fd);
  if (err) return err;
  *sum = batch_hash_final(&h);
  *bytes = (int64_t)h.length;
  *mtime = st.st_mtim;
  return 0;
}

/* ---- folder names -------------------------------------------------------------------------- */
char *batch_folder_name(const char *path) {
  size_t n = strlen(path);
  char *enc = malloc(3 * n + 2);
  if (!enc) return NULL;
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    unsigned char c = (unsigned char)path[i];
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-')
      enc[k++] = (char)c;
    else if (c == '/')
      enc[k++] = '+';
    else
      k += (size_t)sprintf(enc + k, "%%%02X", c);
  }
  enc[k] = 0;
  if (k <= 200) return enc;
  /* too long for a file name: keep the end (the most telling part), never cutting an escape */
  size_t start = k - 180;
  while (start < k && (enc[start - 1] == '%' || (start >= 2 && enc[start - 2] == '%'))) ++start;
  char *name = malloc(18 + (k - start) + 1);
  if (name) sprintf(name, "h%016llx-%s", (unsigned long long)batch_checksum_bytes(path, n), enc + start);
  free(enc);
  return name;
}

/* ---- discovery ----------------------------------------------------------------------------- */
int batch_known_extension(const char *ext) {
  static const char *const known[] = {"obj", "ply", "stl", "off", /* tessera's own parsers */
                                      "glb", "gltf", "fbx", "dae", "3ds", "3mf"}; /* through Assimp */
  for (size_t i = 0; i < sizeof known / sizeof *known; ++i)
    if (!strcasecmp(ext, known[i])) return 1;
  return 0;
}

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

static char *join(const char *dir, const char *name) {
  size_t a = strlen(dir), b = strlen(name);
  char *p = malloc(a + b + 2);
  if (!p) return NULL;
  memcpy(p, dir, a);
  size_t k = a;
  if (a && dir[a - 1] != '/') p[k++] = '/';
  memcpy(p + k, name, b + 1);
  return p;
}

/* An absolute, lexically normalised path ('.' and '..' folded, repeated '/' merged) for a path
 * that realpath cannot resolve (a missing file). */
static char *absolute_path(const char *path) {
  char *full;
  if (path[0] == '/') full = dup_str(path);
  else {
    char cwd[PATH_MAX];
    if (!getcwd(cwd, sizeof cwd)) return dup_str(path);
    full = join(cwd, path);
  }
  if (!full) return NULL;
  size_t n = strlen(full), k = 0;
  char *out = malloc(n + 2);
  if (!out) return free(full), NULL;
  for (size_t i = 0; i < n;) {
    while (i < n && full[i] == '/') ++i;
    size_t j = i;
    while (j < n && full[j] != '/') ++j;
    size_t len = j - i;
    if (len == 0) break;
    if (len == 1 && full[i] == '.') {
    } else if (len == 2 && full[i] == '.' && full[i + 1] == '.') {
      while (k > 0 && out[k - 1] != '/') --k;
      if (k > 0) --k;
    } else {
      out[k++] = '/';
      memcpy(out + k, full + i, len);
      k += len;
    }
    i = j;
  }
  if (k == 0) out[k++] = '/';
  out[k] = 0;
  free(full);
  return out;
}

static char *canonical_path(const char *path) {
  char *r = realpath(path, NULL);
  return r ? r : absolute_path(path);
}

static int push(batch_inputs *in, const char *given, const char *error) {
  char *path = canonical_path(given);
  if (!path) return -1;
  for (size_t i = 0; i < in->n; ++i)
    if (!strcmp(in->v[i].path, path) && !in->v[i].error == !error) {
      free(path); /* named twice: the first occurrence stands */
      return 0;
    }
  if (in->n == in->cap) {
    size_t cap = in->cap ? 2 * in->cap : 16;
    batch_input *v = realloc(in->v, cap * sizeof *v);
    if (!v) return free(path), -1;
    in->v = v, in->cap = cap;
  }
  batch_input *b = &in->v[in->n];
  memset(b, 0, sizeof *b);
  b->path = path;
  b->given = dup_str(given);
  b->name = batch_folder_name(path);
  b->error = error ? dup_str(error) : NULL;
  struct stat st;
  if (!error && stat(path, &st) == 0 && S_ISREG(st.st_mode)) b->bytes = (int64_t)st.st_size;
  if (!b->given || !b->name || (error && !b->error)) {
    free(b->given), free(b->name), free(b->error), free(path);
    return -1;
  }
  in->n++;
  return 0;
}

typedef struct dir_id {
  dev_t dev;
  ino_t ino;
} dir_id;

static int cmp_names(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* 1 when folder `dir` holds the output of `tessera analyze` (report.json beside scene.x3d). */
static int is_analyze_output(const char *dir) {
  char *a = join(dir, "report.json"), *b = join(dir, "scene.x3d");
  int r = a && b && access(a, F_OK) == 0 && access(b, F_OK) == 0;
  free(a), free(b);
  return r;
}

static int walk(batch_inputs *in, const char *dir, const struct stat *outdir_st, dir_id *stack, int depth) {
  if (depth >= 64) return 0; /* deeper than any real data tree: a loop the stack did not catch */
  DIR *d = opendir(dir);
  if (!d) return 0; /* an unreadable sub-folder holds nothing we can run */
  char **names = NULL;
  size_t n = 0, cap = 0;
  int rc = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.') continue; /* ., .., hidden files, tessera's temporary folders */
    if (n == cap) {
      cap = cap ? 2 * cap : 64;
      char **v = realloc(names, cap * sizeof *v);
      if (!v) {
        rc = -1;
        break;
      }
      names = v;
    }
    if (!(names[n] = dup_str(e->d_name))) {
      rc = -1;
      break;
    }
    ++n;
  }
  closedir(d);
  if (n) qsort(names, n, sizeof *names, cmp_names);
  for (size_t i = 0; i < n && rc == 0; ++i) {
    char *p = join(dir, names[i]);
    struct stat st;
    if (!p) rc = -1;
    else if (stat(p, &st) == 0) {
      if (S_ISDIR(st.st_mode)) {
        int seen = outdir_st && st.st_dev == outdir_st->st_dev && st.st_ino == outdir_st->st_ino;
        for (int k = 0; k < depth && !seen; ++k) seen = stack[k].dev == st.st_dev && stack[k].ino == st.st_ino;
        if (!seen && !is_analyze_output(p)) {
          stack[depth] = (dir_id){st.st_dev, st.st_ino};
          rc = walk(in, p, outdir_st, stack, depth + 1);
        }
      } else if (S_ISREG(st.st_mode)) {
        const char *dot = strrchr(names[i], '.');
        if (dot && batch_known_extension(dot + 1)) rc = push(in, p, NULL);
      }
    }
    free(p);
  }
  for (size_t i = 0; i < n; ++i) free(names[i]);
  free(names);
  return rc;
}

static int add_path(batch_inputs *in, const char *path, const char *outdir) {
  struct stat st;
  if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
    struct stat ost;
    int have_out = outdir && stat(outdir, &ost) == 0;
    dir_id stack[64];
    stack[0] = (dir_id){st.st_dev, st.st_ino};
    return walk(in, path, have_out ? &ost : NULL, stack, 1);
  }
  return push(in, path, NULL); /* a file, or a missing path: it fails when run, with its error */
}

static int add_list(batch_inputs *in, const char *list, const char *outdir) {
  FILE *fp = fopen(list, "r");
  if (!fp) {
    char msg[4200];
    snprintf(msg, sizeof msg, "%s: cannot read the list of inputs: %s", list, strerror(errno));
    return push(in, list, msg);
  }
  char *dir = dup_str(list);
  if (!dir) return fclose(fp), -1;
  char *slash = strrchr(dir, '/');
  if (slash) slash[1] = 0;
  else strcpy(dir, "");
  char *line = NULL;
  size_t cap = 0;
  ssize_t len;
  int rc = 0;
  while (rc == 0 && (len = getline(&line, &cap, fp)) >= 0) {
    char *s = line, *end = line + len;
    while (end > s && (end[-1] == '\n' || end[-1] == '\r' || end[-1] == ' ' || end[-1] == '\t')) *--end = 0;
    while (*s == ' ' || *s == '\t') ++s;
    if (!*s || *s == '#') continue;
    if (s[0] == '/' || !dir[0]) rc = add_path(in, s, outdir);
    else {
      char *p = join(dir, s);
      rc = p ? add_path(in, p, outdir) : -1;
      free(p);
    }
  }
  if (rc == 0 && ferror(fp)) { /* e.g. the list is a folder */
    char msg[4200];
    snprintf(msg, sizeof msg, "%s: cannot read the list of inputs: %s", list, strerror(errno));
    rc = push(in, list, msg);
  }
  free(line);
  free(dir);
  fclose(fp);
  return rc;
}

int batch_inputs_add(batch_inputs *in, const char *arg, const char *outdir) {
  if (arg[0] == '@' && arg[1]) return add_list(in, arg + 1, outdir);
  return add_path(in, arg, outdir);
}

void batch_inputs_free(batch_inputs *in) {
  for (size_t i = 0; i < in->n; ++i) free(in->v[i].given), free(in->v[i].path), free(in->v[i].name), free(in->v[i].error);
  free(in->v);
  memset(in, 0, sizeof *in);
}
