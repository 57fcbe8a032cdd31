/* SPDX-License-Identifier: GPL-3.0-or-later */
/* libFuzzer harness for the whole pipeline: the input's bytes choose a scene and its mutations,
 * the scene is written as an OBJ, and `tessera analyze SCENE.obj -o OUTDIR --quiet` runs in this
 * process (cmd_analyze of host/cli, linked in without main.c).
 *
 * The scene (bounded at MAX_TRIANGLES, so that one run takes well under a second or two in this
 * build): 1..4 shapes of tessera-gen (bench/gen: Platonic solids, prisms, antiprisms, pyramids,
 * tubes and cylinders with k sides, CAD-style walled tubes, sided prisms and grid boxes, a blob,
 * propellers), each placed 1..8 times on a grid under a rotation (none, quarter turns, an angle
 * about z, uniformly random), a mirror, a re-meshing or a scaling, or over the previous copy;
 * then up to 16 mutations: faces duplicated (sharing the corners or not), overlapping coplanar
 * faces, zero-area faces (collinear or with a repeated corner), slivers on an edge, flipped
 * windings (a face, an object), faces removed, near-copies of an object 0.25..20 tolerances away,
 * objects duplicated in place or moved by far less than the tolerance, the scene scaled by 1e±3,
 * 1e±6, 1e±12, and extreme but finite values (moved to 1e15, an object at 1e300, scaled by 1e150
 * or 1e-150, a corner at a tenth of DBL_MAX; never past DBL_MAX/4); the coordinates written
 * with 2..7 or 17 significant digits. One byte picks --match surface, --hierarchy none, --mirrors copy,
 * --threads 1 or 2, and whether to run the same input twice (the repeat check).
 *
 * Each run must end in one of two ways, anything else is a finding (abort() with a message):
 * - exit 0: OUTDIR holds exactly report.json, report.html, scene.x3d, scene.glb, flat.x3d,
 *   flat.glb and (unless --hierarchy none) hierarchy.json, hierarchy.dot, hierarchy.svg;
 *   report.json says the check asked for ("lossless" or "surface") passed (lossless.ok or
 *   surface.ok) and counts the triangles written; stderr holds nothing but the documented
 *   notes that name the input (tiles written flat, classes left out of the scene level);
 * - exit 1: stderr holds one error line "tessera: <input>: ..." or "tessera: <input>:LINE: ..."
 *   (besides those notes), which is not the failure of the final check (a bug by analyze's own
 *   account) nor an internal error, and OUTDIR holds no file.
 * The sanitizers' reports (UBSan made fatal), crashes, aborts and libFuzzer's -timeout are
 * findings of their own. With the repeat check (and --threads 1) the second run must give the
 * same exit code, the same stderr and the same report.json figures and check: cmd_analyze keeps
 * no state between calls.
 *
 * analyze's stderr (fd 2, so Graphviz's too) goes to a file during the call; the sanitizers
 * report to the saved real stderr meanwhile (__sanitizer_set_report_fd). libFuzzer's own
 * one-line notes of a crash or timeout inside the call land in that file, which a dead run
 * leaves behind (its path is printed at start-up). At exit the harness prints how the runs
 * ended and the first distinct error messages. TSR_FUZZ_PIPELINE_SCENE=FILE.obj also writes each
 * scene there, to run a finding again through the command line. */
#include <cjson/cJSON.h>
#include <dirent.h>
#include <fcntl.h>
#include <float.h>
#include <math.h>
#include <sanitizer/common_interface_defs.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "tsr_gen.h"

#define FUZZ_NAME "fuzz_pipeline"
#include "fuzz_common.h"

enum { MAX_TRIANGLES = 3000, MAX_OBJECTS = 40, MAX_SHAPES = 4, MAX_COPIES = 8, MAX_MUTATIONS = 16 };

/* ---- the input's bytes, read front to back (0 once they run out) ---------------------------- */
typedef struct {
  const uint8_t *p;
  size_t n, i;
} bytes;
static unsigned take(bytes *b) { return b->i < b->n ? b->p[b->i++] : 0u; }
static unsigned take_below(bytes *b, unsigned k) { return take(b) % k; }
static unsigned take16(bytes *b) { return take(b) << 8 | take(b); }
static double take_unit(bytes *b) { return take16(b) / 65536.0; } /* [0, 1) */

