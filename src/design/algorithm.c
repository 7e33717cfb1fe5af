/* design/algorithm.c: the algorithm registry (see design/algorithm.h). */
#include "design/algorithm.h"

#include <stdio.h>
#include <string.h>

static const mo_algorithm algorithms[MO_ALGORITHM_COUNT] = {
#define MO_ALGORITHM_INFO(name, id, global, cons, mindim) {#name, id, global, cons, mindim},
    MO_ALGORITHM_LIST(MO_ALGORITHM_INFO)
#undef MO_ALGORITHM_INFO
};

static const char *const algorithm_names[MO_ALGORITHM_COUNT + 1] = {
#define MO_ALGORITHM_NAME(name, id, global, cons, mindim) #name,
    MO_ALGORITHM_LIST(MO_ALGORITHM_NAME) NULL
#undef MO_ALGORITHM_NAME
};

static const char all_names[] =
#define MO_ALGORITHM_TEXT(name, id, global, cons, mindim) ", " #name
    MO_ALGORITHM_LIST(MO_ALGORITHM_TEXT)
#undef MO_ALGORITHM_TEXT
    ;

/* the local ones, selected at compile time by the list's "global" column */
#define MO_IF_LOCAL_0(text) text
#define MO_IF_LOCAL_1(text)
#define MO_ALGORITHM_LOCAL(name, id, global, cons, mindim) MO_IF_LOCAL_##global(", " #name)
static const char local_names[] = MO_ALGORITHM_LIST(MO_ALGORITHM_LOCAL);
#undef MO_ALGORITHM_LOCAL

int mo_algorithm_parse(const char *name) {
  if (!name) return -1;
  if (!strncmp(name, "NLOPT_", 6)) name += 6;
  for (int i = 0; i < MO_ALGORITHM_COUNT; ++i)
    if (!strcmp(algorithms[i].name, name)) return i;
  return -1;
}

const mo_algorithm *mo_algorithm_get(int id) { return id >= 0 && id < MO_ALGORITHM_COUNT ? &algorithms[id] : NULL; }

const char *mo_algorithm_names(int local_only) { return (local_only ? local_names : all_names) + 2; }

const char *const *mo_algorithm_name_list(void) { return algorithm_names; }

int mo_algorithm_unfit(int id, int ncont, int ncons, char *why, size_t n) {
  const mo_algorithm *a = mo_algorithm_get(id);
  if (!a) {
    snprintf(why, n, "unknown algorithm, expected one of %s", mo_algorithm_names(0));
    return -1;
  }
  if (ncont > 0 && ncont < a->min_dim) {
    snprintf(why, n, "%s needs at least %d continuous variables (the search has %d), expected LN_SBPLX or LN_COBYLA", a->name,
             a->min_dim, ncont);
    return -1;
  }
  if (ncons > 0 && id == MO_ALG_GN_MLSL_LDS) {
    snprintf(why, n, "%s does not take constraints (the search has %d), expected LN_COBYLA, GN_ISRES or another algorithm "
             "(run in AUGLAG)", a->name, ncons);
    return -1;
  }
  return 0;
}
