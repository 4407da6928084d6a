"""The multiobjective design study: search, evaluation backends, checkpoints, the loop, front analysis."""

from __future__ import annotations

from .backends import (
    Backend,
    DaskBackend,
    ProcessBackend,
    SerialBackend,
    default_workers,
    evaluate_many,
    evaluator_for,
    make_backend,
)
from .checkpoint import CHECKPOINT_NAME, HISTORY_COLUMNS, StudyState, load_checkpoint, new_state, write_checkpoint
from .front import (
    FAMILIES,
    SelectedDesign,
    family_mask,
    fig11_by_family,
    fig11_statistics,
    non_dominated,
    select_designs,
)
from .loop import ProgressFn, StudyInterrupted, front_objectives, hypervolume, run_generations
from .operators import FaceSampling, MirrorPM, SpmMutation
from .problem import SpmProblem
from .search import FAMILY_SPLIT_DEG, FamilySplitSearch, make_algorithm, make_search

__all__ = [
    "SpmProblem",
    "FaceSampling",
    "SpmMutation",
    "MirrorPM",
    "make_algorithm",
    "FAMILY_SPLIT_DEG",
    "FamilySplitSearch",
    "make_search",
    "evaluator_for",
    "evaluate_many",
    "Backend",
    "SerialBackend",
    "ProcessBackend",
    "DaskBackend",
    "make_backend",
    "default_workers",
    "HISTORY_COLUMNS",
    "CHECKPOINT_NAME",
    "StudyState",
    "new_state",
    "write_checkpoint",
    "load_checkpoint",
    "front_objectives",
    "StudyInterrupted",
    "hypervolume",
    "ProgressFn",
    "run_generations",
    "non_dominated",
    "SelectedDesign",
    "select_designs",
    "fig11_statistics",
    "FAMILIES",
    "family_mask",
    "fig11_by_family",
]
