// Small pendulum models for the `ecotraj plan` tests, trained through the command line: a grid
// dataset of 12 trajectories, then nn.json (3 members of 8-8), gp.json (20 inducing points) and
// naive-nn.json (2 members of 8-8) in `dir`.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/common/files.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli::testing {

inline void TrainPendulumPlanModels(const std::filesystem::path& dir) {
  test::WriteBytes(dir / "tiny.json", R"({
      "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
      "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.5], "samples": 2}, "space": "joint",
      "start": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
      "goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
      "requirements": [{"type": "not_equal", "index": 0}],
      "evaluation": {"inside": {"count": 1, "seed": 1},
                     "outside": {"count": 1, "seed": 2, "margin": 0.3}}})");
  const std::string data = (dir / "data").string();
  ASSERT_EQ(RunCli({"dataset", "--robot", "pendulum", "--config", (dir / "tiny.json").string(),
                    "--out", data, "--sets", "grid"})
                .code,
            0);
  ASSERT_EQ(RunCli({"train", "--robot", "pendulum", "--data", data, "--model", "nn", "--out",
                    (dir / "nn.json").string(), "--members", "3", "--hidden", "8,8",
                    "--max-iterations", "60"})
                .code,
            0);
  ASSERT_EQ(RunCli({"train", "--robot", "pendulum", "--data", data, "--model", "gp", "--out",
                    (dir / "gp.json").string(), "--inducing", "20"})
                .code,
            0);
  ASSERT_EQ(RunCli({"train", "--robot", "pendulum", "--data", data, "--model", "naive-nn", "--out",
                    (dir / "naive-nn.json").string(), "--members", "2", "--hidden", "8,8",
                    "--max-iterations", "30"})
                .code,
            0);
}

}  // namespace ecotraj::cli::testing
