"""Settings of the stiffness model and of the strength constraints (paper Eqs. 27-28)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError

__all__ = ["MOMENT_SETS", "StiffnessSettings"]


#: readings of "within the range" of Eq. 28
MOMENT_SETS = ("box", "axes")


@dataclass(frozen=True)
class StiffnessSettings:
    """Stiffness and strength-constraint settings (paper Sec. 5.2; docs/model.md, 'Stiffness model').

    Attributes:
        actuator_stiffness: K_act [N m/rad], > 0; ``math.inf`` for rigid actuators.
        moment_box: (mx, my, mz) [N m], > 0: the moment range m = [+-mx, +-my, +-mz] of Eq. 27.
        moment_set: ``"box"`` (worst corner of the box) or ``"axes"`` (one axis at a time).
        max_translation: epsilon_p [m] of Eq. 28a.
        max_rotation: epsilon_r [rad] of Eq. 28b.
    """

    actuator_stiffness: float = 1e6
    moment_box: tuple[float, float, float] = (10.0, 10.0, 10.0)
    moment_set: str = "box"
    max_translation: float = 1e-3
    max_rotation: float = 0.0349

    def __post_init__(self) -> None:
        k = float(self.actuator_stiffness)
        if math.isnan(k) or k <= 0.0:
            raise ConfigError("stiffness.actuator_stiffness", f"must be > 0 (or inf), got {k!r}")
        box = tuple(float(m) for m in self.moment_box)
        if len(box) != 3 or not all(math.isfinite(m) and m > 0.0 for m in box):
            raise ConfigError("stiffness.moment_box", f"needs 3 finite values > 0, got {list(box)}")
        object.__setattr__(self, "moment_box", box)
        if self.moment_set not in MOMENT_SETS:
            raise ConfigError("stiffness.moment_set", f"must be one of 'box', 'axes', got {self.moment_set!r}")
        for name in ("max_translation", "max_rotation"):
            val = float(getattr(self, name))
            if not (math.isfinite(val) and val > 0.0):
                raise ConfigError(f"stiffness.{name}", f"must be a finite number > 0, got {val!r}")
