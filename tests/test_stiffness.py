"""Tests of spm_pin.stiffness: arc compliance, VJM legs, K, deflections (Eqs. 27-28, B.1-B.5).

The independent references are written here: straight Timoshenko beam elements (stiffness matrices,
assembly, solve) for the arc, textbook cantilever formulas, the paper's 13-spring form of Eq. B.2, and a
frame finite-element model of the whole mechanism (three discretized legs, revolute joints as linear
constraints, rigid platform) solved with Lagrange multipliers.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import references
import snapshots

from spm_pin.config import stiffness_settings
from spm_pin.design import Design, Material
from spm_pin.errors import ConfigError, UnreachableError
from spm_pin.kinematics import U_AXES, inverse_kinematics, orientation_matrix, workspace_grid
from spm_pin.stiffness import (
    StiffnessSettings,
    arc_compliance,
    arc_stiffness,
    cartesian_compliance,
    cartesian_stiffness,
    leg_stiffness,
    link_compliances,
    solve_spd,
    strength_constraints,
    worst_deflections,
)

E, G = 210e9, 81e9
ID_I = (47.2, 91.7, 88.4, 0.0120, 0.1659)
ID_II = (51.9, 85.0, 88.3, 0.0113, 0.1525)
ID_III = (63.5, 72.2, 89.6, 0.0119, 0.1342)
ORIENTATIONS_DEG = [(0.0, 0.0, 0.0), (30.0, 20.0, 10.0), (120.0, 45.0, -60.0), (-75.0, 35.0, 150.0)]


# ----------------------------------------------------------------------------------------- helpers
def skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def compliance_at_point(C_O: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Compliance about O -> about point p (same axes).

    W_O = X W_p with X = [[I, 0], [p^x, I]], T_p = X^T T_O."""
    X = np.eye(6)
    X[3:, :3] = skew(p)
    return X.T @ C_O @ X


