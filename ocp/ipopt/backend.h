// The solver behind IpoptOracle: IPOPT with MUMPS (with_ipopt.cc) or, in a build without IPOPT,
// a stub that refuses (without_ipopt.cc). No IPOPT type here.
#pragma once

#include <string>
#include <vector>

#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "ecotraj/ocp/ipopt/transcription.h"

namespace ecotraj::ocp::ipopt_detail {

struct BackendResult {
  SolveStatus status = SolveStatus::kFailed;  ///< from IPOPT's return code alone
  std::string message;                        ///< IPOPT's return code, by name
  int iterations = 0;
  double initial_objective = 0.0;
  double final_objective = 0.0;
  std::vector<double> x;  ///< the last iterate (empty when IPOPT returned none)
};

bool BackendAvailable();
std::string BackendVersion();

/// Solves `nlp` from x0 with IPOPT. Throws ecotraj::Error without IPOPT.
/// warm: x0 is a warm start (IpoptOptions::warm_start_mu_init).
BackendResult RunIpopt(Transcription& nlp, const std::vector<double>& x0,
                       const IpoptOptions& options, bool warm);

}  // namespace ecotraj::ocp::ipopt_detail