/* ---- objects: a mesh of its own vertices ------------------------------------------------------ */
typedef struct {
  double *p;
  uint32_t *t;
  size_t nv, nt, cv, ct;
} object;

typedef struct {
  object obj[MAX_OBJECTS];
  size_t n_obj, n_triangles;
  int digits;
} scene;

static void *grow(void *a, size_t *cap, size_t need, size_t each) {
  if (need <= *cap) return a;
  size_t c = *cap ? 2 * *cap : 16;
  while (c < need) c *= 2;
  void *q = realloc(a, c * each);
  if (!q) fuzz_fail("out of memory", "scene");
  *cap = c;
  return q;
}
static uint32_t add_vertex(object *o, const double x[3]) {
  o->p = grow(o->p, &o->cv, o->nv + 1, 3 * sizeof(double));
  memcpy(o->p + 3 * o->nv, x, 3 * sizeof(double));
  return (uint32_t)o->nv++;
}
static void add_triangle(scene *s, object *o, uint32_t a, uint32_t b, uint32_t c) {
  o->t = grow(o->t, &o->ct, o->nt + 1, 3 * sizeof(uint32_t));
  o->t[3 * o->nt] = a, o->t[3 * o->nt + 1] = b, o->t[3 * o->nt + 2] = c;
  o->nt++, s->n_triangles++;
}
static object *new_object(scene *s) { return s->n_obj < MAX_OBJECTS ? &s->obj[s->n_obj++] : NULL; }
static void object_from_mesh(scene *s, object *o, const tsr_gen_mesh *m) {
  for (size_t v = 0; v < m->n_vertices; ++v) add_vertex(o, m->positions + 3 * v);
  for (size_t t = 0; t < m->n_triangles; ++t) add_triangle(s, o, m->triangles[3 * t], m->triangles[3 * t + 1], m->triangles[3 * t + 2]);
}
static void scene_free(scene *s) {
  for (size_t i = 0; i < s->n_obj; ++i) free(s->obj[i].p), free(s->obj[i].t);
  memset(s, 0, sizeof *s);
}
static void transform(object *o, const double M[9], const double t[3]) {
  for (size_t v = 0; v < o->nv; ++v) {
    double *x = o->p + 3 * v, y[3];
    tsr_gen_mat_vec(M, x, y);
    for (int d = 0; d < 3; ++d) x[d] = y[d] + (t ? t[d] : 0);
  }
}
static double scene_max_abs(const scene *s) {
  double m = 0;
  for (size_t i = 0; i < s->n_obj; ++i)
    for (size_t k = 0; k < 3 * s->obj[i].nv; ++k) m = fmax(m, fabs(s->obj[i].p[k]));
  return m;
}
/* (extreme but finite: a scaling or a move that would overflow is left out) */
static void scale_scene(scene *s, double f) {
  if (!(scene_max_abs(s) * f < DBL_MAX / 4)) return;
  for (size_t i = 0; i < s->n_obj; ++i)
    for (size_t k = 0; k < 3 * s->obj[i].nv; ++k) s->obj[i].p[k] *= f;
}
static void translate_scene(scene *s, const double t[3]) {
  if (!(scene_max_abs(s) + fmax(fabs(t[0]), fmax(fabs(t[1]), fabs(t[2]))) < DBL_MAX / 4)) return;
  for (size_t i = 0; i < s->n_obj; ++i)
    for (size_t v = 0; v < s->obj[i].nv; ++v)
      for (int d = 0; d < 3; ++d) s->obj[i].p[3 * v + d] += t[d];
}
static double object_diagonal(const object *o) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
  for (size_t v = 0; v < o->nv; ++v)
    for (int d = 0; d < 3; ++d) lo[d] = fmin(lo[d], o->p[3 * v + d]), hi[d] = fmax(hi[d], o->p[3 * v + d]);
  for (int d = 0; d < 3 && o->nv; ++d) s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return sqrt(s);
}

