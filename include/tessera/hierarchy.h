/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the hierarchy of instances (thesis ch. 9): the HAG built from the pattern graph
 * (§9.2.1, Definition 21, Fig. 9.4), made non-overlapping by a maximum weighted independent set
 * of each node's sub-instances (Property 9, §9.3.1), costed for ray tracing (§9.3.2, C(P) with
 * the reference cost C_ref, the α-greedy) and pruned of single-instantiated patterns in reverse
 * topological order (Definition 25, Algorithm 7).
 *
 * Frames. A node is a generic object: a pattern (tessera/patterns.h) in the coordinates of its
 * reference instance, which are the input's world coordinates around that instance (the
 * reference instance is a real place in the scene). The root (node 0) is the whole scene in
 * world coordinates. An arc (parent -> child) is one sub-instance of the child placed inside the
 * parent's reference instance: the map x -> M x + t carries the child's reference instance onto
 * that sub-instance, so (M, t) is the child pattern's transform of that instance (det M = ±1,
 * mirrored when -1). A path from the root composes the maps of its arcs; Definition 20: every
 * path from the root to a node is one instance of it in the scene.
 *
 * Tiles. Every node lists the tiles of its reference instance (`tiles`, sorted; for the root all
 * tiles 0..n-1). Each of them is covered either by exactly one arc (the sub-instance holding it)
 * or is one of the node's own tiles (`own`, positions into `tiles`), which the writers draw from
 * the tile-level instancing (tessera/instancing.h: stored mesh + isometry) in the node's frame.
 * An arc's `slots[q]` gives, for the q-th tile of the child's reference instance, its position in
 * the parent's `tiles`: following slots down a path names the input tile every drawn tile stands
 * for (tsr_hierarchy_expand).
 *
 * Variants (TSR_MATCH_MESH). A node's instances may store some of their tiles as other meshes (a
 * re-meshed copy, a mirrored copy whose triangulation is not mirror-symmetric). The HAG (nodes,
 * arcs, slots, own tiles) is the same for all instances; how each own tile is drawn is a property
 * of the path: every node has n_variants >= 1 variants, variant 0 the base (every own tile its
 * reference tile, every arc drawing the child's variant 0). A variant lists, per arc, the child's
 * variant drawn through it, and the own positions it draws from another stored mesh
 * (`replaced`): tile `tile`'s stored mesh under its isometry, then x -> M x + t into the node's
 * frame. The root draws variant 0; a path's variant at a child is its parent variant's
 * arc_variants[a]. The writers define each used (node, variant) once (X3D Group DEF, glTF once
 * per copy as any node) and share every sub-node and mesh between variants; in X3D a further
 * variant is its common group (the parts it draws as variant 0 does, DEF'd once and USEd by every
 * variant with the same differing parts) plus the parts that differ. Variant 0 may itself draw an
 * own position from another instance's tile, where most of the node's instances store a mesh
 * other than the reference tile's (docs/hierarchy.md).
 *
 * Losslessness. With TSR_MATCH_MESH every drawn tile (its stored mesh under its isometry, through
 * the variant's replacement map where it has one, and the path's composed map) lands on the
 * input tile it stands for, vertex by vertex within that tile's tolerance, so the expanded
 * hierarchy reproduces the input's triangles: a drawn tile that would not is replaced in a
 * variant by the input tile's own stored mesh. With TSR_MATCH_SURFACE the surfaces must agree
 * within the tolerance (d_A), there are no replacements (one stored mesh per class), and
 * sub-instances that fail stay drawn as own tiles.
 *
 * Determinism: the result depends only on the inputs, not on thread count or device. */
#ifndef TESSERA_HIERARCHY_H
#define TESSERA_HIERARCHY_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/instancing.h"
#include "tessera/patterns.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tsr_hierarchy_arc {
  uint32_t child;           /* node index */
  uint32_t instance;        /* the child pattern's instance index this sub-instance is */
  double M[9];              /* row-major; maps the child's reference instance onto the sub-instance */
  double t[3];
  uint32_t *slots;          /* nodes[child].n_tiles entries: positions in this node's `tiles` */
} tsr_hierarchy_arc;

