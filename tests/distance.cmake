# SPDX-License-Identifier: GPL-3.0-or-later
# Verification distance d_A (thesis §4.4.3, eq. 4.8): BVH, exact point-triangle distance, the
# C reference against brute force and d_A of exact shapes; the kernel against the reference.
if(TARGET tessera_gen)
  tsr_add_test(test_distance test_distance.c LIBS tessera_gen)
  tsr_add_test(test_kernel_distance test_kernel_distance.c LIBS tessera_gen)
endif()
