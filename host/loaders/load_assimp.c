/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Scenes read through Assimp's C API (glTF 2.0 .gltf/.glb, FBX, COLLADA, 3DS, ... and, when
 * asked for, the formats tessera also parses natively).
 *
 * Follows Assimp's documented data structures (assimp/scene.h, assimp/mesh.h: "The
 * Assimp data structures"): an aiScene holds a node tree whose nodes reference meshes by
 * index and carry a 4x4 row-major transformation relative to their parent; glTF 2.0 node
 * semantics (translation/rotation/scale or matrix, column vectors) are mapped onto that tree
 * by Assimp's importer.
 * - The scene is imported with NO post-processing (flags 0): Triangulate, JoinIdenticalVertices,
 *   FindDegenerates, SortByPType and friends merge, drop or reorder primitives, which the soup
 *   must not do. aiProcess_ValidateDataStructure is not needed either: the indices this code
 *   uses are checked here against mNumVertices, and node mesh references against mNumMeshes.
 * - The node tree is walked (iteratively: a hostile file may nest deeply) composing the
 *   transforms in double precision. Every (node, mesh) reference becomes its own
 *   tsr_mesh_source named "<node path>/<mesh name>" with the mesh's vertices transformed to
 *   world space: a mesh used by k nodes appears k times.
 * - Faces with 1 or 2 indices (points, lines) are skipped primitives; faces with 3 or more are
 *   triangulated by tessera's triangulator and keep their index in aiMesh::mFaces.
 * - A node whose world transform mirrors (negative determinant) gets its triangles' winding
 *   reversed — (a,b,c) becomes (a,c,b) — so that, as the glTF specification prescribes for
 *   such nodes, the instance keeps the same front side as the original: the soup then looks
 *   exactly as if the mirrored copy had been modelled in place.
 * - No logger is attached, so Assimp prints nothing; import errors are reported with
 *   aiGetErrorString().
 * - The precision the world positions do not show is recorded in the soup: Assimp's ai_real
 *   is float32, so a mesh's coordinates are known to the float32 spacing at their magnitude
 *   (source_quantum, scaled by the transform), and the composed node transforms are rigid
 *   only to their largest |sigma - 1| (transform_rigidity): float32 matrices are orthogonal to
 *   ~1e-7 each, more after composition or when printed with few digits. Neither shows in the
 *   flattened doubles, which are no longer float32 values (docs/tolerances.md). */
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "load_common.h"
#include "util.h"

typedef struct node_visit {
  const struct aiNode *node;
  double world[16]; /* row-major, column-vector convention like aiMatrix4x4 */
  size_t path_len;  /* length of this node's path in the path buffer */
} node_visit;

static void to_double(const struct aiMatrix4x4 *m, double out[16]) {
  const ai_real *src[16] = {&m->a1, &m->a2, &m->a3, &m->a4, &m->b1, &m->b2, &m->b3, &m->b4,
                            &m->c1, &m->c2, &m->c3, &m->c4, &m->d1, &m->d2, &m->d3, &m->d4};
  for (int i = 0; i < 16; ++i) out[i] = (double)*src[i];
}

static void multiply(const double a[16], const double b[16], double out[16]) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[4 * r + k] * b[4 * k + c];
      out[4 * r + c] = s;
    }
}

/* Largest |sigma - 1| over the singular values of the linear part of a row-major 4x4: the
 * eigenvalues of the symmetric G = A^T A by the trigonometric closed form (Smith 1961). */
static double rigidity_error(const double m[16], double *sigma_max) {
  double G[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) G[r][c] = m[r] * m[c] + m[4 + r] * m[4 + c] + m[8 + r] * m[8 + c];
  double q = (G[0][0] + G[1][1] + G[2][2]) / 3;
  double p1 = G[0][1] * G[0][1] + G[0][2] * G[0][2] + G[1][2] * G[1][2];
  double p2 = (G[0][0] - q) * (G[0][0] - q) + (G[1][1] - q) * (G[1][1] - q) + (G[2][2] - q) * (G[2][2] - q) + 2 * p1;
  double lam[3];
  if (p2 <= 0) {
    lam[0] = lam[1] = lam[2] = q;
  } else {
    double p = sqrt(p2 / 6), B[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) B[r][c] = (G[r][c] - (r == c ? q : 0)) / p;
    double detB = B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
                  B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]);
    double h = fmin(1, fmax(-1, detB / 2)), phi = acos(h) / 3;
    lam[0] = q + 2 * p * cos(phi);
    lam[2] = q + 2 * p * cos(phi + 2.0943951023931957);
    lam[1] = 3 * q - lam[0] - lam[2];
  }
  double worst = 0, smax = 0;
  for (int i = 0; i < 3; ++i) {
    double s = sqrt(fmax(lam[i], 0));
    worst = fmax(worst, fabs(s - 1));
    smax = fmax(smax, s);
  }
  *sigma_max = smax;
  return worst;
}

