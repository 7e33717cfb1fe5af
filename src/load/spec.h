/*
 * load/spec.h: the scene specification, as read from a JSON scene file.
 *
 * Loading is JSON text -> jansson value tree -> spec -> (compile) -> model.
 * The spec is the typed, syntax-checked scene: every element remembers the
 * line and column it came from, so that the compiler's semantic errors can
 * name the place in the file.  Quantities are SI.  Unknown keys, wrong
 * types and out-of-range numbers are rejected here with
 *     file:line:col: path: what is wrong, what was expected
 * and status MO_ESCENE (MO_ECURVE for a bad curve file).
 *
 * The scene's "patterns" (load/pattern.h) are expanded here too, after the
 * hand-written elements, into ordinary actuators, restrictors and sources
 * (and the carpet block); every element records its origin, the place the
 * compiler's messages name.
 *
 * Actuator curves are shared through a curve cache: a scene that names a
 * shipped type ("M", "NM-low", "NM-high") or a file ("curve": "x.csv",
 * relative to the scene file) reads it once per cache.
 */
#ifndef MORPHO_SPEC_H
#define MORPHO_SPEC_H

#include <jansson.h>
#include <math.h>

#include "physics/curve.h"
#include "physics/limits.h"
#include "base/jsonloc.h"
#include "physics/restrictor.h"
#include "base/error.h"
#include "physics/waveform.h"

#include "load/curve_cache.h"

/** Default inner gas volume of an actuator at dv = 0 (fidelity level 3), m^3. */
#define MO_UNPRESSURISED_VOLUME_DEFAULT 0.5e-6
/** Default length of a cilium segment or array actuator, and array spacing, m. */
#define MO_SEGMENT_LENGTH_DEFAULT 0.040
/** Default channel height of the cilium's net-flow estimate, m. */
#define MO_CHANNEL_HEIGHT_DEFAULT 0.1

/* ---- spec elements ---------------------------------------------------------- */

/**
 * Where a spec element was written: the JSON path of its object
 * ("actuators[3]") and its position, or, for an element a pattern generated
 * (load/pattern.h), the path and position of the template it was made from
 * ("patterns[0].tube", "patterns[1].row_delay" for a generated source) and
 * the pattern's index.  The compiler's messages name this place.
 */
typedef struct mo_spec_origin {
  const char *path; /**< JSON path (owned by the spec's string pool) */
  mo_loc loc;       /**< its position (0:0 for a scene built in memory) */
  int pattern;      /**< index of the generating pattern, or -1: written by hand */
} mo_spec_origin;

/** Waveform shapes. */
typedef enum mo_shape { MO_SHAPE_TRAPEZOID, MO_SHAPE_POINTS } mo_shape;

/** A source's waveform as written. */
typedef struct mo_spec_waveform {
  mo_loc loc;            /**< position of the waveform object */
  mo_shape shape;        /**< trapezoid or points */
  mo_trapezoid_def trap; /**< trapezoid phases (rise/fall resolved from rates) */
  int npoints;           /**< points: number of [t, p] pairs */
  double *pt, *pp;       /**< points: times (s) and pressures (Pa) */
  double delay;          /**< delay for points, s (trapezoid: trap.delay) */
} mo_spec_waveform;

/** A pressure source. */
typedef struct mo_spec_source {
  char *id;            /**< unique node id */
  mo_spec_origin at;   /**< where it was written (or generated) */
  mo_spec_waveform wf; /**< its pressure signal */
  int copied;          /**< a pattern drives the network through delayed copies of it (a carpet's
                            row_delay), so no restrictor need have it as an end */
} mo_spec_source;

/** An actuator. */
typedef struct mo_spec_actuator {
  char *id;              /**< unique node id */
  mo_spec_origin at;     /**< where it was written (or generated) */
  char *type;            /**< shipped type name, or NULL */
  char *curve_file;      /**< curve file as written, or NULL */
  const mo_curve *curve; /**< resolved curve (owned by the cache) */
  int has_initial;       /**< initial_volume given */
  double initial_volume; /**< m^3 */
  double gas_volume;     /**< unpressurised inner gas volume (level 3), m^3; 0: scene default */
} mo_spec_actuator;

