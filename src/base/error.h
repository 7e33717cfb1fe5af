/*
 * base/error.h: filling a caller's mo_error (morpho/status.h).
 *
 * Failures return through `return mo_fail(err, MO_ESCENE, "...", ...)`:
 * the message goes into err (if err is not NULL) and the status comes back.
 */
#ifndef MORPHO_BASE_ERROR_H
#define MORPHO_BASE_ERROR_H

#include "morpho/status.h"

/** Format a message into err (may be NULL) and return status. */
int mo_fail(mo_error *err, int status, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#ifdef __clang_analyzer__
/* For the static analyser (scan-build) only: the status mo_fail returns is
 * the one it was given, which it cannot see across files (without this,
 * most of its reports follow a failure it takes for success). */
#define mo_fail(err, status, ...) (mo_fail((err), (status), __VA_ARGS__), (status))
#endif

/**
 * Replace the control characters of a message by '?' in place: a JSON key or
 * string may hold any ("\n", "\r", an escape sequence), which would split
 * the one line of a diagnostic or reach the terminal.  mo_fail does it.
 */
void mo_error_printable(char *msg);

/* Characters of a file path, a scene path or a key that a message quotes: a
 * longer file path keeps its end (the file name) after "...", a longer scene
 * path or key its start before "...", so a message of MO_ERROR_MAX bytes
 * keeps its ", expected ..." with room to spare. */
#define MO_SHOWN_PATH_MAX 200

/** A buffer for mo_shown_path. */
typedef struct mo_shown_path_buf {
  char s[MO_SHOWN_PATH_MAX + 4];
} mo_shown_path_buf;

/** path as a message shows it: itself, or "..." and its last MO_SHOWN_PATH_MAX characters (in buf). */
const char *mo_shown_path(const char *path, mo_shown_path_buf *buf);

/** Clear the message in err (no-op for NULL). */
void mo_error_clear(mo_error *err);

#endif
