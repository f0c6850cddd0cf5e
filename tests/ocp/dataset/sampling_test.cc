// Sampling trajectories into dataset rows (ocp/dataset/sampling.h): the number of intervals,
// both ends included with xi = 0 and 1 exactly, the spline residual for the oracle's trajectory
// type and q - prior for any other, q = prior + residual to the bit, and bad arguments refused.
#include "ecotraj/ocp/dataset/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::ocp {
namespace {

uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// A 2-joint task and a spline trajectory of it with non-zero residual coefficients.
Task TwoJointTask() {
  return Task{(Eigen::VectorXd(2) << 0.2, -0.4).finished(),
              (Eigen::VectorXd(2) << 0.9, 0.7).finished(), 1.3};
}

ResidualSplineTrajectory Spline(const Task& task) {
  ResidualSplineTrajectory spline(task, 5, 4);
  Eigen::MatrixXd free(2, spline.num_free());
  for (int j = 0; j < free.cols(); ++j) free.col(j) << 0.1 * (j + 1), -0.05 * j;
  spline.SetFreeCoefficients(free);
  return spline;
}

// Any trajectory that is not a ResidualSplineTrajectory.
struct Wrapped : Trajectory {
  explicit Wrapped(const Trajectory& t) : inner(t) {}
  int nv() const override { return inner.nv(); }
  double tf() const override { return inner.tf(); }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    inner.Evaluate(t, q, v, a);
  }
  const Trajectory& inner;
};

TEST(Sampling, IntervalsIncludeBothEnds) {
  EXPECT_EQ(SampleIntervals(1.0, 20.0), 20);
  EXPECT_EQ(SampleIntervals(1.33, 20.0), 27);  // 26.6: the last interval is shorter
  EXPECT_EQ(SampleIntervals(0.3, 10.0), 3);    // 0.3 * 10 rounds to 3.0000000000000004
  EXPECT_EQ(SampleIntervals(1e-3, 20.0), 1);   // at least the two ends
  EXPECT_EQ(SampleIntervals(2.5, 50.0), 125);
}

TEST(Sampling, SplineRowsHoldTheResidualAndThePrior) {
  const Task task = TwoJointTask();
  const ResidualSplineTrajectory spline = Spline(task);
  const SampleRows rows = SampleTrajectory(task, spline, 17.0, 9);
  ASSERT_EQ(rows.size(), 24);  // ceil(1.3 * 17) = 23 intervals
  ASSERT_EQ(rows.nv, 2);
  const CubicPrior prior(task.q0, task.qf, task.tf);
  Eigen::VectorXd q(2), v(2), a(2), p(2), pv(2), pa(2);
  for (int k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "row " << k);
    EXPECT_EQ(rows.traj[k], 9);
    EXPECT_EQ(rows.tf(k), task.tf);
    EXPECT_EQ(rows.t(k), k == 23 ? task.tf : k / 17.0);
    EXPECT_EQ(rows.xi(k), k == 23 ? 1.0 : rows.t(k) / task.tf);
    EXPECT_EQ(rows.q0.row(k), task.q0.transpose());
    EXPECT_EQ(rows.qf.row(k), task.qf.transpose());
    spline.Evaluate(rows.t(k), q, v, a);
    prior.Evaluate(rows.t(k), p, pv, pa);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(rows.q(k, i), q(i), 1e-12);
      EXPECT_NEAR(rows.prior(k, i), p(i), 1e-15);
      EXPECT_EQ(Bits(rows.q(k, i)), Bits(rows.prior(k, i) + rows.residual(k, i)));
    }
  }
  EXPECT_EQ(rows.xi(0), 0.0);
  EXPECT_EQ(rows.residual.row(0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(rows.residual.row(23).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(rows.residual.cwiseAbs().maxCoeff(), 1e-3) << "the residual is not the spline's";
}

TEST(Sampling, AnyOtherTrajectoryGivesQMinusPrior) {
  const Task task = TwoJointTask();
  const ResidualSplineTrajectory spline = Spline(task);
  const SampleRows exact = SampleTrajectory(task, spline, 17.0, 0);
  const SampleRows rows = SampleTrajectory(task, Wrapped(spline), 17.0, 0);
  ASSERT_EQ(rows.size(), exact.size());
  EXPECT_EQ(rows.t, exact.t);
  EXPECT_EQ(rows.xi, exact.xi);
  EXPECT_LE((rows.residual - exact.residual).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((rows.q - exact.q).cwiseAbs().maxCoeff(), 1e-14);
  for (int k = 0; k < rows.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(Bits(rows.q(k, i)), Bits(rows.prior(k, i) + rows.residual(k, i)));
    }
  }
}

TEST(Sampling, BadArgumentsAreRefused) {
  const Task task = TwoJointTask();
  const ResidualSplineTrajectory spline = Spline(task);
  for (double rate : {0.0, -5.0, std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(SampleTrajectory(task, spline, rate, 0), InvalidArgument) << rate;
  }
  Task other = task;
  other.tf = 2.0;
  EXPECT_THROW(SampleTrajectory(other, spline, 17.0, 0), InvalidArgument);
  other = task;
  other.qf(0) += 0.1;
  EXPECT_THROW(SampleTrajectory(other, spline, 17.0, 0), InvalidArgument);
  other = task;
  other.q0 = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(SampleTrajectory(other, spline, 17.0, 0), InvalidArgument);
}

}  // namespace
}  // namespace ecotraj::ocp
