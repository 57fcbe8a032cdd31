/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Result codes and one-line error messages (see include/tessera/status.h). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "tessera/status.h"

const char *tsr_status_name(tsr_status status) {
  switch (status) {
  case TSR_OK: return "TSR_OK";
  case TSR_ERR_IO: return "TSR_ERR_IO";
  case TSR_ERR_FORMAT: return "TSR_ERR_FORMAT";
  case TSR_ERR_TRUNCATED: return "TSR_ERR_TRUNCATED";
  case TSR_ERR_RANGE: return "TSR_ERR_RANGE";
  case TSR_ERR_NONFINITE: return "TSR_ERR_NONFINITE";
  case TSR_ERR_EMPTY: return "TSR_ERR_EMPTY";
  case TSR_ERR_MEMORY: return "TSR_ERR_MEMORY";
  case TSR_ERR_ARGUMENT: return "TSR_ERR_ARGUMENT";
  case TSR_ERR_UNSUPPORTED: return "TSR_ERR_UNSUPPORTED";
  case TSR_ERR_OPENCL: return "TSR_ERR_OPENCL";
  }
  return "TSR_ERR_UNKNOWN";
}

tsr_status tsr_error_set(tsr_error *err, tsr_status status, const char *fmt, ...) {
  if (!err) return status;
  err->status = status;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err->message, sizeof err->message, fmt, ap);
  va_end(ap);
  for (char *c = err->message; *c; ++c)
    if (*c == '\n' || *c == '\r') *c = ' ';
  return status;
}

void tsr_error_clear(tsr_error *err) {
  if (!err) return;
  err->status = TSR_OK;
  err->message[0] = '\0';
}
