"""Seed robustness of a study's search: each seed's front against the best front known.

    .venv/bin/python benchmarks/seed_robustness.py run --seeds random20 --out runs.json [--preset paper]
    .venv/bin/python benchmarks/seed_robustness.py run --seeds 1-20 --out runs-1-20.json
    .venv/bin/python benchmarks/seed_robustness.py report runs-random.json runs-1-20.json
                                                   [--reference benchmarks/best_front.json]
    .venv/bin/python benchmarks/seed_robustness.py strip runs.json benchmarks/seed_robustness_NAME.json

``run`` runs the config's study (default studies/wu2014-optimization.toml) once per seed, ``--jobs`` at a
time, each in-process in a temporary folder, and writes every run's front (the archive), hypervolume,
evaluations and wall time to ``--out`` (JSON, atomically). ``report`` prints, per file, each run's ratio to
the hypervolume of the best front known, the minimum and median ratio, the share of runs whose front holds
both families (alpha1 <= 90 and > 90 deg) and the wall times.

The seeds ``random20`` were drawn once, on 2026-12-20, before any run of this benchmark, with Python's
``secrets.randbelow(10**9)`` twenty times (printed, then copied here); ``1-20`` are the seeds the search was
tuned on in earlier sessions. ``random20b`` were drawn the same way later that day, after the local solves
(spm_pin/study/solves.py) had been tried on six seeds of the other two sets and before any run with them;
``random20c`` after a run of ``random20b`` had led to a change of the solves (three anchor starts a family),
before any run with them. ``random20d`` were drawn the same way in a later session (2026-12-20), after the
choice of one polish sweep for the time bound (docs/history.md, 'A cheaper search for the time bound
(2026-12-20)') and before any run with it; ``random20e`` after a run of ``random20d`` had shown a family
caught outside the feasible set, which made the search restart such a family (docs/history.md, 'A family
caught outside the feasible set (2026-12-20)'), before any run with the restarts; ``random20f`` after 130
generations instead of 200 had been chosen on seeds 1-20 (docs/history.md, 'Fewer generations for the time
bound (2026-12-20)'), before any run with them; ``random20g`` after 20 polish points a sweep instead of 40 had
been chosen on seeds 1-20, before any run with them; ``random20h`` in a fourth session, after the shared
kernels were rewritten (which changes the search's path in the last bits), before any run with them;
``random20i`` in a fifth session, after the evaluation's speed-up (again a change in the last bits), before
any run with it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import statistics
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from spm_pin.atomic import atomic_write_text
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.config.study import AlgorithmSettings
from spm_pin.study import archive_objectives, make_backend, new_state, run_generations

ROOT = Path(__file__).resolve().parent.parent

#: drawn with secrets.randbelow(10**9) on 2026-12-20, before any run (module docstring)
RANDOM20 = (
    950821883, 60362343, 445327910, 604683420, 676385014, 783258111, 864671988, 273618474, 234937929, 543491045,
    209782917, 424071748, 502777533, 568129026, 763473294, 62333437, 785408167, 779630891, 249626807, 468826869,
)  # fmt: skip


#: drawn the same way on 2026-12-20, after the local solves were built and tuned on six seeds of RANDOM20 and
#: 1-20, before any run with them: the seeds the shipped search was not tuned on
RANDOM20B = (
    415511102, 154392350, 161792463, 382926583, 488073164, 249655380, 120711746, 353638195, 108884634, 149778236,
    559385850, 522523951, 703558401, 476199800, 431120528, 913380298, 313229915, 880220026, 691480044, 561128884,
)  # fmt: skip


#: drawn the same way on 2026-12-20, after RANDOM20B had shown one run whose light-end solve stalled at its
#: start (which made the anchors start from three designs, not one), before any run with them
RANDOM20C = (
    728623335, 247204595, 725613573, 103768357, 145628119, 692040494, 865610101, 143603811, 53078697, 632734159,
    789780455, 968983349, 150424724, 140180315, 703056763, 835763364, 237076532, 386704823, 797561339, 600995025,
)  # fmt: skip


#: drawn the same way, after the default search was cut to one polish sweep, before any run of it
RANDOM20D = (
    60553098, 222270111, 996938190, 102547437, 284495341, 10636738, 736526450, 240104196, 1513059, 474883017,
    675434785, 602239417, 22565839, 154345414, 931503027, 726495738, 227325164, 667940009, 867391803, 373826382,
)  # fmt: skip


#: drawn the same way, after the restarts of a family caught outside the feasible set, before any run of them
RANDOM20E = (
    308231937, 364184474, 424240997, 915885673, 151390922, 890801755, 454606656, 562410735, 891711856, 799715281,
    909127568, 373854715, 629306446, 816874364, 252457692, 945899599, 109701981, 248984937, 16374429, 371581330,
)  # fmt: skip


#: drawn the same way, after 130 generations had been chosen for the time bound (on seeds 1-20), before any
#: run of them
RANDOM20F = (
    449963137, 779312949, 996627490, 23818136, 747563043, 430238325, 550969455, 837242743, 398859307, 956897169,
    255933441, 30866483, 513881227, 70139976, 211949817, 977135480, 225217616, 179989015, 412535282, 861803339,
)  # fmt: skip


#: drawn the same way, after 20 polish points a sweep instead of 40 had been chosen (on seeds 1-20), before
#: any run of them
RANDOM20G = (
    285123253, 14637084, 82688667, 802096351, 811868352, 156804720, 933306327, 834355428, 553825573, 521844044,
    32061750, 178707808, 96959359, 807516613, 425092022, 805683294, 686353967, 489164220, 801936903, 635966033,
)  # fmt: skip


#: drawn the same way in a fourth session (2026-12-20), after the shared kernels had been rewritten (the
#: search's path changes in the last bits), before any run of them
#: (docs/performance.md, 'The kernels of the fourth session (2026-12-20)')
RANDOM20H = (
    800264559, 246658862, 955940665, 507398368, 878490018, 221156942, 703203860, 430063476, 693215383, 593003269,
    260080465, 399913824, 794496299, 190958621, 844975562, 578776312, 856698550, 553850922, 540015948, 260473438,
)  # fmt: skip


#: drawn the same way in a fifth session (2026-12-21), after the evaluation's speed-up (the three-fold
#: classes, the deflections by one matrix product, the joint angles from the axes' products), which changes
#: the search's path in the last bits, before any run of it
#: (docs/performance.md, 'The fifth session (2026-12-21)')
RANDOM20I = (
    135214985, 586661776, 583568919, 437653491, 873003510, 221730459, 967171449, 280301350, 583301183, 358042642,
    907703065, 786834447, 222499577, 320536613, 861304084, 115445439, 136059246, 979165306, 571086422, 687316157,
)  # fmt: skip


#: the named seed sets of ``--seeds``
SEED_SETS = {
    "random20": RANDOM20,
    "random20b": RANDOM20B,
    "random20c": RANDOM20C,
    "random20d": RANDOM20D,
    "random20e": RANDOM20E,
    "random20f": RANDOM20F,
    "random20g": RANDOM20G,
    "random20h": RANDOM20H,
    "random20i": RANDOM20I,
}


def parse_seeds(text: str) -> list[int]:
    """A name of :data:`SEED_SETS`, ``A-B`` (inclusive) or a comma-separated list."""
    if text in SEED_SETS:
        return list(SEED_SETS[text])
    if "-" in text:
        a, b = (int(v) for v in text.split("-"))
        return list(range(a, b + 1))
    return [int(v) for v in text.split(",")]


def one_run(args: tuple[str, int, str]) -> dict[str, Any]:
    """One study run: its archive's objectives and variables, hypervolume, evaluations, wall time."""
    config_path, seed, preset, overrides = args
    cfg = StudyConfig.from_file(config_path)
    # a preset replaces the file's search keys: the preset's values and the defaults; --set overrides keys
    table = {"preset": preset} if preset else dict(cfg.raw.get("algorithm", {}))
    algorithm = AlgorithmSettings.from_table({**table, **overrides})
    cfg = dataclasses.replace(cfg, seed=seed, parallel=ParallelSettings(workers=1), algorithm=algorithm)
    backend = make_backend(cfg.evaluation, cfg.template, cfg.parallel)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        state = new_state(cfg)
        run_generations(state, cfg, backend, Path(tmp))
    wall = time.perf_counter() - t0
    F = archive_objectives(state.history, state.archive)
    nv = len(cfg.bounds.names)
    X = state.history[state.archive][:, 2 : 2 + nv]
    return {
        "seed": seed,
        "hv": state.final_hypervolume,
        "hv_after_generations": state.hv[-1] if state.hv else 0.0,
        "evaluations": state.n_evaluations,
        "hv_after_solves": state.hv_solves[-1] if state.hv_solves else None,
        "solve_evaluations": state.solve_evaluations,
        "polish_evaluations": state.polish_evaluations,
        "wall_s": wall,
        "front_F": F.tolist(),
        "front_X": X.tolist(),
    }


