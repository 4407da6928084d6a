"""Kinematics against a plain per-orientation transcription of the paper's formulas and finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
import references

from spm_pin import kinematics as kin
from spm_pin.design import Design
from spm_pin.errors import SingularityError, UnreachableError


# ----- a plain reference implementation, one orientation at a time, written from the paper -----
def ref_Q(phi: float, tilt: float, sigma: float) -> np.ndarray:
    def rz(a: float) -> np.ndarray:
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(a: float) -> np.ndarray:
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    return rz(phi) @ ry(tilt) @ rz(sigma - phi)  # Eq. 1


def ref_u(i: int, gamma: float = 0.0) -> np.ndarray:
    eta = 2 * i * math.pi / 3
    return np.array([-math.sin(eta) * math.sin(gamma), math.cos(eta) * math.sin(gamma), -math.cos(gamma)])  # Eq. 2


def ref_v(i: int, theta_i: float, a1: float, gamma: float = 0.0) -> np.ndarray:
    eta = 2 * i * math.pi / 3
    se, ce, sg, cg, st, ct = (
        math.sin(eta),
        math.cos(eta),
        math.sin(gamma),
        math.cos(gamma),
        math.sin(theta_i),
        math.cos(theta_i),
    )
    return np.array(  # Eq. 3, general gamma
        [
            -se * sg * math.cos(a1) + (ce * st - se * cg * ct) * math.sin(a1),
            ce * sg * math.cos(a1) + (se * st + ce * cg * ct) * math.sin(a1),
            -cg * math.cos(a1) + sg * ct * math.sin(a1),
        ]
    )


def ref_wstar(i: int, beta: float) -> np.ndarray:
    eta = 2 * i * math.pi / 3
    return np.array([-math.sin(eta) * math.sin(beta), math.cos(eta) * math.sin(beta), math.cos(beta)])  # Eq. 5


def ref_ik_leg(d: Design, Q: np.ndarray, i: int, mode: int) -> float:
    """Solve v_i(theta) . w_i = cos a2 by scanning theta, bisecting; pick the root with sign(b_i) = mode."""
    w = Q @ ref_wstar(i, d.beta)
    f = lambda th: ref_v(i, th, d.alpha1) @ w - math.cos(d.alpha2)  # noqa: E731
    ths = np.linspace(-math.pi, math.pi, 3601)
    vals = [f(t) for t in ths]
    roots = []
    for k in range(len(ths) - 1):
        if vals[k] == 0 or vals[k] * vals[k + 1] < 0:
            lo, hi = ths[k], ths[k + 1]
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if f(lo) * f(mid) <= 0:
                    hi = mid
                else:
                    lo = mid
            roots.append(0.5 * (lo + hi))
    for r in roots:
        b = np.cross(ref_u(i), ref_v(i, r, d.alpha1)) @ w
        if np.sign(b) == mode:
            return r
    raise AssertionError("no root")


def ref_J(d: Design, Q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    rows = []
    for i in range(3):
        v, w = ref_v(i, theta[i], d.alpha1), Q @ ref_wstar(i, d.beta)
        a = np.cross(v, w)  # Eq. 7a
        b = np.cross(ref_u(i), v) @ w  # Eq. 7b
        rows.append(a / b)  # Eq. 8
    return np.array(rows)


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


RNG = np.random.default_rng(7)
ORIENTATIONS = np.column_stack(
    [RNG.uniform(-np.pi, np.pi, 25), RNG.uniform(0.0, np.radians(45), 25), RNG.uniform(-np.pi, np.pi, 25)]
)


def test_orientation_matrix_matches_eq1_and_inverse(id1: Design) -> None:
    Q = kin.orientation_matrix(*ORIENTATIONS.T)
    for k, (p, t, s) in enumerate(ORIENTATIONS):
        np.testing.assert_allclose(Q[k], ref_Q(p, t, s), atol=1e-14)
    back = kin.orientation_angles(Q)
    np.testing.assert_allclose(kin.orientation_matrix(*back.T), Q, atol=1e-12)
    np.testing.assert_allclose(back[:, 1], ORIENTATIONS[:, 1], atol=1e-12)


def test_v_axes_match_general_eq3_at_gamma_zero(id1: Design) -> None:
    theta = RNG.uniform(-np.pi, np.pi, (10, 3))
    V = kin.v_axes(id1, theta)
    for k in range(10):
        for i in range(3):
            np.testing.assert_allclose(V[k, i], ref_v(i, theta[k, i], id1.alpha1), atol=1e-14)
            np.testing.assert_allclose(kin.U_AXES[i], ref_u(i), atol=1e-15)


@pytest.mark.parametrize("mode", [(1, 1, 1), (-1, -1, -1), (1, -1, 1)])
def test_batched_ik_matches_reference_root_finder(id1: Design, mode: tuple[int, int, int]) -> None:
    Q = kin.orientation_matrix(*ORIENTATIONS.T)
    ik = kin.inverse_kinematics(id1, Q, mode)
    assert ik.reachable.all()
    for k in range(0, 25, 5):
        for i in range(3):
            assert angle_diff(ik.theta_in[k, i], ref_ik_leg(id1, Q[k], i, mode[i])) < 1e-9
    _, b = kin.jacobians(ik.v, ik.w, kin.U_AXES)
    assert np.all(np.sign(b) == np.asarray(mode))


def test_batched_jacobian_and_conditioning_match_reference(id1: Design) -> None:
    Q = kin.orientation_matrix(*ORIENTATIONS.T)
    ik = kin.inverse_kinematics(id1, Q)
    J = kin.kinematic_jacobian(ik.v, ik.w, kin.U_AXES)
    ic = kin.inverse_condition(J)
    for k in range(25):
        Jr = ref_J(id1, Q[k], ik.theta_in[k])
        np.testing.assert_allclose(J[k], Jr, atol=1e-12)
        s = np.linalg.svd(Jr, compute_uv=False)
        assert ic[k] == pytest.approx(s[-1] / s[0], abs=1e-10)


def _with_singular_values(sv: tuple[float, float, float], seed: int) -> np.ndarray:
    """U diag(sv) V^T for random orthogonal U, V: a matrix whose 1/kappa is sv_min / sv_max."""
    rng = np.random.default_rng(seed)
    U = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    V = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return U @ np.diag(sv) @ V.T


@pytest.mark.parametrize(
    "sv",
    [
        (1.0, 1.0, 1.0),  # isotropic
        (2.0, 2.0, 1.0),  # double largest
        (2.0, 1.0, 1.0),  # double smallest
        (1.0, 1.0 - 1e-9, 0.3),  # nearly double largest
        (1.0, 0.3, 0.3 * (1 + 1e-9)),  # nearly double smallest
        (1.0, 1e-9, 1e-9),  # two tiny
        (1.0, 1.0, 1e-9),  # one tiny
        (3.0, 0.5, 0.0),  # singular
        (5.0, 2.0, 1.0),  # well separated
    ],
)
def test_inverse_condition_at_repeated_and_tiny_singular_values(sv: tuple[float, float, float]) -> None:
    """The closed form keeps an SVD's accuracy (absolute error ~ eps) where the characteristic polynomial
    alone loses half the digits: at (nearly) repeated singular values, as every coaxial SPM has at tilt 0."""
    J = np.stack([_with_singular_values(sv, seed) for seed in range(20)])
    ic = kin.inverse_condition(J)
    s = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(ic, s[:, 2] / s[:, 0], rtol=0, atol=2e-15)
    np.testing.assert_allclose(ic, min(sv) / max(sv), rtol=0, atol=1e-14)


def test_inverse_condition_of_the_grid_matches_an_svd() -> None:
    """1/kappa over a grid with tilt 0 (repeated singular values) for a coaxial and a general SPM, and random
    designs, against ``numpy.linalg.svd``; zero and non-finite Jacobians give 0."""
    rng = np.random.default_rng(11)
    grid = kin.workspace_grid(12, 10, 12)
    designs = [
        Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659),
        Design.from_degrees(90, 90, 90, 0.01, 0.2, gamma=35.0),
    ]
    designs += [
        Design.from_degrees(rng.uniform(45, 120), rng.uniform(45, 120), rng.uniform(45, 90), 0.01, 0.2, **kw)
        for kw in ({}, {"gamma": 40.0}) * 5
    ]
    checked = 0
    for d in designs:
        ik = kin.inverse_kinematics(d, kin.orientation_matrix(*grid.T))
        J = kin.kinematic_jacobian(ik.v, ik.w, kin.u_axes(d))[ik.reachable]
        J = J[np.all(np.isfinite(J), axis=(1, 2))]
        s = np.linalg.svd(J, compute_uv=False)
        np.testing.assert_allclose(kin.inverse_condition(J), s[:, 2] / s[:, 0], rtol=0, atol=1e-14)
        checked += len(J)
    assert checked > 4000
    odd = np.array([np.zeros((3, 3)), np.full((3, 3), np.nan), np.diag([1.0, np.inf, 1.0])])
    assert np.array_equal(kin.inverse_condition(odd), np.zeros(3))


def test_inverse_condition_of_degenerate_and_extreme_scale_jacobians() -> None:
    """Rank-1 J (no eigenvector from the cross products: the LAPACK fallback), and J scaled to 1e-100 or
    1e+100, where J^T J underflows or overflows (1/kappa does not depend on the scale)."""
    rank1 = np.outer([1.0, 2.0, -1.0], [0.5, 0.0, 3.0])
    assert kin.inverse_condition(np.stack([rank1, np.diag([1.0, 0.0, 0.0])])) == pytest.approx([0.0, 0.0], abs=1e-15)
    J = _with_singular_values((1.0, 0.2, 0.01), 3)
    ic = kin.inverse_condition(np.stack([J, 1e-100 * J, 1e100 * J, 1e-170 * J]))
    np.testing.assert_allclose(ic, 0.01, rtol=1e-13)


def test_ik_axes_match_eq3_of_the_returned_angles() -> None:
    """The IK's v_i, found without trigonometric calls, are Eq. 3 of its input angles, for both
    architectures and every working mode, also where legs cannot close (the clamped angles)."""
    grid = kin.workspace_grid(8, 19, 8, tilt_max=math.pi)  # with phi = 90, sigma = 180 deg
    for d in (
        Design.from_degrees(47.2, 70, 88.4, 0.012, 0.1659),
        Design.from_degrees(60, 70, 90, 0.01, 0.2, gamma=35.0),
    ):
        for mode in ((1, 1, 1), (-1, 1, -1)):
            ik = kin.inverse_kinematics(d, kin.orientation_matrix(*grid.T), mode)
            assert 0 < ik.reachable.sum() < len(grid)
            assert np.all(np.abs(ik.theta_in) <= math.pi)
            V = np.stack([[ref_v(i, th[i], d.alpha1, d.gamma) for i in range(3)] for th in ik.theta_in])
            np.testing.assert_allclose(ik.v, V, rtol=0, atol=1e-14)


def test_ik_then_fk_returns_the_orientation_for_every_working_mode(id1: Design) -> None:
    modes = [(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)]
    for p, t, s in ORIENTATIONS[:4]:
        Q = ref_Q(p, t, s)
        for mode in modes:
            theta = kin.inverse_kinematics(id1, Q[None], mode).theta_in[0]
            sols = kin.forward_kinematics(id1, theta)
            assert len(sols) >= 1
            assert min(np.linalg.norm(S - Q) for S in sols) < 1e-8, mode
            for S in sols:  # every solution closes the loop and is a rotation
                w = kin.w_axes(id1, S[None])[0]
                v = kin.v_axes(id1, theta[None])[0]
                np.testing.assert_allclose(np.einsum("li,li->l", v, w), math.cos(id1.alpha2), atol=1e-10)
                np.testing.assert_allclose(S.T @ S, np.eye(3), atol=1e-10)


def test_fk_of_unassemblable_configuration_is_empty() -> None:
    d = Design.from_degrees(45.0, 45.0, 45.0, 0.01, 0.15)  # cannot reach a tilted platform at all
    assert kin.forward_kinematics(d, [0.0, 0.0, 0.0]).shape == (0, 3, 3)


def test_velocity_equation_against_finite_differences_of_closure(id1: Design) -> None:
    """A omega = B theta_dot (Eq. 6): move the platform along omega, re-solve IK, difference theta."""
    h = 1e-6
    for p, t, s in ORIENTATIONS[:5]:
        Q = ref_Q(p, t, s)
        omega = RNG.normal(size=3)
        ik0 = kin.inverse_kinematics(id1, Q[None])
        K = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
        Qp = (np.eye(3) + h * K + 0.5 * h * h * K @ K) @ Q
        Qm = (np.eye(3) - h * K + 0.5 * h * h * K @ K) @ Q
        thp = kin.inverse_kinematics(id1, Qp[None]).theta_in[0]
        thm = kin.inverse_kinematics(id1, Qm[None]).theta_in[0]
        theta_dot = ((thp - thm + np.pi) % (2 * np.pi) - np.pi) / (2 * h)
        A, b = kin.jacobians(ik0.v, ik0.w, kin.U_AXES)
        np.testing.assert_allclose(A[0] @ omega, b[0] * theta_dot, rtol=1e-6, atol=1e-7)
        J = kin.kinematic_jacobian(ik0.v, ik0.w, kin.U_AXES)[0]
        np.testing.assert_allclose(J @ omega, theta_dot, rtol=1e-6, atol=1e-7)


def test_rate_map_eq9_against_finite_difference_of_Q() -> None:
    h = 1e-6
    for p, t, s in ORIENTATIONS[:8]:
        rates = RNG.normal(size=3)
        ang = np.array([p, t, s])
        Qp, Qm = ref_Q(*(ang + h * rates)), ref_Q(*(ang - h * rates))
        Qd = (Qp - Qm) / (2 * h)
        Wx = Qd @ ref_Q(p, t, s).T  # [omega]x
        omega = np.array([Wx[2, 1], Wx[0, 2], Wx[1, 0]])
        np.testing.assert_allclose(kin.rate_map(p, t)[0] @ rates, omega, atol=1e-8)
        # and Phi_dot by a finite difference of Phi
        Phd = (kin.rate_map(*(ang[:2] + h * rates[:2]))[0] - kin.rate_map(*(ang[:2] - h * rates[:2]))[0]) / (2 * h)
        np.testing.assert_allclose(kin.rate_map_dot(p, t, rates[0], rates[1])[0], Phd, atol=1e-7)


def test_passive_rates_eq14_and_leg_chain(id1: Design) -> None:
    Q = kin.orientation_matrix(*ORIENTATIONS.T)
    ik = kin.inverse_kinematics(id1, Q)
    omega = RNG.normal(size=(25, 3))
    rates = references.leg_joint_rates(ik.v, ik.w, omega)
    J = kin.kinematic_jacobian(ik.v, ik.w, kin.U_AXES)
    np.testing.assert_allclose(rates[..., 0], np.einsum("nij,nj->ni", J, omega), atol=1e-10)  # theta_dot = J omega
    u = kin.U_AXES
    uxw = np.cross(u, ik.w)
    psi_dot_eq14 = np.einsum("nli,ni->nl", uxw, omega) / np.einsum("nli,nli->nl", uxw, ik.v)
    np.testing.assert_allclose(rates[..., 1], psi_dot_eq14, atol=1e-10)


def test_leg_accelerations_against_time_differences(id1: Design) -> None:
    """Joint accelerations of the legs against second differences of the IK joint angles along a motion."""
    h = 1e-4
    t = np.array([0.3 - h, 0.3, 0.3 + h])
    ori = np.column_stack([np.pi * np.cos(t), np.full(3, np.pi / 4), np.pi / 2 * np.cos(t)])
    Q = kin.orientation_matrix(*ori.T)
    ik = kin.inverse_kinematics(id1, Q)
    th = np.unwrap(ik.theta_in, axis=0)
    theta_ddot = (th[2] - 2 * th[1] + th[0]) / h**2
    theta_dot = (th[2] - th[0]) / (2 * h)
    rates_ori = np.array([-np.pi * np.sin(t[1]), 0.0, -np.pi / 2 * np.sin(t[1])])
    acc_ori = np.array([-np.pi * np.cos(t[1]), 0.0, -np.pi / 2 * np.cos(t[1])])
    Phi = kin.rate_map(ori[1, 0], ori[1, 1])[0]
    Phid = kin.rate_map_dot(ori[1, 0], ori[1, 1], rates_ori[0], rates_ori[1])[0]
    omega = Phi @ rates_ori
    omega_dot = Phi @ acc_ori + Phid @ rates_ori
    v, w = ik.v[1:2], ik.w[1:2]
    rates = references.leg_joint_rates(v, w, omega[None])
    acc = references.leg_joint_accelerations(v, w, omega[None], omega_dot[None], rates)
    np.testing.assert_allclose(rates[0, :, 0], theta_dot, rtol=1e-5)
    np.testing.assert_allclose(acc[0, :, 0], theta_ddot, rtol=1e-3, atol=1e-3)
    # platform acceleration from prescribed input accelerations is the inverse map
    od = kin.platform_acceleration(v, w, omega[None], theta_dot[None], theta_ddot[None], kin.U_AXES)
    np.testing.assert_allclose(od[0], omega_dot, rtol=1e-3, atol=1e-3)


def test_id1_min_inverse_condition_matches_table5(id1: Design) -> None:
    """Paper Table 5, ID-I: min 1/kappa(J) = 0.253 over tilt <= 45 deg (fine grid)."""
    g = kin.workspace_grid(36, 46, 36)
    ik = kin.inverse_kinematics(id1, kin.orientation_matrix(*g.T))
    assert ik.reachable.all()
    ic = kin.inverse_condition(kin.kinematic_jacobian(ik.v, ik.w, kin.U_AXES))
    assert round(float(ic.min()), 3) == 0.253


def test_conditioning_depends_only_on_tilt_and_sigma_minus_phi(id1: Design) -> None:
    ori = ORIENTATIONS[:6]
    shift = 0.7
    ic = lambda o: kin.inverse_condition(  # noqa: E731
        kin.kinematic_jacobian(
            *(lambda r: (r.v, r.w, kin.U_AXES))(kin.inverse_kinematics(id1, kin.orientation_matrix(*o.T)))
        )
    )
    moved = ori + np.array([shift, 0.0, shift])
    np.testing.assert_allclose(ic(ori), ic(moved), atol=1e-12)


def test_unit_gaps_are_azimuth_distances(id1: Design) -> None:
    """Sliding unit i sits at the azimuth of v_i on the guide; the gap is the shortest arc between neighbours
    (computed here from the axes with atan2, not from the code's azimuth formula)."""
    theta = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, -0.2], [1.0, 1.2, 2.9]])
    gaps = kin.min_unit_gap(theta)
    assert gaps[0] == pytest.approx(2 * np.pi / 3)
    V = kin.v_axes(id1, theta)
    for k in range(3):
        az = sorted(math.degrees(math.atan2(V[k, i, 1], V[k, i, 0])) % 360 for i in range(3))
        expected = min(az[1] - az[0], az[2] - az[1], 360 - az[2] + az[0])
        assert np.degrees(gaps[k]) == pytest.approx(expected)


