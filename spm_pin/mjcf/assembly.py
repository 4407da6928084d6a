"""The mechanism assembled at an orientation: its joint angles, its bodies' rotations, its holding torques.

The MJCF's bodies are written at the mechanism's assembled configuration (by default the home orientation
Q = I, inverse kinematics in the design's working modes) and each joint's ``ref`` is its angle there, so
``qpos0`` is that closed configuration (the model opens closed in MuJoCo's viewer) and a qpos value is the
joint angle of docs/conventions.md, 'Joint names and joint angles'. Pinocchio's parser maps ``ref`` the same
way (its q is MuJoCo's qpos, the URDF's q). The keyframe ``home`` holds the same configuration and, as
``ctrl``, the motor torques that hold it at rest against gravity (:func:`holding_torques`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..inertia import BodyInertia, mass_properties
from ..kinematics import (
    ETA,
    LegGeometry,
    admissible_velocity_map,
    joint_angles,
    orientation_matrix,
    solve_ik,
    u_axes,
    v_axes,
    w_axes,
)
from ..kinematics.legs import body_frame
from .frames import rotation

__all__ = ["GRAVITY", "assembly_joint_angles", "link_poses", "holding_torques"]

Array = NDArray[Any]

#: gravity [m/s^2], along -z (docs/conventions.md, 'Base frame and gravity')
GRAVITY: float = 9.81

_EX, _EZ = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)


def assembly_joint_angles(design: Design, orientation: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
    """Joint angles [theta_i, psi_i, xi_i] per leg [rad] (3 legs, 3 joints) of the mechanism assembled at
    ``orientation`` (phi, tilt, sigma) [rad] (default home, Q = I), inverse kinematics in the design's working
    modes: :func:`spm_pin.kinematics.joint_angles` of that state.

    Raises:
        UnreachableError: a leg cannot close at ``orientation``.
    """
    ori = np.asarray(orientation, dtype=float).reshape(3)
    theta = np.asarray(solve_ik(design, ori), dtype=float)
    Q = orientation_matrix(ori[0], ori[1], ori[2])[0]
    return joint_angles(design, Q, theta)[0]


def link_poses(design: Design, angles: ArrayLike) -> list[tuple[Array, Array, Array]]:
    """Base-frame rotations (3, 3) of each leg's proximal body, distal link and end body (platform or stub),
    the link frames of :mod:`spm_pin.mjcf.shapes`, at joint angles (3 legs, 3 joints) [rad]."""
    g = LegGeometry(design)
    a = np.asarray(angles, dtype=float).reshape(3, 3)
    out = []
    for i in range(3):
        th, psi, xi = (float(x) for x in a[i])
        R_p = rotation(_EZ, float(ETA[i])) @ rotation(g.u_leg, th)
        R_d = R_p @ rotation(g.v0, psi)
        R_e = R_d @ rotation(_EX, g.eps) @ rotation(g.w_leg, xi)
        out.append((R_p, R_d, R_e))
    return out


def holding_torques(design: Design, orientation: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
    """Motor torques [N m] (3,) that hold the mechanism at rest at ``orientation`` [rad] against gravity.

    Every joint axis passes through O, so joint j must supply a_j . sum_b m_b g (c_b x e_z) over the bodies b
    it carries (c_b their centres of mass); the motors give G^T of these (G of
    :func:`spm_pin.kinematics.admissible_velocity_map`), as the closed-loop inverse dynamics (Eq. 18) at rest.

    Raises:
        UnreachableError: a leg cannot close at ``orientation``.
    """
    ori = np.asarray(orientation, dtype=float).reshape(3)
    Q = orientation_matrix(ori[0], ori[1], ori[2])[0]
    angles = assembly_joint_angles(design, ori)
    poses = link_poses(design, angles)
    mp = mass_properties(design)
    g = LegGeometry(design)
    theta = angles[None, :, 0]
    v, w = v_axes(design, theta), w_axes(design, Q[None])
    u = u_axes(design)
    rates, _ = admissible_velocity_map(v, w, u)
    ez = np.array(_EZ)

    def moment(R: Array, body: BodyInertia, frame: Array) -> Array:
        return body.mass * GRAVITY * np.cross(R @ frame @ body.com, ez)

    tau = np.zeros(3)
    for i in range(3):
        R_p, R_d, R_e = poses[i]
        m_end = moment(R_e, mp.platform, np.eye(3)) if i == 0 else np.zeros(3)  # stubs: COM at O
        m_dist = moment(R_d, mp.distal, body_frame(g.pol_e)) + m_end
        m_prox = moment(R_p, mp.slider, body_frame(g.pol_h)) + m_dist
        tau_tree = np.array([u[i] @ m_prox, v[0, i] @ m_dist, w[0, i] @ m_end])
        tau += rates[0, i].T @ tau_tree
    return tau
