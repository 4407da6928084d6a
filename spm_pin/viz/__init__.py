"""Meshcat visualization: scenes, motions, self-contained recordings and the live view."""

from __future__ import annotations

from . import live as _live
from . import motion as _motion
from . import record as _record
from . import recorder as _recorder
from . import scene as _scene
from .live import *
from .motion import *
from .record import *
from .recorder import *
from .scene import *

__all__ = [*_recorder.__all__, *_scene.__all__, *_motion.__all__, *_record.__all__, *_live.__all__]
