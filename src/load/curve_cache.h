/*
 * load/curve_cache.h: actuator curves shared by the scenes that name them.
 *
 * A cache reads each curve file once.  A scene that names a shipped type
 * ("M", "NM-low", "NM-high", or any <type>.csv) finds its file in, in
 * order, <scene dir>/actuators/, $MORPHO_ACTUATORS/ and the actuators/
 * folder of the installed data (base/datadir.h).
 */
#ifndef MORPHO_LOAD_CURVE_CACHE_H
#define MORPHO_LOAD_CURVE_CACHE_H

#include <stddef.h>

#include "base/error.h"
#include "physics/curve.h"

/** A set of loaded curves, keyed by file path. */
typedef struct mo_curve_cache mo_curve_cache;

/** Create an empty cache (NULL when out of memory). */
mo_curve_cache *mo_curve_cache_make(void);

/** Free the cache and its references to its curves; NULL is a no-op. */
void mo_curve_cache_free(mo_curve_cache *cache);

/**
 * Freeze the cache: later lookups never load, so several threads may share
 * it.  A curve not yet loaded is then an MO_ESCENE error.
 */
void mo_curve_cache_freeze(mo_curve_cache *cache);

/** The curve read from path, loading it on first use (unless frozen). */
int mo_curve_cache_get(mo_curve_cache *cache, const char *path, const char *name, const mo_curve **out,
                       mo_error *err);

/**
 * Path of the curve file of an actuator type (see above) into buf.
 * Returns MO_OK, or MO_ESCENE naming the places searched.
 */
int mo_find_type_curve(const char *scene_dir, const char *type, char *buf, size_t len, mo_error *err);

#endif
