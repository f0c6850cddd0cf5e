// Fuzz target: dataset configs (ocp/dataset/config.h), parsed and validated with
// ParseDatasetConfig. Refusals are DatasetError; an accepted config must hold what the header
// promises (matching start/goal axes, positive tf, finite numbers, valid oracle and evaluation
// settings).
#include <cmath>
#include <cstdlib>

#include "ecotraj/ocp/dataset/config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = ecotraj::fuzz::Bytes(data, size);
  ecotraj::fuzz::RefusalsAreExpected([&] {
    const ecotraj::ocp::DatasetConfig c = ecotraj::ocp::ParseDatasetConfig(text, "<fuzz>");
    std::string why;
    const bool ok = !c.start.empty() && c.start.size() == c.goal.size() && c.tf.lo > 0.0 &&
                    c.tf.hi > 0.0 && c.sample_rate_hz > 0.0 && c.oracle.IsValid(&why) &&
                    c.inside.IsValid(&why) && c.outside.IsValid(&why) &&
                    (!c.cartesian || c.start.size() == 3) && c.orientation_rpy.allFinite() &&
                    std::isfinite(c.max_terminal_position_error);
    for (const std::vector<ecotraj::ocp::GridAxis>* axes : {&c.start, &c.goal}) {
      for (const ecotraj::ocp::GridAxis& a : *axes) {
        if (!std::isfinite(a.lo) || !std::isfinite(a.hi) || a.samples < 1) std::abort();
      }
    }
    for (const ecotraj::ocp::Requirement& r : c.requirements) {
      if (!std::isfinite(r.value) || r.index < 0 || r.index >= static_cast<int>(c.start.size()))
        std::abort();
    }
    if (!std::isfinite(c.tf.hi) || !std::isfinite(c.inside.margin) ||
        !std::isfinite(c.outside.margin) || !std::isfinite(c.outside.tf_margin))
      std::abort();
    if (!ok) std::abort();
  });
  return 0;
}