def compliance_at_origin(C_p: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inverse of :func:`compliance_at_point`."""
    Xinv = np.eye(6)
    Xinv[3:, :3] = -skew(p)
    return Xinv.T @ C_p @ Xinv


def scaled_error(C_ref: np.ndarray, C: np.ndarray) -> float:
    """max |C - C_ref| after scaling by sqrt(diag C_ref) on both sides (unit-free, relative)."""
    d = 1.0 / np.sqrt(np.diag(C_ref))
    return float(np.max(np.abs((C - C_ref) * d[:, None] * d[None, :])))


def unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def beam_element(p0: np.ndarray, p1: np.ndarray, a: float, kappa: float = 1.2) -> np.ndarray:
    """12 x 12 global stiffness of a straight Timoshenko beam element, square section a.

    DOFs [u, r] per node, global axes."""
    A, I, J = a * a, a**4 / 12.0, 0.1406 * a**4  # square section, Saint-Venant J (docs/model.md, 'Stiffness model')
    L = float(np.linalg.norm(p1 - p0))
    ex = (p1 - p0) / L
    tmp = np.array([0.0, 0.0, 1.0]) if abs(ex[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    ey = unit(np.cross(tmp, ex))
    ez = np.cross(ex, ey)
    lam = np.array([ex, ey, ez])
    phi = 12.0 * E * I * kappa / (G * A * L * L)
    k = np.zeros((12, 12))
    k[np.ix_([0, 6], [0, 6])] = E * A / L * np.array([[1.0, -1.0], [-1.0, 1.0]])
    k[np.ix_([3, 9], [3, 9])] = G * J / L * np.array([[1.0, -1.0], [-1.0, 1.0]])
    c = E * I / ((1.0 + phi) * L**3)
    kb = c * np.array(
        [
            [12.0, 6 * L, -12.0, 6 * L],
            [6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L],
            [-12.0, -6 * L, 12.0, -6 * L],
            [6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L],
        ]
    )
    k[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] += kb  # bending in local x-y (u_y, r_z)
    S = np.diag([1.0, -1.0, 1.0, -1.0])
    k[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] += S @ kb @ S  # bending in local x-z (u_z, r_y)
    T = np.kron(np.eye(4), lam)
    return T.T @ k @ T


def arc_nodes(R: float, e_start: np.ndarray, e_end: np.ndarray, n_el: int) -> np.ndarray:
    """n_el + 1 points on the great-circle arc of radius R from R e_start to R e_end."""
    x = unit(e_start)
    y = unit(e_end - np.dot(e_end, x) * x)
    ang = math.atan2(np.dot(e_end, y), np.dot(e_end, x))
    s = np.linspace(0.0, ang, n_el + 1)
    return R * (np.cos(s)[:, None] * x + np.sin(s)[:, None] * y)


def assemble(nodes: np.ndarray, a: float, K: np.ndarray, offset: int) -> None:
    for j in range(len(nodes) - 1):
        idx = np.r_[offset + 6 * j : offset + 6 * j + 12]
        K[np.ix_(idx, idx)] += beam_element(nodes[j], nodes[j + 1], a)


def chain_compliance_at_O(R: float, alpha: float, a: float, n_el: int) -> np.ndarray:
    """Arc as a chain of n_el straight elements, clamped at R e_x, compliance of the free end about O."""
    nodes = arc_nodes(R, np.array([1.0, 0.0, 0.0]), np.array([math.cos(alpha), math.sin(alpha), 0.0]), n_el)
    ndof = 6 * (n_el + 1)
    K = np.zeros((ndof, ndof))
    assemble(nodes, a, K, 0)
    Kff = K[6:, 6:]
    F = np.zeros((ndof - 6, 6))
    F[-6:, :] = np.eye(6)
    C_tip = np.linalg.solve(Kff, F)[-6:, :]
    return compliance_at_origin(C_tip, nodes[-1])


def perp_basis(axis: np.ndarray) -> np.ndarray:
    """Two unit vectors perpendicular to ``axis``, (2, 3)."""
    e1 = unit(np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0]))
    return np.array([e1, np.cross(axis, e1)])


def fe_mechanism_compliance(design: Design, k_act: float, ori_deg: tuple[float, float, float], n_el: int) -> np.ndarray:
    """Frame FE model of the whole SPM -> 6 x 6 compliance of the rigid platform about O, [d; phi] per [F; M].

    Per leg: ground -(revolute about u, torsion spring k_act)- proximal arc (n_el Timoshenko elements)
    -(revolute about v at B)- distal arc (n_el elements) -(revolute about w at C)- platform. The platform is a
    6-DOF rigid body [d; phi] at O: the point R w_i of it moves by d + phi x R w_i. Constraints are
    enforced with Lagrange multipliers.
    """
    ori = np.radians(ori_deg)
    ik = inverse_kinematics(design, orientation_matrix(*ori))
    assert ik.reachable[0]
    nn = 2 * (n_el + 1)
    ndof = 3 * 6 * nn + 6
    plat = ndof - 6
    K = np.zeros((ndof, ndof))
    rows: list[np.ndarray] = []

    def row(entries: list[tuple[int, np.ndarray]]) -> None:
        r = np.zeros(ndof)
        for start, coef in entries:
            r[start : start + len(coef)] += coef
        rows.append(r)

    for leg in range(3):
        u, v, w = U_AXES[leg], ik.v[0, leg], ik.w[0, leg]
        off = leg * 6 * nn
        n1 = arc_nodes(design.R, u, v, n_el)
        n2 = arc_nodes(design.R, v, w, n_el)
        assemble(n1, design.a, K, off)
        off2 = off + 6 * (n_el + 1)
        assemble(n2, design.a, K, off2)
        # actuator joint at A (node 0 of the proximal arc): no translation, rotation about u only,
        # with the torsion spring k_act
        for e in np.eye(3):
            row([(off, e)])
        for e in perp_basis(u):
            row([(off + 3, e)])
        if math.isinf(k_act):
            row([(off + 3, u)])
        else:
            K[off + 3 : off + 6, off + 3 : off + 6] += k_act * np.outer(u, u)
        # passive joint at B: last proximal node = first distal node, except the rotation about v
        pB, dB = off + 6 * n_el, off2
        for e in np.eye(3):
            row([(pB, e), (dB, -e)])
        for e in perp_basis(v):
            row([(pB + 3, e), (dB + 3, -e)])
        # passive joint at C: last distal node moves with the platform, except the rotation about w
        dC = off2 + 6 * n_el
        pC = n2[-1]
        for e in np.eye(3):
            # e . (t_C - d - phi x p) = 0, phi x p = -p^x phi
            row([(dC, e), (plat, -e), (plat + 3, e @ skew(pC))])
        for e in perp_basis(w):
            row([(dC + 3, e), (plat + 3, -e)])
    B = np.array(rows)
    nc = B.shape[0]
    kkt = np.zeros((ndof + nc, ndof + nc))
    kkt[:ndof, :ndof] = K
    kkt[:ndof, ndof:] = B.T
    kkt[ndof:, :ndof] = B
    rhs = np.zeros((ndof + nc, 6))
    rhs[plat : plat + 6, :] = np.eye(6)
    sol = np.linalg.solve(kkt, rhs)
    return sol[plat : plat + 6, :]


def S6(R: float) -> np.ndarray:
    """Scaling that gives a 6 x 6 stiffness uniform units [N m]: S K S, S = diag(R, R, R, 1, 1, 1)."""
    return np.diag([R, R, R, 1.0, 1.0, 1.0])


# ----------------------------------------------------------------------------------------- the arc
@pytest.mark.parametrize("alpha_deg", [47.2, 91.7, 150.0])
def test_arc_closed_form_matches_quadrature_of_the_section_resultants(alpha_deg: float) -> None:
    """The closed-form integrals equal a Gauss-Legendre quadrature of the complementary energy density
    (references.arc_compliance_quadrature)."""
    R, a, alpha = 0.15, 0.012, math.radians(alpha_deg)
    C = references.arc_compliance_quadrature(R, alpha, a, E, G)
    np.testing.assert_allclose(arc_compliance(R, alpha, a, E, G), C, rtol=1e-12, atol=1e-12 * np.abs(C).max())


def test_arc_matches_chain_of_straight_beam_elements_and_converges() -> None:
    """Chains of 25..200 straight Timoshenko elements converge to the arc (error ~ 1/n^2, < 1e-3 at 200)."""
    R, alpha, a = 0.1659, math.radians(91.7), 0.012
    C = arc_compliance(R, alpha, a, E, G)
    errors = [scaled_error(C, chain_compliance_at_O(R, alpha, a, n)) for n in (25, 50, 100, 200)]
    assert all(e2 < 0.3 * e1 for e1, e2 in zip(errors, errors[1:], strict=False)), errors  # ~ 1/n^2
    assert errors[-1] < 1e-3, errors
    # the axial and shear terms are resolved: without them the model is further from the chain
    C_eb = arc_compliance(R, alpha, a, E, G, axial_shear=False)
    assert scaled_error(C_eb, chain_compliance_at_O(R, alpha, a, 200)) > 5 * errors[-1]


def test_quarter_circle_cantilever_textbook() -> None:
    """Quarter circle clamped at (R, 0) (tangent e_y there), free end at (0, R).

    Tip load F e_y (along the clamp tangent, radial at the tip): the in-plane bending moment at angle s is
    M(s) = z.((p_tip - p) x F) = -F R cos s, so by unit load the deflection along F is
    int M^2/(EI) R ds / F = F R^3/(EI) int_0^{pi/2} cos^2 = pi F R^3/(4 EI), and across it (unit load e_x,
    m(s) = -R (1 - sin s)) F R^3/(EI) int cos (1 - sin) = F R^3/(2 EI), towards +x (the arc opens).
    A tip moment M e_z rotates the tip by
    M R (pi/2)/(EI). Bending only: compared with ``axial_shear=False`` exactly, and with the full model for a
    slender arc (a/R = 0.005) to 1e-4.
    """
    R, a, F = 1.0, 0.005, 1.0
    EI = E * a**4 / 12.0
    tip = np.array([0.0, R, 0.0])
    for axial_shear, rtol in ((False, 1e-12), (True, 1e-4)):
        C_tip = compliance_at_point(arc_compliance(R, math.pi / 2, a, E, G, axial_shear=axial_shear), tip)
        d = C_tip @ np.array([0.0, F, 0.0, 0.0, 0.0, 0.0])
        assert d[1] == pytest.approx(math.pi * F * R**3 / (4 * EI), rel=rtol)
        assert abs(d[0]) == pytest.approx(F * R**3 / (2 * EI), rel=rtol)
        assert d[0] > 0.0  # the load opens (straightens) the arc: the tip moves towards +x
        rot = C_tip @ np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        assert rot[5] == pytest.approx(R * (math.pi / 2) / EI, rel=rtol)


@pytest.mark.parametrize("alpha_deg", [10.0, 47.2, 90.0, 135.0, 179.0])
def test_arc_compliance_symmetric_positive_definite(alpha_deg: float) -> None:
    C = arc_compliance(0.15, math.radians(alpha_deg), 0.012, E, G)
    np.testing.assert_allclose(C, C.T, rtol=0, atol=0)
    assert np.linalg.eigvalsh(C).min() > 0.0
    np.testing.assert_allclose(arc_stiffness(0.15, math.radians(alpha_deg), 0.012, E, G) @ C, np.eye(6), atol=1e-8)


# ----------------------------------------------------------------------------------------- legs
def _ik(design: Design, ori_deg: tuple[float, float, float]):  # noqa: ANN202
    return inverse_kinematics(design, orientation_matrix(*np.radians(ori_deg)))


@pytest.mark.parametrize("ori", ORIENTATIONS_DEG)
def test_leg_stiffness_annihilates_passive_twists_and_has_rank_4(ori: tuple[float, float, float]) -> None:
    d = Design.from_degrees(*ID_I)
    ik = _ik(d, ori)
    K = leg_stiffness(d, StiffnessSettings(), ik.v, ik.w)[0]
    for leg in range(3):
        Kl = K[leg]
        scale = np.abs(Kl[3:, 3:]).max()
        for axis in (ik.v[0, leg], ik.w[0, leg]):
            twist = np.r_[np.zeros(3), axis]  # revolute through O: [0; axis]
            assert np.abs(Kl @ twist).max() < 1e-9 * scale
        np.testing.assert_allclose(Kl, Kl.T, rtol=1e-12, atol=1e-12 * np.abs(Kl).max())
        ev = np.linalg.eigvalsh(S6(d.R) @ Kl @ S6(d.R))
        assert ev[2] > 1e-6 * ev[-1] and np.all(ev[:2] < 1e-10 * ev[-1]) and ev.min() > -1e-10 * ev[-1]
        assert np.linalg.matrix_rank(S6(d.R) @ Kl @ S6(d.R), tol=1e-9 * ev[-1]) == 4


def _kkt_top_left(C: np.ndarray, Jq: np.ndarray) -> np.ndarray:
    m = Jq.shape[1]
    big = np.block([[C, Jq], [Jq.T, np.zeros((m, m))]])
    return np.linalg.inv(big)[:6, :6]


@pytest.mark.parametrize("k_act", [1e6, 3e4, math.inf])
def test_leg_equals_kkt_form_and_paper_13_spring_form(k_act: float) -> None:
    """Eq. B.2 in two ways: (1) the KKT inverse of the summed link compliances at O (our order);
    (2) literally the paper's J_theta (6 x 13, screws of Eq. B.4 in [rotation; translation] order, springs at
    B and C in the frames (x_i1, v_i, z_i1), (x_i2, w_i, z_i2)) with K_theta = diag(K_act, K_L1, K_L2)
    (Eq. B.5)."""
    d = Design.from_degrees(*ID_I)
    settings = StiffnessSettings(actuator_stiffness=k_act)
    ori = (30.0, 25.0, -40.0)
    ik = _ik(d, ori)
    K_lib = leg_stiffness(d, settings, ik.v, ik.w)[0]
    C1, C2 = link_compliances(d, ik.v, ik.w)
    P = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])  # [rot; trans] <-> [trans; rot]
    for leg in range(3):
        u, v, w = U_AXES[leg], ik.v[0, leg], ik.w[0, leg]
        # (1) KKT of C_leg at O, [translation; rotation]
        C_leg = C1[0, leg] + C2[0, leg]
        if math.isfinite(k_act):
            C_leg = C_leg + np.outer(np.r_[np.zeros(3), u], np.r_[np.zeros(3), u]) / k_act
        Jq = np.column_stack([np.r_[np.zeros(3), v], np.r_[np.zeros(3), w]])
        K1 = _kkt_top_left(C_leg, Jq)
        scale = np.abs(K_lib[leg]).max()
        np.testing.assert_allclose(K_lib[leg], K1, rtol=0, atol=1e-9 * scale)
        # (2) paper's 13-spring form
        b, c = d.R * v, d.R * w
        z1 = unit(np.cross(u, v))
        x1 = unit(np.cross(v, z1))  # tangent at B, (x1, v, z1) right-handed
        z2 = unit(np.cross(v, w))
        x2 = unit(np.cross(w, z2))  # tangent at C
        screws = [np.r_[u, np.zeros(3)]]
        screws += [np.r_[x1, np.cross(b, x1)], np.r_[v, np.zeros(3)], np.r_[z1, np.cross(b, z1)]]
        screws += [np.r_[np.zeros(3), e] for e in (x1, v, z1)]
        screws += [np.r_[x2, np.cross(c, x2)], np.r_[w, np.zeros(3)], np.r_[z2, np.cross(c, z2)]]
        screws += [np.r_[np.zeros(3), e] for e in (x2, w, z2)]
        J_theta = np.column_stack(screws)  # (6, 13), Eq. B.3a
        assert J_theta.shape == (6, 13)

        def link_spring_compliance(
            alpha: float, e0: np.ndarray, e1: np.ndarray, tip: np.ndarray, frame: np.ndarray
        ) -> np.ndarray:
            """Link compliance at its end point, in 'frame' axes, [rot; trans] order (the K_L^-1 of B.5)."""
            z = unit(np.cross(e0, e1))
            rot = np.column_stack([e0, np.cross(z, e0), z])  # local arc frame -> base
            C_loc_tip = compliance_at_point(arc_compliance(d.R, alpha, d.a, E, G), rot.T @ tip)
            T = np.kron(np.eye(2), frame.T @ rot)  # local arc axes -> spring frame axes
            return P @ (T @ C_loc_tip @ T.T) @ P.T

        CL1 = link_spring_compliance(d.alpha1, u, v, b, np.column_stack([x1, v, z1]))
        CL2 = link_spring_compliance(d.alpha2, v, w, c, np.column_stack([x2, w, z2]))
        C_theta = np.zeros((13, 13))  # K_theta^-1 (B.5)
        C_theta[0, 0] = 0.0 if math.isinf(k_act) else 1.0 / k_act
        C_theta[1:7, 1:7] = CL1
        C_theta[7:, 7:] = CL2
        Jq_paper = np.column_stack([np.r_[v, np.zeros(3)], np.r_[w, np.zeros(3)]])  # Eq. B.3b
        K_paper = _kkt_top_left(J_theta @ C_theta @ J_theta.T, Jq_paper)  # Eq. B.2, [rot; trans]
        np.testing.assert_allclose(K_lib[leg], P @ K_paper @ P.T, rtol=0, atol=1e-8 * scale)


# ----------------------------------------------------------------------------------------- mechanism
@pytest.mark.parametrize("k_act", [1e6, math.inf])
@pytest.mark.parametrize("ori", ORIENTATIONS_DEG[:3])
def test_mechanism_agrees_with_frame_finite_element_model(ori: tuple[float, float, float], k_act: float) -> None:
    """A frame FE model of the three legs (40 Timoshenko elements per link, revolutes as constraints,
    rigid platform) gives the VJM compliance of ID-I to 0.2 % (scaled entries)."""
    d = Design.from_degrees(*ID_I)
    C_fe = fe_mechanism_compliance(d, k_act, ori, 40)
    C = cartesian_compliance(d, StiffnessSettings(actuator_stiffness=k_act), np.radians(ori))[0]
    assert scaled_error(C_fe, C) < 2e-3  # observed about 3e-4 (chords of 40 elements)
    # and the deflection under the worst moment-box corner agrees to 0.5 %
    m = 10.0 * np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    wr = np.hstack([np.zeros((8, 3)), m])
    np.testing.assert_allclose(np.abs(wr @ C.T).max(axis=0), np.abs(wr @ C_fe.T).max(axis=0), rtol=5e-3)


def test_mechanism_stiffness_symmetric_positive_definite_over_the_workspace() -> None:
    d = Design.from_degrees(*ID_I)
    grid = workspace_grid(6, 5, 6)
    K = cartesian_stiffness(d, StiffnessSettings(), grid)
    assert K.shape == (len(grid), 6, 6)
    np.testing.assert_allclose(K, np.swapaxes(K, -1, -2), rtol=1e-12, atol=1e-12 * np.abs(K).max())
    Ks = S6(d.R) @ K @ S6(d.R)
    ev = np.linalg.eigvalsh(Ks)
    assert np.all(ev[:, 0] > 1e-4 * ev[:, -1])
    C = cartesian_compliance(d, StiffnessSettings(), grid)
    np.testing.assert_allclose(np.einsum("nij,njk->nik", K, C), np.broadcast_to(np.eye(6), K.shape), atol=1e-8)


def test_batched_equals_one_at_a_time() -> None:
    d = Design.from_degrees(*ID_II)
    ori = np.radians(np.array(ORIENTATIONS_DEG))
    K = cartesian_stiffness(d, StiffnessSettings(), ori)
    for k, o in enumerate(ori):
        np.testing.assert_allclose(K[k], cartesian_stiffness(d, StiffnessSettings(), o)[0], rtol=1e-13, atol=1e-6)


def test_stiffness_loses_rank_approaching_a_singularity() -> None:
    """alpha2 = pi - alpha1 - beta puts u, v_i, w_i in one plane in every leg at the home orientation (b_i = 0
    in all legs; then a_i . u = 0 for all i, so also det A = 0: a parallel singularity). With
    alpha2 = 75 deg + delta the smallest relative eigenvalue of K goes to 0 like delta."""
    ratios = []
    for delta in (4.0, 1.0, 0.25, 0.0625):
        d = Design.from_degrees(45.0, 75.0 + delta, 60.0, 0.01, 0.15)
        K = cartesian_stiffness(d, StiffnessSettings(), np.zeros(3))[0]
        ev = np.linalg.eigvalsh(S6(d.R) @ K @ S6(d.R))
        assert ev[0] > 0.0
        ratios.append(ev[0] / ev[-1])
    assert all(r2 < 0.35 * r1 for r1, r2 in zip(ratios, ratios[1:], strict=False)), ratios
    assert ratios[-1] < 1e-4
    # the twist it loses is the rotation about the common actuated axis u = -z
    ev, vec = np.linalg.eigh(S6(d.R) @ K @ S6(d.R))
    assert abs(vec[5, 0]) > 0.99


def test_singular_stiffness_gives_finite_large_compliance() -> None:
    d = Design.from_degrees(45.0, 75.0 + 1e-9, 60.0, 0.01, 0.15)
    C = cartesian_compliance(d, StiffnessSettings(actuator_stiffness=math.inf), np.zeros(3), check_reachable=False)
    assert np.all(np.isfinite(C))
    assert (
        C[0, 5, 5] > 1e3 * cartesian_compliance(Design.from_degrees(*ID_I), StiffnessSettings(), np.zeros(3))[0, 5, 5]
    )
    # an exactly singular K (rank 4)
    K = np.zeros((2, 6, 6))
    K[:, :4, :4] = np.eye(4)
    K[1] = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    X = solve_spd(K, np.broadcast_to(np.eye(6), K.shape).copy())
    assert np.all(np.isfinite(X)) and X[0, 5, 5] > 1e12
    np.testing.assert_allclose(X[1], np.diag(1.0 / np.arange(1.0, 7.0)), rtol=1e-12)


def _inverse_extended(K: np.ndarray) -> np.ndarray:
    """K^-1 of a stack (n, 6, 6) by Gauss-Jordan elimination with partial pivoting in numpy's long double
    (64-bit mantissa on x86): the reference against which the float64 solvers' errors are measured."""
    n = K.shape[0]
    A = np.concatenate([K.astype(np.longdouble), np.broadcast_to(np.eye(6, dtype=np.longdouble), K.shape)], axis=2)
    A = A.copy()
    idx = np.arange(n)
    for c in range(6):
        piv = np.argmax(np.abs(A[:, c:, c]), axis=1) + c
        row = A[idx, piv].copy()
        A[idx, piv] = A[:, c]
        A[:, c] = row / row[:, c : c + 1]
        for r in range(6):
            if r != c:
                A[:, r] -= A[:, r, c : c + 1] * A[:, c]
    return A[:, :, 6:]


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18, reason="needs an extended-precision long double")
@pytest.mark.parametrize(
    "x",
    [
        ID_I,
        ID_III,
        (95.16103365472665, 97.14203158349983, 81.77609302281495, 0.02968816344395584, 0.21137221318821525),
        (60.0, 70.0, 90.0, 0.01, 0.2, 35.0),  # a general SPM
    ],
)
def test_moment_compliance_is_as_accurate_as_a_pivoted_solve(x: tuple[float, ...]) -> None:
    """moment_compliance (block elimination, Eq. 27) against the inverse of the same K in extended precision
    over the grid: at every point its error (relative to the point's largest entry) is within 1e-12 or twice
    that of solve_spd (pivoted LU). The third design, whose rotation deflection reaches 1e4 rad, and the
    general one have points near a singularity, which moment_compliance hands to solve_spd."""
    from spm_pin.stiffness import mechanism_stiffness, moment_compliance
    from spm_pin.stiffness.vjm import _condensed, _summed_blocks

    d = Design.from_degrees(*x[:5], **({"gamma": x[5]} if len(x) > 5 else {}))
    st = StiffnessSettings()
    grid = workspace_grid(12, 10, 12)
    ik = inverse_kinematics(d, orientation_matrix(*grid.T))
    v, w = ik.v[ik.reachable], ik.w[ik.reachable]
    K = mechanism_stiffness(d, st, v, w)
    exact = _inverse_extended(K)[:, :, 3:]
    rhs = np.zeros((len(K), 6, 3))
    rhs[:, 3:, :] = np.eye(3)

    def error(C: np.ndarray) -> np.ndarray:
        return np.asarray(np.abs(C - exact).max(axis=(1, 2)) / np.abs(exact).max(axis=(1, 2)), dtype=float)

    err, err_lu = error(moment_compliance(d, st, v, w)), error(solve_spd(K, rhs))
    assert np.all(err <= np.maximum(1e-12, 2.0 * err_lu))
    _, ok = _condensed(*_summed_blocks(d, st, v, w))
    assert ok.any() and ok.all() == (x in (ID_I, ID_III))  # the fallback is exercised


