/* strbuf.c: growable strings (see base/strbuf.h). */
#include "base/strbuf.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void mo_sb_printf(mo_strbuf *b, const char *fmt, ...) {
  if (b->oom) return;
  for (;;) {
    size_t room = b->cap - b->n;
    va_list ap;
    va_start(ap, fmt);
    int w = b->s ? vsnprintf(b->s + b->n, room, fmt, ap) : -2;
    va_end(ap);
    if (w >= 0 && (size_t)w < room) {
      b->n += (size_t)w;
      return;
    }
    if (w == -1) {
      b->oom = 1;
      return;
    }
    size_t need = b->n + (w > 0 ? (size_t)w : 0) + 1;
    size_t nc = b->cap ? b->cap : 256;
    while (nc < need) nc *= 2;
    char *ns = realloc(b->s, nc);
    if (!ns) {
      b->oom = 1;
      return;
    }
    if (!b->s) ns[0] = '\0';
    b->s = ns;
    b->cap = nc;
  }
}

void mo_sb_append(mo_strbuf *b, const char *text, size_t len) {
  if (b->oom) return;
  if (b->n + len + 1 > b->cap) {
    size_t nc = b->cap ? b->cap : 256;
    while (nc < b->n + len + 1) nc *= 2;
    char *ns = realloc(b->s, nc);
    if (!ns) {
      b->oom = 1;
      return;
    }
    b->s = ns;
    b->cap = nc;
  }
  memcpy(b->s + b->n, text, len);
  b->n += len;
  b->s[b->n] = '\0';
}

const char *mo_sb_str(const mo_strbuf *b) { return b->s ? b->s : ""; }

size_t mo_text_out(const char *text, char *buf, size_t cap) {
  if (!text) text = "";
  size_t n = strlen(text);
  if (cap > 0 && buf) {
    size_t k = n < cap - 1 ? n : cap - 1;
    memcpy(buf, text, k);
    buf[k] = '\0';
  }
  return n;
}

void mo_sb_free(mo_strbuf *b) {
  free(b->s);
  b->s = NULL;
  b->n = b->cap = 0;
  b->oom = 0;
}
