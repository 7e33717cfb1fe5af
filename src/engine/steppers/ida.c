/*
 * engine/steppers/ida.c: SUNDIALS IDA on the paper's DAE form (see engine/steppers/ida.h).
 *
 * Unknowns (levels 0-2), n = m->ndyn dynamic actuators, E = m->nedge active
 * edges:
 *     Y = [dv_0 .. dv_{n-1}, q_0 .. q_{E-1}]
 * dv_i the volume change of dynamic actuator i (m^3), q_e the flow through
 * active edge e (m^3/s, positive from its end a to its end b).
 * Residuals:
 *     F_i     = dv_i' - (sum_{e into i} q_e - sum_{e out of i} q_e)    m^3/s
 *               (paper Eq. 2, differential)
 *     F_{n+e} = dp_e(q_e) - (p_a - p_b)                                Pa
 *               (paper Eq. 1, algebraic; dp_e = mo_flow_dp, the inverse of
 *               the edge's flow law)
 * with p of a dynamic end from its PV curve, p(dv), and p of an
 * imposed-pressure end the source pressure P_s(t) of the current segment.
 * The DAE is semi-explicit of index 1 (d dp_e/d q_e > 0 for every law away
 * from a core-less Darcy law at zero flow), and the same model as the ODE of
 * engine/system.h: IDA is an independent cross-check of CVODE.
 *
 * Jacobian (analytic, dense or CSR on the pattern of these entries): dF/dY + cj dF/dY' with
 *     dF_i/d dv_i' = 1,  dF_i/dq_e = +1 (e out of i), -1 (e into i),
 *     dF_{n+e}/dq_e = d dp_e/dq_e,  dF_{n+e}/d dv_a = -dp_a/dv,
 *     dF_{n+e}/d dv_b = +dp_b/dv.
 * Initial conditions, consistent at every start(): q_e = law_e(p_a - p_b)
 * from the volumes, dv' from the flows, and q_e' by the chain rule
 * q_e' = g_e (dp_a/dt - dp_b/dt), g_e = dq/ddp, dp/dt = dp/dv dv' or dP_s/dt;
 * so IDACalcIC is not needed (q' only seeds IDA's first predictor).
 * Method: IDA's variable-order BDF (orders 1-5), Newton with a dense direct
 * solver, or KLU when the ODE's linear solver is not dense (band or
 * sparse); IDASetId marks the volumes differential and the flows algebraic.
 * Tolerances: scalar rtol; atol = m->set.atol * mo_system_scale for the
 * volumes and m->set.atol / IDA_FLOW_TIME for the flows; the local error
 * test is on the volumes (see IDA_FLOW_TIME below).  A Newton failure where
 * a Darcy flow reverses is recovered by a consistent re-initialisation
 * (see ida_solve).
 * Roots: the branch-boundary functions of mo_system_roots on the volume
 * part.  The simulator sees only the volumes (advance, step, dense).
 *
 * Every SUNDIALS return value is checked; callbacks return >0 on a
 * recoverable error (non-finite unknowns) so that IDA retries with a
 * smaller step.  advance, step, dense output and the counters are the
 * common SUNDIALS stepper's (engine/steppers/sunglue.h).
 * Level 3 (compressible gas) has a different state and is not supported.
 */
#include "engine/steppers/ida.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ida/ida.h>
#include <ida/ida_ls.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "engine/steppers/method.h"
#include "engine/steppers/nvector.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

/*
 * Error control and the flows' tolerance.  IDA's local error test is on the
 * volumes only (IDASetSuppressAlg): they are what the simulator uses, and
 * it is the error control CVODE applies to the same model, so the
 * cross-check compares like with like.  The flows are algebraic functions
 * of the volumes (index 1), solved to IDA's Newton tolerance in every step;
 * including them in the error test changes nothing the simulator sees but
 * costs up to ~170x the steps where a Darcy flow reverses (q ~ sgn sqrt|dp|
 * has a kink at zero flow that BDF polynomials resolve only with tiny
 * steps, while the volume, its integral, stays smooth): config4-darcy at
 * rtol 1e-12, 1.47e6 steps with the flows tested, 8.7e3 without, both
 * within 2e-10 of CVODE's trace.
 * Their absolute tolerance (used by the Newton test) is atol_q = atol_v /
 * IDA_FLOW_TIME, 1 ms: a flow error held over 1 ms moves a volume by
 * atol_v.  The flows are slaved to the volumes: an error dv moves a flow by
 * dq = g dp/dv dv = dv / tau_e, tau_e = 1 / (g dp/dv) the edge's RC time,
 * so with tau <= tau_e the flow part of the Newton test is no stricter than
 * the volume part; 1 ms is below the RC times of the shipped scenes'
 * laminar tubes on the stiffest parts of their curves (config 4's needle
 * about 2.5 ms, the array's tubes about 70 ms, the RC tests 1 s; only a
 * Darcy tube's 1 Pa laminar core is faster, ~20 us in network.json, where
 * its flow is held a little tighter than its volumes need), while near zero
 * flow, where the relative part rtol |q| vanishes, the flows are still held
 * to a definite scale.
 */
