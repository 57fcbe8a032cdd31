/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Maximum (weighted) independent sets: exact through Cliquer on the complement of each
 * connected component, greedy by minimum (weighted) degree beyond (thesis §8.2.1 and §9.3.1;
 * Östergård 2002, "A fast algorithm for the maximum clique problem", as implemented by
 * Niskanen & Östergård's Cliquer; the greedy of Kako, Ono, Hirata & Halldórsson 2005 and Sakai,
 * Togasaki & Yamazaki 2003). The contract is in include/tessera/independent_set.h.
 *
 * Cliquer's budget. Cliquer has no way to stop a search from the outside that works: its
 * time_function is called only between the iterations of its outermost loop (one iteration
 * alone ran for more than 9 minutes on a 500-vertex unit-disk component in bench_independent_set), and
 * returning FALSE from it makes Cliquer 1.21's weighted search free its current clique twice
 * (an assertion aborts the process; checked with the Debian package). So a watchdog thread,
 * armed with each component's deadline, empties every edge set of the (private) complement
 * graph when the deadline passes: every open recursion level then sees no neighbours and
 * returns at once, and the remaining outer iterations are trivial. Edges are only ever
 * removed, so any clique Cliquer still reports is a clique of the original complement (the best
 * found before the stop, or a single vertex); the set is checked against the graph anyway. The
 * watchdog's stores race with Cliquer's loads of the same words: they are whole aligned words
 * (indivisible on the machines tessera targets), and seeing an edge vanish early or late only
 * changes how much of the search is done, never the validity of what is returned. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tessera/independent_set.h"
#include "util.h"

#include <cliquer/cliquer.h>

struct tsr_mis_graph {
  uint32_t n;
  size_t m;          /* distinct edges */
  size_t *offsets;   /* n + 1 */
  uint32_t *adj;     /* 2 m neighbour indices, increasing per vertex */
  double *weights;   /* n, or NULL (unit weights) */
};

static double vertex_weight(const tsr_mis_graph *g, uint32_t v) { return g->weights ? g->weights[v] : 1.0; }

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

tsr_status tsr_mis_graph_create(size_t vertex_count, const uint32_t *edges, size_t edge_count,
                                const double *weights, tsr_mis_graph **out, tsr_error *err) {
  if (!out) return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: no output graph pointer");
  *out = NULL;
  if (vertex_count >= UINT32_MAX)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: %zu vertices (at most %u)", vertex_count,
                         (unsigned)(UINT32_MAX - 1));
  if (edge_count > 0 && !edges)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: %zu edges but no edge array", edge_count);
  if (edge_count > SIZE_MAX / 4)
    return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: %zu edges overflow the adjacency", edge_count);
  for (size_t k = 0; k < edge_count; ++k) {
    uint32_t a = edges[2 * k], b = edges[2 * k + 1];
    if (a >= vertex_count || b >= vertex_count)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: edge %zu (%u, %u) has an endpoint >= %zu vertices",
                           k, (unsigned)a, (unsigned)b, vertex_count);
    if (a == b)
      return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: edge %zu is a self-loop on vertex %u", k,
                           (unsigned)a);
  }
  if (weights)
    for (size_t v = 0; v < vertex_count; ++v)
      if (!isfinite(weights[v]) || !(weights[v] > 0))
        return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: weight %g of vertex %zu is not finite and > 0",
                             weights[v], v);

  tsr_mis_graph *g = calloc(1, sizeof *g);
  if (!g) return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: out of memory for the graph");
  g->n = (uint32_t)vertex_count;
  g->offsets = calloc(vertex_count + 1, sizeof *g->offsets);
  g->adj = edge_count ? malloc(2 * edge_count * sizeof *g->adj) : NULL;
  g->weights = weights && vertex_count ? malloc(vertex_count * sizeof *g->weights) : NULL;
  size_t *fill = calloc(vertex_count + 1, sizeof *fill);
  if (!g->offsets || (edge_count && !g->adj) || (weights && vertex_count && !g->weights) || !fill) {
    free(fill);
    tsr_mis_graph_destroy(g);
    return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: out of memory for %zu vertices, %zu edges",
                         vertex_count, edge_count);
  }
  if (g->weights) memcpy(g->weights, weights, vertex_count * sizeof *g->weights);
  for (size_t k = 0; k < 2 * edge_count; ++k) g->offsets[edges[k] + 1]++;
  for (size_t v = 0; v < vertex_count; ++v) g->offsets[v + 1] += g->offsets[v];
  for (size_t k = 0; k < edge_count; ++k) {
    uint32_t a = edges[2 * k], b = edges[2 * k + 1];
    g->adj[g->offsets[a] + fill[a]++] = b;
    g->adj[g->offsets[b] + fill[b]++] = a;
  }
  /* sort each list, drop repeated edges, compact in place */
  size_t write = 0;
  for (size_t v = 0; v < vertex_count; ++v) {
    size_t begin = g->offsets[v], end = g->offsets[v + 1];
    if (end - begin > 1) qsort(g->adj + begin, end - begin, sizeof *g->adj, cmp_u32);
    g->offsets[v] = write;
    for (size_t k = begin; k < end; ++k)
      if (k == begin || g->adj[k] != g->adj[k - 1]) g->adj[write++] = g->adj[k];
  }
  g->offsets[vertex_count] = write;
  g->m = write / 2;
  free(fill);
  *out = g;
  return TSR_OK;
}

