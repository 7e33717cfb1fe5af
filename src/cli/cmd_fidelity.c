/* cli/cmd_fidelity.c: `morpho fidelity` (see cli/cli.h). */
#include <stdio.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "load/scene.h"
#include "report/summary.h"
#include "run/fidelity.h"

static void print_ladder(const mo_spec *spec, const mo_fidelity *F) {
  printf("%s: model-fidelity ladder\n", spec->name);
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) {
    const mo_level_result *L = &F->lv[lv];
    char name[64];
    snprintf(name, sizeof name, "%d %s", lv, mo_fidelity_level_name(lv));
    if (!L->ok) {
      printf("  level %-30s not available: %s\n", name, L->msg);
      continue;
    }
    printf("  level %-30s %2d cycles, %7ld steps, %8.2f ms", name, L->cycles, L->steps, L->wall_s * 1e3);
    if (lv > 0 && F->lv[lv - 1].ok) printf(", change from level %d: %.3g", lv - 1, mo_fidelity_diff(L, &F->lv[lv - 1]));
    printf("\n");
    for (int k = 0; k < L->nmetric; ++k) printf("      %-24s %.6g\n", L->metric_name[k], L->metric[k]);
    for (int e = 0; e < L->nedge; ++e) printf("      Re_max(%s) %.4g\n", L->edge_id[e], L->re_max[e]);
  }
  printf("  chosen: level %d (%s)\n", F->chosen, F->why);
}

static void print_auto(const mo_fid_auto *A, const mo_fidelity *F) {
  printf("%s\n", "  \"model\": \"auto\" from indicators:");
  if (A->ndyn > 0) {
    printf("    %-13s change from level 0 to level 1 (screened) %.3g%s\n", "quasi_static", A->qs_change,
           A->fires[0] ? "  FIRES" : "");
    for (int e = 0; e < A->nedge; ++e)
      printf("    %-13s %s (%s): Re_max %.4g (law valid to %.4g), friction ratio %.3g, predicted change %.3g%s\n",
             "regime", A->edge[e].id, A->edge[e].law, A->edge[e].re_max, A->edge[e].re_valid, A->edge[e].ratio,
             A->edge[e].predicted, A->edge[e].predicted > A->tol ? "  FIRES" : "");
    for (int g = 0; g < A->ngas; ++g)
      printf("    %-13s %s: gas %.3g ml, swing %.4g kPa, stroke %.3g ml: compliance ratio %.3g, predicted change %.3g%s\n",
             "gas", A->gas[g].id, A->gas[g].gas_volume * 1e6, A->gas[g].swing * 1e-3, A->gas[g].stroke * 1e6,
             A->gas[g].ratio, A->gas[g].predicted, A->gas[g].predicted > A->tol ? "  FIRES" : "");
  }
  printf("    levels run:");
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv)
    if (A->accuracy[lv]) printf(" %d (%s, %.2f ms)", lv, A->accuracy[lv] == 2 ? "full" : "screening", A->lv[lv].wall_s * 1e3);
  printf("\n    chosen: level %d (%s); the ladder chose %d%s\n", A->chosen, A->why, F->chosen,
         A->chosen == F->chosen ? "" : "  DIFFERENT");
}

static json_t *level_json(const mo_fidelity *F, int lv) {
  const mo_level_result *L = &F->lv[lv];
  json_t *j = json_object();
  mo_json_put(j, "level", json_integer(lv));
  mo_json_put(j, "name", json_string(mo_fidelity_level_name(lv)));
  mo_json_put(j, "ok", json_boolean(L->ok));
  if (!L->ok) {
    mo_json_put(j, "reason", json_string(L->msg));
    return j;
  }
  mo_level_json_add(L, j);
  if (lv > 0 && F->lv[lv - 1].ok)
    mo_json_put(j, "change_from_level_below", mo_json_num(mo_fidelity_diff(L, &F->lv[lv - 1])));
  json_t *re = json_object();
  for (int e = 0; e < L->nedge; ++e) mo_json_put(re, L->edge_id[e], mo_json_num(L->re_max[e]));
  mo_json_put(j, "reynolds_max", re);
  return j;
}

static json_t *ladder_json(const mo_spec *spec, const mo_fidelity *F, const mo_fid_auto *A) {
  json_t *o = json_object();
  mo_json_put(o, "scene", json_string(spec->name));
  mo_json_put(o, "tolerance", json_real(F->tol));
  mo_json_put(o, "chosen_level", json_integer(F->chosen));
  mo_json_put(o, "reason", json_string(F->why));
  json_t *ls = json_array();
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) mo_json_push(ls, level_json(F, lv));
  mo_json_put(o, "levels", ls);
  mo_json_put(o, "auto", mo_fid_auto_json(A));
  return o;
}

int mo_cmd_fidelity(int argc, char **argv) {
  const char *scene = NULL, *out = NULL;
  double tol = 0.0;
  const mo_opt opts[] = {
      {"--tol", MO_OPT_POSITIVE, &tol, "X", "relative tolerance of the choice (default: simulate.model_tol, else 0.01)", 0, 0,
       NULL, NULL},
      {"--out", MO_OPT_STRING, &out, "DIR", "write fidelity.json there (default results/<scene name>/)", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"fidelity", "SCENE.json", 1, &scene,
                          "Run the model-fidelity ladder (levels 0-3, see the README) on a scene and\n"
                          "report, per level, the headline metrics, their change from the level\n"
                          "below, the cost and each restrictor's largest Reynolds number; then the\n"
                          "cheapest level that agrees with every more detailed one within --tol;\n"
                          "then the choice of \"model\": \"auto\" from its cheap indicators.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  mo_scene *sc = NULL;
  mo_spec *spec = NULL;
  mo_fidelity F;
  mo_fid_auto A;
  st = mo_scene_load(scene, &sc, &err);
  char dir[4096], path[4200];
  if (st == MO_OK) st = mo_scene_spec(sc, &spec, &err);
  if (st == MO_OK) st = mo_args_out_dir(out, spec->name, dir, sizeof dir, &err);
  if (st == MO_OK) st = mo_fidelity_run(spec, tol > 0.0 ? tol : spec->sim.auto_tol, &F, &err);
  if (st == MO_OK) st = mo_fidelity_auto(spec, NULL, tol > 0.0 ? tol : spec->sim.auto_tol, NULL, &A, NULL, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    mo_scene_free(sc);
    return mo_cli_exit_code(st);
  }
  print_ladder(spec, &F);
  print_auto(&A, &F);
  long since = mo_json_failures();
  json_t *o = ladder_json(spec, &F, &A);
  st = mo_mkdirs(dir, &err);
  if (st == MO_OK && mo_path_join(path, sizeof path, dir, "fidelity.json") != 0) st = mo_fail(&err, MO_EIO, "%s: path too long", dir);
  if (st == MO_OK) st = mo_write_json(path, o, since, &err);
  json_decref(o);
  if (st == MO_OK) printf("  wrote %s\n", path);
  else fprintf(stderr, "morpho fidelity: %s\n", err.msg);
  mo_scene_free(sc);
  return st == MO_OK ? 0 : 1;
}
