"""Shared fixtures: a small pendulum dataset (the C++ dataset tests' config: a 4 x 4 grid of
[-pi/4, pi/4], tf in {1.0, 1.33} s, 20 Hz) and tiny models trained on it, once per session."""

import os
import shutil
import subprocess

import pytest

import ecotraj

PENDULUM_CONFIG = """{
  "format": "ecotraj-dataset-config",
  "version": 1,
  "system": "pendulum",
  "robot": "pendulum",
  "sample_rate_hz": 20,
  "tf_s": {"range": [1.0, 1.33], "samples": 2},
  "space": "joint",
  "start": [{"range": ["-pi/4", "pi/4"], "samples": 4}],
  "goal": [{"range": ["-pi/4", "pi/4"], "samples": 4}],
  "requirements": [
    {"type": "abs_goal_greater", "index": 0},
    {"type": "min_abs_delta", "index": 0, "value": "pi/16"}
  ],
  "evaluation": {
    "inside": {"count": 4, "seed": 101},
    "outside": {"count": 4, "seed": 102, "margin": "pi/4", "tf_margin_s": 0.25}
  }
}
"""

# Tiny settings of each kind (seconds to train), shared by the command-line comparison.
NN_OPTIONS = dict(members=2, hidden=[8, 8], max_iterations=40)
GP_OPTIONS = dict(inducing=12, max_iterations=15)


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("ecotraj")


@pytest.fixture(scope="session")
def config_path(work):
    path = work / "pendulum.json"
    path.write_text(PENDULUM_CONFIG)
    return str(path)


@pytest.fixture(scope="session")
def dataset(work, config_path):
    out = str(work / "dataset")
    summaries = ecotraj.Dataset.generate(config_path, out, threads=2, sets=["grid"])
    assert summaries["grid"]["complete"]
    return ecotraj.Dataset.load(out)


@pytest.fixture(scope="session")
def nn_model(dataset):
    return ecotraj.train(dataset, "nn", threads=2, **NN_OPTIONS)


@pytest.fixture(scope="session")
def nn_path(work, nn_model):
    path = str(work / "nn.json")
    nn_model.save(path)
    return path


@pytest.fixture(scope="session")
def gp_model(dataset):
    return ecotraj.train(dataset, "gp", **GP_OPTIONS)


@pytest.fixture(scope="session")
def pendulum():
    return ecotraj.Robot.load("pendulum")


@pytest.fixture(scope="session")
def cli():
    """The `ecotraj` command line (ECOTRAJ_CLI, set by ctest), or skip."""
    path = os.environ.get("ECOTRAJ_CLI") or shutil.which("ecotraj")
    if not path or not os.path.exists(path):
        pytest.skip("the ecotraj command line is not built")

    def run(*args):
        p = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        return p

    return run