/** A restrictor (edge) between two nodes. */
typedef struct mo_spec_restrictor {
  char *id;          /**< id (default "r<index>") */
  mo_spec_origin at; /**< where it was written (or generated) */
  char *from, *to;   /**< node ids */
  mo_loc from_loc, to_loc;
  mo_law law;        /**< flow law */
  double diameter;   /**< bore, m (0 for none) */
  double length;     /**< length, m (0 for none) */
  double dp0;        /**< Darcy core half-width, Pa */
} mo_spec_restrictor;

/** A cilium: segments from base to tip. */
typedef struct mo_spec_cilium {
  int present;         /**< the scene has a "cilium" block */
  mo_loc loc;          /**< its position */
  int nseg;            /**< number of segments */
  char **segments;     /**< actuator ids, base first */
  mo_loc *seg_loc;     /**< position of each id */
  double *seg_length;  /**< length of each segment, m */
  double gap;          /**< rigid length between segments, m */
  double channel_height; /**< channel height for the net-flow estimate, m */
} mo_spec_cilium;

/** An array of cilia for metachrony. */
typedef struct mo_spec_array {
  int present;           /**< the scene has an "array" block */
  mo_loc loc;            /**< its position */
  int n;                 /**< number of actuators */
  int by_pattern;        /**< "actuators" named a pattern (array.actuators is then one string) */
  char **actuators;      /**< ids in array order */
  mo_loc *act_loc;       /**< position of each id */
  double spacing;        /**< distance between neighbours, m */
  double segment_length; /**< length of each actuator, m */
} mo_spec_array;

/** Forms of "simulate.record". */
typedef enum mo_record_mode {
  MO_RECORD_AUTO = 0, /**< everything, unless the table would exceed MO_RECORD_AUTO_CELLS: then "sources" */
  MO_RECORD_ALL,      /**< every column */
  MO_RECORD_SOURCES,  /**< source pressures, the flows out of the sources, the cilium tip */
  MO_RECORD_NONE,     /**< time only */
  MO_RECORD_CUSTOM    /**< an object naming what to record */
} mo_record_mode;

/** Largest timeseries (rows x columns) that "record": "auto" writes whole. */
#define MO_RECORD_AUTO_CELLS (1L << 22)

/** The "simulate.record" setting as written. */
typedef struct mo_spec_record {
  int mode;              /**< mo_record_mode */
  mo_loc loc;            /**< its position */
  int sources;           /**< custom: source pressures (default on) */
  int tip;               /**< custom: the cilium's tip (default on) */
  int act_all;           /**< custom: "actuators": "all" */
  int nact;              /**< custom: listed actuator ids */
  char **act;
  mo_loc *act_loc;
  int every;             /**< custom: keep every k-th of the recorded actuators (default 1) */
  int res_all;           /**< custom: "restrictors": "all" */
  int nres;              /**< custom: listed restrictor ids */
  char **res;
  mo_loc *res_loc;
} mo_spec_record;

/** How the analysis gets the recorded cycle ("simulate.analysis"). */
typedef enum mo_keep_mode {
  MO_KEEP_AUTO = -1 /**< the trace when it fits MO_TRACE_BUDGET_BYTES, else streamed */
} mo_keep_mode;

/** Largest kept trace (samples x actuators x 8 bytes) for "analysis": "auto". */
#define MO_TRACE_BUDGET_BYTES (32L << 20)

/**
 * A carpet of two-segment cilia on a rows x cols grid, for the analysis of
 * metachronal waves along its rows (and phase gradients across them): the
 * "carpet" block, or the carpet a "carpet" pattern generates.  A scene has
 * at most one.  Cilia are row-major: cilium (r, c), 0-based, is entry
 * r * cols + c; c runs along the row (the direction of the wave).
 */
typedef struct mo_spec_carpet {
  int present;           /**< the scene has a carpet */
  mo_spec_origin at;     /**< "carpet", or the generating pattern ("patterns[2]") */
  int rows, cols;        /**< grid size */
  char **base, **tip;    /**< actuator ids of each cilium's segments, rows * cols each */
  double spacing;        /**< distance between neighbouring cilia along a row, m */
  double row_spacing;    /**< distance between neighbouring rows, m */
  double seg_length[2];  /**< base and tip segment lengths, m */
  double gap;            /**< rigid length between the segments, m */
  double channel_height; /**< channel height of the net-flow estimate, m */
} mo_spec_carpet;

