# Dataset generation on MPI ranks (target ecotraj::dataset_mpi): mpi_generate.h. Built with the
# MPI library when one is found (Debian: libopenmpi-dev) and ECOTRAJ_MPI is on; otherwise the
# same interface refuses to run on ranks (without_mpi.cc), so callers need no #ifdef.
option(ECOTRAJ_MPI "Build dataset generation on MPI ranks (needs an MPI library)" ON)
if(ECOTRAJ_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C interface, without the deprecated C++ bindings
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(STATUS "ecotraj: no MPI library found; dataset generation on MPI ranks is off")
  endif()
endif()
if(ECOTRAJ_MPI AND MPI_CXX_FOUND)
  ecotraj_add_library(dataset_mpi
    SOURCES launched_ranks.cc mpi_generate.cc
    PUBLIC ecotraj::dataset
    PRIVATE MPI::MPI_CXX nlohmann_json::nlohmann_json)
  set(ECOTRAJ_WITH_MPI ON CACHE INTERNAL "dataset generation on MPI ranks is built")
else()
  ecotraj_add_library(dataset_mpi
    SOURCES launched_ranks.cc without_mpi.cc
    PUBLIC ecotraj::dataset)
  set(ECOTRAJ_WITH_MPI OFF CACHE INTERNAL "dataset generation on MPI ranks is built")
endif()
