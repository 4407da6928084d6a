"""Independent reference implementations used by the tests (second formulations, not spm_pin's code).

Each helper solves the same problem as a function of spm_pin by another route, so that a test comparing
the two can fail when either is wrong. Equation numbers are those of Wu, Caro, Bai, Kepler (2014); frames and
orderings are those of docs/conventions.md.

What they take from spm_pin: the inverse kinematics (checked against a root finder in
tests/test_kinematics.py) and the mass properties (checked against volume integrals in tests/test_inertia.py).
Nothing here calls spm_pin.dynamics or spm_pin.stiffness.
"""

from __future__ import annotations

import itertools
import math
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spm_pin import kinematics as K
from spm_pin.design import Design
from spm_pin.inertia import BodyInertia, mass_properties
from spm_pin.kinematics import U_AXES

Array = NDArray[Any]

#: gravity [m/s^2] along -z (docs/conventions.md, 'Base frame and gravity')
G_VEC = np.array([0.0, 0.0, -9.81])


# ------------------------------------------------------------------------------------------ kinematics
def leg_joint_rates(v: Array, w: Array, omega: Array, u: Array = U_AXES) -> Array:
    """Joint rates [theta_dot_i, psi_dot_i, xi_dot_i] of each leg for a platform angular velocity.

    Solves omega = theta_dot u + psi_dot v + xi_dot w (Eq. 13) per leg as a 3 x 3 linear system (spm_pin uses
    the cross-product formulas of :func:`spm_pin.kinematics.leg_rates_given_inputs`); psi_dot equals Eq. 14.
    v, w: (n, 3, 3); omega: (n, 3) [rad/s]; u: (3, 3) the actuated axes (Eq. 2; default the coaxial -e_z) ->
    (n, 3 legs, 3 joints) [rad/s].
    """
    M = np.stack([np.broadcast_to(u, v.shape), v, w], axis=-1)  # (n, leg, xyz, joint)
    rhs = np.broadcast_to(omega[:, None, :], v.shape)
    return np.linalg.solve(M, rhs[..., None])[..., 0]


def leg_joint_accelerations(
    v: Array, w: Array, omega: Array, omega_dot: Array, rates: Array, u: Array = U_AXES
) -> Array:
    """Joint accelerations of each leg, from differentiating Eq. 13.

    With u fixed, v_dot = theta_dot u x v and w_dot = omega x w, so
    omega_dot = theta_ddot u + psi_ddot v + xi_ddot w + psi_dot theta_dot (u x v) + xi_dot (omega x w).
    v, w: (n, 3, 3); omega, omega_dot: (n, 3); rates: (n, 3, 3) from :func:`leg_joint_rates`.
    Returns (n, 3 legs, 3 joints) [rad/s^2].
    """
    u = np.broadcast_to(u, v.shape)
    M = np.stack([u, v, w], axis=-1)
    bias = rates[..., 1:2] * rates[..., 0:1] * np.cross(u, v) + rates[..., 2:3] * np.cross(omega[:, None, :], w)
    rhs = omega_dot[:, None, :] - bias
    return np.linalg.solve(M, rhs[..., None])[..., 0]


def eq1_orientation(phi: float, tilt: float, sigma: float) -> Array:
    """Q = Rz(phi) Ry(tilt) Rz(sigma - phi) (Eq. 1), one orientation -> (3, 3)."""

    def rz(a: float) -> Array:
        return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])

    def ry(a: float) -> Array:
        return np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])

    return rz(phi) @ ry(tilt) @ rz(sigma - phi)


def eq2_u(eta: float, gamma: float) -> Array:
    """u_i = [-sin eta_i sin gamma, cos eta_i sin gamma, -cos gamma] (Eq. 2) -> (3,)."""
    return np.array([-math.sin(eta) * math.sin(gamma), math.cos(eta) * math.sin(gamma), -math.cos(gamma)])


def eq3_v(eta: float, gamma: float, alpha1: float, theta: float) -> Array:
    """v_i of Eq. 3 as printed (any gamma) -> (3,)."""
    se, ce, sg, cg = math.sin(eta), math.cos(eta), math.sin(gamma), math.cos(gamma)
    s1, c1, st, ct = math.sin(alpha1), math.cos(alpha1), math.sin(theta), math.cos(theta)
    return np.array(
        [
            -se * sg * c1 + (ce * st - se * cg * ct) * s1,
            ce * sg * c1 + (se * st + ce * cg * ct) * s1,
            -cg * c1 + sg * ct * s1,
        ]
    )


def eq5_w_star(eta: float, beta: float) -> Array:
    """w_i* = [-sin eta_i sin beta, cos eta_i sin beta, cos beta] (Eq. 5) -> (3,)."""
    return np.array([-math.sin(eta) * math.sin(beta), math.cos(eta) * math.sin(beta), math.cos(beta)])


