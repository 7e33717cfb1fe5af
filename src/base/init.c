/* base/init.c: one-time process set-up (see morpho/init.h). */
#include "morpho/init.h"

#include <gsl/gsl_errno.h>
#include <pthread.h>

#include "morpho/status.h"

static pthread_once_t init_once = PTHREAD_ONCE_INIT;

static void init_process(void) { gsl_set_error_handler_off(); }

int mo_init(void) {
  pthread_once(&init_once, init_process);
  return MO_OK;
}
