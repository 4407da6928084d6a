"""One design -> objectives, constraints and diagnostics (paper Sec. 4, Eqs. 20-31): the optimizer's only entry.

Objectives (both minimized):
    f1 = m_spm = m_p + 3 m_l + 3 m_s [kg] (Eq. 20, :func:`spm_pin.inertia.total_mass`);
    f2 = MGCI = 1 - GCI (Eq. 23), GCI = mean of 1/kappa(J) over the n_phi x n_tilt x n_sigma workspace grid
    (Eq. 22, ``gci_measure = "mean"``, the default) or its area-weighted form (``"area"``: each tilt level
    weighted by the solid angle of the band of pointing directions it stands for, cos(lo) - cos(hi) with the
    band edges half-way between neighbouring tilts, clipped to [0, tilt_max]).

Constraints (Eq. 31) as normalized violations, <= 0 feasible:
    g1 = 1 - R sin(alpha1) / R0;
    g2 = 1 - min gap / gap_min (gaps between neighbouring sliding units on the guide, over the grid);
    g3 = reachability over the grid (tilt_max included) and, when g7 is active, over the samples of the two
         Eq. 30 trajectories: 0 where every leg closes, else the largest angle [rad] by which a leg misses
         closing, divided by pi (so g3 lies in [0, 1] like the other normalized violations). Leg i closes iff |gamma_i - alpha1| <= alpha2 <= min(gamma_i + alpha1, 2 pi - gamma_i -
         alpha1), gamma_i = angle(u_i, w_i) (the spherical triangle u, v_i, w_i exists; this is exactly the
         IK cosine argument lying in [-1, 1]); the miss angle is the distance of alpha2 from that interval.
         Unlike the IK cosine excess, which is unbounded as w_i nears the guide
         axis, the miss angle is bounded by pi and continuous in the design, so the search can recover;
    g4 = 1 - min(1/kappa) / min_inverse_condition;
    g5 = max |translation| / max_translation - 1, g6 = max |rotation| / max_rotation - 1 (Eq. 28, over the
         full grid: the moment box is fixed in the base frame, see :meth:`Evaluator.deflections`);
    g7 = max tau_a / T_max - 1 over both Eq. 30 trajectories, tau_a = |tau| + |J^-T m|.

A design that cannot reach some point (g3 > 0) gets g4 = g5 = g6 = g7 = :data:`UNREACHABLE_PENALTY` (1.0, a
100 % violation) in its report, without computing them; the optimizer ranks it after every assemblable design
and is guided by g3 (continuous) towards assemblable designs (:meth:`Evaluation.active_constraint_vector`). Every constraint value is finite and clipped to [-:data:`VIOLATION_CAP`, :data:`VIOLATION_CAP`].
Inactive constraints (``[constraints] active``) do not count towards feasibility; g5-g7 are then not
computed at all (reported as ``None``), g1-g4 are cheap and always reported.

Symmetry (DESIGN.md section 1): rotating the whole mechanism about z changes neither the conditioning, nor the
IK excess, nor the gaps between sliding units, so these are computed once per distinct (tilt, sigma - phi)
pair of the grid and weighted by its multiplicity (``tests/test_evaluate.py`` checks equality with the full
grid). The deflections are evaluated at every grid point, but the compliance itself only once per class and
rotated (:meth:`Evaluator.deflections`).
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .config import check_keys, get_float, get_int, get_str, get_vector
from .design import Design
from .errors import ConfigError, SpmError
from .inertia import total_mass
from .kinematics import (
    IKResult,
    inverse_condition,
    inverse_kinematics,
    kinematic_jacobian,
    min_unit_gap,
    orientation_matrix,
    workspace_grid,
)
from .paper import TABLE5
from .stiffness import StiffnessSettings, cartesian_compliance

__all__ = [
    "CONSTRAINT_NAMES",
    "VARIABLE_NAMES",
    "UNREACHABLE_PENALTY",
    "VIOLATION_CAP",
    "UNASSEMBLABLE_RANK",
    "WorkspaceSettings",
    "ConstraintSettings",
    "EvaluationSettings",
    "Diagnostics",
    "Evaluation",
    "Evaluator",
    "evaluate",
    "trajectory_orientations",
    "closure_miss",
    "trajectory_torques_1thread",
    "paper_reference",
]

log = logging.getLogger(__name__)

Array = NDArray[np.float64]

#: constraint names of Eq. 31
CONSTRAINT_NAMES: tuple[str, ...] = ("g1", "g2", "g3", "g4", "g5", "g6", "g7")
#: design variables of Eq. 19, in the order of the optimizer (files: degrees, metres)
VARIABLE_NAMES: tuple[str, ...] = ("alpha1", "alpha2", "beta", "a", "R")
#: value of g4..g7 for a design that cannot reach the whole workspace (g3 > 0)
UNREACHABLE_PENALTY = 1.0
#: every constraint value is clipped to [-VIOLATION_CAP, VIOLATION_CAP]; non-finite -> +VIOLATION_CAP
VIOLATION_CAP = 1.0e6
#: what the optimizer sees for g4..g7 of a design that cannot reach the workspace (twice the largest
#: compressed violation, log(1 + VIOLATION_CAP)): see :meth:`Evaluation.active_constraint_vector`
UNASSEMBLABLE_RANK = 2.0 * math.log1p(VIOLATION_CAP)

GCI_MEASURES = ("mean", "area")


# --------------------------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class WorkspaceSettings:
    """The workspace grid of Eq. 22 ([workspace]).

    Attributes:
        n_phi, n_tilt, n_sigma: grid points along azimuth, tilt, torsion (>= 1).
        tilt_max: largest tilt [rad] (grid from 0 to tilt_max inclusive); file key ``tilt_max_deg``.
        gci_measure: ``"mean"`` (Eq. 22's plain mean over the n1 n2 n3 points) or ``"area"``.
    """

    n_phi: int = 12
    n_tilt: int = 10
    n_sigma: int = 12
    tilt_max: float = math.radians(45.0)
    gci_measure: str = "mean"

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "workspace") -> WorkspaceSettings:
        """Parse [workspace]: n_phi, n_tilt, n_sigma (1..360), tilt_max_deg (0, 90], gci_measure."""
        check_keys(table, ("n_phi", "n_tilt", "n_sigma", "tilt_max_deg", "gci_measure"), where)
        return cls(
            n_phi=get_int(table, "n_phi", where, 12, lo=1, hi=360),
            n_tilt=get_int(table, "n_tilt", where, 10, lo=1, hi=360),
            n_sigma=get_int(table, "n_sigma", where, 12, lo=1, hi=360),
            tilt_max=math.radians(get_float(table, "tilt_max_deg", where, 45.0, lo=0.0, hi=90.0, lo_open=True)),
            gci_measure=get_str(table, "gci_measure", where, "mean", choices=GCI_MEASURES),
        )

    def to_table(self) -> dict[str, Any]:
        """The [workspace] table (degrees)."""
        return {
            "n_phi": self.n_phi,
            "n_tilt": self.n_tilt,
            "n_sigma": self.n_sigma,
            "tilt_max_deg": round(math.degrees(self.tilt_max), 12),
            "gci_measure": self.gci_measure,
        }

    def grid(self) -> Array:
        """(n, 3) orientations (phi, tilt, sigma) [rad] (:func:`spm_pin.kinematics.workspace_grid`)."""
        return workspace_grid(self.n_phi, self.n_tilt, self.n_sigma, self.tilt_max)


@dataclass(frozen=True)
class ConstraintSettings:
    """Parameters of the constraints g1-g7 ([constraints]; paper Secs. 4.3, 5.2).

    Attributes:
        R0: g1 lower bound of R sin(alpha1) [m] (0.120).
        gap_min: g2 smallest gap between sliding units [rad] (10 deg; file key ``gap_min_deg``).
        min_inverse_condition: g4 lower bound of 1/kappa(J) (0.1).
        T_max: g7 maximum continuous actuator torque [N m] (15).
        external_moment: g7 moment on the platform along Eq. 30, base frame [N m] ((5, 5, 5)).
        trajectory_samples: time samples per Eq. 30 trajectory over [0, 2 pi] s (>= 200 for the paper).
        active: the constraints that count towards feasibility (default all seven).
    """

    R0: float = 0.120
    gap_min: float = math.radians(10.0)
    min_inverse_condition: float = 0.1
    T_max: float = 15.0
    external_moment: tuple[float, float, float] = (5.0, 5.0, 5.0)
    trajectory_samples: int = 200
    active: tuple[str, ...] = CONSTRAINT_NAMES

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "constraints") -> ConstraintSettings:
        """Parse [constraints]; unknown keys and out-of-range values raise :class:`ConfigError`."""
        check_keys(
            table,
            ("R0", "gap_min_deg", "min_inverse_condition", "T_max", "external_moment", "trajectory_samples", "active"),
            where,
        )
        active_raw = table.get("active", list(CONSTRAINT_NAMES))
        if not isinstance(active_raw, list) or not all(isinstance(x, str) for x in active_raw):
            raise ConfigError(f"{where}.active", f"must be a list of constraint names, got {active_raw!r}")
        for name in active_raw:
            if name not in CONSTRAINT_NAMES:
                raise ConfigError(
                    f"{where}.active", f"unknown constraint {name!r}; valid: {', '.join(CONSTRAINT_NAMES)}"
                )
        if len(set(active_raw)) != len(active_raw):
            raise ConfigError(f"{where}.active", "lists a constraint twice")
        return cls(
            R0=get_float(table, "R0", where, 0.120, lo=0.0, lo_open=True),
            gap_min=math.radians(get_float(table, "gap_min_deg", where, 10.0, lo=0.0, hi=120.0, lo_open=True)),
            min_inverse_condition=get_float(table, "min_inverse_condition", where, 0.1, lo=0.0, hi=1.0, lo_open=True),
            T_max=get_float(table, "T_max", where, 15.0, lo=0.0, lo_open=True),
            external_moment=get_vector(table, "external_moment", where, 3, (5.0, 5.0, 5.0)),  # type: ignore[arg-type]
            trajectory_samples=get_int(table, "trajectory_samples", where, 200, lo=2, hi=100_000),
            active=tuple(n for n in CONSTRAINT_NAMES if n in active_raw),
        )

    def to_table(self) -> dict[str, Any]:
        """The [constraints] table (degrees)."""
        return {
            "R0": self.R0,
            "gap_min_deg": round(math.degrees(self.gap_min), 12),
            "min_inverse_condition": self.min_inverse_condition,
            "T_max": self.T_max,
            "external_moment": list(self.external_moment),
            "trajectory_samples": self.trajectory_samples,
            "active": list(self.active),
        }


@dataclass(frozen=True)
class EvaluationSettings:
    """Everything the evaluation needs besides the design: [workspace], [constraints], [stiffness]."""

    workspace: WorkspaceSettings = field(default_factory=WorkspaceSettings)
    constraints: ConstraintSettings = field(default_factory=ConstraintSettings)
    stiffness: StiffnessSettings = field(default_factory=StiffnessSettings)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> EvaluationSettings:
        """Parse the evaluation's sections of a whole config (missing sections take the defaults)."""

        def table(name: str) -> Mapping[str, Any]:
            tab = cfg.get(name, {})
            if not isinstance(tab, Mapping):
                raise ConfigError(name, "must be a table")
            return tab

        return cls(
            WorkspaceSettings.from_table(table("workspace")),
            ConstraintSettings.from_table(table("constraints")),
            StiffnessSettings.from_table(table("stiffness")),
        )


# --------------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Diagnostics:
    """Where and by how much a design meets its limits (angles in degrees, SI otherwise).

    Attributes:
        gci: the GCI (1 - MGCI) with the configured measure.
        min_inverse_condition: min 1/kappa(J) over the grid, and ``at_min_inverse_condition_deg``, the
            orientation (phi, tilt, sigma) [deg] where it occurs (one representative of its symmetry class).
        min_gap_deg: smallest gap between neighbouring sliding units [deg] over the grid, ``at_min_gap_deg``.
        max_closure_miss_rad: largest closure miss angle [rad] over the grid (0 = reachable, see
            :func:`closure_miss`); ``unreachable_points``: grid points (counted on the full grid) with no
            real IK; ``trajectory_closure_miss_rad``: the same along Eq. 30 (``None`` if g7 is inactive).
        R_sin_alpha1_m: R sin(alpha1) [m] (g1).
        max_translation_m, max_rotation_rad: worst deflections (Eq. 28), their components
            ``translation_m``, ``rotation_rad`` and orientations ``at_max_translation_deg``,
            ``at_max_rotation_deg``; ``moment_set`` the reading of the moment box.
        max_torque_Nm: max tau_a over both trajectories, on ``max_torque_trajectory`` (1 or 2),
            ``max_torque_leg`` (1-3), at ``max_torque_time_s``; ``max_torque_per_trajectory_Nm``.
        Fields of constraints that were not computed are ``None``.
    """

    gci: float
    gci_measure: str
    min_inverse_condition: float
    at_min_inverse_condition_deg: tuple[float, float, float]
    min_gap_deg: float
    at_min_gap_deg: tuple[float, float, float]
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
    max_torque_per_trajectory_Nm: tuple[float, float] | None = None
    note: str | None = None


@dataclass(frozen=True)
class Evaluation:
    """Objectives, constraints (<= 0 feasible) and diagnostics of one design.

    Attributes:
        variables: (alpha1, alpha2, beta [deg], a, R [m]).
        mass: f1 = m_spm [kg].
        mgci: f2 = 1 - GCI.
        constraints: g1..g7 (``None`` = not computed: inactive).
        active: the constraints that count towards feasibility.
        diagnostics: see :class:`Diagnostics`.
    """

    variables: tuple[float, float, float, float, float]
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
        """{"g1": ..., ..., "g7": ...}."""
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
        workspace (g3 > 0), g4..g7 at :data:`UNASSEMBLABLE_RANK`, above any compressed violation of an
        assemblable design: every assemblable design ranks before every unassemblable one, and among the
        latter g3 (continuous) leads the search back. Feasibility (all <= 0) is unchanged.
        """
        vals = self.constraint_values
        unreachable = (vals["g3"] or 0.0) > 0.0
        out = []
        for n in self.active:
            g = float(vals[n])  # type: ignore[arg-type]
            if unreachable and n in ("g4", "g5", "g6", "g7"):
                out.append(UNASSEMBLABLE_RANK)
            else:
                out.append(math.log1p(g) if g > 0.0 else g)
        return np.array(out, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: variables, objectives, constraints, feasible, violated, active, diagnostics."""
        return {
            "variables": dict(zip(VARIABLE_NAMES, self.variables, strict=True)),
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


# --------------------------------------------------------------------------------------------- evaluation
def trajectory_orientations(which: int, n_samples: int) -> Array:
    """Orientations (phi, tilt, sigma) [rad] of the Eq. 30 trajectory ``which`` (1 or 2) at the
    ``n_samples`` times of :func:`spm_pin.dynamics.eq30_trajectory` (uniform over [0, 2 pi] s, both ends
    included). -> (n_samples, 3)."""
    from .dynamics import eq30_orientation  # imported lazily: Pinocchio is heavy

    return eq30_orientation(which, np.linspace(0.0, 2.0 * np.pi, int(n_samples)))[0]


def closure_miss(design: Design, ik: IKResult) -> Array:
    """Per orientation, the largest angle [rad] by which a leg misses closing (0 where all legs close).

    Leg i closes iff |gamma_i - alpha1| <= alpha2 <= min(gamma_i + alpha1, 2 pi - gamma_i - alpha1), with
    gamma_i the angle between u_i = -e_z and w_i; the miss is alpha2's distance from that interval. Its zero
    set is the one of ``ik.excess`` (a point with a positive cosine excess gets at least 1e-12). -> (n,).
    """
    gamma = np.arccos(np.clip(-ik.w[..., 2], -1.0, 1.0))
    a1, a2 = design.alpha1, design.alpha2
    lo = np.abs(gamma - a1)
    hi = np.minimum(gamma + a1, 2.0 * np.pi - gamma - a1)
    miss = np.maximum(np.maximum(lo - a2, a2 - hi), 0.0)
    miss = np.where(ik.excess > 0.0, np.maximum(miss, 1e-12), 0.0)
    return miss.max(axis=-1)


def _finite(value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        return VIOLATION_CAP
    return min(max(value, -VIOLATION_CAP), VIOLATION_CAP)


def _tilt_band_weights(tilts: Array, tilt_max: float) -> Array:
    """Solid angle of the band of pointing directions each tilt level stands for (``"area"`` measure)."""
    t = np.asarray(tilts, dtype=float)
    if t.size == 1:
        return np.ones(1)
    mid = 0.5 * (t[1:] + t[:-1])
    lo = np.concatenate([[0.0], mid])
    hi = np.concatenate([mid, [tilt_max]])
    return np.cos(lo) - np.cos(hi)


class Evaluator:
    """Evaluates designs under fixed settings, with the grids and their symmetry reduction precomputed.

    Cheap to construct (a few ms); keep one per process. ``evaluate_variables`` takes the optimizer's
    vector (alpha1, alpha2, beta [deg], a, R [m]) and applies it to ``template`` (working mode, material and
    mass model).
    """

    def __init__(self, settings: EvaluationSettings | None = None, template: Design | None = None) -> None:
        self.settings = settings if settings is not None else EvaluationSettings()
        self.template = template if template is not None else Design.from_degrees(60.0, 90.0, 90.0, 0.01, 0.2)
        ws = self.settings.workspace
        self.grid = ws.grid()  # (n, 3) [rad]
        phi, tilt, sigma = self.grid.T
        # symmetry classes: (tilt, sigma - phi mod 2 pi), rounded so that equal angles compare equal
        psi = np.mod(sigma - phi, 2.0 * np.pi)
        psi_key = np.round(psi * 1e9).astype(np.int64) % int(round(2.0 * np.pi * 1e9))
        tilt_key = np.round(tilt * 1e9).astype(np.int64)
        keys = np.stack([tilt_key, psi_key], axis=-1)
        uniq, first, inverse, counts = np.unique(
            keys, axis=0, return_index=True, return_inverse=True, return_counts=True
        )
        self._class_of_point = inverse.ravel()
        self._reduced = self.grid[first]  # one representative per class (its own phi), exact orientation
        self._Q_reduced = orientation_matrix(self._reduced[:, 0], self._reduced[:, 1], self._reduced[:, 2])
        # rotation about z taking each class representative to each grid point: Q_k = Rz(g_k) Q_rep
        g_k = phi - self._reduced[self._class_of_point, 0]
        cg, sg = np.cos(g_k), np.sin(g_k)
        self._rot_of_point = np.zeros((g_k.size, 3, 3))
        self._rot_of_point[:, 0, 0], self._rot_of_point[:, 0, 1] = cg, -sg
        self._rot_of_point[:, 1, 0], self._rot_of_point[:, 1, 1] = sg, cg
        self._rot_of_point[:, 2, 2] = 1.0
        counts = counts.astype(float)
        if ws.gci_measure == "mean":
            weights = counts
        else:
            tilts = np.linspace(0.0, ws.tilt_max, ws.n_tilt) if ws.n_tilt > 1 else np.array([ws.tilt_max])
            band = _tilt_band_weights(tilts, ws.tilt_max)
            level = np.argmin(np.abs(self._reduced[:, 1][:, None] - tilts[None, :]), axis=1)
            # each grid point of a tilt level shares the band equally
            per_level = np.bincount(level, weights=counts, minlength=tilts.size)
            weights = counts * band[level] / per_level[level]
        self._weights = weights / weights.sum()
        self._counts = counts
        cs = self.settings.constraints
        if "g7" in cs.active:
            traj = np.concatenate(
                [trajectory_orientations(1, cs.trajectory_samples), trajectory_orientations(2, cs.trajectory_samples)]
            )
            self._Q_traj: Array | None = orientation_matrix(traj[:, 0], traj[:, 1], traj[:, 2])
        else:
            self._Q_traj = None

    @property
    def n_points(self) -> int:
        """Number of workspace grid points n = n_phi n_tilt n_sigma."""
        return int(self.grid.shape[0])

    @property
    def n_classes(self) -> int:
        """Number of distinct (tilt, sigma - phi) classes the kinematic quantities are computed on."""
        return int(self._reduced.shape[0])

    def design(self, x: Sequence[float]) -> Design:
        """The template design with the variables x = (alpha1, alpha2, beta [deg], a, R [m])."""
        a1, a2, b, a, R = (float(v) for v in x)
        return self.template.with_variables(math.radians(a1), math.radians(a2), math.radians(b), a, R)

    def evaluate_variables(self, x: Sequence[float]) -> Evaluation:
        """:meth:`evaluate` of :meth:`design` (x in degrees / metres)."""
        return self.evaluate(self.design(x))

    def kinematic_point_values(self, design: Design) -> dict[str, Array]:
        """Per grid point (full grid, expanded from the symmetry classes): ``inverse_condition``,
        ``miss`` (closure miss angle [rad], max over legs, see :func:`closure_miss`) and ``gap`` [rad]."""
        ic, miss, gap = self._kinematics(design)
        idx = self._class_of_point
        return {"inverse_condition": ic[idx], "miss": miss[idx], "gap": gap[idx]}

    def _kinematics(self, design: Design) -> tuple[Array, Array, Array]:
        ik = inverse_kinematics(design, self._Q_reduced)
        ic = inverse_condition(kinematic_jacobian(ik.v, ik.w))
        return ic, closure_miss(design, ik), min_unit_gap(ik.theta_in)

    def evaluate(self, design: Design) -> Evaluation:
        """Objectives, constraints and diagnostics of ``design`` (never raises for a geometric failure)."""
        cs = self.settings.constraints
        active = cs.active
        deg = np.degrees
        mass = float(total_mass(design))
        ic, miss, gap = self._kinematics(design)
        gci = float(np.dot(self._weights, ic))
        k_ic = int(np.argmin(ic))
        # the gaps of unreachable points come from a clamped IK: judge g2 on the points that close
        k_gap = int(np.argmin(np.where(miss > 0.0, np.inf, gap))) if np.any(miss <= 0.0) else int(np.argmin(gap))
        max_miss = float(miss.max())
        traj_miss: float | None = None
        if self._Q_traj is not None:
            traj_miss = float(closure_miss(design, inverse_kinematics(design, self._Q_traj)).max())
        g = dict.fromkeys(CONSTRAINT_NAMES)
        r_sin = design.R * math.sin(design.alpha1)
        g["g1"] = 1.0 - r_sin / cs.R0
        g["g2"] = 1.0 - float(gap[k_gap]) / cs.gap_min
        g3 = max(max_miss, traj_miss or 0.0) / math.pi  # normalized: the miss angle is at most pi
        g["g3"] = g3
        reachable = g3 <= 0.0
        diag: dict[str, Any] = {
            "gci": gci,
            "gci_measure": self.settings.workspace.gci_measure,
            "min_inverse_condition": float(ic[k_ic]),
            "at_min_inverse_condition_deg": tuple(float(v) for v in deg(self._reduced[k_ic])),
            "min_gap_deg": float(deg(gap[k_gap])),
            "at_min_gap_deg": tuple(float(v) for v in deg(self._reduced[k_gap])),
            "max_closure_miss_rad": max_miss,
            "unreachable_points": int(self._counts[miss > 0.0].sum()),
            "trajectory_closure_miss_rad": traj_miss,
            "R_sin_alpha1_m": r_sin,
        }
        if not reachable:
            g["g4"] = UNREACHABLE_PENALTY
            for name in ("g5", "g6", "g7"):
                if name in active:
                    g[name] = UNREACHABLE_PENALTY
            diag["note"] = (
                f"unreachable workspace (g3 = {g['g3']:.3g}): g4-g7 set to the penalty {UNREACHABLE_PENALTY:g}"
            )
        else:
            g["g4"] = 1.0 - float(ic[k_ic]) / cs.min_inverse_condition
            if "g5" in active or "g6" in active:
                self._strength(design, g, diag)
            if "g7" in active:
                self._torques(design, g, diag)
        constraints = tuple(None if g[n] is None else _finite(g[n]) for n in CONSTRAINT_NAMES)  # type: ignore[arg-type]
        variables = tuple(
            float(v) for v in (deg(design.alpha1), deg(design.alpha2), deg(design.beta), design.a, design.R)
        )
        return Evaluation(
            variables,  # type: ignore[arg-type]
            mass,
            _finite(1.0 - gci),
            constraints,
            active,  # type: ignore[arg-type]
            Diagnostics(**diag),
        )

    def deflections(self, design: Design) -> tuple[Array, Array, Array, Array]:
        """Worst deflections over the full grid (Eqs. 27, 28), as :func:`spm_pin.stiffness.worst_deflections`.

        The compliance K^-1 is computed once per symmetry class and rotated to every grid point: rotating
        the whole mechanism by g about z (possible because the inputs are coaxial) maps the orientation Q to
        Rz(g) Q and the compliance about O to diag(Rz, Rz) C diag(Rz, Rz)^T, while the moment box stays fixed
        in the base frame; the worst case over the box is then taken at each of the n grid points.
        ``tests/test_evaluate.py`` checks the result against ``worst_deflections`` on the full grid.
        Call only for a reachable design.

        Returns:
            translation_m (3,), rotation_rad (3,), orientation of the largest translation and of the
            largest rotation (phi, tilt, sigma) [rad].
        """
        st = self.settings.stiffness
        C = cartesian_compliance(design, st, self._reduced, check_reachable=False)
        Cm = C[:, :, 3:][self._class_of_point]  # (n, 6, 3): K^-1 [0; I] of the representative
        Rz = self._rot_of_point
        D = np.empty_like(Cm)
        D[:, :3] = np.einsum("nij,njk,nlk->nil", Rz, Cm[:, :3], Rz, optimize=False)
        D[:, 3:] = np.einsum("nij,njk,nlk->nil", Rz, Cm[:, 3:], Rz, optimize=False)
        weighted = np.abs(D) * np.asarray(st.moment_box)
        per_point = weighted.sum(axis=-1) if st.moment_set == "box" else weighted.max(axis=-1)
        worst = per_point.max(axis=0)
        k_t = int(np.argmax(per_point[:, :3].max(axis=1)))
        k_r = int(np.argmax(per_point[:, 3:].max(axis=1)))
        return worst[:3], worst[3:], self.grid[k_t], self.grid[k_r]

    def _strength(self, design: Design, g: dict[str, float | None], diag: dict[str, Any]) -> None:
        st = self.settings.stiffness
        trans, rot, at_t, at_r = self.deflections(design)
        tmax, rmax = float(trans.max()), float(rot.max())
        if "g5" in self.settings.constraints.active:
            g["g5"] = tmax / st.max_translation - 1.0
        if "g6" in self.settings.constraints.active:
            g["g6"] = rmax / st.max_rotation - 1.0
        diag.update(
            max_translation_m=tmax,
            max_rotation_rad=rmax,
            translation_m=tuple(float(v) for v in trans),
            rotation_rad=tuple(float(v) for v in rot),
            at_max_translation_deg=tuple(float(v) for v in np.degrees(at_t)),
            at_max_rotation_deg=tuple(float(v) for v in np.degrees(at_r)),
            moment_set=st.moment_set,
        )

    def _torques(self, design: Design, g: dict[str, float | None], diag: dict[str, Any]) -> None:
        cs = self.settings.constraints
        best: tuple[float, int, int, float] | None = None
        per: list[float] = []
        try:
            for which in (1, 2):
                res = trajectory_torques_1thread(design, which, cs.trajectory_samples, cs.external_moment)
                peak, leg, time = _torque_peak(res)
                per.append(peak)
                if best is None or peak > best[0]:
                    best = (peak, which, leg, time)
        except SpmError as err:  # unreachable or singular along a trajectory
            log.info("trajectory torques failed for %s: %s", design.degrees, err)
            g["g7"] = UNREACHABLE_PENALTY
            diag["note"] = f"trajectory torques failed: {err}; g7 set to the penalty {UNREACHABLE_PENALTY:g}"
            return
        assert best is not None
        peak, which, leg, time = best
        g["g7"] = peak / cs.T_max - 1.0
        diag.update(
            max_torque_Nm=_finite(peak),
            max_torque_trajectory=which,
            max_torque_leg=leg,
            max_torque_time_s=time,
            max_torque_per_trajectory_Nm=(_finite(per[0]), _finite(per[1])),
        )


def trajectory_torques_1thread(design: Design, which: int, n_samples: int, external_moment: Sequence[float]) -> Any:
    """:func:`spm_pin.dynamics.trajectory_torques` on one thread (the evaluation runs one process per core)."""
    from . import dynamics

    return dynamics.trajectory_torques(design, which, n_samples, external_moment, num_threads=1)


def _torque_peak(res: Any) -> tuple[float, int, float]:
    """(peak tau_a [N m], leg 1-3, time [s]) of a :class:`spm_pin.dynamics.TorqueResult`."""
    k, leg = res.argmax
    return float(res.tau_a_max), int(leg) + 1, float(res.t[k])


def evaluate(design: Design, settings: EvaluationSettings | None = None) -> Evaluation:
    """Objectives, constraints and diagnostics of one design (builds a one-off :class:`Evaluator`)."""
    return Evaluator(settings, design).evaluate(design)


def paper_reference(design: Design, tol_deg: float = 0.05, tol_m: float = 5e-5) -> tuple[str, dict[str, float]] | None:
    """The paper's Table 5 entry whose variables match ``design`` within the published rounding, as
    (name, {"mass", "mgci", "min_inverse_condition"}), or ``None``."""
    d = design.degrees
    for name, ref in TABLE5.items():
        x = dict(zip(VARIABLE_NAMES, ref["x"], strict=True))  # type: ignore[call-overload]
        if all(abs(d[k] - x[k]) <= tol_deg for k in ("alpha1", "alpha2", "beta")) and all(
            abs(d[k] - x[k]) <= tol_m for k in ("a", "R")
        ):
            return name, {k: float(ref[k]) for k in ("mass", "mgci", "min_inverse_condition")}  # type: ignore[arg-type]
    return None
