add_subdirectory(common)
add_subdirectory(dynamics)
add_subdirectory(ocp)
if(ECOTRAJ_BUILD_EXPERIMENTS)
  add_subdirectory(experiments)  # the command line and the reproduction chain
endif()
add_subdirectory(learning)
if(ECOTRAJ_FUZZ)
  add_subdirectory(fuzz)  # libFuzzer targets (tests/fuzz/README.md)
endif()

# The installed package: `cmake --install` into a scratch prefix, examples/ built against it
# (not in a sanitizer build: its flags are not part of the exported targets).
if(ECOTRAJ_BUILD_EXPERIMENTS AND NOT ECOTRAJ_SANITIZE)
  add_test(NAME InstalledPackage.ExamplesBuildAndRun
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK=${PROJECT_BINARY_DIR}/installed-package
                   -P ${PROJECT_SOURCE_DIR}/tests/install/check_installed_package.cmake)
  set_tests_properties(InstalledPackage.ExamplesBuildAndRun PROPERTIES TIMEOUT 600)
endif()
