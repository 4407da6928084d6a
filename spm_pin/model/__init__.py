"""The SPM as a Pinocchio model: kinematic tree and loop closures."""

from __future__ import annotations

from . import closed_loop as _closed_loop
from . import closure as _closure
from . import tree as _tree
from .closed_loop import *
from .closure import *
from .tree import *

__all__ = [*_tree.__all__, *_closure.__all__, *_closed_loop.__all__]
