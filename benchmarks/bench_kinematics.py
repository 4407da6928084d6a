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


def _median_ms(design: Design, grid, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        Q = kin.orientation_matrix(grid[:, 0], grid[:, 1], grid[:, 2])
        ik = kin.inverse_kinematics(design, Q)
        kin.inverse_condition(kin.kinematic_jacobian(ik.v, ik.w, kin.u_axes(design)))
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def main(repeats: int = 30) -> float:
    """Median wall time [ms] of IK + J + 1/kappa over a 25 x 16 x 25 = 10,000 grid, for the coaxial design
    ID-I and for a general SPM (the same links, gamma = 35 deg)."""
    grid = kin.workspace_grid(25, 16, 25)
    assert len(grid) == 10_000
    med = _median_ms(Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659), grid, repeats)
    print(
        f"kinematics of 10,000 orientations (IK + J + 1/kappa), coaxial: median {med:.2f} ms over {repeats} runs (target <= 5 ms)"
    )
    gen = _median_ms(Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659, gamma=35.0), grid, repeats)
    print(f"kinematics of 10,000 orientations (IK + J + 1/kappa), general: median {gen:.2f} ms over {repeats} runs")
    return med


if __name__ == "__main__":
    main()
