/* SPDX-License-Identifier: GPL-3.0-or-later */
/* glTF 2.0 binary (.glb) writer (Khronos glTF 2.0 specification, §4.4 binary format): one mesh
 * per stored mesh shared by all nodes that use it, TRS nodes with scale (1,1,-1) for mirrored
 * copies. See tessera/export.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic_file.h"
#include "tessera/export.h"
#include "tessera/tessera.h"
#include "util.h"

typedef struct {
  unsigned char *data;
  size_t size, cap;
} bytes_buf;

static int put(bytes_buf *b, const void *p, size_t n) {
  if (tsr_grow((void **)&b->data, &b->cap, b->size + n, 1)) return -1;
  memcpy(b->data + b->size, p, n);
  b->size += n;
  return 0;
}
static int pad4(bytes_buf *b, unsigned char with) {
  while (b->size % 4)
    if (put(b, &with, 1)) return -1;
  return 0;
}

typedef struct {
  char *s;
  size_t len, cap;
} text_buf;

static int tprintf(text_buf *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#include <stdarg.h>
static int tprintf(text_buf *t, const char *fmt, ...) {
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    size_t room = t->cap - t->len;
    int n = vsnprintf(t->s ? t->s + t->len : NULL, t->s ? room : 0, fmt, ap);
    va_end(ap);
    if (n < 0) return -1;
    if ((size_t)n < room) {
      t->len += (size_t)n;
      return 0;
    }
    if (tsr_grow((void **)&t->s, &t->cap, t->len + (size_t)n + 1, 1)) return -1;
  }
}

/* Appends a mesh's buffers and returns the accessor indices through *pos_acc, *idx_acc. */
static int add_mesh(bytes_buf *bin, text_buf *views, text_buf *accs, size_t *n_views, size_t *n_accs, const tsr_mesh_shape *s,
                    const double offset[3]) {
  size_t pos_off = bin->size;
  float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < s->n_vertices; ++v) {
    float q[3];
    for (int k = 0; k < 3; ++k) {
      q[k] = (float)(s->positions[3 * v + k] + offset[k]);
      if (q[k] < mn[k]) mn[k] = q[k];
      if (q[k] > mx[k]) mx[k] = q[k];
    }
    if (put(bin, q, sizeof q)) return -1;
  }
  size_t pos_len = bin->size - pos_off, idx_off = bin->size;
  int small = s->n_vertices <= 65535;
  for (size_t i = 0; i < 3 * s->n_triangles; ++i) {
    if (small) {
      uint16_t x = (uint16_t)s->triangles[i];
      if (put(bin, &x, 2)) return -1;
    } else if (put(bin, &s->triangles[i], 4)) {
      return -1;
    }
  }
  size_t idx_len = bin->size - idx_off;
  if (pad4(bin, 0)) return -1;
  if (tprintf(views, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34962}", *n_views ? "," : "", pos_off,
              pos_len) ||
      tprintf(views, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34963}", idx_off, idx_len))
    return -1;
  if (tprintf(accs,
              "%s{\"bufferView\":%zu,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\",\"min\":[%.9g,%.9g,%.9g],"
              "\"max\":[%.9g,%.9g,%.9g]}",
              *n_accs ? "," : "", *n_views, s->n_vertices, mn[0], mn[1], mn[2], mx[0], mx[1], mx[2]) ||
      tprintf(accs, ",{\"bufferView\":%zu,\"componentType\":%d,\"count\":%zu,\"type\":\"SCALAR\"}", *n_views + 1,
              small ? 5123 : 5125, 3 * s->n_triangles))
    return -1;
  *n_views += 2;
  *n_accs += 2;
  return 0;
}

