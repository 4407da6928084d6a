"""The study's state and its checkpoint file (written atomically after every generation)."""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write
from ..config.study import StudyConfig
from ..errors import SpmError
from ..evaluate import CONSTRAINT_NAMES, VARIABLE_NAMES
from .problem import SpmProblem
from .search import make_search

__all__ = [
    "HISTORY_COLUMNS",
    "history_columns",
    "CHECKPOINT_NAME",
    "StudyState",
    "new_state",
    "write_checkpoint",
    "load_checkpoint",
]


def history_columns(names: tuple[str, ...] = VARIABLE_NAMES) -> tuple[str, ...]:
    """The columns of the history array (and of history.csv) of a study whose variables are ``names``."""
    return ("generation", "index") + names + ("mass", "mgci") + CONSTRAINT_NAMES + ("feasible",)


#: the history's columns for the five variables of Eq. 19
HISTORY_COLUMNS: tuple[str, ...] = history_columns()


CHECKPOINT_NAME = "checkpoint.pkl"


_CHECKPOINT_VERSION = 1


@dataclass
class StudyState:
    """Everything needed to continue a study (pickled into the checkpoint).

    Attributes:
        config_raw: the config tables as run; algorithm: the search
        (:class:`spm_pin.study.FamilySplitSearch`, or one pymoo NSGA-II, with their RNGs); generation:
        completed generations; history: (n_evals, len(HISTORY_COLUMNS)) array (NaN for an uncomputed
        constraint); hv: hypervolume after each generation; wall_time: seconds spent so far; complete: True
        once the last generation is done (or the search has ended early: pymoo ends an NSGA-II whose mating
        yields no new distinct design).
    """

    config_raw: dict[str, Any]
    algorithm: Any
    generation: int = 0
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, len(HISTORY_COLUMNS))))
    hv: list[float] = field(default_factory=list)
    feasible_fraction: list[float] = field(default_factory=list)
    wall_time: float = 0.0
    complete: bool = False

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


def write_checkpoint(out: Path, state: StudyState) -> None:
    """Pickle ``state`` to ``out/checkpoint.pkl`` atomically."""
    payload = {"version": _CHECKPOINT_VERSION, "state": state}

    def write(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)

    atomic_write(out / CHECKPOINT_NAME, write)


def load_checkpoint(out: Path) -> StudyState:
    """The state saved in ``out/checkpoint.pkl`` (raises :class:`SpmError` if there is none)."""
    path = Path(out) / CHECKPOINT_NAME
    if not path.is_file():
        raise SpmError(f"{out}: no {CHECKPOINT_NAME}; not a study folder, or the study never started")
    try:
        with path.open("rb") as fh:
            payload = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError) as err:
        raise SpmError(f"{path}: cannot read the checkpoint: {err}") from None
    if not isinstance(payload, dict) or payload.get("version") != _CHECKPOINT_VERSION:
        raise SpmError(f"{path}: checkpoint of an unknown version")
    return payload["state"]
