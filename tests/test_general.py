"""The general SPM (gamma != 0, paper Sec. 2): kinematics against a plain transcription of Eqs. 2-8, the
coaxial limit, the 3-fold symmetry, closed forms of the orthogonal SPM (the Agile Eye), and the design inputs.

The reference kinematics here solve each leg's closure v_i(theta_i) . w_i = cos(alpha2) numerically (a scan
and bisection in theta_i), with v_i written out as the paper's Eq. 3, not with spm_pin's closed-form IK.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import references
from references import eq1_orientation as eq1
from references import eq2_u, eq3_v, eq5_w_star

from spm_pin import kinematics as K
from spm_pin.config import design_from_table
from spm_pin.design import BodyMass, Design
from spm_pin.errors import ConfigError

#: the orthogonal SPM: alpha1 = alpha2 = 90 deg, beta = gamma = arccos(1/sqrt(3)) (u_i mutually orthogonal)
ORTHO = math.degrees(math.acos(1.0 / math.sqrt(3.0)))
AGILE_EYE = (90.0, 90.0, ORTHO, 0.01, 0.2)
#: a general design of no special symmetry
GENERAL = (80.0, 100.0, 60.0, 0.012, 0.18)  # reaches the whole tilt <= 45 deg grid
GAMMA = 35.0


def general(x: tuple[float, ...] = GENERAL, gamma: float = GAMMA, mode: tuple[int, int, int] = (1, 1, 1)) -> Design:
    return Design.from_degrees(*x, mode, gamma=gamma)


def plain_ik(design: Design, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """theta_i of each leg in the design's working mode by a scan of v_i(theta) . w_i - cos(alpha2) over 7200
    angles and bisection, and J = B^-1 A (Eqs. 6-8); None where a leg cannot close."""
    g, a1, c2 = design.gamma, design.alpha1, math.cos(design.alpha2)
    thetas, rows = [], []
    grid = np.linspace(-math.pi, math.pi, 7201)
    for i, eta in enumerate(2.0 * math.pi * np.arange(3) / 3.0):
        u, w = eq2_u(eta, g), Q @ eq5_w_star(eta, design.beta)

        def f(th: float, u: np.ndarray = u, w: np.ndarray = w, eta: float = eta) -> float:
            return float(eq3_v(eta, g, a1, th) @ w - c2)

        vals = np.array([f(t) for t in grid])
        roots = []
        for k in np.flatnonzero(np.sign(vals[1:]) * np.sign(vals[:-1]) < 0):
            lo, hi = grid[k], grid[k + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if np.sign(f(mid)) == np.sign(f(lo)) else (lo, mid)
            roots.append(0.5 * (lo + hi))
        chosen = [t for t in roots if np.sign(np.cross(u, eq3_v(eta, g, a1, t)) @ w) == design.working_mode[i]]
        if not chosen:
            return None
        th = chosen[0]
        v = eq3_v(eta, g, a1, th)
        thetas.append(th)
        rows.append(np.cross(v, w) / (np.cross(u, v) @ w))  # a_i / b_i (Eqs. 7, 8)
    return np.array(thetas), np.array(rows)


def wrap(x: np.ndarray) -> np.ndarray:
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


ORIENTATIONS_DEG = [(0, 0, 0), (30, 20, -10), (-120, 40, 50), (170, 10, 90), (60, 45, -150)]


@pytest.mark.parametrize("ori_deg", ORIENTATIONS_DEG)
@pytest.mark.parametrize("mode", [(1, 1, 1), (-1, 1, -1)])
def test_ik_and_jacobian_against_a_plain_transcription(ori_deg: tuple[float, ...], mode: tuple[int, int, int]) -> None:
    design = general(mode=mode)
    Q = eq1(*np.radians(ori_deg))
    ref = plain_ik(design, Q)
    assert ref is not None, "the reference finds no assembly: choose reachable orientations"
    th_ref, J_ref = ref
    ik = K.inverse_kinematics(design, Q[None])
    assert ik.reachable[0]
    np.testing.assert_allclose(wrap(ik.theta_in[0] - th_ref), 0.0, atol=1e-9)
    J = K.kinematic_jacobian(ik.v, ik.w, K.u_axes(design))[0]
    np.testing.assert_allclose(J, J_ref, rtol=1e-8, atol=1e-9)
    s = np.linalg.svd(J_ref, compute_uv=False)
    assert K.inverse_condition(J[None])[0] == pytest.approx(s[-1] / s[0], rel=1e-9)
    np.testing.assert_allclose(K.u_axes(design), [eq2_u(e, design.gamma) for e in K.ETA], atol=1e-15)


def test_ik_then_every_fk_assembly_contains_the_orientation() -> None:
    design = general()
    for ori_deg in ORIENTATIONS_DEG[1:]:
        Q = eq1(*np.radians(ori_deg))
        theta = K.solve_ik(design, np.radians(ori_deg))
        sols = K.forward_kinematics(design, theta)
        assert len(sols) >= 1
        assert min(np.linalg.norm(S - Q) for S in sols) < 1e-9, ori_deg
        for S in sols:  # every assembly closes every leg
            v, w = K.v_axes(design, theta[None]), K.w_axes(design, S[None])
            np.testing.assert_allclose(np.einsum("nli,nli->nl", v, w), math.cos(design.alpha2), atol=1e-10)


def test_velocity_equation_against_finite_differences() -> None:
    """A omega = B theta_dot (Eq. 6), theta_dot by central IK differences along Q(t) = exp(t [omega]) Q0."""
    design = general()
    Q0 = eq1(*np.radians([40.0, 25.0, -30.0]))
    omega = np.array([0.3, -0.7, 0.5])
    h = 1e-6

    def Q_at(t: float) -> np.ndarray:
        ang = np.linalg.norm(omega) * t
        k = omega / np.linalg.norm(omega)
        Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        return (np.eye(3) + math.sin(ang) * Kx + (1 - math.cos(ang)) * Kx @ Kx) @ Q0

    th = [K.inverse_kinematics(design, Q_at(t)[None]).theta_in[0] for t in (-h, h)]
    theta_dot = wrap(th[1] - th[0]) / (2 * h)
    ik = K.inverse_kinematics(design, Q0[None])
    A, b = K.jacobians(ik.v, ik.w, K.u_axes(design))
    np.testing.assert_allclose(A[0] @ omega, b[0] * theta_dot, atol=1e-7)
    # and the coaxial u = -z would not satisfy it: the test distinguishes the axes
    _, b_coax = K.jacobians(ik.v, ik.w, K.U_AXES)
    assert np.max(np.abs(A[0] @ omega - b_coax[0] * theta_dot)) > 1e-3


def test_the_limit_gamma_to_zero_is_the_coaxial_kinematics() -> None:
    x = (47.2, 91.7, 88.4, 0.012, 0.1659)
    coax = Design.from_degrees(*x)
    g = K.workspace_grid(6, 5, 6, math.radians(45.0))
    Q = K.orientation_matrix(*g.T)
    ik_c = K.inverse_kinematics(coax, Q)
    ic_c = K.inverse_condition(K.kinematic_jacobian(ik_c.v, ik_c.w, K.U_AXES))
    for gamma_deg, tol in ((1e-3, 1e-4), (1e-6, 1e-7)):
        gen = Design.from_degrees(*x, gamma=gamma_deg)
        ik_g = K.inverse_kinematics(gen, Q)
        assert np.array_equal(ik_g.reachable, ik_c.reachable)
        np.testing.assert_allclose(wrap(ik_g.theta_in - ik_c.theta_in), 0.0, atol=tol)
        ic_g = K.inverse_condition(K.kinematic_jacobian(ik_g.v, ik_g.w, K.u_axes(gen)))
        np.testing.assert_allclose(ic_g, ic_c, atol=tol)


def test_only_the_three_fold_symmetry_holds() -> None:
    """Turning the mechanism by 120 deg about z relabels the legs: Q -> Rz(120) Q Rz(-120) keeps 1/kappa; a
    coaxial-style z rotation Q -> Rz(g) Q does not (so the evaluator must not use that shortcut)."""
    design = general()
    g = K.workspace_grid(12, 4, 12, math.radians(40.0))
    Q = K.orientation_matrix(*g.T)

    def ic(Qs: np.ndarray) -> np.ndarray:
        ik = K.inverse_kinematics(design, Qs)
        assert ik.reachable.all()
        return K.inverse_condition(K.kinematic_jacobian(ik.v, ik.w, K.u_axes(design)))

    Rz = K.rot_z(2.0 * math.pi / 3.0)
    np.testing.assert_allclose(ic(Rz @ Q @ Rz.T), ic(Q), atol=1e-12)
    assert np.max(np.abs(ic(K.rot_z(math.radians(37.0)) @ Q) - ic(Q))) > 1e-2
    assert np.max(np.abs(ic(Rz @ Q) - ic(Q))) > 1e-2


def test_orthogonal_spm_at_home_has_inverse_condition_one_half() -> None:
    """At Q = I the orthogonal SPM has u_i . w_i = 1/3, v_i = -(u_i x w_i)/sin d (mode +1), so
    J = (9/8)(U - W/3) with U, W the orthonormal triads of the u_i and w_i rows. W U^T is a reflection (the
    two triads have opposite handedness), whose singular values give 1/kappa = (2/3) / (4/3) = 1/2;
    b_i = sin d = sqrt(8)/3."""
    design = Design.from_degrees(*AGILE_EYE, gamma=ORTHO)
    u = K.u_axes(design)
    np.testing.assert_allclose(u @ u.T, np.eye(3), atol=1e-12)
    ik = K.inverse_kinematics(design, np.eye(3)[None])
    A, b = K.jacobians(ik.v, ik.w, u)
    np.testing.assert_allclose(b[0], math.sqrt(8.0) / 3.0, rtol=1e-12)
    W = K.w_star(design.beta)
    np.testing.assert_allclose(A[0] / b[0][:, None], 9.0 / 8.0 * (u - W / 3.0), atol=1e-12)
    assert K.inverse_condition(K.kinematic_jacobian(ik.v, ik.w, u))[0] == pytest.approx(0.5, abs=1e-12)


def test_design_inputs() -> None:
    base = {"alpha1": 60.0, "alpha2": 80.0, "beta": 60.0, "a": 0.01, "R": 0.2}
    d = design_from_table({**base, "architecture": "general", "gamma": 30.0})
    assert d.architecture == "general" and d.gamma == pytest.approx(math.radians(30.0))
    assert d.degrees["gamma"] == pytest.approx(30.0)
    with pytest.raises(ConfigError, match=r"^design.gamma: applies to architecture = \"general\""):
        design_from_table({**base, "gamma": 30.0})
    for bad in (0.0, 90.0, -5.0, 120.0):
        with pytest.raises(ConfigError, match=r"^design.gamma: must lie in \(0, 90\)"):
            design_from_table({**base, "architecture": "general", "gamma": bad})
    with pytest.raises(ConfigError, match=r"^design.gamma: is required"):
        design_from_table({**base, "architecture": "general"})
    with pytest.raises(ConfigError, match=r"^design.architecture: must be one of"):
        design_from_table({**base, "architecture": "planar"})


def test_explicit_mass_inputs() -> None:
    full = BodyMass(1.0, (1e-3, 2e-3, 2.5e-3, 1e-4, 0.0, -2e-4), (0.01, 0.0, 0.02))
    T = np.array(full.tensor)
    np.testing.assert_allclose(T, T.T)
    assert T[0, 1] == 1e-4 and T[1, 2] == -2e-4  # the tensor's entries as URDF writes them
    with pytest.raises(ConfigError, match="each at most the sum of the other two"):
        BodyMass(1.0, (1e-3, 1e-3, 3e-3))
    with pytest.raises(ConfigError, match="3 values"):
        BodyMass(1.0, (1e-3, 1e-3))
    with pytest.raises(ConfigError, match="mass.com"):
        BodyMass(1.0, None, (0.0, 0.0))  # type: ignore[arg-type]


@pytest.mark.parametrize("gamma", [None, 40.0])
def test_a_leg_stretched_flat_closes_for_every_input_angle(gamma: float | None) -> None:
    """alpha1 + alpha2 = 180 deg and w_1 = -u_1: leg 1 spans exactly the angle between u_1 and w_1, so every
    theta_1 closes it (v_1 . w_1 = -v_1 . u_1 = -cos(alpha1) = cos(alpha2)); the IK reports the leg closed,
    with b_1 = 0 (a serial singularity), for both architectures."""
    design = Design.from_degrees(120.0, 60.0, 60.0, 0.01, 0.2, gamma=gamma)
    u1 = K.u_axes(design)[0]
    w1_star = K.w_star(design.beta)[0]
    # the rotation taking w_1* to -u_1 (about their common normal)
    k = np.cross(w1_star, -u1)
    ang = math.atan2(np.linalg.norm(k), float(w1_star @ -u1))
    Q = K.rotation_exp(k / np.linalg.norm(k) * ang)
    np.testing.assert_allclose(Q @ w1_star, -u1, atol=1e-12)
    ik = K.inverse_kinematics(design, Q[None])
    assert ik.excess[0, 0] == 0.0
    for th in np.linspace(-math.pi, math.pi, 7):  # any theta_1 closes leg 1
        v1 = K.v_axes(design, np.array([[th, 0.0, 0.0]]))[0, 0]
        assert v1 @ (Q @ w1_star) == pytest.approx(math.cos(design.alpha2), abs=1e-12)
    _, b = K.jacobians(ik.v, ik.w, K.u_axes(design))
    assert abs(b[0, 0]) < 1e-9


def test_leg_rates_of_a_general_design_against_the_3x3_solve() -> None:
    """The cross-product leg rates (spm_pin) equal the 3 x 3 solve of Eq. 13 with the general u_i, and the
    accelerations the solve of the differentiated Eq. 13."""
    design = general()
    Q = K.orientation_matrix(*np.radians([40.0, 25.0, -30.0]))
    ik = K.inverse_kinematics(design, Q)
    u = references.u_of(design)
    omega, omega_dot = np.array([[0.3, -0.7, 0.5]]), np.array([[1.1, 0.2, -0.4]])
    ref = references.leg_joint_rates(ik.v, ik.w, omega, u)
    got = K.leg_rates_given_inputs(ik.v, ik.w, omega, ref[..., 0], K.u_axes(design))
    np.testing.assert_allclose(got, ref, atol=1e-12)
    th_dot, th_ddot = K.input_rates(ik.v, ik.w, omega, omega_dot, K.u_axes(design))
    np.testing.assert_allclose(th_dot, ref[..., 0], atol=1e-12)
    acc_ref = references.leg_joint_accelerations(ik.v, ik.w, omega, omega_dot, ref, u)
    acc = K.leg_accelerations_given_inputs(ik.v, ik.w, omega, omega_dot, got, th_ddot, K.u_axes(design))
    np.testing.assert_allclose(acc, acc_ref, atol=1e-10)
