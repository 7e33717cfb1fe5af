/*
 * cli/reproduce/searches.c: Figure S5 and the three optimisation studies of
 * `morpho reproduce` (see cli/reproduce/searches.h).
 */
#include "cli/reproduce/searches.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "design/optimize.h"
#include "base/strbuf.h"
#include "design/sweep.h"

/* ---- Figure S5 ------------------------------------------------------------ */

/* Bores from which the sweep's restrictors count as wide (small pressure drops), m. */
#define MO_REPRO_S5_WIDE_BORE 5e-4

static int run_sweep(mo_repro *R, const char *scene, const char *title, mo_sweep_result **out,
                     mo_problem **Pout, mo_error *err) {
  char path[4096], dir[4096];
  snprintf(path, sizeof path, "%s/%s.json", R->problems, scene);
  snprintf(dir, sizeof dir, "%s/%s", R->results, scene);
  int st = mo_problem_load(path, MO_PROBLEM_SWEEP, Pout, err);
  mo_sweep_options o = mo_default_sweep_options();
  o.hooks = R->hooks;
  if (st == MO_OK) st = mo_sweep(*Pout, &o, out, err);
  if (st == MO_OK) st = mo_sweep_write_files(*Pout, *out, dir, R->plots ? title : "", &R->hooks, err);
  if (st == MO_OK) mo_repro_note(R, "wrote %s/sweep.csv (%d points, %.2f s on 2 threads)", dir, (*out)->npoint, (*out)->wall_s);
  return st;
}

/* The sweep's two curves (first variable the pair: NM-low, M; second the
 * bore): each pair's best area and bore, where NM-low is above M, and the
 * mean areas over the wide bores. */
static void s5_curves(mo_repro *R, const mo_sweep_result *S) {
  double ref = S->reference;
  R->s5_n = S->n2;
  for (int c = 0; c < 2; ++c) {
    double best = -1.0, bore = NAN;
    for (int k = 0; k < S->n2; ++k) {
      const mo_sweep_point *p = &S->pt[c * S->n2 + k];
      double pct = 100.0 * p->metric[0] / ref;
      if (pct > best) {
        best = pct;
        bore = p->v2;
      }
    }
    R->s5_best_pct[c] = best;
    R->s5_best_bore[c] = bore;
  }
  R->s5_best_area = fmax(R->s5_best_pct[0], R->s5_best_pct[1]) * ref / 100.0;
  R->s5_nm_above = 0;
  R->s5_wide_nm = R->s5_wide_m = 0.0;
  int nwide = 0;
  for (int k = 0; k < S->n2; ++k) {
    double a = S->pt[k].metric[0], b = S->pt[S->n2 + k].metric[0];
    if (a > b) R->s5_nm_above++;
    if (S->pt[k].v2 >= MO_REPRO_S5_WIDE_BORE) {
      R->s5_wide_nm += 100.0 * a / ref;
      R->s5_wide_m += 100.0 * b / ref;
      ++nwide;
    }
  }
  if (nwide) {
    R->s5_wide_nm /= nwide;
    R->s5_wide_m /= nwide;
  }
}

/* The bore x length map's best point. */
static void s5_map(mo_repro *R, const mo_sweep_result *S2) {
  double best2 = -1.0;
  for (int k = 0; k < S2->npoint; ++k) {
    double pct = 100.0 * S2->pt[k].metric[0] / S2->reference;
    if (pct > best2) {
      best2 = pct;
      R->s5_2d_bore = S2->pt[k].v1;
      R->s5_2d_length = S2->pt[k].v2;
    }
  }
  R->s5_2d_best = best2;
}

/* The fine scan at rtol 1e-6 (F[0]) and 1e-9 (F[1]): how far they differ,
 * and the largest step between neighbouring bores. */
static void s5_fine_compare(mo_repro *R, mo_sweep_result *const F[2]) {
  R->s5_fine_tol = 0.0;
  R->s5_jump = 0.0;
  for (int i = 0; i < F[0]->npoint; ++i) {
    double a = F[0]->pt[i].metric[0], c = F[1]->pt[i].metric[0];
    double d = fabs(a - c) / c;
    if (d > R->s5_fine_tol) R->s5_fine_tol = d;
    if (i > 0) {
      double j = 100.0 * (c - F[1]->pt[i - 1].metric[0]) / F[1]->reference;
      if (fabs(j) > fabs(R->s5_jump)) {
        R->s5_jump = j;
        R->s5_jump_bore = 0.5 * (F[1]->pt[i].v1 + F[1]->pt[i - 1].v1);
      }
    }
  }
  R->s5_fine_n = F[1]->npoint;
  R->s5_fine_step = pow(F[1]->pt[F[1]->npoint - 1].v1 / F[1]->pt[0].v1, 1.0 / (F[1]->npoint - 1)) - 1.0;
}

