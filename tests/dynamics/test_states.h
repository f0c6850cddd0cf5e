// Seeded random robot states and the shipped-robot fixture shared by the dynamics tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/dynamics/robot_loader.h"

namespace ecotraj::dynamics::testing {

struct State {
  Eigen::VectorXd q, v, a;
};

/// Positions uniform in the joint limits (clipped to [-pi, pi]), velocities in [-2, 2] rad/s,
/// accelerations in [-5, 5] rad/s^2.
class StateSampler {
 public:
  StateSampler(const Model& model, unsigned seed) : model_(model), rng_(seed) {}
  State Next() {
    const int n = model_.nv();
    State s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
    for (int i = 0; i < n; ++i) {
      const double lo = std::max(model_.limits[i].lower, -M_PI);
      const double hi = std::min(model_.limits[i].upper, M_PI);
      s.q(i) = std::uniform_real_distribution<double>(lo, hi)(rng_);
      s.v(i) = std::uniform_real_distribution<double>(-2.0, 2.0)(rng_);
      s.a(i) = std::uniform_real_distribution<double>(-5.0, 5.0)(rng_);
    }
    return s;
  }

 private:
  const Model& model_;
  std::mt19937 rng_;
};

inline double RelativeError(const Eigen::MatrixXd& ours, const Eigen::MatrixXd& reference) {
  return (ours - reference).cwiseAbs().maxCoeff() / std::max(1.0, reference.cwiseAbs().maxCoeff());
}

/// A test over shipped robots: the parameter is the robot's name, loaded into robot_ by SetUp.
class ShippedRobotTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { robot_ = LoadRobot(GetParam()); }
  Robot robot_;
};

}  // namespace ecotraj::dynamics::testing
