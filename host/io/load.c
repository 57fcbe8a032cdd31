/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Format dispatch for tsr_soup_load: picks a parser from the file's signature and
 * extension, refuses files whose content contradicts their extension, and appends the
 * result to the caller's soup only when everything succeeded. */
#include <ctype.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "loaders.h"
#include "util.h"

typedef enum { FMT_UNKNOWN, FMT_OBJ, FMT_PLY, FMT_STL, FMT_OFF, FMT_GLB, FMT_OTHER } fmt;

static const char *extension(const char *path) {
  const char *slash = strrchr(path, '/');
  const char *dot = strrchr(slash ? slash : path, '.');
  return dot ? dot + 1 : "";
}

static fmt format_of_extension(const char *ext) {
  if (!strcasecmp(ext, "obj")) return FMT_OBJ;
  if (!strcasecmp(ext, "ply")) return FMT_PLY;
  if (!strcasecmp(ext, "stl")) return FMT_STL;
  if (!strcasecmp(ext, "off")) return FMT_OFF;
  if (!strcasecmp(ext, "glb")) return FMT_GLB;
  return FMT_OTHER;
}

static int starts_with(const char *data, size_t size, const char *magic) {
  size_t n = strlen(magic);
  return size >= n && memcmp(data, magic, n) == 0;
}

/* What the first bytes say the file is (FMT_UNKNOWN when they say nothing definite). */
static fmt format_of_content(const char *d, size_t size) {
  if (starts_with(d, size, "ply\n") || starts_with(d, size, "ply\r\n")) return FMT_PLY;
  if (starts_with(d, size, "glTF")) return FMT_GLB;
  /* OFF, COFF, NOFF, CNOFF, STOFF, 4OFF ... followed by white space */
  size_t i = 0;
  while (i < size && i < 8 && isalnum((unsigned char)d[i])) ++i;
  if (i >= 3 && i < size && isspace((unsigned char)d[i]) && memcmp(d + i - 3, "OFF", 3) == 0) return FMT_OFF;
  if (size >= 84) {
    uint32_t n;
    memcpy(&n, d + 80, 4);
    if ((uint64_t)84 + (uint64_t)50 * n == size) return FMT_STL;
  }
  return FMT_UNKNOWN;
}

static const char *format_name(fmt f) {
  switch (f) {
  case FMT_OBJ: return "OBJ";
  case FMT_PLY: return "PLY";
  case FMT_STL: return "STL";
  case FMT_OFF: return "OFF";
  case FMT_GLB: return "binary glTF";
  default: return "unknown";
  }
}

tsr_status tsr_soup_load(tsr_soup *soup, const char *path, const tsr_load_options *options, tsr_error *err) {
  tsr_load_options opt = {0};
  if (options) opt = *options;
  if (!path || !*path) return tsr_error_set(err, TSR_ERR_ARGUMENT, "no input file given");
  tsr_mapped_file file;
  tsr_status st = tsr_map_file(path, &file, err);
  if (st) return st;
  if (file.size == 0) {
    tsr_unmap_file(&file);
    return tsr_error_set(err, TSR_ERR_EMPTY, "%s: file is empty", path);
  }
  fmt by_ext = format_of_extension(extension(path));
  fmt by_content = format_of_content(file.data, file.size);
  if (by_content != FMT_UNKNOWN && by_ext != FMT_OTHER && by_content != by_ext &&
      !(by_ext == FMT_STL && by_content == FMT_STL)) {
    tsr_unmap_file(&file);
    return tsr_error_set(err, TSR_ERR_FORMAT, "%s: content is %s but the extension says %s", path,
                         format_name(by_content), format_name(by_ext));
  }
  fmt f = by_ext != FMT_OTHER ? by_ext : by_content;
  int threads = tsr_threads(opt.threads);
  tsr_soup loaded;
  memset(&loaded, 0, sizeof loaded);
  int native = (f == FMT_OBJ || f == FMT_PLY || f == FMT_STL || f == FMT_OFF);
  if (opt.loader == TSR_LOADER_NATIVE && !native) {
    tsr_unmap_file(&file);
    return tsr_error_set(err, TSR_ERR_UNSUPPORTED, "%s: no native parser for this format (use the Assimp loader)", path);
  }
  if (native && opt.loader != TSR_LOADER_ASSIMP) {
    switch (f) {
    case FMT_OBJ: st = tsr_load_obj(path, file.data, file.size, threads, &loaded, err); break;
    case FMT_PLY: st = tsr_load_ply(path, file.data, file.size, threads, &loaded, err); break;
    case FMT_STL: st = tsr_load_stl(path, file.data, file.size, threads, &loaded, err); break;
    default: st = tsr_load_off(path, file.data, file.size, threads, &loaded, err); break;
    }
    tsr_unmap_file(&file);
  } else {
    tsr_unmap_file(&file);
    st = tsr_load_assimp(path, &loaded, err);
  }
  if (st) {
    tsr_soup_free(&loaded);
    return st;
  }
  if ((st = tsr_soup_validate(&loaded, path, err))) {
    tsr_soup_free(&loaded);
    return st;
  }
  if (loaded.n_triangles == 0) {
    size_t skipped = loaded.n_skipped_primitives;
    tsr_soup_free(&loaded);
    if (skipped)
      return tsr_error_set(err, TSR_ERR_EMPTY, "%s: no triangles (only %zu points/lines)", path, skipped);
    return tsr_error_set(err, TSR_ERR_EMPTY, "%s: no triangles", path);
  }
  st = tsr_soup_append(soup, &loaded, err);
  if (st) tsr_soup_free(&loaded);
  return st;
}
