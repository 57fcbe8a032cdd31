/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Vertex welding with an exact spatial hash (thesis ch. 2 uses a k-d tree for the same job;
 * a hash of grid cells is exact and faster for a fixed radius).
 *
 * 1. Bitwise-equal positions are merged: the vertices are partitioned by their hash into
 *    cache-sized buckets, each merged with a small hash table (see merge_exact); every
 *    group's representative is its first vertex whatever the thread count.
 * 2. With a tolerance h > 0 the remaining unique positions go into a uniform grid of cell
 *    size c >= 32h (larger when the scene spans more than 2^20 cells per axis), sorted by
 *    cell. The cells that the box [p-h, p+h] touches (1 to 8 of them) are searched for points
 *    within h; such pairs are joined by union-find. The point's own cell is the run of
 *    points around it in cell order; only the others are looked up (by bisection in the
 *    sorted points), which with c = 32h is needed for a sixth of the points (the box stays
 *    inside its own cell with probability (1 - 2h/c)^3 = 0.82), where c = 8h needed a hashed
 *    look-up, a cache miss, for about two cells per point. Components are the transitive
 *    closure of "closer than h", which does not depend on the order pairs are found in.
 * 3. Ids in order of each group's first vertex, read through a rank bitmap of the
 *    representatives (n/8 bytes, in cache) rather than an n-entry table. */
#include <math.h>
#include <omp.h>
#include <string.h>

#include "util.h"
#include "weld.h"

static inline uint64_t mix64(uint64_t z) {
  z ^= z >> 33;
  z *= 0xff51afd7ed558ccdull;
  z ^= z >> 33;
  z *= 0xc4ceb9fe1a85ec53ull;
  z ^= z >> 33;
  return z;
}

