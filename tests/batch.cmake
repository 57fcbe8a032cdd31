# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera batch`: inputs, resume, --jobs, isolation of a killed child, summaries (test_batch); the
# same records and output files under `mpirun -n 3 --oversubscribe` when built with MPI (test_batch_mpi).
tsr_add_script_test(test_batch test_batch.sh)
# every option of analyze's one list through batch (and all of them at once under MPI)
tsr_add_script_test(test_batch_options test_batch_options.sh)
if(TESSERA_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME test_batch_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_batch.sh mpi WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_batch_mpi PROPERTIES ENVIRONMENT "${TSR_TEST_ENV};TESSERA_MPIEXEC=${MPIEXEC_EXECUTABLE}"
                       SKIP_RETURN_CODE 77 TIMEOUT 900)
  add_test(NAME test_batch_options_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_batch_options.sh mpi
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_batch_options_mpi PROPERTIES ENVIRONMENT "${TSR_TEST_ENV};TESSERA_MPIEXEC=${MPIEXEC_EXECUTABLE}"
                       SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
