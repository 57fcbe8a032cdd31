/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Internal pieces of `tessera batch` (host/cli/cmd_batch.c), one file per algorithm:
 *   batch_inputs.c    input discovery (files, directories, @lists), output folder names, checksum
 *   batch_run.c       one input: resume check, the `analyze` child process, its record
 *   batch_schedule.c  the scheduler: --jobs local children, and MPI ranks when built with MPI
 *   batch_summary.c   batch.json and batch.csv
 * A record is a cJSON object (docs/schema/batch.schema.json, "records" items); it travels between
 * MPI ranks as its unformatted JSON text and is kept in OUTDIR/NAME/.tessera-batch.json for resume. */
#ifndef TSR_BATCH_H
#define TSR_BATCH_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

/* One input of the batch, in the order it was first named. */
typedef struct batch_input {
  char *given;    /* as named on the command line or in the list (owned) */
  char *path;     /* canonical absolute path (realpath), or the absolute path when it does not resolve (owned) */
  char *name;     /* the output folder's name under OUTDIR (batch_folder_name of path; owned) */
  char *error;    /* set when the input cannot even be named (an unreadable @list); owned, may be NULL */
  int64_t bytes;  /* size at discovery, 0 when it cannot be stat'ed (only used to order and for progress) */
} batch_input;

typedef struct batch_inputs {
  batch_input *v;
  size_t n, cap;
} batch_inputs;

/* Appends the inputs named by `arg`: a file (any extension; a missing one is kept and fails when
 * run), a directory (recursively: regular files with a loader extension, see batch_known_extension;
 * names starting with '.' and folders holding an `analyze` output are skipped, as is `outdir`), or
 * `@list.txt` (one path per line, relative paths from the list's folder, blank lines and lines
 * starting with '#' ignored). A path named twice is kept once (first occurrence). Returns 0, or -1
 * when memory runs out. */
int batch_inputs_add(batch_inputs *in, const char *arg, const char *outdir);
void batch_inputs_free(batch_inputs *in);
/* 1 when a directory walk takes files with this extension (case-insensitive, without the dot). */
int batch_known_extension(const char *ext);

/* The output folder name of a canonical absolute path: every '/' becomes '+', bytes other than
 * [A-Za-z0-9._-] become %XX, so distinct paths give distinct names ("/d/a b.obj" -> "+d+a%20b.obj").
 * Names longer than 200 bytes become "h" + 16 hex digits of the path's batch_checksum_bytes + "-" +
 * the last 180 bytes of the encoding. Returns a malloc'ed string or NULL. */
char *batch_folder_name(const char *path);

/* 64-bit checksum of bytes (FNV-1a over little-endian 64-bit words in 4 interleaved lanes, the tail
 * bytes, the length, a final avalanche): every step is a bijection of the state, so changing one
 * aligned 8-byte word always changes the result. */
typedef struct batch_hasher {
  uint64_t lane[4];
  unsigned char tail[32];
  size_t n_tail;
  uint64_t length;
} batch_hasher;
void batch_hash_init(batch_hasher *h);
void batch_hash_update(batch_hasher *h, const void *data, size_t n);
uint64_t batch_hash_final(const batch_hasher *h);
uint64_t batch_checksum_bytes(const void *data, size_t n);
/* The checksum of a file's bytes into *sum and its size, mtime. 0, or an errno value. */
int batch_checksum_file(const char *path, uint64_t *sum, int64_t *bytes, struct timespec *mtime);

/* What every run shares. */
typedef struct batch_context {
  const char *exe;        /* the tessera executable (from /proc/self/exe) */
  const char *outdir;
  char **forward;         /* analyze options given to batch, forwarded to every child */
  int n_forward;
  cJSON *record_options;  /* the forwarded options that can change a result (JSON array): resume compares them */
  int child_threads;      /* --threads for every child when the user gave none (0: leave the default) */
  int rank;               /* MPI rank running the inputs (0 without MPI) */
  int verbose;
  double timeout_s;       /* --timeout: a child running longer is stopped (0: no limit) */
  double max_memory;      /* --max-memory: a child whose resident memory exceeds it is stopped (bytes; 0: none) */
} batch_context;

/* A running child. */
typedef struct batch_child {
  pid_t pid;
  int err_fd;            /* the child's stderr, kept in an anonymous file */
  double t0;
  size_t index;          /* the input's index */
  cJSON *record;         /* filled while preparing (path, bytes, checksum), completed when it ends */
  uint64_t checksum;
  int64_t bytes;
  struct timespec mtime;
  char stopped[160];     /* why batch stopped it ("timeout: ..." or "memory: ..."), empty when it did not */
} batch_child;

/* Starts input `index`: an unreadable or unchanged input gets its record at once (returns 0 with
 * *record set: "failed" or "skipped"); otherwise the `analyze` child is spawned (returns 1, the
 * record comes from batch_child_poll). */
int batch_start(const batch_context *ctx, const batch_input *input, size_t index, batch_child *child, cJSON **record);
/* Non-blocking (block = 0) or blocking wait for the child: 1 with *record set ("ok" or "failed")
 * once it has ended, 0 while it runs. A non-blocking poll also enforces ctx->timeout_s and
 * ctx->max_memory: a child over either is killed (SIGKILL) and its record says "failed" with the
 * reason, "timeout: ..." or "memory: ...". */
int batch_child_poll(const batch_context *ctx, const batch_input *input, batch_child *child, int block, cJSON **record);

/* Runs every input: `jobs` children at once on this rank, and over MPI ranks when the batch runs
 * under mpirun (rank 0 schedules and runs inputs too). On rank 0, records[i] receives input i's
 * record (records has n entries); other ranks leave it untouched. Progress on stderr unless
 * quiet. Returns 0, or -1 on an MPI or memory failure. */
typedef struct batch_progress_options {
  int quiet, tty;
} batch_progress_options;
int batch_schedule(const batch_context *ctx, const batch_inputs *in, int jobs, const batch_progress_options *po,
                   cJSON **records);

/* MPI: 1 when the process was launched by an MPI starter (mpirun, srun) and tessera was built
 * with MPI; then batch_mpi_init/finish bracket the run. */
int batch_mpi_launched(void);
int batch_mpi_init(int *argc, char ***argv, int *rank, int *size, int *local_size);
/* Broadcasts a text blob from rank 0 (*text and *len on rank 0; allocated on the others). */
int batch_mpi_bcast_text(char **text, size_t *len);
/* Broadcasts an int from rank 0 without busy-waiting on the other ranks. */
int batch_mpi_bcast_int(int *v);
void batch_mpi_finish(void);

/* batch.json and batch.csv in outdir, written atomically. 0, or -1 after printing the error. */
int batch_write_summaries(const char *outdir, const batch_inputs *in, cJSON **records, cJSON *options, int jobs,
                          int ranks, double wall_s);

/* Sets "status", "error" of a record (error may be NULL). */
void batch_record_status(cJSON *record, const char *status, const char *error);

#endif
