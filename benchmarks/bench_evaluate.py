"""Benchmark of one full evaluation (spm_pin.evaluate): 12 x 10 x 12 grid, 200 samples per trajectory, g1-g7.

    .venv/bin/python benchmarks/bench_evaluate.py [--n 300]

Times ``Evaluator.evaluate_variables`` on one core over the paper's Table 5 designs and random designs
within Table 4's bounds (each call a new design, as in a study), and the parts of one evaluation.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from spm_pin.evaluate import EvaluationSettings, Evaluator, trajectory_torques_1thread
from spm_pin.paper import TABLE4, TABLE5


def _ms(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1e3 * statistics.median(ts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="random designs")
    args = parser.parse_args()
    ev = Evaluator(EvaluationSettings())
    rng = np.random.default_rng(0)
    lo, hi = np.array(TABLE4["lower"]), np.array(TABLE4["upper"])
    X = lo + (hi - lo) * rng.random((args.n, 5))
    paper = [np.array(v["x"]) for v in TABLE5.values()]
    ev.evaluate_variables(paper[0])  # warm-up: builds the Pinocchio model
    full, partial = [], []
    for x in X:
        t = time.perf_counter()
        e = ev.evaluate_variables(x)
        dt = time.perf_counter() - t
        (full if e.constraint_values["g3"] == 0.0 else partial).append(dt)
    designs = [paper[k % 3] + 1e-6 * k for k in range(60)]  # a new design at every call
    t_paper = []
    for x in designs:
        t = time.perf_counter()
        ev.evaluate_variables(x)
        t_paper.append(time.perf_counter() - t)
    print(f"grid {ev.n_points} points ({ev.n_classes} symmetry classes), 200 samples per trajectory, g1-g7")
    print(f"paper designs (full evaluation): median {1e3 * statistics.median(t_paper):.2f} ms over {len(t_paper)}")
    if full:
        print(f"random reachable designs:        median {1e3 * statistics.median(full):.2f} ms over {len(full)}")
    if partial:
        print(f"random unreachable designs:      median {1e3 * statistics.median(partial):.2f} ms over {len(partial)}")
    d = ev.design(paper[0])
    print("parts of one evaluation (ID-I, median):")
    print(f"  kinematics on the classes  {_ms(lambda: ev.kinematic_point_values(d), 50):.3f} ms")
    print(f"  deflections (g5, g6)       {_ms(lambda: ev.deflections(d), 50):.3f} ms")
    print(
        f"  torques, both trajectories {_ms(lambda: [trajectory_torques_1thread(d, k, 200, (5, 5, 5)) for k in (1, 2)], 50):.3f} ms"
    )


if __name__ == "__main__":
    main()
