/*
 * engine/system.h: the network ODE, its Jacobian and its root functions.
 *
 * State y: the volume changes dv_i (m^3) of the dynamic actuators, levels
 * 0-2.  At level 3 (compressible isothermal gas) y is the gas mass m_i (kg)
 * of each dynamic actuator; its volume dv_i solves
 *     m_i = rho(p_i(dv_i)) (V_0 + dv_i),  rho(p) = (p + p_atm) / (R_air T)
 * and each restrictor carries the mass flow rho_mean * q(dp) with
 * rho_mean = (p_a + p_b + 2 p_atm) / (2 R_air T) (isothermal laminar
 * compressible tube flow, exact for Hagen-Poiseuille).
 *
 * Right-hand side (levels 0-2):
 *     f_i = sum_e s_ie q_e(p_a(e) - p_b(e)),  s_ie = +1 into i, -1 out of i,
 * with p of a dynamic end from its PV curve and p of a pressure-controlled
 * end equal to its source's P_s(t) on the current segment.
 * Jacobian: df_i/dy_j = sum_e s_ie g_e (d p_a/d y_j - d p_b/d y_j),
 * g_e = dq_e/ddp, assembled edge by edge into a dense, band or sparse (CSR)
 * matrix; the sparse pattern is the graph Laplacian's (engine/sparse.h).
 * Roots: g_k = dv_{d(k)} - v_k at every branch boundary of every dynamic
 * actuator's curve, so that dynamic snap-throughs are timed exactly.
 */
#ifndef MORPHO_SYSTEM_H
#define MORPHO_SYSTEM_H

#include "engine/data.h"
#include "engine/model.h"
#include "engine/sparse.h"

/** Atmospheric pressure, Pa (absolute = gauge + this). */
#define MO_P_ATM 101325.0
/** Specific gas constant of air, J/(kg K). */
#define MO_R_AIR 287.05
/** Gas temperature, K. */
#define MO_T_GAS 293.15

/** Set the source pressures for the segment starting at t0 (until its end). */
void mo_system_segment(const mo_model *m, mo_data *d, double t0, double t1);

/** Source pressures at t on the current segment, into d->p_src. */
void mo_system_sources(const mo_model *m, mo_data *d, double t);

/** The same from the segment's lines even with d->global_sources (a left limit at its end). */
void mo_system_sources_on_segment(const mo_model *m, mo_data *d, double t);

/**
 * Whether some source jumps at the corner t1 between the segments
 * [t0, t1] and [t1, t2]: its line on the first ends elsewhere than its line
 * on the second starts (a zero-length rise or fall, a points waveform's
 * wrap from its last value to its first, or corners merged closer than the
 * time resolution).
 */
int mo_system_source_jumps(const mo_model *m, double t0, double t1, double t2);

/**
 * Evaluate f(t, y) into ydot.  Also leaves edge flows in d->q_edge and
 * slopes in d->g_edge.  Returns 0, or >0 (recoverable) if y is not finite
 * or (level 3) a gas volume's Newton iteration did not converge (system.c).
 */
int mo_system_rhs(const mo_model *m, mo_data *d, double t, const double *y, double *ydot);

/**
 * Parts of the right-hand side and its Jacobian, for a few states of a
 * large network (engine/growth.c), levels 1-2, by the same code as
 * mo_system_rhs and mo_system_jacobian: dynamic actuator i's pressure and
 * slope at volume yi into d->p_dyn[i] and d->dp_dyn[i]; restrictor e's flow
 * and slopes into d->q_edge[e], d->ga_edge[e] and d->gb_edge[e], from its
 * ends' pressures in d->p_dyn and d->p_src (mo_system_sources); and the add
 * calls of restrictor e's share of df/dy.
 */
void mo_system_pressure_one(const mo_model *m, mo_data *d, int i, double yi);
void mo_system_edge_slopes(const mo_model *m, mo_data *d, int e);
void mo_system_jacobian_edge(const mo_model *m, const mo_data *d, int e, mo_add_fn add, void *ctx);

/**
 * Add the Jacobian df/dy at (t, y) through add(ctx, i, j, value) calls, after
 * mo_system_rhs at the same point.  The sequence of (i, j) is fixed by the
 * network's structure (engine/sparse.h relies on it).
 */
void mo_system_jacobian(const mo_model *m, mo_data *d, double t, const double *y, mo_add_fn add, void *ctx);

/**
 * The same add calls with zero values, for the sparsity pattern
 * (a mo_csr_emit_fn; model: the const mo_model *).
 */
void mo_system_jacobian_calls(const void *model, mo_add_fn add, void *ctx);

/**
 * Partial time derivative df/dt at (t, y) into dfdt (after mo_system_rhs at
 * the same point): sources ramp, so edges with an imposed-pressure end carry
 * dq/dp * dP/dt.  Needed by GSL's implicit steppers.
 */
void mo_system_dfdt(const mo_model *m, mo_data *d, double t, double *dfdt);

/**
 * Jacobian-vector product out = J x at the point of the last
 * mo_system_rhs call (from its edge slopes), without assembling J.
 */
void mo_system_jvp(const mo_model *m, const mo_data *d, const double *x, double *out);

/** Root functions g (model->nroot of them) at y. */
void mo_system_roots(const mo_model *m, mo_data *d, const double *y, double *g);

/** Root function k at the value yi of the one state component it depends on,
 * i = m->root_dyn[k] (what mo_system_roots gives as g[k] for a y with y[i] = yi). */
double mo_system_root_one(const mo_model *m, mo_data *d, int k, double yi);

/** Volumes of the dynamic actuators from the state (identity below level 3). */
void mo_system_volumes(const mo_model *m, mo_data *d, const double *y, double *v_dyn);

/** State from dynamic volumes (identity below level 3). */
void mo_system_state(const mo_model *m, mo_data *d, const double *v_dyn, double *y);

/**
 * Total flow out of the pressure-controlled nodes into the dynamic part
 * (m^3/s, or kg/s at level 3) after a mo_system_rhs call.
 */
double mo_system_supply(const mo_model *m, const mo_data *d);

/** Error weights' scale: typical size of each state component. */
double mo_system_scale(const mo_model *m, int dyn);

#endif
