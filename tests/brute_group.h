/* SPDX-License-Identifier: GPL-3.0-or-later */
/* An independent brute-force point-group finder for polyhedral meshes (tests and benchmarks
 * only; it shares no code with tessera's symmetry stage, host/symmetry/).
 *
 * Definition used: an orthogonal map M (about the vertex centroid c) is a symmetry at absolute
 * tolerance `tol` when there is a permutation pi of the vertices with
 * |M (p_i - c) - (p_pi(i) - c)| <= tol for every vertex i and, when triangles are given, every
 * triangle {a, b, c} maps to a triangle {pi a, pi b, pi c} of the mesh (as an unordered triple).
 * The vertex centroid is the optimal centre of any such vertex permutation, so it is the centre
 * for every element.
 *
 * Method: a reference pair (a, b) of non-collinear vertices (a from the smallest shell of equal
 * distance to the centre, b from the smallest shell at a clear angle to a) is mapped onto every
 * pair (a', b') with matching radii and distance, both handednesses; each such frame map gives
 * a vertex correspondence (nearest vertices), refined to the least-squares orthogonal map of that
 * correspondence (polar decomposition, Newton iteration), which must then pass the definition
 * above. Elements are deduplicated by their vertex permutation, and the set is classified into
 * Schoenflies notation from its rotation subgroup (orders from the permutation cycles, which
 * are exact), mirrors, inversion and improper rotations.
 *
 * Near the tolerance (rounding errors comparable to it) the maps accepted one by one need not
 * form a group; the finder then drops the worst (largest displacement) until the rest is closed
 * under composition, reports that subgroup, and sets closed = 0: such a case has no well-defined
 * group at that tolerance. Likewise the map judged is the least-squares one of its vertex
 * correspondence, not the minimax one, so a map whose best largest displacement lies within a
 * few percent of tol may be judged either way; the catalogue harness asserts only cases whose
 * rounding is below tol / 4, far from that edge. */
#ifndef TSR_TEST_BRUTE_GROUP_H
#define TSR_TEST_BRUTE_GROUP_H

#include <stddef.h>
#include <stdint.h>

typedef struct brute_group {
  char name[16];         /* "C1", "Cs", "Ci", "Cn", "Cnv", "Cnh", "Dn", "Dnh", "Dnd", "S2n", "T",
                            "Td", "Th", "O", "Oh", "I", "Ih"; "?" when the set is no group we know */
  int order;             /* number of elements found, identity included */
  int n_proper;          /* rotations, identity included */
  int max_fold;          /* highest order of a rotation */
  int n_mirrors;
  int inversion;         /* 1 when the inversion is an element */
  int n_rotoreflections; /* improper elements other than mirrors and the inversion */
  double centre[3];      /* vertex centroid */
  double max_error;      /* largest |M p - p_pi| over accepted elements and vertices */
  size_t n_candidates;   /* frame maps tried */
  int n_accepted;        /* maps that passed one by one */
  int closed;            /* 1 when they formed a group; 0 when some had to be dropped (see below) */
  double (*elements)[9]; /* `order` orthogonal matrices, row-major, acting on p - centre; owned */
} brute_group;

/* Finds the group. positions: 3*n_vertices doubles (n_vertices >= 4, not all coplanar);
 * triangles: 3*n_triangles indices < n_vertices, or NULL with n_triangles == 0 for a vertex set
 * only; tol > 0 absolute. Returns 0 and fills *out (free with brute_group_free), or -1 on bad
 * input / out of memory (then *out is zeroed). */
int brute_group_find(const double *positions, size_t n_vertices, const uint32_t *triangles,
                     size_t n_triangles, double tol, brute_group *out);
void brute_group_free(brute_group *g);

/* The Schoenflies order implied by a name written as above ("D40h" -> 160, "Ih" -> 120,
 * "S6" -> 6, "Cs" -> 2); 0 for a name it does not know. */
int brute_group_name_order(const char *name);

#endif
