/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Test helper: a group tessera reports is a group whose name, order and elements agree
 * (tsr_symmetry_check_group at the group-closure tolerance of docs/tolerances.md). Header only. */
#ifndef TSR_TEST_GROUP_CHECK_H
#define TSR_TEST_GROUP_CHECK_H

#include <math.h>

#include "check.h"
#include "tessera/symmetry.h"

/* CHECKs `s` (detected at relative tolerance eps); `what` names the case in the message.
 * Continuous groups are not checked (their element list is families, not a group table). */
static inline void tsr_test_check_group(const tsr_symmetry *s, double eps, const char *what) {
  if (s->continuous) return;
  char why[200];
  CHECK(s->closed, "%s: %s reported as not closed", what, s->group);
  CHECK(s->order == (int)s->n_elements, "%s: %s with order %d and %zu elements", what, s->group, s->order, s->n_elements);
  CHECK(tsr_symmetry_check_group(s->elements, s->n_elements, 2 * fmax(1e-6, 2 * eps), s->group, why, sizeof why) == 0,
        "%s: %s (%d): %s", what, s->group, s->order, why);
}

#endif
