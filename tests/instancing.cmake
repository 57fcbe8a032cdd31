# SPDX-License-Identifier: GPL-3.0-or-later
if(TARGET tessera_gen)
  tsr_add_test(test_instancing test_instancing.c LIBS tessera_gen)
  tsr_add_test(test_surface_check test_surface_check.c LIBS tessera_gen)
endif()
