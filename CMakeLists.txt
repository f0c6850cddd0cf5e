cmake_minimum_required(VERSION 3.22)
project(ecotraj VERSION 0.1.0 LANGUAGES CXX)

# Near-minimum-energy, fixed-time point-to-point trajectories for robot manipulators.
# Libraries (one per module; dependencies point one way):
#   ecotraj::base <- ecotraj::dynamics <- ecotraj::ocp <- ecotraj::dataset <- ecotraj::learning
#   <- ecotraj::planner <- ecotraj::active_learning   (installed, exported)
#   experiments: the `ecotraj` command line (installed), the reproduction chain, benchmarks.
# Public headers are included as "ecotraj/<module>/<file>.h" in the tree and when installed.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BUILD_SHARED_LIBS "Build the ecotraj libraries as shared libraries" ON)
option(ECOTRAJ_BUILD_TESTS "Build the gtest suite" ${PROJECT_IS_TOP_LEVEL})
option(ECOTRAJ_BUILD_EXPERIMENTS "Build the ecotraj command line and the experiments"
       ${PROJECT_IS_TOP_LEVEL})
option(ECOTRAJ_BUILD_BENCHMARKS "Build the Google Benchmark programs (with the experiments)"
       ${PROJECT_IS_TOP_LEVEL})
