"""Settings of a design evaluation: the workspace grid (Eq. 22) and the constraints g1-g7 (Eq. 31) and g8."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..collisions import PAIR_CLASSES
from ..kinematics.orientation import workspace_grid
from ..stiffness.settings import StiffnessSettings

__all__ = [
    "CONSTRAINT_NAMES",
    "DEFAULT_ACTIVE",
    "PAIR_CLASSES",
    "CLEARANCE_WINDOW",
    "VARIABLE_NAMES",
    "variable_names",
    "GCI_MEASURES",
    "WorkspaceSettings",
    "ConstraintSettings",
    "EvaluationSettings",
]

Array = NDArray[np.float64]


#: constraint names: g1-g7 of Eq. 31, and g8, the clearance between links (not in the paper)
CONSTRAINT_NAMES: tuple[str, ...] = ("g1", "g2", "g3", "g4", "g5", "g6", "g7", "g8")


#: the constraints active by default: the paper's g1-g7 (g8 only when ``[constraints] active`` lists it)
DEFAULT_ACTIVE: tuple[str, ...] = CONSTRAINT_NAMES[:7]


#: g8 resolves the clearance within +-CLEARANCE_WINDOW min_clearance (g8 in [1 - w, 1 + w]); beyond, the
#: clearance is clipped (the constraint is far from binding either way, and the search stops there)
CLEARANCE_WINDOW = 5.0


#: design variables of Eq. 19, in the order of the optimizer (files: degrees, metres)
VARIABLE_NAMES: tuple[str, ...] = ("alpha1", "alpha2", "beta", "a", "R")


def variable_names(n: int) -> tuple[str, ...]:
    """The names of n design variables: the five of Eq. 19, then gamma [deg] as a sixth (a general SPM)."""
    if n not in (5, 6):
        raise ValueError(f"a design has 5 or 6 variables, got {n}")
    return VARIABLE_NAMES + ("gamma",) * (n - 5)


GCI_MEASURES = ("mean", "area")


@dataclass(frozen=True)
class WorkspaceSettings:
    """The workspace grid of Eq. 22 ([workspace]).

    Attributes:
        n_phi, n_tilt, n_sigma: grid points along azimuth, tilt, torsion (>= 1).
        tilt_max: largest tilt [rad] (grid from 0 to tilt_max inclusive); file key ``tilt_max_deg``.
        gci_measure: ``"mean"`` (Eq. 22's plain mean over the n1 n2 n3 points) or ``"area"``.
        torsion_max: torsion range [rad]: pi for the full circle (the paper's unlimited roll, default), less
            for the torsion range +-torsion_max of a mechanism that cannot roll without limit (a general SPM);
            file key ``torsion_max_deg``.
    """

    n_phi: int = 12
    n_tilt: int = 10
    n_sigma: int = 12
    tilt_max: float = math.radians(45.0)
    gci_measure: str = "mean"
    torsion_max: float = math.pi

    def grid(self) -> Array:
        """(n, 3) orientations (phi, tilt, sigma) [rad] (:func:`spm_pin.kinematics.workspace_grid`)."""
        return workspace_grid(self.n_phi, self.n_tilt, self.n_sigma, self.tilt_max, self.torsion_max)


@dataclass(frozen=True)
class ConstraintSettings:
    """Parameters of the constraints g1-g7 ([constraints]; paper Secs. 4.3, 5.2) and g8.

    Attributes:
        R0: g1 lower bound [m] of R sin(alpha1) (coaxial) or R sin(gamma) (general) (0.120).
        gap_min: g2 smallest gap between sliding units [rad] (10 deg; file key ``gap_min_deg``).
        min_inverse_condition: g4 lower bound of 1/kappa(J) (0.1).
        T_max: g7 maximum continuous actuator torque [N m] (15).
        external_moment: g7 moment on the platform along Eq. 30, base frame [N m] ((5, 5, 5)).
        trajectory_samples: time samples per Eq. 30 trajectory over [0, 2 pi] s (>= 200 for the paper).
        trajectories: the Eq. 30 trajectories of g7 and g8 (default both: (1, 2)).
        min_clearance: g8 smallest clearance [m] between bodies that do not touch by design (0.002 m).
        clearance_pairs: the classes of pairs of g8 (:data:`spm_pin.collisions.PAIR_CLASSES`: ``"legs"``,
            ``"platform"``, ``"base"``; default all three).
        active: the constraints that count towards feasibility (default g1-g7, :data:`DEFAULT_ACTIVE`).
    """

    R0: float = 0.120
    gap_min: float = math.radians(10.0)
    min_inverse_condition: float = 0.1
    T_max: float = 15.0
    external_moment: tuple[float, float, float] = (5.0, 5.0, 5.0)
    trajectory_samples: int = 200
    trajectories: tuple[int, ...] = (1, 2)
    min_clearance: float = 0.002
    clearance_pairs: tuple[str, ...] = PAIR_CLASSES
    active: tuple[str, ...] = DEFAULT_ACTIVE

    def __post_init__(self) -> None:
        if not self.min_clearance > 0.0:
            raise ValueError(f"min_clearance must be > 0, got {self.min_clearance!r}")
        if not self.clearance_pairs or any(c not in PAIR_CLASSES for c in self.clearance_pairs):
            raise ValueError(f"clearance_pairs must list some of {PAIR_CLASSES}, got {self.clearance_pairs!r}")


@dataclass(frozen=True)
class EvaluationSettings:
    """Everything the evaluation needs besides the design: [workspace], [constraints], [stiffness]."""

    workspace: WorkspaceSettings = field(default_factory=WorkspaceSettings)
    constraints: ConstraintSettings = field(default_factory=ConstraintSettings)
    stiffness: StiffnessSettings = field(default_factory=StiffnessSettings)
