import json

import numpy as np
import pytest

import ecotraj
from conftest import NN_OPTIONS


def test_dataset_columns(dataset):
    assert dataset.system == "pendulum" and dataset.robot == "pendulum" and dataset.n == 1
    rows = len(dataset)
    assert rows > 0
    for name in ("xi", "t", "tf"):
        assert getattr(dataset, name).shape == (rows,)
    for name in ("q0", "qf", "q", "prior", "residual"):
        assert getattr(dataset, name).shape == (rows, 1)
    np.testing.assert_array_equal(dataset.q, dataset.prior + dataset.residual)
    np.testing.assert_allclose(dataset.xi * dataset.tf, dataset.t, atol=1e-12)
    assert dataset.inputs.shape == (rows, 4)
    meta = dataset.meta
    assert meta["counts"]["samples"] == rows
    assert meta["counts"]["trajectories"] == len(np.unique(dataset.traj))


def test_generate_reuses_a_finished_dataset(dataset, config_path):
    s = ecotraj.Dataset.generate(config_path, dataset.dir, threads=1, sets=["grid"])
    assert s["grid"]["computed"] == 0 and s["grid"]["complete"]


def test_train_kinds(dataset, nn_model, gp_model):
    assert nn_model.kind == "nn-ensemble" and nn_model.target == "residual"
    assert gp_model.kind == "svgp" and gp_model.target == "residual"
    assert nn_model.robot == "pendulum"
    assert len(nn_model.report["members"]) == NN_OPTIONS["members"]
    assert np.isfinite(gp_model.report["test_rmse"])
    naive = ecotraj.train(dataset, "naive-nn", members=1, hidden=[4], max_iterations=5, threads=1)
    assert naive.target == "naive"
    assert not ecotraj.Planner.load(naive).residual
    naive_gp = ecotraj.train(dataset, "naive-gp", inducing=5, max_iterations=3)
    assert naive_gp.kind == "svgp" and naive_gp.target == "naive"


def test_saved_model_round_trips(nn_model, nn_path):
    loaded = ecotraj.Model.load(nn_path)
    assert loaded.kind == nn_model.kind and loaded.report is None
    a = ecotraj.Planner.load(loaded).plan([0.2], [-0.6], 1.1)
    b = ecotraj.Planner.load(nn_model).plan([0.2], [-0.6], 1.1)
    assert a.energy_j == b.energy_j


def test_train_identical_to_command_line(cli, dataset, nn_path, work):
    out = work / "cli_nn.json"
    p = cli("train", "--robot", "pendulum", "--data", dataset.dir, "--model", "nn",
            "--members", NN_OPTIONS["members"], "--hidden", ",".join(map(str, NN_OPTIONS["hidden"])),
            "--max-iterations", NN_OPTIONS["max_iterations"], "--threads", 1, "--out", out)
    assert p.returncode == 0, p.stderr
    assert json.loads(out.read_text()) == json.loads(open(nn_path).read())


def test_bad_input(dataset, work):
    with pytest.raises(ValueError, match="kind 'svm'"):
        ecotraj.train(dataset, "svm")
    with pytest.raises(ValueError, match="members"):
        ecotraj.train(dataset, "nn", members=0)
    with pytest.raises(ValueError, match="hidden"):
        ecotraj.train(dataset, "nn", hidden=[])
    with pytest.raises(FileNotFoundError):
        ecotraj.Dataset.load(str(work / "no_such_dataset"))
    with pytest.raises(FileNotFoundError):
        ecotraj.Dataset.generate(str(work / "no_such_config.json"), str(work / "x"))
    with pytest.raises(ValueError, match="sets"):
        ecotraj.Dataset.generate(dataset.dir + "/../pendulum.json", str(work / "y"), sets=["all"])
    bad = work / "bad_config.json"
    bad.write_text('{"format": "ecotraj-dataset-config", "version": 1, "bogus": 1}')
    with pytest.raises(ecotraj.Error):
        ecotraj.Dataset.generate(str(bad), str(work / "z"))
