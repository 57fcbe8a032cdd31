/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Hierarchical scenes with ground truth: tiles -> parts (chairs, tables) -> objects (a table with
 * its chairs) -> groups (objects on a grid) -> the scene (groups repeated, some mirrored), plus
 * near misses (a chair moved by 10 x the tolerance) and re-meshed tiles. It is the test scene of
 * the local-symmetry, pattern and hierarchy stages and follows the vocabulary of A. Martinet's
 * thesis (2007): tiles and the neighbourhood graph G_N (§8.1), patterns, instances, frequency
 * (Definitions 11-13) and closed patterns (Definition 18), the hierarchy of instances (§9.1-9.3).
 *
 * The scene is stored as a tsr_gen_scene (one copy per tile, streamed writers of scene.c), with
 * the copies renumbered the way tessera numbers tiles (by lowest output triangle index), so
 * truth.bin gives the tile id of every triangle. The hierarchy truth (every tile's part, object
 * and group; every unit's instances with their transforms from the reference instance and their
 * tiles; the units' own symmetry groups; the designed contacts; the near misses; the closed
 * patterns) is kept in memory for the tests and written as <base>.hierarchy.json
 * (docs/generator.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "atomic_file.h"
#include "tsr_gen.h"

#define CONTACT_GAP 1e-5        /* distance between touching tiles (<< any neighbour distance) */
#define OBJECT_GAP 2.0          /* free space between neighbouring objects of a group */
#define TOP_GAP 4.0             /* free space between the bounding spheres of top-level instances */
#define MAX_TARGET_TRIANGLES 700000000u

/* ---- rigid transforms -------------------------------------------------------------------- */
typedef struct xform {
  double R[9], t[3];
} xform;

static void xf_identity(xform *x) {
  tsr_gen_mat_identity(x->R);
  x->t[0] = x->t[1] = x->t[2] = 0.0;
}

static void xf_translation(xform *x, double tx, double ty, double tz) {
  xf_identity(x);
  x->t[0] = tx, x->t[1] = ty, x->t[2] = tz;
}

/* ab = a o b (b applied first). ab may alias neither. */
static void xf_compose(const xform *a, const xform *b, xform *ab) {
  xform r;
  tsr_gen_mat_mul(a->R, b->R, r.R);
  tsr_gen_mat_vec(a->R, b->t, r.t);
  for (int k = 0; k < 3; ++k) r.t[k] += a->t[k];
  *ab = r;
}

/* Inverse of an isometry: R^T, -R^T t. */
static void xf_inverse(const xform *a, xform *inv) {
  xform r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.R[3 * i + j] = a->R[3 * j + i];
  tsr_gen_mat_vec(r.R, a->t, r.t);
  for (int k = 0; k < 3; ++k) r.t[k] = -r.t[k];
  *inv = r;
}

static void xf_point(const xform *a, const double p[3], double q[3]) {
  double r[3];
  tsr_gen_mat_vec(a->R, p, r);
  for (int k = 0; k < 3; ++k) q[k] = r[k] + a->t[k];
}

static const double ROT_Z_PI[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double MIRROR_X[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double MIRROR_Y[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1};
static const double MIRROR_Z[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};

/* ---- tile shapes ------------------------------------------------------------------------- */
enum { SHAPE_SEAT, SHAPE_BACK, SHAPE_KNOB, SHAPE_CHAIR_LEG, SHAPE_TABLE_TOP, SHAPE_TABLE_LEG, N_SHAPES };
static const char *const SHAPE_NAMES[N_SHAPES] = {"seat", "back", "knob", "chair_leg", "table_top", "table_leg"};

/* Adds the planar quad a,b,c,d (a fan around its centre) oriented so that its normal points
 * along `outward`. */
static void box_face(tsr_gen_builder *b, uint32_t q0, uint32_t q1, uint32_t q2, uint32_t q3, const double outward[3]) {
  if (b->failed) return;
  const double *p0 = b->mesh.positions + 3 * (size_t)q0, *p1 = b->mesh.positions + 3 * (size_t)q1,
               *p2 = b->mesh.positions + 3 * (size_t)q2;
  double u[3], v[3];
  for (int k = 0; k < 3; ++k) u[k] = p1[k] - p0[k], v[k] = p2[k] - p0[k];
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  if (n[0] * outward[0] + n[1] * outward[1] + n[2] * outward[2] > 0) tsr_gen_builder_quad(b, q0, q1, q2, q3);
  else tsr_gen_builder_quad(b, q3, q2, q1, q0);
}

/* Axis-aligned box ax x ay x az centred at the origin, every face a 4-triangle fan around its
 * centre (24 triangles, 14 vertices). Group D2h (mirrors x, y, z), D4h when ax == ay (ax, ay, az
 * must then differ from each other otherwise: no cube). */
static int make_box(double ax, double ay, double az, tsr_gen_mesh *out, tsr_gen_symmetry *sym) {
  tsr_gen_builder b = {0};
  uint32_t c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = tsr_gen_builder_vertex(&b, (i & 1 ? 0.5 : -0.5) * ax, (i & 2 ? 0.5 : -0.5) * ay, (i & 4 ? 0.5 : -0.5) * az);
  const double px[3] = {1, 0, 0}, mx[3] = {-1, 0, 0}, py[3] = {0, 1, 0}, my[3] = {0, -1, 0}, pz[3] = {0, 0, 1},
               mz[3] = {0, 0, -1};
  box_face(&b, c[1], c[3], c[7], c[5], px);
  box_face(&b, c[0], c[4], c[6], c[2], mx);
  box_face(&b, c[2], c[6], c[7], c[3], py);
  box_face(&b, c[0], c[1], c[5], c[4], my);
  box_face(&b, c[4], c[5], c[7], c[6], pz);
  box_face(&b, c[0], c[2], c[3], c[1], mz);
  int rc = tsr_gen_builder_finish_shape(&b, out);
  if (rc) return rc;
  if (ax == ay) {
    tsr_gen_symmetry_init(sym, "D4h", 16);
    double c4[9], z[3] = {0, 0, 1};
    tsr_gen_mat_rotation(z, M_PI / 2, c4);
    /* exact entries: cos(pi/2) is not exactly 0 in floating point */
    for (int i = 0; i < 9; ++i) c4[i] = round(c4[i]);
    tsr_gen_symmetry_add(sym, c4);
  } else {
    tsr_gen_symmetry_init(sym, "D2h", 8);
    tsr_gen_symmetry_add(sym, MIRROR_Y);
  }
  tsr_gen_symmetry_add(sym, MIRROR_X);
  tsr_gen_symmetry_add(sym, MIRROR_Z);
  return TSR_GEN_OK;
}

static void scale_axes(tsr_gen_mesh *m, double sx, double sy, double sz) {
  for (size_t v = 0; v < m->n_vertices; ++v) m->positions[3 * v] *= sx, m->positions[3 * v + 1] *= sy, m->positions[3 * v + 2] *= sz;
  tsr_gen_mesh_center(m);
}

/* Geometry of one object (all lengths in scene units; z up, floor z = 0). */
typedef struct layout {
  int segments, rings;
  int pinwheel;                              /* TSR_GEN_LAYOUT_PINWHEEL */
  int leg_sides, leg_shape, leg_triangulation, leg_strip_caps, box_divisions, knob;
  double g;                                  /* contact gap */
  double part_gap;                           /* seat - back */
  double leg_r, leg_r_in, leg_h, leg_at;     /* chair legs: radius (inner: tubes), height, |x| = |y| of their axes */
  double seat_w, seat_h, seat_z;             /* seat: width (square), thickness, centre height */
  double back_w, back_d, back_h, back_y, back_z;
  double knob_r, knob_z;
  double table_w, table_d, table_t, table_z; /* top: width (x), depth (y), thickness, centre height */
  double tleg_w, tleg_h, tleg_at_x, tleg_at_y; /* table legs: square width (classic), height, axes */
  double pitch, offset;                      /* chairs along a table side (facing); sideways offset (pinwheel) */
  int chairs, plus_side, minus_side;
  double chair_y;                            /* |y| of a chair frame's origin */
  double clearance;                          /* pinwheel: seat to the table top's edge */
  double half_extent;                        /* pinwheel: half the object's (square) bounding box */
} layout;

static void make_layout(const tsr_gen_hierarchy_options *o, layout *L) {
  memset(L, 0, sizeof *L);
  L->segments = o->segments;
  L->rings = o->segments / 2 + 1; /* odd: no equator ring, so the knob has no vertex right above the back */
  L->g = CONTACT_GAP;
  L->part_gap = o->part_gap > 0 ? o->part_gap : CONTACT_GAP;
  L->knob = !o->no_knob;
  L->box_divisions = o->box_divisions;
  L->leg_sides = o->leg_sides, L->leg_shape = o->leg_shape, L->leg_triangulation = o->leg_triangulation;
  L->leg_strip_caps = o->leg_strip_caps;
  L->chairs = o->chairs;
  L->knob_r = 0.07;
  if (o->layout == TSR_GEN_LAYOUT_PINWHEEL) {
    /* One leg shape for chairs and table (so the seat and the table top lie at the same height),
     * chairs beside the table rather than under it. */
    L->pinwheel = 1;
    L->leg_r = 0.03, L->leg_r_in = 0.022, L->leg_h = 0.45;
    L->seat_w = 0.5, L->seat_h = 0.05, L->seat_z = L->leg_h + L->g + 0.5 * L->seat_h;
    L->leg_at = 0.5 * L->seat_w - 0.05;
    double seat_top = L->leg_h + L->g + L->seat_h;
    /* The back stands on the seat inside the band 0.005 .. 0.025 from its rear edge, and no grid
     * line of a seat of K <= 16 cells lies there (the first is at 1/16 of the depth): where the
     * back touches the seat (part gap = contact gap), its vertices stay >= 0.005 from the seat's
     * laterally, far above any weld tolerance (the contact gap alone would not be). */
    L->back_w = L->seat_w - 0.06, L->back_d = 0.02, L->back_h = 0.45;
    L->back_y = -0.5 * L->seat_w + 0.005 + 0.5 * L->back_d;
    L->back_z = seat_top + L->part_gap + 0.5 * L->back_h;
    L->table_w = L->table_d = 1.0, L->table_t = 0.05;
    L->table_z = L->leg_h + L->g + 0.5 * L->table_t;
    L->tleg_h = L->leg_h;
    /* legs flush with the top's edges: an N-gon with a corner on +x and N % 4 == 0 (a cylinder's
     * segments likewise) reaches exactly leg_r along the axes */
    L->tleg_at_x = L->tleg_at_y = 0.5 * L->table_w - L->leg_r;
    L->clearance = o->seat_clearance > 0 ? o->seat_clearance : 0.09;
    /* sideways offset: the seat reaches past the table leg at its corner (so it comes within the
     * clearance of it) and stays short of the seat's own half width (so that the backs of the
     * chairs of neighbouring objects face each other across the object gap) */
    L->offset = 0.46 * L->seat_w;
    L->chair_y = 0.5 * L->table_d + L->clearance + 0.5 * L->seat_w;
    L->half_extent = L->chair_y + 0.5 * L->seat_w;
    L->plus_side = L->minus_side = 0;
    return;
  }
  L->leg_r = 0.05, L->leg_h = 0.5, L->leg_at = 0.38;
  L->seat_w = 1.0, L->seat_h = 0.12, L->seat_z = L->leg_h + L->g + 0.5 * L->seat_h;
  double seat_top = L->leg_h + L->g + L->seat_h;
  L->back_w = 0.9, L->back_d = 0.08, L->back_h = 0.8, L->back_y = 0.42;
  L->back_z = seat_top + L->part_gap + 0.5 * L->back_h;
  L->plus_side = (L->chairs + 1) / 2, L->minus_side = L->chairs / 2;
  L->pitch = 1.3, L->offset = 0.15 * L->pitch;
  double xmax = 0.5 * (L->plus_side - 1) * L->pitch + L->offset;
  L->table_w = 2.0 * (xmax + 0.5 * L->seat_w + 0.4);
  L->table_d = 1.6, L->table_t = 0.08;
  L->table_z = seat_top + L->g + 0.5 * L->table_t;
  L->tleg_w = 0.1, L->tleg_h = seat_top; /* top face 1 gap below the table top */
  L->tleg_at_x = 0.5 * L->table_w - 0.1, L->tleg_at_y = 0.5 * L->table_d - 0.1;
  L->chair_y = 0.5 * L->table_d + 0.5 * L->seat_w - 0.3; /* the seat reaches 0.3 under the table */
}

/* x of chair j on the +y side (0 <= j < plus_side); the -y side has chair j at -x. The offset makes
 * the layout chiral: no mirror maps the chair positions onto themselves. */
static double chair_x(const layout *L, int j) { return (j - 0.5 * (L->plus_side - 1)) * L->pitch + L->offset; }

static int box_shape(const layout *L, double ax, double ay, double az, tsr_gen_mesh *mesh, tsr_gen_symmetry *surface,
                     tsr_gen_symmetry *mesh_group) {
  if (L->box_divisions > 0) return tsr_gen_grid_box(ax, ay, az, L->box_divisions, mesh, mesh_group, surface);
  int rc = make_box(ax, ay, az, mesh, surface);
  if (!rc) *mesh_group = *surface;
  return rc;
}

/* Base mesh of a tile shape, its surface group (info->symmetry) and its mesh group. */
static int make_shape(int shape, const layout *L, tsr_gen_mesh *mesh, tsr_gen_shape_info *info, tsr_gen_symmetry *mesh_group) {
  memset(info, 0, sizeof *info);
  int rc = TSR_GEN_OK, same_groups = 1;
  tsr_gen_symmetry *sym = &info->symmetry;
  const char *name = SHAPE_NAMES[shape];
  switch (shape) {
  case SHAPE_SEAT: rc = box_shape(L, L->seat_w, L->seat_w, L->seat_h, mesh, sym, mesh_group), same_groups = 0; break;
  case SHAPE_BACK: rc = box_shape(L, L->back_w, L->back_d, L->back_h, mesh, sym, mesh_group), same_groups = 0; break;
  case SHAPE_TABLE_TOP: rc = box_shape(L, L->table_w, L->table_d, L->table_t, mesh, sym, mesh_group), same_groups = 0; break;
  case SHAPE_TABLE_LEG: rc = box_shape(L, L->tleg_w, L->tleg_w, L->tleg_h, mesh, sym, mesh_group), same_groups = 0; break;
  case SHAPE_CHAIR_LEG:
    if (L->pinwheel) name = "leg"; /* chairs and table share it */
    if (L->leg_sides > 0) {
      same_groups = 0;
      if (L->leg_shape == TSR_GEN_LEG_PRISM)
        rc = tsr_gen_sided_prism(L->leg_sides, L->leg_r, L->leg_h, L->leg_triangulation, L->leg_strip_caps, mesh,
                                 mesh_group, sym);
      else rc = tsr_gen_walled_tube(L->leg_sides, L->leg_r, L->leg_r_in, L->leg_h, L->leg_triangulation, mesh, mesh_group, sym);
      break;
    }
    rc = tsr_gen_cylinder(L->segments, mesh, sym, NULL);
    if (!rc) scale_axes(mesh, L->leg_r, L->leg_r, L->leg_h / 2.5);
    snprintf(info->round_group, sizeof info->round_group, "Dinfh");
    break;
  case SHAPE_KNOB: {
    rc = tsr_gen_uv_sphere(L->segments, L->rings, mesh, sym, NULL);
    if (rc) break;
    scale_axes(mesh, L->knob_r, L->knob_r, L->knob_r);
    /* Axis along x: the lowest point is then an edge (odd rings), not a pole vertex that would sit
     * 1e-5 above the back's centre vertex and weld to it. */
    const double R[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0};
    double RT[9] = {0, 0, -1, 0, 1, 0, 1, 0, 0};
    tsr_gen_mesh_transform(mesh, R, NULL);
    for (int g = 0; g < sym->n_generators; ++g) {
      double tmp[9];
      tsr_gen_mat_mul(R, sym->generators[g], tmp);
      tsr_gen_mat_mul(tmp, RT, sym->generators[g]);
    }
    snprintf(info->round_group, sizeof info->round_group, "Kh");
    break;
  }
  default: return TSR_GEN_EARG;
  }
  if (rc) return rc;
  if (same_groups) *mesh_group = *sym;
  snprintf(info->name, sizeof info->name, "%s", name);
  return TSR_GEN_OK;
}

/* ---- unit types (templates) -------------------------------------------------------------- */
typedef struct child {
  int is_tile;
  int index; /* shape, or unit type */
  xform xf;  /* placement in the parent's frame */
} child;

typedef struct unit_type {
  char name[40];
  int level, near_miss;
  size_t n_children;
  child *children;
  size_t n_contacts;
  uint32_t (*contacts)[2]; /* pairs of tile slots of one instance (DFS order), touching */
  size_t tiles;            /* tiles per instance */
  size_t triangles;        /* triangles per instance (original meshes) */
  int n_local;             /* the group as built, in the type's frame */
  xform *local;
  /* instances, in emission order */
  size_t n_inst, cap_inst;
  xform *inst_frame;
  size_t *inst_first;      /* first construction tile */
  uint32_t *inst_physical;
} unit_type;

static void type_free(unit_type *t) {
  free(t->children);
  free(t->contacts);
  free(t->local);
  free(t->inst_frame);
  free(t->inst_first);
  free(t->inst_physical);
  memset(t, 0, sizeof *t);
}

static int type_add_child(unit_type *t, int is_tile, int index, const xform *xf) {
  child *c = realloc(t->children, (t->n_children + 1) * sizeof *c);
  if (!c) return TSR_GEN_ENOMEM;
  t->children = c;
  c[t->n_children].is_tile = is_tile, c[t->n_children].index = index, c[t->n_children].xf = *xf;
  t->n_children++;
  return TSR_GEN_OK;
}

static int type_add_contact(unit_type *t, size_t a, size_t b) {
  uint32_t (*c)[2] = realloc(t->contacts, (t->n_contacts + 1) * sizeof *c);
  if (!c) return TSR_GEN_ENOMEM;
  t->contacts = c;
  c[t->n_contacts][0] = (uint32_t)a, c[t->n_contacts][1] = (uint32_t)b;
  t->n_contacts++;
  return TSR_GEN_OK;
}

static int type_set_group(unit_type *t, int n, const double (*R)[9], const double *pivot) {
  t->local = calloc((size_t)n, sizeof *t->local);
  if (!t->local) return TSR_GEN_ENOMEM;
  t->n_local = n;
  for (int i = 0; i < n; ++i) {
    /* x -> R (x - pivot) + pivot */
    memcpy(t->local[i].R, R[i], sizeof R[i]);
    double rp[3];
    tsr_gen_mat_vec(R[i], pivot, rp);
    for (int k = 0; k < 3; ++k) t->local[i].t[k] = pivot[k] - rp[k];
  }
  return TSR_GEN_OK;
}

/* ---- the builder ------------------------------------------------------------------------- */
typedef struct build_tile {
  uint32_t shape, mesh;
  xform world;
  uint32_t part_unit, part, object, group, top;
  uint8_t remeshed, near_miss;
} build_tile;

enum { T_CHAIR, T_TABLE, T_OBJECT, T_GROUP, T_FIXED }; /* near-miss objects follow T_FIXED - 1 */

typedef struct builder {
  tsr_gen_hierarchy_options o;
  layout L;
  tsr_gen_rng rng;
  tsr_gen_scene *s;
  size_t mesh_cap;
  size_t n_types;
  unit_type *types;
  size_t n_tiles, cap_tiles;
  build_tile *tiles;
  size_t n_contacts, cap_contacts;
  uint32_t (*contacts)[2];
  uint32_t n_parts, n_objects, n_groups;
  int remesh_allowed;
  int near_miss_tile;
  uint32_t top;
  int shape_of[N_SHAPES];  /* scene shape of each tile kind (-1: not in the scene) */
  double object_gap;
} builder;

static int grow(void **p, size_t *cap, size_t need, size_t elem) {
  if (need <= *cap) return 0;
  size_t c = *cap ? *cap : 16;
  while (c < need) {
    if (c > SIZE_MAX / 2) return -1;
    c *= 2;
  }
  if (c > SIZE_MAX / elem) return -1;
  void *q = realloc(*p, c * elem);
  if (!q) return -1;
  *p = q, *cap = c;
  return 0;
}

static int add_scene_mesh(builder *B, uint32_t shape, tsr_gen_variant v, tsr_gen_mesh *mesh) {
  tsr_gen_scene *s = B->s;
  if (grow((void **)&s->meshes, &B->mesh_cap, s->n_meshes + 1, sizeof *s->meshes)) return TSR_GEN_ENOMEM;
  tsr_gen_scene_mesh *m = &s->meshes[s->n_meshes++];
  m->shape = shape, m->variant = v, m->mesh = *mesh;
  memset(mesh, 0, sizeof *mesh);
  return TSR_GEN_OK;
}

typedef struct ids {
  uint32_t part_unit, part, object, group;
} ids;

static int emit_tile(builder *B, int shape, const xform *world, const ids *id) {
  if (B->n_tiles >= UINT32_MAX - 1) return TSR_GEN_ENOMEM;
  if (grow((void **)&B->tiles, &B->cap_tiles, B->n_tiles + 1, sizeof *B->tiles)) return TSR_GEN_ENOMEM;
  build_tile *t = &B->tiles[B->n_tiles];
  memset(t, 0, sizeof *t);
  t->shape = (uint32_t)shape, t->mesh = (uint32_t)shape, t->world = *world;
  t->part_unit = id->part_unit, t->part = id->part, t->object = id->object, t->group = id->group, t->top = B->top;
  t->near_miss = (uint8_t)B->near_miss_tile;
  /* The random draw happens for every tile so that the scene does not depend on F's value elsewhere. */
  double u = tsr_gen_rng_uniform(&B->rng);
  if (B->remesh_allowed && u < B->o.remeshed_fraction) {
    tsr_gen_mesh mesh;
    int rc = tsr_gen_mesh_copy(&B->s->meshes[shape].mesh, &mesh);
    if (rc) return rc;
    size_t splits = 2 + mesh.n_triangles / 10;
    rc = tsr_gen_remesh(&mesh, tsr_gen_mix_seed(B->o.seed, 0x4E5E5000000ull + B->n_tiles), splits);
    if (!rc) rc = add_scene_mesh(B, (uint32_t)shape, TSR_GEN_REMESHED, &mesh);
    if (rc) {
      tsr_gen_mesh_free(&mesh);
      return rc;
    }
    t->mesh = (uint32_t)(B->s->n_meshes - 1);
    t->remeshed = 1;
    B->s->n_remeshed++;
  }
  B->n_tiles++;
  return TSR_GEN_OK;
}

static int emit(builder *B, int type, const xform *world, ids id) {
  unit_type *T = &B->types[type];
  size_t first = B->n_tiles;
  uint32_t physical = 0;
  if (T->level == TSR_GEN_HIER_PART) id.part_unit = (uint32_t)type, id.part = physical = B->n_parts++;
  else if (T->level == TSR_GEN_HIER_OBJECT) id.object = physical = B->n_objects++;
  else if (T->level == TSR_GEN_HIER_GROUP) id.group = physical = B->n_groups++;
  for (size_t c = 0; c < T->n_children; ++c) {
    const child *ch = &T->children[c];
    xform w;
    xf_compose(world, &ch->xf, &w);
    int saved = B->near_miss_tile;
    if (!ch->is_tile && T->near_miss && (int)c == (int)T->n_children - 1) B->near_miss_tile = 1; /* the moved chair is the last child */
    int rc = ch->is_tile ? emit_tile(B, ch->index, &w, &id) : emit(B, ch->index, &w, id);
    B->near_miss_tile = saved;
    if (rc) return rc;
  }
  if (B->n_tiles - first != T->tiles) return TSR_GEN_EFAIL;
  for (size_t k = 0; k < T->n_contacts; ++k) {
    if (grow((void **)&B->contacts, &B->cap_contacts, B->n_contacts + 1, sizeof *B->contacts)) return TSR_GEN_ENOMEM;
    B->contacts[B->n_contacts][0] = (uint32_t)(first + T->contacts[k][0]);
    B->contacts[B->n_contacts][1] = (uint32_t)(first + T->contacts[k][1]);
    B->n_contacts++;
  }
  size_t cap = T->cap_inst;
  if (grow((void **)&T->inst_frame, &cap, T->n_inst + 1, sizeof *T->inst_frame)) return TSR_GEN_ENOMEM;
  cap = T->cap_inst;
  if (grow((void **)&T->inst_first, &cap, T->n_inst + 1, sizeof *T->inst_first)) return TSR_GEN_ENOMEM;
  cap = T->cap_inst;
  if (grow((void **)&T->inst_physical, &cap, T->n_inst + 1, sizeof *T->inst_physical)) return TSR_GEN_ENOMEM;
  T->cap_inst = cap;
  T->inst_frame[T->n_inst] = *world;
  T->inst_first[T->n_inst] = first;
  T->inst_physical[T->n_inst] = physical;
  T->n_inst++;
  return TSR_GEN_OK;
}

/* Tiles and triangles per instance, from the children. */
static void type_count(builder *B, unit_type *T) {
  T->tiles = 0, T->triangles = 0;
  for (size_t c = 0; c < T->n_children; ++c) {
    const child *ch = &T->children[c];
    if (ch->is_tile) T->tiles += 1, T->triangles += B->s->meshes[ch->index].mesh.n_triangles;
    else T->tiles += B->types[ch->index].tiles, T->triangles += B->types[ch->index].triangles;
  }
}

/* Largest distance from the type's frame origin of a vertex of an instance placed at identity. */
static double type_radius(builder *B, int type) {
  const unit_type *T = &B->types[type];
  double r = 0.0;
  for (size_t c = 0; c < T->n_children; ++c) {
    const child *ch = &T->children[c];
    double d = sqrt(ch->xf.t[0] * ch->xf.t[0] + ch->xf.t[1] * ch->xf.t[1] + ch->xf.t[2] * ch->xf.t[2]);
    d += ch->is_tile ? tsr_gen_mesh_radius(&B->s->meshes[ch->index].mesh) : type_radius(B, ch->index);
    r = fmax(r, d);
  }
  return r;
}

static int build_types(builder *B) {
  const layout *L = &B->L;
  int rc;
  B->n_types = T_FIXED + (size_t)B->o.n_near_miss;
  B->types = calloc(B->n_types, sizeof *B->types);
  if (!B->types) return TSR_GEN_ENOMEM;
  xform x;
  const int *sh = B->shape_of;
  /* chair: seat, back, knob (unless dropped), 4 legs; contacts seat-back, back-knob, seat-leg */
  unit_type *chair = &B->types[T_CHAIR];
  snprintf(chair->name, sizeof chair->name, "chair");
  chair->level = TSR_GEN_HIER_PART;
  xf_translation(&x, 0, 0, L->seat_z);
  if ((rc = type_add_child(chair, 1, sh[SHAPE_SEAT], &x))) return rc;
  xf_translation(&x, 0, L->back_y, L->back_z);
  if ((rc = type_add_child(chair, 1, sh[SHAPE_BACK], &x))) return rc;
  if (L->knob) {
    double knob_low = 0.0; /* lowest vertex of the knob mesh (centred) */
    const tsr_gen_mesh *knob = &B->s->meshes[sh[SHAPE_KNOB]].mesh;
    for (size_t v = 0; v < knob->n_vertices; ++v) knob_low = fmin(knob_low, knob->positions[3 * v + 2]);
    double back_top = L->back_z + 0.5 * L->back_h;
    xf_translation(&x, 0, L->back_y, back_top + L->g - knob_low);
    if ((rc = type_add_child(chair, 1, sh[SHAPE_KNOB], &x))) return rc;
  }
  const size_t first_leg = L->knob ? 3 : 2;
  for (int i = 0; i < 4; ++i) {
    xf_translation(&x, (i & 1 ? 1 : -1) * L->leg_at, (i & 2 ? 1 : -1) * L->leg_at, 0.5 * L->leg_h);
    if ((rc = type_add_child(chair, 1, sh[SHAPE_CHAIR_LEG], &x))) return rc;
  }
  if ((rc = type_add_contact(chair, 0, 1)) || (L->knob && (rc = type_add_contact(chair, 1, 2)))) return rc;
  for (int i = 0; i < 4; ++i)
    if ((rc = type_add_contact(chair, 0, first_leg + (size_t)i))) return rc;
  {
    const double g[2][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {-1, 0, 0, 0, 1, 0, 0, 0, 1}};
    const double o[3] = {0, 0, 0};
    if ((rc = type_set_group(chair, 2, g, o))) return rc;
  }
  type_count(B, chair);

  /* table: top, 4 legs (pinwheel: the chairs' leg shape, under a square top) */
  unit_type *table = &B->types[T_TABLE];
  snprintf(table->name, sizeof table->name, "table");
  table->level = TSR_GEN_HIER_PART;
  xf_translation(&x, 0, 0, L->table_z);
  if ((rc = type_add_child(table, 1, sh[SHAPE_TABLE_TOP], &x))) return rc;
  for (int i = 0; i < 4; ++i) {
    xf_translation(&x, (i & 1 ? 1 : -1) * L->tleg_at_x, (i & 2 ? 1 : -1) * L->tleg_at_y, 0.5 * L->tleg_h);
    if ((rc = type_add_child(table, 1, sh[SHAPE_TABLE_LEG], &x))) return rc;
    if ((rc = type_add_contact(table, 0, 1 + (size_t)i))) return rc;
  }
  {
    /* facing: C2v of the rectangular table; pinwheel: C4v of the square one (legs N-gons with
     * N % 4 == 0 and a corner on +x, so each leg is mapped onto a leg) */
    const double g[8][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1},  {-1, 0, 0, 0, 1, 0, 0, 0, 1}, {1, 0, 0, 0, -1, 0, 0, 0, 1},
                            {-1, 0, 0, 0, -1, 0, 0, 0, 1}, {0, -1, 0, 1, 0, 0, 0, 0, 1}, {0, 1, 0, -1, 0, 0, 0, 0, 1},
                            {0, 1, 0, 1, 0, 0, 0, 0, 1},   {0, -1, 0, -1, 0, 0, 0, 0, 1}};
    const double o[3] = {0, 0, 0};
    if ((rc = type_set_group(table, L->pinwheel ? 8 : 4, g, o))) return rc;
  }
  type_count(B, table);

  /* object: the table, then the chairs, each seat touching the underside of the table top
   * (facing: +y side left to right, then the -y side) or beside the table (pinwheel: chair k at
   * Rz(k pi/2) of the chair on the -y side, which is shifted by `offset` along +x) */
  unit_type *object = &B->types[T_OBJECT];
  snprintf(object->name, sizeof object->name, "object");
  object->level = TSR_GEN_HIER_OBJECT;
  xf_identity(&x);
  if ((rc = type_add_child(object, 0, T_TABLE, &x))) return rc;
  const double rz[4][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, -1, 0, 1, 0, 0, 0, 0, 1}, {-1, 0, 0, 0, -1, 0, 0, 0, 1},
                           {0, 1, 0, -1, 0, 0, 0, 0, 1}};
  for (int j = 0; j < L->chairs; ++j) {
    if (L->pinwheel) {
      const double at[3] = {L->offset, -L->chair_y, 0};
      memcpy(x.R, rz[j], sizeof x.R);
      tsr_gen_mat_vec(rz[j], at, x.t);
    } else if (j < L->plus_side) {
      xf_translation(&x, chair_x(L, j), L->chair_y, 0);
    } else {
      memcpy(x.R, ROT_Z_PI, sizeof x.R);
      x.t[0] = -chair_x(L, j - L->plus_side), x.t[1] = -L->chair_y, x.t[2] = 0;
    }
    if ((rc = type_add_child(object, 0, T_CHAIR, &x))) return rc;
    if (!L->pinwheel && (rc = type_add_contact(object, 0, table->tiles + (size_t)j * chair->tiles))) return rc;
  }
  {
    const double g[2][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {-1, 0, 0, 0, -1, 0, 0, 0, 1}};
    const double o[3] = {0, 0, 0};
    /* the half-turn maps chair j of the +y side onto chair j of the -y side: a symmetry when both
     * sides hold the same number of chairs; the pinwheel has the four quarter turns */
    if (L->pinwheel) rc = type_set_group(object, 4, rz, o);
    else rc = type_set_group(object, L->plus_side == L->minus_side ? 2 : 1, g, o);
    if (rc) return rc;
  }
  type_count(B, object);

  /* group: rows x cols objects */
  unit_type *group = &B->types[T_GROUP];
  snprintf(group->name, sizeof group->name, "group");
  group->level = TSR_GEN_HIER_GROUP;
  double sx = L->table_w + B->object_gap, sy = 2.0 * (L->chair_y + 0.5 * L->seat_w) + B->object_gap;
  if (L->pinwheel) sx = sy = 2.0 * L->half_extent + B->object_gap; /* square cells: a square grid keeps C4 */
  for (int r = 0; r < B->o.rows; ++r)
    for (int c = 0; c < B->o.cols; ++c) {
      xf_translation(&x, (c - 0.5 * (B->o.cols - 1)) * sx, (r - 0.5 * (B->o.rows - 1)) * sy, 0);
      if ((rc = type_add_child(group, 0, T_OBJECT, &x))) return rc;
    }
  {
    const double o[3] = {0, 0, 0};
    /* the object's rotations that map the grid of cells onto itself: the half-turn always (when the
     * object has it), the quarter turns on a square grid of square cells */
    int n = object->n_local >= 4 && B->o.rows == B->o.cols ? 4 : object->n_local >= 2 ? 2 : 1;
    const double g[4][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {-1, 0, 0, 0, -1, 0, 0, 0, 1}, {0, -1, 0, 1, 0, 0, 0, 0, 1},
                            {0, 1, 0, -1, 0, 0, 0, 0, 1}};
    if ((rc = type_set_group(group, n, g, o))) return rc;
  }
  type_count(B, group);

  /* near-miss objects: the object with its last chair moved along the table edge (its own x) */
  for (int k = 0; k < B->o.n_near_miss; ++k) {
    unit_type *nm = &B->types[T_FIXED + k];
    snprintf(nm->name, sizeof nm->name, "object_near_miss%d", k);
    nm->level = TSR_GEN_HIER_OBJECT;
    nm->near_miss = 1;
    /* children: table, then the chairs with the moved one last (slot k mod chairs) */
    int moved = k % L->chairs;
    xform moved_xf = object->children[1 + moved].xf;
    if ((rc = type_add_child(nm, 0, T_TABLE, &object->children[0].xf))) return rc;
    for (int j = 0; j < L->chairs; ++j)
      if (j != moved && (rc = type_add_child(nm, 0, T_CHAIR, &object->children[1 + j].xf))) return rc;
    if ((rc = type_add_child(nm, 0, T_CHAIR, &moved_xf))) return rc;
    for (int j = 0; j < L->chairs; ++j)
      if (!L->pinwheel && (rc = type_add_contact(nm, 0, table->tiles + (size_t)j * chair->tiles))) return rc;
    const double g[1][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    const double o[3] = {0, 0, 0};
    if ((rc = type_set_group(nm, 1, g, o))) return rc;
    type_count(B, nm);
  }
  return TSR_GEN_OK;
}

/* The chair's bounding-box diagonal (the near misses move by 10 x tolerance x it). */
static double chair_diagonal(builder *B) {
  const unit_type *T = &B->types[T_CHAIR];
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t c = 0; c < T->n_children; ++c) {
    const tsr_gen_mesh *m = &B->s->meshes[T->children[c].index].mesh;
    for (size_t v = 0; v < m->n_vertices; ++v) {
      double p[3];
      xf_point(&T->children[c].xf, m->positions + 3 * v, p);
      for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], p[k]), hi[k] = fmax(hi[k], p[k]);
    }
  }
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

