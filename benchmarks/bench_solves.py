"""A round of the paper's study's local solves, as tasks on the workers against lock-step batches.

    .venv/bin/python benchmarks/bench_solves.py [--workers 2] [--repeat 3]

Runs the generations of studies/wu2014-optimization.toml (seed 1, no solves, no polish), then the second round
of local solves (24 levels) from its archive, alternately through ``map_solves`` (each solve, COBYLA
included, one task on a worker: what the study does) and through ``run_solves`` with the backend's ``map``
(the solves in lock-step threads in this process, one batch of their points per step), and prints both wall
times and whether they evaluated the same designs in the same order.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.study import make_backend, new_state, run_generations
from spm_pin.study.solves import interleave, level_solves, run_solves

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    cfg = StudyConfig.from_file(ROOT / "studies" / "wu2014-optimization.toml")
    algorithm = dataclasses.replace(cfg.algorithm, solve_levels=0, polish_sweeps=0)
    cfg = dataclasses.replace(cfg, seed=1, parallel=ParallelSettings(workers=args.workers), algorithm=algorithm)
    backend = make_backend(cfg.evaluation, cfg.template, cfg.parallel)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            state = new_state(cfg)
            run_generations(state, cfg, backend, Path(tmp))
        solves = level_solves(state.history, state.archive, len(cfg.bounds.names), 24)
        budget = 60
        for _ in range(args.repeat):
            t = time.perf_counter()
            X_tasks, _ = interleave(backend.map_solves(solves, cfg.bounds, budget), len(cfg.bounds.names))  # type: ignore[attr-defined]
            t_tasks = time.perf_counter() - t
            t = time.perf_counter()
            X_lock, _ = run_solves(solves, cfg.bounds, backend.map, budget)
            t_lock = time.perf_counter() - t
            same = np.array_equal(X_tasks, X_lock)
            print(
                f"{len(solves)} solves, {len(X_tasks)} evaluations on {backend.description}: as tasks {t_tasks:.2f} s, "
                f"in lock-step {t_lock:.2f} s; the same designs in the same order: {same}",
                flush=True,
            )
    finally:
        backend.close()


if __name__ == "__main__":
    main()
