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

/* Append a JSON string's raw content decoded (escapes, \uXXXX with
 * surrogate pairs, as UTF-8), so that paths match jansson's keys. */
static void push_unescaped(scanner *sc, const char *s, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    char c = s[i];
    if (c != '\\' || i + 1 >= n) {
      path_push(sc, &c, 1);
      continue;
    }
    char e = s[++i];
    char out = e;
    switch (e) {
    case 'n': out = '\n'; break;
    case 't': out = '\t'; break;
    case 'r': out = '\r'; break;
    case 'b': out = '\b'; break;
    case 'f': out = '\f'; break;
    case 'u': {
      unsigned cp = 0;
      int ok = i + 4 < n;
      for (int k = 1; ok && k <= 4; ++k) {
        int h = hexval(s[i + k]);
        if (h < 0) ok = 0;
        else cp = cp * 16 + (unsigned)h;
      }
      if (!ok) continue;
      i += 4;
      if (cp >= 0xD800 && cp < 0xDC00 && i + 6 < n && s[i + 1] == '\\' && s[i + 2] == 'u') {
        unsigned lo = 0;
        int ok2 = 1;
        for (int k = 3; ok2 && k <= 6; ++k) {
          int h = hexval(s[i + k]);
          if (h < 0) ok2 = 0;
          else lo = lo * 16 + (unsigned)h;
        }
        if (ok2 && lo >= 0xDC00 && lo < 0xE000) {
          cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          i += 6;
        }
      }
      char u[4];
      size_t ul;
      if (cp < 0x80) {
        u[0] = (char)cp;
        ul = 1;
      } else if (cp < 0x800) {
        u[0] = (char)(0xC0 | (cp >> 6));
        u[1] = (char)(0x80 | (cp & 0x3F));
        ul = 2;
      } else if (cp < 0x10000) {
        u[0] = (char)(0xE0 | (cp >> 12));
        u[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
        u[2] = (char)(0x80 | (cp & 0x3F));
        ul = 3;
      } else {
        u[0] = (char)(0xF0 | (cp >> 18));
        u[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
        u[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
        u[3] = (char)(0x80 | (cp & 0x3F));
        ul = 4;
      }
      path_push(sc, u, ul);
      continue;
    }
    default: break;
    }
    path_push(sc, &out, 1);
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
    advance(sc);
    for (;;) {
      skip_ws(sc);
      if (sc->s >= sc->end) return;
      if (*sc->s == '}') {
        advance(sc);
        break;
      }
      if (*sc->s == ',') {
        advance(sc);
        continue;
      }
      mo_loc kl = {sc->line, sc->col};
      char *name = NULL;
      size_t nlen = 0;
      scan_string(sc, &name, &nlen);
      if (base > 0) path_push(sc, ".", 1);
      push_unescaped(sc, name, nlen);
      skip_ws(sc);
      if (sc->s < sc->end && *sc->s == ':') advance(sc);
      scan_value(sc, kl);
      sc->path_len = base;
      if (sc->path) sc->path[base] = '\0';
    }
  } else if (c == '[') {
    advance(sc);
    long idx = 0;
    for (;;) {
      skip_ws(sc);
      if (sc->s >= sc->end) return;
      if (*sc->s == ']') {
        advance(sc);
        break;
      }
      if (*sc->s == ',') {
        advance(sc);
        continue;
      }
      char buf[32];
      int w = 0;
      buf[w++] = '[';
      char digits[24];
      int nd = 0;
      long v = idx;
      do {
        digits[nd++] = (char)('0' + v % 10);
        v /= 10;
      } while (v);
      while (nd) buf[w++] = digits[--nd];
      buf[w++] = ']';
      path_push(sc, buf, (size_t)w);
      mo_loc none = {0, 0};
      scan_value(sc, none);
      sc->path_len = base;
      if (sc->path) sc->path[base] = '\0';
      ++idx;
    }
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
