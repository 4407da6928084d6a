"""The broad phase of the clearance search: bounding capsules of the collision shapes and of groups of
neighbouring shapes of one body, in the link frames, and the segment distance that turns two capsules into a
lower bound of the distance of their shapes (numpy, batched over the configurations)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .shapes import N_BODIES, PAIR_CLASSES, Shape, ShapePair, shape_of

__all__ = ["segment_distance"]

Array = NDArray[np.float64]
IntArray = NDArray[Any]

#: most shapes per group (a capsule around neighbouring shapes of one body) of the broad phase's first level
GROUP_SIZE = 4


class BroadPhase:
    """Capsules (centre, half-segment, radius) around every shape and every group of shapes, link frames.

    Attributes:
        body_of_shape: the body slot of every shape (:func:`spm_pin.collisions.shapes.body_slot`).
        centre, axis, cap_radius: the shapes' capsules (k, 3), (k, 3), (k,).
        groups: runs of up to ``GROUP_SIZE`` neighbouring shapes of one body (shape indices);
            group_body, group_centre, group_axis, group_radius: their bodies and capsules.
        gp_groups (m, 2), gp_start (m + 1,), gp_members: the pairs of groups that hold measured pairs, and
            those pairs (indices into ``pairs``) of group pair j at
            ``gp_members[gp_start[j]:gp_start[j + 1]]``;
            gp_class, gp_body_pair: the index of each group pair's class in :data:`PAIR_CLASSES` and of its
            body pair in ``body_pairs``.
        pair_a, pair_b: the two shapes of every measured pair.
    """

    def __init__(
        self, shapes: Sequence[Shape], pairs: Sequence[ShapePair], body_of_shape: IntArray, objects: Sequence[Any]
    ) -> None:
        self.body_of_shape = body_of_shape
        self._build_groups(shapes, pairs, objects)

    def _build_groups(self, shapes: Sequence[Shape], pairs: Sequence[ShapePair], objects: Sequence[Any]) -> None:
        """First level of the broad phase: runs of up to ``GROUP_SIZE`` neighbouring shapes of one body
        (:meth:`_cluster`), and the measured shape pairs between every two groups."""
        self._shape_bounds(objects)
        groups: list[list[int]] = []
        for slot in range(N_BODIES):
            members = [s.index for s in shapes if self.body_of_shape[s.index] == slot]
            groups += self._cluster(members)
        self.groups = groups
        self.group_body = np.array([self.body_of_shape[m[0]] for m in groups], dtype=int)
        self._group_first = np.array([m[0] for m in groups], dtype=int)
        self._group_last = np.array([m[-1] for m in groups], dtype=int)
        self._group_multi = np.array([g for g, m in enumerate(groups) if len(m) > 1], dtype=int)
        self._multi_members = np.array([x for g in self._group_multi for x in groups[g]], dtype=int)
        self._multi_group = np.array([k for k, g in enumerate(self._group_multi) for _ in groups[g]], dtype=int)
        group_of = {m: g for g, members in enumerate(groups) for m in members}
        by_group_pair: dict[tuple[int, int], list[int]] = {}
        for p, pair in enumerate(pairs):
            key = (group_of[pair.first.index], group_of[pair.second.index])
            by_group_pair.setdefault(key, []).append(p)
        keys = sorted(by_group_pair)
        self.gp_groups = np.array(keys, dtype=int).reshape(-1, 2)
        of_gp = [by_group_pair[k] for k in keys]
        self.gp_start = np.concatenate([[0], np.cumsum([len(m) for m in of_gp])]).astype(int)
        self.gp_members = np.array([p for m in of_gp for p in m], dtype=int)
        cls_index = {c: k for k, c in enumerate(PAIR_CLASSES)}
        self.gp_class = np.array([cls_index[pairs[m[0]].pair_class] for m in of_gp], dtype=int)
        body_pairs = sorted({pair.bodies for pair in pairs})
        self.body_pairs = body_pairs
        bp_index = {bp: k for k, bp in enumerate(body_pairs)}
        self.gp_body_pair = np.array([bp_index[pairs[m[0]].bodies] for m in of_gp], dtype=int)
        self.pair_a = np.array([p.first.index for p in pairs], dtype=int)
        self.pair_b = np.array([p.second.index for p in pairs], dtype=int)

    def _cluster(self, members: list[int]) -> list[list[int]]:
        """One body's shapes in runs of neighbours (the geometry model's order follows the links' arcs and the
        guide): a shape joins the current run while the run's capsule stays within 1.6 times its largest
        member's radius and the run is shorter than ``GROUP_SIZE``."""
        groups: list[list[int]] = []
        for m in members:
            if groups and len(groups[-1]) < GROUP_SIZE:
                run = groups[-1] + [m]
                r = _group_capsule(self.centre[run], self.axis[run], self.cap_radius[run])[2]
                if r <= 1.6 * float(np.max(self.cap_radius[run])):
                    groups[-1] = run
                    continue
            groups.append([m])
        return groups

    def refresh(self, objects: Sequence[Any]) -> None:
        """Bounding capsules of the shapes and of the groups, link frames (after a change of geometry), from
        the geometry objects (Pinocchio's ``GeometryObject``)."""
        self._shape_bounds(objects)
        c, a, r = self.centre, self.axis, self.cap_radius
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
        self.group_centre, self.group_axis, self.group_radius = gc, ga, gr

    def _shape_bounds(self, objects: Sequence[Any]) -> None:
        """The capsule (centre, half-segment, radius) around every shape, in its link frame: a box's longest
        axis with the half-diagonal of its cross-section, a cylinder's axis with its radius, any other shape
        its bounding sphere (a zero segment)."""
        k = len(objects)
        centre, axis, radius = np.zeros((k, 3)), np.zeros((k, 3)), np.zeros(k)
        for i, go in enumerate(objects):
            kind = shape_of(go.geometry)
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
        self.centre, self.axis, self.cap_radius = centre, axis, radius


def _bounding_sphere(geometry: Any, placement: pin.SE3) -> tuple[Array, float]:
    """Centre (in the link frame) and radius of a sphere that contains a shape (from coal's local AABB)."""
    geometry.computeLocalAABB()
    return placement.act(np.asarray(geometry.aabb_center, dtype=float)), float(geometry.aabb_radius)


def _group_capsule(centre: Array, axis: Array, radius: Array) -> tuple[Array, Array, float]:
    """A capsule (centre, half-segment, radius) that contains the capsules (centre +- axis, radius) of a run
    of shapes: along the chord of its first and last centres (as :meth:`BroadPhase.refresh`)."""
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


def to_world(Rb: Array, body: IntArray, centre: Array, axis: Array) -> tuple[Array, Array]:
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
