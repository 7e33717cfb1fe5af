/*
 * test_oom.c: every allocation the library makes may fail, and none may
 * crash it, leak, or change a result that it then reports as good.
 *
 * The test replaces the C allocator (malloc, calloc, realloc, free and the
 * aligned forms, forwarding to glibc's __libc_* entry points), so that the
 * library's own allocations, those of its dependencies (jansson, SUNDIALS,
 * GSL, NLopt) and glibc's internal ones (fopen's buffers, strdup, thread
 * start-up) all pass through it.  Each scenario (a pipeline of public API
 * calls: jansson's parse alone and the load of a scene or a problem alone,
 * which are tried at every allocation; load, simulate, summary, write, among
 * them a carpet whose rows run apart, run/parts.h; sweep; optimise) first runs
 * unarmed, which counts its allocations n and keeps its summary as the
 * reference.  It then runs again once per chosen k in 1 .. n with the k-th
 * allocation failing (once: the next ones succeed again, as under memory
 * pressure that passes).  Every such run must
 *   - return, without crashing or hanging;
 *   - if it failed, say why (a non-empty message) and leave no file outside
 *     a committed set (its manifest and the files it lists: a sweep's table
 *     is committed before its plot is drawn);
 *   - if it succeeded, give the reference's result (timings aside), or
 *     differ only with a warning code the reference lacks (another method
 *     after the first could not start, method-fallback): an allocation that
 *     failed and was worked around may not change a number silently;
 *   - free everything it allocated (the live-block count returns to where
 *     it was before the run);
 *   - print nothing (its stdout and stderr go to a file that must stay
 *     empty), but for SUNDIALS' own message when one of its creators'
 *     allocation fails (it prints before an error handler can be set; counted).
 * Which k: all of them when n <= OOM_ALL_BELOW or MORPHO_OOM_ALL=1 is set
 * (the thorough run, minutes), otherwise OOM_SAMPLES evenly spaced ones
 * (OOM_SAMPLES_SEARCH for the optimisation) plus the first OOM_HEAD (the
 * loader's).  `test_oom NAME` runs one scenario; MORPHO_OOM_DUMP=k tries
 * failure point k alone and writes the reference's and its results to
 * oom-ref.txt and oom-k.txt.
 * Threads: the sweep and the optimisation run worker threads, so their
 * allocation order, and the k-th allocation, differs between runs; each
 * run's checks hold all the same.
 *
 * Under AddressSanitizer or ThreadSanitizer, which own the allocator, the
 * test skips (CTest SKIP_RETURN_CODE 77).
 */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <execinfo.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "morpho/morpho.h"
#include "testutil.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define OOM_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define OOM_SANITIZED 1
#endif
#endif

#define OOM_ALL_BELOW 2000     /* scenarios with fewer allocations are tried at every one */
#define OOM_SAMPLES 600        /* otherwise: this many evenly spaced failure points */
#define OOM_SAMPLES_SEARCH 150 /* an optimisation: 0.3 s a run, 6e4 allocations */
#define OOM_HEAD 200           /* and every one of the first (the loader's) */
#define SKIP 77

#ifndef OOM_SANITIZED

/* ---- the allocator -------------------------------------------------------------- */

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void *__libc_memalign(size_t align, size_t n);
extern void __libc_free(void *p);

static atomic_long calls;   /* allocations while armed or counting */
static atomic_long fail_at; /* the call that fails (0: none) */
static atomic_long live;    /* blocks allocated and not freed */
static atomic_int counting; /* calls are counted */
static atomic_long failed;  /* allocations that were made to fail */

/* Allocations inside SUNDIALS are not failed, but for the creators' own
 * (below): SUNDIALS 6.4.1 uses some of its own failed allocations
 * (N_VClone, SUNLogger_Create in SUNContext_Create,
 * ARKodeButcherTable_LoadERK crash) and leaks what a failed ERKStepCreate
 * had allocated, none of which morpho can mend.  A failure point that falls
 * inside a SUNDIALS call moves to the next allocation outside one
 * (morpho's own, jansson's, GSL's, glibc's).  Allocations under the
 * creators that check theirs and clean up (creators[], called by morpho)
 * are failed: morpho's handling of a NULL integrator or vector is tested. */