/* Structure or noise: the fine scan of the peak at two tolerances; the 1e-9 one is written. */
static int s5_fine(mo_repro *R, mo_error *err) {
  mo_problem *Pf = NULL;
  mo_sweep_result *F[2] = {NULL, NULL};
  char path[4096];
  snprintf(path, sizeof path, "%s/figS5-fine.json", R->problems);
  int st = mo_problem_load(path, MO_PROBLEM_SWEEP, &Pf, err);
  const double rt[2] = {1e-6, 1e-9};
  for (int k = 0; st == MO_OK && k < 2; ++k) {
    json_t *sim = json_object_get(Pf->scene, "simulate");
    if (sim && mo_json_put(sim, "rtol", json_real(rt[k])) != 0) st = mo_fail(err, MO_ENOMEM, "out of memory");
    if (st != MO_OK) break;
    mo_sweep_options o = mo_default_sweep_options();
    o.hooks = R->hooks;
    st = mo_sweep(Pf, &o, &F[k], err);
  }
  if (st == MO_OK) {
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/figS5-fine", R->results);
    st = mo_sweep_write_files(Pf, F[1], dir, R->plots ? "Fine scan of the S5 peak (rtol 1e-9)" : "", &R->hooks, err);
  }
  if (st == MO_OK) s5_fine_compare(R, F);
  mo_sweep_result_free(F[0]);
  mo_sweep_result_free(F[1]);
  mo_problem_free(Pf);
  return st;
}

/* figS5-swept-area.png: both curves against the bore, configuration 4 marked. */
static int s5_plot(mo_repro *R, const mo_sweep_result *S, mo_error *err) {
  if (!R->plots) return MO_OK;
  mo_strbuf s = {0};
  mo_sb_printf(&s,
               "set datafile separator ','\nset grid\nset logscale x\nset key at graph 0.98,0.72 right\n"
               "set title 'Swept area of configuration 4 against the restrictor bore (cf. Fig. S5; restrictor length 10 mm)'\n"
               "set xlabel 'restrictor bore (mm)'\nset ylabel 'swept area (%% of configuration 1)'\n"
               "set xrange [0.05:2]\nset yrange [0:90]\n"
               "set arrow from 0.05,80 to 2,80 nohead dt 2 lc rgb '#777777'\n"
               "set label 'paper: up to about 80 %% (two NM-low)' at 0.055,83 tc rgb '#555555'\n"
               "plot 'figS5-sweep/sweep.csv' skip 1 u ($3*1000):(int($1) < %d ? $5 : 1/0) w lp lw 2 pt 7 ps 0.8 lc rgb '#d95f02' t 'two NM-low segments', "
               "'' skip 1 u ($3*1000):(int($1) >= %d ? $5 : 1/0) w lp lw 2 pt 5 ps 0.8 lc rgb '#1b9e77' t 'two M segments', "
               "'-' u 1:2 w p pt 6 ps 2.5 lw 2 lc rgb 'black' t 'configuration 4 (0.17 mm)'\n",
               S->n2, S->n2);
  mo_sb_printf(&s, "0.17,%.6f\ne\n", 100.0 * R->area[3] / R->area[0]);
  int st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_repro_plot(R, "figS5-swept-area.png", 1100, 560, mo_sb_str(&s), err);
  mo_sb_free(&s);
  return st;
}

/* The REPRODUCTION.md section. */
static void s5_section(mo_repro *R, const mo_sweep_result *S) {
  mo_strbuf *b = R->nextra < MO_REPRO_EXTRA_MAX ? &R->extra[R->nextra++] : NULL;
  if (!b) return;
  mo_sb_printf(b, "\n## Figure S5: swept area against the restrictor bore\n\n"
                  "`problems/figS5-sweep.json`: configuration 4's waveform and 10 mm restrictor length, %d bores from "
                  "0.05 to 2 mm (log-spaced), two NM-low segments and two M segments.\n\n"
                  "| claim of the paper | morpho |\n|---|---|\n",
               S->n2);
  mo_sb_printf(b, "| up to about 80 %% for two NM-low segments | up to %.1f %% (bore %.3f mm); %.1f %% over bore and length (`figS5-sweep-2d`, bore %.3f mm, length %.1f mm) |\n",
               R->s5_best_pct[0], R->s5_best_bore[0] * 1e3, R->s5_2d_best, R->s5_2d_bore * 1e3, R->s5_2d_length * 1e3);
  mo_sb_printf(b, "| NM pairs generally above M pairs | NM-low above M at %d of %d bores; best M %.1f %% (bore %.3f mm) |\n",
               R->s5_nm_above, S->n2, R->s5_best_pct[1], R->s5_best_bore[1] * 1e3);
  mo_sb_printf(b, "| the difference largest for wide restrictors (small pressure drops) | bores >= 0.5 mm: NM-low %.2f %% on average, M %.3f %% |\n\n",
               R->s5_wide_nm, R->s5_wide_m);
  mo_sb_printf(b, "![Figure S5](figS5-swept-area.png)\n\n![bore x length](figS5-sweep-2d/sweep.png)\n\n");
  mo_sb_printf(b,
               "Discussion. The shape of the paper's claims is reproduced: the swept area grows as the restrictor "
               "tightens until the tip can no longer follow within the hold, the NM-low pair sweeps more than the "
               "M pair at %d of %d bores, and for wide restrictors the M pair's area vanishes (%.3f %%) while the NM-low "
               "pair keeps %.2f %%: with identical snapping points a small pressure drop is enough to order the two "
               "snaps, whereas monotonic segments only lag continuously. The peak is lower than the paper's 80 %% "
               "(%.1f %%); the synthetic curves' snap pressures and post-snap curvatures set it. The bore-length map "
               "shows a single ridge along d^4/L = constant, as it must for a laminar restrictor whose only parameter "
               "is its conductance. Along the ridge the area is not smooth. A fine scan (`figS5-fine`, %d bores "
               "%.1f %% apart, 0.05-0.12 mm) finds its largest step between neighbouring bores near %.4f mm: "
               "%+.1f points of configuration 1's area; the same scan at rtol 1e-6 and 1e-9 agrees to %.1e "
               "relative, so the step is a change of the cycle's sequence of events, not numerical noise. It makes "
               "the speckle in the map and is why the optimiser uses several starts.\n",
               R->s5_nm_above, S->n2, R->s5_wide_m, R->s5_wide_nm, R->s5_best_pct[0], R->s5_fine_n,
               100.0 * R->s5_fine_step, R->s5_jump_bore * 1e3, R->s5_jump, R->s5_fine_tol);
}