option(ECOTRAJ_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
set(ECOTRAJ_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined (the CI's second build)")
set(ECOTRAJ_NO_SANITIZE "" CACHE STRING
    "Checks left out of ECOTRAJ_SANITIZE's groups, e.g. alignment,null (-fno-sanitize=)")
option(ECOTRAJ_FUZZ "Build the libFuzzer targets of tests/fuzz/ (clang only, with the tests)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Build-tree layout mirrors the installed one: lib/, share/ecotraj/{models,datasets}, and
# include/ecotraj -> the source root, so "ecotraj/..." includes and the data directories are
# found the same way in both (see dynamics/base/install_paths.h).
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/include ${PROJECT_BINARY_DIR}/share/ecotraj)
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include/ecotraj SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/dynamics/models ${PROJECT_BINARY_DIR}/share/ecotraj/models
     SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/experiments/datasets
     ${PROJECT_BINARY_DIR}/share/ecotraj/datasets SYMBOLIC)
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Warnings for our own targets only (never exported).
add_library(ecotraj_warnings INTERFACE)
target_compile_options(ecotraj_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-unused-parameter)
add_library(ecotraj::warnings ALIAS ecotraj_warnings)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

# orocos_kdl and urdfdom ship variables, not imported targets. Both stay out of the public
# headers; the targets are exported only so that a static build links.
find_library(ECOTRAJ_KDL_LIBRARY NAMES ${orocos_kdl_LIBRARIES} orocos-kdl REQUIRED)
add_library(ecotraj_kdl INTERFACE)
target_link_libraries(ecotraj_kdl INTERFACE ${ECOTRAJ_KDL_LIBRARY} Eigen3::Eigen)
target_include_directories(ecotraj_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
add_library(ecotraj::kdl ALIAS ecotraj_kdl)
add_library(ecotraj_urdfdom INTERFACE)
target_link_libraries(ecotraj_urdfdom INTERFACE ${urdfdom_LIBRARIES})
target_include_directories(ecotraj_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
add_library(ecotraj::urdfdom ALIAS ecotraj_urdfdom)
set_target_properties(ecotraj_kdl PROPERTIES EXPORT_NAME kdl_internal)
set_target_properties(ecotraj_urdfdom PROPERTIES EXPORT_NAME urdfdom_internal)
install(TARGETS ecotraj_kdl ecotraj_urdfdom EXPORT ecotrajTargets)

if(ECOTRAJ_NATIVE)
  add_compile_options(-march=native)
endif()
if(ECOTRAJ_SANITIZE)
  add_compile_options(-fsanitize=${ECOTRAJ_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ECOTRAJ_SANITIZE})
  if(ECOTRAJ_NO_SANITIZE)
    add_compile_options(-fno-sanitize=${ECOTRAJ_NO_SANITIZE})
  endif()
endif()
if(ECOTRAJ_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ECOTRAJ_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Coverage feedback for libFuzzer from every target; only the fuzz targets link its main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ecotraj_add_library(<name> SOURCES <files...> [PUBLIC <libs...>] [PRIVATE <libs...>])
# A module library: target ecotraj_<name>, alias and export name ecotraj::<name>, "ecotraj/..."
# includes, installed and exported.
function(ecotraj_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(ecotraj_${name} ${ARG_SOURCES})
  add_library(ecotraj::${name} ALIAS ecotraj_${name})
  set_target_properties(ecotraj_${name} PROPERTIES EXPORT_NAME ${name}
                                                   VERSION ${PROJECT_VERSION}
                                                   SOVERSION ${PROJECT_VERSION_MAJOR})
  target_include_directories(ecotraj_${name} PUBLIC
      $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(ecotraj_${name} PUBLIC ${ARG_PUBLIC}
                        PRIVATE ${ARG_PRIVATE} $<BUILD_INTERFACE:ecotraj::warnings>)
  install(TARGETS ecotraj_${name} EXPORT ecotrajTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# ecotraj_install_headers(<module dir> [EXCLUDE <internal headers...>])
# Installs the module's public headers (recursively) to include/ecotraj/<module dir>/.
function(ecotraj_install_headers dir)
  cmake_parse_arguments(ARG "" "" "EXCLUDE" ${ARGN})
  set(excludes)
  foreach(h ${ARG_EXCLUDE})
    list(APPEND excludes PATTERN ${h} EXCLUDE)
  endforeach()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ecotraj/${dir}
          FILES_MATCHING PATTERN "*.h" ${excludes} PATTERN "models" EXCLUDE)
endfunction()

add_subdirectory(dynamics)
add_subdirectory(ocp)
add_subdirectory(learning)

install(DIRECTORY dynamics/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ecotraj/models
        FILES_MATCHING PATTERN "*.urdf" PATTERN "*.json" PATTERN "*.md")
install(DIRECTORY experiments/datasets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ecotraj/datasets
        FILES_MATCHING PATTERN "*.json" PATTERN "*.md")
install(EXPORT ecotrajTargets NAMESPACE ecotraj:: FILE ecotrajTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ecotraj)
# The package configuration (kept here: the top level holds only the design card's folders).
file(WRITE ${PROJECT_BINARY_DIR}/ecotraj-config.cmake.in [=[
# ecotraj package configuration: find_package(ecotraj REQUIRED) then link
#   ecotraj::planner (the real-time planner), ecotraj::active_learning,
#   ecotraj::learning (regressors), ecotraj::dataset (residual datasets), ecotraj::ocp (oracle),
#   ecotraj::dynamics (robots, rigid-body algorithms) or ecotraj::base (files, hashes).
@PACKAGE_INIT@

include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(Threads)
if(NOT @BUILD_SHARED_LIBS@)
  # A static build: the private dependencies are linked by the consumer.
  find_dependency(Ceres 2.1)
  find_dependency(SUNDIALS 6.4)
  find_dependency(nlohmann_json 3.10)
endif()

include("${CMAKE_CURRENT_LIST_DIR}/ecotrajTargets.cmake")
check_required_components(ecotraj)
]=])
configure_package_config_file(${PROJECT_BINARY_DIR}/ecotraj-config.cmake.in
                              ${PROJECT_BINARY_DIR}/ecotraj-config.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ecotraj)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ecotraj-config-version.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ecotraj-config.cmake
              ${PROJECT_BINARY_DIR}/ecotraj-config-version.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ecotraj)

if(ECOTRAJ_BUILD_EXPERIMENTS)
  add_subdirectory(experiments)
endif()

if(ECOTRAJ_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # ecotraj_add_test(<name> SOURCES <files...> LIBS <targets...>)
  function(ecotraj_add_test name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
                                          ecotraj::warnings)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    # The test files at -O1 in optimised builds (after the configuration's -O2/-O3, so it wins):
    # the libraries they check keep their flags and do the work; the test code is checks and
    # fixtures, a quarter faster to compile.
    target_compile_options(${name} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
    target_compile_definitions(${name} PRIVATE ECOTRAJ_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                               ECOTRAJ_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()
  add_subdirectory(tests)
endif()

# The Python module (python/): on by default when pybind11 and Python 3's development files are
# found; never in a sanitizer or fuzzing build (such a module cannot load into a plain
# interpreter).
include(python/detect.cmake)
option(ECOTRAJ_PYTHON "Build the Python module (python/)" ${ECOTRAJ_PYTHON_DEFAULT})
if(ECOTRAJ_PYTHON AND (ECOTRAJ_SANITIZE OR ECOTRAJ_FUZZ))
  message(STATUS "ecotraj: the Python module is off in a sanitizer or fuzzing build")
  set(ECOTRAJ_PYTHON OFF CACHE BOOL "Build the Python module (python/)" FORCE)
endif()
if(ECOTRAJ_PYTHON)
  add_subdirectory(python)
endif()
