"""The local solves after the generations (spm_pin/study/solves.py): COBYLA in lock-step finds the closed-form
optimum of toy epsilon-constraint problems, runs each solve as it would run alone, keeps its budget and the
bounds, stops cleanly on an error; in a study its evaluations are counted, only feasible non-dominated designs
reach the front, and an interrupted round resumes bit for bit."""

from __future__ import annotations

import json
import math
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest
from test_archive import brute_force_front
from test_polish import interrupted_run
from test_study import NO_PICTURES, TINY_FEASIBLE, _write

from spm_pin import cli
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.config.study import AlgorithmSettings, Bounds
from spm_pin.errors import ConfigError, SpmError
from spm_pin.study import StudyState, load_checkpoint, make_backend, new_state, run_generations
from spm_pin.study.checkpoint import Snapshot, snapshot, write_snapshot
from spm_pin.study.solves import (
    ANCHOR_STARTS,
    Solve,
    anchor_solves,
    interleave,
    level_solves,
    run_solves,
    solve_sequence,
)

#: a toy problem on two variables in [0.2, 3] x [0.2, 3]: mass = x + y, feasible where x y >= 1, MGCI = x
BOUNDS = Bounds((0.2, 0.2), (3.0, 3.0), ("x", "y"))


class _Eval:
    """The part of an Evaluation that run_solves reads."""

    def __init__(self, x: np.ndarray) -> None:
        self.mass = float(x[0] + x[1])
        self.mgci = float(x[0])
        self.g = 1.0 - float(x[0] * x[1])

    def active_constraint_vector(self) -> np.ndarray:
        return np.array([self.g])


def _recording(batches: list[np.ndarray]):  # noqa: ANN202
    def evaluate(X: np.ndarray) -> list[_Eval]:
        batches.append(np.array(X))
        return [_Eval(x) for x in X]

    return evaluate


def _best(X: np.ndarray, mgci_max: float | None) -> np.ndarray:
    """The lightest feasible point of X (for mgci_max: with x <= mgci_max)."""
    ok = (1.0 - X[:, 0] * X[:, 1] <= 0.0) & (X[:, 0] <= (math.inf if mgci_max is None else mgci_max))
    Y = X[ok]
    return Y[np.argmin(Y.sum(axis=1))]


def test_the_solves_reach_the_closed_form_optima_together_and_as_each_would_alone() -> None:
    """min x + y s.t. x y >= 1 is at (1, 1); with x <= 0.5 at (0.5, 2). Both solves run in one lock-step round
    (batches of at most 2, one point per solve), and each evaluates exactly the points it does alone."""
    solves = [Solve(np.array([2.5, 2.5]), None), Solve(np.array([0.4, 2.8]), 0.5)]
    batches: list[np.ndarray] = []
    X, evals = run_solves(solves, BOUNDS, _recording(batches), max_evaluations=400)
    assert len(X) == len(evals) == sum(len(b) for b in batches) and max(len(b) for b in batches) == 2
    np.testing.assert_allclose(_best(X, None), [1.0, 1.0], atol=2e-3)
    np.testing.assert_allclose(_best(X, 0.5), [0.5, 2.0], atol=2e-3)
    assert np.all(X >= np.array(BOUNDS.lower)) and np.all(X <= np.array(BOUNDS.upper))
    alone = [run_solves([s], BOUNDS, _recording([]), max_evaluations=400)[0] for s in solves]
    together = sorted(map(tuple, X))
    assert together == sorted(map(tuple, np.vstack(alone)))
    # one point of each solve per batch, in solve order: solve 0's points are the first rows of the batches
    first = [tuple(b[0]) for b in batches]
    assert first[: len(alone[0])] == [tuple(x) for x in alone[0]]