static double determinant3(const double m[16]) {
  return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) + m[2] * (m[4] * m[9] - m[5] * m[8]);
}

typedef struct assimp_loader {
  const char *path;
  const struct aiScene *scene;
  tsr_soup *out;
  tsr_error *err;
  size_t vertex_capacity, mesh_capacity;
  tsr_tri_sink sink;
  uint32_t *corners;
  size_t corners_capacity;
  char *path_buf; /* node path of the node being visited */
  size_t path_capacity;
  int gltf;       /* a .gltf/.glb: its primitives are points, lines and triangles only */
} assimp_loader;

static tsr_status oom(assimp_loader *l) { return tsr_error_set(l->err, TSR_ERR_MEMORY, "%s: out of memory", l->path); }

/* Appends one instance of mesh mi placed by `world`. */
static tsr_status add_instance(assimp_loader *l, unsigned mi, const double world[16], size_t path_len) {
  const struct aiMesh *mesh = l->scene->mMeshes[mi];
  tsr_soup *out = l->out;
  if (!mesh) return tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: mesh %u is missing", l->path, mi);
  /* name: node path + "/" + mesh name */
  size_t mesh_name_len = mesh->mName.length < sizeof mesh->mName.data ? mesh->mName.length : sizeof mesh->mName.data - 1;
  size_t name_len = path_len + 1 + mesh_name_len;
  char *name = malloc(name_len + 1);
  if (!name) return oom(l);
  memcpy(name, l->path_buf, path_len);
  name[path_len] = '/';
  memcpy(name + path_len + 1, mesh->mName.data, mesh_name_len);
  name[name_len] = '\0';
  int rc = tsr_soup_push_mesh(out, &l->mesh_capacity, name, name_len, l->sink.n_triangles);
  free(name);
  if (rc) return oom(l);

  size_t base = out->n_vertices, nv = mesh->mNumVertices;
  if (nv && !mesh->mVertices) return tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: mesh %u has no vertex positions", l->path, mi);
  if (nv > UINT32_MAX - base)
    return tsr_error_set(l->err, TSR_ERR_RANGE, "%s: more than 2^32-1 vertices after flattening the instances", l->path);
  if (tsr_grow((void **)&out->positions, &l->vertex_capacity, base + nv, 3 * sizeof(double))) return oom(l);
  double sigma_max, local_max = 0;
  out->transform_rigidity = fmax(out->transform_rigidity, rigidity_error(world, &sigma_max));
  for (size_t v = 0; v < nv; ++v) {
    double p[3] = {mesh->mVertices[v].x, mesh->mVertices[v].y, mesh->mVertices[v].z};
    local_max = fmax(local_max, fmax(fabs(p[0]), fmax(fabs(p[1]), fabs(p[2]))));
    double *dst = out->positions + 3 * (base + v);
    for (int r = 0; r < 3; ++r)
      dst[r] = world[4 * r] * p[0] + world[4 * r + 1] * p[1] + world[4 * r + 2] * p[2] + world[4 * r + 3];
  }
  out->n_vertices = base + nv;
  if (local_max > 0 && isfinite(local_max)) { /* the spacing of ai_real at the mesh's largest coordinate */
    int e;
    frexp(local_max, &e);
    double spacing = ldexp(1.0, e - (sizeof(ai_real) == sizeof(float) ? 24 : 53));
    out->source_quantum = fmax(out->source_quantum, spacing * sigma_max);
  }

  int mirrored = determinant3(world) < 0;
  size_t first_triangle = l->sink.n_triangles;
  if (mesh->mNumFaces && !mesh->mFaces) return tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: mesh %u has no faces array", l->path, mi);
  for (size_t f = 0; f < mesh->mNumFaces; ++f) {
    const struct aiFace *face = &mesh->mFaces[f];
    size_t n = face->mNumIndices;
    if (n && !face->mIndices) return tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: mesh %u face %zu has no indices", l->path, mi, f);
    /* Assimp 5.2 can hand out a glTF face whose mNumIndices is garbage, past its index array (a
     * mutated file; fuzz_load_gltf, 2026-12-25): a glTF face has at most 3 corners, so more is
     * refused before the indices are read. A small garbage count cannot be told from a real one:
     * that is why Assimp runs in a child process (load_assimp_isolated.c) */
    if (l->gltf && n > 3)
      return tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: mesh %u face %zu: Assimp reports %zu corners (glTF primitives have at most 3)",
                           l->path, mi, f, n);
    if (tsr_grow((void **)&l->corners, &l->corners_capacity, n ? n : 1, sizeof *l->corners)) return oom(l);
    for (size_t k = 0; k < n; ++k) {
      if (face->mIndices[k] >= nv)
        return tsr_error_set(l->err, TSR_ERR_RANGE, "%s: mesh %u ('%s') face %zu uses vertex %u but the mesh has %zu vertices",
                             l->path, mi, mesh->mName.data, f, face->mIndices[k], nv);
      l->corners[k] = (uint32_t)(base + face->mIndices[k]);
    }
    if (f > UINT32_MAX) return tsr_error_set(l->err, TSR_ERR_RANGE, "%s: more than 2^32 faces in one mesh", l->path);
    if (tsr_tri_sink_face(&l->sink, l->corners, n, (uint32_t)f, out->positions)) return oom(l);
  }
  if (mirrored)
    for (size_t t = first_triangle; t < l->sink.n_triangles; ++t) {
      uint32_t *tri = l->sink.triangles + 3 * t;
      uint32_t b = tri[1];
      tri[1] = tri[2], tri[2] = b;
    }
  return TSR_OK;
}

