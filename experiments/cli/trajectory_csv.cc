#include "ecotraj/experiments/cli/trajectory_csv.h"

#include <cmath>
#include <sstream>

#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/experiments/cli/parse.h"

namespace ecotraj::cli {

long CsvRows(double tf, double rate_hz, const std::string& rate_option) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw InputError(rate_option + " must be a finite rate > 0 Hz");
  }
  const double steps = std::max(1.0, std::ceil(tf * rate_hz - 1e-9));
  if (!(steps + 1 <= static_cast<double>(kMaxCsvRows))) {
    throw InputError(rate_option + " = " + FormatExact(rate_hz) + " Hz over " + FormatExact(tf) +
                     " s gives more than " + std::to_string(kMaxCsvRows) + " rows");
  }
  return static_cast<long>(steps) + 1;
}

std::string TrajectoryCsv(const dynamics::Model& model, const ocp::Trajectory& trajectory,
                          double rate_hz, const std::string& note) {
  const int n = model.nv();
  const double tf = trajectory.tf();
  const int steps = static_cast<int>(CsvRows(tf, rate_hz, "the sample rate") - 1);
  std::ostringstream os;
  os.precision(17);
  if (!note.empty()) os << "# " << note << "\n";
  os << "t";
  for (const char* name : {"q", "v", "a", "u"}) {
    for (int i = 1; i <= n; ++i) os << "," << name << "_" << i;
  }
  os << ",power_w\n";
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
