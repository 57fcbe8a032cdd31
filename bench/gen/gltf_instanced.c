/* SPDX-License-Identifier: GPL-3.0-or-later */
/* An instanced glTF 2.0 scene the way exporters write them (glTF 2.0 specification, §3.5
 * "Nodes and Hierarchy", §3.6 "Binary Data Storage", §4.4 GLB): a few asymmetric (C1) meshes
 * stored once each in float32, used from many nodes placed by float32 4x4 column-major
 * `matrix` values composed over several levels of a node tree. Each level's matrix is a rigid
 * motion (a uniform random rotation and a translation) rounded entry by entry to float32, so
 * it is orthogonal only to ~1e-7 relative and the composed world matrices drift further; the
 * meshes' local coordinates lie far (--offset) from their origin, where that drift is largest.
 * tessera must recover the file's own instancing (one
 * stored mesh per glTF mesh) at its default tolerance after Assimp has flattened it.
 *
 * Truth (OUT.truth.json): the meshes with their triangle and vertex counts, every leaf node
 * (which mesh, its composed world matrix in double), the number of triangles the file stores
 * (sum over the meshes used) and the number the flattened scene holds (sum over the leaves), and
 * the largest deviation of the composed linear parts from orthogonality (max |W^T W - I|). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "tessera/status.h"
#include "tsr_gen.h"

typedef struct {
  float m[16];     /* column-major, as written */
  int parent;      /* -1 for a root */
  int mesh;        /* -1 for an inner node */
  double world[16]; /* column-major, composed in double from the float32 matrices */
} gen_node;

static void base64_write(FILE *fp, const unsigned char *data, size_t n) {
  static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (size_t i = 0; i < n; i += 3) {
    unsigned v = (unsigned)data[i] << 16 | (i + 1 < n ? (unsigned)data[i + 1] << 8 : 0) | (i + 2 < n ? data[i + 2] : 0);
    fputc(tab[v >> 18 & 63], fp), fputc(tab[v >> 12 & 63], fp);
    fputc(i + 1 < n ? tab[v >> 6 & 63] : '=', fp), fputc(i + 2 < n ? tab[v & 63] : '=', fp);
  }
}

/* column-major 4x4 product C = A B */
static void mul4(const double *A, const double *B, double *C) {
  double T[16];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += A[4 * k + r] * B[4 * c + k];
      T[4 * c + r] = s;
    }
  memcpy(C, T, sizeof T);
}

static int ends_with(const char *s, const char *suffix) {
  size_t n = strlen(s), k = strlen(suffix);
  return n >= k && !strcmp(s + n - k, suffix);
}

