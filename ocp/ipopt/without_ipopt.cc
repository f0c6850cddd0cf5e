// The build without IPOPT: the IpoptOracle interface exists, and refuses to be made.
#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/ipopt/backend.h"

namespace ecotraj::ocp::ipopt_detail {

bool BackendAvailable() { return false; }

std::string BackendVersion() { return ""; }

BackendResult RunIpopt(Transcription&, const std::vector<double>&, const IpoptOptions&, bool) {
  throw Error("this ecotraj was built without IPOPT");
}

}  // namespace ecotraj::ocp::ipopt_detail
