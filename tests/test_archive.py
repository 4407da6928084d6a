"""The study's archive of non-dominated feasible designs (spm_pin/study/archive.py): never loses one, against
a brute-force dominance check written here; its hypervolume never decreases; it survives a checkpoint and is
rebuilt for checkpoints written before it existed."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from test_study import NO_PICTURES, TINY, TINY_FEASIBLE, _write

from spm_pin import cli
from spm_pin.config import StudyConfig
from spm_pin.study import (
    archive_objectives,
    history_columns,
    hypervolume,
    load_checkpoint,
    non_dominated_rows,
    rebuild_archive,
    update_archive,
)
from spm_pin.study.checkpoint import Snapshot, snapshot, write_snapshot

COLUMNS = history_columns()
MASS, MGCI, FEAS = COLUMNS.index("mass"), COLUMNS.index("mgci"), COLUMNS.index("feasible")


def brute_force_front(F: np.ndarray) -> set[int]:
    """Rows of F that no other row dominates (<= in both objectives and < in one), by comparing all pairs."""
    keep = set()
    for i in range(len(F)):
        if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F)) if j != i):
            keep.add(i)
    return keep


def history_of(generations: list[list[tuple[float, float, bool]]]) -> np.ndarray:
    """A history array whose rows hold (mass, mgci, feasible), generation after generation."""
    rows = []
    for g, gen in enumerate(generations, start=1):
        for k, (m, q, ok) in enumerate(gen):
            r = np.zeros(len(COLUMNS))
            r[0], r[1], r[MASS], r[MGCI], r[FEAS] = g, k, m, q, float(ok)
            rows.append(r)
    return np.array(rows)


def run_archive(history: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Feed ``history`` generation by generation to update_archive: the final archive and each step's."""
    archive = np.zeros(0, dtype=np.int64)
    steps = []
    gen = history[:, 0].astype(int)
    for g in range(1, gen.max() + 1):
        start, stop = np.searchsorted(gen, g), np.searchsorted(gen, g, side="right")
        archive = update_archive(history[:stop], archive, int(start))
        steps.append(archive)
    return archive, steps


def test_a_design_the_population_drops_stays_in_the_archive() -> None:
    """Generation 1 holds the knee B; later generations crowd around the extremes and never hold B again
    (as NSGA-II's crowding can drop it): the archive keeps B, drops A once it is dominated, keeps equal
    objectives twice, ignores infeasible designs however good."""
    A, B, C = (1.0, 5.0, True), (2.0, 3.0, True), (3.0, 1.0, True)
    history = history_of(
        [
            [A, B, C, (0.1, 0.1, False)],  # the infeasible one dominates all: not in the archive
            [(0.9, 4.9, True), (3.0, 1.0, True), (2.5, 3.5, True)],  # dominates A; C again; dominated by B
            [(0.9, 4.9, True), (4.0, 0.5, True)],
        ]
    )
    archive, steps = run_archive(history)
    F = history[:, [MASS, MGCI]]
    assert {tuple(F[i]) for i in steps[0]} == {(1.0, 5.0), (2.0, 3.0), (3.0, 1.0)}
    assert 1 in archive  # B, row 1, from generation 1
    assert 0 not in archive  # A is dominated by (0.9, 4.9)
    assert sorted(tuple(F[i]) for i in archive) == [
        (0.9, 4.9),
        (0.9, 4.9),
        (2.0, 3.0),
        (3.0, 1.0),
        (3.0, 1.0),
        (4.0, 0.5),
    ]
    assert 3 not in archive


@pytest.mark.parametrize("seed", range(6))
def test_the_archive_is_the_front_of_every_feasible_design_evaluated(seed: int) -> None:
    """Random generations (objectives on a coarse grid, so that ties happen; a third infeasible): after each
    generation the archive is exactly the brute-force front of all feasible rows so far, and its hypervolume
    never decreases."""
    rng = np.random.default_rng(seed)
    gens = [
        [(float(rng.integers(0, 12)), float(rng.integers(0, 12)), bool(rng.random() > 0.33)) for _ in range(10)]
        for _ in range(12)
    ]
    history = history_of(gens)
    _, steps = run_archive(history)
    hv_prev = -1.0
    for g, archive in enumerate(steps, start=1):
        rows = np.nonzero((history[:, 0] <= g) & (history[:, FEAS] > 0.5))[0]
        F = history[rows][:, [MASS, MGCI]]
        expected = {int(rows[i]) for i in brute_force_front(F)}
        assert set(archive.tolist()) == expected
        assert np.all(np.diff(archive) > 0)  # ascending rows
        hv = hypervolume(archive_objectives(history, archive), (13.0, 13.0))
        assert hv >= hv_prev
        hv_prev = hv
    rebuilt, hv_list = rebuild_archive(history, (13.0, 13.0))
    np.testing.assert_array_equal(rebuilt, steps[-1])
    assert len(hv_list) == 12 and np.all(np.diff(hv_list) >= 0.0)


