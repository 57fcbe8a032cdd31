/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Planar patches re-meshed from their outlines (planar_merge.h), the re-meshing of thesis §5.2
 * applied to a fundamental region: the walls of the region cut the mesh's triangles into convex
 * pieces, and a flat face of the model (a box side, a tube's wall strip) comes out as many of
 * them; in surface mode only the surface must be kept, so each flat patch is stored as the
 * fewest triangles its outline needs (m - 2 for an outline of m corners).
 *
 * 1. Patches: breadth first over shared edges (an edge of exactly two triangles), a triangle
 *    joining when its corners lie within plane_eps of the first triangle's plane and its normal
 *    points the same way.
 * 2. Outline: the directed edges of the patch whose reverse is not in it; one outgoing edge
 *    per corner and a single loop, else the patch stays as it is.
 * 3. Corners on a straight stretch of the loop (within line_eps of the line of their neighbours)
 *    are dropped; the loop is cut into ears in the patch's plane (a corner is an ear when it
 *    turns the loop's way, no other corner lies in or on its triangle, and the triangle in 3D
 *    faces the patch's way within about 8 degrees). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_edges.h"
#include "planar_merge.h"
#include "util.h"

static void normal_of(const double *pos, const uint32_t *t, double n[3], double *len) {
  const double *a = pos + 3 * (size_t)t[0], *b = pos + 3 * (size_t)t[1], *c = pos + 3 * (size_t)t[2];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  *len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (*len > 0)
    for (int r = 0; r < 3; ++r) n[r] /= *len;
}

/* 2D cross product of (b - a) and (c - a) */
static double cross2(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Whether the triangle of 3D corners a b c faces along n0 (within about 8 degrees): a thin ear
 * between corners that a file's rounding put a little off the patch's plane can tilt far. */
static int faces_along(const double *a, const double *b, const double *c, const double n0[3]) {
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  return len > 0 && n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] >= 0.99 * len;
}

/* The loop L[0..m) (2D points xy, 2 per corner; p3 the 3D corners, 3 each) cut into ears,
 * written as corner indices into out (3 per triangle); returns the triangles, or SIZE_MAX when
 * no ear is found (the loop is not simple within the tolerance, or every ear left would tilt
 * away from n0). idx: scratch of m. */
static size_t ears(const double *xy, const double *p3, const double n0[3], size_t m, double tiny, size_t *idx, uint32_t *out) {
  for (size_t i = 0; i < m; ++i) idx[i] = i;
  size_t left = m, n = 0;
  while (left > 3) {
    int cut = 0;
    for (size_t i = 0; i < left && !cut; ++i) {
      size_t ia = idx[(i + left - 1) % left], ib = idx[i], ic = idx[(i + 1) % left];
      const double *a = xy + 2 * ia, *b = xy + 2 * ib, *c = xy + 2 * ic;
      if (cross2(a, b, c) <= tiny) continue; /* reflex or flat: no ear */
      if (!faces_along(p3 + 3 * ia, p3 + 3 * ib, p3 + 3 * ic, n0)) continue;
      int blocked = 0;
      for (size_t j = 0; j < left && !blocked; ++j) {
        size_t ip = idx[j];
        if (ip == ia || ip == ib || ip == ic) continue;
        const double *p = xy + 2 * ip;
        blocked = cross2(a, b, p) >= -tiny && cross2(b, c, p) >= -tiny && cross2(c, a, p) >= -tiny;
      }
      if (blocked) continue;
      out[3 * n] = (uint32_t)ia, out[3 * n + 1] = (uint32_t)ib, out[3 * n + 2] = (uint32_t)ic, ++n;
      memmove(idx + i, idx + i + 1, (left - i - 1) * sizeof *idx);
      --left, cut = 1;
    }
    if (!cut) return SIZE_MAX;
  }
  if (cross2(xy + 2 * idx[0], xy + 2 * idx[1], xy + 2 * idx[2]) <= tiny ||
      !faces_along(p3 + 3 * idx[0], p3 + 3 * idx[1], p3 + 3 * idx[2], n0))
    return SIZE_MAX;
  out[3 * n] = (uint32_t)idx[0], out[3 * n + 1] = (uint32_t)idx[1], out[3 * n + 2] = (uint32_t)idx[2], ++n;
  return n;
}

/* What the steps of tsr_planar_merge share: the mesh, its edge adjacency and the scratch of one
 * patch at a time. */
typedef struct merge_ctx {
  const double *pos;
  const uint32_t *tri;
  size_t n;
  double plane_eps, line_eps;
  tsr_edge *e;
  uint32_t *patch, *queue; /* patch[t]: its seed; queue[0..np): the current patch */
  uint32_t *next, *loop;   /* outline: next corner of each corner, the loop */
  uint32_t *ear_out;
  size_t *first, *idx;
  uint32_t *adj;           /* neighbours across edges of exactly two triangles (CSR at first) */
  double *normals, *xy, *p3;
} merge_ctx;

/* Each triangle's unit normal (zero when degenerate), and its neighbours across edges of
 * exactly two triangles. */
static void edge_neighbours(merge_ctx *mc) {
  size_t n = mc->n;
  size_t *first = mc->first;
  for (size_t t = 0; t < n; ++t) {
    double len;
    normal_of(mc->pos, mc->tri + 3 * t, mc->normals + 3 * t, &len);
    if (!(len > 0)) mc->normals[3 * t] = mc->normals[3 * t + 1] = mc->normals[3 * t + 2] = 0;
  }
  /* neighbours across edges of exactly two triangles */
  const tsr_edge *e = mc->e;
  size_t ne = tsr_sorted_edges(mc->tri, n, mc->e);
  for (size_t pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < ne;) {
      size_t j = i;
      while (j < ne && e[j].a == e[i].a && e[j].b == e[i].b) ++j;
      if (j - i == 2) {
        if (pass) mc->adj[first[e[i].t]++] = e[i + 1].t, mc->adj[first[e[i + 1].t]++] = e[i].t;
        else first[e[i].t + 1]++, first[e[i + 1].t + 1]++;
      }
      i = j;
    }
    if (!pass) {
      for (size_t t = 0; t < n; ++t) first[t + 1] += first[t];
    } else { /* the fill moved every start one list on: back */
      for (size_t t = n; t > 0; --t) first[t] = first[t - 1];
      first[0] = 0;
    }
  }
}

