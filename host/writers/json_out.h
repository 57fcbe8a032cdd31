/* SPDX-License-Identifier: GPL-3.0-or-later */
/* A streaming JSON writer (internal). Reports of large scenes hold hundreds of thousands of
 * tiles; writing them as a stream keeps memory flat. Numbers are written with 17
 * significant digits (round-trip exact); non-finite numbers become null. Keys and strings
 * are escaped per RFC 8259. */
#ifndef TSR_JSON_OUT_H
#define TSR_JSON_OUT_H

#include <stdint.h>
#include <stdio.h>

typedef struct tsr_json {
  FILE *fp;
  int depth;
  int count[64];  /* values written at each depth (for commas) */
  int after_key;
  int pretty;     /* newline + indent before members of objects/arrays up to this depth */
} tsr_json;

void tsr_json_init(tsr_json *j, FILE *fp, int pretty_depth);
void tsr_json_object(tsr_json *j);
void tsr_json_object_end(tsr_json *j);
void tsr_json_array(tsr_json *j);
void tsr_json_array_end(tsr_json *j);
void tsr_json_key(tsr_json *j, const char *key);
void tsr_json_string(tsr_json *j, const char *s);
void tsr_json_number(tsr_json *j, double v);
void tsr_json_int(tsr_json *j, int64_t v);
void tsr_json_bool(tsr_json *j, int v);
void tsr_json_null(tsr_json *j);
void tsr_json_vec3(tsr_json *j, const double v[3]);
/* key + value shorthands */
void tsr_json_kstring(tsr_json *j, const char *key, const char *s);
void tsr_json_knumber(tsr_json *j, const char *key, double v);
void tsr_json_kint(tsr_json *j, const char *key, int64_t v);
void tsr_json_kbool(tsr_json *j, const char *key, int v);
void tsr_json_kvec3(tsr_json *j, const char *key, const double v[3]);

#endif
