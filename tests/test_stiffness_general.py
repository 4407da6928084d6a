"""Stiffness of the general SPM (gamma in (0, 90) deg; docs/model.md, 'Legs of the general SPM').

A leg of the general SPM is the actuator spring about u_i (motor fixed to the base) in series with the
proximal curved link from R u_i to R v_i (clamped on the actuator) and the distal curved link from R v_i
to R w_i, with the passive revolutes about v_i and w_i through O. The independent references are written here:

- u_i transcribed from Eq. 2;
- a base-frame Gauss-Legendre quadrature of the complementary energy of a great-circle arc between two axes
  (no local frame, no rotation), for the decomposition of the leg compliance;
- a 3-D frame model of a leg by the direct stiffness method: each curved link cut into n straight Timoshenko
  elements (element stiffness from the exact cantilever flexibility), the actuator a torsion spring about u_i
  at the base node, the passive revolutes released rotations about v_i and w_i (one extra degree of freedom
  each, by a transformation of the nodal unknowns, not by multipliers), the platform a rigid body [d; phi]
  at O; the leg's stiffness at O is the Schur complement on the platform unknowns.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import references

from spm_pin import cli
from spm_pin.commands import stiffness as cmd
from spm_pin.design import Design
from spm_pin.errors import UnreachableError
from spm_pin.kinematics import (
    inverse_condition,
    inverse_kinematics,
    kinematic_jacobian,
    orientation_matrix,
    u_axes,
    v_axes,
    workspace_grid,
)
from spm_pin.stiffness import (
    StiffnessSettings,
    arc_compliance,
    cartesian_compliance,
    cartesian_stiffness,
    leg_compliance,
    leg_stiffness,
    link_compliances,
    link_frames,
    rotate_compliance,
    strength_constraints,
    worst_deflections,
)

E, G = 210e9, 81e9  # steel, the Design default (docs/model.md, 'Stiffness model')
KAPPA = 1.2  # shear form factor of a rectangle
GAMMA_AE = 54.7356103172  # arccos(1/sqrt(3)) [deg]
#: the Agile Eye: alpha1 = alpha2 = 90 deg, beta = gamma = arccos(1/sqrt(3))
AGILE_EYE = Design.from_degrees(90.0, 90.0, GAMMA_AE, 0.01, 0.2, gamma=GAMMA_AE)
#: a general design without the Agile Eye's special angles: ID-I's links on a 20 deg base pyramid
ID_I = (47.2, 91.7, 88.4, 0.0120, 0.1659)
GENERAL = Design.from_degrees(*ID_I, gamma=20.0)
#: the same links, mixed working modes (the proximal frame's z = u x v flips with the branch)
GENERAL_MIXED = Design.from_degrees(*ID_I, (1, -1, 1), gamma=20.0)


# ----------------------------------------------------------------------------------------- helpers
def skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def eq2_u(gamma: float) -> np.ndarray:
    """u_i = [-sin eta_i sin gamma, cos eta_i sin gamma, -cos gamma] (Eq. 2), eta_i = 0, 120, 240 deg."""
    eta = np.radians([0.0, 120.0, 240.0])
    return np.array([[-math.sin(e) * math.sin(gamma), math.cos(e) * math.sin(gamma), -math.cos(gamma)] for e in eta])


def S6(R: float) -> np.ndarray:
    """diag(R, R, R, 1, 1, 1): S K S has uniform units [N m]."""
    return np.diag([R, R, R, 1.0, 1.0, 1.0])


def rel_error(K_ref: np.ndarray, K: np.ndarray, R: float) -> float:
    """max |S (K - K_ref) S| / max |S K_ref S| (works for the rank-4 leg stiffness too)."""
    s = S6(R)
    return float(np.abs(s @ (K - K_ref) @ s).max() / np.abs(s @ K_ref @ s).max())


def scaled_error(C_ref: np.ndarray, C: np.ndarray) -> float:
    """max |C - C_ref| after scaling by sqrt(diag C_ref) on both sides (for a positive-definite C_ref)."""
    d = 1.0 / np.sqrt(np.diag(C_ref))
    return float(np.max(np.abs((C - C_ref) * d[:, None] * d[None, :])))


def rot6(Rm: np.ndarray) -> np.ndarray:
    T = np.zeros((6, 6))
    T[:3, :3] = Rm
    T[3:, 3:] = Rm
    return T


def rz(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def arc_points(R: float, e0: np.ndarray, e1: np.ndarray, n: int) -> np.ndarray:
    """n + 1 points of a great-circle arc of radius R from R e0 to R e1 (Rodrigues rotation about e0 x e1)."""
    k = unit(np.cross(e0, e1))
    ang = math.acos(float(np.clip(e0 @ e1, -1.0, 1.0)))
    s = np.linspace(0.0, ang, n + 1)
    return R * (np.cos(s)[:, None] * e0 + np.sin(s)[:, None] * np.cross(k, e0))


def arc_compliance_base(R: float, a: float, e0: np.ndarray, e1: np.ndarray, n: int = 40) -> np.ndarray:
    """Compliance about O, base frame, of the arc clamped at R e0 and loaded at R e1 (unit vectors): the
    complementary energy U = 1/2 int [N^2/EA + kappa (V_n^2 + V_b^2)/GA + T^2/GJ + (M_n^2 + M_b^2)/EI] R ds
    of the section resultants of the end wrench [F; M_O], by Gauss-Legendre quadrature, all in base
    coordinates."""
    A, I, J = a * a, a**4 / 12.0, 0.1406 * a**4
    D = np.diag([1 / (E * A), KAPPA / (G * A), KAPPA / (G * A), 1 / (G * J), 1 / (E * I), 1 / (E * I)])
    b = unit(np.cross(e0, e1))
    ang = math.acos(float(np.clip(e0 @ e1, -1.0, 1.0)))
    x, wq = np.polynomial.legendre.leggauss(n)
    C = np.zeros((6, 6))
    for s, wk in zip(0.5 * ang * (x + 1.0), wq, strict=True):
        nrm = math.cos(s) * e0 + math.sin(s) * np.cross(b, e0)  # radial
        tan = np.cross(b, nrm)  # tangent
        E3 = np.array([tan, nrm, b])  # rows: t, n, b
        gam = np.zeros((6, 6))  # [F; M_O] -> [N, V_n, V_b, T, M_n, M_b]
        gam[:3, :3] = E3
        gam[3:, 3:] = E3
        gam[3:, :3] = -E3 @ skew(R * nrm)  # moment about the section centre: M_O - p x F
        C += gam.T @ D @ gam * R * wk * 0.5 * ang
    return C


def element_stiffness(p0: np.ndarray, p1: np.ndarray, a: float) -> np.ndarray:
    """12 x 12 stiffness, global axes, of a straight Timoshenko beam from p0 to p1 (DOFs [t0, r0, t1, r1]):
    B^T C^-1 B with C the exact cantilever flexibility of node 1 relative to node 0 and
    B q = [t1 - t0 - r0 x (p1 - p0); r1 - r0]."""
    A, I, J = a * a, a**4 / 12.0, 0.1406 * a**4
    d = p1 - p0
    L = float(np.linalg.norm(d))
    C = np.zeros((6, 6))  # local: x along the element
    C[0, 0] = L / (E * A)
    C[1, 1] = C[2, 2] = L**3 / (3 * E * I) + KAPPA * L / (G * A)
    C[1, 5] = C[5, 1] = L**2 / (2 * E * I)  # F_y -> phi_z, M_z -> d_y
    C[2, 4] = C[4, 2] = -(L**2) / (2 * E * I)  # F_z -> -phi_y
    C[3, 3] = L / (G * J)
    C[4, 4] = C[5, 5] = L / (E * I)
    ex = d / L
    ey = unit(np.cross([0.3, -0.5, 0.81], ex))  # any perpendicular pair: the square section is isotropic
    lam = np.column_stack([ex, ey, np.cross(ex, ey)])
    Cg = rot6(lam) @ C @ rot6(lam).T
    B = np.zeros((6, 12))
    B[:3, :3] = -np.eye(3)
    B[:3, 3:6] = skew(d)  # -r0 x d = d x r0
    B[:3, 6:9] = np.eye(3)
    B[3:, 3:6] = -np.eye(3)
    B[3:, 9:] = np.eye(3)
    return B.T @ np.linalg.solve(Cg, B)


def frame_leg_stiffness(
    R: float, a: float, u: np.ndarray, v: np.ndarray, w: np.ndarray, k_act: float, n: int
) -> np.ndarray:
    """6 x 6 stiffness at O, [d; phi] per [F; M_O], of one leg as a 3-D frame (n elements per link).

    Unknowns: the platform [d; phi] (6), the actuator rotation theta about u (1; none for k_act = inf), the
    proximal nodes 1..n (6 each; node 0 at R u_i turns by theta u about O, no translation), the passive
    rotation psi about v (1), the distal nodes 1..n-1 (node 0 = proximal node n with rotation + psi v), the
    passive rotation xi about w (1; distal node n moves with the platform: d + phi x R w_i, rotation
    phi + xi w)."""
    p1, p2 = arc_points(R, u, v, n), arc_points(R, v, w, n)
    act = 6 if math.isfinite(k_act) else None
    prox = 6 + (act is not None)
    psi = prox + 6 * n
    dist = psi + 1
    xi = dist + 6 * (n - 1)
    ng = xi + 1

    def free(start: int) -> np.ndarray:
        T = np.zeros((6, ng))
        T[:, start : start + 6] = np.eye(6)
        return T

    maps1 = []
    for j in range(n + 1):
        if j == 0:
            T = np.zeros((6, ng))
            if act is not None:
                T[3:, act] = u
        else:
            T = free(prox + 6 * (j - 1))
        maps1.append(T)
    maps2 = []
    for j in range(n + 1):
        if j == 0:
            T = maps1[-1].copy()
            T[3:, psi] += v
        elif j < n:
            T = free(dist + 6 * (j - 1))
        else:
            T = np.zeros((6, ng))
            T[:3, :3] = np.eye(3)
            T[:3, 3:6] = -skew(p2[-1])  # phi x p = -p x phi
            T[3:, 3:6] = np.eye(3)
            T[3:, xi] = w
        maps2.append(T)
    Kg = np.zeros((ng, ng))
    for pts, maps in ((p1, maps1), (p2, maps2)):
        for j in range(n):
            Te = np.vstack([maps[j], maps[j + 1]])
            cols = np.flatnonzero(np.any(Te != 0.0, axis=0))  # the unknowns this element sees
            Kg[np.ix_(cols, cols)] += Te[:, cols].T @ element_stiffness(pts[j], pts[j + 1], a) @ Te[:, cols]
    if act is not None:
        Kg[act, act] += k_act
    Kpp, Kpi, Kii = Kg[:6, :6], Kg[:6, 6:], Kg[6:, 6:]
    return Kpp - Kpi @ np.linalg.solve(Kii, Kpi.T)


def _ik(design: Design, ori_deg: tuple[float, float, float]):  # noqa: ANN202
    ik = inverse_kinematics(design, orientation_matrix(*np.radians(ori_deg)))
    assert ik.reachable[0]
    return ik


# ----------------------------------------------------------------------------------------- axes and frames
@pytest.mark.parametrize("design", [AGILE_EYE, GENERAL, GENERAL_MIXED], ids=["agile-eye", "general", "mixed"])
def test_proximal_frame_spans_the_arc_from_u_to_v(design: Design) -> None:
    """The proximal local frame of link_frames is x = u_i (Eq. 2), z = (u_i x v_i)/|.|, y = z x x,
    right-handed, and the arc's loaded end R (cos a1 x + sin a1 y) is R v_i, as for the distal frame (x = v_i,
    loaded end R w_i at alpha2)."""
    ik = _ik(design, (30.0, 20.0, -40.0))
    u = u_axes(design)
    np.testing.assert_allclose(u, eq2_u(design.gamma), atol=1e-15)
    np.testing.assert_allclose(np.einsum("li,nli->nl", u, ik.v), math.cos(design.alpha1), atol=1e-12)
    F1, F2 = link_frames(u, ik.v, ik.w)
    for leg in range(3):
        for F, x, y_end, alpha in (
            (F1, u[leg], ik.v[0, leg], design.alpha1),
            (F2, ik.v[0, leg], ik.w[0, leg], design.alpha2),
        ):
            Fr = F[0, leg]
            np.testing.assert_allclose(Fr.T @ Fr, np.eye(3), atol=1e-12)
            assert np.linalg.det(Fr) == pytest.approx(1.0, abs=1e-12)
            np.testing.assert_allclose(Fr[:, 0], x, atol=1e-15)
            np.testing.assert_allclose(Fr[:, 2], unit(np.cross(x, y_end)), atol=1e-12)
            np.testing.assert_allclose(Fr @ [math.cos(alpha), math.sin(alpha), 0.0], y_end, atol=1e-12)


@pytest.mark.parametrize("k_act", [1e6, 3e4, math.inf])
@pytest.mark.parametrize("design", [AGILE_EYE, GENERAL_MIXED], ids=["agile-eye", "mixed"])
def test_leg_compliance_decomposes_into_actuator_proximal_and_distal(design: Design, k_act: float) -> None:
    """C_leg - (actuator + distal link) = the proximal arc's compliance from R u_i to R v_i, computed here by
    a base-frame quadrature (no local frame); the distal share is the arc from R v_i to R w_i, the actuator
    share [0; u_i] [0; u_i]^T / K_act. Clamping the proximal arc at R v_i instead of R u_i gives the same
    compliance about O (a relative twist and a transmitted wrench, both about the common point O). And the
    library's leg stiffness is the KKT form of Eq. B.2 on this C_leg."""
    s = StiffnessSettings(actuator_stiffness=k_act)
    ik = _ik(design, (30.0, 20.0, -40.0))
    C_leg = leg_compliance(design, s, ik.v, ik.w)[0]
    K_leg = leg_stiffness(design, s, ik.v, ik.w)[0]
    C1, C2 = link_compliances(design, ik.v, ik.w)
    u = eq2_u(design.gamma)
    for leg in range(3):
        v, w = ik.v[0, leg], ik.w[0, leg]
        scale = np.abs(C_leg[leg]).max()
        sA = np.r_[np.zeros(3), u[leg]]
        C_act = np.outer(sA, sA) / k_act if math.isfinite(k_act) else np.zeros((6, 6))
        C_dist = arc_compliance_base(design.R, design.a, v, w)
        C_prox = arc_compliance_base(design.R, design.a, u[leg], v)
        np.testing.assert_allclose(C_leg[leg] - C_act - C_dist, C_prox, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(C1[0, leg], C_prox, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(C2[0, leg], C_dist, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(arc_compliance_base(design.R, design.a, v, u[leg]), C_prox, atol=1e-11 * scale)
        # the same as the local closed form turned by a frame built here
        z = unit(np.cross(u[leg], v))
        F = np.column_stack([u[leg], np.cross(z, u[leg]), z])
        C_loc = arc_compliance(design.R, design.alpha1, design.a, E, G)
        np.testing.assert_allclose(rotate_compliance(C_loc, F), C_prox, rtol=0, atol=1e-11 * scale)
        # Eq. B.2: top-left block of [[C_leg, J_q], [J_q^T, 0]]^-1, J_q = [[0, 0], [v, w]]
        Jq = np.column_stack([np.r_[np.zeros(3), v], np.r_[np.zeros(3), w]])
        kkt = np.linalg.inv(np.block([[C_leg[leg], Jq], [Jq.T, np.zeros((2, 2))]]))[:6, :6]
        np.testing.assert_allclose(K_leg[leg], kkt, rtol=0, atol=1e-9 * np.abs(kkt).max())


def test_quarter_circle_proximal_link_cantilever() -> None:
    """alpha1 = 90 deg: the proximal link is a quarter circle clamped at R u_i, whose tangent there is
    v_i. A tip force F v_i deflects the tip R v_i by pi F R^3 / (4 E I) along v_i and by F R^3 / (2 E I) along
    +u_i (the arc opens); a tip moment M (u_i x v_i) turns it by M R (pi/2) / (E I). Slender arc
    (a/R = 0.005): bending dominates, the full model agrees to 1e-4."""
    d = Design.from_degrees(90.0, 80.0, 70.0, 0.001, 0.2, gamma=35.0)
    v = v_axes(d, np.array([[0.3, -1.0, 2.0]]))
    w = v_axes(Design.from_degrees(30.0, 80.0, 70.0, 0.001, 0.2, gamma=35.0), np.array([[1.0, 0.5, -0.5]]))
    C1, _ = link_compliances(d, v, w)
    u = eq2_u(d.gamma)
    EI = E * d.a**4 / 12.0
    F = 1.0
    for leg in range(3):
        vl = v[0, leg]
        assert abs(u[leg] @ vl) < 1e-12
        tip = d.R * vl
        X = np.eye(6)
        X[3:, :3] = skew(tip)  # tip wrench [F; M_tip] -> [F; M_O]
        C_tip = X.T @ C1[0, leg] @ X  # twist of the tip point
        dx = C_tip @ np.r_[F * vl, np.zeros(3)]
        assert dx[:3] @ vl == pytest.approx(math.pi * F * d.R**3 / (4 * EI), rel=1e-4)
        assert dx[:3] @ u[leg] == pytest.approx(F * d.R**3 / (2 * EI), rel=1e-4)
        b = np.cross(u[leg], vl)
        rot = C_tip @ np.r_[np.zeros(3), b]
        assert rot[3:] @ b == pytest.approx(d.R * (math.pi / 2) / EI, rel=1e-4)


# ----------------------------------------------------------------------------------------- frame model
@pytest.mark.parametrize("k_act", [1e6, 3e4, math.inf])
@pytest.mark.parametrize(
    ("design", "ori"),
    [(AGILE_EYE, (30.0, 20.0, -40.0)), (GENERAL_MIXED, (30.0, 20.0, 10.0)), (GENERAL, (-100.0, 25.0, 60.0))],
    ids=["agile-eye", "mixed", "general"],
)
def test_general_leg_converges_to_the_frame_model(
    design: Design, ori: tuple[float, float, float], k_act: float
) -> None:
    """The frame model of each leg (n = 8, 16, 32, 64 straight Timoshenko elements per link) converges to
    spm_pin's leg stiffness like 1/n^2: error e_n = max |S (K_fe - K) S| / max |S K S|,
    S = diag(R, R, R, 1, 1, 1), each doubling of n divides it by 3.9-4.1 (observed 4.00), e_64 < 2e-4
    (observed 1.0e-4 to 1.4e-4, from 0.7e-2 to 0.9e-2 at n = 8), and the Richardson extrapolation
    (4 K_64 - K_32) / 3 is within 5e-7 of spm_pin's leg stiffness (observed 4e-8 to 5e-8): the frame
    model's limit is spm_pin's result, not merely close to it."""
    s = StiffnessSettings(actuator_stiffness=k_act)
    ik = _ik(design, ori)
    K = leg_stiffness(design, s, ik.v, ik.w)[0]
    u = eq2_u(design.gamma)
    for leg in range(3):
        K_fe = {
            n: frame_leg_stiffness(design.R, design.a, u[leg], ik.v[0, leg], ik.w[0, leg], k_act, n)
            for n in (8, 16, 32, 64)
        }
        errs = [rel_error(K[leg], K_fe[n], design.R) for n in (8, 16, 32, 64)]
        assert all(3.9 < e1 / e2 < 4.1 for e1, e2 in zip(errs, errs[1:], strict=False)), errs
        assert errs[-1] < 2e-4, errs
        assert rel_error(K[leg], (4.0 * K_fe[64] - K_fe[32]) / 3.0, design.R) < 5e-7


def test_general_mechanism_compliance_matches_the_frame_model() -> None:
    """K = sum of the three frame-model legs (64 elements per link) inverted: the Cartesian compliance of the
    Agile Eye and of a general design to 3e-4 (entries scaled by sqrt(diag C); observed 1.2e-4 and 1.3e-4),
    and the worst deflection under the moment box to 3e-4."""
    s = StiffnessSettings()
    corners = 10.0 * np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    wr = np.hstack([np.zeros((8, 3)), corners])
    for design, ori in ((AGILE_EYE, (30.0, 20.0, -40.0)), (GENERAL, (-100.0, 25.0, 60.0))):
        ik = _ik(design, ori)
        u = eq2_u(design.gamma)
        K_fe = sum(
            frame_leg_stiffness(design.R, design.a, u[i], ik.v[0, i], ik.w[0, i], s.actuator_stiffness, 64)
            for i in range(3)
        )
        C_fe = np.linalg.inv(K_fe)
        C = cartesian_compliance(design, s, np.radians(ori))[0]
        assert scaled_error(C_fe, C) < 3e-4
        np.testing.assert_allclose(np.abs(wr @ C.T).max(axis=0), np.abs(wr @ C_fe.T).max(axis=0), rtol=3e-4)


# ----------------------------------------------------------------------------------------- properties
@pytest.mark.parametrize("design", [AGILE_EYE, GENERAL, GENERAL_MIXED], ids=["agile-eye", "general", "mixed"])
def test_general_leg_annihilates_exactly_the_passive_twists(design: Design) -> None:
    """Each leg's stiffness has rank 4: its null space is spanned by the passive twists [0; v_i], [0; w_i];
    the actuated twist [0; u_i] and the translations are resisted."""
    ik = _ik(design, (30.0, 20.0, -40.0) if design is AGILE_EYE else (30.0, 20.0, 10.0))
    K = leg_stiffness(design, StiffnessSettings(), ik.v, ik.w)[0]
    u = eq2_u(design.gamma)
    Sd = S6(design.R)
    for leg in range(3):
        Ks = Sd @ K[leg] @ Sd
        top = np.abs(Ks).max()
        np.testing.assert_allclose(Ks, Ks.T, rtol=0, atol=1e-12 * top)
        ev, vec = np.linalg.eigh(Ks)
        assert np.all(np.abs(ev[:2]) < 1e-10 * ev[-1]) and ev[2] > 1e-6 * ev[-1]
        null = vec[:, :2]
        passive = np.column_stack([np.r_[np.zeros(3), ik.v[0, leg]], np.r_[np.zeros(3), ik.w[0, leg]]])
        # the passive twists lie in the null space, and span it
        assert np.abs(passive - null @ (null.T @ passive)).max() < 1e-8
        assert np.linalg.matrix_rank(passive) == 2
        sA = np.r_[np.zeros(3), u[leg]]
        assert sA @ Ks @ sA > 1e-6 * ev[-1]
        assert np.all(np.diag(Ks)[:3] > 1e-3 * ev[-1])


def test_agile_eye_cartesian_stiffness_is_symmetric_positive_definite_away_from_singularities() -> None:
    """Over a 12 x 6 x 12 grid (tilt <= 45 deg), wherever the legs close and 1/kappa(J) >= 0.1: K symmetric,
    positive definite (smallest scaled eigenvalue > 1e-3 of the largest), K C = I."""
    grid = workspace_grid(12, 6, 12)
    ik = inverse_kinematics(AGILE_EYE, orientation_matrix(grid[:, 0], grid[:, 1], grid[:, 2]))
    ic = inverse_condition(kinematic_jacobian(ik.v, ik.w, u_axes(AGILE_EYE)[None]))
    ok = ik.reachable & (ic >= 0.1)
    assert ok.sum() > 0.8 * len(grid)
    pts = grid[ok]
    K = cartesian_stiffness(AGILE_EYE, StiffnessSettings(), pts)
    np.testing.assert_allclose(K, np.swapaxes(K, -1, -2), rtol=0, atol=1e-12 * np.abs(K).max())
    Sd = S6(AGILE_EYE.R)
    ev = np.linalg.eigvalsh(Sd @ K @ Sd)
    assert np.all(ev[:, 0] > 1e-3 * ev[:, -1])
    C = cartesian_compliance(AGILE_EYE, StiffnessSettings(), pts)
    np.testing.assert_allclose(K @ C, np.broadcast_to(np.eye(6), K.shape), atol=1e-8)


@pytest.mark.parametrize("design", [AGILE_EYE, GENERAL], ids=["agile-eye", "general"])
def test_threefold_symmetry_and_no_continuous_symmetry(design: Design) -> None:
    """Turning the mechanism by delta about z maps leg i onto leg i+1 when delta = 120 or 240 deg: the
    orientation Rz(delta) Q Rz(delta)^T (angles (phi + delta, tilt, sigma); the platform's own relabelling
    Rz(delta)^T brings leg i+1's top joint to where leg i's was) has the compliance
    diag(Rz, Rz) C diag(Rz, Rz)^T. Not for delta = 37 deg, and not the coaxial design's shortcut Rz(delta) Q
    (angles (phi + delta, tilt, sigma + delta)) for any of these delta: the actuated axes u_i are not on the
    z axis."""
    s = StiffnessSettings()
    phi, tilt, sigma = 25.0, 20.0, -40.0
    C0 = cartesian_compliance(design, s, np.radians([phi, tilt, sigma]))[0]
    Q = orientation_matrix(*np.radians([phi, tilt, sigma]))
    for delta in (120.0, 240.0, 37.0):
        Rz = rz(delta)
        sym = np.radians([phi + delta, tilt, sigma])
        np.testing.assert_allclose(orientation_matrix(*sym), Rz @ Q @ Rz.T, atol=1e-14)
        C_rot = rot6(Rz) @ C0 @ rot6(Rz).T
        err = scaled_error(C_rot, cartesian_compliance(design, s, sym)[0])
        if delta == 37.0:
            assert err > 1e-2  # observed 0.5, 1.2
        else:
            assert err < 1e-10  # observed 4e-15
        shortcut = np.radians([phi + delta, tilt, sigma + delta])
        np.testing.assert_allclose(orientation_matrix(*shortcut), Rz @ Q, atol=1e-14)
        assert scaled_error(C_rot, cartesian_compliance(design, s, shortcut)[0]) > 1e-2  # observed 0.4-27
    # the coaxial design with the same links has the continuous symmetry (the shortcut of spm_pin.evaluate)
    coax = Design.from_degrees(*ID_I)
    Cc = cartesian_compliance(coax, s, np.radians([phi, tilt, sigma]))[0]
    Rz = rz(37.0)
    Cc37 = cartesian_compliance(coax, s, np.radians([phi + 37.0, tilt, sigma + 37.0]))[0]
    assert scaled_error(rot6(Rz) @ Cc @ rot6(Rz).T, Cc37) < 1e-10


def test_gamma_to_zero_tends_to_the_coaxial_model() -> None:
    """The coaxial model is the general one at gamma = 0 (its proximal arc also runs from R u_i = -R e_z
    to R v_i): the general design's compliance tends to the coaxial design's linearly in gamma."""
    grid = workspace_grid(4, 4, 4)
    s = StiffnessSettings()
    C_coax = cartesian_compliance(Design.from_degrees(*ID_I), s, grid)
    errs = []
    for gamma in (1e-2, 1e-4, 1e-6):
        C = cartesian_compliance(Design.from_degrees(*ID_I, gamma=gamma), s, grid)
        errs.append(max(scaled_error(C_coax[k], C[k]) for k in range(len(grid))))
    assert errs[-1] < 1e-7, errs
    assert all(0.003 < e2 / e1 < 0.03 for e1, e2 in zip(errs, errs[1:], strict=False)), errs  # ~ gamma


# ----------------------------------------------------------------------------------------- deflections
@pytest.mark.parametrize("moment_set", ["box", "axes"])
def test_worst_deflections_of_a_general_design_on_the_full_grid(moment_set: str) -> None:
    """worst_deflections on the full grid (the path spm_pin.evaluate takes for general designs): per point and
    overall, against K^-1 [0; m] over every box corner (or every axis), with the unreachable points of a
    general design's grid (ID-I's links at gamma = 20 deg reach 5 of 6 points) skipped or raising."""
    s = StiffnessSettings(moment_box=(10.0, 6.0, 3.0), moment_set=moment_set)
    grid = workspace_grid(6, 4, 6)
    ik = inverse_kinematics(GENERAL, orientation_matrix(grid[:, 0], grid[:, 1], grid[:, 2]))
    assert not ik.reachable.all() and ik.reachable.sum() > 0.5 * len(grid)
    with pytest.raises(UnreachableError):
        worst_deflections(GENERAL, s, grid)
    res = worst_deflections(GENERAL, s, grid, skip_unreachable=True)
    np.testing.assert_array_equal(res.reachable, ik.reachable)
    pts = grid[ik.reachable]
    C = cartesian_compliance(GENERAL, s, pts)
    dx = references.worst_deflections_brute_force(C, moment_set, np.array(s.moment_box))
    np.testing.assert_allclose(res.per_point[ik.reachable], dx, rtol=1e-10)
    assert np.all(res.per_point[~ik.reachable] == 0.0)
    np.testing.assert_allclose(res.translation_m, dx[:, :3].max(axis=0), rtol=1e-10)
    np.testing.assert_allclose(res.rotation_rad, dx[:, 3:].max(axis=0), rtol=1e-10)
    g5, g6 = strength_constraints(GENERAL, s, grid)
    assert g5 == pytest.approx(dx[:, :3].max() / s.max_translation - 1.0, rel=1e-10)
    assert g6 == pytest.approx(dx[:, 3:].max() / s.max_rotation - 1.0, rel=1e-10)


# ----------------------------------------------------------------------------------------- CLI
GENERAL_TOML = """
[design]
architecture = "general"
gamma = 10.0
alpha1 = 47.2
alpha2 = 91.7
beta = 88.4
R = 0.1659
a = 0.012

[workspace]
n_phi = 4
n_tilt = 3
n_sigma = 4
tilt_max_deg = 30.0
"""


def test_cli_stiffness_of_a_general_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``spm-pin stiffness CONFIG`` with architecture = "general": the same JSON keys as for the coaxial SPM,
    and the library's values for the general design; the text output runs too."""
    path = tmp_path / "general.toml"
    path.write_text(GENERAL_TOML, encoding="utf-8")
    ori = [30.0, 20.0, 10.0]
    assert cmd.run(argparse.Namespace(config=str(path), orientation=ori, json=True)) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"orientation_deg", "stiffness", "compliance", "worst_deflection", "moment_set"}
    assert set(out["worst_deflection"]) == {"translation_m", "rotation_rad", "at_orientation_deg"}
    d = Design.from_degrees(*ID_I, gamma=10.0)
    s = StiffnessSettings()
    o = np.radians(ori)
    np.testing.assert_allclose(np.array(out["stiffness"]), cartesian_stiffness(d, s, o)[0], rtol=1e-12)
    np.testing.assert_allclose(np.array(out["compliance"]), cartesian_compliance(d, s, o)[0], rtol=1e-12)
    res = worst_deflections(d, s, workspace_grid(4, 3, 4, math.radians(30.0)))
    np.testing.assert_allclose(out["worst_deflection"]["translation_m"], res.translation_m, rtol=1e-12)
    np.testing.assert_allclose(out["worst_deflection"]["rotation_rad"], res.rotation_rad, rtol=1e-12)
    # not the coaxial result
    C_coax = cartesian_compliance(Design.from_degrees(*ID_I), s, o)[0]
    assert scaled_error(C_coax, np.array(out["compliance"])) > 1e-2
    assert cli.main(["stiffness", str(path), "--orientation", "30", "20", "10"]) == 0
    assert "worst deflections over 48 workspace points" in capsys.readouterr().out
