"""The SPM on its host as one model: the combined Pinocchio model (host + SPM tree) and the combined URDF.

The SPM's base is renamed :data:`SPM_BASE` and fixed to the host's mount link by :data:`MOUNT_JOINT` at the
placement of :class:`~spm_pin.mount.MountSettings`; nq = host nq + 9, the host's joints first.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pinocchio as pin

from .. import __version__
from ..design import Design
from ..errors import AssemblyError
from ..model import SpmModel
from ..urdf import urdf_string
from .settings import MountSettings

__all__ = ["SPM_BASE", "MOUNT_JOINT", "combined_model", "combined_urdf", "scene_urdf"]

#: the SPM's base link in the combined model and URDF (the SPM's own ``base``; a UR arm has a link ``base``)
SPM_BASE = "spm_base"

#: the fixed joint from the host's mount link to :data:`SPM_BASE` in the combined URDF
MOUNT_JOINT = "spm_mount"


def combined_model(design: Design, mount: MountSettings) -> pin.Model:
    """Host + SPM: ``pin.appendModel`` of the SPM tree (``SpmModel.build``, its frame ``base`` renamed
    :data:`SPM_BASE`) at the mount frame and pose; nq = host nq + 9, the host's joints first. The SPM's joint
    names are kept, so ``SpmModel(model, design)`` gives its loop closures on the combined model.

    Raises:
        AssemblyError: a name of the SPM is also a name of the host.
    """
    host = mount.host
    spm = SpmModel.build(design).model
    spm.frames[spm.getFrameId("base")].name = SPM_BASE
    try:
        return pin.appendModel(host.model, spm, host.frame_id, mount.placement)
    except (RuntimeError, ValueError) as exc:
        raise AssemblyError(f"cannot attach the SPM to {mount.robot}: {exc}") from None


def combined_urdf(design: Design, mount: MountSettings, host_geometry: str = "visual") -> str:
    """The URDF of the SPM on its host: the host's URDF cut at the mount link (its meshes as absolute
    ``file://`` URIs of the installed example-robot-data), the SPM's URDF with its ``base`` renamed
    :data:`SPM_BASE`, and the fixed joint :data:`MOUNT_JOINT` (xyz, rpy) from the mount link to it.

    ``host_geometry = "collision"`` draws the host with its collision meshes as visuals (grey; the UR10's are
    0.3 MB against 8.7 MB of visual meshes), for the light scenes of ``view`` and ``record``.

    Raises:
        AssemblyError: a link, joint or material name of the SPM is also one of the host.
    """
    host = mount.host
    root = ET.fromstring(host.urdf)
    if host_geometry == "collision":
        for link in root.findall("link"):
            for vis in link.findall("visual"):
                link.remove(vis)
            for col in link.findall("collision"):
                vis = ET.SubElement(link, "visual")
                vis.extend(list(col))
                ET.SubElement(ET.SubElement(vis, "material", name="spm_host_grey"), "color", rgba="0.72 0.73 0.75 1")
    spm = ET.fromstring(urdf_string(design))
    for el in spm.iter():
        for attr in ("name", "link"):
            if el.tag in ("link", "parent") and el.get(attr) == "base":
                el.set(attr, SPM_BASE)
    names = {(el.tag, el.get("name", "")) for el in root if el.tag in ("link", "joint", "material")}
    clash = sorted(n for t, n in ((el.tag, el.get("name", "")) for el in spm) if (t, n) in names)
    if clash or any(el.get("name") == MOUNT_JOINT for el in root):
        raise AssemblyError(f"the SPM's names {clash or [MOUNT_JOINT]} are also names of {mount.robot}")
    root.set("name", f"{mount.robot}_spm")
    root.extend(list(spm))
    joint = ET.SubElement(root, "joint", name=MOUNT_JOINT, type="fixed")
    rpy, xyz = " ".join(repr(float(x)) for x in mount.rpy), " ".join(repr(float(x)) for x in mount.xyz)
    ET.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
    ET.SubElement(joint, "parent", link=host.link)
    ET.SubElement(joint, "child", link=SPM_BASE)
    ET.indent(root)
    d = design.degrees
    header = (
        f"spm_pin {__version__}: {design.architecture} SPM (alpha1, alpha2, beta) = ({d['alpha1']:.6g}, "
        f"{d['alpha2']:.6g}, {d['beta']:.6g}) deg, a = {design.a:.6g} m, R = {design.R:.6g} m, on {mount.robot} "
        f"({host.path.name} of example-robot-data) at {host.link}; mesh paths are this machine's; do not edit"
    )
    return f'<?xml version="1.0"?>\n<!-- {header} -->\n{ET.tostring(root, encoding="unicode")}\n'


def scene_urdf(design: Design, mount: MountSettings) -> tuple[str, dict[str, float]]:
    """The combined URDF for a scene (host drawn with its collision meshes) and the host's nominal joint
    values [rad] by name (for ``spm_pin.viz.load_visual_model``)."""
    return combined_urdf(design, mount, "collision"), dict(zip(mount.host.joints, mount.nominal.tolist(), strict=True))
