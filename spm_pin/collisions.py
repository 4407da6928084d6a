"""Link interference: the clearance between the SPM's bodies over the workspace and the Eq. 30 trajectories.

The collision geometry is that of the design's URDF (the ``<collision>`` shapes of
``urdf_templates/spm.urdf.xacro``: boxes along the curved links, the carriages of a coaxial SPM, the platform
triangle, the base's post, floor plate, guide and columns or a general SPM's motors), parsed by
``pin.buildGeomFromUrdfString`` onto the URDF's Pinocchio tree; distances are coal's
(``pin.computeDistance``), signed: a negative clearance is the penetration depth of the two shapes.

Which pairs are measured (docs/model.md, 'The clearance model'): every pair of shapes on two bodies that do
not touch by construction, in three classes, ``"legs"`` (bodies of different legs), ``"platform"`` (the
platform and the proximal bodies) and ``"base"`` (the base and the distal links and the platform). Excluded:
two shapes of one body; the bodies adjacent along a leg (base - proximal body, proximal body - distal link,
distal link - platform, for every leg: the stubs of legs 2 and 3 are welded to the platform and carry no
geometry); and in a coaxial SPM the proximal arcs of different legs, which meet on the common actuated axis at
R u by construction (their carriages are measured).

The search is exact: bounding capsules (numpy, batched over the configurations) order the candidate pairs,
and coal computes the distance of every pair whose lower bound is below the running minimum. Building the
geometry from the URDF takes ~0.2 s (xacro); :meth:`CollisionModel.update` moves it to a new design in a few
milliseconds from the template's formulas, which are checked against the URDF once per model (if they do not
match, e.g. after a change of the template, every update renders the URDF instead).
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .design import Design
from .kinematics.ik import ETA, inverse_kinematics, require_reachable
from .kinematics.orientation import orientation_matrix, rodrigues_batch, rot_x, rot_z
from .model import LegGeometry, SpmModel, proximal_link
from .urdf import urdf_string

__all__ = [
    "PAIR_CLASSES",
    "Shape",
    "ShapePair",
    "PairClearance",
    "Clearance",
    "CollisionModel",
    "collision_model",
    "state_clearance",
    "segment_distance",
]

Array = NDArray[np.float64]
IntArray = NDArray[Any]
log = logging.getLogger(__name__)


#: the classes of measured pairs: bodies of different legs, the platform and the proximal bodies, the base and
#: the distal links and the platform
PAIR_CLASSES: tuple[str, ...] = ("legs", "platform", "base")

#: body slots of the broad phase: base, proximal bodies 1-3, distal links 1-3, platform
_N_BODIES = 8
#: most shapes per group (a capsule around neighbouring shapes of one body) of the broad phase's first level
_GROUP_SIZE = 4
#: entries of the first level expanded first, to seed the running minimum, and per round after that
_BATCH = 64
_CHUNK = 4096
#: configurations per block of the search
_BLOCK = 256
#: GJK tolerance [m] of the distance requests (coal's default is 1e-6); EPA (penetration depths) keeps coal's
#: 1e-6, which fails less often than tighter ones
_TOLERANCE = 1e-8
#: a distance below -_FAILED [m] is coal's failure value (-DBL_MAX), not a penetration depth
_FAILED = 1.0e3
#: the template's defaults, which the URDF of :func:`spm_pin.urdf.urdf_string` uses
_SEGMENTS = {"distal": 12, "proximal": 8, "guide": 36}
_PLATFORM_THICKNESS = 0.006


@dataclass(frozen=True)
class Shape:
    """One collision shape: the geometry object ``name`` (``<link>_<k>``: the k-th ``<collision>`` of a link).

    Attributes:
        kind: ``"base"``, ``"proximal"`` (the sliding unit of a coaxial SPM, the proximal link of a general
            one), ``"distal"`` or ``"platform"``.
        leg: 0, 1, 2 for the bodies of a leg, ``None`` for the base and the platform.
        carriage: a coaxial proximal body's shape centred at the intermediate joint R v_i (its carriage on
            the guide).
    """

    index: int
    name: str
    link: str
    kind: str
    leg: int | None
    carriage: bool = False


@dataclass(frozen=True)
class ShapePair:
    """A measured pair of shapes (``first`` before ``second`` in the geometry model) and its class."""

    first: Shape
    second: Shape
    pair_class: str

    @property
    def bodies(self) -> tuple[str, str]:
        return (self.first.link, self.second.link)


@dataclass(frozen=True)
class PairClearance:
    """The smallest clearance of some pairs and where it occurs.

    Attributes:
        clearance: [m], coal's signed distance (< 0: penetration depth).
        bodies, shapes: the two links and the two shapes.
        pair_class: one of :data:`PAIR_CLASSES`.
        index: the configuration (row of the arrays given to :meth:`CollisionModel.clearance`).
    """

    clearance: float
    bodies: tuple[str, str]
    shapes: tuple[str, str]
    pair_class: str
    index: int


@dataclass(frozen=True)
class Clearance:
    """The result of :meth:`CollisionModel.clearance`.

    Attributes:
        minimum: the smallest clearance over the requested classes and configurations (``None`` if no pair
            comes closer than the bound ``below``).
        per_pair: with ``per_pair=True``, the smallest clearance of every body pair (those closer than
            ``below``), smallest first; else empty.
        n_configurations: configurations searched.
        n_distances: coal distance computations done (the cost).
    """

    minimum: PairClearance | None
    per_pair: tuple[PairClearance, ...]
    n_configurations: int
    n_distances: int


def _classify(link: str) -> tuple[str, int | None]:
    if link in ("base", "platform"):
        return link, None
    if link.startswith("leg") and "_" in link:
        leg, part = link[3:].split("_", 1)
        kind = {"slider": "proximal", "proximal": "proximal", "distal": "distal", "stub": "stub"}.get(part)
        if kind is not None and leg in ("1", "2", "3"):
            return kind, int(leg) - 1
    raise ValueError(f"unexpected link {link!r} in the collision geometry")


def _pair_class(a: Shape, b: Shape, coaxial: bool) -> str | None:
    """The class of a pair of shapes, or ``None`` when the pair is not measured (docs/model.md)."""
    if a.link == b.link or "stub" in (a.kind, b.kind):
        return None
    kinds = {a.kind, b.kind}
    if "base" in kinds:
        return None if "proximal" in kinds else "base"  # base - proximal body: adjacent (the actuated joints)
    if "platform" in kinds:
        return None if "distal" in kinds else "platform"  # distal - platform: adjacent (legs 2, 3 via the stubs)
    if a.leg == b.leg:
        return None  # proximal body - distal link of one leg: adjacent
    if coaxial and a.kind == b.kind == "proximal" and not (a.carriage or b.carriage):
        return None  # the proximal arcs meet on the common axis at R u by construction
    return "legs"


def _template_shapes(design: Design) -> dict[str, tuple[str, tuple[float, ...], Array, Array]]:
    """The ``<collision>`` shapes of ``urdf_templates/spm.urdf.xacro`` for ``design``, as the URDF of
    :func:`spm_pin.urdf.urdf_string` has them: ``{"<link>_<k>": (type, sizes, rotation, translation)}`` with
    type ``"box"`` (sizes x, y, z) or ``"cylinder"`` (radius, length), in the link frame.

    A transcription of the template's formulas (its macros ``arc_boxes``, ``ring_boxes``, ``column``,
    ``platform_edge``, ``motor`` and the base), checked against the URDF by :class:`CollisionModel`.
    """
    g, a1, a2, b = design.gamma, design.alpha1, design.alpha2, design.beta
    R, side = design.R, design.a
    pi = math.pi
    coaxial = design.is_coaxial
    rpy = pin.rpy.rpyToMatrix
    eye = np.eye(3)
    pol_u, pol_v, pol_w = pi - g, pi - g - a1, pi - g - a1 - a2
    z_guide, r_guide, z_floor = -R * math.cos(a1), R * math.sin(a1), -1.35 * R
    z_plat, r_plat, t_plat = R * math.cos(b), R * math.sin(b), _PLATFORM_THICKNESS
    out: dict[str, tuple[str, tuple[float, ...], Array, Array]] = {}
    count: dict[str, int] = {}

    def add(link: str, kind: str, sizes: tuple[float, ...], rot: Array, xyz: tuple[float, float, float]) -> None:
        k = count[link] = count.get(link, -1) + 1
        out[f"{link}_{k}"] = (kind, sizes, rot, np.array(xyz, dtype=float))

    def arc(link: str, n: int, p0: float, p1: float) -> None:
        for k in range(n):
            p = p0 + (k + 0.5) * (p1 - p0) / n
            size = (side, R * abs(p1 - p0) / n + side / 2, side)
            add(link, "box", size, rpy(pi / 2, p - pi / 2, pi / 2), (0.0, R * math.sin(p), R * math.cos(p)))

    if coaxial:
        add("base", "cylinder", (side, -R - z_floor), eye, (0.0, 0.0, (z_floor - R) / 2))
        add("base", "cylinder", (r_guide + 2 * side, side / 2), eye, (0.0, 0.0, z_floor - side / 4))
        n = _SEGMENTS["guide"]
        for k in range(n):
            t = 2 * pi * (k + 0.5) / n
            size = (side, 2 * pi * r_guide / n + side / 2, side)
            add("base", "box", size, rpy(0.0, 0.0, t), (r_guide * math.cos(t), r_guide * math.sin(t), z_guide))
        for t in (pi / 6, 5 * pi / 6, 3 * pi / 2):
            xyz = (r_guide * math.cos(t), r_guide * math.sin(t), (z_floor + z_guide) / 2)
            add("base", "cylinder", (side / 2, z_guide - z_floor), eye, xyz)
    else:
        r_m = R + 2.5 * side
        for eta in (0.0, 2 * pi / 3, 4 * pi / 3):
            xyz = (-math.sin(eta) * r_m * math.sin(pol_u), math.cos(eta) * r_m * math.sin(pol_u), r_m * math.cos(pol_u))
            add("base", "cylinder", (1.5 * side, 3 * side), rpy(-pol_u, 0.0, eta), xyz)
        z_base = (R + 4 * side) * math.cos(pol_u) - side
        add("base", "cylinder", ((R + 4 * side) * math.sin(pol_u) + 2 * side, side / 2), eye, (0.0, 0.0, z_base))
    prox = proximal_link(design)
    for i in (1, 2, 3):
        if coaxial:
            add(f"leg{i}_{prox}", "box", (3 * side, 2.5 * side, 2.5 * side), eye, (0.0, r_guide, z_guide))
        arc(f"leg{i}_{prox}", _SEGMENTS["proximal"], pol_u, pol_v)
        arc(f"leg{i}_distal", _SEGMENTS["distal"], pol_v, pol_w)
    for m in (5 * pi / 6, 3 * pi / 2, pi / 6):
        xyz = (r_plat / 2 * math.cos(m), r_plat / 2 * math.sin(m), z_plat)
        add("platform", "box", (side, r_plat * math.sqrt(3) + side, side), rpy(0.0, 0.0, m), xyz)
    add("platform", "cylinder", (r_plat / 2, t_plat), eye, (0.0, 0.0, z_plat))
    add("platform", "box", (r_plat / 2, side / 2, side / 2), eye, (r_plat / 4, 0.0, z_plat + t_plat / 2 + side / 4))
    return out


def _shape_of(geometry: Any) -> tuple[str, tuple[float, ...]] | None:
    """(type, sizes) of a coal primitive as :func:`_template_shapes` writes them, ``None`` for other types."""
    if isinstance(geometry, coal.Box):
        return "box", tuple(float(2.0 * h) for h in geometry.halfSide)
    if isinstance(geometry, coal.Cylinder):
        return "cylinder", (float(geometry.radius), float(2.0 * geometry.halfLength))
    return None


def _bounding_sphere(geometry: Any, placement: pin.SE3) -> tuple[Array, float]:
    """Centre (in the link frame) and radius of a sphere that contains a shape (from coal's local AABB)."""
    geometry.computeLocalAABB()
    return placement.act(np.asarray(geometry.aabb_center, dtype=float)), float(geometry.aabb_radius)


def _group_capsule(centre: Array, axis: Array, radius: Array) -> tuple[Array, Array, float]:
    """A capsule (centre, half-segment, radius) that contains the capsules (centre +- axis, radius) of a run
    of shapes: along the chord of its first and last centres (as :meth:`CollisionModel._refresh_bounds`)."""
    if centre.shape[0] == 1:
        return centre[0], axis[0], float(radius[0])
    ends = np.concatenate([centre - axis, centre + axis])
    rad = np.concatenate([radius, radius])
    e = (centre[-1] - centre[0]) / np.linalg.norm(centre[-1] - centre[0])
    s = (ends - centre[0]) @ e
    lo, hi = centre[0] + e * s.min(), centre[0] + e * s.max()
    n = ends.shape[0]
    d = segment_distance(ends, ends, np.broadcast_to(lo, (n, 3)), np.broadcast_to(hi, (n, 3)))
    return 0.5 * (lo + hi), 0.5 * (hi - lo), float(np.max(d + rad))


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
            kind, leg = _classify(link)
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
                cls = _pair_class(shapes[a], shapes[b], design.is_coaxial)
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
        self._body_of_shape = np.array([self._body_slot(s) for s in shapes], dtype=int)
        self._build_groups()
        self.template_checked = self._template_matches(design)
        if not self.template_checked:
            log.warning(
                "the collision shapes of the URDF differ from spm_pin.collisions' copy of the template's "
                "formulas: every CollisionModel.update renders the URDF (slow)"
            )
        self._refresh_bounds()

    # ------------------------------------------------------------------ structure
    def _body_slot(self, s: Shape) -> int:
        if s.kind == "base":
            return 0
        if s.kind == "platform":
            return 7
        if s.kind == "stub":
            return -1
        assert s.leg is not None
        return (1 if s.kind == "proximal" else 4) + s.leg

    def _build_groups(self) -> None:
        """First level of the broad phase: runs of up to ``_GROUP_SIZE`` neighbouring shapes of one body
        (:meth:`_cluster`), and the measured shape pairs between every two groups."""
        self._shape_bounds()
        groups: list[list[int]] = []
        for slot in range(_N_BODIES):
            members = [s.index for s in self.shapes if self._body_of_shape[s.index] == slot]
            groups += self._cluster(members)
        self._groups = groups
        self._group_body = np.array([self._body_of_shape[m[0]] for m in groups], dtype=int)
        self._group_first = np.array([m[0] for m in groups], dtype=int)
        self._group_last = np.array([m[-1] for m in groups], dtype=int)
        self._group_multi = np.array([g for g, m in enumerate(groups) if len(m) > 1], dtype=int)
        self._multi_members = np.array([x for g in self._group_multi for x in groups[g]], dtype=int)
        self._multi_group = np.array([k for k, g in enumerate(self._group_multi) for _ in groups[g]], dtype=int)
        group_of = {m: g for g, members in enumerate(groups) for m in members}
        by_group_pair: dict[tuple[int, int], list[int]] = {}
        for p, pair in enumerate(self.pairs):
            key = (group_of[pair.first.index], group_of[pair.second.index])
            by_group_pair.setdefault(key, []).append(p)
        keys = sorted(by_group_pair)
        self._gp_groups = np.array(keys, dtype=int).reshape(-1, 2)
        of_gp = [by_group_pair[k] for k in keys]
        self._gp_start = np.concatenate([[0], np.cumsum([len(m) for m in of_gp])]).astype(int)
        self._gp_members = np.array([p for m in of_gp for p in m], dtype=int)
        cls_index = {c: k for k, c in enumerate(PAIR_CLASSES)}
        self._gp_class = np.array([cls_index[self.pairs[m[0]].pair_class] for m in of_gp], dtype=int)
        body_pairs = sorted({pair.bodies for pair in self.pairs})
        self._body_pairs = body_pairs
        bp_index = {bp: k for k, bp in enumerate(body_pairs)}
        self._gp_body_pair = np.array([bp_index[self.pairs[m[0]].bodies] for m in of_gp], dtype=int)
        self._pair_a = np.array([p.first.index for p in self.pairs], dtype=int)
        self._pair_b = np.array([p.second.index for p in self.pairs], dtype=int)

    def _cluster(self, members: list[int]) -> list[list[int]]:
        """One body's shapes in runs of neighbours (the geometry model's order follows the links' arcs and the
        guide): a shape joins the current run while the run's capsule stays within 1.6 times its largest
        member's radius and the run is shorter than ``_GROUP_SIZE``."""
        groups: list[list[int]] = []
        for m in members:
            if groups and len(groups[-1]) < _GROUP_SIZE:
                run = groups[-1] + [m]
                r = _group_capsule(self._centre[run], self._axis[run], self._cap_radius[run])[2]
                if r <= 1.6 * float(np.max(self._cap_radius[run])):
                    groups[-1] = run
                    continue
            groups.append([m])
        return groups

    def _refresh_bounds(self) -> None:
        """Bounding capsules of the shapes and of the groups, link frames (after a change of geometry)."""
        self._shape_bounds()
        c, a, r = self._centre, self._axis, self._cap_radius
        gc, ga, gr = c[self._group_first].copy(), a[self._group_first].copy(), r[self._group_first].copy()
        multi = self._group_multi
        if multi.size:
            # groups of several shapes: a segment along the chord of their first and last centres, spanning
            # the projections of every member's segment ends; the radius reaches every end's ball
            mem, gid = self._multi_members, self._multi_group
            ends = np.concatenate([c[mem] - a[mem], c[mem] + a[mem]])
            rad = np.concatenate([r[mem], r[mem]])
            gid2 = np.concatenate([gid, gid])
            chord = c[self._group_last[multi]] - c[self._group_first[multi]]
            e = chord / np.linalg.norm(chord, axis=1, keepdims=True)
            origin = c[self._group_first[multi]]
            proj = np.einsum("ni,ni->n", ends - origin[gid2], e[gid2])
            lo = np.full(multi.size, np.inf)
            hi = np.full(multi.size, -np.inf)
            np.minimum.at(lo, gid2, proj)
            np.maximum.at(hi, gid2, proj)
            p0, p1 = origin + lo[:, None] * e, origin + hi[:, None] * e
            d = segment_distance(ends, ends, p0[gid2], p1[gid2]) + rad
            reach = np.zeros(multi.size)
            np.maximum.at(reach, gid2, d)
            gc[multi], ga[multi], gr[multi] = 0.5 * (p0 + p1), 0.5 * (p1 - p0), reach
        self._group_centre, self._group_axis, self._group_radius = gc, ga, gr

    def _shape_bounds(self) -> None:
        """The capsule (centre, half-segment, radius) around every shape, in its link frame: a box's longest
        axis with the half-diagonal of its cross-section, a cylinder's axis with its radius, any other shape
        its bounding sphere (a zero segment)."""
        objects = list(self.geometry_model.geometryObjects)
        k = len(objects)
        centre, axis, radius = np.zeros((k, 3)), np.zeros((k, 3)), np.zeros(k)
        for i, go in enumerate(objects):
            kind = _shape_of(go.geometry)
            M = go.placement
            if kind is None:
                centre[i], radius[i] = _bounding_sphere(go.geometry, M)
                continue
            R, centre[i] = M.rotation, M.translation
            if kind[0] == "box":
                half = 0.5 * np.asarray(kind[1])
                j = int(np.argmax(half))
                axis[i] = R[:, j] * half[j]
                radius[i] = math.sqrt(float(half @ half) - half[j] ** 2)
            else:
                axis[i] = R[:, 2] * (0.5 * kind[1][1])
                radius[i] = kind[1][0]
        self._centre, self._axis, self._cap_radius = centre, axis, radius

    def _template_matches(self, design: Design, tol: float = 1e-9) -> bool:
        """Whether :func:`_template_shapes` reproduces the URDF's shapes (type, sizes, placement)."""
        expected = _template_shapes(design)
        objects = list(self.geometry_model.geometryObjects)
        if len(expected) != len(objects):
            return False
        scale = tol * max(design.R, 1.0)
        for go in objects:
            exp = expected.get(go.name)
            got = _shape_of(go.geometry)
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
        shapes = _template_shapes(design)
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
        self._refresh_bounds()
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
        out = np.empty((n, _N_BODIES, 3, 3))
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
        pin.updateGeometryPlacements(self.spm.model, self._data, gm, gd, np.asarray(q, dtype=float))
        pin.computeDistances(gm, gd)
        out = np.array([r.min_distance for r in gd.distanceResults])
        for p in np.flatnonzero(~(out > -_FAILED)).tolist():
            out[p] = self.pair_distance(p)
        return out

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
        n = q.shape[0]
        gp = np.flatnonzero(np.isin(self._gp_class, [PAIR_CLASSES.index(c) for c in classes]))
        n_keys = len(self._body_pairs) if per_pair else 1
        if n == 0 or gp.size == 0:
            return Clearance(None, (), n, 0)
        key = self._gp_body_pair[gp] if per_pair else np.zeros(gp.size, dtype=int)
        best = [float(below)] * n_keys
        where: list[tuple[int, int] | None] = [None] * n_keys
        stop = float(stop_at)
        Rb = self.body_rotations(q)
        state = _Search(self, q, Rb, best, where, stop)
        n_gp = gp.size
        ga, gb = self._gp_groups[gp, 0], self._gp_groups[gp, 1]
        rsum = self._group_radius[ga] + self._group_radius[gb]
        ssum = rsum + np.linalg.norm(self._group_axis[ga], axis=1) + np.linalg.norm(self._group_axis[gb], axis=1)
        for b0 in range(0, n, _BLOCK):  # blocks of configurations, each searched against the minima so far
            limit = np.array([b if b > stop else -np.inf for b in best])
            if not per_pair and limit[0] == -np.inf:
                break  # the minimum has reached stop_at
            rows = np.arange(b0, min(n, b0 + _BLOCK))
            # level 1: the groups' capsules (after their spheres) -> (configurations, group pairs)
            gw, gx = _to_world(Rb[rows], self._group_body, self._group_centre, self._group_axis)
            thr = limit[key][None, :]
            near = np.linalg.norm(gw[:, ga] - gw[:, gb], axis=-1) - ssum < thr
            lb = np.full(near.shape, np.inf)
            r_, c_ = np.nonzero(near)
            pa, pb, xa, xb = gw[r_, ga[c_]], gw[r_, gb[c_]], gx[r_, ga[c_]], gx[r_, gb[c_]]
            lb[r_, c_] = segment_distance(pa - xa, pa + xa, pb - xb, pb + xb) - rsum[c_]
            flat = lb.ravel()
            # seed the minima with the most promising entries (the closest configuration of every group pair,
            # and the closest entries overall), so that the rest can be cut by them
            first = np.argmin(lb, axis=0) * n_gp + np.arange(n_gp)
            seed = np.flatnonzero(flat < np.tile(limit[key], rows.size))
            if seed.size > _BATCH:
                seed = seed[np.argpartition(flat[seed], _BATCH)[:_BATCH]]
            seed = np.union1d(first[flat[first] < limit[key]], seed)
            flat_seed = flat[seed].copy()
            flat[seed] = np.inf
            state.expand(b0 + seed // n_gp, gp[seed % n_gp], key[seed % n_gp], flat_seed)
            limit = np.array([b if b > stop else -np.inf for b in best])
            cand = np.flatnonzero(flat < np.tile(limit[key], rows.size))
            cand = cand[np.argsort(flat[cand], kind="stable")]
            for at in range(0, cand.size, _CHUNK):  # closest first, in chunks that the tightening minima filter
                chunk = cand[at : at + _CHUNK]
                if not per_pair and not flat[chunk[0]] < (best[0] if best[0] > stop else -np.inf):
                    break
                state.expand(b0 + chunk // n_gp, gp[chunk % n_gp], key[chunk % n_gp], flat[chunk])
        calls = state.calls
        results = []
        for kk in range(n_keys):
            hit = where[kk]
            if hit is None:
                continue
            c, p = hit
            sp = self.pairs[p]
            results.append(PairClearance(best[kk], sp.bodies, (sp.first.name, sp.second.name), sp.pair_class, c))
        results.sort(key=lambda r: r.clearance)
        minimum = results[0] if results else None
        return Clearance(minimum, tuple(results) if per_pair else (), n, calls)


class _Search:
    """The exact stage of :meth:`CollisionModel.clearance`: the shape pairs of (configuration, group pair)
    entries, their capsule bounds, and coal's distance of those below the running minima ``best`` (one per
    key)."""

    def __init__(self, cm: CollisionModel, q: Array, Rb: Array, best: list[float], where: list, stop: float) -> None:
        self.cm, self.q, self.Rb, self.best, self.where, self.stop = cm, q, Rb, best, where, stop
        n, k = q.shape[0], cm._centre.shape[0]
        self.centre, self.axis = np.empty((n, k, 3)), np.empty((n, k, 3))
        self.ready = np.zeros(n, dtype=bool)  # the shapes' world capsules are computed lazily per configuration
        self.current = -1
        self.calls = 0

    def expand(self, cfg: IntArray, gp: IntArray, key: IntArray, lb1: Array) -> None:
        cm, best, stop = self.cm, self.best, self.stop
        limit = np.array([b if b > stop else -np.inf for b in best])
        keep = lb1 < limit[key]
        cfg, gp, key = cfg[keep], gp[keep], key[keep]
        if cfg.size == 0:
            return
        start, end = cm._gp_start[gp], cm._gp_start[gp + 1]
        counts = end - start
        rep = np.repeat(np.arange(cfg.size), counts)
        offset = np.arange(rep.size) - np.repeat(np.cumsum(counts) - counts, counts)
        pair = cm._gp_members[start[rep] + offset]
        cfg_p, key_p = cfg[rep], key[rep]
        new = np.unique(cfg)
        new = new[~self.ready[new]]
        if new.size:
            self.centre[new], self.axis[new] = _to_world(self.Rb[new], cm._body_of_shape, cm._centre, cm._axis)
            self.ready[new] = True
        sa, sb = cm._pair_a[pair], cm._pair_b[pair]
        pa, pb = self.centre[cfg_p, sa], self.centre[cfg_p, sb]
        xa, xb = self.axis[cfg_p, sa], self.axis[cfg_p, sb]
        lb2 = segment_distance(pa - xa, pa + xa, pb - xb, pb + xb) - (cm._cap_radius[sa] + cm._cap_radius[sb])
        keep = lb2 < limit[key_p]
        lb2, cfg_p, key_p, pair = lb2[keep], cfg_p[keep], key_p[keep], pair[keep]
        order = np.argsort(lb2, kind="stable")
        gm, gd, model, data = cm.geometry_model, cm.geometry_data, cm.spm.model, cm._data
        single = len(best) == 1
        for k, c, p, kk in zip(
            lb2[order].tolist(), cfg_p[order].tolist(), pair[order].tolist(), key_p[order].tolist(), strict=True
        ):
            b = best[kk]
            if k >= b or b <= stop:
                if single:
                    break  # sorted: nothing further can come below the minimum
                continue
            if c != self.current:
                pin.updateGeometryPlacements(model, data, gm, gd, self.q[c])
                self.current = c
            d = cm.pair_distance(p)
            self.calls += 1
            if d < b:
                best[kk] = d
                self.where[kk] = (c, p)


def _to_world(Rb: Array, body: IntArray, centre: Array, axis: Array) -> tuple[Array, Array]:
    """Centres and half-segments (k, 3) of capsules on bodies ``body`` (k,), link frames -> world (n, k, 3)
    at the body rotations Rb (n, 8, 3, 3)."""
    n = Rb.shape[0]
    wc, wa = np.empty((n, body.size, 3)), np.empty((n, body.size, 3))
    for b in np.unique(body).tolist():
        idx = np.flatnonzero(body == b)
        both = np.concatenate([centre[idx], axis[idx]]).T  # (3, 2k)
        out = np.swapaxes(Rb[:, b] @ both, 1, 2)  # (n, 2k, 3)
        wc[:, idx], wa[:, idx] = out[:, : idx.size], out[:, idx.size :]
    return wc, wa


def segment_distance(p0: Array, p1: Array, q0: Array, q1: Array) -> Array:
    """Distance between segments [p0, p1] and [q0, q1], batched (n, 3) -> (n,) (closest points, clamped)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("ni,ni->n", d1, d1)
    e = np.einsum("ni,ni->n", d2, d2)
    f = np.einsum("ni,ni->n", d2, r)
    c = np.einsum("ni,ni->n", d1, r)
    b = np.einsum("ni,ni->n", d1, d2)
    denom = a * e - b * b
    tiny = 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * np.maximum(a * e, tiny), np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = np.where(e > tiny, (b * s + f) / np.maximum(e, tiny), 0.0)
        # t outside [0, 1]: clamp it and recompute s
        s = np.where(
            t < 0.0,
            np.clip(-c / np.maximum(a, tiny), 0.0, 1.0),
            np.where(t > 1.0, np.clip((b - c) / np.maximum(a, tiny), 0.0, 1.0), s),
        )
    s = np.where(a > tiny, s, 0.0)
    t = np.clip(t, 0.0, 1.0)
    diff = (p0 + s[:, None] * d1) - (q0 + t[:, None] * d2)
    return np.linalg.norm(diff, axis=-1)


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