#define OOM_EXEMPT_LIBRARY "libsundials"
static const char *const creators[] = {"CVodeCreate", "IDACreate", "KINCreate", "N_VNew_Serial", NULL};
static atomic_long moved;           /* failure points so moved */
static atomic_long creators_failed; /* failure points that fell on a creator's allocation */

static int inside_exempt(void) {
  void *frames[64];
  int n = backtrace(frames, 64), depth = 0;
  /* the innermost run of SUNDIALS frames decides, and its outermost function is the one morpho
   * called; an allocation in morpho's code that SUNDIALS called (a vector's clone) counts as SUNDIALS' */
  const char *outermost = NULL;
  for (int i = 1; i < n; ++i) {
    Dl_info info;
    if (!dladdr(frames[i], &info) || !info.dli_fname || !strstr(info.dli_fname, OOM_EXEMPT_LIBRARY)) {
      if (depth > 0) break;
      continue;
    }
    depth++;
    outermost = info.dli_sname;
  }
  if (depth == 0) return 0;
  for (int j = 0; outermost && creators[j]; ++j)
    if (!strcmp(outermost, creators[j])) {
      atomic_fetch_add(&creators_failed, 1);
      return 0;
    }
  return 1;
}

static int fails_now(void) {
  if (!atomic_load_explicit(&counting, memory_order_relaxed)) return 0;
  long c = atomic_fetch_add(&calls, 1) + 1;
  if (c != atomic_load(&fail_at)) return 0;
  if (inside_exempt()) {
    atomic_store(&fail_at, c + 1);
    atomic_fetch_add(&moved, 1);
    return 0;
  }
  atomic_fetch_add(&failed, 1);
  return 1;
}

static void *refused(void) {
  errno = ENOMEM;
  return NULL;
}

static void *counted(void *p) {
  if (p) atomic_fetch_add_explicit(&live, 1, memory_order_relaxed);
  return p;
}

void *malloc(size_t n) {
  if (fails_now()) return refused();
  return counted(__libc_malloc(n));
}

void *calloc(size_t n, size_t size) {
  if (fails_now()) return refused();
  return counted(__libc_calloc(n, size));
}

void *realloc(void *p, size_t n) {
  if (!p) return malloc(n);
  if (n == 0) {
    free(p);
    return NULL;
  }
  if (fails_now()) return refused();
  return __libc_realloc(p, n);
}

void free(void *p) {
  if (!p) return;
  atomic_fetch_sub_explicit(&live, 1, memory_order_relaxed);
  __libc_free(p);
}

void *memalign(size_t align, size_t n);
void *pvalloc(size_t n);

void *memalign(size_t align, size_t n) {
  if (fails_now()) return refused();
  return counted(__libc_memalign(align, n));
}

void *aligned_alloc(size_t align, size_t n) { return memalign(align, n); }

int posix_memalign(void **out, size_t align, size_t n) {
  void *p = memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}

void *valloc(size_t n) { return memalign((size_t)sysconf(_SC_PAGESIZE), n); }

void *pvalloc(size_t n) {
  size_t page = (size_t)sysconf(_SC_PAGESIZE);
  return memalign(page, (n + page - 1) / page * page);
}

/* ---- scenarios --------------------------------------------------------------------- */

/* What one run of a scenario gave: its status, message, and its result's
 * text (allocated by the scenario, so counted; NULL when it failed). */
typedef struct outcome {
  int status;
  char msg[MO_ERROR_MAX];
  char *summary;
  long printed; /* bytes the run wrote to stdout or stderr: the library never prints */
} outcome;

static char printed_path[300]; /* where a run's stdout and stderr go */

typedef int (*scenario_fn)(const char *arg, const char *dir, char **summary, mo_error *err);

/* The summary's text as a scenario's result (copied by the caller). */
static int summary_of(const mo_result *r, char **out, mo_error *err) {
  size_t n = mo_result_summary_json(r, NULL, 0);
  char *s = n ? malloc(n + 1) : NULL; /* 0: out of memory (result.h) */
  if (!s) {
    snprintf(err->msg, sizeof err->msg, "test: out of memory for the summary");
    return MO_ENOMEM;
  }
  mo_result_summary_json(r, s, n + 1);
  *out = s;
  return MO_OK;
}