/* 1. the patch of the seed, breadth first into queue; its size */
static size_t grow_patch(merge_ctx *mc, size_t seed) {
  const double *pos = mc->pos, *n0 = mc->normals + 3 * seed;
  const uint32_t *tri = mc->tri;
  double d0 = n0[0] * pos[3 * (size_t)tri[3 * seed]] + n0[1] * pos[3 * (size_t)tri[3 * seed] + 1] +
              n0[2] * pos[3 * (size_t)tri[3 * seed] + 2];
  size_t head = 0, tail = 0;
  mc->patch[seed] = (uint32_t)seed, mc->queue[tail++] = (uint32_t)seed;
  int flat = n0[0] != 0 || n0[1] != 0 || n0[2] != 0;
  while (flat && head < tail) {
    uint32_t t = mc->queue[head++];
    for (size_t x = mc->first[t]; x < mc->first[t + 1]; ++x) {
      uint32_t u = mc->adj[x];
      if (mc->patch[u] != UINT32_MAX) continue;
      const double *nu = mc->normals + 3 * u;
      if (nu[0] * n0[0] + nu[1] * n0[1] + nu[2] * n0[2] < 0.99) continue;
      int on = 1;
      for (int k = 0; k < 3 && on; ++k) {
        const double *p = pos + 3 * (size_t)tri[3 * (size_t)u + (size_t)k];
        on = fabs(n0[0] * p[0] + n0[1] * p[1] + n0[2] * p[2] - d0) <= mc->plane_eps;
      }
      if (on) mc->patch[u] = (uint32_t)seed, mc->queue[tail++] = u;
    }
  }
  return tail;
}

/* 2. the outline: directed edges whose reverse is not in the patch, as one loop through every
 * outline edge (into loop[0..*m)); 0 when it is not a single loop */
