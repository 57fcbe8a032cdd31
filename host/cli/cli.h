/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Shared pieces of the tessera command line (internal). */
#ifndef TSR_CLI_H
#define TSR_CLI_H

#include <stdio.h>

#include "json_out.h"
#include "tessera/tessera.h"
#include "tessera/scene.h"

/* Options most commands accept. */
typedef struct cli_options {
  const char *input;
  tsr_device_options device;
  tsr_weld_options weld;
  tsr_load_options load;
  int quiet, verbose;
} cli_options;

/* Exit codes: 0 success, 1 failure on the input or while processing, 2 usage error. */
enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2 };

/* Tries to consume argv[*i] (and its value) as a common option. Returns 1 when consumed,
 * 0 when the option is not a common one, -1 after printing a usage error. */
int cli_common_option(int argc, char **argv, int *i, cli_options *o);
/* The help text for the common options. */
extern const char *const cli_common_help;

void cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Any argument no option of command `cmd` took: an unknown option (error and usage), the input
 * file when none is set yet, or a second input (error). CLI_OK when it became o->input,
 * CLI_USAGE after printing the error. */
int cli_positional(const char *cmd, const char *a, cli_options *o, void (*usage)(FILE *));
/* The value of --order: an even moment order 2..2*TSR_MOMENT_MAX_P into *order, or CLI_USAGE
 * after printing the error. */
int cli_moment_order(const char *s, int *order);
/* Keeps freed memory in the process for reuse by later arrays (see cli_common.c). */
void cli_memory_keep(void);
/* Gives the kept memory back and returns to glibc's default policy. */
void cli_memory_release(void);
/* a tsr_analyze_options.on_stage that ends cli_memory_keep once the tiles are built */
void cli_release_after_tiles(tsr_pipeline_stage stage, const char *what, void *user);
int cli_fail(const tsr_error *e); /* prints "tessera: <message>", returns CLI_FAIL */

/* Loads o->input into soup; prints progress when verbose. */
int cli_load(const cli_options *o, tsr_soup *soup, double *seconds);
/* Opens the device the options ask for. */
int cli_open_device(const cli_options *o, tsr_device **dev);
/* Prints to stderr when verbose. */
void cli_verbose(const cli_options *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Opens the top-level JSON object of an output file: format, format_version 1, tessera_version. */
void cli_json_begin(tsr_json *j, FILE *fp, int pretty_depth, const char *format);
/* Writes "files", "triangles", "vertices", "meshes" of the loaded input into the open object. */
void cli_json_input_summary(tsr_json *j, const tsr_soup *soup);

int cmd_tiles(int argc, char **argv);
int cmd_devices(int argc, char **argv);
int cmd_moments(int argc, char **argv);
int cmd_symmetry(int argc, char **argv);
int cmd_analyze(int argc, char **argv);
/* --neighbour-distance D, --sigma S, --tolerance T and --no-reduction of the scene-level
 * commands into lo and io: 1 when argv[*i] was one of them (*i then points at its last word), 0
 * when it is none, -1 after printing the error of a bad value (a usage error). */
int cli_scene_option(int argc, char **argv, int *i, tsr_local_symmetry_options *lo, tsr_instancing_options *io);
/* Loads o->input into *soup and runs tsr_analyze on it with *ao, its weld options replaced by
 * o->weld and its on_stage by cli_release_after_tiles (freed memory kept for reuse while the tiles
 * are built, cli_memory_keep). *a is zeroed first; *load_s (may be NULL) gets the load's wall
 * time. *soup and *a are the caller's to free (tsr_soup_free, tsr_analysis_free), also on
 * failure. Returns CLI_OK, or CLI_FAIL after printing the failing stage's error. */
int cli_analysis(const cli_options *o, tsr_device *dev, const tsr_analyze_options *ao, tsr_soup *soup, tsr_analysis *a,
                 double *load_s);
/* The chain the scene commands run (crosscheck, local-symmetries, patterns, hierarchy) through
 * `last`, for cli_analysis: moments up to order 8, the instancing options io (the tolerance
 * rule is applied by tsr_analyze) and the local-symmetry options lo (may be NULL: the defaults),
 * both with the threads of o->device, no symmetry compression (nothing they write reads it).
 * The patterns and hierarchy options are left at their defaults for the caller to set. */
tsr_analyze_options cli_scene_chain(const cli_options *o, tsr_pipeline_stage last, const tsr_instancing_options *io,
                                    const tsr_local_symmetry_options *lo);
/* --ref-cost C, --selection alpha|mwis-greedy|mwis-exact and --keep-single of analyze and
 * hierarchy into ho; same return convention as cli_scene_option. */
struct tsr_hierarchy_options;
int cli_hierarchy_option(int argc, char **argv, int *i, struct tsr_hierarchy_options *ho);
/* One option of `tessera analyze` (analyze_options.c): its name and a valid example value, NULL
 * for an option without a value. */
typedef struct cli_option_spec {
  const char *name;
  const char *example;
} cli_option_spec;
/* The entry of option `name` (e.g. "--match"), or NULL when analyze has no such option. -o,
 * --output, -h, --help and --list-options are not on the list: batch takes -o itself. */
const cli_option_spec *cli_analyze_option(const char *name);
/* The list, one option a line: NAME, or NAME TAB EXAMPLE when it takes a value. */
void cli_analyze_options_print(FILE *fp);
int cmd_local_symmetries(int argc, char **argv);
int cmd_patterns(int argc, char **argv);
int cmd_hierarchy(int argc, char **argv);
int cmd_batch(int argc, char **argv); /* host/cli/cmd_batch.c */
int cmd_crosscheck(int argc, char **argv);

#endif
