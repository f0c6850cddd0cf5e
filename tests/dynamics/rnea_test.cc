// Inverse dynamics, mass matrix, forward dynamics and kinematics against KDL and closed forms.
#include "ecotraj/dynamics/rnea.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <new>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "tests/allocation_counter.h"
#include "tests/dynamics/test_states.h"

namespace ecotraj::dynamics {
namespace {

using testing::RelativeError;
using testing::StateSampler;

constexpr int kStates = 1000;
constexpr unsigned kSeed = 20261214;

KDL::JntArray ToKdl(const Eigen::VectorXd& x) {
  KDL::JntArray out(x.size());
  out.data = x;
  return out;
}

class RobotTest : public testing::ShippedRobotTest {};

TEST_P(RobotTest, RneaMatchesKdlRne) {
  const Model& model = robot_.model;
  Data data(model);
  const Eigen::Vector3d g = model.gravity;
  KDL::ChainIdSolver_RNE kdl(*robot_.kdl_chain, KDL::Vector(g(0), g(1), g(2)));
  const KDL::Wrenches no_wrench(robot_.kdl_chain->getNrOfSegments(), KDL::Wrench::Zero());
  StateSampler sampler(model, kSeed);
  double worst = 0.0;
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    Rnea(model, data, s.q, s.v, s.a);
    KDL::JntArray tau_kdl(model.nv());
    ASSERT_GE(kdl.CartToJnt(ToKdl(s.q), ToKdl(s.v), ToKdl(s.a), no_wrench, tau_kdl), 0);
    const double err = RelativeError(data.tau_rigid_body, tau_kdl.data);
    worst = std::max(worst, err);
    ASSERT_LE(err, 1e-9) << "state " << k << " seed " << kSeed << " q=" << s.q.transpose();
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST_P(RobotTest, MassCoriolisGravityMatchKdlDynParam) {
  const Model& model = robot_.model;
  Data data(model);
  const Eigen::Vector3d g = model.gravity;
  KDL::ChainDynParam kdl(*robot_.kdl_chain, KDL::Vector(g(0), g(1), g(2)));
  StateSampler sampler(model, kSeed + 1);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    KDL::JntSpaceInertiaMatrix m_kdl(model.nv());
    KDL::JntArray coriolis(model.nv()), gravity(model.nv());
    ASSERT_GE(kdl.JntToMass(ToKdl(s.q), m_kdl), 0);
    ASSERT_GE(kdl.JntToCoriolis(ToKdl(s.q), ToKdl(s.v), coriolis), 0);
    ASSERT_GE(kdl.JntToGravity(ToKdl(s.q), gravity), 0);
    ComputeMassMatrix(model, data, s.q);
    ASSERT_LE(RelativeError(data.M, m_kdl.data), 1e-9) << "state " << k;
    Rnea(model, data, s.q, zero, zero);
    ASSERT_LE(RelativeError(data.tau_rigid_body, gravity.data), 1e-9) << "state " << k;
    const Eigen::VectorXd g_ours = data.tau_rigid_body;
    Rnea(model, data, s.q, s.v, zero);
    ASSERT_LE(RelativeError(data.tau_rigid_body - g_ours, coriolis.data), 1e-9) << "state " << k;
  }
}

TEST_P(RobotTest, ToolPoseMatchesKdlForwardKinematics) {
  const Model& model = robot_.model;
  Data data(model);
  KDL::ChainFkSolverPos_recursive fk(*robot_.kdl_chain);
  StateSampler sampler(model, kSeed + 2);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    ForwardKinematics(model, data, s.q);
    const Eigen::Isometry3d ours = ToolPose(model, data);
    KDL::Frame frame;
    ASSERT_GE(fk.JntToCart(ToKdl(s.q), frame), 0);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(ours.translation()(r), frame.p(r), 1e-12);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(ours.linear()(r, c), frame.M(r, c), 1e-12);
    }
  }
}

TEST_P(RobotTest, ForwardDynamicsInvertsInverseDynamics) {
  const Model& model = robot_.model;
  Data data(model);
  StateSampler sampler(model, kSeed + 3);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    const Eigen::VectorXd u = Rnea(model, data, s.q, s.v, s.a);
    ForwardDynamics(model, data, s.q, s.v, u);
    ASSERT_LE((data.ddq - s.a).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, s.a.norm()))
        << "state " << k;
  }
}

TEST_P(RobotTest, FrictionAndTotalTorque) {
  const Model& model = robot_.model;
  Data data(model);
  StateSampler sampler(model, kSeed + 4);
  for (int k = 0; k < 100; ++k) {
    const auto s = sampler.Next();
    Rnea(model, data, s.q, s.v, s.a);
    for (int i = 0; i < model.nv(); ++i) {
      const Actuator& act = model.actuators[i];
      double expected = act.viscous_friction * s.v(i);
      if (act.coulomb_friction > 0) {
        expected += act.coulomb_friction * std::tanh(s.v(i) / act.coulomb_smoothing);
      }
      EXPECT_DOUBLE_EQ(data.tau_friction(i), expected);
      EXPECT_DOUBLE_EQ(data.tau(i), data.tau_rigid_body(i) + data.tau_friction(i));
    }
  }
}