static int trace_outline(merge_ctx *mc, size_t seed, size_t np, size_t *m_out) {
  const uint32_t *tri = mc->tri, *queue = mc->queue;
  uint32_t *next = mc->next;
  int ok = 1;
  size_t n_boundary = 0, m = 0;
  for (size_t q = 0; q < np && ok; ++q) {
    uint32_t t = queue[q];
    for (int k = 0; k < 3 && ok; ++k) {
      uint32_t u = tri[3 * (size_t)t + (size_t)k], v = tri[3 * (size_t)t + (size_t)(k + 1) % 3];
      int interior = 0; /* the reverse edge v -> u in a triangle of the patch */
      for (size_t x = mc->first[t]; x < mc->first[t + 1] && !interior; ++x) {
        uint32_t w = mc->adj[x];
        if (mc->patch[w] != (uint32_t)seed) continue;
        for (int l = 0; l < 3; ++l)
          interior |= tri[3 * (size_t)w + (size_t)l] == v && tri[3 * (size_t)w + (size_t)(l + 1) % 3] == u;
      }
      if (interior) continue;
      if (next[u] != UINT32_MAX) ok = 0; /* two outgoing edges: touching loops */
      else next[u] = v, ++n_boundary;
    }
  }
  if (ok && n_boundary >= 3) { /* one loop through every outline edge */
    uint32_t start = UINT32_MAX;
    for (size_t q = 0; q < np && start == UINT32_MAX; ++q)
      for (int k = 0; k < 3; ++k)
        if (next[tri[3 * (size_t)queue[q] + (size_t)k]] != UINT32_MAX) {
          start = tri[3 * (size_t)queue[q] + (size_t)k];
          break;
        }
    uint32_t v = start;
    do {
      mc->loop[m++] = v;
      v = next[v];
    } while (v != UINT32_MAX && v != start && m <= n_boundary);
    ok = v == start && m == n_boundary;
  } else {
    ok = 0;
  }
  *m_out = m;
  return ok;
}

/* 3a. straight stretches dropped: corners within line_eps of the segment of their neighbours */
static void drop_straight_corners(merge_ctx *mc, size_t *m_io) {
  const double *pos = mc->pos;
  uint32_t *loop = mc->loop;
  size_t m = *m_io;
  for (int changed = 1; changed && m >= 3;) {
    changed = 0;
    for (size_t i = 0; i < m && m >= 3; ++i) {
      const double *a = pos + 3 * (size_t)loop[(i + m - 1) % m], *b = pos + 3 * (size_t)loop[i], *c = pos + 3 * (size_t)loop[(i + 1) % m];
      double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      double x[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2], ab[0] * ac[1] - ab[1] * ac[0]};
      double l2 = ac[0] * ac[0] + ac[1] * ac[1] + ac[2] * ac[2];
      double along = ab[0] * ac[0] + ab[1] * ac[1] + ab[2] * ac[2];
      /* b within line_eps of the segment a-c, between its ends */
      if (l2 > 0 && sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) <= mc->line_eps * sqrt(l2) && along > 0 && along < l2) {
        memmove(loop + i, loop + i + 1, (m - i - 1) * sizeof *loop);
        --m, --i, changed = 1;
      }
    }
  }
  *m_io = m;
}

/* 3b. ears in the plane of normal n0 for the loop of m corners: the triangles made (into
 * ear_out), SIZE_MAX when no fewer than np */
static size_t ears_in_plane(merge_ctx *mc, const double *n0, size_t m, size_t np) {
  /* the plane's axes: u any unit vector across n0, w = n0 x u (the loop turns counter-clockwise) */
  double u[3], w[3];
  if (fabs(n0[0]) < 0.6) u[0] = 0, u[1] = n0[2], u[2] = -n0[1];
  else u[0] = -n0[2], u[1] = 0, u[2] = n0[0];
  double lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int r = 0; r < 3; ++r) u[r] /= lu;
  w[0] = n0[1] * u[2] - n0[2] * u[1], w[1] = n0[2] * u[0] - n0[0] * u[2], w[2] = n0[0] * u[1] - n0[1] * u[0];
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  double *xy = mc->xy;
  for (size_t i = 0; i < m; ++i) {
    const double *p = mc->pos + 3 * (size_t)mc->loop[i];
    memcpy(mc->p3 + 3 * i, p, 3 * sizeof(double));
    xy[2 * i] = p[0] * u[0] + p[1] * u[1] + p[2] * u[2], xy[2 * i + 1] = p[0] * w[0] + p[1] * w[1] + p[2] * w[2];
    for (int r = 0; r < 2; ++r) lo[r] = fmin(lo[r], xy[2 * i + r]), hi[r] = fmax(hi[r], xy[2 * i + r]);
  }
  double size = fmax(hi[0] - lo[0], hi[1] - lo[1]);
  size_t made = ears(xy, mc->p3, n0, m, 1e-12 * size * size, mc->idx, mc->ear_out); /* "flat": rounding of the cross product */
  if (made != SIZE_MAX && made >= np) made = SIZE_MAX;
  return made;
}