/* ---- the shapes -------------------------------------------------------------------------------- */
static int build_shape(bytes *b, tsr_gen_mesh *m) {
  unsigned kind = take_below(b, 16), param = take(b);
  int n = 3 + (int)(param % 14); /* 3..16 sides */
  switch (kind) {
  case 0: return tsr_gen_tetrahedron(m, NULL);
  case 1: return tsr_gen_cube(m, NULL);
  case 2: return tsr_gen_octahedron(m, NULL);
  case 3: return tsr_gen_icosahedron(m, NULL);
  case 4: return tsr_gen_dodecahedron(m, NULL);
  case 5: return tsr_gen_prism(n, m, NULL);
  case 6: return tsr_gen_antiprism(n, m, NULL);
  case 7: return tsr_gen_pyramid(n, m, NULL);
  case 8: return tsr_gen_tube(n, m, NULL, NULL);
  case 9: return tsr_gen_cylinder(n, m, NULL, NULL);
  case 10: return tsr_gen_walled_tube(n, 1.0, 0.4 + 0.5 * (param >> 7), 2.0, (int)(param >> 6 & 1), m, NULL, NULL);
  case 11: return tsr_gen_sided_prism(n, 1.0, 0.5 + (param >> 5 & 3), (int)(param >> 6 & 1), (int)(param >> 7), m, NULL, NULL);
  case 12: return tsr_gen_grid_box(1.0, 1.0 + 0.5 * (param >> 7), 1.7, 1 + (int)(param % 3), m, NULL, NULL);
  case 13: return tsr_gen_blob(1 + param, 1, m, NULL, NULL);
  case 14: return tsr_gen_propeller_cyclic(2 + (int)(param % 3), m, NULL); /* 336 triangles with 2 blades */
  default: return tsr_gen_propeller_dihedral(2 + (int)(param % 3), m, NULL);
  }
}

/* the motion of a copy: a rotation (none, quarter turns, an angle about z, Haar random), maybe a
 * mirror; *extra gets the byte's other choices */
