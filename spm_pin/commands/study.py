"""``spm-pin study run CONFIG`` / ``spm-pin study resume DIR``: NSGA-II design studies (Eq. 31).

``run`` validates the whole config before creating anything, refuses an existing non-empty results folder,
writes ``config.toml`` (the config as run, CLI overrides applied) and checkpoints as the generations go (at
most every 2 s, and whenever it stops), and finally the results (see :mod:`spm_pin.report`). Progress: a bar
updated in place on a terminal, a line every ~10 % of the generations otherwise, nothing with ``--quiet``.
Ctrl-C (or SIGTERM) stops with the last completed generation's checkpoint written (exit 130), shuts the
workers down and prints how to resume; ``resume`` continues to exactly the result of an uninterrupted run. A
checkpoint of spm_pin 0.1.0 (a pickle) is read only with ``resume --trust-pickle``.
"""

from __future__ import annotations

import argparse
import copy
import datetime as _dt
import logging
import signal
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..config import StudyConfig, load_toml
from ..errors import ConfigError, SpmError
from ..report import toml_text, write_results
from ..study import (
    LEGACY_CHECKPOINT_NAME,
    FamilySplitSearch,
    Progress,
    StudyInterrupted,
    StudyState,
    archive_objectives,
    has_checkpoint,
    load_checkpoint,
    make_backend,
    new_state,
    progress_mode,
    run_generations,
    write_checkpoint,
)

NAME = "study"
HELP = "multiobjective design study with NSGA-II (paper Sec. 4, 5.2): run, resume"

log = logging.getLogger(__name__)


def _int_at_least(lo: int, note: str = "") -> Any:
    """argparse type: an integer >= ``lo``."""

    def parse(text: str) -> int:
        try:
            val = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if val < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}{note}, got {val}")
        return val

    return parse


_positive_int = _int_at_least(1)
_workers = _int_at_least(0, " (0 = all cores)")


