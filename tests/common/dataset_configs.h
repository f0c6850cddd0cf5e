// Small dataset configs (ocp/dataset.h) shared by the dataset tests: grids of a few
// trajectories, generated in well under a second.
#pragma once

#include <string>

namespace ecotraj::test {

// Pendulum: q0, qf on a samples x samples grid of [-pi/4, pi/4], tf in [1.0, 1.33] (2 samples),
// 20 Hz (tf * rate = 20 and 26.6: one integer and one fractional number of steps), the paper's
// requirements |qf| > |q0| and |qf - q0| > pi/16.
inline std::string PendulumConfigText(int samples = 4, const std::string& tf_hi = "1.33") {
  return R"({
  "format": "ecotraj-dataset-config",
  "version": 1,
  "system": "pendulum",
  "robot": "pendulum",
  "sample_rate_hz": 20,
  "tf_s": {"range": [1.0, )" +
         tf_hi + R"(], "samples": 2},
  "space": "joint",
  "start": [{"range": ["-pi/4", "pi/4"], "samples": )" +
         std::to_string(samples) + R"(}],
  "goal": [{"range": ["-pi/4", "pi/4"], "samples": )" +
         std::to_string(samples) + R"(}],
  "requirements": [
    {"type": "abs_goal_greater", "index": 0},
    {"type": "min_abs_delta", "index": 0, "value": "pi/16"}
  ],
  "evaluation": {
    "inside": {"count": 20, "seed": 101},
    "outside": {"count": 20, "seed": 102, "margin": "pi/4", "tf_margin_s": 0.25}
  }
})";
}

// SCARA: q0 = (0, {0, 3pi/4}), qf in {0, pi} x {0, 3pi/4}, qf2 != q02, tf = 2.5 s, 20 Hz.
inline const char* const kScaraDatasetConfig = R"({
  "format": "ecotraj-dataset-config",
  "version": 1,
  "system": "scara",
  "robot": "scara",
  "sample_rate_hz": 20,
  "tf_s": {"range": [2.5, 2.5], "samples": 1},
  "space": "joint",
  "start": [{"range": [0, 0], "samples": 1}, {"range": [0, "3*pi/4"], "samples": 2}],
  "goal": [{"range": [0, "pi"], "samples": 2}, {"range": [0, "3*pi/4"], "samples": 2}],
  "requirements": [{"type": "not_equal", "index": 1}]
})";

}  // namespace ecotraj::test
