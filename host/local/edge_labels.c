/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Edge labels of the neighbourhood graph and the reduced graph (thesis §8.3.5, Fig. 8.19).
 *
 * Two edges share a label iff the two-tile objects they form are congruent. An edge (a, b)
 * is described by the unordered pair of classes and the pose of b in a canonical frame of a:
 * with M_a, M_b the maps of the class representatives onto the tiles (tessera/instancing.h)
 * and c_a, c_b the centroids, the frames of a are M_a G_a for every G_a of a's representative's
 * group (the representative is invariant under it, Property 4), so the poses of the edge are
 *     R(G_a, G_b) = G_a^T M_a^T M_b G_b,   d(G_a, G_b) = G_a^T M_a^T (c_b − c_a)
 * for all G_a, G_b (and, when both tiles are of one class, the same with a and b swapped).
 * The pose is invariant under any isometry of the whole edge, mirrors included, so congruent
 * two-tile objects — and only those — have a common pose.
 *
 * Rather than hashing a lexicographically smallest quantised pose (which splits equal poses at
 * bin edges), edges are grouped by class pair and sorted by |c_b − c_a| (an invariant); an
 * edge joins the lowest label in the |d| window of the tolerance whose representative pose
 * equals one of its poses within the tolerance, else starts a label. The search over the groups
 * is direct: G_a must bring d onto the representative's d (|A| tests), and then G_b is fixed,
 * G_b = R^T G_a R_rep, looked up among B's elements. Edges are processed in a fixed order, so
 * the labels do not depend on the thread count.
 *
 * Continuous groups (revolution, spherical) and group products above the cap are compared by
 * invariants only — |d|, |u·d| for each axis u, |u_a·u_b| — a necessary condition: such labels
 * may merge different poses, which keeps more edges (never fewer) than the exact labels. */
#include <math.h>
#include <string.h>

#include "tessera/scene.h"
#include "util.h"
#include "vec3.h"

static void apply3t(const double M[9], const double v[3], double w[3]) { /* M^T v */
  for (int r = 0; r < 3; ++r) w[r] = M[r] * v[0] + M[3 + r] * v[1] + M[6 + r] * v[2];
}
static void mul_tn(const double A[9], const double B[9], double C[9]) { /* A^T B */
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
  memcpy(C, T, sizeof T);
}
static void mul_nn(const double A[9], const double B[9], double C[9]) {
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(C, T, sizeof T);
}
static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* the pose of one edge direction at the identity elements, and what the search needs */
typedef struct {
  double R[9];       /* M_a^T M_b */
  double d[3];       /* M_a^T (c_b − c_a) */
  double len;        /* |d| */
  double tol;        /* translation tolerance (absolute) */
  double rot_scale;  /* radius of b: a rotation difference X moves b's points by |X| rot_scale */
  double inv[4];     /* invariants (continuous or capped groups) */
} pose;

typedef struct {
  uint32_t edge;
  uint32_t a, b;     /* oriented so that class(a) <= class(b) */
  uint64_t key;      /* class pair */
  double len;
} edge_item;

static int item_cmp(const void *x, const void *y) {
  const edge_item *p = x, *q = y;
  if (p->key != q->key) return p->key < q->key ? -1 : 1;
  if (p->len != q->len) return p->len < q->len ? -1 : 1;
  return p->edge < q->edge ? -1 : p->edge > q->edge;
}

typedef struct {
  const tsr_tiles *tiles;
  const tsr_instancing *in;
  double pose_tol;
  size_t max_products;
  size_t tests;
} ctx;

static double tile_tolerance(const ctx *c, uint32_t k) { return tsr_tile_tolerance(c->tiles, k, c->in->tolerance, c->in->floor, NULL); }
static double tile_radius(const ctx *c, uint32_t k) {
  const tsr_tile_info *ti = &c->tiles->info[k];
  return 0.5 * tsr_tile_diagonal(ti);
}

static const tsr_symmetry *group_of(const ctx *c, uint32_t k) { return &c->in->class_group[c->in->tiles[k].cls]; }

static int exact_labels(const ctx *c, uint32_t a, uint32_t b) {
  const tsr_symmetry *A = group_of(c, a), *B = group_of(c, b);
  if (A->continuous || B->continuous) return 0;
  size_t na = A->n_elements ? A->n_elements : 1, nb = B->n_elements ? B->n_elements : 1;
  return na * nb <= c->max_products;
}