def test_rigid_actuator_limit() -> None:
    d = Design.from_degrees(*ID_I)
    ori = np.radians(np.array(ORIENTATIONS_DEG))
    C_inf = cartesian_compliance(d, StiffnessSettings(actuator_stiffness=math.inf), ori)
    C_big = cartesian_compliance(d, StiffnessSettings(actuator_stiffness=1e12), ori)
    C_def = cartesian_compliance(d, StiffnessSettings(), ori)
    for k in range(len(ori)):
        assert scaled_error(C_inf[k], C_big[k]) < 1e-5
        assert scaled_error(C_inf[k], C_def[k]) > 1e-3  # K_act = 1e6 N m/rad is not negligible


def test_doubling_the_section_scales_deflections_by_about_one_sixteenth() -> None:
    grid = workspace_grid(6, 5, 6)
    s = StiffnessSettings(actuator_stiffness=math.inf)
    base = Design.from_degrees(*ID_I)
    thick = Design.from_degrees(*ID_I[:3], 2 * ID_I[3], ID_I[4])
    r1, r2 = worst_deflections(base, s, grid), worst_deflections(thick, s, grid)
    ratio_t = r2.translation_m / r1.translation_m
    ratio_r = r2.rotation_rad / r1.rotation_rad
    np.testing.assert_allclose(ratio_t, 1 / 16, rtol=0.03)
    np.testing.assert_allclose(ratio_r, 1 / 16, rtol=0.03)


