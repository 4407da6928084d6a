"""The polish after the generations (spm_pin/study/polish.py): it never puts an infeasible or dominated design
on the front, its evaluations are counted, its root finding lands on the constraint boundary, it resumes bit
for bit; the [algorithm] presets."""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from test_archive import brute_force_front
from test_study import NO_PICTURES, TINY_FEASIBLE, _write

from spm_pin import cli
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.config.study import AlgorithmSettings, Bounds
from spm_pin.errors import ConfigError
from spm_pin.study import (
    Backend,
    StudyInterrupted,
    StudyState,
    load_checkpoint,
    make_backend,
    new_state,
    run_generations,
)
from spm_pin.study.polish import PolishProblem, polish_sweep, sweep_candidates

POLISHED = TINY_FEASIBLE.replace("generations = 3", "generations = 4").replace(
    "polish_sweeps = 0", "polish_sweeps = 2\npolish_points = 4"
)


def _columns(history: np.ndarray) -> tuple[int, int]:
    n = history.shape[1]
    return n - 11, n - 10  # mass, mgci


def test_the_polish_adds_feasible_non_dominated_designs_only_and_counts_its_evaluations(tmp_path: Path) -> None:
    out = tmp_path / "p"
    assert cli.main(["study", "run", str(_write(tmp_path, POLISHED + NO_PICTURES)), "--out", str(out), "--quiet"]) == 0
    state = load_checkpoint(out)
    h = state.history
    polish_rows = h[:, 0] > state.generation
    assert state.polish_done == 2 and state.polish_evaluations == int(polish_rows.sum()) > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["polish_evaluations"] == state.polish_evaluations
    assert summary["search_evaluations"] + summary["polish_evaluations"] == summary["evaluations"] == len(h)
    assert summary["search_evaluations"] == 8 * 4
    assert len(summary["hypervolume_polish"]) == 2 and summary["final_hypervolume"] == summary["hypervolume_polish"][-1]
    assert summary["final_hypervolume"] >= summary["hypervolume"][-1]
    # every design of pareto.csv is feasible and no feasible evaluation (search or polish) dominates it
    m, q = _columns(h)
    feas = np.nonzero(h[:, -1] > 0.5)[0]
    front = {int(feas[i]) for i in brute_force_front(h[feas][:, [m, q]])}
    assert set(state.archive.tolist()) == front
    rows = (out / "pareto.csv").read_text().splitlines()[1:]
    assert len(rows) == len(front) and all(r.endswith(",true") for r in rows)
    assert any(h[i, 0] > state.generation for i in front)  # the polish did add to the front


class _Eval:
    """The part of an Evaluation that polish_sweep reads."""

    def __init__(self, g: float) -> None:
        self.g = g

    def active_constraint_vector(self) -> np.ndarray:
        return np.array([self.g, -1.0])


def test_the_root_finding_lands_on_the_boundary_from_either_side() -> None:
    """A toy problem where the smallest feasible a is a*(alpha2) = 0.01 + 1e-4 (alpha2 - 80) and the largest
    constraint value is (a* / a)^3 - 1: the last feasible a of every candidate is within 1e-4 relative of a*,
    starting above or below it; R is at the g1 bound."""
    bounds = Bounds((45.0, 45.0, 45.0, 0.005, 0.12), (135.0, 135.0, 90.0, 0.03, 0.3))
    problem = PolishProblem(bounds, 0.12, general=False)

    def a_star(x: np.ndarray) -> float:
        return 0.01 + 1e-4 * (x[1] - 80.0)

    calls: list[int] = []

    def evaluate(X: np.ndarray) -> list[_Eval]:
        calls.append(len(X))
        return [_Eval((a_star(x) / x[3]) ** 3 - 1.0) for x in X]

    starts = np.array(
        [[60.0, 80.0, 90.0, 0.0104, 0.15], [60.0, 85.0, 90.0, 0.0099, 0.15], [70.0, 90.0, 80.0, 0.012, 0.2]]
    )
    X, evals = polish_sweep(starts, problem, evaluate)
    assert len(evals) == len(X) == sum(calls) and len(calls) <= 2 + 6  # one batch per step
    for s in starts:
        mine = [(x, e) for x, e in zip(X, evals, strict=True) if x[0] == s[0] and x[1] == s[1]]
        feasible = [x[3] for x, e in mine if e.g <= 0.0]
        target = a_star(s)
        assert feasible and abs(min(feasible) - target) / target < 1e-4
        for x, _ in mine:
            assert math.isclose(x[4], 0.12 / math.sin(math.radians(s[0])), rel_tol=1e-8)
            assert x[4] * math.sin(math.radians(x[0])) >= 0.12  # g1 holds


