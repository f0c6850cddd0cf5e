// Analytic RNEA derivatives against central finite differences and against ceres::Jet.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "ecotraj/dynamics/rnea_impl.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "tests/dynamics/test_states.h"

namespace ecotraj::dynamics {
namespace {

using testing::RelativeError;
using testing::StateSampler;

constexpr int kStates = 1000;
constexpr unsigned kSeed = 7001;
constexpr int kMaxDof = 6;
using Jet = ceres::Jet<double, 3 * kMaxDof>;

class DerivativesTest : public testing::ShippedRobotTest {};

TEST_P(DerivativesTest, MatchCentralFiniteDifferences) {
  const Model& model = robot_.model;
  const int n = model.nv();
  Data data(model), scratch(model);
  StateSampler sampler(model, kSeed);
  const double h = 1e-6;
  double worst = 0.0;
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    ComputeRneaDerivatives(model, data, s.q, s.v, s.a);
    Eigen::MatrixXd fd_q(n, n), fd_v(n, n), fd_a(n, n);
    for (int j = 0; j < n; ++j) {
      for (int which = 0; which < 3; ++which) {
        Eigen::VectorXd qp = s.q, qm = s.q, vp = s.v, vm = s.v, ap = s.a, am = s.a;
        Eigen::VectorXd& xp = which == 0 ? qp : which == 1 ? vp : ap;
        Eigen::VectorXd& xm = which == 0 ? qm : which == 1 ? vm : am;
        xp(j) += h;
        xm(j) -= h;
        const Eigen::VectorXd tp = Rnea(model, scratch, qp, vp, ap);
        const Eigen::VectorXd tm = Rnea(model, scratch, qm, vm, am);
        Eigen::MatrixXd& fd = which == 0 ? fd_q : which == 1 ? fd_v : fd_a;
        fd.col(j) = (tp - tm) / (2 * h);
      }
    }
    const double e = std::max({RelativeError(data.dtau_dq, fd_q), RelativeError(data.dtau_dv, fd_v),
                               RelativeError(data.M, fd_a)});
    worst = std::max(worst, e);
    ASSERT_LE(e, 1e-6) << "state " << k << " seed " << kSeed << " q=" << s.q.transpose()
                       << "\nanalytic dq\n"
                       << data.dtau_dq << "\nfd dq\n"
                       << fd_q << "\nanalytic dv\n"
                       << data.dtau_dv << "\nfd dv\n"
                       << fd_v;
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST_P(DerivativesTest, MatchJetDifferentiation) {
  const Model& model = robot_.model;
  const int n = model.nv();
  ASSERT_LE(n, kMaxDof);
  Data data(model);
  DataTpl<Jet> jet_data(model);
  StateSampler sampler(model, kSeed + 1);
  for (int k = 0; k < kStates; ++k) {
    const auto s = sampler.Next();
    ComputeRneaDerivatives(model, data, s.q, s.v, s.a);
    VectorXT<Jet> q(n), v(n), a(n);
    for (int i = 0; i < n; ++i) {
      q(i) = Jet(s.q(i), i);
      v(i) = Jet(s.v(i), kMaxDof + i);
      a(i) = Jet(s.a(i), 2 * kMaxDof + i);
    }
    Rnea<Jet>(model, jet_data, q, v, a);
    Eigen::MatrixXd jq(n, n), jv(n, n), ja(n, n);
    for (int r = 0; r < n; ++r) {
      EXPECT_NEAR(jet_data.tau(r).a, data.tau(r), 1e-12);
      for (int c = 0; c < n; ++c) {
        jq(r, c) = jet_data.tau(r).v(c);
        jv(r, c) = jet_data.tau(r).v(kMaxDof + c);
        ja(r, c) = jet_data.tau(r).v(2 * kMaxDof + c);
      }
    }
    ASSERT_LE(RelativeError(data.dtau_dq, jq), 1e-9) << "state " << k;
    ASSERT_LE(RelativeError(data.dtau_dv, jv), 1e-9) << "state " << k;
    ASSERT_LE(RelativeError(data.M, ja), 1e-9) << "state " << k;
  }
}

TEST_P(DerivativesTest, TorquesEqualRnea) {
  const Model& model = robot_.model;
  Data data(model), reference(model);
  StateSampler sampler(model, kSeed + 2);
  for (int k = 0; k < 100; ++k) {
    const auto s = sampler.Next();
    ComputeRneaDerivatives(model, data, s.q, s.v, s.a);
    Rnea(model, reference, s.q, s.v, s.a);
    // Two implementations (root-frame pass vs joint-local Rnea) agree to rounding.
    ASSERT_LE(RelativeError(data.tau, reference.tau), 1e-12) << "state " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, DerivativesTest, ::testing::Values("pendulum", "scara", "ur5e"));

}  // namespace
}  // namespace ecotraj::dynamics