def test_stiffer_material_scales_compliance() -> None:
    d = Design.from_degrees(*ID_I)
    d2 = Design.from_degrees(*ID_I, material=Material(E=2 * E, G=2 * G))
    s = StiffnessSettings(actuator_stiffness=math.inf)
    o = np.radians(ORIENTATIONS_DEG[1])
    np.testing.assert_allclose(cartesian_compliance(d2, s, o), 0.5 * cartesian_compliance(d, s, o), rtol=1e-9, atol=0)


# ----------------------------------------------------------------------------------------- deflections
@pytest.mark.parametrize("moment_set", ["box", "axes"])
def test_worst_deflections_equal_brute_force_over_the_moment_set(moment_set: str) -> None:
    d = Design.from_degrees(*ID_I)
    s = StiffnessSettings(moment_box=(10.0, 6.0, 3.0), moment_set=moment_set)
    grid = workspace_grid(4, 4, 4)
    res = worst_deflections(d, s, grid)
    C = cartesian_compliance(d, s, grid)
    dx = references.worst_deflections_brute_force(C, moment_set, np.array(s.moment_box))  # (n, 6), Eq. 27
    np.testing.assert_allclose(res.per_point, dx, rtol=1e-10)
    np.testing.assert_allclose(res.translation_m, dx[:, :3].max(axis=0), rtol=1e-10)
    np.testing.assert_allclose(res.rotation_rad, dx[:, 3:].max(axis=0), rtol=1e-10)
    kt = np.argmax(dx[:, :3].max(axis=1))
    assert dx[kt, :3].max() == pytest.approx(dx[np.all(grid == res.at_translation, axis=1)][0, :3].max())
    kr = np.argmax(dx[:, 3:].max(axis=1))
    assert dx[kr, 3:].max() == pytest.approx(dx[np.all(grid == res.at_rotation, axis=1)][0, 3:].max())
    assert res.moment_set == moment_set


