"""One design -> objectives, constraints and diagnostics (paper Sec. 4, Eqs. 20-31, and g8, the clearance
between links): the optimizer's only entry.

The objectives, constraints and the symmetry shortcut are described in docs/model.md, 'The optimization
problem'; the clearance of g8 in docs/model.md, 'The clearance model'.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..dynamics import trajectory_torques
from ..dynamics.kernel import TorqueKernel
from ..dynamics.trajectory import trajectory_orientations
from ..errors import SpmError
from ..inertia import total_mass
from ..kinematics.ik import IKResult, closure_miss, inverse_kinematics, min_unit_gap, u_axes
from ..kinematics.jacobians import inverse_condition, kinematic_jacobian
from ..kinematics.orientation import orientation_matrix
from ..paper import TABLE5
from .clearance import ClearanceReport, TrajectorySamples, clearance_constraint, clearance_report
from .deflections import grid_deflections
from .result import UNREACHABLE_PENALTY, Diagnostics, Evaluation, finite_violation
from .settings import CONSTRAINT_NAMES, VARIABLE_NAMES, EvaluationSettings
from .symmetry import GridReduction, grid_reduction

__all__ = [
    "Evaluator",
    "trajectory_torques_1thread",
    "evaluate",
    "paper_reference",
]

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


class Evaluator:
    """Evaluates designs under fixed settings, with the grids and their symmetry reduction precomputed.

    Cheap to construct (a few ms); keep one per process. ``evaluate_variables`` takes the optimizer's
    vector (alpha1, alpha2, beta [deg], a, R [m]) and applies it to ``template`` (working mode, material and
    mass model).

    ``fast`` (default) shares each inverse kinematics between the constraints that need it and computes g5-g7
    with the fused kernels (:class:`spm_pin.dynamics.kernel.TorqueKernel`, the component algebra of
    :meth:`deflections`); ``fast=False`` composes the per-concept functions
    (:func:`spm_pin.dynamics.trajectory_torques`, :func:`spm_pin.stiffness.cartesian_compliance`), each with
    its own inverse kinematics. Both give the same outputs within 1e-12 (tests/test_fast_evaluation.py;
    docs/performance.md, 'The fast evaluation').
    """

    def __init__(
        self, settings: EvaluationSettings | None = None, template: Design | None = None, *, fast: bool = True
    ) -> None:
        self.fast = bool(fast)
        self.settings = settings if settings is not None else EvaluationSettings()
        self.template = template if template is not None else Design.from_degrees(60.0, 90.0, 90.0, 0.01, 0.2)
        self.grid = self.settings.workspace.grid()  # (n, 3) [rad]
        self._reductions: dict[tuple[bool, bool], GridReduction] = {}
        # the classes' and the trajectory samples' orientations, stacked, per reduction
        self._Q_both: dict[tuple[bool, bool], Array] = {}
        cs = self.settings.constraints
        # the Eq. 30 samples of g7 and g8 (and of g3 when either is active)
        traj = np.concatenate([trajectory_orientations(which, cs.trajectory_samples) for which in cs.trajectories])
        self._samples = TrajectorySamples(
            traj,
            np.repeat(np.array(cs.trajectories, dtype=int), cs.trajectory_samples),
            np.tile(np.linspace(0.0, 2.0 * math.pi, cs.trajectory_samples), len(cs.trajectories)),
        )
        self._kernel = TorqueKernel(cs.trajectories, cs.trajectory_samples) if fast and "g7" in cs.active else None
        if self._kernel is not None:
            self._Q_traj: Array | None = self._kernel.Q  # the same samples (trajectory_orientations)
        elif "g7" in cs.active or "g8" in cs.active:
            self._Q_traj = orientation_matrix(traj[:, 0], traj[:, 1], traj[:, 2])
        else:
            self._Q_traj = None

    @property
    def n_points(self) -> int:
        """Number of workspace grid points n = n_phi n_tilt n_sigma."""
        return int(self.grid.shape[0])

    @property
    def n_classes(self) -> int:
        """Number of symmetry classes the kinematic quantities of the template are computed on (distinct
        (tilt, sigma - phi mod 120 deg) for a coaxial SPM with one working mode, (tilt, sigma - phi) with
        mixed modes, every grid point for a general SPM; :meth:`reduction`)."""
        return int(self.reduction(self.template).reduced.shape[0])

    def reduction(self, design: Design) -> GridReduction:
        """The grid's symmetry classes for ``design`` (computed once per architecture and kind of working
        mode): (tilt, sigma - phi mod 120 deg) for a coaxial SPM whose legs share a working mode, (tilt,
        sigma - phi) for other coaxial ones, every grid point for a general SPM."""
        return self._reduction(_reduction_key(design))

    def _reduction(self, key: tuple[bool, bool]) -> GridReduction:
        """The classes of :func:`spm_pin.evaluate.symmetry.grid_reduction` of key (z-symmetric, 3-fold)."""
        if key not in self._reductions:
            self._reductions[key] = grid_reduction(self.settings.workspace, z_symmetric=key[0], three_fold=key[1])
        return self._reductions[key]

    def design(self, x: Sequence[float]) -> Design:
        """The template design with the variables x = (alpha1, alpha2, beta [deg], a, R [m]) or, for a general
        template, optionally (..., gamma [deg]) as a sixth."""
        vals = [float(v) for v in x]
        a1, a2, b, a, R = vals[:5]
        gamma = math.radians(vals[5]) if len(vals) > 5 else None
        return self.template.with_variables(math.radians(a1), math.radians(a2), math.radians(b), a, R, gamma)

    def evaluate_variables(self, x: Sequence[float]) -> Evaluation:
        """:meth:`evaluate` of :meth:`design` (x in degrees / metres)."""
        return self.evaluate(self.design(x))

    def kinematic_point_values(self, design: Design) -> dict[str, Array]:
        """Per grid point (full grid, expanded from the symmetry classes): ``inverse_condition``,
        ``miss`` (closure miss angle [rad], max over legs, see :func:`closure_miss`) and ``gap`` [rad]."""
        ic, miss, gap = self._kinematics(design, self._class_ik(design))
        idx = self.reduction(design).class_of_point
        return {"inverse_condition": ic[idx], "miss": miss[idx], "gap": gap[idx]}

    def _class_ik(self, design: Design) -> IKResult:
        """The inverse kinematics of the representatives of the grid's symmetry classes."""
        return inverse_kinematics(design, self.reduction(design).Q_reduced)

    def _kinematics(self, design: Design, ik: IKResult, miss: Array | None = None) -> tuple[Array, Array, Array]:
        """Per class, from the classes' IK: 1/kappa, closure miss [rad] (``miss`` when already computed)
        and, for a coaxial SPM, the smallest gap on the guide [rad] (+inf for a general SPM: no guide)."""
        ic = inverse_condition(kinematic_jacobian(ik.v, ik.w, u_axes(design)))
        gap = min_unit_gap(ik.theta_in) if design.is_coaxial else np.full(ic.shape, np.inf)
        return ic, closure_miss(design, ik) if miss is None else miss, gap

    def _shared_ik(self, design: Design) -> tuple[IKResult, IKResult | None, Array, Array | None]:
        """The IK and closure miss [rad] of the classes and of the trajectory samples (None without g3's
        samples), computed as one batch (the same numbers as two calls: the IK is per orientation)."""
        red = self.reduction(design)
        if self._Q_traj is None:
            ik = inverse_kinematics(design, red.Q_reduced)
            return ik, None, closure_miss(design, ik), None
        key = _reduction_key(design)
        if key not in self._Q_both:
            self._Q_both[key] = np.concatenate([red.Q_reduced, self._Q_traj])
        both = inverse_kinematics(design, self._Q_both[key])
        miss = closure_miss(design, both)
        m = red.Q_reduced.shape[0]
        return both.rows(slice(None, m)), both.rows(slice(m, None)), miss[:m], miss[m:]

    def evaluate(self, design: Design) -> Evaluation:
        """Objectives, constraints and diagnostics of ``design`` (never raises for a geometric failure)."""
        cs = self.settings.constraints
        active = cs.active if design.is_coaxial else tuple(n for n in cs.active if n != "g2")  # no guide
        deg = np.degrees
        red = self.reduction(design)
        mass = float(total_mass(design))
        # the classes' IK serves g2-g4 and, in the fast evaluation, g5 and g6; the trajectory samples' IK g3
        # and, in the fast evaluation, g7
        class_ik, traj_ik, class_miss, traj_miss_all = self._shared_ik(design)
        ic, miss, gap = self._kinematics(design, class_ik, class_miss)
        gci = float(np.dot(red.weights, ic))  # Eq. 22
        k_ic = int(np.argmin(ic))
        # the gaps of unreachable points come from a clamped IK: judge g2 on the points that close
        k_gap = int(np.argmin(np.where(miss > 0.0, np.inf, gap))) if (miss <= 0.0).any() else int(np.argmin(gap))
        max_miss = float(miss.max())
        traj_miss = None if traj_miss_all is None else float(traj_miss_all.max())
        g = dict.fromkeys(CONSTRAINT_NAMES)
        r_sin = design.R * math.sin(design.alpha1)
        # g1 (Eq. 25b): the base's size, the guide's radius R sin(alpha1) when coaxial; for a general SPM
        # the radius R sin(gamma) of the circle of the actuated joints R u_i
        # (docs/model.md, 'The optimization problem')
        base_radius = r_sin if design.is_coaxial else design.R * math.sin(design.gamma)
        g["g1"] = 1.0 - base_radius / cs.R0
        g["g2"] = 1.0 - float(gap[k_gap]) / cs.gap_min if design.is_coaxial else None
        g3 = max(max_miss, traj_miss or 0.0) / math.pi  # normalized: the miss angle is at most pi
        g["g3"] = g3
        reachable = g3 <= 0.0
        diag: dict[str, Any] = {
            "gci": gci,
            "gci_measure": self.settings.workspace.gci_measure,
            "min_inverse_condition": float(ic[k_ic]),
            "at_min_inverse_condition_deg": tuple(float(v) for v in deg(red.reduced[k_ic])),
            "min_gap_deg": float(deg(gap[k_gap])) if design.is_coaxial else None,
            "at_min_gap_deg": tuple(float(v) for v in deg(red.reduced[k_gap])) if design.is_coaxial else None,
            "max_closure_miss_rad": max_miss,
            "unreachable_points": int(red.counts[miss > 0.0].sum()),
            "trajectory_closure_miss_rad": traj_miss,
            "R_sin_alpha1_m": r_sin,
        }
        if not design.is_coaxial:
            diag["R_sin_gamma_m"] = base_radius
        if not reachable:
            g["g4"] = UNREACHABLE_PENALTY
            for name in ("g5", "g6", "g7", "g8"):
                if name in active:
                    g[name] = UNREACHABLE_PENALTY
            last = "g8" if "g8" in active else "g7"
            diag["note"] = (
                f"unreachable workspace (g3 = {g['g3']:.3g}): g4-{last} set to the penalty {UNREACHABLE_PENALTY:g}"
            )
        else:
            g["g4"] = 1.0 - float(ic[k_ic]) / cs.min_inverse_condition
            if "g5" in active or "g6" in active:
                self._strength(design, g, diag, class_ik if self.fast else None)
            if "g7" in active:
                if self._kernel is not None and traj_ik is not None:
                    self._torques_fast(design, g, diag, traj_ik)
                else:
                    self._torques(design, g, diag)
            if "g8" in active:
                # the clearance costs more than g1-g7 together: only for a design that meets them
                others = [n for n in active if n != "g8" and (g[n] or 0.0) > 0.0]
                if others:
                    g["g8"] = UNREACHABLE_PENALTY
                    _add_note(
                        diag,
                        f"g8 not computed (the design violates {', '.join(others)}): set to the penalty "
                        f"{UNREACHABLE_PENALTY:g}",
                    )
                else:
                    self._clearance_constraint(design, g, diag)
        constraints = tuple(None if g[n] is None else finite_violation(g[n]) for n in CONSTRAINT_NAMES)  # type: ignore[arg-type]
        variables = tuple(float(v) for v in design.degrees.values())
        return Evaluation(
            variables,  # type: ignore[arg-type]
            mass,
            finite_violation(1.0 - gci),
            constraints,
            active,  # type: ignore[arg-type]
            Diagnostics(**diag),
        )

    def deflections(self, design: Design, class_ik: IKResult | None = None) -> tuple[Array, Array, Array, Array]:
        """Worst deflections over the full grid (Eqs. 27, 28) of a reachable design, per symmetry class:
        :func:`spm_pin.evaluate.grid_deflections` (with ``class_ik``, the classes' IK: the fast path)."""
        return grid_deflections(design, self.settings.stiffness, self.reduction(design), self.grid, class_ik)

    def _strength(
        self, design: Design, g: dict[str, float | None], diag: dict[str, Any], class_ik: IKResult | None
    ) -> None:
        st = self.settings.stiffness
        trans, rot, at_t, at_r = self.deflections(design, class_ik)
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
        per: list[float | None] = [None, None]
        try:
            for which in cs.trajectories:
                res = trajectory_torques_1thread(design, which, cs.trajectory_samples, cs.external_moment)
                peak, leg, time = _torque_peak(res)
                per[which - 1] = finite_violation(peak)
                if best is None or peak > best[0]:
                    best = (peak, which, leg, time)
        except SpmError as err:  # unreachable or singular along a trajectory
            log.info("trajectory torques failed for %s: %s", design.degrees, err)
            g["g7"] = UNREACHABLE_PENALTY
            _add_note(diag, f"trajectory torques failed: {err}; g7 set to the penalty {UNREACHABLE_PENALTY:g}")
            return
        assert best is not None
        peak, which, leg, time = best
        g["g7"] = peak / cs.T_max - 1.0
        diag.update(
            max_torque_Nm=finite_violation(peak),
            max_torque_trajectory=which,
            max_torque_leg=leg,
            max_torque_time_s=time,
            max_torque_per_trajectory_Nm=(per[0], per[1]),
        )

    def _torques_fast(
        self, design: Design, g: dict[str, float | None], diag: dict[str, Any], traj_ik: IKResult
    ) -> None:
        """g7 by the fused kernel from the trajectory samples' IK of g3, with the diagnostics of
        :meth:`_torques`."""
        cs = self.settings.constraints
        assert self._kernel is not None
        try:
            peaks = self._kernel.peaks(design, traj_ik, cs.external_moment)
        except SpmError as err:  # unreachable or singular along a trajectory
            log.info("trajectory torques failed for %s: %s", design.degrees, err)
            g["g7"] = UNREACHABLE_PENALTY
            _add_note(diag, f"trajectory torques failed: {err}; g7 set to the penalty {UNREACHABLE_PENALTY:g}")
            return
        per: list[float | None] = [None, None]
        for p in peaks:
            per[p.which - 1] = finite_violation(p.peak)
        best = max(peaks, key=lambda p: p.peak)  # the first of equal peaks, as in _torques
        g["g7"] = best.peak / cs.T_max - 1.0
        diag.update(
            max_torque_Nm=finite_violation(best.peak),
            max_torque_trajectory=best.which,
            max_torque_leg=best.leg,
            max_torque_time_s=best.time,
            max_torque_per_trajectory_Nm=(per[0], per[1]),
        )

    def clearance(self, design: Design, per_pair: bool = False, window: bool = False) -> ClearanceReport:
        """The smallest clearance between the bodies of ``design`` that do not touch by design, over the grid
        and the Eq. 30 trajectories of ``[constraints] trajectories`` (docs/model.md, 'The clearance model').

        The pairs of the moving bodies (classes ``"legs"`` and ``"platform"``) of a coaxial SPM depend only on
        the tilt and on sigma - phi (turning the whole mechanism about z moves them together), so they are
        searched once per (tilt, sigma - phi) class of the grid and of the trajectory samples (not mod 120
        deg: the relabelling of the legs would map one pair to another); the base (its guide and columns are
        not symmetric about z) is searched at every grid point and sample. A general SPM is searched at every
        one. ``minimum`` covers ``[constraints] clearance_pairs``; ``per_pair`` adds every body pair's
        minimum (all classes); ``window`` searches only within +-``CLEARANCE_WINDOW`` min_clearance (g8).

        Raises:
            UnreachableError: a grid point or trajectory sample has no real inverse kinematics.
        """
        # the z classes only: a body pair of the moving bodies is not mapped onto itself by the three-fold
        # relabelling of the legs (per_pair reports each pair)
        red = self._reduction((True, False)) if design.is_coaxial else None
        return clearance_report(design, self.settings.constraints, self.grid, red, self._samples, per_pair, window)

    def _clearance_constraint(self, design: Design, g: dict[str, float | None], diag: dict[str, Any]) -> None:
        g["g8"], extra = clearance_constraint(self.clearance(design, window=True), self.settings.constraints)
        diag.update(extra)