// The gravity torque is the gradient of the potential energy (central differences, h = 1e-6).
TEST_P(RobotTest, GravityTorqueIsThePotentialEnergyGradient) {
  const Model& model = robot_.model;
  Data data(model);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  StateSampler sampler(model, kSeed + 9);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    const Eigen::VectorXd g = Rnea(model, data, s.q, zero, zero);
    Eigen::VectorXd numeric(model.nv());
    for (int i = 0; i < model.nv(); ++i) {
      Eigen::VectorXd qp = s.q, qm = s.q;
      qp(i) += 1e-6;
      qm(i) -= 1e-6;
      numeric(i) = (PotentialEnergy(model, data, qp) - PotentialEnergy(model, data, qm)) / 2e-6;
    }
    ASSERT_LE((numeric - g).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + g.cwiseAbs().maxCoeff()))
        << "state " << k << " g = " << g.transpose() << " numeric " << numeric.transpose();
  }
}

TEST_P(RobotTest, AlgorithmsDoNotAllocate) {
  if (!ECOTRAJ_ALLOCATIONS_COUNTED) GTEST_SKIP() << "allocations are not counted under ASan";
  const Model& model = robot_.model;
  Data data(model);
  StateSampler sampler(model, kSeed + 5);
  const auto s = sampler.Next();
  const long before = g_allocations;
  for (int k = 0; k < 10; ++k) {
    Rnea(model, data, s.q, s.v, s.a);
    ComputeMassMatrix(model, data, s.q);
    ForwardDynamics(model, data, s.q, s.v, s.a);
    ForwardKinematics(model, data, s.q);
    ComputeRneaDerivatives(model, data, s.q, s.v, s.a);
  }
  EXPECT_EQ(g_allocations - before, 0);
}

INSTANTIATE_TEST_SUITE_P(Shipped, RobotTest, ::testing::Values("pendulum", "scara", "ur5e"));

TEST(Pendulum, MatchesClosedForm) {
  const Robot robot = LoadRobot("pendulum");
  Data data(robot.model);
  StateSampler sampler(robot.model, kSeed + 6);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    Rnea(robot.model, data, s.q, s.v, s.a);
    const double expected = 1.0 * s.a(0) + 0.1 * s.v(0) + 14.7 * std::sin(s.q(0));
    ASSERT_NEAR(data.tau(0), expected, 1e-12) << "state " << k;
    // V = m g l (1 - cos q) up to a constant: the difference to q = 0 is known in closed form.
    const double dv = PotentialEnergy(robot.model, data, s.q) -
                      PotentialEnergy(robot.model, data, Eigen::VectorXd::Zero(1));
    ASSERT_NEAR(dv, 14.7 * (1.0 - std::cos(s.q(0))), 1e-12) << "state " << k;
  }
}

TEST(Scara, MatchesClosedFormTwoLinkEquations) {
  const Robot robot = LoadRobot("scara");
  Data data(robot.model);
  const double m2 = 1.0, l1 = 0.5, lc1 = 0.25, lc2 = 0.25, i1 = 0.1, i2 = 0.1, m1 = 1.0, fv = 0.1;
  StateSampler sampler(robot.model, kSeed + 7);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    const double c2 = std::cos(s.q(1)), s2 = std::sin(s.q(1));
    const double m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2);
    const double m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
    const double m22 = i2 + m2 * lc2 * lc2;
    const double h = m2 * l1 * lc2 * s2;
    const double tau1 =
        m11 * s.a(0) + m12 * s.a(1) - h * (2 * s.v(0) * s.v(1) + s.v(1) * s.v(1)) + fv * s.v(0);
    const double tau2 = m12 * s.a(0) + m22 * s.a(1) + h * s.v(0) * s.v(0) + fv * s.v(1);
    Rnea(robot.model, data, s.q, s.v, s.a);
    ASSERT_NEAR(data.tau(0), tau1, 1e-12) << "state " << k;
    ASSERT_NEAR(data.tau(1), tau2, 1e-12) << "state " << k;
  }
}

TEST(RotorInertia, AddsReflectedInertiaToDiagonal) {
  Robot robot = LoadRobot("ur5e");
  Data data(robot.model);
  StateSampler sampler(robot.model, kSeed + 8);
  const auto s = sampler.Next();
  Rnea(robot.model, data, s.q, s.v, s.a);
  const Eigen::VectorXd tau0 = data.tau;
  const Eigen::MatrixXd m0 = ComputeMassMatrix(robot.model, data, s.q);
  for (int i = 0; i < robot.model.nv(); ++i)
    robot.model.actuators[i].reflected_inertia = 0.1 * (i + 1);
  Rnea(robot.model, data, s.q, s.v, s.a);
  ComputeMassMatrix(robot.model, data, s.q);
  for (int i = 0; i < robot.model.nv(); ++i) {
    EXPECT_NEAR(data.tau(i) - tau0(i), 0.1 * (i + 1) * s.a(i), 1e-12);
    EXPECT_NEAR(data.M(i, i) - m0(i, i), 0.1 * (i + 1), 1e-12);
  }
}

TEST(Power, JouleAndMechanicalParts) {
  const Robot robot = LoadRobot("scara");
  Eigen::Vector2d v(0.5, -2.0), u(3.0, 4.0);
  const Power p = ElectricalPower<double>(robot.model, v, u);
  EXPECT_DOUBLE_EQ(p.joule, 1.33e-3 * (9.0 + 16.0));
  EXPECT_DOUBLE_EQ(p.mechanical, 1.5 - 8.0);
  EXPECT_DOUBLE_EQ(p.total(), p.joule + p.mechanical);
}

}  // namespace
}  // namespace ecotraj::dynamics
