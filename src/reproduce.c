/* reproduce.c: placeholder while the engine is brought up. */
#include <stdio.h>
int mo_cmd_reproduce(int argc, char **argv);
int mo_cmd_reproduce(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "morpho reproduce: not yet\n");
  return 1;
}
