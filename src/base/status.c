/* status.c: status strings and error formatting (see morpho/status.h). */
#include "base/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *mo_strerror(int status) {
  switch (status) {
#define MO_STATUS_CASE(name, text) \
  case name:                       \
    return text;
    MO_STATUS_LIST(MO_STATUS_CASE)
#undef MO_STATUS_CASE
  default:
    return "unknown status";
  }
}

const char *mo_status_name(int status) {
  switch (status) {
#define MO_STATUS_CASE(name, text) \
  case name:                       \
    return #name;
    MO_STATUS_LIST(MO_STATUS_CASE)
#undef MO_STATUS_CASE
  default:
    return "MO_UNKNOWN";
  }
}

int mo_status_is_input(int status) {
  return status == MO_ESCENE || status == MO_ECURVE || status == MO_EARG;
}

int(mo_fail)(mo_error *err, int status, const char *fmt, ...) { /* (mo_fail): not base/error.h's analyser macro */
  if (err) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    mo_error_printable(err->msg);
  }
  return status;
}

void mo_error_printable(char *msg) {
  for (unsigned char *s = (unsigned char *)msg; *s; ++s)
    if (*s < 0x20 || *s == 0x7f) *s = '?';
}

const char *mo_shown_path(const char *path, mo_shown_path_buf *buf) {
  size_t n = strlen(path);
  if (n <= MO_SHOWN_PATH_MAX) return path;
  const char *tail = path + n - MO_SHOWN_PATH_MAX;
  while (((unsigned char)*tail & 0xC0) == 0x80) ++tail; /* not inside a UTF-8 character */
  snprintf(buf->s, sizeof buf->s, "...%s", tail);
  return buf->s;
}

void mo_error_clear(mo_error *err) {
  if (err) err->msg[0] = '\0';
}
