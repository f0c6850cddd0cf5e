# The IPOPT peer of the oracle (target ecotraj::ocp_ipopt): ipopt_oracle.h. Built with IPOPT
# (Debian: coinor-libipopt-dev, MUMPS from libmumps-seq) when pkg-config finds ipopt.pc and
# ECOTRAJ_IPOPT is on; otherwise the same interface refuses to be made (without_ipopt.cc), so
# callers need no #ifdef. The transcription itself (transcription.h) is built either way.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
endif()
option(ECOTRAJ_IPOPT "Build the IPOPT peer of the oracle (needs coinor-libipopt-dev)" ON)
if(ECOTRAJ_IPOPT AND NOT IPOPT_FOUND)
  message(STATUS "ecotraj: IPOPT not found (pkg-config ipopt); the IPOPT peer of the oracle is off")
endif()
if(ECOTRAJ_IPOPT AND IPOPT_FOUND)
  message(STATUS "ecotraj: IPOPT ${IPOPT_VERSION} found; the IPOPT peer of the oracle is on")
  ecotraj_add_library(ocp_ipopt
    SOURCES ipopt_oracle.cc transcription.cc with_ipopt.cc
    PUBLIC ecotraj::ocp
    PRIVATE PkgConfig::IPOPT)
  set(ECOTRAJ_WITH_IPOPT ON CACHE INTERNAL "the IPOPT peer of the oracle is built")
else()
  ecotraj_add_library(ocp_ipopt
    SOURCES ipopt_oracle.cc transcription.cc without_ipopt.cc
    PUBLIC ecotraj::ocp)
  set(ECOTRAJ_WITH_IPOPT OFF CACHE INTERNAL "the IPOPT peer of the oracle is built")
endif()
