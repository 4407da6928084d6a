"""Evaluation of one design: objectives, constraints g1-g7 and diagnostics (paper Sec. 4)."""

from __future__ import annotations

from .evaluator import Evaluator, evaluate, paper_reference, trajectory_torques_1thread
from .result import UNASSEMBLABLE_RANK, UNREACHABLE_PENALTY, VIOLATION_CAP, Diagnostics, Evaluation, finite_violation
from .settings import (
    CONSTRAINT_NAMES,
    GCI_MEASURES,
    VARIABLE_NAMES,
    ConstraintSettings,
    EvaluationSettings,
    WorkspaceSettings,
)

__all__ = [
    "CONSTRAINT_NAMES",
    "VARIABLE_NAMES",
    "GCI_MEASURES",
    "WorkspaceSettings",
    "ConstraintSettings",
    "EvaluationSettings",
    "UNREACHABLE_PENALTY",
    "VIOLATION_CAP",
    "UNASSEMBLABLE_RANK",
    "Diagnostics",
    "Evaluation",
    "finite_violation",
    "Evaluator",
    "trajectory_torques_1thread",
    "evaluate",
    "paper_reference",
]
