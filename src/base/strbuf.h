/*
 * base/strbuf.h: a growable string for building reports and scripts.
 */
#ifndef MORPHO_STRBUF_H
#define MORPHO_STRBUF_H

#include <stddef.h>

/** A growable NUL-terminated string; zero-initialise before use. */
typedef struct mo_strbuf {
  char *s;    /**< text (NULL until the first append) */
  size_t n;   /**< length */
  size_t cap; /**< capacity */
  int oom;    /**< an append failed for lack of memory */
} mo_strbuf;

/** Append formatted text. */
void mo_sb_printf(mo_strbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/** Append len bytes of text (no NUL among them): the fast path for many short pieces. */
void mo_sb_append(mo_strbuf *b, const char *text, size_t len);

/** The text so far ("" if empty). */
const char *mo_sb_str(const mo_strbuf *b);

/**
 * Copy text into a caller's buffer of cap bytes (NUL-terminated, cut if it
 * does not fit) and return the text's whole length, so that a call with
 * cap 0 sizes the buffer (the public *_json and *_csv functions).
 */
size_t mo_text_out(const char *text, char *buf, size_t cap);

/** Free the text and reset. */
void mo_sb_free(mo_strbuf *b);

#endif