def test_box_exceeds_axes_and_strength_constraints() -> None:
    """g5, g6 (Eq. 28) from their definition, g5 = max|translation| / eps_p - 1 and
    g6 = max|rotation| / eps_r - 1 (eps_p = 1 mm, eps_r = 0.0349 rad, m in the +-10 N m box: paper Sec. 5.2),
    with the deflections of a second stiffness model (references.vjm_compliance: quadrature arc compliances,
    KKT leg assembly, every box corner)."""
    d = Design.from_degrees(*ID_I)
    grid = workspace_grid()
    box = worst_deflections(d, StiffnessSettings(), grid)
    axes = worst_deflections(d, StiffnessSettings(moment_set="axes"), grid)
    assert np.all(box.translation_m >= axes.translation_m) and np.all(box.rotation_rad >= axes.rotation_rad)
    assert np.any(box.translation_m > axes.translation_m)  # the corners do load more than the axes
    dx = references.worst_deflections_brute_force(references.vjm_compliance(d, grid), "box")  # (1440, 6)
    g5, g6 = strength_constraints(d, StiffnessSettings(), grid)
    assert g5 == pytest.approx(dx[:, :3].max() / references.EPS_P - 1.0, rel=1e-9, abs=1e-9)
    assert g6 == pytest.approx(dx[:, 3:].max() / references.EPS_R - 1.0, rel=1e-9, abs=1e-9)
    # ID-I under "box" violates g5, not g6 (docs/validation.md, "The paper's designs (Table 5)"):
    # both signs occur
    assert g5 > 0.0 > g6


