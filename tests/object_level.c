/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "object_level.h"

#include <string.h>

tsr_status tsr_test_object_level(const tsr_gen_hierarchy_options *go, const char *path, tsr_device *dev, tsr_soup *soup,
                                 tsr_tiles *tiles, tsr_moments *m, tsr_instancing *in, tsr_error *e) {
  memset(soup, 0, sizeof *soup), memset(tiles, 0, sizeof *tiles), memset(m, 0, sizeof *m), memset(in, 0, sizeof *in);
  tsr_gen_hierarchy gh;
  if (tsr_gen_hierarchy_build(go, &gh) != 0)
    return tsr_error_set(e, TSR_ERR_ARGUMENT, "%s: the generator rejected its options", path);
  tsr_status st = tsr_gen_hierarchy_write(&gh, path, 0, e);
  tsr_gen_hierarchy_free(&gh);
  tsr_weld_options wo = {0};
  tsr_moments_options mo = {.max_order = 8};
  if (!st) st = tsr_soup_load(soup, path, NULL, e);
  if (!st) st = tsr_tiles_build(soup, &wo, tiles, e);
  if (!st) st = tsr_tiles_measure(soup, tiles, dev, e);
  if (!st) st = tsr_moments_of_tiles(soup, tiles, &mo, dev, m, e);
  tsr_instancing_options io = {.floor = 4 * tsr_soup_quantum(soup)};
  if (!st) st = tsr_instancing_compute(soup, tiles, m, &io, dev, in, e);
  return st;
}