def test_each_solve_keeps_its_budget_and_an_error_ends_the_round(monkeypatch: pytest.MonkeyPatch) -> None:
    solves = [Solve(np.array([2.5, 2.5]), None), Solve(np.array([2.0, 1.0]), None), Solve(np.array([1.0, 3.0]), 2.0)]
    X, _ = run_solves(solves, BOUNDS, _recording([]), max_evaluations=7)
    alone = [len(run_solves([s], BOUNDS, _recording([]), max_evaluations=7)[0]) for s in solves]
    assert all(4 <= n <= 7 for n in alone) and len(X) == sum(alone)
    before = threading.active_count()
    calls: list[int] = []

    def failing(X: np.ndarray) -> list[_Eval]:
        calls.append(len(X))
        if len(calls) == 3:
            raise RuntimeError("lost the workers")
        return [_Eval(x) for x in X]

    with pytest.raises(RuntimeError, match="lost the workers"):
        run_solves(solves, BOUNDS, failing, max_evaluations=50)
    assert threading.active_count() == before  # every solve's thread has ended

    import spm_pin.study.solves as solves_module

    real = solves_module.minimize
    for error in (ValueError("COBYLA failed"), SystemExit(3)):

        def failing_solver(fun, x0, *args, error=error, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
            if x0[0] > 0.5:  # the first solve fails after one point; the others run to their end
                fun(x0)
                raise error
            return real(fun, x0, *args, **kwargs)

        monkeypatch.setattr(solves_module, "minimize", failing_solver)
        with pytest.raises(type(error)):  # an error inside a solve's thread reaches the caller
            run_solves(solves, BOUNDS, _recording([]), max_evaluations=50)
        assert threading.active_count() == before
    assert run_solves([], BOUNDS, failing, 10)[0].shape == (0, 2)


def test_the_starts_of_the_rounds() -> None:
    """Anchors: the ANCHOR_STARTS (3) lightest archived designs of each family. Levels: eps evenly between the
    front's extreme MGCI values, from the lightest archived design within eps."""
    history = np.zeros((4, 2 + 5 + 2 + 8 + 1))
    history[:, 2:7] = [
        [60.0, 80.0, 90.0, 0.01, 0.2],
        [61.0, 79.0, 89.5, 0.01, 0.2],
        [100.0, 100.0, 80.0, 0.01, 0.2],
        [62.0, 78.0, 89.0, 0.01, 0.2],
    ]
    history[:, 7:9] = [[3.0, 0.1], [2.0, 0.2], [2.5, 0.15], [1.0, 0.3]]
    history[:, -1] = 1.0
    archive = np.arange(4)
    anchors = anchor_solves(history, archive, 5)
    assert ANCHOR_STARTS == 3 and [s.mgci_max for s in anchors] == [None] * 4
    np.testing.assert_array_equal([s.start[0] for s in anchors], [62.0, 61.0, 60.0, 100.0])
    levels = level_solves(history, archive, 5, 3)
    np.testing.assert_allclose([s.mgci_max for s in levels], [0.15, 0.2, 0.25])
    np.testing.assert_array_equal([s.start[0] for s in levels], [100.0, 61.0, 61.0])
    assert level_solves(history, archive[:1], 5, 3) == [] and level_solves(history, archive, 5, 0) == []


SOLVED = TINY_FEASIBLE.replace("generations = 3", "generations = 4").replace(
    "solve_levels = 0", "solve_levels = 2\nsolve_evaluations = 10"
)


def test_a_study_s_solves_add_feasible_non_dominated_designs_only_and_are_counted(tmp_path: Path) -> None:
    out = tmp_path / "s"
    assert cli.main(["study", "run", str(_write(tmp_path, SOLVED + NO_PICTURES)), "--out", str(out), "--quiet"]) == 0
    state = load_checkpoint(out)
    h = state.history
    assert state.solves_done == 2 and state.polish_done == 0
    solve_rows = h[:, 0] > state.generation
    assert state.solve_evaluations == int(solve_rows.sum()) > 0
    assert set(np.unique(h[solve_rows, 0])) == {state.generation + 1.0, state.generation + 2.0}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["solve_evaluations"] == state.solve_evaluations and summary["polish_evaluations"] == 0
    assert summary["search_evaluations"] == 8 * 4
    assert summary["search_evaluations"] + summary["solve_evaluations"] == summary["evaluations"] == len(h)
    assert len(summary["hypervolume_solves"]) == 2 and summary["final_hypervolume"] == summary["hypervolume_solves"][-1]
    assert summary["final_hypervolume"] >= summary["hypervolume"][-1]
    n = h.shape[1]
    feas = np.nonzero(h[:, -1] > 0.5)[0]
    front = {int(feas[i]) for i in brute_force_front(h[feas][:, [n - 11, n - 10]])}
    assert set(state.archive.tolist()) == front


def test_an_interrupted_round_of_solves_resumes_bit_for_bit(tmp_path: Path) -> None:
    config = StudyConfig.from_config(tomllib.loads(SOLVED), "solved")
    seen = []

    def stop(part: StudyState) -> bool:  # the third batch of the second round
        if part.solves_done == 1:
            seen.append(1)
        return len(seen) == 3

    full, saved, inner, out = interrupted_run(config, tmp_path, stop)
    assert saved.solves_done == 1 and not saved.complete
    run_generations(saved, config, inner, out)
    np.testing.assert_array_equal(saved.history, full.history)
    np.testing.assert_array_equal(saved.archive, full.archive)
    assert saved.hv_solves == full.hv_solves and saved.solve_evaluations == full.solve_evaluations
    # a checkpoint whose solve hypervolumes do not match its rounds is refused
    snap = snapshot(saved)
    bad = tmp_path / "bad"
    write_snapshot(bad, Snapshot({**snap.body, "hv_solves": snap.body["hv_solves"][:1]}, snap.arrays))
    with pytest.raises(SpmError, match="damaged checkpoint: state.hv_solves"):
        load_checkpoint(bad)
    write_snapshot(bad, Snapshot({**snap.body, "solves_done": 3, "hv_solves": [1.0, 1.0, 1.0]}, snap.arrays))
    with pytest.raises(SpmError, match=r"damaged checkpoint: state.solves_done: 3 rounds \(0-2"):
        load_checkpoint(bad)


def test_the_solve_keys() -> None:
    assert AlgorithmSettings.from_table({"preset": "paper"}).solve_levels == 0
    default = AlgorithmSettings.from_table({})
    assert (default.solve_levels, default.solve_evaluations) == (24, 60)
    with pytest.raises(ConfigError, match=r"algorithm.solve_levels.*\[0, 1000\]"):
        AlgorithmSettings.from_table({"solve_levels": -1})
    with pytest.raises(ConfigError, match=r"algorithm.solve_evaluations.*\[10, 100000\]"):
        AlgorithmSettings.from_table({"solve_evaluations": 9})


def test_a_study_started_before_the_solves_resumes_without_them(tmp_path: Path) -> None:
    """A checkpoint whose config has no solve keys (written before they existed) resumes as it ran: no solves,
    though the default now has them."""
    text = SOLVED.replace("solve_levels = 2\nsolve_evaluations = 10", "") + NO_PICTURES
    assert "solve_levels" not in text
    cfg = _write(tmp_path, text)
    out = tmp_path / "old"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "2"]) == 130
    state = load_checkpoint(out)
    state.config_raw = {**state.config_raw, "algorithm": dict(tomllib.loads(text)["algorithm"])}
    write_snapshot(out, snapshot(state))
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["solve_evaluations"] == 0 and summary["algorithm"]["solve_levels"] == 0
    fresh = tmp_path / "new"
    small = _write(tmp_path, text.replace("[algorithm]", "[algorithm]\nsolve_evaluations = 10"), "new.toml")
    assert cli.main(["study", "run", str(small), "--out", str(fresh), "--quiet"]) == 0  # the default: solves
    assert json.loads((fresh / "summary.json").read_text())["solve_evaluations"] > 0


