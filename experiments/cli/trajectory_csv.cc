#include "ecotraj/experiments/cli/trajectory_csv.h"

#include <cmath>
#include <sstream>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::cli {

std::string TrajectoryCsv(const dynamics::Model& model, const ocp::Trajectory& trajectory,
                          double rate_hz) {
  const int n = model.nv();
  std::ostringstream os;
  os.precision(17);
  os << "t";
  for (const char* name : {"q", "v", "a", "u"}) {
    for (int i = 1; i <= n; ++i) os << "," << name << "_" << i;
  }
  os << ",power_w\n";
  const double tf = trajectory.tf();
  const int steps = std::max(1, static_cast<int>(std::ceil(tf * rate_hz - 1e-9)));
  dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  for (int k = 0; k <= steps; ++k) {
    const double t = k == steps ? tf : k / rate_hz;
    trajectory.Evaluate(t, q, v, a);
    const Eigen::VectorXd u = dynamics::Rnea(model, data, q, v, a);
    os << t;
    for (const Eigen::VectorXd* x : std::initializer_list<const Eigen::VectorXd*>{&q, &v, &a, &u}) {
      for (int i = 0; i < n; ++i) os << "," << (*x)(i);
    }
    os << "," << dynamics::ElectricalPower<double>(model, v, u).total() << "\n";
  }
  return os.str();
}

}  // namespace ecotraj::cli
