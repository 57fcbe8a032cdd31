/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Large instanced scenes with ground truth: many rigidly moved (some mirrored, some re-meshed)
 * copies of a few base shapes plus near misses, laid out on a jittered grid so that every copy is
 * exactly one tile, triangles shuffled globally; written as PLY (and optionally OBJ and binary
 * STL) with the copy of every triangle (truth.bin) and every copy's transform (truth.json).
 *
 * The scene is kept compact in memory (the meshes, the copies and 9 bytes per output triangle)
 * and the writers stream positions and indices from it, so a scene of 10^7 triangles needs a few
 * hundred MB, not the gigabyte a materialised float64 soup would. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "atomic_file.h"
#include "ply_write.h"
#include "tsr_gen.h"

#define MAX_TARGET_TRIANGLES 700000000u

const char *tsr_gen_variant_name(tsr_gen_variant v) {
  switch (v) {
  case TSR_GEN_ORIGINAL: return "original";
  case TSR_GEN_REMESHED: return "remeshed";
  case TSR_GEN_BUMP: return "bump";
  case TSR_GEN_SCALE: return "scale";
  }
  return "unknown";
}

void tsr_gen_scene_options_default(tsr_gen_scene_options *o) {
  if (!o) return;
  memset(o, 0, sizeof *o);
  o->target_triangles = 100000;
  o->n_shapes = 8;
  o->mirrored_fraction = 0.25;
  o->remeshed_fraction = 0.10;
  o->n_near_miss = 4;
  o->seed = 1;
}

void tsr_gen_scene_free(tsr_gen_scene *s) {
  if (!s) return;
  for (size_t i = 0; s->meshes && i < s->n_meshes; ++i) tsr_gen_mesh_free(&s->meshes[i].mesh);
  free(s->shapes);
  free(s->meshes);
  free(s->copies);
  free(s->triangle_copy);
  free(s->triangle_local);
  free(s->triangle_rotation);
  memset(s, 0, sizeof *s);
}