static void make_pose(const ctx *c, uint32_t a, uint32_t b, pose *p) {
  const tsr_tile_instance *ia = &c->in->tiles[a], *ib = &c->in->tiles[b];
  mul_tn(ia->class_M, ib->class_M, p->R);
  double off[3] = {ib->t[0] - ia->t[0], ib->t[1] - ia->t[1], ib->t[2] - ia->t[2]};
  apply3t(ia->class_M, off, p->d);
  p->len = norm3(off);
  double ra = tile_radius(c, a), rb = tile_radius(c, b);
  /* centroid errors of both tiles, plus the rotation error of M_a (~ tol_a / r_a) acting on d */
  p->tol = c->pose_tol * (tile_tolerance(c, a) + tile_tolerance(c, b)) * (1 + (ra > 0 ? p->len / ra : 0));
  p->rot_scale = rb > 0 ? rb : 1;
  /* invariants: |d|, |u_a·d|, |u_b·d|, |u_a·u_b| (0 for a tile without an axis) */
  const tsr_symmetry *A = group_of(c, a), *B = group_of(c, b);
  double ua[3] = {0, 0, 0}, ub[3] = {0, 0, 0};
  if (A->continuous == 1) apply3(ia->class_M, A->principal_axis, ua);
  if (B->continuous == 1) apply3(ib->class_M, B->principal_axis, ub);
  p->inv[0] = p->len;
  p->inv[1] = fabs(ua[0] * off[0] + ua[1] * off[1] + ua[2] * off[2]);
  p->inv[2] = fabs(ub[0] * off[0] + ub[1] * off[1] + ub[2] * off[2]);
  p->inv[3] = fabs(ua[0] * ub[0] + ua[1] * ub[1] + ua[2] * ub[2]) * (ra + rb);
}

static double mat_dist(const double A[9], const double B[9]) {
  double s = 0;
  for (int k = 0; k < 9; ++k) s += tsr_sq(A[k] - B[k]);
  return sqrt(s);
}

/* Whether some pose of e (over the groups of its tiles) equals the identity pose of r. */
static int poses_match(ctx *c, const pose *e, const pose *r, const tsr_symmetry *A, const tsr_symmetry *B, int exact) {
  double tol = e->tol > r->tol ? e->tol : r->tol;
  if (fabs(e->len - r->len) > tol) return 0;
  if (!exact) {
    for (int k = 1; k < 4; ++k)
      if (fabs(e->inv[k] - r->inv[k]) > tol) return 0;
    return 1;
  }
  size_t na = A->n_elements ? A->n_elements : 1, nb = B->n_elements ? B->n_elements : 1;
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double rot_tol = tol / (e->rot_scale > r->rot_scale ? e->rot_scale : r->rot_scale);
  for (size_t ga = 0; ga < na; ++ga) {
    const double *Ga = A->n_elements ? A->elements[ga].matrix : I;
    double d[3];
    apply3t(Ga, e->d, d);
    ++c->tests;
    if (fabs(d[0] - r->d[0]) > tol || fabs(d[1] - r->d[1]) > tol || fabs(d[2] - r->d[2]) > tol) continue;
    /* G_a^T R_e G_b = R_r  <=>  G_b = R_e^T G_a R_r */
    double want[9], RGa[9];
    mul_tn(e->R, Ga, RGa);      /* R_e^T G_a */
    mul_nn(RGa, r->R, want);    /* R_e^T G_a R_r */
    for (size_t gb = 0; gb < nb; ++gb) {
      const double *Gb = B->n_elements ? B->elements[gb].matrix : I;
      ++c->tests;
      if (mat_dist(Gb, want) <= rot_tol) return 1;
    }
  }
  return 0;
}

void tsr_edge_labels_free(tsr_edge_labels *l) {
  if (!l) return;
  free(l->label);
  free(l->label_count);
  free(l->kept);
  free(l->component);
  memset(l, 0, sizeof *l);
}

static uint32_t find(uint32_t *p, uint32_t x) {
  while (p[x] != x) p[x] = p[p[x]], x = p[x];
  return x;
}

typedef struct {
  uint32_t edge;     /* the representative edge */
  pose fwd;          /* its pose (a in front) */
} label_rep;

