# SPDX-License-Identifier: GPL-3.0-or-later
# Instanced glTF (float32 matrices composed over several levels) recovered as the file's own
# instancing at the default tolerance; the instanced glTF of ../shared/data when present.
tsr_add_script_test(test_gltf_instancing test_gltf_instancing.sh)
