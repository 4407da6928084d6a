"""The best front known of the paper's study: fronts from many runs, merged, re-evaluated and polished long.

    .venv/bin/python benchmarks/best_front.py [FRONTS.json ...] [--levels 48] [--solve-evaluations 120]
                                              [--sweeps 10] [--points 80] [--workers 2]
                                              [--out benchmarks/best_front.json]

Sources: the reference fronts stored in benchmarks/convergence.json and convergence_single_population.json
(40 x 1000 runs of earlier searches), the previous best front (``--out``, if it exists) and the fronts of the
run files given (written by benchmarks/seed_robustness.py). Every design is evaluated again with the current
spm_pin (so the front is that of today's model), the feasible non-dominated ones form an archive; the study's
local solves (spm_pin/study/solves.py: the anchors, then ``--levels`` levels of the MGCI, each for at most
``--solve-evaluations``) and its polish (spm_pin/study/polish.py: ``--sweeps`` sweeps from ``--points``
designs) run on it. The result,
its hypervolume (reference point of the study config) and how it was obtained are written to ``--out`` (JSON,
atomically). Every ratio in docs/validation.md, 'Convergence' is against this file's ``hv``; when a new method
finds a better front, the reference moves up and the older ratios go down.
"""

from __future__ import annotations

import argparse
import json
import time
from datetime import date
from pathlib import Path

import numpy as np

from spm_pin.atomic import atomic_write_text
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.study import archive_objectives, hypervolume, make_backend, non_dominated, update_archive
from spm_pin.study.loop import _history_rows
from spm_pin.study.polish import SHRINK, PolishProblem, polish_sweep, sweep_candidates
from spm_pin.study.solves import anchor_solves, level_solves, run_solves

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("alpha1", "alpha2", "beta", "a", "R")


def stored_reference(path: Path) -> list[list[float]]:
    """The designs of a convergence JSON's ``reference_front`` (dicts of the variables)."""
    if not path.is_file():
        return []
    doc = json.loads(path.read_text(encoding="utf-8"))
    return [[float(p[k]) for k in NAMES] for p in doc.get("reference_front", [])]


def _json_rows(doc: dict) -> str:
    """``doc`` as indented JSON with each design of the fronts on one line."""
    head = {k: v for k, v in doc.items() if k not in ("front_F", "front_X")}
    text = json.dumps(head, indent=1)[:-2]
    for key in ("front_F", "front_X"):
        rows = ",\n  ".join(json.dumps(r) for r in doc[key])
        text += f',\n "{key}": [\n  {rows}\n ]'
    return text + "\n}\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", help="run files of benchmarks/seed_robustness.py")
    parser.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    parser.add_argument("--levels", type=int, default=48, help="levels of the MGCI of the local solves")
    parser.add_argument("--solve-evaluations", type=int, default=120, help="evaluations of one solve at most")
    parser.add_argument("--sweeps", type=int, default=10)
    parser.add_argument("--points", type=int, default=80)
    parser.add_argument("--step", type=float, default=1.0, help="the first sweep's step [deg]")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "best_front.json"))
    args = parser.parse_args()
    cfg = StudyConfig.from_file(args.config)
    t0 = time.perf_counter()
    sources: dict[str, int] = {}
    X: list[list[float]] = []
    for name in ("convergence.json", "convergence_single_population.json"):
        got = stored_reference(ROOT / "benchmarks" / name)
        sources[f"benchmarks/{name} reference_front"] = len(got)
        X += got
    out = Path(args.out)
    if out.is_file():
        prev = json.loads(out.read_text(encoding="utf-8"))["front_X"]
        sources[f"{out.name} (previous best)"] = len(prev)
        X += prev
    runs_X: list[list[float]] = []
    runs_F: list[list[float]] = []
    for path in args.runs:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        n = 0
        for r in doc["runs"]:
            runs_X += r["front_X"]
            runs_F += r["front_F"]
            n += len(r["front_X"])
        sources[f"{path} ({len(doc['runs'])} runs, preset {doc['preset']})"] = n
    if runs_X:  # the runs' fronts, reduced to their union's front by their own objectives before re-evaluation
        keep = non_dominated(np.array(runs_F))
        X += [runs_X[i] for i in keep]
        sources["the runs' fronts, non-dominated in their union"] = len(keep)
    Xa = np.unique(np.array(X, dtype=float), axis=0)
    backend = make_backend(cfg.evaluation, cfg.template, ParallelSettings(workers=args.workers))
    try:
        evals = backend.map(Xa)
        history = _history_rows(0, Xa, evals)
        archive = update_archive(history, np.zeros(0, dtype=np.int64), 0)
        hv_merged = hypervolume(archive_objectives(history, archive), cfg.hv_reference)
        print(f"{len(Xa)} designs merged, {len(archive)} non-dominated feasible: HV {hv_merged:.5f}")

        def add(step: int, Xs: np.ndarray, ev: list) -> float:
            """Append a step's evaluations to the history and the archive; the archive's hypervolume."""
            nonlocal history, archive
            first = history.shape[0]
            history = np.concatenate([history, _history_rows(step, Xs, ev).reshape(-1, history.shape[1])])
            archive = update_archive(history, archive, first)
            return hypervolume(archive_objectives(history, archive), cfg.hv_reference)

        n_solve = 0
        for k, solves in enumerate((anchor_solves, lambda h, a, n: level_solves(h, a, n, args.levels))):
            Xs, ev = run_solves(solves(history, archive, 5), cfg.bounds, backend.map, args.solve_evaluations)
            n_solve += len(ev)
            hv = add(k + 1, Xs, ev)
            print(f"local solves, round {k + 1}: HV {hv:.5f}, {len(archive)} designs, {n_solve} evaluations")
        problem = PolishProblem(cfg.bounds, cfg.evaluation.constraints.R0, not cfg.template.is_coaxial)
        n_polish = 0
        for k in range(args.sweeps):
            starts = sweep_candidates(history, archive, problem, args.points, args.step * SHRINK**k)
            Xp, ev = polish_sweep(starts, problem, backend.map)
            n_polish += len(ev)
            hv = add(k + 3, Xp, ev)
            print(f"sweep {k + 1}: HV {hv:.5f}, {len(archive)} designs, {n_polish} evaluations")
    finally:
        backend.close()
    F = archive_objectives(history, archive)
    front_X = history[archive][:, 2:7]
    order = np.lexsort((F[:, 1], F[:, 0]))
    doc = {
        "about": "the best front known of studies/wu2014-optimization.toml (benchmarks/best_front.py)",
        "date": date.today().isoformat(),
        "command": "python benchmarks/best_front.py "
        + " ".join(args.runs)
        + f" --levels {args.levels} --solve-evaluations {args.solve_evaluations}"
        + f" --sweeps {args.sweeps} --points {args.points} --step {args.step}",
        "hv_reference_point": list(cfg.hv_reference),
        "hv": hypervolume(F, cfg.hv_reference),
        "hv_merged_before_polish": hv_merged,
        "sources": sources,
        "solve_evaluations": n_solve,
        "polish_evaluations": n_polish,
        "wall_s": time.perf_counter() - t0,
        "front_F": F[order].tolist(),
        "front_X": front_X[order].tolist(),
    }
    atomic_write_text(out, _json_rows(doc))
    print(f"best front known: HV {doc['hv']:.5f}, {len(F)} designs -> {out}")


if __name__ == "__main__":
    main()