/** A pattern of the scene's "patterns" list, after expansion (load/pattern.h). */
typedef struct mo_spec_pattern {
  char *id;          /**< the pattern's id, the prefix of its generated ids */
  int kind;          /**< mo_pattern_kind */
  mo_spec_origin at; /**< "patterns[i]" */
  int act0, nact;    /**< its actuators: spec act[act0 .. act0 + nact - 1], in generation order */
  int res0, nres;    /**< its restrictors: spec res[res0 ..] */
  int src0, nsrc;    /**< its sources (a carpet's row sources): spec src[src0 ..] */
} mo_spec_pattern;

/* The relative tolerances that can give an answer: from 0.1 on the
 * integrator's error control allows errors of the size of the motion itself
 * (rtol 5 reported 140.7 mm^2 for 76.55); below 1e-14, about 50 ulp of a
 * double, no step can meet it.  Outside [MO_RTOL_MIN, MO_RTOL_MAX) rtol is a
 * load error. */
#define MO_RTOL_MIN 1e-14
#define MO_RTOL_MAX 0.1

/** Simulation settings (the "simulate" block). */
typedef struct mo_spec_simulate {
  int max_cycles;        /**< cycle limit for the periodic steady state */
  double periodic_tol;   /**< relative tolerance of the periodic residual */
  double rtol, atol;     /**< solver tolerances (atol in m^3); <= 0 = default */
  int samples;           /**< timeseries grid points over one period */
  int analysis_samples;  /**< uniform analysis grid points over one period */
  int analysis_substeps; /**< samples per integrator step */
  int analysis_fine;     /**< finest step-following resolution per period */
  double sample_dv;      /**< state-change sampling: fraction of a volume range per sample */
  double analysis_tol;   /**< warn when the analysis error estimate exceeds this (relative) */
  char method[32];       /**< integration method name */
  char linear_solver[16];/**< "auto" or a name of MO_LINSOL_LIST */
  int corner_reinit;     /**< restart the integrator at waveform corners */
  int periodic_tighten;  /**< "periodic": "auto" may tighten rtol and atol where cycling stalls (engine/periodic.h) */
  int corner_stop;       /**< stop exactly at waveform corners */
  double max_step;       /**< largest step, s (0: auto, see model.h) */
  int mass_balance;      /**< integrate the supplied volume (off by default) */
  int snap_path_points;  /**< points traced through each quasi-static snap */
  double fixed_step;     /**< step of fixed-step methods, s (<= 0: default) */
  int max_steps;         /**< step limit per cycle */
  int model_level;       /**< fidelity level 0..3, or -1 for "auto" */
  double auto_tol;       /**< metric tolerance of "model": "auto" (simulate.model_tol) */
  int keep;              /**< "analysis": MO_KEEP_AUTO, MO_KEEP_TRACE or MO_KEEP_STREAM */
  int periodic;          /**< "periodic": mo_periodic (cycle, shoot, anderson, auto; engine/periodic.h) */
  int shoot_start;       /**< "shoot_start": mo_shoot_start (default auto) */
  int strict;            /**< "strict": any warning fails the command line (exit 1) */
  int allow_unconverged; /**< "allow_unconverged": no periodic state is a warning, not a failure */
  int period_multiple;   /**< simulate over this many periods of the drive (1; run/run.h sets k for a subharmonic) */
  int split;             /**< "split": independent parts may be integrated apart (run/parts.h; default true) */
  mo_spec_record record; /**< "record" */
} mo_spec_simulate;

