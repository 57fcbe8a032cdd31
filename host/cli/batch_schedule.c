/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera batch`: who runs which input, and when.
 * Inputs are handed out largest first (ties in input order), one at a time, to whichever slot is
 * free: the --jobs N local slots of this process, and, under MPI, the slots of the other ranks.
 * Rank 0 schedules and runs inputs too (its own slots are polled in the same loop as the
 * messages); a worker rank asks rank 0 for one input per free slot, runs it, and sends back the
 * record as JSON text. Every wait polls (child processes with WNOHANG, messages with MPI_Iprobe)
 * and sleeps 2 ms between rounds, so an idle rank never spins a core that a child needs (Open
 * MPI's blocking calls busy-wait). Without MPI (or with one rank) the loop is the same with no
 * other ranks, so a batch gives the same records whatever the number of ranks and slots. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "batch.h"
#include "util.h"

#ifdef TESSERA_HAVE_MPI
#include <mpi.h>
enum { TAG_REQUEST = 11, TAG_ASSIGN = 12, TAG_RESULT = 13, TAG_DONE = 14 };
#endif

static int g_mpi_size = 1, g_mpi_rank = 0, g_mpi_active = 0;

static void nap(void) {
  struct timespec ts = {0, 2000000};
  nanosleep(&ts, NULL);
}

/* ---- progress ------------------------------------------------------------------------------- */
typedef struct progress {
  const batch_progress_options *po;
  size_t total, done, failed, skipped, running;
  double bytes_total, bytes_done, t0;
} progress;

static void show_progress(progress *p, const batch_input *in, const cJSON *rec) {
  if (p->po->quiet) return;
  const cJSON *st = cJSON_GetObjectItemCaseSensitive(rec, "status");
  const char *status = cJSON_IsString(st) ? st->valuestring : "?";
  if (p->po->tty) {
    int width = 30, fill = p->total ? (int)(width * p->done / p->total) : width;
    char bar[64];
    for (int i = 0; i < width; ++i) bar[i] = i < fill ? '#' : '.';
    bar[width] = 0;
    fprintf(stderr, "\r\033[Ktessera batch [%s] %zu/%zu inputs, %.1f/%.1f MB, %zu running, %zu failed, %.0f s", bar,
            p->done, p->total, p->bytes_done / 1e6, p->bytes_total / 1e6, p->running, p->failed, tsr_now() - p->t0);
    if (p->done == p->total) fputc('\n', stderr);
  } else {
    const cJSON *err = cJSON_GetObjectItemCaseSensitive(rec, "error");
    const cJSON *wall = cJSON_GetObjectItemCaseSensitive(rec, "wall_s");
    fprintf(stderr, "tessera: batch [%zu/%zu, %.1f/%.1f MB] %s %s", p->done, p->total, p->bytes_done / 1e6,
            p->bytes_total / 1e6, status, in->given);
    if (cJSON_IsNumber(wall) && strcmp(status, "skipped")) fprintf(stderr, " (%.2f s)", wall->valuedouble);
    if (cJSON_IsString(err)) fprintf(stderr, ": %s", err->valuestring);
    fputc('\n', stderr);
  }
  fflush(stderr);
}

static void finished(progress *p, const batch_inputs *in, size_t i, cJSON *rec, cJSON **records) {
  records[i] = rec;
  const cJSON *st = cJSON_GetObjectItemCaseSensitive(rec, "status");
  const char *s = cJSON_IsString(st) ? st->valuestring : "";
  if (!strcmp(s, "failed")) p->failed++;
  if (!strcmp(s, "skipped")) p->skipped++;
  p->done++;
  p->bytes_done += (double)in->v[i].bytes;
  show_progress(p, &in->v[i], rec);
}

/* ---- local slots ------------------------------------------------------------------------------ */
typedef struct slots {
  batch_child *child;
  int n, busy;
} slots;

/* Starts input i on a free slot: 1 when a child runs, 0 with *rec when the record is final. */
static int start_on_slot(const batch_context *ctx, const batch_inputs *in, slots *s, size_t i, cJSON **rec) {
  for (int k = 0; k < s->n; ++k)
    if (s->child[k].pid <= 0) {
      int r = batch_start(ctx, &in->v[i], i, &s->child[k], rec);
      if (r == 1) s->busy++;
      if (r < 0) { /* out of memory: a record all the same */
        *rec = cJSON_CreateObject();
        if (*rec) batch_record_status(*rec, "failed", "out of memory");
        return 0;
      }
      return r;
    }
  return -1;
}

/* Polls the running children; calls `done` for each one that ended. Returns how many ended. */
static int reap(const batch_context *ctx, const batch_inputs *in, slots *s, void (*done)(void *, size_t, cJSON *),
                void *arg) {
  int n = 0;
  for (int k = 0; k < s->n; ++k) {
    batch_child *c = &s->child[k];
    if (c->pid <= 0) continue;
    cJSON *rec = NULL;
    size_t idx = c->index;
    if (batch_child_poll(ctx, &in->v[idx], c, 0, &rec)) {
      s->busy--;
      ++n;
      done(arg, idx, rec);
    }
  }
  return n;
}

/* ---- the order: largest first, ties by input order ------------------------------------------- */
static int cmp_largest(const void *a, const void *b, void *ctx) {
  const batch_inputs *in = ctx;
  size_t i = *(const size_t *)a, j = *(const size_t *)b;
  int64_t x = in->v[i].bytes, y = in->v[j].bytes;
  if (x != y) return x > y ? -1 : 1;
  return i < j ? -1 : i > j;
}

typedef struct rank0_state {
  progress *p;
  const batch_inputs *in;
  cJSON **records;
} rank0_state;

static void rank0_done(void *arg, size_t i, cJSON *rec) {
  rank0_state *st = arg;
  st->p->running--;
  finished(st->p, st->in, i, rec, st->records);
}

#ifdef TESSERA_HAVE_MPI
/* ---- MPI helpers -------------------------------------------------------------------------------- */
static int wait_request(MPI_Request *req) {
  for (;;) {
    int flag = 0;
    if (MPI_Test(req, &flag, MPI_STATUS_IGNORE) != MPI_SUCCESS) return -1;
    if (flag) return 0;
    nap();
  }
}

static int send_text(const char *text, int dest, int tag) {
  MPI_Request req;
  if (MPI_Isend(text, (int)strlen(text), MPI_CHAR, dest, tag, MPI_COMM_WORLD, &req) != MPI_SUCCESS) return -1;
  return wait_request(&req);
}

static int send_int(int v, int dest, int tag) {
  MPI_Request req;
  if (MPI_Isend(&v, 1, MPI_INT, dest, tag, MPI_COMM_WORLD, &req) != MPI_SUCCESS) return -1;
  return wait_request(&req);
}

/* A result message: "INDEX\n" followed by the record's JSON text. */
static int send_result(size_t index, cJSON *rec) {
  char *json = cJSON_PrintUnformatted(rec);
  cJSON_Delete(rec);
  if (!json) return -1;
  size_t n = strlen(json) + 32;
  char *msg = malloc(n);
  if (!msg) return free(json), -1;
  snprintf(msg, n, "%zu\n%s", index, json);
  free(json);
  int rc = send_text(msg, 0, TAG_RESULT);
  free(msg);
  return rc;
}

typedef struct worker_state {
  int failed;
} worker_state;

static void worker_done(void *arg, size_t i, cJSON *rec) {
  worker_state *w = arg;
  if (send_result(i, rec)) w->failed = 1;
}

static int worker_loop(const batch_context *ctx, const batch_inputs *in, slots *s) {
  worker_state w = {0};
  int outstanding = 0, stopped = 0;
  while (!stopped || s->busy > 0 || outstanding > 0) {
    int progress_made = reap(ctx, in, s, worker_done, &w);
    while (!stopped && s->busy + outstanding < s->n) {
      if (send_int(0, 0, TAG_REQUEST)) return -1;
      ++outstanding;
    }
    for (;;) {
      int flag = 0;
      MPI_Status status;
      if (MPI_Iprobe(0, TAG_ASSIGN, MPI_COMM_WORLD, &flag, &status) != MPI_SUCCESS) return -1;
      if (!flag) break;
      int idx;
      MPI_Recv(&idx, 1, MPI_INT, 0, TAG_ASSIGN, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      --outstanding;
      progress_made = 1;
      if (idx < 0 || (size_t)idx >= in->n) {
        stopped = 1;
        continue;
      }
      cJSON *rec = NULL;
      if (start_on_slot(ctx, in, s, (size_t)idx, &rec) == 0 && send_result((size_t)idx, rec)) return -1;
    }
    if (w.failed) return -1;
    if (!progress_made) nap();
  }
  return send_int(0, 0, TAG_DONE);
}

/* Rank 0's part of the messages: answers requests, stores results. Returns -1 on failure. */
static int rank0_messages(const batch_context *ctx, const batch_inputs *in, const size_t *order, size_t *next,
                          int *workers_left, rank0_state *st, int *progress_made) {
  for (;;) {
    int flag = 0;
    MPI_Status status;
    if (MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status) != MPI_SUCCESS) return -1;
    if (!flag) return 0;
    *progress_made = 1;
    int src = status.MPI_SOURCE, tag = status.MPI_TAG;
    if (tag == TAG_RESULT) {
      int count = 0;
      MPI_Get_count(&status, MPI_CHAR, &count);
      char *buf = malloc((size_t)count + 1);
      if (!buf) return -1;
      MPI_Recv(buf, count, MPI_CHAR, src, TAG_RESULT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      buf[count] = 0;
      char *nl = strchr(buf, '\n');
      size_t idx = (size_t)strtoull(buf, NULL, 10);
      cJSON *rec = nl ? cJSON_Parse(nl + 1) : NULL;
      free(buf);
      if (!rec || idx >= in->n || st->records[idx]) {
        cJSON_Delete(rec);
        fprintf(stderr, "tessera: batch: rank %d sent a malformed result\n", src);
        return -1;
      }
      st->p->running--;
      finished(st->p, in, idx, rec, st->records);
    } else if (tag == TAG_REQUEST || tag == TAG_DONE) {
      int dummy;
      MPI_Recv(&dummy, 1, MPI_INT, src, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (tag == TAG_DONE) {
        --*workers_left;
        continue;
      }
      int idx = -1;
      if (*next < in->n) {
        idx = (int)order[(*next)++];
        st->p->running++;
      }
      if (send_int(idx, src, TAG_ASSIGN)) return -1;
    } else {
      fprintf(stderr, "tessera: batch: unexpected message (tag %d) from rank %d\n", tag, src);
      return -1;
    }
  }
  (void)ctx;
}
#endif

int batch_schedule(const batch_context *ctx, const batch_inputs *in, int jobs, const batch_progress_options *po,
                   cJSON **records) {
  slots s = {.n = jobs > 0 ? jobs : 1};
  s.child = calloc((size_t)s.n, sizeof *s.child);
  if (!s.child) return -1;
  for (int k = 0; k < s.n; ++k) s.child[k].pid = -1, s.child[k].err_fd = -1;
  int rc = 0;
#ifdef TESSERA_HAVE_MPI
  if (g_mpi_active && g_mpi_rank != 0) {
    rc = worker_loop(ctx, in, &s);
    free(s.child);
    return rc;
  }
#endif
  size_t *order = malloc((in->n ? in->n : 1) * sizeof *order);
  if (!order) return free(s.child), -1;
  for (size_t i = 0; i < in->n; ++i) order[i] = i;
  qsort_r(order, in->n, sizeof *order, cmp_largest, (void *)in);
  progress p = {.po = po, .total = in->n, .t0 = tsr_now()};
  for (size_t i = 0; i < in->n; ++i) p.bytes_total += (double)in->v[i].bytes;
  rank0_state st = {.p = &p, .in = in, .records = records};
  size_t next = 0;
  int workers_left = g_mpi_active ? g_mpi_size - 1 : 0;
  while (p.done < in->n || workers_left > 0) {
    int progress_made = reap(ctx, in, &s, rank0_done, &st) > 0;
    while (s.busy < s.n && next < in->n) {
      size_t i = order[next++];
      cJSON *rec = NULL;
      progress_made = 1;
      if (start_on_slot(ctx, in, &s, i, &rec) == 1) p.running++;
      else finished(&p, in, i, rec, records);
    }
#ifdef TESSERA_HAVE_MPI
    if (g_mpi_active && rank0_messages(ctx, in, order, &next, &workers_left, &st, &progress_made)) {
      rc = -1;
      break;
    }
#endif
    if (!progress_made) nap();
  }
  free(order);
  free(s.child);
  return rc;
}

/* ---- MPI start and end ------------------------------------------------------------------------ */
int batch_mpi_launched(void) {
#ifdef TESSERA_HAVE_MPI
  /* the variables Open MPI's mpirun, PMIx (srun --mpi=pmix) and PMI-1/2 starters (MPICH, srun
   * --mpi=pmi2) give their processes; a plain `tessera batch` never calls MPI_Init */
  static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"};
  for (size_t i = 0; i < sizeof vars / sizeof *vars; ++i)
    if (getenv(vars[i])) return 1;
#endif
  return 0;
}

int batch_mpi_init(int *argc, char ***argv, int *rank, int *size, int *local_size) {
  *rank = 0, *size = 1, *local_size = 1;
#ifdef TESSERA_HAVE_MPI
  (void)argc, (void)argv;
  if (MPI_Init(NULL, NULL) != MPI_SUCCESS) return -1;
  g_mpi_active = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_mpi_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_mpi_size);
  MPI_Comm node;
  if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
    MPI_Comm_size(node, local_size);
    MPI_Comm_free(&node);
  }
  *rank = g_mpi_rank, *size = g_mpi_size;
  return 0;
#else
  (void)argc, (void)argv;
  return -1;
#endif
}

int batch_mpi_bcast_int(int *v) {
#ifdef TESSERA_HAVE_MPI
  if (!g_mpi_active) return 0;
  MPI_Request req;
  if (MPI_Ibcast(v, 1, MPI_INT, 0, MPI_COMM_WORLD, &req) != MPI_SUCCESS) return -1;
  return wait_request(&req);
#else
  (void)v;
  return 0;
#endif
}

int batch_mpi_bcast_text(char **text, size_t *len) {
#ifdef TESSERA_HAVE_MPI
  if (!g_mpi_active) return 0;
  unsigned long long n = g_mpi_rank == 0 ? (unsigned long long)*len : 0;
  MPI_Request req;
  if (MPI_Ibcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD, &req) != MPI_SUCCESS || wait_request(&req)) return -1;
  if (g_mpi_rank != 0) {
    *text = malloc((size_t)n + 1);
    if (!*text) return -1; /* the collective cannot be left half done: abort below */
    (*text)[n] = 0;
    *len = (size_t)n;
  }
  /* in pieces below 2^31 bytes (MPI counts are int) */
  for (unsigned long long off = 0; off < n;) {
    int piece = n - off > (1u << 30) ? (1 << 30) : (int)(n - off);
    if (MPI_Ibcast(*text + off, piece, MPI_CHAR, 0, MPI_COMM_WORLD, &req) != MPI_SUCCESS || wait_request(&req)) return -1;
    off += (unsigned long long)piece;
  }
  return 0;
#else
  (void)text, (void)len;
  return 0;
#endif
}

void batch_mpi_finish(void) {
#ifdef TESSERA_HAVE_MPI
  if (!g_mpi_active) return;
  /* a rank that is done waits here for the others without spinning a core */
  MPI_Request req;
  if (MPI_Ibarrier(MPI_COMM_WORLD, &req) == MPI_SUCCESS) wait_request(&req);
  MPI_Finalize();
  g_mpi_active = 0;
#endif
}
