# SPDX-License-Identifier: GPL-3.0-or-later
# Every source file of the repository carries the project's SPDX licence line, and LICENSE exists.
tsr_add_script_test(test_licence test_licence.sh)
