/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the scene level of the thesis (ch. 8): the neighbourhood graph G_N (§8.1), the
 * reduction of the mappings by edge labels (§8.3.5), the transformation space Γ = R³ × RP³
 * (§8.3.2–8.3.3) and the local symmetries of the scene (§8.3.4, Property 7).
 *
 * Files (host/local/):
 *   neighbour_graph.c   G_N: one vertex per tile coloured by its verified congruence class,
 *                       an edge where two tiles' surfaces come closer than δ (exact
 *                       triangle–triangle distances, pruned by a BVH over the tiles' boxes and
 *                       per-tile triangle BVHs)
 *   edge_labels.c       a label per edge (the congruence class of the two-tile object), edges
 *                       of rare labels dropped, connected components CC_i
 *   transform_space.c   every isometry between retained pairs of congruent tiles as a point of
 *                       Γ⁺ or Γ⁻ (Algorithm 3, forward and reverse); continuous tiles kept
 *                       analytic
 *   local_symmetries.c  the whole stage: mean shift (tessera/meanshift.h) over Γ±, clusters with
 *                       at least min_pairs supporting tile pairs, continuous tiles joined (§8.3.4)
 *
 * Conventions: matrices are 3x3 row-major; a map is x ↦ R x + t in the input's coordinates;
 * tile indices are those of tessera/tiles.h. Every result is a pure function of the input and
 * the options (thread count and device do not change it). */
#ifndef TESSERA_SCENE_H
#define TESSERA_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/instancing.h"
#include "tessera/meanshift.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- exact distances between segments and triangles ------------------------------------ */

/* Exact distance between the closed segments p0p1 and q0q1 (either may be a point). cp, cq
 * (may be NULL) receive a closest pair. Clamped parametric solution (Ericson §5.1.9) with the
 * parallel case handled by the end-point distances. */
double tsr_segment_segment_distance(const double p0[3], const double p1[3], const double q0[3], const double q1[3],
                                    double cp[3], double cq[3]);

/* Exact distance between the closed triangles a[0..8] and b[0..8] (corners a0 a1 a2 as 9
 * doubles; zero-area triangles are the segments or points they span). 0 when they intersect;
 * otherwise the minimum of the 6 vertex–triangle and 9 edge–edge distances (the closest pair of
 * two disjoint triangles always involves a corner or two edges). cp, cq (may be NULL) receive a
 * closest pair (equal when they intersect). */
double tsr_triangle_triangle_distance(const double a[9], const double b[9], double cp[3], double cq[3]);

/* ---- the neighbourhood graph G_N (§8.1) -------------------------------------------------- */

typedef struct tsr_neighbour_graph {
  size_t n_tiles;
  uint32_t *colour;          /* n_tiles: the verified congruence class of each tile (a copy) */
  size_t n_edges;
  uint32_t (*edges)[2];      /* n_edges pairs (a, b), a < b, sorted by (a, b) */
  double delta;              /* the absolute distance threshold used */
  size_t n_candidate_pairs;  /* tile pairs whose δ-enlarged boxes overlap */
  size_t n_triangle_tests;   /* exact triangle–triangle distances computed */
  double time_s;
} tsr_neighbour_graph;

/* G_N of the tiles: edge (a, b) when some triangle of a and some triangle of b are closer
 * than or at `delta` (absolute, >= 0; degenerate triangles count as the segments or points
 * they span). colour: n_tiles class ids (copied; NULL = all 0). threads 0 = all cores.
 * Candidate tile pairs come from a BVH over the tiles' boxes enlarged by delta; each pair is
 * decided by a dual traversal of the two tiles' triangle BVHs (tessera/distance.h), pruned by
 * box distance, stopping at the first triangle pair within delta. On failure *out is zeroed.
 * Errors: TSR_ERR_ARGUMENT (negative or non-finite delta), TSR_ERR_MEMORY, and those of
 * tsr_bvh_build. */
tsr_status tsr_neighbour_graph_build(const tsr_soup *soup, const tsr_tiles *tiles, const uint32_t *colour, double delta,
                                     int threads, tsr_neighbour_graph *out, tsr_error *err);
/* The same graph by brute force over every pair of tiles and every pair of their triangles
 * (quadratic; the reference of the tests). */
tsr_status tsr_neighbour_graph_brute_force(const tsr_soup *soup, const tsr_tiles *tiles, const uint32_t *colour,
                                           double delta, tsr_neighbour_graph *out, tsr_error *err);
void tsr_neighbour_graph_free(tsr_neighbour_graph *g);

