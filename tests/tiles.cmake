# SPDX-License-Identifier: GPL-3.0-or-later
if(TARGET tessera_gen)
  tsr_add_test(test_tiles test_tiles.c LIBS tessera_gen)
else()
  tsr_add_test(test_tiles test_tiles.c)
endif()
tsr_add_test(test_kernel_tile_sums test_kernel_tile_sums.c)