def test_a_study_keeps_its_resolved_generations(tmp_path: Path) -> None:
    """A config without ``generations`` runs today's default, 130, and its config.toml says so (a later
    version with another default resumes it as it ran)."""
    out = tmp_path / "s"
    cfg = _write(tmp_path, SOLVED.replace("generations = 4\n", "") + NO_PICTURES)
    assert "generations =" not in cfg.read_text()
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "1"]) == 130
    assert tomllib.loads((out / "config.toml").read_text())["algorithm"]["generations"] == 130
    islands = load_checkpoint(out).algorithm.islands  # (one family in these bounds)
    assert len(islands) >= 1 and all(a.termination.n_max_gen == 130 for a in islands)


@pytest.mark.parametrize("search", ["", "split_families = false\nrestart_generations = 0\n"])
def test_a_study_whose_config_lacks_the_generations_resumes_to_its_checkpoint_s(tmp_path: Path, search: str) -> None:
    """config.toml of a study run before it kept the resolved ``generations`` (the default then was 200, now
    130): the resumed study, of two families or one population, runs to the generations of its checkpoint, not
    to today's default."""
    out = tmp_path / "old"
    cfg = _write(tmp_path, SOLVED.replace("[algorithm]\n", "[algorithm]\n" + search) + NO_PICTURES)
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "2"]) == 130
    state = load_checkpoint(out)
    assert state.config_raw["algorithm"]["generations"] == 4  # kept, resolved, by this version
    del state.config_raw["algorithm"]["generations"]
    write_snapshot(out, snapshot(state))
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["algorithm"]["generations"] == 4 and load_checkpoint(out).generation == 4


