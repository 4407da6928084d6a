"""The SPM in meshcat: the URDF's visual model, the scene with joint axes, frames and camera."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer

from ..design import Design
from ..errors import SpmError
from ..model import SpmModel

__all__ = [
    "ROOT",
    "VISUALS",
    "AXES",
    "FRAME_O",
    "UNIVERSE",
    "VisualModel",
    "load_visual_model",
    "SpmVisualizer",
    "SpmScene",
    "scene_extent",
    "CAMERA_FOV_DEG",
    "camera_position",
    "build_scene",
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


@dataclass
class VisualModel:
    """The URDF of a design loaded into Pinocchio.

    Attributes:
        design: the design.
        urdf: the URDF text.
        model: kinematic tree built from it (nq = 9).
        visual_model: its visual geometry (primitives).
        spm: the closed-loop model on ``model`` (configurations, closure residuals).
    """

    design: Design
    urdf: str
    model: pin.Model
    visual_model: pin.GeometryModel
    spm: SpmModel


def load_visual_model(design: Design, urdf: str | None = None, fixed: Mapping[str, float] | None = None) -> VisualModel:
    """Load the design's URDF (default :func:`spm_pin.urdf.urdf_string`) with its visual geometry.

    A URDF with other joints than the SPM's nine (the SPM on a host robot, :func:`spm_pin.mount.scene_urdf`)
    is reduced to the SPM's joints: the others are locked at ``fixed`` (joint name -> value [rad], default 0)
    and their links become fixed scenery.
    """
    if urdf is None:
        from ..urdf import urdf_string

        urdf = urdf_string(design)
    model = pin.buildModelFromXML(urdf)
    visual_model = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    spm_joints = {f"leg{i}_{k}" for i in (1, 2, 3) for k in ("theta", "psi", "xi")}
    locked = [j for j in range(1, model.njoints) if model.names[j] not in spm_joints]
    if locked:
        q_ref = pin.neutral(model)
        for name, value in (fixed or {}).items():
            q_ref[model.joints[model.getJointId(name)].idx_q] = value
        model, visual_model = pin.buildReducedModel(model, visual_model, locked, q_ref)
    for i in (2, 3):
        for frame in (f"closure{i}_stub", f"closure{i}_platform"):
            if not model.existFrame(frame):
                raise SpmError(f"the URDF lacks the closure frame {frame}")
    loop = SpmModel(model, design)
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
    ((nq,) or (n, nq); default neutral), the centre on the z axis (the middle of the scene for an SPM on a
    host robot)."""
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
    if model.existFrame("spm_base"):  # the SPM on a host robot (spm_pin.mount): the middle of the scene
        centre = 0.5 * (lo + hi)
    else:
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
        if vm.model.existFrame("spm_base"):  # the SPM on a host (spm_pin.mount): O is not the world origin
            data = vm.model.createData()
            pin.framesForwardKinematics(vm.model, data, pin.neutral(vm.model))
            viewer[FRAME_O].set_transform(data.oMf[vm.model.getFrameId("spm_base")].homogeneous)
    return scene