static int grow_array(void **p, size_t *cap, size_t need, size_t elem) {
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

/* Base shape `index` of the pool: sixteen different families first; then eight rounds of
 * prisms, antiprisms, pyramids, both propellers (n growing by one per round) and new blobs; then
 * prisms, antiprisms, pyramids and blobs only, so that no two base shapes are congruent and the
 * sizes stay moderate (a propeller has 168 n triangles). */
static int pool_shape(size_t index, uint64_t seed, tsr_gen_mesh *mesh, tsr_gen_shape_info *info) {
  static const char *const first[16] = {"snub_cube", "propeller_cyclic", "blob", "icosahedron",
                                        "prism", "propeller_dihedral", "geodesic", "cylinder",
                                        "cube", "antiprism", "pyramid", "uv_sphere",
                                        "tube", "dodecahedron", "tetrahedron", "octahedron"};
  static const char *const cycle[6] = {"prism", "antiprism", "pyramid", "blob", "propeller_cyclic", "propeller_dihedral"};
  static const int first_n[6] = {6, 8, 7, 0, 4, 5}; /* one past the n used in the first sixteen */
  enum { ROUNDS_WITH_PROPELLERS = 8 };
  tsr_gen_shape_params p;
  tsr_gen_shape_params_default(&p);
  const char *name;
  if (index < 16) {
    name = first[index];
    if (!strcmp(name, "blob")) p.seed = tsr_gen_mix_seed(seed, 0xB1);
  } else {
    size_t i = index - 16, family, round;
    if (i < 6 * ROUNDS_WITH_PROPELLERS) family = i % 6, round = i / 6;
    else i -= 6 * ROUNDS_WITH_PROPELLERS, family = i % 4, round = ROUNDS_WITH_PROPELLERS + i / 4;
    name = cycle[family];
    if (family == 3) p.seed = tsr_gen_mix_seed(seed, 0xB2 + round), p.level = 2;
    else p.n = first_n[family] + (int)round;
  }
  return tsr_gen_shape_by_name(name, &p, mesh, info);
}

static int add_mesh(tsr_gen_scene *s, size_t *cap, uint32_t shape, tsr_gen_variant variant, tsr_gen_mesh *mesh) {
  if (grow_array((void **)&s->meshes, cap, s->n_meshes + 1, sizeof *s->meshes)) return TSR_GEN_ENOMEM;
  tsr_gen_scene_mesh *m = &s->meshes[s->n_meshes++];
  m->shape = shape, m->variant = variant, m->mesh = *mesh;
  memset(mesh, 0, sizeof *mesh);
  return TSR_GEN_OK;
}

static int add_copy(tsr_gen_scene *s, size_t *cap, uint32_t mesh, int mirrored, tsr_gen_rng *rng) {
  if (s->n_copies >= UINT32_MAX) return TSR_GEN_ENOMEM;
  if (grow_array((void **)&s->copies, cap, s->n_copies + 1, sizeof *s->copies)) return TSR_GEN_ENOMEM;
  tsr_gen_scene_copy *c = &s->copies[s->n_copies++];
  memset(c, 0, sizeof *c);
  c->mesh = mesh;
  c->shape = s->meshes[mesh].shape;
  c->variant = s->meshes[mesh].variant;
  c->mirrored = mirrored;
  tsr_gen_rng_rotation(rng, c->rotation);
  if (mirrored) /* R * diag(-1, 1, 1): a random improper isometry */
    for (int i = 0; i < 3; ++i) c->rotation[3 * i] = -c->rotation[3 * i];
  return TSR_GEN_OK;
}

int tsr_gen_scene_build(const tsr_gen_scene_options *options, tsr_gen_scene *out) {
  if (!out) return TSR_GEN_EARG;
  memset(out, 0, sizeof *out);
  tsr_gen_scene_options o;
  if (options) o = *options;
  else tsr_gen_scene_options_default(&o);
  if (o.target_triangles == 0) o.target_triangles = 100000;
  if (o.n_shapes == 0) o.n_shapes = 8;
  if (o.target_triangles > MAX_TARGET_TRIANGLES || o.n_shapes < 1 || o.n_shapes > 1024 ||
      !(o.mirrored_fraction >= 0 && o.mirrored_fraction <= 1) ||
      !(o.remeshed_fraction >= 0 && o.remeshed_fraction <= 1) || o.n_near_miss < 0 || o.n_near_miss > 1000000)
    return TSR_GEN_EARG;

  tsr_gen_scene *s = out;
  s->seed = o.seed;
  s->soup = o.soup != 0;
  int rc = TSR_GEN_OK;
  uint64_t *packed = NULL;
  uint32_t *cells = NULL;
  size_t mesh_cap = 0, copy_cap = 0, total = 0;
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, tsr_gen_mix_seed(o.seed, 0x5CE7E));

  /* Base shapes, each scaled by a random factor so that sizes vary across the scene. */
  s->n_shapes = (size_t)o.n_shapes;
  s->shapes = calloc(s->n_shapes, sizeof *s->shapes);
  if (!s->shapes) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t k = 0; k < s->n_shapes; ++k) {
    tsr_gen_mesh mesh;
    if ((rc = pool_shape(k, o.seed, &mesh, &s->shapes[k].info))) goto fail;
    s->shapes[k].scale = tsr_gen_rng_range(&rng, 0.5, 2.0);
    tsr_gen_scale(&mesh, s->shapes[k].scale);
    if ((rc = add_mesh(s, &mesh_cap, (uint32_t)k, TSR_GEN_ORIGINAL, &mesh))) {
      tsr_gen_mesh_free(&mesh);
      goto fail;
    }
  }

  /* Near misses: a 1 % bump or a 1 % scale of a base shape, each its own (non-congruent) mesh. */
  for (int i = 0; i < o.n_near_miss; ++i) {
    uint32_t k = (uint32_t)((size_t)i % s->n_shapes);
    tsr_gen_mesh mesh;
    if ((rc = tsr_gen_mesh_copy(&s->meshes[k].mesh, &mesh))) goto fail;
    tsr_gen_variant v = (i % 2 == 0) ? TSR_GEN_BUMP : TSR_GEN_SCALE;
    rc = v == TSR_GEN_BUMP ? tsr_gen_bump(&mesh, tsr_gen_mix_seed(o.seed, 0x1000000 + (uint64_t)i), 0.01, 0.15)
                           : tsr_gen_scale(&mesh, 1.01);
    if (!rc) rc = add_mesh(s, &mesh_cap, k, v, &mesh);
    if (rc) {
      tsr_gen_mesh_free(&mesh);
      goto fail;
    }
    int mirrored = tsr_gen_rng_uniform(&rng) < o.mirrored_fraction;
    if ((rc = add_copy(s, &copy_cap, (uint32_t)(s->n_meshes - 1), mirrored, &rng))) goto fail;
    total += s->meshes[s->n_meshes - 1].mesh.n_triangles;
    s->n_near_miss++;
    s->n_mirrored += (size_t)mirrored;
  }

  /* Copies in round-robin over the shapes; the first round is one plain original of each. */
  for (size_t c = 0; total < o.target_triangles || c < s->n_shapes; ++c) {
    uint32_t k = (uint32_t)(c % s->n_shapes);
    int first_round = c < s->n_shapes;
    int remeshed = !first_round && tsr_gen_rng_uniform(&rng) < o.remeshed_fraction;
    int mirrored = !first_round && tsr_gen_rng_uniform(&rng) < o.mirrored_fraction;
    uint32_t mesh_index = k;
    if (remeshed) {
      tsr_gen_mesh mesh;
      if ((rc = tsr_gen_mesh_copy(&s->meshes[k].mesh, &mesh))) goto fail;
      size_t splits = 4 + mesh.n_triangles / 10;
      rc = tsr_gen_remesh(&mesh, tsr_gen_mix_seed(o.seed, 0x2000000 + (uint64_t)c), splits);
      if (!rc) rc = add_mesh(s, &mesh_cap, k, TSR_GEN_REMESHED, &mesh);
      if (rc) {
        tsr_gen_mesh_free(&mesh);
        goto fail;
      }
      mesh_index = (uint32_t)(s->n_meshes - 1);
      s->n_remeshed++;
    }
    if ((rc = add_copy(s, &copy_cap, mesh_index, mirrored, &rng))) goto fail;
    total += s->meshes[mesh_index].mesh.n_triangles;
    s->n_mirrored += (size_t)mirrored;
  }
  s->n_distinct_meshes = s->n_shapes + s->n_remeshed + s->n_near_miss;

  /* Layout: a G^3 grid centred at the origin with cells of 3 x the largest mesh radius (1.5 x
   * the largest diameter), copies in random cells, jittered by at most a quarter radius per axis:
   * the bounding spheres of any two copies stay at least half a radius apart. */
  double r_max = 0.0;
  for (size_t i = 0; i < s->n_meshes; ++i) r_max = fmax(r_max, tsr_gen_mesh_radius(&s->meshes[i].mesh));
  s->spacing = 3.0 * r_max;
  size_t grid = 1;
  while (grid * grid * grid < s->n_copies) ++grid;
  size_t n_cells = grid * grid * grid;
  cells = malloc(n_cells * sizeof *cells);
  if (!cells) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t i = 0; i < n_cells; ++i) cells[i] = (uint32_t)i;
  for (size_t c = 0; c < s->n_copies; ++c) {
    size_t j = c + (size_t)tsr_gen_rng_below(&rng, n_cells - c);
    uint32_t cell = cells[j];
    cells[j] = cells[c], cells[c] = cell;
    size_t ix = cell / (grid * grid), iy = (cell / grid) % grid, iz = cell % grid;
    double centre = 0.5 * (double)(grid - 1);
    size_t idx[3] = {ix, iy, iz};
    for (int k = 0; k < 3; ++k)
      s->copies[c].translation[k] = s->spacing * ((double)idx[k] - centre) + tsr_gen_rng_range(&rng, -0.25, 0.25) * r_max;
  }
  free(cells);
  cells = NULL;

  /* Vertex numbering and the global shuffle of the output triangles. */
  size_t n_vertices = 0;
  for (size_t c = 0; c < s->n_copies; ++c) {
    s->copies[c].first_vertex = n_vertices;
    n_vertices += s->meshes[s->copies[c].mesh].mesh.n_vertices;
  }
  s->n_triangles = total;
  s->n_vertices = s->soup ? 3 * total : n_vertices;
  if (s->n_vertices > INT32_MAX) { /* PLY indices are int32 */
    rc = TSR_GEN_EARG;
    goto fail;
  }
  packed = malloc((total ? total : 1) * sizeof *packed);
  s->triangle_rotation = malloc(total ? total : 1);
  if (!packed || !s->triangle_rotation) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  size_t t = 0;
  for (size_t c = 0; c < s->n_copies; ++c) {
    size_t nt = s->meshes[s->copies[c].mesh].mesh.n_triangles;
    for (size_t l = 0; l < nt; ++l) packed[t++] = (uint64_t)c << 32 | (uint64_t)l;
  }
  for (size_t i = total; i > 1; --i) { /* Fisher-Yates */
    size_t j = (size_t)tsr_gen_rng_below(&rng, i);
    uint64_t x = packed[i - 1];
    packed[i - 1] = packed[j], packed[j] = x;
  }
  for (size_t i = 0; i < total; ++i) s->triangle_rotation[i] = (uint8_t)tsr_gen_rng_below(&rng, 3);
  s->triangle_copy = malloc((total ? total : 1) * sizeof *s->triangle_copy);
  s->triangle_local = malloc((total ? total : 1) * sizeof *s->triangle_local);
  if (!s->triangle_copy || !s->triangle_local) {
    rc = TSR_GEN_ENOMEM;
    goto fail;
  }
  for (size_t i = 0; i < total; ++i) {
    s->triangle_copy[i] = (uint32_t)(packed[i] >> 32);
    s->triangle_local[i] = (uint32_t)packed[i];
  }
  free(packed);
  return TSR_GEN_OK;

