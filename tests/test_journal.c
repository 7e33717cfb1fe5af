/*
 * test_journal.c: task records and the journal (design/tasks.h,
 * design/journal.h): every double reads back to its very bits (random bit
 * patterns, subnormals, signed zeros, infinities, NaN payloads), strings
 * with separators survive, and the journal keeps intact lines, drops a cut
 * last line, and refuses a damaged middle line and another scene's header.
 */
#include <stdint.h>
#include <string.h>
#include <unistd.h>

#include "design/journal.h"
#include "design/tasks.h"
#include "testutil.h"

static uint64_t next_bits(uint64_t *s) { /* splitmix64 */
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static void test_doubles(void) {
  static const uint64_t special[] = {0, 0x8000000000000000ULL, 1, 0x000fffffffffffffULL, 0x0010000000000000ULL,
                                     0x7fefffffffffffffULL, 0x7ff0000000000000ULL, 0xfff0000000000000ULL,
                                     0x7ff8000000000000ULL, 0xfff8000000000001ULL, 0x3ff0000000000000ULL,
                                     0x3fb999999999999aULL};
  enum { NRAND = 200000, NSPEC = sizeof special / sizeof special[0], N = NRAND + NSPEC };
  double *v = malloc(N * sizeof *v), *w = malloc(N * sizeof *w);
  uint64_t seed = 42;
  for (int i = 0; i < N; ++i) {
    uint64_t b = i < NSPEC ? special[i] : next_bits(&seed);
    memcpy(&v[i], &b, sizeof b);
  }
  mo_strbuf sb = {0};
  mo_rec_dbls(&sb, v, N);
  mo_rec_in in = {mo_sb_str(&sb), 0};
  mo_rec_get_dbls(&in, w, N);
  CHECK(!in.bad);
  int same = 0;
  for (int i = 0; i < N; ++i) same += !memcmp(&v[i], &w[i], sizeof v[i]);
  CHECK(same == N);
  if (same != N) fprintf(stderr, "%d of %d doubles changed\n", N - same, N);
  mo_sb_free(&sb);
  free(v);
  free(w);
}

static void test_strings(void) {
  mo_strbuf sb = {0};
  mo_rec_str(&sb, "a b%c#d=e\n\tf");
  mo_rec_str(&sb, "");
  mo_rec_int(&sb, -17);
  CHECK(!strchr(mo_sb_str(&sb), '\n') && !strchr(mo_sb_str(&sb), '#'));
  char s1[64], s2[64];
  mo_rec_in in = {mo_sb_str(&sb), 0};
  mo_rec_get_str(&in, s1, sizeof s1);
  mo_rec_get_str(&in, s2, sizeof s2);
  CHECK(!strcmp(s1, "a b%c#d=e\n\tf"));
  CHECK(s2[0] == '\0');
  CHECK(mo_rec_get_int(&in) == -17 && !in.bad);
  mo_rec_get_int(&in); /* past the end */
  CHECK(in.bad);
  mo_sb_free(&sb);
}

static void append_text(const char *path, const char *text) {
  FILE *fp = fopen(path, "a");
  fputs(text, fp);
  fclose(fp);
}

static void test_journal(void) {
  char path[] = "test-journal.txt";
  mo_error err;
  mo_journal *J = NULL;
  CHECK_OK(mo_journal_open(&J, path, "sweep", 1234, 10, 0, &err), err);
  CHECK_OK(mo_journal_append(J, 3, "r3 x", 4, &err), err);
  CHECK_OK(mo_journal_append(J, 0, "r0", 2, &err), err);
  CHECK_OK(mo_journal_append(J, 7, "r7", 2, &err), err);
  CHECK_OK(mo_journal_close(J, &err), err);
  append_text(path, "5 r5 #1234"); /* a line cut by a kill */
  CHECK_OK(mo_journal_open(&J, path, "sweep", 1234, 10, 1, &err), err);
  CHECK(mo_journal_replayed(J) == 3 && mo_journal_dropped_tail(J));
  CHECK(J && mo_journal_find(J, 3) && !strcmp(mo_journal_find(J, 3), "r3 x"));
  CHECK(J && mo_journal_find(J, 7) && !mo_journal_find(J, 5) && !mo_journal_find(J, 1));
  CHECK_OK(mo_journal_append(J, 5, "r5", 2, &err), err);
  CHECK_OK(mo_journal_close(J, &err), err);
  CHECK_OK(mo_journal_open(&J, path, "sweep", 1234, 10, 1, &err), err);
  CHECK(mo_journal_replayed(J) == 4 && !mo_journal_dropped_tail(J) && mo_journal_find(J, 5));
  mo_journal_close(J, &err);
  /* another scene, another kind */
  CHECK(mo_journal_open(&J, path, "sweep", 999, 10, 1, &err) == MO_EARG && strstr(err.msg, "another scene"));
  CHECK(mo_journal_open(&J, path, "optimize", 1234, 10, 1, &err) == MO_EARG && strstr(err.msg, "sweep run"));
  /* a damaged line before intact ones: "r0" edited to "q0" */
  FILE *fp = fopen(path, "r+");
  char text[4096];
  size_t n = fread(text, 1, sizeof text - 1, fp);
  text[n] = '\0';
  char *r0 = strstr(text, " r0 ");
  CHECK(r0 != NULL);
  if (r0) {
    fseek(fp, (long)(r0 - text) + 1, SEEK_SET);
    fputc('q', fp);
  }
  fclose(fp);
  CHECK(mo_journal_open(&J, path, "sweep", 1234, 10, 1, &err) == MO_EARG && strstr(err.msg, ":3:1: damaged"));
  unlink(path);
}

int main(void) {
  test_doubles();
  test_strings();
  test_journal();
  TEST_MAIN_END();
}
