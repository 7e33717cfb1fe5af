/*
 * morpho/scene.h: a scene, loaded from JSON or built with definitions.
 *
 * A scene is the user's description of a network: pressure sources with
 * periodic waveforms, actuators with their pressure-volume and curvature
 * curves, restrictors between them, and optionally a two-segment cilium and
 * a metachronal array (README, "Scenes").  Units are SI.
 *
 * Loading: mo_scene_load (a file) or mo_scene_parse (JSON text in memory).
 * Bad input returns MO_ESCENE or MO_ECURVE with one message
 *     file:line:col: path: what is wrong, what was expected
 * Building, in the style of Box2D's definitions:
 *
 *   mo_scene_def sd = mo_default_scene_def();
 *   sd.name = "my-cilium";
 *   mo_scene *s;
 *   mo_scene_create(&sd, &s, &err);
 *   mo_source_def src = mo_default_source_def();
 *   src.id = "supply";
 *   src.trapezoid.high = 3e5; src.trapezoid.rise = 1; src.trapezoid.hold = 12; src.trapezoid.fall = 5;
 *   mo_scene_add_source(s, &src, &err);
 *   ...
 *
 * A built scene is checked as a whole when it is compiled
 * (morpho/simulate.h); its messages name the element by its path
 * ("restrictors[1].from: unknown node 'x', ...").  A scene owns the
 * actuator curves it names; models compiled from it keep their own
 * references, so a scene may be freed before its models.  A scene is not
 * safe to use from several threads at once.
 */
#ifndef MORPHO_SCENE_H
#define MORPHO_SCENE_H

#include <stddef.h>

#include "morpho/export.h"
#include "morpho/status.h"

MO_BEGIN_DECLS

/** A scene (opaque). */
typedef struct mo_scene mo_scene;

/** Largest scene or curve file morpho reads, bytes. */
#define MO_MAX_INPUT_BYTES (64L * 1024 * 1024)

/** Read a scene file.  Curves are looked up as the README says. */
MO_API int mo_scene_load(const char *path, mo_scene **out, mo_error *err);

/**
 * Parse a scene from JSON text of len bytes.  origin names it in messages
 * and its directory is the base of relative curve paths (NULL: "<string>"
 * in the current directory).
 */
MO_API int mo_scene_parse(const char *json, size_t len, const char *origin, mo_scene **out, mo_error *err);

/** Free a scene; NULL is a no-op. */
MO_API void mo_scene_free(mo_scene *scene);

/** The scene's name ("" if it has none yet). */
MO_API const char *mo_scene_name(const mo_scene *scene);

/**
 * The scene as JSON text into buf (cap bytes, NUL-terminated if cap > 0).
 * Returns the length of the whole text, so a call with cap 0 sizes buf;
 * 0 (and "") when out of memory for it (the text is never empty).
 */
MO_API size_t mo_scene_json(const mo_scene *scene, char *buf, size_t cap);

/**
 * Set the value at a scene path ("restrictors[1].diameter",
 * "simulate.rtol") to the JSON text value ("1.2e-4", "\"NM-low\"").  The
 * scene is checked again; on an error it is left unchanged.
 */
MO_API int mo_scene_set(mo_scene *scene, const char *path, const char *value, mo_error *err);

/** The same for a number. */
MO_API int mo_scene_set_number(mo_scene *scene, const char *path, double value, mo_error *err);

/* ---- building ------------------------------------------------------------ */

/** The scene as a whole. */
typedef struct mo_scene_def {
  const char *name;            /**< letters, digits, '_' or '-' (required) */
  const char *description;     /**< free text (may be NULL) */
  double viscosity;            /**< fluid viscosity, Pa s (air: 1.81e-5) */
  double density;              /**< fluid density, kg/m^3 (1.78, as in the paper) */
  double friction_factor;      /**< Darcy friction factor of the "darcy" law (0.04) */
  double unpressurised_volume; /**< default inner gas volume of an actuator, m^3 (0.5e-6) */
  const char *base_dir;        /**< folder relative curve files are read from (NULL: ".") */
} mo_scene_def;

/** Defaults: the paper's air, no name. */
MO_API mo_scene_def mo_default_scene_def(void);

/** Make an empty scene from a definition. */
MO_API int mo_scene_create(const mo_scene_def *def, mo_scene **out, mo_error *err);

/** Waveform shapes. */
typedef enum mo_wave_shape {
  MO_WAVE_TRAPEZOID, /**< low -> high in rise, hold, back in fall, rest */
  MO_WAVE_POINTS     /**< piecewise linear through (t, p) points, repeated */
} mo_wave_shape;

