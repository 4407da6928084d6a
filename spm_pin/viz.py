"""3D views of a design in meshcat, through Pinocchio's ``MeshcatVisualizer``, and self-contained recordings.

The scene is built from the very URDF that ``spm-pin urdf export`` writes (:func:`spm_pin.urdf.urdf_string`):
``pin.buildModelFromXML`` for the tree and ``pin.buildGeomFromUrdfString(..., VISUAL)`` for the primitives
(base and circular guide, sliding units, curved links as chains of boxes, platform) with the URDF's
per-leg material colours. Optionally the joint axes u_i, v_i, w_i (thin cylinders through O) and the
base frame at O are drawn.

Scene layout (meshcat paths, all under ``/meshcat/spm``):

- ``visuals/<joint>/<geometry>``: every visual geometry object of the URDF, grouped under a node per
  Pinocchio joint (``universe`` for the base). A geometry node holds its constant placement relative to
  its joint; the joint node holds the joint's world placement ``data.oMi``. So a frame of motion moves only
  the 10 joint nodes, not every primitive, which keeps an animation small (a Pinocchio
  ``MeshcatVisualizer`` with default naming would key every geometry at every frame).
- ``axes/<joint>/axis``: the joint axes (u_i on ``leg{i}_theta``, v_i on ``leg{i}_psi``, w_i on
  ``leg{i}_xi``), expressed in their joint frames and moved with them.
- ``frame_O``: the base frame at the centre of rotation O (x red, y green, z blue).

Recordings (:func:`record_design`) use an in-process :class:`SceneRecorder` in place of a meshcat server:
it keeps the scene tree exactly as meshcat's zmq server does and writes the same static HTML as
``meshcat.Visualizer.static_html()`` (meshcat's JavaScript inlined, the scene as base64 ``data:`` URIs),
so no server process, port or network is needed. A live view (:func:`meshcat_server`) starts meshcat's
server subprocess and ends it explicitly.

Units: lengths in metres, angles in radians, times in seconds, frame rates in frames per second.
"""

from __future__ import annotations

import base64
import contextlib
import html
import math
import os
import re
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import meshcat.servers.zmqserver as _mc_server
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer

from .design import Design
from .errors import SpmError
from .model import ClosureResidual, closure_residual

__all__ = [
    "ROOT",
    "SceneRecorder",
    "VisualModel",
    "ClosedLoop",
    "ClosureResidual",
    "SpmVisualizer",
    "SpmScene",
    "MotionFrames",
    "RecordResult",
    "load_visual_model",
    "build_scene",
    "motion_frames",
    "SCENARIOS",
    "scenario_motion",
    "make_animation",
    "recording_html",
    "record_design",
    "write_index_html",
    "external_urls",
    "meshcat_server",
    "stop_server",
    "play_loop",
]

Array = NDArray[np.float64]

#: name of the scene's root node under ``/meshcat``
ROOT = "spm"
#: the visual geometry group (Pinocchio's ``viewerVisualGroupName``)
VISUALS = f"{ROOT}/visuals"
#: the joint-axis group
AXES = f"{ROOT}/axes"
#: the base frame at O
FRAME_O = f"{ROOT}/frame_O"
#: the name Pinocchio gives the root joint
UNIVERSE = "universe"


# ---------------------------------------------------------------------------------------------- recorder
def _create_command(data: bytes) -> str:
    """One drawing command of meshcat's static HTML (as its zmq server writes it)."""
    return (
        '\nfetch("data:application/octet-binary;base64,{}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n    "
    ).format(base64.b64encode(data).decode("utf-8"))