def u_of(design: Design) -> Array:
    """The three u_i of a design (Eq. 2) -> (3, 3) [leg, xyz]."""
    return np.array([eq2_u(2.0 * i * math.pi / 3.0, design.gamma) for i in range(3)])


def leg_axes_eq2_5(design: Design, Q: Array, theta_in: Array) -> tuple[Array, Array, Array]:
    """u_i, v_i, w_i of the three legs (Eqs. 2, 3, 4, 5) at one state -> three (3, 3) [leg, xyz]."""
    u, v, w = [], [], []
    for i in range(3):
        eta = 2.0 * i * math.pi / 3.0
        u.append(eq2_u(eta, design.gamma))
        v.append(eq3_v(eta, design.gamma, design.alpha1, float(theta_in[i])))
        w.append(Q @ eq5_w_star(eta, design.beta))  # Eqs. 4, 5
    return np.array(u), np.array(v), np.array(w)


def serial_b_and_closure(design: Design, Q: Array, theta_in: Array) -> tuple[Array, Array]:
    """Along a motion: b_i = (u_i x v_i) . w_i (Eq. 7b) and the closure residual v_i . w_i - cos(alpha2).

    Q: (n, 3, 3); theta_in: (n, 3) -> two (n, 3)."""
    b, miss = [], []
    for Qk, th in zip(Q, theta_in, strict=True):
        u, v, w = leg_axes_eq2_5(design, Qk, th)
        b.append([np.cross(u[i], v[i]) @ w[i] for i in range(3)])
        miss.append([v[i] @ w[i] - math.cos(design.alpha2) for i in range(3)])
    return np.array(b), np.array(miss)


def sign_changes(values: Array) -> list[int]:
    """Indices k where values[k] and values[k + 1] have opposite signs."""
    s = np.sign(values)
    return [int(k) for k in np.flatnonzero(s[1:] * s[:-1] < 0)]


# ------------------------------------------------------------------------------------------ Eq. 30, Eq. 9
def eq30_angles(which: int, t: float) -> tuple[Array, Array]:
    """Eq. 30: (1) phi = pi cos t, tilt = pi/4, sigma = pi/2 cos t; (2) phi = pi/2 cos t, tilt = pi/4,
    sigma = pi cos t. -> angles (phi, tilt, sigma) [rad] and their rates [rad/s] at time t [s]."""
    kp, ks = {1: (math.pi, math.pi / 2.0), 2: (math.pi / 2.0, math.pi)}[which]
    angles = np.array([kp * math.cos(t), math.pi / 4.0, ks * math.cos(t)])
    rates = np.array([-kp * math.sin(t), 0.0, -ks * math.sin(t)])
    return angles, rates


def eq9_rate_map(phi: float, tilt: float) -> Array:
    """Phi of omega = Phi [phi_dot, tilt_dot, sigma_dot] (Eq. 9) -> (3, 3)."""
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(tilt), math.cos(tilt)
    return np.array([[-st * cp, -sp, st * cp], [-st * sp, cp, st * sp], [1.0 - ct, 0.0, ct]])


# ------------------------------------------------------------------------------------------ dynamics
def body_frame(a: Array, b: Array) -> Array:
    """Body frame of a curved link from its end axes a, b (docs/conventions.md, 'Body frames'):
    e_x = (a + b)/|.|, e_z = a x b/|.|, e_y = e_z x e_x -> columns (3, 3)."""
    ex = (a + b) / np.linalg.norm(a + b)
    ez = np.cross(a, b) / np.linalg.norm(np.cross(a, b))
    return np.column_stack([ex, np.cross(ez, ex), ez])


def _eq30_bodies(design: Design, which: int, t: float) -> list[tuple[Array, Array, Array, BodyInertia]]:
    """Per body: (omega [world], d omega / d theta_dot (3 x 3), rotation to world, BodyInertia) along Eq. 30,
    written from the paper's kinematics only (Eqs. 1, 8, 9, 13, 14), no Pinocchio, no spm_pin.model."""
    ang, rate = eq30_angles(which, t)
    Q = eq1_orientation(*ang)
    ik = K.inverse_kinematics(design, Q[None])
    v, w, uu = ik.v[0], ik.w[0], u_of(design)
    omega = eq9_rate_map(ang[0], ang[1]) @ rate  # Eq. 9
    A = np.cross(v, w)  # Eq. 7a
    b = np.array([np.cross(uu[i], v[i]) @ w[i] for i in range(3)])  # Eq. 7b
    Jinv = np.linalg.solve(A, np.diag(b))  # d omega / d theta_dot
    theta_dot = (A @ omega) / b  # Eq. 8
    mp = mass_properties(design)
    out = [(omega, Jinv, Q, mp.platform)]
    for i in range(3):
        u = uu[i]
        j_psi = np.cross(u, w[i]) / (np.cross(u, w[i]) @ v[i])  # Eq. 14
        psi_dot = j_psi @ omega
        e_i = np.eye(3)[i]
        out.append((theta_dot[i] * u, np.outer(u, e_i), body_frame(u, v[i]), mp.slider))
        out.append(
            (
                theta_dot[i] * u + psi_dot * v[i],  # Eq. 13 up to the distal link
                np.outer(u, e_i) + np.outer(v[i], j_psi @ Jinv),
                body_frame(v[i], w[i]),
                mp.distal,
            )
        )
    return out


