/*
 * jsonloc.c: a minimal JSON scanner that maps value paths to positions.
 * It trusts the text to be valid JSON (jansson has checked it) and only
 * tracks structure, strings and line/column counting.  Paths are stored in
 * one growing arena and indexed by an open-addressing hash table.
 */
#include "base/jsonloc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct entry {
  size_t path; /* offset into the arena */
  mo_loc key, value;
} entry;

struct mo_jsonloc {
  char *arena;
  size_t arena_len, arena_cap;
  entry *e;
  size_t n, cap;
  size_t *table; /* index+1 into e, 0 = empty */
  size_t table_cap;
};

typedef struct scanner {
  const char *s, *end;
  int line, col;
  mo_jsonloc *L;
  int oom;
  char *path;
  size_t path_len, path_cap;
} scanner;

static uint64_t hash_str(const char *s) {
  uint64_t h = 1469598103934665603ull;
  for (; *s; ++s) h = (h ^ (unsigned char)*s) * 1099511628211ull;
  return h;
}

static void advance(scanner *sc) {
  unsigned char c = (unsigned char)*sc->s++;
  if (c == '\n') {
    ++sc->line;
    sc->col = 1;
  } else if ((c & 0xC0) != 0x80) {
    ++sc->col;
  }
}

static void skip_ws(scanner *sc) {
  while (sc->s < sc->end && (*sc->s == ' ' || *sc->s == '\t' || *sc->s == '\n' || *sc->s == '\r'))
    advance(sc);
}

static int path_push(scanner *sc, const char *text, size_t len) {
  if (sc->path_len + len + 1 > sc->path_cap) {
    size_t nc = sc->path_cap ? sc->path_cap : 256;
    while (nc < sc->path_len + len + 1) nc *= 2;
    char *np = realloc(sc->path, nc);
    if (!np) return sc->oom = 1, -1;
    sc->path = np;
    sc->path_cap = nc;
  }
  memcpy(sc->path + sc->path_len, text, len);
  sc->path_len += len;
  sc->path[sc->path_len] = '\0';
  return 0;
}

static void record(scanner *sc, mo_loc key, mo_loc value) {
  mo_jsonloc *L = sc->L;
  if (sc->oom) return;
  size_t need = sc->path_len + 1;
  if (L->arena_len + need > L->arena_cap) {
    size_t nc = L->arena_cap ? L->arena_cap : 4096;
    while (nc < L->arena_len + need) nc *= 2;
    char *na = realloc(L->arena, nc);
    if (!na) {
      sc->oom = 1;
      return;
    }
    L->arena = na;
    L->arena_cap = nc;
  }
  if (L->n == L->cap) {
    size_t nc = L->cap ? 2 * L->cap : 64;
    entry *ne = realloc(L->e, nc * sizeof *ne);
    if (!ne) {
      sc->oom = 1;
      return;
    }
    L->e = ne;
    L->cap = nc;
  }
  memcpy(L->arena + L->arena_len, sc->path ? sc->path : "", need);
  L->e[L->n].path = L->arena_len;
  L->e[L->n].key = key;
  L->e[L->n].value = value;
  L->arena_len += need;
  L->n++;
}

static void scan_string(scanner *sc, char **out, size_t *out_len) {
  /* at the opening quote; copies raw content (escapes kept) when out */
  advance(sc);
  const char *start = sc->s;
  while (sc->s < sc->end && *sc->s != '"') {
    if (*sc->s == '\\' && sc->s + 1 < sc->end) advance(sc);
    advance(sc);
  }
  if (out) {
    *out = (char *)start;
    *out_len = (size_t)(sc->s - start);
  }
  if (sc->s < sc->end) advance(sc); /* closing quote */
}

static void scan_value(scanner *sc, mo_loc key);

static int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/* Four hex digits at s[at .. at + 3] (all before n) as a code unit; -1 if not. */
static long hex4(const char *s, size_t at, size_t n) {
  if (at + 4 > n) return -1;
  long v = 0;
  for (size_t k = 0; k < 4; ++k) {
    int h = hexval(s[at + k]);
    if (h < 0) return -1;
    v = v * 16 + h;
  }
  return v;
}

