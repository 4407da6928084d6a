"""The study's state: what a checkpoint holds (the search, its counters and histories) and a fresh one.

The history's columns are defined here too: one row per evaluated individual, as ``history.csv`` writes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config.study import StudyConfig
from ..evaluate import CONSTRAINT_NAMES, VARIABLE_NAMES
from .problem import SpmProblem
from .search import make_search

__all__ = ["HISTORY_COLUMNS", "history_columns", "StudyState", "new_state"]


def history_columns(names: tuple[str, ...] = VARIABLE_NAMES) -> tuple[str, ...]:
    """The columns of the history array (and of history.csv) of a study whose variables are ``names``."""
    return ("generation", "index") + names + ("mass", "mgci") + CONSTRAINT_NAMES + ("feasible",)


#: the history's columns for the five variables of Eq. 19
HISTORY_COLUMNS: tuple[str, ...] = history_columns()


@dataclass
class StudyState:
    """Everything needed to continue a study (what the checkpoint holds).

    Attributes:
        config_raw: the config tables as run; algorithm: the search
        (:class:`spm_pin.study.FamilySplitSearch`, or one pymoo NSGA-II, with their RNGs); generation:
        completed generations; history: (n_evals, len(HISTORY_COLUMNS)) array (NaN for an uncomputed
        constraint); archive: the history rows of the non-dominated feasible designs evaluated so far
        (:mod:`spm_pin.study.archive`); hv: the archive's hypervolume after each generation (never
        decreasing); hv_population: that of the population's own front; solves_done, hv_solves,
        solve_evaluations: the rounds of local solves done after the generations (0-2), the archive's
        hypervolume after each and their evaluations (:mod:`spm_pin.study.solves`); polish_done, hv_polish,
        polish_evaluations: the same for the polish sweeps that follow (:mod:`spm_pin.study.polish`); both in
        the history with generation numbers after the last one; wall_time: seconds spent so far;
        complete: True
        once the last generation (or the search has ended early: pymoo ends an NSGA-II whose mating yields no
        new distinct design), the rounds of solves and the polish sweeps are done.
    """

    config_raw: dict[str, Any]
    algorithm: Any
    generation: int = 0
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, len(HISTORY_COLUMNS))))
    archive: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    hv: list[float] = field(default_factory=list)
    hv_population: list[float] = field(default_factory=list)
    solves_done: int = 0
    hv_solves: list[float] = field(default_factory=list)
    solve_evaluations: int = 0
    polish_done: int = 0
    hv_polish: list[float] = field(default_factory=list)
    polish_evaluations: int = 0
    feasible_fraction: list[float] = field(default_factory=list)
    wall_time: float = 0.0
    complete: bool = False

    @property
    def final_hypervolume(self) -> float:
        """The archive's hypervolume now: after the last polish sweep, else the last round of solves, else the
        last generation."""
        if self.hv_polish:
            return self.hv_polish[-1]
        if self.hv_solves:
            return self.hv_solves[-1]
        return self.hv[-1] if self.hv else 0.0

    @property
    def n_evaluations(self) -> int:
        """Number of evaluated individuals."""
        return int(self.history.shape[0])


def new_state(config: StudyConfig) -> StudyState:
    """A freshly set-up search (its random state seeded from ``config.seed``)."""
    problem = SpmProblem(config.bounds, len(config.evaluation.constraints.active))
    algorithm = make_search(config.algorithm)
    algorithm.setup(problem, seed=config.seed, termination=("n_gen", config.algorithm.generations), verbose=False)
    width = len(history_columns(config.bounds.names))
    return StudyState(config_raw=dict(config.raw), algorithm=algorithm, history=np.zeros((0, width)))
