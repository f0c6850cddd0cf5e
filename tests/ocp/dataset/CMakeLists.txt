# The dataset module (ocp/dataset/): one test per source, sharing dataset_test_util.h.
foreach(name config coordinate_map evaluation_set generate grid identity merge meta_file
             ownership partial_store samples_file sampling)
  ecotraj_add_test(dataset_${name}_test SOURCES ${name}_test.cc
                   LIBS ecotraj::dataset ecotraj::ocp ecotraj::dynamics nlohmann_json::nlohmann_json)
endforeach()

# Dataset generation on MPI ranks, end to end through `mpirun -n 3 ecotraj dataset`.
if(ECOTRAJ_WITH_MPI AND TARGET ecotraj AND MPIEXEC_EXECUTABLE)
  add_test(NAME DatasetOnMpiRanks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_dataset_test.sh $<TARGET_FILE:ecotraj>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mpi
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi_work)
  set_tests_properties(DatasetOnMpiRanks PROPERTIES TIMEOUT 600)
endif()