void tsr_mis_graph_destroy(tsr_mis_graph *g) {
  if (!g) return;
  free(g->offsets);
  free(g->adj);
  free(g->weights);
  free(g);
}

size_t tsr_mis_graph_vertex_count(const tsr_mis_graph *g) { return g ? g->n : 0; }
size_t tsr_mis_graph_edge_count(const tsr_mis_graph *g) { return g ? g->m : 0; }
int tsr_mis_graph_is_weighted(const tsr_mis_graph *g) { return g && g->weights; }

int tsr_mis_graph_adjacent(const tsr_mis_graph *g, uint32_t u, uint32_t v) {
  if (!g || u >= g->n || v >= g->n) return 0;
  const uint32_t *lo = g->adj + g->offsets[u], *hi = g->adj + g->offsets[u + 1];
  while (lo < hi) {
    const uint32_t *mid = lo + (hi - lo) / 2;
    if (*mid == v) return 1;
    if (*mid < v) lo = mid + 1;
    else hi = mid;
  }
  return 0;
}

void tsr_mis_options_default(tsr_mis_options *o) {
  if (!o) return;
  o->exact_max_vertices = TSR_MIS_DEFAULT_EXACT_MAX_VERTICES;
  o->exact_time_budget_s = TSR_MIS_DEFAULT_EXACT_TIME_BUDGET_S;
  o->greedy_rule = TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE;
}

void tsr_mis_result_free(tsr_mis_result *r) {
  if (!r) return;
  free(r->vertices);
  memset(r, 0, sizeof *r);
}

/* ---- greedy: an indexed binary min-heap of (key, index) ------------------------------ */

typedef struct greedy_heap {
  uint32_t *heap;  /* vertex at each heap slot */
  uint32_t *slot;  /* heap slot of each vertex, UINT32_MAX once out */
  double *key;
  uint32_t size;
} greedy_heap;

static int heap_before(const greedy_heap *h, uint32_t a, uint32_t b) {
  if (h->key[a] != h->key[b]) return h->key[a] < h->key[b];
  return a < b; /* ties: lowest index first */
}

static void heap_place(greedy_heap *h, uint32_t pos, uint32_t v) {
  h->heap[pos] = v;
  h->slot[v] = pos;
}

static void heap_up(greedy_heap *h, uint32_t pos) {
  uint32_t v = h->heap[pos];
  while (pos > 0) {
    uint32_t parent = (pos - 1) / 2;
    if (!heap_before(h, v, h->heap[parent])) break;
    heap_place(h, pos, h->heap[parent]);
    pos = parent;
  }
  heap_place(h, pos, v);
}

