/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — result codes and error reports shared by every stage.
 *
 * Every fallible function returns a tsr_status (TSR_OK == 0) and, when given a non-NULL
 * tsr_error*, fills it with a one-line, human-readable message that names the input file
 * (and line or byte offset where that makes sense) and what is wrong. The message never
 * ends with a newline. A tsr_error needs no cleanup. */
#ifndef TESSERA_STATUS_H
#define TESSERA_STATUS_H

#define TESSERA_VERSION_STRING "0.1.0" /* of the library and the program */

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tsr_status {
  TSR_OK = 0,
  TSR_ERR_IO,          /* cannot open, read or write a file */
  TSR_ERR_FORMAT,      /* the file is not what its extension or content claims, or is malformed */
  TSR_ERR_TRUNCATED,   /* the file ends before the data its header promises */
  TSR_ERR_RANGE,       /* an index or count is out of range */
  TSR_ERR_NONFINITE,   /* a coordinate or parameter is NaN or infinite */
  TSR_ERR_EMPTY,       /* the input holds no usable triangle */
  TSR_ERR_MEMORY,      /* an allocation failed or a size would overflow */
  TSR_ERR_ARGUMENT,    /* a caller passed an invalid argument or option */
  TSR_ERR_UNSUPPORTED, /* a valid input that this build cannot handle (format, device feature) */
  TSR_ERR_OPENCL       /* an OpenCL call failed; the message names the call and the error */
} tsr_status;

enum { TSR_ERROR_MESSAGE_SIZE = 2048 };

typedef struct tsr_error {
  tsr_status status;
  char message[TSR_ERROR_MESSAGE_SIZE];
} tsr_error;

/* The symbolic name of a status, e.g. "TSR_ERR_FORMAT". Never NULL. */
const char *tsr_status_name(tsr_status status);

/* Sets err->status and err->message (printf-style) and returns status; err may be NULL.
 * Newlines in the formatted text are replaced by spaces so the message stays one line. */
tsr_status tsr_error_set(tsr_error *err, tsr_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Clears err (status TSR_OK, empty message); err may be NULL. */
void tsr_error_clear(tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