@pytest.mark.parametrize(("name", "params"), [("ID-I", ID_I), ("ID-II", ID_II), ("ID-III", ID_III)])
def test_table5_figures(name: str, params: tuple[float, ...]) -> None:
    """The worst translations of the Table 5 designs (12 x 10 x 12 grid, tilt <= 45 deg) quoted in
    docs/validation.md, "The paper's designs (Table 5)": first against the second stiffness model of
    references.vjm_compliance, then against the regression snapshot of spm_pin's own figures
    (tests/snapshots/regression.json, at the tolerance of the quoted figures)."""
    d = Design.from_degrees(*params)
    grid = workspace_grid()
    C_ref = references.vjm_compliance(d, grid)
    for moment_set in ("box", "axes"):
        res = worst_deflections(d, StiffnessSettings(moment_set=moment_set), grid)
        ref = references.worst_deflections_brute_force(C_ref, moment_set)
        np.testing.assert_allclose(res.translation_m, ref[:, :3].max(axis=0), rtol=1e-9)
        np.testing.assert_allclose(res.rotation_rad, ref[:, 3:].max(axis=0), rtol=1e-9)
        recorded = snapshots.snapshot(f"stiffness.max_translation_m.{name}.{moment_set}")
        assert res.translation_m.max() == pytest.approx(recorded, rel=2e-3)
        g5, _ = strength_constraints(d, StiffnessSettings(moment_set=moment_set), grid)
        assert (g5 <= 0.0) == (ref[:, :3].max() <= references.EPS_P)


