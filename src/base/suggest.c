/* base/suggest.c: closest names by edit distance (see base/suggest.h). */
#include "base/suggest.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

/* Longest name compared; longer words get no suggestion. */
#define SUGGEST_MAX_LEN 64
/* A suggestion is at most this many edits away ... */
#define SUGGEST_MAX_EDITS 2

static int distance(const char *a, const char *b) {
  size_t na = strlen(a), nb = strlen(b);
  if (na > SUGGEST_MAX_LEN || nb > SUGGEST_MAX_LEN) return SUGGEST_MAX_LEN;
  int prev[SUGGEST_MAX_LEN + 1], cur[SUGGEST_MAX_LEN + 1];
  for (size_t j = 0; j <= nb; ++j) prev[j] = (int)j;
  for (size_t i = 1; i <= na; ++i) {
    cur[0] = (int)i;
    for (size_t j = 1; j <= nb; ++j) {
      int sub = prev[j - 1] + (tolower((unsigned char)a[i - 1]) != tolower((unsigned char)b[j - 1]));
      int del = prev[j] + 1, ins = cur[j - 1] + 1;
      cur[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
    }
    memcpy(prev, cur, (nb + 1) * sizeof *prev);
  }
  return prev[nb];
}

const char *mo_suggest(const char *word, const char *const *cand, int n) {
  if (!word || !*word) return NULL;
  int limit = (int)strlen(word) / 3;
  if (limit > SUGGEST_MAX_EDITS) limit = SUGGEST_MAX_EDITS;
  if (limit < 1) limit = 1;
  const char *best = NULL;
  int bd = limit + 1;
  for (int i = 0; i < n; ++i) {
    if (!cand[i] || !strcmp(cand[i], word)) continue;
    int d = distance(word, cand[i]);
    if (d < bd) {
      bd = d;
      best = cand[i];
    }
  }
  return best;
}

void mo_suggest_append(char *msg, size_t cap, const char *word, const char *const *cand, int n) {
  const char *s = mo_suggest(word, cand, n);
  if (!s) return;
  size_t len = strlen(msg);
  if (len < cap) snprintf(msg + len, cap - len, " (did you mean '%s'?)", s);
}
