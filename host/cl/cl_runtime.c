/* SPDX-License-Identifier: GPL-3.0-or-later */
/* OpenCL device discovery, checked calls, program building and the binary program cache.
 * The kernels are the .cl files of kernels/, embedded at build time by
 * cmake/embed_kernel.cmake with a "#line 1" directive so build logs name the real file. */
#ifdef TESSERA_HAVE_OPENCL
#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "atomic_file.h"
#include "cl_runtime.h"
#include "util.h"

/* ---- embedded kernel sources -------------------------------------------------------- */
extern const char tsr_src_tsr_common_h[];
extern const char tsr_src_tile_sums_cl[];
extern const char tsr_src_tsr_quadrature_h[];
extern const char tsr_src_tsr_monomials_h[];
extern const char tsr_src_moments_cl[];
extern const char tsr_src_tsr_moments_cpu_h[];
extern const char tsr_src_distance_cl[];
extern const char tsr_src_meanshift_cl[];

typedef struct {
  const char *name;
  const char *sources[8];
} program_def;

static const program_def kPrograms[] = {
    {"tile_sums", {tsr_src_tsr_common_h, tsr_src_tile_sums_cl, NULL}},
    {"moments",
     {tsr_src_tsr_common_h, tsr_src_tsr_quadrature_h, tsr_src_tsr_monomials_h, tsr_src_tsr_moments_cpu_h, tsr_src_moments_cl, NULL}},
    {"distance", {tsr_src_tsr_common_h, tsr_src_distance_cl, NULL}},
    {"meanshift", {tsr_src_tsr_common_h, tsr_src_meanshift_cl, NULL}},
};

