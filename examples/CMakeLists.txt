# ecotraj examples: a project of its own, built against an installed ecotraj.
#   cmake --install build --prefix P
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=P && cmake --build build-examples
cmake_minimum_required(VERSION 3.22)
project(ecotraj_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(ecotraj 0.1 REQUIRED)

# Solve one task with the oracle (minimum-energy trajectory, verified by simulation).
add_executable(solve_task solve_task.cc)
target_link_libraries(solve_task PRIVATE ecotraj::ocp)

# Load a robot of your own (URDF + actuator file) and evaluate its dynamics and power.
add_executable(own_robot own_robot.cc)
target_link_libraries(own_robot PRIVATE ecotraj::dynamics)
target_compile_definitions(own_robot PRIVATE
    EXAMPLE_URDF="${CMAKE_CURRENT_SOURCE_DIR}/two_link_arm.urdf")

# Plan with a learned planner from a model file (`ecotraj train` writes one).
add_executable(plan_from_model plan_from_model.cc)
target_link_libraries(plan_from_model PRIVATE ecotraj::planner)