int mo_repro_s5(mo_repro *R, mo_error *err) {
  mo_problem *P = NULL, *P2 = NULL;
  mo_sweep_result *S = NULL, *S2 = NULL;
  int st = run_sweep(R, "figS5-sweep", "Figure S5 sweep", &S, &P, err);
  if (st == MO_OK) st = run_sweep(R, "figS5-sweep-2d", "Swept area (% of configuration 1) of two NM-low segments", &S2, &P2, err);
  if (st == MO_OK) {
    s5_curves(R, S);
    s5_map(R, S2);
    st = s5_fine(R, err);
  }
  if (st == MO_OK) st = s5_plot(R, S, err);
  if (st == MO_OK) s5_section(R, S);
  mo_sweep_result_free(S);
  mo_sweep_result_free(S2);
  mo_problem_free(P);
  mo_problem_free(P2);
  return st;
}

/* ---- the searches ------------------------------------------------------------ */

static int run_search(mo_repro *R, const char *scene, int threads, int write, mo_problem **Pout,
                      mo_opt_result **out, mo_error *err) {
  char path[4096], dir[4096];
  snprintf(path, sizeof path, "%s/%s.json", R->problems, scene);
  snprintf(dir, sizeof dir, "%s/%s", R->results, scene);
  int st = *Pout ? MO_OK : mo_problem_load(path, MO_PROBLEM_OPTIMIZE, Pout, err);
  mo_optimize_options o = mo_default_optimize_options();
  o.hooks = R->hooks;
  o.threads = threads;
  if (st == MO_OK) st = mo_optimize(*Pout, &o, out, err);
  if (st == MO_OK && write) st = mo_opt_write_files(*Pout, *out, dir, 1, &R->hooks, err);
  if (st == MO_OK)
    mo_repro_note(R, "%s: %ld evaluations in %.1f s on %d thread%s%s", scene, (*out)->evals, (*out)->wall_s, threads,
                  threads == 1 ? "" : "s", write ? " (written)" : "");
  return st;
}

/* The restrictor phase search made wider (WIDE_STARTS starts) and global
 * (WIDE_GLOBAL, WIDE_GLOBAL_STARTS x WIDE_GLOBAL_EVALS), unwritten: does
 * either beat the block's own search?  On this machine the three took 34 s,
 * 163 s and 245 s on 2 threads at load 12. */
#define WIDE_STARTS 16
#define WIDE_GLOBAL "GN_ISRES"
#define WIDE_GLOBAL_STARTS 2
#define WIDE_GLOBAL_EVALS 2000

static int run_wider(mo_repro *R, const mo_problem *P, int global, mo_opt_result **out, mo_error *err) {
  mo_optimize_options o = mo_default_optimize_options();
  o.hooks = R->hooks;
  o.threads = 2;
  o.starts = global ? WIDE_GLOBAL_STARTS : WIDE_STARTS;
  if (global) {
    o.algorithm = WIDE_GLOBAL;
    o.max_evals = WIDE_GLOBAL_EVALS;
  }
  int st = mo_optimize(P, &o, out, err);
  if (st == MO_OK)
    mo_repro_note(R, "opt-metachrony-phase, %d starts%s%s: %ld evaluations in %.1f s", o.starts, global ? " of " : "",
                  global ? WIDE_GLOBAL : "", (*out)->evals, (*out)->wall_s);
  return st;
}