const char *tsr_cl_error_name(cl_int code) {
  switch (code) {
#define E(x) \
  case x: return #x;
    E(CL_SUCCESS) E(CL_DEVICE_NOT_FOUND) E(CL_DEVICE_NOT_AVAILABLE) E(CL_COMPILER_NOT_AVAILABLE)
    E(CL_MEM_OBJECT_ALLOCATION_FAILURE) E(CL_OUT_OF_RESOURCES) E(CL_OUT_OF_HOST_MEMORY)
    E(CL_PROFILING_INFO_NOT_AVAILABLE) E(CL_MEM_COPY_OVERLAP) E(CL_IMAGE_FORMAT_MISMATCH)
    E(CL_IMAGE_FORMAT_NOT_SUPPORTED) E(CL_BUILD_PROGRAM_FAILURE) E(CL_MAP_FAILURE)
    E(CL_MISALIGNED_SUB_BUFFER_OFFSET) E(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    E(CL_COMPILE_PROGRAM_FAILURE) E(CL_LINKER_NOT_AVAILABLE) E(CL_LINK_PROGRAM_FAILURE)
    E(CL_DEVICE_PARTITION_FAILED) E(CL_KERNEL_ARG_INFO_NOT_AVAILABLE) E(CL_INVALID_VALUE)
    E(CL_INVALID_DEVICE_TYPE) E(CL_INVALID_PLATFORM) E(CL_INVALID_DEVICE) E(CL_INVALID_CONTEXT)
    E(CL_INVALID_QUEUE_PROPERTIES) E(CL_INVALID_COMMAND_QUEUE) E(CL_INVALID_HOST_PTR)
    E(CL_INVALID_MEM_OBJECT) E(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR) E(CL_INVALID_IMAGE_SIZE)
    E(CL_INVALID_SAMPLER) E(CL_INVALID_BINARY) E(CL_INVALID_BUILD_OPTIONS) E(CL_INVALID_PROGRAM)
    E(CL_INVALID_PROGRAM_EXECUTABLE) E(CL_INVALID_KERNEL_NAME) E(CL_INVALID_KERNEL_DEFINITION)
    E(CL_INVALID_KERNEL) E(CL_INVALID_ARG_INDEX) E(CL_INVALID_ARG_VALUE) E(CL_INVALID_ARG_SIZE)
    E(CL_INVALID_KERNEL_ARGS) E(CL_INVALID_WORK_DIMENSION) E(CL_INVALID_WORK_GROUP_SIZE)
    E(CL_INVALID_WORK_ITEM_SIZE) E(CL_INVALID_GLOBAL_OFFSET) E(CL_INVALID_EVENT_WAIT_LIST)
    E(CL_INVALID_EVENT) E(CL_INVALID_OPERATION) E(CL_INVALID_GL_OBJECT) E(CL_INVALID_BUFFER_SIZE)
    E(CL_INVALID_MIP_LEVEL) E(CL_INVALID_GLOBAL_WORK_SIZE) E(CL_INVALID_PROPERTY)
    E(CL_INVALID_IMAGE_DESCRIPTOR) E(CL_INVALID_COMPILER_OPTIONS) E(CL_INVALID_LINKER_OPTIONS)
    E(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef E
  case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
  default: return "unknown OpenCL error";
  }
}

/* ---- device discovery ---------------------------------------------------------------- */
typedef struct {
  cl_platform_id platform;
  cl_device_id device;
  int platform_index, device_index, flat_index;
  char platform_name[256], device_name[256];
  cl_device_type type;
  cl_uint compute_units;
  int fp64;
  cl_ulong global_mem;
} found_device;

static int enumerate(found_device *out, int cap) {
  cl_uint np = 0;
  if (clGetPlatformIDs(0, NULL, &np) != CL_SUCCESS || np == 0) return 0;
  cl_platform_id plats[16];
  if (np > 16) np = 16;
  if (clGetPlatformIDs(np, plats, NULL) != CL_SUCCESS) return 0;
  int n = 0;
  for (cl_uint p = 0; p < np; ++p) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS || nd == 0) continue;
    cl_device_id devs[32];
    if (nd > 32) nd = 32;
    if (clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, nd, devs, NULL) != CL_SUCCESS) continue;
    for (cl_uint d = 0; d < nd && n < cap; ++d) {
      found_device *f = &out[n];
      memset(f, 0, sizeof *f);
      f->platform = plats[p], f->device = devs[d];
      f->platform_index = (int)p, f->device_index = (int)d, f->flat_index = n;
      clGetPlatformInfo(plats[p], CL_PLATFORM_NAME, sizeof f->platform_name, f->platform_name, NULL);
      clGetDeviceInfo(devs[d], CL_DEVICE_NAME, sizeof f->device_name, f->device_name, NULL);
      clGetDeviceInfo(devs[d], CL_DEVICE_TYPE, sizeof f->type, &f->type, NULL);
      clGetDeviceInfo(devs[d], CL_DEVICE_MAX_COMPUTE_UNITS, sizeof f->compute_units, &f->compute_units, NULL);
      clGetDeviceInfo(devs[d], CL_DEVICE_GLOBAL_MEM_SIZE, sizeof f->global_mem, &f->global_mem, NULL);
      cl_device_fp_config fp = 0;
      if (clGetDeviceInfo(devs[d], CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp, &fp, NULL) != CL_SUCCESS) fp = 0;
      f->fp64 = fp != 0;
      ++n;
    }
  }
  return n;
}

static const char *type_name(cl_device_type t) {
  if (t & CL_DEVICE_TYPE_GPU) return "GPU";
  if (t & CL_DEVICE_TYPE_CPU) return "CPU";
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

int tsr_device_list(char *buf, size_t size) {
  if (size) buf[0] = '\0';
  found_device devs[64];
  int n = enumerate(devs, 64);
  size_t len = 0;
  for (int i = 0; i < n && len < size; ++i) {
    int w = snprintf(buf + len, size - len, "%d:%d  [%d]  %s / %s  (%s, %u compute units, %.1f GiB, fp64 %s)\n",
                     devs[i].platform_index, devs[i].device_index, devs[i].flat_index, devs[i].platform_name,
                     devs[i].device_name, type_name(devs[i].type), devs[i].compute_units,
                     (double)devs[i].global_mem / (1024.0 * 1024 * 1024), devs[i].fp64 ? "yes" : "no");
    if (w < 0) break;
    len += (size_t)w;
  }
  return n;
}

static int icontains(const char *hay, const char *needle) {
  size_t n = strlen(needle);
  for (; *hay; ++hay) {
    size_t i = 0;
    while (i < n && hay[i] && tolower((unsigned char)hay[i]) == tolower((unsigned char)needle[i])) ++i;
    if (i == n) return 1;
  }
  return n == 0;
}

static tsr_status pick_device(const char *selector, found_device *devs, int n, int *chosen, tsr_error *err) {
  *chosen = -1;
  if (!selector || !*selector) {
    for (int i = 0; i < n; ++i)
      if (devs[i].fp64) {
        *chosen = i;
        return TSR_OK;
      }
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "no OpenCL device supports double precision (found %d device(s))", n);
  }
  int p = -1, d = -1;
  char tail;
  if (sscanf(selector, "%d:%d%c", &p, &d, &tail) == 2) {
    for (int i = 0; i < n; ++i)
      if (devs[i].platform_index == p && devs[i].device_index == d) *chosen = i;
    if (*chosen < 0) return tsr_error_set(err, TSR_ERR_ARGUMENT, "OpenCL device %d:%d does not exist (see `tessera devices`)", p, d);
  } else if (sscanf(selector, "%d%c", &d, &tail) == 1) {
    if (d < 0 || d >= n) return tsr_error_set(err, TSR_ERR_ARGUMENT, "OpenCL device index %d does not exist (%d found)", d, n);
    *chosen = d;
  } else {
    for (int i = 0; i < n && *chosen < 0; ++i)
      if (icontains(devs[i].device_name, selector) || icontains(devs[i].platform_name, selector)) *chosen = i;
    if (*chosen < 0) return tsr_error_set(err, TSR_ERR_ARGUMENT, "no OpenCL device matches '%s' (see `tessera devices`)", selector);
  }
  if (!devs[*chosen].fp64)
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "OpenCL device '%s' has no double precision (cl_khr_fp64)",
                         devs[*chosen].device_name);
  return TSR_OK;
}

