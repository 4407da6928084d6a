"""Exceptions of spm_pin: every user-facing error is one of these, with a one-line message."""

from __future__ import annotations

from collections.abc import Sequence


class SpmError(Exception):
    """Base class of spm_pin's errors; the CLI prints ``str(err)`` on one line and exits non-zero."""


class ConfigError(SpmError, ValueError):
    """A configuration value (file key or CLI flag) is missing, unknown, or out of range.

    Attributes:
        field: dotted name of the offending key, e.g. ``design.alpha1``.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class UnreachableError(SpmError, ValueError):
    """An orientation that the mechanism cannot reach (no real inverse kinematics).

    Attributes:
        orientation_deg: (phi, tilt, sigma) in degrees.
        leg: 1-based index of the first leg that cannot close.
        excess: how far the IK cosine argument exceeds 1 (>= 0).
    """

    def __init__(self, orientation_deg: Sequence[float], leg: int, excess: float) -> None:
        self.orientation_deg = tuple(float(x) for x in orientation_deg)
        self.leg = leg
        self.excess = float(excess)
        phi, tilt, sigma = self.orientation_deg
        super().__init__(
            f"orientation (phi, tilt, sigma) = ({phi:.3f}, {tilt:.3f}, {sigma:.3f}) deg is unreachable: "
            f"leg {leg} cannot close (IK cosine argument exceeds 1 by {excess:.3g})"
        )


class AssemblyError(SpmError, ValueError):
    """The mechanism cannot be assembled (forward kinematics has no solution, or a branch is lost)."""


class SingularityError(SpmError, RuntimeError):
    """A motion reached a singularity and cannot be continued on its branch.

    Attributes:
        time: the time [s] at which the singularity was met.
        kind: ``"serial"`` (some b_i = 0) or ``"parallel"`` (det A = 0).
    """

    def __init__(self, time: float, kind: str, detail: str) -> None:
        self.time = float(time)
        self.kind = kind
        super().__init__(f"{kind} singularity at t = {time:.4f} s: {detail}")
