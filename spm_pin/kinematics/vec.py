"""Explicit component algebra of stacked 3-vectors and symmetric 3 x 3 matrices, for the fused kernels.

A vector field is a tuple (x, y, z) of equal-shape arrays (e.g. (n, 3 legs) each): one numpy operation per
component instead of ``np.cross`` / ``einsum`` on small trailing axes, whose per-call overhead dominates at
the sizes of one design (a few hundred samples; docs/performance.md, 'Where the time goes'). A symmetric
3 x 3 field is the tuple of its six upper entries (00, 01, 02, 11, 12, 22).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Vec",
    "Sym",
    "SYM_INDEX",
    "split",
    "join",
    "cross",
    "cross3",
    "dot",
    "scale",
    "add",
    "sub",
    "unit",
    "sym_inverse",
    "sym_apply",
]

Array = NDArray[Any]
#: a stacked 3-vector as its three components, each of the same shape
Vec = tuple[Array, Array, Array]
#: a stacked symmetric 3 x 3 matrix as its six upper entries (00, 01, 02, 11, 12, 22)
Sym = tuple[Array, Array, Array, Array, Array, Array]
#: the (row, column) of each entry of a :data:`Sym`
SYM_INDEX = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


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


def unit(a: Vec) -> Vec:
    """a / |a|, and a itself (zero) where |a| = 0."""
    n = np.sqrt(dot(a, a))
    n = np.where(n > 0.0, n, 1.0)
    return a[0] / n, a[1] / n, a[2] / n


def sym_inverse(S: Sym) -> tuple[Sym, Array]:
    """The inverse of a symmetric 3 x 3 field by its adjugate, and the determinant.

    Exact algebra, so as accurate as the matrix is conditioned: a caller with near-singular matrices checks
    the determinant (inf / nan where it is 0).
    """
    a, b, c, d, e, f = S
    A00, A01, A02 = d * f - e * e, c * e - b * f, b * e - c * d
    A11, A12, A22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A00 + b * A01 + c * A02
    with np.errstate(divide="ignore", invalid="ignore"):
        return (A00 / det, A01 / det, A02 / det, A11 / det, A12 / det, A22 / det), det


def sym_apply(S: Sym, v: Vec) -> Vec:
    """S v for a symmetric 3 x 3 field S and a vector field v."""
    a, b, c, d, e, f = S
    x, y, z = v
    return a * x + b * y + c * z, b * x + d * y + e * z, c * x + e * y + f * z
