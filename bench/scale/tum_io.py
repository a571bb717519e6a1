"""Shared by the bench/scale diagnostics: TUM trajectory files as {stamp (rounded to 0.1 ms): array}."""
import numpy as np


def tum(path, cols=slice(1, 4)):
    """Positions (default) or another column slice (e.g. slice(4, 8): quaternion x y z w)."""
    d = {}
    for line in open(path):
        if line.startswith('#') or not line.strip():
            continue
        v = [float(x) for x in line.split()]
        d[round(v[0], 4)] = np.array(v[cols])
    return d
