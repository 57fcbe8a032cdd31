/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Output files that appear whole or not at all: data goes to "<path>.tmp.<pid>.<n>" in the
 * same directory and is renamed over <path> only after a successful flush and fsync, so a
 * crash, an error or a full disk never leaves a half-written output behind. */
#ifndef TSR_ATOMIC_FILE_H
#define TSR_ATOMIC_FILE_H

#include <stdio.h>

#include "tessera/status.h"

typedef struct tsr_atomic_file {
  FILE *fp;           /* write here */
  char *final_path;
  char *temp_path;
} tsr_atomic_file;

tsr_status tsr_atomic_open(tsr_atomic_file *f, const char *path, tsr_error *err);
/* Flushes, checks for write errors, renames into place. Always releases f. */
tsr_status tsr_atomic_commit(tsr_atomic_file *f, tsr_error *err);
/* Discards the temporary file. Safe to call twice or after a failed open. */
void tsr_atomic_abort(tsr_atomic_file *f);

#endif
