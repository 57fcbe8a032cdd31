# SPDX-License-Identifier: GPL-3.0-or-later
# Frequent and closed patterns (thesis ch. 8): both methods against the hierarchy ground truth,
# against each other, the plane-seat scene of Fig. 8.3, determinism, bad input.
if(TARGET tessera-gen)
  tsr_add_script_test(test_patterns test_patterns.sh)
endif()