void tsr_gen_hierarchy_options_default(tsr_gen_hierarchy_options *o) {
  if (!o) return;
  memset(o, 0, sizeof *o);
  o->levels = 3;
  o->rows = 2, o->cols = 3;
  o->chairs = 4;
  o->mirrored_fraction = 0.25;
  o->remeshed_fraction = 0.10;
  o->n_near_miss = 2;
  o->target_triangles = 100000;
  o->tolerance = 1e-6;
  o->seed = 1;
}

void tsr_gen_hierarchy_options_furniture(tsr_gen_hierarchy_options *o) {
  if (!o) return;
  tsr_gen_hierarchy_options_default(o);
  o->levels = 3, o->rows = 1, o->cols = 4, o->n_top = 3, o->chairs = 4;
  o->layout = TSR_GEN_LAYOUT_PINWHEEL;
  o->leg_sides = 40, o->leg_shape = TSR_GEN_LEG_TUBE, o->leg_triangulation = TSR_GEN_TRI_CHIRAL;
  o->box_divisions = 3, o->no_knob = 1;
  o->part_gap = 0.001, o->seat_clearance = 0.09, o->object_gap = 0.05, o->row_gap = 0.5;
  o->mirrored_fraction = 0, o->mirrored_last = 1;
  o->remeshed_fraction = 0, o->n_near_miss = 0;
  o->neighbour_distance = 0.1;
  o->soup = 1, o->digits = 6;
}

