"""Design -> MJCF text: the closed-loop SPM for MuJoCo (and for Pinocchio's MJCF parser).

The same bodies, body frames, inertials and primitive geometry as the URDF of
``urdf_templates/spm.urdf.xacro`` (docs/conventions.md, 'The kinematic tree and the loop cut', 'Body frames'),
with the two loops closed again:

- one root body ``base`` (fixed, no joint) under ``<worldbody>`` carries the three leg chains
  ``leg{i}_P -> leg{i}_distal -> platform`` (leg 1) or ``leg{i}_stub`` (legs 2, 3), P = ``slider`` (coaxial)
  or ``proximal`` (general): Pinocchio's MJCF parser reads only the first body under ``<worldbody>``;
- hinge joints ``leg{i}_theta``, ``leg{i}_psi``, ``leg{i}_xi`` with the URDF's axes, all through O;
- the sites ``closure{i}_stub`` (on ``leg{i}_stub``) and ``closure{i}_platform`` (on ``platform``), i = 2, 3,
  at the URDF's closure frames (they coincide, position and orientation, when the loop is closed);
- the loops closed by two site-based ``connect`` equalities per cut leg, ``closure{i}_x`` and
  ``closure{i}_z``, between the sites ``closure{i}_stub_x``, ``closure{i}_stub_z`` at R e_x, R e_z of the
  stub frame and ``closure{i}_platform_x``, ``closure{i}_platform_z`` at R Rz(eta_i) e_x, R e_z of the
  platform frame;
- a ``motor`` actuator ``leg{i}_motor`` (gear 1: the control is the torque in N m) on each input joint
  ``leg{i}_theta``;
- gravity 9.81 m/s^2 along -z; no contacts (every geom has contype = conaffinity = 0);
- the bodies at the assembled configuration, the keyframe ``home`` with the holding torques
  (:mod:`spm_pin.mjcf.assembly`).

**The closure.** A stub is welded to the platform; as all joint axes pass through O, both only rotate about
O, and two points of the stub off one line through O fix its rotation: each ``connect`` has 3 rows of rank 2
(the radial row is implied), the four together the rank 6 of the two welds of ``SpmModel`` (CONTACT_6D, 12
rows of rank 6). Two ``connect`` points on the w_i axis (the ``leg{i}_xi`` axis) would not do: they pin only
the stub's w_i and leave its spin about w_i free, a degree of freedom of negligible inertia (the stub's 1e-10
kg m^2). A ``weld`` is well posed in principle, but MuJoCo regularizes its rotation rows by the bodies'
rotational inverse weights (``body_invweight0``), about 3e9 1/(kg m^2) for a stub against 9 to 90 for the
other bodies: the rows become so soft that the stub spins about the platform axis during a motion (the
weld's translation rows, at the platform centre R cos(beta) p, cannot stop that spin, and vanish for
beta = 90 deg). The ``connect`` rows see only the translational inverse weights at the bodies' centres of
mass (the stub's is at O, weight 0) and are as stiff as ``solref`` says.

**Solver settings** (:data:`TIMESTEP`, :data:`INTEGRATOR`, :data:`SOLREF`, :data:`SOLIMP`;
docs/validation.md, 'MuJoCo'): RK4 at 0.5 ms, the constraints stiff (time constant 2 ms = 4 time steps,
critically damped, impedance 0.9999).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import __version__
from ..atomic import atomic_write_text
from ..design import Design
from ..errors import AssemblyError, ConfigError
from ..kinematics import ETA, LegGeometry, require_assembly
from ..kinematics.legs import proximal_link
from .assembly import GRAVITY, assembly_joint_angles, holding_torques
from .frames import quaternion, rotation
from .inertials import Inertial, body_inertials
from .shapes import MATERIALS, Shape, TemplateGeometry, body_shapes

__all__ = ["TIMESTEP", "INTEGRATOR", "SOLREF", "SOLIMP", "JOINTS", "mjcf_string", "export_mjcf"]

Array = NDArray[Any]

#: MuJoCo's time step [s] and integrator, written in ``<option>``
TIMESTEP: float = 5e-4
INTEGRATOR: str = "RK4"
#: solref of the closures: (time constant [s], damping ratio)
SOLREF: tuple[float, float] = (2e-3, 1.0)
#: solimp of the closures: (dmin, dmax, width [m], midpoint, power)
SOLIMP: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: the hinge joints in qpos order (depth first: leg 1 theta, psi, xi, then legs 2 and 3)
JOINTS: tuple[str, ...] = tuple(f"leg{i}_{k}" for i in (1, 2, 3) for k in ("theta", "psi", "xi"))

_EX, _EZ = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)


def _num(x: float) -> str:
    """A float as text that round-trips exactly (-0.0 written as 0.0)."""
    return repr(float(x) + 0.0)


def _vec(xs: Sequence[float] | Array) -> str:
    return " ".join(_num(x) for x in np.asarray(xs, dtype=float).ravel())


def _geom(parent: ET.Element, shape: Shape) -> None:
    if shape.kind == "box":
        size = [s / 2.0 for s in shape.size]  # MJCF: half-extents
    else:
        size = [shape.size[0], shape.size[1] / 2.0]  # MJCF: radius, half-length
    if not all(math.isfinite(s) and s > 0.0 for s in size):  # cannot happen for a valid Design
        raise AssemblyError(f"a {shape.kind} of the geometry has a size {size} that is not > 0")
    attrs = {"type": shape.kind, "size": _vec(size), "pos": _vec(shape.pos), "material": shape.material}
    if not np.allclose(shape.R, np.eye(3), rtol=0.0, atol=0.0):
        attrs["quat"] = _vec(quaternion(shape.R))
    ET.SubElement(parent, "geom", attrs)


def _inertial(parent: ET.Element, inertial: Inertial) -> None:
    mass, com, tensor = inertial
    full = (tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2])
    ET.SubElement(parent, "inertial", {"pos": _vec(com), "mass": _num(mass), "fullinertia": _vec(full)})


def _site(parent: ET.Element, name: str, pos: Sequence[float] | Array, R: Array | None = None) -> None:
    attrs = {"name": name, "pos": _vec(pos)}
    if R is not None:
        attrs["quat"] = _vec(quaternion(R))
    ET.SubElement(parent, "site", attrs)


def _body(
    parent: ET.Element, name: str, R: Array, inertial: Inertial, joint: str, axis: Array, ref: float
) -> ET.Element:
    """A body at rotation R in its parent, its inertial and its hinge (axis (3,), ref [rad])."""
    body = ET.SubElement(parent, "body", {"name": name, "quat": _vec(quaternion(R))})
    _inertial(body, inertial)
    ET.SubElement(body, "joint", {"name": joint, "type": "hinge", "axis": _vec(axis), "ref": _num(ref)})
    return body


def _header(design: Design, orientation: Array) -> str:
    deg = design.degrees
    return (
        f" spm_pin {__version__}: {design.architecture} SPM, "
        + (f"gamma = {deg['gamma']:.6g} deg, " if "gamma" in deg else "")
        + f"alpha1 = {deg['alpha1']:.6g} deg, alpha2 = {deg['alpha2']:.6g} deg, beta = {deg['beta']:.6g} deg, "
        f"a = {design.a:.6g} m, R = {design.R:.6g} m; assembled at (phi, tilt, sigma) = "
        f"({', '.join(f'{x:.6g}' for x in np.degrees(orientation))}) deg; generated by spm_pin.mjcf, do not edit "
    )


def _preamble(root: ET.Element, geo: TemplateGeometry) -> None:
    """``<compiler>``, ``<option>``, ``<default>`` and the materials."""
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(
        root, "option", {"timestep": _num(TIMESTEP), "gravity": _vec((0.0, 0.0, -GRAVITY)), "integrator": INTEGRATOR}
    )
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", {"contype": "0", "conaffinity": "0", "group": "1"})
    ET.SubElement(default, "site", {"type": "sphere", "size": _num(geo.side / 2.0), "group": "2"})
    ET.SubElement(default, "equality", {"solref": _vec(SOLREF), "solimp": _vec(SOLIMP)})
    asset = ET.SubElement(root, "asset")
    for name, rgba in MATERIALS.items():
        ET.SubElement(asset, "material", {"name": name, "rgba": _vec(rgba)})


def _closure_sites(stub: ET.Element, platform: ET.Element, leg: int, geo: TemplateGeometry, R_eta: Array) -> None:
    """The closure frames of leg ``leg`` (2 or 3) and the points of its two ``connect`` equalities."""
    centre = np.array([0.0, 0.0, geo.z_plat])
    _site(stub, f"closure{leg}_stub", centre)
    _site(platform, f"closure{leg}_platform", centre, R_eta)
    for tag, point in (("x", np.array([geo.R, 0.0, 0.0])), ("z", np.array([0.0, 0.0, geo.R]))):
        _site(stub, f"closure{leg}_stub_{tag}", point)
        _site(platform, f"closure{leg}_platform_{tag}", R_eta @ point)


def _worldbody(root: ET.Element, design: Design, angles: Array, geo: TemplateGeometry) -> None:
    """The base and the three leg chains at the assembled joint angles (3 legs, 3 joints) [rad]."""
    legs = LegGeometry(design)
    inertials = body_inertials(design)
    shapes = body_shapes(design)
    prox = proximal_link(design)
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", {"name": "top", "pos": _vec((0.0, 0.0, 4.0 * geo.R)), "directional": "true"})
    base = ET.SubElement(world, "body", {"name": "base"})
    for shape in shapes["base"]:
        _geom(base, shape)
    platform: ET.Element | None = None
    for i in range(3):
        leg = i + 1
        th, psi, xi = (float(x) for x in angles[i])
        # each body at the assembled configuration: its joint's placement times Rot(axis, angle), ref = angle
        R_eta = rotation(_EZ, float(ETA[i]))
        R_p = R_eta @ rotation(legs.u_leg, th)
        body = _body(base, f"leg{leg}_{prox}", R_p, inertials["slider"], f"leg{leg}_theta", legs.u_leg, th)
        for shape in shapes[f"leg{leg}_{prox}"]:
            _geom(body, shape)
        R_d = rotation(legs.v0, psi)
        distal = _body(body, f"leg{leg}_distal", R_d, inertials["distal"], f"leg{leg}_psi", legs.v0, psi)
        for shape in shapes[f"leg{leg}_distal"]:
            _geom(distal, shape)
        name = "platform" if leg == 1 else f"leg{leg}_stub"
        R_e = rotation(_EX, legs.eps) @ rotation(legs.w_leg, xi)
        end = _body(distal, name, R_e, inertials[name if leg == 1 else "stub"], f"leg{leg}_xi", legs.w_leg, xi)
        for shape in shapes[name]:
            _geom(end, shape)
        if leg == 1:
            platform = end
            continue
        assert platform is not None
        _closure_sites(end, platform, leg, geo, R_eta)


def mjcf_string(design: Design, orientation: ArrayLike = (0.0, 0.0, 0.0)) -> str:
    """The MJCF of a design, assembled at ``orientation`` (phi, tilt, sigma) [rad] (default home, Q = I).

    Raises:
        AssemblyError: the design closes its legs at no orientation (the check of ``spm-pin urdf export``).
        UnreachableError: it does not close them at ``orientation``.
        ConfigError: an inertia tensor is not symmetric positive definite.
    """
    ori = np.asarray(orientation, dtype=float).reshape(3)
    if not np.all(np.isfinite(ori)):
        raise ConfigError("orientation", f"must be finite, got {ori.tolist()}")
    require_assembly(design)
    angles = assembly_joint_angles(design, ori)
    geo = TemplateGeometry.of(design)

    root = ET.Element("mujoco", {"model": "spm"})
    root.append(ET.Comment(_header(design, ori)))
    _preamble(root, geo)
    _worldbody(root, design, angles, geo)
    equality = ET.SubElement(root, "equality")
    for leg in (2, 3):
        for tag in "xz":
            names = {"site1": f"closure{leg}_stub_{tag}", "site2": f"closure{leg}_platform_{tag}"}
            ET.SubElement(equality, "connect", {"name": f"closure{leg}_{tag}", **names})
    actuator = ET.SubElement(root, "actuator")
    for leg in (1, 2, 3):
        ET.SubElement(actuator, "motor", {"name": f"leg{leg}_motor", "joint": f"leg{leg}_theta", "gear": "1"})
    keyframe = ET.SubElement(root, "keyframe")
    ET.SubElement(
        keyframe, "key", {"name": "home", "qpos": _vec(angles.ravel()), "ctrl": _vec(holding_torques(design, ori))}
    )
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def export_mjcf(design: Design, path: str | Path, orientation: ArrayLike = (0.0, 0.0, 0.0)) -> Path:
    """Write the MJCF of a design to ``path`` atomically (no partial file on error); returns the path."""
    text = mjcf_string(design, orientation)
    atomic_write_text(path, text)
    return Path(path)
