# SPDX-License-Identifier: GPL-3.0-or-later
if(TARGET tessera_gen)
  tsr_add_test(test_constructive test_constructive.c LIBS tessera_gen)
endif()
