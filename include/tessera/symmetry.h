/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — the complete symmetry group of a shape (thesis §4.4, §3.1).
 *
 * Every isometry about the shape's centroid that maps it onto itself within a tolerance:
 * mirror planes, k-fold rotations, rotoreflections, the central inversion, and the continuous
 * cases (revolution about an axis, spherical). Method:
 *  1. candidate axes: common zeros of the tangential gradients of M^{2p} (sym_axes.c), orders
 *     raised automatically when low orders are constant (nearly isotropic shapes, §4.5.5);
 *  2. parameters: the coefficients rotated to each candidate axis say which mirrors,
 *     rotations and rotoreflections the moment functions have (§4.4.2; sym_params.c). Folds
 *     above 2P are invisible to the moments (they look like revolution): then the shape decides,
 *     by d_A at every fold up to the number of vertices and at irrational angles;
 *  3. verification: d_A of eq. 4.8 (vertices to the transformed surface, both ways) on the
 *     device (tessera/distance.h); accepted when d_A <= tolerance x bounding-box diagonal;
 *  4. the group: verified elements closed under composition (what composition adds is verified
 *     too), named in Schoenflies notation (sym_group.c).
 *
 * Matrices are 3x3 row-major orthogonal, acting on s - centroid. */
#ifndef TESSERA_SYMMETRY_H
#define TESSERA_SYMMETRY_H

#include <stddef.h>
#include <stdint.h>

#include "tessera/device.h"
#include "tessera/moments.h"
#include "tessera/soup.h"
#include "tessera/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tsr_sym_kind {
  TSR_SYM_IDENTITY = 0,
  TSR_SYM_ROTATION,       /* angle 2π·power/fold about axis */
  TSR_SYM_MIRROR,         /* plane with normal `axis` */
  TSR_SYM_INVERSION,      /* s -> -s */
  TSR_SYM_ROTOREFLECTION, /* rotation by angle about axis, then the mirror normal to axis */
  /* continuous families (one entry stands for infinitely many elements) */
  TSR_SYM_REVOLUTION,     /* every rotation about axis */
  TSR_SYM_MIRROR_PENCIL,  /* every mirror plane containing axis */
  TSR_SYM_HALF_TURN_FAN,  /* every 2-fold axis perpendicular to axis */
  TSR_SYM_ALL_ROTATIONS   /* every rotation (spherical) */
} tsr_sym_kind;

typedef struct tsr_sym_element {
  tsr_sym_kind kind;
  double matrix[9];  /* the isometry (identity for the continuous families) */
  double axis[3];    /* unit; rotation/rotoreflection axis or mirror normal; sign canonical */
  double angle;      /* radians in [0, 2π); 0 for mirrors, π for the inversion */
  int fold;          /* angle = 2π·power/fold in lowest terms (0 if not a rational multiple) */
  int power;
  double distance;   /* measured d_A (absolute units); 0 for the identity */
} tsr_sym_element;

typedef struct tsr_symmetry_options {
  double tolerance;  /* ε: accept A when d_A <= ε·diagonal; 0 = 1e-6 (exact CAD; scans want 1e-2) */
  int max_order;     /* highest moment order used, 2..10; 0 = 10 */
  int max_fold;      /* largest fold searched beyond the moments' reach; 0 = min(number of vertices, 4096) */
  int max_elements;  /* cap on the listed group; 0 = 4096 */
  int max_candidates;/* budget of candidate isometries verified on the shape; 0 = 20000. When it runs
                        out the elements found so far are returned with closed = 0 */
} tsr_symmetry_options;

typedef struct tsr_symmetry {
  char group[16];        /* Schoenflies: C1 Cs Ci Cn Cnv Cnh Dn Dnd Dnh S2n T Td Th O Oh I Ih Cinfv Dinfh K Kh */
  int order;             /* number of elements, 0 for a continuous group */
  int continuous;        /* 0 finite, 1 axial (revolution), 2 spherical */
  double principal_axis[3]; /* unit; the axis of highest fold (or revolution), 0 when none */
  size_t n_elements;
  tsr_sym_element *elements; /* identity first; for continuous groups the families and the
                                discrete extras (mirror normal to the axis, inversion) */
  double frame[9];       /* canonical frame (rows e1, e2, e3), see tsr_symmetry_frame */
  double centroid[3];
  double diagonal;       /* bounding-box diagonal of the shape */
  double tolerance;      /* absolute tolerance used: ε·diagonal */
  int closed;            /* 1 when every composition of verified elements verified too */
  int orders_used;       /* bit p set when order 2p gave candidate axes */
  size_t n_candidates;   /* candidate elements tested on the shape */
  size_t n_vertices;     /* query points used for d_A */
  double time_moments_s, time_axes_s, time_parameters_s, time_verification_s, time_group_s;
} tsr_symmetry;

/* The group of the shape made of the soup triangles `triangles[0..n)` (all of the soup when
 * triangles == NULL), skipping those flagged in `degenerate` (may be NULL). Moments are
 * computed here unless `moments` (one shape, m->P = 5 preferred) is given. Errors:
 * TSR_ERR_ARGUMENT, TSR_ERR_EMPTY (no area), TSR_ERR_MEMORY, TSR_ERR_OPENCL. */
tsr_status tsr_symmetry_detect(const tsr_soup *soup, const uint32_t *triangles, size_t n, const uint8_t *degenerate,
                               const tsr_moments *moments, size_t moment_shape, const tsr_symmetry_options *options,
                               tsr_device *device, tsr_symmetry *out, tsr_error *err);
void tsr_symmetry_free(tsr_symmetry *s);

/* The group of every tile (out[k] for tile k; out holds tiles->n_tiles structs, each freed with
 * tsr_symmetry_free). `moments` must be the per-tile moments of these tiles. Tiles with fewer
 * than 20 000 triangles run in parallel on the C path (one thread each: kernel launches would
 * cost more than they save), larger ones one after the other on `device`. Zero-area tiles
 * get group "C1" with no element. Errors as tsr_symmetry_detect (the first failing tile). */
struct tsr_tiles;
tsr_status tsr_symmetry_of_tiles(const tsr_soup *soup, const struct tsr_tiles *tiles, const tsr_moments *moments,
                                 const tsr_symmetry_options *options, tsr_device *device, tsr_symmetry *out,
                                 tsr_error *err);

/* Schoenflies name of a set of isometries (identity included or not), and the group order
 * that name implies (0 for continuous names). principal_axis may be NULL. */
int tsr_symmetry_name(const tsr_sym_element *elements, size_t n, char name[16], double principal_axis[3]);
int tsr_schoenflies_order(const char *name);

/* Kind, axis, angle and fold of an orthogonal matrix. */
void tsr_sym_classify(const double M[9], tsr_sym_element *e);

#ifdef __cplusplus
}
#endif
#endif
