// Seeded random tasks inside the paper's training ranges, for benchmarks and experiments.
//   pendulum: q0, qf in [-pi/4, pi/4], tf in [1.0, 1.5] s
//   scara:    q1 in [0, pi], q2 in [0, 3 pi/4], tf in [2.5, 3.5] s
//   ur5e:     each joint within +-0.6 rad of (0, -1.57, 1.57, -1.57, -1.57, 0), tf in [2.5, 3.0] s
//   other:    each joint uniform in its limits clipped to [-1, 1] rad, tf in [1, 3] s
// and DrawNearHome: wider and faster tasks, each joint within +-0.6 rad of a home configuration.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::experiments {

// The UR5e's training home, rad: the centre of its TaskSampler tasks.
inline constexpr double kUr5eHome[6] = {0.0, -1.57, 1.57, -1.57, -1.57, 0.0};

// A home configuration of `robot`: the UR5e's training home; for other robots the centre of
// each joint's limits clipped to [-1, 1] rad (0 for a joint without position limits).
inline Eigen::VectorXd HomeConfiguration(const dynamics::Robot& robot) {
  const int n = robot.model.nv();
  Eigen::VectorXd home(n);
  for (int i = 0; i < n; ++i) {
    if (robot.name == "ur5e" && n == 6) {
      home(i) = kUr5eHome[i];
    } else {
      const auto& l = robot.model.limits[i];
      home(i) = 0.5 * (std::max(l.lower, -1.0) + std::min(l.upper, 1.0));
    }
  }
  return home;
}

// One task near `home` from `rng`: tf uniform in [tf_min, tf_max] s, then per joint i the start
// and the goal each uniform within +-kNearHomeHalfWidth rad of home(i) (in this order, so a seed
// gives the same tasks everywhere). limits_sweep's tasks (tf in [0.2, 1.5] s) and the limits
// stage's "wide" set (tf in [0.5, 1.5] s).
inline constexpr double kNearHomeHalfWidth = 0.6;
inline ocp::Task DrawNearHome(const Eigen::VectorXd& home, double tf_min, double tf_max,
                              std::mt19937& rng) {
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const int n = static_cast<int>(home.size());
  ocp::Task task{Eigen::VectorXd(n), Eigen::VectorXd(n), uniform(tf_min, tf_max)};
  for (int i = 0; i < n; ++i) {
    task.q0(i) = home(i) + uniform(-kNearHomeHalfWidth, kNearHomeHalfWidth);
    task.qf(i) = home(i) + uniform(-kNearHomeHalfWidth, kNearHomeHalfWidth);
  }
  return task;
}

class TaskSampler {
 public:
  TaskSampler(const dynamics::Robot& robot, unsigned seed) : robot_(robot), rng_(seed) {}

  ocp::Task Next() {
    const int n = robot_.model.nv();
    ocp::Task task{Eigen::VectorXd(n), Eigen::VectorXd(n), 0.0};
    auto uniform = [&](double lo, double hi) {
      return std::uniform_real_distribution<double>(lo, hi)(rng_);
    };
    const std::string& name = robot_.name;
    for (int i = 0; i < n; ++i) {
      for (Eigen::VectorXd* q : {&task.q0, &task.qf}) {
        if (name == "pendulum") {
          (*q)(i) = uniform(-M_PI / 4, M_PI / 4);
        } else if (name == "scara") {
          (*q)(i) = i == 0 ? uniform(0.0, M_PI) : uniform(0.0, 0.75 * M_PI);
        } else if (name == "ur5e") {
          (*q)(i) = kUr5eHome[i] + uniform(-kNearHomeHalfWidth, kNearHomeHalfWidth);
        } else {
          const auto& l = robot_.model.limits[i];
          (*q)(i) = uniform(std::max(l.lower, -1.0), std::min(l.upper, 1.0));
        }
      }
    }
    task.tf = name == "pendulum" ? uniform(1.0, 1.5)
              : name == "scara"  ? uniform(2.5, 3.5)
              : name == "ur5e"   ? uniform(2.5, 3.0)
                                 : uniform(1.0, 3.0);
    return task;
  }

 private:
  const dynamics::Robot& robot_;
  std::mt19937 rng_;
};

}  // namespace ecotraj::experiments