/* ---- edge labels, the reduced graph and its components (§8.3.5) -------------------------- */

typedef struct tsr_edge_labels {
  size_t n_edges;
  uint32_t *label;           /* n_edges: label of each edge of the graph */
  size_t n_labels;
  uint32_t *label_count;     /* n_labels: edges carrying each label */
  uint8_t *kept;             /* n_edges: 1 when the edge's label occurs at least sigma times */
  size_t n_kept;
  uint32_t *component;       /* n_tiles: CC index of each tile in the reduced graph, numbered by
                                their lowest tile (CC_0 holds tile 0) */
  size_t n_components;
  size_t n_pose_tests;       /* pose comparisons made (over group elements) */
  double time_s;
} tsr_edge_labels;

typedef struct tsr_edge_label_options {
  int sigma;                 /* frequency threshold σ; 0 = 2 */
  double pose_tolerance;     /* two poses are equal when both their translation and their
                                rotation (times the tile radius) differ by at most this many
                                times (τ_a + τ_b)(1 + |d| / r_a), τ the tiles' tolerances; 0 = 4
                                (a label that merges poses only keeps more edges; one
                                that splits a pose could drop edges the patterns need) */
  size_t max_group_products; /* above |G_a| |G_b| products the label keeps the invariants only;
                                0 = 4096 */
} tsr_edge_label_options;

/* Labels every edge of g: two edges get one label iff their two-tile objects are congruent:
 * the unordered pair of classes and the pose of one tile in the canonical frame of the other
 * (the class map from the representative, tessera/instancing.h), compared up to the groups of
 * both tiles within the tolerance. Tiles with continuous groups (and products of groups above
 * max_group_products) are compared by invariants only (centroid distance, angles of the axes
 * with the centroid offset and with each other): a necessary condition, so such labels may
 * merge poses that differ, which only keeps more edges. Then the edges of labels that occur
 * fewer than σ times are dropped and the connected components of what remains are numbered.
 * Errors: TSR_ERR_ARGUMENT (sizes differ), TSR_ERR_MEMORY. */
tsr_status tsr_edge_labels_compute(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                   const tsr_edge_label_options *options, tsr_edge_labels *out, tsr_error *err);
void tsr_edge_labels_free(tsr_edge_labels *l);

/* ---- congruence classes of the components (reference mapping) --------------------------- */

/* The components CC_i of the reduced graph grouped by congruence (host/local/reference_components.c):
 * two components are in one class when an isometry S (proper or mirrored) carries every tile of
 * the lowest of them (the class's reference component) onto a distinct congruent tile of the
 * other, within the matching tolerance of the patterns (tessera/patterns.h, factor 4). */
typedef struct tsr_component_classes {
  size_t n_tiles, n_components, n_classes;
  const uint32_t *comp;      /* n_tiles: component of each tile (labels->component, borrowed) */
  size_t *comp_off;          /* n_components+1: members of component c are comp_tiles[comp_off[c] ..) */
  uint32_t *comp_tiles;      /* sorted by tile within each component */
  uint32_t *ref;             /* n_components: the reference component of c's class (c for a reference) */
  uint32_t *second;          /* n_components: for a reference, the lowest other member of its class
                                (UINT32_MAX when none, and for non-references) */
  uint32_t *corr;            /* n_tiles: the tile of the reference component that S_c maps onto this
                                tile (the tile itself in a reference component) */
  double (*rot)[9];          /* n_components: S_c, reference -> c: x ↦ R x + t (identity for a reference) */
  double (*trans)[3];
  size_t n_map_tests;        /* candidate maps tried */
} tsr_component_classes;

/* Computes the classes from the kept edges and components of labels (borrowed: labels must
 * outlive out). Errors: TSR_ERR_MEMORY. */
tsr_status tsr_component_classes_compute(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                         const tsr_edge_labels *labels, tsr_component_classes *out, tsr_error *err);
void tsr_component_classes_free(tsr_component_classes *c);


/* ---- the transformation space Γ (§8.3.2–8.3.3) ------------------------------------------- */

enum { TSR_CONTINUOUS_REVOLUTION = 1, TSR_CONTINUOUS_SPHERICAL = 2 };

/* The analytic set of maps between two congruent tiles with a continuous group: every map
 * x ↦ R x + t with R p_i + t = p_j (translations on the sphere of centre p_j and radius |p_i|,
 * in Γ's coordinates) and, for revolution, R v_i = ± v_j (the curve C_ij of Theorem 9;
 * both signs when the group holds a half-turn perpendicular to the axis, D∞h). */