#define IDA_FLOW_TIME 1e-3

typedef struct ida_stepper {
  mo_sun_stepper sun; /* first: the common stepper; sun.y holds [volumes, flows], sun.n the volumes */
  N_Vector yp, id, abstol;
  SUNMatrix A;
  SUNLinearSolver LS;
  mo_csr pat;       /* pattern of the DAE Jacobian (sparse linear solver only) */
  int ne;           /* active edges (flows) */
  double *p, *dp;   /* pressure and dp/dv of each dynamic actuator (own scratch) */
  double *vdot;     /* volume derivatives at a start (own scratch) */
} ida_stepper;

_Static_assert(IDA_SUCCESS == MO_SUN_SUCCESS && IDA_TSTOP_RETURN == MO_SUN_TSTOP_RETURN &&
                   IDA_ROOT_RETURN == MO_SUN_ROOT_RETURN && IDA_TOO_MUCH_WORK == MO_SUN_TOO_MUCH_WORK,
               "IDA's return codes are those of engine/steppers/sunglue.h");

/* ---- the DAE ----------------------------------------------------------------- */

/* Sources at t and the pressures of the dynamic ends at the volumes v. */
static int pressures(ida_stepper *s, double t, const double *v) {
  mo_data *d = s->sun.base.d;
  const mo_model *m = d->model;
  mo_system_sources(m, d, t);
  for (int i = 0; i < s->sun.n; ++i) {
    if (!isfinite(v[i])) return 1;
    int a = m->dyn_act[i];
    mo_curve_pressure(m->dyn_curve[i], &d->acc_p[a], v[i], &s->p[i], &s->dp[i]);
  }
  return 0;
}

static double end_pressure(const ida_stepper *s, const mo_end *e) {
  return e->dyn >= 0 ? s->p[e->dyn] : s->sun.base.d->p_src[e->src];
}

static int ida_res(realtype t, N_Vector yy, N_Vector yp, N_Vector rr, void *ud) {
  ida_stepper *s = ud;
  const mo_model *m = s->sun.base.d->model;
  const double *Y = N_VGetArrayPointer(yy), *Yp = N_VGetArrayPointer(yp);
  double *F = N_VGetArrayPointer(rr);
  int n = s->sun.n;
  if (pressures(s, t, Y)) return 1;
  for (int i = 0; i < n; ++i) F[i] = Yp[i];
  for (int e = 0; e < s->ne; ++e) {
    const mo_edge *ed = &m->edge[e];
    double q = Y[n + e];
    if (!isfinite(q)) return 1;
    F[n + e] = mo_flow_dp(&ed->law, q) - (end_pressure(s, &ed->a) - end_pressure(s, &ed->b));
    if (ed->a.dyn >= 0) F[ed->a.dyn] += q; /* out of a */
    if (ed->b.dyn >= 0) F[ed->b.dyn] -= q; /* into b */
  }
  return 0;
}

/* The add calls of dF/dY + cj dF/dY' at the unknowns Y (pressures() done);
 * without Y (NULL) every value is 0, for the sparsity pattern.  The
 * sequence of (i, j) depends on the network's structure alone. */
static int ida_entries(const ida_stepper *s, double cj, const double *Y, mo_add_fn add, void *ctx) {
  const mo_model *m = s->sun.base.d->model;
  int n = s->sun.n;
  for (int i = 0; i < n; ++i) add(ctx, i, i, cj);
  for (int e = 0; e < s->ne; ++e) {
    const mo_edge *ed = &m->edge[e];
    int r = n + e, ia = ed->a.dyn, ib = ed->b.dyn;
    double q = Y ? Y[r] : 0.0;
    if (!isfinite(q)) return 1;
    add(ctx, r, r, Y ? mo_flow_ddp_dq(&ed->law, q) : 0.0);
    if (ia >= 0) {
      add(ctx, ia, r, 1.0);
      add(ctx, r, ia, Y ? -s->dp[ia] : 0.0);
    }
    if (ib >= 0) {
      add(ctx, ib, r, -1.0);
      add(ctx, r, ib, Y ? s->dp[ib] : 0.0);
    }
  }
  return 0;
}

