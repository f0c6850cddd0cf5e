# Detection of what the Python module (python/) needs, before the ECOTRAJ_PYTHON option is
# declared: Debian's interpreter (/usr/bin/python3 unless Python3_EXECUTABLE is given, so that a
# pyenv or virtualenv python3 first on PATH is not picked), its development files and pybind11.
# Sets ECOTRAJ_PYTHON_DEFAULT to ON when all are found, else OFF with a status message.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter of the Python module")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(ECOTRAJ_PYTHON_DEFAULT ON)
else()
  set(ECOTRAJ_PYTHON_DEFAULT OFF)
  message(STATUS "ecotraj: the Python module is off (needs Python 3 development files and "
                 "pybind11: apt-get install python3-dev pybind11-dev python3-numpy)")
endif()
