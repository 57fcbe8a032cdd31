/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — recovers the structure a 3D polygon soup lost: tiles, symmetry groups, congruent
 * copies and a hierarchy of instances (after A. Martinet, "Structuring 3D Geometry based on
 * Symmetry and Instancing Information", INPG 2007).
 *
 * One header per stage; this one includes them all (tests/public_headers.cmake checks that,
 * and that each header compiles on its own; tests/check_layers.py that a header includes only
 * its own and lower stages' headers). Conventions for every function:
 * a tsr_status result (TSR_OK == 0), an optional tsr_error* for a one-line message, structs
 * owned by the caller and released by the matching *_free, option structs that work when
 * zero-initialised. */
#ifndef TESSERA_H
#define TESSERA_H

/* TESSERA_VERSION_STRING: tessera/status.h */

#include "tessera/analyze.h"
#include "tessera/classes.h"
#include "tessera/constructive.h"
#include "tessera/device.h"
#include "tessera/distance.h"
#include "tessera/export.h"
#include "tessera/hierarchy.h"
#include "tessera/hierarchy_io.h"
#include "tessera/independent_set.h"
#include "tessera/instancing.h"
#include "tessera/isometry.h"
#include "tessera/meanshift.h"
#include "tessera/moments.h"
#include "tessera/patterns.h"
#include "tessera/report_html.h"
#include "tessera/scene.h"
#include "tessera/sh.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/surface_check.h"
#include "tessera/symmetry.h"
#include "tessera/tiles.h"
#include "tessera/verdict.h"

#endif
