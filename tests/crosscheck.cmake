# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera crosscheck`: every kernel stage on the OpenCL device against its C
# reference on generated inputs, the failure path forced by the margin scale, no device, bad input.
if(TARGET tessera-gen)
  tsr_add_script_test(test_crosscheck test_crosscheck.sh)
endif()
