/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Implementation of the test harness (see check.h). */
#include "check.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int tsr_test_failures = 0;
static uint64_t g_seed;
static int g_seed_set = 0;

uint64_t tsr_test_seed(void) {
  if (!g_seed_set) {
    const char *env = getenv("TESSERA_TEST_SEED");
    if (env && *env) {
      g_seed = strtoull(env, NULL, 0);
    } else {
      struct timespec ts;
      clock_gettime(CLOCK_REALTIME, &ts);
      g_seed = ((uint64_t)ts.tv_nsec * 0x9E3779B97F4A7C15ull) ^ ((uint64_t)ts.tv_sec << 20) ^ (uint64_t)getpid();
    }
    g_seed_set = 1;
  }
  return g_seed;
}

void tsr_test_fail(const char *file, int line, const char *fmt, ...) {
  ++tsr_test_failures;
  if (tsr_test_failures > 50) return;
  fprintf(stderr, "FAIL %s:%d: ", file, line);
  va_list ap;
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fprintf(stderr, "  [TESSERA_TEST_SEED=0x%016llx]\n", (unsigned long long)tsr_test_seed());
}

int tsr_test_finish(void) {
  if (tsr_test_failures) {
    fprintf(stderr, "%d check(s) failed; replay with TESSERA_TEST_SEED=0x%016llx\n", tsr_test_failures,
            (unsigned long long)tsr_test_seed());
    return 1;
  }
  printf("all checks passed (seed 0x%016llx)\n", (unsigned long long)tsr_test_seed());
  return 0;
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
static uint64_t splitmix(uint64_t *x) {
  uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
void tsr_rng_seed(tsr_rng *r, uint64_t seed) {
  for (int i = 0; i < 4; ++i) r->s[i] = splitmix(&seed);
}
uint64_t tsr_rng_next(tsr_rng *r) {
  uint64_t *s = r->s;
  uint64_t result = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
  s[2] ^= s[0], s[3] ^= s[1], s[1] ^= s[2], s[0] ^= s[3], s[2] ^= t, s[3] = rotl(s[3], 45);
  return result;
}
double tsr_rng_uniform(tsr_rng *r) { return (double)(tsr_rng_next(r) >> 11) * 0x1.0p-53; }
double tsr_rng_range(tsr_rng *r, double a, double b) { return a + (b - a) * tsr_rng_uniform(r); }
double tsr_rng_normal(tsr_rng *r) {
  double u = tsr_rng_uniform(r), v = tsr_rng_uniform(r);
  if (u < 1e-300) u = 1e-300;
  return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}
void tsr_rng_rotation(tsr_rng *r, double R[9]) {
  /* uniform unit quaternion (Shoemake) */
  double u1 = tsr_rng_uniform(r), u2 = tsr_rng_uniform(r), u3 = tsr_rng_uniform(r);
  double a = sqrt(1 - u1), b = sqrt(u1);
  double w = a * sin(2 * M_PI * u2), x = a * cos(2 * M_PI * u2), y = b * sin(2 * M_PI * u3), z = b * cos(2 * M_PI * u3);
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

int tsr_test_shared(const char *rel, char *out, size_t size) {
  const char *root = getenv("TESSERA_SHARED_DATA");
  if (!root || !*root) return 0;
  char src[4096];
  snprintf(src, sizeof src, "%s/%s", root, rel);
  struct stat st;
  size_t n = strlen(src);
  if (stat(src, &st) == 0 && !(n > 3 && !strcmp(src + n - 3, ".xz"))) {
    snprintf(out, size, "%s", src);
    return 1;
  }
  char xz[4096];
  if (n > 3 && !strcmp(src + n - 3, ".xz"))
    snprintf(xz, sizeof xz, "%s", src);
  else
    snprintf(xz, sizeof xz, "%s.xz", src);
  if (stat(xz, &st) != 0) return 0;
  const char *cache = getenv("TESSERA_SHARED_CACHE");
  if (!cache || !*cache) cache = "shared_cache";
  mkdir(cache, 0755);
  const char *base = strrchr(xz, '/');
  base = base ? base + 1 : xz;
  char dst[8192];
  snprintf(dst, sizeof dst, "%s/%.*s", cache, (int)(strlen(base) - 3), base);
  if (stat(dst, &st) != 0) {
    char tmp[4200], cmd[16384];
    snprintf(tmp, sizeof tmp, "%.4000s.tmp.%d", dst, (int)getpid());
    snprintf(cmd, sizeof cmd, "xz -dc '%.4000s' > '%.4100s' && mv '%.4100s' '%.4000s'", xz, tmp, tmp, dst);
    if (system(cmd) != 0) {
      fprintf(stderr, "cannot decompress %s (is xz-utils installed?)\n", xz);
      return -1;
    }
  }
  snprintf(out, size, "%s", dst);
  return 1;
}

const char *tsr_test_tmpdir(void) {
  static char dir[512];
  if (!dir[0]) {
    snprintf(dir, sizeof dir, "tmp_%d", (int)getpid());
    mkdir(dir, 0755);
  }
  return dir;
}