static inline uint64_t bits_of(double x) {
  if (x == 0.0) x = 0.0; /* -0.0 and +0.0 are the same point */
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

static inline uint64_t hash_position(const double *p) {
  return mix64(bits_of(p[0]) ^ mix64(bits_of(p[1]) ^ mix64(bits_of(p[2]) + 0x9e3779b97f4a7c15ull)));
}

/* One vertex as the exact merge reads it: its position's bits (so that equality is integer
 * equality), its index and the low half of its hash (to skip most comparisons). */
typedef struct {
  uint64_t bits[3];
  uint32_t id, tag;
} exact_record;

/* exact_rep[v] = first vertex with bitwise the same position.
 *
 * In a shuffled soup the copies of a position lie anywhere in the array, so a hash table over
 * all vertices costs two cache (and TLB) misses per vertex. Instead the vertices are
 * partitioned by the top bits of their hash into buckets of about 8192, copied bucket by
 * bucket into one buffer (a sequential read and a few thousand sequential write streams),
 * and each bucket is merged with a small table that stays in the cache. The copy is stable
 * (slices of the vertex range are laid out in order), so each bucket lists its vertices in
 * index order and the first one met is a group's representative whatever the thread count.
 * To bound the buffer, the buckets are processed in rounds of at most max(8 n, 64 MiB) bytes. */
static int merge_exact(const double *pos, size_t n, int threads, uint32_t *exact_rep) {
  int bucket_bits = 0;
  while (bucket_bits < 16 && ((size_t)8192 << bucket_bits) < n) ++bucket_bits;
  const size_t nb = (size_t)1 << bucket_bits;
  const size_t budget = n * 8 > ((size_t)64 << 20) ? n * 8 : ((size_t)64 << 20);
  size_t rounds = 1;
  while (rounds < nb && n / rounds * sizeof(exact_record) > budget) rounds <<= 1;
  const size_t per_round = nb / rounds;
  const int slices = threads;
  uint16_t *bucket = tsr_alloc_array(n, sizeof(uint16_t));
  size_t *offset = tsr_calloc_array((size_t)slices * nb, sizeof(size_t)); /* [slice][bucket] */
  size_t *start = tsr_alloc_array(per_round + 1, sizeof(size_t));
  size_t max_round = 0;
  exact_record *rec = NULL;
  int oom = !bucket || !offset || !start;
  if (!oom) {
    #pragma omp parallel for num_threads(threads) schedule(static, 1)
    for (int s = 0; s < slices; ++s) {
      size_t *count = offset + (size_t)s * nb;
      for (size_t v = n * (size_t)s / (size_t)slices; v < n * (size_t)(s + 1) / (size_t)slices; ++v) {
        uint64_t h = hash_position(pos + 3 * v);
        uint16_t b = bucket_bits ? (uint16_t)(h >> (64 - bucket_bits)) : 0;
        bucket[v] = b;
        count[b]++;
      }
    }
    for (size_t r = 0; r < rounds; ++r) {
      size_t sum = 0;
      for (size_t b = r * per_round; b < (r + 1) * per_round; ++b)
        for (int s = 0; s < slices; ++s) sum += offset[(size_t)s * nb + b];
      if (sum > max_round) max_round = sum;
    }
    rec = tsr_alloc_array(max_round ? max_round : 1, sizeof *rec);
    oom = !rec;
  }
  for (size_t r = 0; r < rounds && !oom; ++r) {
    const size_t b0 = r * per_round;
    /* counts -> write positions: bucket by bucket, slices in order within a bucket */
    size_t sum = 0;
    for (size_t b = b0; b < b0 + per_round; ++b) {
      start[b - b0] = sum;
      for (int s = 0; s < slices; ++s) {
        size_t c = offset[(size_t)s * nb + b];
        offset[(size_t)s * nb + b] = sum;
        sum += c;
      }
    }
    start[per_round] = sum;
    #pragma omp parallel for num_threads(threads) schedule(static, 1)
    for (int s = 0; s < slices; ++s) {
      size_t *at = offset + (size_t)s * nb;
      for (size_t v = n * (size_t)s / (size_t)slices; v < n * (size_t)(s + 1) / (size_t)slices; ++v) {
        size_t b = bucket[v];
        if (b - b0 >= per_round) continue; /* another round's bucket (unsigned wrap below b0) */
        exact_record *e = &rec[at[b]++];
        const double *p = pos + 3 * v;
        e->bits[0] = bits_of(p[0]), e->bits[1] = bits_of(p[1]), e->bits[2] = bits_of(p[2]);
        e->id = (uint32_t)v;
        e->tag = (uint32_t)hash_position(p); /* again: keeping pass 1's hashes would cost 8 B a vertex */
      }
    }
    #pragma omp parallel num_threads(threads) reduction(| : oom)
    {
      uint32_t *table = NULL;
      size_t cap = 0;
      #pragma omp for schedule(dynamic, 16)
      for (size_t b = 0; b < per_round; ++b) {
        size_t first = start[b], m = start[b + 1] - first;
        if (m == 0 || oom) continue;
        size_t slots = 16;
        while (slots < 2 * m) slots <<= 1;
        if (tsr_grow((void **)&table, &cap, slots, sizeof *table)) {
          oom = 1;
          continue;
        }
        memset(table, 0, slots * sizeof *table); /* entries: index in the bucket + 1; 0 = empty */
        const exact_record *bk = rec + first;
        for (size_t i = 0; i < m; ++i) {
          const exact_record *e = &bk[i];
          size_t slot = e->tag & (slots - 1);
          for (;;) {
            uint32_t t = table[slot];
            if (t == 0) {
              table[slot] = (uint32_t)i + 1;
              exact_rep[e->id] = e->id;
              break;
            }
            const exact_record *q = &bk[t - 1];
            if (q->tag == e->tag && q->bits[0] == e->bits[0] && q->bits[1] == e->bits[1] && q->bits[2] == e->bits[2]) {
              exact_rep[e->id] = q->id;
              break;
            }
            slot = (slot + 1) & (slots - 1);
          }
        }
      }
      free(table);
    }
  }
  free(bucket), free(offset), free(start), free(rec);
  return oom ? -1 : 0;
}

typedef struct {
  uint64_t key;
  uint32_t id;
} keyed_point;

/* LSD radix sort on the low `bits` bits of key, 11 bits per pass: 2048 output streams stay
 * within the caches and the TLB, where 65536 did not. */
static int radix_sort(keyed_point *a, size_t n, int bits) {
  enum { DIGIT = 11, BUCKETS = 1 << DIGIT };
  keyed_point *tmp = tsr_alloc_array(n, sizeof *tmp);
  size_t *count = tsr_alloc_array(BUCKETS, sizeof(size_t));
  if (!tmp || !count) {
    free(tmp), free(count);
    return -1;
  }
  keyed_point *src = a, *dst = tmp;
  for (int shift = 0; shift < bits; shift += DIGIT) {
    memset(count, 0, BUCKETS * sizeof(size_t));
    for (size_t i = 0; i < n; ++i) count[(src[i].key >> shift) & (BUCKETS - 1)]++;
    size_t sum = 0;
    for (size_t d = 0; d < BUCKETS; ++d) {
      size_t c = count[d];
      count[d] = sum;
      sum += c;
    }
    for (size_t i = 0; i < n; ++i) dst[count[(src[i].key >> shift) & (BUCKETS - 1)]++] = src[i];
    keyed_point *t = src;
    src = dst;
    dst = t;
  }
  if (src != a) memcpy(a, src, n * sizeof *a);
  free(tmp), free(count);
  return 0;
}

typedef struct {
  uint32_t a, b;
} id_pair;

/* Rank of the representatives: bit v of is_rep is set when v is its group's first vertex,
 * and base[w] counts the bits set in the words before w, so a representative's number
 * (its uid, in vertex order) is two look-ups into arrays of n/8 and n/16 bytes that stay in
 * the cache, where an n-entry table of uids did not. */
typedef struct {
  uint64_t *is_rep;
  uint32_t *base;
} rep_rank;

static inline uint32_t rank_of(const rep_rank *r, uint32_t v) {
  uint64_t below = r->is_rep[v >> 6] & ((UINT64_C(1) << (v & 63)) - 1);
  return r->base[v >> 6] + (uint32_t)__builtin_popcountll(below);
}

/* First index in pts (sorted by key) whose key is >= key. */
static size_t lower_bound_key(const keyed_point *pts, size_t n, uint64_t key) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (pts[mid].key < key)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

/* Joins (union-find over uids) the distinct positions closer than tol; see the file comment. */
static int join_close_positions(const double *pos, const uint32_t *rep_of_uid, size_t nu, double tol, int threads,
                                uint32_t *parent) {
  double mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t u = 0; u < nu; ++u)
    for (int k = 0; k < 3; ++k) {
      double x = pos[3 * (size_t)rep_of_uid[u] + k];
      if (x < mn[k]) mn[k] = x;
      if (x > mx[k]) mx[k] = x;
    }
  double extent = fmax(mx[0] - mn[0], fmax(mx[1] - mn[1], mx[2] - mn[2]));
  double cell = fmax(32.0 * tol, extent / (double)(1 << 20));
  /* cells per axis need `axis_bits` bits (at most 21: 2^20 cells across the extent) */
  int axis_bits = 1;
  while (axis_bits < 21 && (double)(1u << axis_bits) <= extent / cell + 1) ++axis_bits;
  const uint64_t max_cell = (1u << axis_bits) - 1;
  keyed_point *pts = tsr_alloc_array(nu, sizeof *pts);
  if (!pts) return -1;
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t u = 0; u < nu; ++u) {
    const double *p = pos + 3 * (size_t)rep_of_uid[u];
    uint64_t c[3];
    for (int k = 0; k < 3; ++k) {
      double f = floor((p[k] - mn[k]) / cell);
      c[k] = f < 0 ? 0 : (f > (double)max_cell ? max_cell : (uint64_t)f);
    }
    pts[u].key = (c[0] << (2 * axis_bits)) | (c[1] << axis_bits) | c[2];
    pts[u].id = (uint32_t)u;
  }
  if (radix_sort(pts, nu, 3 * axis_bits)) {
    free(pts);
    return -1;
  }
  /* positions in cell order: the search then reads each cell's points from one stretch */
  double *spos = tsr_alloc_array(3 * nu, sizeof(double));
  id_pair **pairs = calloc((size_t)threads, sizeof *pairs);
  size_t *npairs = calloc((size_t)threads, sizeof *npairs), *cpairs = calloc((size_t)threads, sizeof *cpairs);
  int oom = !spos || !pairs || !npairs || !cpairs;
  if (!oom) {
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t i = 0; i < nu; ++i) memcpy(spos + 3 * i, pos + 3 * (size_t)rep_of_uid[pts[i].id], 3 * sizeof(double));
    const double tol2 = tol * tol;
    #pragma omp parallel num_threads(threads)
    {
      int me = omp_get_thread_num();
      size_t run_start = 0, run_end = 0; /* the points of pts[i]'s own cell: [run_start, run_end) */
      #pragma omp for schedule(static)
      for (size_t i = 0; i < nu; ++i) {
        uint32_t pu = pts[i].id;
        const uint64_t own = pts[i].key;
        if (i >= run_end || i < run_start) {
          run_start = run_end = i;
          while (run_start > 0 && pts[run_start - 1].key == own) --run_start;
          while (run_end < nu && pts[run_end].key == own) ++run_end;
        }
        const double *p = spos + 3 * i;
        uint64_t lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
          double a = floor((p[k] - tol - mn[k]) / cell), b = floor((p[k] + tol - mn[k]) / cell);
          lo[k] = a < 0 ? 0 : (a > (double)max_cell ? max_cell : (uint64_t)a);
          hi[k] = b < 0 ? 0 : (b > (double)max_cell ? max_cell : (uint64_t)b);
        }
        for (uint64_t cx = lo[0]; cx <= hi[0]; ++cx)
          for (uint64_t cy = lo[1]; cy <= hi[1]; ++cy)
            for (uint64_t cz = lo[2]; cz <= hi[2]; ++cz) {
              uint64_t key = (cx << (2 * axis_bits)) | (cy << axis_bits) | cz;
              /* a neighbour cell (a sixth of the points need one): found by bisection in
               * the sorted points, whose upper levels stay in the cache */
              size_t first = key == own ? run_start : lower_bound_key(pts, nu, key);
              for (size_t j = first; j < nu && pts[j].key == key; ++j) {
                uint32_t qu = pts[j].id;
                if (qu <= pu) continue; /* each unordered pair once */
                const double *q = spos + 3 * j;
                double d2 = tsr_sq(p[0] - q[0]) + tsr_sq(p[1] - q[1]) + tsr_sq(p[2] - q[2]);
                if (d2 <= tol2) {
                  if (tsr_grow((void **)&pairs[me], &cpairs[me], npairs[me] + 1, sizeof(id_pair))) {
                    #pragma omp atomic write
                    oom = 1;
                  } else {
                    pairs[me][npairs[me]++] = (id_pair){pu, qu};
                  }
                }
              }
            }
      }
    }
    for (int t = 0; t < threads && !oom; ++t)
      for (size_t i = 0; i < npairs[t]; ++i) tsr_uf_union(parent, pairs[t][i].a, pairs[t][i].b);
  }
  if (pairs)
    for (int t = 0; t < threads; ++t) free(pairs[t]);
  free(pairs), free(npairs), free(cpairs), free(pts), free(spos);
  return oom ? -1 : 0;
}

