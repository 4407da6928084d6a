"""Link interference: the clearance between the SPM's bodies over the workspace and the Eq. 30 trajectories.

The collision geometry is that of the design's URDF (the ``<collision>`` shapes of
``urdf_templates/spm.urdf.xacro``: boxes along the curved links, the carriages of a coaxial SPM, the platform
triangle, the base's post, floor plate, guide and columns or a general SPM's motors) on the URDF's Pinocchio
tree, with coal's signed distances (:mod:`.model`); the measured pairs and their classes (:mod:`.shapes`);
the search is exact: bounding capsules (numpy, batched over the configurations, :mod:`.bounds`) order the
candidate pairs, and coal computes the distance of every pair whose lower bound is below the running minimum
(:mod:`.search`).
"""

from __future__ import annotations

from . import bounds as _bounds
from . import model as _model
from . import search as _search
from . import shapes as _shapes
from .bounds import *
from .model import *
from .search import *
from .shapes import *

__all__ = [
    *_shapes.__all__,
    *_search.__all__,
    *_model.__all__,
    *_bounds.__all__,
]
