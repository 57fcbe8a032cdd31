/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera-gen — exact test shapes with known symmetry groups, and large instanced scenes with
 * ground truth, for the tests and benchmarks of tessera.
 *
 * Conventions that hold for every function below unless its comment says otherwise:
 *  - Double precision everywhere. 3x3 matrices are row-major double[9]; a point p maps to
 *    M*p + t.
 *  - Deterministic: the same arguments (including the seed) give bit-identical results on the
 *    same build. Randomness comes only from a caller-seeded tsr_gen_rng; there is no global or
 *    static mutable state, so every function is thread-safe on distinct outputs.
 *  - Integer results: TSR_GEN_OK (0) on success, a negative TSR_GEN_E* code on failure. On
 *    failure an output mesh/structure is left zeroed (nothing to free); on success the caller
 *    owns it and releases it with the matching *_free call.
 *  - Every shape builder returns a closed (each undirected edge shared by exactly two
 *    triangles), consistently and outward oriented, edge-connected (one tile) triangle mesh whose
 *    area-weighted centroid is at the origin, together with its exact point group in the
 *    canonical orientation documented at the builder: every generator maps the vertex set and
 *    the triangle set onto themselves (not only the surface), and the generators generate a
 *    group of exactly `order` elements.
 *  - Polygonal faces with four or more corners are triangulated as a fan around an added
 *    face-centre vertex, never along a diagonal: a diagonal would break the mesh's symmetry.
 *
 * Source of the shapes' groups: standard crystallographic point groups (Schoenflies names);
 * the assemblies follow A. Martinet's thesis (2007), Section 4.5.4 and Figures 4.11-4.13. */
#ifndef TSR_GEN_H
#define TSR_GEN_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
  TSR_GEN_OK = 0,
  TSR_GEN_EARG = -1,   /* a parameter is out of its documented range (or NULL) */
  TSR_GEN_ENOMEM = -2, /* an allocation failed or a size would overflow */
  TSR_GEN_EFAIL = -3   /* a construction failed its own internal check (a bug; never expected) */
};

/* A short message for a TSR_GEN_* code. Never NULL. */
const char *tsr_gen_strerror(int code);

/* ---- random numbers: xoshiro256** seeded through splitmix64 ------------------------------ */
typedef struct tsr_gen_rng {
  uint64_t s[4];
} tsr_gen_rng;

void tsr_gen_rng_seed(tsr_gen_rng *r, uint64_t seed);
uint64_t tsr_gen_rng_next(tsr_gen_rng *r);
double tsr_gen_rng_uniform(tsr_gen_rng *r);               /* in [0,1), 53 random bits */
double tsr_gen_rng_range(tsr_gen_rng *r, double lo, double hi);
uint64_t tsr_gen_rng_below(tsr_gen_rng *r, uint64_t n);   /* uniform in [0,n); n > 0 */
void tsr_gen_rng_unit_vector(tsr_gen_rng *r, double v[3]); /* uniform on the unit sphere */
void tsr_gen_rng_rotation(tsr_gen_rng *r, double R[9]);    /* uniform (Haar) rotation, det +1 */
/* splitmix64 step as a pure function: derives independent sub-seeds from one seed. */
uint64_t tsr_gen_mix_seed(uint64_t seed, uint64_t stream);

/* ---- 3x3 matrices (row-major) ------------------------------------------------------------- */
void tsr_gen_mat_identity(double M[9]);
void tsr_gen_mat_mul(const double A[9], const double B[9], double AB[9]); /* AB may alias */
void tsr_gen_mat_vec(const double M[9], const double v[3], double Mv[3]);  /* Mv may alias v */
double tsr_gen_mat_det(const double M[9]);
/* Rotation by `angle` radians about `axis` (any non-zero length; right-hand rule). */
void tsr_gen_mat_rotation(const double axis[3], double angle, double R[9]);
/* Mirror through the plane with the given normal (any non-zero length) through the origin. */
void tsr_gen_mat_reflection(const double normal[3], double M[9]);

/* ---- meshes ------------------------------------------------------------------------------- */
typedef struct tsr_gen_mesh {
  size_t n_vertices;
  double *positions;   /* 3*n_vertices, owned */
  size_t n_triangles;
  uint32_t *triangles; /* 3*n_triangles indices < n_vertices, counter-clockwise seen from outside */
} tsr_gen_mesh;

/* Frees the arrays and zeroes *m. Safe on a zeroed mesh and on NULL. */
void tsr_gen_mesh_free(tsr_gen_mesh *m);
/* Deep copy into *dst (overwritten, not freed first). TSR_GEN_ENOMEM on failure. */
int tsr_gen_mesh_copy(const tsr_gen_mesh *src, tsr_gen_mesh *dst);
/* Appends src's vertices and triangles to dst (indices shifted); dst may be zeroed. On failure
 * dst is unchanged. TSR_GEN_ENOMEM also when the result would exceed 2^32-1 vertices. */
int tsr_gen_mesh_append(tsr_gen_mesh *dst, const tsr_gen_mesh *src);
/* p -> M*p + t for every vertex (t may be NULL for no translation). When det(M) < 0 each
 * triangle's winding is reversed so that outward normals stay outward. */
void tsr_gen_mesh_transform(tsr_gen_mesh *m, const double M[9], const double t[3]);
/* Reverses every triangle's winding (b and c swapped). */
void tsr_gen_mesh_flip(tsr_gen_mesh *m);
double tsr_gen_mesh_area(const tsr_gen_mesh *m);
/* Signed volume enclosed (divergence theorem); positive for a closed outward mesh. */
double tsr_gen_mesh_volume(const tsr_gen_mesh *m);
/* Area-weighted centroid of the surface (the centre that tessera's tiles stage uses); the
 * origin for a mesh of zero area. */
void tsr_gen_mesh_centroid(const tsr_gen_mesh *m, double c[3]);
/* Translates the mesh so that its area-weighted centroid is at the origin. */
void tsr_gen_mesh_center(tsr_gen_mesh *m);
/* Axis-aligned bounds of the vertices and their diagonal length (0 for an empty mesh). */
void tsr_gen_mesh_bounds(const tsr_gen_mesh *m, double lo[3], double hi[3]);
double tsr_gen_mesh_diagonal(const tsr_gen_mesh *m);
/* Largest distance of a vertex from the origin. */
double tsr_gen_mesh_radius(const tsr_gen_mesh *m);

/* Euclidean distance from p to the closed triangle abc (exact closest-point computation,
 * Ericson, Real-Time Collision Detection, 5.1.5; degenerate triangles handled). */
double tsr_gen_point_triangle_distance(const double p[3], const double a[3], const double b[3],
                                       const double c[3]);
/* Distance from p to the surface of m, by brute force over all triangles (for small meshes and
 * tests). +INFINITY for a mesh without triangles. */
double tsr_gen_point_mesh_distance(const double p[3], const tsr_gen_mesh *m);
/* Distance between the segments p1-q1 and p2-q2 (Ericson 5.1.9; degenerate segments handled). */
double tsr_gen_segment_segment_distance(const double p1[3], const double q1[3], const double p2[3], const double q2[3]);
/* Distance between two triangles A and B (three corner pointers each) that do not intersect:
 * the minimum of the 6 corner-to-triangle and 9 edge-to-edge distances (0 or more for
 * intersecting ones, which the scenes never have). */
