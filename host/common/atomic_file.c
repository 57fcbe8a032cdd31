/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Write-to-temporary-then-rename output files (see atomic_file.h). */
#include <errno.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "atomic_file.h"

static atomic_uint g_counter;

tsr_status tsr_atomic_open(tsr_atomic_file *f, const char *path, tsr_error *err) {
  memset(f, 0, sizeof *f);
  size_t n = strlen(path);
  f->final_path = malloc(n + 1);
  f->temp_path = malloc(n + 48);
  if (!f->final_path || !f->temp_path) {
    tsr_atomic_abort(f);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  memcpy(f->final_path, path, n + 1);
  snprintf(f->temp_path, n + 48, "%s.tmp.%d.%u", path, (int)getpid(), atomic_fetch_add(&g_counter, 1));
  f->fp = fopen(f->temp_path, "wb");
  if (!f->fp) {
    int e = errno;
    tsr_atomic_abort(f);
    return tsr_error_set(err, TSR_ERR_IO, "%s: cannot create: %s", path, strerror(e));
  }
  setvbuf(f->fp, NULL, _IOFBF, 1 << 20);
  return TSR_OK;
}

tsr_status tsr_atomic_commit(tsr_atomic_file *f, tsr_error *err) {
  tsr_status st = TSR_OK;
  if (!f->fp) {
    tsr_atomic_abort(f);
    return tsr_error_set(err, TSR_ERR_IO, "output file was not open");
  }
  int bad = ferror(f->fp);
  if (fflush(f->fp) != 0) bad = 1;
  int e = errno;
  if (!bad && fsync(fileno(f->fp)) != 0 && errno != EINVAL) bad = 1, e = errno;
  if (fclose(f->fp) != 0) bad = 1, e = errno;
  f->fp = NULL;
  if (bad) {
    st = tsr_error_set(err, TSR_ERR_IO, "%s: write failed: %s", f->final_path, strerror(e));
  } else if (rename(f->temp_path, f->final_path) != 0) {
    e = errno;
    st = tsr_error_set(err, TSR_ERR_IO, "%s: cannot rename into place: %s", f->final_path, strerror(e));
  }
  tsr_atomic_abort(f);
  return st;
}

void tsr_atomic_abort(tsr_atomic_file *f) {
  if (f->fp) {
    fclose(f->fp);
    f->fp = NULL;
  }
  if (f->temp_path) unlink(f->temp_path); /* after a successful rename this is a no-op (ENOENT) */
  free(f->temp_path);
  free(f->final_path);
  f->temp_path = f->final_path = NULL;
}