void tsr_gen_hierarchy_free(tsr_gen_hierarchy *h) {
  if (!h) return;
  tsr_gen_scene_free(&h->scene);
  free(h->tiles);
  for (size_t u = 0; h->units && u < h->n_units; ++u) {
    free(h->units[u].instances);
    free(h->units[u].tiles);
    free(h->units[u].symmetries);
  }
  free(h->units);
  free(h->contacts);
  free(h->near_misses);
  for (size_t p = 0; h->patterns && p < h->n_patterns; ++p) {
    free(h->patterns[p].tiles);
    free(h->patterns[p].includes);
    free(h->patterns[p].include_counts);
    free(h->patterns[p].include_transforms);
    free(h->patterns[p].include_tiles);
  }
  for (size_t k = 0; h->nodes && k < h->n_nodes; ++k) {
    for (size_t a = 0; a < h->nodes[k].n_arcs; ++a) free(h->nodes[k].arcs[a].instances);
    free(h->nodes[k].arcs);
  }
  free(h->nodes);
  free(h->patterns);
  free(h->mesh_groups);
  memset(h, 0, sizeof *h);
}

static int cmp_u32_pair(const void *a, const void *b) {
  const uint32_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return x[1] < y[1] ? -1 : x[1] > y[1];
}

typedef struct sort_key {
  uint32_t key;
  uint32_t index;
} sort_key;

static int cmp_key(const void *a, const void *b) {
  const sort_key *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return x->index < y->index ? -1 : x->index > y->index;
}

/* One truth unit from instance frames and construction tile rows. frames: n world frames of the
 * unit's own frame; rows: n x per construction tile indices; local: the group in the unit frame. */
static int make_unit(tsr_gen_hier_unit *u, const char *name, int level, int near_miss, uint32_t shape, size_t n,
                     size_t per, const xform *frames, const size_t *rows, const uint32_t *physical,
                     const uint32_t *tile_id, int n_local, const xform *local) {
  memset(u, 0, sizeof *u);
  snprintf(u->name, sizeof u->name, "%s", name);
  u->level = level, u->near_miss = near_miss, u->shape = shape;
  u->tiles_per_instance = per, u->n_instances = n;
  sort_key *order = malloc((n ? n : 1) * sizeof *order);
  u->instances = calloc(n ? n : 1, sizeof *u->instances);
  u->tiles = malloc((n * per > 0 ? n * per : 1) * sizeof *u->tiles);
  u->symmetries = calloc((size_t)(n_local ? n_local : 1), sizeof *u->symmetries);
  if (!order || !u->instances || !u->tiles || !u->symmetries) {
    free(order);
    return TSR_GEN_ENOMEM;
  }
  for (size_t i = 0; i < n; ++i) {
    uint32_t lowest = UINT32_MAX;
    for (size_t r = 0; r < per; ++r) {
      uint32_t t = tile_id[rows[i * per + r]];
      if (t < lowest) lowest = t;
    }
    order[i].key = lowest, order[i].index = (uint32_t)i;
  }
  qsort(order, n, sizeof *order, cmp_key);
  xform ref_inv;
  xf_inverse(&frames[order[0].index], &ref_inv);
  for (size_t i = 0; i < n; ++i) {
    size_t src = order[i].index;
    tsr_gen_hier_instance *in = &u->instances[i];
    xform T;
    xf_compose(&frames[src], &ref_inv, &T);
    memcpy(in->rotation, T.R, sizeof T.R);
    memcpy(in->translation, T.t, sizeof T.t);
    in->mirrored = tsr_gen_mat_det(T.R) < 0;
    in->physical = physical ? physical[src] : tile_id[rows[src * per]];
    memcpy(in->frame_rotation, frames[src].R, sizeof in->frame_rotation);
    memcpy(in->frame_translation, frames[src].t, sizeof in->frame_translation);
    for (size_t r = 0; r < per; ++r) u->tiles[i * per + r] = tile_id[rows[src * per + r]];
  }
  /* the group of the reference instance, in world coordinates: F g F^-1 */
  u->n_symmetries = n_local;
  for (int g = 0; g < n_local; ++g) {
    xform a, b;
    xf_compose(&frames[order[0].index], &local[g], &a);
    xf_compose(&a, &ref_inv, &b);
    memcpy(u->symmetries[g], b.R, sizeof b.R);
    memcpy(u->symmetries[g] + 9, b.t, sizeof b.t);
  }
  free(order);
  return TSR_GEN_OK;
}

/* Distance between two axis-aligned boxes (0 when they overlap): a lower bound of the distance
 * between the surfaces they contain. */