static tsr_status walk_nodes(assimp_loader *l) {
  const struct aiScene *scene = l->scene;
  node_visit *stack = NULL;
  size_t depth = 0, stack_capacity = 0;
  tsr_status st = TSR_OK;
  if (!scene->mRootNode) return TSR_OK;
  if (tsr_grow((void **)&stack, &stack_capacity, 1, sizeof *stack)) return oom(l);
  stack[0].node = scene->mRootNode;
  double identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, local[16];
  to_double(&scene->mRootNode->mTransformation, local);
  multiply(identity, local, stack[0].world);
  stack[0].path_len = 0;
  depth = 1;
  /* Depth-first, children in order, so instances appear in the file's node order. path_buf
   * holds the path of the node being visited; a node's children only ever write past their
   * parent's path, so when a child is popped its parent's path is still the buffer's prefix
   * of length path_len. */
  while (depth && !st) {
    node_visit visit = stack[--depth];
    const struct aiNode *node = visit.node;
    size_t node_name_len = node->mName.length < sizeof node->mName.data ? node->mName.length : sizeof node->mName.data - 1;
    size_t prefix = visit.path_len; /* length of the parent's path */
    size_t path_len = prefix + (prefix ? 1 : 0) + node_name_len;
    if (tsr_grow((void **)&l->path_buf, &l->path_capacity, path_len + 1, 1)) {
      st = oom(l);
      break;
    }
    if (prefix) l->path_buf[prefix] = '/';
    memcpy(l->path_buf + prefix + (prefix ? 1 : 0), node->mName.data, node_name_len);
    l->path_buf[path_len] = '\0';
    for (unsigned i = 0; i < node->mNumMeshes && !st; ++i) {
      unsigned mi = node->mMeshes[i];
      if (mi >= scene->mNumMeshes) {
        st = tsr_error_set(l->err, TSR_ERR_RANGE, "%s: node '%s' uses mesh %u but the scene has %u", l->path,
                           node->mName.data, mi, scene->mNumMeshes);
        break;
      }
      st = add_instance(l, mi, visit.world, path_len);
    }
    if (st) break;
    /* Children pushed in reverse so the first child is visited first. */
    if (!node->mNumChildren) continue;
    if (!node->mChildren) {
      st = tsr_error_set(l->err, TSR_ERR_FORMAT, "%s: node '%s' has no children array", l->path, node->mName.data);
      break;
    }
    if (node->mNumChildren > SIZE_MAX - depth ||
        tsr_grow((void **)&stack, &stack_capacity, depth + node->mNumChildren, sizeof *stack)) {
      st = oom(l);
      break;
    }
    for (unsigned i = node->mNumChildren; i-- > 0;) {
      const struct aiNode *child = node->mChildren[i];
      if (!child) continue;
      node_visit *cv = &stack[depth++];
      cv->node = child;
      to_double(&child->mTransformation, local);
      multiply(visit.world, local, cv->world);
      cv->path_len = path_len;
    }
  }
  free(stack);
  return st;
}

tsr_status tsr_load_assimp(const char *path, tsr_soup *out, tsr_error *err) {
  tsr_status st = tsr_soup_init_single(out, path, err);
  if (st) return st;
  const struct aiScene *scene = aiImportFile(path, 0);
  if (!scene) {
    const char *why = aiGetErrorString();
    st = tsr_error_set(err, TSR_ERR_FORMAT, "%s: Assimp cannot read it: %s", path, why && *why ? why : "unknown error");
    tsr_soup_free(out);
    return st;
  }
  assimp_loader l;
  memset(&l, 0, sizeof l);
  l.path = path, l.scene = scene, l.out = out, l.err = err;
  const char *dot = strrchr(path, '.');
  l.gltf = dot && (!strcasecmp(dot, ".gltf") || !strcasecmp(dot, ".glb"));
  st = walk_nodes(&l);
  if (!st) {
    tsr_tri_sink_move_to_soup(&l.sink, out);
    tsr_soup_close_meshes(out);
  }
  tsr_tri_sink_free(&l.sink);
  free(l.corners);
  free(l.path_buf);
  aiReleaseImport(scene);
  if (st) tsr_soup_free(out);
  return st;
}
