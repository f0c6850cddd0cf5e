// The batched inverse dynamics against Rnea, state by state (its own correctness against KDL and
// closed forms is rnea_test.cc's). Run twice by CTest: with the AVX2 kernel where the CPU has it,
// and with ECOTRAJ_NO_AVX2 set (the baseline kernel).
#include "ecotraj/dynamics/rnea_batch.h"

#include <gtest/gtest.h>

#include <string>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "tests/allocation_counter.h"
#include "tests/dynamics/test_states.h"

namespace ecotraj::dynamics {
namespace {

using testing::StateSampler;

constexpr unsigned kSeed = 20261222;

// `count` seeded states in n x count matrices with a leading dimension of n + pad, and Rnea's
// torques and friction torques for each.
struct Batch {
  Batch(const Model& model, int count, int pad, unsigned seed)
      : ld(model.nv() + pad),
        q(ld, count),
        v(ld, count),
        a(ld, count),
        tau(model.nv(), count),
        friction(model.nv(), count),
        tau_static(model.nv(), count) {
    const int n = model.nv();
    StateSampler sampler(model, seed);
    Data data(model);
    q.setConstant(1e300);  // padding rows must not be read
    v.setConstant(1e300);
    a.setConstant(1e300);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    for (int g = 0; g < count; ++g) {
      const auto s = sampler.Next();
      // Some fast joints: the Coulomb term's tanh and the Coriolis terms away from their small
      // values.
      const Eigen::VectorXd vel = g % 3 == 0 ? Eigen::VectorXd(4.0 * s.v) : s.v;
      q.col(g).head(n) = s.q;
      v.col(g).head(n) = vel;
      a.col(g).head(n) = s.a;
      Rnea(model, data, s.q, vel, s.a);
      tau.col(g) = data.tau;
      friction.col(g) = data.tau_friction;
      tau_static.col(g) = Rnea(model, data, s.q, vel, zero);
    }
  }
  int ld;
  Eigen::MatrixXd q, v, a, tau, friction, tau_static;
};

double Scale(const Eigen::MatrixXd& m) { return std::max(1.0, m.cwiseAbs().maxCoeff()); }

class RneaBatchTest : public testing::ShippedRobotTest {};

TEST_P(RneaBatchTest, EveryColumnIsRneaOfItsState) {
  const Model& model = robot_.model;
  const RneaBatch batch(model);
  EXPECT_TRUE(batch.vectorized());
  Data data(model);
  const int n = model.nv();
  // Counts that fill the lanes, leave some empty, or are a single state; padded leading dimensions.
  for (const int count : {1, 2, 3, 4, 5, 7, 8, 13, 64, 1001}) {
    for (const int pad : {0, 3}) {
      const Batch b(model, count, pad, kSeed + static_cast<unsigned>(count + 17 * pad));
      Eigen::MatrixXd tau = Eigen::MatrixXd::Constant(n + pad, count + 1, 7.0);
      Eigen::MatrixXd friction = tau;
      batch.Compute(count, b.q.data(), b.v.data(), b.a.data(), b.ld, tau.data(), friction.data(),
                    n + pad, &data);
      const double err = (tau.topLeftCorner(n, count) - b.tau).cwiseAbs().maxCoeff();
      EXPECT_LE(err, 1e-12 * Scale(b.tau)) << "count " << count << " pad " << pad;
      const double err_f = (friction.topLeftCorner(n, count) - b.friction).cwiseAbs().maxCoeff();
      EXPECT_LE(err_f, 1e-12 * Scale(b.friction)) << "count " << count;
      // Nothing outside the outputs' columns and rows is written.
      EXPECT_TRUE((tau.col(count).array() == 7.0).all()) << "count " << count;
      if (pad > 0) {
        EXPECT_TRUE((tau.bottomRows(pad).array() == 7.0).all()) << "count " << count;
        EXPECT_TRUE((friction.bottomRows(pad).array() == 7.0).all()) << "count " << count;
      }
      // No accelerations = zero accelerations, and the friction output is optional.
      batch.Compute(count, b.q.data(), b.v.data(), nullptr, b.ld, tau.data(), nullptr, n + pad,
                    &data);
      const double err_s = (tau.topLeftCorner(n, count) - b.tau_static).cwiseAbs().maxCoeff();
      EXPECT_LE(err_s, 1e-12 * Scale(b.tau_static)) << "count " << count;
    }
  }
}

TEST_P(RneaBatchTest, DoesNotAllocate) {
  if (!ECOTRAJ_ALLOCATIONS_COUNTED) GTEST_SKIP() << "allocations are not counted under ASan";
  const Model& model = robot_.model;
  const RneaBatch batch(model);
  Data data(model);
  const Batch b(model, 37, 0, kSeed);
  Eigen::MatrixXd tau(model.nv(), 37), friction(model.nv(), 37);
  const long before = g_allocations;
  batch.Compute(37, b.q.data(), b.v.data(), b.a.data(), b.ld, tau.data(), friction.data(),
                model.nv(), &data);
  EXPECT_EQ(g_allocations - before, 0);
}

INSTANTIATE_TEST_SUITE_P(Shipped, RneaBatchTest, ::testing::Values("pendulum", "scara", "ur5e"));

// A joint about a general axis: the batch falls back to Rnea state by state.
TEST(RneaBatch, GeneralAxisFallsBackToRnea) {
  Robot robot = LoadRobot("ur5e");
  Model& model = robot.model;
  model.joint_axis[2] = Eigen::Vector3d(0.0, 0.6, 0.8);
  const RneaBatch batch(model);
  EXPECT_FALSE(batch.vectorized());
  Data data(model);
  const Batch b(model, 9, 1, kSeed + 5);
  Eigen::MatrixXd tau(model.nv(), 9), friction(model.nv(), 9);
  batch.Compute(9, b.q.data(), b.v.data(), b.a.data(), b.ld, tau.data(), friction.data(),
                model.nv(), &data);
  EXPECT_LE((tau - b.tau).cwiseAbs().maxCoeff(), 1e-12 * Scale(b.tau));
  EXPECT_LE((friction - b.friction).cwiseAbs().maxCoeff(), 1e-12 * Scale(b.friction));
}

}  // namespace
}  // namespace ecotraj::dynamics