/* One own position a variant draws from another stored mesh (see Variants above). */
typedef struct tsr_hierarchy_replacement {
  uint32_t position;        /* the own position (into the node's `tiles`) replaced */
  uint32_t tile;            /* the tile whose stored mesh under its isometry (or in place) is drawn */
  double M[9];              /* row-major; then x -> M x + t into the node's frame (det M = +-1) */
  double t[3];
} tsr_hierarchy_replacement;

typedef struct tsr_hierarchy_variant {
  uint32_t *arc_variants;   /* n_arcs entries: the child's variant drawn through each arc */
  size_t n_replaced;
  tsr_hierarchy_replacement *replaced; /* sorted by position, each an own position */
  size_t n_paths;           /* paths from the root that draw this variant (0: not written) */
  uint32_t common;          /* variants >= 1: the group of the parts (own positions, arcs) it draws
                               as variant 0 does, shared by every variant whose other parts are the
                               same ones (< n_commons); UINT32_MAX for variant 0 */
} tsr_hierarchy_variant;

typedef struct tsr_hierarchy_node {
  int64_t pattern;          /* index into tsr_patterns.items; -1 for the root */
  size_t n_tiles;
  uint32_t *tiles;          /* the reference instance's tiles, sorted */
  size_t n_own;
  uint32_t *own;            /* positions into `tiles` drawn directly (not under any arc) */
  size_t n_arcs;
  tsr_hierarchy_arc *arcs;  /* the chosen, pairwise disjoint sub-instances (Property 9) */
  size_t n_parents;         /* arcs that point at this node (in-degree, Definition 25) */
  size_t n_paths;           /* instances of the node in the scene (paths from the root) */
  size_t level;             /* longest path from this node down to a leaf tile: 1 = only own tiles */
  double n_poly;            /* N_poly: triangles of the reference instance */
  double cost;              /* C(P) of §9.3.2 in triangle units, with C_ref per arc, plus its
                               variants beyond the first (docs/hierarchy.md) */
  size_t n_variants;        /* 0 (a hand-built node: variant 0 only) or >= 1 */
  size_t n_commons;         /* groups of parts shared between variant 0 and further variants */
  tsr_hierarchy_variant *variants; /* owned; variants[0] the base drawing, children's variant 0 */
} tsr_hierarchy_node;

typedef enum tsr_hierarchy_mis {
  TSR_HIERARCHY_ALPHA_GREEDY = 0,  /* §9.3.2: repeatedly the sub-instance of largest α */
  TSR_HIERARCHY_MWIS_GREEDY = 1,   /* §9.3.1: minimum weighted degree (Kako et al.), weight n_i - c_i */
  TSR_HIERARCHY_MWIS_EXACT = 2     /* Cliquer's weighted search up to mis.exact_max_vertices, greedy beyond */
} tsr_hierarchy_mis;

typedef struct tsr_hierarchy_options {
  double ref_cost;          /* C_ref in triangle units; <= 0: TSR_HIERARCHY_DEFAULT_REF_COST */
  tsr_hierarchy_mis selection;
  int keep_single;          /* nonzero: skip Algorithm 7 (single-instantiated patterns stay) */
  tsr_mis_options mis;      /* for TSR_HIERARCHY_MWIS_EXACT */
  int proper_only;          /* nonzero: no arc and no drawn map with det < 0 (`analyze --mirrors copy`,
                               after tsr_instancing_copy_mirrors): a pattern instance placed by an
                               improper map is not a candidate, so a mirrored copy of a group is
                               drawn as its tiles (each a proper instance of a mirrored twin) */
} tsr_hierarchy_options;

typedef struct tsr_hierarchy {
  size_t n_nodes;
  tsr_hierarchy_node *nodes;  /* node 0 is the root; parents before children (topological order) */
  double ref_cost;            /* the C_ref used */
  size_t depth;               /* root's level */
  size_t n_arcs;              /* arcs of the HAG */
  size_t n_paths;             /* tile instances drawn when every path is expanded (= input tiles) */
  size_t n_removed_single;    /* nodes removed by Algorithm 7 */
  size_t n_inexact;           /* nodes whose selection was not solved exactly */
  double cost_flat;           /* storage cost without instancing: the input's triangles */
  double cost;                /* the root's C(P) */
  double compression;         /* cost_flat / cost (Fig. 9.10) */
  double time_s;
  /* What the written files store (each node once, every own tile a reference to its tile-level
   * stored mesh, tessera/instancing.h): C_ref per arc and per own tile of every node, plus the
   * triangles of every distinct stored mesh the own tiles use. C(P) above follows the thesis
   * (an own tile costs its triangles); this counts the tile-level sharing the writers add. */
  double stored_cost;
  double stored_compression;  /* cost_flat / stored_cost */
  double variant_cost;        /* the part of `cost` beyond C(P) of §9.3.2 on the reference tiles:
                                 the further variants and the base drawings from other instances'
                                 tiles (mesh mode; 0 without them) */
  size_t n_variants;          /* used variants beyond each node's first */
  size_t n_replaced;          /* replaced own positions over the used variants */
} tsr_hierarchy;

