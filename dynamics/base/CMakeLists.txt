# What every module needs and none owns: atomic files, content hashes, exact number formatting,
# the parallel loop, the error hierarchy and where the installed data lives.
ecotraj_add_library(base
  SOURCES atomic_file.cc format.cc hash.cc install_paths.cc
  PUBLIC Threads::Threads
  PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(ecotraj_base PRIVATE
    ECOTRAJ_BUILD_SHARE_DIR="${PROJECT_BINARY_DIR}/share/ecotraj")
