"""Convergence of the study's search at its budget (the paper's: --generations 200) against a reference front
from 5x longer runs.

    .venv/bin/python benchmarks/convergence.py [--seeds 5] [--factor 5] [--workers N] [--config PATH]
                                               [--generations N]
                                               [--out benchmarks/convergence.json]
                                               [--also-reference FILE.json] [--check] [--quiet]

``--generations`` replaces the config's (the default study's is 130; the stored results are of 200, the
paper's budget: ``--generations 200``). For every seed s = 1..seeds, one run of ``factor`` times those
generations (40 x 1000) with the config's algorithm settings; the feasible front of the population after those
generations (40 x 200) is the short run's result. This is exactly the front of a separate 40 x 200 run with
that seed: the termination criterion draws no random numbers and changes nothing else (checked with
``--check``, which also runs the short runs separately and compares the fronts bitwise).
The reference front is the non-dominated set of the feasible fronts of all long runs; the hypervolumes
use the config's reference point (mass 12 kg, MGCI 1.0). Prints a markdown table (seed, HV of the
40 x 200 front, ratio to the reference HV, HV of the long run) and the spread over the seeds (target:
ratio >= 98 %), and writes the same figures to ``--out`` (JSON, written atomically). ``--also-reference``
takes the ``reference_front`` of an earlier such JSON (e.g. of other algorithm settings) and also reports each
run's ratio to the non-dominated union of both references (the best front known), so that a change of the
algorithm cannot look better by weakening its own reference. Progress goes to stderr: a bar over all the
runs' generations on a terminal, else a line every ~10 % of them and one per seed (``--quiet``: none).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from spm_pin.atomic import atomic_write_text
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.evaluate import VARIABLE_NAMES
from spm_pin.study import (
    Progress,
    front_objectives,
    hypervolume,
    make_backend,
    new_state,
    non_dominated,
    progress_mode,
    run_generations,
)

ROOT = Path(__file__).resolve().parent.parent


def _front_variables(algorithm) -> np.ndarray:
    """Design variables (deg, m) of the feasible non-dominated individuals, in front_objectives' order."""
    opt = algorithm.opt
    feas = opt.get("feas").astype(bool).ravel()
    return np.asarray(opt.get("X"), dtype=float)[feas]


