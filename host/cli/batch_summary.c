/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera batch`: the summaries of a batch. OUTDIR/batch.json holds every
 * input's record in input order (docs/schema/batch.schema.json); OUTDIR/batch.csv the same
 * records one row each (RFC 4180 quoting), the stage times as one column per stage that any record
 * has, in order of first appearance. Both are written to a temporary file and renamed. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "batch.h"
#include "tessera/tessera.h"

static int write_text(const char *path, const char *text) {
  tsr_atomic_file af;
  tsr_error e;
  if (tsr_atomic_open(&af, path, &e)) {
    fprintf(stderr, "tessera: %s\n", e.message);
    return -1;
  }
  fputs(text, af.fp);
  if (tsr_atomic_commit(&af, &e)) {
    fprintf(stderr, "tessera: %s\n", e.message);
    return -1;
  }
  return 0;
}

/* ---- a growing string ---- */
typedef struct text {
  char *s;
  size_t n, cap;
  int oom;
} text;

static void put(text *t, const char *s, size_t n) {
  if (t->oom) return;
  if (t->n + n + 1 > t->cap) {
    size_t cap = t->cap ? t->cap : 4096;
    while (cap < t->n + n + 1) cap *= 2;
    char *p = realloc(t->s, cap);
    if (!p) {
      t->oom = 1;
      return;
    }
    t->s = p, t->cap = cap;
  }
  memcpy(t->s + t->n, s, n);
  t->n += n;
  t->s[t->n] = 0;
}
static void puts_(text *t, const char *s) { put(t, s, strlen(s)); }

static void csv_field(text *t, const char *s) {
  if (!strpbrk(s, ",\"\r\n")) {
    puts_(t, s);
    return;
  }
  put(t, "\"", 1);
  for (const char *c = s; *c; ++c) put(t, *c == '"' ? "\"\"" : c, *c == '"' ? 2 : 1);
  put(t, "\"", 1);
}

static void csv_value(text *t, const cJSON *v) {
  char buf[64];
  if (cJSON_IsString(v)) csv_field(t, v->valuestring);
  else if (cJSON_IsNumber(v)) {
    double d = v->valuedouble;
    if (d == (double)(long long)d && d > -9e15 && d < 9e15) snprintf(buf, sizeof buf, "%lld", (long long)d);
    else snprintf(buf, sizeof buf, "%.17g", d);
    puts_(t, buf);
  }
  /* null or absent: an empty field */
}

static const char *const CSV_COLUMNS[] = {"input", "path", "name", "status", "error", "bytes", "checksum",
                                          "triangles", "tiles", "classes", "stored_meshes", "patterns"};

static char *csv_text(const batch_inputs *in, cJSON **records) {
  /* the stage columns: every key of any record's timing_s, in order of first appearance */
  const char **stages = NULL;
  size_t n_stages = 0;
  for (size_t i = 0; i < in->n; ++i) {
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(records[i], "timing_s");
    const cJSON *s;
    cJSON_ArrayForEach(s, t) {
      size_t k = 0;
      while (k < n_stages && strcmp(stages[k], s->string)) ++k;
      if (k < n_stages) continue;
      const char **v = realloc(stages, (n_stages + 1) * sizeof *v);
      if (!v) return free(stages), NULL;
      stages = v;
      stages[n_stages++] = s->string;
    }
  }
  text t = {0};
  size_t nc = sizeof CSV_COLUMNS / sizeof *CSV_COLUMNS;
  for (size_t c = 0; c < nc; ++c) puts_(&t, CSV_COLUMNS[c]), puts_(&t, ",");
  puts_(&t, "triangle_compression,x3d_compression,glb_compression");
  for (size_t k = 0; k < n_stages; ++k) puts_(&t, ",time_"), csv_field(&t, stages[k]);
  puts_(&t, ",wall_s,peak_memory_bytes,rank\r\n");
  for (size_t i = 0; i < in->n; ++i) {
    const cJSON *r = records[i];
    for (size_t c = 0; c < nc; ++c) csv_value(&t, cJSON_GetObjectItemCaseSensitive(r, CSV_COLUMNS[c])), puts_(&t, ",");
    const cJSON *comp = cJSON_GetObjectItemCaseSensitive(r, "compression");
    csv_value(&t, cJSON_GetObjectItemCaseSensitive(comp, "triangles")), puts_(&t, ",");
    csv_value(&t, cJSON_GetObjectItemCaseSensitive(comp, "x3d")), puts_(&t, ",");
    csv_value(&t, cJSON_GetObjectItemCaseSensitive(comp, "glb"));
    const cJSON *tm = cJSON_GetObjectItemCaseSensitive(r, "timing_s");
    for (size_t k = 0; k < n_stages; ++k) puts_(&t, ","), csv_value(&t, cJSON_GetObjectItemCaseSensitive(tm, stages[k]));
    puts_(&t, ","), csv_value(&t, cJSON_GetObjectItemCaseSensitive(r, "wall_s"));
    puts_(&t, ","), csv_value(&t, cJSON_GetObjectItemCaseSensitive(r, "peak_memory_bytes"));
    puts_(&t, ","), csv_value(&t, cJSON_GetObjectItemCaseSensitive(r, "rank"));
    puts_(&t, "\r\n");
  }
  free(stages);
  if (t.oom) return free(t.s), NULL;
  return t.s;
}

int batch_write_summaries(const char *outdir, const batch_inputs *in, cJSON **records, cJSON *options, int jobs,
                          int ranks, double wall_s) {
  size_t counts[3] = {0, 0, 0}; /* ok, skipped, failed */
  for (size_t i = 0; i < in->n; ++i) {
    const cJSON *s = cJSON_GetObjectItemCaseSensitive(records[i], "status");
    const char *v = cJSON_IsString(s) ? s->valuestring : "failed";
    counts[!strcmp(v, "ok") ? 0 : !strcmp(v, "skipped") ? 1 : 2]++;
  }
  cJSON *top = cJSON_CreateObject();
  cJSON_AddStringToObject(top, "format", "tessera.batch");
  cJSON_AddNumberToObject(top, "format_version", 1);
  cJSON_AddStringToObject(top, "tessera_version", TESSERA_VERSION_STRING);
  cJSON_AddItemToObject(top, "options", cJSON_Duplicate(options, 1));
  cJSON_AddNumberToObject(top, "jobs", jobs);
  cJSON_AddNumberToObject(top, "ranks", ranks);
  cJSON_AddNumberToObject(top, "inputs", (double)in->n);
  cJSON_AddNumberToObject(top, "ok", (double)counts[0]);
  cJSON_AddNumberToObject(top, "skipped", (double)counts[1]);
  cJSON_AddNumberToObject(top, "failed", (double)counts[2]);
  cJSON_AddNumberToObject(top, "wall_s", wall_s);
  cJSON *arr = cJSON_AddArrayToObject(top, "records");
  for (size_t i = 0; i < in->n; ++i) cJSON_AddItemToArray(arr, cJSON_Duplicate(records[i], 1));
  char *json = cJSON_Print(top);
  cJSON_Delete(top);
  char *csv = csv_text(in, records);
  size_t n = strlen(outdir) + 16;
  char *pj = malloc(n), *pc = malloc(n);
  int rc = -1;
  if (json && csv && pj && pc) {
    snprintf(pj, n, "%s/batch.json", outdir);
    snprintf(pc, n, "%s/batch.csv", outdir);
    size_t len = strlen(json);
    char *jl = malloc(len + 2);
    if (jl) {
      memcpy(jl, json, len);
      jl[len] = '\n', jl[len + 1] = 0;
      rc = write_text(pj, jl);
      free(jl);
    }
    if (rc == 0) rc = write_text(pc, csv);
  } else {
    fprintf(stderr, "tessera: batch: out of memory writing the summaries\n");
  }
  free(json), free(csv), free(pj), free(pc);
  return rc;
}