# ----------------------------------------------------------------------------------------- errors
def test_unreachable_orientation_raises_or_is_skipped() -> None:
    d = Design.from_degrees(*ID_I)
    grid = np.vstack([workspace_grid(3, 3, 3), np.radians([[0.0, 89.0, 0.0]])])
    ik = inverse_kinematics(d, orientation_matrix(*grid[-1]))
    assert not ik.reachable[0]
    with pytest.raises(UnreachableError, match=r"\(0\.000, 89\.000, 0\.000\) deg is unreachable"):
        worst_deflections(d, StiffnessSettings(), grid)
    with pytest.raises(UnreachableError):
        cartesian_stiffness(d, StiffnessSettings(), grid[-1])
    res = worst_deflections(d, StiffnessSettings(), grid, skip_unreachable=True)
    assert np.all(np.isfinite(res.per_point)) and not res.reachable[-1] and np.all(res.per_point[-1] == 0.0)
    ref = worst_deflections(d, StiffnessSettings(), grid[:-1])
    np.testing.assert_allclose(res.translation_m, ref.translation_m)
    g5, g6 = strength_constraints(d, StiffnessSettings(), grid)
    assert math.isfinite(g5) and math.isfinite(g6)


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="design.a"):
        Design.from_degrees(47.2, 91.7, 88.4, 0.0, 0.1659)
    with pytest.raises(ConfigError, match="stiffness.E"):
        Material(E=-1.0)
    with pytest.raises(ConfigError, match="stiffness.E"):
        stiffness_settings({"E": -210e9})
    with pytest.raises(ConfigError, match="stiffness.E"):
        arc_compliance(0.15, 1.0, 0.01, 0.0, G)
    with pytest.raises(ConfigError, match="moment_set"):
        stiffness_settings({"moment_set": "foo"})
    with pytest.raises(ConfigError, match="moment_set"):
        StiffnessSettings(moment_set="foo")
    with pytest.raises(ConfigError, match="stiffness.bogus: unknown key"):
        stiffness_settings({"bogus": 1})
    with pytest.raises(ConfigError, match="moment_box"):
        stiffness_settings({"moment_box": [1.0, 2.0]})
    with pytest.raises(ConfigError, match="moment_box"):
        stiffness_settings({"moment_box": [1.0, -2.0, 3.0]})
    with pytest.raises(ConfigError, match="max_translation"):
        stiffness_settings({"max_translation": 0.0})
    with pytest.raises(ConfigError, match="actuator_stiffness"):
        stiffness_settings({"actuator_stiffness": "stiff"})
    with pytest.raises(ConfigError, match="actuator_stiffness"):
        StiffnessSettings(actuator_stiffness=-1.0)


