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

/** A JSON number, or null for NaN and infinities (a new reference). */
json_t *mo_json_num(double x);

/** obj[key] = a number (null if not finite). */
void mo_json_set_num(json_t *obj, const char *key, double x);

/** obj[key] = an integer. */
void mo_json_set_int(json_t *obj, const char *key, long x);

/** obj[key] = a string; nothing when s is NULL. */
void mo_json_set_str(json_t *obj, const char *key, const char *s);

#endif
