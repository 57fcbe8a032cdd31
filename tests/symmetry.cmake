# SPDX-License-Identifier: GPL-3.0-or-later
if(TARGET tessera_gen)
  tsr_add_test(test_symmetry test_symmetry.c LIBS tessera_gen)
endif()
