# libFuzzer targets: one per parser of user-supplied bytes (tests/fuzz/README.md). Built with
# ECOTRAJ_FUZZ=ON (clang only), which instruments every target for coverage; run them with
# .ci/fuzz.sh. Each target's seed corpus is corpus/<target>/.
#
# ecotraj_add_fuzzer(<target> LIBS <libs...>): fuzz_<target> from <target>_fuzzer.cc.
function(ecotraj_add_fuzzer target)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${target} ${target}_fuzzer.cc)
  target_link_libraries(fuzz_${target} PRIVATE ${ARG_LIBS} ecotraj::warnings)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  ${PROJECT_BINARY_DIR}/fuzz)
  # Every seed of the corpus is run once in the test suite (no fuzzing: a regression check).
  add_test(NAME Fuzz.${target}.Corpus
           COMMAND fuzz_${target} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
endfunction()

ecotraj_add_fuzzer(robot_loader LIBS ecotraj::dynamics)
ecotraj_add_fuzzer(model_file LIBS ecotraj::planner ecotraj::learning nlohmann_json::nlohmann_json)
ecotraj_add_fuzzer(samples_file LIBS ecotraj::dataset)
ecotraj_add_fuzzer(dataset_config LIBS ecotraj::dataset)
if(ECOTRAJ_BUILD_EXPERIMENTS)
  ecotraj_add_fuzzer(cli_parse LIBS ecotraj::cli)
endif()