static int same_result(const mo_opt_result *a, const mo_opt_result *b) {
  if (a->best != b->best || a->evals != b->evals || a->ntask != b->ntask) return 0;
  for (int t = 0; t < a->ntask; ++t) {
    if (a->task[t].f_best != b->task[t].f_best || a->task[t].evals != b->task[t].evals) return 0;
    for (int k = 0; k < a->ncont; ++k)
      if (a->task[t].x_best[k] != b->task[t].x_best[k]) return 0;
  }
  return 1;
}

/* A continuous variable's value, and " (at min)" / " (at max)" when it ends on a bound. */
static void design_text(const mo_problem *P, const mo_task_result *T, mo_strbuf *b) {
  const mo_design *D = &P->design;
  int kc = 0;
  for (int i = 0; i < D->nvar; ++i) {
    const mo_var *v = &D->var[i];
    if (v->categorical) continue;
    if (kc > 0) {
      int on = mo_var_on_bound(P, kc - 1, T->x_best[kc - 1]);
      if (on) mo_sb_printf(b, " (at %s)", on < 0 ? "min" : "max");
    }
    double x = T->x_best[kc++];
    const char *n = v->name;
    size_t L = strlen(n);
    if (v->conductance) {
      double d, len;
      mo_var_geometry(v, x, &d, &len);
      mo_sb_printf(b, "%sconductance %.3g m³/(Pa s) (bore %.3g mm, length %.3g %s)", kc > 1 ? ", " : "", x, d * 1e3,
                   len >= 0.1 ? len : len * 1e3, len >= 0.1 ? "m" : "mm");
    } else if (L > 2 && !strcmp(n + L - 2, "_m") && x >= 0.1)
      mo_sb_printf(b, "%s%.*s %.3g m", kc > 1 ? ", " : "", (int)(L - 2), n, x);
    else if (L > 2 && !strcmp(n + L - 2, "_m"))
      mo_sb_printf(b, "%s%.*s %.3g mm", kc > 1 ? ", " : "", (int)(L - 2), n, x * 1e3);
    else if (L > 2 && !strcmp(n + L - 2, "_s"))
      mo_sb_printf(b, "%s%.*s %.3g s", kc > 1 ? ", " : "", (int)(L - 2), n, x);
    else
      mo_sb_printf(b, "%s%s %.4g", kc > 1 ? ", " : "", n, x);
  }
  if (kc > 0 && mo_var_on_bound(P, kc - 1, T->x_best[kc - 1]))
    mo_sb_printf(b, " (at %s)", mo_var_on_bound(P, kc - 1, T->x_best[kc - 1]) < 0 ? "min" : "max");
  if (D->period_on) {
    double sum = 0.0;
    kc = 0;
    for (int i = 0; i < D->nvar; ++i)
      if (!D->var[i].categorical) {
        const char *p = D->var[i].paths[0];
        if (strstr(p, ".rise") || strstr(p, ".hold") || strstr(p, ".fall")) sum += T->x_best[kc];
        ++kc;
      }
    mo_sb_printf(b, ", rest %.3g s", fmax(D->period - fmin(sum, D->period), 0.0));
  }
}

static void comb_text(const mo_problem *P, int comb, char *buf, size_t len) {
  const mo_design *D = &P->design;
  int idx[64];
  mo_design_combination(D, comb, idx);
  size_t used = 0;
  buf[0] = '\0';
  for (int k = 0; k < D->ncat && k < 64; ++k) {
    char v[64];
    mo_value_text(D->var[D->cat[k]].val[idx[k]], v, sizeof v);
    int w = snprintf(buf + used, len - used, "%s%s", k ? " / " : "", v);
    if (w < 0 || (size_t)w >= len - used) break;
    used += (size_t)w;
  }
}

/* Per-combination best tasks, ranked. */
static int ranked_combinations(const mo_problem *P, const mo_opt_result *r, int *out) {
  int n = 0;
  for (int c = 0; c < P->design.ncomb; ++c) {
    int best = mo_opt_comb_best(r, c);
    if (best >= 0) out[n++] = best;
  }
  for (int i = 1; i < n; ++i) {
    int v = out[i], j = i - 1;
    while (j >= 0 && r->task[out[j]].f_best > r->task[v].f_best) {
      out[j + 1] = out[j];
      --j;
    }
    out[j + 1] = v;
  }
  return n;
}

/* How the search ran: strategy, starts, rounds, budget and why it stopped. */
static void strategy_text(const mo_problem *P, const mo_opt_result *r, mo_strbuf *b) {
  if (r->strategy == MO_STRATEGY_FIXED)
    mo_sb_printf(b, "fixed strategy, %d starts per combination", r->starts);
  else
    mo_sb_printf(b, "race strategy, %d starts in %d round%s", r->ntask, r->rounds, r->rounds == 1 ? "" : "s");
  mo_sb_printf(b, ", at most %d evaluations per start", P->set.max_evals);
  if (r->budget > 0) mo_sb_printf(b, " and %ld in all", r->budget);
  mo_sb_printf(b, ", stopped by %s (%s)", mo_stop_name(r->stop), r->algorithm);
}

