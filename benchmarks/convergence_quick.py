"""Quick proxy of benchmarks/convergence.py: only the short runs, against a stored reference HV.

    .venv/bin/python benchmarks/convergence_quick.py [--seeds 5] [--first-seed 1] [--jobs 2] [--config PATH]
                                                     [--generations N] [--reference
                                                     benchmarks/convergence.json] [--out FILE.json] [--quiet]

``--generations`` replaces the config's (the default study's is 130; the stored results are of 200, the
paper's budget: ``--generations 200``).

Runs seeds first-seed .. first-seed + seeds - 1 of the config's study (``jobs`` runs at a time, each
evaluated in-process) and prints each run's hypervolume, its ratio to the reference HV of ``--reference``
(the JSON written by benchmarks/convergence.py; or a number), the share of its front in the alpha1 > 90 deg
family (strictly above 90) and how many of its front's alpha1-mirror images cannot reach the workspace;
``--out`` also writes them as JSON. For tuning the algorithm settings: ~2-3 min for 5 seeds on 2 cores, with
the same search. The reference HV is only valid for the settings it was computed with: re-run
benchmarks/convergence.py for the figures to quote. Progress goes to stderr: a bar over all the runs'
generations on a terminal, else a line every ~10 % of them (``--quiet``: none).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from spm_pin.atomic import atomic_write_text
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.evaluate import Evaluator
from spm_pin.study import (
    Progress,
    archive_objectives,
    hypervolume,
    make_backend,
    new_state,
    progress_mode,
    run_generations,
)

ROOT = Path(__file__).resolve().parent.parent

#: (in a job) the generations done by all the jobs, shared with the parent
_DONE = None


def _init_job(done) -> None:  # noqa: ANN001
    global _DONE
    _DONE = done


def _count_generation(_state, _wall: float) -> None:
    if _DONE is not None:
        with _DONE.get_lock():
            _DONE.value += 1


def _config(path: str, generations: int | None) -> StudyConfig:
    """The config at ``path``, with ``generations`` generations if given."""
    cfg = StudyConfig.from_file(path)
    if generations is None:
        return cfg
    return dataclasses.replace(cfg, algorithm=dataclasses.replace(cfg.algorithm, generations=generations))


def _short_run(args: tuple[str, int, int | None]) -> tuple[int, float, float, int, float, int]:
    """(seed, HV, fraction of the front with alpha1 > 90 deg, front size, wall time, number of the front's
    alpha1-mirror images that cannot reach the workspace) of one run."""
    config_path, seed, generations = args
    cfg = _config(config_path, generations)
    cfg = dataclasses.replace(cfg, seed=seed, parallel=ParallelSettings(workers=1))
    backend = make_backend(cfg.evaluation, cfg.template, cfg.parallel)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        state = new_state(cfg)
        run_generations(state, cfg, backend, Path(tmp), progress=_count_generation)
    if _DONE is not None and state.generation < cfg.algorithm.generations:  # a search that ended early
        with _DONE.get_lock():
            _DONE.value += cfg.algorithm.generations - state.generation
    F = archive_objectives(state.history, state.archive)  # the study's front: its archive
    X = state.history[state.archive][:, 2 : 2 + len(cfg.bounds.names)]
    upper = float(np.mean(X[:, 0] > 90.0)) if len(X) else float("nan")
    # the front's alpha1 mirrors (alpha1 -> lower + upper - alpha1): how many cannot reach the workspace (g3 >
    # 0)
    ev = Evaluator(cfg.evaluation, cfg.template)
    lo, hi = cfg.bounds.lower[0], cfg.bounds.upper[0]
    mirrors = [ev.evaluate_variables([lo + hi - x[0], *x[1:]]) for x in X]
    unassemblable = sum((m.constraint_values["g3"] or 0.0) > 0.0 for m in mirrors)
    wall = time.perf_counter() - t0
    return seed, hypervolume(F, cfg.hv_reference), upper, len(F), wall, unassemblable


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    parser.add_argument("--seeds", type=int, default=5, help="number of seeds")
    parser.add_argument("--first-seed", type=int, default=1, help="the first seed")
    parser.add_argument("--generations", type=int, help="replaces the config's (the stored results: 200)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time")
    parser.add_argument("--reference", default=str(ROOT / "benchmarks" / "convergence.json"))
    parser.add_argument("--out", default="", help="also write the figures to this JSON file (atomically)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = parser.parse_args()
    if (
        args.seeds < 1
        or args.first_seed < 0
        or args.jobs < 1
        or (args.generations is not None and args.generations < 1)
    ):
        parser.error("--seeds, --jobs and --generations must be >= 1 and --first-seed >= 0")
    try:
        hv_ref = float(args.reference)
    except ValueError:
        hv_ref = float(json.loads(Path(args.reference).read_text(encoding="utf-8"))["reference_hv"])
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    done = ctx.Value("q", 0)
    total = args.seeds * _config(args.config, args.generations).algorithm.generations
    bar = Progress(total, label="generations", mode=progress_mode(args.quiet), line_file=sys.stderr)
    with ctx.Pool(args.jobs, initializer=_init_job, initargs=(done,)) as pool, bar:
        jobs = pool.map_async(
            _short_run,
            [(args.config, s, args.generations) for s in range(args.first_seed, args.first_seed + args.seeds)],
            chunksize=1,
        )
        shown = 0
        while True:
            jobs.wait(0.5)
            n = min(total, int(done.value))
            if n > shown:
                bar.update(n, f"{args.seeds} seeds, {args.jobs} at a time")
                shown = n
            if jobs.ready():
                break
        res = jobs.get()
    print(f"reference HV {hv_ref:.5f}\n")
    print("| seed | HV | ratio | front | alpha1 > 90 deg | mirrors not assemblable | wall |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for seed, hv, upper, n, wall, bad in res:
        print(f"| {seed} | {hv:.5f} | {100 * hv / hv_ref:.2f} % | {n} | {100 * upper:.0f} % | {bad} | {wall:.0f} s |")
    ratios = [r[1] / hv_ref for r in res]
    print(
        f"\nratio mean {100 * statistics.mean(ratios):.2f} %, min {100 * min(ratios):.2f} %, max "
        f"{100 * max(ratios):.2f} %, std {100 * statistics.pstdev(ratios):.2f} %; "
        f"{sum(r >= 0.98 for r in ratios)} of {len(ratios)} >= 98 %; total {time.perf_counter() - t0:.0f} s"
    )
    if args.out:
        summary = {
            "command": "python benchmarks/convergence_quick.py " + " ".join(sys.argv[1:]),
            "reference_hv": hv_ref,
            "runs": [
                {
                    "seed": seed,
                    "hv": hv,
                    "ratio": hv / hv_ref,
                    "n_front": n,
                    "alpha1_above_90": upper,
                    "mirrors_not_assemblable": bad,
                    "wall_s": wall,
                }
                for seed, hv, upper, n, wall, bad in res
            ],
            "ratio": {
                "mean": statistics.mean(ratios),
                "min": min(ratios),
                "max": max(ratios),
                "std": statistics.pstdev(ratios),
            },
            "n_seeds_at_98": sum(r >= 0.98 for r in ratios),
            "wall_s": time.perf_counter() - t0,
        }
        atomic_write_text(args.out, json.dumps(summary, indent=2) + "\n")
        print(f"written {args.out}")


if __name__ == "__main__":
    main()
