"""Type stubs of ecotraj._ecotraj, the compiled part of the ecotraj package.

Arrays are numpy float64 (anything numpy converts is accepted), units SI, angles in radians.
Input the library refuses raises Error (a ValueError) or ValueError with the library's
message; a file that does not exist raises FileNotFoundError.
"""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]

__version__: str

class Error(ValueError):
    """Input the library refuses, with the library's message naming the problem."""

class Trajectory:
    """A trajectory sampled at times t (read-only arrays)."""
    @property
    def t(self) -> Array:
        """Sample times (k,), s."""
    @property
    def q(self) -> Array:
        """Joint positions (k, n), rad."""
    @property
    def v(self) -> Array:
        """Joint velocities (k, n), rad/s."""
    @property
    def a(self) -> Array:
        """Joint accelerations (k, n), rad/s^2."""
    @property
    def u(self) -> Array:
        """Joint torques (k, n) by inverse dynamics with friction, N m (computed on first use)."""
    @property
    def power_w(self) -> Array:
        """Electrical power (k,), W: sum r u^2 + v u (negative: regenerated)."""
    @property
    def energy_j(self) -> float:
        """Trapezoidal integral of power_w over t, J (an estimate from the samples)."""
    def __len__(self) -> int: ...

class Robot:
    """A robot: URDF and actuator file. Immutable; may be shared by threads."""
    @staticmethod
    def load(name_or_path: str, actuators: str = "") -> Robot:
        """A shipped robot by name ("pendulum", "scara", "ur5e") or a URDF by path."""
    @staticmethod
    def shipped() -> List[str]:
        """The names of the shipped robots."""
    @property
    def name(self) -> str:
        """The URDF's robot name."""
    @property
    def n(self) -> int:
        """Number of movable joints."""
    @property
    def joint_names(self) -> List[str]:
        """The movable joints' names, in the order of every array's joint axis."""
    @property
    def urdf_path(self) -> str:
        """The URDF file loaded."""
    @property
    def actuator_path(self) -> str:
        """The actuator file loaded."""
    @property
    def limits(self) -> Dict[str, Array]:
        """'effort' (n,) N m, 'velocity' (n,) rad/s, 'position' (n, 2) rad; absent: inf."""
    @property
    def joule_coefficients(self) -> Array:
        """r_i of P = sum r_i u_i^2 + v_i u_i, W/(N m)^2, (n,)."""
    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Array:
        """u = M(q) a + C(q, v) v + g(q) + friction, N m; (n,) or batched (k, n)."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """M(q): (n, n) for q (n,), (k, n, n) for q (k, n)."""
    def electrical_power(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Union[float, Array]:
        """P (W) of the inverse dynamics of (q, v, a): a float, or (k,) for batched input."""
    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, u: ArrayLike) -> Array:
        """a = M^-1 (u - tau(q, v, 0)), rad/s^2; shapes as inverse_dynamics."""

class Solution:
    """The oracle's minimum-energy trajectory of one task; trust it only when converged."""
    @property
    def status(self) -> str:
        """"converged", "no_convergence", "failed", "verification_failed" or "infeasible"."""
    @property
    def converged(self) -> bool:
        """Converged and (with verification on) verified."""
    @property
    def message(self) -> str:
        """Ceres' termination message, or why the solve failed."""
    @property
    def energy_j(self) -> float:
        """Electrical energy of the solution, J."""
    @property
    def prior_energy_j(self) -> float:
        """Energy of the cubic prior of the same task, J."""
    @property
    def saving(self) -> float:
        """(prior_energy_j - energy_j) / |prior_energy_j|."""
    @property
    def energy_parts_j(self) -> Dict[str, float]:
        """joule, mechanical, friction, J."""
    @property
    def iterations(self) -> int:
        """Levenberg-Marquardt iterations, all solves."""
    @property
    def solve_time_s(self) -> float:
        """Wall time of the solves and limit checks, s."""
    @property
    def verification(self) -> Optional[Dict[str, Any]]:
        """The CVODES re-simulation (keys of `ecotraj solve --json`); None when off."""
    @property
    def limits(self) -> Optional[Dict[str, Any]]:
        """The dense joint-limit check; None when limits were off or the robot has none."""
    @property
    def tf(self) -> float:
        """The task's duration, s."""
    def sample(self, rate_hz: float = 100.0, t: Optional[ArrayLike] = None) -> Trajectory:
        """Samples at rate_hz from 0 to tf (those of `ecotraj solve --out`), or at times t."""