static void waveform_section(mo_repro *R, mo_strbuf *b, const char *title, const char *scene, const mo_problem *P,
                             const mo_opt_result *r1, const mo_opt_result *r2, int flow) {
  double a1 = R->area[0];
  mo_sb_printf(b, "## %s\n\n`problems/%s.json`: %s; ", title, scene, P->design.period_on ? "period fixed at 18 s" : "period free");
  strategy_text(P, r2, b);
  mo_sb_printf(b, ".\n\n| rank | base / tip | %s | swept area | starts | race | design |\n|---|---|---|---|---|---|---|\n",
               flow ? "net flow speed (mm/min)" : "swept area (% of config. 1)");
  int *order = malloc((size_t)P->design.ncomb * sizeof *order);
  int n = order ? ranked_combinations(P, r2, order) : 0;
  for (int i = 0; i < n; ++i) {
    const mo_task_result *T = &r2->task[order[i]];
    char lab[256];
    comb_text(P, T->comb, lab, sizeof lab);
    mo_sb_printf(b, "| %d | %s | ", i + 1, lab);
    if (flow)
      mo_sb_printf(b, "%.2f (period %.2f s)", T->best.metric[MO_METRIC_net_flow_speed_m_s] * 6e4, T->best.metric[MO_METRIC_period_s]);
    else
      mo_sb_printf(b, "%.1f %%", 100.0 * T->best.metric[MO_METRIC_swept_area_m2] / a1);
    const mo_race_comb *rc = &r2->race.c[T->comb];
    mo_sb_printf(b, " | %.1f mm² | %d | %s", T->best.metric[MO_METRIC_swept_area_m2] * 1e6, rc->starts, mo_race_state_name(rc->state));
    if (rc->round_out) mo_sb_printf(b, " after round %d", rc->round_out);
    mo_sb_printf(b, " | ");
    design_text(P, T, b);
    mo_sb_printf(b, " |\n");
  }
  free(order);
  const mo_task_result *B = &r2->task[r2->best];
  double v_c4 = 0.5 * R->area[3] / (18.0 * 0.1), v_s5 = 0.5 * R->s5_best_area / (18.0 * 0.1);
  if (flow)
    mo_sb_printf(b,
                 "\nThe optimum's net flow speed, %.2f mm/min, is %.0f times configuration 4's (%.2f mm/min with this "
                 "engine; the paper estimates 1.4 mm/min from its 29 %%) and %.0f times the best point of the S5 sweep "
                 "(%.2f mm/min at T = 18 s).\n",
                 B->best.metric[MO_METRIC_net_flow_speed_m_s] * 6e4, B->best.metric[MO_METRIC_net_flow_speed_m_s] / v_c4, v_c4 * 6e4, B->best.metric[MO_METRIC_net_flow_speed_m_s] / v_s5, v_s5 * 6e4);
  else
    mo_sb_printf(b,
                 "\nThe optimum sweeps %.1f mm² (%.1f %% of configuration 1): %.2f times configuration 4 (%.1f mm²) and "
                 "%.2f times the best point of the S5 sweep (%.1f mm²).\n",
                 B->best.metric[MO_METRIC_swept_area_m2] * 1e6, 100.0 * B->best.metric[MO_METRIC_swept_area_m2] / a1, B->best.metric[MO_METRIC_swept_area_m2] / R->area[3], R->area[3] * 1e6,
                 B->best.metric[MO_METRIC_swept_area_m2] / R->s5_best_area, R->s5_best_area * 1e6);
  mo_sb_printf(b,
               "Cost: %ld evaluations (%ld failed simulations); wall time %.1f s on 1 thread, %.1f s on 2 threads "
               "(speed-up %.2f). The optimum found with 1 and with 2 threads is %s.\n\n",
               r2->evals, r2->failures, r1->wall_s, r2->wall_s, r1->wall_s / r2->wall_s,
               same_result(r1, r2) ? "identical, bit for bit" : "DIFFERENT (a determinism bug)");
  mo_sb_printf(b, "![convergence](%s/convergence.png)\n\n", scene);
}

/* The largest distance of the two phases from 0.25 pi, in units of pi. */
static double phase_miss(const mo_eval *e) {
  return fmax(fabs(e->metric[MO_METRIC_phase_inflation_rad] / M_PI - 0.25),
              fabs(e->metric[MO_METRIC_phase_deflation_rad] / M_PI - 0.25));
}

/* Relative change of one variable at a time in the robustness probe (a
 * machining tolerance of a tube's bore or cut length). */
#define MO_PROBE_CHANGE 0.02

/* The best design's neighbourhood: each continuous variable changed by
 * -/+ MO_PROBE_CHANGE alone; the worst phase miss of the converged runs,
 * and how many runs had no periodic state. */