static void heap_down(greedy_heap *h, uint32_t pos) {
  uint32_t v = h->heap[pos];
  for (;;) {
    uint32_t child = 2 * pos + 1;
    if (child >= h->size) break;
    if (child + 1 < h->size && heap_before(h, h->heap[child + 1], h->heap[child])) child++;
    if (!heap_before(h, h->heap[child], v)) break;
    heap_place(h, pos, h->heap[child]);
    pos = child;
  }
  heap_place(h, pos, v);
}

static void heap_remove(greedy_heap *h, uint32_t v) {
  uint32_t pos = h->slot[v];
  if (pos == UINT32_MAX) return;
  h->slot[v] = UINT32_MAX;
  uint32_t last = h->heap[--h->size];
  if (pos == h->size) return;
  heap_place(h, pos, last);
  heap_up(h, pos);
  heap_down(h, h->slot[last]);
}

/* The key to minimise: d_w(v) = w(N(v)) / w(v) (Definition 24) or (deg(v) + 1) / w(v), the
 * inverse of GWMIN's w(v) / (deg(v) + 1). Both only decrease as neighbours are deleted. */
static double greedy_key(tsr_mis_greedy_rule rule, double w, double neighbour_weight, uint32_t degree) {
  if (rule == TSR_MIS_GREEDY_GWMIN) return ((double)degree + 1.0) / w;
  return degree ? neighbour_weight / w : 0.0;
}

/* Marks chosen[v] = 1 for the greedy's set. 0, or -1 when out of memory. */
static int greedy_mark(const tsr_mis_graph *g, tsr_mis_greedy_rule rule, unsigned char *chosen) {
  uint32_t n = g->n;
  if (n == 0) return 0;
  greedy_heap h = {malloc(n * sizeof *h.heap), malloc(n * sizeof *h.slot), malloc(n * sizeof *h.key), 0};
  uint32_t *degree = malloc(n * sizeof *degree);
  double *neighbour_weight = malloc(n * sizeof *neighbour_weight);
  if (!h.heap || !h.slot || !h.key || !degree || !neighbour_weight) {
    free(h.heap), free(h.slot), free(h.key), free(degree), free(neighbour_weight);
    return -1;
  }
  for (uint32_t v = 0; v < n; ++v) {
    degree[v] = (uint32_t)(g->offsets[v + 1] - g->offsets[v]);
    double s = 0;
    for (size_t k = g->offsets[v]; k < g->offsets[v + 1]; ++k) s += vertex_weight(g, g->adj[k]);
    neighbour_weight[v] = s;
    h.key[v] = greedy_key(rule, vertex_weight(g, v), s, degree[v]);
    h.heap[v] = v;
    h.slot[v] = v;
  }
  h.size = n;
  for (uint32_t pos = n / 2; pos-- > 0;) heap_down(&h, pos);
  memset(chosen, 0, n);
  while (h.size > 0) {
    uint32_t v = h.heap[0];
    heap_remove(&h, v);
    chosen[v] = 1;
    for (size_t k = g->offsets[v]; k < g->offsets[v + 1]; ++k) {
      uint32_t u = g->adj[k];
      if (h.slot[u] == UINT32_MAX) continue;
      heap_remove(&h, u);
      double wu = vertex_weight(g, u);
      for (size_t j = g->offsets[u]; j < g->offsets[u + 1]; ++j) {
        uint32_t x = g->adj[j];
        if (h.slot[x] == UINT32_MAX) continue;
        degree[x]--;
        /* exact zero once no neighbour is left, whatever the rounding of the subtractions */
        neighbour_weight[x] = degree[x] ? neighbour_weight[x] - wu : 0.0;
        h.key[x] = greedy_key(rule, vertex_weight(g, x), neighbour_weight[x], degree[x]);
        heap_up(&h, h.slot[x]);
      }
    }
  }
  free(h.heap), free(h.slot), free(h.key), free(degree), free(neighbour_weight);
  return 0;
}

/* ---- components ------------------------------------------------------------------------ */

typedef struct components {
  size_t count;
  size_t *start;     /* count + 1 offsets into order */
  uint32_t *order;   /* vertices grouped by component, increasing inside each; components
                        ordered by their lowest vertex */
  size_t *edges;     /* count: distinct edges inside each component */
} components;

