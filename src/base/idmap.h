/*
 * base/idmap.h: a map from id strings to indices, for the loader and the
 * compiler of large scenes (a pattern can make 10^6 nodes; looking each
 * restrictor end up by a linear scan would make compiling quadratic).
 *
 * Open addressing with linear probing over FNV-1a hashes, kept at most half
 * full; lookups and insertions take expected constant time.  The map
 * borrows its keys: they must outlive it (they are the ids the spec or the
 * model owns).
 */
#ifndef MORPHO_BASE_IDMAP_H
#define MORPHO_BASE_IDMAP_H

/** A map from borrowed NUL-terminated keys to non-negative ints. */
typedef struct mo_idmap mo_idmap;

/** Result of mo_idmap_put when the map could not grow. */
#define MO_IDMAP_NOMEM (-2)

/** An empty map sized for about n keys (it grows as needed); NULL if out of memory. */
mo_idmap *mo_idmap_make(int n);

/** Free a map; NULL is a no-op. */
void mo_idmap_free(mo_idmap *m);

/**
 * Map key to value (>= 0) unless key is there already: returns -1 when
 * inserted, the value already mapped when key was present (the map is then
 * unchanged), or MO_IDMAP_NOMEM.
 */
int mo_idmap_put(mo_idmap *m, const char *key, int value);

/** The value of key, or -1. */
int mo_idmap_get(const mo_idmap *m, const char *key);

#endif
