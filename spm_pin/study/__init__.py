"""The multiobjective design study: search, backends, checkpoints, the loop, the local solves and the polish,
progress, front analysis."""

from __future__ import annotations

from . import archive as _archive
from . import backends as _backends
from . import checkpoint as _checkpoint
from . import front as _front
from . import legacy as _legacy
from . import loop as _loop
from . import operators as _operators
from . import polish as _polish
from . import problem as _problem
from . import progress as _progress
from . import search as _search
from . import search_state as _search_state
from . import solves as _solves
from . import state as _state
from .archive import *
from .backends import *
from .checkpoint import *
from .front import *
from .legacy import *
from .loop import *
from .operators import *
from .polish import *
from .problem import *
from .progress import *
from .search import *
from .search_state import *
from .solves import *
from .state import *

__all__ = [
    *_problem.__all__,
    *_operators.__all__,
    *_search.__all__,
    *_backends.__all__,
    *_state.__all__,
    *_search_state.__all__,
    *_legacy.__all__,
    *_checkpoint.__all__,
    *_progress.__all__,
    *_loop.__all__,
    *_front.__all__,
    *_archive.__all__,
    *_solves.__all__,
    *_polish.__all__,
]
