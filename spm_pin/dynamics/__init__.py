"""Closed-loop dynamics with Pinocchio: trajectories, inverse and forward dynamics, the validation motion,
user-defined motions."""

from __future__ import annotations

from . import forward as _forward
from . import inverse as _inverse
from . import motion as _motion
from . import trajectory as _trajectory
from . import validation as _validation
from .forward import *
from .inverse import *
from .motion import *
from .trajectory import *
from .validation import *

__all__ = [*_trajectory.__all__, *_inverse.__all__, *_forward.__all__, *_validation.__all__, *_motion.__all__]