tsr_status tsr_weld_vertices(const double *pos, size_t n, double tol, int threads, uint32_t *weld_of_vertex,
                             size_t *n_welded, tsr_error *err) {
  threads = tsr_threads(threads);
  *n_welded = 0;
  if (n == 0) return TSR_OK;
  if (n > UINT32_MAX - 1) return tsr_error_set(err, TSR_ERR_RANGE, "too many vertices to weld (%zu)", n);
  uint32_t *exact_rep = weld_of_vertex; /* reused as scratch, overwritten at the end */
  if (merge_exact(pos, n, threads, exact_rep)) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");

  /* Distinct positions (uids), numbered in vertex order of their representatives. */
  const size_t words = (n + 63) / 64;
  rep_rank rank = {tsr_alloc_array(words, sizeof(uint64_t)), tsr_alloc_array(words + 1, sizeof(uint32_t))};
  uint32_t *parent = NULL, *rep_of_uid = NULL, *label = NULL;
  int oom = !rank.is_rep || !rank.base;
  size_t nu = 0, next = 0;
  if (oom) goto done;
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t w = 0; w < words; ++w) {
    uint64_t bits = 0;
    for (size_t v = 64 * w; v < n && v < 64 * w + 64; ++v) bits |= (uint64_t)(exact_rep[v] == v) << (v & 63);
    rank.is_rep[w] = bits;
  }
  for (size_t w = 0; w < words; ++w) {
    rank.base[w] = (uint32_t)nu;
    nu += (size_t)__builtin_popcountll(rank.is_rep[w]);
  }
  rank.base[words] = (uint32_t)nu;
  parent = tsr_alloc_array(nu, sizeof(uint32_t));
  rep_of_uid = tsr_alloc_array(nu, sizeof(uint32_t));
  if ((oom = !parent || !rep_of_uid)) goto done;
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t w = 0; w < words; ++w) {
    uint32_t u = rank.base[w];
    for (uint64_t bits = rank.is_rep[w]; bits; bits &= bits - 1) rep_of_uid[u++] = (uint32_t)(64 * w + (size_t)__builtin_ctzll(bits));
  }
  for (size_t u = 0; u < nu; ++u) parent[u] = (uint32_t)u;
  if (tol > 0 && nu > 1 && (oom = join_close_positions(pos, rep_of_uid, nu, tol, threads, parent) != 0)) goto done;

  /* Final ids in order of each group's first vertex. Roots are the smallest uid of a group
   * and uids follow vertex order, so numbering the roots in uid order numbers the groups by
   * their first vertex. Each vertex then reads its label through its representative's rank. */
  free(rep_of_uid), rep_of_uid = NULL;
  label = tsr_alloc_array(nu, sizeof(uint32_t));
  if ((oom = !label)) goto done;
  for (size_t u = 0; u < nu; ++u) {
    uint32_t r = tsr_uf_find(parent, (uint32_t)u);
    label[u] = r == u ? (uint32_t)next++ : label[r]; /* r < u: labelled already */
  }
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t v = 0; v < n; ++v) weld_of_vertex[v] = label[rank_of(&rank, exact_rep[v])]; /* same array: read, then overwritten */
  *n_welded = next;
done:
  free(rank.is_rep), free(rank.base), free(parent), free(rep_of_uid), free(label);
  return oom ? tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding") : TSR_OK;
}
