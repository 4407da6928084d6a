"""Design -> URDF text, by rendering ``urdf_templates/spm.urdf.xacro`` in-process with the xacro API.

The kinematic tree, link and joint names and frames are those of docs/conventions.md, 'The kinematic tree and
the loop cut' (the same as the programmatic Pinocchio model): 9 revolute joints ``leg{i}_theta``,
``leg{i}_psi``, ``leg{i}_xi`` (nq = nv = 9 in Pinocchio), links ``base``, ``leg{i}_slider`` (coaxial) or
``leg{i}_proximal`` (general),
``leg{i}_distal``, ``platform``, ``leg{2,3}_stub`` (negligible inertia, see :data:`STUB_MASS`), and the
loop-closure frames ``closure{i}_platform`` / ``closure{i}_stub`` (links without inertial on fixed joints
``closure{i}_platform_joint`` / ``closure{i}_stub_joint``).

Inertials are placed at each body's COM with the orientation of its body frame (docs/conventions.md, 'Body
frames') and the full inertia tensor about the COM in that frame (from
:func:`spm_pin.inertia.mass_properties`).

Rendering takes a few tens of milliseconds (see :func:`urdf_string`); the xacro module keeps global
state, so rendering is serialized with a lock.
"""

from __future__ import annotations

import functools
import importlib.resources
import threading
import xml.dom.minidom
from collections.abc import Mapping
from pathlib import Path

from . import __version__
from .atomic import atomic_write_text
from .design import Design
from .errors import AssemblyError
from .inertia import STUB_INERTIA, STUB_MASS, BodyInertia, checked_tensor, mass_properties

__all__ = [
    "TEMPLATE_PATH",
    "STUB_MASS",
    "STUB_INERTIA",
    "xacro_arguments",
    "urdf_from_arguments",
    "urdf_string",
    "export_urdf",
]

#: the xacro template: package data of ``spm_pin.urdf_templates`` (the top-level folder ``urdf_templates/``)
TEMPLATE_PATH: Path = Path(str(importlib.resources.files("spm_pin.urdf_templates").joinpath("spm.urdf.xacro")))


_LOCK = threading.Lock()
_TENSOR_KEYS = (("ixx", 0, 0), ("iyy", 1, 1), ("izz", 2, 2), ("ixy", 0, 1), ("ixz", 0, 2), ("iyz", 1, 2))


def _num(x: float) -> str:
    """A float as text that round-trips exactly."""
    return repr(float(x))


def _tensor_args(prefix: str, body: BodyInertia) -> dict[str, str]:
    inertia = checked_tensor(prefix, body.inertia)
    return {f"{prefix}_{key}": _num(inertia[r, c]) for key, r, c in _TENSOR_KEYS}


def xacro_arguments(design: Design) -> dict[str, str]:
    """The template's arguments for a design: geometry (degrees, metres) and mass properties (SI).

    Raises:
        ConfigError: an inertia tensor is not symmetric positive definite.
    """
    mp = mass_properties(design)
    deg = design.degrees
    args = {k: _num(deg[k]) for k in ("alpha1", "alpha2", "beta", "a", "R")}
    if not design.is_coaxial:
        args["architecture"] = design.architecture
        args["gamma"] = _num(deg["gamma"])
    for prefix, body in (("platform", mp.platform), ("distal", mp.distal), ("slider", mp.slider)):
        args[f"{prefix}_mass"] = _num(body.mass)
        for k, c in zip("xyz", body.com, strict=True):
            args[f"{prefix}_com_{k}"] = _num(c)
        args.update(_tensor_args(prefix, body))
    args["stub_mass"] = _num(STUB_MASS)
    args["stub_inertia"] = _num(STUB_INERTIA)
    return args


def urdf_from_arguments(arguments: Mapping[str, str], header: str | None = None) -> str:
    """Render the template with the given xacro arguments (missing ones take the template defaults).

    Raises:
        AssemblyError: xacro rejects the arguments (e.g. a check of the template fails).
    """
    import xacro  # deferred: importing xacro takes a while and most commands do not need it

    mappings = {str(k): str(v) for k, v in arguments.items()}
    with _LOCK:
        try:
            xacro.init_stacks(str(TEMPLATE_PATH))
            doc = xacro.parse(None, str(TEMPLATE_PATH))
            xacro.process_doc(doc, mappings=mappings)  # xacro adds the defaults to the dict it is given
        except xacro.XacroException as exc:
            raise AssemblyError(f"xacro could not render {TEMPLATE_PATH.name}: {exc}") from None
        except (ValueError, SyntaxError, NameError, TypeError) as exc:
            raise AssemblyError(f"xacro could not render {TEMPLATE_PATH.name}: {exc}") from None
    if header:
        doc.insertBefore(xml.dom.minidom.Comment(f" {header} "), doc.firstChild)
    return doc.toprettyxml(indent="  ")


def urdf_string(design: Design) -> str:
    """The URDF of a design, rendered in-process.

    Takes about 0.11 s (design ID-I, default segment counts; ~0.02 s with minimal geometry), nearly
    all of it xacro's macro expansion of the ~110 visual/collision primitives; ``pin.buildModelFromXML``
    of the result takes ~1.5 ms. The texts of the last 8 designs are kept (a study's results export and
    record each selected design: one rendering serves both).
    """
    return _urdf_text(design)


@functools.lru_cache(maxsize=8)
def _urdf_text(design: Design) -> str:
    deg = design.degrees
    header = (
        f"spm_pin {__version__}: {design.architecture} SPM, "
        + (f"gamma = {deg['gamma']:.6g} deg, " if "gamma" in deg else "")
        + f"alpha1 = {deg['alpha1']:.6g} deg, alpha2 = {deg['alpha2']:.6g} deg, "
        f"beta = {deg['beta']:.6g} deg, a = {design.a:.6g} m, R = {design.R:.6g} m; generated from "
        f"urdf_templates/{TEMPLATE_PATH.name}, do not edit"
    )
    return urdf_from_arguments(xacro_arguments(design), header=header)


def export_urdf(design: Design, path: str | Path) -> Path:
    """Write the URDF of a design to ``path`` atomically (no partial file on error); returns the path."""
    text = urdf_string(design)
    atomic_write_text(path, text)
    return Path(path)