/** The whole scene. */
typedef struct mo_spec {
  char *file;         /**< scene file as given */
  char *dir;          /**< its directory */
  char *name;         /**< scene name */
  char *description;  /**< free text ("" if none) */
  mo_fluid fluid;     /**< fluid properties */
  double unpressurised_volume; /**< default inner volume (fidelity level 3), m^3 */
  int nsrc;           /**< number of sources */
  mo_spec_source *src;
  int nact;           /**< number of actuators */
  mo_spec_actuator *act;
  int nres;           /**< number of restrictors */
  mo_spec_restrictor *res;
  int npat;           /**< patterns (after expansion) */
  mo_spec_pattern *pat;
  mo_spec_cilium cilium;
  mo_spec_array array;
  mo_spec_carpet carpet;
  mo_spec_simulate sim;
  json_t *root;              /**< the JSON scene (owned reference) */
  const mo_jsonloc *locator; /**< positions in the scene text (not owned) */
  char **pool;               /**< strings the elements' origins point to (owned) */
  int npool, cappool;
} mo_spec;

/** Periodic-state methods ("simulate.periodic"; the strategies are engine/periodic.h's). */
#define MO_PERIODIC_LIST(X)                                                                   \
  X(MO_PERIODIC_CYCLE, "cycle") /* whole cycles until the cycle-start state stops changing */ \
  X(MO_PERIODIC_SHOOT, "shoot") /* Newton's method on y(T; y0) - y0 = 0 */                   \
  X(MO_PERIODIC_ANDERSON, "anderson") /* cycle, with Anderson mixing once cycling creeps */    \
  X(MO_PERIODIC_AUTO, "auto")   /* cycle; shoot densely or mix where cycling creeps */

typedef enum mo_periodic {
#define MO_PERIODIC_ENUM(id, name) id,
  MO_PERIODIC_LIST(MO_PERIODIC_ENUM)
#undef MO_PERIODIC_ENUM
  MO_PERIODIC_COUNT
} mo_periodic;

/** Name of a periodic method ("?" if out of range). */
const char *mo_periodic_name(int periodic);

/** Parse a periodic method name; -1 if unknown. */
int mo_periodic_parse(const char *name);

/** Where shooting starts ("simulate.shoot_start"; the rule is engine/periodic.h's). */
#define MO_SHOOT_START_LIST(X)                                                                        \
  X(MO_SHOOT_START_AUTO, "auto")             /* settled where the network settles in the hold */    \
  X(MO_SHOOT_START_TRAJECTORY, "trajectory") /* the initial state's trajectory, at the section */   \
  X(MO_SHOOT_START_SETTLED, "settled")       /* the settled state at the section */

typedef enum mo_shoot_start {
#define MO_SHOOT_START_ENUM(id, name) id,
  MO_SHOOT_START_LIST(MO_SHOOT_START_ENUM)
#undef MO_SHOOT_START_ENUM
  MO_SHOOT_START_COUNT
} mo_shoot_start;

/** Name of a shooting start ("?" if out of range). */
const char *mo_shoot_start_name(int start);

/** Default simulation settings. */
mo_spec_simulate mo_spec_simulate_default(void);

/* X-macro: id, name of the linear solvers of the implicit methods' Newton
 * iterations ("auto" chooses one from the Jacobian's pattern, engine/model.c). */
#define MO_LINSOL_LIST(X)                                           \
  X(MO_LINSOL_DENSE, "dense")   /* LU of the full matrix, O(n^3) */ \
  X(MO_LINSOL_BAND, "band")     /* banded LU, O(n (mu + ml)^2) */    \
  X(MO_LINSOL_SPARSE, "sparse") /* KLU on the CSR pattern */      \
  X(MO_LINSOL_TREE, "tree")     /* leaf-first elimination on a forest pattern (engine/tree.h) */

/** Linear solver ids. */
typedef enum mo_linsol {
#define MO_LINSOL_ENUM(id, name) id,
  MO_LINSOL_LIST(MO_LINSOL_ENUM)
#undef MO_LINSOL_ENUM
  MO_LINSOL_COUNT
} mo_linsol;

/** Id of a linear solver name, or -1 (also for "auto"). */
int mo_linsol_parse(const char *name);

/** Name of a linear solver id ("?" if out of range). */
const char *mo_linsol_name(int id);

/**
 * Read a scene file.  *locator_out receives the position index of its text,
 * which the spec borrows: free it after the spec (mo_jsonloc_free).  The
 * curves come from cache (required; it owns them: free it after the spec).
 */