static void copy_motion(bytes *b, double M[9], unsigned *extra) {
  unsigned c = take(b);
  *extra = c >> 4;
  tsr_gen_mat_identity(M);
  static const double axes[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  switch (c & 3) {
  case 1: tsr_gen_mat_rotation(axes[(c >> 2) % 3], M_PI / 2 * (1 + take_below(b, 3)), M); break;
  case 2: tsr_gen_mat_rotation(axes[2], 2 * M_PI * take_unit(b), M); break;
  case 3: {
    tsr_gen_rng r;
    tsr_gen_rng_seed(&r, take16(b));
    tsr_gen_rng_rotation(&r, M);
    break;
  }
  default: break;
  }
  if (c & 16) { /* a mirror through x = 0, y = 0 or z = 0 after the rotation */
    double F[9];
    tsr_gen_mat_reflection(axes[(c >> 2) % 3], F);
    tsr_gen_mat_mul(F, M, M);
  }
}

static void build_scene(bytes *b, scene *s) {
  tsr_gen_mesh shapes[MAX_SHAPES];
  memset(shapes, 0, sizeof shapes);
  int n_shapes = 1 + (int)take_below(b, MAX_SHAPES), built = 0;
  double radius = 0;
  for (int i = 0; i < n_shapes; ++i) {
    if (build_shape(b, &shapes[built]) == TSR_GEN_OK) radius = fmax(radius, tsr_gen_mesh_radius(&shapes[built])), built++;
    else tsr_gen_mesh_free(&shapes[built]);
  }
  double spacing = 3 * radius + 1;
  size_t slot = 0;
  for (int i = 0; i < built; ++i) {
    int copies = 1 + (int)take_below(b, MAX_COPIES);
    for (int c = 0; c < copies; ++c) {
      if (s->n_triangles + shapes[i].n_triangles + 64 > MAX_TRIANGLES) break; /* (room for a re-meshing) */
      double M[9];
      unsigned extra;
      copy_motion(b, M, &extra);
      tsr_gen_mesh m;
      if (tsr_gen_mesh_copy(&shapes[i], &m) != TSR_GEN_OK) fuzz_fail("out of memory", "mesh copy");
      if (extra & 2) tsr_gen_remesh(&m, take(b), 1 + take_below(b, 6)); /* congruent, meshed differently */
      if (extra & 4) tsr_gen_scale(&m, 1 + take_below(b, 4) * 0.5);     /* similar, not congruent */
      object *o = new_object(s);
      if (!o) {
        tsr_gen_mesh_free(&m);
        break;
      }
      object_from_mesh(s, o, &m);
      tsr_gen_mesh_free(&m);
      /* over the previous copy's place (overlapping, intersecting) or a slot of its own */
      size_t at = (extra & 8) && slot ? slot - 1 : slot++;
      double t[3] = {spacing * (double)(at % 4), spacing * (double)(at / 4 % 4), spacing * (double)(at / 16)};
      if (extra & 8) t[0] += 0.25 * radius * take_unit(b);
      transform(o, M, t);
      if (tsr_gen_mat_det(M) < 0) /* a mirror image keeps its outward winding, as a modeller's copy */
        for (size_t k = 0; k < o->nt; ++k) {
          uint32_t x = o->t[3 * k + 1];
          o->t[3 * k + 1] = o->t[3 * k + 2], o->t[3 * k + 2] = x;
        }
    }
  }
  for (int i = 0; i < built; ++i) tsr_gen_mesh_free(&shapes[i]);
}

/* ---- the mutations ------------------------------------------------------------------------------ */
static void corner(const object *o, size_t t, int k, double x[3]) { memcpy(x, o->p + 3 * o->t[3 * t + (size_t)k], 3 * sizeof(double)); }

static void mutate(bytes *b, scene *s) {
  int n = (int)take_below(b, MAX_MUTATIONS + 1);
  for (int i = 0; i < n && s->n_obj && s->n_triangles < MAX_TRIANGLES; ++i) {
    unsigned op = take_below(b, 16);
    object *o = &s->obj[take_below(b, (unsigned)s->n_obj)];
    if (!o->nt) continue;
    size_t t = take16(b) % o->nt;
    double a[3], c1[3], c2[3], x[3], y[3], z[3];
    corner(o, t, 0, a), corner(o, t, 1, c1), corner(o, t, 2, c2);
    uint32_t ia = o->t[3 * t], ib = o->t[3 * t + 1], ic = o->t[3 * t + 2];
    switch (op) {
    case 0: add_triangle(s, o, ia, ib, ic); break; /* a duplicated face, same corners */
    case 1:                                     /* a duplicated face with corners of its own */
      add_triangle(s, o, add_vertex(o, a), add_vertex(o, c1), add_vertex(o, c2));
      break;
    case 2: { /* an overlapping coplanar face: shrunk about the centroid, shifted along an edge */
      double f = 0.3 + 0.6 * take_unit(b), g = 0.3 * take_unit(b);
      uint32_t v[3];
      for (int k = 0; k < 3; ++k) {
        const double *p = k == 0 ? a : k == 1 ? c1 : c2;
        for (int d = 0; d < 3; ++d) x[d] = (a[d] + c1[d] + c2[d]) / 3 + f * (p[d] - (a[d] + c1[d] + c2[d]) / 3) + g * (c1[d] - a[d]);
        v[k] = add_vertex(o, x);
      }
      add_triangle(s, o, v[0], v[1], v[2]);
      break;
    }
    case 3: /* zero area: collinear corners on an edge */
      for (int d = 0; d < 3; ++d) x[d] = a[d] + (0.1 + 0.8 * take_unit(b)) * (c1[d] - a[d]);
      add_triangle(s, o, ia, ib, add_vertex(o, x));
      break;
    case 4: add_triangle(s, o, ia, ia, take_below(b, 2) ? ib : ic); break; /* zero area: a repeated corner */
    case 5: { /* a sliver on an edge: apex at height 1e-3..1e-12 of the edge, off the plane */
      double h = pow(10, -3 - (int)take_below(b, 10)), nrm[3];
      for (int d = 0; d < 3; ++d) x[d] = c1[d] - a[d], y[d] = c2[d] - a[d];
      nrm[0] = x[1] * y[2] - x[2] * y[1], nrm[1] = x[2] * y[0] - x[0] * y[2], nrm[2] = x[0] * y[1] - x[1] * y[0];
      double ln = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]), le = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
      for (int d = 0; d < 3; ++d) z[d] = a[d] + 0.5 * x[d] + (ln > 0 ? h * le * nrm[d] / ln : 0);
      add_triangle(s, o, ib, ia, add_vertex(o, z));
      break;
    }
    case 6: o->t[3 * t + 1] = ic, o->t[3 * t + 2] = ib; break; /* a flipped face */
    case 7:                                                     /* a flipped object */
      for (size_t k = 0; k < o->nt; ++k) {
        uint32_t q = o->t[3 * k + 1];
        o->t[3 * k + 1] = o->t[3 * k + 2], o->t[3 * k + 2] = q;
      }
      break;
    case 8: /* a face removed: a hole (never the object's last one) */
      if (o->nt > 1) {
        memmove(o->t + 3 * t, o->t + 3 * t + 3, 3 * (o->nt - t - 1) * sizeof(uint32_t));
        o->nt--, s->n_triangles--;
      }
      break;
    case 9:  /* a near-copy moved beside the scene, 0.25..20 default tolerances (1e-6 of its diagonal) off */
    case 10: /* a duplicate in place, or moved by 1e-9 of its diagonal */
    case 11: {
      if (s->n_triangles + o->nt > MAX_TRIANGLES) break;
      object *q = new_object(s);
      if (!q) break;
      for (size_t v = 0; v < o->nv; ++v) add_vertex(q, o->p + 3 * v);
      for (size_t k = 0; k < o->nt; ++k) add_triangle(s, q, o->t[3 * k], o->t[3 * k + 1], o->t[3 * k + 2]);
      double diag = object_diagonal(o);
      if (op == 9) {
        static const double factor[4] = {0.25, 2, 5, 20};
        double f = factor[take_below(b, 4)] * 1e-6 * diag, shift[3] = {0, 0, 2.5 * diag + 1};
        int all = (int)take_below(b, 2);
        size_t one = take16(b) % q->nv;
        tsr_gen_rng r;
        tsr_gen_rng_seed(&r, take16(b));
        for (size_t v = 0; v < q->nv; ++v) {
          double u[3];
          tsr_gen_rng_unit_vector(&r, u);
          for (int d = 0; d < 3; ++d) q->p[3 * v + d] += shift[d] + (all || v == one ? f * u[d] : 0);
        }
      } else if (op == 11) {
        for (size_t v = 0; v < q->nv; ++v) q->p[3 * v] += 1e-9 * diag;
      }
      break;
    }
    case 12: { /* the scene scaled by 1e+-3, 1e+-6, 1e+-12 */
      static const double f[6] = {1e3, 1e-3, 1e6, 1e-6, 1e12, 1e-12};
      scale_scene(s, f[take_below(b, 6)]);
      break;
    }
    case 13: { /* extreme but finite */
      unsigned k = take_below(b, 5);
      if (k == 0) {
        double shift[3] = {1e15, -1e15 * take_unit(b), 0.5e15};
        translate_scene(s, shift);
      } else if (k == 1 && s->n_obj < MAX_OBJECTS) { /* a tetrahedron of size 1 at 1e300 */
        object *q = new_object(s);
        double p[4][3] = {{1e300, 0, 0}, {1e300 + 1e284, 0, 0}, {1e300, 1, 0}, {1e300, 0, 1}};
        for (int v = 0; v < 4; ++v) add_vertex(q, p[v]);
        add_triangle(s, q, 0, 2, 1), add_triangle(s, q, 0, 1, 3), add_triangle(s, q, 0, 3, 2), add_triangle(s, q, 1, 2, 3);
      } else if (k == 2) {
        scale_scene(s, 1e150);
      } else if (k == 3) {
        scale_scene(s, 1e-150);
      } else { /* one corner at a tenth of DBL_MAX */
        o->p[3 * (size_t)ia + take_below(b, 3)] = (take_below(b, 2) ? 1 : -1) * DBL_MAX / 10;
      }
      break;
    }
    case 14: { /* an object under a random rigid motion about its place (same shape, new frame) */
      double M[9], c[3] = {0, 0, 0}, t3[3];
      tsr_gen_rng r;
      tsr_gen_rng_seed(&r, take16(b));
      tsr_gen_rng_rotation(&r, M);
      for (size_t v = 0; v < o->nv; ++v)
        for (int d = 0; d < 3; ++d) c[d] += o->p[3 * v + d] / (double)o->nv;
      tsr_gen_mat_vec(M, c, t3);
      for (int d = 0; d < 3; ++d) t3[d] = c[d] - t3[d];
      transform(o, M, t3);
      break;
    }
    default: /* a face split into three at its centroid (the same surface, meshed differently) */
      for (int d = 0; d < 3; ++d) x[d] = (a[d] + c1[d] + c2[d]) / 3;
      uint32_t m = add_vertex(o, x);
      o->t[3 * t + 2] = m;
      add_triangle(s, o, ib, ic, m), add_triangle(s, o, ic, ia, m);
      break;
    }
  }
}