def virtual_power_torques(design: Design, which: int, t: float, h: float = 1e-5) -> Array:
    """Actuator torques of the inertia and gravity of every body along Eq. 30 at time t, by virtual power:
    tau = sum_k (I_k omega_dot_k + omega_k x I_k omega_k - r_k x m_k g) . d omega_k / d theta_dot, every body
    rotating about O (world frame; omega_dot_k by central differences in time) -> (3,) [N m]."""
    now, plus, minus = (_eq30_bodies(design, which, tk) for tk in (t, t + h, t - h))
    tau = np.zeros(3)
    for (om, dom, R, body), (op, *_), (omn, *_) in zip(now, plus, minus, strict=True):
        inertia = R @ body.about_origin() @ R.T
        r = R @ body.com
        om_dot = (op - omn) / (2 * h)
        moment = inertia @ om_dot + np.cross(om, inertia @ om) - np.cross(r, body.mass * G_VEC)
        tau += dom.T @ moment
    return tau


def static_torques(design: Design, Q: Array, m: Array) -> Array:
    """J^-T m with J = B^-1 A (Eqs. 7-8) for an external moment m [N m] on the platform -> (3,) [N m]."""
    ik = K.inverse_kinematics(design, Q[None])
    v, w = ik.v[0], ik.w[0]
    A = np.cross(v, w)
    uu = u_of(design)
    b = np.array([np.cross(uu[i], v[i]) @ w[i] for i in range(3)])
    return np.linalg.solve((A / b[:, None]).T, m)


def eq30_peak_torque(design: Design, which: int, n_samples: int, m: Array) -> float:
    """max over the n_samples times (uniform on [0, 2 pi] s, both ends) and the legs of |tau| + |J^-T m|, the
    tau_a of g7 (Eq. 29; docs/model.md, 'The optimization problem') [N m]."""
    peak = 0.0
    for tk in np.linspace(0.0, 2.0 * math.pi, n_samples):
        ang, _ = eq30_angles(which, float(tk))
        tau = virtual_power_torques(design, which, float(tk))
        tau_ext = static_torques(design, eq1_orientation(*ang), m)
        peak = max(peak, float(np.max(np.abs(tau) + np.abs(tau_ext))))
    return peak


# ------------------------------------------------------------------------------------------ stiffness
#: steel (docs/model.md, 'Stiffness model'): E, G [Pa]; square section a x a: J = 0.1406 a^4 (Saint-Venant),
#: I = a^4 / 12, shear factor 6/5
STEEL_E, STEEL_G = 210e9, 81e9
#: paper Sec. 5.2: K_act = 1e6 N m/rad, m in [+-10, +-10, +-10] N m, eps_p = 1 mm, eps_r = 0.0349 rad
K_ACT, MOMENT_MAX, EPS_P, EPS_R = 1e6, 10.0, 1e-3, 0.0349


def _skew(p: Array) -> Array:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def arc_compliance_quadrature(
    R: float, alpha: float, a: float, E: float = STEEL_E, G: float = STEEL_G, n: int = 40
) -> Array:
    """6 x 6 compliance, about O, of a circular arc (radius R, angle alpha, square section a) clamped at R e_x
    and loaded at R [cos alpha, sin alpha, 0]: a Gauss-Legendre quadrature of the complementary energy density
    of the section resultants [N, V_n, V_b, T, M_n, M_b] (Castigliano).
    [translation; rotation] per [F; M_O]."""
    A, I, J = a * a, a**4 / 12.0, 0.1406 * a**4
    D = np.diag([1 / (E * A), 1.2 / (G * A), 1.2 / (G * A), 1 / (G * J), 1 / (E * I), 1 / (E * I)])
    x, wq = np.polynomial.legendre.leggauss(n)
    C = np.zeros((6, 6))
    for s, wk in zip(0.5 * alpha * (x + 1.0), wq, strict=True):
        p = R * np.array([math.cos(s), math.sin(s), 0.0])
        Es = np.array([[-math.sin(s), math.cos(s), 0.0], [math.cos(s), math.sin(s), 0.0], [0.0, 0.0, 1.0]])  # t, n, b
        gam = np.zeros((6, 6))  # wrench at O -> section resultants
        gam[:3, :3] = Es
        gam[3:, 3:] = Es
        gam[3:, :3] = -Es @ _skew(p)  # M_p = M_O - p x F
        C += gam.T @ D @ gam * R * wk * 0.5 * alpha
    return C


