import json
import warnings

import numpy as np
import pytest

import ecotraj
from helpers import arg, joint_columns, read_csv

Q0, QF, TF = np.array([0.1, -0.4]), np.array([1.2, 0.9]), 2.5  # SCARA


def test_solve_scara():
    robot = ecotraj.Robot.load("scara")
    sol = ecotraj.solve(robot, Q0, QF, TF)
    assert sol.converged and sol.status == "converged"
    assert sol.verification["passed"]
    assert 0 < sol.energy_j < sol.prior_energy_j
    assert sol.saving == pytest.approx(1 - sol.energy_j / sol.prior_energy_j)
    tr = sol.sample(rate_hz=40)
    assert tr.t[0] == 0 and tr.t[-1] == TF and len(tr) == 101
    np.testing.assert_allclose(tr.q[0], Q0, atol=1e-12)
    np.testing.assert_allclose(tr.q[-1], QF, atol=1e-12)
    np.testing.assert_allclose(tr.v[[0, -1]], 0, atol=1e-12)
    assert tr.energy_j == pytest.approx(sol.energy_j, rel=1e-2)  # trapezoid estimate
    np.testing.assert_allclose(tr.u, robot.inverse_dynamics(tr.q, tr.v, tr.a), rtol=0, atol=0)


def test_identical_to_command_line(cli, tmp_path):
    robot = ecotraj.Robot.load("scara")
    sol = ecotraj.solve(robot, Q0, QF, TF, segments=10)
    out = tmp_path / "solve.csv"
    p = cli("solve", "--robot", "scara", "--q0", arg(Q0), "--qf", arg(QF), "--tf", TF,
            "--segments", 10, "--rate", 50, "--json", "--out", out)
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    for key in ("energy_j", "prior_energy_j", "saving"):
        assert getattr(sol, key) == pytest.approx(j[key], rel=1e-12, abs=1e-12)
    assert sol.status == j["status"] and sol.iterations == j["iterations"]
    assert sol.verification["energy_j"] == pytest.approx(j["verification"]["energy_j"], rel=1e-12)
    assert sol.limits == j["limits"]
    csv = read_csv(out)
    tr = sol.sample(rate_hz=50)
    np.testing.assert_allclose(tr.t, csv["t"], rtol=0, atol=1e-12)
    for name in ("q", "v", "a", "u"):
        np.testing.assert_allclose(getattr(tr, name), joint_columns(csv, name, 2), rtol=0,
                                   atol=1e-12)
    np.testing.assert_allclose(tr.power_w, csv["power_w"], rtol=0, atol=1e-12)


def test_options_and_statuses():
    robot = ecotraj.Robot.load("scara")
    sol = ecotraj.solve(robot, Q0, QF, TF, limits="off", verify=False, max_iterations=1)
    assert sol.limits is None and sol.verification is None
    assert sol.status == "no_convergence" and not sol.converged  # a status, not an exception


def test_bad_input():
    robot = ecotraj.Robot.load("scara")
    with pytest.raises(ValueError, match="q0 has 3 entries, the scara has 2 joints"):
        ecotraj.solve(robot, [0, 0, 0], QF, TF)
    with pytest.raises(ValueError, match="qf"):
        ecotraj.solve(robot, Q0, [np.nan, 0], TF)
    with pytest.raises(ValueError, match="tf"):
        ecotraj.solve(robot, Q0, QF, -1.0)
    with pytest.raises(ValueError, match="segments"):
        ecotraj.solve(robot, Q0, QF, TF, segments=0)
    with pytest.raises(ValueError, match="limits must be"):
        ecotraj.solve(robot, Q0, QF, TF, limits="maybe")
    with pytest.raises(ValueError, match="1-D"):
        ecotraj.solve(robot, np.zeros((1, 2)), QF, TF)
    with pytest.raises(ValueError, match="float64"):
        ecotraj.solve(robot, ["x", "y"], QF, TF)
    sol = ecotraj.solve(robot, Q0, QF, TF, verify=False)
    with pytest.raises(ValueError, match="rate_hz"):
        sol.sample(rate_hz=0)
    with pytest.raises(ValueError, match=r"t\[1\]"):
        sol.sample(t=[0.0, TF + 1])


def test_shorter_goal_warns():
    robot = ecotraj.Robot.load("ur5e")
    q0 = np.array([0.0, -1.5, 1.5, 0, 0, 0])
    qf = q0 + np.array([5.0, 0, 0, 0, 0, 0])
    with pytest.warns(UserWarning, match="short way"):
        ecotraj.solve(robot, q0, qf, 3.0, verify=False, max_iterations=1, limits=False)
