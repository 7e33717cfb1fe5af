/* args.c: option parsing (see cli/args.h). */
#include "cli/args.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/steppers/method.h"

void mo_args_init(mo_args *A, const char *cmd, int argc, char **argv) {
  A->cmd = cmd;
  A->argc = argc;
  A->argv = argv;
  A->i = 0;
  A->offset = 2;
}

int mo_args_more(const mo_args *A) { return A->i < A->argc; }

int mo_args_is(const mo_args *A, const char *name) {
  if (A->i >= A->argc) return 0;
  const char *a = A->argv[A->i];
  size_t n = strlen(name);
  return strncmp(a, name, n) == 0 && (a[n] == '\0' || a[n] == '=');
}

void mo_args_skip(mo_args *A) { A->i++; }

/* The value of the current option; advances past it. */
static int take_value(mo_args *A, const char **name_out, int *pos, const char **val, mo_error *err) {
  const char *a = A->argv[A->i];
  const char *eq = strchr(a, '=');
  *pos = A->i + A->offset;
  if (eq) {
    *val = eq + 1;
    A->i++;
  } else {
    if (A->i + 1 >= A->argc)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: missing value, expected %s VALUE", A->cmd, *pos, a, a);
    *val = A->argv[A->i + 1];
    A->i += 2;
  }
  *name_out = a;
  return MO_OK;
}

static int opt_name_len(const char *a) {
  const char *eq = strchr(a, '=');
  return eq ? (int)(eq - a) : (int)strlen(a);
}

int mo_args_string(mo_args *A, const char **out, mo_error *err) {
  const char *name = "";
  int pos;
  int st = take_value(A, &name, &pos, out, err);
  if (st == MO_OK && !(*out)[0])
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: empty value, expected a non-empty value", A->cmd, pos,
                   opt_name_len(name), name);
  return st;
}

int mo_args_int(mo_args *A, long min, long max, int *out, mo_error *err) {
  const char *name = "", *v = "";
  int pos;
  int st = take_value(A, &name, &pos, &v, err);
  if (st != MO_OK) return st;
  char *end;
  errno = 0;
  long x = strtol(v, &end, 10);
  if (!v[0] || *end || errno)
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: '%s' is not an integer, expected an integer in [%ld, %ld]",
                   A->cmd, pos, opt_name_len(name), name, v, min, max);
  if (x < min || x > max)
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: %ld is out of range, expected an integer in [%ld, %ld]",
                   A->cmd, pos, opt_name_len(name), name, x, min, max);
  *out = (int)x;
  return MO_OK;
}

int mo_args_double(mo_args *A, int positive, double *out, mo_error *err) {
  const char *name = "", *v = "";
  int pos;
  int st = take_value(A, &name, &pos, &v, err);
  if (st != MO_OK) return st;
  char *end;
  errno = 0;
  double x = strtod(v, &end);
  if (!v[0] || *end || errno || !isfinite(x))
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: '%s' is not a number, expected a %snumber", A->cmd, pos,
                   opt_name_len(name), name, v, positive ? "positive " : "finite ");
  if (positive && !(x > 0.0))
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: %g is not positive, expected a number > 0", A->cmd, pos,
                   opt_name_len(name), name, x);
  *out = x;
  return MO_OK;
}

int mo_args_method(mo_args *A, const char **out, mo_error *err) {
  const char *name = "", *v = "";
  int pos;
  int st = take_value(A, &name, &pos, &v, err);
  if (st != MO_OK) return st;
  if (mo_method_parse(v) < 0) {
    char list[1024];
    size_t used = 0;
    list[0] = '\0';
    for (int i = 0; i < MO_METHOD_COUNT && used + 1 < sizeof list; ++i) {
      int w = snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", mo_method_name(i));
      if (w < 0) break;
      used += (size_t)w;
    }
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %.*s: unknown method '%s', expected one of %s", A->cmd, pos,
                   opt_name_len(name), name, v, list);
  }
  *out = v;
  return MO_OK;
}

int mo_args_positional(mo_args *A, const char **out, mo_error *err) {
  const char *a = A->argv[A->i];
  int pos = A->i + A->offset;
  if (a[0] == '-' && a[1] != '\0')
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: unknown option '%s', expected an option listed by morpho %s --help",
                   A->cmd, pos, a, A->cmd);
  if (*out)
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: unexpected argument '%s', expected one %s", A->cmd, pos, a,
                   "positional argument");
  *out = a;
  A->i++;
  return MO_OK;
}

int mo_args_missing(const mo_args *A, const char *what, mo_error *err) {
  return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: missing %s, expected morpho %s %s (see --help)", A->cmd,
                 A->argc + A->offset, what, A->cmd, what);
}

void mo_args_out_dir(const char *out, const char *name, char *buf, size_t size) {
  if (out)
    snprintf(buf, size, "%s", out);
  else
    snprintf(buf, size, "results/%s", name ? name : "unnamed");
}
