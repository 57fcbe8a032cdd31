/* SPDX-License-Identifier: GPL-3.0-or-later */
/* What the libFuzzer harnesses share (header only, one harness per executable): a private
 * temporary folder, the abort on a finding, and UndefinedBehaviorSanitizer made fatal (the
 * fuzz build compiles with -fsanitize=undefined, which otherwise prints and goes on: a report
 * is a finding, as in the sanitizer build's -fno-sanitize-recover=all). */
#ifndef TSR_FUZZ_COMMON_H
#define TSR_FUZZ_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#ifndef FUZZ_NAME
#error "define FUZZ_NAME (the harness's name, for its messages)"
#endif

/* read by the UBSan runtime at start-up; UBSAN_OPTIONS still overrides it */
const char *__ubsan_default_options(void);
const char *__ubsan_default_options(void) { return "halt_on_error=1:print_stacktrace=1"; }

/* A finding: the message on stderr, then abort() (libFuzzer keeps the input as a crash-*). */
static void fuzz_fail(const char *what, const char *detail) __attribute__((noreturn));
static void fuzz_fail(const char *what, const char *detail) {
  fprintf(stderr, "%s: %s: %s\n", FUZZ_NAME, what, detail ? detail : "");
  abort();
}

/* A fresh folder under /dev/shm (or /tmp) named after the harness, into dir (size bytes). */
static void fuzz_make_dir(char *dir, size_t size) {
  struct stat st;
  const char *base = stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) ? "/dev/shm" : "/tmp";
  snprintf(dir, size, "%s/tsr_%s_XXXXXX", base, FUZZ_NAME);
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    abort();
  }
}

#endif
