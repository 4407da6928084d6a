"""The URDF template's primitives per body, in the bodies' link frames (urdf_templates/spm.urdf.xacro).

Lengths in metres, angles in radians. The link frames are those of the URDF (docs/conventions.md, 'The
kinematic tree and the loop cut'): the base frame for ``base``; for a leg's proximal body and distal link, the
leg's coordinates carried by its joints, where the links are arcs of radius R in the y-z plane at polar angles
from +z; for ``platform``, the platform frame (its centre at R cos(beta) on its z axis). The stubs carry no
geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..kinematics import ETA
from ..kinematics.legs import proximal_link
from .frames import rpy_rotation

__all__ = ["MATERIALS", "Shape", "TemplateGeometry", "body_shapes"]

Array = NDArray[Any]

#: the template's materials: name -> rgba (urdf_templates/spm.urdf.xacro, 'materials')
MATERIALS: dict[str, tuple[float, float, float, float]] = {
    "base_grey": (0.55, 0.55, 0.58, 1.0),
    "platform_gold": (0.85, 0.65, 0.13, 1.0),
    "platform_mark": (0.25, 0.18, 0.05, 1.0),
    "leg1_link": (0.85, 0.22, 0.20, 1.0),
    "leg1_carriage": (0.50, 0.10, 0.10, 1.0),
    "leg2_link": (0.20, 0.72, 0.30, 1.0),
    "leg2_carriage": (0.08, 0.40, 0.15, 1.0),
    "leg3_link": (0.22, 0.38, 0.88, 1.0),
    "leg3_carriage": (0.10, 0.18, 0.50, 1.0),
}

# the template's fixed drawing options (urdf_templates/spm.urdf.xacro, 'model options')
_N_DISTAL, _N_PROXIMAL, _N_GUIDE = 12, 8, 36
_PLATFORM_THICKNESS = 0.006


@dataclass(frozen=True)
class Shape:
    """A primitive in its body's link frame, as the URDF gives it.

    kind: ``"box"`` or ``"cylinder"``; size: a box's full extents (x, y, z) [m], a cylinder's (radius, length
    along its z) [m]; pos: its centre (3,) [m]; R: its frame's rotation (3, 3); material: a key of
    :data:`MATERIALS`.
    """

    kind: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    R: Array
    material: str


def _box(size: Sequence[float], pos: Sequence[float], R: Array, material: str) -> Shape:
    return Shape("box", tuple(float(s) for s in size), (float(pos[0]), float(pos[1]), float(pos[2])), R, material)


def _cylinder(radius: float, length: float, pos: Sequence[float], R: Array, material: str) -> Shape:
    return Shape("cylinder", (float(radius), float(length)), (float(pos[0]), float(pos[1]), float(pos[2])), R, material)


@dataclass(frozen=True)
class TemplateGeometry:
    """The template's derived values (urdf_templates/spm.urdf.xacro, 'derived values').

    R: the links' radius [m]; side: their square section's side a [m]; pol_u, pol_v, pol_w: the polar angles
    [rad] from +z of u, v0 and w_ref in the leg's y-z plane; z_guide, r_guide: height and radius of the
    coaxial guide circle [m]; z_floor: height of the base's floor [m]; z_plat, r_plat: height of the
    platform's centre and radius of its joint circle [m].
    """

    R: float
    side: float
    pol_u: float
    pol_v: float
    pol_w: float
    z_guide: float
    r_guide: float
    z_floor: float
    z_plat: float
    r_plat: float

    @classmethod
    def of(cls, design: Design) -> TemplateGeometry:
        g, a1, a2, b, R = design.gamma, design.alpha1, design.alpha2, design.beta, design.R
        return cls(
            R=R,
            side=design.a,
            pol_u=math.pi - g,
            pol_v=math.pi - g - a1,
            pol_w=math.pi - g - a1 - a2,
            z_guide=-R * math.cos(a1),
            r_guide=R * math.sin(a1),
            z_floor=-1.35 * R,
            z_plat=R * math.cos(b),
            r_plat=R * math.sin(b),
        )


def _arc_boxes(geo: TemplateGeometry, p0: float, p1: float, n: int, material: str) -> list[Shape]:
    """A curved link of square section on radius R in the link's y-z plane, polar angle p0 to p1, n boxes."""
    out = []
    for k in range(n):
        p = p0 + (k + 0.5) * (p1 - p0) / n
        out.append(
            _box(
                (geo.side, geo.R * abs(p1 - p0) / n + geo.side / 2.0, geo.side),
                (0.0, geo.R * math.sin(p), geo.R * math.cos(p)),
                rpy_rotation(math.pi / 2.0, p - math.pi / 2.0, math.pi / 2.0),
                material,
            )
        )
    return out


