#include "ecotraj/dynamics/kdl_chain.h"

#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

namespace ecotraj::dynamics {
namespace {

KDL::Frame ToKdl(const Eigen::Isometry3d& x) {
  const Eigen::Matrix3d& r = x.linear();
  return KDL::Frame(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0),
                                  r(2, 1), r(2, 2)),
                    KDL::Vector(x.translation()(0), x.translation()(1), x.translation()(2)));
}

KDL::RigidBodyInertia ToKdl(const BodyInertia& b) {
  const Eigen::Matrix3d& i = b.inertia;
  return KDL::RigidBodyInertia(
      b.mass, KDL::Vector(b.com(0), b.com(1), b.com(2)),
      KDL::RotationalInertia(i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2), i(1, 2)));
}

}  // namespace

KDL::Chain ToKdlChain(const UrdfChain& chain) {
  KDL::Chain out;
  for (const UrdfChainElement& e : chain.elements) {
    const KDL::Frame origin = ToKdl(e.origin);
    KDL::Joint joint(e.joint_name, KDL::Joint::None);
    if (e.type != UrdfChainElement::Type::kFixed) {
      const KDL::Vector axis = origin.M * KDL::Vector(e.axis(0), e.axis(1), e.axis(2));
      joint = KDL::Joint(e.joint_name, origin.p, axis, KDL::Joint::RotAxis);
    }
    out.addSegment(KDL::Segment(e.child_link, joint, origin, ToKdl(e.child_inertia)));
  }
  return out;
}

}  // namespace ecotraj::dynamics