/** A trapezoid: times in s, pressures in Pa. */
typedef struct mo_trapezoid_def {
  double low, high;              /**< Pa */
  double rise, hold, fall, rest; /**< s (a zero rise or fall is a jump) */
  double delay;                  /**< s */
} mo_trapezoid_def;

/** A pressure source. */
typedef struct mo_source_def {
  const char *id;              /**< node id (required) */
  mo_wave_shape shape;         /**< trapezoid (default) or points */
  mo_trapezoid_def trapezoid;  /**< the trapezoid */
  int npoints;                 /**< points: how many */
  const double *t, *p;         /**< points: times (s, increasing) and pressures (Pa) */
  double delay;                /**< points: delay, s */
} mo_source_def;

/** Defaults: a trapezoid of all zeros (set high and the durations). */
MO_API mo_source_def mo_default_source_def(void);

/** Add a source. */
MO_API int mo_scene_add_source(mo_scene *scene, const mo_source_def *def, mo_error *err);

/** An actuator. */
typedef struct mo_actuator_def {
  const char *id;              /**< node id (required) */
  const char *type;            /**< a shipped or installed type: "M", "NM-low", "NM-high" ... */
  const char *curve;           /**< or a curve file (relative to the scene's base folder) */
  int has_initial_volume;      /**< initial_volume given */
  double initial_volume;       /**< volume change at t = 0, m^3 */
  double unpressurised_volume; /**< inner gas volume at dv = 0, m^3 (0: the scene's) */
} mo_actuator_def;

/** Defaults: no type, no curve, volume 0. */
MO_API mo_actuator_def mo_default_actuator_def(void);

/** Add an actuator. */
MO_API int mo_scene_add_actuator(mo_scene *scene, const mo_actuator_def *def, mo_error *err);

/** A restrictor between two nodes. */
typedef struct mo_restrictor_def {
  const char *id;           /**< id (NULL: "r<index>") */
  const char *from, *to;    /**< node ids (required) */
  const char *law;          /**< "laminar" (default), "darcy", "regime" or "none" (rigid) */
  double diameter, length;  /**< bore and length, m (not for "none") */
  double regularization_dp; /**< Darcy's laminar core, Pa (0: default 1 Pa) */
} mo_restrictor_def;

/** Defaults: a laminar tube of 0.2 mm x 10 mm. */
MO_API mo_restrictor_def mo_default_restrictor_def(void);

/** Add a restrictor. */
MO_API int mo_scene_add_restrictor(mo_scene *scene, const mo_restrictor_def *def, mo_error *err);

/** The cilium: a chain of curved segments from base to tip. */
typedef struct mo_cilium_def {
  int nseg;                       /**< number of segments */
  const char *const *segments;    /**< actuator ids, base first */
  double segment_length;          /**< one length for every segment, m (0.040) */
  const double *segment_lengths;  /**< or one per segment (NULL: segment_length) */
  double gap;                     /**< rigid length between segments, m (0) */
  double channel_height;          /**< channel height of the flow estimate, m (0.1) */
} mo_cilium_def;

/** Defaults: 40 mm segments, no gap, 0.1 m channel. */
MO_API mo_cilium_def mo_default_cilium_def(void);

/** Set the cilium. */
MO_API int mo_scene_set_cilium(mo_scene *scene, const mo_cilium_def *def, mo_error *err);

/** A metachronal array: actuators in a row. */
typedef struct mo_array_def {
  int n;                        /**< number of actuators (>= 2) */
  const char *const *actuators; /**< ids in array order */
  double spacing;               /**< distance between neighbours, m (0.040) */
  double segment_length;        /**< length of each actuator, m (0.040) */
} mo_array_def;

/** Defaults: 40 mm spacing and length. */
MO_API mo_array_def mo_default_array_def(void);

/** Set the array. */
MO_API int mo_scene_set_array(mo_scene *scene, const mo_array_def *def, mo_error *err);

/** The main simulation settings (the others: mo_scene_set on "simulate.*"). */
typedef struct mo_simulate_def {
  int max_cycles;            /**< cycle limit of the periodic steady state */
  double periodic_tol;       /**< relative periodic residual tolerance */
  double rtol, atol;         /**< tolerances (0: the method's defaults) */
  const char *method;        /**< integration method (README, "Numerics") */
  const char *linear_solver; /**< "auto", "dense", "band" or "sparse" */
  int samples;               /**< timeseries points per period */
  int model_level;           /**< fidelity level 0-3, or -1 for "auto" */
} mo_simulate_def;

/** Defaults: those of a scene without a "simulate" block. */
MO_API mo_simulate_def mo_default_simulate_def(void);

/** Set the simulation settings. */
MO_API int mo_scene_set_simulate(mo_scene *scene, const mo_simulate_def *def, mo_error *err);

MO_END_DECLS

#endif