/* C_ref when options->ref_cost <= 0: the bytes of one reference against the bytes of one stored
 * triangle in what analyze writes (X3D 4.7, glTF 6.9 to 9.8 on generated scenes; docs/hierarchy.md,
 * bench/measure_ref_cost.py). */
#define TSR_HIERARCHY_DEFAULT_REF_COST 6.0

/* Builds the hierarchy from the patterns `pats` (either method) over the tiles and their
 * instancing. Nodes: the root and the patterns flagged closed (the thesis builds its HAG from
 * the frequent closed patterns); `tiles->info` must be measured. One thread, deterministic; the
 * choices are documented in docs/hierarchy.md. n_inexact counts every node whose selection was
 * greedy (the α-greedy always is, beyond single candidates). Errors: TSR_ERR_ARGUMENT (sizes
 * differ, a pattern names a tile out of range), TSR_ERR_MEMORY. On failure *out is zeroed. */
tsr_status tsr_hierarchy_build(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                               const tsr_patterns *pats, const tsr_hierarchy_options *options, tsr_hierarchy *out,
                               tsr_error *err);

/* The replacement of own position `position` in variant `variant` of node N, or NULL when the
 * variant draws it as its reference tile (also for a node without variants, variant 0). */
const tsr_hierarchy_replacement *tsr_hierarchy_replacement_of(const tsr_hierarchy_node *N, size_t variant,
                                                               uint32_t position);

/* The child variant drawn through arc `arc` of variant `variant` of node N (0 without variants). */
uint32_t tsr_hierarchy_arc_variant(const tsr_hierarchy_node *N, size_t variant, size_t arc);

/* Whether variant `variant` of N draws own tile own[k] (tsr_hierarchy_own_differs) or arc `arc`
 * (tsr_hierarchy_arc_differs) otherwise than variant 0 does: another replacement (tile or map,
 * compared exactly) or none where variant 0 has one, another child variant. 0 for variant 0.
 * The parts that do not differ form the variant's common group (tsr_hierarchy_variant.common). */
int tsr_hierarchy_own_differs(const tsr_hierarchy_node *N, size_t variant, size_t k);
int tsr_hierarchy_arc_differs(const tsr_hierarchy_node *N, size_t variant, size_t arc);

/* ---- the walk of the hierarchy (Definition 20: every path from the root is an instance) ----
 * One drawn tile of the walk: position `position` of node `node` (own tile own[k] of it), drawn
 * on a path of `depth` arcs from the root through the node's variant `variant`. `tile` is the
 * tile whose stored mesh under its isometry is written there: nodes[node].tiles[position], or the
 * variant's replacement tile (`replacement`, NULL when none). `input` is the input tile this
 * copy stands for. M[e], t[e] (n_maps of them) are the path's composed map from that tile's world
 * placement to the drawn copy: every arc's map, then the replacement's, each as encoding e
 * writes it (unencoded where the encoding is NULL or has no `transform`). The pointers are valid
 * during the visit only. */
typedef struct tsr_hierarchy_draw {
  size_t node, variant, depth;
  uint32_t position, tile, input;
  const tsr_hierarchy_replacement *replacement;
  size_t n_maps;
  const double (*M)[9];
  const double (*t)[3];
} tsr_hierarchy_draw;

/* Returns 0 to go on, nonzero to stop the walk. */
typedef int (*tsr_hierarchy_draw_visit)(void *user, const tsr_hierarchy_draw *d);