def test_unreachable_orientation_names_it() -> None:
    d = Design.from_degrees(45.0, 45.0, 60.0, 0.01, 0.15)
    with pytest.raises(UnreachableError, match=r"\(phi, tilt, sigma\) = \(0.000, 60.000, 0.000\) deg"):
        kin.solve_ik(d, np.radians([0.0, 60.0, 0.0]))
    ik = kin.inverse_kinematics(d, kin.orientation_matrix([0.0], [np.radians(60)], [0.0]))
    assert not ik.reachable[0] and np.isfinite(ik.excess).all() and ik.excess.max() > 0


def test_tracker_passes_the_serial_singularity_of_the_validation(table1: Design) -> None:
    """Table 1: constant input speeds [-6, -5, -7] rad/s from [0, pi/6, 0]; along the tracked motion leg 2
    meets b_2 = 0 (docs/validation.md, 'The validation motion (Sec. 5.1)'). The event is checked against b_i
    of Eq. 7b computed here (ref_v, ref_wstar) along the tracked orientations, which close all three loops."""
    ori0 = np.array([0.0, np.pi / 6, 0.0])  # Table 1
    th0 = kin.solve_ik(table1, ori0)
    t = np.arange(0.0, 0.3, 0.0005)
    path = th0 + np.outer(t, [-6.0, -5.0, -7.0])  # Table 1
    Q = kin.track_forward(table1, path, kin.orientation_matrix(*ori0)[0], t)
    ev = kin.serial_events(table1, path, Q, t)
    states = list(zip(Q, path, strict=True))
    v_ref = [[ref_v(i, th[i], table1.alpha1) for i in range(3)] for _, th in states]
    w_ref = [[Qk @ ref_wstar(i, table1.beta) for i in range(3)] for Qk, _ in states]
    b = np.array([[np.cross(ref_u(i), v[i]) @ w[i] for i in range(3)] for v, w in zip(v_ref, w_ref, strict=True)])
    closure = np.array([[v[i] @ w[i] for i in range(3)] for v, w in zip(v_ref, w_ref, strict=True)])
    np.testing.assert_allclose(closure, math.cos(table1.alpha2), atol=1e-10)
    flips = [(leg, int(k)) for leg in range(3) for k in np.flatnonzero(np.sign(b[1:, leg]) * np.sign(b[:-1, leg]) < 0)]
    assert len(flips) == 1 and flips[0][0] == 1  # leg 2 only, once
    k = flips[0][1]
    assert [e["leg"] for e in ev] == [2]
    assert t[k] <= ev[0]["time"] <= t[k + 1]
    # continuity: successive orientations differ by a small rotation, closure holds everywhere
    steps = np.arccos(np.clip((np.einsum("nij,nij->n", Q[1:], Q[:-1]) - 1) / 2, -1, 1))
    assert steps.max() < 0.02
    v, w = kin.v_axes(table1, path), kin.w_axes(table1, Q)
    np.testing.assert_allclose(np.einsum("nli,nli->nl", v, w), math.cos(table1.alpha2), atol=1e-10)


