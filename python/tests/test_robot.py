import numpy as np
import pytest

import ecotraj


def test_load_and_properties():
    robot = ecotraj.Robot.load("ur5e")
    assert robot.n == 6 and robot.name == "ur5e"
    assert robot.joint_names[0] == "shoulder_pan_joint"
    lim = robot.limits
    assert lim["effort"].shape == (6,) and lim["velocity"].shape == (6,)
    assert lim["position"].shape == (6, 2)
    assert np.all(lim["position"][:, 0] < lim["position"][:, 1])
    assert "ur5e" in ecotraj.Robot.shipped()


def test_inverse_dynamics_batched_and_linear_in_a():
    robot = ecotraj.Robot.load("ur5e")
    rng = np.random.default_rng(3)
    q, v, a = (rng.uniform(-1, 1, (5, 6)) for _ in range(3))
    tau = robot.inverse_dynamics(q, v, a)
    assert tau.shape == (5, 6)
    for k in range(5):
        np.testing.assert_array_equal(tau[k], robot.inverse_dynamics(q[k], v[k], a[k]))
        # tau = M(q) a + tau(q, v, 0)
        M = robot.mass_matrix(q[k])
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        np.testing.assert_allclose(
            tau[k], M @ a[k] + robot.inverse_dynamics(q[k], v[k], np.zeros(6)), atol=1e-9
        )
    np.testing.assert_array_equal(robot.mass_matrix(q)[2], robot.mass_matrix(q[2]))
    # forward dynamics inverts it
    np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), a, atol=1e-9)


def test_electrical_power():
    robot = ecotraj.Robot.load("scara")
    q, v, a = np.array([0.1, 0.2]), np.array([0.5, -0.3]), np.array([1.0, 2.0])
    u = robot.inverse_dynamics(q, v, a)
    expected = np.sum(robot.joule_coefficients * u * u + v * u)
    assert robot.electrical_power(q, v, a) == pytest.approx(expected, rel=1e-14)
    batched = robot.electrical_power(np.stack([q, q]), np.stack([v, v]), np.stack([a, a]))
    assert batched.shape == (2,)
    # integers convert
    assert robot.electrical_power([0, 0], [0, 0], [0, 0]) == 0.0


def test_bad_input_raises_value_error():
    robot = ecotraj.Robot.load("ur5e")
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"q has shape \(5,\); the ur5e has 6 joints"):
        robot.inverse_dynamics(np.zeros(5), z, z)
    with pytest.raises(ValueError, match=r"v\[3\] is not finite"):
        robot.inverse_dynamics(z, np.array([0, 0, 0, np.nan, 0, 0]), z)
    with pytest.raises(ValueError, match="cannot be converted to float64"):
        robot.inverse_dynamics(["a"] * 6, z, z)
    with pytest.raises(ValueError, match="same shape"):
        robot.inverse_dynamics(np.zeros((2, 6)), z, z)
    with pytest.raises(ValueError, match=r"shape \(2, 3, 6\)"):
        robot.mass_matrix(np.zeros((2, 3, 6)))


def test_load_errors():
    with pytest.raises(ecotraj.Error, match="unknown robot 'nope'"):
        ecotraj.Robot.load("nope")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        ecotraj.Robot.load("/no/such/arm.urdf")
    assert issubclass(ecotraj.Error, ValueError)


def test_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    (tmp_path / "bad.actuators.json").write_text("{}")
    with pytest.raises(ecotraj.Error):
        ecotraj.Robot.load(str(bad))
