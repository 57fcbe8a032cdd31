/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The tessera command line: one sub-command per job. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

static void usage(FILE *fp) {
  fprintf(fp,
          "tessera %s — recovers tiles, symmetries and instances from a 3D polygon soup\n"
          "usage: tessera COMMAND [args]   (tessera COMMAND --help for details)\n"
          "  analyze IN -o OUTDIR       the main job: classes, groups, instanced X3D/glTF output, report.json\n"
          "  tiles IN --json OUT.json   split into tiles (edge-connected triangle sets)\n"
          "  moments IN --json OUT.json spherical-harmonic coefficients of the generalized moments\n"
          "  symmetry IN --json OUT.json the complete symmetry group of the input (and of each tile)\n"
          "  local-symmetries IN --json OUT.json  local symmetries of the scene (thesis 8.3)\n"
          "  patterns IN --json OUT.json          frequent and closed patterns (thesis 8.1-8.3)\n"
          "  hierarchy IN --json OUT.json         the hierarchy of instances (thesis ch. 9)\n"
          "  batch INPUTS... -o OUTDIR  analyze many inputs (--jobs N, resumable, MPI), batch.json + batch.csv\n"
          "  crosscheck IN [--json OUT]           every kernel stage on the OpenCL device vs the C reference\n"
          "  devices                    list OpenCL devices\n"
          "  version                    print the version\n",
          TESSERA_VERSION_STRING);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return CLI_USAGE;
  }
  const char *cmd = argv[1];
  if (!strcmp(cmd, "analyze")) return cmd_analyze(argc - 2, argv + 2);
  if (!strcmp(cmd, "tiles")) return cmd_tiles(argc - 2, argv + 2);
  if (!strcmp(cmd, "devices")) return cmd_devices(argc - 2, argv + 2);
  if (!strcmp(cmd, "moments")) return cmd_moments(argc - 2, argv + 2);
  if (!strcmp(cmd, "symmetry")) return cmd_symmetry(argc - 2, argv + 2);
  if (!strcmp(cmd, "local-symmetries")) return cmd_local_symmetries(argc - 2, argv + 2);
  if (!strcmp(cmd, "patterns")) return cmd_patterns(argc - 2, argv + 2);
  if (!strcmp(cmd, "hierarchy")) return cmd_hierarchy(argc - 2, argv + 2);
  if (!strcmp(cmd, "batch")) return cmd_batch(argc - 2, argv + 2);
  if (!strcmp(cmd, "crosscheck")) return cmd_crosscheck(argc - 2, argv + 2);
  if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
    printf("tessera %s\n", TESSERA_VERSION_STRING);
    return CLI_OK;
  }
  if (!strcmp(cmd, "help") || !strcmp(cmd, "-h") || !strcmp(cmd, "--help")) {
    usage(stdout);
    return CLI_OK;
  }
  cli_error("unknown command '%s'", cmd);
  usage(stderr);
  return CLI_USAGE;
}
