"""When each family of the paper's study first holds a feasible design, seed by seed.

    .venv/bin/python benchmarks/first_feasible.py [--generations 40] [--seeds 1-16,373826382] [--set K=V]

Runs the generations of studies/wu2014-optimization.toml (no local solves, no polish) for each seed, two at a
time, and prints the first generation at which the alpha1 <= 90 deg and the alpha1 > 90 deg families evaluated
a feasible design ("None": not within the generations). With elitism a family's population holds a feasible
design from that generation on. docs/history.md, 'A family caught outside the feasible set (2026-12-20)',
gives the figures that led to ``[algorithm] restart_generations`` (measured with
``--set restart_generations=0``).
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.config.study import AlgorithmSettings
from spm_pin.study import make_backend, new_state, run_generations

ROOT = Path(__file__).resolve().parent.parent


def first_feasible(args: tuple[int, int, dict[str, Any]]) -> tuple[int, list[int | None]]:
    """(seed, [first feasible generation of the alpha1 <= 90 family, of the alpha1 > 90 family])."""
    seed, generations, overrides = args
    cfg = StudyConfig.from_file(ROOT / "studies" / "wu2014-optimization.toml")
    table = {**cfg.raw.get("algorithm", {}), **overrides, "solve_levels": 0, "polish_sweeps": 0}
    algorithm = dataclasses.replace(AlgorithmSettings.from_table(table), generations=generations)
    cfg = dataclasses.replace(cfg, seed=seed, parallel=ParallelSettings(workers=1), algorithm=algorithm)
    backend = make_backend(cfg.evaluation, cfg.template, cfg.parallel)
    with tempfile.TemporaryDirectory() as tmp:
        state = new_state(cfg)
        run_generations(state, cfg, backend, Path(tmp))
    H = state.history
    generation, alpha1, feasible = H[:, 0], H[:, 2], H[:, -1] > 0.0
    out: list[int | None] = []
    for family in (alpha1 <= 90.0, alpha1 > 90.0):
        found = generation[family & feasible]
        out.append(int(found.min()) if len(found) else None)
    return seed, out


def parse_seeds(text: str) -> list[int]:
    """Comma-separated seeds or inclusive ranges A-B."""
    seeds: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = (int(v) for v in part.split("-"))
            seeds.extend(range(a, b + 1))
        else:
            seeds.append(int(part))
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=40)
    parser.add_argument("--seeds", default="1-16,373826382,60553098")
    parser.add_argument("--set", action="append", default=[], help="an [algorithm] key=value (TOML value)")
    args = parser.parse_args()
    overrides = {k: v for item in args.set for k, v in tomllib.loads(item).items()}
    jobs = [(seed, args.generations, overrides) for seed in parse_seeds(args.seeds)]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        for seed, (low, high) in pool.imap(first_feasible, jobs):
            print(f"seed {seed}: first feasible generation, alpha1 <= 90: {low}, alpha1 > 90: {high}", flush=True)


if __name__ == "__main__":
    main()
