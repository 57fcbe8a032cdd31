/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tsr_device: the C reference path or one OpenCL device (see include/tessera/device.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl_runtime.h"
#include "util.h"

tsr_status tsr_device_open(const tsr_device_options *options, tsr_device **out, tsr_error *err) {
  tsr_device_options o = {0};
  if (options) o = *options;
  *out = NULL;
  tsr_device *d = calloc(1, sizeof *d);
  if (!d) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory opening a device");
  d->threads = tsr_threads(o.threads);
  if (o.kind == TSR_DEVICE_CPU) {
    d->kind = TSR_DEVICE_CPU;
    snprintf(d->description, sizeof d->description, "cpu (C reference, %d threads)", d->threads);
    *out = d;
    return TSR_OK;
  }
#ifdef TESSERA_HAVE_OPENCL
  tsr_error cl_err;
  tsr_status st = tsr_cl_open(&d->cl, &o, &cl_err);
  if (st == TSR_OK) {
    d->kind = TSR_DEVICE_OPENCL;
    snprintf(d->description, sizeof d->description, "opencl %.150s / %.150s (%.100s, %d lanes per work-item)", d->cl.platform_name,
             d->cl.device_name, d->cl.device_version, d->cl.vector_width);
    *out = d;
    return TSR_OK;
  }
  if (o.kind == TSR_DEVICE_OPENCL) {
    free(d);
    if (err) *err = cl_err;
    return st;
  }
  /* auto: fall back to the C path; the reason is kept in the description */
  d->kind = TSR_DEVICE_CPU;
  snprintf(d->description, sizeof d->description, "cpu (C reference, %d threads; OpenCL unavailable: %.400s)", d->threads,
           cl_err.message);
  *out = d;
  return TSR_OK;
#else
  if (o.kind == TSR_DEVICE_OPENCL) {
    free(d);
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "this build of tessera has no OpenCL support (TESSERA_OPENCL=OFF)");
  }
  d->kind = TSR_DEVICE_CPU;
  snprintf(d->description, sizeof d->description, "cpu (C reference, %d threads; built without OpenCL)", d->threads);
  *out = d;
  return TSR_OK;
#endif
}

void tsr_device_close(tsr_device *d) {
  if (!d) return;
#ifdef TESSERA_HAVE_OPENCL
  if (d->kind == TSR_DEVICE_OPENCL) tsr_cl_close(&d->cl);
#endif
  free(d);
}

int tsr_device_is_opencl(const tsr_device *d) { return d && d->kind == TSR_DEVICE_OPENCL; }
const char *tsr_device_description(const tsr_device *d) { return d ? d->description : "none"; }
int tsr_device_threads(const tsr_device *d) { return d ? d->threads : 1; }
