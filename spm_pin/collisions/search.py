"""The exact clearance search: the smallest coal distance of the measured pairs over many configurations,
cut by the broad phase's capsule bounds (:mod:`spm_pin.collisions.bounds`), and its result."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .bounds import segment_distance, to_world
from .shapes import PAIR_CLASSES

if TYPE_CHECKING:
    from .model import CollisionModel

__all__ = ["PairClearance", "Clearance"]

Array = NDArray[np.float64]
IntArray = NDArray[Any]

#: entries of the first level expanded first, to seed the running minimum, and per round after that
_BATCH = 64
_CHUNK = 4096
#: configurations per block of the search
_BLOCK = 256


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


def search_clearance(
    cm: CollisionModel, q: Array, classes: tuple[str, ...], per_pair: bool, below: float, stop_at: float
) -> Clearance:
    """:meth:`spm_pin.collisions.CollisionModel.clearance` of configurations q (n, nq) (classes checked)."""
    bp = cm.bounds
    n = q.shape[0]
    gp = np.flatnonzero(np.isin(bp.gp_class, [PAIR_CLASSES.index(c) for c in classes]))
    n_keys = len(bp.body_pairs) if per_pair else 1
    if n == 0 or gp.size == 0:
        return Clearance(None, (), n, 0)
    key = bp.gp_body_pair[gp] if per_pair else np.zeros(gp.size, dtype=int)
    best = [float(below)] * n_keys
    where: list[tuple[int, int] | None] = [None] * n_keys
    stop = float(stop_at)
    Rb = cm.body_rotations(q)
    state = _Search(cm, q, Rb, best, where, stop)
    n_gp = gp.size
    ga, gb = bp.gp_groups[gp, 0], bp.gp_groups[gp, 1]
    rsum = bp.group_radius[ga] + bp.group_radius[gb]
    ssum = rsum + np.linalg.norm(bp.group_axis[ga], axis=1) + np.linalg.norm(bp.group_axis[gb], axis=1)
    for b0 in range(0, n, _BLOCK):  # blocks of configurations, each searched against the minima so far
        limit = np.array([b if b > stop else -np.inf for b in best])
        if not per_pair and limit[0] == -np.inf:
            break  # the minimum has reached stop_at
        rows = np.arange(b0, min(n, b0 + _BLOCK))
        # level 1: the groups' capsules (after their spheres) -> (configurations, group pairs)
        gw, gx = to_world(Rb[rows], bp.group_body, bp.group_centre, bp.group_axis)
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
        sp = cm.pairs[p]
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
        n, k = q.shape[0], cm.bounds.centre.shape[0]
        self.centre, self.axis = np.empty((n, k, 3)), np.empty((n, k, 3))
        self.ready = np.zeros(n, dtype=bool)  # the shapes' world capsules are computed lazily per configuration
        self.current = -1
        self.calls = 0

    def expand(self, cfg: IntArray, gp: IntArray, key: IntArray, lb1: Array) -> None:
        cm, best, stop = self.cm, self.best, self.stop
        bp = cm.bounds
        limit = np.array([b if b > stop else -np.inf for b in best])
        keep = lb1 < limit[key]
        cfg, gp, key = cfg[keep], gp[keep], key[keep]
        if cfg.size == 0:
            return
        start, end = bp.gp_start[gp], bp.gp_start[gp + 1]
        counts = end - start
        rep = np.repeat(np.arange(cfg.size), counts)
        offset = np.arange(rep.size) - np.repeat(np.cumsum(counts) - counts, counts)
        pair = bp.gp_members[start[rep] + offset]
        cfg_p, key_p = cfg[rep], key[rep]
        new = np.unique(cfg)
        new = new[~self.ready[new]]
        if new.size:
            self.centre[new], self.axis[new] = to_world(self.Rb[new], bp.body_of_shape, bp.centre, bp.axis)
            self.ready[new] = True
        sa, sb = bp.pair_a[pair], bp.pair_b[pair]
        pa, pb = self.centre[cfg_p, sa], self.centre[cfg_p, sb]
        xa, xb = self.axis[cfg_p, sa], self.axis[cfg_p, sb]
        lb2 = segment_distance(pa - xa, pa + xa, pb - xb, pb + xb) - (bp.cap_radius[sa] + bp.cap_radius[sb])
        keep = lb2 < limit[key_p]
        lb2, cfg_p, key_p, pair = lb2[keep], cfg_p[keep], key_p[keep], pair[keep]
        order = np.argsort(lb2, kind="stable")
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
                cm.place(self.q[c])
                self.current = c
            d = cm.pair_distance(p)
            self.calls += 1
            if d < b:
                best[kk] = d
                self.where[kk] = (c, p)
