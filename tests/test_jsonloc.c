/*
 * test_jsonloc.c: source locations of JSON values (base/jsonloc.h).
 * Every expected line:col below was counted by hand from the text (columns
 * in characters, 1-based; a UTF-8 character is one column).
 */
#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "base/jsonloc.h"
#include "load/spec.h"
#include "testutil.h"

/* Lines of the main text (UTF-8 in the source: u-umlaut, e-acute, a right
 * arrow, i-diaeresis; JSON escapes \" and \\ inside strings). */
static const char *TEXT =
    "{\n"                                                       /* 1 */
    "  \"name\": \"t\",\n"                                      /* 2 */
    "  \"list\": [\n"                                           /* 3 */
    "    {\"a\": 1, \"b\": \"x]}\"},\n"                         /* 4 */
    "    {\"a\": [10, 20],\n"                                   /* 5 */
    "     \"c\": \"q\\\"{[\", \"d\": {\"e\": [true, {\"f\": null}]}}\n" /* 6 */
    "  ],\n"                                                    /* 7 */
    "  \"\xc3\xbc\": \"\xc3\xa9\xe2\x86\x92x\", \"\xc3\xbcn\xc3\xaf\": {\"k\": -1.5e3},\n" /* 8 */
    "  \"esc\": \"back\\\\slash\\\\\", \"after\": 2\n"          /* 9 */
    "}\n";                                                      /* 10 */

typedef struct expect {
  const char *path;
  int kline, kcol; /* key position (= value's for non-members) */
  int vline, vcol; /* value position */
} expect;

static const expect EXPECT[] = {
    {"", 1, 1, 1, 1},
    {"name", 2, 3, 2, 11},
    {"list", 3, 3, 3, 11},
    {"list[0]", 4, 5, 4, 5},
    {"list[0].a", 4, 6, 4, 11},
    {"list[0].b", 4, 14, 4, 19},
    {"list[1]", 5, 5, 5, 5},
    {"list[1].a", 5, 6, 5, 11},
    {"list[1].a[0]", 5, 12, 5, 12},
    {"list[1].a[1]", 5, 16, 5, 16},
    {"list[1].c", 6, 6, 6, 11},
    {"list[1].d", 6, 20, 6, 25},
    {"list[1].d.e", 6, 26, 6, 31},
    {"list[1].d.e[0]", 6, 32, 6, 32},
    {"list[1].d.e[1]", 6, 38, 6, 38},
    {"list[1].d.e[1].f", 6, 39, 6, 44},
    {"\xc3\xbc", 8, 3, 8, 8},
    {"\xc3\xbcn\xc3\xaf", 8, 15, 8, 22},
    {"\xc3\xbcn\xc3\xaf.k", 8, 23, 8, 28},
    {"esc", 9, 3, 9, 10},
    {"after", 9, 27, 9, 36},
};

static void check_loc(const char *what, const char *path, mo_loc got, int line, int col) {
  int same = got.line == line && got.col == col;
  if (!same)
    fprintf(stderr, "  %s of '%s': got %d:%d, expected %d:%d\n", what, path, got.line, got.col,
            line, col);
  CHECK(same);
}

static void test_main_text(void) {
  /* the text is valid JSON (the locator's precondition) */
  json_error_t je;
  json_t *root = json_loads(TEXT, 0, &je);
  CHECK(root != NULL);
  if (!root) fprintf(stderr, "  jansson: %d:%d: %s\n", je.line, je.column, je.text);
  if (root) {
    CHECK(strcmp(json_string_value(json_object_get(root, "esc")), "back\\slash\\") == 0);
    json_decref(root);
  }
  mo_jsonloc *L = mo_jsonloc_make(TEXT, strlen(TEXT));
  CHECK(L != NULL);
  if (!L) return;
  int nchecked = 0;
  for (size_t i = 0; i < sizeof EXPECT / sizeof EXPECT[0]; ++i) {
    const expect *e = &EXPECT[i];
    check_loc("value", e->path, mo_jsonloc_value(L, e->path), e->vline, e->vcol);
    check_loc("key", e->path, mo_jsonloc_key(L, e->path), e->kline, e->kcol);
    nchecked += 2;
  }
  CHECK(nchecked == 42);
  /* unknown paths: {0, 0} */
  const char *unknown[] = {"nope", "list[2]", "list[0].c", "list.a", "list[0]a", "name.x",
                           "list[1].d.e[2]", "list[1].d.f", "LIST", "list[01]", "[0]",
                           "\xc3\xbc.k", "after ", ".name"};
  for (size_t i = 0; i < sizeof unknown / sizeof unknown[0]; ++i) {
    check_loc("value", unknown[i], mo_jsonloc_value(L, unknown[i]), 0, 0);
    check_loc("key", unknown[i], mo_jsonloc_key(L, unknown[i]), 0, 0);
  }
  mo_jsonloc_free(L);
}

