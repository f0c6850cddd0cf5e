"""ecotraj: near-minimum-energy, fixed-time, point-to-point robot trajectories.

The Python module of the ecotraj C++ library: robots and their dynamics, the minimum-energy
oracle, residual datasets, regressor training and the real-time learned planner. Arrays are
numpy float64, units SI, angles in radians.

    import ecotraj
    robot = ecotraj.Robot.load("ur5e")
    sol = ecotraj.solve(robot, q0, qf, 2.5)             # the oracle, verified by simulation
    planner = ecotraj.Planner.load("nn.json")
    res = planner.plan(q0, qf, 2.5, rate_hz=50)         # the learned planner
    res.energy_j, res.trajectory.q

Errors: input the library refuses raises ecotraj.Error (a subclass of ValueError) with the
library's message; a file that does not exist raises FileNotFoundError; Planner.plan reports an
invalid task as a status instead of raising.
"""

from ._ecotraj import (
    Dataset,
    Error,
    Model,
    PlanResult,
    Planner,
    Robot,
    Solution,
    Trajectory,
    __version__,
    solve,
    train,
)

__all__ = [
    "Dataset",
    "Error",
    "Model",
    "PlanResult",
    "Planner",
    "Robot",
    "Solution",
    "Trajectory",
    "__version__",
    "solve",
    "train",
]
