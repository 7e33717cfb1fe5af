/*
 * testutil.h: minimal assertions for morpho's C tests.
 *
 *   CHECK(cond)                      fails (and counts) if cond is false
 *   CHECK_CLOSE(a, b, rtol, atol)    |a - b| <= atol + rtol |b|
 *   CHECK_OK(status_expr, err)       status must be MO_OK (prints err.msg)
 *   TEST_MAIN_END()                  return the failure count from main
 *   test_source(fmt, ...)            $MORPHO_SOURCE/<fmt ...>: a file of the source tree
 * Every failure prints file:line and the values, and the test exits non-zero.
 */
#ifndef MORPHO_TESTUTIL_H
#define MORPHO_TESTUTIL_H

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

static int test_failures = 0;

#define CHECK(cond)                                                        \
  do {                                                                     \
    if (!(cond)) {                                                         \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      test_failures++;                                                     \
    }                                                                      \
  } while (0)

#define CHECK_CLOSE(a, b, rtol, atol)                                                  \
  do {                                                                                 \
    double ca_ = (a), cb_ = (b);                                                       \
    if (!(fabs(ca_ - cb_) <= (atol) + (rtol) * fabs(cb_))) {                           \
      fprintf(stderr, "%s:%d: CHECK_CLOSE failed: %s = %.17g, %s = %.17g (diff %.3g)\n", \
              __FILE__, __LINE__, #a, ca_, #b, cb_, fabs(ca_ - cb_));                  \
      test_failures++;                                                                 \
    }                                                                                  \
  } while (0)

#define CHECK_OK(expr, err)                                                        \
  do {                                                                             \
    int st_ = (expr);                                                              \
    if (st_ != 0) {                                                                \
      fprintf(stderr, "%s:%d: %s returned %d: %s\n", __FILE__, __LINE__, #expr, st_, \
              (err).msg);                                                          \
      test_failures++;                                                             \
    }                                                                              \
  } while (0)

/* A file's whole text, malloc'd and NUL-terminated (NULL if it cannot be read). */
static inline char *test_read_text(const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  char *b = NULL;
  long n = fseek(fp, 0, SEEK_END) == 0 ? ftell(fp) : -1;
  if (n >= 0 && fseek(fp, 0, SEEK_SET) == 0) b = malloc((size_t)n + 1);
  if (b && fread(b, 1, (size_t)n, fp) != (size_t)n) {
    free(b);
    b = NULL;
  }
  if (b) b[n] = '\0';
  fclose(fp);
  return b;
}

/* The path of a source-tree file, relative path formatted from fmt (one
 * buffer: valid until the next call). */
static inline const char *test_source(const char *fmt, ...) {
  static char path[4096];
  int n = snprintf(path, sizeof path, "%s/", getenv("MORPHO_SOURCE") ? getenv("MORPHO_SOURCE") : ".");
  va_list ap;
  va_start(ap, fmt);
  if (n > 0 && (size_t)n < sizeof path) vsnprintf(path + n, sizeof path - (size_t)n, fmt, ap);
  va_end(ap);
  return path;
}

#define TEST_INIT() gsl_set_error_handler_off()

#define TEST_MAIN_END()                                                     \
  do {                                                                      \
    if (test_failures) fprintf(stderr, "%d check(s) failed\n", test_failures); \
    return test_failures ? 1 : 0;                                           \
  } while (0)

#endif
