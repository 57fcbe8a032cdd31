# SPDX-License-Identifier: GPL-3.0-or-later
# The independent brute-force point-group finder (tests/brute_group.c) on textbook groups.
if(TARGET tessera_gen)
  tsr_add_test(test_brute_group test_brute_group.c brute_group.c LIBS tessera_gen)
endif()
