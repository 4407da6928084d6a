"""Explicit component algebra of stacked 3-vectors, for the evaluation's fused kernels.

A vector field is a tuple (x, y, z) of equal-shape arrays (e.g. (n, 3 legs) each): one numpy operation per
component instead of ``np.cross`` / ``einsum`` on small trailing axes, whose per-call overhead dominates at
the sizes of one design (a few hundred samples; docs/performance.md, 'Where the time goes').
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Vec", "split", "join", "cross", "cross3", "dot", "scale", "add", "sub"]

Array = NDArray[Any]
#: a stacked 3-vector as its three components, each of the same shape
Vec = tuple[Array, Array, Array]


def split(a: Array) -> Vec:
    """The components of an array (..., 3): three views of shape (...)."""
    return a[..., 0], a[..., 1], a[..., 2]


def join(v: Vec) -> Array:
    """The array (..., 3) of a component tuple."""
    return np.stack(v, axis=-1)


def cross(a: Vec, b: Vec) -> Vec:
    """a x b, component by component (the same products and differences as ``np.cross``)."""
    ax, ay, az = a
    bx, by, bz = b
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def cross3(a: Array, b: Array) -> Array:
    """``np.cross(a, b)`` of arrays (..., 3) that broadcast, with the same arithmetic (so the same bits) and
    without its axis handling, which costs more than the products at a few hundred vectors."""
    return join(cross(split(np.asarray(a)), split(np.asarray(b))))


def dot(a: Vec, b: Vec) -> Array:
    """a . b = a_x b_x + a_y b_y + a_z b_z."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def scale(s: Array | float, a: Vec) -> Vec:
    """s a for a scalar field s broadcasting against the components."""
    return s * a[0], s * a[1], s * a[2]


def add(a: Vec, b: Vec) -> Vec:
    """a + b."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def sub(a: Vec, b: Vec) -> Vec:
    """a - b."""
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]
