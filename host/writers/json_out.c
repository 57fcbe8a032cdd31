/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Streaming JSON writer (see json_out.h). */
#include <math.h>
#include <string.h>

#include "json_out.h"
#include "util.h"

void tsr_json_init(tsr_json *j, FILE *fp, int pretty_depth) {
  memset(j, 0, sizeof *j);
  j->fp = fp;
  j->pretty = pretty_depth;
}

static void before_value(tsr_json *j) {
  if (j->after_key) {
    j->after_key = 0;
    return;
  }
  if (j->depth > 0) {
    if (j->count[j->depth]++) fputc(',', j->fp);
    if (j->depth <= j->pretty) {
      fputc('\n', j->fp);
      for (int i = 0; i < j->depth; ++i) fputs("  ", j->fp);
    }
  }
}

static void open_(tsr_json *j, char c) {
  before_value(j);
  fputc(c, j->fp);
  if (j->depth < 63) j->depth++;
  j->count[j->depth] = 0;
}

static void close_(tsr_json *j, char c) {
  int had = j->count[j->depth];
  if (j->depth > 0) j->depth--;
  if (had && j->depth + 1 <= j->pretty) {
    fputc('\n', j->fp);
    for (int i = 0; i < j->depth; ++i) fputs("  ", j->fp);
  }
  fputc(c, j->fp);
  if (j->depth == 0) fputc('\n', j->fp);
}

void tsr_json_object(tsr_json *j) { open_(j, '{'); }
void tsr_json_object_end(tsr_json *j) { close_(j, '}'); }
void tsr_json_array(tsr_json *j) { open_(j, '['); }
void tsr_json_array_end(tsr_json *j) { close_(j, ']'); }

static void write_escaped(FILE *fp, const char *s) {
  fputc('"', fp);
  for (const unsigned char *c = (const unsigned char *)(s ? s : ""); *c; ++c) {
    switch (*c) {
    case '"': fputs("\\\"", fp); break;
    case '\\': fputs("\\\\", fp); break;
    case '\n': fputs("\\n", fp); break;
    case '\r': fputs("\\r", fp); break;
    case '\t': fputs("\\t", fp); break;
    default:
      if (*c < 0x20)
        fprintf(fp, "\\u%04x", *c);
      else
        fputc(*c, fp);
    }
  }
  fputc('"', fp);
}

void tsr_json_key(tsr_json *j, const char *key) {
  before_value(j);
  write_escaped(j->fp, key);
  fputc(':', j->fp);
  j->after_key = 1;
}
void tsr_json_string(tsr_json *j, const char *s) {
  before_value(j);
  write_escaped(j->fp, s);
}
void tsr_json_number(tsr_json *j, double v) {
  before_value(j);
  if (!isfinite(v))
    fputs("null", j->fp);
  else if (v == 0)
    fputs("0", j->fp);
  else {
    char t[40];
    fwrite(t, 1, tsr_format_g(t, sizeof t, v, 17), j->fp);
  }
}
void tsr_json_int(tsr_json *j, int64_t v) {
  before_value(j);
  fprintf(j->fp, "%lld", (long long)v);
}
void tsr_json_bool(tsr_json *j, int v) {
  before_value(j);
  fputs(v ? "true" : "false", j->fp);
}
void tsr_json_null(tsr_json *j) {
  before_value(j);
  fputs("null", j->fp);
}
void tsr_json_vec3(tsr_json *j, const double v[3]) {
  tsr_json_array(j);
  for (int i = 0; i < 3; ++i) tsr_json_number(j, v[i]);
  tsr_json_array_end(j);
}
void tsr_json_kstring(tsr_json *j, const char *key, const char *s) { tsr_json_key(j, key), tsr_json_string(j, s); }
void tsr_json_knumber(tsr_json *j, const char *key, double v) { tsr_json_key(j, key), tsr_json_number(j, v); }
void tsr_json_kint(tsr_json *j, const char *key, int64_t v) { tsr_json_key(j, key), tsr_json_int(j, v); }
void tsr_json_kbool(tsr_json *j, const char *key, int v) { tsr_json_key(j, key), tsr_json_bool(j, v); }
void tsr_json_kvec3(tsr_json *j, const char *key, const double v[3]) { tsr_json_key(j, key), tsr_json_vec3(j, v); }
