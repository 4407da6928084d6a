"""g8: the clearance between the links of a design over the workspace grid and the Eq. 30 trajectories, with
the coaxial z symmetry (docs/model.md, 'The clearance model'), and the constraint's value."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..collisions import PAIR_CLASSES, Clearance, collision_model
from ..design import Design
from ..kinematics.ik import inverse_kinematics, require_reachable
from ..kinematics.orientation import orientation_matrix
from .settings import CLEARANCE_WINDOW, ConstraintSettings
from .symmetry import GridReduction

__all__ = ["ClearanceSite", "ClearanceReport"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ClearanceSite:
    """A clearance and where it occurs.

    Attributes:
        clearance_m: [m], coal's signed distance (< 0: penetration depth).
        bodies, shapes: the two links and their two shapes (``<link>_<k>``).
        pair_class: ``"legs"``, ``"platform"`` or ``"base"``.
        orientation_deg: (phi, tilt, sigma) [deg]; on the grid of a coaxial SPM one representative of its
            symmetry class.
        trajectory: 1 or 2 on an Eq. 30 trajectory (then ``time_s`` [s]), ``None`` on the grid.
    """

    clearance_m: float
    bodies: tuple[str, str]
    shapes: tuple[str, str]
    pair_class: str
    orientation_deg: tuple[float, float, float]
    trajectory: int | None
    time_s: float | None

    def to_dict(self) -> dict[str, Any]:
        return {
            "clearance_m": self.clearance_m,
            "bodies": list(self.bodies),
            "shapes": list(self.shapes),
            "class": self.pair_class,
            "orientation_deg": list(self.orientation_deg),
            "trajectory": self.trajectory,
            "time_s": self.time_s,
        }


@dataclass(frozen=True)
class ClearanceReport:
    """The clearance of a design over the grid and the Eq. 30 trajectories
    (:meth:`spm_pin.evaluate.Evaluator.clearance`).

    Attributes:
        minimum: the smallest clearance over the pair classes of ``[constraints] clearance_pairs`` (``None``:
            none within the window).
        clipped: with the window of g8, ``"above"`` (no pair closer than ``CLEARANCE_WINDOW`` min_clearance),
            ``"below"`` (the search stopped at a penetration deeper than that) or ``None`` (exact).
        per_pair: the smallest clearance of every measured body pair (every class), smallest first (only
            when asked for).
        n_grid, n_trajectory: grid points and trajectory samples covered; n_configurations: configurations
            searched (the coaxial symmetry merges those of the bodies that move); n_distances: coal calls.
    """

    minimum: ClearanceSite | None
    clipped: str | None
    per_pair: tuple[ClearanceSite, ...]
    n_grid: int
    n_trajectory: int
    n_configurations: int
    n_distances: int


@dataclass(frozen=True)
class TrajectorySamples:
    """The Eq. 30 samples of g7 and g8: orientations (n, 3) (phi, tilt, sigma) [rad], the trajectory of each
    (1 or 2) and its time [s]."""

    orientations: Array
    which: NDArray[np.int_]
    time: Array


def clearance_report(
    design: Design,
    cs: ConstraintSettings,
    grid: Array,
    red: GridReduction | None,
    samples: TrajectorySamples,
    per_pair: bool = False,
    window: bool = False,
) -> ClearanceReport:
    """:meth:`spm_pin.evaluate.Evaluator.clearance` over the grid (n, 3) [rad] and the trajectory samples;
    ``red``: the grid's symmetry classes for a coaxial ``design`` (unused for a general one)."""
    wanted = cs.clearance_pairs
    classes = PAIR_CLASSES if per_pair else wanted
    lim = CLEARANCE_WINDOW * cs.min_clearance if window and not per_pair else math.inf
    traj = samples.orientations
    n_grid, n_traj = grid.shape[0], traj.shape[0]
    ori_all = np.concatenate([grid, traj])
    which_all = np.concatenate([np.zeros(n_grid, dtype=int), samples.which])
    time_all = np.concatenate([np.full(n_grid, np.nan), samples.time])
    calls: list[tuple[NDArray[np.intp], tuple[str, ...]]] = []
    moving = tuple(c for c in classes if c != "base")
    if design.is_coaxial and moving:
        assert red is not None
        ori_sym = np.concatenate([red.reduced, traj])
        src = np.concatenate([_first_of_classes(red), n_grid + np.arange(n_traj)])
        keep = _distinct_classes(ori_sym)
        calls.append((src[keep], moving))
        if "base" in classes:
            calls.append((np.arange(n_grid + n_traj), ("base",)))
    else:
        calls.append((np.arange(n_grid + n_traj), classes))
    cm = collision_model(design)
    sites: list[ClearanceSite] = []
    per: list[ClearanceSite] = []
    n_cfg = n_dist = 0
    best = lim
    for index, cls in calls:
        ori = ori_all[index]
        Q = orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2])
        ik = inverse_kinematics(design, Q)
        require_reachable(ik, ori)
        q = cm.configurations(Q, ik.theta_in)
        res: Clearance = cm.clearance(q, cls, per_pair=per_pair, below=best, stop_at=-lim)
        n_cfg += q.shape[0]
        n_dist += res.n_distances
        found = [res.minimum] if res.minimum is not None and not per_pair else list(res.per_pair)
        for pc in found:
            k = int(index[pc.index])
            site = ClearanceSite(
                float(pc.clearance),
                pc.bodies,
                pc.shapes,
                pc.pair_class,
                tuple(float(v) for v in np.degrees(ori_all[k])),  # type: ignore[arg-type]
                int(which_all[k]) or None,
                None if which_all[k] == 0 else float(time_all[k]),
            )
            (per if per_pair else sites).append(site)
        if not per_pair and res.minimum is not None:
            best = min(best, res.minimum.clearance)
    per.sort(key=lambda x: x.clearance_m)
    pool = [x for x in per if x.pair_class in wanted] if per_pair else sites
    minimum = min(pool, key=lambda x: x.clearance_m) if pool else None
    clipped = None
    if window and not per_pair:
        if minimum is None:
            clipped = "above"
        elif minimum.clearance_m <= -lim:
            clipped = "below"
    return ClearanceReport(minimum, clipped, tuple(per), n_grid, n_traj, n_cfg, n_dist)