static void default_cache_dir(const tsr_device_options *o, char *dir, size_t size, int *enabled) {
  *enabled = !o->no_cache;
  const char *env = getenv("TESSERA_CL_CACHE");
  if (env && (!strcmp(env, "off") || !strcmp(env, "0") || !strcmp(env, "none"))) *enabled = 0;
  if (o->cache_dir && *o->cache_dir)
    snprintf(dir, size, "%s", o->cache_dir);
  else if (env && *env && *enabled)
    snprintf(dir, size, "%s", env);
  else if (getenv("XDG_CACHE_HOME") && *getenv("XDG_CACHE_HOME"))
    snprintf(dir, size, "%s/tessera", getenv("XDG_CACHE_HOME"));
  else if (getenv("HOME") && *getenv("HOME"))
    snprintf(dir, size, "%s/.cache/tessera", getenv("HOME"));
  else
    *enabled = 0;
}

tsr_status tsr_cl_open(tsr_cl *cl, const tsr_device_options *o, tsr_error *err) {
  memset(cl, 0, sizeof *cl);
  found_device devs[64];
  int n = enumerate(devs, 64);
  if (n == 0) return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "no OpenCL platform or device found (is an ICD such as pocl-opencl-icd installed?)");
  const char *sel = o->selector ? o->selector : getenv("TESSERA_CL_DEVICE");
  int chosen;
  tsr_status st = pick_device(sel, devs, n, &chosen, err);
  if (st) return st;
  found_device *f = &devs[chosen];
  cl->platform = f->platform;
  cl->device = f->device;
  cl->type = f->type;
  cl->compute_units = (int)f->compute_units;
  cl->verbose = o->verbose;
  snprintf(cl->platform_name, sizeof cl->platform_name, "%s", f->platform_name);
  snprintf(cl->device_name, sizeof cl->device_name, "%s", f->device_name);
  clGetPlatformInfo(cl->platform, CL_PLATFORM_VERSION, sizeof cl->platform_version, cl->platform_version, NULL);
  clGetDeviceInfo(cl->device, CL_DEVICE_VERSION, sizeof cl->device_version, cl->device_version, NULL);
  clGetDeviceInfo(cl->device, CL_DRIVER_VERSION, sizeof cl->driver_version, cl->driver_version, NULL);
  TSR_CL_TRY(err, clGetDeviceInfo(cl->device, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof cl->max_alloc, &cl->max_alloc, NULL));
  TSR_CL_TRY(err, clGetDeviceInfo(cl->device, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof cl->global_mem, &cl->global_mem, NULL));
  cl_uint vw = 1;
  clGetDeviceInfo(cl->device, CL_DEVICE_PREFERRED_VECTOR_WIDTH_DOUBLE, sizeof vw, &vw, NULL);
  /* GPUs run one triangle per lane already; CPUs get explicit vectors of their width. */
  cl->vector_width = (cl->type & CL_DEVICE_TYPE_CPU) ? (int)vw : 1;
  const char *env_vw = getenv("TESSERA_CL_VW");
  if (env_vw && *env_vw) cl->vector_width = atoi(env_vw);
  if (cl->vector_width != 1 && cl->vector_width != 2 && cl->vector_width != 4 && cl->vector_width != 8 &&
      cl->vector_width != 16)
    cl->vector_width = 1;
  cl_int rc;
  cl_context_properties props[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)cl->platform, 0};
  cl->context = clCreateContext(props, 1, &cl->device, NULL, NULL, &rc);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateContext failed: %s (%d)", tsr_cl_error_name(rc), (int)rc);
  cl->queue = clCreateCommandQueue(cl->context, cl->device, 0, &rc);
  if (rc != CL_SUCCESS) {
    clReleaseContext(cl->context);
    cl->context = NULL;
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateCommandQueue failed: %s (%d)", tsr_cl_error_name(rc), (int)rc);
  }
  default_cache_dir(o, cl->cache_dir, sizeof cl->cache_dir, &cl->cache_enabled);
  return TSR_OK;
}