static double box_distance(const double *alo, const double *ahi, const double *blo, const double *bhi) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    double gap = fmax(0.0, fmax(blo[k] - ahi[k], alo[k] - bhi[k]));
    d2 += gap * gap;
  }
  return sqrt(d2);
}

/* One instance of `type` emitted at identity into a scratch tile and contact list (`local`, to be
 * freed with scratch_free); the types' instance records are left as they were, nothing re-meshed. */
static int emit_scratch(builder *B, int type, builder *local) {
  *local = *B;
  local->tiles = NULL, local->n_tiles = 0, local->cap_tiles = 0;
  local->contacts = NULL, local->n_contacts = 0, local->cap_contacts = 0;
  local->remesh_allowed = 0;
  size_t *saved = malloc(B->n_types * sizeof *saved);
  if (!saved) return TSR_GEN_ENOMEM;
  for (size_t t = 0; t < B->n_types; ++t) saved[t] = B->types[t].n_inst;
  xform id;
  xf_identity(&id);
  ids none = {UINT32_MAX, UINT32_MAX, UINT32_MAX, UINT32_MAX};
  int rc = emit(local, type, &id, none);
  for (size_t t = 0; t < B->n_types; ++t) B->types[t].n_inst = saved[t];
  free(saved);
  return rc;
}

static void scratch_free(builder *local) {
  free(local->tiles);
  free(local->contacts);
}

/* Bounding boxes (lo, hi: 3 n each, caller frees) of the scratch tiles. */
static int scratch_boxes(const builder *B, const builder *local, double **lo_out, double **hi_out) {
  size_t n = local->n_tiles;
  double *lo = malloc((n ? n : 1) * 3 * sizeof *lo), *hi = malloc((n ? n : 1) * 3 * sizeof *hi);
  *lo_out = lo, *hi_out = hi;
  if (!lo || !hi) return TSR_GEN_ENOMEM;
  for (size_t i = 0; i < n; ++i) {
    const tsr_gen_mesh *m = &B->s->meshes[local->tiles[i].mesh].mesh;
    for (int k = 0; k < 3; ++k) lo[3 * i + k] = INFINITY, hi[3 * i + k] = -INFINITY;
    for (size_t v = 0; v < m->n_vertices; ++v) {
      double p[3];
      xf_point(&local->tiles[i].world, m->positions + 3 * v, p);
      for (int k = 0; k < 3; ++k) lo[3 * i + k] = fmin(lo[3 * i + k], p[k]), hi[3 * i + k] = fmax(hi[3 * i + k], p[k]);
    }
  }
  return TSR_GEN_OK;
}

/* The contacts of `type` for neighbour distance nd: every pair of its tiles whose surfaces come
 * within nd (exact triangle-triangle distances where the bounding boxes come within 2 nd), as the
 * type's own contact list. *separation is lowered to the smallest distance of an unlisted pair
 * (exact up to 2 nd, the bound 2 nd or the boxes' distance beyond). */
/* Smallest distance between a vertex of one placed tile and a vertex of the other. */
static double vertex_distance(const builder *B, const build_tile *a, const build_tile *b) {
  const tsr_gen_mesh *ma = &B->s->meshes[a->mesh].mesh, *mb = &B->s->meshes[b->mesh].mesh;
  double best = INFINITY;
  for (size_t i = 0; i < ma->n_vertices; ++i) {
    double p[3];
    xf_point(&a->world, ma->positions + 3 * i, p);
    for (size_t j = 0; j < mb->n_vertices; ++j) {
      double q[3];
      xf_point(&b->world, mb->positions + 3 * j, q);
      best = fmin(best, sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2])));
    }
  }
  return best;
}

static int geometric_contacts(builder *B, int type, double nd, double *separation, double *max_listed, double *vertex_gap) {
  builder local;
  int rc = emit_scratch(B, type, &local);
  double *lo = NULL, *hi = NULL;
  if (!rc) rc = scratch_boxes(B, &local, &lo, &hi);
  unit_type *T = &B->types[type];
  for (size_t i = 0; !rc && i < local.n_tiles; ++i)
    for (size_t j = i + 1; !rc && j < local.n_tiles; ++j) {
      double d = box_distance(lo + 3 * i, hi + 3 * i, lo + 3 * j, hi + 3 * j);
      if (d <= 2 * nd) {
        const build_tile *a = &local.tiles[i], *b = &local.tiles[j];
        rc = tsr_gen_placed_mesh_distance(&B->s->meshes[a->mesh].mesh, a->world.R, a->world.t, &B->s->meshes[b->mesh].mesh,
                                          b->world.R, b->world.t, 2 * nd, &d);
        if (rc) break;
        if (d <= nd) {
          *max_listed = fmax(*max_listed, d);
          *vertex_gap = fmin(*vertex_gap, vertex_distance(B, a, b));
          rc = type_add_contact(T, i, j);
          continue;
        }
        d = fmin(d, 2 * nd);
      }
      *separation = fmin(*separation, d);
    }
  free(lo), free(hi);
  scratch_free(&local);
  return rc;
}

/* Smallest bounding-box distance between two tiles of one instance of `type` that do not touch,
 * the instance placed at identity (the boxes are taken in that frame). */
static int min_separation(builder *B, int type, double *out) {
  builder local;
  int rc = emit_scratch(B, type, &local);
  double best = INFINITY;
  if (!rc) {
    size_t n = local.n_tiles;
    double *lo = NULL, *hi = NULL;
    rc = scratch_boxes(B, &local, &lo, &hi);
    for (size_t i = 0; !rc && i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        int touching = 0;
        for (size_t c = 0; c < local.n_contacts && !touching; ++c)
          touching = (local.contacts[c][0] == i && local.contacts[c][1] == j) ||
                     (local.contacts[c][0] == j && local.contacts[c][1] == i);
        if (!touching) best = fmin(best, box_distance(lo + 3 * i, hi + 3 * i, lo + 3 * j, hi + 3 * j));
      }
    free(lo), free(hi);
  }
  scratch_free(&local);
  *out = best;
  return rc;
}

/* ---- closed patterns (sigma = 2) by the construction rule (docs/generator.md) -------------
 * The neighbourhood graph's components are the objects (levels 1: the chairs). Inside an object
 * the contact graph is a tree: the table top T touches the table legs and every chair's seat;
 * a seat touches its back and legs, the back its knob. Rule (each step argued in the docs and
 * checked by the brute force of tests/test_gen_hierarchy.c on small scenes):
 *  - a chair leg (frequency 4 x chairs) and a table leg (4 x tables) are closed: every larger
 *    connected set holding one holds its seat (top), which only has a quarter of that frequency;
 *  - seats, backs, knobs, table tops and every part of a chair or a table that is not all of it
 *    are not closed: the whole part has the same frequency;
 *  - a pattern holding T is T, the table legs and a set A of whole chairs at chair positions
 *    (x along the table edge, side); its instances in one object all share T, so its frequency is
 *    the number of objects O in which g(A) is a set of chairs of O for some g of the table's group
 *    {I, Mx, My, Rz(pi)} (acting on positions); it is closed iff that number is >= 2 and adding
 *    any one position lowers it (a superset with the same frequency would contain such a one-step
 *    extension with the same frequency); A = {} is the table, A = all positions the object;
 *  - the chair is closed iff chairs >= 2 and their number exceeds the frequency of every
 *    single-chair T-pattern. */
typedef struct chair_pos {
  double x;
  int side;
} chair_pos;

typedef struct pos_universe {
  size_t n;
  chair_pos p[128];
  double eps;
} pos_universe;

static int pos_find(const pos_universe *U, double x, int side) {
  for (size_t i = 0; i < U->n; ++i)
    if (U->p[i].side == side && fabs(U->p[i].x - x) <= U->eps) return (int)i;
  return -1;
}

static int pos_add(pos_universe *U, double x, int side) {
  int i = pos_find(U, x, side);
  if (i >= 0) return i;
  if (U->n >= 128) return -1;
  U->p[U->n].x = x, U->p[U->n].side = side;
  return (int)U->n++;
}

typedef struct mask128 {
  uint64_t w[2];
} mask128;

static int mask_has(const mask128 *m, int i) { return (int)((m->w[i >> 6] >> (i & 63)) & 1u); }
static void mask_set(mask128 *m, int i) { m->w[i >> 6] |= (uint64_t)1 << (i & 63); }
static int mask_subset(const mask128 *a, const mask128 *b) { return !(a->w[0] & ~b->w[0]) && !(a->w[1] & ~b->w[1]); }
static int mask_count(const mask128 *m) { return __builtin_popcountll(m->w[0]) + __builtin_popcountll(m->w[1]); }
static int mask_cmp(const void *a, const void *b) {
  const mask128 *x = a, *y = b;
  for (int k = 1; k >= 0; --k)
    if (x->w[k] != y->w[k]) return x->w[k] < y->w[k] ? -1 : 1;
  return 0;
}

/* g(A) for the table's group element g (0 I, 1 Mx, 2 My, 3 Rz(pi)); -1 when an image is missing
 * from the universe (the universe is closed under the group, so it never is). */
static int mask_image(const pos_universe *U, const mask128 *A, int g, mask128 *out) {
  memset(out, 0, sizeof *out);
  for (size_t i = 0; i < U->n; ++i) {
    if (!mask_has(A, (int)i)) continue;
    double x = U->p[i].x;
    int side = U->p[i].side;
    if (g == 1 || g == 3) x = -x;
    if (g == 2 || g == 3) side = -side;
    int j = pos_find(U, x, side);
    if (j < 0) return -1;
    mask_set(out, j);
  }
  return 0;
}

static void mask_canonical(const pos_universe *U, const mask128 *A, mask128 *out) {
  *out = *A;
  for (int g = 1; g < 4; ++g) {
    mask128 m;
    if (!mask_image(U, A, g, &m) && mask_cmp(&m, out) < 0) *out = m;
  }
}

typedef struct object_class {
  mask128 positions;
  size_t count;         /* objects of this class */
  uint32_t unit;        /* the unit of its objects */
  int moved;            /* moved slot, -1 for exact objects */
} object_class;

enum { PAT_LEG, PAT_TABLE_LEG, PAT_CHAIR, PAT_TABLE_SET };
typedef struct pattern_kind {
  int kind;
  mask128 chairs; /* PAT_TABLE_SET: the chair positions, in its reference object's frame */
  int cls;        /* PAT_TABLE_SET: the object class of its reference */
} pattern_kind;


/* frequency: objects holding g(A); instances: distinct embeddings summed over objects */
static size_t pattern_frequency(const pos_universe *U, const object_class *cls, size_t n_cls, const mask128 *A,
                                size_t *instances) {
  size_t f = 0, inst = 0;
  for (size_t c = 0; c < n_cls; ++c) {
    mask128 seen[4];
    int n_seen = 0;
    for (int g = 0; g < 4; ++g) {
      mask128 m;
      if (mask_image(U, A, g, &m) || !mask_subset(&m, &cls[c].positions)) continue;
      int dup = 0;
      for (int k = 0; k < n_seen && !dup; ++k) dup = !mask_cmp(&seen[k], &m);
      if (!dup) seen[n_seen++] = m;
    }
    if (n_seen) f += cls[c].count, inst += cls[c].count * (size_t)n_seen;
  }
  if (instances) *instances = inst;
  return f;
}

static int add_pattern(tsr_gen_hierarchy *h, size_t *cap, const char *name, uint32_t unit, const uint32_t *tiles,
                       size_t n_tiles, size_t frequency, size_t instances) {
  if (grow((void **)&h->patterns, cap, h->n_patterns + 1, sizeof *h->patterns)) return TSR_GEN_ENOMEM;
  tsr_gen_hier_pattern *P = &h->patterns[h->n_patterns];
  memset(P, 0, sizeof *P);
  P->tiles = malloc((n_tiles ? n_tiles : 1) * sizeof *P->tiles);
  if (!P->tiles) return TSR_GEN_ENOMEM;
  memcpy(P->tiles, tiles, n_tiles * sizeof *tiles);
  snprintf(P->name, sizeof P->name, "%s", name);
  P->unit = unit, P->n_tiles = n_tiles, P->frequency = frequency, P->n_instances = instances;
  h->n_patterns++;
  return TSR_GEN_OK;
}

static const tsr_gen_hier_unit *unit_named(const tsr_gen_hierarchy *h, const char *name, uint32_t *index) {
  for (size_t u = 0; u < h->n_units; ++u)
    if (!strcmp(h->units[u].name, name)) {
      if (index) *index = (uint32_t)u;
      return &h->units[u];
    }
  return NULL;
}

/* Positions of the chair slots and of the displaced chairs in the position universe. */
typedef struct table_sets {
  const layout *L;
  const pos_universe *U;
  const object_class *cls;
  const int *slot_pos, *displaced_pos;
} table_sets;

/* Tiles of the table-set pattern "chairs at A" in the reference object (instance 0) of class c:
 * the table's 5 tiles, then the chairs at A (slot order, the moved chair last). */
static size_t table_set_tiles(const tsr_gen_hierarchy *h, const table_sets *T, int c, const mask128 *A, uint32_t *tiles) {
  const object_class *oc = &T->cls[c];
  const tsr_gen_hier_unit *ou = &h->units[oc->unit];
  size_t nt = 0, order = 0;
  for (size_t r = 0; r < 5; ++r) tiles[nt++] = ou->tiles[r];
  for (int j = 0; j < T->L->chairs; ++j) {
    if (j == oc->moved) continue;
    if (mask_has(A, T->slot_pos[j]))
      for (size_t r = 0; r < 7; ++r) tiles[nt++] = ou->tiles[5 + order * 7 + r];
    order++;
  }
  if (oc->moved >= 0 && mask_has(A, T->displaced_pos[oc->moved]))
    for (size_t r = 0; r < 7; ++r) tiles[nt++] = ou->tiles[5 + order * 7 + r];
  return nt;
}

static const double TABLE_GROUP[4][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {-1, 0, 0, 0, 1, 0, 0, 0, 1},
                                         {1, 0, 0, 0, -1, 0, 0, 0, 1}, {-1, 0, 0, 0, -1, 0, 0, 0, 1}};

