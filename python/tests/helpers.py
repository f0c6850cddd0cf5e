"""Reading the command line's outputs."""

import numpy as np


def read_csv(path):
    """The columns of a trajectory CSV (ecotraj solve/plan --out) as a dict of arrays."""
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    return {name: data[:, k] for k, name in enumerate(header)}


def joint_columns(csv, prefix, n):
    return np.stack([csv[f"{prefix}_{i + 1}"] for i in range(n)], axis=1)


def arg(x):
    """A vector as the command line's comma-separated text, exactly (repr round-trips)."""
    return ",".join(repr(float(v)) for v in np.atleast_1d(x))