void tsr_cl_close(tsr_cl *cl) {
  for (int i = 0; i < cl->n_programs; ++i) clReleaseProgram(cl->programs[i].program);
  if (cl->queue) clReleaseCommandQueue(cl->queue);
  if (cl->context) clReleaseContext(cl->context);
  free(cl->last_build_log);
  memset(cl, 0, sizeof *cl);
}

/* ---- programs ----------------------------------------------------------------------- */
static uint64_t fnv1a(uint64_t h, const char *s) {
  for (; *s; ++s) h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
  return (h ^ 0xff) * 0x100000001b3ull; /* separator so "ab"+"c" != "a"+"bc" */
}

static void mkdir_p(const char *dir) {
  char tmp[1024];
  snprintf(tmp, sizeof tmp, "%s", dir);
  for (char *p = tmp + 1; *p; ++p)
    if (*p == '/') {
      *p = '\0';
      mkdir(tmp, 0755);
      *p = '/';
    }
  mkdir(tmp, 0755);
}

static char *build_log(tsr_cl *cl, cl_program prog) {
  size_t len = 0;
  if (clGetProgramBuildInfo(prog, cl->device, CL_PROGRAM_BUILD_LOG, 0, NULL, &len) != CL_SUCCESS) return NULL;
  char *log = malloc(len + 1);
  if (!log) return NULL;
  if (clGetProgramBuildInfo(prog, cl->device, CL_PROGRAM_BUILD_LOG, len, log, NULL) != CL_SUCCESS) len = 0;
  log[len] = '\0';
  return log;
}

static cl_program load_cached(tsr_cl *cl, const char *path, const char *options) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  if (n <= 0) {
    fclose(f);
    return NULL;
  }
  unsigned char *bin = malloc((size_t)n);
  if (!bin || fread(bin, 1, (size_t)n, f) != (size_t)n) {
    free(bin);
    fclose(f);
    return NULL;
  }
  fclose(f);
  size_t len = (size_t)n;
  const unsigned char *bins[1] = {bin};
  cl_int status, rc;
  cl_program prog = clCreateProgramWithBinary(cl->context, 1, &cl->device, &len, bins, &status, &rc);
  free(bin);
  if (rc != CL_SUCCESS || status != CL_SUCCESS) {
    if (prog) clReleaseProgram(prog);
    return NULL;
  }
  if (clBuildProgram(prog, 1, &cl->device, options, NULL, NULL) != CL_SUCCESS) {
    clReleaseProgram(prog);
    return NULL;
  }
  return prog;
}

static void store_cached(tsr_cl *cl, cl_program prog, const char *path) {
  size_t size = 0;
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, NULL) != CL_SUCCESS || size == 0) return;
  unsigned char *bin = malloc(size);
  if (!bin) return;
  unsigned char *bins[1] = {bin};
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARIES, sizeof bins, bins, NULL) == CL_SUCCESS) {
    mkdir_p(cl->cache_dir);
    tsr_atomic_file af;
    if (tsr_atomic_open(&af, path, NULL) == TSR_OK) {
      fwrite(bin, 1, size, af.fp);
      tsr_atomic_commit(&af, NULL); /* a cache that cannot be written is not an error */
    }
  }
  free(bin);
}