int mo_spec_load(const char *path, mo_curve_cache *cache, mo_spec **out,
                 mo_jsonloc **locator_out, mo_error *err);

/**
 * Build a spec from a parsed JSON scene.  file names the scene for messages
 * and for resolving relative curve paths; locator may be NULL (positions are
 * then reported as 0:0).  The spec takes a new reference to root.  cache is
 * required, as for mo_spec_load.
 */
int mo_spec_from_json(json_t *root, const char *file, const mo_jsonloc *locator,
                      mo_curve_cache *cache, mo_spec **out, mo_error *err);

/** The same, with the folder relative curve files are read from (NULL: the file's). */
int mo_spec_from_tree(json_t *root, const char *file, const char *dir, const mo_jsonloc *locator, mo_curve_cache *cache,
                      mo_spec **out, mo_error *err);

/**
 * Parse JSON text (len bytes) into a tree and its position index; a syntax
 * error is MO_ESCENE at origin:line:col.
 */
int mo_json_parse_text(const char *text, size_t len, const char *origin, json_t **root, mo_jsonloc **loc, mo_error *err);

/** Longest scene name: it names the output folder, and a file name has at most 255 bytes (NAME_MAX),
 *  with room for the "-best" of an optimum and the temporaries' suffixes. */
#define MO_SCENE_NAME_MAX 200

/** Read and parse a scene file (at most MO_MAX_INPUT_BYTES, a regular file). */
int mo_json_load_file(const char *path, json_t **root, mo_jsonloc **loc, mo_error *err);

/** Free a spec; NULL is a no-op. */
void mo_spec_free(mo_spec *spec);

/**
 * Format a located message: "file:line:col: path: " followed by fmt.
 * Uses the key position of path when key is nonzero.  Returns status.
 */