static void instance_xf(const tsr_gen_hier_instance *in, double out[12]) {
  memcpy(out, in->rotation, 9 * sizeof(double));
  memcpy(out + 9, in->translation, 3 * sizeof(double));
}

typedef struct kind_list {
  pattern_kind *k;
  size_t n, cap;
} kind_list;

static int push_kind(kind_list *K, int kind, const mask128 *chairs, int cls) {
  if (grow((void **)&K->k, &K->cap, K->n + 1, sizeof *K->k)) return TSR_GEN_ENOMEM;
  memset(&K->k[K->n], 0, sizeof K->k[K->n]);
  K->k[K->n].kind = kind;
  K->k[K->n].cls = cls;
  if (chairs) K->k[K->n].chairs = *chairs;
  K->n++;
  return TSR_GEN_OK;
}

/* Is pattern q inside pattern p (q != p), and how many disjoint instances of q fit in p's
 * reference instance (0: not inside)? */
static size_t inclusion(const pos_universe *U, const pattern_kind *q, const pattern_kind *p) {
  int np = mask_count(&p->chairs);
  switch (q->kind) {
  case PAT_LEG:
    if (p->kind == PAT_CHAIR) return 4;
    return p->kind == PAT_TABLE_SET ? 4 * (size_t)np : 0;
  case PAT_TABLE_LEG: return p->kind == PAT_TABLE_SET ? 4 : 0;
  case PAT_CHAIR: return p->kind == PAT_TABLE_SET ? (size_t)np : 0;
  case PAT_TABLE_SET:
    if (p->kind != PAT_TABLE_SET || mask_count(&q->chairs) >= np) return 0;
    for (int g = 0; g < 4; ++g) {
      mask128 m;
      if (!mask_image(U, &q->chairs, g, &m) && mask_subset(&m, &p->chairs)) return 1; /* all share T */
    }
    return 0;
  }
  return 0;
}

/* The disjoint sub-instances of pattern q inside pattern p's reference instance (c of them):
 * their maps from q's reference and their tiles, appended to p's include arrays at `at`. */
static int sub_instances(tsr_gen_hierarchy *h, const table_sets *T, const kind_list *K, size_t p, size_t q, size_t c,
                         size_t *at_xf, size_t *at_tiles) {
  tsr_gen_hier_pattern *P = &h->patterns[p];
  const tsr_gen_hier_pattern *Q = &h->patterns[q];
  const pattern_kind *kp = &K->k[p], *kq = &K->k[q];
  size_t found = 0;
  if (kq->kind == PAT_LEG || kq->kind == PAT_TABLE_LEG || kq->kind == PAT_CHAIR) {
    uint32_t want = kq->kind == PAT_LEG ? SHAPE_CHAIR_LEG : kq->kind == PAT_TABLE_LEG ? SHAPE_TABLE_LEG : SHAPE_SEAT;
    for (size_t r = 0; r < P->n_tiles; ++r) {
      const tsr_gen_hier_tile *t = &h->tiles[P->tiles[r]];
      if (t->shape != want) continue;
      const tsr_gen_hier_unit *U = kq->kind == PAT_CHAIR ? &h->units[t->part_unit] : &h->units[t->shape];
      uint32_t inst = kq->kind == PAT_CHAIR ? t->part_instance : t->shape_instance;
      instance_xf(&U->instances[inst], P->include_transforms[(*at_xf)++]);
      memcpy(P->include_tiles + *at_tiles, U->tiles + (size_t)inst * U->tiles_per_instance, Q->n_tiles * sizeof *P->include_tiles);
      *at_tiles += Q->n_tiles;
      found++;
    }
  } else { /* a table set inside a table set: one, through an element g of the table's group */
    for (int g = 0; g < 4 && !found; ++g) {
      mask128 m;
      if (mask_image(T->U, &kq->chairs, g, &m) || !mask_subset(&m, &kp->chairs)) continue;
      const tsr_gen_hier_instance *Fp = &h->units[T->cls[kp->cls].unit].instances[0];
      const tsr_gen_hier_instance *Fq = &h->units[T->cls[kq->cls].unit].instances[0];
      xform fp, fq, fqi, gx, a, b;
      memcpy(fp.R, Fp->frame_rotation, sizeof fp.R), memcpy(fp.t, Fp->frame_translation, sizeof fp.t);
      memcpy(fq.R, Fq->frame_rotation, sizeof fq.R), memcpy(fq.t, Fq->frame_translation, sizeof fq.t);
      xf_inverse(&fq, &fqi);
      xf_identity(&gx);
      memcpy(gx.R, TABLE_GROUP[g], sizeof gx.R);
      xf_compose(&fp, &gx, &a);
      xf_compose(&a, &fqi, &b);
      memcpy(P->include_transforms[*at_xf], b.R, sizeof b.R);
      memcpy(P->include_transforms[*at_xf] + 9, b.t, sizeof b.t);
      (*at_xf)++;
      size_t nt = table_set_tiles(h, T, kp->cls, &m, P->include_tiles + *at_tiles);
      if (nt != Q->n_tiles) return TSR_GEN_EFAIL;
      *at_tiles += nt;
      found++;
    }
  }
  return found == c ? TSR_GEN_OK : TSR_GEN_EFAIL;
}

static int pattern_includes(tsr_gen_hierarchy *h, const table_sets *T, const kind_list *K) {
  const pos_universe *U = T->U;
  size_t n = h->n_patterns;
  for (size_t p = 0; p < n; ++p) {
    tsr_gen_hier_pattern *P = &h->patterns[p];
    P->includes = malloc((n ? n : 1) * sizeof *P->includes);
    P->include_counts = malloc((n ? n : 1) * sizeof *P->include_counts);
    if (!P->includes || !P->include_counts) return TSR_GEN_ENOMEM;
    for (size_t q = 0; q < n; ++q) {
      if (q == p) continue;
      size_t c = inclusion(U, &K->k[q], &K->k[p]);
      if (!c) continue;
      int direct = 1; /* no closed r with q inside r inside p */
      for (size_t r = 0; r < n && direct; ++r)
        if (r != p && r != q && inclusion(U, &K->k[q], &K->k[r]) && inclusion(U, &K->k[r], &K->k[p])) direct = 0;
      if (!direct) continue;
      P->includes[P->n_includes] = (uint32_t)q;
      P->include_counts[P->n_includes] = (uint32_t)c;
      P->n_includes++;
    }
    size_t n_sub = 0, n_sub_tiles = 0;
    for (size_t k = 0; k < P->n_includes; ++k)
      n_sub += P->include_counts[k], n_sub_tiles += P->include_counts[k] * h->patterns[P->includes[k]].n_tiles;
    P->include_transforms = malloc((n_sub ? n_sub : 1) * sizeof *P->include_transforms);
    P->include_tiles = malloc((n_sub_tiles ? n_sub_tiles : 1) * sizeof *P->include_tiles);
    if (!P->include_transforms || !P->include_tiles) return TSR_GEN_ENOMEM;
    size_t at_xf = 0, at_tiles = 0;
    for (size_t k = 0; k < P->n_includes; ++k) {
      int rc = sub_instances(h, T, K, p, P->includes[k], P->include_counts[k], &at_xf, &at_tiles);
      if (rc) return rc;
    }
  }
  return TSR_GEN_OK;
}

static int closed_patterns(tsr_gen_hierarchy *h, const layout *L, double d) {
  size_t cap = 0;
  int rc;
  kind_list K = {0};
  size_t n_cand = 0, cap_cand = 0;
  mask128 *cand = NULL;
  pos_universe U;
  memset(&U, 0, sizeof U);
  U.eps = fmin(1e-9, 0.25 * d);
  uint32_t u_leg, u_tleg, u_chair;
  const tsr_gen_hier_unit *leg = unit_named(h, "chair_leg", &u_leg), *chair = unit_named(h, "chair", &u_chair);
  const tsr_gen_hier_unit *tleg = unit_named(h, "table_leg", &u_tleg);
  size_t n_chairs = chair ? chair->n_instances : 0;
  if (leg && leg->n_instances >= 2 &&
      ((rc = add_pattern(h, &cap, "chair_leg", u_leg, leg->tiles, 1, leg->n_instances, leg->n_instances)) ||
       (rc = push_kind(&K, PAT_LEG, NULL, -1))))
    goto done;
  if (tleg && tleg->n_instances >= 2 &&
      ((rc = add_pattern(h, &cap, "table_leg", u_tleg, tleg->tiles, 1, tleg->n_instances, tleg->n_instances)) ||
       (rc = push_kind(&K, PAT_TABLE_LEG, NULL, -1))))
    goto done;
  if (h->options.levels == 1) {
    if (n_chairs >= 2 &&
        ((rc = add_pattern(h, &cap, "chair", u_chair, chair->tiles, chair->tiles_per_instance, n_chairs, n_chairs)) ||
         (rc = push_kind(&K, PAT_CHAIR, NULL, -1))))
      goto done;
    table_sets TS = {L, &U, NULL, NULL, NULL};
    rc = pattern_includes(h, &TS, &K);
    goto done;
  }

  /* chair positions of every object class, in the object frame */
  int slot_pos[12];
  for (int j = 0; j < L->chairs; ++j) {
    double x = j < L->plus_side ? chair_x(L, j) : -chair_x(L, j - L->plus_side);
    slot_pos[j] = pos_add(&U, x, j < L->plus_side ? 1 : -1);
  }
  object_class cls[14];
  size_t n_cls = 0;
  uint32_t u_object = UINT32_MAX;
  const tsr_gen_hier_unit *object = unit_named(h, "object", &u_object);
  if (object) {
    memset(&cls[n_cls], 0, sizeof cls[n_cls]);
    for (int j = 0; j < L->chairs; ++j) mask_set(&cls[n_cls].positions, slot_pos[j]);
    cls[n_cls].count = object->n_instances, cls[n_cls].unit = u_object, cls[n_cls].moved = -1;
    n_cls++;
  }
  int displaced_pos[12];
  for (int m = 0; m < L->chairs; ++m) displaced_pos[m] = -1;
  for (size_t k = 0; k < h->n_near_miss; ++k) {
    int m = (int)h->near_misses[k].slot;
    size_t c;
    for (c = 0; c < n_cls && cls[c].moved != m; ++c) {
    }
    if (c == n_cls) {
      memset(&cls[c], 0, sizeof cls[c]);
      for (int j = 0; j < L->chairs; ++j)
        if (j != m) mask_set(&cls[c].positions, slot_pos[j]);
      double x = U.p[slot_pos[m]].x + d;
      displaced_pos[m] = pos_add(&U, x, U.p[slot_pos[m]].side);
      if (displaced_pos[m] < 0) {
        rc = TSR_GEN_EFAIL;
        goto done;
      }
      mask_set(&cls[c].positions, displaced_pos[m]);
      cls[c].moved = m, cls[c].unit = h->near_misses[k].unit;
      n_cls++;
    }
    cls[c].count++;
  }
  /* close the universe under the table's group */
  for (size_t i = 0; i < U.n; ++i) {
    double x = U.p[i].x;
    int side = U.p[i].side;
    if (pos_add(&U, -x, side) < 0 || pos_add(&U, x, -side) < 0 || pos_add(&U, -x, -side) < 0) {
      rc = TSR_GEN_EFAIL;
      goto done;
    }
  }
  /* candidates: every subset of every class's positions, canonical, deduplicated */
  for (size_t c = 0; c < n_cls; ++c) {
    int idx[24], n = 0;
    for (size_t i = 0; i < U.n; ++i)
      if (mask_has(&cls[c].positions, (int)i)) idx[n++] = (int)i;
    for (uint32_t bits = 0; bits < (1u << n); ++bits) {
      mask128 A = {{0, 0}}, C;
      for (int i = 0; i < n; ++i)
        if (bits >> i & 1) mask_set(&A, idx[i]);
      mask_canonical(&U, &A, &C);
      if (grow((void **)&cand, &cap_cand, n_cand + 1, sizeof *cand)) {
        rc = TSR_GEN_ENOMEM;
        goto done;
      }
      cand[n_cand++] = C;
    }
  }
  qsort(cand, n_cand, sizeof *cand, mask_cmp);
  size_t w = 0;
  for (size_t i = 0; i < n_cand; ++i)
    if (!w || mask_cmp(&cand[w - 1], &cand[i])) cand[w++] = cand[i];
  n_cand = w;
  size_t best_single = 0;
  for (size_t i = 0; i < U.n; ++i) {
    mask128 A = {{0, 0}};
    mask_set(&A, (int)i);
    best_single = fmax(best_single, pattern_frequency(&U, cls, n_cls, &A, NULL));
  }
  if (n_chairs >= 2 && n_chairs > best_single &&
      ((rc = add_pattern(h, &cap, "chair", u_chair, chair->tiles, chair->tiles_per_instance, n_chairs, n_chairs)) ||
       (rc = push_kind(&K, PAT_CHAIR, NULL, -1))))
    goto done;
  /* sorted by size, then canonical mask */
  for (int size = 0; size <= L->chairs; ++size)
    for (size_t i = 0; i < n_cand; ++i) {
      if (mask_count(&cand[i]) != size) continue;
      size_t inst, f = pattern_frequency(&U, cls, n_cls, &cand[i], &inst);
      if (f < 2) continue;
      int closed = 1;
      for (size_t p = 0; p < U.n && closed; ++p) {
        if (mask_has(&cand[i], (int)p)) continue;
        mask128 B = cand[i];
        mask_set(&B, (int)p);
        closed = pattern_frequency(&U, cls, n_cls, &B, NULL) < f;
      }
      if (!closed) continue;
      /* the reference: the first object (class order, then instance order) holding A itself */
      const object_class *oc = NULL;
      mask128 A = cand[i];
      for (size_t c = 0; c < n_cls && !oc; ++c)
        for (int g = 0; g < 4 && !oc; ++g) {
          mask128 m;
          if (!mask_image(&U, &cand[i], g, &m) && mask_subset(&m, &cls[c].positions)) oc = &cls[c], A = m;
        }
      if (!oc) continue;
      uint32_t tiles[5 + 12 * 7];
      table_sets TS = {L, &U, cls, slot_pos, displaced_pos};
      size_t nt = table_set_tiles(h, &TS, (int)(oc - cls), &A, tiles);
      char name[48];
      if (size == 0) snprintf(name, sizeof name, "table");
      else if (oc->moved < 0 && size == L->chairs) snprintf(name, sizeof name, "object");
      else snprintf(name, sizeof name, "table+%d_chairs", size);
      if ((rc = add_pattern(h, &cap, name, oc->unit, tiles, nt, f, inst)) || (rc = push_kind(&K, PAT_TABLE_SET, &A, (int)(oc - cls))))
        goto done;
    }
  {
    table_sets TS = {L, &U, cls, slot_pos, displaced_pos};
    rc = pattern_includes(h, &TS, &K);
  }
done:
  free(cand);
  free(K.k);
  return rc;
}

