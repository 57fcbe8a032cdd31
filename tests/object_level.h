/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The object level of a generated hierarchical scene, for the scene-level tests
 * (test_hierarchy, test_cluster_merge): what `tessera analyze` computes before the local
 * symmetries, through the library. */
#ifndef TSR_TEST_OBJECT_LEVEL_H
#define TSR_TEST_OBJECT_LEVEL_H

#include "tessera/instancing.h"
#include "tessera/moments.h"
#include "tessera/tessera.h"
#include "tsr_gen.h"

/* go's scene written to path (PLY), loaded, tiled, measured, its moments to order 8 and its tiles
 * instanced (mesh match, floor 4 quanta of the file) on dev. soup, tiles, m and in are zeroed
 * first; the caller frees them with their tsr_*_free, after an error too. Errors: the failing
 * stage's status with e set (TSR_ERR_ARGUMENT when the generator rejects go). */
tsr_status tsr_test_object_level(const tsr_gen_hierarchy_options *go, const char *path, tsr_device *dev, tsr_soup *soup,
                                 tsr_tiles *tiles, tsr_moments *m, tsr_instancing *in, tsr_error *e);

#endif
