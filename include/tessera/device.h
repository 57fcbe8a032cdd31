/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — where the heavy stages run.
 *
 * A tsr_device is either the plain C reference path ("cpu", always available, OpenMP
 * threads) or one OpenCL device. Every stage that has a kernel takes a tsr_device and gives
 * the same result on both within the tolerances documented with that stage.
 *
 * Choosing an OpenCL device: `selector` (or, when it is NULL, the environment variable
 * TESSERA_CL_DEVICE) is either "P:D" (platform and device index as `tessera devices` lists
 * them), "D" (device index in the flat list), or a case-insensitive substring of the
 * platform or device name (e.g. "pocl", "nvidia", "H100"). Without a selector the first
 * device that supports double precision is used.
 *
 * Programs are cached per device (binary, keyed by the source text, build options, device,
 * driver version and platform) under `cache_dir`, $TESSERA_CL_CACHE, $XDG_CACHE_HOME/tessera
 * or ~/.cache/tessera, in that order. The cache is off when `no_cache` is set or
 * TESSERA_CL_CACHE=off. */
#ifndef TESSERA_DEVICE_H
#define TESSERA_DEVICE_H

#include <stddef.h>

#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tsr_device_kind {
  TSR_DEVICE_AUTO = 0, /* OpenCL when a double-precision device exists, the C path otherwise */
  TSR_DEVICE_CPU,      /* the C reference path */
  TSR_DEVICE_OPENCL    /* an OpenCL device; an error if none can be opened */
} tsr_device_kind;

typedef struct tsr_device_options {
  tsr_device_kind kind;
  const char *selector;  /* see above; NULL = $TESSERA_CL_DEVICE or the first fp64 device */
  const char *cache_dir; /* NULL = default location */
  int no_cache;          /* nonzero: never read or write cached program binaries */
  int threads;           /* C path threads; 0 = all cores */
  int verbose;           /* nonzero: print build logs and cache hits to stderr */
} tsr_device_options;

typedef struct tsr_device tsr_device;

/* Opens a device. On success *out owns it (close with tsr_device_close). With
 * TSR_DEVICE_AUTO a failure to open OpenCL falls back to the C path and is not an error.
 * Errors: TSR_ERR_ARGUMENT (bad selector), TSR_ERR_UNSUPPORTED (OpenCL requested but not built
 * in, no device, or no fp64), TSR_ERR_OPENCL. */
tsr_status tsr_device_open(const tsr_device_options *options, tsr_device **out, tsr_error *err);
void tsr_device_close(tsr_device *device);

/* Nonzero when the device runs OpenCL kernels. */
int tsr_device_is_opencl(const tsr_device *device);
/* "cpu (C reference, N threads)" or "<platform> / <device>". Owned by the device. */
const char *tsr_device_description(const tsr_device *device);
/* Threads the C path uses (also used by host stages of an OpenCL run). */
int tsr_device_threads(const tsr_device *device);

/* Writes a human-readable list of the OpenCL platforms and devices (one line each, with the
 * "P:D" index, name, type, compute units, fp64 support) into buf (always NUL-terminated).
 * Returns the number of devices found (0 when none or OpenCL is not built in). */
int tsr_device_list(char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