/* The construction hierarchy: the root refers to every top-level instance; every unit above the
 * tiles refers to the instances one level down (near-miss objects: to parts) that lie inside its
 * reference instance. */
static int construction_hierarchy(tsr_gen_hierarchy *h) {
  int top_level = h->options.levels; /* TSR_GEN_HIER_PART/OBJECT/GROUP = 1/2/3 */
  h->nodes = calloc(h->n_units + 1, sizeof *h->nodes);
  char *inside = calloc(h->n_tiles ? h->n_tiles : 1, 1);
  if (!h->nodes || !inside) {
    free(inside);
    return TSR_GEN_ENOMEM;
  }
  h->n_nodes = 1;
  h->nodes[0].unit = UINT32_MAX;
  for (size_t u = 0; u <= h->n_units; ++u) {
    tsr_gen_hier_node *node = &h->nodes[h->n_nodes - 1];
    int level;
    if (u == 0) level = top_level + 1; /* the root */
    else {
      const tsr_gen_hier_unit *U = &h->units[u - 1];
      if (U->level == TSR_GEN_HIER_TILE) continue;
      node = &h->nodes[h->n_nodes++];
      node->unit = (uint32_t)(u - 1);
      level = U->level;
      for (size_t r = 0; r < U->tiles_per_instance; ++r) inside[U->tiles[r]] = 1;
    }
    node->arcs = calloc(h->n_units, sizeof *node->arcs);
    if (!node->arcs) {
      free(inside);
      return TSR_GEN_ENOMEM;
    }
    for (size_t v = 0; v < h->n_units; ++v) {
      const tsr_gen_hier_unit *V = &h->units[v];
      int wanted = u == 0 ? (V->level == top_level || V->near_miss) : V->level == level - 1;
      if (!wanted) continue;
      tsr_gen_hier_arc *arc = &node->arcs[node->n_arcs];
      arc->child = (uint32_t)v;
      arc->instances = malloc((V->n_instances ? V->n_instances : 1) * sizeof *arc->instances);
      if (!arc->instances) {
        free(inside);
        return TSR_GEN_ENOMEM;
      }
      for (size_t i = 0; i < V->n_instances; ++i)
        if (u == 0 || inside[V->tiles[i * V->tiles_per_instance]]) arc->instances[arc->count++] = (uint32_t)i;
      if (arc->count) node->n_arcs++;
      else free(arc->instances), arc->instances = NULL;
    }
    if (u > 0) {
      const tsr_gen_hier_unit *U = &h->units[u - 1];
      for (size_t r = 0; r < U->tiles_per_instance; ++r) inside[U->tiles[r]] = 0;
    }
  }
  free(inside);
  return TSR_GEN_OK;
}

