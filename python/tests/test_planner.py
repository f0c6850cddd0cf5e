import json
import threading

import numpy as np
import pytest

import ecotraj
from conftest import NN_OPTIONS
from helpers import arg, joint_columns, read_csv

Q0, QF, TF = np.array([0.3]), np.array([-0.7]), 1.2  # pendulum, inside the grid


def test_plan(nn_path):
    planner = ecotraj.Planner.load(nn_path)
    assert planner.robot.name == "pendulum" and planner.residual
    res = planner.plan(Q0, QF, TF, rate_hz=50)
    assert res.status in ("ok", "limits_violated") and res.message in ("", res.message)
    assert res.prior_energy_j > 0 and res.energy_j > 0
    assert res.saving == pytest.approx((res.prior_energy_j - res.energy_j) / res.prior_energy_j)
    assert len(res.candidates) == 3  # the mean and 2 members
    assert res.boundary_error < 1e-12
    tr = res.trajectory
    assert tr.t[-1] == TF and tr.q.shape == (len(tr.t), 1)
    assert tr.q[0, 0] == pytest.approx(Q0[0], abs=1e-14) and tr.q[-1, 0] == pytest.approx(QF[0], abs=1e-14)
    assert tr.u.shape == tr.q.shape and tr.power_w.shape == tr.t.shape
    assert res.limits is not None
    assert planner.plan(Q0, QF, TF, limits=False).limits is None
    assert planner.plan(Q0, QF, TF, rate_hz=None).trajectory is None


def test_identical_to_command_line(cli, nn_path, tmp_path):
    planner = ecotraj.Planner.load(nn_path)
    res = planner.plan(Q0, QF, TF, rate_hz=50)
    out = tmp_path / "plan.csv"
    p = cli("plan", "--model", nn_path, "--q0", arg(Q0), "--qf", arg(QF), "--tf", TF,
            "--rate", 50, "--json", "--out", out)
    assert p.returncode in (0, 3), p.stderr
    j = json.loads(p.stdout)
    for key in ("energy_j", "prior_energy_j", "saving", "uncertainty", "candidate_energy_j",
                "boundary_error"):
        assert getattr(res, key) == pytest.approx(j[key], rel=1e-12, abs=1e-12), key
    assert res.status == j["status"] and res.best == j["best"]
    assert [c["name"] for c in res.candidates] == [c["name"] for c in j["candidates"]]
    np.testing.assert_allclose([c["energy_j"] for c in res.candidates],
                               [c["energy_j"] for c in j["candidates"]], rtol=1e-12, atol=0)
    assert res.limits == j["limits"]
    csv = read_csv(out)
    exact = res.sample(rate_hz=50)
    np.testing.assert_allclose(exact.t, csv["t"], rtol=0, atol=1e-12)
    for name in ("q", "v", "a", "u"):
        np.testing.assert_allclose(getattr(exact, name), joint_columns(csv, name, 1), rtol=0,
                                   atol=1e-12)
    np.testing.assert_allclose(exact.power_w, csv["power_w"], rtol=0, atol=1e-12)
    # The real-time output interpolates the same trajectory.
    np.testing.assert_allclose(res.trajectory.q, exact.q, atol=1e-4)


def test_gp_planner(gp_model):
    planner = ecotraj.Planner.load(gp_model, samples=5)
    res = planner.plan(Q0, QF, TF, rate_hz=20)
    assert res.status in ("ok", "limits_violated")
    assert len(res.candidates) == 6 and res.candidates[1]["name"] == "sample 1"
    assert res.uncertainty > 0


def test_invalid_task_is_a_status(nn_path):
    planner = ecotraj.Planner.load(nn_path)
    for q0, qf, tf, words in [
        ([np.nan], QF, TF, "q0"),
        ([0.1, 0.2], QF, TF, "q0 has 2 entries"),
        (Q0, QF, -1.0, "tf"),
        (Q0, QF, 100.0, "tf"),  # beyond max_duration_s
    ]:
        res = planner.plan(q0, qf, tf)
        assert res.status == "invalid_task" and words in res.message
        assert res.trajectory is None and res.best is None
        with pytest.raises(ValueError, match="no trajectory"):
            res.sample()


def test_bad_arguments_raise(nn_path, work):
    planner = ecotraj.Planner.load(nn_path)
    with pytest.raises(ValueError, match="1-D"):
        planner.plan(np.zeros((1, 1)), QF, TF)
    with pytest.raises(ValueError, match="float64"):
        planner.plan("abc", QF, TF)
    with pytest.raises(ValueError, match="rate_hz"):
        planner.plan(Q0, QF, TF, rate_hz=-5)
    with pytest.raises(FileNotFoundError):
        ecotraj.Planner.load(str(work / "no_such_model.json"))
    # A model of another robot.
    with pytest.raises(ValueError, match="pendulum"):
        ecotraj.Planner.load(nn_path, robot="scara")
    # An edited model file.
    text = open(nn_path).read()
    edited = work / "edited.json"
    edited.write_text(text.replace('"weights"', '"weights" ', 1).replace("0.", "1.", 1))
    with pytest.raises(ecotraj.Error):
        ecotraj.Planner.load(str(edited))
    with pytest.raises(ValueError, match="samples"):
        ecotraj.Planner.load(nn_path, samples=-1)


def test_threads_plan_in_parallel(nn_path):
    planner = ecotraj.Planner.load(nn_path)
    rng = np.random.default_rng(5)
    tasks = [(rng.uniform(-0.7, 0.7, 1), rng.uniform(-0.7, 0.7, 1), 1.0 + rng.uniform(0, 0.3))
             for _ in range(16)]
    serial = [planner.plan(*t, rate_hz=50).energy_j for t in tasks]
    results = [None] * len(tasks)

    def worker(k0):
        for k in range(k0, len(tasks), 4):
            results[k] = planner.plan(*tasks[k], rate_hz=50).energy_j

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == serial