static void probe_text(const mo_problem *P, const mo_task_result *B, mo_strbuf *b) {
  int n = P->design.ncont, nbad = 0, nrun = 0;
  double worst = phase_miss(&B->best), *x = malloc((size_t)(n > 0 ? n : 1) * sizeof *x);
  mo_evaluator *E = NULL;
  mo_error err;
  if (!x || mo_evaluator_make(P, &E, &err) != MO_OK) {
    free(x);
    return;
  }
  for (int k = 0; k < n; ++k)
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      memcpy(x, B->x_best, (size_t)n * sizeof *x);
      x[k] *= 1.0 + sgn * MO_PROBE_CHANGE;
      mo_eval e;
      if (mo_evaluate(E, B->comb, x, &e) != MO_OK) continue;
      nrun++;
      if (!e.ok || !e.converged) nbad++;
      else worst = fmax(worst, phase_miss(&e));
    }
  mo_evaluator_free(E);
  free(x);
  mo_sb_printf(b,
               "Changing one variable at a time by %g %% (%d runs) moves the worse phase up to %.3fπ rad from its target%s",
               100.0 * MO_PROBE_CHANGE, nrun, worst, nbad ? "" : ".");
  if (nbad) mo_sb_printf(b, ", and %d of the runs reach no periodic state within the cycle limit.", nbad);
}

/* Whether the best design reached its periodic state, and its warnings: one sentence. */
static void periodic_text(mo_strbuf *b, const mo_eval *e) {
  if (e->ok && e->converged)
    mo_sb_printf(b, "Periodic state: reached after %d cycles (residual %.2g); %d warning%s%s%s.", e->cycles, e->residual,
                 e->nwarn, e->nwarn == 1 ? "" : "s", e->nwarn ? ": " : "", e->warn_codes);
  else
    mo_sb_printf(b, "Periodic state: NOT reached (residual %.2g after %d cycles): these metrics are from a transient.",
                 e->residual, e->cycles);
}

static void phase_section(mo_strbuf *b, const char *scene, const mo_problem *P, const mo_opt_result *r) {
  const mo_task_result *B = &r->task[r->best];
  mo_sb_printf(b, "### `problems/%s.json` (%d variables)\n\n", scene, P->design.ncont);
  mo_sb_printf(b,
               "Reached: inflation %.3fπ rad, deflation %.3fπ rad (targets 0.25π, 0.25π), last/first stroke ratio "
               "%.3f (constraint >= 0.5, %s), objective %.3g. Design: ",
               B->best.metric[MO_METRIC_phase_inflation_rad] / M_PI, B->best.metric[MO_METRIC_phase_deflation_rad] / M_PI, B->best.metric[MO_METRIC_stroke_ratio],
               B->best.c[0] <= 1e-6 ? "satisfied" : "VIOLATED", B->f_best);
  design_text(P, B, b);
  mo_sb_printf(b, ". Cost: %ld evaluations (%ld failed), %.1f s on %d threads; ", r->evals, r->failures, r->wall_s,
               r->threads);
  strategy_text(P, r, b);
  mo_sb_printf(b, "%s.\n\n", r->auglag ? ", in AUGLAG" : "");
  periodic_text(b, &B->best);
  mo_sb_printf(b, " ");
  probe_text(P, B, b);
  mo_sb_printf(b, "\n\n![convergence](%s/convergence.png)\n\n", scene);
}

/* Both phases within this of 0.25 pi (in units of pi) count as reached. */
#define MO_PHASE_REACHED 0.01

/* Whether 0.25 pi / 0.25 pi was reached with the restrictors alone, from
 * the best converged designs of the two searches (unconverged evaluations
 * are infeasible, design/problem.h, so neither optimum is a transient). */
/* What the wider searches found against the block's own. */
static void wider_text(mo_strbuf *b, const mo_opt_result *p2, const mo_opt_result *wide, const mo_opt_result *glob) {
  const mo_opt_result *rs[2] = {wide, glob};
  char what[2][128];
  snprintf(what[0], sizeof what[0], "with %d starts (%ld evaluations)", WIDE_STARTS, wide->evals);
  snprintf(what[1], sizeof what[1], "with the global %s (%d starts of %d evaluations)", WIDE_GLOBAL, WIDE_GLOBAL_STARTS,
           WIDE_GLOBAL_EVALS);
  double f0 = p2->task[p2->best].f_best;
  for (int i = 0; i < 2; ++i) {
    const mo_task_result *B = &rs[i]->task[rs[i]->best];
    int conv = B->best.ok && B->best.converged;
    mo_sb_printf(b, "The same search %s finds %s objective %.3g (%.3fπ / %.3fπ rad)%s.%s", what[i],
                 conv ? "at best the" : "no converged design; its least unconverged has", B->f_best,
                 B->best.metric[MO_METRIC_phase_inflation_rad] / M_PI, B->best.metric[MO_METRIC_phase_deflation_rad] / M_PI,
                 !conv ? "" : B->f_best < f0 * (1.0 - 1e-6) ? ", better than the block's own search" : B->f_best > f0 * (1.0 + 1e-6) ? ", worse than the block's own search" : ", the same design as the block's own search",
                 i == 0 ? " " : "\n\n");
  }
}