int mo_spec_fail(const mo_spec *spec, mo_error *err, int status, const char *path, int key,
                 const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/**
 * Reject any key of obj (an object at JSON path `where`) not in the
 * NULL-terminated list allowed, with a located message listing them.
 */
int mo_check_keys(const char *file, const mo_jsonloc *L, mo_error *err, const json_t *obj, const char *where,
                  const char *const *allowed);

/**
 * A located message about a spec element (at its origin): for an element
 * written by hand, at its field `field` ("from", or NULL for the whole
 * object), "restrictors[3].from"; for a generated element, at the template
 * it was made from ("patterns[0].tube").  Returns MO_ESCENE.
 */
int mo_spec_elem_fail(const mo_spec *spec, mo_error *err, const mo_spec_origin *at, const char *field,
                      const char *fmt, ...) __attribute__((format(printf, 5, 6)));

/**
 * Same as mo_spec_fail, for callers that hold only a file name and a
 * locator (the optimiser and sweep blocks).
 */
int mo_loc_fail(const char *file, const mo_jsonloc *L, mo_error *err, int status,
                const char *path, int key, const char *fmt, ...)
    __attribute__((format(printf, 7, 8)));

/* ---- reading, for the pattern expander (load/pattern.c) -------------------- */

/**
 * The state of reading one scene into a spec.  While a template is read
 * (nelem > 0), a numeric field may be a list of nelem numbers, one per
 * generated element, and the reader takes entry elem (naming it
 * "path.key[elem]" in messages); elem_what names the elements ("tube of the
 * chain") for the message about a list of the wrong length.
 */
typedef struct mo_spec_reader {
  mo_spec *spec;
  mo_error *err;
  mo_curve_cache *cache;
  int nelem, elem;
  const char *elem_what;
} mo_spec_reader;

/**
 * Range classes of mo_read_number: X(NAME, low, low included, high, what
 * is expected, unit, why), a number x passing when low < x (low <= x if
 * included) and x <= high.  A bounded range's message reads "expected WHAT
 * from LOW to HIGH UNIT (WHY)", the bounds printed from the numbers.
 */
#define MO_READ_RANGE_LIST(X)                                                                                  \
  X(ANY, -HUGE_VAL, 1, HUGE_VAL, "a number", "", "")                                                           \
  X(POSITIVE, 0.0, 0, HUGE_VAL, "a number > 0", "", "")                                                        \
  X(NONNEG, 0.0, 1, HUGE_VAL, "a number >= 0", "", "")                                                         \
  X(TUBE_BORE, MO_TUBE_BORE_MIN, 1, MO_TUBE_BORE_MAX, "a bore", "m",                                           \
    "below 1 um the gas is no continuum and the tube laws fail; a 1 m bore is no restrictor")                 \
  X(TUBE_LENGTH, MO_TUBE_LENGTH_MIN, 1, MO_TUBE_LENGTH_MAX, "a length", "m", "lengths are in m")

typedef enum mo_read_range {
#define MO_READ_RANGE_ENUM(name, lo, lo_in, hi, what, unit, why) MO_READ_##name,
  MO_READ_RANGE_LIST(MO_READ_RANGE_ENUM)
#undef MO_READ_RANGE_ENUM
      MO_READ_RANGE_COUNT
} mo_read_range;

/** True if x lies in range class r (the rule of mo_read_number). */
int mo_read_in_range(mo_read_range r, double x);

/** A located MO_ESCENE message at path (at its key when key is nonzero). */
int mo_read_fail(mo_spec_reader *r, const char *path, int key, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
#ifdef __clang_analyzer__
/* as base/error.h's mo_fail: what the three return, for the static analyser only */
#define mo_read_fail(r, path, key, ...) (mo_read_fail((r), (path), (key), __VA_ARGS__), MO_ESCENE)
#define mo_spec_fail(spec, err, status, path, key, ...) (mo_spec_fail((spec), (err), (status), (path), (key), __VA_ARGS__), (status))
#define mo_spec_elem_fail(spec, err, at, field, ...) (mo_spec_elem_fail((spec), (err), (at), (field), __VA_ARGS__), MO_ESCENE)
#endif

/** Reject keys of obj (at path) not in the NULL-terminated list allowed. */
int mo_read_keys(mo_spec_reader *r, const json_t *obj, const char *path, const char *const *allowed);

/** obj[key] as a finite number in range (missing: an error if required, else *out unchanged). */
int mo_read_number(mo_spec_reader *r, const json_t *obj, const char *path, const char *key, mo_read_range range,
                   int required, double *out);

/** obj[key] as an integer in [min, max] (missing: an error if required, else *out unchanged). */
int mo_read_int(mo_spec_reader *r, const json_t *obj, const char *path, const char *key, long min, long max,
                int required, long *out);

/** obj[key] as an id (letters, digits, '_', '-'); *out a new copy, or NULL when missing and not required. */
int mo_read_id(mo_spec_reader *r, const json_t *obj, const char *path, const char *key, int required, char **out);

/** obj[key] as an object (missing: an error if required, else *out = NULL). */
int mo_read_object(mo_spec_reader *r, const json_t *obj, const char *path, const char *key, int required,
                   json_t **out);

/** An actuator's fields other than its id (type or curve, volumes) from obj at path. */
int mo_read_actuator_body(mo_spec_reader *r, const json_t *obj, const char *path, mo_spec_actuator *a);

/** Only an actuator's numbers (initial_volume, unpressurised_volume): a template's entry elem. */
int mo_read_actuator_numbers(mo_spec_reader *r, const json_t *obj, const char *path, mo_spec_actuator *a);

/** A restrictor's fields other than its id and ends (law, diameter, length, regularization_dp). */
int mo_read_restrictor_body(mo_spec_reader *r, const json_t *obj, const char *path, mo_spec_restrictor *res);

/** A carpet's geometry (spacing, row_spacing, segment_length, gap, channel_height) from obj at path. */
int mo_read_carpet_geometry(mo_spec_reader *r, const json_t *obj, const char *path, mo_spec_carpet *cp);

/** A carpet's rows and cols (required; at most MO_PATTERN_MAX_ELEMENTS actuators in all). */
int mo_read_carpet_size(mo_spec_reader *r, const json_t *obj, const char *path, mo_spec_carpet *cp);

/** A copy of s kept by the spec (for origins); NULL when out of memory. */
const char *mo_spec_intern(mo_spec *spec, const char *s);

/** The keys of a hand-written actuator and restrictor (NULL-terminated). */
extern const char *const mo_actuator_keys[], *const mo_restrictor_keys[];

#endif
