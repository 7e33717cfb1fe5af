/*
 * base/suggest.h: "did you mean" for misspelt names.
 *
 * The closest candidate by edit distance (Levenshtein, case-insensitive),
 * if it is close enough to be a likely typo: at most 2 edits, and at most a
 * third of the word's length (so that "x" does not suggest "M").
 */
#ifndef MORPHO_BASE_SUGGEST_H
#define MORPHO_BASE_SUGGEST_H

#include <stddef.h>

/** The closest of n candidates (NULL entries skipped), or NULL if none is close. */
const char *mo_suggest(const char *word, const char *const *candidates, int n);

/**
 * Append ", did you mean 'X'?" to a message buffer (msg, cap bytes) when a
 * candidate is close; otherwise leave it.
 */
void mo_suggest_append(char *msg, size_t cap, const char *word, const char *const *candidates, int n);

#endif
