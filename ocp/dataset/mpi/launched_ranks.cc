#include <cstdlib>
#include <string>

#include "ecotraj/ocp/dataset/mpi/mpi_generate.h"

namespace ecotraj::ocp::mpi {

int LaunchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* value = std::getenv(name);
    if (value == nullptr || *value == '\0') continue;
    char* end = nullptr;
    const long n = std::strtol(value, &end, 10);
    if (*end == '\0' && n >= 1 && n <= 1 << 24) return static_cast<int>(n);
  }
  return 0;
}

}  // namespace ecotraj::ocp::mpi
