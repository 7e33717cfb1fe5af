/* idmap.c: id -> index map by open addressing (see base/idmap.h). */
#include "base/idmap.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct slot {
  const char *key; /* NULL: empty */
  int value;
} slot;

struct mo_idmap {
  slot *slot;
  size_t cap; /* a power of two */
  size_t n;
};

static uint64_t hash_id(const char *s) {
  uint64_t h = 1469598103934665603ull; /* FNV-1a, 64 bit */
  for (; *s; ++s) h = (h ^ (unsigned char)*s) * 1099511628211ull;
  return h;
}

/* The slot of key, or the empty slot where it would go. */
static slot *find(const mo_idmap *m, const char *key) {
  size_t mask = m->cap - 1, i = (size_t)hash_id(key) & mask;
  while (m->slot[i].key && strcmp(m->slot[i].key, key) != 0) i = (i + 1) & mask;
  return &m->slot[i];
}

static int grow(mo_idmap *m, size_t cap) {
  slot *old = m->slot;
  size_t oldcap = m->cap;
  m->slot = calloc(cap, sizeof *m->slot);
  if (!m->slot) {
    m->slot = old;
    return -1;
  }
  m->cap = cap;
  for (size_t i = 0; i < oldcap; ++i)
    if (old[i].key) *find(m, old[i].key) = old[i];
  free(old);
  return 0;
}

mo_idmap *mo_idmap_make(int n) {
  mo_idmap *m = calloc(1, sizeof *m);
  size_t cap = 16;
  while (n > 0 && cap < 2 * (size_t)n) cap *= 2;
  if (!m || grow(m, cap) != 0) {
    free(m);
    return NULL;
  }
  return m;
}

void mo_idmap_free(mo_idmap *m) {
  if (!m) return;
  free(m->slot);
  free(m);
}

int mo_idmap_put(mo_idmap *m, const char *key, int value) {
  slot *s = find(m, key);
  if (s->key) return s->value;
  if (2 * (m->n + 1) > m->cap) {
    if (grow(m, 2 * m->cap) != 0) return MO_IDMAP_NOMEM;
    s = find(m, key);
  }
  s->key = key;
  s->value = value;
  m->n++;
  return -1;
}

int mo_idmap_get(const mo_idmap *m, const char *key) {
  const slot *s = find(m, key);
  return s->key ? s->value : -1;
}
