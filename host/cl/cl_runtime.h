/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The OpenCL runtime behind tsr_device (internal).
 *
 * Every cl* call goes through TSR_CL_TRY, which turns a failure into a tsr_error naming the
 * call as written in the source and the error's symbolic name. A program that fails to
 * build prints its whole build log on stderr (and keeps it in cl->last_build_log) before the
 * one-line error is returned. Programs are built once per (name, options) and cached as
 * binaries on disk (see device.h). */
#ifndef TSR_CL_RUNTIME_H
#define TSR_CL_RUNTIME_H

#include "tessera/device.h"
#include "tessera/status.h"

#ifdef TESSERA_HAVE_OPENCL
#include <CL/cl.h>

enum { TSR_CL_MAX_PROGRAMS = 32 };

typedef struct tsr_cl {
  cl_platform_id platform;
  cl_device_id device;
  cl_context context;
  cl_command_queue queue;
  cl_device_type type;
  int vector_width;        /* lanes per work-item the kernels use (TSR_VW) */
  int compute_units;
  cl_ulong max_alloc;
  cl_ulong global_mem;
  char platform_name[256], platform_version[256];
  char device_name[256], device_version[256], driver_version[256];
  int cache_enabled;
  char cache_dir[1024];
  int verbose;
  struct {
    char key[800];
    cl_program program;
  } programs[TSR_CL_MAX_PROGRAMS];
  int n_programs;
  char *last_build_log;
  size_t program_cache_hits, program_builds;
} tsr_cl;

const char *tsr_cl_error_name(cl_int code);

#define TSR_CL_TRY(err, call)                                                                   \
  do {                                                                                          \
    cl_int tsr_cl_rc_ = (call);                                                                 \
    if (tsr_cl_rc_ != CL_SUCCESS)                                                               \
      return tsr_error_set((err), TSR_ERR_OPENCL, "OpenCL call %s failed: %s (%d)", #call,      \
                           tsr_cl_error_name(tsr_cl_rc_), (int)tsr_cl_rc_);                    \
  } while (0)

/* Opens the device the options select (see device.h). */
tsr_status tsr_cl_open(tsr_cl *cl, const tsr_device_options *options, tsr_error *err);
void tsr_cl_close(tsr_cl *cl);

/* The built program `name` (one of the programs listed in cl_runtime.c) with extra build
 * options appended to the standard ones (-DTSR_VW=<lanes> ...). Owned by cl. */
tsr_status tsr_cl_program(tsr_cl *cl, const char *name, const char *extra_options, cl_program *out, tsr_error *err);

/* A new kernel object (caller releases it). */
tsr_status tsr_cl_kernel(tsr_cl *cl, const char *program, const char *extra_options, const char *kernel,
                         cl_kernel *out, tsr_error *err);

/* A read-only device buffer holding `bytes` bytes of host data. On CPU devices the host
 * memory is used in place (CL_MEM_USE_HOST_PTR), elsewhere it is copied. */
tsr_status tsr_cl_buffer_in(tsr_cl *cl, const void *host, size_t bytes, cl_mem *out, tsr_error *err);
/* A write-only device buffer of `bytes` bytes. */
tsr_status tsr_cl_buffer_out(tsr_cl *cl, size_t bytes, cl_mem *out, tsr_error *err);

/* Sets kernel arguments: pairs of (size, pointer) terminated by size 0. */
tsr_status tsr_cl_set_args(cl_kernel k, tsr_error *err, ...);

/* Enqueues k over n work-items (rounded up to a multiple of `local`; the kernel checks its
 * bounds); nothing for n == 0. Errors name `name` and the error code. */
tsr_status tsr_cl_launch_1d(tsr_cl *cl, cl_kernel k, size_t n, size_t local, const char *name, tsr_error *err);
/* Blocking read of the first `bytes` bytes of b into dst (nothing for bytes == 0). */
tsr_status tsr_cl_read(tsr_cl *cl, cl_mem b, size_t bytes, void *dst, const char *name, tsr_error *err);

#endif /* TESSERA_HAVE_OPENCL */

/* Set by device.c: the struct behind the opaque tsr_device. */
struct tsr_device {
  tsr_device_kind kind; /* TSR_DEVICE_CPU or TSR_DEVICE_OPENCL after opening */
  int threads;
  char description[600];
#ifdef TESSERA_HAVE_OPENCL
  tsr_cl cl;
#endif
};

#endif