tsr_status tsr_cl_program(tsr_cl *cl, const char *name, const char *extra, cl_program *out, tsr_error *err) {
  char options[512];
  const char *env_opts = getenv("TESSERA_CL_OPTIONS"); /* for experiments: appended to every build */
  snprintf(options, sizeof options, "-cl-std=CL1.2 -DTSR_OPENCL=1 -DTSR_VW=%d %s %s", cl->vector_width, extra ? extra : "",
           env_opts ? env_opts : "");
  char key[800];
  snprintf(key, sizeof key, "%s|%s", name, options);
  for (int i = 0; i < cl->n_programs; ++i)
    if (!strcmp(cl->programs[i].key, key)) {
      *out = cl->programs[i].program;
      return TSR_OK;
    }
  if (cl->n_programs == TSR_CL_MAX_PROGRAMS) return tsr_error_set(err, TSR_ERR_OPENCL, "too many OpenCL program variants");
  const program_def *def = NULL;
  for (size_t i = 0; i < sizeof kPrograms / sizeof kPrograms[0]; ++i)
    if (!strcmp(kPrograms[i].name, name)) def = &kPrograms[i];
  if (!def) return tsr_error_set(err, TSR_ERR_ARGUMENT, "no OpenCL program named '%s'", name);
  cl_uint nsrc = 0;
  while (nsrc < 8 && def->sources[nsrc]) ++nsrc;

  uint64_t h = 0xcbf29ce484222325ull;
  for (cl_uint i = 0; i < nsrc; ++i) h = fnv1a(h, def->sources[i]);
  h = fnv1a(h, options), h = fnv1a(h, cl->device_name), h = fnv1a(h, cl->device_version);
  h = fnv1a(h, cl->driver_version), h = fnv1a(h, cl->platform_name), h = fnv1a(h, cl->platform_version);
  char path[1200];
  snprintf(path, sizeof path, "%s/%s-%016llx.bin", cl->cache_dir, name, (unsigned long long)h);

  cl_program prog = NULL;
  if (cl->cache_enabled) {
    prog = load_cached(cl, path, options);
    if (prog) {
      cl->program_cache_hits++;
      if (cl->verbose) fprintf(stderr, "tessera: OpenCL program %s loaded from cache %s\n", name, path);
    }
  }
  if (!prog) {
    cl_int rc;
    prog = clCreateProgramWithSource(cl->context, nsrc, (const char **)def->sources, NULL, &rc);
    if (rc != CL_SUCCESS)
      return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateProgramWithSource(%s) failed: %s (%d)", name,
                           tsr_cl_error_name(rc), (int)rc);
    rc = clBuildProgram(prog, 1, &cl->device, options, NULL, NULL);
    char *log = build_log(cl, prog);
    if (rc != CL_SUCCESS) {
      free(cl->last_build_log);
      cl->last_build_log = log;
      fprintf(stderr, "tessera: build log of OpenCL program %s (options: %s) on %s:\n%s\n", name, options,
              cl->device_name, log ? log : "(no log)");
      clReleaseProgram(prog);
      return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clBuildProgram(%s) failed: %s (%d); build log above",
                           name, tsr_cl_error_name(rc), (int)rc);
    }
    if (cl->verbose && log && log[0] && strspn(log, " \t\r\n") != strlen(log))
      fprintf(stderr, "tessera: build log of %s:\n%s\n", name, log);
    free(log);
    cl->program_builds++;
    if (cl->cache_enabled) store_cached(cl, prog, path);
  }
  snprintf(cl->programs[cl->n_programs].key, sizeof cl->programs[cl->n_programs].key, "%s", key);
  cl->programs[cl->n_programs].program = prog;
  cl->n_programs++;
  *out = prog;
  return TSR_OK;
}

tsr_status tsr_cl_kernel(tsr_cl *cl, const char *program, const char *extra, const char *kernel, cl_kernel *out,
                         tsr_error *err) {
  cl_program prog;
  tsr_status st = tsr_cl_program(cl, program, extra, &prog, err);
  if (st) return st;
  cl_int rc;
  *out = clCreateKernel(prog, kernel, &rc);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateKernel(%s) failed: %s (%d)", kernel,
                         tsr_cl_error_name(rc), (int)rc);
  return TSR_OK;
}