/* The patch of the seed (np triangles in queue) re-meshed from its outline: the triangles made
 * (loop corners in ear_out), SIZE_MAX when it stays as it is. */
static size_t remesh_patch(merge_ctx *mc, size_t seed, size_t np) {
  size_t m = 0, made = SIZE_MAX;
  int ok = trace_outline(mc, seed, np, &m);
  /* 3. straight stretches dropped, then ears in the plane */
  if (ok) drop_straight_corners(mc, &m);
  if (ok && m >= 3 && m - 2 < np) made = ears_in_plane(mc, mc->normals + 3 * seed, m, np);
  for (size_t q = 0; q < np; ++q) /* clear the outline marks */
    for (int k = 0; k < 3; ++k) mc->next[mc->tri[3 * (size_t)mc->queue[q] + (size_t)k]] = UINT32_MAX;
  return made;
}

size_t tsr_planar_merge(const double *pos, size_t n_vertices, const uint32_t *tri, const uint32_t *src, size_t n,
                        double plane_eps, double line_eps, uint32_t *out_tri, uint32_t *out_src) {
  merge_ctx mc = {.pos = pos, .tri = tri, .n = n, .plane_eps = plane_eps, .line_eps = line_eps};
  mc.e = tsr_alloc_array(3 * n + 1, sizeof *mc.e);
  mc.patch = tsr_alloc_array(n + 1, sizeof(uint32_t)), mc.queue = tsr_alloc_array(n + 1, sizeof(uint32_t));
  mc.next = tsr_alloc_array(n_vertices + 1, sizeof(uint32_t)), mc.loop = tsr_alloc_array(3 * n + 1, sizeof(uint32_t));
  mc.ear_out = tsr_alloc_array(9 * n + 3, sizeof(uint32_t));
  mc.first = tsr_calloc_array(n + 2, sizeof(size_t)), mc.idx = tsr_alloc_array(3 * n + 1, sizeof(size_t));
  mc.adj = tsr_alloc_array(6 * n + 1, sizeof(uint32_t));
  mc.normals = tsr_alloc_array(3 * n + 3, sizeof(double)), mc.xy = tsr_alloc_array(6 * n + 2, sizeof(double));
  mc.p3 = tsr_alloc_array(9 * n + 3, sizeof(double));
  size_t count = SIZE_MAX;
  if (!mc.e || !mc.patch || !mc.queue || !mc.next || !mc.loop || !mc.ear_out || !mc.first || !mc.idx || !mc.adj ||
      !mc.normals || !mc.xy || !mc.p3)
    goto done;
  for (size_t v = 0; v < n_vertices; ++v) mc.next[v] = UINT32_MAX;
  edge_neighbours(&mc);
  for (size_t t = 0; t < n; ++t) mc.patch[t] = UINT32_MAX;
  count = 0;
  for (size_t seed = 0; seed < n; ++seed) {
    if (mc.patch[seed] != UINT32_MAX) continue;
    /* 1. the patch of the seed */
    size_t np = grow_patch(&mc, seed), made = SIZE_MAX;
    /* 2. the outline; 3. straight stretches dropped, then ears in the plane */
    if (np >= 2) made = remesh_patch(&mc, seed, np);
    if (made != SIZE_MAX) {
      for (size_t i = 0; i < made; ++i, ++count) {
        for (int k = 0; k < 3; ++k) out_tri[3 * count + (size_t)k] = mc.loop[mc.ear_out[3 * i + (size_t)k]];
        out_src[count] = src[seed];
      }
    } else {
      for (size_t q = 0; q < np; ++q, ++count) {
        memcpy(out_tri + 3 * count, tri + 3 * (size_t)mc.queue[q], 3 * sizeof(uint32_t));
        out_src[count] = src[mc.queue[q]];
      }
    }
  }
done:
  free(mc.e), free(mc.patch), free(mc.queue), free(mc.next), free(mc.loop), free(mc.ear_out), free(mc.first), free(mc.idx),
      free(mc.adj), free(mc.normals), free(mc.xy), free(mc.p3);
  return count;
}