def _backend_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers", type=_workers, metavar="N", help="local worker processes (0 = all cores; 1 = in-process)"
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://10.0.0.1:8786")
    p.add_argument(
        "--quiet", action="store_true", help="no progress (default: a bar on a terminal, else a line every ~10 %%)"
    )
    p.add_argument("--stop-after", type=_positive_int, help=argparse.SUPPRESS)  # testing: stop like Ctrl-C


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Subcommands ``run`` and ``resume``."""
    sub = parser.add_subparsers(dest="study_command", metavar="SUBCOMMAND", required=True)
    p_run = sub.add_parser("run", help="run a study from a TOML config", description="run a study from a TOML config")
    p_run.add_argument("config", help="study config, e.g. studies/wu2014-optimization.toml")
    p_run.add_argument("--out", metavar="DIR", help="results folder (default [study] out_dir/<name>-<timestamp>)")
    p_run.add_argument("--generations", type=_positive_int, metavar="N", help="override [algorithm] generations")
    _backend_flags(p_run)
    p_res = sub.add_parser("resume", help="continue an interrupted study", description="continue an interrupted study")
    p_res.add_argument("dir", help="the study's results folder")
    p_res.add_argument(
        "--trust-pickle",
        action="store_true",
        help=f"read a {LEGACY_CHECKPOINT_NAME} of spm_pin 0.1.0 (a pickle: loading it can run any code)",
    )
    _backend_flags(p_res)


def _apply_parallel_overrides(cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    cfg = copy.deepcopy(cfg)
    if args.workers is not None or args.scheduler is not None:
        par = dict(cfg.get("parallel", {}))
        if args.workers is not None:
            par["workers"] = args.workers
            par.setdefault("scheduler", "")
            if args.scheduler is None:
                par["scheduler"] = ""
        if args.scheduler is not None:
            par["scheduler"] = args.scheduler
        cfg["parallel"] = par
    return cfg


def _default_out(config: StudyConfig) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(config.out_dir) / f"{config.name}-{stamp}"
    out, k = base, 2
    while out.exists():
        out = base.with_name(f"{base.name}-{k}")
        k += 1
    return out


def _status(state: StudyState) -> str:
    """The progress text of a generation: evaluations, feasible share, best objectives, hypervolume."""
    front = archive_objectives(state.history, state.archive)
    best = (
        f"lightest {front[:, 0].min():.3f} kg  best MGCI {front[:, 1].min():.4f}"
        if len(front)
        else "no feasible design yet"
    )
    feasible = f"{100 * state.feasible_fraction[-1]:5.1f}%" if state.feasible_fraction else "    -"
    hv = f"{state.final_hypervolume:.4f}" if state.hv else "-"
    polish = (
        f"  polish sweep {state.polish_done}"
        if state.polish_done
        else (f"  local solves {state.solves_done}/2" if state.solves_done else "")
    )
    return f"evals {state.n_evaluations:6d}  feasible {feasible}  {best}  HV {hv}{polish}"


def _progress(progress: Progress, quiet: bool) -> Any:
    def report(state: StudyState, wall: float) -> None:
        status = _status(state)
        if quiet:
            log.info("gen %d/%d  %s  (%.1f s)", state.generation, progress.total, status, wall)
        progress.update(state.generation, status, elapsed=wall, final=state.complete)

    return report


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt  # SIGTERM stops like Ctrl-C: checkpoint kept, workers shut down


def _run_or_resume(
    state: StudyState, config: StudyConfig, out: Path, args: argparse.Namespace, backend: Any = None
) -> int:
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _run_with_backend(state, config, out, args, backend)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run_with_backend(
    state: StudyState, config: StudyConfig, out: Path, args: argparse.Namespace, backend: Any = None
) -> int:
    if backend is None:
        backend = make_backend(config.evaluation, config.template, config.parallel)
    try:
        if not args.quiet:
            print(
                f"study {config.name}: {config.algorithm.population} x {config.algorithm.generations}"
                f"{_families(state)}, seed "
                f"{config.seed}, evaluations on {backend.description}; results in {out}",
                flush=True,
            )
        progress = Progress(config.algorithm.generations, initial=state.generation, mode=progress_mode(args.quiet))
        try:
            with progress:
                run_generations(state, config, backend, out, _progress(progress, args.quiet), args.stop_after)
        except StudyInterrupted as stop:
            print(f"spm-pin study: interrupted: {stop}", file=sys.stderr)
            return 130
        summary = write_results(out, state, config, backend.description)
    finally:
        backend.close()
    hv = summary["final_hypervolume"]
    print(
        f"done: {summary['evaluations']} evaluations in {summary['wall_time_s']:.1f} s; "
        f"{summary['pareto_size']} Pareto designs; hypervolume {hv:.4f}; results in {out}"
    )
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    cfg = load_toml(args.config)
    if args.generations is not None:
        cfg = copy.deepcopy(cfg)
        cfg.setdefault("algorithm", {})
        if not isinstance(cfg["algorithm"], dict):
            raise ConfigError("algorithm", "must be a table")
        cfg["algorithm"]["generations"] = args.generations
    cfg = _apply_parallel_overrides(cfg, args)
    config = StudyConfig.from_config(cfg, default_name=Path(args.config).stem)
    if "name" not in cfg.get("study", {}):  # keep the resolved name, so that `resume` uses it too
        cfg = {**cfg, "study": {**cfg.get("study", {}), "name": config.name}}
    # and the search's structure, whose defaults have changed between versions
    cfg = {**cfg, "algorithm": {**cfg.get("algorithm", {}), **_search_keys(config)}}
    config = StudyConfig.from_config(cfg)
    out = Path(args.out) if args.out else _default_out(config)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SpmError(
            f"results folder {out} exists and is not empty; choose another --out or remove it"
            + (f" (to continue it: spm-pin study resume {out})" if has_checkpoint(out) else "")
        )
    if config.visualization.record and config.visualization.poster:
        from ..errors import SpmError as _SpmError
        from ..render import find_browser

        try:
            find_browser()
        except _SpmError as err:  # said now, not after the search; the recordings are still written
            print(f"spm-pin study: warning: posters will be skipped: {err}", file=sys.stderr)
    state = new_state(config)  # before creating the folder: any error leaves nothing behind
    backend = make_backend(config.evaluation, config.template, config.parallel)  # a bad scheduler fails here
    try:
        out.mkdir(parents=True, exist_ok=True)
    except BaseException:
        backend.close()
        raise
    from ..atomic import atomic_write_text

    atomic_write_text(out / "config.toml", toml_text(cfg, header=f"spm_pin study {config.name}: the config as run"))
    write_checkpoint(out, state)
    return _run_or_resume(state, config, out, args, backend)


def _families(state: StudyState) -> str:
    islands = getattr(state.algorithm, "islands", [])
    if len(islands) < 2:
        return ""
    return (
        " (alpha1 families "
        + " + ".join(f"{a.problem.xl[0]:g}-{a.problem.xu[0]:g} deg: {a.pop_size}" for a in islands)
        + ")"
    )


def _search_keys(config: StudyConfig) -> dict[str, Any]:
    """The algorithm keys whose defaults have changed between versions, as resolved (kept in config.toml)."""
    a = config.algorithm
    return {
        "generations": a.generations,
        "split_families": a.split_families,
        "restart_generations": a.restart_generations,
        "beta_face_fraction": a.beta_face_fraction,
        "mirror_prob": a.mirror_prob,
        "difference_prob": a.difference_prob,
        "solve_levels": a.solve_levels,
        "solve_evaluations": a.solve_evaluations,
        "polish_sweeps": a.polish_sweeps,
        "polish_points": a.polish_points,
        "polish_step_deg": a.polish_step_deg,
    }


def _one_population_keys(algorithm: Any) -> dict[str, Any]:
    """The keys of a single-population search (``split_families = false``, or a checkpoint of spm_pin 0.1,
    whose config may lack them), read from its pickled mutation and sampling, which are what the search really
    does; ``study resume`` fills in only the keys its config lacks."""
    mutation = algorithm.mating.mutation
    return {
        "split_families": False,
        "beta_face_fraction": float(getattr(algorithm.initialization.sampling, "fraction", 0.0)),  # 0.1: uniform
        "mirror_prob": float(mutation.mirror_prob),
        "difference_prob": float(getattr(mutation, "difference_prob", 0.0)),
        "generations": int(algorithm.termination.n_max_gen),
    }


def _cmd_resume(args: argparse.Namespace) -> int:
    out = Path(args.dir)
    state = load_checkpoint(out, trust_pickle=args.trust_pickle)
    if not isinstance(state.algorithm, FamilySplitSearch):  # (a checkpoint of 0.1 may lack the keys)
        algorithm = {**_one_population_keys(state.algorithm), **state.config_raw.get("algorithm", {})}
        state.config_raw = {**state.config_raw, "algorithm": algorithm}  # kept by the next checkpoints
    for key in ("polish_sweeps", "solve_levels"):  # written before the polish or the solves: none, as it ran
        if key not in state.config_raw.get("algorithm", {}):
            algorithm = {**state.config_raw.get("algorithm", {}), key: 0}
            state.config_raw = {**state.config_raw, "algorithm": algorithm}
    cfg = _apply_parallel_overrides(state.config_raw, args)
    config = StudyConfig.from_config(cfg, default_name=out.name)
    if state.complete and (out / "summary.json").is_file():
        print(f"study {config.name} in {out} is already complete ({state.generation} generations)")
        return 0
    return _run_or_resume(state, config, out, args)


def run(args: argparse.Namespace) -> int:
    """Dispatch to ``run`` or ``resume``."""
    with np.errstate(all="ignore"):  # candidate designs near singularities: handled, not worth a warning
        if args.study_command == "run":
            return _cmd_run(args)
        return _cmd_resume(args)