/* ---- the run ------------------------------------------------------------------------------------- */
static char base[256], in_path[320], out_dir[320], err_path[320];

static void write_obj(const scene *s, const char *path) {
  FILE *f = fopen(path, "w");
  if (!f) fuzz_fail("cannot write", path);
  size_t first = 1;
  for (size_t i = 0; i < s->n_obj; ++i) {
    const object *o = &s->obj[i];
    if (!o->nt) continue;
    fprintf(f, "o object%zu\n", i);
    for (size_t v = 0; v < o->nv; ++v)
      fprintf(f, "v %.*g %.*g %.*g\n", s->digits, o->p[3 * v], s->digits, o->p[3 * v + 1], s->digits, o->p[3 * v + 2]);
    for (size_t t = 0; t < o->nt; ++t)
      fprintf(f, "f %zu %zu %zu\n", first + o->t[3 * t], first + o->t[3 * t + 1], first + o->t[3 * t + 2]);
    first += o->nv;
  }
  if (fclose(f)) fuzz_fail("cannot write", path);
}

static char *read_text(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 4096, n = 0;
  char *s = malloc(cap);
  for (size_t got; s && (got = fread(s + n, 1, cap - n - 1, f)) > 0;) {
    n += got;
    if (n + 1 == cap) s = realloc(s, cap *= 2);
  }
  fclose(f);
  if (!s) fuzz_fail("out of memory", path);
  s[n] = 0;
  return s;
}

