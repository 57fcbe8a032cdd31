/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The hierarchical writers (tessera/export.h) and the lossless check through a hierarchy
 * (tsr_hierarchy_deviations; thesis ch. 9, Definition 20: every path from the root is one
 * instance), on a scene whose hierarchy is known because the test builds it:
 *
 *   pattern P (level 1) = chiral tetrahedron T + chiral tetrahedron U
 *   pattern Q (level 2) = P, P mirrored (det -1), and a box W of its own
 *   root (level 3)      = Q twice (the second rotated), two loose copies of T and a unique tile V
 *
 * Every tile is placed by composing the transforms of its path, so the world triangles are the
 * ground truth; the HAG is written by hand from the same transforms (node frames: the world
 * around each pattern's reference instance, as tessera/hierarchy.h defines them). Checked:
 *  - the check through the hierarchy finds every input tile drawn once, every triangle rebuilt,
 *    and deviations within the tolerance (exact, X3D digits, glTF float32);
 *  - a wrong hierarchy is caught: a mirrored arc made proper, two slots swapped, an arc dropped;
 *  - the writers accept it; the hierarchical X3D is smaller than the one-level one; the glTF
 *    EXT_mesh_gpu_instancing variant declares the extension; colours: same class same colour,
 *    distinct classes distinct colours (over the first 64 ids), grey with no_colors.
 * With an argument DIR the files are left in DIR (input.obj, scene.x3d, one.x3d, flat.x3d,
 * scene.glb, scene_gpu.glb, one_gpu.glb, flat.glb, grey.x3d, grey.glb) for
 * tests/test_x3d_client.sh, which reads them with tovrmlx3d, the Khronos validator and an
 * expander of its own. Random shapes and rotations (fresh seed, TESSERA_TEST_SEED replays). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "check.h"
#include "tessera/export.h"
#include "tessera/hierarchy.h"
#include "tessera/instancing.h"

typedef struct {
  double M[9], t[3];
} xf;

static void xf_mul(const xf *a, const xf *b, xf *ab) { /* ab = a o b */
  xf r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.M[3 * i + j] = a->M[3 * i] * b->M[j] + a->M[3 * i + 1] * b->M[3 + j] + a->M[3 * i + 2] * b->M[6 + j];
    r.t[i] = a->M[3 * i] * b->t[0] + a->M[3 * i + 1] * b->t[1] + a->M[3 * i + 2] * b->t[2] + a->t[i];
  }
  *ab = r;
}
static double det3(const double *M) {
  return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}
static const xf IDENTITY = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};

typedef struct {
  size_t n_v, n_t;
  double v[8][3];
  int t[12][3];
} shape;

static void random_tetrahedron(tsr_rng *rng, shape *s, double size) {
  for (;;) {
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k) s->v[i][k] = size * tsr_rng_range(rng, -1, 1);
    double e[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) e[i][k] = s->v[i + 1][k] - s->v[0][k];
    double vol = det3(&e[0][0]);
    if (fabs(vol) < 0.3 * size * size * size) continue;
    if (vol < 0) /* swap two vertices: positive orientation, faces outward below */
      for (int k = 0; k < 3; ++k) {
        double x = s->v[1][k];
        s->v[1][k] = s->v[2][k], s->v[2][k] = x;
      }
    break;
  }
  static const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s->n_v = 4, s->n_t = 4;
  memcpy(s->t, faces, sizeof faces);
}

