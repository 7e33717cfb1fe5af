/*
 * morpho/status.h: status codes and error messages.
 *
 * Every fallible library call returns an int status from the list below
 * (MO_OK is 0) and, where it can say more, writes one human-readable line
 * into a caller-provided mo_error.  The library never exits or aborts.
 * Messages about input follow the form
 *     file:line:col: path: what is wrong, what was expected
 */
#ifndef MORPHO_STATUS_H
#define MORPHO_STATUS_H

#include <stddef.h>

/* X-macro list: name, description.  Input errors (the *_INPUT class) make
 * the command-line tool exit with status 2; all others with status 1. */
#define MO_STATUS_LIST(X)                                                   \
  X(MO_OK, "success")                                                       \
  X(MO_ESCENE, "invalid scene")                                             \
  X(MO_ECURVE, "invalid actuator curve file")                               \
  X(MO_EARG, "invalid command-line argument")                               \
  X(MO_EIO, "input/output error")                                           \
  X(MO_ENOMEM, "out of memory")                                             \
  X(MO_ESOLVER, "solver failure")                                           \
  X(MO_EWORK, "too much work")                                              \
  X(MO_EDIVERGED, "solution diverged")                                      \
  X(MO_ENOSTATE, "no stable state for the imposed pressure")               \
  X(MO_EINTERRUPTED, "interrupted")                                         \
  X(MO_EPLOT, "plotting failed")                                            \
  X(MO_EINTERNAL, "internal error")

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
  char msg[MO_ERROR_MAX]; /**< NUL-terminated message; "" when none */
} mo_error;

/** Static description of a status code ("unknown status" if out of range). */
const char *mo_strerror(int status);

/** Symbolic name of a status code, e.g. "MO_ESCENE". */
const char *mo_status_name(int status);

/** True for statuses caused by bad user input (exit status 2). */
int mo_status_is_input(int status);

/**
 * Format a message into err (if err is not NULL) and return status.
 * Convenience for `return mo_fail(err, MO_ESCENE, "...", ...)`.
 */
int mo_fail(mo_error *err, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/** Clear the message in err (no-op for NULL). */
void mo_error_clear(mo_error *err);

#endif
