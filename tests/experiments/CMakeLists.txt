add_subdirectory(cli)
ecotraj_add_test(report_test SOURCES report_test.cc LIBS ecotraj::report)
ecotraj_add_test(reproduce_test SOURCES reproduce_test.cc
                 LIBS ecotraj::cli ecotraj::report nlohmann_json::nlohmann_json)
ecotraj_add_test(limits_stage_test SOURCES limits_stage_test.cc
                 LIBS ecotraj::reproduce ecotraj::report)

# The Slurm recipes of experiments/cluster/, run with the variables Slurm sets.
if(TARGET ecotraj)
  set(mpi_dir "")
  if(ECOTRAJ_WITH_MPI AND MPIEXEC_EXECUTABLE)
    get_filename_component(mpi_dir ${MPIEXEC_EXECUTABLE} DIRECTORY)
  endif()
  add_test(NAME ClusterRecipes
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_recipe_test.sh $<TARGET_FILE:ecotraj>
                   ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/ocp/dataset/mpi/scara_grid.json
                   ${CMAKE_CURRENT_BINARY_DIR}/cluster_work ${mpi_dir})
  set_tests_properties(ClusterRecipes PROPERTIES TIMEOUT 600)
endif()
