/* cli/args.c: the table-driven option parser (see cli/args.h). */
#include "cli/args.h"

#include <stdlib.h>
#include <string.h>

#include "base/decimal.h"
#include "base/fsutil.h"
#include "base/suggest.h"

/* Longest option names and choice lists the help text lines up. */
#define HELP_NAME_WIDTH 22

static const mo_opt *find_opt(const mo_command *c, const char *arg, size_t len) {
  for (int i = 0; i < c->nopt; ++i)
    if (strlen(c->opts[i].name) == len && !strncmp(c->opts[i].name, arg, len)) return &c->opts[i];
  return NULL;
}

static int unknown_option(const mo_command *c, int pos, const char *arg, mo_error *err) {
  const char *names[64];
  int n = 0;
  for (int i = 0; i < c->nopt && n < 63; ++i) names[n++] = c->opts[i].name;
  names[n++] = "--help";
  char msg[MO_ERROR_MAX];
  size_t len = strcspn(arg, "=");
  char word[256];
  snprintf(word, sizeof word, "%.*s", (int)(len < 255 ? len : 255), arg);
  snprintf(msg, sizeof msg, "morpho %s: argv[%d]: unknown option '%s', expected an option listed by morpho %s --help",
           c->name, pos, word, c->name);
  mo_suggest_append(msg, sizeof msg, word, names, n);
  return mo_fail(err, MO_EARG, "%s", msg);
}

static void choice_list(const char *const *choices, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  for (int i = 0; choices[i] && used + 1 < len; ++i) {
    int w = snprintf(buf + used, len - used, "%s%s", i ? ", " : "", choices[i]);
    if (w < 0) break;
    used += (size_t)w;
  }
}

static int check_choice(const mo_command *c, const mo_opt *o, int pos, const char *v, mo_error *err) {
  int n = 0;
  for (; o->choices[n]; ++n)
    if (!strcmp(o->choices[n], v)) return MO_OK;
  char list[1024], msg[MO_ERROR_MAX];
  choice_list(o->choices, list, sizeof list);
  snprintf(msg, sizeof msg, "morpho %s: argv[%d]: %s: unknown value '%.200s', expected one of %.600s", c->name, pos, o->name, v, list);
  mo_suggest_append(msg, sizeof msg, v, o->choices, n);
  return mo_fail(err, MO_EARG, "%s", msg);
}

/* Store the value v of option o (given at position pos). */
static int store(const mo_command *c, const mo_opt *o, int pos, const char *v, mo_error *err) {
  switch (o->kind) {
  case MO_OPT_FLAG:
    *(int *)o->target = 1;
    return MO_OK;
  case MO_OPT_INT:
  case MO_OPT_LONG: {
    long x = 0;
    if (mo_parse_integer(v, &x) != 0)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: '%s' is not an integer, expected an integer in [%ld, %ld]", c->name,
                     pos, o->name, v, o->min, o->max);
    if (x < o->min || x > o->max)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: %ld is out of range, expected an integer in [%ld, %ld]", c->name,
                     pos, o->name, x, o->min, o->max);
    if (o->kind == MO_OPT_LONG) *(long *)o->target = x;
    else *(int *)o->target = (int)x;
    return MO_OK;
  }
  case MO_OPT_NUMBER:
  case MO_OPT_POSITIVE: {
    int positive = o->kind == MO_OPT_POSITIVE;
    double x = 0.0;
    if (mo_parse_decimal(v, &x) != 0)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: '%s' is not a number, expected a %snumber", c->name, pos, o->name,
                     v, positive ? "positive " : "finite ");
    if (positive && !(x > 0.0))
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: %g is not positive, expected a number > 0", c->name, pos, o->name, x);
    *(double *)o->target = x;
    return MO_OK;
  }
  case MO_OPT_STRING:
    if (!v[0]) return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: empty value, expected a non-empty value", c->name, pos, o->name);
    *(const char **)o->target = v;
    return MO_OK;
  case MO_OPT_CHOICE:
  case MO_OPT_LIST: {
    int st = check_choice(c, o, pos, v, err);
    if (st != MO_OK) return st;
    if (o->kind == MO_OPT_CHOICE) {
      *(const char **)o->target = v;
    } else {
      if (*o->count >= o->max)
        return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: given more than %ld times", c->name, pos, o->name, o->max);
      ((const char **)o->target)[(*o->count)++] = v;
    }
    return MO_OK;
  }
  }
  return mo_fail(err, MO_EINTERNAL, "option %s has an unknown kind", o->name);
}