/* how many names OUTDIR holds (the first 16 into names); 0 when it does not exist */
static size_t list_dir(const char *dir, char names[16][64]) {
  DIR *d = opendir(dir);
  size_t n = 0;
  if (!d) return 0;
  for (struct dirent *e; (e = readdir(d));) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    if (n < 16) snprintf(names[n], 64, "%s", e->d_name);
    n++;
  }
  closedir(d);
  return n;
}

/* OUTDIR and everything in it */
static void clean_outputs(void) {
  char names[16][64];
  size_t n = list_dir(out_dir, names);
  for (size_t i = 0; i < n && i < 16; ++i) {
    char p[400];
    snprintf(p, sizeof p, "%s/%s", out_dir, names[i]);
    if (unlink(p)) rmdir(p); /* (a leftover .tessera-tmp-* folder is a finding before this) */
  }
  rmdir(out_dir);
  unlink(err_path);
}

static void remove_base(void) {
  clean_outputs();
  unlink(in_path);
  rmdir(base);
}

/* ---- what the runs gave, printed at exit -------------------------------------------------------- */
static size_t n_runs, n_ok, n_failed, n_flat, n_repeats;
static double slowest;
static char errors[8][200];
static size_t n_errors;

static void note_error(const char *line) {
  /* without the private path, so that equal messages compare equal */
  char text[200];
  const char *p = strstr(line, in_path);
  snprintf(text, sizeof text, "%s", p ? p + strlen(in_path) : line);
  char *nl = strchr(text, '\n');
  if (nl) *nl = 0;
  for (size_t i = 0; i < n_errors; ++i)
    if (!strncmp(errors[i], text, 60)) return;
  if (n_errors < 8) snprintf(errors[n_errors++], sizeof errors[0], "%s", text);
}

