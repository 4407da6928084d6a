"""The bodies' inertials in their link frames: mass [kg], COM (3,) [m], COM tensor (3, 3) [kg m^2]."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..inertia import STUB_INERTIA, STUB_MASS, BodyInertia, checked_tensor, mass_properties
from ..kinematics import LegGeometry
from ..kinematics.legs import body_frame

__all__ = ["Inertial", "link_inertial", "body_inertials"]

Array = NDArray[Any]

#: mass [kg], COM (3,) [m] and inertia tensor about the COM (3, 3) [kg m^2], in a link frame
Inertial = tuple[float, Array, Array]


def link_inertial(where: str, body: BodyInertia, R_link_body: Array) -> Inertial:
    """A body's inertial in its link frame, where its body frame is at rotation ``R_link_body`` (3, 3); the
    tensor checked as ``spm_pin.urdf`` checks it.

    Raises:
        ConfigError: ``mass.<where>.inertia`` is not a finite, symmetric, positive definite 3 x 3 tensor.
    """
    inertia = checked_tensor(where, body.inertia)
    tensor = R_link_body @ inertia @ R_link_body.T
    return body.mass, R_link_body @ np.asarray(body.com, dtype=float), 0.5 * (tensor + tensor.T)


def body_inertials(design: Design) -> dict[str, Inertial]:
    """The inertials of the body kinds ``slider`` (a leg's proximal body, either architecture), ``distal``,
    ``platform`` and ``stub`` in their link frames (docs/conventions.md, 'Body frames').

    Raises:
        ConfigError: an inertia tensor is not symmetric positive definite.
    """
    mp = mass_properties(design)
    legs = LegGeometry(design)
    return {
        "slider": link_inertial("slider", mp.slider, body_frame(legs.pol_h)),
        "distal": link_inertial("distal", mp.distal, body_frame(legs.pol_e)),
        "platform": link_inertial("platform", mp.platform, np.eye(3)),
        "stub": (STUB_MASS, np.zeros(3), STUB_INERTIA * np.eye(3)),
    }