/* mo_csr_emit_fn of the pattern */
static void ida_pattern_calls(const void *src, mo_add_fn add, void *ctx) { ida_entries(src, 0.0, NULL, add, ctx); }

static int ida_jac(realtype t, realtype cj, N_Vector yy, N_Vector yp, N_Vector rr, SUNMatrix J, void *ud,
                   N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)yp;
  (void)rr;
  (void)t1;
  (void)t2;
  (void)t3;
  ida_stepper *s = ud;
  const double *Y = N_VGetArrayPointer(yy);
  if (pressures(s, t, Y)) return 1;
  if (SUNMatGetID(J) == SUNMATRIX_SPARSE) {
    mo_csr_fill f;
    if (mo_sun_sparse_begin(J, &s->pat, &f) != 0) return -1;
    return ida_entries(s, cj, Y, mo_csr_add, &f);
  }
  if (SUNMatZero(J) != SUNMAT_SUCCESS) return -1;
  return ida_entries(s, cj, Y, mo_sun_add_dense, J);
}

static int ida_roots(realtype t, N_Vector yy, N_Vector yp, realtype *g, void *ud) {
  (void)t;
  (void)yp;
  ida_stepper *s = ud;
  mo_system_roots(s->sun.base.d->model, s->sun.base.d, N_VGetArrayPointer(yy), g);
  return 0;
}

/* Consistent unknowns and derivatives at (t0, volumes v0) into yy, yp. */
static int consistent(ida_stepper *s, double t0, const double *v0, mo_error *err) {
  mo_data *d = s->sun.base.d;
  const mo_model *m = d->model;
  int n = s->sun.n;
  double *Y = N_VGetArrayPointer(s->sun.y), *Yp = N_VGetArrayPointer(s->yp);
  /* the ODE right-hand side gives dv' and leaves q_e, dq/ddp and dp/dv */
  if (mo_system_rhs(m, d, t0, v0, s->vdot))
    return mo_fail(err, MO_ESOLVER, "method ida: state is not finite at t = %.6g s", t0);
  for (int i = 0; i < n; ++i) {
    Y[i] = v0[i];
    Yp[i] = s->vdot[i];
  }
  for (int e = 0; e < s->ne; ++e) {
    const mo_edge *ed = &m->edge[e];
    double dpa, dpb;
    if (ed->a.dyn >= 0)
      dpa = d->dp_dyn[ed->a.dyn] * s->vdot[ed->a.dyn];
    else
      dpa = d->global_sources ? mo_waveform_slope(m->wf[ed->a.src], t0) : d->seg_slope[ed->a.src];
    if (ed->b.dyn >= 0)
      dpb = d->dp_dyn[ed->b.dyn] * s->vdot[ed->b.dyn];
    else
      dpb = d->global_sources ? mo_waveform_slope(m->wf[ed->b.src], t0) : d->seg_slope[ed->b.src];
    Y[n + e] = d->q_edge[e];
    /* levels 0-2: gb_edge = -ga_edge = -dq/ddp */
    Yp[n + e] = d->ga_edge[e] * dpa + d->gb_edge[e] * dpb;
  }
  return MO_OK;
}

static int level_ok(const mo_model *m, mo_error *err) {
  if (m->set.model_level == 3) return mo_fail(err, MO_EARG, "method ida: supports model levels 0-2");
  return MO_OK;
}

/* ---- set-up ------------------------------------------------------------------------ */