static void summary(void) {
  fprintf(stderr, "%s: %zu runs: %zu exit 0 (%zu with tiles written flat), %zu exit 1, %zu repeated; slowest %.2f s\n", FUZZ_NAME,
          n_runs, n_ok, n_flat, n_failed, n_repeats, slowest);
  for (size_t i = 0; i < n_errors; ++i) fprintf(stderr, "%s:   error: <input>%s\n", FUZZ_NAME, errors[i]);
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
  (void)argc, (void)argv;
  fuzz_make_dir(base, sizeof base);
  snprintf(in_path, sizeof in_path, "%s/scene.obj", base);
  snprintf(out_dir, sizeof out_dir, "%s/out", base);
  snprintf(err_path, sizeof err_path, "%s/stderr.txt", base);
  if (system("dot -V >/dev/null 2>&1") != 0) fuzz_fail("Graphviz 'dot' is needed (analyze writes hierarchy.svg)", "not found");
  fprintf(stderr, "%s: analyze's stderr goes to %s during each run (left there when a run dies)\n", FUZZ_NAME, err_path);
  atexit(summary);
  atexit(remove_base);
  return 0;
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* analyze with stderr into err_path; returns its exit code, *err its stderr (to free) */
static int run_analyze(int argc, char **argv, char **err) {
  fflush(stdout), fflush(stderr);
  int saved = dup(2), fd = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (saved < 0 || fd < 0 || dup2(fd, 2) < 0) fuzz_fail("cannot redirect stderr to", err_path);
  close(fd);
  __sanitizer_set_report_fd((void *)(intptr_t)saved);
  double t0 = now();
  int rc = cmd_analyze(argc, argv);
  double dt = now() - t0;
  fflush(stdout), fflush(stderr);
  dup2(saved, 2);
  close(saved);
  __sanitizer_set_report_fd((void *)(intptr_t)2);
  if (dt > slowest) slowest = dt;
  *err = read_text(err_path);
  if (!*err) fuzz_fail("cannot read", err_path);
  return rc;
}

/* a stderr line analyze may print on success or besides its error: the documented notes */
static int is_note(const char *line, size_t len) {
  char prefix[400];
  snprintf(prefix, sizeof prefix, "tessera: %s: ", in_path);
  if (strncmp(line, prefix, strlen(prefix))) return 0;
  const char *notes[] = {"tiles written flat (uninstanced)", "left out of the scene level"};
  for (size_t i = 0; i < 2; ++i) {
    const char *hit = strstr(line, notes[i]);
    if (hit && hit < line + len) return 1 + (int)i;
  }
  return 0;
}

static const cJSON *item(const cJSON *o, const char *key) { return cJSON_GetObjectItemCaseSensitive(o, key); }

/* exit 0: every file, nothing else; the check passed; the triangles counted */
static char *check_success(int surface, int hierarchy, size_t triangles, const char *err) {
  static const char *const files[9] = {"report.json",    "report.html",    "scene.x3d",    "scene.glb",    "flat.x3d",
                                       "flat.glb",       "hierarchy.json", "hierarchy.dot", "hierarchy.svg"};
  size_t want = hierarchy ? 9 : 6;
  char names[16][64];
  size_t n = list_dir(out_dir, names);
  for (size_t i = 0; i < want; ++i) {
    char p[400];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", out_dir, files[i]);
    if (stat(p, &st) || !S_ISREG(st.st_mode) || st.st_size == 0) fuzz_fail("exit 0 without this output file", files[i]);
  }
  if (n != want) fuzz_fail("exit 0 with other files in OUTDIR", n > want ? names[want < 16 ? want : 15] : "");
  for (const char *line = err; *line;) {
    const char *end = strchr(line, '\n');
    size_t len = end ? (size_t)(end - line) : strlen(line);
    int note = is_note(line, len);
    if (!note) fuzz_fail("exit 0 with a message on stderr", line);
    n_flat += note == 1;
    line += len + (end != NULL);
  }
  char p[400];
  snprintf(p, sizeof p, "%s/report.json", out_dir);
  char *text = read_text(p);
  cJSON *r = text ? cJSON_Parse(text) : NULL;
  free(text);
  if (!r) fuzz_fail("report.json does not parse", p);
  const cJSON *check = item(r, "check");
  const char *want_check = surface ? "surface" : "lossless";
  if (!cJSON_IsString(check) || strcmp(check->valuestring, want_check)) fuzz_fail("report.json: check is not", want_check);
  const cJSON *ok = item(item(r, want_check), "ok");
  if (!cJSON_IsTrue(ok)) fuzz_fail("report.json: the check did not pass", want_check);
  const cJSON *tri = item(item(r, "input"), "triangles");
  if (!cJSON_IsNumber(tri) || (size_t)tri->valuedouble != triangles) fuzz_fail("report.json: input.triangles", "differs from the scene's");
  /* what the repeat check compares: the figures and the check (no timings, no memory) */
  cJSON *same = cJSON_CreateObject();
  cJSON_AddItemToObject(same, "figures", cJSON_Duplicate(item(r, "figures"), 1));
  cJSON_AddItemToObject(same, want_check, cJSON_Duplicate(item(r, want_check), 1));
  cJSON *h = cJSON_Duplicate(item(r, "hierarchy"), 1);
  cJSON_DeleteItemFromObjectCaseSensitive(h, "time_s");
  if (h) cJSON_AddItemToObject(same, "hierarchy", h);
  char *key = cJSON_PrintUnformatted(same);
  cJSON_Delete(same);
  cJSON_Delete(r);
  return key;
}

/* "tessera: <input>: ..." or, from a loader, "tessera: <input>:LINE: ..." */
static int names_input(const char *line) {
  char head[400];
  int n = snprintf(head, sizeof head, "tessera: %s:", in_path);
  if (strncmp(line, head, (size_t)n)) return 0;
  const char *q = line + n;
  while (*q >= '0' && *q <= '9') ++q;
  if (q != line + n && *q++ != ':') return 0;
  return *q == ' ';
}

/* exit 1: one error line naming the input (besides the notes), not the check's own failure, no file */
static char *check_failure(const char *err) {
  char names[16][64];
  if (list_dir(out_dir, names)) fuzz_fail("exit 1 with a file left in OUTDIR", names[0]);
  size_t n_lines = 0;
  const char *error = NULL;
  for (const char *line = err; *line;) {
    const char *end = strchr(line, '\n');
    size_t len = end ? (size_t)(end - line) : strlen(line);
    if (!is_note(line, len)) {
      if (n_lines++) fuzz_fail("exit 1 with more than one error line", err);
      error = line;
      if (!names_input(line)) fuzz_fail("exit 1: the error does not start with 'tessera: <input>: ' (or <input>:LINE:)", line);
    }
    line += len + (end != NULL);
  }
  if (!error) fuzz_fail("exit 1 without an error message", err);
  if (strstr(error, "check failed")) fuzz_fail("exit 1: the final check failed (a bug by analyze's own account)", error);
  if (strstr(error, "internal error")) fuzz_fail("exit 1: internal error", error);
  note_error(error);
  return strdup(error);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  bytes b = {data, size, 0};
  unsigned flags = take(&b);
  static const int digits[10] = {17, 17, 17, 17, 2, 3, 4, 5, 6, 7};
  scene s = {.digits = digits[take_below(&b, 10)]};
  build_scene(&b, &s);
  mutate(&b, &s);
  if (!s.n_triangles || !(scene_max_abs(&s) < DBL_MAX / 4)) { /* (an op on an object at 1e300 may still overflow) */
    scene_free(&s);
    return 0;
  }
  clean_outputs();
  write_obj(&s, in_path);
  /* to reproduce a finding with the command line: TSR_FUZZ_PIPELINE_SCENE=FILE.obj fuzz_pipeline CRASH */
  const char *keep = getenv("TSR_FUZZ_PIPELINE_SCENE");
  if (keep && *keep) write_obj(&s, keep);
  size_t triangles = s.n_triangles;
  scene_free(&s);
  int surface = flags & 1, hierarchy = !(flags & 2), mirrors_copy = flags & 4, threads = 1 + (flags >> 3 & 1);
  int repeat = (flags & 0x80) && threads == 1;
  char *argv[16];
  int argc = 0;
  argv[argc++] = in_path, argv[argc++] = "-o", argv[argc++] = out_dir, argv[argc++] = "--quiet";
  argv[argc++] = "--device", argv[argc++] = "cpu", argv[argc++] = "--threads", argv[argc++] = threads == 1 ? "1" : "2";
  if (surface) argv[argc++] = "--match", argv[argc++] = "surface";
  if (!hierarchy) argv[argc++] = "--hierarchy", argv[argc++] = "none";
  if (mirrors_copy) argv[argc++] = "--mirrors", argv[argc++] = "copy";
  argv[argc] = NULL;
  char *first = NULL;
  int first_rc = -1;
  for (int round = 0; round < 1 + repeat; ++round) {
    char *err = NULL;
    int rc = run_analyze(argc, argv, &err);
    n_runs++;
    char *key = NULL;
    if (rc == 0) key = check_success(surface, hierarchy, triangles, err), n_ok++;
    else if (rc == 1) key = check_failure(err), n_failed++;
    else fuzz_fail("exit code neither 0 nor 1", err);
    if (round == 0) {
      first = key, first_rc = rc;
    } else {
      n_repeats++;
      if (rc != first_rc) fuzz_fail("repeat check: the second run's exit code differs", err);
      if (strcmp(first, key)) fuzz_fail("repeat check: the second run's report differs", key);
      free(key);
    }
    free(err);
    clean_outputs();
  }
  free(first);
  unlink(in_path);
  return 0;
}
