"""Benchmark: kinematics of a 10,000-orientation grid (IK + J + inverse condition number), one core.

Run: ``.venv/bin/python benchmarks/bench_kinematics.py`` (prints the median over repeats).
"""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from spm_pin import kinematics as kin  # noqa: E402
from spm_pin.design import Design  # noqa: E402


def main(repeats: int = 30) -> float:
    """Median wall time [ms] of IK + J + 1/kappa over a 25 x 16 x 25 = 10,000 grid."""
    design = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)
    grid = kin.workspace_grid(25, 16, 25)
    assert len(grid) == 10_000
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        Q = kin.orientation_matrix(grid[:, 0], grid[:, 1], grid[:, 2])
        ik = kin.inverse_kinematics(design, Q)
        kin.inverse_condition(kin.kinematic_jacobian(ik.v, ik.w))
        times.append((time.perf_counter() - t0) * 1e3)
    med = statistics.median(times)
    print(f"kinematics of 10,000 orientations (IK + J + 1/kappa): median {med:.2f} ms over {repeats} runs")
    return med


if __name__ == "__main__":
    main()
