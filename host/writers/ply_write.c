/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Binary PLY writer (format after Paul Bourke's PLY description), atomic via atomic_file. */
#include <string.h>

#include "atomic_file.h"
#include "ply_write.h"
#include "util.h"

tsr_status tsr_write_ply(const char *path, const tsr_ply_mesh *m, tsr_error *err) {
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  const char *type = m->float_positions ? "float" : "double";
  fprintf(f.fp, "ply\nformat binary_little_endian 1.0\n");
  if (m->comment && *m->comment) {
    fputs("comment ", f.fp);
    for (const char *c = m->comment; *c; ++c) fputc(*c == '\n' ? ' ' : *c, f.fp);
    fputc('\n', f.fp);
  }
  fprintf(f.fp, "element vertex %zu\nproperty %s x\nproperty %s y\nproperty %s z\n", m->n_vertices, type, type, type);
  fprintf(f.fp, "element face %zu\nproperty list uchar int vertex_indices\n", m->n_triangles);
  if (m->face_rgb) fprintf(f.fp, "property uchar red\nproperty uchar green\nproperty uchar blue\n");
  fprintf(f.fp, "end_header\n");
  /* Little-endian hosts only write the bytes as they are in memory. */
  enum { BATCH = 4096 };
  unsigned char buf[BATCH * 24];
  for (size_t v = 0; v < m->n_vertices;) {
    size_t n = m->n_vertices - v < BATCH ? m->n_vertices - v : BATCH, len = 0;
    for (size_t i = 0; i < n; ++i) {
      const double *p = m->positions + 3 * (v + i);
      if (m->float_positions) {
        float q[3] = {(float)p[0], (float)p[1], (float)p[2]};
        memcpy(buf + len, q, 12), len += 12;
      } else {
        memcpy(buf + len, p, 24), len += 24;
      }
    }
    fwrite(buf, 1, len, f.fp);
    v += n;
  }
  for (size_t t = 0; t < m->n_triangles;) {
    size_t n = m->n_triangles - t < BATCH / 2 ? m->n_triangles - t : BATCH / 2, len = 0;
    for (size_t i = 0; i < n; ++i) {
      buf[len++] = 3;
      int32_t idx[3] = {(int32_t)m->triangles[3 * (t + i)], (int32_t)m->triangles[3 * (t + i) + 1],
                        (int32_t)m->triangles[3 * (t + i) + 2]};
      memcpy(buf + len, idx, 12), len += 12;
      if (m->face_rgb) memcpy(buf + len, m->face_rgb + 3 * (t + i), 3), len += 3;
    }
    fwrite(buf, 1, len, f.fp);
    t += n;
  }
  return tsr_atomic_commit(&f, err);
}
