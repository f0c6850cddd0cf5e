"""Plan a UR5e task with the learned planner; plot q(t) and power(t) for the cubic prior, the
oracle's optimum (OCP) and the plan. Needs the UR5e model of `ecotraj reproduce ur5e --out out`
(out/ur5e/models/nn.json) or a model file given as the first argument; writes plan_ur5e.png."""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import ecotraj

robot = ecotraj.Robot.load("ur5e")
planner = ecotraj.Planner.load(sys.argv[1] if len(sys.argv) > 1 else "out/ur5e/models/nn.json")
q0 = np.array([2.795, -1.461, -2.324, -0.927, 1.571, -1.917])  # a task of the training grid
qf, tf = np.array([2.455, -1.896, -1.157, -1.659, 1.571, -2.257]), 3.0
plan = planner.plan(q0, qf, tf, rate_hz=50)
sol = ecotraj.solve(robot, q0, qf, tf)
ocp = sol.sample(rate_hz=50)
t = plan.trajectory.t
s = (t / tf)[:, None]  # the cubic prior q0 + (qf - q0)(3 s^2 - 2 s^3)
prior_q = q0 + (qf - q0) * (3 * s**2 - 2 * s**3)
prior_p = robot.electrical_power(prior_q, (qf - q0) * (6 * s - 6 * s**2) / tf,
                                 (qf - q0) * (6 - 12 * s) / tf**2)
fig, (ax_q, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 7))
for (name, q, p), style in zip([("prior", prior_q, prior_p), ("OCP", ocp.q, ocp.power_w),
                                ("plan", plan.trajectory.q, plan.trajectory.power_w)],
                               [":", "-", "--"]):
    ax_q.set_prop_cycle(None)  # one colour per joint
    ax_q.plot(t, q, style)
    ax_p.plot(t, p, style, label=name)
ax_q.set_ylabel("q (rad)")
ax_p.set(xlabel="t (s)", ylabel="power (W)")
ax_p.legend()
fig.savefig("plan_ur5e.png", dpi=100)
print(f"plan {plan.status}: {plan.energy_j:.3f} J in {1e3 * plan.plan_time_s:.2f} ms, saving "
      f"{100 * plan.saving:.1f} % on the prior's {plan.prior_energy_j:.3f} J (the OCP's: "
      f"{100 * sol.saving:.1f} %)")