static void components_free(components *c) {
  free(c->start), free(c->order), free(c->edges);
  memset(c, 0, sizeof *c);
}

static int components_find(const tsr_mis_graph *g, components *c) {
  uint32_t n = g->n;
  memset(c, 0, sizeof *c);
  uint32_t *label = malloc((n ? n : 1) * sizeof *label);
  uint32_t *queue = malloc((n ? n : 1) * sizeof *queue);
  c->order = malloc((n ? n : 1) * sizeof *c->order);
  c->start = malloc(((size_t)n + 1) * sizeof *c->start);
  c->edges = calloc(n ? n : 1, sizeof *c->edges);
  if (!label || !queue || !c->order || !c->start || !c->edges) {
    free(label), free(queue), components_free(c);
    return -1;
  }
  for (uint32_t v = 0; v < n; ++v) label[v] = UINT32_MAX;
  uint32_t count = 0;
  for (uint32_t s = 0; s < n; ++s) {
    if (label[s] != UINT32_MAX) continue;
    size_t head = 0, tail = 0;
    queue[tail++] = s;
    label[s] = count;
    while (head < tail) {
      uint32_t v = queue[head++];
      for (size_t k = g->offsets[v]; k < g->offsets[v + 1]; ++k) {
        uint32_t u = g->adj[k];
        if (label[u] == UINT32_MAX) label[u] = count, queue[tail++] = u;
      }
    }
    count++;
  }
  /* counting sort by label keeps the increasing order of the vertices inside each one */
  memset(c->start, 0, ((size_t)count + 1) * sizeof *c->start);
  for (uint32_t v = 0; v < n; ++v) c->start[label[v] + 1]++;
  for (uint32_t k = 0; k < count; ++k) c->start[k + 1] += c->start[k];
  size_t *next = malloc(((size_t)count + 1) * sizeof *next);
  if (!next) {
    free(label), free(queue), components_free(c);
    return -1;
  }
  memcpy(next, c->start, ((size_t)count + 1) * sizeof *next);
  for (uint32_t v = 0; v < n; ++v) {
    c->order[next[label[v]]++] = v;
    c->edges[label[v]] += g->offsets[v + 1] - g->offsets[v];
  }
  for (uint32_t k = 0; k < count; ++k) c->edges[k] /= 2;
  c->count = count;
  free(next), free(label), free(queue);
  return 0;
}

/* ---- exact: Cliquer on the complement of one component -------------------------------- */

static pthread_mutex_t cliquer_lock = PTHREAD_MUTEX_INITIALIZER;

/* The watchdog (see the file comment): one thread per solve that needs Cliquer with a time
 * budget, armed around each component's search. */
typedef struct watchdog {
  pthread_mutex_t lock;
  pthread_cond_t wake;
  pthread_t thread;
  int started, quit, armed, stopped;
  struct timespec deadline; /* CLOCK_MONOTONIC */
  graph_t *complement;
} watchdog;

static void *watchdog_main(void *arg) {
  watchdog *w = arg;
  pthread_mutex_lock(&w->lock);
  while (!w->quit) {
    if (!w->armed || w->stopped) {
      pthread_cond_wait(&w->wake, &w->lock);
      continue;
    }
    if (pthread_cond_timedwait(&w->wake, &w->lock, &w->deadline) != ETIMEDOUT) continue;
    if (w->armed && !w->stopped) {
      graph_t *g = w->complement;
      for (int v = 0; v < g->n; ++v) {
        setelement *e = g->edges[v];
        for (setelement k = 0; k < SET_ARRAY_LENGTH(e); ++k) __atomic_store_n(&e[k], 0, __ATOMIC_RELAXED);
      }
      w->stopped = 1;
    }
  }
  pthread_mutex_unlock(&w->lock);
  return NULL;
}

static int watchdog_start(watchdog *w) {
  memset(w, 0, sizeof *w);
  pthread_condattr_t attr;
  if (pthread_condattr_init(&attr)) return -1;
  pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
  int bad = pthread_mutex_init(&w->lock, NULL) || pthread_cond_init(&w->wake, &attr);
  pthread_condattr_destroy(&attr);
  if (bad || pthread_create(&w->thread, NULL, watchdog_main, w)) return -1;
  w->started = 1;
  return 0;
}