_STATIC_HTML = """
<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>{title}</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class SceneRecorder:
    """An in-process stand-in for meshcat's zmq server window (``meshcat.visualizer.ViewerWindow``).

    Use as ``meshcat.Visualizer(window=SceneRecorder())``. Every command is lowered and packed exactly as
    ``ViewerWindow.send`` does and stored in a scene tree exactly as meshcat's server stores it;
    :meth:`get_scene` (and so ``Visualizer.static_html()``) returns the server's static HTML. The
    lowered commands are kept in :attr:`commands` for inspection (tests).
    """

    server_proc = None
    web_url = ""
    zmq_url = ""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ``SetProperty``, ...)."""
        cmd = command.lower()
        self.commands.append(cmd)
        data = umsgpack.packb(cmd)
        kind = cmd["type"]
        path = [p for p in cmd["path"].split("/") if p]
        if kind == "set_transform":
            find_node(self.tree, path).transform = data
        elif kind == "set_object":
            node = find_node(self.tree, path)
            node.object = data
            node.properties = []
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(data)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = data
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()

    def get_scene(self, title: str = "MeshCat") -> str:
        """The static, self-contained HTML of the scene (meshcat's JavaScript inlined)."""
        commands = []
        for node in walk(self.tree):
            if node.object is not None:
                commands.append(_create_command(node.object))
            for p in node.properties:
                commands.append(_create_command(p))
            if node.transform is not None:
                commands.append(_create_command(node.transform))
            if node.animation is not None:
                commands.append(_create_command(node.animation))
        js = (Path(_mc_server.VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
        return _STATIC_HTML.format(title=html.escape(title), mainminjs=js, commands="".join(commands))

    def connect_zmq(self) -> None:  # ViewerWindow API, nothing to connect
        """No-op (ViewerWindow API)."""

    def close(self) -> None:
        """No-op (ViewerWindow API)."""


# ---------------------------------------------------------------------------------------------- models
@dataclass
class VisualModel:
    """The URDF of a design loaded into Pinocchio.

    Attributes:
        design: the design.
        urdf: the URDF text.
        model: kinematic tree built from it (nq = 9).
        visual_model: its visual geometry (primitives).
        spm: closed-loop configurations and closure residuals on ``model`` (:class:`ClosedLoop`).
    """

    design: Design
    urdf: str
    model: pin.Model
    visual_model: pin.GeometryModel
    spm: Any


class ClosedLoop:
    """Closed-loop configurations of the URDF model, by joint name from :class:`spm_pin.model.SpmModel`.

    The mechanism state -> q map is :meth:`spm_pin.model.SpmModel.configuration` (on the programmatic
    model, which has the same joints); its values are scattered into the URDF model's q by joint name, and
    the loops are checked on the URDF model's own closure frames ``closure{i}_stub`` / ``closure{i}_platform``.
    """

    def __init__(self, model: pin.Model, design: Design) -> None:
        from .model import SpmModel

        self.model = model
        self.spm = SpmModel.build(design)
        src, dst = [], []
        for j in range(1, self.spm.model.njoints):
            name = self.spm.model.names[j]
            if not model.existJointName(name):
                raise SpmError(f"the URDF lacks joint {name}")
            src.append(self.spm.model.joints[j].idx_q)
            dst.append(model.joints[model.getJointId(name)].idx_q)
        self._src, self._dst = np.array(src), np.array(dst)
        self.closure_frames = [
            (model.getFrameId(f"closure{i}_stub"), model.getFrameId(f"closure{i}_platform"))
            for i in (2, 3)
            if model.existFrame(f"closure{i}_stub") and model.existFrame(f"closure{i}_platform")
        ]
        self._data = model.createData()

    def configuration(self, Q: ArrayLike, theta_in: ArrayLike) -> Array:
        """q (n, nq) of the URDF model for Q (n, 3, 3) and theta_in (n, 3) [rad]."""
        qb = self.spm.configuration(Q, theta_in)
        q = np.zeros((qb.shape[0], self.model.nq))
        q[:, self._dst] = qb[:, self._src]
        return q

    def closure_residual(self, q: ArrayLike) -> ClosureResidual:
        """Residuals of the loop closures at configurations (n, nq)."""
        return closure_residual(self.model, self._data, self.closure_frames, q)


def load_visual_model(design: Design, urdf: str | None = None) -> VisualModel:
    """Load the design's URDF (default :func:`spm_pin.urdf.urdf_string`) with its visual geometry."""
    if urdf is None:
        from .urdf import urdf_string

        urdf = urdf_string(design)
    model = pin.buildModelFromXML(urdf)
    visual_model = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    loop = ClosedLoop(model, design)
    if len(loop.closure_frames) != 2:
        raise SpmError("the URDF lacks the closure frames closure{2,3}_stub / closure{2,3}_platform")
    return VisualModel(design, urdf, model, visual_model, loop)


def _rgb_int(rgba: Sequence[float] | np.ndarray) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


def _cylinder_between(length: float, direction: ArrayLike, offset: float = 0.0) -> Array:
    """4x4 placement of meshcat's y-axis cylinder of ``length`` along unit ``direction``, from ``offset``."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), d).toRotationMatrix()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = d * (offset + 0.5 * length)
    return T


class SpmVisualizer(MeshcatVisualizer):
    """Pinocchio's ``MeshcatVisualizer`` with geometry grouped under one meshcat node per joint.

    ``getViewerNodeName`` returns ``<visual group>/<joint name>/<geometry name>``; loading a model also sets
    each geometry node's constant placement relative to its joint, and :meth:`updatePlacements` sets the
    joint nodes' world placements (``data.oMi``) only. World placement of a visual =
    ``oMi[parentJoint] * geometry.placement`` = ``data.oMg`` of ``pin.updateGeometryPlacements``.
    """

    def joint_node(self, joint_id: int) -> str:
        """meshcat path of a joint node of the visual group."""
        return f"{self.viewerVisualGroupName}/{self.model.names[joint_id]}"

    def getViewerNodeName(self, geometry_object: pin.GeometryObject, geometry_type: pin.GeometryType) -> str:
        """Path of a geometry object: ``<group>/<parent joint name>/<geometry name>``."""
        group = (
            self.viewerVisualGroupName if geometry_type == pin.GeometryType.VISUAL else self.viewerCollisionGroupName
        )
        return f"{group}/{self.model.names[geometry_object.parentJoint]}/{geometry_object.name}"

    def loadViewerModel(self, rootNodeName: str = ROOT, **kwargs: Any) -> None:  # noqa: N802, N803
        """Load every visual; then set the geometry nodes' placements relative to their joints."""
        # the base class sets group names before loading; make them available to getViewerNodeName
        self.viewerRootNodeName = rootNodeName
        self.viewerVisualGroupName = rootNodeName + "/visuals"
        self.viewerCollisionGroupName = rootNodeName + "/collisions"
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an unsupported geometry must not pass silently
            super().loadViewerModel(rootNodeName=rootNodeName, **kwargs)
        for geom in self.visual_model.geometryObjects:
            T = geom.placement.homogeneous.copy()
            T[:3, :3] = T[:3, :3] @ np.diag(np.asarray(geom.meshScale, dtype=float))
            self.viewer[self.getViewerNodeName(geom, pin.GeometryType.VISUAL)].set_transform(T)

    def updatePlacements(self, geometry_type: pin.GeometryType) -> None:  # noqa: N802
        """Set the world placement of every joint node (visuals and axes) from ``self.data.oMi``."""
        if geometry_type != pin.GeometryType.VISUAL:
            return
        for jid, path in enumerate(self.moving_nodes()):
            if path is None:
                continue
            T = self.data.oMi[jid].homogeneous
            self.viewer[path].set_transform(T)
            self.viewer[f"{AXES}/{self.model.names[jid]}"].set_transform(T)

    def moving_nodes(self) -> list[str | None]:
        """Visual-group node of each joint id (``None`` for the fixed root joint)."""
        return [None] + [self.joint_node(j) for j in range(1, self.model.njoints)]

    def displayFrames(self, visibility: bool, *args: Any, **kwargs: Any) -> None:  # noqa: N802
        """Pinocchio's frame triads are not used (the base frame is drawn at ``frame_O``)."""
        self.display_frames = False


@dataclass
class SpmScene:
    """A design's scene loaded into a meshcat viewer.

    Attributes:
        vm: the loaded URDF (:class:`VisualModel`).
        viz: the Pinocchio visualizer.
        viewer: the ``meshcat.Visualizer`` (on a server or on a :class:`SceneRecorder`).
        leg_colors: RGBA of each leg, from the URDF materials of its distal link.
        camera_position: position of the camera [m] in the mechanism's base frame.
        centre: the point the camera looks at [m], base frame (meshcat's world origin; the scene root
            ``spm`` is placed at ``-centre``).
    """

    vm: VisualModel
    viz: SpmVisualizer
    viewer: Any
    leg_colors: list[tuple[float, float, float, float]]
    camera_position: Array
    centre: Array

    def display(self, q: ArrayLike) -> None:
        """Show one Pinocchio configuration (nq,)."""
        self.viz.display(np.asarray(q, dtype=float))


def _leg_colors(vm: VisualModel) -> list[tuple[float, float, float, float]]:
    colours = []
    for i in range(1, 4):
        jid = vm.model.getJointId(f"leg{i}_psi")
        cols = [np.asarray(g.meshColor) for g in vm.visual_model.geometryObjects if g.parentJoint == jid]
        if not cols:
            jid = vm.model.getJointId(f"leg{i}_theta")
            cols = [np.asarray(g.meshColor) for g in vm.visual_model.geometryObjects if g.parentJoint == jid]
        c = np.mean(cols, axis=0) if cols else np.array([0.5, 0.5, 0.5, 1.0])
        colours.append((float(c[0]), float(c[1]), float(c[2]), float(c[3])))
    return colours


def _joint_axis_local(model: pin.Model, data: pin.Data, jid: int) -> Array:
    """Unit rotation axis of revolute joint ``jid`` in its own joint frame (angular part of S)."""
    S = np.asarray(data.joints[jid].S, dtype=float).reshape(6, -1)
    ax = S[3:6, 0]
    return ax / np.linalg.norm(ax)


def _add_axes(scene: SpmScene, radius: float, length: float) -> None:
    model, vm, viewer = scene.vm.model, scene.vm, scene.viewer
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    for i in range(3):
        base_col = np.asarray(scene.leg_colors[i][:3])
        for kind, shade in (("theta", 0.25), ("psi", 0.6), ("xi", 1.0)):
            jid = model.getJointId(f"leg{i + 1}_{kind}")
            ax = _joint_axis_local(model, data, jid)
            col = shade * base_col + (1.0 - shade) * np.array([0.15, 0.15, 0.15])
            if kind == "theta":
                col = np.array([0.2, 0.2, 0.2])  # u_i: the common guide axis
            node = viewer[f"{AXES}/{model.names[jid]}/axis"]
            node.set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=_rgb_int(col)))
            node.set_transform(_cylinder_between(length, ax))
    del vm


