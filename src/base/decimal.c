/* base/decimal.c: strict decimal numbers and integers (see base/decimal.h). */
#include "base/decimal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Past the digits at *p; how many there were. */
static int skip_digits(const char **p) {
  int n = 0;
  while (is_digit(**p)) ++*p, ++n;
  return n;
}

static void skip_sign(const char **p) {
  if (**p == '-' || **p == '+') ++*p;
}

int mo_is_decimal(const char *s) {
  const char *p = s;
  skip_sign(&p);
  int whole = skip_digits(&p), frac = 0;
  if (*p == '.') {
    ++p;
    frac = skip_digits(&p);
  }
  if (whole + frac == 0) return 0;
  if (*p == 'e' || *p == 'E') {
    ++p;
    skip_sign(&p);
    if (skip_digits(&p) == 0) return 0;
  }
  return *p == '\0';
}

int mo_parse_decimal(const char *s, double *out) {
  if (!mo_is_decimal(s)) return -1;
  errno = 0;
  double x = strtod(s, NULL);
  if (!isfinite(x)) return -1;
  *out = x;
  return 0;
}

int mo_parse_integer(const char *s, long *out) {
  const char *p = s;
  skip_sign(&p);
  if (skip_digits(&p) == 0 || *p != '\0') return -1;
  errno = 0;
  long x = strtol(s, NULL, 10);
  if (errno == ERANGE) return -1;
  *out = x;
  return 0;
}
