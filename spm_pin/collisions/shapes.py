"""The collision shapes of a design's URDF: which body each belongs to and which pairs are measured.

Which pairs are measured (docs/model.md, 'The clearance model'): every pair of shapes on two bodies that do
not touch by construction, in three classes, ``"legs"`` (bodies of different legs), ``"platform"`` (the
platform and the proximal bodies) and ``"base"`` (the base and the distal links and the platform). Excluded:
two shapes of one body; the bodies adjacent along a leg (base - proximal body, proximal body - distal link,
distal link - platform, for every leg: the stubs of legs 2 and 3 are welded to the platform and carry no
geometry); and in a coaxial SPM the proximal arcs of different legs, which meet on the common actuated axis at
R u by construction (their carriages are measured).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
from numpy.typing import NDArray

__all__ = ["PAIR_CLASSES", "Shape", "ShapePair"]

Array = NDArray[np.float64]

#: the classes of measured pairs: bodies of different legs, the platform and the proximal bodies, the base and
#: the distal links and the platform
PAIR_CLASSES: tuple[str, ...] = ("legs", "platform", "base")

#: body slots of the broad phase: base, proximal bodies 1-3, distal links 1-3, platform
N_BODIES = 8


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


def classify(link: str) -> tuple[str, int | None]:
    """(kind, leg) of a link of the URDF (see :class:`Shape`)."""
    if link in ("base", "platform"):
        return link, None
    if link.startswith("leg") and "_" in link:
        leg, part = link[3:].split("_", 1)
        kind = {"slider": "proximal", "proximal": "proximal", "distal": "distal", "stub": "stub"}.get(part)
        if kind is not None and leg in ("1", "2", "3"):
            return kind, int(leg) - 1
    raise ValueError(f"unexpected link {link!r} in the collision geometry")


def pair_class(a: Shape, b: Shape, coaxial: bool) -> str | None:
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


def body_slot(s: Shape) -> int:
    """The broad phase's body of a shape (0 .. ``N_BODIES`` - 1, see ``N_BODIES``), -1 for a stub."""
    if s.kind == "base":
        return 0
    if s.kind == "platform":
        return 7
    if s.kind == "stub":
        return -1
    assert s.leg is not None
    return (1 if s.kind == "proximal" else 4) + s.leg


def shape_of(geometry: Any) -> tuple[str, tuple[float, ...]] | None:
    """(type, sizes) of a coal primitive as the URDF gives them (:class:`spm_pin.mjcf.Shape`), ``None`` for
    other types."""
    if isinstance(geometry, coal.Box):
        return "box", tuple(float(2.0 * h) for h in geometry.halfSide)
    if isinstance(geometry, coal.Cylinder):
        return "cylinder", (float(geometry.radius), float(2.0 * geometry.halfLength))
    return None
