"""Benchmark of one full evaluation (spm_pin.evaluate): 12 x 10 x 12 grid, 200 samples per trajectory, g1-g7.

    .venv/bin/python benchmarks/bench_evaluate.py [--n 300]

Times ``Evaluator.evaluate_variables`` on one core over the paper's Table 5 designs and random designs
within Table 4's bounds (each call a new design, as in a study), and the parts of one evaluation.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from spm_pin.config import StudyConfig
from spm_pin.evaluate import EvaluationSettings, Evaluator, trajectory_torques_1thread
from spm_pin.paper import TABLE4, TABLE5

ROOT = Path(__file__).resolve().parent.parent


def median_ms(fn, repeat: int) -> float:
    """Median wall time [ms] of ``repeat`` calls of ``fn``."""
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
    print(f"  kinematics on the classes  {median_ms(lambda: ev.kinematic_point_values(d), 50):.3f} ms")
    print(f"  deflections (g5, g6)       {median_ms(lambda: ev.deflections(d), 50):.3f} ms")
    print(
        f"  torques, both trajectories {median_ms(lambda: [trajectory_torques_1thread(d, k, 200, (5, 5, 5)) for k in (1, 2)], 50):.3f} ms"
    )
    # a general SPM: no z-symmetry, every one of the 1,440 grid points is computed (g1, g3-g7), under the
    # settings of studies/general-optimization.toml, for a feasible design that study found
    cfg = StudyConfig.from_file(ROOT / "studies" / "general-optimization.toml")
    ev_g = Evaluator(cfg.evaluation, cfg.template)
    x_g = np.array([90.0, 87.31, 45.0, 0.0146, 0.155, 51.94])
    gen = [x_g + 1e-7 * k for k in range(40)]
    e_g = ev_g.evaluate_variables(gen[0])
    t_gen = []
    for x in gen:
        t = time.perf_counter()
        ev_g.evaluate_variables(x)
        t_gen.append(time.perf_counter() - t)
    print(
        f"general SPM ({ev_g.n_classes} grid points, feasible: {e_g.feasible}, constraints "
        f"{', '.join(e_g.active)}): median {1e3 * statistics.median(t_gen):.2f} ms over {len(t_gen)}"
    )


if __name__ == "__main__":
    main()
