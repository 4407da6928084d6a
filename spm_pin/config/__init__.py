"""The configuration layer: TOML files parsed and validated into typed settings.

Physics modules take the typed objects and never see a TOML table; configuration reference:
docs/configuration.md.
"""

from __future__ import annotations

from . import design as _design
from . import motion_file as _motion_file
from . import mount as _mount
from . import settings as _settings
from . import study as _study
from . import toml as _toml
from .design import *
from .motion_file import *
from .mount import *
from .settings import *
from .study import *
from .toml import *

__all__ = [
    *_toml.__all__,
    *_design.__all__,
    *_settings.__all__,
    *_motion_file.__all__,
    *_mount.__all__,
    *_study.__all__,
]
