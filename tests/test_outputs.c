/*
 * test_outputs.c: a run's outputs appear together or not at all
 * (base/outset.h, report/result.h).
 *
 * Two results A and B of one scene (200 and 300 samples: every file
 * differs).  A is written; then B is written in a child process that ends
 * itself (_exit, as a kill would: nothing is cleaned up) at commit step k,
 * for every k.  After each kill the folder must never hold a manifest that
 * disagrees with the files (mo_outset_check != -1), and a manifest that is
 * there must be A's or B's whole.  Writing A again then leaves exactly A
 * with its manifest and no temporaries (the stale ones are removed).  An
 * interrupt flag raised before the write aborts it: the folder keeps A and
 * gains no file, and a table being written stops at its next chunk.
 * mo_move_into_place (how each file goes onto its name): an existing file
 * is replaced and its old content leaves no temporary; a missing name is
 * made; a folder at the name is never swapped out (it fails as rename does).
 * A full disk (a child whose files may not grow beyond L bytes,
 * RLIMIT_FSIZE, for L from 0 to beyond the largest file): B's write fails
 * with MO_EIO and the folder keeps A whole, without temporaries, until L
 * lets every file of B through, when it holds B whole.
 */
#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/fsutil.h"
#include "base/outset.h"
#include "report/result.h"
#include "run/run.h"
#include "testutil.h"

#define DIR_OUT "outputs-test"

static void kill_at(void *user, int k, const char *step) {
  (void)step;
  if (k == *(const int *)user) _exit(0);
}

static int load_run(mo_run *r, const char *scene, int samples) {
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  o.samples = samples;
  int st = mo_run_load(r, scene, &o, &err);
  if (st == MO_OK) st = mo_run_exec(r, &err);
  CHECK_OK(st, err);
  return st;
}

/* Hidden files (temporaries) in the folder. */
static int temporaries(void) {
  DIR *d = opendir(DIR_OUT);
  int n = 0;
  struct dirent *e;
  while (d && (e = readdir(d)))
    if (e->d_name[0] == '.' && strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) ++n;
  if (d) closedir(d);
  return n;
}

/* The folder's summary.json is exactly want. */
static int summary_is(const char *want) {
  char *text = NULL;
  size_t n = 0;
  mo_error err;
  if (mo_read_file(DIR_OUT "/summary.json", MO_MAX_INPUT_BYTES, "summary", MO_EIO, &text, &n, &err) != MO_OK) return 0;
  int same = n == strlen(want) && memcmp(text, want, n) == 0;
  free(text);
  return same;
}

