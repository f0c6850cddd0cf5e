# Installs the build into a scratch prefix, builds examples/ against it as an outside project
# would (find_package(ecotraj)), and runs every example. Fails on the first step that fails.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK=... -P check_installed_package.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_installed_package: -D${var}= is required")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)

function(run what)
  cmake_parse_arguments(ARG "" "EXPECT" "COMMAND" ${ARGN})
  execute_process(COMMAND ${ARG_COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  if(ARG_EXPECT AND NOT out MATCHES "${ARG_EXPECT}")
    message(FATAL_ERROR "${what}: output does not match '${ARG_EXPECT}':\n${out}")
  endif()
  message(STATUS "${what}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("install" COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
# Nothing of the build or source tree may be needed from here on.
run("configure examples" COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples -B ${WORK}/build
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run("build examples" COMMAND ${CMAKE_COMMAND} --build ${WORK}/build -j2)

run("solve_task" COMMAND ${WORK}/build/solve_task pendulum EXPECT "pendulum: converged")
run("own_robot" COMMAND ${WORK}/build/own_robot EXPECT "two_link_arm: 2 joints")

# The installed command line makes a dataset and a model; the example plans with it.
run("ecotraj dataset" COMMAND ${prefix}/bin/ecotraj dataset --robot pendulum --out ${WORK}/data
    --sets grid)
run("ecotraj train" COMMAND ${prefix}/bin/ecotraj train --robot pendulum --data ${WORK}/data
    --model nn --members 3 --hidden 16,16 --max-iterations 200 --out ${WORK}/nn.json)
run("plan_from_model" COMMAND ${WORK}/build/plan_from_model ${WORK}/nn.json pendulum
    -0.5 0.7 1.2 EXPECT "saving [0-9.]+ %")
