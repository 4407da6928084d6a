"""The collision geometry of a design on the Pinocchio tree of its URDF, moved to other designs in place, and
its clearances.

The collision geometry is that of the design's URDF (the ``<collision>`` shapes of
``urdf_templates/spm.urdf.xacro``), parsed by ``pin.buildGeomFromUrdfString`` onto the URDF's Pinocchio tree;
distances are coal's (``pin.computeDistance``), signed: a negative clearance is the penetration depth of the
two shapes. Building the geometry from the URDF takes ~0.2 s (xacro); :meth:`CollisionModel.update` moves it
to a new design in a few milliseconds from the template's formulas, which are checked against the URDF once
per model (if they do not match, e.g. after a change of the template, every update renders the URDF instead).
"""

from __future__ import annotations

import logging
import math
import warnings

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..kinematics.ik import ETA, inverse_kinematics, require_reachable
from ..kinematics.orientation import orientation_matrix, rodrigues_batch, rot_x, rot_z
from ..mjcf import body_shapes
from ..model import LegGeometry, SpmModel
from ..urdf import urdf_string
from .bounds import BroadPhase
from .search import Clearance, search_clearance
from .shapes import (
    N_BODIES,
    PAIR_CLASSES,
    Shape,
    ShapePair,
    body_slot,
    classify,
    pair_class,
    shape_of,
)

__all__ = ["CollisionModel", "collision_model", "state_clearance"]

Array = NDArray[np.float64]
log = logging.getLogger(__name__)

#: GJK tolerance [m] of the distance requests (coal's default is 1e-6); EPA (penetration depths) keeps coal's
#: 1e-6, which fails less often than tighter ones
_TOLERANCE = 1e-8
#: a distance below -_FAILED [m] is coal's failure value (-DBL_MAX), not a penetration depth
_FAILED = 1.0e3


