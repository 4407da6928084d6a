"""Tests of the design study (spm_pin.problem, spm_pin.study, spm_pin.results, spm_pin.plots) through
``spm-pin study``: outputs, resume, backends, configuration errors."""

from __future__ import annotations

import csv
import json
import pickle
import signal
import struct
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spm_pin import cli
from spm_pin.config import StudyConfig
from spm_pin.errors import ConfigError
from spm_pin.report import toml_text
from spm_pin.study import non_dominated, select_designs

TINY = """
[study]
name = "tiny"
seed = 7

[study.bounds]
alpha1 = [45.0, 135.0]
beta = [60.0, 90.0]

[algorithm]
population = 8
generations = 3
polish_sweeps = 0
solve_levels = 0

[workspace]
n_phi = 4
n_tilt = 3
n_sigma = 4

[constraints]
trajectory_samples = 20

[parallel]
workers = 1
"""

NO_PICTURES = "\n[outputs]\nplots = false\nurdf = false\n"

#: bounds around feasible designs (found by the quick study; alpha1 < 90 deg: one family, one
#: population): a study in them has a feasible front, so its selected designs are written and the
#: checks of a feasible front run
FEASIBLE_BOUNDS = {
    "alpha1": [54.0, 60.0],
    "alpha2": [85.0, 91.0],
    "beta": [80.0, 90.0],
    "a": [0.016, 0.020],
    "R": [0.140, 0.150],
}


def _with_bounds(text: str, bounds: dict[str, list[float]]) -> str:
    """A study config (TOML text) with its [study.bounds] replaced by ``bounds``."""
    cfg = tomllib.loads(text)
    cfg["study"]["bounds"] = bounds
    out = toml_text(cfg)
    assert tomllib.loads(out)["study"]["bounds"] == bounds
    return out


TINY_FEASIBLE = _with_bounds(TINY, FEASIBLE_BOUNDS)


