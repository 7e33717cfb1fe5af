/*
 * base/jsonloc.h: source locations of the values in a JSON text.
 *
 * jansson parses JSON into values but keeps no positions.  The locator scans
 * the same (already validated) text once and records, for every value, its
 * path (`sources[0].waveform.high`, `restrictors[1]`, "" for the root) and
 * the line and column (1-based; columns count characters, as jansson's do)
 * of the value and, for object members, of the key.
 */
#ifndef MORPHO_JSONLOC_H
#define MORPHO_JSONLOC_H

#include <stddef.h>

/** A position in a text file (1-based; 0 means unknown). */
typedef struct mo_loc {
  int line; /**< line number */
  int col;  /**< column, in characters */
} mo_loc;

/** Path-to-position index of one JSON text. */
typedef struct mo_jsonloc mo_jsonloc;

/**
 * Index the values of a JSON text of len bytes.  The text must be valid JSON
 * (parse it with jansson first).  Returns NULL when out of memory.
 */
mo_jsonloc *mo_jsonloc_make(const char *text, size_t len);

/** Free a locator; NULL is a no-op. */
void mo_jsonloc_free(mo_jsonloc *L);

/**
 * The path of the member key of the value at base, as the locator records
 * it: "base.key" ("key" at the root), with '.', '[', ']' and '\' in key
 * escaped by a '\', so that a key "fluid.viscosity" is not the member
 * viscosity of fluid.  Writes at most size bytes, NUL-terminated (size > 0);
 * returns the length of the whole path.
 */
size_t mo_jsonloc_member(char *out, size_t size, const char *base, const char *key);

/** Line and column of byte offset pos of a text (pos <= its length), counted as the locator counts them. */
mo_loc mo_jsonloc_at_offset(const char *text, size_t pos);

/** Position of the value at path (unknown -> {0,0}); NULL locator allowed. */
mo_loc mo_jsonloc_value(const mo_jsonloc *L, const char *path);

/** Position of the key of the member at path (the value's if not a member). */
mo_loc mo_jsonloc_key(const mo_jsonloc *L, const char *path);

#endif
