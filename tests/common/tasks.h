// Seeded random point-to-point tasks for property tests over many tasks.
#pragma once

#include <Eigen/Core>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/ocp/task.h"

namespace ecotraj::test {

/// Draws tasks with every q0_i and qf_i uniform in [q_lo, q_hi] and tf uniform in
/// [tf_lo, tf_hi] from one std::mt19937 seeded with `seed`, in a fixed order per task (tf, then
/// q0_i, qf_i joint by joint), so a seed names the same tasks in every test and on every
/// platform with the same standard library.
class TaskSampler {
 public:
  TaskSampler(int nv, double q_lo, double q_hi, double tf_lo, double tf_hi, unsigned seed)
      : nv_(nv), q_(q_lo, q_hi), tf_(tf_lo, tf_hi), rng_(seed) {}

  ocp::Task Next() {
    ocp::Task task{Eigen::VectorXd(nv_), Eigen::VectorXd(nv_), tf_(rng_)};
    for (int i = 0; i < nv_; ++i) task.q0(i) = q_(rng_), task.qf(i) = q_(rng_);
    return task;
  }
  std::vector<ocp::Task> Draw(int count) {
    std::vector<ocp::Task> tasks;
    for (int k = 0; k < count; ++k) tasks.push_back(Next());
    return tasks;
  }

 private:
  int nv_;
  std::uniform_real_distribution<double> q_, tf_;
  std::mt19937 rng_;
};

/// `count` tasks with q0, qf in [-spread, spread] per joint and tf in [tf_lo, tf_hi].
inline std::vector<ocp::Task> RandomTasks(int nv, int count, double spread, double tf_lo,
                                          double tf_hi, unsigned seed) {
  return TaskSampler(nv, -spread, spread, tf_lo, tf_hi, seed).Draw(count);
}

/// "q0 = (a, b), qf = (c, d), tf = t" at full precision, for failure messages.
inline std::string Describe(const ocp::Task& task) {
  std::ostringstream os;
  os.precision(17);
  const auto vec = [&](const Eigen::VectorXd& x) {
    os << "(";
    for (Eigen::Index i = 0; i < x.size(); ++i) os << (i ? ", " : "") << x(i);
    os << ")";
  };
  os << "q0 = ";
  vec(task.q0);
  os << ", qf = ";
  vec(task.qf);
  os << ", tf = " << task.tf;
  return os.str();
}

}  // namespace ecotraj::test
