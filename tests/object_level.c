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
  /* the chain and its tolerance rule as every command runs them (tessera/analyze.h) */
  tsr_analyze_options ao = {.last = TSR_STAGE_INSTANCING};
  tsr_analysis a;
  if (!st) st = tsr_soup_load(soup, path, NULL, e);
  if (!st) {
    st = tsr_analyze(soup, &ao, dev, &a, e);
    *tiles = a.tiles, *m = a.moments, *in = a.instancing; /* the caller frees them */
  }
  return st;
}
