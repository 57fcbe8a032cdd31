/* Vertex welding with an exact spatial hash (thesis ch. 2 uses a k-d tree for the same job;
 * a hash of grid cells is exact and faster for a fixed radius).
 *
 * 1. Bitwise-equal positions are merged with a hash table. The table is partitioned by the
 *    hash's top bits and each thread owns one partition, so every group's representative is
 *    its first vertex whatever the thread count.
 * 2. With a tolerance h > 0 the remaining unique positions go into a uniform grid of cell
 *    size c >= 8h (larger when the scene spans more than 2^20 cells per axis). The cells that
 *    the box [p-h, p+h] touches (1 to 8 of them, about 2 on average for c = 8h) are searched
 *    for points within h; such pairs are joined by union-find. Components are the transitive
 *    closure of "closer than h", which does not depend on the order pairs are found in. */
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

static inline int same_position(const double *a, const double *b) {
  return bits_of(a[0]) == bits_of(b[0]) && bits_of(a[1]) == bits_of(b[1]) && bits_of(a[2]) == bits_of(b[2]);
}

/* One partition's table of distinct positions: entries hold the upper half of the hash as a
 * tag (most probes then need no look at the positions) and the vertex id; empty = ~0. */
typedef struct {
  uint64_t *slots;
  size_t mask, count;
} exact_table;

#define EXACT_EMPTY UINT64_MAX

static int exact_table_grow(exact_table *tb, const double *pos) {
  size_t cap = 2 * (tb->mask + 1);
  uint64_t *slots = tsr_alloc_array(cap, sizeof(uint64_t));
  if (!slots) return -1;
  memset(slots, 0xff, cap * sizeof(uint64_t));
  for (size_t i = 0; i <= tb->mask; ++i) {
    uint64_t e = tb->slots[i];
    if (e == EXACT_EMPTY) continue;
    size_t s = (size_t)hash_position(pos + 3 * (size_t)(uint32_t)e) & (cap - 1);
    while (slots[s] != EXACT_EMPTY) s = (s + 1) & (cap - 1);
    slots[s] = e;
  }
  free(tb->slots);
  tb->slots = slots, tb->mask = cap - 1;
  return 0;
}

/* exact_rep[v] = first vertex with bitwise the same position.
 *
 * The table is partitioned by the hash's top bits and each thread owns one partition and
 * visits its vertices in index order, so every group's representative is its first vertex
 * whatever the thread count. In a shuffled soup every probe is a cache miss (the table and
 * the positions are far larger than the caches), so probes are issued AHEAD vertices early as
 * prefetches and the table starts at the size of a soup's distinct positions (about a sixth
 * of its corners), growing when half full. */
static int merge_exact(const double *pos, size_t n, int threads, uint32_t *exact_rep) {
  enum { RING = 32, AHEAD = 16 };
  int parts = 1;
  while (parts < threads && parts < 64) parts <<= 1;
  const int shift = 64 - __builtin_ctz((unsigned)parts); /* only used when parts > 1 */
  int oom = 0;
  /* every vertex hashed once (each partition scans all of them); without the memory for
   * that, each partition hashes them again */
  uint64_t *hashes = parts > 1 ? tsr_alloc_array(n, sizeof(uint64_t)) : NULL;
  if (hashes) {
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t v = 0; v < n; ++v) hashes[v] = hash_position(pos + 3 * v);
  }
  #pragma omp parallel for num_threads(parts) schedule(static, 1) reduction(| : oom)
  for (int part = 0; part < parts; ++part) {
    exact_table tb = {0};
    size_t cap = 16;
    while (cap < n / (size_t)parts / 3) cap <<= 1;
    tb.slots = tsr_alloc_array(cap, sizeof(uint64_t));
    if (!tb.slots) {
      oom = 1;
      continue;
    }
    memset(tb.slots, 0xff, cap * sizeof(uint64_t));
    tb.mask = cap - 1;
    struct {
      uint32_t v;
      uint64_t h;
    } ring[RING];
    size_t head = 0, tail = 0;
    for (size_t v = 0; v <= n && !oom; ++v) {
      if (v < n) {
        uint64_t h = hashes ? hashes[v] : hash_position(pos + 3 * v);
        if (parts > 1 && (int)(h >> shift) != part) continue;
        __builtin_prefetch(&tb.slots[(size_t)h & tb.mask]);
        ring[tail % RING].v = (uint32_t)v, ring[tail % RING].h = h;
        ++tail;
        if (tail - head > AHEAD / 2) { /* half-way: the slot is cached now, fetch its position */
          size_t m = tail - 1 - AHEAD / 2;
          uint64_t e = tb.slots[(size_t)ring[m % RING].h & tb.mask];
          if (e != EXACT_EMPTY && (uint32_t)(e >> 32) == (uint32_t)(ring[m % RING].h >> 32))
            __builtin_prefetch(pos + 3 * (size_t)(uint32_t)e);
        }
        if (tail - head <= AHEAD) continue;
      }
      /* process the oldest pending vertex; at v == n drain the ring */
      while (head < tail && !oom) {
        uint32_t u = ring[head % RING].v;
        uint64_t h = ring[head % RING].h;
        ++head;
        const double *p = pos + 3 * (size_t)u;
        uint32_t tag = (uint32_t)(h >> 32);
        size_t slot = (size_t)h & tb.mask;
        for (;;) {
          uint64_t e = tb.slots[slot];
          if (e == EXACT_EMPTY) {
            tb.slots[slot] = (uint64_t)tag << 32 | u;
            exact_rep[u] = u;
            if (2 * ++tb.count > tb.mask + 1 && exact_table_grow(&tb, pos)) oom = 1;
            break;
          }
          if ((uint32_t)(e >> 32) == tag && same_position(pos + 3 * (size_t)(uint32_t)e, p)) {
            exact_rep[u] = (uint32_t)e;
            break;
          }
          slot = (slot + 1) & tb.mask;
        }
        if (v < n) break;
      }
    }
    free(tb.slots);
  }
  free(hashes);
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

