#include "ecotraj/experiments/reproduce/progress.h"

#include <unistd.h>

#include <iomanip>
#include <ostream>
#include <utility>

namespace ecotraj::experiments {

Progress::Progress(std::ostream& log, std::string label, std::string unit)
    : Progress(log, std::move(label), std::move(unit), ::isatty(2)) {}

Progress::Progress(std::ostream& log, std::string label, std::string unit, bool tty)
    : log_(log),
      label_(std::move(label)),
      unit_(std::move(unit)),
      tty_(tty),
      start_(std::chrono::steady_clock::now()) {}

void Progress::operator()(int done, int total) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
  const std::ios::fmtflags flags = log_.flags();
  const std::streamsize precision = log_.precision();
  if (tty_) {
    const int width = 30, filled = total > 0 ? width * done / total : width;
    log_ << "\r" << label_ << " [" << std::string(filled, '#') << std::string(width - filled, '.')
         << "] " << done << "/" << total << "  ETA " << std::fixed << std::setprecision(0) << eta
         << " s   " << std::flush;
    if (done == total) log_ << "\n";
  } else {
    const int decile = total > 0 ? 10 * done / total : 10;
    if (decile > last_decile_ || done == total) {
      last_decile_ = decile;
      log_ << label_ << ": " << done << "/" << total << " " << unit_ << ", " << std::fixed
           << std::setprecision(1) << elapsed << " s elapsed, ETA " << eta << " s\n"
           << std::flush;
    }
  }
  log_.flags(flags);
  log_.precision(precision);
}

}  // namespace ecotraj::experiments
