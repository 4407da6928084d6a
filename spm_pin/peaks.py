"""Where a maximum is attained, robust to ties: the Eq. 30 trajectories are symmetric in time and the
workspace grid in phi, so the largest torque or deflection is often reached at two samples or points whose
values differ only by rounding. Reporting the first one within a relative 1e-9 of the maximum makes the
reported sample the same whichever (equally exact) arithmetic computed the values."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["TIE_RTOL", "first_peak"]

#: values within this relative distance of the maximum count as attaining it
TIE_RTOL = 1e-9


def first_peak(values: NDArray[Any]) -> int:
    """The flat (C-order) index of the first entry of ``values`` within ``TIE_RTOL`` (1e-9) of its maximum.

    ``values`` must be finite; for values all <= 0 the plain first argmax is returned.
    """
    flat = np.ravel(values)
    top = float(flat.max())
    if top <= 0.0:
        return int(np.argmax(flat))
    return int(np.argmax(flat >= top * (1.0 - TIE_RTOL)))
