/* engine/steppers/method.c: the method registry (see engine/steppers/method.h). */
#include "engine/steppers/method.h"

#include <string.h>

typedef struct info {
  const char *name, *family, *desc;
  int adaptive;
  int implicit;
} info;

static const info methods[] = {
#define MO_METHOD_INFO(id, name, family, adaptive, implicit, desc) {name, #family, desc, adaptive, implicit},
    MO_METHOD_LIST(MO_METHOD_INFO)
#undef MO_METHOD_INFO
};

const char *mo_method_name(int m) { return m >= 0 && m < MO_METHOD_COUNT ? methods[m].name : "?"; }

const char *mo_method_description(int m) {
  return m >= 0 && m < MO_METHOD_COUNT ? methods[m].desc : "?";
}

const char *mo_method_family(int m) { return m >= 0 && m < MO_METHOD_COUNT ? methods[m].family : "?"; }

int mo_method_adaptive(int m) { return m >= 0 && m < MO_METHOD_COUNT && methods[m].adaptive; }

int mo_method_implicit(int m) { return m >= 0 && m < MO_METHOD_COUNT && methods[m].implicit; }

static const char *const method_names[MO_METHOD_COUNT + 1] = {
#define MO_METHOD_NAME(id, name, family, adaptive, implicit, desc) name,
    MO_METHOD_LIST(MO_METHOD_NAME) NULL
#undef MO_METHOD_NAME
};

static const char method_name_text[] =
#define MO_METHOD_TEXT(id, name, family, adaptive, implicit, desc) ", " name
    MO_METHOD_LIST(MO_METHOD_TEXT)
#undef MO_METHOD_TEXT
    ;

static const char *const setting_names[MO_METHOD_COUNT + 2] = {
#define MO_METHOD_SETTING(id, name, family, adaptive, implicit, desc) name,
    "auto", MO_METHOD_LIST(MO_METHOD_SETTING) NULL
#undef MO_METHOD_SETTING
};

const char *const *mo_method_name_list(void) { return method_names; }

const char *const *mo_method_setting_list(void) { return setting_names; }

const char *mo_method_names(void) { return method_name_text + 2; }

int mo_method_parse(const char *name) {
  for (int i = 0; i < MO_METHOD_COUNT; ++i)
    if (strcmp(methods[i].name, name) == 0) return i;
  return -1;
}