int tsr_gen_hierarchy_build(const tsr_gen_hierarchy_options *options, tsr_gen_hierarchy *out) {
  if (!out) return TSR_GEN_EARG;
  memset(out, 0, sizeof *out);
  tsr_gen_hierarchy_options o;
  if (options) o = *options;
  else tsr_gen_hierarchy_options_default(&o);
  if (o.levels == 0) o.levels = 3;
  if (o.rows == 0) o.rows = 2;
  if (o.cols == 0) o.cols = 3;
  if (o.chairs == 0) o.chairs = 4;
  if (o.target_triangles == 0) o.target_triangles = 100000;
  if (o.tolerance == 0) o.tolerance = 1e-6;
  if (o.segments == 0) o.segments = o.target_triangles < 100000 ? 8 : 16;
  if (o.levels < 1 || o.levels > 3 || o.rows < 1 || o.rows > 64 || o.cols < 1 || o.cols > 64 || o.chairs < 1 ||
      o.chairs > 12 || !(o.mirrored_fraction >= 0 && o.mirrored_fraction <= 1) ||
      !(o.remeshed_fraction >= 0 && o.remeshed_fraction <= 1) || o.n_near_miss < 0 || o.n_near_miss > 1000 ||
      (o.n_near_miss > 0 && o.levels < 2) || o.target_triangles > MAX_TARGET_TRIANGLES || (o.n_top != 0 && (o.n_top < 2 || o.n_top > 100000)) || o.segments < 8 ||
      o.segments > 256 || o.segments % 4 || !(o.tolerance > 0 && o.tolerance <= 1e-2))
    return TSR_GEN_EARG;
  const int pinwheel = o.layout == TSR_GEN_LAYOUT_PINWHEEL;
  if ((o.layout != TSR_GEN_LAYOUT_FACING && !pinwheel) || (pinwheel && o.chairs != 4) ||
      (o.leg_sides != 0 && (!pinwheel || o.leg_sides < 12 || o.leg_sides > 100 || o.leg_sides % 4)) ||
      (o.leg_shape != TSR_GEN_LEG_TUBE && o.leg_shape != TSR_GEN_LEG_PRISM) ||
      (o.leg_triangulation != TSR_GEN_TRI_SYMMETRIC && o.leg_triangulation != TSR_GEN_TRI_CHIRAL) ||
      (o.leg_strip_caps && (o.leg_shape != TSR_GEN_LEG_PRISM || !o.leg_sides)) || o.box_divisions < 0 ||
      o.box_divisions > 16 || !(o.part_gap >= 0 && o.part_gap <= 0.05) ||
      !(o.seat_clearance >= 0 && o.seat_clearance <= 0.5) || !(o.object_gap >= 0 && o.object_gap <= 10) ||
      !(o.row_gap >= 0 && o.row_gap <= 100) || o.mirrored_last < 0 || !(o.neighbour_distance >= 0 && o.neighbour_distance <= 1) ||
      (o.digits != 0 && (o.digits < 3 || o.digits > 17)))
    return TSR_GEN_EARG;
  /* the computed contacts are those inside one top-level instance: the instances must lie farther
   * apart than the neighbour distance (the grid keeps them TOP_GAP apart) */
  if (o.neighbour_distance > 0 && o.row_gap > 0 && !(o.row_gap > o.neighbour_distance)) return TSR_GEN_EARG;
  /* the pinwheel's chairs do not touch the table and a seat-back gap is no contact: contacts then
   * come from the geometry */
  if ((pinwheel || o.part_gap > 0) && !(o.neighbour_distance > 0)) return TSR_GEN_EARG;
  if (o.object_gap == 0) o.object_gap = OBJECT_GAP;
  if (pinwheel && o.seat_clearance == 0) o.seat_clearance = 0.09;

  tsr_gen_hierarchy *h = out;
  h->options = o;
  tsr_gen_scene *s = &h->scene;
  s->seed = o.seed;
  s->soup = o.soup != 0;
  builder B;
  memset(&B, 0, sizeof B);
  B.o = o;
  B.s = s;
  make_layout(&o, &B.L);
  B.object_gap = o.object_gap;
  tsr_gen_rng_seed(&B.rng, tsr_gen_mix_seed(o.seed, 0x41E2A2C4ull));
  int rc = TSR_GEN_OK;
  uint64_t *packed = NULL;
  uint32_t *tile_id = NULL, *cells = NULL;
  size_t *rows = NULL;
  xform *frames = NULL;
  double *row_lo = NULL, *row_hi = NULL; /* rows layout, per placement: y extent of its type at identity */

  /* shapes: the tile kinds in the scene, in kind order; the pinwheel's table legs are the chair
   * legs' shape, a dropped knob has none */
  size_t n_shapes = 0;
  for (int k = 0; k < N_SHAPES; ++k) {
    if (k == SHAPE_KNOB && !B.L.knob) B.shape_of[k] = -1;
    else if (k == SHAPE_TABLE_LEG && pinwheel) B.shape_of[k] = B.shape_of[SHAPE_CHAIR_LEG];
    else B.shape_of[k] = (int)n_shapes++;
  }
  s->n_shapes = n_shapes;
  s->shapes = calloc(n_shapes, sizeof *s->shapes);
  h->mesh_groups = calloc(n_shapes, sizeof *h->mesh_groups);
  if (!s->shapes || !h->mesh_groups) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (int k = 0; k < N_SHAPES; ++k) {
    int sk = B.shape_of[k];
    if (sk < 0 || (k == SHAPE_TABLE_LEG && pinwheel)) continue;
    tsr_gen_mesh mesh;
    if ((rc = make_shape(k, &B.L, &mesh, &s->shapes[sk].info, &h->mesh_groups[sk]))) goto fail;
    s->shapes[sk].scale = 1.0;
    if ((rc = add_scene_mesh(&B, (uint32_t)sk, TSR_GEN_ORIGINAL, &mesh))) {
      tsr_gen_mesh_free(&mesh);
      goto fail;
    }
  }
  if ((rc = build_types(&B))) goto fail;
  h->patterns_given = !pinwheel && !(o.neighbour_distance > 0) && B.L.knob;
  h->neighbour_distance = o.neighbour_distance;
  double computed_separation = INFINITY;
  h->min_vertex_distance = INFINITY;
  if (o.neighbour_distance > 0) {
    /* contacts from the geometry: every pair of tiles of one top-level instance within the
     * neighbour distance (the designed ones are among them) */
    for (size_t ty = 0; ty < B.n_types; ++ty) free(B.types[ty].contacts), B.types[ty].contacts = NULL, B.types[ty].n_contacts = 0;
    int top = o.levels == 1 ? T_CHAIR : o.levels == 2 ? T_OBJECT : T_GROUP;
    if ((rc = geometric_contacts(&B, top, o.neighbour_distance, &computed_separation, &h->max_contact_distance, &h->min_vertex_distance))) goto fail;
  }
  h->chairs_per_object = o.chairs;
  int top_type = o.levels == 1 ? T_CHAIR : o.levels == 2 ? T_OBJECT : T_GROUP;
  size_t nm_triangles = (size_t)o.n_near_miss * B.types[T_OBJECT].triangles;
  size_t per_top = B.types[top_type].triangles;
  size_t n_top = o.target_triangles > nm_triangles ? (o.target_triangles - nm_triangles + per_top - 1) / per_top : 0;
  if (n_top < 2) n_top = 2;
  if (o.n_top) n_top = o.n_top;
  size_t n_place = n_top + (size_t)o.n_near_miss;
  h->n_top = n_place;

  /* placements: a jittered 3D grid of cells 2 R + TOP_GAP wide, random rotations, the first
   * instance proper and original (every shape keeps an original copy), the others mirrored with
   * probability F */
  double radius = fmax(type_radius(&B, top_type), o.n_near_miss ? type_radius(&B, T_OBJECT) : 0.0);
  double cell = 2.0 * radius + TOP_GAP + 1.0;
  s->spacing = cell;
  size_t grid = 1;
  while (grid * grid * grid < n_place) ++grid;
  size_t n_cells = grid * grid * grid;
  cells = malloc(n_cells * sizeof *cells);
  if (!cells) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t i = 0; i < n_cells; ++i) cells[i] = (uint32_t)i;
  double chair_diag = chair_diagonal(&B);
  h->n_near_miss = (size_t)o.n_near_miss;
  h->near_misses = calloc(h->n_near_miss ? h->n_near_miss : 1, sizeof *h->near_misses);
  if (!h->near_misses) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  if (o.mirrored_last > 0 && (size_t)o.mirrored_last >= n_top) {
    rc = TSR_GEN_EARG; /* the first top-level instance stays proper */
    goto fail;
  }
  /* rows: the top-level instances side by side along y, row_gap apart (bounding boxes), then one
   * random rigid motion of the whole scene */
  xform motion;
  xf_identity(&motion);
  double row_y = 0.0;
  if (o.row_gap > 0) {
    row_lo = malloc(n_place * sizeof *row_lo);
    row_hi = malloc(n_place * sizeof *row_hi);
    if (!row_lo || !row_hi) {
      rc = TSR_GEN_ENOMEM;
      goto fail;
    }
    double total = 0.0;
    for (size_t p = 0; p < n_place && !rc; ++p) {
      int type = p < n_top ? top_type : T_FIXED + (int)(p - n_top);
      if (p > 0 && type == top_type) {
        row_lo[p] = row_lo[0], row_hi[p] = row_hi[0];
      } else {
        builder local;
        double *lo = NULL, *hi = NULL;
        rc = emit_scratch(&B, type, &local);
        if (!rc) rc = scratch_boxes(&B, &local, &lo, &hi);
        row_lo[p] = INFINITY, row_hi[p] = -INFINITY;
        for (size_t i = 0; !rc && i < local.n_tiles; ++i) row_lo[p] = fmin(row_lo[p], lo[3 * i + 1]), row_hi[p] = fmax(row_hi[p], hi[3 * i + 1]);
        free(lo), free(hi);
        scratch_free(&local);
      }
      total += row_hi[p] - row_lo[p] + (p ? o.row_gap : 0.0);
    }
    if (rc) goto fail;
    row_y = -0.5 * total;
    tsr_gen_rng mrng;
    tsr_gen_rng_seed(&mrng, tsr_gen_mix_seed(o.seed, 0x5CE4E3071ull));
    tsr_gen_rng_rotation(&mrng, motion.R);
    for (int k = 0; k < 3; ++k) motion.t[k] = tsr_gen_rng_range(&mrng, -1.0, 1.0);
  }
  memcpy(h->motion, motion.R, sizeof motion.R);
  memcpy(h->motion + 9, motion.t, sizeof motion.t);
  for (size_t p = 0; p < n_place; ++p) {
    size_t j = p + (size_t)tsr_gen_rng_below(&B.rng, n_cells - p);
    uint32_t c = cells[j];
    cells[j] = cells[p], cells[p] = c;
    size_t idx[3] = {c / (grid * grid), (c / grid) % grid, c % grid};
    xform w;
    tsr_gen_rng_rotation(&B.rng, w.R);
    int mirrored = p > 0 && tsr_gen_rng_uniform(&B.rng) < o.mirrored_fraction;
    if (mirrored)
      for (int i = 0; i < 3; ++i) w.R[3 * i] = -w.R[3 * i];
    for (int k = 0; k < 3; ++k)
      w.t[k] = cell * ((double)idx[k] - 0.5 * (double)(grid - 1)) + tsr_gen_rng_range(&B.rng, -0.5, 0.5);
    if (o.mirrored_last > 0) { /* exactly the last M (the draws above are kept: the same scene otherwise) */
      int want = p < n_top && p >= n_top - (size_t)o.mirrored_last;
      if (want != mirrored)
        for (int i = 0; i < 3; ++i) w.R[3 * i] = -w.R[3 * i];
      mirrored = want;
    }
    if (o.row_gap > 0) {
      /* unrotated, mirrored across its own x = 0, bottom edge at row_y; then the scene motion */
      xform place;
      xf_translation(&place, 0, row_y - row_lo[p], 0);
      if (mirrored) place.R[0] = -1;
      row_y += row_hi[p] - row_lo[p] + o.row_gap;
      xf_compose(&motion, &place, &w);
    }
    int type = p < n_top ? top_type : T_FIXED + (int)(p - n_top);
    B.top = (uint32_t)p;
    B.remesh_allowed = p > 0;
    ids none = {UINT32_MAX, UINT32_MAX, UINT32_MAX, UINT32_MAX};
    if (type >= T_FIXED) {
      /* move the last chair along its object's x axis (the table edge it sits at) */
      unit_type *nm = &B.types[type];
      double d = 10.0 * o.tolerance * chair_diag;
      child *moved = &nm->children[nm->n_children - 1];
      xform exact_world;
      xf_compose(&w, &moved->xf, &exact_world);
      tsr_gen_hier_near_miss *rec = &h->near_misses[p - n_top];
      memcpy(rec->from_rotation, exact_world.R, sizeof rec->from_rotation);
      memcpy(rec->from_translation, exact_world.t, sizeof rec->from_translation);
      moved->xf.t[0] += d;
      rec->distance = d;
      for (int k = 0; k < 3; ++k) rec->displacement[k] = w.R[3 * k] * d; /* object x axis in the world */
      rec->slot = (uint32_t)((p - n_top) % (size_t)o.chairs);
      rec->unit = (uint32_t)type; /* a type index for now; replaced by the unit index below */
      rec->object = B.n_objects;
      rec->part = B.n_parts + 1 + (uint32_t)(o.chairs - 1); /* the table, then chairs: the moved chair is last */
      if (o.neighbour_distance > 0 &&
          (rc = geometric_contacts(&B, type, o.neighbour_distance, &computed_separation, &h->max_contact_distance, &h->min_vertex_distance))) /* with the chair moved */
        goto fail;
    }
    if ((rc = emit(&B, type, &w, none))) goto fail;
  }
  free(row_lo), free(row_hi);
  row_lo = row_hi = NULL;
  free(cells);
  cells = NULL;
  h->n_parts = B.n_parts, h->n_objects = B.n_objects, h->n_groups = B.n_groups;

  /* the scene copies, in construction order for now */
  size_t n = B.n_tiles;
  s->copies = calloc(n ? n : 1, sizeof *s->copies);
  if (!s->copies) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  s->n_copies = n;
  size_t total = 0;
  for (size_t i = 0; i < n; ++i) total += s->meshes[B.tiles[i].mesh].mesh.n_triangles;
  s->n_triangles = total;
  packed = malloc((total ? total : 1) * sizeof *packed);
  s->triangle_rotation = calloc(total ? total : 1, 1);
  s->triangle_copy = malloc((total ? total : 1) * sizeof *s->triangle_copy);
  s->triangle_local = malloc((total ? total : 1) * sizeof *s->triangle_local);
  tile_id = malloc((n ? n : 1) * sizeof *tile_id);
  if (!packed || !s->triangle_rotation || !s->triangle_copy || !s->triangle_local || !tile_id) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  size_t t = 0;
  for (size_t i = 0; i < n; ++i) {
    size_t nt = s->meshes[B.tiles[i].mesh].mesh.n_triangles;
    for (size_t l = 0; l < nt; ++l) packed[t++] = (uint64_t)i << 32 | (uint64_t)l;
  }
  if (o.shuffle) {
    tsr_gen_rng shuffle_rng;
    tsr_gen_rng_seed(&shuffle_rng, tsr_gen_mix_seed(o.seed, 0x5F0FF1Eull));
    for (size_t i = total; i > 1; --i) {
      size_t j = (size_t)tsr_gen_rng_below(&shuffle_rng, i);
      uint64_t x = packed[i - 1];
      packed[i - 1] = packed[j], packed[j] = x;
    }
    for (size_t i = 0; i < total; ++i) s->triangle_rotation[i] = (uint8_t)tsr_gen_rng_below(&shuffle_rng, 3);
  }
  /* tile ids: construction tiles in the order of their first output triangle */
  for (size_t i = 0; i < n; ++i) tile_id[i] = UINT32_MAX;
  uint32_t next = 0;
  for (size_t i = 0; i < total; ++i) {
    uint32_t c = (uint32_t)(packed[i] >> 32);
    if (tile_id[c] == UINT32_MAX) tile_id[c] = next++;
    s->triangle_copy[i] = 0; /* set below */
  }
  for (size_t i = 0; i < total; ++i) {
    s->triangle_copy[i] = tile_id[packed[i] >> 32];
    s->triangle_local[i] = (uint32_t)packed[i];
  }
  free(packed);
  packed = NULL;
  h->n_tiles = n;
  h->tiles = calloc(n ? n : 1, sizeof *h->tiles);
  if (!h->tiles) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t i = 0; i < n; ++i) {
    const build_tile *bt = &B.tiles[i];
    uint32_t id = tile_id[i];
    tsr_gen_scene_copy *c = &s->copies[id];
    c->mesh = bt->mesh, c->shape = bt->shape, c->variant = s->meshes[bt->mesh].variant;
    memcpy(c->rotation, bt->world.R, sizeof c->rotation);
    memcpy(c->translation, bt->world.t, sizeof c->translation);
    c->mirrored = tsr_gen_mat_det(bt->world.R) < 0;
    s->n_mirrored += (size_t)c->mirrored;
    tsr_gen_hier_tile *ht = &h->tiles[id];
    ht->shape = bt->shape, ht->part_unit = bt->part_unit, ht->part = bt->part, ht->object = bt->object;
    ht->group = bt->group, ht->top = bt->top;
    ht->mirrored = (uint8_t)c->mirrored, ht->remeshed = bt->remeshed, ht->near_miss = bt->near_miss;
  }
  size_t n_vertices = 0;
  for (size_t i = 0; i < n; ++i) {
    s->copies[i].first_vertex = n_vertices;
    n_vertices += s->meshes[s->copies[i].mesh].mesh.n_vertices;
  }
  s->n_vertices = s->soup ? 3 * total : n_vertices;
  if (s->n_vertices > INT32_MAX) {
    rc = TSR_GEN_EARG;
    goto fail;
  }
  s->n_distinct_meshes = s->n_meshes;

  /* contacts, in tile ids */
  h->n_contacts = B.n_contacts;
  h->contacts = malloc((B.n_contacts ? B.n_contacts : 1) * sizeof *h->contacts);
  if (!h->contacts) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t c = 0; c < B.n_contacts; ++c) {
    uint32_t a = tile_id[B.contacts[c][0]], b = tile_id[B.contacts[c][1]];
    h->contacts[c][0] = a < b ? a : b, h->contacts[c][1] = a < b ? b : a;
  }
  qsort(h->contacts, h->n_contacts, sizeof *h->contacts, cmp_u32_pair);

  /* units: one per tile shape, then every type with instances */
  size_t n_units = 0;
  h->units = calloc(N_SHAPES + B.n_types, sizeof *h->units);
  rows = malloc((n ? n : 1) * sizeof *rows);
  frames = malloc((n ? n : 1) * sizeof *frames);
  if (!h->units || !rows || !frames) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (int k = 0; k < (int)s->n_shapes; ++k) {
    size_t m = 0;
    for (size_t i = 0; i < n; ++i)
      if (B.tiles[i].shape == (uint32_t)k) rows[m] = i, frames[m] = B.tiles[i].world, ++m;
    if (!m) continue;
    const tsr_gen_symmetry *sym = &s->shapes[k].info.symmetry;
    int order = sym->order;
    double (*el)[9] = malloc((size_t)order * sizeof *el);
    xform *local = malloc((size_t)order * sizeof *local);
    int got = el && local ? tsr_gen_group_elements(sym, el, order) : TSR_GEN_ENOMEM;
    if (got != order) {
      free(el), free(local);
      rc = got < 0 ? got : TSR_GEN_EFAIL;
      goto fail;
    }
    for (int g = 0; g < order; ++g) memcpy(local[g].R, el[g], sizeof el[g]), local[g].t[0] = local[g].t[1] = local[g].t[2] = 0;
    rc = make_unit(&h->units[n_units], s->shapes[k].info.name, TSR_GEN_HIER_TILE, 0, (uint32_t)k, m, 1, frames, rows, NULL,
                   tile_id, order, local);
    free(el), free(local);
    n_units++;
    if (rc) goto fail;
  }
  uint32_t *unit_of_type = calloc(B.n_types, sizeof *unit_of_type);
  if (!unit_of_type) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t ty = 0; ty < B.n_types; ++ty) {
    unit_type *T = &B.types[ty];
    unit_of_type[ty] = UINT32_MAX;
    if (!T->n_inst) continue;
    size_t per = T->tiles;
    size_t *r = malloc(T->n_inst * per * sizeof *r);
    if (!r) {
      free(unit_of_type);
      rc = TSR_GEN_ENOMEM;
      goto fail;
    }
    for (size_t i = 0; i < T->n_inst; ++i)
      for (size_t k = 0; k < per; ++k) r[i * per + k] = T->inst_first[i] + k;
    rc = make_unit(&h->units[n_units], T->name, T->level, T->near_miss, UINT32_MAX, T->n_inst, per, T->inst_frame, r,
                   T->inst_physical, tile_id, T->n_local, T->local);
    free(r);
    unit_of_type[ty] = (uint32_t)n_units++;
    if (rc) {
      free(unit_of_type);
      goto fail;
    }
  }
  h->n_units = n_units;
  for (size_t i = 0; i < n; ++i) {
    uint32_t pu = h->tiles[i].part_unit;
    h->tiles[i].part_unit = pu == UINT32_MAX ? UINT32_MAX : unit_of_type[pu];
  }
  for (size_t k = 0; k < h->n_near_miss; ++k) h->near_misses[k].unit = unit_of_type[h->near_misses[k].unit];
  free(unit_of_type);
  /* every tile's unit instances */
  for (size_t i = 0; i < n; ++i) {
    tsr_gen_hier_tile *ht = &h->tiles[i];
    ht->shape_instance = ht->part_instance = ht->object_unit = ht->object_instance = UINT32_MAX;
    ht->group_unit = ht->group_instance = UINT32_MAX;
  }
  for (size_t u = 0; u < h->n_units; ++u) {
    const tsr_gen_hier_unit *U = &h->units[u];
    for (size_t i = 0; i < U->n_instances; ++i)
      for (size_t r = 0; r < U->tiles_per_instance; ++r) {
        tsr_gen_hier_tile *ht = &h->tiles[U->tiles[i * U->tiles_per_instance + r]];
        if (U->level == TSR_GEN_HIER_TILE) ht->shape_instance = (uint32_t)i;
        else if (U->level == TSR_GEN_HIER_PART) ht->part_instance = (uint32_t)i;
        else if (U->level == TSR_GEN_HIER_OBJECT) ht->object_unit = (uint32_t)u, ht->object_instance = (uint32_t)i;
        else ht->group_unit = (uint32_t)u, ht->group_instance = (uint32_t)i;
      }
  }

  /* separations and the scene's diagonal */
  h->contact_gap = CONTACT_GAP;
  if (o.neighbour_distance > 0) h->min_separation = computed_separation;
  else if ((rc = min_separation(&B, o.levels == 1 ? T_CHAIR : T_OBJECT, &h->min_separation))) goto fail;
  {
    double top_gap = o.row_gap > 0 ? o.row_gap : TOP_GAP;
    h->instance_gap = o.levels == 1 ? top_gap : fmin(o.object_gap, top_gap);
  }
  s->digits = o.digits;
  {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; ++i) {
      const tsr_gen_mesh *m = &s->meshes[s->copies[i].mesh].mesh;
      xform w;
      memcpy(w.R, s->copies[i].rotation, sizeof w.R);
      memcpy(w.t, s->copies[i].translation, sizeof w.t);
      for (size_t v = 0; v < m->n_vertices; ++v) {
        double p[3];
        xf_point(&w, m->positions + 3 * v, p);
        for (int k = 0; k < 3; ++k) lo[k] = fmin(lo[k], p[k]), hi[k] = fmax(hi[k], p[k]);
      }
    }
    h->diagonal = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    /* D significant digits of |v| <= m: an error of at most half a unit in the D-th digit of m */
    double m = 0;
    for (int k = 0; k < 3; ++k) m = fmax(m, fmax(fabs(lo[k]), fabs(hi[k])));
    h->rounding = o.digits && o.digits < 17 && m > 0 ? 0.5 * pow(10.0, floor(log10(m)) - o.digits + 1) : 0.0;
  }

  if (h->patterns_given && (rc = closed_patterns(h, &B.L, 10.0 * o.tolerance * chair_diag))) goto fail;
  if ((rc = construction_hierarchy(h))) goto fail;

  free(tile_id);
  free(rows);
  free(frames);
  free(B.tiles);
  free(B.contacts);
  for (size_t ty = 0; ty < B.n_types; ++ty) type_free(&B.types[ty]);
  free(B.types);
  return TSR_GEN_OK;