typedef struct tsr_continuous_pair {
  uint32_t i, j;             /* tile i ↦ tile j */
  int kind;                  /* TSR_CONTINUOUS_* */
  int both_signs;            /* revolution: v_i may go to −v_j too */
  int proper, improper;      /* which determinants the family holds */
} tsr_continuous_pair;

typedef struct tsr_transform_space {
  double origin[3];          /* Γ's translations are of the maps in coordinates centred here
                                (the scene's bounding-box centre): x' ↦ R x' + t', x' = x − origin */
  size_t n_proper, n_improper;
  tsr_gamma_point *proper;   /* Γ⁺: proper maps */
  tsr_gamma_point *improper; /* Γ⁻: improper maps K, stored as the rotation −K */
  uint32_t (*proper_pair)[2];   /* the tile pair (i, j) each point maps i onto j */
  uint32_t (*improper_pair)[2];
  size_t n_continuous;
  tsr_continuous_pair *continuous;
  /* Fig. 8.21: "basic" every ordered pair of distinct congruent tiles, "reduced" the pairs
   * computed (CC_a ⇝ CC_b, b >= a), and the maps they give (1 per continuous pair) */
  size_t basic_pairs, basic_mappings, reduced_pairs, reduced_mappings;
  size_t filtered_mappings;  /* maps of large-group pairs no neighbour pair agrees with (not in Γ) */
  /* classes left out of Γ because their maps would exceed the bound (max_points): none of
   * their tiles is in a local symmetry (they are still instanced at the tile level) */
  size_t n_excluded_classes;
  uint32_t *excluded_classes; /* class ids, ascending */
  size_t excluded_tiles;      /* tiles of those classes */
  double time_s;
} tsr_transform_space;

/* A class whose finite group has more elements than this (the cube's 48) is a "large group"
 * for the transformation space: the |G| maps of one of its tile pairs (i, j) are kept only
 * where they map some G_N-neighbour c of i onto a neighbour d of j of c's class as a cluster's
 * pair would (tsr_ls_pair_supported); a pair without such congruent neighbours keeps all
 * |G|. Why: a tube of 40 sides (D40h, 160 elements) otherwise puts 160 points per pair into Γ,
 * almost all of them maps that carry that one tile and nothing around it. The maps a pattern
 * needs survive: an instance pair of two or more tiles is connected, so T maps a neighbour of
 * each of its tiles onto a neighbour of that tile's image. What is lost are local symmetries
 * made only of such pairs that carry none of their neighbours (local_symmetries.c joins the
 * pairs of large groups to the clusters the other pairs make, so no cluster loses them). */
#define TSR_LARGE_GROUP_ORDER 48

/* Fills Γ± with the maps between every pair of congruent tiles (same verified class, both of
 * non-zero area) i in CC_a and j in CC_b, b >= a: across components the forward maps are
 * computed and their reverses derived from them (Algorithm 3), inside a component every
 * ordered pair is mapped; so Γ holds the maps of every ordered pair, and "reduced" counts the
 * maps computed. labels NULL: no reduction (every ordered pair computed). Each pair's maps are
 * M_j G M_i^T for every element G of the representative's finite group (Property 4); tiles
 * with continuous groups give tsr_continuous_pair entries instead. Quaternions have w > 0 (or
 * the first non-zero component positive). Points are listed by class, then by pair, then by
 * group element. graph: G_N, for the maps of large groups (TSR_LARGE_GROUP_ORDER; NULL: every
 * map of every pair). Γ never holds more than max_points points (0 = 2^25, 2 GiB with their
 * pairs): when a class's maps would pass the bound, that class is left out
 * (excluded_classes) and Γ filled again without it. Errors: TSR_ERR_MEMORY. */
tsr_status tsr_transform_space_fill(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_edge_labels *labels,
                                    const tsr_neighbour_graph *graph, size_t max_points, tsr_transform_space *out,
                                    tsr_error *err);
/* The reference mapping (tsr_local_symmetry_options.mapping = TSR_MAPPING_REFERENCE): with the
 * congruence classes of the components (cc), only the reference component R_a of each class and
 * its second copy R'_a are mapped: every ordered pair inside R_a, R_a onto R'_a, and R_a onto
 * R_b for two classes a < b (forward and reverse); each other copy c of a class whose reference
 * has two or more tiles adds one point per tile: the map of its reference tile onto it closest
 * to the copy map S_c. A map between tiles of any two components is the map between their
 * images in the references conjugated by the copy maps (local_symmetries.c says why the
 * clusters and the patterns are the same). "basic" counts as in tsr_transform_space_fill,
 * "reduced" the maps computed. Errors: as tsr_transform_space_fill. */