/* Load a scene, simulate it, take its summary, write its outputs. */
/* Simulate a loaded scene, take its summary, write its outputs (the scene is freed). */
static int simulate_loaded(mo_scene *scene, const char *dir, char **summary, mo_error *err) {
  mo_result *res = NULL;
  int st = mo_simulate_scene(scene, NULL, &res, err);
  if (st == MO_OK) st = summary_of(res, summary, err);
  if (st == MO_OK) st = mo_result_write(res, dir, err);
  mo_result_free(res);
  mo_scene_free(scene);
  return st;
}

static int run_simulate(const char *path, const char *dir, char **summary, mo_error *err) {
  mo_scene *scene = NULL;
  int st = mo_scene_load(path, &scene, err);
  return st == MO_OK ? simulate_loaded(scene, dir, summary, err) : st;
}

static int mo_fail_test(mo_error *err) {
  snprintf(err->msg, sizeof err->msg, "out of memory in the test");
  return MO_ENOMEM;
}

/* jansson's parse alone, through the library's wrapper of its allocator (base/jsonpath.h): a failed
 * allocation is served from the emergency reserve, so the tree comes out whole at every failure point (without
 * the reserve, jansson 2.14 drops the character whose buffer could not grow, or loses a closing quote and reads
 * on past it).  The summary is the tree's text. */
static int run_parse(const char *path, const char *dir, char **summary, mo_error *err) {
  (void)dir;
  json_error_t jerr;
  json_t *tree = json_load_file(path, 0, &jerr);
  if (!tree) {
    snprintf(err->msg, sizeof err->msg, "jansson read no tree: %s", jerr.text);
    return MO_ENOMEM;
  }
  json_malloc_t jmalloc;
  json_free_t jfree;
  json_get_alloc_funcs(&jmalloc, &jfree);
  char *text = json_dumps(tree, JSON_SORT_KEYS);
  json_decref(tree);
  *summary = text ? strdup(text) : NULL;
  jfree(text);
  if (*summary) return MO_OK;
  snprintf(err->msg, sizeof err->msg, "out of memory for the tree's text");
  return MO_ENOMEM;
}

/* Load a scene and no more (every allocation of the loader, whatever the scenario's size). */
static int run_load_scene(const char *path, const char *dir, char **summary, mo_error *err) {
  (void)dir;
  mo_scene *scene = NULL;
  int st = mo_scene_load(path, &scene, err);
  size_t n = st == MO_OK ? mo_scene_json(scene, NULL, 0) : 0;
  if (st == MO_OK && !(*summary = n ? malloc(n + 1) : NULL)) st = MO_ENOMEM;
  if (st == MO_OK && mo_scene_json(scene, *summary, n + 1) != n) st = MO_ENOMEM;
  if (st == MO_ENOMEM && !err->msg[0]) snprintf(err->msg, sizeof err->msg, "out of memory for the scene's text");
  mo_scene_free(scene);
  return st;
}

/* Load a problem of the kind its file's name says (sweep-*: a sweep) and no more. */
static int run_load_problem(const char *path, const char *dir, char **summary, mo_error *err) {
  (void)dir;
  mo_problem *p = NULL;
  const char *base = strrchr(path, '/');
  int sweep = !strncmp(base ? base + 1 : path, "sweep-", 6);
  int st = mo_problem_load(path, sweep ? MO_PROBLEM_SWEEP : MO_PROBLEM_OPTIMIZE, &p, err);
  if (st == MO_OK && !(*summary = strdup(mo_problem_name(p)))) st = mo_fail_test(err);
  mo_problem_free(p);
  return st;
}

/* A sweep problem on two worker threads, its CSV as the result, written out. */
static int run_sweep(const char *path, const char *dir, char **summary, mo_error *err) {
  mo_problem *p = NULL;
  mo_sweep_result *res = NULL;
  int st = mo_problem_load(path, MO_PROBLEM_SWEEP, &p, err);
  mo_sweep_options o = mo_default_sweep_options();
  if (st == MO_OK) st = mo_sweep(p, &o, &res, err);
  if (st == MO_OK) {
    size_t n = mo_sweep_csv(p, res, NULL, 0); /* 0: out of memory (search.h) */
    *summary = n ? malloc(n + 1) : NULL;
    if (!*summary || mo_sweep_csv(p, res, *summary, n + 1) != n) /* the second call may fail too */
      st = MO_ENOMEM, snprintf(err->msg, sizeof err->msg, "out of memory for the CSV");
  }
  if (st == MO_OK) st = mo_sweep_write(p, res, dir, err);
  mo_sweep_result_free(res);
  mo_problem_free(p);
  return st;
}