def _link_in_base(C_local: Array, start: Array, end: Array) -> Array:
    """A link's local compliance turned to the base frame: x = start axis, z = start x end/|.|, y = z x x.

    start, end: (n, 3) -> (n, 6, 6)."""
    z = np.cross(start, end)
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    Rl = np.stack([start, np.cross(z, start), z], axis=-1)  # (n, 3, 3), columns x, y, z
    T = np.zeros((len(start), 6, 6))
    T[:, :3, :3] = Rl
    T[:, 3:, 3:] = Rl
    return T @ C_local @ np.swapaxes(T, -1, -2)


def vjm_compliance(design: Design, orientations: Array, k_act: float = K_ACT) -> Array:
    """Mechanism compliance about O, [translation; rotation] per [F; M] (Eq. 27), by the virtual-joint method
    assembled here: per leg C_leg = s s^T / k_act + C_L1 + C_L2 (s = [0; u_i], links from
    :func:`arc_compliance_quadrature`), leg stiffness the top-left block of [[C_leg, J_q], [J_q^T, 0]]^-1 with
    the passive twists J_q = [[0; v_i], [0; w_i]] (Eq. B.2), K = sum of the legs (Eq. B.1), C = K^-1.

    orientations: (n, 3) (phi, tilt, sigma) [rad] -> (n, 6, 6)."""
    ori = np.atleast_2d(np.asarray(orientations, dtype=float))
    n = len(ori)
    C1 = arc_compliance_quadrature(design.R, design.alpha1, design.a, design.material.E, design.material.G)
    C2 = arc_compliance_quadrature(design.R, design.alpha2, design.a, design.material.E, design.material.G)
    ik = K.inverse_kinematics(design, np.array([eq1_orientation(*o) for o in ori]))
    assert ik.reachable.all(), "unreachable orientation"
    zeros = np.zeros((n, 3))
    stiffness = np.zeros((n, 6, 6))
    for i in range(3):
        u = np.broadcast_to(u_of(design)[i], (n, 3))
        v, w = ik.v[:, i], ik.w[:, i]
        c_leg = _link_in_base(C1, u, v) + _link_in_base(C2, v, w)
        if math.isfinite(k_act):
            s = np.concatenate([zeros, u], axis=-1)
            c_leg = c_leg + np.einsum("ni,nj->nij", s, s) / k_act
        kkt = np.zeros((n, 8, 8))
        kkt[:, :6, :6] = c_leg
        kkt[:, 3:6, 6], kkt[:, 3:6, 7] = v, w  # J_q = [[0; v_i], [0; w_i]]
        kkt[:, 6, 3:6], kkt[:, 7, 3:6] = v, w
        stiffness += np.linalg.inv(kkt)[:, :6, :6]
    return np.linalg.inv(stiffness)


def worst_deflections_brute_force(C: Array, moment_set: str, moment_max: float | Array = MOMENT_MAX) -> Array:
    """|Delta x| = |C [0; m]| (Eq. 27), maximum over the moments -> (n, 6) per component.

    "box": every corner of the box |m_k| <= moment_max_k; "axes": +-moment_max_k about one axis at a time;
    moment_max a number or 3 values [N m]."""
    box = np.broadcast_to(np.asarray(moment_max, dtype=float), (3,))
    if moment_set == "box":
        moments = box * np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    else:
        moments = np.vstack([np.diag(box), -np.diag(box)])
    return np.abs(np.einsum("nij,kj->nki", C[:, :, 3:], moments)).max(axis=1)


# ------------------------------------------------------------------------------------------ HTML
_EXTERNAL = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\bimport\b[^;"'\n]{0,200}?["']\s*(?:https?:)?//)"""
    r"""|(?:\burl\(\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\b(?:fetch|importScripts)\(\s*["']\s*(?:https?:)?//)""",
    re.IGNORECASE,
)


def external_urls(page: str) -> list[str]:
    """Places where an HTML page would load something from the network (src/href/import/url()/fetch)."""
    return [page[max(m.start() - 40, 0) : m.end() + 60] for m in _EXTERNAL.finditer(page)]
