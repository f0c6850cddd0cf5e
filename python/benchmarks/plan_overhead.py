#!/usr/bin/env python3
"""The overhead of ecotraj.Planner.plan over the C++ Planner::Plan call it makes.

Times N Python calls planner.plan(q0, qf, tf, rate_hz=R, limits=False) and, in the same
process, N C++ Plan calls on one workspace (Planner._time_cpp_plan, timed in C++), interleaved
in blocks, on the same task; prints the medians and their difference. The overhead (argument
conversion, the GIL release, the workspace pool, copying the result into Python objects) is also
measured per call, paired: the Python call's time minus the C++ Plan time it reports
(PlanResult.plan_time_s), which is far less noisy on a shared machine than the difference of two
medians of ~1 ms calls.

    PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/plan_overhead.py MODEL.json \
        [--rate 50] [--calls 2000]
"""

import argparse
import statistics
import time

import numpy as np

import ecotraj


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", help="model file (ecotraj train / reproduce)")
    ap.add_argument("--rate", type=float, default=50.0, help="output rate, Hz")
    ap.add_argument("--calls", type=int, default=2000, help="calls of each kind")
    ap.add_argument("--tf", type=float, default=2.5, help="task duration, s")
    args = ap.parse_args()

    planner = ecotraj.Planner.load(args.model)
    robot = planner.robot
    # A task inside the joint limits: a move of 0.5 rad per joint from the middle of the range.
    lo, hi = robot.limits["position"].T
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    q0, qf = mid - 0.25, mid + 0.25
    if robot.name == "ur5e":
        q0 = np.array([0.0, -1.8, 1.6, -1.4, -1.6, 0.0])
        qf = q0 + np.array([0.8, 0.4, -0.5, 0.3, 0.4, -0.6])
    res = planner.plan(q0, qf, args.tf, rate_hz=args.rate, limits=False)
    if res.status != "ok":
        raise SystemExit(f"the task does not plan: {res.status} {res.message}")

    block = 100
    py_times, cpp_times, limits_times, paired = [], [], [], []
    for _ in range(max(1, args.calls // block)):
        for _ in range(block):
            t0 = time.perf_counter()
            r = planner.plan(q0, qf, args.tf, rate_hz=args.rate, limits=False)
            dt = time.perf_counter() - t0
            py_times.append(dt)
            paired.append(dt - r.plan_time_s)
        cpp_times.extend(planner._time_cpp_plan(q0, qf, args.tf, rate_hz=args.rate, repeat=block))
    for _ in range(min(200, args.calls)):
        t0 = time.perf_counter()
        planner.plan(q0, qf, args.tf, rate_hz=args.rate, limits=True)
        limits_times.append(time.perf_counter() - t0)

    py_med = statistics.median(py_times)
    cpp_med = statistics.median(cpp_times)
    print(f"{robot.name}, {planner.model.kind} ({len(planner.candidate_names)} candidates), "
          f"tf {args.tf} s at {args.rate:g} Hz ({len(res.trajectory)} samples), "
          f"{len(py_times)} calls each")
    print(f"  C++ Planner::Plan            median {1e6 * cpp_med:9.1f} us")
    print(f"  Python planner.plan          median {1e6 * py_med:9.1f} us  (limits=False)")
    print(f"  difference of the medians           {1e6 * (py_med - cpp_med):9.1f} us")
    print(f"  overhead per call (paired)   median {1e6 * statistics.median(paired):9.1f} us"
          f"  (Python call - its C++ Plan time; 90th percentile "
          f"{1e6 * np.percentile(paired, 90):.1f} us)")
    print(f"  Python planner.plan          median {1e6 * statistics.median(limits_times):9.1f} us"
          f"  (limits=True, with the dense limit check)")


if __name__ == "__main__":
    main()
