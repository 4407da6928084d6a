"""Meshcat visualization: scenes, motions, self-contained recordings and the live view."""

from __future__ import annotations

from .live import meshcat_server, play_loop, stop_server
from .motion import SCENARIOS, MotionFrames, joint_node_transforms, make_animation, motion_frames, scenario_motion
from .record import RecordResult, record_design, recording_html
from .recorder import SceneRecorder
from .scene import (
    AXES,
    CAMERA_FOV_DEG,
    FRAME_O,
    ROOT,
    UNIVERSE,
    VISUALS,
    SpmScene,
    SpmVisualizer,
    VisualModel,
    build_scene,
    camera_position,
    load_visual_model,
    scene_extent,
)

__all__ = [
    "SceneRecorder",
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
    "MotionFrames",
    "motion_frames",
    "SCENARIOS",
    "scenario_motion",
    "joint_node_transforms",
    "make_animation",
    "RecordResult",
    "recording_html",
    "record_design",
    "stop_server",
    "meshcat_server",
    "play_loop",
]
