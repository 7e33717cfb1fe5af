/* jsonpath.c: path access into jansson trees (see base/jsonpath.h). */
#include "base/jsonpath.h"

#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/strbuf.h"

/* Walk to the parent of the last component; returns the parent and fills
 * the last component (key, or index when *is_index). */
static json_t *walk(json_t *root, const char *path, char *key, size_t keylen, long *index, int *is_index,
                    char *why, size_t whylen) {
  json_t *cur = root;
  const char *p = path;
  if (!*p) {
    snprintf(why, whylen, "empty path");
    return NULL;
  }
  for (;;) {
    /* one component: key or [index] */
    char k[256];
    long idx = -1;
    int isidx = 0;
    if (*p == '[') {
      char *end;
      idx = strtol(p + 1, &end, 10);
      if (end == p + 1 || *end != ']' || idx < 0) {
        snprintf(why, whylen, "bad index at '%s'", p);
        return NULL;
      }
      isidx = 1;
      p = end + 1;
    } else {
      size_t n = strcspn(p, ".[");
      if (n == 0 || n >= sizeof k) {
        snprintf(why, whylen, "bad component at '%s'", p);
        return NULL;
      }
      memcpy(k, p, n);
      k[n] = '\0';
      p += n;
    }
    int last = *p == '\0';
    if (!last && *p == '.') {
      ++p;
      if (!*p) {
        snprintf(why, whylen, "path ends with '.'");
        return NULL;
      }
    }
    if (last) {
      if (isidx) {
        *is_index = 1;
        *index = idx;
      } else {
        *is_index = 0;
        snprintf(key, keylen, "%s", k);
      }
      return cur;
    }
    if (isidx) {
      if (!json_is_array(cur) || (size_t)idx >= json_array_size(cur)) {
        snprintf(why, whylen, "no element [%ld]", idx);
        return NULL;
      }
      cur = json_array_get(cur, (size_t)idx);
    } else {
      if (!json_is_object(cur) || !(cur = json_object_get(cur, k))) {
        snprintf(why, whylen, "no '%s'", k);
        return NULL;
      }
    }
  }
}

json_t *mo_jsonpath_get(json_t *root, const char *path) {
  char key[256], why[128];
  long idx;
  int isidx;
  json_t *parent = walk(root, path, key, sizeof key, &idx, &isidx, why, sizeof why);
  if (!parent) return NULL;
  if (isidx) return json_is_array(parent) && (size_t)idx < json_array_size(parent) ? json_array_get(parent, (size_t)idx) : NULL;
  return json_is_object(parent) ? json_object_get(parent, key) : NULL;
}

int mo_jsonpath_set(json_t *root, const char *path, json_t *value, char *why, size_t whylen) {
  char key[256];
  long idx;
  int isidx;
  json_t *parent = walk(root, path, key, sizeof key, &idx, &isidx, why, whylen);
  if (!parent) {
    json_decref(value);
    return -1;
  }
  if (isidx) {
    if (!json_is_array(parent) || (size_t)idx >= json_array_size(parent)) {
      snprintf(why, whylen, "no element [%ld]", idx);
      json_decref(value);
      return -1;
    }
    return json_array_set_new(parent, (size_t)idx, value) == 0 ? 0 : -1;
  }
  if (!json_is_object(parent)) {
    snprintf(why, whylen, "'%s' is not inside an object", key);
    json_decref(value);
    return -1;
  }
  return json_object_set_new(parent, key, value) == 0 ? 0 : -1;
}

json_t *mo_json_num(double x) { return isfinite(x) ? json_real(x) : json_null(); }

/* What this thread has failed to add to or allocate in jansson's trees
 * (jsonpath.h).  jansson's allocator is wrapped when the library is loaded,
 * before any thread can be inside jansson (its function pointers are plain
 * globals), and the wrapper calls the functions installed before it. */
static _Thread_local long json_failures;
static json_malloc_t inner_malloc = malloc;
static json_free_t inner_free = free;

