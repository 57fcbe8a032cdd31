/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Opening the OpenCL device for kernel cross-check tests.
 * The tests must run their kernels on a real OpenCL device (PoCL's CPU device in CI), so a
 * missing device is a failure, not a skip — unless TESSERA_ALLOW_NO_OPENCL=1 says this
 * machine is known to have none (then the test reports itself skipped). */
#ifndef TSR_OPENCL_TEST_H
#define TSR_OPENCL_TEST_H

#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "tessera/device.h"

static inline tsr_device *tsr_test_open_opencl(void) {
  setenv("TESSERA_CL_POISON", "1", 1);
  tsr_device_options o = {.kind = TSR_DEVICE_OPENCL};
  tsr_device *d = NULL;
  tsr_error e;
  if (tsr_device_open(&o, &d, &e) != TSR_OK) {
    fprintf(stderr, "no OpenCL device: %s\n", e.message);
    return NULL;
  }
  printf("device: %s\n", tsr_device_description(d));
  return d;
}

static inline int tsr_test_finish_no_opencl(void) {
  const char *allow = getenv("TESSERA_ALLOW_NO_OPENCL");
  if (allow && *allow == '1') return TSR_TEST_SKIP;
  CHECK(0, "an OpenCL device is required (install pocl-opencl-icd, or set TESSERA_ALLOW_NO_OPENCL=1 to skip)");
  return tsr_test_finish();
}

#endif
