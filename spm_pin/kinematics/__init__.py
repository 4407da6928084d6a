"""Kinematics of the SPM, coaxial or general (paper Sec. 3, Eqs. 1-9, 13-14), batched over orientations."""

from __future__ import annotations

from . import forward as _forward
from . import ik as _ik
from . import jacobians as _jacobians
from . import legs as _legs
from . import orientation as _orientation
from . import rates as _rates
from . import tracking as _tracking
from .forward import *
from .ik import *
from .jacobians import *
from .legs import *
from .orientation import *
from .rates import *
from .tracking import *

__all__ = [
    *_orientation.__all__,
    *_ik.__all__,
    *_jacobians.__all__,
    *_rates.__all__,
    *_legs.__all__,
    *_forward.__all__,
    *_tracking.__all__,
]
