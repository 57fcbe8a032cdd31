/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — writing the hierarchy of instances (tessera/hierarchy.h): hierarchy.json
 * (docs/schema/hierarchy.schema.json), the HAG as Graphviz dot, and its SVG drawing by
 * Debian's `dot`. Every file is written to a temporary file and renamed (all or nothing). */
#ifndef TESSERA_HIERARCHY_IO_H
#define TESSERA_HIERARCHY_IO_H

#include "tessera/hierarchy.h"
#include "tessera/patterns.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* hierarchy.json: the figures (depth, nodes, arcs, references, costs, compression, C_ref, time),
 * one entry per node (pattern id or null for the root, tiles, own tiles, n_poly, cost, level,
 * parents, paths; with `with_tiles` nonzero also the reference tiles) and its arcs (child,
 * the child pattern's instance, the 3x4 transform [[r00,r01,r02,tx],...], slots with
 * `with_tiles`). `pats` (may be NULL) adds each node's pattern frequency and instance count;
 * `input` (may be NULL) is recorded. Errors: TSR_ERR_IO (naming the path), TSR_ERR_ARGUMENT. */
tsr_status tsr_hierarchy_write_json(const char *path, const tsr_hierarchy *h, const tsr_patterns *pats,
                                    const char *input, int with_tiles, tsr_error *err);

/* The HAG in Graphviz dot: one box per node labelled with its pattern id (or "scene"), tiles,
 * instances in the scene (paths) and cost; one edge per (parent, child) labelled with the
 * number of arcs between them (references). Errors: TSR_ERR_IO, TSR_ERR_ARGUMENT. */
tsr_status tsr_hierarchy_write_dot(const char *path, const tsr_hierarchy *h, tsr_error *err);

/* Renders dot_path to svg_path with `dot -Tsvg` (found on PATH, run without a shell), into a
 * temporary file renamed on success. Errors: TSR_ERR_UNSUPPORTED when `dot` cannot be run
 * (Graphviz missing: the message says to install the Debian package graphviz), TSR_ERR_IO
 * when it fails (its exit status) or the file cannot be written. */
tsr_status tsr_hierarchy_render_svg(const char *dot_path, const char *svg_path, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
