cmake_minimum_required(VERSION 3.22)
project(ecotraj VERSION 0.1.0 LANGUAGES CXX)

# Near-minimum-energy, fixed-time point-to-point trajectories for robot manipulators.
# Modules (one library each, dependencies point one way): dynamics <- ocp <- learning <- experiments.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BUILD_TESTING "Build the gtest suite" ON)
option(BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(ECOTRAJ_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)

# Warnings for our own targets only.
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
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)

# orocos_kdl ships variables, not an imported target.
find_library(ECOTRAJ_KDL_LIBRARY NAMES ${orocos_kdl_LIBRARIES} orocos-kdl REQUIRED)
add_library(ecotraj_kdl INTERFACE)
target_link_libraries(ecotraj_kdl INTERFACE ${ECOTRAJ_KDL_LIBRARY} Eigen3::Eigen)
target_include_directories(ecotraj_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
add_library(ecotraj::kdl ALIAS ecotraj_kdl)

# urdfdom ships variables, not an imported target.
add_library(ecotraj_urdfdom INTERFACE)
target_link_libraries(ecotraj_urdfdom INTERFACE ${urdfdom_LIBRARIES})
target_include_directories(ecotraj_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
add_library(ecotraj::urdfdom ALIAS ecotraj_urdfdom)

if(ECOTRAJ_NATIVE)
  add_compile_options(-march=native)
endif()

# Shipped robot models are found here unless a path is given (see dynamics/robot_loader.h).
set(ECOTRAJ_MODELS_DIR "${PROJECT_SOURCE_DIR}/dynamics/models")

add_subdirectory(dynamics)
add_subdirectory(ocp)
add_subdirectory(learning)

if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # ecotraj_add_test(<name> SOURCES <files...> LIBS <targets...>)
  function(ecotraj_add_test name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
                                          ecotraj::warnings)
    target_compile_definitions(${name} PRIVATE ECOTRAJ_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                               ECOTRAJ_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()
  add_subdirectory(tests)
endif()

add_subdirectory(experiments)