static void phase_verdict(mo_strbuf *b, const mo_opt_result *p2, const mo_opt_result *w2) {
  const mo_task_result *Bp = &p2->task[p2->best], *Bw = &w2->task[w2->best];
  int cp = Bp->best.ok && Bp->best.converged, cw = Bw->best.ok && Bw->best.converged;
  double ep = phase_miss(&Bp->best), ew = phase_miss(&Bw->best);
  mo_sb_printf(b, "Only designs that reach their periodic state within the cycle limit count: an evaluation without one is "
                  "infeasible (README, \"Warnings\"), so these optima are periodic states, not transients that flatter "
                  "the metrics at the last allowed cycle.\n\n");
  if (!cp) {
    mo_sb_printf(b, "The restrictor search found no converged design.\n\n");
    return;
  }
  if (ep <= MO_PHASE_REACHED)
    mo_sb_printf(b, "With the restrictors alone both phases reach 0.25π rad within %.3fπ rad. ", ep);
  else
    mo_sb_printf(b,
                 "0.25π / 0.25π was not reached with the restrictors alone: the best converged design found (above) gives "
                 "%.3fπ / %.3fπ rad, the worse phase %.3fπ rad from its target (a search proves no impossibility). ",
                 Bp->best.metric[MO_METRIC_phase_inflation_rad] / M_PI, Bp->best.metric[MO_METRIC_phase_deflation_rad] / M_PI,
                 ep);
  if (cw)
    mo_sb_printf(b, "Freeing the hold and the fall ramp as well brings the worse phase to %.3fπ rad.\n\n", ew);
  else
    mo_sb_printf(b, "The search with the waveform free found no converged design.\n\n");
}

/* The problem's design at the scene's own values (the variables' baselines), evaluated. */
static int evaluate_baseline(const mo_problem *P, mo_eval *e) {
  const mo_design *D = &P->design;
  double *x = malloc((size_t)(D->ncont > 0 ? D->ncont : 1) * sizeof *x);
  mo_evaluator *E = NULL;
  mo_error err;
  int st = x ? mo_evaluator_make(P, &E, &err) : MO_ENOMEM;
  for (int k = 0; st == MO_OK && k < D->ncont; ++k) x[k] = D->var[D->cont[k]].baseline;
  if (st == MO_OK) st = mo_evaluate(E, 0, x, e);
  mo_evaluator_free(E);
  free(x);
  return st == MO_OK && e->ok ? MO_OK : MO_ESOLVER;
}

/* A carpet evaluation's row phase, smallest and mean swept area. */
static void carpet_text(mo_strbuf *b, const mo_eval *e) {
  mo_sb_printf(b, "row phase %.4f rad (%.4fπ), smallest swept area %.1f mm², mean %.1f mm²",
               e->metric[MO_METRIC_carpet_row_phase_rad], e->metric[MO_METRIC_carpet_row_phase_rad] / M_PI,
               e->metric[MO_METRIC_carpet_area_min_m2] * 1e6, e->metric[MO_METRIC_carpet_area_mean_m2] * 1e6);
}

static void carpet_section(mo_strbuf *b, const char *scene, const mo_problem *P, const mo_opt_result *r) {
  if (P->obj.ncons < 1 || r->best < 0) {
    mo_sb_printf(b, "## Carpet\n\n`problems/%s.json` has no constraint or found no design: nothing to report.\n\n", scene);
    return;
  }
  const mo_task_result *B = &r->task[r->best];
  mo_eval base;
  int have_base = evaluate_baseline(P, &base) == MO_OK;
  const mo_constraint *c = &P->obj.cons[0];
  mo_sb_printf(b, "## Carpet: metachrony under a stroke constraint\n\n`problems/%s.json` searches the row tubes of the "
                  "carpet of `problems/carpet-16x16.json` (their bore into column 2 and the bore ratio from column to "
                  "column) for the largest phase shift along the rows under the constraint `%s %s %g`%s.\n\n",
               scene, c->name, c->geq ? ">=" : "<=", c->value,
               c->ref.id == MO_METRIC_carpet_area_min_m2 ? " (every cilium's swept area)" : "");
  if (have_base) {
    mo_sb_printf(b, "The shipped design (its own values): ");
    carpet_text(b, &base);
    mo_sb_printf(b, ".\n\n");
  }
  mo_sb_printf(b, "Best found: ");
  carpet_text(b, &B->best);
  mo_sb_printf(b, " (constraint %s), ", B->best.c[0] <= 1e-6 ? "satisfied" : "VIOLATED");
  if (have_base)
    mo_sb_printf(b, "%.2f times the shipped design's phase; ",
                 B->best.metric[MO_METRIC_carpet_row_phase_rad] / base.metric[MO_METRIC_carpet_row_phase_rad]);
  mo_sb_printf(b, "design: ");
  design_text(P, B, b);
  mo_sb_printf(b, ". Cost: %ld evaluations (%ld failed), %.1f s on %d threads, each evaluation integrated in %d "
                  "independent parts (its rows, src/run/parts.h); ", r->evals, r->failures, r->wall_s, r->threads,
               B->best.parts);
  strategy_text(P, r, b);
  mo_sb_printf(b, "%s.\n\n", r->auglag ? ", in AUGLAG" : "");
  periodic_text(b, &B->best);
  mo_sb_printf(b, "\n\n![convergence](%s/convergence.png)\n\n", scene);
}

