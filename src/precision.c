/* precision.c: work-precision charts; the implementation follows. */
#include "morpho/precision.h"

#include <stdio.h>

int mo_cmd_precision(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "morpho bench precision: not yet\n");
  return 1;
}