tsr_status tsr_transform_space_fill_reference(const tsr_tiles *tiles, const tsr_instancing *in,
                                              const tsr_component_classes *cc, const tsr_neighbour_graph *graph,
                                              size_t max_points, tsr_transform_space *out, tsr_error *err);
void tsr_transform_space_free(tsr_transform_space *s);

/* Rotation matrix <-> unit quaternion (w, x, y, z) with the sign convention above. */
void tsr_quaternion_from_matrix(const double R[9], double q[4]);
void tsr_matrix_from_quaternion(const double q[4], double R[9]);

/* ---- local symmetries (§8.3.4) ------------------------------------------------------------ */

typedef struct tsr_local_symmetry {
  int proper;                /* det R = +1 */
  double rotation[9];        /* R, row-major */
  double translation[3];     /* t: x ↦ R x + t in the input's coordinates */
  size_t n_pairs;            /* distinct tile pairs (i, j) with a point in the cluster */
  uint32_t (*pairs)[2];      /* sorted */
  size_t n_joined;           /* continuous-symmetry tile pairs that joined (p_j = T p_i, axes) */
  uint32_t (*joined)[2];     /* sorted */
} tsr_local_symmetry;

enum { TSR_MAPPING_REFERENCE = 0, TSR_MAPPING_ALL_PAIRS = 1 };

typedef struct tsr_local_symmetry_options {
  double neighbour_distance; /* δ relative to the scene's bounding-box diagonal; 0 = 1e-4 */
  int sigma;                 /* 0 = 2 */
  int min_pairs;             /* supporting tile pairs a cluster needs to be kept; 0 = 2, what the
                                pattern stages need: a σ-frequent pattern of k >= 2 tiles may have
                                k < σ, and the map between two of its instances is then supported
                                by k pairs only (the edge labels still drop what occurs fewer than
                                σ times: every instance holds each of the pattern's edges).
                                `tessera local-symmetries` sets σ: its listing keeps clusters of σ
                                pairs or more */
  double tolerance;          /* ε relative (as tessera/instancing.h); 0 = the instancing's */
  int no_reduction;          /* every pair of congruent tiles (the "basic" mappings) */
  int mapping;               /* TSR_MAPPING_REFERENCE (0, the default) or TSR_MAPPING_ALL_PAIRS
                                (§8.3.5 as the thesis has it); ignored with no_reduction */
  int threads;
  int all_maps;              /* nonzero: every map of every pair into Γ, large groups too (the
                                thesis's Algorithm 3; |G| points per pair: for tests and benches) */
  size_t max_points;         /* Γ's bound (tsr_transform_space_fill); 0 = 2^25 */
} tsr_local_symmetry_options;

typedef struct tsr_local_symmetries {
  tsr_neighbour_graph graph;
  tsr_edge_labels labels;
  size_t n_tiles, n_classes;
  size_t basic_pairs, basic_mappings, reduced_pairs, reduced_mappings;
  size_t n_proper_points, n_improper_points, n_continuous_pairs;
  size_t n_modes_proper, n_modes_improper;
  size_t filtered_mappings;  /* maps of large-group pairs left out of Γ (TSR_LARGE_GROUP_ORDER) */
  size_t n_excluded_classes, excluded_tiles; /* classes (and their tiles) left out of Γ by its bound */
  uint32_t *excluded_classes; /* n_excluded_classes class ids, ascending (owned) */
  double mu_t, mu_q, bandwidth; /* the mean-shift parameters used (Γ in scene units) */
  size_t n;                  /* local symmetries, proper ones first, then by decreasing pairs */
  tsr_local_symmetry *items;
  double time_graph_s, time_labels_s, time_points_s, time_meanshift_s, time_merge_s, time_join_s;
  /* the reference mapping (mapping = TSR_MAPPING_REFERENCE, else all zero / NULL) */
  int mapping;               /* the mapping used */
  tsr_component_classes classes; /* comp points into labels.component */
  double time_classes_s;
} tsr_local_symmetries;

/* The whole stage on instanced tiles (tiles->info and `in` computed). device: for the mean
 * shift (NULL = the C reference). Errors: those of the stages. */
tsr_status tsr_local_symmetries_compute(const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                                        const tsr_local_symmetry_options *options, tsr_device *device,
                                        tsr_local_symmetries *out, tsr_error *err);
void tsr_local_symmetries_free(tsr_local_symmetries *s);

#ifdef __cplusplus
}
#endif
#endif
