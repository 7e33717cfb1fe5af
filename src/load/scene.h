/*
 * load/scene.h: the scene object of morpho/scene.h.
 *
 * A scene is its JSON tree (the only copy of what the user wrote or built),
 * the position index of the text it came from, the curves it names, and
 * the checked spec of the tree (load/spec.h), made again after every
 * change.  The compiler takes the spec (mo_scene_spec).
 */
#ifndef MORPHO_LOAD_SCENE_H
#define MORPHO_LOAD_SCENE_H

#include <jansson.h>

#include "base/jsonloc.h"
#include "load/curve_cache.h"
#include "load/spec.h"
#include "morpho/scene.h"

struct mo_scene {
  json_t *root;          /**< the scene tree (owned) */
  char *origin;          /**< file or origin named in messages */
  char *dir;             /**< folder of relative curve files */
  mo_jsonloc *loc;       /**< positions in the text (NULL when built) */
  mo_curve_cache *cache; /**< the curves it names (owned) */
  mo_spec *spec;         /**< the checked tree (NULL until checked after a change) */
  int valid;             /**< the tree has been checked once: edits are checked at once */
};

/** The checked spec of the scene (checking the tree first if it changed). */
int mo_scene_spec(mo_scene *scene, mo_spec **out, mo_error *err);

/**
 * Make a scene from a tree (a new reference is taken) and its position
 * index (taken over; may be NULL), and check it.
 */
int mo_scene_from_tree(json_t *root, mo_jsonloc *loc, const char *origin, const char *dir, mo_scene **out, mo_error *err);

#endif
