// Progress of a long loop on a stream (the log): a bar with the ETA, redrawn in place, when
// standard error is a terminal; otherwise a plain line at every tenth of the work and at the end.
// Used by `ecotraj dataset` and by every phase of `ecotraj reproduce` that can take more than a
// few seconds.
#pragma once

#include <chrono>
#include <iosfwd>
#include <string>

namespace ecotraj::experiments {

class Progress {
 public:
  /// `label` starts every line ("pendulum grid"); `unit` names what is counted ("trajectories").
  /// The bar is drawn when standard error is a terminal.
  Progress(std::ostream& log, std::string label, std::string unit);
  /// The same, drawing the bar when `tty`.
  Progress(std::ostream& log, std::string label, std::string unit, bool tty);
  /// Reports `done` of `total` (call with done == total once at the end).
  void operator()(int done, int total);

 private:
  std::ostream& log_;
  std::string label_, unit_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  int last_decile_ = 0;
};

}  // namespace ecotraj::experiments