def test_settings_from_table() -> None:
    s = stiffness_settings(
        {
            "E": 200e9,
            "G": 80e9,
            "actuator_stiffness": "inf",
            "moment_box": [1, 2, 3],
            "moment_set": "axes",
            "max_translation": 2e-3,
            "max_rotation": 0.01,
        }
    )
    assert s == StiffnessSettings(math.inf, (1.0, 2.0, 3.0), "axes", 2e-3, 0.01)
    assert stiffness_settings({}) == StiffnessSettings()
    with pytest.raises(AttributeError):
        s.moment_set = "box"  # type: ignore[misc]


def test_single_leg_serial_singularity_keeps_full_rank() -> None:
    """At the IK boundary of one leg (b_3 -> 0, tilt about 57.3 deg for ID-I at phi = sigma = 0) K stays
    positive definite: null(K) = {[0; omega]: omega in span(v_i, w_i) for all i} is empty unless det A = 0.
    The actuator spring is bypassed there, but the links still carry the moment."""
    d = Design.from_degrees(*ID_I)
    lo, hi = math.radians(45.0), math.radians(60.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inverse_kinematics(d, orientation_matrix(0.0, mid, 0.0)).reachable[0] else (lo, mid)
    ik = _ik(d, (0.0, math.degrees(lo), 0.0))
    b = np.einsum("i,i->", np.cross(U_AXES[2], ik.v[0, 2]), ik.w[0, 2])
    assert abs(b) < 1e-6
    K = cartesian_stiffness(d, StiffnessSettings(), np.array([0.0, lo, 0.0]))[0]
    ev = np.linalg.eigvalsh(S6(d.R) @ K @ S6(d.R))
    assert ev[0] > 1e-3 * ev[-1]
