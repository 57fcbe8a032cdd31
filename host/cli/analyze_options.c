/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The one list of the options `tessera analyze` takes. analyze refuses an option that
 * is not on it, `tessera batch` forwards by it (a value travels with its option, so a value is
 * never read as an input), and `tessera analyze --list-options` prints it, so the tests run every
 * entry through analyze, batch and MPI (tests/test_batch_options.sh). Before it, batch kept a list
 * of its own that lacked --hierarchy, --ref-cost, --selection and --mapping and listed two
 * options of `patterns`. The parsers stay where the options belong (cli_common.c, cli_scene.c,
 * cmd_analyze.c); this file only says which options exist and how many words each takes. */
#include <string.h>

#include "cli.h"

static const cli_option_spec analyze_options[] = {
    {"--tolerance", "1e-5"},       {"--class-tolerance", "1e-4"}, {"--order", "6"},
    {"--digits", "7"},             {"--match", "surface"},        {"--hierarchy", "none"},
    {"--ref-cost", "10"},          {"--selection", "mwis-greedy"}, {"--keep-single", NULL},
    {"--closed-only", NULL},       {"--gpu-instancing", NULL},    {"--no-colors", NULL},
    {"--sigma", "50"},             {"--neighbour-distance", "0.01"}, {"--no-reduction", NULL},
    {"--mapping", "all-pairs"},    {"--max-transform-points", "1000000"}, {"--mirrors", "copy"},
    {"--symmetry-compression", "off"},
    /* the common options (cli_common.c) */
    {"--device", "cpu"},           {"--cl-device", "0"},          {"--no-cl-cache", NULL},
    {"--threads", "1"},            {"--weld-tolerance", "1e-7"},  {"--weld-absolute", "1e-9"},
    {"--weld-exact", NULL},        {"--loader", "native"},        {"--quiet", NULL},
    {"--verbose", NULL},
};

const cli_option_spec *cli_analyze_option(const char *name) {
  for (size_t i = 0; i < sizeof analyze_options / sizeof *analyze_options; ++i)
    if (!strcmp(name, analyze_options[i].name)) return &analyze_options[i];
  return NULL;
}

void cli_analyze_options_print(FILE *fp) {
  for (size_t i = 0; i < sizeof analyze_options / sizeof *analyze_options; ++i)
    fprintf(fp, "%s%s%s\n", analyze_options[i].name, analyze_options[i].example ? "\t" : "",
            analyze_options[i].example ? analyze_options[i].example : "");
}
