/* SPDX-License-Identifier: GPL-3.0-or-later */
/* tessera — recovers the structure a 3D polygon soup lost: tiles, symmetry groups, congruent
 * copies and a hierarchy of instances (after A. Martinet, "Structuring 3D Geometry based on
 * Symmetry and Instancing Information", INPG 2007).
 *
 * One header per stage; this one includes them all. Conventions for every function:
 * a tsr_status result (TSR_OK == 0), an optional tsr_error* for a one-line message, structs
 * owned by the caller and released by the matching *_free, option structs that work when
 * zero-initialised. */
#ifndef TESSERA_H
#define TESSERA_H

#define TESSERA_VERSION_STRING "0.1.0"

#include "tessera/device.h"
#include "tessera/soup.h"
#include "tessera/status.h"
#include "tessera/tiles.h"

#endif