fail:
  free(row_lo);
  free(row_hi);
  free(packed);
  free(tile_id);
  free(cells);
  free(rows);
  free(frames);
  free(B.tiles);
  free(B.contacts);
  for (size_t ty = 0; B.types && ty < B.n_types; ++ty) type_free(&B.types[ty]);
  free(B.types);
  tsr_gen_hierarchy_free(h);
  return rc;
}

/* ---- the truth file ---------------------------------------------------------------------- */
static void json_xf(FILE *fp, const double R[9], const double t[3]) {
  fprintf(fp, "[[%.17g,%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g,%.17g]]", R[0], R[1], R[2], t[0],
          R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2]);
}

static void json_id(FILE *fp, uint32_t v) {
  if (v == UINT32_MAX) fputs("null", fp);
  else fprintf(fp, "%u", v);
}

static const char *level_name(int level) {
  switch (level) {
  case TSR_GEN_HIER_TILE: return "tile";
  case TSR_GEN_HIER_PART: return "part";
  case TSR_GEN_HIER_OBJECT: return "object";
  case TSR_GEN_HIER_GROUP: return "group";
  }
  return "unknown";
}

static tsr_status write_hierarchy_json(const tsr_gen_hierarchy *h, const char *path, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  FILE *fp = f.fp;
  const tsr_gen_hierarchy_options *o = &h->options;
  const tsr_gen_scene *s = &h->scene;
  fprintf(fp, "{\n  \"generator\": \"tessera-gen\",\n  \"kind\": \"hierarchy\",\n  \"format_version\": 1,\n");
  fprintf(fp,
          "  \"options\": {\"levels\": %d, \"rows\": %d, \"cols\": %d, \"chairs\": %d, \"mirrored_groups\": %.17g, "
          "\"remeshed\": %.17g, \"near_miss\": %d, \"triangles\": %zu, \"segments\": %d, \"tolerance\": %.17g, "
          "\"soup\": %s, \"shuffle\": %s, \"seed\": %llu, \"layout\": \"%s\", \"leg_sides\": %d, \"leg_shape\": \"%s\", "
          "\"leg_triangulation\": \"%s\", \"leg_strip_caps\": %s, \"box_divisions\": %d, \"knob\": %s, \"part_gap\": %.17g, "
          "\"seat_clearance\": %.17g, \"object_gap\": %.17g, \"row_gap\": %.17g, \"mirrored_last\": %d, "
          "\"neighbour_distance\": %.17g, \"digits\": %d},\n",
          o->levels, o->rows, o->cols, o->chairs, o->mirrored_fraction, o->remeshed_fraction, o->n_near_miss,
          o->target_triangles, o->segments, o->tolerance, o->soup ? "true" : "false", o->shuffle ? "true" : "false",
          (unsigned long long)o->seed, o->layout == TSR_GEN_LAYOUT_PINWHEEL ? "pinwheel" : "facing", o->leg_sides,
          o->leg_shape == TSR_GEN_LEG_PRISM ? "prism" : "tube", o->leg_triangulation == TSR_GEN_TRI_CHIRAL ? "chiral" : "symmetric",
          o->leg_strip_caps ? "true" : "false", o->box_divisions, o->no_knob ? "false" : "true", o->part_gap, o->seat_clearance,
          o->object_gap, o->row_gap, o->mirrored_last, o->neighbour_distance, o->digits ? o->digits : 17);
  fprintf(fp,
          "  \"counts\": {\"triangles\": %zu, \"vertices\": %zu, \"tiles\": %zu, \"units\": %zu, \"top\": %zu, "
          "\"parts\": %zu, \"objects\": %zu, \"groups\": %zu, \"mirrored_tiles\": %zu, \"remeshed_tiles\": %zu, "
          "\"near_misses\": %zu, \"contacts\": %zu, \"closed_patterns\": ",
          s->n_triangles, s->n_vertices, h->n_tiles, h->n_units, h->n_top, h->n_parts, h->n_objects, h->n_groups,
          s->n_mirrored, s->n_remeshed, h->n_near_miss, h->n_contacts);
  if (h->patterns_given) fprintf(fp, "%zu},\n", h->n_patterns);
  else fputs("null},\n", fp);
  fprintf(fp,
          "  \"geometry\": {\"contact_gap\": %.17g, \"min_separation\": %.17g, \"instance_gap\": %.17g, "
          "\"diagonal\": %.17g, \"contacts_for\": %s, \"neighbour_distance\": %.17g, \"digits\": %d, "
          "\"max_contact_distance\": %.17g, \"min_vertex_distance\": %.17g, \"rounding\": %.17g, \"motion\": ",
          h->contact_gap, h->min_separation, h->instance_gap, h->diagonal,
          h->neighbour_distance > 0 ? "\"neighbour_distance\"" : "\"contact_gap\"", h->neighbour_distance,
          o->digits ? o->digits : 17, h->max_contact_distance, isfinite(h->min_vertex_distance) ? h->min_vertex_distance : 0.0,
          h->rounding);
  json_xf(fp, h->motion, h->motion + 9);
  fputs("},\n", fp);
  fprintf(fp, "  \"shapes\": [\n");
  for (size_t k = 0; k < s->n_shapes; ++k) {
    const tsr_gen_shape_info *in = &s->shapes[k].info;
    fprintf(fp,
            "    {\"id\": %zu, \"name\": \"%s\", \"triangles\": %zu, \"vertices\": %zu, \"group\": \"%s\", "
            "\"order\": %d, \"mesh_group\": \"%s\", \"mesh_order\": %d, \"round_group\": \"%s\"}%s\n",
            k, in->name, s->meshes[k].mesh.n_triangles, s->meshes[k].mesh.n_vertices, in->symmetry.name,
            in->symmetry.order, h->mesh_groups[k].name, h->mesh_groups[k].order, in->round_group, k + 1 < s->n_shapes ? "," : "");
  }
  fprintf(fp, "  ],\n  \"tiles\": [\n");
  for (size_t i = 0; i < h->n_tiles; ++i) {
    const tsr_gen_hier_tile *t = &h->tiles[i];
    fprintf(fp, "    {\"id\": %zu, \"shape\": %u, \"triangles\": %zu, \"part_unit\": ", i, t->shape,
            s->meshes[s->copies[i].mesh].mesh.n_triangles);
    json_id(fp, t->part_unit);
    fputs(", \"part\": ", fp);
    json_id(fp, t->part);
    fputs(", \"object\": ", fp);
    json_id(fp, t->object);
    fputs(", \"group\": ", fp);
    json_id(fp, t->group);
    fputs(", \"units\": [", fp);
    fprintf(fp, "[%u,%u]", t->shape, t->shape_instance);
    if (t->part_unit != UINT32_MAX) fprintf(fp, ",[%u,%u]", t->part_unit, t->part_instance);
    if (t->object_unit != UINT32_MAX) fprintf(fp, ",[%u,%u]", t->object_unit, t->object_instance);
    if (t->group_unit != UINT32_MAX) fprintf(fp, ",[%u,%u]", t->group_unit, t->group_instance);
    fputc(']', fp);
    fprintf(fp, ", \"top\": %u, \"mirrored\": %s, \"remeshed\": %s, \"near_miss\": %s}%s\n", t->top,
            t->mirrored ? "true" : "false", t->remeshed ? "true" : "false", t->near_miss ? "true" : "false",
            i + 1 < h->n_tiles ? "," : "");
  }
  fprintf(fp, "  ],\n  \"contacts\": [");
  for (size_t c = 0; c < h->n_contacts; ++c)
    fprintf(fp, "%s[%u,%u]", c ? "," : "", h->contacts[c][0], h->contacts[c][1]);
  fprintf(fp, "],\n  \"units\": [\n");
  for (size_t u = 0; u < h->n_units; ++u) {
    const tsr_gen_hier_unit *U = &h->units[u];
    fprintf(fp, "    {\"id\": %zu, \"name\": \"%s\", \"level\": \"%s\", \"near_miss\": %s, \"shape\": ", u, U->name,
            level_name(U->level), U->near_miss ? "true" : "false");
    json_id(fp, U->shape);
    fprintf(fp, ", \"tiles_per_instance\": %zu, \"reference\": 0,\n      \"symmetry\": [", U->tiles_per_instance);
    for (int g = 0; g < U->n_symmetries; ++g) {
      if (g) fputc(',', fp);
      json_xf(fp, U->symmetries[g], U->symmetries[g] + 9);
    }
    fprintf(fp, "],\n      \"instances\": [\n");
    for (size_t i = 0; i < U->n_instances; ++i) {
      const tsr_gen_hier_instance *in = &U->instances[i];
      fprintf(fp, "        {\"id\": %zu, \"physical\": %u, \"mirrored\": %s, \"transform\": ", i, in->physical,
              in->mirrored ? "true" : "false");
      json_xf(fp, in->rotation, in->translation);
      fputs(", \"tiles\": [", fp);
      for (size_t r = 0; r < U->tiles_per_instance; ++r)
        fprintf(fp, "%s%u", r ? "," : "", U->tiles[i * U->tiles_per_instance + r]);
      fprintf(fp, "]}%s\n", i + 1 < U->n_instances ? "," : "");
    }
    fprintf(fp, "      ]}%s\n", u + 1 < h->n_units ? "," : "");
  }
  fprintf(fp, "  ],\n  \"near_misses\": [\n");
  for (size_t k = 0; k < h->n_near_miss; ++k) {
    const tsr_gen_hier_near_miss *nm = &h->near_misses[k];
    fprintf(fp,
            "    {\"unit\": %u, \"object\": %u, \"part\": %u, \"slot\": %u, \"distance\": %.17g, "
            "\"displacement\": [%.17g,%.17g,%.17g], \"from_frame\": ",
            nm->unit, nm->object, nm->part, nm->slot, nm->distance, nm->displacement[0], nm->displacement[1],
            nm->displacement[2]);
    json_xf(fp, nm->from_rotation, nm->from_translation);
    fprintf(fp, "}%s\n", k + 1 < h->n_near_miss ? "," : "");
  }
  if (!h->patterns_given) fprintf(fp, "  ],\n  \"closed_patterns\": null,\n  \"hierarchy\": [\n");
  else fprintf(fp, "  ],\n  \"closed_patterns\": [\n");
  for (size_t p = 0; p < h->n_patterns; ++p) {
    const tsr_gen_hier_pattern *P = &h->patterns[p];
    fprintf(fp, "    {\"id\": %zu, \"name\": \"%s\", \"unit\": %u, \"tiles\": %zu, \"frequency\": %zu, \"instances\": %zu, \"reference_tiles\": [",
            p, P->name, P->unit, P->n_tiles, P->frequency, P->n_instances);
    for (size_t r = 0; r < P->n_tiles; ++r) fprintf(fp, "%s%u", r ? "," : "", P->tiles[r]);
    fputs("], \"includes\": [", fp);
    size_t at_xf = 0, at_tiles = 0;
    for (size_t k = 0; k < P->n_includes; ++k) {
      const tsr_gen_hier_pattern *Q = &h->patterns[P->includes[k]];
      fprintf(fp, "%s{\"pattern\": %u, \"count\": %u, \"sub_instances\": [", k ? "," : "", P->includes[k],
              P->include_counts[k]);
      for (uint32_t i = 0; i < P->include_counts[k]; ++i, ++at_xf) {
        fprintf(fp, "%s{\"transform\": ", i ? "," : "");
        json_xf(fp, P->include_transforms[at_xf], P->include_transforms[at_xf] + 9);
        fputs(", \"tiles\": [", fp);
        for (size_t r = 0; r < Q->n_tiles; ++r) fprintf(fp, "%s%u", r ? "," : "", P->include_tiles[at_tiles++]);
        fputs("]}", fp);
      }
      fputs("]}", fp);
    }
    fprintf(fp, "]}%s\n", p + 1 < h->n_patterns ? "," : "");
  }
  if (h->patterns_given) fprintf(fp, "  ],\n  \"hierarchy\": [\n");
  for (size_t k = 0; k < h->n_nodes; ++k) {
    const tsr_gen_hier_node *N = &h->nodes[k];
    fprintf(fp, "    {\"unit\": ");
    json_id(fp, N->unit);
    fprintf(fp, ", \"name\": \"%s\", \"arcs\": [", N->unit == UINT32_MAX ? "scene" : h->units[N->unit].name);
    for (size_t a = 0; a < N->n_arcs; ++a) {
      const tsr_gen_hier_arc *A = &N->arcs[a];
      fprintf(fp, "%s{\"child\": %u, \"count\": %zu, \"instances\": [", a ? "," : "", A->child, A->count);
      for (size_t i = 0; i < A->count; ++i) fprintf(fp, "%s%u", i ? "," : "", A->instances[i]);
      fputs("]}", fp);
    }
    fprintf(fp, "]}%s\n", k + 1 < h->n_nodes ? "," : "");
  }
  fprintf(fp, "  ]\n}\n");
  return tsr_atomic_commit(&f, err);
}

tsr_status tsr_gen_hierarchy_write(const tsr_gen_hierarchy *h, const char *ply_path, unsigned flags, tsr_error *err) {
  if (!h || !ply_path || !*ply_path) return tsr_error_set(err, TSR_ERR_ARGUMENT, "hierarchy write: no scene or no path");
  size_t n = strlen(ply_path);
  size_t base_len = (n > 4 && !strcasecmp(ply_path + n - 4, ".ply")) ? n - 4 : n;
  char *path = malloc(base_len + 32);
  if (!path) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", ply_path);
  memcpy(path, ply_path, base_len);
  memcpy(path + base_len, ".hierarchy.json", 16);
  tsr_status st = write_hierarchy_json(h, path, err);
  free(path);
  if (st) return st;
  return tsr_gen_scene_write(&h->scene, ply_path, flags, err);
}
