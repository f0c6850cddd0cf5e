// The chain as KDL sees it: the reference implementation our algorithms are tested against, and
// the independent dynamics used by the SUNDIALS verifier. Our own urdfdom -> KDL conversion
// (kdl_parser is not used): one KDL::Segment per URDF joint, fixed joints as KDL::Joint::None,
// each segment's tip frame the URDF child-link frame, inertias in that frame.
#pragma once

#include <kdl/chain.hpp>

#include "ecotraj/dynamics/urdf_chain.h"

namespace ecotraj::dynamics {

KDL::Chain ToKdlChain(const UrdfChain& chain);

}  // namespace ecotraj::dynamics