static int set_tolerances(ida_stepper *s, mo_error *err) {
  const mo_data *d = s->sun.base.d;
  const mo_model *m = d->model;
  double *a = N_VGetArrayPointer(s->abstol);
  for (int i = 0; i < s->sun.n; ++i) a[i] = mo_data_atol(d) * mo_system_scale(m, i);
  for (int e = 0; e < s->ne; ++e) a[s->sun.n + e] = mo_data_atol(d) / IDA_FLOW_TIME;
  if (IDASVtolerances(s->sun.mem, mo_data_rtol(d), s->abstol) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDASVtolerances failed: %s", s->sun.base.d->solver_msg);
  if (IDASetMaxNumSteps(s->sun.mem, m->set.max_steps) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDASetMaxNumSteps failed");
  if (IDASetMaxStep(s->sun.mem, isfinite(m->set.max_step) ? m->set.max_step : 0.0) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDASetMaxStep failed");
  return MO_OK;
}

static int ida_create(ida_stepper *s, double t0, mo_error *err) {
  mo_data *d = s->sun.base.d;
  const mo_model *m = d->model;
  s->sun.mem = IDACreate(d->sunctx);
  if (!s->sun.mem) return mo_fail(err, MO_ENOMEM, "IDACreate failed");
  if (IDASetErrHandlerFn(s->sun.mem, mo_sun_errh, d) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDASetErrHandlerFn failed");
  if (IDAInit(s->sun.mem, ida_res, t0, s->sun.y, s->yp) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDAInit failed: %s", d->solver_msg);
  if (IDASetUserData(s->sun.mem, s) != IDA_SUCCESS) return mo_fail(err, MO_ESOLVER, "IDASetUserData failed");
  int st = set_tolerances(s, err);
  if (st != MO_OK) return st;
  double *id = N_VGetArrayPointer(s->id);
  for (int i = 0; i < s->sun.n; ++i) id[i] = 1.0;       /* volumes: differential */
  for (int e = 0; e < s->ne; ++e) id[s->sun.n + e] = 0.0; /* flows: algebraic */
  /* local error test on the volumes only (see IDA_FLOW_TIME) */
  if (IDASetSuppressAlg(s->sun.mem, SUNTRUE) != IDA_SUCCESS) return mo_fail(err, MO_ESOLVER, "IDASetSuppressAlg failed");
  if (IDASetId(s->sun.mem, s->id) != IDA_SUCCESS) return mo_fail(err, MO_ESOLVER, "IDASetId failed: %s", d->solver_msg);
  int N = s->sun.n + s->ne;
  /* the DAE's unknowns [volumes, flows] have no narrow band: a network
   * whose ODE is not solved densely gets KLU on the DAE's own pattern */
  int kind = m->set.linsol == MO_LINSOL_DENSE ? MO_LINSOL_DENSE : MO_LINSOL_SPARSE;
  if (kind == MO_LINSOL_SPARSE && (st = mo_csr_build(&s->pat, N, ida_pattern_calls, s, err)) != MO_OK) return st;
  if ((st = mo_sun_linear_solver(d, s->sun.y, N, kind, &s->pat, &s->A, &s->LS, err)) != MO_OK) return st;
  if (IDASetLinearSolver(s->sun.mem, s->LS, s->A) != IDALS_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDASetLinearSolver failed: %s", d->solver_msg);
  if (IDASetJacFn(s->sun.mem, ida_jac) != IDALS_SUCCESS) return mo_fail(err, MO_ESOLVER, "IDASetJacFn failed");
  if (m->nroot > 0 && IDARootInit(s->sun.mem, m->nroot, ida_roots) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDARootInit failed: %s", d->solver_msg);
  return MO_OK;
}

/* ---- operations ---------------------------------------------------------------------- */

static int ida_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  ida_stepper *s = (ida_stepper *)base;
  mo_data *d = base->d;
  int st = level_ok(d->model, err);
  if (st != MO_OK) return st;
  d->solver_msg[0] = '\0';
  s->sun.t = t0;
  if ((st = consistent(s, t0, y0, err)) != MO_OK) return st;
  if (!s->sun.mem) return ida_create(s, t0, err);
  mo_sun_before_reinit(&s->sun);
  if (IDAReInit(s->sun.mem, t0, s->sun.y, s->yp) != IDA_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "IDAReInit failed: %s", d->solver_msg);
  return set_tolerances(s, err);
}

/*
 * IDASolve with recovery.  The algebraic rows invert the flow law, and the
 * Darcy law's dp = K q|q| has a slope that varies by orders of magnitude
 * within a few Pa of zero flow (the 1 Pa laminar core): where a flow
 * reverses, IDA's polynomial predictor for q can land outside the basin of
 * its modified Newton iteration, and shrinking h does not help since q's
 * equation does not involve h (IDA_CONV_FAIL at h ~ 1e-10 s).  Then the
 * integration is re-initialised at the last successful step from its
 * volumes with consistent flows (exactly as at a corner) and continued;
 * each recovery must start later than the previous one, so a persistent
 * failure is still reported.  Recoveries count as integrator restarts.
 */
#define IDA_MAX_RECOVERIES 100
static int ida_evolve(mo_sun_stepper *ss, double tout, double tstop, double *t, int one_step) {
  ida_stepper *s = (ida_stepper *)ss;
  int task = one_step ? IDA_ONE_STEP : IDA_NORMAL;
  realtype tr = ss->t;
  int flag = IDASolve(ss->mem, tout, &tr, ss->y, s->yp, task);
  double t_last = -INFINITY;
  for (int k = 0; flag == IDA_CONV_FAIL && tr > t_last && k < IDA_MAX_RECOVERIES; ++k) {
    mo_error e2;
    t_last = tr;
    mo_sun_before_reinit(ss);
    if (consistent(s, tr, N_VGetArrayPointer(ss->y), &e2) != MO_OK) break;
    if (IDAReInit(ss->mem, tr, ss->y, s->yp) != IDA_SUCCESS) break;
    if (isfinite(tstop) && IDASetStopTime(ss->mem, tstop) != IDA_SUCCESS) break;
    ss->fresh = 0;
    ss->base.d->stats.restarts++;
    ss->base.d->solver_msg[0] = '\0';
    flag = IDASolve(ss->mem, tout, &tr, ss->y, s->yp, task);
  }
  *t = tr;
  return flag;
}

static int ida_dky(void *mem, double t, N_Vector out) { return IDAGetDky(mem, t, 0, out); }

/* IDA always has its linear solver: every counter is in the table. */
static const mo_sun_pkg ida_pkg = {
    "IDA", ida_evolve, IDASetStopTime, IDAGetRootInfo, ida_dky, IDAGetReturnFlagName,
    {IDAGetNumSteps, IDAGetNumResEvals, IDAGetNumErrTestFails, IDAGetNumNonlinSolvIters, IDAGetNumNonlinSolvConvFails,
     IDAGetNumJacEvals, IDAGetNumLinSolvSetups, IDAGetNumLinResEvals},
    NULL, mo_sun_horizon_period,
    NULL, NULL, NULL, /* no root scan: the package's own root finding */
};

static double ida_supplied(mo_stepper *base) {
  (void)base;
  return NAN; /* the supply quadrature is CVODES-only */
}

static void ida_free(mo_stepper *base) {
  ida_stepper *s = (ida_stepper *)base;
  if (s->sun.mem) IDAFree(&s->sun.mem);
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  mo_csr_free(&s->pat);
  if (s->sun.y) N_VDestroy(s->sun.y);
  if (s->yp) N_VDestroy(s->yp);
  if (s->id) N_VDestroy(s->id);
  if (s->abstol) N_VDestroy(s->abstol);
  if (s->sun.yd) N_VDestroy(s->sun.yd);
  free(s->p);
  free(s);
}

static const mo_stepper_ops ida_ops = {ida_start, mo_sun_advance, mo_sun_step, mo_sun_dense, mo_sun_stats, mo_sun_steps, ida_supplied, ida_free, NULL, NULL, NULL};

int mo_stepper_make_ida(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  int st = level_ok(m, err);
  if (st != MO_OK) return st;
  ida_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->sun.base.ops = &ida_ops;
  s->sun.pkg = &ida_pkg;
  s->sun.base.m = m;
  s->sun.base.d = d;
  s->sun.base.method = m->set.method;
  s->sun.n = m->ndyn;
  s->ne = m->nedge;
  int N = s->sun.n + s->ne;
  s->sun.y = mo_nvector_make(d->nvector, N, d->sunctx);
  s->yp = mo_nvector_make(d->nvector, N, d->sunctx);
  s->id = mo_nvector_make(d->nvector, N, d->sunctx);
  s->abstol = mo_nvector_make(d->nvector, N, d->sunctx);
  s->sun.yd = mo_nvector_make(d->nvector, N, d->sunctx);
  size_t nn = (size_t)(s->sun.n > 0 ? s->sun.n : 1);
  s->p = malloc(3 * nn * sizeof *s->p);
  if (!s->sun.y || !s->yp || !s->id || !s->abstol || !s->sun.yd || !s->p) {
    ida_free(&s->sun.base);
    return mo_fail(err, MO_ENOMEM, "out of memory (IDA vectors)");
  }
  s->dp = s->p + nn;
  s->vdot = s->dp + nn;
  N_VConst(0.0, s->sun.y);
  N_VConst(0.0, s->yp);
  *out = &s->sun.base;
  return MO_OK;
}
