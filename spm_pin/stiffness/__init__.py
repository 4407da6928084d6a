"""Link-stiffness model of the SPM: curved-beam links, virtual-joint legs, deflections (paper Sec. 4.3.3)."""

from __future__ import annotations

from . import beam as _beam
from . import settings as _settings
from . import vjm as _vjm
from .beam import *
from .settings import *
from .vjm import *

__all__ = [*_beam.__all__, *_settings.__all__, *_vjm.__all__]