def clearance_constraint(rep: ClearanceReport, cs: ConstraintSettings) -> tuple[float, dict[str, Any]]:
    """g8 = 1 - clearance / min_clearance of a windowed report (``window=True``), and its diagnostics."""
    lim = CLEARANCE_WINDOW * cs.min_clearance
    site = rep.minimum
    c = lim if site is None else min(max(site.clearance_m, -lim), lim)
    diag: dict[str, Any] = {"clearance_m": c, "clearance_clipped": rep.clipped}
    if site is not None:
        diag.update(
            clearance_bodies=site.bodies,
            clearance_shapes=site.shapes,
            clearance_class=site.pair_class,
            at_clearance_deg=site.orientation_deg,
            clearance_trajectory=site.trajectory,
            clearance_time_s=site.time_s,
        )
    return 1.0 - c / cs.min_clearance, diag


def _first_of_classes(red: GridReduction) -> NDArray[np.intp]:
    """The grid index of each symmetry class's representative (its first point)."""
    _, first = np.unique(red.class_of_point, return_index=True)
    return first.astype(int)


def _distinct_classes(ori: Array) -> NDArray[np.intp]:
    """Indices of the first orientation of each distinct (tilt, sigma - phi): the coaxial z symmetry."""
    phi, tilt, sigma = ori.T
    turn = int(round(2.0 * np.pi * 1e9))
    keys = np.stack(
        [
            np.round(tilt * 1e9).astype(np.int64),
            np.round(np.mod(sigma - phi, 2.0 * np.pi) * 1e9).astype(np.int64) % turn,
        ],
        axis=-1,
    )
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)
