# SPDX-License-Identifier: GPL-3.0-or-later
# Scene-file parsers (host/loaders/load_*.c, host/loaders/triangulate.c): round trips, native vs Assimp,
# glTF transforms, triangulation; bad input and the resource limits of the parsers.
tsr_add_test(test_loaders test_loaders.c)
tsr_add_test(test_bad_input test_bad_input.c)
# the fast decimal writer of the exporters (host/common/format_number.c) against printf/strtod
tsr_add_test(test_format_number test_format_number.c)