@pytest.mark.parametrize("seed", range(4))
def test_non_dominated_rows_against_brute_force(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    F = rng.integers(0, 6, size=(60, 2)).astype(float)  # many ties
    assert set(np.nonzero(non_dominated_rows(F))[0].tolist()) == brute_force_front(F)
    G = rng.random((50, 2))
    assert set(np.nonzero(non_dominated_rows(G))[0].tolist()) == brute_force_front(G)


def test_a_study_reports_its_archive_and_resumes_it_bit_for_bit(tmp_path: Path) -> None:
    cfg = _write(tmp_path, TINY_FEASIBLE.replace("generations = 3", "generations = 6") + NO_PICTURES)
    full, part = tmp_path / "full", tmp_path / "part"
    assert cli.main(["study", "run", str(cfg), "--out", str(full), "--quiet"]) == 0
    assert cli.main(["study", "run", str(cfg), "--out", str(part), "--quiet", "--stop-after", "3"]) == 130
    mid = load_checkpoint(part)
    assert mid.generation == 3 and len(mid.hv_population) == 3
    assert cli.main(["study", "resume", str(part), "--quiet"]) == 0
    a, b = load_checkpoint(full), load_checkpoint(part)
    np.testing.assert_array_equal(a.archive, b.archive)
    assert a.hv == b.hv and a.hv_population == b.hv_population
    assert (full / "pareto.csv").read_bytes() == (part / "pareto.csv").read_bytes()
    # the archive is the front of every feasible design of the history, and pareto.csv holds it
    h = a.history
    feas = np.nonzero(h[:, -1] > 0.5)[0]
    assert len(feas) > 0
    expected = {int(feas[i]) for i in brute_force_front(h[feas][:, [MASS, MGCI]])}
    assert set(a.archive.tolist()) == expected
    lines = (full / "pareto.csv").read_text().splitlines()
    assert len(lines) - 1 == len(a.archive)
    assert np.all(np.diff(a.hv) >= 0.0)
    summary = json.loads((full / "summary.json").read_text())
    assert summary["hypervolume"] == a.hv and summary["hypervolume_population"] == a.hv_population
    assert all(x >= y - 1e-15 for x, y in zip(a.hv, a.hv_population, strict=True))  # the archive holds more


def test_a_checkpoint_without_an_archive_gets_it_rebuilt(tmp_path: Path) -> None:
    """A checkpoint written before the archive (its hv the population's, no archive array) loads with the
    archive and its hypervolumes rebuilt from the history, the old values as the population's."""
    cfg = _write(tmp_path, TINY_FEASIBLE.replace("generations = 3", "generations = 4") + NO_PICTURES)
    out = tmp_path / "s"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet"]) == 0
    state = load_checkpoint(out)
    assert len(state.archive) > 0
    snap = snapshot(state)
    body = dict(snap.body)
    body["hv"] = body.pop("hv_population")  # what an older spm_pin wrote: the population's
    arrays = {k: v for k, v in snap.arrays.items() if k != "archive"}
    old = tmp_path / "old"
    write_snapshot(old, Snapshot(body, arrays))
    again = load_checkpoint(old)
    np.testing.assert_array_equal(again.archive, state.archive)
    assert again.hv == state.hv and again.hv_population == state.hv_population
    config = StudyConfig.from_config(tomllib.loads(cfg.read_text()))
    assert again.hv[-1] == hypervolume(archive_objectives(again.history, again.archive), config.hv_reference)


def test_a_damaged_archive_is_refused(tmp_path: Path) -> None:
    cfg = _write(tmp_path, TINY + NO_PICTURES)
    out = tmp_path / "s"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet"]) == 0
    state = load_checkpoint(out)
    snap = snapshot(state)
    arrays = dict(snap.arrays)
    arrays["archive"] = np.array([0, 10_000], dtype=np.int64)  # a row the history does not have
    bad = tmp_path / "bad"
    write_snapshot(bad, Snapshot(snap.body, arrays))
    from spm_pin.errors import SpmError

    with pytest.raises(SpmError, match="archive names rows"):
        load_checkpoint(bad)
