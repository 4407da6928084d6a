"""Design -> the closed-loop MJCF of the SPM for MuJoCo: template shapes, inertials, assembly, XML text."""

from __future__ import annotations

from . import assembly as _assembly
from . import frames as _frames
from . import inertials as _inertials
from . import shapes as _shapes
from . import writer as _writer
from .assembly import *
from .frames import *
from .inertials import *
from .shapes import *
from .writer import *

__all__ = [
    *_frames.__all__,
    *_shapes.__all__,
    *_inertials.__all__,
    *_assembly.__all__,
    *_writer.__all__,
]