tsr_status tsr_gen_gltf_instanced_write(const tsr_gen_gltf_instanced_options *o, const char *path, tsr_gen_gltf_instanced_truth *truth,
                                 tsr_error *err) {
  if (!o || !path || !truth || o->n_meshes < 1 || o->n_meshes > 64 || o->levels < 1 || o->levels > 16 || o->branching < 1 ||
      o->branching > 16 || o->blob_level < 1 || o->blob_level > 4 || o->matrix_digits < 3 || o->matrix_digits > 9 ||
      !(o->offset >= 0) || !(o->scale > 0) ||
      !(o->spread >= 0))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: gltf-instanced: a parameter is out of range", path ? path : "(null)");
  int glb = ends_with(path, ".glb");
  if (!glb && !ends_with(path, ".gltf"))
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: gltf-instanced: the output must end in .gltf or .glb", path);
  memset(truth, 0, sizeof *truth);
  size_t n_nodes = 0, per_level = 1;
  for (int l = 0; l < o->levels; ++l) {
    per_level *= (size_t)o->branching;
    n_nodes += per_level;
  }
  if (n_nodes > 100000) return tsr_error_set(err, TSR_ERR_RANGE, "%s: gltf-instanced: %zu nodes is too many", path, n_nodes);
  tsr_gen_rng rng;
  tsr_gen_rng_seed(&rng, o->seed);
  /* meshes: blobs (asymmetric), scaled, moved `offset` away from their origin, stored in float32 */
  tsr_gen_mesh *meshes = calloc((size_t)o->n_meshes, sizeof *meshes);
  gen_node *nodes = calloc(n_nodes, sizeof *nodes);
  tsr_status st = TSR_OK;
  if (!meshes || !nodes) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  size_t bin_size = 0;
  for (int k = 0; k < o->n_meshes && !st; ++k) {
    int rc = tsr_gen_blob(tsr_gen_mix_seed(o->seed, 1000 + (uint64_t)k), o->blob_level, &meshes[k], NULL, NULL);
    if (rc) {
      st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: gltf-instanced: blob %d: %s", path, k, tsr_gen_strerror(rc));
      break;
    }
    double S[9] = {o->scale, 0, 0, 0, o->scale, 0, 0, 0, o->scale}, u[3], t[3];
    tsr_gen_rng_unit_vector(&rng, u);
    for (int d = 0; d < 3; ++d) t[d] = o->offset * u[d];
    tsr_gen_mesh_transform(&meshes[k], S, t);
    for (size_t i = 0; i < 3 * meshes[k].n_vertices; ++i) meshes[k].positions[i] = (float)meshes[k].positions[i];
    bin_size += 12 * meshes[k].n_vertices + 12 * meshes[k].n_triangles;
  }
  /* the node tree, breadth first: level l has branching^(l+1) nodes; leaves reference meshes
   * round-robin */
  size_t level_start = 0, level_count = (size_t)o->branching, idx = 0;
  for (int l = 0; l < o->levels && !st; ++l) {
    for (size_t i = 0; i < level_count; ++i, ++idx) {
      gen_node *nd = &nodes[idx];
      nd->parent = l == 0 ? -1 : (int)(level_start - level_count / (size_t)o->branching + i / (size_t)o->branching);
      nd->mesh = l == o->levels - 1 ? (int)(i % (size_t)o->n_meshes) : -1;
      double R[9], t[3];
      tsr_gen_rng_rotation(&rng, R);
      for (int d = 0; d < 3; ++d) t[d] = tsr_gen_rng_range(&rng, -o->spread, o->spread);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) nd->m[4 * c + r] = (float)R[3 * r + c];
      nd->m[3] = nd->m[7] = nd->m[11] = 0, nd->m[15] = 1;
      for (int d = 0; d < 3; ++d) nd->m[12 + d] = (float)t[d];
      double local[16];
      for (int e = 0; e < 16; ++e) { /* the values as a reader gets them: printed, parsed, stored in float32 */
        char buf[40];
        snprintf(buf, sizeof buf, "%.*g", o->matrix_digits, (double)nd->m[e]);
        local[e] = (float)strtod(buf, NULL);
      }
      if (nd->parent < 0)
        memcpy(nd->world, local, sizeof local);
      else
        mul4(nodes[nd->parent].world, local, nd->world);
    }
    level_start += level_count;
    level_count *= (size_t)o->branching;
  }
  /* truth */
  if (!st) {
    truth->n_meshes = (size_t)o->n_meshes;
    truth->n_nodes = n_nodes;
    for (int k = 0; k < o->n_meshes; ++k) truth->stored_triangles += meshes[k].n_triangles;
    for (size_t i = 0; i < n_nodes; ++i) {
      if (nodes[i].mesh < 0) continue;
      truth->n_instances++;
      truth->flat_triangles += meshes[nodes[i].mesh].n_triangles;
      const double *W = nodes[i].world;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double s = W[4 * a] * W[4 * b] + W[4 * a + 1] * W[4 * b + 1] + W[4 * a + 2] * W[4 * b + 2];
          truth->max_orthogonality_error = fmax(truth->max_orthogonality_error, fabs(s - (a == b)));
        }
    }
    if (o->n_meshes > (int)truth->n_instances)
      st = tsr_error_set(err, TSR_ERR_ARGUMENT, "%s: gltf-instanced: %d meshes but only %zu leaf nodes", path, o->n_meshes,
                         truth->n_instances);
  }
  /* the binary buffer: per mesh, positions (float32 VEC3) then indices (uint32) */
  unsigned char *bin = st ? NULL : malloc(bin_size + 4);
  if (!st && !bin) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  size_t *pos_off = st ? NULL : calloc((size_t)o->n_meshes, sizeof *pos_off);
  if (!st && !pos_off) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  size_t off = 0;
  for (int k = 0; k < o->n_meshes && !st; ++k) {
    pos_off[k] = off;
    for (size_t i = 0; i < 3 * meshes[k].n_vertices; ++i, off += 4) {
      float f = (float)meshes[k].positions[i];
      memcpy(bin + off, &f, 4);
    }
    memcpy(bin + off, meshes[k].triangles, 12 * meshes[k].n_triangles);
    off += 12 * meshes[k].n_triangles;
  }
  /* the JSON */
  char *json = NULL;
  size_t json_len = 0;
  FILE *js = st ? NULL : open_memstream(&json, &json_len);
  if (!st && !js) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  if (!st) {
    fprintf(js, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"tessera-gen gltf-instanced seed %llu\"},\"scene\":0,",
            (unsigned long long)o->seed);
    fprintf(js, "\"scenes\":[{\"nodes\":[");
    for (int i = 0; i < o->branching; ++i) fprintf(js, "%s%d", i ? "," : "", i);
    fprintf(js, "]}],\"nodes\":[");
    for (size_t i = 0; i < n_nodes; ++i) {
      fprintf(js, "%s{\"name\":\"n%zu\",\"matrix\":[", i ? "," : "", i);
      for (int e = 0; e < 16; ++e) fprintf(js, "%s%.*g", e ? "," : "", o->matrix_digits, (double)nodes[i].m[e]);
      fprintf(js, "]");
      if (nodes[i].mesh >= 0) fprintf(js, ",\"mesh\":%d", nodes[i].mesh);
      int first = 1;
      for (size_t c = i + 1; c < n_nodes; ++c)
        if (nodes[c].parent == (int)i) fprintf(js, "%s%zu", first ? ",\"children\":[" : ",", c), first = 0;
      if (!first) fprintf(js, "]");
      fprintf(js, "}");
    }
    fprintf(js, "],\"meshes\":[");
    for (int k = 0; k < o->n_meshes; ++k)
      fprintf(js, "%s{\"name\":\"blob%d\",\"primitives\":[{\"attributes\":{\"POSITION\":%d},\"indices\":%d,\"mode\":4}]}",
              k ? "," : "", k, 2 * k, 2 * k + 1);
    fprintf(js, "],\"accessors\":[");
    for (int k = 0; k < o->n_meshes; ++k) {
      double lo[3], hi[3];
      tsr_gen_mesh_bounds(&meshes[k], lo, hi);
      fprintf(js, "%s{\"bufferView\":%d,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\",\"min\":[%.9g,%.9g,%.9g],"
                  "\"max\":[%.9g,%.9g,%.9g]}",
              k ? "," : "", 2 * k, meshes[k].n_vertices, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
      fprintf(js, ",{\"bufferView\":%d,\"componentType\":5125,\"count\":%zu,\"type\":\"SCALAR\"}", 2 * k + 1,
              3 * meshes[k].n_triangles);
    }
    fprintf(js, "],\"bufferViews\":[");
    for (int k = 0; k < o->n_meshes; ++k) {
      size_t pb = 12 * meshes[k].n_vertices, ib = 12 * meshes[k].n_triangles;
      fprintf(js, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34962}", k ? "," : "", pos_off[k], pb);
      fprintf(js, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34963}", pos_off[k] + pb, ib);
    }
    fprintf(js, "],\"buffers\":[{\"byteLength\":%zu", bin_size);
    if (!glb) {
      fprintf(js, ",\"uri\":\"data:application/octet-stream;base64,");
      base64_write(js, bin, bin_size);
      fprintf(js, "\"");
    }
    fprintf(js, "}]}");
    if (fclose(js)) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  }
  if (!st) {
    tsr_atomic_file f;
    st = tsr_atomic_open(&f, path, err);
    if (!st) {
      if (glb) {
        /* GLB: header, JSON chunk padded with spaces, BIN chunk padded with zeros (§4.4) */
        size_t jpad = (4 - json_len % 4) % 4, bpad = (4 - bin_size % 4) % 4;
        uint32_t h[3] = {0x46546C67u, 2, (uint32_t)(12 + 8 + json_len + jpad + 8 + bin_size + bpad)};
        uint32_t jh[2] = {(uint32_t)(json_len + jpad), 0x4E4F534Au}, bh[2] = {(uint32_t)(bin_size + bpad), 0x004E4942u};
        fwrite(h, 4, 3, f.fp), fwrite(jh, 4, 2, f.fp), fwrite(json, 1, json_len, f.fp);
        for (size_t i = 0; i < jpad; ++i) fputc(' ', f.fp);
        fwrite(bh, 4, 2, f.fp), fwrite(bin, 1, bin_size, f.fp);
        for (size_t i = 0; i < bpad; ++i) fputc(0, f.fp);
      } else {
        fwrite(json, 1, json_len, f.fp);
      }
      st = tsr_atomic_commit(&f, err);
    }
  }
  /* OUT.truth.json */
  if (!st) {
    size_t n = strlen(path);
    char *tp = malloc(n + 16);
    if (!tp) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    if (!st) {
      memcpy(tp, path, n + 1);
      char *dot = strrchr(tp, '.');
      strcpy(dot, ".truth.json");
      tsr_atomic_file f;
      st = tsr_atomic_open(&f, tp, err);
      if (!st) {
        FILE *fp = f.fp;
        fprintf(fp, "{\n  \"generator\": \"tessera-gen gltf-instanced\",\n  \"seed\": %llu,\n", (unsigned long long)o->seed);
        fprintf(fp, "  \"levels\": %d,\n  \"branching\": %d,\n  \"offset\": %.17g,\n  \"scale\": %.17g,\n  \"spread\": %.17g,\n",
                o->levels, o->branching, o->offset, o->scale, o->spread);
        fprintf(fp, "  \"counts\": {\"meshes\": %zu, \"nodes\": %zu, \"instances\": %zu, \"stored_triangles\": %zu, "
                    "\"flat_triangles\": %zu},\n",
                truth->n_meshes, truth->n_nodes, truth->n_instances, truth->stored_triangles, truth->flat_triangles);
        fprintf(fp, "  \"max_orthogonality_error\": %.6g,\n  \"meshes\": [", truth->max_orthogonality_error);
        for (int k = 0; k < o->n_meshes; ++k)
          fprintf(fp, "%s\n    {\"id\": %d, \"triangles\": %zu, \"vertices\": %zu, \"diagonal\": %.9g}", k ? "," : "", k,
                  meshes[k].n_triangles, meshes[k].n_vertices, tsr_gen_mesh_diagonal(&meshes[k]));
        fprintf(fp, "\n  ],\n  \"instances\": [");
        size_t c = 0;
        for (size_t i = 0; i < n_nodes; ++i) {
          if (nodes[i].mesh < 0) continue;
          fprintf(fp, "%s\n    {\"node\": %zu, \"mesh\": %d, \"world\": [", c++ ? "," : "", i, nodes[i].mesh);
          for (int e = 0; e < 16; ++e) fprintf(fp, "%s%.17g", e ? ", " : "", nodes[i].world[e]);
          fprintf(fp, "]}");
        }
        fprintf(fp, "\n  ]\n}\n");
        st = tsr_atomic_commit(&f, err);
      }
      free(tp);
    }
  }
  free(json);
  free(bin);
  free(pos_off);
  if (meshes)
    for (int k = 0; k < o->n_meshes; ++k) tsr_gen_mesh_free(&meshes[k]);
  free(meshes);
  free(nodes);
  return st;
}
