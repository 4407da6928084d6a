"""The restarts of a family caught outside the feasible set (spm_pin.study.search.FamilySplitSearch,
``[algorithm] restart_generations``): when they happen, what they keep, and that a checkpoint taken while one
is pending resumes it bit for bit."""

from __future__ import annotations

import json
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_study import NO_PICTURES, TINY_FEASIBLE, _write

from spm_pin import cli
from spm_pin.config import AlgorithmSettings, Bounds
from spm_pin.errors import ConfigError
from spm_pin.study import FamilySplitSearch, SpmProblem, load_checkpoint, make_search
from spm_pin.study.checkpoint import snapshot, write_snapshot
from spm_pin.study.search import MAX_RESTARTS
from spm_pin.study.search_state import CheckpointDamaged, capture_search, restore_search

#: G of a design per generation: the lower family (alpha1 <= 90) infeasible while ``low_infeasible(gen)``
Violation = Callable[[np.ndarray, int], np.ndarray]


def _search(generations: int, restart: int, population: int = 12) -> FamilySplitSearch:
    search = make_search(AlgorithmSettings(population=population, generations=generations, restart_generations=restart))
    assert isinstance(search, FamilySplitSearch)
    search.setup(SpmProblem(Bounds.from_table({}), 1), seed=7, termination=("n_gen", generations))
    return search


def _violation(low_infeasible_until: int) -> Violation:
    """The lower family infeasible (G = 1 + |alpha1 - 60| / 100 > 0) up to generation
    ``low_infeasible_until``, every other design feasible (G = -1)."""

    def g(X: np.ndarray, gen: int) -> np.ndarray:
        low = X[:, 0] <= 90.0
        return np.where(low & (gen <= low_infeasible_until), 1.0 + np.abs(X[:, 0] - 60.0) / 100.0, -1.0)

    return g


def _step(search: FamilySplitSearch, gen: int, g: Violation) -> np.ndarray:
    """One generation: ask, give objectives (mass-like and MGCI-like) and the constraint, tell. -> X asked."""
    from pymoo.core.evaluator import Evaluator as PymooEvaluator
    from pymoo.problems.static import StaticProblem

    pop = search.ask()
    X = np.asarray(pop.get("X"), dtype=float)
    F = np.c_[X[:, 4] + X[:, 3], np.abs(X[:, 0] - 90.0)]
    PymooEvaluator().eval(StaticProblem(search.problem, F=F, G=g(X, gen).reshape(-1, 1)), pop)
    search.tell(infills=pop)
    return X


def _run(search: FamilySplitSearch, g: Violation, trace: list[dict[str, Any]] | None = None, gen: int = 0) -> int:
    """Run the search to its end from generation ``gen`` (told so far); each generation's X and counts go to
    ``trace``. -> the last generation."""
    while search.has_next():
        gen += 1
        X = _step(search, gen, g)
        if trace is not None:
            trace.append(
                {
                    "X": X,
                    "restarts": list(search.restarts),
                    "pending": dict(search.pending),
                    "n_iter": [a.n_iter for a in search.islands],
                    "perc": [a.termination.perc for a in search.islands],
                }
            )
    return gen


def test_a_family_without_a_feasible_design_is_restarted_and_its_generations_count_on() -> None:
    """Infeasible up to generation 12, restart after 5: restarted after generations 5 and 10 (5 generations
    after each start), not after 15 (feasible by then); the other family never; 40 generations in all, and
    each family's pymoo count stays the search's generation."""
    search = _search(40, 5)
    trace: list[dict[str, Any]] = []
    assert _run(search, _violation(12), trace) == 40
    assert search.restarts == [2, 0]
    assert [t["pending"] for t in trace[:11]] == [{}] * 4 + [{0: 6}] + [{}] * 4 + [{0: 11}] + [{}]
    assert search.started == [11, 1]
    assert all(t["n_iter"] == [k + 2, k + 2] for k, t in enumerate(trace))  # told k + 1 generations
    assert all(t["perc"] == [(k + 1) / 40, (k + 1) / 40] for k, t in enumerate(trace))  # as the termination sees it
    # the generation after a restart is a new initial population, drawn from the whole family's box (its
    # offspring would stay near the caught population, here pushed towards alpha1 = 60 deg)
    low = [t["X"][t["X"][:, 0] <= 90.0] for t in trace]
    assert len(low[5]) == 6 and len(low[10]) == 6
    assert low[5][:, 0].std() > 5.0 * low[4][:, 0].std() and low[10][:, 0].std() > 5.0 * low[9][:, 0].std()
    beta_max = Bounds.from_table({}).upper[2]
    assert [int(np.sum(x[:, 2] == beta_max)) for x in (low[0], low[5], low[10])] == [3, 3, 3]  # the face sampling
    tagged = _search(40, 5)
    for gen in range(1, 7):
        _step(tagged, gen, _violation(12))
    assert set(tagged.islands[0].off.get("n_gen").ravel()) == {6}  # the restart's population is generation 6
    assert np.any(search.islands[0].pop.get("FEAS"))


