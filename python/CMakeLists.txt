# The Python module `ecotraj` (pybind11): the package python/ecotraj/ and the compiled extension
# ecotraj._ecotraj, linked to the ecotraj shared libraries. In the build tree the package is
# assembled in ${PROJECT_BINARY_DIR}/python (PYTHONPATH=build/python); `cmake --install` puts
# it in ECOTRAJ_PYTHON_INSTALL_DIR (default lib/python3.X/dist-packages under the prefix, on
# Debian's sys.path for /usr/local) with an RPATH to the installed libraries.
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "ECOTRAJ_PYTHON needs Python 3 development files and pybind11 "
                      "(apt-get install python3-dev pybind11-dev python3-numpy)")
endif()

set(ECOTRAJ_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package (relative to the prefix)")
set(package_dir ${PROJECT_BINARY_DIR}/python/ecotraj)

pybind11_add_module(ecotraj_python MODULE
  src/module.cc
  src/convert.cc
  src/robot_bindings.cc
  src/solve_bindings.cc
  src/planner_bindings.cc
  src/learning_bindings.cc)
target_link_libraries(ecotraj_python PRIVATE ecotraj::planner ecotraj::learning ecotraj::dataset
                                             ecotraj::ocp ecotraj::dynamics ecotraj::base
                                             ecotraj::warnings)
target_include_directories(ecotraj_python PRIVATE ${PROJECT_BINARY_DIR}/include)
target_compile_definitions(ecotraj_python PRIVATE ECOTRAJ_VERSION="${PROJECT_VERSION}")
# The installed extension finds the libraries relative to itself.
file(RELATIVE_PATH libs_from_package
     ${CMAKE_INSTALL_PREFIX}/${ECOTRAJ_PYTHON_INSTALL_DIR}/ecotraj
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
set_target_properties(ecotraj_python PROPERTIES
  OUTPUT_NAME _ecotraj
  LIBRARY_OUTPUT_DIRECTORY ${package_dir}
  INSTALL_RPATH "$ORIGIN/${libs_from_package}")

# The pure-Python part of the package, copied beside the extension at build time.
set(package_files __init__.py _ecotraj.pyi py.typed)
set(copied)
foreach(f ${package_files})
  add_custom_command(OUTPUT ${package_dir}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/ecotraj/${f}
                             ${package_dir}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ecotraj/${f})
  list(APPEND copied ${package_dir}/${f})
endforeach()
add_custom_target(ecotraj_python_package ALL DEPENDS ${copied})
add_dependencies(ecotraj_python ecotraj_python_package)

install(TARGETS ecotraj_python LIBRARY DESTINATION ${ECOTRAJ_PYTHON_INSTALL_DIR}/ecotraj)
list(TRANSFORM package_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ecotraj/)
install(FILES ${package_files} DESTINATION ${ECOTRAJ_PYTHON_INSTALL_DIR}/ecotraj)

# The pytest suite, run by ctest after the C++ tests (a few seconds). The command line, when
# built, is compared against.
if(ECOTRAJ_BUILD_TESTS)
  set(cli_env "")
  if(TARGET ecotraj)
    set(cli_env "ECOTRAJ_CLI=$<TARGET_FILE:ecotraj>")
  endif()
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python_tests PROPERTIES
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;${cli_env}")
endif()
