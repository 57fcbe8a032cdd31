# SPDX-License-Identifier: GPL-3.0-or-later
# Mean shift in the transformation space Γ = R³ × RP³ (thesis §8.3.4, App. C): the C reference
# against known clusters and a brute force, order and thread independence; the kernel against
# the reference.
tsr_add_test(test_meanshift test_meanshift.c)
tsr_add_test(test_kernel_meanshift test_kernel_meanshift.c)