tsr_status tsr_edge_labels_compute(const tsr_tiles *tiles, const tsr_instancing *in, const tsr_neighbour_graph *g,
                                   const tsr_edge_label_options *options, tsr_edge_labels *out, tsr_error *err) {
  double t0 = tsr_now();
  memset(out, 0, sizeof *out);
  if (g->n_tiles != tiles->n_tiles || in->n_tiles != tiles->n_tiles || !tiles->info)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "edge labels: graph (%zu tiles), instancing (%zu) and tiles (%zu) differ",
                         g->n_tiles, in->n_tiles, tiles->n_tiles);
  int sigma = options && options->sigma > 0 ? options->sigma : 2;
  ctx c = {tiles, in, options && options->pose_tolerance > 0 ? options->pose_tolerance : 4,
           options && options->max_group_products ? options->max_group_products : 4096, 0};
  size_t ne = g->n_edges, nt = tiles->n_tiles;
  out->n_edges = ne;
  out->label = tsr_alloc_array(ne + 1, sizeof(uint32_t));
  out->kept = tsr_calloc_array(ne + 1, 1);
  out->component = tsr_alloc_array(nt + 1, sizeof(uint32_t));
  edge_item *items = tsr_alloc_array(ne + 1, sizeof *items);
  label_rep *reps = tsr_alloc_array(ne + 1, sizeof *reps);
  uint32_t *parent = tsr_alloc_array(nt + 1, sizeof(uint32_t));
  tsr_status st = TSR_OK;
  if (!out->label || !out->kept || !out->component || !items || !reps || !parent) {
    st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for the labels of %zu edges", ne);
    goto done;
  }
  for (size_t k = 0; k < ne; ++k) {
    uint32_t a = g->edges[k][0], b = g->edges[k][1];
    uint32_t ca = in->tiles[a].cls, cb = in->tiles[b].cls;
    if (ca > cb) {
      uint32_t t = a;
      a = b, b = t;
      t = ca, ca = cb, cb = t;
    }
    items[k].edge = (uint32_t)k, items[k].a = a, items[k].b = b;
    items[k].key = (uint64_t)ca << 32 | cb;
    items[k].len = sqrt(tsr_sq(in->tiles[b].t[0] - in->tiles[a].t[0]) + tsr_sq(in->tiles[b].t[1] - in->tiles[a].t[1]) +
                        tsr_sq(in->tiles[b].t[2] - in->tiles[a].t[2]));
  }
  qsort(items, ne, sizeof *items, item_cmp);
  size_t n_labels = 0;
  for (size_t s = 0; s < ne;) {
    size_t e_end = s;
    while (e_end < ne && items[e_end].key == items[s].key) ++e_end;
    size_t first_label = n_labels; /* labels of this class pair, created in increasing |d| */
    double max_tol = 0;
    for (size_t k = s; k < e_end; ++k) {
      uint32_t a = items[k].a, b = items[k].b;
      int exact = exact_labels(&c, a, b);
      const tsr_symmetry *A = group_of(&c, a), *B = group_of(&c, b);
      pose fwd, rev;
      make_pose(&c, a, b, &fwd);
      int same_class = in->tiles[a].cls == in->tiles[b].cls;
      if (same_class) make_pose(&c, b, a, &rev);
      uint32_t found = UINT32_MAX;
      /* labels with |d_rep| >= |d_e| - (tol_e + max tol): scan back from the newest */
      for (size_t L = n_labels; L-- > first_label;) {
        if (reps[L].fwd.len < fwd.len - (fwd.tol + max_tol)) break;
        if (poses_match(&c, &fwd, &reps[L].fwd, A, B, exact) || (same_class && poses_match(&c, &rev, &reps[L].fwd, B, A, exact)))
          found = (uint32_t)L; /* keep scanning: the lowest matching label wins */
      }
      if (found == UINT32_MAX) {
        found = (uint32_t)n_labels;
        reps[n_labels].edge = items[k].edge;
        reps[n_labels].fwd = fwd;
        if (fwd.tol > max_tol) max_tol = fwd.tol;
        ++n_labels;
      }
      out->label[items[k].edge] = found;
    }
    s = e_end;
  }
  /* renumber labels by their first edge in edge order (a canonical numbering) */
  {
    uint32_t *renum = tsr_alloc_array(n_labels + 1, sizeof(uint32_t));
    out->label_count = tsr_calloc_array(n_labels + 1, sizeof(uint32_t));
    if (!renum || !out->label_count) {
      free(renum);
      st = tsr_error_set(err, TSR_ERR_MEMORY, "out of memory for %zu labels", n_labels);
      goto done;
    }
    memset(renum, 0xff, (n_labels + 1) * sizeof(uint32_t));
    uint32_t next = 0;
    for (size_t k = 0; k < ne; ++k) {
      uint32_t L = out->label[k];
      if (renum[L] == UINT32_MAX) renum[L] = next++;
      out->label[k] = renum[L];
      ++out->label_count[out->label[k]];
    }
    free(renum);
  }
  out->n_labels = n_labels;
  /* the reduced graph and its components */
  for (size_t k = 0; k < nt; ++k) parent[k] = (uint32_t)k;
  for (size_t k = 0; k < ne; ++k) {
    if (out->label_count[out->label[k]] < (uint32_t)sigma) continue;
    out->kept[k] = 1;
    ++out->n_kept;
    uint32_t x = find(parent, g->edges[k][0]), y = find(parent, g->edges[k][1]);
    if (x != y) parent[x > y ? x : y] = x < y ? x : y;
  }
  /* roots are the lowest tiles of their components: number them in tile order */
  for (size_t k = 0; k < nt; ++k) {
    uint32_t r = find(parent, (uint32_t)k);
    out->component[k] = r == k ? (uint32_t)out->n_components++ : out->component[r];
  }
  out->n_pose_tests = c.tests;
done:
  free(items), free(reps), free(parent);
  if (st)
    tsr_edge_labels_free(out);
  else
    out->time_s = tsr_now() - t0;
  return st;
}
