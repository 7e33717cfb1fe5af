/*
 * load/pattern.h: repeated structure written compactly (the scene's
 * "patterns" list), expanded into ordinary actuators, restrictors and
 * sources with generated ids.
 *
 * Each entry {"pattern": KIND, "id": P, "from": NODE, ...} is expanded, in
 * list order, after the hand-written elements have been read, so that a
 * pattern may be fed from a source, a hand-written actuator or an actuator
 * of an earlier pattern, and hand-written restrictors, the cilium, the
 * array and the carpet may name generated ids.  Generated ids (1-based):
 *
 *   chain  P-1 .. P-n; tube P-t<i> feeds P-<i> (P-t1 from NODE, P-t<i> from
 *          P-<i-1>).
 *   tree   P-1 .. P-n in heap order, arity k: P-<i> (i > 1) is fed from
 *          P-<floor((i-2)/k)+1>, the root P-1 from NODE; tube P-t<i> feeds
 *          P-<i>.  "depth" D gives n = (k^D - 1)/(k - 1); "bore_ratio" b
 *          scales the tube into level L (root: level 1) by b^(L-1).
 *   carpet cilium (r, c), row r = 1..rows, column c = 1..cols along the
 *          row: actuators P-r-c-base and P-r-c-tip; restrictors P-r-c-feed
 *          (into the base: from the manifold for c = 1, through "feed";
 *          from P-r-(c-1)-base otherwise, through "row_tube", its bore
 *          scaled by bore_ratio^(c-2)) and P-r-c-needle (base to tip).
 *          With "row_delay" d != 0 row r is fed from its own source P-s<r>,
 *          NODE's waveform delayed by (r-1) d.  The carpet block of the
 *          spec (spec.h) records the grid.
 *
 * Templates ("actuator", "tube", "base", "tip", "feed", "row_tube",
 * "needle") take the keys of a hand-written actuator or restrictor except
 * the ones the pattern sets (id, from, to); a numeric field may be one
 * number or a list with one number per generated element, in generation
 * order (chain and tree: element i-1 is P-<i> or P-t<i>; carpet: cilium
 * (r, c) is (r-1) cols + (c-1) for base, tip and needle, row r is r-1 for
 * feed, and (r-1)(cols-1) + (c-2) for the row tube into column c).
 * Every message names the pattern's field, or the list entry, it is about.
 */
#ifndef MORPHO_LOAD_PATTERN_H
#define MORPHO_LOAD_PATTERN_H

#include <jansson.h>

#include "load/spec.h"

/** Most actuators one scene's patterns may generate (checked before allocating). */
#define MO_PATTERN_MAX_ELEMENTS 1000000

/** The pattern kinds: X(NAME, "json name", expand function in pattern.c). */
#define MO_PATTERN_LIST(X)                \
  X(CHAIN, "chain", expand_chain)         \
  X(TREE, "tree", expand_tree)            \
  X(CARPET, "carpet", expand_carpet)

typedef enum mo_pattern_kind {
#define MO_PATTERN_ENUM(name, text, fn) MO_PATTERN_##name,
  MO_PATTERN_LIST(MO_PATTERN_ENUM)
#undef MO_PATTERN_ENUM
  MO_PATTERN_COUNT
} mo_pattern_kind;

/** The JSON name of a pattern kind ("chain"), or "?". */
const char *mo_pattern_name(int kind);

/**
 * Expand root["patterns"] (if any) into the reader's spec: append the
 * generated elements to its actuators, restrictors and sources, and record
 * each pattern (spec->pat) and a carpet pattern's grid (spec->carpet).
 * Bad input is MO_ESCENE with a located message.
 */
int mo_pattern_expand(mo_spec_reader *r, const json_t *root);

/** Index of the pattern with this id in spec->pat, or -1. */
int mo_pattern_find(const mo_spec *spec, const char *id);

#endif