def _run(
    config: StudyConfig,
    backend,
    tmp: Path,
    snapshot_at: int | None = None,
    bar: Progress | None = None,
    label: str = "",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Front (objectives) after the last generation, its variables, and the front after ``snapshot_at``;
    each generation advances ``bar`` by one."""
    state = new_state(config)
    snap: list[np.ndarray] = []
    done = 0 if bar is None else bar.n

    def progress(st, _wall: float) -> None:
        if st.generation == snapshot_at:
            snap.append(front_objectives(st.algorithm).copy())
        if bar is not None:
            hv = st.hv[-1] if st.hv else 0.0
            bar.update(done + st.generation, f"{label} gen {st.generation}/{config.algorithm.generations}  HV {hv:.5f}")

    run_generations(state, config, backend, tmp, progress=progress)
    final = front_objectives(state.algorithm)
    if bar is not None and state.generation < config.algorithm.generations:  # a search that ended early
        bar.update(done + config.algorithm.generations, f"{label} ended at gen {state.generation}")
    return final, _front_variables(state.algorithm), (snap[0] if snap else final)


def _relative(path: str) -> str:
    """``path`` relative to the repository if it lies in it."""
    p = Path(path).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--factor", type=int, default=5, help="length of the reference runs / the config's")
    parser.add_argument("--generations", type=int, help="replaces the config's (the stored results: 200)")
    parser.add_argument("--workers", type=int, default=0, help="0 = all cores")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "convergence.json"), help="JSON results")
    parser.add_argument("--check", action="store_true", help="also run each short run separately and compare")
    parser.add_argument("--also-reference", default="", help="an earlier convergence JSON: also the ratio to both")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = parser.parse_args()
    base = StudyConfig.from_file(args.config)
    base = dataclasses.replace(base, parallel=ParallelSettings(workers=args.workers))
    if args.generations is not None:
        if args.generations < 1:
            parser.error("--generations must be >= 1")
        base = dataclasses.replace(base, algorithm=dataclasses.replace(base.algorithm, generations=args.generations))
    try:  # a stored result of another budget is not overwritten by accident
        stored = json.loads(Path(args.out).read_text(encoding="utf-8")).get("generations")
    except (OSError, ValueError, AttributeError):
        stored = None
    if stored is not None and stored != base.algorithm.generations:
        parser.error(
            f"--out {args.out} holds a run of {stored} generations, this one has {base.algorithm.generations}: "
            f"pass --generations {stored}, or another --out"
        )
    F_earlier = np.zeros((0, 2))
    if args.also_reference:  # read (and checked) before the runs, not after them
        try:
            earlier = json.loads(Path(args.also_reference).read_text(encoding="utf-8"))
            F_earlier = np.array([[d["mass"], d["mgci"]] for d in earlier["reference_front"]], dtype=float)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            parser.error(
                f"--also-reference {args.also_reference}: not a convergence JSON with a reference_front ({exc})"
            )
        if list(earlier.get("hv_reference_point", [])) != list(base.hv_reference):
            parser.error(
                f"--also-reference {args.also_reference}: its hypervolume reference point "
                f"{earlier.get('hv_reference_point')} is not the config's {list(base.hv_reference)}"
            )
        if F_earlier.shape[0] == 0:
            parser.error(f"--also-reference {args.also_reference}: its reference_front is empty")
    backend = make_backend(base.evaluation, base.template, base.parallel)
    gens = base.algorithm.generations
    long_gens = gens * args.factor
    pop = base.algorithm.population
    rows: list[dict] = []
    long_fronts: list[np.ndarray] = []
    long_vars: list[np.ndarray] = []
    t0 = time.perf_counter()
    total = args.seeds * (long_gens + (gens if args.check else 0))
    bar = Progress(total, label="generations", mode=progress_mode(args.quiet), line_file=sys.stderr)
    try:
        with tempfile.TemporaryDirectory() as tmp, bar:
            for seed in range(1, args.seeds + 1):
                cfg = dataclasses.replace(base, seed=seed)
                long_cfg = dataclasses.replace(cfg, algorithm=dataclasses.replace(cfg.algorithm, generations=long_gens))
                t_seed = time.perf_counter()
                F_long, X_long, F = _run(long_cfg, backend, Path(tmp), snapshot_at=gens, bar=bar, label=f"seed {seed}")
                if args.check:
                    F_sep, _, _ = _run(cfg, backend, Path(tmp), bar=bar, label=f"seed {seed} check")
                    if F_sep.shape != F.shape or not np.array_equal(F_sep, F):
                        raise SystemExit(f"seed {seed}: the separate {gens}-generation run differs from the snapshot")
                long_fronts.append(F_long)
                long_vars.append(X_long)
                rows.append(
                    {
                        "seed": seed,
                        "hv": hypervolume(F, base.hv_reference),
                        "n_front": len(F),
                        "hv_long": hypervolume(F_long, base.hv_reference),
                        "n_front_long": len(F_long),
                        "wall_s": time.perf_counter() - t_seed,
                    }
                )
                bar.write(
                    f"seed {seed}: HV {rows[-1]['hv']:.5f} ({len(F)} designs, {gens} generations); long run HV "
                    f"{rows[-1]['hv_long']:.5f} ({time.perf_counter() - t0:.0f} s)"
                )
    finally:
        backend.close()
    union = np.concatenate(long_fronts)
    keep = non_dominated(union)
    ref_front = union[keep]
    ref_vars = np.concatenate(long_vars)[keep]
    order = np.argsort(ref_front[:, 0])
    hv_ref = hypervolume(ref_front, base.hv_reference)
    for r in rows:
        r["ratio"] = r["hv"] / hv_ref
    best_known: dict = {}
    if len(F_earlier):
        both = np.concatenate([ref_front, F_earlier])
        hv_best = hypervolume(both[non_dominated(both)], base.hv_reference)
        for r in rows:
            r["ratio_best_known"] = r["hv"] / hv_best
        best_known = {
            "also_reference": _relative(args.also_reference),
            "also_reference_hv": hypervolume(F_earlier, base.hv_reference),
            "best_known_hv": hv_best,
            "ratio_best_known": {
                "mean": statistics.mean(r["ratio_best_known"] for r in rows),
                "min": min(r["ratio_best_known"] for r in rows),
                "max": max(r["ratio_best_known"] for r in rows),
            },
            "n_seeds_at_98_best_known": sum(r["ratio_best_known"] >= 0.98 for r in rows),
        }
    hvs = [r["hv"] for r in rows]
    ratios = [r["ratio"] for r in rows]
    wall = time.perf_counter() - t0

    def spread(v: list[float]) -> dict[str, float]:
        return {"mean": statistics.mean(v), "min": min(v), "max": max(v), "std": statistics.pstdev(v)}

    summary = {
        "command": "python benchmarks/convergence.py " + " ".join(sys.argv[1:]),
        "config": _relative(args.config),
        "algorithm": dataclasses.asdict(base.algorithm),
        "population": pop,
        "generations": gens,
        "reference_generations": long_gens,
        "seeds": args.seeds,
        "hv_reference_point": list(base.hv_reference),
        "reference_hv": hv_ref,
        "reference_front_size": len(ref_front),
        "runs": rows,
        "hv": spread(hvs),
        "ratio": spread(ratios),
        "n_seeds_at_98": sum(r >= 0.98 for r in ratios),
        "target_ratio": 0.98,
        **best_known,
        "wall_s": wall,
        "workers": base.parallel.n_workers,
        "python": platform.python_version(),
        "reference_front": [
            {"mass": float(ref_front[k, 0]), "mgci": float(ref_front[k, 1])}
            | {n: float(v) for n, v in zip(VARIABLE_NAMES, ref_vars[k], strict=True)}
            for k in order
        ],
    }
    lines = [
        f"Reference front: {len(ref_front)} designs merged from {args.seeds} runs of {pop} x {long_gens}; "
        f"HV {hv_ref:.5f} (reference point {list(base.hv_reference)})",
        "",
        f"| seed | HV {pop} x {gens} | ratio to reference | HV {pop} x {long_gens} |",
        "|---:|---:|---:|---:|",
        *(f"| {r['seed']} | {r['hv']:.5f} | {100 * r['ratio']:.2f} % | {r['hv_long']:.5f} |" for r in rows),
        "",
        "| | mean | min | max | std |",
        "|---|---:|---:|---:|---:|",
        "| HV {} x {} | {mean:.5f} | {min:.5f} | {max:.5f} | {std:.5f} |".format(pop, gens, **spread(hvs)),
        "| ratio | {:.2f} % | {:.2f} % | {:.2f} % | {:.2f} % |".format(
            *(100 * spread(ratios)[k] for k in ("mean", "min", "max", "std"))
        ),
        "",
        f"{summary['n_seeds_at_98']} of {args.seeds} seeds reach >= 98 % of the reference HV; total {wall:.0f} s "
        f"({base.parallel.n_workers} workers)",
    ]
    if best_known:
        lines += [
            "",
            f"Against the union with {best_known['also_reference']} (HV {best_known['also_reference_hv']:.5f}): "
            f"best-known HV {best_known['best_known_hv']:.5f}; ratios "
            + " / ".join(f"{100 * r['ratio_best_known']:.2f} %" for r in rows)
            + f"; {best_known['n_seeds_at_98_best_known']} of {args.seeds} >= 98 %",
        ]
    print("\n".join(lines))
    atomic_write_text(args.out, json.dumps(summary, indent=2) + "\n")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