double tsr_gen_triangle_triangle_distance(const double *const A[3], const double *const B[3]);
/* Distance between the surfaces of mesh a placed by (Ra, ta) and mesh b placed by (Rb, tb)
 * (x -> R x + t), by triangle pairs whose bounding boxes come within min(cutoff, best so far);
 * *distance is exact when it is <= cutoff, and some value > cutoff (or +INFINITY) otherwise.
 * TSR_GEN_OK, TSR_GEN_EARG (NULL) or TSR_GEN_ENOMEM. O(Ta Tb) bounding-box tests. */
int tsr_gen_placed_mesh_distance(const tsr_gen_mesh *a, const double Ra[9], const double ta[3], const tsr_gen_mesh *b,
                                 const double Rb[9], const double tb[3], double cutoff, double *distance);

/* ---- building blocks (used by the builders; handy for tests that make their own shapes) ---- */
typedef struct tsr_gen_builder {
  tsr_gen_mesh mesh;
  size_t vertex_capacity, triangle_capacity;
  int failed; /* set by the first failed allocation; later calls then do nothing */
} tsr_gen_builder;

/* Both return the new vertex index / nothing; on allocation failure they set b->failed (and the
 * returned index is then meaningless but harmless). Start from a zeroed builder. */
uint32_t tsr_gen_builder_vertex(tsr_gen_builder *b, double x, double y, double z);
void tsr_gen_builder_triangle(tsr_gen_builder *b, uint32_t i, uint32_t j, uint32_t k);
/* A planar (or symmetric) polygon with `n` >= 3 corners listed counter-clockwise: a single
 * triangle for n == 3, otherwise a fan around a new vertex at the corners' mean. */
void tsr_gen_builder_polygon(tsr_gen_builder *b, size_t n, const uint32_t *corners);
/* Always a fan around a new vertex at the corners' mean (n >= 3). */
void tsr_gen_builder_fan(tsr_gen_builder *b, size_t n, const uint32_t *corners);
/* The 4-corner fan for a planar quad a,b,c,d (counter-clockwise). */
void tsr_gen_builder_quad(tsr_gen_builder *b, uint32_t a, uint32_t c1, uint32_t c2, uint32_t d);
/* Finishes a shape: moves the mesh to *out, checks that its signed volume is positive
 * (TSR_GEN_EFAIL otherwise: a construction bug) and centres it (tsr_gen_mesh_center). */
int tsr_gen_builder_finish_shape(tsr_gen_builder *b, tsr_gen_mesh *out);
/* Moves the mesh to *out (TSR_GEN_OK), or frees it and returns TSR_GEN_ENOMEM if any call failed.
 * The builder is left zeroed either way. */
int tsr_gen_builder_finish(tsr_gen_builder *b, tsr_gen_mesh *out);
void tsr_gen_builder_free(tsr_gen_builder *b);

/* ---- point groups ------------------------------------------------------------------------- */
typedef struct tsr_gen_symmetry {
  char name[8];            /* Schoenflies name: "C1", "Cs", "C2", "C3", "D4", "C6v", "D5h", "D7d",
                              "Td", "O", "Oh", "Ih", "D20h", "C20v", ... */
  int order;               /* number of elements, identity included */
  int n_generators;        /* 0..4; 0 only for C1 */
  double generators[4][9]; /* orthogonal, row-major, about the origin of the documented frame */
} tsr_gen_symmetry;

/* Sets name and order and clears the generators; tsr_gen_symmetry_add appends one (at most 4;
 * a fifth is ignored). Both accept sym == NULL and then do nothing. */
void tsr_gen_symmetry_init(tsr_gen_symmetry *sym, const char *name, int order);
void tsr_gen_symmetry_add(tsr_gen_symmetry *sym, const double M[9]);

/* All elements of the group the generators generate (closure with a 1e-9 max-entry tolerance),
 * identity first, written to `elements` (room for `capacity` matrices). Returns the number of
 * elements, or TSR_GEN_EARG when the closure exceeds `capacity`. */
int tsr_gen_group_elements(const tsr_gen_symmetry *s, double (*elements)[9], int capacity);

/* ---- exact polyhedra (polyhedra.c) ---------------------------------------------------------
 * Circumradius 1 (every vertex of the polyhedron — not the face-centre vertices — at distance 1
 * from the origin). Groups and canonical frames:
 *   tetrahedron   Td  (24)  vertices on alternate cube corners (1,1,1),(1,-1,-1),...: 2-fold
 *                           axes x, y, z; 3-fold axes along (±1,±1,±1); mirrors x=±y etc.
 *   cube          Oh  (48)  faces perpendicular to x, y, z
 *   octahedron    Oh  (48)  vertices on ±x, ±y, ±z
 *   icosahedron   Ih  (120) vertices along the cyclic permutations of (0,±1,±phi): 2-fold axes
 *                           x, y, z; 5-fold axes through the vertices
 *   dodecahedron  Ih  (120) the dual in the same frame: vertices (±1,±1,±1) and the cyclic
 *                           permutations of (0,±phi,±1/phi); 5-fold axes through face centres
 *                           (each pentagon is a 5-triangle fan around its centre)
 *   snub cube     O   (24)  chiral; 4-fold axes x, y, z; vertices are the even permutations of
 *                           (±1,±1/t,±t) with an even number of + signs and the odd
 *                           permutations with an odd number of + signs (t = tribonacci
 *                           constant); faces from the convex hull (32 triangles, 6 squares).
 * The n-gonal families (n >= 3), a regular n-gon of circumradius 1 in planes z = const with a
 * corner on the +x axis (bottom ring of the antiprism turned by pi/n), caps as fans around a
 * centre vertex, every rectangular side face split around its centre:
 *   prism(n)      Dnh (4n)  height 1.6: never a cube (the square prism's side is sqrt(2)).
 *   antiprism(n)  Dnd (4n)  height 1.0: never an octahedron (n = 3 needs height sqrt(2)).
 *                           C2 axes in z=0 at angles pi/(2n) + k pi/n; mirrors through the
 *                           top corners.
 *   pyramid(n)    Cnv (2n)  apex height 1.2 above the base: never a regular tetrahedron
 *                           (n = 3 needs sqrt(2)); mirrors through the base corners.
 * Before centring all these have their mesh centre of symmetry at the origin; the pyramid is
 * moved along z only, so its axis stays the z axis. */