static void box(shape *s, double a, double b, double c) {
  s->n_v = 8, s->n_t = 12;
  for (int i = 0; i < 8; ++i) s->v[i][0] = (i & 1) ? a : -a, s->v[i][1] = (i & 2) ? b : -b, s->v[i][2] = (i & 4) ? c : -c;
  static const int faces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                   {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  memcpy(s->t, faces, sizeof faces);
}

typedef struct {
  double *pos;
  uint32_t *tri;
  size_t n_v, n_t;
} soup_builder;

/* The shape under x (a mirrored placement reverses the corner order, so its faces still point
 * outward, as a modeller's mirror copy does). */
static void place(soup_builder *b, const shape *s, const xf *x) {
  int mirrored = det3(x->M) < 0;
  size_t base = b->n_v;
  for (size_t i = 0; i < s->n_v; ++i, ++b->n_v)
    for (int r = 0; r < 3; ++r)
      b->pos[3 * b->n_v + r] = x->M[3 * r] * s->v[i][0] + x->M[3 * r + 1] * s->v[i][1] + x->M[3 * r + 2] * s->v[i][2] + x->t[r];
  for (size_t t = 0; t < s->n_t; ++t, ++b->n_t) {
    b->tri[3 * b->n_t] = (uint32_t)(base + s->t[t][0]);
    b->tri[3 * b->n_t + 1] = (uint32_t)(base + s->t[t][mirrored ? 2 : 1]);
    b->tri[3 * b->n_t + 2] = (uint32_t)(base + s->t[t][mirrored ? 1 : 2]);
  }
}

static void random_isometry(tsr_rng *rng, xf *x, double reach, int mirrored) {
  tsr_rng_rotation(rng, x->M);
  if (mirrored)
    for (int r = 0; r < 3; ++r) x->M[3 * r] = -x->M[3 * r];
  for (int k = 0; k < 3; ++k) x->t[k] = tsr_rng_range(rng, -reach, reach);
}

/* ---- the hand-built HAG --------------------------------------------------------------- */
static uint32_t *u32(size_t n, const uint32_t *v) {
  uint32_t *p = malloc((n + 1) * sizeof *p);
  memcpy(p, v, n * sizeof *p);
  return p;
}
static void set_arc(tsr_hierarchy_arc *a, uint32_t child, uint32_t instance, const xf *x, size_t n, const uint32_t *slots) {
  a->child = child, a->instance = instance;
  memcpy(a->M, x->M, sizeof a->M), memcpy(a->t, x->t, sizeof a->t);
  a->slots = u32(n, slots);
}

static void hag_free(tsr_hierarchy *h) {
  for (size_t i = 0; i < h->n_nodes; ++i) {
    tsr_hierarchy_node *nd = &h->nodes[i];
    for (size_t a = 0; a < nd->n_arcs; ++a) free(nd->arcs[a].slots);
    free(nd->arcs), free(nd->tiles), free(nd->own);
  }
  free(h->nodes);
  memset(h, 0, sizeof *h);
}

static double check_hierarchy(const tsr_soup *s, const tsr_tiles *tiles, const tsr_instancing *in, const tsr_hierarchy *h,
                              int digits, size_t *rebuilt, size_t *drawn, int *covered, double dev[3]) {
  tsr_encoding x3d, glb;
  tsr_x3d_encoding(&digits, &x3d);
  tsr_glb_encoding(&glb);
  const tsr_encoding *encs[3] = {NULL, &x3d, &glb};
  tsr_error e;
  tsr_status st = tsr_hierarchy_deviations(s, tiles, in, h, encs, 3, dev, rebuilt, drawn, covered, &e);
  CHECK(st == TSR_OK, "tsr_hierarchy_deviations: %s", e.message);
  return fmax(fmax(dev[0], dev[1]), dev[2]);
}

static size_t file_size(const char *path) {
  struct stat sb;
  return stat(path, &sb) == 0 ? (size_t)sb.st_size : 0;
}

static int file_contains(const char *path, const char *needle) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  size_t n = file_size(path);
  char *buf = malloc(n + 1);
  size_t got = fread(buf, 1, n, fp);
  fclose(fp);
  buf[got] = 0;
  int found = memmem(buf, got, needle, strlen(needle)) != NULL;
  free(buf);
  return found;
}

