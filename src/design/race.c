/* design/race.c: racing over combinations and the multistart stopping rule (see design/race.h). */
#include "design/race.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int mo_race_make(mo_race *r, int ncomb, int fixed_starts) {
  memset(r, 0, sizeof *r);
  r->ncomb = ncomb;
  r->fixed = fixed_starts > 0;
  r->fixed_starts = fixed_starts;
  r->c = calloc((size_t)(ncomb > 0 ? ncomb : 1), sizeof *r->c);
  if (!r->c) return -1;
  for (int i = 0; i < ncomb; ++i) r->c[i].best = INFINITY;
  return 0;
}

void mo_race_free(mo_race *r) {
  if (!r || !r->c) return;
  for (int i = 0; i < r->ncomb; ++i) free(r->c[i].basin);
  free(r->c);
  r->c = NULL;
}

static double ftol(double key) { return MO_BASIN_FTOL_REL * fmax(fabs(key), MO_RACE_F_FLOOR); }

int mo_race_add(mo_race *r, int comb, double key) {
  mo_race_comb *c = &r->c[comb];
  c->starts++;
  if (key < c->best) c->best = key;
  for (int b = 0; b < c->nbasin; ++b)
    if (fabs(c->basin[b] - key) <= ftol(key)) return 0;
  if (c->nbasin == c->bcap) {
    int nc = c->bcap ? 2 * c->bcap : 8;
    double *nb = realloc(c->basin, (size_t)nc * sizeof *nb);
    if (!nb) return -1;
    c->basin = nb;
    c->bcap = nc;
  }
  c->basin[c->nbasin++] = key;
  return 0;
}

double mo_race_unfound_volume(int n, int w) {
  if (n < 2) return 1.0;
  return (double)w * (w + 1) / ((double)n * (n - 1));
}

const char *mo_race_state_name(mo_race_state s) {
  static const char *const names[] = {
#define MO_RACE_STATE_NAME(id, name) name,
      MO_RACE_STATE_LIST(MO_RACE_STATE_NAME)
#undef MO_RACE_STATE_NAME
  };
  return names[s];
}

double mo_race_key(double f, double violation, double feasibility_tol, double penalty) {
  return violation <= feasibility_tol ? f : 2.0 * penalty + violation;
}

/* Contenders (not dropped), best first; ties by combination number. */
static int rank_contenders(const mo_race *r, int *order) {
  int n = 0;
  for (int i = 0; i < r->ncomb; ++i) {
    if (r->c[i].state == MO_RACE_DROPPED) continue;
    int j = n++;
    while (j > 0 && r->c[order[j - 1]].best > r->c[i].best) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = i;
  }
  return n;
}

/* Drop the contenders in the last fraction of the ranking that have
 * had enough starts and are not close to the leader. */
static void drop_behind(mo_race *r, const int *order, int n) {
  if (n < 2) return;
  double lead = r->c[order[0]].best;
  double close = MO_RACE_CLOSE_REL * fmax(fabs(lead), MO_RACE_F_FLOOR);
  int ndrop = (int)floor(MO_RACE_DROP_FRACTION * n + 1e-9);
  int keep = n - (ndrop > 1 ? ndrop : 1);
  for (int i = keep; i < n; ++i) {
    mo_race_comb *c = &r->c[order[i]];
    if (c->starts < MO_RACE_MIN_EVIDENCE || c->best - lead <= close) continue;
    c->state = MO_RACE_DROPPED;
    c->round_out = r->rounds;
  }
}

/* The stopping rule on each contender still searching. */
static void settle(mo_race *r) {
  for (int i = 0; i < r->ncomb; ++i) {
    mo_race_comb *c = &r->c[i];
    if (c->state != MO_RACE_ALIVE) continue;
    if (mo_race_unfound_volume(c->starts, c->nbasin) <= MO_RACE_UNFOUND_VOLUME) {
      c->state = MO_RACE_SETTLED;
      c->round_out = r->rounds;
    }
  }
}

int mo_race_next(mo_race *r, int *plan) {
  int total = 0;
  for (int i = 0; i < r->ncomb; ++i) plan[i] = 0;
  if (r->fixed) {
    if (r->rounds == 0)
      for (int i = 0; i < r->ncomb; ++i) total += plan[i] = r->fixed_starts;
    r->rounds++;
    return total;
  }
  if (r->rounds > 0) {
    int *order = malloc((size_t)r->ncomb * sizeof *order);
    if (!order) return 0;
    int n = rank_contenders(r, order);
    drop_behind(r, order, n);
    free(order);
    settle(r);
  }
  int per = r->rounds == 0 ? MO_RACE_FIRST_STARTS : MO_RACE_ROUND_STARTS;
  for (int i = 0; i < r->ncomb; ++i)
    if (r->c[i].state == MO_RACE_ALIVE) total += plan[i] = per;
  r->rounds++;
  return total;
}