/* An optimisation on one worker thread (its evaluations in a fixed order), its JSON as the result. */
static int run_optimize(const char *path, const char *dir, char **summary, mo_error *err) {
  mo_problem *p = NULL;
  mo_opt_result *res = NULL;
  int st = mo_problem_load(path, MO_PROBLEM_OPTIMIZE, &p, err);
  mo_optimize_options o = mo_default_optimize_options();
  o.threads = 1;
  if (st == MO_OK) st = mo_optimize(p, &o, &res, err);
  if (st == MO_OK) {
    size_t n = mo_opt_json(p, res, NULL, 0); /* 0: out of memory (search.h) */
    *summary = n ? malloc(n + 1) : NULL;
    if (!*summary || mo_opt_json(p, res, *summary, n + 1) != n)
      st = MO_ENOMEM, snprintf(err->msg, sizeof err->msg, "out of memory for the JSON");
  }
  if (st == MO_OK) st = mo_opt_write(p, res, dir, err);
  mo_opt_result_free(res);
  mo_problem_free(p);
  return st;
}

/* ---- comparing results --------------------------------------------------------------- */

/* Whether a key holds a measurement of time or of the machine, which differs between runs. */
static int timing_key(const char *key) {
  static const char *const parts[] = {"wall", "cpu_s", "seconds", "elapsed", "time_s", "_ms", "per_s_wall", "rss", NULL};
  for (int i = 0; parts[i]; ++i)
    if (strstr(key, parts[i])) return 1;
  return 0;
}

static void drop_timings(json_t *j) {
  if (json_is_array(j)) {
    for (size_t i = 0; i < json_array_size(j); ++i) drop_timings(json_array_get(j, i));
    return;
  }
  if (!json_is_object(j)) return;
  const char *key;
  json_t *v;
  void *tmp;
  json_object_foreach_safe(j, tmp, key, v) {
    if (timing_key(key)) json_object_del(j, key);
    else drop_timings(v);
  }
}

/* The text without its timings: JSON compared as parsed, anything else as text. */
static int same_result(const char *a, const char *b) {
  json_t *ja = json_loads(a, 0, NULL), *jb = json_loads(b, 0, NULL);
  int same;
  if (ja && jb) {
    drop_timings(ja);
    drop_timings(jb);
    same = json_equal(ja, jb);
  } else {
    same = !strcmp(a, b);
  }
  json_decref(ja);
  json_decref(jb);
  return same;
}

/* The warning codes of a summary (its "warnings" array) as one text. */
static void warning_codes(const json_t *j, char *out, size_t cap) {
  out[0] = '\0';
  const json_t *w = json_object_get(j, "warnings");
  for (size_t i = 0; i < json_array_size(w); ++i) {
    const char *c = json_string_value(json_object_get(json_array_get(w, i), "code"));
    if (c) snprintf(out + strlen(out), cap - strlen(out), " %s ", c);
  }
}

/* Field col of a CSV line (up to its end or the next comma) into out. */
static void csv_field(const char *line, int col, char *out, size_t cap) {
  for (int c = 0; c < col && line; ++c) {
    line = strpbrk(line, ",\n");
    line = line && *line == ',' ? line + 1 : NULL;
  }
  size_t n = line ? strcspn(line, ",\n") : 0;
  snprintf(out, cap, "%.*s", (int)(n < cap ? n : cap - 1), line ? line : "");
}

/* Whether a ;-separated code list a has a code that b lacks. */
static int codes_more(const char *a, const char *b) {
  char key[128], list[1100];
  snprintf(list, sizeof list, ";%s;", b);
  for (const char *p = a; *p;) {
    size_t n = strcspn(p, ";");
    snprintf(key, sizeof key, ";%.*s;", (int)n, p);
    if (n && !strstr(list, key)) return 1;
    p += n + (p[n] == ';');
  }
  return 0;
}

