/* main.c: the morpho executable (see morpho/cli.h). */
#include "morpho/cli.h"

int main(int argc, char **argv) { return mo_cli_main(argc, argv); }