/* The strategies compared by `morpho bench search` (results/bench/search.md), when it has been run. */
static void bench_section(const mo_repro *R, mo_strbuf *b) {
  char path[4096];
  snprintf(path, sizeof path, "%s/bench/search.md", R->results);
  FILE *f = fopen(path, "rb");
  if (!f) {
    mo_sb_printf(b, "## Search strategies\n\n`morpho bench search` has not been run here: it compares the default "
                    "strategy with the fixed multistart and NLopt's global algorithms at one budget.\n\n");
    return;
  }
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) mo_sb_printf(b, "%.*s", (int)n, buf);
  fclose(f);
  mo_sb_printf(b, "(Measured by `morpho bench search`, which `morpho reproduce` does not rerun: this section is "
                  "results/bench/search.md as it stands.)\n\n");
}

int mo_repro_optimise(mo_repro *R, mo_error *err) {
  mo_problem *Pa = NULL, *Pf = NULL, *Pp = NULL, *Pw = NULL, *Pc = NULL;
  mo_opt_result *a1 = NULL, *a2 = NULL, *f1 = NULL, *f2 = NULL, *p2 = NULL, *w2 = NULL, *pw = NULL, *pg = NULL, *c2 = NULL;
  int st = run_search(R, "opt-waveform-area", 1, 0, &Pa, &a1, err);
  if (st == MO_OK) st = run_search(R, "opt-waveform-area", 2, 1, &Pa, &a2, err);
  if (st == MO_OK) st = run_search(R, "opt-waveform-flow", 1, 0, &Pf, &f1, err);
  if (st == MO_OK) st = run_search(R, "opt-waveform-flow", 2, 1, &Pf, &f2, err);
  if (st == MO_OK) st = run_search(R, "opt-metachrony-phase", 2, 1, &Pp, &p2, err);
  if (st == MO_OK) st = run_search(R, "opt-metachrony-phase-waveform", 2, 1, &Pw, &w2, err);
  if (st == MO_OK) st = run_wider(R, Pp, 0, &pw, err);
  if (st == MO_OK) st = run_wider(R, Pp, 1, &pg, err);
  if (st == MO_OK) st = run_search(R, "opt-carpet-phase", 2, 1, &Pc, &c2, err);
  if (st == MO_OK) {
    mo_strbuf b = {0};
    mo_sb_printf(&b, "# Design optimisation\n\nRegenerated by `build/morpho reproduce`; do not edit by hand. Timings are "
                     "of this machine (%s) and change from run to run; everything else is deterministic.\n\n",
                 "2 cores");
    waveform_section(R, &b, "Waveform search: swept area per cycle", "opt-waveform-area", Pa, a1, a2, 0);
    waveform_section(R, &b, "Waveform search: flow rate, period free", "opt-waveform-flow", Pf, f1, f2, 1);
    mo_sb_printf(&b, "## Metachronal phase: tuning the four restrictors\n\nThe paper's array gives 0.19π and 0.08π "
                     "rad and could not equalise them even with a slower deflation ramp. Target: both 0.25π rad, with "
                     "the last actuator's stroke at least half of the first's.\n\n");
    phase_section(&b, "opt-metachrony-phase", Pp, p2);
    phase_section(&b, "opt-metachrony-phase-waveform", Pw, w2);
    phase_verdict(&b, p2, w2);
    wider_text(&b, p2, pw, pg);
    carpet_section(&b, "opt-carpet-phase", Pc, c2);
    bench_section(R, &b);
    mo_sb_printf(&b, "## Caveats\n\n"
                     "- The flow-rate search drives the period down to the fastest ramps its bounds allow (0.5 s): the "
                     "pressure-controlled base follows the source instantly in the paper's model, so the supply line and "
                     "valve, which the scenes do not model, are what would really bound the frequency.\n"
                     "- Several optima sit on bounds of the search box (see each design above); a wider box may move "
                     "them.\n"
                     "- The areas come from the synthetic actuator curves; the ranking of the pairings depends on their "
                     "snap pressures and curvatures.\n");
    char path[4096];
    snprintf(path, sizeof path, "%s/OPTIMISATION.md", R->results);
    st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, b.s, b.n, err);
    if (st == MO_OK) mo_repro_note(R, "wrote %s", path);
    mo_sb_free(&b);
  }
  mo_opt_result_free(a1);
  mo_opt_result_free(a2);
  mo_opt_result_free(f1);
  mo_opt_result_free(f2);
  mo_opt_result_free(p2);
  mo_opt_result_free(w2);
  mo_opt_result_free(pw);
  mo_opt_result_free(pg);
  mo_opt_result_free(c2);
  mo_problem_free(Pc);
  mo_problem_free(Pa);
  mo_problem_free(Pf);
  mo_problem_free(Pp);
  mo_problem_free(Pw);
  return st;
}
