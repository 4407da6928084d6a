"""Benchmark: worst-case deflections of one design over the 12 x 10 x 12 workspace grid (1,440 orientations).

``worst_deflections`` takes any orientations and computes the compliance at each; the evaluation computes it
once per symmetry class of the grid (120 for a coaxial SPM) and rotates it to the 1,440 points
(``Evaluator.deflections`` with the classes' IK: ``spm_pin.evaluate.deflections``), which is timed too, with
and without that IK. Target (issue 13): <= 2 ms on one core. Run on one core with
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 taskset -c 0 .venv/bin/python benchmarks/bench_stiffness.py``.
"""

from __future__ import annotations

import argparse
import statistics
import time

from spm_pin.design import Design
from spm_pin.evaluate import EvaluationSettings, Evaluator
from spm_pin.kinematics import workspace_grid
from spm_pin.stiffness import StiffnessSettings, cartesian_stiffness, strength_constraints, worst_deflections

ID_I = (47.2, 91.7, 88.4, 0.0120, 0.1659)


def bench(fn, repeats: int) -> float:  # noqa: ANN001
    """Median wall time [ms] of ``fn()`` over ``repeats`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    design = Design.from_degrees(*ID_I)
    grid = workspace_grid(12, 10, 12)
    for name in ("box", "axes"):
        s = StiffnessSettings(moment_set=name)
        ms = bench(lambda s=s: worst_deflections(design, s, grid), args.repeats)
        print(f"worst_deflections ({name}), {len(grid)} orientations: median {ms:.2f} ms (target <= 2 ms)")
    ev = Evaluator(EvaluationSettings(), design)
    ik = ev._class_ik(design)
    n_cls = ev.n_classes
    ms = bench(lambda: ev.deflections(design, ik), args.repeats)
    print(f"the evaluation's grid deflections (box), {len(grid)} points from {n_cls} classes: median {ms:.2f} ms")
    ms = bench(lambda: ev.deflections(design, ev._class_ik(design)), args.repeats)
    print(f"the same with the classes' inverse kinematics: median {ms:.2f} ms (target <= 2 ms)")
    s = StiffnessSettings()
    print(
        f"strength_constraints, {len(grid)} orientations: median "
        f"{bench(lambda: strength_constraints(design, s, grid), args.repeats):.2f} ms"
    )
    print(
        f"cartesian_stiffness, {len(grid)} orientations: median "
        f"{bench(lambda: cartesian_stiffness(design, s, grid), args.repeats):.2f} ms"
    )


if __name__ == "__main__":
    main()