tsr_status tsr_write_glb(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err) {
  tsr_export_options o = {0};
  if (options) o = *options;
  bytes_buf bin = {0};
  text_buf views = {0}, accs = {0}, meshes = {0}, nodes = {0}, json = {0};
  size_t n_views = 0, n_accs = 0, n_meshes = 0;
  tsr_status st = TSR_OK;
  int oom = 0;
  static const double zero[3] = {0, 0, 0};
  if (o.flat) {
    for (size_t k = 0; k < tiles->n_tiles && !st && !oom; ++k) {
      tsr_mesh_shape s;
      const double *g = in ? in->tiles[k].t : tiles->info[k].centroid;
      st = tsr_tile_mesh_shape(soup, tiles, k, g, &s, err);
      if (st) break;
      oom |= add_mesh(&bin, &views, &accs, &n_views, &n_accs, &s, g);
      oom |= tprintf(&meshes, "%s{\"primitives\":[{\"attributes\":{\"POSITION\":%zu},\"indices\":%zu,\"mode\":4}]}", k ? "," : "",
                     n_accs - 2, n_accs - 1);
      oom |= tprintf(&nodes, "%s{\"mesh\":%zu}", k ? "," : "", k);
      ++n_meshes;
      tsr_mesh_shape_free(&s);
    }
  } else {
    for (size_t i = 0; i < in->n_meshes && !oom && !st; ++i) {
      size_t tile = in->meshes[i].tile;
      if (tsr_instancing_in_place(in, tile)) { /* the only copy: in world coordinates, as in the flat file */
        tsr_mesh_shape s;
        st = tsr_tile_mesh_shape(soup, tiles, tile, in->tiles[tile].t, &s, err);
        if (st) break;
        oom |= add_mesh(&bin, &views, &accs, &n_views, &n_accs, &s, in->tiles[tile].t);
        tsr_mesh_shape_free(&s);
      } else {
        oom |= add_mesh(&bin, &views, &accs, &n_views, &n_accs, &in->shapes[i], zero);
      }
      oom |= tprintf(&meshes, "%s{\"primitives\":[{\"attributes\":{\"POSITION\":%zu},\"indices\":%zu,\"mode\":4}]}", i ? "," : "",
                     n_accs - 2, n_accs - 1);
    }
    n_meshes = in->n_meshes;
    for (size_t k = 0; k < in->n_tiles && !oom && !st; ++k) {
      const tsr_tile_instance *ti = &in->tiles[k];
      if (tsr_instancing_in_place(in, k)) {
        oom |= tprintf(&nodes, "%s{\"mesh\":%u}", k ? "," : "", ti->mesh);
        continue;
      }
      double R[9], q[4];
      int mirrored;
      tsr_isometry_decompose(ti->M, R, &mirrored, NULL, q);
      float qf[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]}, tf[3] = {(float)ti->t[0], (float)ti->t[1], (float)ti->t[2]};
      oom |= tprintf(&nodes, "%s{\"mesh\":%u,\"translation\":[%.9g,%.9g,%.9g]", k ? "," : "", ti->mesh, tf[0], tf[1], tf[2]);
      if (!(qf[0] == 0 && qf[1] == 0 && qf[2] == 0 && qf[3] == 1))
        oom |= tprintf(&nodes, ",\"rotation\":[%.9g,%.9g,%.9g,%.9g]", qf[0], qf[1], qf[2], qf[3]);
      if (mirrored) oom |= tprintf(&nodes, ",\"scale\":[1,1,-1]");
      oom |= tprintf(&nodes, "}");
    }
  }
  size_t n_nodes = o.flat ? tiles->n_tiles : in->n_tiles;
  if (!st && !oom) {
    oom |= tprintf(&json, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"tessera %s (%s)\"},\"scene\":0,\"scenes\":[{\"nodes\":[",
                   TESSERA_VERSION_STRING, o.flat ? "flat" : "instanced");
    for (size_t k = 0; k < n_nodes && !oom; ++k) oom |= tprintf(&json, k ? ",%zu" : "%zu", k);
    oom |= tprintf(&json, "]}],\"nodes\":[%s],\"meshes\":[%s],\"accessors\":[%s],\"bufferViews\":[%s],\"buffers\":[{\"byteLength\":%zu}]}",
                   nodes.s ? nodes.s : "", meshes.s ? meshes.s : "", accs.s ? accs.s : "", views.s ? views.s : "", bin.size);
    while (!oom && json.len % 4) oom |= tprintf(&json, " ");
  }
  if (oom && !st) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
  if (!st && (uint64_t)12 + 16 + json.len + bin.size > UINT32_MAX)
    st = tsr_error_set(err, TSR_ERR_RANGE, "%s: %zu bytes exceed the 4 GiB limit of a .glb file", path, json.len + bin.size);
  if (!st) {
    (void)n_meshes;
    tsr_atomic_file f;
    st = tsr_atomic_open(&f, path, err);
    if (!st) {
      uint32_t header[3] = {0x46546C67u, 2u, (uint32_t)(12 + 8 + json.len + 8 + bin.size)};
      uint32_t jchunk[2] = {(uint32_t)json.len, 0x4E4F534Au}, bchunk[2] = {(uint32_t)bin.size, 0x004E4942u};
      fwrite(header, 4, 3, f.fp);
      fwrite(jchunk, 4, 2, f.fp);
      fwrite(json.s, 1, json.len, f.fp);
      fwrite(bchunk, 4, 2, f.fp);
      if (bin.size) fwrite(bin.data, 1, bin.size, f.fp);
      st = tsr_atomic_commit(&f, err);
      if (!st && bytes) *bytes = 12 + 8 + json.len + 8 + bin.size;
    }
  }
  free(bin.data), free(views.s), free(accs.s), free(meshes.s), free(nodes.s), free(json.s);
  return st;
}