def cmd_run(args: argparse.Namespace) -> None:
    seeds = parse_seeds(args.seeds)
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(args.jobs) as pool:
        overrides = dict(parse_setting(v) for v in args.set)
        runs = pool.map(one_run, [(args.config, s, args.preset, overrides) for s in seeds], chunksize=1)
    cfg = StudyConfig.from_file(args.config)
    config = Path(args.config).resolve()
    shown = str(config.relative_to(ROOT)) if config.is_relative_to(ROOT) else config.name
    doc = {
        "command": f"python benchmarks/seed_robustness.py run --config {shown} --seeds {args.seeds}"
        + (f" --preset {args.preset}" if args.preset else "")
        + "".join(f" --set {v}" for v in args.set)
        + f" --jobs {args.jobs} --out {Path(args.out).name}",
        "config": shown,
        "preset": args.preset or cfg.algorithm.preset,
        "seeds": seeds,
        "hv_reference_point": list(cfg.hv_reference),
        "jobs": args.jobs,
        "total_wall_s": time.perf_counter() - t0,
        "runs": runs,
    }
    atomic_write_text(args.out, json.dumps(doc, indent=1) + "\n")
    for r in runs:
        print(f"seed {r['seed']:>10d}: HV {r['hv']:.5f} ({r['evaluations']} evaluations, {r['wall_s']:.1f} s)")