def test_tracker_stops_at_a_parallel_singularity(table1: Design) -> None:
    ori0 = np.radians([0.0, 30.0, 0.0])
    th0 = kin.solve_ik(table1, ori0)
    t = np.arange(0.0, 3.0, 0.0005)
    path = th0 + np.outer(t, [-6.0, -5.0, -7.0])
    with pytest.raises(SingularityError, match="parallel singularity at t = "):
        kin.track_forward(table1, path, kin.orientation_matrix(*ori0)[0], t)


@pytest.mark.parametrize("gamma", [None, 20.0])
def test_ik_of_one_orientation_is_the_batch_s_to_the_last_bit(gamma: float | None) -> None:
    """A command asking for one orientation (solve_ik, the stiffness at a point) gets the numbers the
    evaluation's batches get: w_i = Q w_i* of a single Q goes through the batch's matrix product (a (3, 3) @
    (3, 1) product alone rounds otherwise), and the rest is per orientation."""
    d = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659, gamma=gamma)
    grid = kin.workspace_grid(6, 5, 6)
    Q = kin.orientation_matrix(grid[:, 0], grid[:, 1], grid[:, 2])
    full = kin.inverse_kinematics(d, Q)
    for k in range(len(Q)):
        one = kin.inverse_kinematics(d, Q[k : k + 1])
        for name in ("theta_in", "excess", "w", "v"):
            assert np.array_equal(getattr(one, name)[0], getattr(full, name)[k]), (k, name)
