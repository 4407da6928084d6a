"""Writers of the results folder of a study."""

from __future__ import annotations

from . import folder as _folder
from . import formats as _formats
from . import index as _index
from .folder import *
from .formats import *
from .index import *

__all__ = [*_formats.__all__, *_index.__all__, *_folder.__all__]
