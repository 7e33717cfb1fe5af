/*
 * morpho/status.h: status codes and error messages.
 *
 * Every fallible call returns an int status from the list below (MO_OK is
 * 0) and, when it fails, writes one line into a caller-provided mo_error;
 * a call that succeeds leaves the mo_error as it was (as errno), so its
 * message means something only after a status other than MO_OK.  The library never exits, aborts or prints.  Messages about
 * input have the form
 *     file:line:col: path: what is wrong, what was expected
 * err may be NULL (the message is dropped).  A NULL object or output
 * pointer where a call needs one returns MO_EARG; the free functions take
 * NULL.
 */
#ifndef MORPHO_STATUS_H
#define MORPHO_STATUS_H

#include <stddef.h>

#include "morpho/export.h"

/* X-macro list: name, description.  The input errors (see
 * mo_status_is_input) make the command-line tool exit with status 2, an
 * interrupt with 130, all others with 1. */
#define MO_STATUS_LIST(X)                                                   \
  X(MO_OK, "success")                                                       \
  X(MO_ESCENE, "invalid scene")                                             \
  X(MO_ECURVE, "invalid actuator curve file")                               \
  X(MO_EARG, "invalid argument")                                            \
  X(MO_EIO, "input/output error")                                           \
  X(MO_ENOMEM, "out of memory")                                             \
  X(MO_ESOLVER, "solver failure")                                           \
  X(MO_EWORK, "too much work")                                              \
  X(MO_EDIVERGED, "solution diverged")                                      \
  X(MO_ENOSTATE, "no stable state for the imposed pressure")               \
  X(MO_EINTERRUPTED, "interrupted")                                         \
  X(MO_EPLOT, "plotting failed")                                            \
  X(MO_EINTERNAL, "internal error")

MO_BEGIN_DECLS

/** Status codes returned by morpho functions. */
typedef enum mo_status {
#define MO_STATUS_ENUM(name, text) name,
  MO_STATUS_LIST(MO_STATUS_ENUM)
#undef MO_STATUS_ENUM
  MO_STATUS_COUNT
} mo_status;

/** Maximum length of an error message, including the terminating NUL. */
#define MO_ERROR_MAX 1024

/** Caller-provided buffer that receives one error message. */
typedef struct mo_error {
  char msg[MO_ERROR_MAX]; /**< NUL-terminated message of the last failure written here (read it after a status other than MO_OK) */
} mo_error;

/** Static description of a status code ("unknown status" if out of range). */
MO_API const char *mo_strerror(int status);

/** Symbolic name of a status code, e.g. "MO_ESCENE". */
MO_API const char *mo_status_name(int status);

/** True for statuses caused by bad input: a scene, a curve file or an argument. */
MO_API int mo_status_is_input(int status);

MO_END_DECLS

#endif
