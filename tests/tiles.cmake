tsr_add_test(test_tiles test_tiles.c)
tsr_add_test(test_kernel_tile_sums test_kernel_tile_sums.c)
