/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera batch INPUTS... -o OUTDIR [--jobs N] [analyze options]`:
 * `tessera analyze` over many inputs, each in its own child process and its own output folder,
 * resumable, summarised in OUTDIR/batch.json and OUTDIR/batch.csv, and spread over MPI ranks
 * when run under mpirun or srun (built with -DTESSERA_MPI=ON). The pieces: batch_inputs.c (which
 * files, folder names, checksums), batch_run.c (one input), batch_schedule.c (slots and ranks),
 * batch_summary.c (the summaries). */
#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "batch.h"
#include "cli.h"
#include "util.h"

extern char **environ;

static void usage(FILE *fp) {
  fprintf(fp,
          "usage: tessera batch INPUTS... -o OUTDIR [--jobs N] [--timeout S] [--max-memory BYTES] [--quiet] [--verbose]\n"
          "                     [--no-mpi] [analyze options]\n"
          "  Runs `tessera analyze` on every input, each in a child process, into OUTDIR/NAME/ (NAME: the input's\n"
          "  canonical path with '/' as '+'), and summarises them in OUTDIR/batch.json and OUTDIR/batch.csv.\n"
          "  INPUTS       files, directories (recursively: .obj .ply .stl .off .glb .gltf .fbx .dae .3ds .3mf), or\n"
          "               @LIST (one path per line; relative paths from the list's folder; '#' comments)\n"
          "  --jobs N     inputs at once on this process (default 1; per rank under MPI)\n"
          "  --quiet      no progress and no summary line\n"
          "  --verbose    print every child's command line\n"
          "  --no-mpi     run as a plain batch even when launched by mpirun or srun\n"
          "  --timeout S  stop an input's analyze after S seconds (recorded as failed: timeout)\n"
          "  --max-memory BYTES  stop an input's analyze when its resident memory exceeds BYTES (suffix K, M or G,\n"
          "               powers of 1024; recorded as failed: memory). Either way the batch goes on.\n"
          "  An input is skipped when OUTDIR/NAME/.tessera-batch.json records the same path, size, checksum,\n"
          "  tessera version and result-changing options. Exit code 1 when any input failed.\n"
          "  Every other option goes to `tessera analyze` (tessera analyze --help).\n");
}

/* A byte count with an optional binary suffix K, M or G (16G = 16 x 2^30); -1 when malformed. */
static double parse_bytes(const char *text) {
  char *end = NULL;
  double v = strtod(text, &end);
  if (end == text) return -1;
  static const char suffixes[] = "KMG";
  int letter = *end & ~0x20; /* upper case; 0 for a space, which strchr would find as the terminator */
  const char *unit = letter ? strchr(suffixes, letter) : NULL;
  if (*end && (!unit || end[1])) return -1;
  for (const char *u = suffixes; unit && u <= unit; ++u) v *= 1024.0;
  return v;
}

/* forwarded options that never change a result: resume ignores them */
static int result_neutral(const char *a) { return !strcmp(a, "--threads") || !strcmp(a, "--no-cl-cache"); }

/* Checks the forwarded options by letting analyze parse them (`analyze OPTIONS --help`): 0, or
 * CLI_USAGE after printing analyze's own message. */
static int check_analyze_options(const char *exe, char **forward, int n) {
  char **argv = malloc((size_t)(n + 4) * sizeof *argv);
  if (!argv) return CLI_FAIL;
  int k = 0;
  argv[k++] = (char *)exe;
  argv[k++] = "analyze";
  for (int i = 0; i < n; ++i) argv[k++] = forward[i];
  argv[k++] = "--help";
  argv[k] = NULL;
  int fd = memfd_create("tessera-batch-check", MFD_CLOEXEC);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  if (fd >= 0) posix_spawn_file_actions_adddup2(&fa, fd, 2);
  pid_t pid;
  int se = posix_spawn(&pid, exe, &fa, NULL, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  free(argv);
  if (se) {
    cli_error("batch: cannot run %s: %s", exe, strerror(se));
    if (fd >= 0) close(fd);
    return CLI_FAIL;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  int ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!ok) {
    char buf[2048] = "";
    ssize_t r = fd >= 0 ? pread(fd, buf, sizeof buf - 1, 0) : 0;
    if (r > 0) buf[r] = 0;
    char *nl = strchr(buf, '\n');
    if (nl) *nl = 0;
    cli_error("batch: analyze options refused: %s", buf[0] ? (strncmp(buf, "tessera: ", 9) ? buf : buf + 9) : "?");
  }
  if (fd >= 0) close(fd);
  return ok ? CLI_OK : CLI_USAGE;
}

static int make_dirs(const char *dir) {
  char *p = strdup(dir);
  if (!p) return -1;
  for (char *s = p + 1; *s; ++s)
    if (*s == '/') {
      *s = 0;
      if (mkdir(p, 0755) != 0 && errno != EEXIST) return free(p), -1;
      *s = '/';
    }
  int rc = (mkdir(p, 0755) == 0 || errno == EEXIST) ? 0 : -1;
  struct stat st;
  if (rc == 0 && (stat(p, &st) != 0 || !S_ISDIR(st.st_mode))) rc = -1, errno = ENOTDIR;
  free(p);
  return rc;
}

/* The inputs as JSON text for the other ranks, and back. */
static char *inputs_to_text(const batch_inputs *in) {
  cJSON *a = cJSON_CreateArray();
  for (size_t i = 0; i < in->n; ++i) {
    cJSON *e = cJSON_CreateArray();
    cJSON_AddItemToArray(e, cJSON_CreateString(in->v[i].given));
    cJSON_AddItemToArray(e, cJSON_CreateString(in->v[i].path));
    cJSON_AddItemToArray(e, cJSON_CreateString(in->v[i].name));
    cJSON_AddItemToArray(e, in->v[i].error ? cJSON_CreateString(in->v[i].error) : cJSON_CreateNull());
    cJSON_AddItemToArray(e, cJSON_CreateNumber((double)in->v[i].bytes));
    cJSON_AddItemToArray(a, e);
  }
  char *t = cJSON_PrintUnformatted(a);
  cJSON_Delete(a);
  return t;
}

static int inputs_from_text(const char *text, batch_inputs *in) {
  cJSON *a = cJSON_Parse(text);
  int n = cJSON_GetArraySize(a);
  in->v = calloc(n > 0 ? (size_t)n : 1, sizeof *in->v);
  if (!a || !in->v) return cJSON_Delete(a), -1;
  in->cap = (size_t)n;
  for (int i = 0; i < n; ++i) {
    const cJSON *e = cJSON_GetArrayItem(a, i);
    batch_input *b = &in->v[in->n++];
    b->given = strdup(cJSON_GetArrayItem(e, 0)->valuestring);
    b->path = strdup(cJSON_GetArrayItem(e, 1)->valuestring);
    b->name = strdup(cJSON_GetArrayItem(e, 2)->valuestring);
    const cJSON *err = cJSON_GetArrayItem(e, 3);
    b->error = cJSON_IsString(err) ? strdup(err->valuestring) : NULL;
    b->bytes = (int64_t)cJSON_GetArrayItem(e, 4)->valuedouble;
  }
  cJSON_Delete(a);
  return 0;
}

/* Threads per child: the cores this process may use, shared by its slots (and, when the MPI
 * starter did not bind ranks to cores, by the ranks on this node). */
static int threads_per_child(int jobs, int local_ranks) {
  cpu_set_t set;
  long online = sysconf(_SC_NPROCESSORS_ONLN);
  int cpus = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : (int)online;
  if (cpus < 1) cpus = 1;
  int share = jobs * ((online > 0 && cpus < online) ? 1 : local_ranks);
  int t = cpus / (share > 0 ? share : 1);
  return t > 0 ? t : 1;
}

/* The command line of batch: its own options, the inputs, and the options forwarded to analyze. */
typedef struct batch_args {
  const char *outdir;
  int jobs, quiet, verbose, no_mpi, user_threads;
  double timeout_s, max_memory;
  char **inputs, **forward; /* argv's words */
  int n_inputs, n_forward;
  cJSON *record_options; /* the forwarded options that can change a result */
} batch_args;

static void batch_args_free(batch_args *b) {
  free(b->inputs), free(b->forward);
  cJSON_Delete(b->record_options);
}

/* One option that analyze takes, forwarded (with its value) to every child: CLI_OK, or CLI_USAGE
 * after printing the error. */
static int forward_option(int argc, char **argv, int *i, batch_args *b) {
  const char *a = argv[*i];
  const cli_option_spec *spec = cli_analyze_option(a); /* the one list analyze parses by */
  if (!spec) {
    cli_error("batch: unknown option %s (tessera batch --help, tessera analyze --help)", a);
    return CLI_USAGE;
  }
  int value = spec->example != NULL;
  if (value && *i + 1 >= argc) {
    cli_error("batch: option %s needs a value", a);
    return CLI_USAGE;
  }
  if (!strcmp(a, "--threads")) b->user_threads = 1;
  b->forward[b->n_forward++] = argv[*i];
  if (value) b->forward[b->n_forward++] = argv[++*i];
  if (!result_neutral(a)) {
    cJSON_AddItemToArray(b->record_options, cJSON_CreateString(a));
    if (value) cJSON_AddItemToArray(b->record_options, cJSON_CreateString(argv[*i]));
  }
  return CLI_OK;
}

/* 1. The arguments: CLI_OK to run, CLI_USAGE or CLI_FAIL after printing the error, -1 after the
 * help. *b is the caller's to free (batch_args_free) in every case. */
static int parse_args(int argc, char **argv, batch_args *b) {
  memset(b, 0, sizeof *b);
  b->jobs = 1;
  b->inputs = calloc((size_t)argc + 1, sizeof *b->inputs), b->forward = calloc((size_t)argc + 1, sizeof *b->forward);
  b->record_options = cJSON_CreateArray();
  int rc = (!b->inputs || !b->forward || !b->record_options) ? CLI_FAIL : CLI_OK;
  for (int i = 0; i < argc && rc == CLI_OK; ++i) {
    const char *a = argv[i];
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return -1;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
      if (i + 1 >= argc) cli_error("batch: %s needs a folder", a), rc = CLI_USAGE;
      else b->outdir = argv[++i];
    } else if (!strcmp(a, "--jobs") || !strcmp(a, "-j")) {
      char *end = NULL;
      long v = i + 1 < argc ? strtol(argv[i + 1], &end, 10) : 0;
      if (i + 1 >= argc || *end || v < 1 || v > 1024)
        cli_error("batch: --jobs expects a count from 1 to 1024, got '%s'", i + 1 < argc ? argv[i + 1] : ""), rc = CLI_USAGE;
      else b->jobs = (int)v, ++i;
    } else if (!strcmp(a, "--quiet")) {
      b->quiet = 1, b->verbose = 0;
    } else if (!strcmp(a, "--verbose")) {
      b->verbose = 1, b->quiet = 0;
    } else if (!strcmp(a, "--no-mpi")) {
      b->no_mpi = 1;
    } else if (!strcmp(a, "--timeout")) {
      char *end = NULL;
      double v = i + 1 < argc ? strtod(argv[i + 1], &end) : 0;
      if (i + 1 >= argc || end == argv[i + 1] || *end || !(v > 0 && v < 1e9))
        cli_error("batch: --timeout expects a number of seconds > 0, got '%s'", i + 1 < argc ? argv[i + 1] : ""), rc = CLI_USAGE;
      else b->timeout_s = v, ++i;
    } else if (!strcmp(a, "--max-memory")) {
      double v = i + 1 < argc ? parse_bytes(argv[i + 1]) : -1;
      if (!(v >= 1 && v < 1e18))
        cli_error("batch: --max-memory expects a number of bytes (suffix K, M or G), got '%s'", i + 1 < argc ? argv[i + 1] : ""),
            rc = CLI_USAGE;
      else b->max_memory = v, ++i;
    } else if (a[0] == '-' && a[1]) {
      rc = forward_option(argc, argv, &i, b);
    } else {
      b->inputs[b->n_inputs++] = argv[i];
    }
  }
  if (rc == CLI_OK && (!b->n_inputs || !b->outdir)) {
    cli_error(!b->n_inputs ? "batch: no inputs" : "batch: -o OUTDIR is required");
    usage(stderr);
    rc = CLI_USAGE;
  }
  return rc;
}

/* 2. The inputs: rank 0 checks the forwarded options, creates OUTDIR and finds the input files;
 * under MPI every rank then learns whether the batch goes on, and the inputs. */
static int gather_inputs(const batch_args *b, const char *exe, int rank, int mpi, batch_inputs *in) {
  int rc = CLI_OK;
  char *text = NULL;
  size_t text_len = 0;
  if (rank == 0) {
    rc = check_analyze_options(exe, b->forward, b->n_forward);
    if (rc == CLI_OK && make_dirs(b->outdir)) {
      cli_error("%s: cannot create the output folder: %s", b->outdir, strerror(errno));
      rc = CLI_FAIL;
    }
    for (int i = 0; i < b->n_inputs && rc == CLI_OK; ++i)
      if (batch_inputs_add(in, b->inputs[i], b->outdir)) cli_error("batch: out of memory"), rc = CLI_FAIL;
    if (rc == CLI_OK && in->n == 0) {
      cli_error("batch: no input files found in %s%s", b->inputs[0], b->n_inputs > 1 ? " and the other arguments" : "");
      rc = CLI_FAIL;
    }
    if (rc == CLI_OK && mpi) {
      text = inputs_to_text(in);
      if (!text) rc = CLI_FAIL;
      else text_len = strlen(text);
    }
  }
  if (mpi && batch_mpi_bcast_int(&rc)) rc = CLI_FAIL;
  if (rc == CLI_OK && mpi) {
    if (batch_mpi_bcast_text(&text, &text_len)) rc = CLI_FAIL;
    else if (rank != 0 && inputs_from_text(text, in)) rc = CLI_FAIL;
  }
  free(text);
  return rc;
}

/* 4. The summaries on rank 0 (batch.json, batch.csv and the closing line): CLI_FAIL when any input
 * failed or they cannot be written. */
static int summarise(const batch_args *b, const batch_inputs *in, cJSON **records, int ranks, double wall) {
  int rc = CLI_OK;
  size_t failed = 0, skipped = 0;
  for (size_t i = 0; i < in->n; ++i) {
    if (!records[i]) { /* cannot happen: every input ends with a record */
      records[i] = cJSON_CreateObject();
      batch_record_status(records[i], "failed", "no result");
    }
    const cJSON *s = cJSON_GetObjectItemCaseSensitive(records[i], "status");
    if (!cJSON_IsString(s) || !strcmp(s->valuestring, "failed")) ++failed;
    else if (!strcmp(s->valuestring, "skipped")) ++skipped;
  }
  if (batch_write_summaries(b->outdir, in, records, b->record_options, b->jobs, ranks, wall)) rc = CLI_FAIL;
  else if (failed) rc = CLI_FAIL;
  char where[64] = "";
  if (ranks > 1) snprintf(where, sizeof where, " on %d ranks", ranks);
  if (!b->quiet)
    printf("tessera batch: %zu inputs: %zu ok, %zu skipped, %zu failed, %.2f s%s -> %s/batch.json\n", in->n,
           in->n - failed - skipped, skipped, failed, wall, where, b->outdir);
  return rc;
}

int cmd_batch(int argc, char **argv) {
  batch_args b;
  int rc = parse_args(argc, argv, &b);
  if (rc) {
    batch_args_free(&b);
    return rc < 0 ? CLI_OK : rc;
  }
  int rank = 0, ranks = 1, local_ranks = 1;
  int mpi = !b.no_mpi && batch_mpi_launched();
  if (mpi && batch_mpi_init(&argc, &argv, &rank, &ranks, &local_ranks)) {
    cli_error("batch: MPI_Init failed");
    batch_args_free(&b);
    return CLI_FAIL;
  }
  double t0 = tsr_now();
  char exe[4096];
  ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (len <= 0) strcpy(exe, "/proc/self/exe");
  else exe[len] = 0;

  batch_inputs in = {0};
  rc = gather_inputs(&b, exe, rank, mpi, &in);
  /* 3. every input in a child of its own, on this rank's slots and over the ranks */
  cJSON **records = NULL;
  if (rc == CLI_OK) {
    batch_context ctx = {.exe = exe,
                         .outdir = b.outdir,
                         .forward = b.forward,
                         .n_forward = b.n_forward,
                         .record_options = b.record_options,
                         .child_threads = b.user_threads ? 0 : threads_per_child(b.jobs, local_ranks),
                         .rank = rank,
                         .verbose = b.verbose,
                         .timeout_s = b.timeout_s,
                         .max_memory = b.max_memory};
    batch_progress_options po = {.quiet = b.quiet, .tty = isatty(2)};
    records = calloc(in.n ? in.n : 1, sizeof *records);
    if (!records || batch_schedule(&ctx, &in, b.jobs, &po, records)) {
      cli_error("batch: scheduling failed%s", mpi ? " (MPI)" : "");
      rc = CLI_FAIL;
    }
  }
  if (rank == 0 && records && rc == CLI_OK) rc = summarise(&b, &in, records, ranks, tsr_now() - t0);
  if (mpi) {
    fflush(stdout);
    if (batch_mpi_bcast_int(&rc)) rc = CLI_FAIL; /* every rank exits as rank 0 does */
    batch_mpi_finish();
  }
  if (records)
    for (size_t i = 0; i < in.n; ++i) cJSON_Delete(records[i]);
  free(records);
  batch_inputs_free(&in);
  batch_args_free(&b);
  return rc;
}
