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

/** The text so far ("" if empty). */
const char *mo_sb_str(const mo_strbuf *b);

/** Free the text and reset. */
void mo_sb_free(mo_strbuf *b);

#endif
