"""Evaluation of one design: objectives, constraints g1-g7 (paper Sec. 4) and g8, and diagnostics."""

from __future__ import annotations

from . import clearance as _clearance
from . import deflections as _deflections
from . import evaluator as _evaluator
from . import result as _result
from . import settings as _settings
from . import symmetry as _symmetry
from .clearance import *
from .deflections import *
from .evaluator import *
from .result import *
from .settings import *
from .symmetry import *

__all__ = [
    *_settings.__all__,
    *_result.__all__,
    *_symmetry.__all__,
    *_clearance.__all__,
    *_deflections.__all__,
    *_evaluator.__all__,
]