class CollisionModel:
    """The collision geometry of a design on the Pinocchio tree of its URDF, and the measured shape pairs.

    Build it once (:func:`collision_model`, or ``CollisionModel(design)``, ~0.2 s: the URDF through xacro)
    and move it to another design of the same architecture with :meth:`update` (a few ms).

    Attributes:
        design: the current design.
        spm: the :class:`spm_pin.model.SpmModel` of the URDF's tree (configurations of mechanism states).
        geometry_model, geometry_data: Pinocchio's; ``geometry_model.collisionPairs`` are the measured pairs,
            in the order of ``pairs``.
        shapes: every collision shape, in the geometry model's order.
        pairs: the measured pairs (:class:`ShapePair`).
        template_checked: the template's formulas reproduce the URDF (:meth:`update` uses them).
        bounds: the broad phase (:class:`spm_pin.collisions.bounds.BroadPhase`) of the clearance search.
    """

    def __init__(self, design: Design, urdf: str | None = None) -> None:
        text = urdf if urdf is not None else urdf_string(design)
        model = pin.buildModelFromXML(text)
        self.spm = SpmModel(model, design)
        self.design = design
        gm = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
        self.geometry_model = gm
        carriage = LegGeometry(design).v0 * design.R
        shapes = []
        for k, go in enumerate(gm.geometryObjects):
            link = model.frames[go.parentFrame].name
            kind, leg = classify(link)
            is_carriage = (
                design.is_coaxial
                and kind == "proximal"
                and bool(np.allclose(go.placement.translation, carriage, rtol=0.0, atol=1e-9 * design.R))
            )
            shapes.append(Shape(k, go.name, link, kind, leg, is_carriage))
        self.shapes: tuple[Shape, ...] = tuple(shapes)
        pairs = []
        for a in range(len(shapes)):
            for b in range(a + 1, len(shapes)):
                cls = pair_class(shapes[a], shapes[b], design.is_coaxial)
                if cls is not None:
                    pairs.append(ShapePair(shapes[a], shapes[b], cls))
                    gm.addCollisionPair(pin.CollisionPair(a, b))
        self.pairs: tuple[ShapePair, ...] = tuple(pairs)
        self.geometry_data = pin.GeometryData(gm)
        with warnings.catch_warnings():  # enable_cached_gjk_guess is deprecated, and still on by default
            warnings.simplefilter("ignore", DeprecationWarning)
            for req in self.geometry_data.distanceRequests:  # no warm start: the same distance on every call
                req.gjk_tolerance = _TOLERANCE
                req.enable_cached_gjk_guess = False
                req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        self._data = model.createData()
        body_of_shape = np.array([body_slot(s) for s in shapes], dtype=int)
        self.bounds = BroadPhase(shapes, pairs, body_of_shape, list(gm.geometryObjects))
        self.template_checked = self._template_matches(design)
        if not self.template_checked:
            log.warning(
                "the collision shapes of the URDF differ from spm_pin.mjcf.body_shapes (the template's formulas): "
                "every CollisionModel.update renders the URDF (slow)"
            )
        self.bounds.refresh(list(self.geometry_model.geometryObjects))

    def _template_matches(self, design: Design, tol: float = 1e-9) -> bool:
        """Whether :func:`_urdf_shapes` reproduces the URDF's shapes (type, sizes, placement)."""
        expected = _urdf_shapes(design)
        objects = list(self.geometry_model.geometryObjects)
        if len(expected) != len(objects):
            return False
        scale = tol * max(design.R, 1.0)
        for go in objects:
            exp = expected.get(go.name)
            got = shape_of(go.geometry)
            if exp is None or got is None or exp[0] != got[0] or len(exp[1]) != len(got[1]):
                return False
            if not np.allclose(exp[1], got[1], rtol=0.0, atol=scale):
                return False
            if not np.allclose(exp[2], go.placement.rotation, rtol=0.0, atol=tol):
                return False
            if not np.allclose(exp[3], go.placement.translation, rtol=0.0, atol=scale):
                return False
        return True

    # ------------------------------------------------------------------ a new design
    def update(self, design: Design) -> CollisionModel:
        """Move the model to ``design`` (same architecture) in place; returns ``self``.

        Rewrites the tree (:meth:`spm_pin.model.SpmModel.update`) and each shape's sizes and placement from
        the template's formulas when they were found to reproduce the URDF; otherwise it rebuilds everything
        from the design's URDF.

        Raises:
            ValueError: ``design`` is of the other architecture.
        """
        if design.architecture != self.design.architecture:
            raise ValueError(f"a {self.design.architecture} model cannot be updated to a {design.architecture} design")
        if not self.template_checked:
            self.__init__(design)  # type: ignore[misc]
            return self
        self.spm.update(design)
        self.design = design
        shapes = _urdf_shapes(design)
        for go in self.geometry_model.geometryObjects:
            kind, sizes, rot, xyz = shapes[go.name]
            geom = go.geometry
            if kind == "box":
                geom.halfSide = 0.5 * np.asarray(sizes, dtype=float)
            else:
                geom.radius = float(sizes[0])
                geom.halfLength = 0.5 * float(sizes[1])
            geom.computeLocalAABB()
            go.placement = pin.SE3(rot, xyz)
        self._data = self.spm.model.createData()
        self.bounds.refresh(list(self.geometry_model.geometryObjects))
        return self

    # ------------------------------------------------------------------ configurations
    def configurations(self, Q: ArrayLike, theta_in: ArrayLike) -> Array:
        """Pinocchio configurations (n, nq) of mechanism states (Q (n, 3, 3), theta_in (n, 3) [rad])."""
        return self.spm.configuration(Q, theta_in)

    def body_rotations(self, q: ArrayLike) -> Array:
        """Rotations (n, 8, 3, 3) of the base, the proximal bodies 1-3, the distal links 1-3 and the platform
        (the link frames; every origin is O) for configurations q (n, nq), in numpy: S_i = Rz(eta_i)
        Rot(u, theta_i), D_i = S_i Rot(v0, psi_i), platform D_1 Rx(eps) Rot(w*, xi_1)."""
        q = np.asarray(q, dtype=float).reshape(-1, self.spm.model.nq)
        geo = LegGeometry(self.design)
        ang = q[:, self.spm.idx_q]  # (n, leg, joint)
        n = q.shape[0]
        out = np.empty((n, N_BODIES, 3, 3))
        out[:, 0] = np.eye(3)
        for i in range(3):
            S = rot_z(float(ETA[i])) @ rodrigues_batch(geo.u_leg, ang[:, i, 0])
            D = S @ rodrigues_batch(geo.v0, ang[:, i, 1])
            out[:, 1 + i], out[:, 4 + i] = S, D
            if i == 0:
                out[:, 7] = D @ rot_x(geo.eps) @ rodrigues_batch(geo.w_leg, ang[:, 0, 2])
        return out

    def distances(self, q: ArrayLike) -> Array:
        """Coal's signed distance [m] of every measured pair (``pairs``) at one configuration q (nq,)."""
        gm, gd = self.geometry_model, self.geometry_data
        self.place(np.asarray(q, dtype=float))
        pin.computeDistances(gm, gd)
        out = np.array([r.min_distance for r in gd.distanceResults])
        for p in np.flatnonzero(~(out > -_FAILED)).tolist():
            out[p] = self.pair_distance(p)
        return out

    def place(self, q: Array) -> None:
        """Places the shapes at one configuration q (nq,) (for :meth:`pair_distance`)."""
        pin.updateGeometryPlacements(self.spm.model, self._data, self.geometry_model, self.geometry_data, q)

    def pair_distance(self, p: int) -> float:
        """Coal's signed distance [m] of pair ``p`` at the placements of the last configuration.

        When coal's EPA fails on a penetration (it returns -DBL_MAX), it is retried with looser tolerances; a
        penetration still unresolved counts as a contact (0) and is logged.
        """
        gm, gd = self.geometry_model, self.geometry_data
        d = pin.computeDistance(gm, gd, p).min_distance
        if d > -_FAILED:
            return float(d)
        req = gd.distanceRequests[p]
        saved = req.epa_tolerance
        try:
            for tol in (1e-5, 1e-4):
                req.epa_tolerance = tol
                d = pin.computeDistance(gm, gd, p).min_distance
                if d > -_FAILED:
                    return float(d)
        finally:
            req.epa_tolerance = saved
        log.warning("coal could not resolve the penetration of %s and %s; counted as a contact", *self.pairs[p].bodies)
        return 0.0

    # ------------------------------------------------------------------ the search
    def clearance(
        self,
        q: ArrayLike,
        classes: tuple[str, ...] = PAIR_CLASSES,
        per_pair: bool = False,
        below: float = math.inf,
        stop_at: float = -math.inf,
    ) -> Clearance:
        """The smallest clearance [m] of the pairs of ``classes`` over the configurations q (n, nq).

        Exact (the minimum of coal's distance of every pair at every configuration): capsules around groups
        of neighbouring shapes, then around single shapes, give lower bounds; coal computes the distance of a
        pair at a configuration only while its bound is below the running minimum. With ``per_pair`` every
        body pair keeps its own minimum.

        Two bounds cut the search short: pairs that stay at ``below`` or farther are not resolved (no result
        if none comes closer), and the search of a minimum ends as soon as it reaches ``stop_at`` (the
        reported clearance is then at most ``stop_at``, not necessarily the smallest).
        """
        unknown = [c for c in classes if c not in PAIR_CLASSES]
        if unknown:
            raise ValueError(f"unknown pair classes {unknown}; valid: {', '.join(PAIR_CLASSES)}")
        q = np.asarray(q, dtype=float).reshape(-1, self.spm.model.nq)
        return search_clearance(self, q, classes, per_pair, below, stop_at)