/* The emergency reserve (jsonpath.h): a bump arena that serves jansson's allocations that failed, shared by
 * every thread under a lock (taken only on a failure and on freeing a block of it), and emptied when its last
 * block is freed.  It lies in the zero-filled segment, so its pages cost nothing until a failure touches them. */
#define RESERVE_ALIGN _Alignof(max_align_t)
static _Alignas(max_align_t) unsigned char reserve[MO_JSON_RESERVE_BYTES];
static size_t reserve_used;  /* bytes handed out since the reserve was last empty */
static long reserve_blocks;  /* blocks handed out and not yet freed */
static pthread_mutex_t reserve_lock = PTHREAD_MUTEX_INITIALIZER;

static int in_reserve(const void *p) {
  uintptr_t a = (uintptr_t)p, lo = (uintptr_t)reserve;
  return a >= lo && a < lo + sizeof reserve;
}

static void *reserve_take(size_t n) {
  size_t need = (n + RESERVE_ALIGN - 1) / RESERVE_ALIGN * RESERVE_ALIGN;
  if (need < n || pthread_mutex_lock(&reserve_lock) != 0) return NULL;
  void *p = NULL;
  if (need <= sizeof reserve - reserve_used) {
    p = reserve + reserve_used;
    reserve_used += need;
    reserve_blocks++;
  }
  pthread_mutex_unlock(&reserve_lock);
  return p;
}

static void reserve_give(void) {
  if (pthread_mutex_lock(&reserve_lock) != 0) return; /* the block stays taken: the reserve only shrinks */
  if (--reserve_blocks == 0) reserve_used = 0;
  pthread_mutex_unlock(&reserve_lock);
}

static void *watched_malloc(size_t n) {
  void *p = inner_malloc(n);
  if (p) return p;
  json_failures++;
  return reserve_take(n);
}

static void watched_free(void *p) {
  if (in_reserve(p)) reserve_give();
  else inner_free(p);
}

__attribute__((constructor)) static void install_watch(void) {
  json_get_alloc_funcs(&inner_malloc, &inner_free);
  if (!inner_malloc || inner_malloc == watched_malloc) inner_malloc = malloc;
  if (!inner_free || inner_free == watched_free) inner_free = free;
  json_set_alloc_funcs(watched_malloc, watched_free);
}

long mo_json_failures(void) { return json_failures; }

int mo_json_put(json_t *obj, const char *key, json_t *value) {
  int rc = json_object_set_new(obj, key, value);
  if (rc != 0) json_failures++;
  return rc;
}

int mo_json_push(json_t *arr, json_t *value) {
  int rc = json_array_append_new(arr, value);
  if (rc != 0) json_failures++;
  return rc;
}

/* json_dump_callback's sink: a sticky strbuf, since jansson 2.14 ignores a
 * failed write of an object key and would go on to a text without it. */
static int dump_into(const char *buffer, size_t size, void *data) {
  mo_strbuf *b = data;
  mo_sb_append(b, buffer, size);
  return b->oom ? -1 : 0;
}

char *mo_json_dump(const json_t *v, size_t flags, int newline) {
  mo_strbuf b = {0};
  int rc = v ? json_dump_callback(v, dump_into, &b, flags) : -1;
  if (rc == 0 && newline) mo_sb_append(&b, "\n", 1);
  if (rc != 0 || b.oom || !b.s) { /* a value's text is never empty: no text is no memory */
    mo_sb_free(&b);
    return NULL;
  }
  return b.s;
}

void mo_json_set_num(json_t *o, const char *k, double x) { mo_json_put(o, k, mo_json_num(x)); }

void mo_json_set_int(json_t *o, const char *k, long x) { mo_json_put(o, k, json_integer(x)); }

void mo_json_set_str(json_t *o, const char *k, const char *s) {
  if (s) mo_json_put(o, k, json_string(s));
}
