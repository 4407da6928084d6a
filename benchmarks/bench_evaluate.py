"""Benchmark of one full evaluation (spm_pin.evaluate): 12 x 10 x 12 grid, 200 samples per trajectory, g1-g7.

    taskset -c 0 .venv/bin/python benchmarks/bench_evaluate.py [--n 300] [--plain 3]

Times, in one process on one core, over the paper's Table 5 designs and random designs within Table 4's
bounds (each call a new design, as in a study):

- the fast evaluation (``Evaluator``, the default: shared IK, fused kernels);
- the slow path (``Evaluator(fast=False)``: the per-concept functions, each with its own IK);
- a plain per-orientation implementation of the same evaluation (benchmarks/plain_evaluation.py: loops over
  orientations and samples), on the Table 5 designs, with its agreement on every output it computes;

and prints the ratios, the parts of one fast evaluation and a general SPM's evaluation.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from plain_evaluation import plain_evaluate

from spm_pin.config import StudyConfig
from spm_pin.evaluate import EvaluationSettings, Evaluator
from spm_pin.paper import TABLE4, TABLE5

ROOT = Path(__file__).resolve().parent.parent


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    """Median wall time [ms] of ``repeat`` calls of ``fn``."""
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1e3 * statistics.median(ts)


def timed(ev: Evaluator, xs: list[np.ndarray]) -> tuple[list[float], list[bool]]:
    """Wall time [s] of each evaluation and whether its workspace was reachable (g3 = 0)."""
    ts, ok = [], []
    for x in xs:
        t = time.perf_counter()
        e = ev.evaluate_variables(x)
        ts.append(time.perf_counter() - t)
        ok.append(e.constraint_values["g3"] == 0.0)
    return ts, ok


def outputs(ev: Evaluator, x: np.ndarray) -> dict[str, float]:
    """The outputs that plain_evaluate computes, from an Evaluator."""
    e = ev.evaluate_variables(x)
    g, d = e.constraint_values, e.diagnostics
    out = {"mass": e.mass, "mgci": e.mgci, **{k: float(g[k]) for k in ("g1", "g2", "g3", "g4", "g5", "g6", "g7")}}  # type: ignore[arg-type]
    out.update(
        min_inverse_condition=d.min_inverse_condition,
        max_translation_m=float(d.max_translation_m),  # type: ignore[arg-type]
        max_rotation_rad=float(d.max_rotation_rad),  # type: ignore[arg-type]
        max_torque_Nm=float(d.max_torque_Nm),  # type: ignore[arg-type]
    )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="random designs")
    parser.add_argument("--plain", type=int, default=3, help="Table 5 designs for the plain implementation (0-3)")
    args = parser.parse_args()
    settings = EvaluationSettings()
    fast, slow = Evaluator(settings), Evaluator(settings, fast=False)
    rng = np.random.default_rng(0)
    lo, hi = np.array(TABLE4["lower"]), np.array(TABLE4["upper"])
    X = list(lo + (hi - lo) * rng.random((args.n, 5)))
    paper = [np.array(v["x"], dtype=float) for v in TABLE5.values()]
    designs = [paper[k % 3] + 1e-6 * k for k in range(60)]  # a new design at every call
    for ev in (fast, slow):
        ev.evaluate_variables(paper[0])  # warm-up: builds the Pinocchio model
    print(f"grid {fast.n_points} points ({fast.n_classes} symmetry classes), 200 samples per trajectory, g1-g7")
    med: dict[str, float] = {}
    for name, ev in (("fast", fast), ("slow", slow)):
        t_paper, _ = timed(ev, designs)
        t_rand, ok = timed(ev, X)
        med[name] = 1e3 * statistics.median(t_paper)
        reach = [t for t, r in zip(t_rand, ok, strict=True) if r]
        unreach = [t for t, r in zip(t_rand, ok, strict=True) if not r]
        print(
            f"{name:4s} evaluation: Table 5 designs median {med[name]:.2f} ms over {len(t_paper)}; random reachable "
            f"{1e3 * statistics.median(reach):.2f} ms over {len(reach)}, unreachable "
            f"{1e3 * statistics.median(unreach):.2f} ms over {len(unreach)}"
        )
    print(f"slow / fast: {med['slow'] / med['fast']:.1f}; target (issue 13): the fast evaluation <= 2 ms")
    if args.plain:
        t_plain, worst = [], 0.0
        for x in paper[: args.plain]:
            t = time.perf_counter()
            p = plain_evaluate(settings, fast.design(x))
            t_plain.append(time.perf_counter() - t)
            f = outputs(fast, x)
            for k, v in f.items():
                if v != p[k]:
                    worst = max(worst, abs(v - p[k]) / max(abs(v), abs(p[k])))
        mp = 1e3 * statistics.median(t_plain)
        print(
            f"plain per-orientation implementation: median {mp:.0f} ms over {len(t_plain)} Table 5 designs; "
            f"largest relative difference from the fast evaluation over its {len(f)} outputs: {worst:.1e}"
        )
        print(f"plain / fast: {mp / med['fast']:.0f} (target >= 200); plain / slow: {mp / med['slow']:.0f}")
    d = fast.design(paper[0])
    ik, traj_ik, miss, _ = fast._shared_ik(d)  # the parts of one evaluation, through its private steps
    assert fast._kernel is not None and traj_ik is not None
    kernel = fast._kernel
    print("parts of one fast evaluation (ID-I, median):")
    label = f"IK + miss, {fast.n_classes} classes + {len(kernel)} samples"
    print(f"  {label:<36s} {median_ms(lambda: fast._shared_ik(d), 100):.3f} ms")
    print(f"  {'1/kappa, gaps':<36s} {median_ms(lambda: fast._kinematics(d, ik, miss), 100):.3f} ms")
    print(f"  {'deflections (g5, g6)':<36s} {median_ms(lambda: fast.deflections(d, ik), 100):.3f} ms")
    print(
        f"  {f'torques (g7), {len(kernel)} samples':<36s} "
        f"{median_ms(lambda: kernel.peaks(d, traj_ik, settings.constraints.external_moment), 100):.3f} ms"
    )
    from spm_pin.dynamics.inverse import cached_model

    others = iter([fast.design(paper[0] + 1e-6 * k) for k in range(1, 200)])
    print(f"  {'Pinocchio model update':<36s} {median_ms(lambda: cached_model(next(others)), 100):.3f} ms")
    # a general SPM: no z-symmetry, every one of the 1,440 grid points is computed (g1, g3-g7), under the
    # settings of studies/general-optimization.toml, for a feasible design that study found
    cfg = StudyConfig.from_file(ROOT / "studies" / "general-optimization.toml")
    for fast_g in (True, False):
        ev_g = Evaluator(cfg.evaluation, cfg.template, fast=fast_g)
        x_g = np.array([90.0, 87.31, 45.0, 0.0146, 0.155, 51.94])
        gen = [x_g + 1e-7 * k for k in range(40)]
        e_g = ev_g.evaluate_variables(gen[0])
        t_gen, _ = timed(ev_g, gen)
        print(
            f"general SPM, {'fast' if fast_g else 'slow'} ({ev_g.n_classes} grid points, feasible: {e_g.feasible}, "
            f"constraints {', '.join(e_g.active)}): median {1e3 * statistics.median(t_gen):.2f} ms over {len(t_gen)}"
            + (" (target <= 6 ms)" if fast_g else "")
        )
    assert math.isfinite(med["fast"])


if __name__ == "__main__":
    main()