def _urdf_shapes(design: Design) -> dict[str, tuple[str, tuple[float, ...], Array, Array]]:
    """The template's ``<collision>`` shapes of ``design`` (:func:`spm_pin.mjcf.body_shapes`) by geometry
    object name: ``{"<link>_<k>": (type, sizes, rotation, translation)}`` in the link frame, sizes as
    :func:`spm_pin.collisions.shapes.shape_of` gives them."""
    return {
        f"{link}_{k}": (s.kind, s.size, s.R, np.array(s.pos, dtype=float))
        for link, shapes in body_shapes(design).items()
        for k, s in enumerate(shapes)
    }


_MODELS: dict[str, CollisionModel] = {}


def collision_model(design: Design) -> CollisionModel:
    """A :class:`CollisionModel` of ``design``, kept per architecture in this process and updated in place
    (do not hold on to it across calls with other designs)."""
    cached = _MODELS.get(design.architecture)
    if cached is None:
        cached = _MODELS[design.architecture] = CollisionModel(design)
    elif cached.design != design:
        cached.update(design)
    return cached


def state_clearance(
    design: Design, orientations: ArrayLike, classes: tuple[str, ...] = PAIR_CLASSES, per_pair: bool = False
) -> tuple[Clearance, Array]:
    """The clearance of ``design`` over orientations (n, 3) (phi, tilt, sigma) [rad], in its working modes.

    Returns the :class:`Clearance` and the configurations q (n, nq).

    Raises:
        UnreachableError: an orientation has no real inverse kinematics (the first one is named).
    """
    ori = np.asarray(orientations, dtype=float).reshape(-1, 3)
    Q = orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2])
    ik = inverse_kinematics(design, Q)
    require_reachable(ik, ori)
    cm = collision_model(design)
    q = cm.configurations(Q, ik.theta_in)
    return cm.clearance(q, classes, per_pair), q