/* A table (sweep.csv): every row that differs from the reference's has a
 * warning code in its warning_codes column that the reference's lacks. */
static int csv_warns_more(const char *a, const char *b) {
  const char *col = strstr(a, "warning_codes");
  const char *nl = strchr(a, '\n');
  if (!col || !nl || col > nl) return 0;
  int k = 0;
  for (const char *p = a; p < col; ++p) k += *p == ',';
  for (const char *la = a, *lb = b; la && lb; la = strchr(la, '\n'), lb = strchr(lb, '\n')) {
    la += *la == '\n';
    lb += *lb == '\n';
    size_t na = strcspn(la, "\n"), nb = strcspn(lb, "\n");
    if (na == nb && !strncmp(la, lb, na)) continue;
    char ca[1024], cb[1024];
    csv_field(la, k, ca, sizeof ca);
    csv_field(lb, k, cb, sizeof cb);
    if (!codes_more(ca, cb)) return 0;
  }
  return 1;
}

/* Whether summary a carries a warning code that the reference b does not:
 * a run that worked around a failure differently (another method after the
 * first failed to start, engine/fallback.h) and says so. */
static int warns_more(const char *a, const char *b) {
  json_t *ja = json_loads(a, 0, NULL), *jb = json_loads(b, 0, NULL);
  char ca[4096], cb[4096];
  int more = 0;
  if (!ja && !jb) return csv_warns_more(a, b);
  if (ja && jb) {
    warning_codes(ja, ca, sizeof ca);
    warning_codes(jb, cb, sizeof cb);
    const json_t *w = json_object_get(ja, "warnings");
    for (size_t i = 0; i < json_array_size(w) && !more; ++i) {
      const char *c = json_string_value(json_object_get(json_array_get(w, i), "code"));
      char key[128];
      snprintf(key, sizeof key, " %s ", c ? c : "");
      more = c && !strstr(cb, key);
    }
  }
  json_decref(ja);
  json_decref(jb);
  return more;
}

/* ---- output directories --------------------------------------------------------------- */

/* A file in dir that no manifest vouches for (NULL: none).  A failed write
 * may leave a committed set (its manifest and the files it lists: a sweep's
 * table is committed before its plot is drawn), never anything else. */
static const char *stray_file(const char *dir) {
  static char name[512];
  char mpath[4400];
  snprintf(mpath, sizeof mpath, "%s/manifest.json", dir);
  json_t *man = json_load_file(mpath, 0, NULL), *files = json_object_get(man, "files");
  DIR *d = opendir(dir);
  const char *out = NULL;
  struct dirent *e;
  while (d && !out && (e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..") || (man && !strcmp(e->d_name, "manifest.json"))) continue;
    int listed = 0;
    for (size_t i = 0; i < json_array_size(files) && !listed; ++i) {
      const char *n = json_string_value(json_object_get(json_array_get(files, i), "name"));
      listed = n && !strcmp(e->d_name, n);
    }
    if (!listed) out = snprintf(name, sizeof name, "%s", e->d_name) >= 0 ? name : NULL;
  }
  if (d) closedir(d);
  json_decref(man);
  return out;
}

static void remove_tree(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  char p[4400];
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    struct stat sb;
    if (lstat(p, &sb) == 0 && S_ISDIR(sb.st_mode)) remove_tree(p);
    else unlink(p);
  }
  closedir(d);
  rmdir(dir);
}

/* ---- the runs ------------------------------------------------------------------------ */

typedef struct scenario {
  const char *name;
  scenario_fn fn;
  const char *file; /* relative to the source tree */
  int samples;      /* failure points beyond the first OOM_HEAD when it has more than OOM_ALL_BELOW (0: all) */
} scenario;

