// The build without an MPI library: a Session cannot be made, so nothing runs on ranks.
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/mpi/mpi_generate.h"

namespace ecotraj::ocp::mpi {

bool Available() { return false; }

Session::Session() {
  throw DatasetError(
      "this ecotraj was built without MPI (configure with libopenmpi-dev installed and "
      "-DECOTRAJ_MPI=ON); started as " +
      std::to_string(LaunchedRanks()) + " ranks, every rank would solve every task");
}

Session::~Session() = default;

DatasetSummary GenerateDatasetOnRanks(Session&, const DatasetConfig&, const dynamics::Robot&,
                                      const GridExpansion&, const std::string&,
                                      const GenerateOptions&) {
  throw DatasetError("this ecotraj was built without MPI");
}

}  // namespace ecotraj::ocp::mpi