/* A code point as UTF-8 into u (room for 4); its length. */
static size_t utf8_encode(unsigned cp, char *u) {
  if (cp < 0x80) {
    u[0] = (char)cp;
    return 1;
  }
  if (cp < 0x800) {
    u[0] = (char)(0xC0 | (cp >> 6));
    u[1] = (char)(0x80 | (cp & 0x3F));
    return 2;
  }
  if (cp < 0x10000) {
    u[0] = (char)(0xE0 | (cp >> 12));
    u[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
    u[2] = (char)(0x80 | (cp & 0x3F));
    return 3;
  }
  u[0] = (char)(0xF0 | (cp >> 18));
  u[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
  u[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
  u[3] = (char)(0x80 | (cp & 0x3F));
  return 4;
}

/* Characters of a key escaped in a path (they would read as its structure). */
static int path_special(char c) { return c == '.' || c == '[' || c == ']' || c == '\\'; }

/* One decoded character of a key onto the path, escaped if special. */
static void push_key_char(scanner *sc, char c) {
  if (path_special(c)) path_push(sc, "\\", 1);
  path_push(sc, &c, 1);
}

/* The \uXXXX escape whose 'u' is s[*i] (with a following low surrogate, as
 * one code point), as UTF-8; *i is left on its last character.  Nothing is
 * pushed for malformed hex digits (the escape is then dropped). */
static void push_u_escape(scanner *sc, const char *s, size_t *i, size_t n) {
  long cp = hex4(s, *i + 1, n);
  if (cp < 0) return;
  *i += 4;
  if (cp >= 0xD800 && cp < 0xDC00 && *i + 6 < n && s[*i + 1] == '\\' && s[*i + 2] == 'u') {
    long lo = hex4(s, *i + 3, n);
    if (lo >= 0xDC00 && lo < 0xE000) {
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
      *i += 6;
    }
  }
  char u[4];
  size_t n8 = utf8_encode((unsigned)cp, u);
  if (n8 == 1) push_key_char(sc, u[0]);
  else path_push(sc, u, n8);
}

/* The character a one-letter escape stands for (itself for \\, \/, \" and any other). */
static char unescape_char(char e) {
  switch (e) {
  case 'n': return '\n';
  case 't': return '\t';
  case 'r': return '\r';
  case 'b': return '\b';
  case 'f': return '\f';
  default: return e;
  }
}

/* Append a JSON string's raw content decoded (escapes, \uXXXX with
 * surrogate pairs, as UTF-8), so that paths match jansson's keys. */
static void push_unescaped(scanner *sc, const char *s, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    char c = s[i];
    if (c != '\\' || i + 1 >= n) {
      push_key_char(sc, c);
      continue;
    }
    char e = s[++i];
    if (e == 'u') {
      push_u_escape(sc, s, &i, n);
      continue;
    }
    push_key_char(sc, unescape_char(e));
  }
}

/* Back to the container's path after one of its members. */
static void path_reset(scanner *sc, size_t base) {
  sc->path_len = base;
  if (sc->path) sc->path[base] = '\0';
}

/* Skip a separator or find the closing bracket; 1 at the end of the container (or the text, or out of memory). */
static int container_step(scanner *sc, char close, int *sep) {
  if (sc->oom) return 1; /* scan_value no longer advances: a container's loop would never end */
  skip_ws(sc);
  if (sc->s >= sc->end) return 1;
  if (*sc->s == close) {
    advance(sc);
    return 1;
  }
  *sep = *sc->s == ',';
  if (*sep) advance(sc);
  return 0;
}

static void scan_object(scanner *sc, size_t base) {
  advance(sc);
  for (;;) {
    int sep;
    if (container_step(sc, '}', &sep)) return;
    if (sep) continue;
    mo_loc kl = {sc->line, sc->col};
    char *name = NULL;
    size_t nlen = 0;
    scan_string(sc, &name, &nlen);
    if (base > 0) path_push(sc, ".", 1);
    push_unescaped(sc, name, nlen);
    skip_ws(sc);
    if (sc->s < sc->end && *sc->s == ':') advance(sc);
    scan_value(sc, kl);
    path_reset(sc, base);
  }
}

/* "[idx]" onto the path. */
static void push_index(scanner *sc, long idx) {
  char buf[32], digits[24];
  int w = 0, nd = 0;
  buf[w++] = '[';
  do {
    digits[nd++] = (char)('0' + idx % 10);
    idx /= 10;
  } while (idx);
  while (nd) buf[w++] = digits[--nd];
  buf[w++] = ']';
  path_push(sc, buf, (size_t)w);
}

static void scan_array(scanner *sc, size_t base) {
  advance(sc);
  for (long idx = 0;;) {
    int sep;
    if (container_step(sc, ']', &sep)) return;
    if (sep) continue;
    push_index(sc, idx);
    mo_loc none = {0, 0};
    scan_value(sc, none);
    path_reset(sc, base);
    ++idx;
  }
}

static void scan_value(scanner *sc, mo_loc key) {
  skip_ws(sc);
  if (sc->s >= sc->end || sc->oom) return;
  mo_loc here = {sc->line, sc->col};
  record(sc, key.line ? key : here, here);
  char c = *sc->s;
  size_t base = sc->path_len;
  if (c == '{') {
    scan_object(sc, base);
  } else if (c == '[') {
    scan_array(sc, base);
  } else if (c == '"') {
    scan_string(sc, NULL, NULL);
  } else {
    while (sc->s < sc->end && *sc->s != ',' && *sc->s != '}' && *sc->s != ']' && *sc->s != ' ' &&
           *sc->s != '\n' && *sc->s != '\t' && *sc->s != '\r')
      advance(sc);
  }
}

static int build_table(mo_jsonloc *L) {
  size_t cap = 16;
  while (cap < 2 * L->n + 1) cap *= 2;
  L->table = calloc(cap, sizeof *L->table);
  if (!L->table) return -1;
  L->table_cap = cap;
  for (size_t i = 0; i < L->n; ++i) {
    size_t h = (size_t)hash_str(L->arena + L->e[i].path) & (cap - 1);
    while (L->table[h]) h = (h + 1) & (cap - 1);
    L->table[h] = i + 1;
  }
  return 0;
}

mo_loc mo_jsonloc_at_offset(const char *text, size_t pos) {
  scanner sc = {text, text + pos, 1, 1, NULL, 0, NULL, 0, 0};
  while (sc.s < sc.end) advance(&sc);
  mo_loc at = {sc.line, sc.col};
  return at;
}

mo_jsonloc *mo_jsonloc_make(const char *text, size_t len) {
  mo_jsonloc *L = calloc(1, sizeof *L);
  if (!L) return NULL;
  scanner sc = {text, text + len, 1, 1, L, 0, NULL, 0, 0};
  if (path_push(&sc, "", 0) == 0) {
    mo_loc none = {0, 0};
    scan_value(&sc, none);
  }
  free(sc.path);
  if (sc.oom || build_table(L) != 0) {
    mo_jsonloc_free(L);
    return NULL;
  }
  return L;
}

size_t mo_jsonloc_member(char *out, size_t size, const char *base, const char *key) {
  size_t n = 0;
#define PUT(ch) (n + 1 < size ? (void)(out[n] = (ch)) : (void)0, ++n)
  for (const char *b = base; *b; ++b) PUT(*b);
  if (base[0]) PUT('.');
  for (const char *k = key; *k; ++k) {
    if (path_special(*k)) PUT('\\');
    PUT(*k);
  }
#undef PUT
  out[n < size ? n : size - 1] = '\0';
  return n;
}

void mo_jsonloc_free(mo_jsonloc *L) {
  if (!L) return;
  free(L->arena);
  free(L->e);
  free(L->table);
  free(L);
}

static const entry *lookup(const mo_jsonloc *L, const char *path) {
  if (!L || !L->table_cap) return NULL;
  size_t h = (size_t)hash_str(path) & (L->table_cap - 1);
  while (L->table[h]) {
    const entry *e = &L->e[L->table[h] - 1];
    if (strcmp(L->arena + e->path, path) == 0) return e;
    h = (h + 1) & (L->table_cap - 1);
  }
  return NULL;
}

mo_loc mo_jsonloc_value(const mo_jsonloc *L, const char *path) {
  const entry *e = lookup(L, path);
  mo_loc none = {0, 0};
  return e ? e->value : none;
}

mo_loc mo_jsonloc_key(const mo_jsonloc *L, const char *path) {
  const entry *e = lookup(L, path);
  mo_loc none = {0, 0};
  return e ? e->key : none;
}