int main(int argc, char **argv) {
  uint64_t seed = tsr_test_seed();
  tsr_rng rng;
  tsr_rng_seed(&rng, seed);
  const char *dir = argc > 1 ? argv[1] : tsr_test_tmpdir();
  mkdir(dir, 0755);

  /* shapes and the transforms of the design */
  shape T, U, V, W;
  random_tetrahedron(&rng, &T, 1.0);
  random_tetrahedron(&rng, &U, 0.8);
  random_tetrahedron(&rng, &V, 1.3);
  box(&W, 0.6, 0.3, 0.2);
  xf p_T, p_U, q_Pa = IDENTITY, q_Pb, q_W, s_Q0 = IDENTITY, s_Q1, s_T, s_V, s_T2;
  random_isometry(&rng, &p_T, 0.5, 0);
  random_isometry(&rng, &p_U, 0.5, 0);
  p_U.t[0] += 3; /* U beside T */
  random_isometry(&rng, &q_Pb, 1, 1); /* the mirrored sub-instance */
  q_Pb.t[1] += 8;
  random_isometry(&rng, &q_W, 1, 0);
  q_W.t[1] -= 6;
  random_isometry(&rng, &s_Q1, 2, 0);
  s_Q1.t[0] += 30;
  random_isometry(&rng, &s_T, 1, 0);
  s_T.t[2] += 30;
  random_isometry(&rng, &s_V, 1, 0);
  s_V.t[2] -= 30;
  random_isometry(&rng, &s_T2, 1, 0);
  s_T2.t[1] -= 30;

  /* the world: tiles numbered in the order they are written (tessera numbers tiles by their
   * lowest triangle): Q0 = {T0, U1, T2, U3, W4}, Q1 = {T5, U6, T7, U8, W9}, T10, V11, T12 */
  soup_builder b = {.pos = malloc(3 * 160 * sizeof(double)), .tri = malloc(3 * 160 * sizeof(uint32_t))};
  const xf *scene_q[2] = {&s_Q0, &s_Q1}, *q_p[2] = {&q_Pa, &q_Pb};
  for (int qi = 0; qi < 2; ++qi) {
    for (int pi = 0; pi < 2; ++pi) {
      xf qp, x;
      xf_mul(scene_q[qi], q_p[pi], &qp);
      xf_mul(&qp, &p_T, &x);
      place(&b, &T, &x);
      xf_mul(&qp, &p_U, &x);
      place(&b, &U, &x);
    }
    xf x;
    xf_mul(scene_q[qi], &q_W, &x);
    place(&b, &W, &x);
  }
  place(&b, &T, &s_T);
  place(&b, &V, &s_V);
  place(&b, &T, &s_T2);
  tsr_soup s = {0};
  s.n_vertices = b.n_v, s.positions = b.pos, s.n_triangles = b.n_t, s.triangles = b.tri;
  s.face_index = calloc(b.n_t, sizeof(uint32_t));

  tsr_device *dev;
  tsr_error e;
  tsr_device_options dopt = {.kind = TSR_DEVICE_CPU};
  CHECK(tsr_device_open(&dopt, &dev, &e) == TSR_OK, "device: %s", e.message);
  tsr_tiles tiles;
  CHECK(tsr_tiles_build(&s, NULL, &tiles, &e) == TSR_OK, "tiles: %s", e.message);
  CHECK(tsr_tiles_measure(&s, &tiles, dev, &e) == TSR_OK, "measure: %s", e.message);
  CHECK(tiles.n_tiles == 13, "%zu tiles, the design has 13", tiles.n_tiles);
  if (tiles.n_tiles != 13) return tsr_test_finish();
  tsr_moments m;
  tsr_moments_options mo = {.max_order = 8};
  CHECK(tsr_moments_of_tiles(&s, &tiles, &mo, dev, &m, &e) == TSR_OK, "moments: %s", e.message);
  tsr_instancing in;
  tsr_instancing_options io = {0};
  CHECK(tsr_instancing_compute(&s, &tiles, &m, &io, dev, &in, &e) == TSR_OK, "instancing: %s", e.message);

  /* the HAG: node 0 root, 1 = Q, 2 = P; frames: the world around each reference instance
   * (Q's reference is Q0, placed by the identity; P's is P_a of Q0, also the identity) */
  tsr_hierarchy h = {0};
  h.n_nodes = 3;
  h.nodes = calloc(3, sizeof *h.nodes);
  const uint32_t all[13] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  tsr_hierarchy_node *root = &h.nodes[0], *nq = &h.nodes[1], *np = &h.nodes[2];
  root->pattern = -1, root->n_tiles = 13, root->tiles = u32(13, all);
  root->n_own = 3, root->own = u32(3, (const uint32_t[]){10, 11, 12});
  root->n_arcs = 2, root->arcs = calloc(2, sizeof(tsr_hierarchy_arc));
  set_arc(&root->arcs[0], 1, 0, &IDENTITY, 5, (const uint32_t[]){0, 1, 2, 3, 4});
  set_arc(&root->arcs[1], 1, 1, &s_Q1, 5, (const uint32_t[]){5, 6, 7, 8, 9});
  nq->pattern = 1, nq->n_tiles = 5, nq->tiles = u32(5, all);
  nq->n_own = 1, nq->own = u32(1, (const uint32_t[]){4});
  nq->n_arcs = 2, nq->arcs = calloc(2, sizeof(tsr_hierarchy_arc));
  set_arc(&nq->arcs[0], 2, 0, &IDENTITY, 2, (const uint32_t[]){0, 1});
  set_arc(&nq->arcs[1], 2, 1, &q_Pb, 2, (const uint32_t[]){2, 3});
  np->pattern = 0, np->n_tiles = 2, np->tiles = u32(2, all);
  np->n_own = 2, np->own = u32(2, (const uint32_t[]){0, 1});
  root->level = 3, nq->level = 2, np->level = 1;
  root->n_paths = 1, nq->n_paths = 2, np->n_paths = 4;
  nq->n_parents = 2, np->n_parents = 2;
  h.depth = 3, h.n_arcs = 4, h.n_paths = 13;

  /* 1. the check through the hierarchy */
  int digits = 9;
  double tol = in.tolerance * tiles.diagonal, dev3[3];
  size_t rebuilt = 0, drawn = 0;
  int covered = 0;
  double worst = check_hierarchy(&s, &tiles, &in, &h, digits, &rebuilt, &drawn, &covered, dev3);
  CHECK(worst <= tol, "deviation through the hierarchy %.3g (exact %.3g, x3d %.3g, glb %.3g) above %.3g (seed %llu)", worst, dev3[0],
        dev3[1], dev3[2], tol, (unsigned long long)seed);
  CHECK(rebuilt == s.n_triangles, "%zu of %zu triangles rebuilt through the hierarchy", rebuilt, s.n_triangles);
  CHECK(drawn == 13 && covered, "%zu tiles drawn, covered %d", drawn, covered);
  CHECK(dev3[0] < 1e-9 * (1 + tiles.diagonal), "exact deviation %.3g: the hand-built maps are exact", dev3[0]);

  /* 2. wrong hierarchies are caught */
  tsr_hierarchy_arc *mir = &nq->arcs[1];
  double keep[9];
  memcpy(keep, mir->M, sizeof keep);
  for (int r = 0; r < 3; ++r) mir->M[3 * r] = -mir->M[3 * r]; /* the mirrored arc made proper */
  worst = check_hierarchy(&s, &tiles, &in, &h, digits, &rebuilt, &drawn, &covered, dev3);
  CHECK(!(worst <= tol) && rebuilt < s.n_triangles, "a proper map in place of the mirror passed (deviation %.3g)", worst);
  memcpy(mir->M, keep, sizeof keep);
  uint32_t sl = mir->slots[0];
  mir->slots[0] = mir->slots[1], mir->slots[1] = sl; /* T and U swapped */
  worst = check_hierarchy(&s, &tiles, &in, &h, digits, &rebuilt, &drawn, &covered, dev3);
  CHECK(!(worst <= tol) && rebuilt < s.n_triangles, "swapped slots passed (deviation %.3g)", worst);
  mir->slots[1] = mir->slots[0], mir->slots[0] = sl;
  root->n_arcs = 1; /* the second Q dropped */
  worst = check_hierarchy(&s, &tiles, &in, &h, digits, &rebuilt, &drawn, &covered, dev3);
  CHECK(!covered && drawn == 8 && rebuilt < s.n_triangles, "a dropped arc passed (%zu drawn, covered %d)", drawn, covered);
  root->n_arcs = 2;
  worst = check_hierarchy(&s, &tiles, &in, &h, digits, &rebuilt, &drawn, &covered, dev3);
  CHECK(worst <= tol && covered && rebuilt == s.n_triangles, "the restored hierarchy fails");

  /* 3. the files */
  char path[4096];
  size_t bytes[16] = {0};
  struct {
    const char *name;
    int glb, flat, hier, gpu, grey;
  } jobs[] = {{"scene.x3d", 0, 0, 1, 0, 0}, {"one.x3d", 0, 0, 0, 0, 0},     {"flat.x3d", 0, 1, 0, 0, 0},
              {"grey.x3d", 0, 0, 1, 0, 1},  {"scene.glb", 1, 0, 1, 0, 0},   {"scene_gpu.glb", 1, 0, 1, 1, 0},
              {"one_gpu.glb", 1, 0, 0, 1, 0}, {"flat.glb", 1, 1, 0, 0, 0}, {"grey.glb", 1, 0, 1, 0, 1},
              {"one.glb", 1, 0, 0, 0, 0}};
  for (size_t j = 0; j < sizeof jobs / sizeof jobs[0]; ++j) {
    snprintf(path, sizeof path, "%s/%s", dir, jobs[j].name);
    tsr_export_options xo = {.digits = digits, .flat = jobs[j].flat, .hierarchy = jobs[j].hier ? &h : NULL,
                             .gpu_instancing = jobs[j].gpu, .no_colors = jobs[j].grey};
    tsr_status st = jobs[j].glb ? tsr_write_glb(path, &s, &tiles, &in, &xo, &bytes[j], &e)
                                : tsr_write_x3d(path, &s, &tiles, &in, &xo, &bytes[j], &e);
    CHECK(st == TSR_OK && bytes[j] > 0 && bytes[j] == file_size(path), "%s: %s", jobs[j].name, st ? e.message : "size");
  }
  CHECK(bytes[0] < bytes[1], "hierarchical X3D %zu bytes, one-level %zu: not smaller", bytes[0], bytes[1]);
  snprintf(path, sizeof path, "%s/scene.x3d", dir);
  CHECK(file_contains(path, "<Group DEF='P1'>") && file_contains(path, "<Group DEF='P2'>") && file_contains(path, "<Group USE='P1'/>") &&
            file_contains(path, "<Group USE='P2'/>") && file_contains(path, "scale='1 1 -1'"),
        "scene.x3d lacks the pattern DEF/USE or the mirrored arc");
  CHECK(file_contains(path, "<Viewpoint") && file_contains(path, "<NavigationInfo headlight='true'") &&
            file_contains(path, "<Material diffuseColor="),
        "scene.x3d lacks the viewpoint, the headlight or the materials");
  snprintf(path, sizeof path, "%s/scene_gpu.glb", dir);
  CHECK(file_contains(path, "\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\"]"), "scene_gpu.glb does not use EXT_mesh_gpu_instancing");
  snprintf(path, sizeof path, "%s/scene.glb", dir);
  CHECK(!file_contains(path, "EXT_mesh_gpu_instancing"), "scene.glb uses EXT_mesh_gpu_instancing without gpu_instancing");
  snprintf(path, sizeof path, "%s/grey.x3d", dir);
  CHECK(file_contains(path, "diffuseColor='0.7 0.7 0.7'") && !file_contains(path, "<Appearance DEF='C0'>"),
        "grey.x3d is not plain grey");
  /* a bad hierarchy is refused, and no file is left */
  root->n_tiles = 12;
  snprintf(path, sizeof path, "%s/bad.x3d", dir);
  tsr_export_options bad = {.hierarchy = &h};
  CHECK(tsr_write_x3d(path, &s, &tiles, &in, &bad, NULL, &e) != TSR_OK && file_size(path) == 0, "a root of 12 tiles was written");
  root->n_tiles = 13;

  /* 4. colours: stable, distinct between classes, grey on request */
  double c0[3], c1[3];
  for (uint32_t a = 0; a < 64; ++a) {
    tsr_export_class_colour(a, 0, c0);
    tsr_export_class_colour(a, 0, c1);
    CHECK(!memcmp(c0, c1, sizeof c0), "class %u: colour not stable", a);
    for (int k = 0; k < 3; ++k) CHECK(c0[k] >= 0 && c0[k] <= 1, "class %u: colour out of [0, 1]", a);
    for (uint32_t b2 = 0; b2 < a; ++b2) {
      tsr_export_class_colour(b2, 0, c1);
      double d = fabs(c0[0] - c1[0]) + fabs(c0[1] - c1[1]) + fabs(c0[2] - c1[2]);
      CHECK(d > 1e-3, "classes %u and %u get the same colour", a, b2);
    }
    tsr_export_class_colour(a, 1, c1);
    CHECK(c1[0] == 0.7 && c1[1] == 0.7 && c1[2] == 0.7, "no_colors is not grey");
  }
  /* the viewpoint sees the whole box: every vertex inside the cone of half angle fov/2 */
  double centre[3], eye[3], fov = 0.785398163397448;
  double radius = tsr_export_viewpoint(&s, fov, centre, eye);
  CHECK(radius > 0 && eye[2] > centre[2], "viewpoint not on the +z side");
  for (size_t v = 0; v < s.n_vertices; ++v) {
    const double *p = s.positions + 3 * v;
    double dx = p[0] - eye[0], dy = p[1] - eye[1], dz = eye[2] - p[2];
    CHECK(dz > 0 && sqrt(dx * dx + dy * dy) <= dz * tan(fov / 2) * (1 + 1e-9), "vertex %zu outside the view", v);
  }

  /* input.obj: the world triangles, for the X3D client test's own expansion */
  snprintf(path, sizeof path, "%s/input.obj", dir);
  FILE *fp = fopen(path, "w");
  CHECK(fp != NULL, "cannot write %s", path);
  if (fp) {
    for (size_t v = 0; v < s.n_vertices; ++v) fprintf(fp, "v %.17g %.17g %.17g\n", s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]);
    for (size_t t = 0; t < s.n_triangles; ++t) fprintf(fp, "f %u %u %u\n", s.triangles[3 * t] + 1, s.triangles[3 * t + 1] + 1, s.triangles[3 * t + 2] + 1);
    fclose(fp);
  }
  printf("test_export_hierarchy: X3D hierarchical %zu, one-level %zu, flat %zu bytes; GLB %zu, gpu %zu, flat %zu; files in %s\n", bytes[0],
         bytes[1], bytes[2], bytes[4], bytes[5], bytes[7], dir);
  hag_free(&h);
  tsr_instancing_free(&in);
  tsr_moments_free(&m);
  tsr_tiles_free(&tiles);
  tsr_soup_free(&s);
  tsr_device_close(dev);
  return tsr_test_finish();
}