/* Walks every root-to-node path of h depth first, own tiles then arcs in order, and calls visit
 * (may be NULL) for every drawn tile. encodings: n_encodings (<= 8) encodings, entries may be
 * NULL; n_encodings 0 gives one unencoded map. Every index is checked on the way: root tiles,
 * own positions, tiles and replacement tiles below the root's n_tiles, variants, arc children
 * (no self-arc) and slots in range, and a path no longer than the node count (a cycle). Errors:
 * TSR_ERR_ARGUMENT naming the node and the index out of range (visits made before it stand),
 * TSR_ERR_MEMORY. A visit that stops the walk is no error: TSR_OK and *stopped = 1 (stopped
 * may be NULL). A NULL or empty h visits nothing. */
tsr_status tsr_hierarchy_walk(const tsr_hierarchy *h, const tsr_encoding *const *encodings, size_t n_encodings,
                              tsr_hierarchy_draw_visit visit, void *user, int *stopped, tsr_error *err);

/* The walk without encodings, with a flat visit: own_tile is the draw's tile, M/t its map, and
 * input_tile the input tile it stands for. *count (may be NULL) gets the number of visits made
 * (those before an error or a stop included). Errors: those of tsr_hierarchy_walk. */
typedef int (*tsr_hierarchy_visit)(void *user, size_t node, uint32_t own_tile, const double M[9], const double t[3],
                                   uint32_t input_tile);
tsr_status tsr_hierarchy_expand(const tsr_hierarchy *h, tsr_hierarchy_visit visit, void *user, size_t *count,
                                tsr_error *err);

/* ---- the lossless check through the hierarchy (host/hierarchy/hierarchy_check.c) ---------- */
/* The lossless check through the hierarchy (thesis ch. 9, Definition 20): every path from the
 * root of `h` is expanded with each arc's transform as encs[e] stores it (NULL = exact), and
 * every drawn tile (a node's own tile: its stored mesh under its isometry, in place as the
 * writers write it) is compared, corner by corner, with the input tile the path stands for.
 * dev[e] gets the largest corner distance for encoding e (INFINITY when a drawn tile does not
 * reproduce its input tile's triangles one to one, same orientation, under the glTF winding
 * rule), *n_reconstructed the triangles drawn that did, *n_drawn the drawn tiles (= input tiles
 * when the hierarchy covers the scene once), and *covered (may be NULL) whether every input
 * tile was drawn exactly once. n_enc <= 8. Errors: TSR_ERR_MEMORY, TSR_ERR_ARGUMENT (a node or
 * slot index out of range, as tsr_hierarchy_walk finds it). */
tsr_status tsr_hierarchy_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                    const tsr_hierarchy *h, const tsr_encoding *const *encs, size_t n_enc, double *dev,
                                    size_t *n_reconstructed, size_t *n_drawn, int *covered, tsr_error *err);
/* The same, and per_tile (may be NULL; in->n_tiles x n_enc, caller-owned) gets the deviation of
 * the copy drawn for each input tile, per_tile[n_enc k + e]: INFINITY where no path draws it,
 * or more than one does (the hierarchy does not draw every tile exactly once). */
tsr_status tsr_hierarchy_tile_deviations(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                         const tsr_hierarchy *h, const tsr_encoding *const *encs, size_t n_enc, double *dev,
                                         double *per_tile, size_t *n_reconstructed, size_t *n_drawn, int *covered,
                                         tsr_error *err);

/* Every input tile as the expansion of `h` draws it, in the numbers of encoding `enc` (NULL =
 * exact): out[k] (in->n_tiles entries) is in->tiles[k] with the mesh of the own tile that stands
 * for k and, as M and t, the map from that stored mesh to the drawn copy: the own tile's
 * transform and every arc's, each encoded as the file writes it, composed (a tile in place
 * keeps M = I and its centroid when the path is the identity). With it an encoding reduced to
 * its `position` member measures exactly what the hierarchical file stores (the surface check
 * of --match surface). Errors: TSR_ERR_ARGUMENT (an index out of range, or an input tile not
 * drawn exactly once), TSR_ERR_MEMORY. */
tsr_status tsr_hierarchy_placements(const tsr_instancing *in, const tsr_hierarchy *h, const tsr_encoding *enc,
                                    tsr_tile_instance *out, tsr_error *err);

void tsr_hierarchy_free(tsr_hierarchy *h); /* NULL allowed; zeroes *h */

#ifdef __cplusplus
}
#endif
#endif