/* One run with the fail_k-th allocation failing (0: none); its allocations counted into *ncalls. */
static void run_once(const scenario *sc, const char *path, const char *dir, long fail_k, outcome *o, long *ncalls,
                     long *leaked) {
  mo_error err;
  memset(&err, 0, sizeof err);
  char *summary = NULL;
  remove_tree(dir);
  fflush(stdout);
  fflush(stderr);
  int saved = dup(1), saved_err = dup(2); /* what the run prints goes to printed_path, to be checked */
  int sink = open(printed_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (sink >= 0) {
    dup2(sink, 1);
    dup2(sink, 2);
    close(sink);
  }
  long before = atomic_load(&live);
  atomic_store(&calls, 0);
  atomic_store(&fail_at, fail_k);
  atomic_store(&counting, 1);
  o->status = sc->fn(path, dir, &summary, &err);
  atomic_store(&counting, 0);
  atomic_store(&fail_at, 0);
  fflush(stdout);
  fflush(stderr);
  if (saved >= 0) dup2(saved, 1), close(saved);
  if (saved_err >= 0) dup2(saved_err, 2), close(saved_err);
  struct stat sb;
  o->printed = stat(printed_path, &sb) == 0 ? (long)sb.st_size : 0;
  *ncalls = atomic_load(&calls);
  snprintf(o->msg, sizeof o->msg, "%s", err.msg);
  o->summary = summary; /* freed by the caller, outside the count */
  long after = atomic_load(&live) - (summary ? 1 : 0);
  *leaked = after - before;
}

/* The failure points to try out of n. */
static int chosen(long k, long n, int samples, int all) {
  const char *only = getenv("MORPHO_OOM_DUMP"); /* k: that failure point alone */
  if (only) return atol(only) == k;
  if (all || samples == 0 || n <= OOM_ALL_BELOW || k <= OOM_HEAD) return 1;
  long stride = (n - OOM_HEAD) / samples + 1;
  return (k - OOM_HEAD) % stride == 0;
}

/* Whether what a run printed is only SUNDIALS' messages ("[CVODES ERROR]  CVodeCreate" and its
 * indented lines): a creator whose allocation failed prints before any error handler can be set. */
static long sundials_printed;

static int sundials_only(const char *path) {
  static const char *const heads[] = {"[CVODE", "[IDA", "[KINSOL", "[ARKODE", NULL};
  FILE *f = fopen(path, "r");
  char line[512];
  int only = f != NULL;
  while (only && fgets(line, sizeof line, f)) {
    if (line[0] == '\n' || !strncmp(line, "  ", 2)) continue;
    int known = 0;
    for (int i = 0; heads[i] && !known; ++i) known = !strncmp(line, heads[i], strlen(heads[i]));
    only = known;
  }
  if (f) fclose(f);
  return only;
}

static void check_run(const scenario *sc, long k, const outcome *ref, const outcome *o, long leaked, const char *dir,
                      int *nfail_status, int *nok) {
  if (o->printed && sundials_only(printed_path)) {
    sundials_printed++; /* its creators' own message (see creators[]): counted, not morpho's */
  } else if (o->printed) {
    char line[200] = "";
    FILE *f = fopen(printed_path, "r");
    while (f && fgets(line, sizeof line, f) && line[0] == '\n') line[0] = '\0'; /* the first line with text */
    if (f) fclose(f);
    fprintf(stderr, "%s: allocation %ld failing: the run printed %ld bytes (the library never prints): %s\n", sc->name, k,
            o->printed, line);
    test_failures++;
  }
  if (leaked != 0) {
    fprintf(stderr, "%s: allocation %ld failing: %ld block(s) not freed (status %d: %s)\n", sc->name, k, leaked,
            o->status, o->msg);
    test_failures++;
  }
  if (o->status != MO_OK) {
    ++*nfail_status;
    if (!o->msg[0]) {
      fprintf(stderr, "%s: allocation %ld failing: status %d without a message\n", sc->name, k, o->status);
      test_failures++;
    }
    const char *stray = stray_file(dir);
    if (stray) {
      fprintf(stderr, "%s: allocation %ld failing: status %d (%s) but %s is left in %s outside a committed set\n", sc->name,
              k, o->status, o->msg, stray, dir);
      test_failures++;
    }
    return;
  }
  ++*nok;
  const char *dump = getenv("MORPHO_OOM_DUMP"); /* k: write both results to oom-ref.txt and oom-k.txt */
  if (dump && atol(dump) == k) {
    FILE *f = fopen("oom-ref.txt", "w"), *g = fopen("oom-k.txt", "w");
    if (f) fputs(ref->summary, f), fclose(f);
    if (g && o->summary) fputs(o->summary, g);
    if (g) fclose(g);
  }
  if (!o->summary || (!same_result(o->summary, ref->summary) && !warns_more(o->summary, ref->summary))) {
    fprintf(stderr, "%s: allocation %ld failed, the run succeeded, and its result differs from the reference without a warning that says why\n",
            sc->name, k);
    test_failures++;
  }
}

static void run_scenario(const scenario *sc, const char *dir, int all) {
  char path[4096];
  snprintf(path, sizeof path, "%s", test_source("%s", sc->file));
  outcome ref;
  long n, leaked;
  run_once(sc, path, dir, 0, &ref, &n, &leaked); /* warm-up: the dependencies' one-time allocations */
  free(ref.summary);
  run_once(sc, path, dir, 0, &ref, &n, &leaked);
  if (ref.status != MO_OK) {
    fprintf(stderr, "%s: the unarmed run failed (%d): %s\n", sc->name, ref.status, ref.msg);
    test_failures++;
    return;
  }
  if (leaked != 0) {
    fprintf(stderr, "%s: the unarmed run left %ld block(s) allocated\n", sc->name, leaked);
    test_failures++;
  }
  int tried = 0, nfail = 0, nok = 0;
  for (long k = 1; k <= n; ++k) {
    if (!chosen(k, n, sc->samples, all)) continue;
    outcome o;
    long nk;
    atomic_store(&failed, 0);
    run_once(sc, path, dir, k, &o, &nk, &leaked);
    ++tried;
    if (atomic_load(&failed) == 0) { /* a threaded run made fewer allocations this time */
      free(o.summary);
      continue;
    }
    check_run(sc, k, &ref, &o, leaked, dir, &nfail, &nok);
    free(o.summary);
  }
  printf("%s: %ld allocations; %d failure points tried: %d runs failed with a status, %d worked around it; %ld moved "
         "out of SUNDIALS, %ld on an integrator's creator (%ld printed SUNDIALS' message)\n",
         sc->name, n, tried, nfail, nok, atomic_load(&moved), atomic_load(&creators_failed), sundials_printed);
  sundials_printed = 0;
  atomic_store(&moved, 0);
  atomic_store(&creators_failed, 0);
  free(ref.summary);
  remove_tree(dir);
}

int main(int argc, char **argv) {
  TEST_INIT();
  mo_init();
  void *frames[4];
  backtrace(frames, 4); /* loads the unwinder now, not inside an allocation */
  const char *only = argc > 1 ? argv[1] : NULL;
  int all = getenv("MORPHO_OOM_ALL") && !strcmp(getenv("MORPHO_OOM_ALL"), "1");
  static const scenario scenarios[] = {
      {"parse", run_parse, "tests/data/json-strings.json", 0},
      {"load-patterns", run_load_scene, "tests/data/patterns.json", 0},
      {"load-problem", run_load_problem, "tests/data/opt-small.json", 0},
      {"load-conductance", run_load_problem, "tests/data/opt-conductance.json", 0},
      {"load-sweep", run_load_problem, "tests/data/sweep-grid.json", 0},
      {"load-own-curves", run_load_scene, "tests/data/methods-chain.json", 0},
      {"simulate-config4", run_simulate, "problems/fig3-config4.json", OOM_SAMPLES},
      {"simulate-patterns", run_simulate, "tests/data/patterns.json", OOM_SAMPLES},
      {"simulate-own-curves", run_simulate, "tests/data/methods-chain.json", OOM_SAMPLES},
      {"simulate-parts", run_simulate, "tests/data/staggered-carpet.json", OOM_SAMPLES},
      {"sweep", run_sweep, "tests/data/sweep-grid.json", OOM_SAMPLES},
      {"optimize", run_optimize, "tests/data/opt-small.json", OOM_SAMPLES_SEARCH},
  };
  char dir[256];
  snprintf(dir, sizeof dir, "oom-out-%d", (int)getpid());
  snprintf(printed_path, sizeof printed_path, "oom-printed-%d.txt", (int)getpid());
  for (size_t i = 0; i < sizeof scenarios / sizeof scenarios[0]; ++i)
    if (!only || !strcmp(only, scenarios[i].name)) run_scenario(&scenarios[i], dir, all);
  unlink(printed_path);
  TEST_MAIN_END();
}

#else

int main(void) {
  printf("test_oom: skipped under a sanitizer, which owns the allocator\n");
  return SKIP;
}

#endif