fail:
  free(packed);
  free(cells);
  tsr_gen_scene_free(s);
  return rc;
}

void tsr_gen_scene_triangle(const tsr_gen_scene *s, size_t t, uint32_t index[3], double corners[9]) {
  const tsr_gen_scene_copy *c = &s->copies[s->triangle_copy[t]];
  const tsr_gen_mesh *m = &s->meshes[c->mesh].mesh;
  const uint32_t *tri = m->triangles + 3 * (size_t)s->triangle_local[t];
  /* A mirror reverses the winding; listing b and c swapped keeps the copy outward. */
  uint32_t local[3] = {tri[0], c->mirrored ? tri[2] : tri[1], c->mirrored ? tri[1] : tri[2]};
  unsigned r = s->triangle_rotation[t];
  for (unsigned k = 0; k < 3; ++k) {
    uint32_t v = local[(r + k) % 3];
    if (index) index[k] = s->soup ? (uint32_t)(3 * t + k) : (uint32_t)(c->first_vertex + v);
    if (corners) {
      double *p = corners + 3 * k;
      tsr_gen_mat_vec(c->rotation, m->positions + 3 * (size_t)v, p);
      for (int i = 0; i < 3; ++i) p[i] += c->translation[i];
    }
  }
}

/* ---- writers ----------------------------------------------------------------------------- */
typedef struct out_buffer {
  FILE *fp;
  size_t len;
  unsigned char data[1 << 16];
} out_buffer;

