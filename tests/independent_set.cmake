# SPDX-License-Identifier: GPL-3.0-or-later
tsr_add_test(test_independent_set test_independent_set.c)