static void watchdog_stop(watchdog *w) {
  if (!w->started) return;
  pthread_mutex_lock(&w->lock);
  w->quit = 1;
  pthread_cond_signal(&w->wake);
  pthread_mutex_unlock(&w->lock);
  pthread_join(w->thread, NULL);
  pthread_cond_destroy(&w->wake);
  pthread_mutex_destroy(&w->lock);
  w->started = 0;
}

static void watchdog_arm(watchdog *w, graph_t *g, double seconds) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  if (seconds > 1e9) seconds = 1e9; /* about 30 years: keeps the deadline representable */
  double whole = floor(seconds);
  long long sec = now.tv_sec + (long long)whole;
  long long nsec = now.tv_nsec + (long long)((seconds - whole) * 1e9);
  if (nsec >= 1000000000) sec++, nsec -= 1000000000;
  pthread_mutex_lock(&w->lock);
  w->deadline.tv_sec = (time_t)sec;
  w->deadline.tv_nsec = (long)nsec;
  w->complement = g;
  w->armed = 1;
  w->stopped = 0;
  pthread_cond_signal(&w->wake);
  pthread_mutex_unlock(&w->lock);
}

/* Disarms; returns whether the deadline passed during the search. */
static int watchdog_disarm(watchdog *w) {
  pthread_mutex_lock(&w->lock);
  int stopped = w->stopped;
  w->armed = 0;
  w->complement = NULL;
  pthread_mutex_unlock(&w->lock);
  return stopped;
}

enum { CLIQUER_WEIGHT_TOTAL = 1 << 29 };

/* Solves the component vertices[0..k) (k >= 2, increasing) into chosen[] (global flags).
 * Returns 1 exact, 0 stopped by the budget (chosen then holds Cliquer's best clique found,
 * maybe not maximal), -1 out of memory or an invalid answer. local[] maps global -> local
 * for this component's vertices (scratch owned by the caller). */
static int exact_component(const tsr_mis_graph *g, const uint32_t *vertices, int k, uint32_t *local,
                           double time_budget_s, watchdog *dog, unsigned char *chosen, double *searched_s) {
  for (int i = 0; i < k; ++i) local[vertices[i]] = (uint32_t)i;
  int result = -1;
  pthread_mutex_lock(&cliquer_lock);
  double t0 = tsr_now();
  graph_t *cg = graph_new(k);
  if (!cg) goto done;
  unsigned char *row = calloc((size_t)k, 1);
  if (!row) {
    graph_free(cg);
    goto done;
  }
  for (int i = 0; i < k; ++i) {
    uint32_t v = vertices[i];
    for (size_t e = g->offsets[v]; e < g->offsets[v + 1]; ++e) row[local[g->adj[e]]] = 1;
    for (int j = i + 1; j < k; ++j)
      if (!row[j]) GRAPH_ADD_EDGE(cg, i, j);
    for (size_t e = g->offsets[v]; e < g->offsets[v + 1]; ++e) row[local[g->adj[e]]] = 0;
  }
  free(row);
  int weighted = 0;
  if (g->weights) {
    double total = 0;
    int integral = 1;
    for (int i = 0; i < k; ++i) {
      double w = g->weights[vertices[i]];
      total += w;
      if (w != floor(w)) integral = 0;
    }
    int as_is = integral && total <= CLIQUER_WEIGHT_TOTAL;
    double scale = as_is ? 1.0 : CLIQUER_WEIGHT_TOTAL / total;
    for (int i = 0; i < k; ++i) {
      double w = g->weights[vertices[i]] * scale;
      long long q = llround(w);
      cg->weights[i] = q < 1 ? 1 : (int)q;
      if (i > 0 && cg->weights[i] != cg->weights[0]) weighted = 1;
    }
  }
  clique_options opts; /* no time_function: Cliquer's default one prints to stdout */
  memset(&opts, 0, sizeof opts);
  opts.reorder_function = reorder_by_greedy_coloring;
  if (time_budget_s > 0) watchdog_arm(dog, cg, time_budget_s);
  set_t clique = weighted ? clique_find_single(cg, 0, 0, FALSE, &opts)
                          : clique_unweighted_find_single(cg, 0, 0, FALSE, &opts);
  int stopped = time_budget_s > 0 ? watchdog_disarm(dog) : 0;
  graph_free(cg);
  if (!clique) goto done;
  int size = 0;
  for (int i = 0; i < k; ++i)
    if (SET_CONTAINS(clique, i)) chosen[vertices[i]] = 1, size++;
  set_free(clique);
  /* an independent set of the original graph, or we do not use it */
  int valid = size > 0;
  for (int i = 0; i < k && valid; ++i) {
    uint32_t v = vertices[i];
    if (!chosen[v]) continue;
    for (size_t e = g->offsets[v]; e < g->offsets[v + 1]; ++e)
      if (chosen[g->adj[e]]) valid = 0;
  }
  if (!valid) {
    for (int i = 0; i < k; ++i) chosen[vertices[i]] = 0;
    goto done;
  }
  result = stopped ? 0 : 1;
done:
  *searched_s = tsr_now() - t0;
  pthread_mutex_unlock(&cliquer_lock);
  return result;
}

