"""The SPM on a host robot of example-robot-data (docs/model.md, 'The SPM on a host robot').

Frames: the SPM base frame B (origin O, z along the SPM's axis: docs/conventions.md, 'Base frame and gravity')
sits in the host's mount frame F at the placement of :class:`MountSettings` (xyz, then rpy as in a URDF
``<origin>``: R = Rz(yaw) Ry(pitch) Rx(roll)). Gravity is 9.81 m/s^2 along -z of the host's world frame.
"""

from __future__ import annotations

from . import combined as _combined
from . import hosts as _hosts
from . import report as _report
from . import settings as _settings
from . import wrench as _wrench
from .combined import *
from .hosts import *
from .report import *
from .settings import *
from .wrench import *

__all__ = [
    *_hosts.__all__,
    *_settings.__all__,
    *_combined.__all__,
    *_wrench.__all__,
    *_report.__all__,
]