def parse_setting(text: str) -> tuple[str, Any]:
    """``key=value`` of an [algorithm] key, the value read as TOML (``solve_levels=8``)."""
    key, _, value = text.partition("=")
    return key.strip(), tomllib.loads(f"v = {value}")["v"]


def both_families(X: np.ndarray) -> bool:
    return bool(len(X)) and bool(np.any(X[:, 0] <= 90.0)) and bool(np.any(X[:, 0] > 90.0))


def cmd_report(args: argparse.Namespace) -> None:
    ref = json.loads(Path(args.reference).read_text(encoding="utf-8"))
    hv_best = float(ref["hv"])
    print(f"best front known: HV {hv_best:.5f} ({Path(args.reference).name}, {len(ref['front_F'])} designs)")
    for path in args.files:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        ratios = [r["hv"] / hv_best for r in doc["runs"]]
        fam = [
            both_families(np.array(r["front_X"]))
            if "front_X" in r
            else r["front_alpha1_le_90"] > 0 and r["front_alpha1_gt_90"] > 0
            for r in doc["runs"]
        ]
        walls = [r["wall_s"] for r in doc["runs"]]
        print(f"\n{path}: preset {doc['preset']}, seeds {doc['seeds'][0]}..{doc['seeds'][-1]} ({len(ratios)})")
        print("| seed | HV | ratio | both families | evaluations | wall [s] |")
        print("|---:|---:|---:|:---:|---:|---:|")
        for r, q, f in zip(doc["runs"], ratios, fam, strict=True):
            print(
                f"| {r['seed']} | {r['hv']:.5f} | {100 * q:.2f} % | {'yes' if f else 'no'} | {r['evaluations']} | {r['wall_s']:.1f} |"
            )
        print(
            f"min {100 * min(ratios):.2f} %, median {100 * statistics.median(ratios):.2f} %, mean "
            f"{100 * statistics.mean(ratios):.2f} %; >= 99 %: {sum(q >= 0.99 for q in ratios)} of {len(ratios)}; "
            f"both families: {sum(fam)} of {len(fam)}; wall per run (one core each, {doc['jobs']} at a time) "
            f"median {statistics.median(walls):.1f} s"
        )


def cmd_strip(args: argparse.Namespace) -> None:
    """Keep each run's figures, not its front (the files stored in benchmarks/): the front's size, its designs
    per family and its mass range instead of its objectives and variables."""
    doc = json.loads(Path(args.file).read_text(encoding="utf-8"))
    for r in doc["runs"]:
        if "front_X" not in r:
            continue
        X, F = np.array(r.pop("front_X")), np.array(r.pop("front_F"))
        r["front_size"] = len(X)
        r["front_alpha1_le_90"] = int(np.sum(X[:, 0] <= 90.0)) if len(X) else 0
        r["front_alpha1_gt_90"] = int(np.sum(X[:, 0] > 90.0)) if len(X) else 0
        r["front_mass_range_kg"] = [float(F[:, 0].min()), float(F[:, 0].max())] if len(F) else None
    atomic_write_text(Path(args.out), json.dumps(doc, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(required=True)
    run = sub.add_parser("run")
    run.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    run.add_argument("--seeds", default="random20")
    run.add_argument("--preset", default="", help="replace the config's search by this preset (e.g. paper)")
    run.add_argument("--jobs", type=int, default=2)
    run.add_argument("--set", action="append", default=[], help="an [algorithm] key=value (TOML value); repeatable")
    run.add_argument("--out", required=True)
    run.set_defaults(func=cmd_run)
    rep = sub.add_parser("report")
    rep.add_argument("files", nargs="+")
    rep.add_argument("--reference", default=str(ROOT / "benchmarks" / "best_front.json"))
    rep.set_defaults(func=cmd_report)
    strip = sub.add_parser("strip", help="write FILE without the fronts to OUT (as stored in benchmarks/)")
    strip.add_argument("file")
    strip.add_argument("out")
    strip.set_defaults(func=cmd_strip)
    args = parser.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
