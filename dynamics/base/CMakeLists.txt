# What every module needs and none owns: atomic files, content hashes, exact number formatting,
# the parallel loop, the error hierarchy and where the installed data lives.
ecotraj_add_library(base
  SOURCES atomic_file.cc format.cc hash.cc install_paths.cc json_keys.cc
  PUBLIC Threads::Threads
  PRIVATE ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json)
# The data is found from the library's own location: <libdir>/<ECOTRAJ_LIB_TO_SHARE>/ecotraj,
# the same relative path in the build tree and an installed prefix.
file(RELATIVE_PATH _lib_to_share ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR})
target_compile_definitions(ecotraj_base PRIVATE
    ECOTRAJ_LIB_TO_SHARE="${_lib_to_share}"
    ECOTRAJ_BUILD_SHARE_DIR="${PROJECT_BINARY_DIR}/share/ecotraj")