def solve(robot: Robot, q0: ArrayLike, qf: ArrayLike, tf: float, *, segments: int = 12,
          degree: int = 5, knot_grading: float = 0.9, max_iterations: int = 500,
          limits: Union[bool, str] = True, verify: bool = True) -> Solution:
    """The minimum-energy trajectory q0 -> qf in tf s (the oracle, as `ecotraj solve`)."""

class Dataset:
    """A residual dataset: samples.csv's columns as arrays, meta.json as a dict."""
    @staticmethod
    def load(dir: PathLike) -> Dataset:
        """Loads the dataset in folder dir."""
    @staticmethod
    def generate(config: str, out: str, *, robot: Union[None, str, Robot] = None,
                 actuators: str = "", threads: Optional[int] = None,
                 sets: Sequence[str] = ("grid", "inside", "outside"),
                 shard: Optional[Tuple[int, int]] = None) -> Dict[str, Dict[str, Any]]:
        """Generates a config's dataset and evaluation sets into out (as `ecotraj dataset`)."""
    @property
    def dir(self) -> str:
        """The dataset's folder."""
    @property
    def system(self) -> str:
        """The system's name."""
    @property
    def robot(self) -> str:
        """The robot's name."""
    @property
    def n(self) -> int:
        """Number of joints."""
    @property
    def hash(self) -> str:
        """Data hash of samples.csv."""
    @property
    def meta(self) -> Dict[str, Any]:
        """meta.json as a dict."""
    @property
    def inputs(self) -> Array:
        """The regressors' inputs (rows, 2n + 2): xi, q0, qf, tf."""
    @property
    def traj(self) -> npt.NDArray[np.int32]:
        """Trajectory id of each sample (rows,)."""
    @property
    def xi(self) -> Array:
        """xi = t / tf (rows,)."""
    @property
    def t(self) -> Array:
        """t (rows,), s."""
    @property
    def tf(self) -> Array:
        """tf (rows,), s."""
    @property
    def q0(self) -> Array:
        """(rows, n), rad."""
    @property
    def qf(self) -> Array:
        """(rows, n), rad."""
    @property
    def q(self) -> Array:
        """The optimum (rows, n), rad."""
    @property
    def prior(self) -> Array:
        """The cubic prior (rows, n), rad."""
    @property
    def residual(self) -> Array:
        """q - prior (rows, n), rad."""
    def __len__(self) -> int: ...

class Model:
    """A trained regressor: an NN ensemble or one sparse GP per joint."""
    @staticmethod
    def load(path: str) -> Model:
        """Reads a model file."""
    @property
    def kind(self) -> str:
        """"nn-ensemble" or "svgp"."""
    @property
    def target(self) -> str:
        """"residual" or "naive"."""
    @property
    def robot(self) -> str:
        """The robot it was trained for."""
    @property
    def report(self) -> Optional[Dict[str, Any]]:
        """The training report; None for a loaded model."""
    def save(self, path: str) -> None:
        """Writes the model file (atomically)."""

def train(data: Union[Dataset, PathLike], kind: str = "nn", *, members: Optional[int] = None,
          hidden: Optional[Sequence[int]] = None, weight_decay: Optional[float] = None,
          max_iterations: Optional[int] = None, patience: Optional[int] = None,
          max_samples_per_trajectory: Optional[int] = None,
          test_interval: Optional[int] = None, split: str = "sample", seed: int = 1,
          threads: Optional[int] = None, inducing: int = 100, gp_rows: int = 5000) -> Model:
    """Trains "nn", "naive-nn", "gp" or "naive-gp" on a dataset (as `ecotraj train`)."""