def _coaxial_base(geo: TemplateGeometry) -> list[Shape]:
    """The post, the floor disc, the circular guide and its three columns."""
    side, R = geo.side, geo.R
    eye = np.eye(3)
    shapes = [
        _cylinder(side, -R - geo.z_floor, (0.0, 0.0, (geo.z_floor - R) / 2.0), eye, "base_grey"),  # post
        _cylinder(geo.r_guide + 2.0 * side, side / 2.0, (0.0, 0.0, geo.z_floor - side / 4.0), eye, "base_grey"),
    ]
    for k in range(_N_GUIDE):  # the circular guide
        t = 2.0 * math.pi * (k + 0.5) / _N_GUIDE
        shapes.append(
            _box(
                (side, 2.0 * math.pi * geo.r_guide / _N_GUIDE + side / 2.0, side),
                (geo.r_guide * math.cos(t), geo.r_guide * math.sin(t), geo.z_guide),
                rpy_rotation(0.0, 0.0, t),
                "base_grey",
            )
        )
    for t in (math.pi / 6.0, 5.0 * math.pi / 6.0, 3.0 * math.pi / 2.0):  # its columns
        shapes.append(
            _cylinder(
                side / 2.0,
                geo.z_guide - geo.z_floor,
                (geo.r_guide * math.cos(t), geo.r_guide * math.sin(t), (geo.z_floor + geo.z_guide) / 2.0),
                eye,
                "base_grey",
            )
        )
    return shapes


def _general_base(geo: TemplateGeometry) -> list[Shape]:
    """The three motors on their axes u_i, outside the links' sphere, and the base disc."""
    side, R = geo.side, geo.R
    shapes = []
    r_m = R + 2.5 * side
    for eta in ETA:
        shapes.append(
            _cylinder(
                1.5 * side,
                3.0 * side,
                (
                    -math.sin(eta) * r_m * math.sin(geo.pol_u),
                    math.cos(eta) * r_m * math.sin(geo.pol_u),
                    r_m * math.cos(geo.pol_u),
                ),
                rpy_rotation(-geo.pol_u, 0.0, float(eta)),
                "base_grey",
            )
        )
    z_base = (R + 4.0 * side) * math.cos(geo.pol_u) - side
    shapes.append(
        _cylinder(
            (R + 4.0 * side) * math.sin(geo.pol_u) + 2.0 * side, side / 2.0, (0.0, 0.0, z_base), np.eye(3), "base_grey"
        )
    )
    return shapes


def _proximal_shapes(design: Design, geo: TemplateGeometry, leg: int) -> list[Shape]:
    """The proximal arc from u to v0, with its carriage on the guide when coaxial."""
    shapes = []
    if design.is_coaxial:
        shapes.append(
            _box(
                (3.0 * geo.side, 2.5 * geo.side, 2.5 * geo.side),
                (0.0, geo.r_guide, geo.z_guide),
                np.eye(3),
                f"leg{leg}_carriage",
            )
        )
    return shapes + _arc_boxes(geo, geo.pol_u, geo.pol_v, _N_PROXIMAL, f"leg{leg}_link")


def _platform_shapes(geo: TemplateGeometry) -> list[Shape]:
    """The triangle through the joint circle, the centre disc and the mark along the platform's x axis."""
    side, r, z, t = geo.side, geo.r_plat, geo.z_plat, _PLATFORM_THICKNESS
    shapes = [
        _box(
            (side, r * math.sqrt(3.0) + side, side),
            (r / 2.0 * math.cos(m), r / 2.0 * math.sin(m), z),
            rpy_rotation(0, 0, m),
            "platform_gold",
        )
        for m in (5.0 * math.pi / 6.0, 3.0 * math.pi / 2.0, math.pi / 6.0)
    ]
    shapes.append(_cylinder(r / 2.0, t, (0.0, 0.0, z), np.eye(3), "platform_gold"))
    shapes.append(
        _box((r / 2.0, side / 2.0, side / 2.0), (r / 4.0, 0.0, z + t / 2.0 + side / 4.0), np.eye(3), "platform_mark")
    )
    return shapes


def body_shapes(design: Design) -> dict[str, list[Shape]]:
    """The template's primitives of every body, in its link frame: keys in the MJCF's depth-first order,
    ``base``, then per leg i ``leg{i}_<proximal_link>``, ``leg{i}_distal`` and ``platform`` (leg 1) or
    ``leg{i}_stub`` (legs 2, 3, whose lists are empty)."""
    geo = TemplateGeometry.of(design)
    prox = proximal_link(design)
    out: dict[str, list[Shape]] = {"base": _coaxial_base(geo) if design.is_coaxial else _general_base(geo)}
    for leg in (1, 2, 3):
        out[f"leg{leg}_{prox}"] = _proximal_shapes(design, geo, leg)
        out[f"leg{leg}_distal"] = _arc_boxes(geo, geo.pol_v, geo.pol_w, _N_DISTAL, f"leg{leg}_link")
        out["platform" if leg == 1 else f"leg{leg}_stub"] = _platform_shapes(geo) if leg == 1 else []
    return out