def _reduction_key(design: Design) -> tuple[bool, bool]:
    """(z-symmetric, three-fold) of :func:`spm_pin.evaluate.symmetry.grid_reduction` for ``design``: a coaxial
    SPM, with its three legs in one working mode."""
    return design.is_coaxial, design.is_coaxial and len(set(design.working_mode)) == 1


def _add_note(diag: dict[str, Any], text: str) -> None:
    diag["note"] = f"{diag['note']}; {text}" if diag.get("note") else text


def trajectory_torques_1thread(design: Design, which: int, n_samples: int, external_moment: Sequence[float]) -> Any:
    """:func:`spm_pin.dynamics.trajectory_torques` on one thread (the study runs one process per core)."""
    return trajectory_torques(design, which, n_samples, external_moment, num_threads=1)


def _torque_peak(res: Any) -> tuple[float, int, float]:
    """(peak tau_a [N m], leg 1-3, time [s]) of a :class:`spm_pin.dynamics.TorqueResult`."""
    k, leg = res.argmax
    return float(res.tau_a_max), int(leg) + 1, float(res.t[k])


def evaluate(design: Design, settings: EvaluationSettings | None = None) -> Evaluation:
    """Objectives, constraints and diagnostics of one design (builds a one-off :class:`Evaluator`)."""
    return Evaluator(settings, design).evaluate(design)


def paper_reference(design: Design, tol_deg: float = 0.05, tol_m: float = 5e-5) -> tuple[str, dict[str, float]] | None:
    """The paper's Table 5 entry whose variables match ``design`` within the published rounding, as
    (name, {"mass", "mgci", "min_inverse_condition"}), or ``None`` (always for a general SPM: the paper's
    designs are coaxial)."""
    if not design.is_coaxial:
        return None
    d = design.degrees
    for name, ref in TABLE5.items():
        x = dict(zip(VARIABLE_NAMES, ref["x"], strict=True))  # type: ignore[call-overload]
        if all(abs(d[k] - x[k]) <= tol_deg for k in ("alpha1", "alpha2", "beta")) and all(
            abs(d[k] - x[k]) <= tol_m for k in ("a", "R")
        ):
            return name, {k: float(ref[k]) for k in ("mass", "mgci", "min_inverse_condition")}  # type: ignore[arg-type]
    return None