tsr_status tsr_weld_vertices(const double *pos, size_t n, double tol, int threads, uint32_t *weld_of_vertex,
                             size_t *n_welded, tsr_error *err) {
  threads = tsr_threads(threads);
  *n_welded = 0;
  if (n == 0) return TSR_OK;
  if (n > UINT32_MAX - 1) return tsr_error_set(err, TSR_ERR_RANGE, "too many vertices to weld (%zu)", n);
  uint32_t *exact_rep = weld_of_vertex; /* reused as scratch, overwritten at the end */
  if (merge_exact(pos, n, threads, exact_rep)) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");

  /* Unique positions, numbered in vertex order. */
  uint32_t *uid_of_vertex = tsr_alloc_array(n, sizeof(uint32_t));
  enum { UID_CHUNKS = 256 };
  size_t chunk_base[UID_CHUNKS + 1] = {0};
  const size_t chunk_len = (n + UID_CHUNKS - 1) / UID_CHUNKS;
  if (!uid_of_vertex) return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
  /* uids (distinct positions) in vertex order, in parallel: count each chunk's first
   * occurrences, then number them from the chunk's offset */
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t c = 0; c < UID_CHUNKS; ++c) {
    size_t count = 0;
    for (size_t v = c * chunk_len; v < n && v < (c + 1) * chunk_len; ++v) count += exact_rep[v] == v;
    chunk_base[c + 1] = count;
  }
  for (size_t c = 0; c < UID_CHUNKS; ++c) chunk_base[c + 1] += chunk_base[c];
  size_t nu = chunk_base[UID_CHUNKS];
  uint32_t *parent = tsr_alloc_array(nu, sizeof(uint32_t));
  uint32_t *rep_of_uid = tsr_alloc_array(nu, sizeof(uint32_t));
  if (!parent || !rep_of_uid) {
    free(uid_of_vertex), free(parent), free(rep_of_uid);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
  }
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t c = 0; c < UID_CHUNKS; ++c) {
    size_t u = chunk_base[c];
    for (size_t v = c * chunk_len; v < n && v < (c + 1) * chunk_len; ++v)
      if (exact_rep[v] == v) rep_of_uid[u++] = (uint32_t)v;
  }
  for (size_t u = 0; u < nu; ++u) parent[u] = (uint32_t)u;

  if (tol > 0 && nu > 1) {
    double mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t u = 0; u < nu; ++u)
      for (int k = 0; k < 3; ++k) {
        double x = pos[3 * (size_t)rep_of_uid[u] + k];
        if (x < mn[k]) mn[k] = x;
        if (x > mx[k]) mx[k] = x;
      }
    double extent = fmax(mx[0] - mn[0], fmax(mx[1] - mn[1], mx[2] - mn[2]));
    double cell = fmax(8.0 * tol, extent / (double)(1 << 20));
    /* cells per axis need `axis_bits` bits (at most 21: 2^20 cells across the extent) */
    int axis_bits = 1;
    while (axis_bits < 21 && (double)(1u << axis_bits) <= extent / cell + 1) ++axis_bits;
    const uint64_t max_cell = (1u << axis_bits) - 1;
    keyed_point *pts = tsr_alloc_array(nu, sizeof *pts);
    if (!pts) {
      free(uid_of_vertex), free(parent), free(rep_of_uid);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
    }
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
      free(pts), free(uid_of_vertex), free(parent), free(rep_of_uid);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
    }
    /* cell key -> first index in pts (open addressing; keys are never ~0) */
    size_t cap = 16;
    while (cap < 2 * nu) cap <<= 1;
    uint64_t *cell_keys = tsr_alloc_array(cap, sizeof(uint64_t));
    uint32_t *cell_start = tsr_alloc_array(cap, sizeof(uint32_t));
    if (!cell_keys || !cell_start) {
      free(cell_keys), free(cell_start), free(pts), free(uid_of_vertex), free(parent), free(rep_of_uid);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
    }
    memset(cell_keys, 0xff, cap * sizeof(uint64_t));
    /* each cell is inserted once, by whoever meets its first point: claim a slot by CAS */
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t i = 0; i < nu; ++i) {
      if (i > 0 && pts[i].key == pts[i - 1].key) continue;
      size_t s = (size_t)mix64(pts[i].key) & (cap - 1);
      for (;;) {
        uint64_t expected = UINT64_MAX;
        if (__atomic_compare_exchange_n(&cell_keys[s], &expected, pts[i].key, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) break;
        s = (s + 1) & (cap - 1);
      }
      cell_start[s] = (uint32_t)i; /* read only after the parallel region */
    }
    /* positions in cell order: the search then reads each cell's points from one stretch */
    double *spos = tsr_alloc_array(3 * nu, sizeof(double));
    if (!spos) {
      free(cell_keys), free(cell_start), free(pts), free(uid_of_vertex), free(parent), free(rep_of_uid);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
    }
    #pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t i = 0; i < nu; ++i) memcpy(spos + 3 * i, pos + 3 * (size_t)rep_of_uid[pts[i].id], 3 * sizeof(double));
    const double tol2 = tol * tol;
    id_pair **pairs = calloc((size_t)threads, sizeof *pairs);
    size_t *npairs = calloc((size_t)threads, sizeof *npairs), *cpairs = calloc((size_t)threads, sizeof *cpairs);
    int oom = !pairs || !npairs || !cpairs;
    if (!oom) {
      #pragma omp parallel num_threads(threads)
      {
        int me = omp_get_thread_num();
        #pragma omp for schedule(static)
        for (size_t i = 0; i < nu; ++i) {
          uint32_t pu = pts[i].id;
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
                size_t s = (size_t)mix64(key) & (cap - 1);
                while (cell_keys[s] != UINT64_MAX && cell_keys[s] != key) s = (s + 1) & (cap - 1);
                if (cell_keys[s] == UINT64_MAX) continue;
                for (size_t j = cell_start[s]; j < nu && pts[j].key == key; ++j) {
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
    free(pairs), free(npairs), free(cpairs), free(cell_keys), free(cell_start), free(pts), free(spos);
    if (oom) {
      free(uid_of_vertex), free(parent), free(rep_of_uid);
      return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
    }
  }

  /* Final ids in order of each group's first vertex. Roots are the smallest uid of a group
   * and uids follow vertex order, so numbering the roots in uid order numbers the groups by
   * their first vertex. Each vertex then reads its label through its exact representative:
   * one gather over the vertices (the uid of a repeat is never stored). */
  uint32_t *label = tsr_alloc_array(nu, sizeof(uint32_t));
  if (!label) {
    free(uid_of_vertex), free(parent), free(rep_of_uid);
    return tsr_error_set(err, TSR_ERR_MEMORY, "out of memory while welding");
  }
  size_t next = 0;
  for (size_t u = 0; u < nu; ++u) {
    uint32_t r = tsr_uf_find(parent, (uint32_t)u);
    label[u] = r == u ? (uint32_t)next++ : label[r]; /* r < u: labelled already */
  }
  uint32_t *label_of_rep = uid_of_vertex; /* only representatives' entries are written and read */
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t u = 0; u < nu; ++u) label_of_rep[rep_of_uid[u]] = label[u];
  #pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t v = 0; v < n; ++v) weld_of_vertex[v] = label_of_rep[exact_rep[v]]; /* same array: read, then overwritten */
  free(label);
  *n_welded = next;
  free(uid_of_vertex), free(parent), free(rep_of_uid);
  return TSR_OK;
}