/* Adds, in increasing order, every vertex of the component with no chosen neighbour. */
static void complete_to_maximal(const tsr_mis_graph *g, const uint32_t *vertices, size_t k, unsigned char *chosen) {
  for (size_t i = 0; i < k; ++i) {
    uint32_t v = vertices[i];
    if (chosen[v]) continue;
    int free_vertex = 1;
    for (size_t e = g->offsets[v]; e < g->offsets[v + 1] && free_vertex; ++e)
      if (chosen[g->adj[e]]) free_vertex = 0;
    if (free_vertex) chosen[v] = 1;
  }
}

static double set_weight(const tsr_mis_graph *g, const uint32_t *vertices, size_t k, const unsigned char *chosen) {
  double w = 0;
  for (size_t i = 0; i < k; ++i)
    if (chosen[vertices[i]]) w += vertex_weight(g, vertices[i]);
  return w;
}

/* ---- the front function ---------------------------------------------------------------- */

typedef struct component_rank {
  size_t size, index;
} component_rank;

static int cmp_rank(const void *a, const void *b) {
  const component_rank *x = a, *y = b;
  if (x->size != y->size) return (x->size > y->size) - (x->size < y->size);
  return (x->index > y->index) - (x->index < y->index);
}

static tsr_status solve(const tsr_mis_graph *g, size_t exact_max_vertices, double time_budget_s,
                        tsr_mis_greedy_rule rule, tsr_mis_result *r, tsr_error *err) {
  if (r) memset(r, 0, sizeof *r);
  if (!g || !r) return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: NULL graph or result");
  if (rule != TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE && rule != TSR_MIS_GREEDY_GWMIN)
    return tsr_error_set(err, TSR_ERR_ARGUMENT, "independent set: unknown greedy rule %d", (int)rule);
  if (exact_max_vertices > TSR_MIS_EXACT_VERTEX_LIMIT) exact_max_vertices = TSR_MIS_EXACT_VERTEX_LIMIT;
  uint32_t n = g->n;
  unsigned char *greedy = calloc(n ? n : 1, 1), *exact = calloc(n ? n : 1, 1);
  uint32_t *local = malloc((n ? n : 1) * sizeof *local);
  components c;
  int comp_ok = components_find(g, &c) == 0;
  if (!greedy || !exact || !local || !comp_ok || greedy_mark(g, rule, greedy) != 0) {
    free(greedy), free(exact), free(local);
    if (comp_ok) components_free(&c);
    return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: out of memory for %u vertices", (unsigned)n);
  }
  r->component_count = c.count;
  tsr_status status = TSR_OK;
  /* smallest components first (ties: lowest vertex), so a spent time budget leaves the fewest
   * components to the greedy */
  component_rank *rank = malloc((c.count ? c.count : 1) * sizeof *rank);
  if (!rank) {
    free(greedy), free(exact), free(local), components_free(&c);
    return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: out of memory for %zu components", c.count);
  }
  for (size_t k = 0; k < c.count; ++k) rank[k].size = c.start[k + 1] - c.start[k], rank[k].index = k;
  qsort(rank, c.count, sizeof *rank, cmp_rank);
  watchdog dog = {0};
  double searched_s = 0; /* time spent inside Cliquer searches, against time_budget_s */
  for (size_t j = 0; j < c.count; ++j) {
    size_t k = rank[j].index;
    const uint32_t *verts = c.order + c.start[k];
    size_t size = c.start[k + 1] - c.start[k];
    if (size > r->largest_component) r->largest_component = size;
    /* one vertex, or a complete graph: the greedy takes its heaviest (lowest-index) vertex,
     * which is optimal */
    if (size == 1 || c.edges[k] == size * (size - 1) / 2) {
      r->exact_component_count++;
      continue;
    }
    if (size > exact_max_vertices) continue;
    double remaining_s = time_budget_s - searched_s;
    if (time_budget_s > 0 && remaining_s <= 0) {
      r->stopped_component_count++; /* the graph's budget is spent: not started */
      continue;
    }
    if (time_budget_s > 0 && !dog.started && watchdog_start(&dog) != 0) {
      status = tsr_error_set(err, TSR_ERR_MEMORY, "independent set: cannot start the time-budget thread");
      break;
    }
    double took_s = 0;
    int got = exact_component(g, verts, (int)size, local, time_budget_s > 0 ? remaining_s : 0, &dog, exact, &took_s);
    searched_s += took_s;
    if (got < 0) {
      /* Cliquer could not allocate (or answered nonsense, which the check above rejected) */
      status = tsr_error_set(err, TSR_ERR_MEMORY, "independent set: the exact search of a %zu-vertex component failed",
                             size);
      break;
    }
    if (got == 1) {
      r->exact_component_count++;
    } else {
      r->stopped_component_count++;
      complete_to_maximal(g, verts, size, exact);
      if (!(set_weight(g, verts, size, exact) > set_weight(g, verts, size, greedy))) {
        for (size_t i = 0; i < size; ++i) exact[verts[i]] = 0;
        continue;
      }
    }
    for (size_t i = 0; i < size; ++i) greedy[verts[i]] = exact[verts[i]];
  }
  free(rank);
  watchdog_stop(&dog);
  components_free(&c);
  free(exact), free(local);
  if (status != TSR_OK) {
    free(greedy);
    memset(r, 0, sizeof *r);
    return status;
  }
  size_t count = 0;
  for (uint32_t v = 0; v < n; ++v) count += greedy[v];
  r->vertices = count ? malloc(count * sizeof *r->vertices) : NULL;
  if (count && !r->vertices) {
    free(greedy);
    memset(r, 0, sizeof *r);
    return tsr_error_set(err, TSR_ERR_MEMORY, "independent set: out of memory for the result");
  }
  for (uint32_t v = 0; v < n; ++v)
    if (greedy[v]) {
      r->vertices[r->count++] = v;
      r->weight += vertex_weight(g, v);
    }
  r->exact = r->exact_component_count == r->component_count;
  free(greedy);
  return TSR_OK;
}

tsr_status tsr_mis_solve(const tsr_mis_graph *graph, const tsr_mis_options *options, tsr_mis_result *result,
                         tsr_error *err) {
  tsr_mis_options o;
  tsr_mis_options_default(&o);
  if (options) o = *options;
  return solve(graph, o.exact_max_vertices, o.exact_time_budget_s, o.greedy_rule, result, err);
}

tsr_status tsr_mis_greedy(const tsr_mis_graph *graph, tsr_mis_greedy_rule rule, tsr_mis_result *result,
                          tsr_error *err) {
  return solve(graph, 0, 0, rule, result, err);
}

tsr_status tsr_mis_exact(const tsr_mis_graph *graph, double time_budget_s, tsr_mis_result *result, tsr_error *err) {
  return solve(graph, TSR_MIS_EXACT_VERTEX_LIMIT, time_budget_s, TSR_MIS_GREEDY_MIN_WEIGHTED_DEGREE, result, err);
}