class PlanResult:
    """What Planner.plan returns; statuses "ok" and "limits_violated" hold a plan."""
    @property
    def status(self) -> str:
        """"ok", "limits_violated", "invalid_task" or "numerical_failure"."""
    @property
    def ok(self) -> bool:
        """status == "ok"."""
    @property
    def message(self) -> str:
        """Why the status is not "ok"; "" when ok."""
    @property
    def energy_j(self) -> float:
        """Score of the returned trajectory, J."""
    @property
    def prior_energy_j(self) -> float:
        """Score of the cubic prior, J."""
    @property
    def saving(self) -> float:
        """(prior_energy_j - energy_j) / |prior_energy_j|."""
    @property
    def uncertainty(self) -> float:
        """RMS of the regressor's standard deviation, rad."""
    @property
    def boundary_error(self) -> float:
        """max of |q(0) - q0|, |q(tf) - qf|, |v(0)|, |v(tf)|."""
    @property
    def plan_time_s(self) -> float:
        """Wall time of the C++ Plan call, s."""
    @property
    def candidate_energy_j(self) -> float:
        """Score of the best candidate, J."""
    @property
    def unpolished_energy_j(self) -> float:
        """The best candidate's score on the polish's rule (that of energy_j), J."""
    @property
    def mean_energy_j(self) -> float:
        """Score of the mean prediction, J."""
    @property
    def best(self) -> Optional[str]:
        """The name of what was returned; None without a plan."""
    @property
    def candidates(self) -> List[Dict[str, Any]]:
        """Every candidate's name and energy_j."""
    @property
    def limits(self) -> Optional[Dict[str, Any]]:
        """The dense joint-limit check of the returned trajectory; None when not checked."""
    @property
    def trajectory(self) -> Optional[Trajectory]:
        """The returned trajectory at the plan's rate (interpolated output); None without."""
    def sample(self, rate_hz: float = 100.0, t: Optional[ArrayLike] = None) -> Trajectory:
        """The returned trajectory evaluated exactly (as `ecotraj plan --out`); not real-time."""

class Planner:
    """The real-time planner of a trained model; threads may plan at once."""
    @staticmethod
    def load(model: Union[Model, PathLike], robot: Union[None, str, Robot] = None,
             actuators: str = "", *, samples: int = 10, seed: int = 1,
             score_intervals: int = 4, polish_iterations: int = 4, polish_intervals: int = 6,
             polish_basis: int = 8, polish_candidates: bool = False,
             polish_relinearize: bool = False, float32: bool = True,
             max_duration_s: float = 30.0) -> Planner:
        """The planner of a model file or Model for robot (default: the model's)."""
    def plan(self, q0: ArrayLike, qf: ArrayLike, tf: float,
             rate_hz: Optional[float] = 100.0, limits: bool = True) -> PlanResult:
        """Plans q0 -> qf in tf s; an invalid task is a status ("invalid_task"), not raised."""
    def _time_cpp_plan(self, q0: ArrayLike, qf: ArrayLike, tf: float,
                       rate_hz: Optional[float] = 100.0, repeat: int = 1000) -> Array:
        """Benchmark helper: wall times of repeat C++ Plan calls, s."""
    @property
    def robot(self) -> Robot:
        """The Robot planned for."""
    @property
    def model(self) -> Model:
        """The Model."""
    @property
    def robot_matches_model(self) -> Optional[bool]:
        """Whether the robot's files are the training data's; None when unknown."""
    @property
    def candidate_names(self) -> List[str]:
        """The candidates' names."""
    @property
    def residual(self) -> bool:
        """False for the naive (ablation) models."""
