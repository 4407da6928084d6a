"""The host robots of example-robot-data (UR arms, Panda): catalogue, installed files, URDF cut at the mount.

Joint values [rad], effort limits [N m]; a host's vectors are (nq,) = (nv,), in the order of its joints
(revolute joints only). Mesh file names of a loaded host are absolute ``file://`` URIs of the installed
example-robot-data.
"""

from __future__ import annotations

import functools
import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import ConfigError, SpmError

__all__ = ["HostRobot", "HOSTS", "robots_dir", "Host", "load_host"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HostRobot:
    """A host robot of example-robot-data.

    Attributes:
        name: its name in ``[mount] robot``.
        urdf: the URDF file, relative to the package's ``robots`` folder.
        frame: the default mount frame (the flange).
        home_deg: the default host configuration [deg] (the flange pointing down).
    """

    name: str
    urdf: str
    frame: str
    home_deg: tuple[float, ...]


_UR_HOME = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)
_UR = {
    "ur3": "ur3_robot",  # the package's ur3.urdf is an empty robot
    "ur3_joint_limited": "ur3_joint_limited_robot",
    "ur3_gripper": "ur3_gripper",
    "ur5": "ur5_robot",
    "ur5_joint_limited": "ur5_joint_limited_robot",
    "ur5_gripper": "ur5_gripper",
    "ur10": "ur10_robot",
    "ur10_joint_limited": "ur10_joint_limited_robot",
}

#: the supported host robots, by name
HOSTS: dict[str, HostRobot] = {
    **{k: HostRobot(k, f"ur_description/urdf/{f}.urdf", "tool0", _UR_HOME) for k, f in _UR.items()},
    "panda": HostRobot(
        "panda", "panda_description/urdf/panda.urdf", "panda_link8", (0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0)
    ),
}


@functools.cache
def robots_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (found in the distribution's file list).

    Raises:
        SpmError: example-robot-data is not installed or ships no robots.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise SpmError("the host robots need example-robot-data: pip install example-robot-data") from None
    marker = "example-robot-data/robots/"
    for f in dist.files or ():
        s = f.as_posix()
        if marker in s:
            root = Path(str(dist.locate_file(s[: s.index(marker) + len(marker) - 1])))
            if root.is_dir():
                return root.resolve()
    raise SpmError(f"example-robot-data {dist.version} has no robots folder")


def _file_uri(uri: str) -> str:
    """``package://example-robot-data/...`` -> an absolute ``file://`` URI of the installed file."""
    prefix = "package://example-robot-data/"
    return (robots_dir().parent / uri[len(prefix) :]).as_uri() if uri.startswith(prefix) else uri


@dataclass(frozen=True)
class Host:
    """A host robot's URDF cut at the mount link, and its Pinocchio model.

    Attributes:
        robot: the registry entry.
        path: the URDF file.
        link: the mount link (the frame given, or the child link of the joint given).
        removed: the links beyond the mount link, removed: the SPM replaces the host's tool (e.g. the Panda
            hand when mounted on ``panda_link8``).
        urdf: the cut URDF (mesh file names as absolute ``file://`` URIs, no transmissions or gazebo tags).
        model: its Pinocchio model (revolute joints only).
        frame_id: id of the mount link's BODY frame in ``model``.
        joints: the host's joint names, in the order of q.
        effort: (nv,) effort limits [N m] of the URDF.
    """

    robot: HostRobot
    path: Path
    link: str
    removed: tuple[str, ...]
    urdf: str
    model: pin.Model
    frame_id: int
    joints: tuple[str, ...]
    effort: Array


def _host_robot(name: str) -> HostRobot:
    if name not in HOSTS:
        raise ConfigError("mount.robot", f"unknown host robot {name!r}; valid robots: {', '.join(HOSTS)}")
    return HOSTS[name]


@functools.lru_cache(maxsize=32)
def load_host(robot: str, frame: str | None = None) -> Host:
    """Load host ``robot`` cut at ``frame`` (a link or a joint of its URDF; default the robot's flange).

    Raises:
        ConfigError: unknown robot (``mount.robot``), unknown frame or a frame that leaves non-revolute joints
            (``mount.frame``).
    """
    entry = _host_robot(robot)
    path = robots_dir() / entry.urdf
    root = ET.parse(path).getroot()
    links = [el.get("name", "") for el in root.findall("link")]
    child = {j.get("name", ""): j.find("child").get("link", "") for j in root.findall("joint")}  # type: ignore[union-attr]
    parent = {j.find("child").get("link", ""): j.find("parent").get("link", "") for j in root.findall("joint")}  # type: ignore[union-attr]
    name = entry.frame if frame is None else frame
    if name not in links and name not in child:
        chain, at = [entry.frame], entry.frame
        while at in parent and len(chain) < 6:
            at = parent[at]
            chain.append(at)
        raise ConfigError(
            "mount.frame",
            f"unknown frame {name!r} of {robot}; valid frames include {', '.join(chain)} (a link or joint)",
        )
    link = name if name in links else child[name]
    removed: list[str] = []
    stack = [link]
    while stack:
        at = stack.pop()
        below = [c for c, p in parent.items() if p == at]
        removed += below
        stack += below
    for el in list(root):
        gone = el.tag == "link" and el.get("name") in removed
        gone |= el.tag == "joint" and child.get(el.get("name", "")) in removed
        if gone or el.tag in ("transmission", "gazebo"):
            root.remove(el)
    for el in root.iter():
        if "filename" in el.attrib:
            el.set("filename", _file_uri(el.attrib["filename"]))
    moving = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    odd = [f"{j.get('name')} ({j.get('type')})" for j in moving if j.get("type") != "revolute"]
    if odd:
        raise ConfigError("mount.frame", f"{name!r} leaves non-revolute joints of {robot}: {', '.join(odd)}")
    text = ET.tostring(root, encoding="unicode")
    model = pin.buildModelFromXML(text)
    return Host(
        entry,
        path,
        link,
        tuple(removed),
        text,
        model,
        int(model.getFrameId(link, pin.FrameType.BODY)),
        tuple(model.names[1:]),
        np.asarray(model.effortLimit, dtype=float).copy(),
    )
