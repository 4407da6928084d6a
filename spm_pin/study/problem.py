"""The optimization problem of paper Eq. 31 as a pymoo ``Problem`` (evaluated outside pymoo, in batches)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.problem import Problem

from ..config.study import Bounds

__all__ = ["SpmProblem"]


class SpmProblem(Problem):
    """Eq. 31 for pymoo: 5 variables (deg, m), or 6 with gamma [deg], 2 objectives (mass [kg], MGCI), one
    inequality per active constraint.

    Data only: evaluations are supplied by the study through ask/tell, so ``_evaluate`` is not meant to be
    called (it raises).
    """

    def __init__(self, bounds: Bounds, n_constraints: int) -> None:
        super().__init__(
            n_var=len(bounds.names),
            n_obj=2,
            n_ieq_constr=n_constraints,
            xl=np.array(bounds.lower, dtype=float),
            xu=np.array(bounds.upper, dtype=float),
        )
        self.names = bounds.names

    def _evaluate(self, x: Any, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        raise RuntimeError("SpmProblem is evaluated by spm_pin.study through ask/tell")
