/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — report.html: one self-contained page (no network at view time) that shows the result
 * of `tessera analyze` (docs/report.md):
 *   - the scene in a WebGL view (three.js embedded inline at build time, an orbit camera of our
 *     own), coloured by congruence class, stored mesh, pattern, hierarchy level or mirroring (a
 *     switch), mirrored instances marked by a wireframe; clicking a tile (raycast) shows its class,
 *     its symmetry group (Schoenflies name, order, every element, drawn as axes and planes), its
 *     instances and the patterns it belongs to;
 *   - the HAG's SVG inline when given, the stage timings and the compression figures as inline
 *     SVG bar charts, the tolerances and the command line.
 * The data is embedded as JSON (<script type="application/json" id="tessera-data">); the geometry
 * as base64 little-endian arrays, once per stored mesh (float32 positions, uint16 or uint32
 * indices) plus one float32 transform per tile (instanced drawing: the page grows with the stored
 * triangles, not the input's).
 *
 * Large scenes: when the input holds more than `box_threshold` triangles (0: the default
 * TSR_REPORT_BOX_THRESHOLD), the view draws one box per tile (the stored mesh's bounds under
 * the tile's transform) and the real meshes only of the tiles nearest the camera, nearest first,
 * up to box_threshold triangles; the set follows the camera, so zooming in shows the meshes.
 *
 * When the build found no three.min.js (tsr_report_html_has_3d() == 0), the page is written
 * without the 3D view and says so; everything else is the same. */
#ifndef TESSERA_REPORT_HTML_H
#define TESSERA_REPORT_HTML_H

#include <stddef.h>

#include "tessera/hierarchy.h"
#include "tessera/instancing.h"
#include "tessera/patterns.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TSR_REPORT_BOX_THRESHOLD ((size_t)2000000)

typedef struct tsr_report_timing {
  const char *name;       /* stage name, e.g. "moments" */
  double seconds;
} tsr_report_timing;

typedef struct tsr_report_compression {
  const char *name;       /* e.g. "triangles", "X3D bytes" */
  double flat;            /* without instancing */
  double instanced;       /* with; the ratio shown is flat / instanced */
} tsr_report_compression;

typedef struct tsr_report_tolerance {
  const char *name;       /* e.g. "ε (relative to each tile's diagonal)" */
  double value;
} tsr_report_tolerance;

typedef struct tsr_report_html_input {
  const char *title;                 /* shown as the page title (the input file); NULL: "tessera report" */
  const tsr_soup *soup;              /* required */
  const tsr_tiles *tiles;            /* required, measured (tiles->info) */
  const tsr_instancing *instancing;  /* required, computed on these tiles */
  const tsr_patterns *patterns;      /* optional (NULL): no pattern colouring or list */
  const tsr_hierarchy *hierarchy;    /* optional (NULL): no hierarchy-level colouring */
  const char *hierarchy_svg;         /* optional: the HAG drawn as SVG, inlined as given */
  const tsr_report_timing *timings;  /* n_timings pairs, charted in this order */
  size_t n_timings;
  const tsr_report_compression *compression;
  size_t n_compression;
  const tsr_report_tolerance *tolerances;
  size_t n_tolerances;
  const char *command_line;          /* argv joined (tsr_report_command_line); NULL: not shown */
  const char *check;                 /* e.g. "lossless: max deviation 1e-12 <= 3e-6"; NULL: not shown */
  size_t box_threshold;              /* 0: TSR_REPORT_BOX_THRESHOLD */
} tsr_report_html_input;

/* Writes report.html to `path` atomically (a temporary file renamed into place, nothing left
 * behind on failure). Caps, so that a scene with many patterns stays viewable: at most 4096
 * patterns and 4 M pattern tile entries are embedded (the page says how many were left out).
 * Errors: TSR_ERR_ARGUMENT (a required member NULL, or instancing/tiles sizes that differ; a
 * pattern or hierarchy naming a tile out of range), TSR_ERR_MEMORY, TSR_ERR_IO (the message
 * names the file). */
tsr_status tsr_write_report_html(const char *path, const tsr_report_html_input *in, tsr_error *err);

/* Whether this build embeds three.js (the 3D view): 1 or 0. */
int tsr_report_html_has_3d(void);

/* "prefix arg1 arg2 ..." with every argument quoted for a POSIX shell when it needs it;
 * malloc'ed (free it), NULL when out of memory. */
char *tsr_report_command_line(const char *prefix, int argc, char *const *argv);

#ifdef __cplusplus
}
#endif
#endif