int tsr_gen_tetrahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_cube(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_octahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_dodecahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_icosahedron(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_snub_cube(tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_prism(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym);     /* 3 <= n <= 9999 */
int tsr_gen_antiprism(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym); /* 3 <= n <= 9999 */
int tsr_gen_pyramid(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym);   /* 3 <= n <= 9999 */

/* ---- convex hull (hull.c) ------------------------------------------------------------------
 * Convex hull of n points (4 <= n <= 512), in general position or not, as a closed outward mesh
 * whose vertices are the input points (same order, same indices; points that are not corners of
 * the hull — inside it, or inside a face or an edge — are kept but unused) followed by one centre
 * vertex per hull face with four or more corners; every planar face is found whole (coplanar points within
 * `tolerance` times the largest |point| are merged into one polygon) and triangulated around its
 * centre, so the mesh keeps every symmetry of the point set. Brute force over point triples,
 * O(n^4) in the worst case: meant for the small solids here. TSR_GEN_EARG for a degenerate
 * (flat) point set or a tolerance outside (0, 1e-3]. The mesh is not centred. */
int tsr_gen_convex_hull(const double *points, size_t n, double tolerance, tsr_gen_mesh *out);

/* ---- round shapes (revolution.c) -----------------------------------------------------------
 * *facet_error (may be NULL) receives the Hausdorff distance between the mesh and the round
 * surface it approximates, divided by the mesh's bounding-box diagonal. A symmetry detector with
 * a tolerance below it sees the discrete group; above it, the continuous group of the round
 * surface (D∞h for cylinders and tubes, Kh for spheres).
 *   uv_sphere(s, r)  radius 1, s >= 3 segments (meridians, one through +x), r >= 3 rings
 *                    (latitude bands; r-1 vertex rings at polar angles pi*i/r), quads split
 *                    around their centres, pole caps as fans. Group D_sh (order 4s) for odd and
 *                    even r alike: the mirror z -> -z maps ring i to ring r-i, so an equator
 *                    ring (even r) is not needed. Rings >= 3 keeps the poles unique (the only
 *                    vertices whose neighbours all lie on the sphere), so the group is no
 *                    larger (s = 4, r = 2 would be an octahedron, hence the bound).
 *                    Facet error = max over triangles of (1 - distance from origin) / diagonal.
 *   tube(s)          thick open-ended cylinder (an annulus extruded): outer radius 1, inner 0.6,
 *                    height 3, s >= 3 segments; group D_sh (4s). Facet error (1-cos(pi/s))/diag.
 *   cylinder(s)      closed cylinder, radius 1, height 2.5, s >= 3 segments, caps as fans around
 *                    centre vertices; group D_sh (4s). Facet error (1-cos(pi/s))/diag.
 *   geodesic(level)  icosahedron (frame as tsr_gen_icosahedron) subdivided 4:1 `level` times
 *                    (0 <= level <= 8), new vertices projected to the unit sphere; group Ih
 *                    (120); 20*4^level triangles. Facet error as for the UV sphere.
 *   blob(seed,level) asymmetric (C1): the geodesic sphere of `level` (1..7) displaced radially by
 *                    five smooth Gaussian bumps with distinct heights 0.10, 0.16, 0.22, 0.28,
 *                    0.34, random centres at least 40 degrees apart and random angular widths
 *                    in [0.35, 0.6] rad (r = 1 + sum h exp(-2 (1 - u.c) / w^2)). Guarantee
 *                    (checked at construction, re-drawn otherwise): the surface's second-moment
 *                    tensor has three eigenvalues that differ by at least 1e-3 relative, so any
 *                    symmetry would have to be one of the seven non-identity elements of the
 *                    principal-axis D2h; each of those moves some vertex at least
 *                    TSR_GEN_BLOB_MIN_ASYMMETRY x diagonal away from the surface.
 *                    *asymmetry (may be NULL) gets the smallest such distance / diagonal. */
#define TSR_GEN_BLOB_MIN_ASYMMETRY 0.02
int tsr_gen_uv_sphere(int segments, int rings, tsr_gen_mesh *out, tsr_gen_symmetry *sym,
                      double *facet_error);
int tsr_gen_tube(int segments, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *facet_error);
int tsr_gen_cylinder(int segments, tsr_gen_mesh *out, tsr_gen_symmetry *sym, double *facet_error);
int tsr_gen_geodesic_sphere(int level, tsr_gen_mesh *out, tsr_gen_symmetry *sym,
                            double *facet_error);
int tsr_gen_blob(uint64_t seed, int level, tsr_gen_mesh *out, tsr_gen_symmetry *sym,
                 double *asymmetry);

/* ---- CAD-style triangulations (cad_shapes.c) -------------------------------------------------
 * Quads split along one diagonal, as exporters write them, so the mesh group (the maps taking
 * the vertex set and the triangle set onto themselves) can be smaller than the surface group.
 * Each builder fills both (either pointer may be NULL), centres the mesh (all three are symmetric
 * about the origin before centring, so the frame stays the documented one) and checks the mesh
 * group's generators on the mesh. N-gons have a corner on the +x axis; axis z.
 *   walled_tube   closed thick-walled tube: outer radius r_out, inner r_in (0 < r_in < r_out),
 *                 height h, N sides (3..9999). Surface group D_Nh (4N).
 *                 TSR_GEN_TRI_CHIRAL: every quad split along one diagonal in one helical sense
 *                 (side quads: bottom corner k to top corner k+1): 8N triangles, 4N vertices,
 *                 mesh group D_N (2N: the N rotations about z and the N half-turns about
 *                 horizontal axes; none of the 2N mirrors and rotoreflections).
 *                 TSR_GEN_TRI_SYMMETRIC: every quad a fan around its centre: 16N triangles,
 *                 mesh group D_Nh.
 *   sided_prism   closed N-gon prism, circumradius r, height h. Sides as the tube's walls; caps
 *                 fans around their centres (mesh group D_N chiral, D_Nh symmetric; 4N or 6N
 *                 triangles) or, strip_caps != 0, zig-zag strips 0, 1, N-1, 2, N-2, ... (N-2
 *                 triangles a cap, the bottom the half-turn-about-x image of the top): mesh group
 *                 D2 (half-turns about x, y, z) for even N, C2 about x for odd N, whatever the sides.
 *   grid_box      box ax x ay x az (az different from ax and ay; ax == ay allowed), every face
 *                 K x K cells (1 <= K <= 256), each split along a diagonal that rises in the face's
 *                 cyclic coordinates (x: (y,z), y: (z,x), z: (x,y)) on the +x/+y/+z faces and
 *                 falls on the others: 12 K^2 triangles, 6 K^2 + 2 vertices. Surface group D2h
 *                 (D4h when ax == ay); mesh group D2 (the half-turns about x, y, z), D2d (those
 *                 and the mirrors across x = +-y) when ax == ay.
 * tsr_gen_mesh_has_symmetry: 1 when M maps every vertex within `tolerance` (per coordinate) of
 * a vertex and every triangle onto a triangle (as vertex sets), 0 when not, TSR_GEN_E* on
 * failure. O((V + T) log). */
enum { TSR_GEN_TRI_SYMMETRIC = 0, TSR_GEN_TRI_CHIRAL = 1 };
int tsr_gen_walled_tube(int sides, double r_out, double r_in, double height, int triangulation, tsr_gen_mesh *out,
                        tsr_gen_symmetry *mesh_group, tsr_gen_symmetry *surface_group);
int tsr_gen_sided_prism(int sides, double radius, double height, int triangulation, int strip_caps,
                        tsr_gen_mesh *out, tsr_gen_symmetry *mesh_group, tsr_gen_symmetry *surface_group);
int tsr_gen_grid_box(double ax, double ay, double az, int divisions, tsr_gen_mesh *out, tsr_gen_symmetry *mesh_group,
                     tsr_gen_symmetry *surface_group);
int tsr_gen_mesh_has_symmetry(const tsr_gen_mesh *m, const double M[9], double tolerance);

/* ---- chiral propellers (propeller.c) -------------------------------------------------------
 * n >= 2 blades (n <= 1000) on a hub around the z axis: a star-shaped cross-section (hub radius
 * 0.35, blade tips at radius 1) swept along z in [-0.3, 0.3] while turning by 0.5 rad, so the
 * blades are helicoidal and no mirror exists.
 *   cyclic    Cn (order n): lopsided blade profile (steep leading edge, long trailing slope) and
 *             a hub closed by a flat cap on top and a cone (apex 0.2 below) at the bottom, so
 *             there is neither a mirror nor a 2-fold axis perpendicular to z.
 *   dihedral  Dn (order 2n): blade profile symmetric about each blade's centre line (the first
 *             along +x) and equal flat caps; the 2-fold axes are the x axis and its images under
 *             the n-fold rotation, plus the bisectors.
 * The mesh is moved along z only when centred, so the n-fold axis stays the z axis. */
int tsr_gen_propeller_cyclic(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym);
int tsr_gen_propeller_dihedral(int n, tsr_gen_mesh *out, tsr_gen_symmetry *sym);

/* ---- variants that keep or break congruence (remesh.c) -------------------------------------
 * tsr_gen_remesh: n_splits random refinements in place, each with probability 1/2 an edge split
 * (a random edge of a uniformly chosen triangle is cut at a random interior point, parameter in
 * [0.2, 0.8], and both adjacent triangles are split) or a point split (a uniformly chosen
 * triangle is split 1 -> 3 at a random interior point, barycentric coordinates >= 0.1). New
 * points are barycentric combinations of corners of the triangles they subdivide, so the
 * surface is unchanged up to rounding; closedness, orientation and edge-connectivity are kept.
 * Afterwards n_vertices grows by n_splits and n_triangles by 2*n_splits. The mesh must be
 * oriented with every directed edge used at most once (boundary edges are split on their one
 * side only), else TSR_GEN_EARG; on any failure the mesh is unchanged.
 * tsr_gen_bump: a near miss that is not congruent to the original: picks a corner of a uniformly
 * chosen triangle and moves every vertex within radius_fraction x diagonal of it outward along
 * its (area-weighted) vertex normal by height_fraction x diagonal x (1 - (d/radius)^2)^2 — the
 * picked vertex by the full height. Connectivity is untouched (still closed); the mesh is not
 * re-centred (it stays in the original's frame). 0 < height_fraction <= 0.1,
 * 0 < radius_fraction <= 1.
 * tsr_gen_scale: p -> factor * p about the origin, 0 < factor <= 1e6. */
int tsr_gen_remesh(tsr_gen_mesh *mesh, uint64_t seed, size_t n_splits);
int tsr_gen_bump(tsr_gen_mesh *mesh, uint64_t seed, double height_fraction, double radius_fraction);
int tsr_gen_scale(tsr_gen_mesh *mesh, double factor);

/* ---- named shapes (catalog.c) ----------------------------------------------------------- */
typedef struct tsr_gen_shape_params {
  int n;         /* blades / polygon sides; 0 = the entry's default */
  int segments;  /* round shapes; 0 = default */
  int rings;     /* uv_sphere; 0 = default */
  int level;     /* geodesic / blob subdivision; -1 = default (0 is a valid level) */
  uint64_t seed; /* blob */
} tsr_gen_shape_params;

typedef struct tsr_gen_shape_info {
  char name[32];             /* e.g. "prism5", "uv_sphere20x10", "blob3-<seed in hex>" */
  tsr_gen_symmetry symmetry; /* exact group of the mesh */
  char round_group[8];       /* "Kh", "Dinfh" for round shapes, "" otherwise */
  double facet_error;        /* see the round shapes; 0 for the others */
  double asymmetry;          /* blobs: see tsr_gen_blob; 0 for the others */
} tsr_gen_shape_info;

/* Sets the defaults: n = segments = rings = 0, level = -1, seed = 1. */
void tsr_gen_shape_params_default(tsr_gen_shape_params *p);
size_t tsr_gen_catalog_size(void);
const char *tsr_gen_catalog_name(size_t i); /* NULL past the end */
const char *tsr_gen_catalog_help(size_t i); /* one line: parameters, defaults and group */
/* Builds catalogue entry `name` (one of tsr_gen_catalog_name) with `params` (NULL = defaults).
 * TSR_GEN_EARG for an unknown name, a parameter out of range, or a parameter the entry does not
 * take set away from its default. `info` may be NULL. */
int tsr_gen_shape_by_name(const char *name, const tsr_gen_shape_params *params, tsr_gen_mesh *out,
                          tsr_gen_shape_info *info);

/* ---- the solids catalogue (catalogue_solids.c) -----------------------------------------------
 * Entries 0 .. tsr_gen_solids_count()-1, in this order (families): the 5 Platonic solids
 * ("platonic"); the 13 Archimedean solids including both chiral snubs ("archimedean");
 * prisms, antiprisms and pyramids with n = 3..12, 13, 16, 17, 20, 24, 31, 32, 48, 63, 64 sides
 * ("prism", "antiprism", "pyramid": as tsr_gen_prism etc.); closed thick-walled tubes
 * (tsr_gen_tube) with n = 3..12, 16, 20, 24, 31, 40, 48, 64, 77, 99, 100 ("tube"); geodesic
 * spheres ("geodesic"): class I subdivisions at frequency 1..6 of the icosahedron
 * ("geodesic_ico_fF"), octahedron ("geodesic_oct_fF") and tetrahedron ("geodesic_tet_fF"), a
 * chiral icosahedral one (interior face points turned 0.08 rad about the face centre,
 * "geodesic_chiral_fF", F = 4..6) and UV spheres 8x5, 12x6, 20x10. Each mesh is closed, outward,
 * one tile, centred on its area centroid; faces with 4+ corners are fans around their centre, so
 * the mesh has the full group of its solid. No group is recorded: callers determine it (the
 * tests use an independent brute force). tsr_gen_solids_entry fills *out (caller frees with
 * tsr_gen_mesh_free) and *info (may be NULL); TSR_GEN_EARG for index >= count or out == NULL. */
typedef struct tsr_gen_solid_info {
  char name[32];   /* e.g. "icosahedron", "snub_dodecahedron", "prism17", "tube40",
                      "geodesic_ico_f4", "uv_sphere20x10" */
  char family[16]; /* "platonic", "archimedean", "prism", "antiprism", "pyramid", "tube", "geodesic" */
} tsr_gen_solid_info;
size_t tsr_gen_solids_count(void);
int tsr_gen_solids_entry(size_t index, tsr_gen_mesh *out, tsr_gen_solid_info *info);
/* x written with `digits` (1..17) significant digits ("%.*g") and read back (strtod): exactly
 * the value a file written that way holds. */
double tsr_gen_round_significant(double x, int digits);
/* A uniformly random rotation R and a translation t with coordinates uniform in [-scale, scale]. */
void tsr_gen_random_motion(tsr_gen_rng *rng, double scale, double R[9], double t[3]);
/* A catalogue case: entry `index` moved by tsr_gen_random_motion (rng seeded with
 * tsr_gen_solids_case_seed(seed, index, digits), translation scale = the entry's diagonal) and
 * every coordinate rounded with tsr_gen_round_significant(., digits), 1 <= digits <= 17.
 * *rounding (may be NULL) gets the largest distance between a vertex and its rounded position
 * divided by the rounded mesh's bounding-box diagonal. Errors as tsr_gen_solids_entry. */
uint64_t tsr_gen_solids_case_seed(uint64_t seed, size_t index, int digits);
int tsr_gen_solids_rounded(size_t index, int digits, uint64_t seed, tsr_gen_mesh *out, tsr_gen_solid_info *info,
                           double *rounding);
/* The motion of a catalogue case. FAR (tsr_gen_solids_rounded): tsr_gen_random_motion with
 * translation scale = the diagonal, so coordinates reach about 2.5 diagonals and a file with D
 * significant digits rounds them at 1.2-2.9e-4 of the diagonal for D = 4. NEAR: the shape written
 * about its own centre, like a 4-digit sphere's `0.4472 0.2236 0`: scaled about its area centroid
 * (where every entry is centred) to circumradius 1 - TSR_GEN_NEAR_TRANSLATION, a uniformly random
 * rotation, then a translation uniform in the ball of radius TSR_GEN_NEAR_TRANSLATION, so that
 * every coordinate lies in [-1, 1]. Why the scale: the absolute rounding of a coordinate is set by
 * its decade (4 digits: 5e-5 below 1, 5e-4 from 1 to 10), so a shape whose coordinates cross 1
 * while its diagonal is about 3 (a prism of circumradius 1.28) is rounded at 1.2e-4 of its
 * diagonal whatever the translation; inside [-1, 1] 4 digits give 1.9-3.1e-5 (the Platonic and
 * Archimedean entries already have circumradius 1: only 1 % smaller here). */
typedef enum tsr_gen_motion { TSR_GEN_MOTION_FAR = 0, TSR_GEN_MOTION_NEAR = 1 } tsr_gen_motion;
#define TSR_GEN_NEAR_TRANSLATION 0.01
/* tsr_gen_solids_rounded with the given motion (FAR gives the same mesh as it; NEAR draws from
 * another stream of the same case seed). TSR_GEN_EARG for an unknown motion. */
int tsr_gen_solids_moved(size_t index, int digits, uint64_t seed, tsr_gen_motion motion, tsr_gen_mesh *out,
                         tsr_gen_solid_info *info, double *rounding);

/* ---- assemblies for the constructive algorithm (assemblies.c) --------------------------------
 * Separate part meshes (distinct tiles: no shared vertex, positive gaps between parts), each
 * closed and outward; the whole assembly is translated so that its area-weighted centroid is at
 * the origin (the parts are not individually centred). `symmetry` is the group of the whole about
 * the origin: its generators map the union of the parts' vertex sets and triangle sets onto
 * themselves, permuting parts. part_symmetry[i] is part i's own group about part i's area
 * centroid, with generators expressed in world axes.
 *   pliers          3 parts (thesis Fig. 4.12): a head (cyclic 2-blade propeller turned so its
 *                   axis is x; C2 about x), and two identical handles (extruded irregular
 *                   pentagons, Cs with their mirror plane normal to z, centroids off the plane
 *                   z = 0) mapped onto each other by the head's rotation. Whole: C2 about x.
 *   three_spheres   3 geodesic spheres (`level`, radius 1) centred on the circle of radius 2.5 in
 *                   the plane z = 0 at 0, 120, 240 degrees, sphere k turned by 120k degrees about
 *                   z (so the mesh, not only the surface, is symmetric) (thesis Fig. 4.11).
 *                   Whole: D3h (12): C3 about z, mirror z = 0, mirror y = 0.
 *   icosahedral     12 cones (20 segments, C20v each) at the icosahedron's vertices (frame of
 *                   tsr_gen_icosahedron), axes radial, apexes outward (thesis Fig. 4.13).
 *                   Whole: Ih (120): 15 mirror planes, 6 five-fold, 10 three-fold, 15 two-fold
 *                   axes. */
typedef struct tsr_gen_assembly {
  char name[32];
  size_t n_parts;
  tsr_gen_mesh *parts;             /* n_parts, owned */
  tsr_gen_symmetry *part_symmetry; /* n_parts, owned */
  tsr_gen_symmetry symmetry;       /* of the whole */
} tsr_gen_assembly;

int tsr_gen_assembly_pliers(tsr_gen_assembly *out);
int tsr_gen_assembly_three_spheres(int level, tsr_gen_assembly *out); /* 0 <= level <= 6 */
int tsr_gen_assembly_icosahedral(tsr_gen_assembly *out);
/* Builds "pliers", "three_spheres" (level 2) or "icosahedral" by name; TSR_GEN_EARG otherwise. */
int tsr_gen_assembly_by_name(const char *name, tsr_gen_assembly *out);
void tsr_gen_assembly_free(tsr_gen_assembly *a);

/* ---- instanced scenes with ground truth (scene.c) ------------------------------------------ */
typedef enum tsr_gen_variant {
  TSR_GEN_ORIGINAL = 0, /* the base shape's mesh */
  TSR_GEN_REMESHED = 1, /* same surface, different mesh (tsr_gen_remesh): congruent as a surface */
  TSR_GEN_BUMP = 2,     /* near miss, tsr_gen_bump(1 % of the diagonal): NOT congruent */
  TSR_GEN_SCALE = 3     /* near miss, scaled by 1.01: NOT congruent */
} tsr_gen_variant;
const char *tsr_gen_variant_name(tsr_gen_variant v); /* "original", "remeshed", "bump", "scale" */

typedef struct tsr_gen_scene_options {
  size_t target_triangles;  /* the scene has at least this many triangles and at most one copy
                               more (but never less than one copy of every base shape);
                               0 = 100000; at most 700 million (2^31 PLY indices) */
  int n_shapes;             /* distinct base shapes, 1..1024; 0 = 8 */
  double mirrored_fraction; /* probability that a copy is mirrored (det -1), in [0,1] */
  double remeshed_fraction; /* probability that a copy is re-meshed (its own mesh), in [0,1] */
  int n_near_miss;          /* near-miss copies (alternately bump and scale), 0..1000000 */
  uint64_t seed;
  int soup;                 /* nonzero: every triangle gets three vertices of its own; else each
                               copy's vertices are shared by its triangles (indexed, default) */
} tsr_gen_scene_options;
/* target 100000, 8 shapes, 25 % mirrored, 10 % re-meshed, 4 near misses, seed 1, indexed. A
 * zeroed struct is also valid: target and shapes then take their defaults, the rest are 0. */
void tsr_gen_scene_options_default(tsr_gen_scene_options *o);

typedef struct tsr_gen_scene_shape {
  tsr_gen_shape_info info; /* name, exact group of the base mesh, facet error */
  double scale;            /* the catalogue shape was scaled by this to make the base mesh */
} tsr_gen_scene_shape;

typedef struct tsr_gen_scene_mesh {
  uint32_t shape;          /* base shape index */
  tsr_gen_variant variant;
  tsr_gen_mesh mesh;       /* in the base shape's frame (original: centred at the origin) */
} tsr_gen_scene_mesh;

typedef struct tsr_gen_scene_copy {
  uint32_t mesh;           /* index into meshes */
  uint32_t shape;          /* = meshes[mesh].shape */
  tsr_gen_variant variant; /* = meshes[mesh].variant */
  int mirrored;            /* det(rotation) == -1 */
  double rotation[9];      /* orthogonal; a mesh point p is placed at rotation*p + translation */
  double translation[3];
  size_t first_vertex;     /* indexed output: this copy's vertices start here */
} tsr_gen_scene_copy;

typedef struct tsr_gen_scene {
  size_t n_shapes;
  tsr_gen_scene_shape *shapes;
  size_t n_meshes;
  tsr_gen_scene_mesh *meshes;  /* meshes[i] for i < n_shapes is shape i's original */
  size_t n_copies;
  tsr_gen_scene_copy *copies;
  size_t n_triangles;          /* output triangles, in output (shuffled) order: */
  uint32_t *triangle_copy;     /*   the copy each comes from (= the ground truth) */
  uint32_t *triangle_local;    /*   its triangle index within that copy's mesh */
  uint8_t *triangle_rotation;  /*   0..2: corners listed starting from this corner */
  size_t n_vertices;           /* output vertices: sum of copy vertex counts, or 3*n_triangles */
  int soup;
  size_t n_distinct_meshes;    /* optimum number of stored meshes for tile instancing: the
                                  shapes' originals + one per re-meshed copy + one per near miss */
  size_t n_mirrored, n_remeshed, n_near_miss;
  double spacing;              /* grid cell size of the layout */
  uint64_t seed;
  int digits;                  /* positions written to the PLY and OBJ rounded to this many
                                  significant digits (3..17); 0 = 17, exact */
} tsr_gen_scene;

/* Builds the scene in memory: base shapes (a fixed mix of the builders above: the sixteen
 * catalogue families first, then prisms, antiprisms, pyramids, propellers and blobs with growing
 * parameters or new seeds, so no two are congruent; each scaled by a random factor in [0.5, 2]),
 * near-miss copies first, then copies in round-robin over the shapes until the target is reached
 * (the first copy of every shape is an unmirrored original, so every base shape appears; later
 * copies are re-meshed and mirrored independently with the given probabilities; a re-meshed copy
 * gets 4 + n/10 splits of its n triangles), uniformly random rotations, a jittered 3D grid with
 * cell size 3 x the largest mesh radius (the bounding spheres of any two copies stay at least
 * half that radius apart, so no two copies can weld), and a global shuffle of the triangles with
 * a random starting corner each. Memory: 9 bytes per output triangle are kept (17 at the peak of
 * the build) plus the meshes. Mirrored copies are listed with their winding reversed, so they
 * stay outward. Deterministic for given options. */
int tsr_gen_scene_build(const tsr_gen_scene_options *options, tsr_gen_scene *out);
void tsr_gen_scene_free(tsr_gen_scene *s);
/* Output triangle t (0 <= t < n_triangles) exactly as written: its three output vertex indices
 * (either may be NULL) and corner positions (9 doubles). */
void tsr_gen_scene_triangle(const tsr_gen_scene *s, size_t t, uint32_t index[3], double corners[9]);

enum {
  TSR_GEN_WRITE_OBJ = 1, /* also <base>.obj (positions with 17 significant digits, or scene.digits) */
  TSR_GEN_WRITE_STL = 2  /* also <base>.stl (binary, float32) */
};
/* Writes, each file atomically (temporary + rename), where <base> is ply_path without a trailing
 * ".ply": ply_path (binary little-endian PLY, float64 positions, int32 indices, the same layout
 * as tsr_write_ply but streamed), <base>.truth.bin (one little-endian uint32 per output
 * triangle: its copy id), <base>.truth.json (scene counts, shapes, meshes, copies with their
 * 3x4 transforms), and the optional OBJ/STL. The PLY is written last, so when it exists its
 * ground truth does too. Returns a tsr_status and fills err (the message names the file). */
tsr_status tsr_gen_scene_write(const tsr_gen_scene *s, const char *ply_path, unsigned flags,
                               tsr_error *err);

/* ---- hierarchical scenes with ground truth (hierarchy.c) ------------------------------------
 * Scenes built from several levels of repeated structure (thesis §8.1 patterns, §9.1-9.3 the
 * hierarchy of instances):
 *   tile   one edge-connected closed mesh (a box, a cylinder, a UV sphere);
 *   part   a chair (seat, back, spherical knob, four legs of revolution: 7 tiles) or a table (top and
 *          four square legs: 5 tiles); tiles of a part touch (contact faces parallel, 1e-5 apart)
 *          without sharing a vertex or an edge;
 *   object a table with `chairs` chairs whose seats touch the underside of the table top, laid out
 *          so that the object is chiral (group C2 for an even number of chairs, C1 otherwise);
 *   group  rows x cols objects on a grid, 2 units apart (group C2 when the object has it, else C1).
 * The scene repeats the top level (`levels` 1: chairs, 2: objects, 3: groups) with random rotations
 * (some mirrored) on a jittered 3D grid, plus `n_near_miss` standalone objects in which one chair
 * is moved along the table edge by 10 x tolerance x the chair's bounding-box diagonal (still
 * touching the table). Every tile instance is one copy of a tsr_gen_scene, numbered as tessera
 * numbers tiles (by lowest output triangle index), so truth.bin maps every triangle to its tile id.
 * The pinwheel layout (layout, leg_*, box_divisions, ...: the options below) puts 4 chairs beside
 * a square table instead (object group C4), with N-gon legs and subdivided boxes (cad_shapes.c),
 * and `row_gap` lays the top level out in rows with one rigid motion of the whole scene.
 * docs/generator.md documents the geometry, the ground truth file and its closed-pattern rule. */
enum { TSR_GEN_HIER_TILE = 0, TSR_GEN_HIER_PART = 1, TSR_GEN_HIER_OBJECT = 2, TSR_GEN_HIER_GROUP = 3 };

typedef struct tsr_gen_hierarchy_options {
  int levels;               /* 1 chairs, 2 objects, 3 groups of objects; 0 = 3 */
  int rows, cols;           /* objects per group (levels 3), 1..64 each; 0 = 2 rows x 3 cols */
  int chairs;               /* chairs per table, 1..12; 0 = 4 */
  double mirrored_fraction; /* probability that a top-level instance (not the first) is mirrored */
  double remeshed_fraction; /* probability that a tile (not in the first top-level instance) is re-meshed */
  int n_near_miss;          /* standalone near-miss objects, 0..1000; needs levels >= 2 */
  size_t target_triangles;  /* at least this many triangles (and at least 2 top-level instances); 0 = 100000; <= 7e8 */
  size_t n_top;             /* exactly this many top-level instances (2..100000), near misses apart,
                               instead of target_triangles; 0 = from target_triangles */
  int segments;             /* segments of the round tiles, a multiple of 4 in [8, 256]; 0 = 8 below a
                               target of 1e5 triangles, 16 from there on */
  double tolerance;         /* relative, in (0, 1e-2]; 0 = 1e-6 */
  int soup;                 /* nonzero: three vertices of its own per triangle */
  int shuffle;              /* nonzero: triangles globally shuffled (random starting corner each) */
  uint64_t seed;
  /* Real-scene parts and layouts (docs/generator.md, "Furniture"). Zero keeps the classic scene. */
  int layout;               /* TSR_GEN_LAYOUT_FACING: chairs face the table from two sides;
                               TSR_GEN_LAYOUT_PINWHEEL: 4 chairs (chairs must be 4), one a side, each
                               turned by 90 degrees about z and offset sideways (object group C4), the
                               chair and table legs one shape "leg" of equal height */
  int leg_sides;            /* pinwheel: 0 = legs are cylinders of `segments` (fans), else N, a multiple
                               of 4 in [12, 100]: N-gon legs as leg_shape / leg_triangulation */
  int leg_shape;            /* TSR_GEN_LEG_TUBE (closed thick-walled tube) or TSR_GEN_LEG_PRISM */
  int leg_triangulation;    /* TSR_GEN_TRI_CHIRAL (8N triangles a tube, mesh group D_N) or
                               TSR_GEN_TRI_SYMMETRIC (fans, D_Nh); surface group D_Nh either way */
  int leg_strip_caps;       /* prism legs: zig-zag strip caps (mesh group C2) instead of fans */
  int box_divisions;        /* 0: box faces as 4-triangle fans; K in 1..16: K x K cells split along
                               diagonals (tsr_gen_grid_box: mesh group D2 or D2d) */
  int no_knob;              /* nonzero: chairs without the knob (6 tiles) */
  double part_gap;          /* gap between a chair's seat and back; 0 = the contact gap; <= 0.05 */
  double seat_clearance;    /* pinwheel: gap between a seat and the table top's edge (and the table
                               leg at its corner); 0 = 0.09; in (0, 0.5] */
  double object_gap;        /* free space between neighbouring objects of a group; 0 = 2; (0, 10] */
  double row_gap;           /* > 0: the top-level instances side by side along y with this free
                               space, unrotated (mirrored ones across x), then the whole scene moved by
                               one random rigid motion; 0: random rotations on a jittered grid */
  int mirrored_last;        /* > 0: exactly the last M of the top-level instances (near misses apart)
                               are mirrored and mirrored_fraction is ignored; M < their number */
  double neighbour_distance;/* > 0: the contacts are every pair of tiles whose surfaces come within
                               this distance, computed from the geometry (the top-level instances
                               must then be farther apart: row_gap > it, or the grid); closed
                               patterns are then not given; 0: the designed contacts */
  int digits;               /* significant digits of the positions the PLY and OBJ hold (3..17), 0 = 17 */
} tsr_gen_hierarchy_options;
enum { TSR_GEN_LAYOUT_FACING = 0, TSR_GEN_LAYOUT_PINWHEEL = 1 };
enum { TSR_GEN_LEG_TUBE = 0, TSR_GEN_LEG_PRISM = 1 };
/* levels 3, 2 x 3 objects, 4 chairs, 25 % mirrored, 10 % re-meshed, 2 near misses, 100000
 * triangles, automatic segments, tolerance 1e-6, indexed, not shuffled, seed 1, the facing
 * layout with the classic parts. */
void tsr_gen_hierarchy_options_default(tsr_gen_hierarchy_options *o);
/* The furniture scene of docs/generator.md: 3 rows (top-level instances, the last mirrored) of
 * 1 x 4 objects, pinwheel layout, closed 40-gon tubes with the chiral triangulation as legs,
 * boxes 3 x 3 a face, no knob, seat-back gap 0.001, seat clearance 0.09, objects 0.05 apart,
 * rows 0.5 apart, contacts for the neighbour distance 0.1, a soup written with 6 significant
 * digits, nothing re-meshed, no near miss, seed 1: 88464 triangles, 348 tiles. */
void tsr_gen_hierarchy_options_furniture(tsr_gen_hierarchy_options *o);

typedef struct tsr_gen_hier_instance {
  double rotation[9];      /* from the unit's reference instance (instance 0): x -> R x + t maps */
  double translation[3];   /*   the reference's tile r onto this instance's tile r (as surfaces) */
  int mirrored;            /* det(rotation) < 0 */
  uint32_t physical;       /* tile units: the tile id; parts/objects/groups: the id the tiles record */
  double frame_rotation[9], frame_translation[3]; /* world placement of the unit's own frame */
} tsr_gen_hier_instance;

typedef struct tsr_gen_hier_unit {
  char name[40];            /* "seat", "back", "knob", "chair_leg", "table_top", "table_leg",
                               "chair", "table", "object", "object_near_miss<k>", "group" */
  int level;                /* TSR_GEN_HIER_* */
  int near_miss;            /* a near-miss object (one instance) */
  uint32_t shape;           /* tile units: the shape index; UINT32_MAX otherwise */
  size_t tiles_per_instance;
  size_t n_instances;       /* sorted by lowest tile id: instance 0 (the reference) holds the lowest */
  tsr_gen_hier_instance *instances;
  uint32_t *tiles;          /* n_instances x tiles_per_instance tile ids, row i = instance i, column r
                               the image of the reference's tile r */
  int n_symmetries;         /* the unit's group as built: maps of the reference instance onto itself */
  double (*symmetries)[12]; /* world coordinates, rotation (row-major 9) then translation (3); identity first */
} tsr_gen_hier_unit;

typedef struct tsr_gen_hier_tile {
  uint32_t shape;           /* = its tile unit index */
  uint32_t part_unit;       /* unit index of its part (chair or table) */
  uint32_t part, object, group; /* physical ids; UINT32_MAX when the level is absent (near-miss
                               objects have no group; levels 1 has no objects) */
  uint32_t top;             /* the top-level placement it belongs to */
  uint8_t mirrored, remeshed, near_miss; /* near_miss: a tile of a moved chair */
  /* the same memberships as unit instances (UINT32_MAX when absent): the instance of its tile unit
   * (unit index = shape), of part_unit, and of object_unit / group_unit */
  uint32_t shape_instance, part_instance, object_unit, object_instance, group_unit, group_instance;
} tsr_gen_hier_tile;

typedef struct tsr_gen_hier_near_miss {
  uint32_t unit;            /* the near-miss object's unit */
  uint32_t object, part;    /* physical object and the moved chair */
  uint32_t slot;            /* the chair's slot in the object (0-based, chairs in unit "object" order) */
  double distance;          /* = 10 x tolerance x the chair's bounding-box diagonal */
  double displacement[3];   /* world vector the chair was moved by */
  double from_rotation[9], from_translation[3]; /* the chair's exact (unmoved) world frame */
} tsr_gen_hier_near_miss;

typedef struct tsr_gen_hier_pattern {
  uint32_t unit;            /* the unit whose reference instance (or part of it) is the pattern */
  char name[48];
  size_t n_tiles;           /* tiles in one instance */
  size_t frequency;         /* maximum number of disjoint instances (sigma = 2) */
  size_t n_instances;       /* all instances, overlapping ones included */
  uint32_t *tiles;          /* the reference instance's tile ids (n_tiles) */
  size_t n_includes;        /* direct sub-patterns (the transitive reduction of inclusion among the
                               closed patterns): pattern index and the number of disjoint instances
                               of it inside this pattern's reference instance */
  uint32_t *includes, *include_counts;
  /* include k's disjoint sub-instances inside this pattern's reference instance: for each, the map
   * from the sub-pattern's reference instance (rotation 9 then translation 3) and its tiles (as a
   * set, the sub-pattern's n_tiles); both concatenated over k in include order */
  double (*include_transforms)[12];
  uint32_t *include_tiles;
} tsr_gen_hier_pattern;

typedef struct tsr_gen_hier_arc {
  uint32_t child;           /* unit index */
  size_t count;             /* instances of the child inside the parent's reference instance */
  uint32_t *instances;      /* their instance indices in the child unit */
} tsr_gen_hier_arc;

typedef struct tsr_gen_hier_node {
  uint32_t unit;            /* UINT32_MAX: the root (the whole scene) */
  size_t n_arcs;
  tsr_gen_hier_arc *arcs;
} tsr_gen_hier_node;

typedef struct tsr_gen_hierarchy {
  tsr_gen_scene scene;      /* scene.copies[i] is tile i; scene.meshes[k] for k < n_shapes are the shapes */
  tsr_gen_hierarchy_options options; /* as used, defaults resolved */
  size_t n_tiles;
  tsr_gen_hier_tile *tiles;
  size_t n_units;
  tsr_gen_hier_unit *units;
  size_t n_contacts;
  uint32_t (*contacts)[2];  /* tile pairs (a < b), sorted: the designed touching ones, or with
                               neighbour_distance > 0 every pair within it (from the geometry); no
                               other pair of tiles comes closer than min_separation */
  size_t n_near_miss;
  tsr_gen_hier_near_miss *near_misses;
  size_t n_patterns;        /* closed sigma=2 patterns by the documented rule (docs/generator.md); 0
                               when patterns_given is 0 */
  tsr_gen_hier_pattern *patterns;
  size_t n_nodes;           /* the construction hierarchy: the root (node 0), then every unit above
                               the tiles, each referring to the units one level down */
  tsr_gen_hier_node *nodes;
  size_t n_top;             /* top-level placements (groups, objects or chairs, then near-miss objects) */
  size_t n_parts, n_objects, n_groups; /* physical counts */
  int chairs_per_object;
  double contact_gap;       /* distance between touching tiles */
  double min_separation;    /* lower bound (bounding boxes) of the distance between two tiles of one
                               top-level instance that do not touch */
  double instance_gap;      /* lower bound of the distance between objects (and top-level instances) */
  double diagonal;          /* bounding-box diagonal of the whole scene */
  tsr_gen_symmetry *mesh_groups; /* per shape: the group of its base mesh (scene.shapes[k].info.symmetry
                               is the group of its surface; they differ for diagonal-split meshes) */
  int patterns_given;       /* 0: the closed-pattern rule does not apply (n_patterns = 0, "null") */
  double neighbour_distance;/* the distance the contacts are for (options.neighbour_distance), or 0:
                               the designed contacts at contact_gap */
  double max_contact_distance; /* neighbour_distance > 0: the largest distance of a listed pair
                               (min_separation is then the smallest of an unlisted one) */
  double min_vertex_distance; /* neighbour_distance > 0: the smallest distance between vertices of two
                               tiles of a listed pair (a weld tolerance must stay below it) */
  double rounding;          /* bound of |written - exact| per coordinate (0 with 17 digits) */
  double motion[12];        /* the rigid motion applied to the whole scene (identity on the grid) */
} tsr_gen_hierarchy;

/* Builds the scene and its truth in memory (deterministic for given options). TSR_GEN_EARG for
 * an option out of range (near misses with levels 1 included). */
int tsr_gen_hierarchy_build(const tsr_gen_hierarchy_options *options, tsr_gen_hierarchy *out);
void tsr_gen_hierarchy_free(tsr_gen_hierarchy *h);
/* Writes <base>.hierarchy.json (the ground truth, docs/generator.md), then everything
 * tsr_gen_scene_write writes (<base>.truth.bin: the tile id of every triangle, <base>.truth.json,
 * optional OBJ/STL, the PLY last). Each file atomically. */
tsr_status tsr_gen_hierarchy_write(const tsr_gen_hierarchy *h, const char *ply_path, unsigned flags,
                                   tsr_error *err);
/* ---- one CAD-like part with several triangulations (cad_part.c) ---------------------------- */
typedef struct tsr_gen_cad_options {
  int copies;          /* N copies of the part, 1..100000 */
  int triangulations;  /* T distinct triangulations of its surface, 1..1000; copy c uses c mod T */
  int mirrored;        /* K of the N copies (spread evenly) are mirror images, 0..N */
  uint64_t seed;
  int soup;            /* as tsr_gen_scene_options.soup */
} tsr_gen_cad_options;
/* Builds the scene (one shape "cad_part", group C1, chiral; meshes[i] its triangulation i, i > 0
 * "remeshed"; n_distinct_meshes = min(T, N)) for tsr_gen_scene_write. TSR_GEN_EARG for options
 * out of range. Free with tsr_gen_scene_free. Deterministic for given options. */
int tsr_gen_cad_scene_build(const tsr_gen_cad_options *options, tsr_gen_scene *out);

/* Writes one mesh as binary PLY (float64) atomically through tsr_write_ply. */
tsr_status tsr_gen_mesh_write_ply(const tsr_gen_mesh *m, const char *path, const char *comment,
                                  tsr_error *err);

/* ---- instanced glTF (gltf_instanced.c) ----------------------------------------------------
 * A glTF 2.0 scene (.gltf with the buffer as a base64 data URI, or .glb) of n_meshes asymmetric
 * blobs (tsr_gen_blob of blob_level: 20*4^level triangles) scaled by `scale`, translated by
 * `offset` along a random direction and stored once each in float32, and a node tree of
 * `levels` levels with `branching` children per node (branching^levels leaves; the leaves use
 * the meshes round-robin). Every node carries a float32 column-major `matrix`: a uniform random
 * rotation and a translation uniform in [-spread, spread]^3, rounded entry by entry to float32
 * (and printed with matrix_digits significant digits, 3..9).
 * Also writes <base>.truth.json (base: path without .gltf/.glb): counts (meshes, nodes,
 * instances, stored_triangles = the file's own instanced triangles, flat_triangles), every leaf
 * with its mesh and its world matrix composed in double, and max_orthogonality_error =
 * max |W^T W - I| over the leaves' linear parts. Deterministic for given options; both files
 * atomic. Returns a tsr_status (TSR_ERR_ARGUMENT for options out of range: n_meshes 1..64, at
 * most the number of leaves; levels 1..16; branching 1..16; blob_level 1..4; at most 100000
 * nodes). */
typedef struct tsr_gen_gltf_instanced_options {
  int n_meshes, levels, branching, blob_level;
  int matrix_digits; /* significant digits of the written matrix entries: 9 (default) writes the
                        float32 values exactly; fewer emulates exporters that print 6 or 7 */
  double offset, scale, spread;
  uint64_t seed;
} tsr_gen_gltf_instanced_options;
typedef struct tsr_gen_gltf_instanced_truth {
  size_t n_meshes, n_nodes, n_instances, stored_triangles, flat_triangles;
  double max_orthogonality_error;
} tsr_gen_gltf_instanced_truth;
tsr_status tsr_gen_gltf_instanced_write(const tsr_gen_gltf_instanced_options *options, const char *path,
                                        tsr_gen_gltf_instanced_truth *truth, tsr_error *err);

#ifdef __cplusplus
}
#endif
#endif