static void put(out_buffer *b, const void *bytes, size_t n) {
  if (b->len + n > sizeof b->data) {
    fwrite(b->data, 1, b->len, b->fp);
    b->len = 0;
  }
  memcpy(b->data + b->len, bytes, n);
  b->len += n;
}

static void flush_buffer(out_buffer *b) {
  if (b->len) fwrite(b->data, 1, b->len, b->fp);
  b->len = 0;
}

static int little_endian_host(void) {
  const uint16_t probe = 1;
  unsigned char first;
  memcpy(&first, &probe, 1);
  return first == 1;
}

/* A position as written: rounded to the scene's significant digits (the nearest double to the
 * decimal an OBJ would print), or exact. */
static void written_point(const tsr_gen_scene *s, double *p, size_t n) {
  if (!s->digits || s->digits >= 17) return;
  char text[40];
  for (size_t i = 0; i < n; ++i) {
    snprintf(text, sizeof text, "%.*g", s->digits, p[i]);
    p[i] = strtod(text, NULL);
  }
}

static tsr_status write_ply(const tsr_gen_scene *s, const char *path, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  out_buffer *b = malloc(sizeof *b);
  if (!b) {
    tsr_atomic_abort(&f);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  b->fp = f.fp, b->len = 0;
  /* The header tsr_write_ply writes, so both kinds of output read the same way. */
  fprintf(f.fp, "ply\nformat binary_little_endian 1.0\n");
  fprintf(f.fp, "comment tessera-gen scene seed %llu copies %zu distinct_meshes %zu %s\n",
          (unsigned long long)s->seed, s->n_copies, s->n_distinct_meshes, s->soup ? "soup" : "indexed");
  fprintf(f.fp, "element vertex %zu\nproperty double x\nproperty double y\nproperty double z\n", s->n_vertices);
  fprintf(f.fp, "element face %zu\nproperty list uchar int vertex_indices\nend_header\n", s->n_triangles);
  if (s->soup) {
    for (size_t t = 0; t < s->n_triangles; ++t) {
      double corners[9];
      tsr_gen_scene_triangle(s, t, NULL, corners);
      written_point(s, corners, 9);
      put(b, corners, sizeof corners);
    }
  } else {
    for (size_t c = 0; c < s->n_copies; ++c) {
      const tsr_gen_scene_copy *cp = &s->copies[c];
      const tsr_gen_mesh *m = &s->meshes[cp->mesh].mesh;
      for (size_t v = 0; v < m->n_vertices; ++v) {
        double p[3];
        tsr_gen_mat_vec(cp->rotation, m->positions + 3 * v, p);
        for (int i = 0; i < 3; ++i) p[i] += cp->translation[i];
        written_point(s, p, 3);
        put(b, p, sizeof p);
      }
    }
  }
  for (size_t t = 0; t < s->n_triangles; ++t) {
    uint32_t index[3];
    unsigned char rec[13];
    tsr_gen_scene_triangle(s, t, index, NULL);
    rec[0] = 3;
    int32_t signed_index[3] = {(int32_t)index[0], (int32_t)index[1], (int32_t)index[2]};
    memcpy(rec + 1, signed_index, 12);
    put(b, rec, sizeof rec);
  }
  flush_buffer(b);
  free(b);
  return tsr_atomic_commit(&f, err);
}

static tsr_status write_truth_bin(const tsr_gen_scene *s, const char *path, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  for (size_t t = 0; t < s->n_triangles;) {
    size_t n = s->n_triangles - t < (1u << 20) ? s->n_triangles - t : (1u << 20);
    fwrite(s->triangle_copy + t, sizeof *s->triangle_copy, n, f.fp);
    t += n;
  }
  return tsr_atomic_commit(&f, err);
}

static void json_matrix(FILE *fp, const double M[9]) {
  fprintf(fp, "[%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g]", M[0], M[1], M[2], M[3], M[4], M[5], M[6],
          M[7], M[8]);
}

static tsr_status write_truth_json(const tsr_gen_scene *s, const char *path, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  FILE *fp = f.fp;
  size_t originals = 0;
  for (size_t c = 0; c < s->n_copies; ++c) originals += s->copies[c].variant == TSR_GEN_ORIGINAL;
  fprintf(fp, "{\n  \"generator\": \"tessera-gen\",\n  \"format_version\": 1,\n  \"seed\": %llu,\n",
          (unsigned long long)s->seed);
  fprintf(fp, "  \"soup\": %s,\n  \"spacing\": %.17g,\n", s->soup ? "true" : "false", s->spacing);
  fprintf(fp,
          "  \"counts\": {\"triangles\": %zu, \"vertices\": %zu, \"copies\": %zu, \"shapes\": %zu, "
          "\"meshes\": %zu, \"distinct_meshes\": %zu, \"originals\": %zu, \"mirrored\": %zu, "
          "\"remeshed\": %zu, \"near_miss\": %zu},\n",
          s->n_triangles, s->n_vertices, s->n_copies, s->n_shapes, s->n_meshes, s->n_distinct_meshes, originals,
          s->n_mirrored, s->n_remeshed, s->n_near_miss);
  fprintf(fp, "  \"shapes\": [\n");
  for (size_t k = 0; k < s->n_shapes; ++k) {
    const tsr_gen_shape_info *in = &s->shapes[k].info;
    const tsr_gen_mesh *m = &s->meshes[k].mesh;
    fprintf(fp,
            "    {\"id\": %zu, \"name\": \"%s\", \"triangles\": %zu, \"vertices\": %zu, \"group\": \"%s\", "
            "\"order\": %d, \"round_group\": \"%s\", \"facet_error\": %.17g, \"scale\": %.17g, \"generators\": [",
            k, in->name, m->n_triangles, m->n_vertices, in->symmetry.name, in->symmetry.order, in->round_group,
            in->facet_error, s->shapes[k].scale);
    for (int g = 0; g < in->symmetry.n_generators; ++g) {
      if (g) fputc(',', fp);
      json_matrix(fp, in->symmetry.generators[g]);
    }
    fprintf(fp, "]}%s\n", k + 1 < s->n_shapes ? "," : "");
  }
  fprintf(fp, "  ],\n  \"meshes\": [\n");
  for (size_t i = 0; i < s->n_meshes; ++i) {
    const tsr_gen_scene_mesh *m = &s->meshes[i];
    fprintf(fp, "    {\"id\": %zu, \"shape\": %u, \"variant\": \"%s\", \"triangles\": %zu, \"vertices\": %zu}%s\n", i,
            m->shape, tsr_gen_variant_name(m->variant), m->mesh.n_triangles, m->mesh.n_vertices,
            i + 1 < s->n_meshes ? "," : "");
  }
  fprintf(fp, "  ],\n  \"copies\": [\n");
  for (size_t c = 0; c < s->n_copies; ++c) {
    const tsr_gen_scene_copy *cp = &s->copies[c];
    const double *R = cp->rotation, *t = cp->translation;
    fprintf(fp,
            "    {\"id\": %zu, \"shape\": %u, \"shape_name\": \"%s\", \"mesh\": %u, \"variant\": \"%s\", "
            "\"mirrored\": %s, \"first_vertex\": %zu, \"transform\": [[%.17g,%.17g,%.17g,%.17g],"
            "[%.17g,%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g,%.17g]]}%s\n",
            c, cp->shape, s->shapes[cp->shape].info.name, cp->mesh, tsr_gen_variant_name(cp->variant),
            cp->mirrored ? "true" : "false", s->soup ? (size_t)0 : cp->first_vertex, R[0], R[1], R[2], t[0], R[3],
            R[4], R[5], t[1], R[6], R[7], R[8], t[2], c + 1 < s->n_copies ? "," : "");
  }
  fprintf(fp, "  ]\n}\n");
  return tsr_atomic_commit(&f, err);
}

/* Decimal digits of v (no terminator) into buf; returns the count. */
static size_t format_uint(size_t v, char *buf) {
  char tmp[24];
  size_t n = 0;
  do tmp[n++] = (char)('0' + v % 10), v /= 10;
  while (v);
  for (size_t i = 0; i < n; ++i) buf[i] = tmp[n - 1 - i];
  return n;
}

static tsr_status write_obj(const tsr_gen_scene *s, const char *path, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  out_buffer *b = malloc(sizeof *b);
  if (!b) {
    tsr_atomic_abort(&f);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  b->fp = f.fp, b->len = 0;
  char line[128];
  const int digits = s->digits && s->digits < 17 ? s->digits : 17;
  int n = snprintf(line, sizeof line, "# tessera-gen scene seed %llu: %zu copies\n", (unsigned long long)s->seed, s->n_copies);
  put(b, line, (size_t)n);
  if (s->soup) {
    for (size_t t = 0; t < s->n_triangles; ++t) {
      double c[9];
      tsr_gen_scene_triangle(s, t, NULL, c);
      for (int k = 0; k < 3; ++k) {
        n = snprintf(line, sizeof line, "v %.*g %.*g %.*g\n", digits, c[3 * k], digits, c[3 * k + 1], digits, c[3 * k + 2]);
        put(b, line, (size_t)n);
      }
    }
  } else {
    for (size_t c = 0; c < s->n_copies; ++c) {
      const tsr_gen_scene_copy *cp = &s->copies[c];
      const tsr_gen_mesh *m = &s->meshes[cp->mesh].mesh;
      for (size_t v = 0; v < m->n_vertices; ++v) {
        double p[3];
        tsr_gen_mat_vec(cp->rotation, m->positions + 3 * v, p);
        for (int i = 0; i < 3; ++i) p[i] += cp->translation[i];
        n = snprintf(line, sizeof line, "v %.*g %.*g %.*g\n", digits, p[0], digits, p[1], digits, p[2]);
        put(b, line, (size_t)n);
      }
    }
  }
  for (size_t t = 0; t < s->n_triangles; ++t) {
    uint32_t index[3];
    tsr_gen_scene_triangle(s, t, index, NULL);
    size_t len = 0;
    line[len++] = 'f';
    for (int k = 0; k < 3; ++k) {
      line[len++] = ' ';
      len += format_uint((size_t)index[k] + 1, line + len);
    }
    line[len++] = '\n';
    put(b, line, len);
  }
  flush_buffer(b);
  free(b);
  return tsr_atomic_commit(&f, err);
}

static tsr_status write_stl(const tsr_gen_scene *s, const char *path, tsr_error *err) {
  if (s->n_triangles > UINT32_MAX) return tsr_error_set(err, TSR_ERR_RANGE, "%s: too many triangles for STL", path);
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  out_buffer *b = malloc(sizeof *b);
  if (!b) {
    tsr_atomic_abort(&f);
    return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  b->fp = f.fp, b->len = 0;
  /* The header must not start with "solid", which would announce an ASCII STL. */
  char header[80];
  memset(header, ' ', sizeof header);
  const char *text = "binary STL written by tessera-gen";
  memcpy(header, text, strlen(text));
  put(b, header, sizeof header);
  uint32_t count = (uint32_t)s->n_triangles;
  put(b, &count, 4);
  for (size_t t = 0; t < s->n_triangles; ++t) {
    double c[9];
    tsr_gen_scene_triangle(s, t, NULL, c);
    double u[3] = {c[3] - c[0], c[4] - c[1], c[5] - c[2]}, v[3] = {c[6] - c[0], c[7] - c[1], c[8] - c[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    unsigned char rec[50];
    float values[12];
    for (int k = 0; k < 3; ++k) values[k] = len > 0 ? (float)(n[k] / len) : 0.0f;
    for (int k = 0; k < 9; ++k) values[3 + k] = (float)c[k];
    memcpy(rec, values, 48);
    rec[48] = rec[49] = 0;
    put(b, rec, sizeof rec);
  }
  flush_buffer(b);
  free(b);
  return tsr_atomic_commit(&f, err);
}

tsr_status tsr_gen_scene_write(const tsr_gen_scene *s, const char *ply_path, unsigned flags, tsr_error *err) {
  if (!s || !ply_path || !*ply_path) return tsr_error_set(err, TSR_ERR_ARGUMENT, "scene write: no scene or no path");
  if (!little_endian_host())
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "%s: binary outputs need a little-endian host", ply_path);
  size_t n = strlen(ply_path);
  size_t base_len = (n > 4 && !strcasecmp(ply_path + n - 4, ".ply")) ? n - 4 : n;
  char *path = malloc(base_len + 16);
  if (!path) return tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", ply_path);
  memcpy(path, ply_path, base_len);
  tsr_status st;
  /* The PLY comes last: when it exists, its ground truth exists too. */
  memcpy(path + base_len, ".truth.bin", 11);
  if ((st = write_truth_bin(s, path, err))) goto done;
  memcpy(path + base_len, ".truth.json", 12);
  if ((st = write_truth_json(s, path, err))) goto done;
  if (flags & TSR_GEN_WRITE_OBJ) {
    memcpy(path + base_len, ".obj", 5);
    if ((st = write_obj(s, path, err))) goto done;
  }
  if (flags & TSR_GEN_WRITE_STL) {
    memcpy(path + base_len, ".stl", 5);
    if ((st = write_stl(s, path, err))) goto done;
  }
  st = write_ply(s, ply_path, err);
done:
  free(path);
  return st;
}

tsr_status tsr_gen_mesh_write_ply(const tsr_gen_mesh *m, const char *path, const char *comment, tsr_error *err) {
  if (!m || !path) return tsr_error_set(err, TSR_ERR_ARGUMENT, "mesh write: no mesh or no path");
  if (m->n_vertices > INT32_MAX) return tsr_error_set(err, TSR_ERR_RANGE, "%s: too many vertices for PLY", path);
  tsr_ply_mesh pm = {0};
  pm.n_vertices = m->n_vertices;
  pm.positions = m->positions;
  pm.n_triangles = m->n_triangles;
  pm.triangles = m->triangles;
  pm.comment = comment;
  return tsr_write_ply(path, &pm, err);
}
