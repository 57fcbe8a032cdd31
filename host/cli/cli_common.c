/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Common options, loading and error reporting of the tessera command line. */
#include <stdarg.h>
#include <stdlib.h>
#include <malloc.h>
#include <string.h>

#include "cli.h"
#include "tessera/moments.h"
#include "util.h"

const char *const cli_common_help =
    "  --device auto|cpu|opencl   where kernels run (default auto: OpenCL if a fp64 device exists)\n"
    "  --cl-device SEL            OpenCL device: P:D, flat index, or name substring (env TESSERA_CL_DEVICE)\n"
    "  --no-cl-cache              do not read or write cached OpenCL program binaries\n"
    "  --threads N                CPU threads (default: all cores)\n"
    "  --weld-tolerance T         weld tolerance, relative to the bounding-box diagonal (default 1e-6)\n"
    "  --weld-absolute T          weld tolerance as a length in scene units\n"
    "  --weld-exact               weld bitwise-identical positions only\n"
    "  --loader auto|native|assimp  scene reader (default auto: native OBJ/PLY/STL/OFF, Assimp otherwise)\n"
    "  --quiet, --verbose         less or more on stderr\n";

void cli_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("tessera: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

int cli_fail(const tsr_error *e) {
  cli_error("%s", e->message);
  return CLI_FAIL;
}

void cli_verbose(const cli_options *o, const char *fmt, ...) {
  if (!o->verbose) return;
  va_list ap;
  va_start(ap, fmt);
  fputs("tessera: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

static int parse_double(const char *opt, const char *s, double *out) {
  char *end = NULL;
  double v = strtod(s, &end);
  if (!s[0] || *end || !(v >= 0) || v != v || v > 1e300) {
    cli_error("%s expects a non-negative number, got '%s'", opt, s);
    return -1;
  }
  *out = v;
  return 0;
}

int cli_common_option(int argc, char **argv, int *i, cli_options *o) {
  const char *a = argv[*i];
  const char *v = (*i + 1 < argc) ? argv[*i + 1] : NULL;
#define NEED_VALUE()                                  \
  do {                                                \
    if (!v) {                                         \
      cli_error("option %s needs a value", a);        \
      return -1;                                      \
    }                                                 \
    ++*i;                                             \
  } while (0)
  if (!strcmp(a, "--device")) {
    NEED_VALUE();
    if (!strcmp(v, "auto")) o->device.kind = TSR_DEVICE_AUTO;
    else if (!strcmp(v, "cpu")) o->device.kind = TSR_DEVICE_CPU;
    else if (!strcmp(v, "opencl")) o->device.kind = TSR_DEVICE_OPENCL;
    else {
      cli_error("--device expects auto, cpu or opencl, got '%s'", v);
      return -1;
    }
    return 1;
  }
  if (!strcmp(a, "--cl-device")) {
    NEED_VALUE();
    o->device.selector = v;
    if (o->device.kind == TSR_DEVICE_AUTO) o->device.kind = TSR_DEVICE_OPENCL;
    return 1;
  }
  if (!strcmp(a, "--no-cl-cache")) {
    o->device.no_cache = 1;
    return 1;
  }
  if (!strcmp(a, "--threads")) {
    NEED_VALUE();
    char *end;
    long n = strtol(v, &end, 10);
    if (*end || n < 1 || n > 4096) {
      cli_error("--threads expects a count from 1 to 4096, got '%s'", v);
      return -1;
    }
    o->device.threads = o->weld.threads = o->load.threads = (int)n;
    return 1;
  }
  if (!strcmp(a, "--weld-tolerance") || !strcmp(a, "--weld-absolute")) {
    NEED_VALUE();
    if (parse_double(a, v, &o->weld.tolerance)) return -1;
    o->weld.absolute = !strcmp(a, "--weld-absolute");
    if (o->weld.tolerance == 0) o->weld.exact = 1;
    return 1;
  }
  if (!strcmp(a, "--weld-exact")) {
    o->weld.exact = 1;
    return 1;
  }
  if (!strcmp(a, "--loader")) {
    NEED_VALUE();
    if (!strcmp(v, "auto")) o->load.loader = TSR_LOADER_AUTO;
    else if (!strcmp(v, "native")) o->load.loader = TSR_LOADER_NATIVE;
    else if (!strcmp(v, "assimp")) o->load.loader = TSR_LOADER_ASSIMP;
    else {
      cli_error("--loader expects auto, native or assimp, got '%s'", v);
      return -1;
    }
    return 1;
  }
  if (!strcmp(a, "--quiet")) {
    o->quiet = 1, o->verbose = 0;
    return 1;
  }
  if (!strcmp(a, "--verbose")) {
    o->verbose = 1, o->quiet = 0;
    o->device.verbose = 1;
    return 1;
  }
#undef NEED_VALUE
  return 0;
}

int cli_load(const cli_options *o, tsr_soup *soup, double *seconds) {
  tsr_error e;
  double t0 = tsr_now();
  if (tsr_soup_load(soup, o->input, &o->load, &e)) return cli_fail(&e);
  *seconds = tsr_now() - t0;
  if (!o->quiet) /* what the loader accepted although it is not strictly valid */
    for (size_t i = 0; i < soup->n_warnings; ++i) fprintf(stderr, "tessera: warning: %s\n", soup->warnings[i]);
  cli_verbose(o, "loaded %s: %zu triangles, %zu vertices, %zu meshes in %.3f s", o->input, soup->n_triangles,
              soup->n_vertices, soup->n_meshes, *seconds);
  return CLI_OK;
}

int cli_open_device(const cli_options *o, tsr_device **dev) {
  tsr_error e;
  if (tsr_device_open(&o->device, dev, &e)) return cli_fail(&e);
  cli_verbose(o, "device: %s", tsr_device_description(*dev));
  return CLI_OK;
}

void cli_json_begin(tsr_json *j, FILE *fp, int pretty_depth, const char *format) {
  tsr_json_init(j, fp, pretty_depth);
  tsr_json_object(j);
  tsr_json_kstring(j, "format", format);
  tsr_json_kint(j, "format_version", 1);
  tsr_json_kstring(j, "tessera_version", TESSERA_VERSION_STRING);
}

void cli_json_input_summary(tsr_json *j, const tsr_soup *soup) {
  tsr_json_key(j, "files");
  tsr_json_array(j);
  for (size_t i = 0; i < soup->n_files; ++i) tsr_json_string(j, soup->files[i]);
  tsr_json_array_end(j);
  tsr_json_kint(j, "triangles", (int64_t)soup->n_triangles);
  tsr_json_kint(j, "vertices", (int64_t)soup->n_vertices);
  tsr_json_kint(j, "meshes", (int64_t)soup->n_meshes);
}

int cli_positional(const char *cmd, const char *a, cli_options *o, void (*usage)(FILE *)) {
  if (a[0] == '-' && a[1]) {
    cli_error("%s: unknown option or missing value: %s", cmd, a);
    usage(stderr);
    return CLI_USAGE;
  }
  if (o->input) {
    cli_error("%s: more than one input given ('%s' and '%s')", cmd, o->input, a);
    return CLI_USAGE;
  }
  o->input = a;
  return CLI_OK;
}

int cli_moment_order(const char *s, int *order) {
  char *end;
  long v = strtol(s, &end, 10);
  if (*end || v < 2 || v > 2 * TSR_MOMENT_MAX_P || (v & 1)) {
    cli_error("--order expects an even number from 2 to %d, got '%s'", 2 * TSR_MOMENT_MAX_P, s);
    return CLI_USAGE;
  }
  *order = (int)v;
  return CLI_OK;
}

/* The per-triangle stages (load, weld, edges, tile sums, moments) each allocate and free arrays
 * of hundreds of megabytes. By default every one is a fresh mapping whose pages the kernel
 * zeroes on first touch, which on this project's machines costs about 1 s per GB and does not
 * get faster with threads (16-27 % of the samples of `tiles` on a 12.7 M-triangle soup); kept in
 * the heap instead, freed arrays are reused as they are. `tiles` and `moments` keep memory to
 * the end; `analyze` and `symmetry` only while building the tiles, then give it back
 * (cli_memory_release): kept from the load through the moments, the heap fragmented and
 * the 10^7-triangle analyze peaked at 1.23 GB instead of 0.95 GB. */
void cli_memory_keep(void) {
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
}

void cli_release_after_tiles(tsr_pipeline_stage stage, const char *what, void *user) {
  (void)what, (void)user;
  if (stage == TSR_STAGE_MOMENTS) cli_memory_release();
}

void cli_memory_release(void) {
  malloc_trim(0);
  mallopt(M_MMAP_MAX, 65536); /* glibc's defaults */
  mallopt(M_TRIM_THRESHOLD, 128 * 1024);
}