def test_smallest_R_and_the_candidates() -> None:
    bounds = Bounds(
        (45.0, 45.0, 45.0, 0.005, 0.12, 10.0),
        (135.0, 135.0, 90.0, 0.03, 0.3, 80.0),
        ("alpha1", "alpha2", "beta", "a", "R", "gamma"),
    )
    general = PolishProblem(bounds, 0.12, general=True)
    x = np.array([60.0, 80.0, 70.0, 0.01, 0.2, 30.0])
    assert general.smallest_R(x) == pytest.approx(0.24, rel=1e-8)  # R sin(gamma) = R0
    assert general.smallest_R(np.array([60.0, 80.0, 70.0, 0.01, 0.2, 20.0])) is None  # 0.35 m > 0.3 m
    assert general.angle_indices == (0, 1, 2, 5)
    history = np.zeros((3, 2 + 6 + 2 + 8 + 1))
    history[:, 2:8] = [
        [60.0, 80.0, 90.0, 0.01, 0.2, 30.0],
        [61.0, 79.0, 89.5, 0.01, 0.2, 30.0],
        [62.0, 78.0, 89.0, 0.01, 0.2, 30.0],
    ]
    history[:, 8:10] = [[3.0, 0.1], [2.0, 0.2], [1.0, 0.3]]
    history[:, -1] = 1.0
    C = sweep_candidates(history, np.arange(3), general, points=2, step=1.0)
    # the two ends of the front, (62, 78, 89) and (60, 80, 90), each with its +-1 deg neighbours in 4 angles
    # and the 4 diagonals of (alpha1, alpha2): 13 each, less beta = 91 deg, out of bounds; then the front
    # extended at its light end, away from (61, 79, 89.5), by 0.5, 1, 2, 4 deg (its heavy end would leave
    # beta <= 90 deg)
    assert len(C) == 2 * 13 - 1 + 4
    light, neighbour = np.array([62.0, 78.0, 89.0]), np.array([61.0, 79.0, 89.5])
    d = (light - neighbour) / np.linalg.norm(light - neighbour)
    np.testing.assert_allclose(C[-4:, [0, 1, 2]], light + np.outer([0.5, 1.0, 2.0, 4.0], d))
    np.testing.assert_array_equal(C[-4:, 5], 30.0)  # gamma moved neither
    T = sweep_candidates(history, np.arange(3), general, points=2, step=1.0, twins=True)
    np.testing.assert_allclose(T[-2:, :3], [[118.0, 102.0, 89.0], [120.0, 100.0, 90.0]])  # the kinematic twins
    assert np.all(C >= np.array(bounds.lower)) and np.all(C <= np.array(bounds.upper))


def interrupted_run(
    config: StudyConfig, tmp_path: Path, stop: Callable[[StudyState], bool]
) -> tuple[StudyState, StudyState, Backend, Path]:
    """A study run whole, and the same run stopped by Ctrl-C at the first evaluation batch for which
    ``stop(state)`` is true: (the whole run's state, the stopped run's reloaded checkpoint, the in-process
    backend, the stopped run's folder)."""
    inner = make_backend(config.evaluation, config.template, ParallelSettings(workers=1))
    full = new_state(config)
    run_generations(full, config, inner, tmp_path / "full")
    part = new_state(config)

    class Interrupting:
        def map(self, xs: np.ndarray) -> list:
            if stop(part):
                raise KeyboardInterrupt
            return inner.map(xs)

        def close(self) -> None:
            pass

    out = tmp_path / "part"
    with pytest.raises(StudyInterrupted):
        run_generations(part, config, Interrupting(), out)
    return full, load_checkpoint(out), inner, out


def test_an_interrupted_polish_resumes_bit_for_bit(tmp_path: Path) -> None:
    """Ctrl-C in the second polish sweep: the checkpoint holds the first sweep; resuming ends as an
    uninterrupted run (history, archive, hypervolumes)."""
    config = StudyConfig.from_config(tomllib.loads(POLISHED), "polished")
    calls = []

    def stop(part: StudyState) -> bool:
        calls.append(1)
        return len(calls) > 4 and part.polish_done == 1

    full, saved, inner, out = interrupted_run(config, tmp_path, stop)
    assert saved.polish_done == 1 and not saved.complete
    run_generations(saved, config, inner, out)
    np.testing.assert_array_equal(saved.history, full.history)
    np.testing.assert_array_equal(saved.archive, full.archive)
    assert saved.hv_polish == full.hv_polish and saved.polish_evaluations == full.polish_evaluations


def test_presets() -> None:
    paper = AlgorithmSettings.from_table({"preset": "paper"})
    assert (paper.population, paper.generations, paper.split_families, paper.polish_sweeps) == (40, 200, False, 0)
    assert (paper.beta_face_fraction, paper.difference_prob, paper.mirror_prob) == (0.0, 0.0, 0.0)
    assert AlgorithmSettings.from_table({"preset": "paper", "generations": 50}).generations == 50  # a key wins
    default = AlgorithmSettings.from_table({})
    assert default.preset == "default" and default.split_families and default.polish_sweeps == 1
    assert (default.population, default.generations) == (40, 130)  # the paper's 200: preset = "paper"
    with pytest.raises(ConfigError, match="algorithm.preset"):
        AlgorithmSettings.from_table({"preset": "fast"})
    with pytest.raises(ConfigError, match="algorithm.polish_sweeps"):
        AlgorithmSettings.from_table({"polish_sweeps": -1})
