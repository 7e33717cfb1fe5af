/* load/curve_cache.c: the curve cache and type lookup (see load/curve_cache.h). */
#include "load/curve_cache.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/datadir.h"
#include "base/fsutil.h"

typedef struct cache_entry {
  char *path;
  mo_curve *curve;
} cache_entry;

struct mo_curve_cache {
  cache_entry *e;
  int n, cap;
  int frozen;
};

mo_curve_cache *mo_curve_cache_make(void) { return calloc(1, sizeof(mo_curve_cache)); }

void mo_curve_cache_free(mo_curve_cache *c) {
  if (!c) return;
  for (int i = 0; i < c->n; ++i) {
    free(c->e[i].path);
    mo_curve_free(c->e[i].curve);
  }
  free(c->e);
  free(c);
}

void mo_curve_cache_freeze(mo_curve_cache *c) {
  if (c) c->frozen = 1;
}

int mo_curve_cache_get(mo_curve_cache *c, const char *path, const char *name,
                       const mo_curve **out, mo_error *err) {
  for (int i = 0; i < c->n; ++i) {
    if (strcmp(c->e[i].path, path) == 0) {
      *out = c->e[i].curve;
      return MO_OK;
    }
  }
  if (c->frozen)
    return mo_fail(err, MO_ESCENE, "%s: curve not preloaded, expected every curve to be loaded before the search starts", path);
  if (c->n == c->cap) {
    int nc = c->cap ? 2 * c->cap : 8;
    cache_entry *ne = realloc(c->e, (size_t)nc * sizeof *ne);
    if (!ne) return mo_fail(err, MO_ENOMEM, "out of memory");
    c->e = ne;
    c->cap = nc;
  }
  mo_curve *curve = NULL;
  int st = mo_curve_load(path, name, &curve, err);
  if (st != MO_OK) return st;
  char *p = strdup(path);
  if (!p) {
    mo_curve_free(curve);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  c->e[c->n].path = p;
  c->e[c->n].curve = curve;
  c->n++;
  *out = curve;
  return MO_OK;
}


int mo_find_type_curve(const char *scene_dir, const char *type, char *buf, size_t len, mo_error *err) {
  char tried[3][MO_PATH_BUF + 32];
  int nt = 0;
  const char *env = getenv("MORPHO_ACTUATORS");
  char d0[MO_PATH_BUF], d2[MO_PATH_BUF + 32], share[MO_PATH_BUF];
  mo_shown_path_buf sb[3];
  if (mo_path_join(d0, sizeof d0, scene_dir, "actuators") != 0)
    return mo_fail(err, MO_ESCENE, "%s: path too long", mo_shown_path(scene_dir, &sb[0]));
  const char *dirs[3] = {d0, (env && *env) ? env : NULL, NULL};
  int have_share = 0;
  for (int i = 0; i < 3; ++i) {
    if (i == 2) { /* the installed data, looked up only now: finding it takes a dozen system calls */
      have_share = mo_data_dir(share, sizeof share) == 0;
      if (!have_share || mo_path_join(d2, sizeof d2, share, "actuators") != 0) {
        have_share = 0;
        snprintf(d2, sizeof d2, "the installed data (%s)", mo_shown_path(share, &sb[0]));
      }
      dirs[2] = have_share ? d2 : NULL;
    }
    if (!dirs[i]) continue;
    int seen = 0;
    for (int k = 0; k < nt; ++k) seen |= !strcmp(tried[k], dirs[i]);
    if (seen) continue;
    int w = snprintf(buf, len, "%s/%s.csv", dirs[i], type);
    if (w > 0 && (size_t)w < len && mo_is_file(buf)) return MO_OK;
    snprintf(tried[nt++], sizeof tried[0], "%s", dirs[i]);
  }
  if (!have_share) snprintf(tried[nt++], sizeof tried[0], "%s", d2);
  return mo_fail(err, MO_ESCENE, "no %s.csv in %s%s%s%s%s", type, mo_shown_path(tried[0], &sb[0]), nt > 1 ? ", " : "",
                 nt > 1 ? mo_shown_path(tried[1], &sb[1]) : "", nt > 2 ? ", " : "", nt > 2 ? mo_shown_path(tried[2], &sb[2]) : "");
}