tsr_status tsr_cl_buffer_in(tsr_cl *cl, const void *host, size_t bytes, cl_mem *out, tsr_error *err) {
  cl_int rc;
  static const char dummy[8];
  if (bytes == 0) {
    bytes = sizeof dummy;
    host = dummy;
  }
  if (bytes > cl->max_alloc)
    return tsr_error_set(err, TSR_ERR_MEMORY, "buffer of %zu bytes exceeds the device's largest allocation (%llu)", bytes,
                         (unsigned long long)cl->max_alloc);
  cl_mem_flags flags = CL_MEM_READ_ONLY | ((cl->type & CL_DEVICE_TYPE_CPU) ? CL_MEM_USE_HOST_PTR : CL_MEM_COPY_HOST_PTR);
  *out = clCreateBuffer(cl->context, flags, bytes, (void *)host, &rc);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateBuffer(%zu bytes, input) failed: %s (%d)", bytes,
                         tsr_cl_error_name(rc), (int)rc);
  return TSR_OK;
}

tsr_status tsr_cl_buffer_out(tsr_cl *cl, size_t bytes, cl_mem *out, tsr_error *err) {
  cl_int rc;
  if (bytes == 0) bytes = 8;
  if (bytes > cl->max_alloc)
    return tsr_error_set(err, TSR_ERR_MEMORY, "buffer of %zu bytes exceeds the device's largest allocation (%llu)", bytes,
                         (unsigned long long)cl->max_alloc);
  *out = clCreateBuffer(cl->context, CL_MEM_READ_WRITE, bytes, NULL, &rc);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clCreateBuffer(%zu bytes, output) failed: %s (%d)", bytes,
                         tsr_cl_error_name(rc), (int)rc);
  /* Tests set TESSERA_CL_POISON=1: output buffers start as all-ones bytes (NaN as double,
   * 0xffffffff as uint) so an element a kernel forgets to write cannot pass a comparison. */
  const char *poison = getenv("TESSERA_CL_POISON");
  if (poison && *poison == '1') {
    const cl_uchar ones = 0xff;
    rc = clEnqueueFillBuffer(cl->queue, *out, &ones, 1, 0, bytes, 0, NULL, NULL);
    if (rc == CL_SUCCESS) rc = clFinish(cl->queue);
    if (rc != CL_SUCCESS) {
      clReleaseMemObject(*out);
      *out = NULL;
      return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clEnqueueFillBuffer(poison) failed: %s (%d)",
                           tsr_cl_error_name(rc), (int)rc);
    }
  }
  return TSR_OK;
}

tsr_status tsr_cl_set_args(cl_kernel k, tsr_error *err, ...) {
  va_list ap;
  va_start(ap, err);
  for (cl_uint i = 0;; ++i) {
    size_t size = va_arg(ap, size_t);
    if (size == 0) break;
    const void *ptr = va_arg(ap, const void *);
    cl_int rc = clSetKernelArg(k, i, size, ptr);
    if (rc != CL_SUCCESS) {
      va_end(ap);
      return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clSetKernelArg(%u) failed: %s (%d)", i, tsr_cl_error_name(rc), (int)rc);
    }
  }
  va_end(ap);
  return TSR_OK;
}

tsr_status tsr_cl_launch_1d(tsr_cl *cl, cl_kernel k, size_t n, size_t local, const char *name, tsr_error *err) {
  if (n == 0) return TSR_OK;
  size_t global = (n + local - 1) / local * local;
  cl_int rc = clEnqueueNDRangeKernel(cl->queue, k, 1, NULL, &global, &local, 0, NULL, NULL);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clEnqueueNDRangeKernel(%s) failed: %s (%d)", name,
                         tsr_cl_error_name(rc), (int)rc);
  return TSR_OK;
}

tsr_status tsr_cl_read(tsr_cl *cl, cl_mem b, size_t bytes, void *dst, const char *name, tsr_error *err) {
  if (bytes == 0) return TSR_OK;
  cl_int rc = clEnqueueReadBuffer(cl->queue, b, CL_TRUE, 0, bytes, dst, 0, NULL, NULL);
  if (rc != CL_SUCCESS)
    return tsr_error_set(err, TSR_ERR_OPENCL, "OpenCL call clEnqueueReadBuffer(%s) failed: %s (%d)", name,
                         tsr_cl_error_name(rc), (int)rc);
  return TSR_OK;
}

#else
#include <stddef.h>
#include "tessera/device.h"
int tsr_device_list(char *buf, size_t size) {
  if (size) buf[0] = '\0';
  return 0;
}
#endif