static void test_other_texts(void) {
  /* NULL locator: unknown */
  check_loc("value", "x", mo_jsonloc_value(NULL, "x"), 0, 0);
  check_loc("key", "x", mo_jsonloc_key(NULL, "x"), 0, 0);
  mo_jsonloc_free(NULL);

  /* a top-level array with CRLF line ends and a tab (one column) */
  {
    const char *t = "[\r\n 1,\r\n  {\"a\":\t2}\r\n]";
    mo_jsonloc *L = mo_jsonloc_make(t, strlen(t));
    CHECK(L != NULL);
    if (L) {
      check_loc("value", "", mo_jsonloc_value(L, ""), 1, 1);
      check_loc("value", "[0]", mo_jsonloc_value(L, "[0]"), 2, 2);
      check_loc("value", "[1]", mo_jsonloc_value(L, "[1]"), 3, 3);
      check_loc("key", "[1].a", mo_jsonloc_key(L, "[1].a"), 3, 4);
      check_loc("value", "[1].a", mo_jsonloc_value(L, "[1].a"), 3, 9);
      check_loc("value", "[2]", mo_jsonloc_value(L, "[2]"), 0, 0);
      mo_jsonloc_free(L);
    }
  }
  /* empty containers, a compact one-line text, and a value on its own
   * line after a key */
  {
    const char *t = "{\"e\": {}, \"f\": [], \"g\":\n\n   [[], [[\"deep\"]]]}";
    mo_jsonloc *L = mo_jsonloc_make(t, strlen(t));
    CHECK(L != NULL);
    if (L) {
      check_loc("value", "e", mo_jsonloc_value(L, "e"), 1, 7);
      check_loc("value", "f", mo_jsonloc_value(L, "f"), 1, 16);
      check_loc("key", "g", mo_jsonloc_key(L, "g"), 1, 20);
      check_loc("value", "g", mo_jsonloc_value(L, "g"), 3, 4);
      check_loc("value", "g[0]", mo_jsonloc_value(L, "g[0]"), 3, 5);
      check_loc("value", "g[1]", mo_jsonloc_value(L, "g[1]"), 3, 9);
      check_loc("value", "g[1][0]", mo_jsonloc_value(L, "g[1][0]"), 3, 10);
      check_loc("value", "g[1][0][0]", mo_jsonloc_value(L, "g[1][0][0]"), 3, 11);
      check_loc("value", "g[0][0]", mo_jsonloc_value(L, "g[0][0]"), 0, 0);
      check_loc("value", "e.x", mo_jsonloc_value(L, "e.x"), 0, 0);
      mo_jsonloc_free(L);
    }
  }
  /* many members: the index grows past its first allocation; positions
   * stay right (member i on line i + 2, key at column 3, value at column 13) */
  {
    enum { NM = 3000 };
    static char big[NM * 24 + 16];
    size_t used = 0;
    used += (size_t)snprintf(big + used, sizeof big - used, "{\n");
    for (int i = 0; i < NM; ++i)
      used += (size_t)snprintf(big + used, sizeof big - used, "  \"k%05d\": %d%s\n", i, i,
                               i + 1 < NM ? "," : "");
    used += (size_t)snprintf(big + used, sizeof big - used, "}\n");
    mo_jsonloc *L = mo_jsonloc_make(big, used);
    CHECK(L != NULL);
    if (L) {
      int bad = 0;
      for (int i = 0; i < NM; ++i) {
        char path[16];
        snprintf(path, sizeof path, "k%05d", i);
        mo_loc v = mo_jsonloc_value(L, path), k = mo_jsonloc_key(L, path);
        if (v.line != i + 2 || v.col != 13 || k.line != i + 2 || k.col != 3) ++bad;
      }
      if (bad) fprintf(stderr, "  %d of %d members misplaced\n", bad, NM);
      CHECK(bad == 0);
      mo_jsonloc_free(L);
    }
  }
  /* keys written with JSON escapes: a path names the key as jansson
   * decodes it (that is how callers build paths: from json_object keys), so
   * the key a\"b is found under the path a"b and \u00fc under the UTF-8
   * u-umlaut */
  {
    const char *t = "{\"a\\\"b\": 1, \"\\u00fc\": 2}";
    json_t *root = json_loads(t, 0, NULL);
    CHECK(root != NULL && json_object_get(root, "a\"b") && json_object_get(root, "\xc3\xbc"));
    json_decref(root);
    mo_jsonloc *L = mo_jsonloc_make(t, strlen(t));
    CHECK(L != NULL);
    if (L) {
      check_loc("key", "a\"b", mo_jsonloc_key(L, "a\"b"), 1, 2);
      check_loc("value", "a\"b", mo_jsonloc_value(L, "a\"b"), 1, 10);
      check_loc("key", "\xc3\xbc", mo_jsonloc_key(L, "\xc3\xbc"), 1, 13);
      check_loc("value", "\xc3\xbc", mo_jsonloc_value(L, "\xc3\xbc"), 1, 23);
      mo_jsonloc_free(L);
    }
  }
  /* a key with '.', '[', ']' or '\' in it (written raw or as an escape) is
   * recorded escaped, under the path mo_jsonloc_member gives, so that the key
   * "a.b" is not taken for the member b of a */
  {
    const char *t = "{\"a\": {\"b\": 1}, \"a.b\": 2, \"c[0]\": 3, \"d\\\\\": 4, \"e\\u002ef\": 5}";
    mo_jsonloc *L = mo_jsonloc_make(t, strlen(t));
    CHECK(L != NULL);
    if (L) {
      char p[32];
      check_loc("value", "a.b", mo_jsonloc_value(L, "a.b"), 1, 13);
      mo_jsonloc_member(p, sizeof p, "", "a.b");
      CHECK(strcmp(p, "a\\.b") == 0);
      check_loc("value", "key a.b", mo_jsonloc_value(L, p), 1, 24);
      mo_jsonloc_member(p, sizeof p, "", "c[0]");
      check_loc("value", "key c[0]", mo_jsonloc_value(L, p), 1, 35);
      mo_jsonloc_member(p, sizeof p, "", "d\\");
      check_loc("value", "key d\\", mo_jsonloc_value(L, p), 1, 45);
      mo_jsonloc_member(p, sizeof p, "", "e.f");
      check_loc("value", "key e\\u002ef", mo_jsonloc_value(L, p), 1, 60);
      mo_jsonloc_free(L);
    }
    char q[8];
    CHECK(mo_jsonloc_member(q, sizeof q, "x", "y.z") == 6 && strcmp(q, "x.y\\.z") == 0);
    CHECK(mo_jsonloc_member(q, 4, "ab", "c.d") == 7 && strcmp(q, "ab.") == 0);
  }
  /* a surrogate pair escape (U+1F600) decodes to 4-byte UTF-8, and the
   * same character written raw counts as one column */
  {
    const char *t = "{\"\\ud83d\\ude00\": 1, \"x\xf0\x9f\x98\x80\": 2}";
    json_t *root = json_loads(t, 0, NULL);
    CHECK(root != NULL && json_object_get(root, "\xf0\x9f\x98\x80") &&
          json_object_get(root, "x\xf0\x9f\x98\x80"));
    json_decref(root);
    mo_jsonloc *L = mo_jsonloc_make(t, strlen(t));
    CHECK(L != NULL);
    if (L) {
      check_loc("key", "U+1F600", mo_jsonloc_key(L, "\xf0\x9f\x98\x80"), 1, 2);
      check_loc("value", "U+1F600", mo_jsonloc_value(L, "\xf0\x9f\x98\x80"), 1, 18);
      check_loc("key", "xU+1F600", mo_jsonloc_key(L, "x\xf0\x9f\x98\x80"), 1, 21);
      check_loc("value", "xU+1F600", mo_jsonloc_value(L, "x\xf0\x9f\x98\x80"), 1, 27);
      mo_jsonloc_free(L);
    }
  }
  /* an empty text: nothing is known, not even the root */
  {
    mo_jsonloc *L = mo_jsonloc_make("", 0);
    CHECK(L != NULL);
    if (L) {
      check_loc("value", "", mo_jsonloc_value(L, ""), 0, 0);
      mo_jsonloc_free(L);
    }
  }
}

/* The loader's API misuse is a status, not a crash: a spec needs a curve cache. */
static void test_no_cache(void) {
  mo_spec *s = (mo_spec *)&s;
  mo_jsonloc *L = (mo_jsonloc *)&L;
  mo_error err;
  CHECK(mo_spec_load("problems/fig3-config4.json", NULL, &s, &L, &err) == MO_EARG);
  CHECK(s == NULL && L == NULL);
  CHECK(strstr(err.msg, "curve cache") != NULL);
  json_t *root = json_object();
  CHECK(mo_spec_from_json(root, "x.json", NULL, NULL, &s, &err) == MO_EARG);
  CHECK(s == NULL);
  json_decref(root);
}

int main(void) {
  TEST_INIT();
  test_no_cache();
  test_main_text();
  test_other_texts();
  TEST_MAIN_END();
}
