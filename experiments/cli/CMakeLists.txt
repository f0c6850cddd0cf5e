# The `ecotraj` command line. Commands live in a library so the tests can run them in-process.
add_library(ecotraj_cli STATIC
  cli.cc
  commands.cc
  dataset_command.cc
  dynamics_command.cc
  limits_json.cc
  parse.cc
  plan_batch.cc
  plan_command.cc
  reproduce_command.cc
  solve_command.cc
  train_command.cc
  trajectory_csv.cc
)
add_library(ecotraj::cli ALIAS ecotraj_cli)
target_include_directories(ecotraj_cli PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(ecotraj_cli
  PUBLIC ecotraj::dynamics ecotraj::ocp ecotraj::ocp_ipopt ecotraj::dataset ecotraj::dataset_mpi ecotraj::learning
         ecotraj::planner
         ecotraj::reproduce
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json ecotraj::warnings)
target_compile_definitions(ecotraj_cli PRIVATE ECOTRAJ_VERSION="${PROJECT_VERSION}")

add_executable(ecotraj main.cc)
target_link_libraries(ecotraj PRIVATE ecotraj::cli ecotraj::warnings)
set_target_properties(ecotraj PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS ecotraj RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