def test_restarts_are_bounded_and_can_be_switched_off() -> None:
    always = _violation(10**9)
    capped = _search(60, 5)
    _run(capped, always)
    assert capped.restarts == [MAX_RESTARTS, 0]
    off = _search(30, 0)
    _run(off, always)
    assert off.restarts == [0, 0] and not off.pending
    # a restart needs restart_generations generations left for the new population, its own counted: after
    # generation 5 of 10 (6-10 left), not of 9
    for generations, expected in ((10, [1, 0]), (9, [0, 0]), (15, [2, 0]), (14, [1, 0])):
        late = _search(generations, 5)
        _run(late, always)
        assert late.restarts == expected, generations


def test_a_run_whose_families_find_feasible_designs_in_time_is_unchanged() -> None:
    feasible = _violation(0)
    runs = []
    for after in (5, 0):
        trace: list[dict[str, Any]] = []
        _run(_search(30, after), feasible, trace)
        runs.append(trace)
    assert all(np.array_equal(a["X"], b["X"]) for a, b in zip(*runs, strict=True))


@pytest.mark.parametrize("cut", [4, 5, 6, 10, 11, 12, 20])
def test_a_checkpoint_resumes_the_restarts_bit_for_bit(cut: int) -> None:
    """capture_search after generation ``cut`` (after 5 and 10 a restart is pending: its new population not
    yet drawn), through JSON, restored onto a freshly set-up search: the rest of the run asks the same
    designs, with the same counts, as the uninterrupted one."""
    g = _violation(12)
    whole: list[dict[str, Any]] = []
    _run(_search(30, 5), g, whole)
    first = _search(30, 5)
    for gen in range(1, cut + 1):
        _step(first, gen, g)
    assert first.pending == ({0: cut + 1} if cut in (5, 10) else {})
    arrays: dict[str, np.ndarray] = {}
    data = json.loads(json.dumps(capture_search(first, arrays)))
    resumed = _search(30, 5)
    restore_search(resumed, data, arrays)
    assert (resumed.pending, resumed.restarts, resumed.started) == (first.pending, first.restarts, first.started)
    rest: list[dict[str, Any]] = []
    assert _run(resumed, g, rest, gen=cut) == 30
    assert len(rest) == 30 - cut
    for a, b in zip(whole[cut:], rest, strict=True):
        assert np.array_equal(a["X"], b["X"])
        assert all(a[key] == b[key] for key in ("restarts", "pending", "n_iter", "perc"))


def test_a_checkpoint_from_before_the_restarts_and_a_damaged_one() -> None:
    g = _violation(0)
    search = _search(10, 5)
    for gen in range(1, 4):
        _step(search, gen, g)
    arrays: dict[str, np.ndarray] = {}
    data = capture_search(search, arrays)
    old = {k: v for k, v in data.items() if k not in ("started", "restarts", "pending")}
    fresh = _search(10, 5)
    restore_search(fresh, old, arrays)  # written before the restarts existed: none had happened
    assert (fresh.started, fresh.restarts, fresh.pending) == ([1, 1], [0, 0], {})
    for bad in (
        {"pending": [[5, 3]]},
        {"restarts": [0]},
        {"started": [1, 0]},
        {"pending": [["0", 3]]},
        {"pending": [[0, 3]]},  # a restart pending on a family whose population is drawn
    ):
        with pytest.raises(CheckpointDamaged, match="started, restarts or pending"):
            restore_search(_search(10, 5), {**data, **bad}, arrays)


def test_the_restart_key() -> None:
    assert AlgorithmSettings.from_table({}).restart_generations == 20
    assert AlgorithmSettings.from_table({"preset": "paper"}).restart_generations == 0
    assert AlgorithmSettings.from_table({"restart_generations": 0}).restart_generations == 0
    with pytest.raises(ConfigError, match=r"algorithm.restart_generations.*\[0, 1000000\]"):
        AlgorithmSettings.from_table({"restart_generations": -1})


def test_a_study_started_before_the_restarts_resumes_without_them(tmp_path: Path, monkeypatch: Any) -> None:
    """A checkpoint written before the restarts existed (no restart_generations in its config, no restarts in
    its search's data) resumes as it ran, without them; one written now keeps the setting it ran with, also
    when its config lacks the key (a study run from Python); config.toml of a new study records the key."""
    import spm_pin.study.checkpoint as checkpoint_module

    text = TINY_FEASIBLE + NO_PICTURES
    cfg = _write(tmp_path, text)
    out = tmp_path / "old"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "2"]) == 130
    assert tomllib.loads((out / "config.toml").read_text())["algorithm"]["restart_generations"] == 20
    state = load_checkpoint(out)
    old = {k: v for k, v in state.config_raw["algorithm"].items() if k != "restart_generations"}
    state.config_raw = {**state.config_raw, "algorithm": old}
    write_snapshot(out, snapshot(state))  # written now: the search's data has its restarts
    assert load_checkpoint(out).algorithm.settings.restart_generations == 20
    capture = checkpoint_module.capture_search

    def as_before(algorithm: Any, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
        data = capture(algorithm, arrays)
        return {k: v for k, v in data.items() if k not in ("started", "restarts", "pending")}

    monkeypatch.setattr(checkpoint_module, "capture_search", as_before)
    write_snapshot(out, snapshot(state))  # as a version before the restarts wrote it
    monkeypatch.undo()
    assert load_checkpoint(out).algorithm.settings.restart_generations == 0  # the search that resumes
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["algorithm"]["restart_generations"] == 0