def test_the_polish_follows_the_solves_in_the_history(tmp_path: Path) -> None:
    """Rounds of solves G + 1, G + 2, then polish sweeps G + 3, G + 4; every row counted once."""
    text = SOLVED.replace("polish_sweeps = 0", "polish_sweeps = 2\npolish_points = 3")
    config = StudyConfig.from_config(tomllib.loads(text), "both")
    state = new_state(config)
    run_generations(
        state, config, make_backend(config.evaluation, config.template, ParallelSettings(workers=1)), tmp_path
    )
    G, gen = state.generation, state.history[:, 0]
    assert (state.solves_done, state.polish_done) == (2, 2) and state.complete
    assert [int((gen == G + k).sum()) > 0 for k in (1, 2, 3, 4)] == [True] * 4 and gen.max() == G + 4
    assert state.solve_evaluations == int(((gen > G) & (gen <= G + 2)).sum())
    assert state.polish_evaluations == int((gen > G + 2).sum())
    assert len(state.hv_solves) == 2 and len(state.hv_polish) == 2
    assert state.final_hypervolume == state.hv_polish[-1] >= state.hv_solves[-1] >= state.hv[-1]


def test_solves_run_alone_as_tasks_ask_what_the_lock_step_round_asks() -> None:
    """solve_sequence (one solve, COBYLA and its evaluations in one process: a worker's task), interleaved,
    gives the designs of run_solves's lock-step batches in their order, also when the solves end at different
    steps."""
    solves = [Solve(np.array([2.5, 2.5]), None), Solve(np.array([0.4, 2.9]), 0.5), Solve(np.array([2.9, 0.4]), 1.5)]
    batches: list[np.ndarray] = []
    X_lock, _ = run_solves(solves, BOUNDS, _recording(batches), max_evaluations=40)
    sequences = [solve_sequence(s, BOUNDS, _Eval, 40) for s in solves]
    assert len({len(xs) for xs, _ in sequences}) > 1  # the solves end at different steps
    X_tasks, evals = interleave(sequences, 2)  # type: ignore[arg-type]
    np.testing.assert_array_equal(X_tasks, X_lock)
    assert [e.mass for e in evals] == [float(x[0] + x[1]) for x in X_lock]
    assert interleave([], 2)[0].shape == (0, 2)


@pytest.mark.slow
def test_every_backend_runs_the_rounds_of_solves_to_the_same_history(tmp_path: Path) -> None:
    """In-process and on two local workers the rounds run as tasks (``map_solves``), a backend without it
    (here a wrapper offering ``map`` only) in lock-step batches: the same history, bit for bit."""
    config = StudyConfig.from_config(tomllib.loads(SOLVED), "solved")
    serial = make_backend(config.evaluation, config.template, ParallelSettings(workers=1))

    class MapOnly:
        description = "map only"

        def map(self, xs: np.ndarray) -> list:
            return serial.map(xs)

        def close(self) -> None:
            pass

    histories = []
    for k, backend in enumerate(
        (serial, MapOnly(), make_backend(config.evaluation, config.template, ParallelSettings(workers=2)))
    ):
        state = new_state(config)
        try:
            run_generations(state, config, backend, tmp_path / str(k))
        finally:
            backend.close()
        assert state.solves_done == 2 and state.solve_evaluations > 0
        histories.append(state.history)
    for h in histories[1:]:
        np.testing.assert_array_equal(h, histories[0])