def _write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_tiny_study_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """8 x 3 evaluations in bounds around feasible designs: the outputs, a feasible front that the history
    does not dominate, the selected designs' folders, and no overwrite of a finished study."""
    out = tmp_path / "run"
    assert cli.main(["study", "run", str(_write(tmp_path, TINY_FEASIBLE)), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert stdout.count("gen ") == 3 and "HV" in stdout
    for name in (
        "config.toml",
        "pareto.csv",
        "history.csv",
        "summary.json",
        "checkpoint.json",
        "pareto.png",
        "scatter_matrix.png",
        "convergence.png",
    ):
        assert (out / name).is_file(), name
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["algorithm"]["population"] == 8 and cfg["study"]["bounds"] == FEASIBLE_BOUNDS
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 7 and summary["evaluations"] == 24 and len(summary["hypervolume"]) == 3
    assert len(list(out.glob("checkpoint-*.npz"))) == 1  # the arrays of the last checkpoint only
    assert set(summary["versions"]) >= {"spm_pin", "pymoo", "pin", "numpy"}
    assert set(summary["paper_designs"]) == {"ID-I", "ID-II", "ID-III"}
    history = _csv(out / "history.csv")
    assert len(history) == 24 and {r["generation"] for r in history} == {"1", "2", "3"}
    pareto = _csv(out / "pareto.csv")
    F = np.array([[float(r["mass_kg"]), float(r["mgci"])] for r in pareto])
    assert len(F) >= 3  # enough for the two extremes and the knee
    assert len(non_dominated(F)) == len(F)
    assert summary["pareto_feasible"] is True and summary["pareto_size"] == len(F)
    assert all(r["feasible"] == "true" for r in pareto)
    for r in pareto:
        assert all(float(r[g]) <= 0.0 for g in ("g1", "g2", "g3", "g4", "g5", "g6", "g7"))
        for var, unit in (("alpha1", "deg"), ("alpha2", "deg"), ("beta", "deg"), ("a", "m"), ("R", "m")):
            lo, hi = FEASIBLE_BOUNDS[var]
            assert lo <= float(r[f"{var}_{unit}"]) <= hi
    # no feasible evaluation of the history dominates the front (the front's own rows are among them)
    feas = np.array([[float(r["mass"]), float(r["mgci"])] for r in history if r["feasible"] == "true"])
    assert len(feas) >= len(F)
    for f in feas:
        assert not np.any(np.all(f <= F, axis=1) & np.any(f < F, axis=1))
    by_family = summary["fig11"]["by_family"]
    low = sum(float(r["alpha1_deg"]) <= 90.0 for r in pareto)
    assert (by_family["alpha1 <= 90"]["n_designs"], by_family["alpha1 > 90"]["n_designs"]) == (low, len(F) - low)
    assert sorted(sel["id"] for sel in summary["selected"]) == ["ID-I", "ID-II", "ID-III"]
    for sel in summary["selected"]:
        folder = out / "designs" / sel["id"]
        assert _png_size(folder / "torques.png")[0] > 300
        assert (folder / "spm.urdf").read_text().lstrip().startswith("<?xml")
        assert json.loads((folder / "evaluation.json").read_text())["feasible"] is True
        assert "design" in tomllib.loads((folder / "design.toml").read_text())
    for name in ("pareto.png", "scatter_matrix.png", "convergence.png"):
        w, h = _png_size(out / name)
        assert w > 300 and h > 300, name
    # an existing non-empty folder is never overwritten
    assert cli.main(["study", "run", str(_write(tmp_path, TINY_FEASIBLE)), "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert cli.main(["study", "resume", str(out)]) == 0
    assert "already complete" in capsys.readouterr().out


def test_resume_after_interruption_is_bitwise_identical(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = _write(tmp_path, TINY.replace("generations = 3", "generations = 5") + NO_PICTURES)
    full, part = tmp_path / "full", tmp_path / "part"
    assert cli.main(["study", "run", str(cfg), "--out", str(full), "--quiet"]) == 0
    assert cli.main(["study", "run", str(cfg), "--out", str(part), "--quiet", "--stop-after", "2"]) == 130
    err = capsys.readouterr().err
    assert f"spm-pin study resume {part}" in err
    assert not (part / "pareto.csv").exists() and (part / "checkpoint.json").exists()
    assert cli.main(["study", "resume", str(part), "--quiet", "--stop-after", "4"]) == 130
    assert cli.main(["study", "resume", str(part), "--quiet"]) == 0
    for name in ("pareto.csv", "history.csv"):
        assert (part / name).read_bytes() == (full / name).read_bytes(), name
    a, b = (json.loads((d / "summary.json").read_text()) for d in (full, part))
    assert a["hypervolume"] == b["hypervolume"] and a["evaluations"] == b["evaluations"] == 40


def _sigint_as_in_a_terminal() -> None:
    """(preexec_fn) Give the child the default SIGINT disposition, whatever the test runner's: a
    job started in the background by a non-interactive shell inherits SIGINT ignored, and Python
    then keeps ignoring it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _checkpoint_generation(out: Path) -> int:
    """The generation of the checkpoint in ``out`` (-1 while there is none)."""
    try:
        return int(json.loads((out / "checkpoint.json").read_text())["state"]["generation"])
    except (OSError, ValueError, KeyError):
        return -1


def test_ctrl_c_writes_a_resumable_checkpoint(tmp_path: Path) -> None:
    cfg = _write(tmp_path, TINY.replace("generations = 3", "generations = 400") + NO_PICTURES)
    out = tmp_path / "sigint"
    proc = subprocess.Popen(
        [sys.executable, "-m", "spm_pin.cli", "study", "run", str(cfg), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_sigint_as_in_a_terminal,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and _checkpoint_generation(out) < 3 and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert f"spm-pin study resume {out}" in err and "Traceback" not in err
    from spm_pin.study import load_checkpoint

    state = load_checkpoint(out)
    assert state.generation >= 3 and state.n_evaluations == 8 * state.generation and not state.complete


def _front(out: Path) -> bytes:
    return (out / "pareto.csv").read_bytes()


@pytest.mark.cluster
def test_backends_give_the_same_front(tmp_path: Path) -> None:
    cfg = _write(tmp_path, TINY + NO_PICTURES)
    fronts = {}
    for label, flags in (("serial", ["--workers", "1"]), ("two", ["--workers", "2"])):
        out = tmp_path / label
        assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", *flags]) == 0
        fronts[label] = _front(out)
        assert (out / "history.csv").read_bytes() == (tmp_path / "serial" / "history.csv").read_bytes()
    from dask.distributed import LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    try:
        out = tmp_path / "dask"
        assert (
            cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--scheduler", cluster.scheduler_address])
            == 0
        )
        fronts["dask"] = _front(out)
        summary = json.loads((out / "summary.json").read_text())
        assert "Dask" in summary["backend"]
    finally:
        cluster.close()
    assert fronts["serial"] == fronts["two"] == fronts["dask"]


BAD = [
    ("[study]\nname = 'x'\nsed = 3\n", "study.sed"),
    ("[study.bounds]\nalpha1 = [135.0, 45.0]\n", "study.bounds.alpha1"),
    ("[algorithm]\npopulation = 3\n", "algorithm.population"),
    ("[algorithm]\ncrossover_prob = 1.5\n", "algorithm.crossover_prob"),
    ("[algorithm]\ndifference_prob = -0.1\n", "algorithm.difference_prob"),
    ("[algorithm]\ndifference_scale = [1.0, 0.5]\n", "algorithm.difference_scale"),
    ("[algorithm]\nmirror_prob = 0.1\n", "algorithm.mirror_prob"),  # the mirror needs split_families = false
    ("[algorithm]\npopulation = 6\n", "algorithm.population"),  # 4 per family at least
    ("[algorithm]\nbeta_face_fraction = 1.5\n", "algorithm.beta_face_fraction"),
    ("[algorithm]\nsplit_families = 1\n", "algorithm.split_families"),
    ("[workspace]\nn_phi = 0\n", "workspace.n_phi"),
    ("[constraints]\nactive = ['g9']\n", "constraints.active"),
    ("[stiffness]\nmoment_set = 'sphere'\n", "stiffness.moment_set"),
    ("[bounds]\nalpha1 = [45.0, 135.0]\n", "bounds"),
    ("[parallel]\nworkers = -1\n", "parallel.workers"),
    ("[outputs]\npictures = true\n", "outputs.pictures"),
]


@pytest.mark.parametrize(("text", "field"), BAD)
def test_bad_configs_fail_before_creating_anything(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    cfg = _write(tmp_path, text)
    out = tmp_path / "never"
    assert cli.main(["study", "run", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and field in err
    assert not out.exists()


def test_missing_config_and_missing_checkpoint(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["study", "run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such config file" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert cli.main(["study", "resume", str(tmp_path)]) == 2
    assert "checkpoint" in capsys.readouterr().err


def test_shipped_study_configs_validate() -> None:
    root = Path(__file__).resolve().parent.parent / "studies"
    full = StudyConfig.from_file(root / "wu2014-optimization.toml")
    assert (full.algorithm.population, full.algorithm.generations) == (40, 130)  # Table 3: 40 x 200, below
    paper = StudyConfig.from_file(root / "wu2014-paper-search.toml")
    assert (paper.algorithm.population, paper.algorithm.generations) == (40, 200)  # paper Table 3
    assert full.bounds.lower == (45.0, 45.0, 45.0, 0.005, 0.120)  # paper Table 4
    assert full.bounds.upper == (135.0, 135.0, 90.0, 0.030, 0.300)
    ws = (
        full.evaluation.workspace
    )  # the default 12 x 10 x 12 grid (docs/conventions.md, 'Orientation and angular velocity')
    assert (ws.n_phi, ws.n_tilt, ws.n_sigma) == (12, 10, 12)
    assert full.evaluation.constraints.trajectory_samples >= 200
    quick = StudyConfig.from_file(root / "wu2014-quick.toml")
    assert quick.name == "wu2014-quick"
    with pytest.raises(ConfigError, match="design.alpha1"):  # an evaluation config is not a study
        StudyConfig.from_file(root / "wu2014-id-i.toml")


def test_knee_and_extremes() -> None:
    """ID-III the lightest design, ID-I the best MGCI, ID-II the knee: the design farthest from the line
    through the two extremes in objectives normalized by them (docs/model.md, 'Search'), computed here."""
    F = np.array([[8.0, 0.75], [8.2, 0.5], [8.5, 0.47], [9.0, 0.46], [8.05, 0.7]])
    sel = {s.id: s.index for s in select_designs(F)}
    lightest, best = int(np.argmin(F[:, 0])), int(np.argmin(F[:, 1]))
    Fn = (F - F.min(axis=0)) / (F.max(axis=0) - F.min(axis=0))  # the extremes at (0, 1) and (1, 0)
    distance = (1.0 - Fn[:, 0] - Fn[:, 1]) / np.sqrt(2.0)  # below the line x + y = 1
    knee = int(np.argmax(distance))
    assert (lightest, best, knee) == (0, 3, 1)  # the inputs do exercise three distinct designs
    assert sel["ID-III"] == lightest and sel["ID-I"] == best and sel["ID-II"] == knee
    one = select_designs(F[:1])
    assert [(s.id, s.index) for s in one] == [("ID-I", 0)]  # one design: selected once
    two = select_designs(F[[0, 3]])
    assert sorted(s.index for s in two) == [0, 1]  # two designs: the extremes, no knee
    # a kinematic twin 0.17 kg heavier whose MGCI is one unit in the last place lower: ID-I is the lighter one
    twin = np.vstack([F, [9.17, np.nextafter(0.46, 0.0)]])
    assert {s.id: s.index for s in select_designs(twin)} == {"ID-I": 3, "ID-II": knee, "ID-III": 0}  # nor the knee
    assert {s.id: s.index for s in select_designs(np.vstack([F, [9.17, 0.4599]]))}["ID-I"] == 5  # a real gain


def test_non_dominated() -> None:
    F = np.array([[1.0, 3.0], [2.0, 2.0], [2.0, 3.0], [3.0, 1.0], [3.0, 1.0]])
    assert non_dominated(F).tolist() == [0, 1, 3, 4]


def test_toml_writer_round_trips() -> None:
    data = {
        "study": {"name": "x", "seed": 3, "bounds": {"a": [0.005, 0.03]}},
        "stiffness": {"actuator_stiffness": 1e6, "moment_set": "box", "flag": True},
        "design": {"working_mode": [1, -1, 1]},
    }
    assert tomllib.loads(toml_text(data, header="hello")) == data


@pytest.mark.slow
def test_quick_study_runs_end_to_end(tmp_path: Path) -> None:
    """The shipped quick study (timed in benchmarks/bench_study.py) runs and finds designs (posters off)."""
    root = Path(__file__).resolve().parent.parent / "studies"
    cfg = tmp_path / "quick.toml"
    cfg.write_text((root / "wu2014-quick.toml").read_text().replace("poster = true", "poster = false"))
    assert cli.main(["study", "run", str(cfg), "--out", str(tmp_path / "q"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "q" / "summary.json").read_text())
    assert summary["complete"] and summary["search_evaluations"] == 16 * 15
    assert summary["polish_evaluations"] > 0 and summary["solve_evaluations"] > 0
    assert summary["evaluations"] == 16 * 15 + summary["solve_evaluations"] + summary["polish_evaluations"]
    assert summary["pareto_feasible"] and summary["pareto_size"] >= 1


def test_default_results_folder_and_generation_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = TINY.replace("seed = 7", f'seed = 7\nout_dir = "{tmp_path / "res"}"') + NO_PICTURES
    cfg = _write(tmp_path, text)
    assert cli.main(["study", "run", str(cfg), "--generations", "2", "--quiet"]) == 0
    assert cli.main(["study", "run", str(cfg), "--generations", "2", "--quiet"]) == 0  # same second: new folder
    runs = sorted((tmp_path / "res").iterdir())
    assert len(runs) == 2 and all(r.name.startswith("tiny-") for r in runs)
    for run in runs:
        assert json.loads((run / "summary.json").read_text())["evaluations"] == 16
        assert tomllib.loads((run / "config.toml").read_text())["algorithm"]["generations"] == 2


def test_study_records_the_selected_designs_and_writes_an_index(tmp_path: Path) -> None:
    """[visualization] record = true: each selected design gets a self-contained anim.html, and index.html
    links the pictures, the selected designs' files and their recordings (all relative links that exist)."""
    import re

    cfg = tmp_path / "vis.toml"
    quick = tomllib.loads((Path(__file__).resolve().parent.parent / "studies" / "wu2014-quick.toml").read_text())
    quick["algorithm"].update(population=8, generations=2)
    quick["visualization"].update(record=True, poster=False)
    cfg.write_text(_with_bounds(toml_text(quick), FEASIBLE_BOUNDS))  # a feasible front: designs are selected
    out = tmp_path / "res"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    index = (out / "index.html").read_text()
    assert summary["pareto_feasible"] is True and len(summary["selected"]) >= 1
    for sel in summary["selected"]:
        anim = out / "designs" / sel["id"] / "anim.html"
        assert "anim.html" in sel["files"] and anim.stat().st_size > 100_000
        assert "<script" in anim.read_text()
        assert f"designs/{sel['id']}/anim.html" in index
    links = re.findall(r'(?:href|src)="([^"]+)"', index)
    assert {f"designs/{sel['id']}/anim.html" for sel in summary["selected"]} <= set(links)
    for link in links:
        assert not link.startswith(("http:", "https:", "/")), link
        assert (out / link).exists(), link


def test_mirror_mutation_reflects_alpha1_within_the_bounds() -> None:
    """SpmMutation without difference steps = polynomial mutation, then alpha1 -> lower + upper - alpha1 for a
    fraction of offspring."""
    from pymoo.core.population import Population
    from pymoo.operators.mutation.pm import PM

    from spm_pin.config import Bounds
    from spm_pin.study import SpmMutation, SpmProblem

    problem = SpmProblem(Bounds.from_table({}), 7)
    X = np.tile([60.0, 90.0, 80.0, 0.01, 0.2], (200, 1))

    def mutate(op: Any, seed: int) -> np.ndarray:
        pop = Population.new(X=X.copy())
        return op.do(problem, pop, random_state=np.random.default_rng(seed)).get("X")

    plain = mutate(PM(prob=1.0, eta=20.0), 3)
    none = mutate(SpmMutation(mirror_prob=0.0, prob=1.0, eta=20.0), 3)
    np.testing.assert_array_equal(none, plain)
    every = mutate(SpmMutation(mirror_prob=1.0, prob=1.0, eta=20.0), 3)
    np.testing.assert_allclose(every[:, 0], 45.0 + 135.0 - plain[:, 0])  # 180 deg - alpha1
    np.testing.assert_array_equal(every[:, 1:], plain[:, 1:])
    some = mutate(SpmMutation(mirror_prob=0.1, prob=1.0, eta=20.0), 3)
    frac = np.mean(np.abs(some[:, 0] - plain[:, 0]) > 1e-9)
    assert 0.03 < frac < 0.2
    assert np.all((some[:, 0] >= 45.0) & (some[:, 0] <= 135.0))


def test_difference_step_moves_offspring_along_a_difference_of_two_population_members() -> None:
    """difference_prob = 1: every offspring x becomes x + F (y_r1 - y_r2) for two distinct members y of the
    algorithm's current population and F in difference_scale; the pair and F are recovered here by least
    squares over all ordered pairs. With difference_prob = 0.3 about 30 % of the offspring take the step and
    the others are exactly the polynomial mutation's."""
    from types import SimpleNamespace

    from pymoo.core.population import Population
    from pymoo.operators.mutation.pm import PM

    from spm_pin.config import Bounds
    from spm_pin.study import SpmMutation, SpmProblem

    problem = SpmProblem(Bounds.from_table({}), 7)
    rng = np.random.default_rng(0)
    lo, hi = np.array([80.0, 80.0, 60.0, 0.015, 0.2]), np.array([100.0, 100.0, 75.0, 0.02, 0.25])
    Y = lo + (hi - lo) * rng.random((12, 5))  # the population, well inside the bounds (no clipping)
    algorithm = SimpleNamespace(pop=Population.new(X=Y))
    X = lo + (hi - lo) * rng.random((300, 5))  # the offspring before mutation, each its own base point

    def mutate(op: Any, seed: int) -> np.ndarray:
        pop = Population.new(X=X.copy())
        return op.do(problem, pop, random_state=np.random.default_rng(seed), algorithm=algorithm).get("X")

    out = mutate(SpmMutation(mirror_prob=0.0, difference_prob=1.0, difference_scale=(0.5, 0.7), prob=1.0), 5)
    D = (Y[:, None, :] - Y[None, :, :]).reshape(-1, 5)  # every ordered pair (r1, r2); r1 == r2 gives 0
    scale = problem.xu - problem.xl
    Dn = D / scale
    used_pairs, factors = set(), []
    for x, row in zip(X, out, strict=True):
        step = (row - x) / scale
        f = Dn @ step / np.maximum(np.einsum("ij,ij->i", Dn, Dn), 1e-300)
        resid = np.linalg.norm(step[None, :] - f[:, None] * Dn, axis=1)
        # (r1, r2) and (r2, r1) fit equally well, with F of opposite signs: exactly one has F > 0
        match = np.flatnonzero((resid < 1e-9) & (f > 0.0))
        assert len(match) == 1, (resid.min(), f[np.argmin(resid)])
        k = int(match[0])
        r1, r2 = divmod(k, len(Y))
        assert r1 != r2
        used_pairs.add((r1, r2))
        factors.append(f[k])
    assert len(used_pairs) > 50  # the pairs are drawn at random, not one fixed direction
    assert min(factors) >= 0.5 - 1e-12 and max(factors) <= 0.7 + 1e-12  # F from difference_scale ...
    assert min(factors) < 0.52 and max(factors) > 0.68  # ... spread over it

    plain = mutate(PM(prob=1.0, eta=20.0), 7)
    some = mutate(SpmMutation(mirror_prob=0.0, difference_prob=0.3, prob=1.0, eta=20.0), 7)
    stepped = np.any(np.abs(some - plain) > 1e-12, axis=1)
    assert 0.2 < stepped.mean() < 0.4
    np.testing.assert_array_equal(some[~stepped], plain[~stepped])


def test_study_algorithm_passes_the_population_to_the_difference_step() -> None:
    """make_algorithm wires difference_prob/scale into the mutation, and in a real ask/tell loop pymoo hands
    the algorithm (its population) to it: with difference_prob = 1 a missing algorithm would raise, and the
    offspring of generation 2 must differ from those of the same seed without difference steps."""
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import SpmProblem, make_algorithm

    def second_generation(difference_prob: float) -> np.ndarray:
        settings = AlgorithmSettings(population=10, generations=5, difference_prob=difference_prob)
        algorithm = make_algorithm(settings)
        assert algorithm.mating.mutation.difference_prob == difference_prob
        assert algorithm.mating.mutation.difference_scale == (0.2, 1.0)
        algorithm.setup(SpmProblem(Bounds.from_table({}), 1), seed=3, termination=("n_gen", 5))
        pop = algorithm.ask()
        X = pop.get("X")
        _give_values(algorithm, pop, F=np.c_[X[:, 4], -X[:, 0]], G=np.zeros((len(X), 1)))
        algorithm.tell(infills=pop)
        return algorithm.ask().get("X")

    with_steps, without = second_generation(1.0), second_generation(0.0)
    assert with_steps.shape == without.shape
    assert not np.allclose(with_steps, without)


def _give_values(algorithm: Any, pop: Any, F: np.ndarray, G: np.ndarray) -> None:
    """Give ``pop`` the objective and constraint values F, G (as spm_pin.study does)."""
    from pymoo.core.evaluator import Evaluator as PymooEvaluator
    from pymoo.problems.static import StaticProblem

    PymooEvaluator().eval(StaticProblem(algorithm.problem, F=F, G=G), pop)


def test_mutation_of_a_0_1_0_checkpoint_resumes_with_its_behaviour() -> None:
    """A MirrorPM unpickled from a 0.1.0 checkpoint has no difference_* attributes: it must still mutate, as
    0.1.0 did (polynomial mutation and the mirror, no difference steps)."""
    from pymoo.core.population import Population

    from spm_pin.config import Bounds
    from spm_pin.study import MirrorPM, SpmMutation, SpmProblem

    problem = SpmProblem(Bounds.from_table({}), 7)
    new = SpmMutation(mirror_prob=0.1, prob=1.0, eta=20.0)
    old = MirrorPM.__new__(MirrorPM)
    old.__dict__.update({k: v for k, v in new.__dict__.items() if not k.startswith("difference")})
    assert "difference_prob" not in old.__dict__
    old = pickle.loads(pickle.dumps(old))
    X = np.tile([60.0, 90.0, 80.0, 0.01, 0.2], (100, 1))
    outs = [
        op.do(problem, Population.new(X=X.copy()), random_state=np.random.default_rng(4)).get("X") for op in (old, new)
    ]
    np.testing.assert_array_equal(outs[0], outs[1])


def test_resume_keeps_the_study_name_of_the_config_file(tmp_path: Path) -> None:
    """A config without [study] name takes its file's name; resume from a folder of another name keeps it."""
    text = TINY.replace('name = "tiny"\n', "") + NO_PICTURES
    assert 'name = "tiny"' not in text
    cfg = tmp_path / "my-study.toml"
    cfg.write_text(text)
    out = tmp_path / "folder-of-another-name"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "1"]) == 130
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["name"] == "my-study"


def _nondominated_feasible(F: np.ndarray, CV: np.ndarray) -> set[int]:
    """Indices of the feasible points of F that no other feasible point dominates (brute force)."""
    feas = np.flatnonzero(CV <= 0.0)
    return {int(i) for i in feas if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in feas if j != i)}


def test_family_split_search_keeps_each_family_in_its_half_and_fronts_their_union() -> None:
    """Two NSGA-IIs of population / 2: the first proposes only alpha1 <= 90 deg, the second only >= 90 deg, in
    every generation; opt is the non-dominated feasible subset of the union (checked by brute force); the
    search is deterministic and survives a pickle round trip (the checkpoint) mid-run."""
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import FamilySplitSearch, SpmProblem, make_search

    def values(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # two competing objectives, minimal on different sides of alpha1 = 90, and one constraint: beta <= 85
        F = np.c_[np.abs(X[:, 0] - 60.0) + X[:, 4], np.abs(X[:, 0] - 120.0) + 10.0 * X[:, 3]]
        return F, (X[:, 2] - 85.0).reshape(-1, 1)

    def start() -> FamilySplitSearch:
        search = make_search(AlgorithmSettings(population=11, generations=6))
        assert isinstance(search, FamilySplitSearch)
        search.setup(SpmProblem(Bounds.from_table({}), 1), seed=5, termination=("n_gen", 6))
        return search

    def step(search: FamilySplitSearch) -> np.ndarray:
        pop = search.ask()
        X = pop.get("X")
        F, G = values(X)
        _give_values(search, pop, F=F, G=G)
        search.tell(infills=pop)
        return X

    search = start()
    assert [(a.problem.xl[0], a.problem.xu[0], a.pop_size) for a in search.islands] == [
        (45.0, 90.0, 6),  # the odd one to the paper's family
        (90.0, 135.0, 5),
    ]
    trace = []
    while search.has_next():
        X = step(search)
        n_low = sum(len(a.off) for a in search.islands[:1])
        assert 0 < n_low < len(X)  # both families proposed designs
        assert np.all(X[:n_low, 0] <= 90.0) and np.all(X[n_low:, 0] >= 90.0)
        trace.append(X)
        union = search.pop
        assert union is not None and len(union) == 11
        F, CV = union.get("F"), union.get("CV").ravel()
        expected = _nondominated_feasible(F, CV)
        got = {tuple(x) for x in search.opt.get("X")}
        assert expected and got == {tuple(union[i].X) for i in expected}
        if len(trace) == 3:
            resumed = pickle.loads(pickle.dumps(search))
    assert len(trace) == 6
    assert {x[0] > 90.0 for x in search.opt.get("X")} == {False, True}  # both families on this front
    again = start()
    for X in trace:
        np.testing.assert_array_equal(step(again), X)
    for X in trace[3:]:
        np.testing.assert_array_equal(step(resumed), X)


def test_family_split_with_alpha1_bounds_on_one_side_is_one_population() -> None:
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import SpmProblem, make_search

    search = make_search(AlgorithmSettings(population=10, generations=2))
    search.setup(SpmProblem(Bounds.from_table({"alpha1": [45.0, 80.0]}), 1), seed=1, termination=("n_gen", 2))
    assert [(a.problem.xl[0], a.problem.xu[0], a.pop_size) for a in search.islands] == [(45.0, 80.0, 10)]
    pop = search.ask()
    assert len(pop) == 10
    with pytest.raises(RuntimeError, match="ask"):
        search.tell(infills=pop[:4])


def test_face_sampling_puts_its_share_on_the_beta_bound() -> None:
    from spm_pin.config import Bounds
    from spm_pin.study import FaceSampling, SpmProblem

    problem = SpmProblem(Bounds.from_table({}), 1)
    X = FaceSampling(0.5).do(problem, 40, random_state=np.random.default_rng(2)).get("X")
    on_face = X[:, 2] == 90.0
    assert on_face.sum() == 20
    assert np.all(X[~on_face, 2] < 90.0) and np.ptp(X[~on_face, 2]) > 20.0  # the others uniform in [45, 90]
    assert np.all(X >= problem.xl) and np.all(X <= problem.xu)
    none = FaceSampling(0.0).do(problem, 40, random_state=np.random.default_rng(2)).get("X")
    assert not np.any(none[:, 2] == 90.0)


def test_split_families_false_gives_one_population_with_the_mirror(tmp_path: Path) -> None:
    """The 0.1 search (one NSGA-II, the alpha1 mirror) is still available, and accepts a population of 6."""
    from spm_pin.config import AlgorithmSettings

    settings = AlgorithmSettings.from_table({"split_families": False, "mirror_prob": 0.1, "population": 6})
    assert (settings.split_families, settings.mirror_prob, settings.population) == (False, 0.1, 6)
    text = TINY.replace("population = 8\n", "population = 6\nsplit_families = false\nmirror_prob = 0.1\n")
    out = tmp_path / "one"
    assert cli.main(["study", "run", str(_write(tmp_path, text + NO_PICTURES)), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["algorithm"]["split_families"] is False and summary["algorithm"]["mirror_prob"] == 0.1
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from spm_pin.study import load_checkpoint

    algorithm = load_checkpoint(out).algorithm
    assert type(algorithm) is NSGA2 and algorithm.pop_size == 6 and algorithm.mating.mutation.mirror_prob == 0.1


def test_a_checkpoint_of_spm_pin_0_1_resumes_with_its_search(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A 0.1 checkpoint is a pickle (checkpoint.pkl) of one NSGA-II whose mutation is a MirrorPM without
    difference_* attributes, and a config without split_families, mirror_prob or difference_prob (whose
    defaults have changed since). Resume refuses it in one line that says how to go on, and with
    --trust-pickle reads it as the search it is (from its pickled mutation), not failing on today's defaults
    or misreporting them, and ends as an uninterrupted run of the same search does; its later checkpoints
    are data (checkpoint.json) holding the search's keys."""
    from spm_pin.study import MirrorPM, load_checkpoint

    text = TINY.replace(
        "population = 8\n",
        "population = 8\nsplit_families = false\nmirror_prob = 0.1\nbeta_face_fraction = 0.0\ndifference_prob = 0.0\n",
    )
    out = tmp_path / "old"
    cfg = _write(tmp_path, text + NO_PICTURES)
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "1"]) == 130
    state = load_checkpoint(out)
    now = state.algorithm.mating.mutation
    old = MirrorPM.__new__(MirrorPM)  # what unpickling a 0.1.0 MirrorPM gives: its attributes, today's class
    old.__dict__.update(now.__dict__)
    for attribute in ("difference_prob", "difference_scale"):  # 0.1.0's MirrorPM had neither
        del old.__dict__[attribute]
    state.algorithm.mating.mutation = old
    # as 0.1 wrote a config that did not set them (generations: 200 by default then, 130 now)
    for key in ("split_families", "mirror_prob", "beta_face_fraction", "difference_prob", "generations"):
        state.config_raw["algorithm"].pop(key, None)
    from spm_pin.study import HISTORY_COLUMNS

    state.history = np.delete(state.history, HISTORY_COLUMNS.index("g8"), axis=1)  # 0.1.0 had g1-g7 only
    state.hv = state.hv_population  # 0.1.0's hv was the population's, and it had no archive
    for attribute in ("archive", "hv_population"):
        del state.__dict__[attribute]
    for name in ["checkpoint.json", *(p.name for p in out.glob("checkpoint-*.npz"))]:
        (out / name).unlink()
    with (out / "checkpoint.pkl").open("wb") as fh:  # 0.1.0's checkpoint file
        pickle.dump({"version": 1, "state": state}, fh, protocol=pickle.HIGHEST_PROTOCOL)
    capsys.readouterr()
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "checkpoint.pkl is a pickle from spm_pin 0.1.0" in err
    assert "could run code" in err and "--trust-pickle" in err
    assert cli.main(["study", "resume", str(out), "--quiet", "--trust-pickle"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    algorithm = summary["algorithm"]
    assert (algorithm["split_families"], algorithm["mirror_prob"], algorithm["difference_prob"]) == (False, 0.1, 0.0)
    saved = json.loads((out / "checkpoint.json").read_text())["state"]["config"]["algorithm"]
    assert (saved["split_families"], saved["mirror_prob"], saved["difference_prob"]) == (False, 0.1, 0.0)
    assert algorithm["generations"] == saved["generations"] == 3  # the pickled search's, not today's default
    mutation = load_checkpoint(out).algorithm.mating.mutation  # rebuilt from the config, not unpickled
    assert (mutation.mirror_prob, mutation.difference_prob) == (0.1, 0.0)
    fresh = tmp_path / "fresh"
    assert cli.main(["study", "run", str(cfg), "--out", str(fresh), "--quiet"]) == 0
    assert _front(out) == _front(fresh)


@pytest.mark.parametrize(
    ("alpha1", "expected"), [((45.0, 90.0), [(45.0, 90.0, 10)]), ((90.0, 135.0), [(90.0, 135.0, 10)])]
)
def test_family_split_with_alpha1_bounds_ending_at_90_is_one_population(
    alpha1: tuple[float, float], expected: list[tuple[float, float, int]]
) -> None:
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import SpmProblem, make_search

    search = make_search(AlgorithmSettings(population=10, generations=2))
    search.setup(SpmProblem(Bounds.from_table({"alpha1": list(alpha1)}), 1), seed=1, termination=("n_gen", 2))
    assert [(a.problem.xl[0], a.problem.xu[0], a.pop_size) for a in search.islands] == expected


def test_family_split_islands_get_different_seeds_and_reject_what_they_cannot_run() -> None:
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import FamilySplitSearch, SpmProblem

    problem = SpmProblem(Bounds.from_table({}), 1)
    search = FamilySplitSearch(AlgorithmSettings(population=8, generations=2)).setup(
        problem, seed=3, termination=("n_gen", 2)
    )
    seeds = [a.seed for a in search.islands]
    assert len(set(seeds)) == 2
    first = [np.asarray(a.ask().get("X"))[:, 1:] for a in search.islands]  # alpha1 ranges differ by design
    assert not np.allclose(first[0], first[1])
    with pytest.raises(ValueError, match="mirror_prob"):
        FamilySplitSearch(AlgorithmSettings(population=8, generations=2, mirror_prob=0.1)).setup(
            problem, seed=3, termination=("n_gen", 2)
        )
    with pytest.raises(ValueError, match=">= 4"):
        FamilySplitSearch(AlgorithmSettings(population=7, generations=2)).setup(
            problem, seed=3, termination=("n_gen", 2)
        )


def test_family_split_front_when_one_family_or_both_have_no_feasible_design() -> None:
    """opt is the other family's feasible front if one family has none, and the least infeasible design(s) of
    the union if neither has any (pymoo's rule for one population)."""
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import SpmProblem, make_search

    def run(feasible: Any) -> Any:
        search = make_search(AlgorithmSettings(population=8, generations=3))
        search.setup(SpmProblem(Bounds.from_table({}), 1), seed=2, termination=("n_gen", 3))
        while search.has_next():
            pop = search.ask()
            X = pop.get("X")
            F = np.c_[X[:, 4], X[:, 3]]
            G = np.where(feasible(X), -1.0, 1.0 + np.abs(X[:, 0] - 100.0)).reshape(-1, 1)
            _give_values(search, pop, F=F, G=G)
            search.tell(infills=pop)
        return search

    high_only = run(lambda X: X[:, 0] > 90.0).opt
    assert len(high_only) >= 1 and np.all(high_only.get("X")[:, 0] > 90.0) and np.all(high_only.get("feas"))
    union = run(lambda X: np.zeros(len(X), dtype=bool))
    best = union.opt
    assert not np.any(best.get("feas"))
    assert np.all(best.get("CV").ravel() == union.pop.get("CV").min())


def test_family_split_goes_on_when_one_family_can_no_longer_propose() -> None:
    """pymoo ends an NSGA-II whose mating yields no new distinct design (ask() -> None): the other family's
    search goes on, alone, and ask() is None once both have ended; the study then stops cleanly."""
    from spm_pin.config import AlgorithmSettings, Bounds
    from spm_pin.study import SpmProblem, make_search

    search = make_search(AlgorithmSettings(population=8, generations=6))
    search.setup(SpmProblem(Bounds.from_table({}), 1), seed=2, termination=("n_gen", 6))

    def step() -> int:
        pop = search.ask()
        if pop is None:
            return 0
        X = pop.get("X")
        _give_values(search, pop, F=np.c_[X[:, 4], X[:, 3]], G=-np.ones((len(X), 1)))
        search.tell(infills=pop)
        return len(pop)

    assert step() == 8

    asked: list[int] = []

    def cannot_propose() -> None:  # as pymoo's NSGA-II does when its mating cannot produce a new design
        asked.append(1)

    search.islands[1].ask = cannot_propose
    before = [a.n_gen for a in search.islands]
    assert step() == 4 and search.has_next()
    assert [a.n_gen for a in search.islands] == [before[0] + 1, before[1]]
    assert step() == 4 and asked == [1]  # the ended family is not asked again
    del search.islands[1].ask  # (the patch does not pickle) the real ask would propose again if it were asked
    search = pickle.loads(pickle.dumps(search))  # a checkpoint keeps which family has ended
    assert step() == 4 and search.has_next()
    search.islands[0].ask = lambda: None
    assert search.ask() is None and not search.has_next()


def test_study_ends_cleanly_when_the_search_can_no_longer_propose(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from spm_pin import study
    from spm_pin.config import ParallelSettings

    config = StudyConfig.from_config(tomllib.loads(TINY), default_name="tiny")
    backend = study.make_backend(config.evaluation, config.template, ParallelSettings(workers=1))
    state = study.new_state(config)
    written: list[tuple[int, bool]] = []
    monkeypatch.setattr(
        study.loop, "write_snapshot", lambda out, snap: written.append((snap.body["generation"], snap.body["complete"]))
    )
    state.algorithm.ask = lambda: None
    study.run_generations(state, config, backend, tmp_path)
    assert state.generation == 0 and state.complete and written == [(0, True)]


def test_study_of_one_generation(tmp_path: Path) -> None:
    out = tmp_path / "one"
    text = TINY.replace("generations = 3", "generations = 1")
    assert cli.main(["study", "run", str(_write(tmp_path, text + NO_PICTURES)), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["hypervolume"]) == 1
    rows = _csv(out / "history.csv")
    assert len(rows) == 8 and {r["generation"] for r in rows} == {"1"}


def test_fig11_by_family_separates_trends_that_the_whole_front_mixes() -> None:
    """Mass falling with alpha1 in each family (exactly linear: correlation -1 in each), the heavier
    family at the larger alpha1, so that over both the correlation is positive; a design at
    alpha1 = 90 counts as the first."""
    from spm_pin.study import FAMILIES, family_mask, fig11_by_family, fig11_statistics

    alpha1 = np.array([50.0, 55.0, 60.0, 90.0, 120.0, 125.0, 130.0])
    X = np.column_stack([alpha1, 80.0 + 0.1 * alpha1, np.full(7, 89.0), np.full(7, 0.013), 0.14 + 1e-4 * alpha1])
    mass = np.where(alpha1 <= 90.0, 9.0 - 0.01 * (alpha1 - 50.0), 10.0 - 0.01 * (alpha1 - 120.0))
    F = np.column_stack([mass, 1.0 - mass / 20.0])
    assert family_mask(X, FAMILIES[0]).tolist() == [True, True, True, True, False, False, False]
    whole = fig11_statistics(X, F)["paper_checks"]["mass_alpha1"]["value"]
    by = fig11_by_family(X, F)
    assert whole > 0.5
    assert (by["alpha1 <= 90"]["n_designs"], by["alpha1 > 90"]["n_designs"]) == (4, 3)
    assert set(FAMILIES) == set(by) and len(FAMILIES) == 2
    for label in FAMILIES:
        assert by[label]["paper_checks"]["mass_alpha1"]["value"] == pytest.approx(-1.0, abs=1e-12)
        assert by[label]["paper_checks"]["mass_mgci"]["value"] == pytest.approx(-1.0, abs=1e-12)
    with pytest.raises(ValueError, match="family"):
        family_mask(X, "alpha1 = 90")


def test_scatter_matrix_colours_the_families_and_checks_its_masks(tmp_path: Path) -> None:
    """Two non-empty groups: their colours appear (tab:blue and tab:orange points); one group only: the plain
    plot (no orange); a mask of the wrong length is an error, not a silently shifted plot."""
    import matplotlib.image as mpimg

    from spm_pin import plots

    rng = np.random.default_rng(3)
    data = rng.random((12, 3))
    low = np.arange(12) < 6

    def orange_pixels(path: Path) -> int:
        img = mpimg.imread(path)[..., :3]
        return int(
            np.sum((np.abs(img[..., 0] - 1.0) < 0.05) & (np.abs(img[..., 1] - 0.498) < 0.05) & (img[..., 2] < 0.15))
        )

    both = plots.scatter_matrix_plot(tmp_path / "both.png", data, ["a", "b", "c"], groups=[("x", low), ("y", ~low)])
    one = plots.scatter_matrix_plot(
        tmp_path / "one.png", data, ["a", "b", "c"], groups=[("x", low | ~low), ("y", ~(low | ~low))]
    )
    assert _png_size(both)[0] > 200 and orange_pixels(both) > 20 and orange_pixels(one) == 0
    with pytest.raises(ValueError, match="mask of 11 rows for 12 points"):
        plots.scatter_matrix_plot(tmp_path / "bad.png", data, ["a", "b", "c"], groups=[("x", low[:11])])
    assert not (tmp_path / "bad.png").exists()
