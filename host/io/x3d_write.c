/* SPDX-License-Identifier: GPL-3.0-or-later */
/* X3D 3.3 XML writer (ISO/IEC 19775-1, 19776-1): DEF/USE instancing of stored meshes, the
 * measure of compression the thesis uses (§5.1). See tessera/export.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic_file.h"
#include "tessera/export.h"
#include "tessera/tessera.h"
#include "util.h"

static void shape_geometry(FILE *fp, const tsr_mesh_shape *s, const double offset[3], int digits) {
  fputs("<IndexedTriangleSet solid='false' index='", fp);
  for (size_t t = 0; t < s->n_triangles; ++t)
    fprintf(fp, t ? " %u %u %u" : "%u %u %u", s->triangles[3 * t], s->triangles[3 * t + 1], s->triangles[3 * t + 2]);
  fputs("'><Coordinate point='", fp);
  for (size_t v = 0; v < s->n_vertices; ++v) {
    const double *p = s->positions + 3 * v;
    double q[3] = {p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]};
    fprintf(fp, v ? " %.*g %.*g %.*g" : "%.*g %.*g %.*g", digits, q[0], digits, q[1], digits, q[2]);
  }
  fputs("'/></IndexedTriangleSet>", fp);
}

static void header(FILE *fp, const char *what) {
  fprintf(fp,
          "<?xml version='1.0' encoding='UTF-8'?>\n"
          "<!DOCTYPE X3D PUBLIC 'ISO//Web3D//DTD X3D 3.3//EN' 'http://www.web3d.org/specifications/x3d-3.3.dtd'>\n"
          "<X3D profile='Interchange' version='3.3'>\n<head><meta name='generator' content='tessera %s'/>"
          "<meta name='description' content='%s'/></head>\n<Scene>\n",
          TESSERA_VERSION_STRING, what);
}

tsr_status tsr_write_x3d(const char *path, const tsr_soup *soup, const tsr_tiles *tiles, const tsr_instancing *in,
                         const tsr_export_options *options, size_t *bytes, tsr_error *err) {
  tsr_export_options o = {0};
  if (options) o = *options;
  int digits = o.digits > 0 && o.digits <= 17 ? o.digits : 9;
  tsr_atomic_file f;
  tsr_status st = tsr_atomic_open(&f, path, err);
  if (st) return st;
  FILE *fp = f.fp;
  if (o.flat) {
    header(fp, "flat: every tile in world coordinates");
    for (size_t k = 0; k < tiles->n_tiles && !st; ++k) {
      tsr_mesh_shape s;
      const double *g = in ? in->tiles[k].t : tiles->info[k].centroid;
      st = tsr_tile_mesh_shape(soup, tiles, k, g, &s, err);
      if (st) break;
      fputs("<Shape>", fp);
      shape_geometry(fp, &s, g, digits);
      fputs("</Shape>\n", fp);
      tsr_mesh_shape_free(&s);
    }
  } else {
    header(fp, "instanced: each distinct tile mesh stored once (DEF), every copy a Transform + USE; "
               "tiles without copies in world coordinates");
    unsigned char *defined = tsr_calloc_array(in->n_meshes, 1);
    if (!defined) st = tsr_error_set(err, TSR_ERR_MEMORY, "%s: out of memory", path);
    for (size_t k = 0; k < in->n_tiles && !st; ++k) {
      const tsr_tile_instance *ti = &in->tiles[k];
      if (tsr_instancing_in_place(in, k)) { /* the only copy: in world coordinates, as in the flat file */
        tsr_mesh_shape s;
        st = tsr_tile_mesh_shape(soup, tiles, k, ti->t, &s, err);
        if (st) break;
        fputs("<Shape>", fp);
        shape_geometry(fp, &s, ti->t, digits);
        fputs("</Shape>\n", fp);
        tsr_mesh_shape_free(&s);
        continue;
      }
      double R[9], aa[4];
      int mirrored;
      tsr_isometry_decompose(ti->M, R, &mirrored, aa, NULL);
      fprintf(fp, "<Transform translation='%.*g %.*g %.*g' rotation='%.*g %.*g %.*g %.*g'%s>", digits, ti->t[0], digits, ti->t[1],
              digits, ti->t[2], digits, aa[0], digits, aa[1], digits, aa[2], digits, aa[3], mirrored ? " scale='1 1 -1'" : "");
      if (defined[ti->mesh]) {
        fprintf(fp, "<Shape USE='M%u'/>", ti->mesh);
      } else {
        defined[ti->mesh] = 1;
        static const double zero[3] = {0, 0, 0};
        fprintf(fp, "<Shape DEF='M%u'>", ti->mesh);
        shape_geometry(fp, &in->shapes[ti->mesh], zero, digits);
        fputs("</Shape>", fp);
      }
      fputs("</Transform>\n", fp);
    }
    free(defined);
  }
  fputs("</Scene>\n</X3D>\n", fp);
  if (st) {
    tsr_atomic_abort(&f);
    return st;
  }
  st = tsr_atomic_commit(&f, err);
  if (!st && bytes) {
    struct stat sb;
    *bytes = stat(path, &sb) == 0 ? (size_t)sb.st_size : 0;
  }
  return st;
}