def _add_frame_o(viewer: Any, length: float, radius: float) -> None:
    for name, direction, colour in (("x", (1, 0, 0), 0xCC2222), ("y", (0, 1, 0), 0x22AA22), ("z", (0, 0, 1), 0x2244DD)):
        node = viewer[f"{FRAME_O}/{name}"]
        node.set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=colour))
        node.set_transform(_cylinder_between(length, direction))
    viewer[f"{FRAME_O}/O"].set_object(mg.Sphere(1.8 * radius), mg.MeshLambertMaterial(color=0x222222))


def scene_extent(vm: VisualModel, q: ArrayLike | None = None) -> tuple[Array, float]:
    """Centre [m] and radius [m] of a sphere around every visual's placement at the configurations ``q``
    ((nq,) or (n, nq); default neutral), the centre on the z axis."""
    model = vm.model
    data = model.createData()
    gdata = pin.GeometryData(vm.visual_model)
    qs = np.atleast_2d(pin.neutral(model) if q is None else np.asarray(q, dtype=float))
    found = []
    for qk in qs[:: max(1, len(qs) // 24)]:
        pin.forwardKinematics(model, data, qk)
        pin.updateGeometryPlacements(model, data, vm.visual_model, gdata)
        found += [gdata.oMg[k].translation.copy() for k in range(vm.visual_model.ngeoms)]
    pts = np.array(found).reshape(-1, 3)
    if len(pts) == 0:
        return np.zeros(3), vm.design.R
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = np.array([0.0, 0.0, 0.5 * (lo[2] + hi[2])])  # on the axis of the guide
    radius = float(np.max(np.linalg.norm(pts - centre, axis=1))) + 1.5 * vm.design.a
    return centre, radius


#: vertical field of view of meshcat's default camera [deg]
CAMERA_FOV_DEG = 75.0


def camera_position(
    radius: float, elevation_deg: float = 30.0, azimuth_deg: float = -35.0, margin: float = 0.95
) -> Array:
    """Camera position [m], relative to the scene centre, that frames a sphere of ``radius`` [m]."""
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    dist = margin * radius / math.sin(math.radians(0.5 * CAMERA_FOV_DEG))
    return dist * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def _set_stage(viewer: Any, design: Design, cam: Array, centre: Array) -> None:
    """Background, lights, the camera (looking at the scene centre) and the scene offset.

    meshcat's camera orbits the world origin, so the scene root ``spm`` is shifted by ``-centre`` to put
    the mechanism's centre there; every pose below ``spm`` is in the base frame of the mechanism.
    """
    R = design.R
    viewer["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
    viewer["/Background"].set_property("bottom_color", [0.78, 0.81, 0.86])
    viewer["/Axes"].set_property("visible", False)
    viewer["/Grid"].set_property("visible", False)
    T = np.eye(4)
    T[:3, 3] = -np.asarray(centre, dtype=float)
    viewer[ROOT].set_transform(T)
    # meshcat's camera lives in a y-up frame ("rotated" by +90 deg about x): world (x, y, z) -> (x, z, -y)
    cam_node = viewer["/Cameras/default/rotated/<object>"]
    cam_node.set_property("position", [float(cam[0]), float(cam[2]), float(-cam[1])])
    cam_node.set_property("near", 0.01 * R)
    cam_node.set_property("far", 200.0 * R)
    viewer["/Lights/AmbientLight/<object>"].set_property("intensity", 0.6)
    viewer["/Lights/FillLight/<object>"].set_property("intensity", 0.5)
    viewer["/Lights/SpotLight/<object>"].set_property("intensity", 0.3)


def build_scene(
    design: Design,
    viewer: Any,
    vm: VisualModel | None = None,
    show_axes: bool = True,
    show_frame: bool = True,
    framing_q: ArrayLike | None = None,
) -> SpmScene:
    """Load a design's visual model into a ``meshcat.Visualizer`` and set camera, lights and background.

    Args:
        design: the design.
        viewer: a ``meshcat.Visualizer`` (on a server, or ``meshcat.Visualizer(window=SceneRecorder())``).
        vm: an already loaded :func:`load_visual_model` (default: load it).
        show_axes: draw the joint axes u_i, v_i, w_i (thin cylinders through O, 1.25 R long).
        show_frame: draw the base frame at O (0.45 R long).
        framing_q: configurations (n, nq) the camera must frame (default: the neutral one).
    """
    vm = vm or load_visual_model(design)
    viz = SpmVisualizer(vm.model, None, vm.visual_model)
    viz.initViewer(viewer=viewer)
    viewer[ROOT].delete()
    viz.loadViewerModel(rootNodeName=ROOT)
    centre, radius = scene_extent(vm, framing_q)
    cam = camera_position(radius)
    scene = SpmScene(vm, viz, viewer, _leg_colors(vm), cam + centre, centre)
    _set_stage(viewer, design, cam, centre)
    thin = max(0.12 * design.a, 0.0012)
    if show_axes:
        _add_axes(scene, thin, 1.25 * design.R)
    if show_frame:
        _add_frame_o(viewer, 0.45 * design.R, 1.6 * thin)
    return scene


# ---------------------------------------------------------------------------------------------- motion
@dataclass
class MotionFrames:
    """Closed-loop configurations of a motion sampled at a constant frame rate.

    Attributes:
        t: (n,) motion time of each frame [s], t[k] = t0 + k / (fps * slowdown).
        Q: (n, 3, 3) platform orientations.
        theta_in: (n, 3) input angles [rad].
        q: (n, nq) Pinocchio configurations (closed loop).
        fps: frames per second of playback.
        closure_error: largest closure residual over the frames (position [m] and rotation [rad]).
        slowdown: playback time / motion time (1 = real time; > 1 slow motion).
    """

    t: Array
    Q: Array
    theta_in: Array
    q: Array
    fps: float
    closure_error: tuple[float, float]
    slowdown: float = 1.0

    @property
    def playback_times(self) -> Array:
        """(n,) animation time of each frame [s], k / fps."""
        return np.arange(len(self.t)) / self.fps

    @property
    def motion_fps(self) -> float:
        """Frames per second of motion time (fps * slowdown)."""
        return self.fps * self.slowdown


def _interp_rotations(t_src: Array, Q_src: Array, t: Array) -> Array:
    """Rotations at times t by geodesic interpolation between the neighbouring samples."""
    idx = np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, len(t_src) - 2)
    span = t_src[idx + 1] - t_src[idx]
    s = np.clip((t - t_src[idx]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    out = np.empty((len(t), 3, 3))
    for k, (i, sk) in enumerate(zip(idx, s, strict=True)):
        d = pin.log3(Q_src[i].T @ Q_src[i + 1])
        out[k] = Q_src[i] @ pin.exp3(sk * d)
    return out


def motion_frames(
    vm: VisualModel,
    t: ArrayLike,
    Q: ArrayLike,
    theta_in: ArrayLike | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    closure_tol: float = 1e-6,
    slowdown: float = 1.0,
) -> MotionFrames:
    """Resample a motion (t, Q[, theta_in]) at ``fps`` and close the loop at every frame.

    Q is interpolated geodesically between samples. theta_in at each frame comes from the inverse
    kinematics of Q, on the branch nearest to the given ``theta_in`` (interpolated) when given, so that a
    motion through a serial singularity (the validation motion) keeps the inputs it was made with.
    Every frame's Pinocchio configuration is checked to close both loops.

    Args:
        vm: the loaded model.
        t: (m,) sample times [s], increasing.
        Q: (m, 3, 3) orientations.
        theta_in: (m, 3) input angles [rad] of the samples, optional.
        fps: frames per second of playback (>= 1).
        duration: length of the motion to show [s] (default: t[-1] - t[0]).
        closure_tol: largest accepted closure residual [m] / [rad].
        slowdown: playback time per motion time (> 0; e.g. 20 shows a 0.17 s motion in 3.4 s).

    Raises:
        SpmError: unreachable orientation or a loop that does not close.
    """
    from .kinematics import inverse_kinematics

    t_src = np.asarray(t, dtype=float).ravel()
    Q_src = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    if len(t_src) != len(Q_src) or len(t_src) < 2:
        raise SpmError(f"a motion needs >= 2 samples of t and Q of equal length, got {len(t_src)}, {len(Q_src)}")
    if not fps >= 1.0:
        raise SpmError(f"fps must be >= 1, got {fps}")
    span = float(t_src[-1] - t_src[0]) if duration is None else float(duration)
    if not span > 0:
        raise SpmError(f"the duration must be > 0 s, got {span}")
    if not slowdown > 0:
        raise SpmError(f"the slowdown must be > 0, got {slowdown}")
    rate = fps * slowdown  # frames per second of motion
    n = int(math.floor(span * rate + 1e-9)) + 1
    tf = t_src[0] + np.arange(n) / rate
    t_query = np.minimum(tf, t_src[-1])
    Qf = _interp_rotations(t_src, Q_src, t_query)
    design = vm.design
    modes = [np.asarray(design.working_mode, dtype=float), -np.asarray(design.working_mode, dtype=float)]
    iks = [inverse_kinematics(design, Qf, m) for m in modes]
    if theta_in is None:
        th = iks[0].theta_in
        bad = ~iks[0].reachable
    else:
        th_src = np.asarray(theta_in, dtype=float).reshape(-1, 3)
        ref = np.stack([np.interp(t_query, t_src, np.unwrap(th_src[:, i])) for i in range(3)], axis=-1)
        cand = np.stack([ik.theta_in for ik in iks])  # (2, n, 3)
        dist = np.abs(np.angle(np.exp(1j * (cand - ref[None]))))
        choice = np.argmin(dist, axis=0)  # per frame and leg
        th = np.take_along_axis(cand, choice[None], axis=0)[0]
        exc = np.stack([ik.excess for ik in iks])
        bad = np.any(np.take_along_axis(exc, choice[None], axis=0)[0] > 0, axis=-1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SpmError(f"the motion is unreachable at t = {tf[k]:.4f} s (no real inverse kinematics)")
    th = np.unwrap(th, axis=0)
    q = vm.spm.configuration(Qf, th)
    res = vm.spm.closure_residual(q)
    err = (float(res.max_position), float(res.max_rotation))
    if err[0] > closure_tol or err[1] > closure_tol:
        raise SpmError(f"the loops do not close along the motion (residual {err[0]:.2e} m, {err[1]:.2e} rad)")
    return MotionFrames(tf, Qf, th, q, float(fps), err, float(slowdown))


#: names of the motions of ``--trajectory``
SCENARIOS = ("1", "2", "validation")


def scenario_motion(
    design: Design, config: dict[str, Any], which: str, fps: float = 30.0, slowdown: float | None = None
) -> tuple[Any, float]:
    """The trajectory of a named motion and its default slowdown.

    ``"1"``, ``"2"``: Eq. 30 over one period (2 pi s), sampled at the frame times (real time by default);
    ``"validation"``: the [simulation] motion of the config (paper Sec. 5.1, constant input speeds), shown
    in slow motion lasting at least 4 s by default.

    Returns:
        (trajectory with t, Q, theta_in; slowdown).
    """
    from .dynamics import SimulationSettings, eq30_trajectory, validation_motion

    if which in ("1", "2"):
        s = 1.0 if slowdown is None else float(slowdown)
        rate = fps * s
        n = int(math.floor(2.0 * math.pi * rate + 1e-9)) + 1
        return eq30_trajectory(design, int(which), t=np.arange(n) / rate), s
    if which == "validation":
        table = config.get("simulation")
        if table is None:
            raise SpmError("--trajectory validation needs a [simulation] table in the config")
        settings = SimulationSettings.from_table(table)
        s = max(1.0, math.ceil(4.0 / settings.duration)) if slowdown is None else float(slowdown)
        return validation_motion(design, settings).trajectory, s
    raise SpmError(f"unknown trajectory {which!r}: choose one of {', '.join(SCENARIOS)}")


def joint_node_transforms(scene: SpmScene, q: ArrayLike) -> dict[str, Array]:
    """World placements (n, 4, 4) of every moving joint node, keyed by its visual-group path."""
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    model, data = scene.vm.model, scene.vm.model.createData()
    nodes = scene.viz.moving_nodes()
    out = {p: np.empty((len(qs), 4, 4)) for p in nodes if p is not None}
    for k, qk in enumerate(qs):
        pin.forwardKinematics(model, data, qk)
        for jid, p in enumerate(nodes):
            if p is not None:
                out[p][k] = data.oMi[jid].homogeneous
    return out


def make_animation(scene: SpmScene, frames: MotionFrames) -> Animation:
    """A meshcat ``Animation`` of the joint nodes (visuals and axes) along ``frames``."""
    anim = Animation(default_framerate=int(round(frames.fps)))
    T = joint_node_transforms(scene, frames.q)
    model = scene.vm.model
    names = {scene.viz.joint_node(j): model.names[j] for j in range(1, model.njoints)}
    for k in range(len(frames.t)):
        with anim.at_frame(scene.viewer, k) as frame:
            for path, Ts in T.items():
                frame[path].set_transform(Ts[k])
                frame[f"{AXES}/{names[path]}"].set_transform(Ts[k])
    return anim


@dataclass
class RecordResult:
    """What :func:`record_design` wrote.

    Attributes:
        html: path of the HTML animation.
        size_bytes: its size.
        n_frames: number of animation frames.
        fps: frames per second.
        duration: animation length [s of playback] ((n_frames - 1) / fps).
        motion_fps: frames per second of motion time (fps * slowdown).
        closure_error: largest closure residual over the frames ([m], [rad]).
        png: poster path, if rendered.
        frames_dir: folder of the frame PNGs, if rendered.
        frame_files: the frame PNGs.
        render_seconds: wall time of the browser rendering [s].
    """

    html: Path
    size_bytes: int
    n_frames: int
    fps: float
    duration: float
    closure_error: tuple[float, float]
    motion_fps: float = 0.0
    png: Path | None = None
    frames_dir: Path | None = None
    frame_files: list[Path] = field(default_factory=list)
    render_seconds: float = 0.0


def recording_html(
    design: Design,
    frames: MotionFrames | None = None,
    vm: VisualModel | None = None,
    show_axes: bool = True,
    title: str = "spm_pin",
    play: bool = True,
) -> tuple[str, SpmScene]:
    """The self-contained HTML of a design's scene, animated along ``frames`` (static without).

    The animation loops forever when ``play`` (meshcat ``repetitions`` = infinity; meshcat's own
    ``repetitions=0`` would stop after the first pass).
    """
    window = SceneRecorder()
    viewer = meshcat.Visualizer(window=window)
    scene = build_scene(design, viewer, vm=vm, show_axes=show_axes, framing_q=None if frames is None else frames.q)
    if frames is not None:
        scene.display(frames.q[0])
        anim = make_animation(scene, frames)
        viewer.set_animation(anim, play=play, repetitions=math.inf)
    else:
        scene.display(pin.neutral(scene.vm.model))
    return window.get_scene(title=title), scene


def record_design(
    design: Design,
    trajectory: Any,
    out_html: str | Path,
    png: str | Path | None = None,
    frames_dir: str | Path | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    slowdown: float = 1.0,
    poster_time: float | None = None,
    show_axes: bool = True,
    title: str | None = None,
    window_size: tuple[int, int] = (960, 720),
    log: Callable[[str], None] | None = None,
) -> RecordResult:
    """Record a design moving along a trajectory to a self-contained HTML animation (atomic write).

    Args:
        design: the design.
        trajectory: any object with ``t`` (m,) [s] and ``Q`` (m, 3, 3), and optionally ``theta_in``
            (m, 3) [rad] (e.g. ``spm_pin.dynamics.Trajectory``); or a tuple (t, Q[, theta_in]).
        out_html: the HTML file to write.
        png: a poster PNG to render with headless Chromium (optional).
        frames_dir: a folder to render every frame into as ``frame_00000.png`` ... (optional).
        fps: animation frames per second (of playback).
        duration: length of the motion to record [s] (default: the trajectory's span).
        slowdown: playback time per motion time (1 = real time).
        poster_time: moment of the poster [s of playback] (default: a quarter of the animation).
        show_axes: draw the joint axes.
        title: the HTML page title.
        window_size: browser window (width, height) [px] for the pictures.
        log: called with progress messages.

    Raises:
        SpmError: unreachable motion, open loop, or a missing/failed browser when pictures are asked for.
    """
    from . import render
    from .atomic import atomic_write_text

    if isinstance(trajectory, tuple):
        t, Q, *rest = trajectory
        th = rest[0] if rest else None
    else:
        t, Q, th = trajectory.t, trajectory.Q, getattr(trajectory, "theta_in", None)
    vm = load_visual_model(design)
    frames = motion_frames(vm, t, Q, th, fps=fps, duration=duration, slowdown=slowdown)
    page, _scene = recording_html(design, frames, vm=vm, show_axes=show_axes, title=title or "spm_pin recording")
    out_html = Path(out_html)
    atomic_write_text(out_html, page)
    span = (len(frames.t) - 1) / frames.fps
    result = RecordResult(
        out_html, out_html.stat().st_size, len(frames.t), frames.fps, span, frames.closure_error, frames.motion_fps
    )
    start = time.perf_counter()
    try:
        if png is not None:
            when = 0.25 * span if poster_time is None else float(poster_time)
            result.png = render.render_at(out_html, png, when, window_size=window_size)
            if log:
                log(f"poster at t = {when:.2f} s: {result.png}")
        if frames_dir is not None:
            result.frames_dir = Path(frames_dir)
            result.frame_files = render.render_frames(
                out_html, frames_dir, frames.playback_times, window_size=window_size, log=log
            )
    except BaseException:
        out_html.unlink(missing_ok=True)  # no half-done recording: the pictures asked for failed
        raise
    result.render_seconds = time.perf_counter() - start
    return result


# ---------------------------------------------------------------------------------------------- checks
_EXTERNAL = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\bimport\b[^;"'\n]{0,200}?["']\s*(?:https?:)?//)"""
    r"""|(?:\burl\(\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\b(?:fetch|importScripts)\(\s*["']\s*(?:https?:)?//)""",
    re.IGNORECASE,
)


def external_urls(page: str) -> list[str]:
    """Places where an HTML page would load something from the network (src/href/import/url()/fetch)."""
    return [page[max(m.start() - 40, 0) : m.end() + 60] for m in _EXTERNAL.finditer(page)]


# ---------------------------------------------------------------------------------------------- index
def write_index_html(
    results_dir: str | Path,
    recordings: Sequence[tuple[str, str | Path, str | Path | None]] | None = None,
    title: str = "spm_pin results",
    notes: str = "",
) -> Path:
    """Write ``results_dir/index.html`` linking the recordings (atomic write).

    Args:
        results_dir: the results folder.
        recordings: (label, html path, poster png or None) triples; paths absolute or relative to
            ``results_dir``. Default: every ``*.html`` in ``results_dir`` (except index.html), with a PNG of
            the same stem as its poster when there is one.
        title: page title.
        notes: a paragraph of plain text shown under the title.

    Returns:
        The index path. All links are relative; the page loads nothing from the network.
    """
    from .atomic import atomic_write_text

    root = Path(results_dir)
    if recordings is None:
        recordings = []
        for p in sorted(root.glob("*.html")):
            if p.name == "index.html":
                continue
            poster = p.with_suffix(".png")
            recordings.append((p.stem, p, poster if poster.exists() else None))  # type: ignore[union-attr]

    def rel(p: str | Path) -> str:
        p = Path(p)
        try:
            p = p.resolve().relative_to(root.resolve())
        except ValueError:
            p = Path(os.path.relpath(p.resolve(), root.resolve()))
        return "/".join(html.escape(part, quote=True) for part in p.parts)

    items = []
    for label, page_path, poster_path in recordings:
        img = f'<img src="{rel(poster_path)}" alt="{html.escape(label)}">' if poster_path is not None else ""
        items.append(f'<li><a href="{rel(page_path)}">{img}<span>{html.escape(label)}</span></a></li>')
    body = "\n".join(items) or "<li>no recordings</li>"
    text = f"<p>{html.escape(notes)}</p>" if notes else ""
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
ul {{ list-style: none; padding: 0; display: flex; flex-wrap: wrap; gap: 1.5em; }}
li a {{ display: flex; flex-direction: column; align-items: center; text-decoration: none; color: #225; }}
img {{ width: 320px; border: 1px solid #ccc; }}
</style></head>
<body><h1>{html.escape(title)}</h1>{text}
<ul>
{body}
</ul></body></html>
"""
    out = root / "index.html"
    atomic_write_text(out, page)
    return out


# ---------------------------------------------------------------------------------------------- live view
def stop_server(viewer: Any, timeout: float = 5.0) -> None:
    """Terminate the meshcat server subprocess of a ``meshcat.Visualizer`` (kill it after ``timeout`` s)."""
    proc = getattr(getattr(viewer, "window", None), "server_proc", None)
    if proc is None:
        return
    with contextlib.suppress(Exception):
        viewer.window.zmq_socket.close(linger=0)
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except Exception:
            proc.kill()
            proc.wait(timeout=timeout)
    for stream in (proc.stdout, proc.stderr):
        with contextlib.suppress(Exception):
            if stream is not None:
                stream.close()


@contextlib.contextmanager
def meshcat_server() -> Iterator[Any]:
    """A ``meshcat.Visualizer`` on a new meshcat server subprocess, terminated on leaving the block."""
    with contextlib.redirect_stdout(open(os.devnull, "w")):  # noqa: SIM115  (meshcat prints its URL)
        viewer = meshcat.Visualizer()
    try:
        yield viewer
    finally:
        stop_server(viewer)


def play_loop(
    scene: SpmScene, frames: MotionFrames, loops: int | None = None, sleep: Callable[[float], None] = time.sleep
) -> int:
    """Play ``frames`` in real time in the viewer, ``loops`` times (forever with None). Returns frames shown."""
    shown = 0
    loop = 0
    period = 1.0 / frames.fps
    while loops is None or loop < loops:
        start = time.perf_counter()
        for k, qk in enumerate(frames.q):
            scene.display(qk)
            shown += 1
            lag = start + (k + 1) * period - time.perf_counter()
            if lag > 0:
                sleep(lag)
        loop += 1
    return shown
