/* main.c: the morpho executable (see cli/cli.h). */
#include "cli/cli.h"

int main(int argc, char **argv) { return mo_cli_main(argc, argv); }
