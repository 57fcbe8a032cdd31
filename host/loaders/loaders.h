/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Internal interface between the format dispatcher (load.c) and the format parsers.
 *
 * Every parser fills a zeroed single-file soup `out` (files[0] = path, every mesh with
 * file_index 0) and returns TSR_OK, or returns an error with `err` set and `out` freed.
 * Error messages start with the path, then ":<line>:" for text formats or
 * ": offset <byte>:" for binary ones, then what is wrong, e.g.
 *   "scene.obj:12: face index 9 out of range (file has 8 vertices)"
 *   "mesh.ply: offset 1032: file ends inside face 17 of 20 (truncated)"
 * Parsers never print. They must not crash, hang or read out of bounds on any input. */
#ifndef TSR_LOADERS_H
#define TSR_LOADERS_H

#include <stddef.h>

#include "tessera/soup.h"

/* A read-only view of a whole file (mmap when possible). */
typedef struct tsr_mapped_file {
  const char *data;
  size_t size;
  void *map_base; /* internal */
  size_t map_size;
  int fd;
} tsr_mapped_file;

tsr_status tsr_map_file(const char *path, tsr_mapped_file *file, tsr_error *err);
void tsr_unmap_file(tsr_mapped_file *file);

tsr_status tsr_load_obj(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err);
tsr_status tsr_load_ply(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err);
tsr_status tsr_load_stl(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err);
tsr_status tsr_load_off(const char *path, const char *data, size_t size, int threads, tsr_soup *out, tsr_error *err);
tsr_status tsr_load_assimp(const char *path, tsr_soup *out, tsr_error *err);
/* tsr_load_assimp in a child process (load_assimp_isolated.c): the same soup or error, and a
 * crash of Assimp's becomes a TSR_ERR_FORMAT naming the file. */
tsr_status tsr_load_assimp_isolated(const char *path, tsr_soup *out, tsr_error *err);

/* Helpers for parsers (soup.c). */
/* Initialises a single-file soup owning a copy of path; returns TSR_ERR_MEMORY on failure. */
tsr_status tsr_soup_init_single(tsr_soup *out, const char *path, tsr_error *err);
/* Appends a mesh record (name copied; NULL -> ""). Returns 0 on success, -1 on OOM. */
int tsr_soup_push_mesh(tsr_soup *s, size_t *cap, const char *name, size_t name_len, size_t first_triangle);
/* Sets n_triangles of the last mesh from the soup's triangle count and drops empty
 * meshes (a mesh with no triangle says nothing about the soup). */
void tsr_soup_close_meshes(tsr_soup *s);
/* Moves every triangle, vertex, mesh and file of src to the end of dst (indices and file
 * numbers shifted) and frees src. Fails only with TSR_ERR_MEMORY/TSR_ERR_RANGE (more than
 * 2^32-1 vertices), leaving dst unchanged. */
tsr_status tsr_soup_append(tsr_soup *dst, tsr_soup *src, tsr_error *err);
/* Checks that every coordinate is finite and every index is below n_vertices; errors name
 * `path` and the first offending vertex/triangle. */
tsr_status tsr_soup_validate(const tsr_soup *s, const char *path, tsr_error *err);

#endif
