"""The result of one design evaluation: objectives, constraints g1-g8 (<= 0 feasible) and diagnostics."""

from __future__ import annotations

import json
import logging
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .settings import CONSTRAINT_NAMES, variable_names

__all__ = [
    "UNREACHABLE_PENALTY",
    "VIOLATION_CAP",
    "UNASSEMBLABLE_RANK",
    "Diagnostics",
    "Evaluation",
    "finite_violation",
]

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


#: value of g4..g8 for a design that cannot reach the whole workspace (g3 > 0), and of g8 for one that
#: violates another active constraint (its clearance is not computed)
UNREACHABLE_PENALTY = 1.0


#: every constraint value is clipped to [-VIOLATION_CAP, VIOLATION_CAP]; non-finite -> +VIOLATION_CAP
VIOLATION_CAP = 1.0e6


#: what the optimizer sees for g4..g8 of a design that cannot reach the workspace (twice the largest
#: compressed violation, log(1 + VIOLATION_CAP)): see :meth:`Evaluation.active_constraint_vector`
UNASSEMBLABLE_RANK = 2.0 * math.log1p(VIOLATION_CAP)


@dataclass(frozen=True)
class Diagnostics:
    """Where and by how much a design meets its limits (angles in degrees, SI otherwise).

    Attributes:
        gci: the GCI (1 - MGCI) with the configured measure.
        min_inverse_condition: min 1/kappa(J) over the grid, and ``at_min_inverse_condition_deg``, the
            orientation (phi, tilt, sigma) [deg] where it occurs (one representative of its symmetry class).
        min_gap_deg: smallest gap between neighbouring sliding units [deg] over the grid, ``at_min_gap_deg``
            (``None`` for a general SPM, which has no guide).
        max_closure_miss_rad: largest closure miss angle [rad] over the grid (0 = reachable, see
            :func:`closure_miss`); ``unreachable_points``: grid points (counted on the full grid) with no
            real IK; ``trajectory_closure_miss_rad``: the same along Eq. 30 (``None`` if g7 is inactive).
        R_sin_alpha1_m: R sin(alpha1) [m] (g1 of a coaxial SPM); ``R_sin_gamma_m``: R sin(gamma) [m] (g1 of a
            general SPM, ``None`` for a coaxial one).
        max_translation_m, max_rotation_rad: worst deflections (Eq. 28), their components
            ``translation_m``, ``rotation_rad`` and orientations ``at_max_translation_deg``,
            ``at_max_rotation_deg``; ``moment_set`` the reading of the moment box.
        max_torque_Nm: max tau_a over both trajectories, on ``max_torque_trajectory`` (1 or 2),
            ``max_torque_leg`` (1-3), at ``max_torque_time_s``; ``max_torque_per_trajectory_Nm`` (trajectories
            1 and 2 of Eq. 30; ``None`` for one not among ``constraints.trajectories``).
        clearance_m: g8's smallest clearance [m] between bodies that do not touch by design (coal's signed
            distance, < 0 a penetration depth) over the grid and the Eq. 30 trajectories, clipped to
            +-``CLEARANCE_WINDOW`` min_clearance; ``clearance_clipped`` ``"above"`` (no pair comes that close)
            or ``"below"`` (a penetration deeper than that, at the site given), ``None`` when exact; where:
            ``clearance_bodies`` and ``clearance_shapes`` (links and shapes), ``clearance_class`` (``"legs"``,
            ``"platform"``, ``"base"``), ``at_clearance_deg`` (the orientation), ``clearance_trajectory``
            (1 or 2 on an Eq. 30 trajectory, ``None`` on the grid) and ``clearance_time_s``.
        Fields of constraints that were not computed are ``None``.
    """

    gci: float
    gci_measure: str
    min_inverse_condition: float
    at_min_inverse_condition_deg: tuple[float, float, float]
    min_gap_deg: float | None
    at_min_gap_deg: tuple[float, float, float] | None
    max_closure_miss_rad: float
    unreachable_points: int
    trajectory_closure_miss_rad: float | None
    R_sin_alpha1_m: float
    max_translation_m: float | None = None
    max_rotation_rad: float | None = None
    translation_m: tuple[float, float, float] | None = None
    rotation_rad: tuple[float, float, float] | None = None
    at_max_translation_deg: tuple[float, float, float] | None = None
    at_max_rotation_deg: tuple[float, float, float] | None = None
    moment_set: str | None = None
    max_torque_Nm: float | None = None
    max_torque_trajectory: int | None = None
    max_torque_leg: int | None = None
    max_torque_time_s: float | None = None
    max_torque_per_trajectory_Nm: tuple[float | None, float | None] | None = None
    note: str | None = None
    R_sin_gamma_m: float | None = None
    clearance_m: float | None = None
    clearance_clipped: str | None = None
    clearance_bodies: tuple[str, str] | None = None
    clearance_shapes: tuple[str, str] | None = None
    clearance_class: str | None = None
    at_clearance_deg: tuple[float, float, float] | None = None
    clearance_trajectory: int | None = None
    clearance_time_s: float | None = None


