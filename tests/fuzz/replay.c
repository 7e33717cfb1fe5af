/*
 * replay.c: main() of a harness in the normal build.  Runs the harness on
 * every regular file of the folders (or files) named on the command line,
 * in name order, and prints how many inputs ran; a crash, a sanitizer
 * report or a hang fails the CTest test that calls it.
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "base/fsutil.h"
#include "load/spec.h"
#include "fuzz.h"

static int run_file(const char *path) {
  char *text = NULL;
  size_t len = 0;
  mo_error err;
  if (mo_read_file(path, MO_MAX_INPUT_BYTES, "fuzz input", MO_EIO, &text, &len, &err) != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    return -1;
  }
  LLVMFuzzerTestOneInput((const uint8_t *)text, len);
  free(text);
  return 0;
}

static int cmp_name(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Every regular file directly in dir; returns the count run, or -1. */
static long run_dir(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  char **names = NULL;
  size_t n = 0, cap = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.') continue;
    if (n == cap) {
      cap = cap ? 2 * cap : 64;
      char **nn = realloc(names, cap * sizeof *names);
      if (!nn) break;
      names = nn;
    }
    names[n++] = strdup(e->d_name);
  }
  closedir(d);
  if (n) qsort(names, n, sizeof *names, cmp_name);
  long ran = 0;
  char path[4096];
  for (size_t i = 0; i < n; ++i) {
    if (names[i] && mo_path_join(path, sizeof path, dir, names[i]) == 0 && mo_is_file(path) && run_file(path) == 0) ++ran;
    free(names[i]);
  }
  free(names);
  return ran;
}

int main(int argc, char **argv) {
  long total = 0;
  for (int i = 1; i < argc; ++i) {
    long k = mo_is_dir(argv[i]) ? run_dir(argv[i]) : (run_file(argv[i]) == 0 ? 1 : -1);
    if (k < 0) {
      fprintf(stderr, "%s: cannot read, expected a folder or file of inputs\n", argv[i]);
      return 1;
    }
    total += k;
  }
  printf("%ld inputs replayed\n", total);
  return 0;
}