static int is_help(const char *a) { return !strcmp(a, "--help") || !strcmp(a, "-h"); }

int mo_args_parse(const mo_command *c, int argc, char **argv, int *help, mo_error *err) {
  *help = 0;
  for (int i = 0; i < argc; ++i)
    if (is_help(argv[i])) {
      *help = 1;
      return MO_OK;
    }
  int have_pos = 0;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    int pos = i + c->offset;
    if (a[0] == '-' && a[1] != '\0') {
      size_t len = strcspn(a, "=");
      const mo_opt *o = find_opt(c, a, len);
      if (!o) return unknown_option(c, pos, a, err);
      const char *v = NULL;
      if (o->kind == MO_OPT_FLAG) {
        if (a[len] == '=') return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: takes no value, expected %s alone", c->name, pos, o->name, o->name);
      } else if (a[len] == '=') {
        v = a + len + 1;
      } else if (i + 1 < argc) {
        v = argv[++i];
      } else {
        return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: %s: missing value, expected %s %s", c->name, pos, o->name, o->name,
                       o->metavar ? o->metavar : "VALUE");
      }
      int st = store(c, o, pos, v, err);
      if (st != MO_OK) return st;
      continue;
    }
    if (!c->positional)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: unexpected argument '%s', expected options only", c->name, pos, a);
    if (have_pos)
      return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: unexpected argument '%s', expected one %s", c->name, pos, a, c->positional);
    *c->pos_target = a;
    have_pos = 1;
  }
  if (c->positional && c->positional_required && !have_pos)
    return mo_fail(err, MO_EARG, "morpho %s: argv[%d]: missing %s, expected morpho %s %s (see --help)", c->name,
                   argc + c->offset, c->positional, c->name, c->positional);
  return MO_OK;
}

int mo_args_take(const mo_command *c, int argc, char **argv) {
  int help = 0;
  mo_error err;
  int st = mo_args_parse(c, argc, argv, &help, &err);
  if (help) {
    mo_args_help(c, stdout);
    return 0;
  }
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    return 2;
  }
  return -1;
}

void mo_args_help(const mo_command *c, FILE *fp) {
  fprintf(fp, "usage: morpho %s%s%s [options]\n\n%s\n\noptions:\n", c->name, c->positional ? " " : "",
          c->positional ? c->positional : "", c->about);
  for (int i = 0; i < c->nopt; ++i) {
    const mo_opt *o = &c->opts[i];
    char left[128];
    snprintf(left, sizeof left, "%s%s%s", o->name, o->metavar ? " " : "", o->metavar ? o->metavar : "");
    fprintf(fp, "  %-*s %s", HELP_NAME_WIDTH, left, o->help);
    if ((o->kind == MO_OPT_CHOICE || o->kind == MO_OPT_LIST) && o->choices) {
      char list[1024];
      choice_list(o->choices, list, sizeof list);
      fprintf(fp, "\n  %-*s (one of: %s)", HELP_NAME_WIDTH, "", list);
    }
    fputc('\n', fp);
  }
  fprintf(fp, "  %-*s %s\n", HELP_NAME_WIDTH, "-h, --help", "this text");
}

int mo_args_out_dir(const char *out, const char *name, char *buf, size_t size, mo_error *err) {
  int w = out ? snprintf(buf, size, "%s", out) : snprintf(buf, size, "results/%s", name && name[0] ? name : "unnamed");
  const char *what = out ? "--out" : "output folder results/<scene name>";
  if (w < 0 || (size_t)w >= size) {
    buf[0] = '\0';
    return mo_fail(err, MO_EARG, "%s: a path of %d characters, expected at most %zu%s", what, w, size - 1,
                   out ? "" : " (a shorter scene name, or --out)");
  }
  return mo_check_out_dir(buf, what, err);
}

int mo_args_position(const mo_command *c, int argc, char **argv, const char *name) {
  size_t len = strlen(name);
  int at = 0;
  for (int i = 0; i < argc; ++i)
    if (!strncmp(argv[i], name, len) && (argv[i][len] == '\0' || argv[i][len] == '=')) at = i + c->offset;
  return at;
}
