/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Format dispatch for tsr_soup_load: picks a parser from the file's signature and
 * extension, refuses files whose content contradicts their extension, and appends the
 * result to the caller's soup only when everything succeeded. */
#include <cjson/cJSON.h>
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "loaders.h"
#include "util.h"

typedef enum { FMT_UNKNOWN, FMT_OBJ, FMT_PLY, FMT_STL, FMT_OFF, FMT_GLB, FMT_GLTF, FMT_OTHER } fmt;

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
  if (!strcasecmp(ext, "gltf")) return FMT_GLTF;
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
  case FMT_GLTF: return "glTF";
  default: return "unknown";
  }
}

static uint32_t le32(const char *p) {
  const unsigned char *u = (const unsigned char *)p;
  return (uint32_t)u[0] | (uint32_t)u[1] << 8 | (uint32_t)u[2] << 16 | (uint32_t)u[3] << 24;
}

/* What Assimp's glTF importers look at to claim a file (a JSON object whose asset.version is
 * 1.x or 2.x; for .glb the "glTF" header and its JSON chunk): NULL when the bytes are glTF so
 * far, else why not. Assimp, when neither of its glTF importers claims a .gltf or .glb, tries
 * every other importer on the bytes by their signatures, so a broken glTF could be read as
 * anything (fuzz_load_gltf reached Assimp 5.2's ASE parser, which reads past its buffer); so a
 * file named glTF that is not is refused here, as any other content contradicting its extension. */
static const char *not_gltf(const char *d, size_t size, int binary) {
  const char *json = d;
  size_t len = size;
  if (binary) {
    if (size < 20 || memcmp(d, "glTF", 4)) return "no 'glTF' header";
    uint32_t version = le32(d + 4);
    if (version != 1 && version != 2) return "its header's version is neither 1 nor 2";
    len = le32(d + 12); /* glTF 2: chunk length, then "JSON"; glTF 1: content length, then format 0 */
    if (version == 2 ? memcmp(d + 16, "JSON", 4) != 0 : le32(d + 16) != 0) return "its first chunk is not JSON";
    if (len > size - 20) return "its JSON chunk runs past the end of the file";
    json = d + 20;
  }
  cJSON *root = cJSON_ParseWithLength(json, len);
  const char *why = NULL;
  if (!root || !cJSON_IsObject(root)) why = binary ? "its JSON chunk is not a JSON object" : "not a JSON object";
  else {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(root, "asset"), "version");
    if (!cJSON_IsString(v) || (v->valuestring[0] != '1' && v->valuestring[0] != '2'))
      why = "no asset.version 1.x or 2.x";
  }
  cJSON_Delete(root);
  return why;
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
  const char *why = (by_ext == FMT_GLB || by_ext == FMT_GLTF) ? not_gltf(file.data, file.size, by_ext == FMT_GLB) : NULL;
  if (why) {
    tsr_unmap_file(&file);
    return tsr_error_set(err, TSR_ERR_FORMAT, "%s: the extension says %s but the content is not: %s", path,
                         format_name(by_ext), why);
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
    st = opt.assimp_in_process ? tsr_load_assimp(path, &loaded, err) : tsr_load_assimp_isolated(path, &loaded, err);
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