@dataclass(frozen=True)
class Evaluation:
    """Objectives, constraints (<= 0 feasible) and diagnostics of one design.

    Attributes:
        variables: (alpha1, alpha2, beta [deg], a, R [m]), and gamma [deg] for a general SPM.
        mass: f1 = m_spm [kg].
        mgci: f2 = 1 - GCI.
        constraints: g1..g8 (``None`` = not computed: inactive).
        active: the constraints that count towards feasibility.
        diagnostics: see :class:`Diagnostics`.
    """

    variables: tuple[float, ...]
    mass: float
    mgci: float
    constraints: tuple[float | None, ...]
    active: tuple[str, ...]
    diagnostics: Diagnostics

    @property
    def objectives(self) -> dict[str, float]:
        """{"mass": f1 [kg], "mgci": f2}."""
        return {"mass": self.mass, "mgci": self.mgci}

    @property
    def constraint_values(self) -> dict[str, float | None]:
        """{"g1": ..., ..., "g8": ...}."""
        return dict(zip(CONSTRAINT_NAMES, self.constraints, strict=True))

    @property
    def violated(self) -> tuple[str, ...]:
        """Active constraints with a value > 0."""
        vals = self.constraint_values
        return tuple(n for n in self.active if (vals[n] or 0.0) > 0.0)

    @property
    def feasible(self) -> bool:
        """True when no active constraint is violated."""
        return not self.violated

    def active_constraint_vector(self) -> Array:
        """The active constraints as the optimizer sees them (pymoo's G, <= 0 feasible).

        pymoo ranks infeasible designs by the sum of their positive violations, so the raw values would let a
        design with one huge violation (a deflection 5000 times the limit) rank below one that cannot even be
        assembled. The optimizer therefore sees each positive violation compressed, log(1 + g) (the order of
        each constraint is kept, and no single one swamps the others), and, for a design that cannot reach the
        workspace (g3 > 0), g4..g8 at :data:`UNASSEMBLABLE_RANK`, above any compressed violation of an
        assemblable design: every assemblable design ranks before every unassemblable one, and among the
        latter g3 (continuous) leads the search back. Feasibility (all <= 0) is unchanged.
        """
        vals = self.constraint_values
        unreachable = (vals["g3"] or 0.0) > 0.0
        out = []
        for n in self.active:
            g = float(vals[n])  # type: ignore[arg-type]
            if unreachable and n in ("g4", "g5", "g6", "g7", "g8"):
                out.append(UNASSEMBLABLE_RANK)
            else:
                out.append(math.log1p(g) if g > 0.0 else g)
        return np.array(out, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: variables, objectives, constraints, feasible, violated, active, diagnostics."""
        return {
            "variables": dict(zip(variable_names(len(self.variables)), self.variables, strict=True)),
            "objectives": self.objectives,
            "constraints": self.constraint_values,
            "feasible": self.feasible,
            "violated": list(self.violated),
            "active": list(self.active),
            "diagnostics": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.diagnostics).items()},
        }

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as JSON text (no NaN: missing values are ``null``)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)


def finite_violation(value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        return VIOLATION_CAP
    return min(max(value, -VIOLATION_CAP), VIOLATION_CAP)
