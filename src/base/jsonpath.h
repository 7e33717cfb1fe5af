/*
 * base/jsonpath.h: read and write scene values by path, and set members.
 *
 * A path names a value in a JSON tree with object keys joined by '.' and
 * array indices in brackets, as the scene errors print them:
 *     restrictors[1].diameter    sources[0].waveform.rise    actuators[0].type
 */
#ifndef MORPHO_JSONPATH_H
#define MORPHO_JSONPATH_H

#include <jansson.h>
#include <stddef.h>

/** The value at path, or NULL (borrowed reference). */
json_t *mo_jsonpath_get(json_t *root, const char *path);

/**
 * Set the value at path (stealing the reference to value).  The parent must
 * exist; the last component may be a new key of an existing object, but an
 * array index must exist.  Returns 0, or -1 with the reason in why.
 */
int mo_jsonpath_set(json_t *root, const char *path, json_t *value, char *why, size_t whylen);

/**
 * jansson reports a failed allocation only in the return of the call that
 * made it, and sometimes not at all: it drops a member whose value or table
 * could not be allocated when set_new's return is ignored, and 2.14's parser
 * drops a character of a token whose buffer cannot grow and returns the tree
 * (test_oom: a scene's description read with "a tree" as "a tre").  When the
 * character it drops is a string's closing quote, its lexer reads on past
 * the end of the token's buffer and can fail an assertion (load.c:442,
 * lex_scan_string), which aborts the process.
 *
 * So jansson's allocator is wrapped when the library is loaded
 * (json_set_alloc_funcs, process-wide; the wrapper calls the functions
 * installed before it, and a program that installs its own later turns all
 * of this off):
 *   - every allocation of jansson's that fails is counted, per thread, and
 *     so is every member that mo_json_put or mo_json_push could not add (a
 *     NULL value, say).  A builder or a parse compares mo_json_failures()
 *     before and after, and hands out no document built and no tree read
 *     while an allocation failed (MO_ENOMEM);
 *   - an allocation that fails is then served from an emergency reserve of
 *     MO_JSON_RESERVE_BYTES, so that jansson itself never sees it fail: a
 *     parse reads every character and ends in a whole tree, which the
 *     caller frees for the count.  The reserve is shared by every thread
 *     and is emptied when the last of its blocks is freed.  A memory
 *     exhaustion that outlasts it (some 256 KiB of jansson's allocations
 *     within one parse or build) reaches jansson as before.
 */
long mo_json_failures(void);

/** Bytes of the emergency reserve for jansson's failed allocations (above). */
#define MO_JSON_RESERVE_BYTES (256 * 1024)

/** json_object_set_new (stealing value), a failure counted (above). */
int mo_json_put(json_t *obj, const char *key, json_t *value);

/** json_array_append_new (stealing value), a failure counted (above). */
int mo_json_push(json_t *arr, json_t *value);

/**
 * v as text (json_dump_callback's flags; a newline after it if newline),
 * malloc'd, or NULL when out of memory.  Every text of the library goes
 * through it rather than json_dumps: jansson 2.14 ignores a failed write of
 * an object's key and would hand out a text without the key.
 */
char *mo_json_dump(const json_t *v, size_t flags, int newline);

/** A JSON number, or null for NaN and infinities (a new reference). */
json_t *mo_json_num(double x);

/** obj[key] = a number (null if not finite), by mo_json_put. */
void mo_json_set_num(json_t *obj, const char *key, double x);

/** obj[key] = an integer. */
void mo_json_set_int(json_t *obj, const char *key, long x);

/** obj[key] = a string; nothing when s is NULL. */
void mo_json_set_str(json_t *obj, const char *key, const char *s);

#endif