/* Write B in a child that dies at step k; returns 1 if it got there. */
static int killed_write(const mo_run *b, int k) {
  pid_t pid = fork();
  if (pid == 0) {
    mo_error err;
    mo_result_write_set(b->result, DIR_OUT, NULL, kill_at, &k, &err);
    _exit(3); /* the write finished before step k */
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

static void check_kills(const mo_run *a, const mo_run *b) {
  mo_error err;
  int steps = 0, mixed_files = 0;
  for (int k = 0;; ++k) {
    CHECK_OK(mo_result_write_set(a->result, DIR_OUT, NULL, NULL, NULL, &err), err);
    CHECK(mo_outset_check(DIR_OUT, &err) == 1);
    if (!killed_write(b, k)) break;
    ++steps;
    int c = mo_outset_check(DIR_OUT, &err);
    if (c == -1) fprintf(stderr, "killed at step %d: %s\n", k, err.msg);
    CHECK(c != -1);
    if (c == 1) CHECK(summary_is(a->result->summary) || summary_is(b->result->summary));
    if (c == 0) ++mixed_files; /* no manifest: the set is not vouched for */
  }
  printf("%d commit steps killed, %d left no manifest, none a manifest that disagrees\n", steps, mixed_files);
  CHECK(steps >= 3); /* remove manifest, rename each file, write manifest */
  CHECK_OK(mo_result_write_set(a->result, DIR_OUT, NULL, NULL, NULL, &err), err);
  CHECK(mo_outset_check(DIR_OUT, &err) == 1);
  CHECK(summary_is(a->result->summary));
  CHECK(temporaries() == 0);
}

static void check_interrupt(const mo_run *a, const mo_run *b) {
  mo_error err;
  mo_interrupt stop = {0};
  mo_interrupt_raise(&stop);
  /* a long table stops at its next 64 KB chunk once the flag is raised */
  FILE *sink = fopen("/dev/null", "w");
  CHECK(sink && mo_series_write_csv_until(&b->result->series, sink, &stop) == -2);
  CHECK(sink && mo_series_write_csv_until(&b->result->series, sink, NULL) == 0);
  if (sink) fclose(sink);
  CHECK(mo_result_write_set(b->result, DIR_OUT, &stop, NULL, NULL, &err) == MO_EINTERRUPTED);
  CHECK(mo_result_write_set(b->result, DIR_OUT "-fresh", &stop, NULL, NULL, &err) == MO_EINTERRUPTED);
  CHECK(!mo_is_dir(DIR_OUT "-fresh")); /* a folder the aborted set made is removed */
  CHECK(mo_outset_check(DIR_OUT, &err) == 1);
  CHECK(summary_is(a->result->summary));
  CHECK(temporaries() == 0);
}

/* Write B in a child whose files may not grow beyond limit bytes; its status. */
static int limited_write(const mo_run *b, long limit) {
  pid_t pid = fork();
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN); /* the write beyond the limit fails with EFBIG instead */
    struct rlimit rl = {(rlim_t)limit, (rlim_t)limit};
    if (setrlimit(RLIMIT_FSIZE, &rl) != 0) _exit(100);
    mo_error err;
    _exit(mo_result_write_set(b->result, DIR_OUT, NULL, NULL, NULL, &err));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static void check_disk_full(const mo_run *a, const mo_run *b) {
  mo_error err;
  int failed = 0, wrote = 0;
  for (long limit = 0; limit <= (1L << 22) && !wrote; limit = limit ? 2 * limit : 64) {
    CHECK_OK(mo_result_write_set(a->result, DIR_OUT, NULL, NULL, NULL, &err), err);
    int st = limited_write(b, limit);
    CHECK(st == MO_OK || st == MO_EIO);
    CHECK(mo_outset_check(DIR_OUT, &err) == 1);
    CHECK(temporaries() == 0);
    if (st == MO_OK) {
      CHECK(summary_is(b->result->summary));
      wrote = 1;
    } else {
      CHECK(summary_is(a->result->summary));
      ++failed;
    }
  }
  printf("disk full: %d limits failed and kept the old set, then B was written whole\n", failed);
  CHECK(failed >= 3 && wrote);
}

/* A file at path holding text. */
static int put(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  int ok = f && fputs(text, f) >= 0;
  if (f) ok = fclose(f) == 0 && ok;
  return ok;
}

static int holds(const char *path, const char *want) {
  char buf[64] = {0};
  FILE *f = fopen(path, "r");
  size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
  if (f) fclose(f);
  return n == strlen(want) && memcmp(buf, want, n) == 0;
}

static void clean_move_folder(const char *tmp, const char *dst, const char *sub) {
  unlink(DIR_OUT "-move/d/keep");
  unlink(DIR_OUT "-move/.f.tmp/keep"); /* a failed run may have swapped the folder and the file */
  const char *const names[] = {tmp, dst, sub};
  for (int i = 0; i < 3; ++i)
    if (unlink(names[i]) != 0) rmdir(names[i]);
  rmdir(DIR_OUT "-move");
}

static void check_move_into_place(void) {
  const char *tmp = DIR_OUT "-move/.f.tmp", *dst = DIR_OUT "-move/f", *sub = DIR_OUT "-move/d";
  clean_move_folder(tmp, dst, sub); /* what a failed run left */
  CHECK(mo_mkdirs(DIR_OUT "-move", NULL) == MO_OK);
  CHECK(put(tmp, "one") && mo_move_into_place(tmp, dst) == 0 && holds(dst, "one")); /* a new name */
  CHECK(access(tmp, F_OK) != 0);
  CHECK(put(tmp, "two") && mo_move_into_place(tmp, dst) == 0 && holds(dst, "two")); /* over an old file */
  CHECK(access(tmp, F_OK) != 0);                                                      /* the old content is gone */
  CHECK(mkdir(sub, 0755) == 0 && put(DIR_OUT "-move/d/keep", "x"));
  CHECK(put(tmp, "three") && mo_move_into_place(tmp, sub) != 0); /* a folder stays where it is */
  CHECK(holds(DIR_OUT "-move/d/keep", "x") && holds(tmp, "three"));
  clean_move_folder(tmp, dst, sub);
}

int main(void) {
  TEST_INIT();
  char scene[4096];
  snprintf(scene, sizeof scene, "%s/tests/data/issue-config4.json", getenv("MORPHO_SOURCE"));
  mo_run a, b;
  if (load_run(&a, scene, 200) == MO_OK && load_run(&b, scene, 300) == MO_OK) {
    CHECK(strcmp(a.result->summary, b.result->summary) != 0);
    check_kills(&a, &b);
    check_interrupt(&a, &b);
    check_disk_full(&a, &b);
  }
  check_move_into_place();
  mo_run_free(&a);
  mo_run_free(&b);
  TEST_MAIN_END();
}
