"""Tests of spm_pin.model: the Pinocchio tree, its in-place update, the URDF path, the loop closures and the
mechanism state -> (q, v, a) maps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import references

from spm_pin import kinematics as K
from spm_pin.design import Design
from spm_pin.dynamics import eq30_trajectory
from spm_pin.inertia import STUB_MASS, mass_properties
from spm_pin.model import SpmModel, joint_name


def _id1() -> Design:
    return Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)


def _table1() -> Design:
    return Design.from_degrees(60.0, 75.0, 75.0, 0.010, 0.11)


def _random_states(design: Design, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """n reachable orientations (tilt <= 40 deg) and their inputs."""
    rng = np.random.default_rng(seed)
    out_Q, out_th = [], []
    while len(out_Q) < n:
        ori = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.7), rng.uniform(-np.pi, np.pi)])
        Q = K.orientation_matrix(*ori)
        ik = K.inverse_kinematics(design, Q)
        A, b = K.jacobians(ik.v, ik.w, K.u_axes(design))
        if ik.reachable[0] and np.min(np.abs(b)) > 0.05 and abs(np.linalg.det(A[0])) > 0.05:
            out_Q.append(Q[0])
            out_th.append(ik.theta_in[0])
    return np.array(out_Q), np.array(out_th)


#: both paths have massless stubs (spm_pin.urdf.STUB_MASS = 0): compared as tightly as the other bodies
STUB_TOL = 1e-12


def _assert_same_model(a: pin.Model, b: pin.Model, tol: float = 1e-12) -> None:
    """Joint names/placements, inertias, frame placements (by name) and joint frames by FK at random q."""
    assert a.nq == b.nq == 9 and a.nv == b.nv == 9
    for j in range(1, a.njoints):
        name = a.names[j]
        jb = b.getJointId(name)
        assert jb < b.njoints, f"joint {name} missing"
        assert a.names[a.parents[j]] == b.names[b.parents[jb]]
        np.testing.assert_allclose(a.jointPlacements[j].homogeneous, b.jointPlacements[jb].homogeneous, atol=tol)
        stub = name in ("leg2_xi", "leg3_xi")
        np.testing.assert_allclose(a.inertias[j].matrix(), b.inertias[jb].matrix(), atol=STUB_TOL if stub else tol)
    names_b = {f.name for f in b.frames}
    compared = set()
    for f in a.frames:
        if f.type == pin.FrameType.FIXED_JOINT:  # universe, and the URDF's fixed joints of the closure links
            continue
        compared.add(f.name)
        assert f.name in names_b, f"frame {f.name} missing"
        fb = b.frames[b.getFrameId(f.name)]
        assert a.names[f.parentJoint] == b.names[fb.parentJoint], f.name
        np.testing.assert_allclose(f.placement.homogeneous, fb.placement.homogeneous, atol=tol)
    # the frames the loop closures and the dynamics use were among those compared
    assert {"platform", "leg2_stub", "leg3_stub", "closure2_platform", "closure3_stub"} <= compared
    rng = np.random.default_rng(3)
    da, db = a.createData(), b.createData()
    for _ in range(5):
        qa = rng.uniform(-np.pi, np.pi, a.nq)
        qb = np.zeros(b.nq)
        for j in range(1, a.njoints):
            qb[b.joints[b.getJointId(a.names[j])].idx_q] = qa[a.joints[j].idx_q]
        pin.forwardKinematics(a, da, qa)
        pin.forwardKinematics(b, db, qb)
        for j in range(1, a.njoints):  # checks the joint axes
            np.testing.assert_allclose(da.oMi[j].homogeneous, db.oMi[b.getJointId(a.names[j])].homogeneous, atol=1e-12)


def test_tree_structure_and_masses() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    m = spm.model
    assert [m.names[j] for j in range(1, m.njoints)] == [
        joint_name(i, k) for i in range(3) for k in ("theta", "psi", "xi")
    ]
    mp = mass_properties(d)
    total = sum(m.inertias[j].mass for j in range(1, m.njoints))
    assert total == pytest.approx(mp.total + 2 * STUB_MASS, rel=1e-12)
    # platform COM at R cos(beta) on the platform z axis, stubs of negligible mass
    np.testing.assert_allclose(m.inertias[spm.platform_joint].lever, [0, 0, d.R * np.cos(d.beta)], atol=1e-15)
    for leg in (1, 2):
        assert m.inertias[int(spm.joint_ids[leg, 2])].mass == STUB_MASS


def test_inertia_about_o_in_world_matches_design_frames() -> None:
    """The link-frame inertias, moved to the world, equal the body-frame inertias about O of
    docs/conventions.md, 'Body frames'."""
    d = _id1()
    spm = SpmModel.build(d)
    mp = mass_properties(d)
    Q, th = _random_states(d, 1, seed=5)
    q = spm.configuration(Q, th)[0]
    pin.forwardKinematics(spm.model, spm.data, q)
    v = K.v_axes(d, th)[0]
    w = K.w_axes(d, Q)[0]
    u = K.U_AXES[0]
    for i in range(3):
        # distal: e_x = (v + w)/|.|, e_z = v x w/|.|, e_y = e_z x e_x (docs/conventions.md, 'Body frames')
        ex = (v[i] + w[i]) / np.linalg.norm(v[i] + w[i])
        ez = np.cross(v[i], w[i]) / np.linalg.norm(np.cross(v[i], w[i]))
        E = np.column_stack([ex, np.cross(ez, ex), ez])
        Y = spm.data.oMi[int(spm.joint_ids[i, 1])].act(spm.model.inertias[int(spm.joint_ids[i, 1])])
        I_o = Y.inertia + Y.mass * (Y.lever @ Y.lever * np.eye(3) - np.outer(Y.lever, Y.lever))
        np.testing.assert_allclose(I_o, E @ mp.distal.about_origin() @ E.T, atol=1e-12)
        np.testing.assert_allclose(Y.lever, E @ mp.distal.com, atol=1e-14)
        hx = (u + v[i]) / np.linalg.norm(u + v[i])
        hz = np.cross(u, v[i]) / np.linalg.norm(np.cross(u, v[i]))
        H = np.column_stack([hx, np.cross(hz, hx), hz])
        Y = spm.data.oMi[int(spm.joint_ids[i, 0])].act(spm.model.inertias[int(spm.joint_ids[i, 0])])
        np.testing.assert_allclose(Y.lever, H @ mp.slider.com, atol=1e-14)


def test_update_in_place_equals_fresh_build() -> None:
    """The fast path (update in place; timed in benchmarks/bench_dynamics.py) matches a fresh build."""
    spm = SpmModel.build(_table1())
    d = _id1()
    spm.update(d)
    _assert_same_model(spm.model, SpmModel.build(d).model)
    fresh = SpmModel.build(d)
    for cm_a, cm_b in zip(spm.constraint_models, fresh.constraint_models, strict=True):
        np.testing.assert_allclose(cm_a.joint1_placement.homogeneous, cm_b.joint1_placement.homogeneous, atol=1e-15)
        np.testing.assert_allclose(cm_a.joint2_placement.homogeneous, cm_b.joint2_placement.homogeneous, atol=1e-15)


def test_updates_in_sequence_and_from_a_urdf_model_equal_fresh_builds() -> None:
    """update writes only what differs from the model's current design (the theta axes of a coaxial SPM, the
    stubs and the constant placements are left as they are): a chain of updates, and a model read from a URDF
    (whose parameters the first update writes in full), end where a fresh build does."""
    targets = [_id1(), Design.from_degrees(70.0, 95.0, 65.0, 0.012, 0.2, working_mode=(1, -1, 1)), _table1()]
    for spm in (SpmModel.build(_table1()), SpmModel.from_urdf(Design.from_degrees(80.0, 80.0, 70.0, 0.01, 0.15))):
        for d in targets:
            spm.update(d)
            _assert_same_model(spm.model, SpmModel.build(d).model)
            fresh = SpmModel.build(d)
            for cm_a, cm_b in zip(spm.constraint_models, fresh.constraint_models, strict=True):
                np.testing.assert_allclose(
                    cm_a.joint2_placement.homogeneous, cm_b.joint2_placement.homogeneous, atol=1e-15
                )


def test_a_built_model_equals_an_updated_one_to_the_last_bit() -> None:
    """A study's worker builds its model from the first design it evaluates and updates it for the next:
    build(d) and build(other).update(d) must give the same bits, or an evaluation depends on the worker's
    history. (Adding a frame adds its zero inertia to its joint's, which rounded the platform's COM of the
    first design below in the last bit; found by a resumed study that differed in one g7.)"""
    rng = np.random.default_rng(4)
    designs = [
        Design.from_degrees(
            56.9032932792129, 88.2139711110023, 88.65084351886296, 0.018670889824329153, 0.14396324690989712
        )
    ]
    designs += [Design.from_degrees(*rng.uniform([45, 45, 60, 0.01, 0.1], [135, 135, 90, 0.02, 0.2])) for _ in range(5)]
    designs += [Design.from_degrees(70.0, 95.0, 65.0, 0.01, 0.2, gamma=20.0)]
    q, v, a = rng.standard_normal((3, 9))
    for d in designs:
        other = Design.from_degrees(60.0, 90.0, 90.0, 0.01, 0.2, gamma=30.0 if d.architecture == "general" else None)
        built, updated = SpmModel.build(d), SpmModel.build(other).update(d)
        for j in range(1, built.model.njoints):
            assert np.array_equal(built.model.inertias[j].matrix(), updated.model.inertias[j].matrix()), j
            assert np.array_equal(
                built.model.jointPlacements[j].homogeneous, updated.model.jointPlacements[j].homogeneous
            )
        tau_b = pin.rnea(built.model, built.data, q, v, a)
        assert np.array_equal(tau_b, pin.rnea(updated.model, updated.data, q, v, a))


def test_urdf_path_gives_the_same_model() -> None:
    for d in (_id1(), Design.from_degrees(60.0, 75.0, 75.0, 0.010, 0.11, working_mode=(1, -1, 1))):
        _assert_same_model(SpmModel.build(d).model, SpmModel.from_urdf(d).model, tol=1e-12)
        _assert_same_model(SpmModel.from_urdf(d).model, SpmModel.build(d).model, tol=1e-12)


@pytest.mark.parametrize("design", [_id1(), _table1()], ids=["ID-I", "table1"])
def test_configuration_fk_equals_Q_and_loops_close(design: Design) -> None:
    spm = SpmModel.build(design)
    Q, th = _random_states(design, 20)
    q = spm.configuration(Q, th)
    assert q.shape == (20, 9)
    np.testing.assert_allclose(q[:, spm.idx_q[:, 0]], th, atol=0)
    for k in range(len(q)):
        pin.framesForwardKinematics(spm.model, spm.data, q[k])
        M = spm.data.oMf[spm.platform_frame]
        np.testing.assert_allclose(M.rotation, Q[k], atol=1e-13)
        np.testing.assert_allclose(M.translation, 0.0, atol=1e-15)
        for leg in (1, 2):  # the stub frame is Q Rz(eta_i)
            S = spm.data.oMf[spm.model.getFrameId(f"leg{leg + 1}_stub")].rotation
            c, s = np.cos(K.ETA[leg]), np.sin(K.ETA[leg])
            np.testing.assert_allclose(S, Q[k] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), atol=1e-13)
    res = spm.closure_residual(q)
    assert res.max_position < 1e-13 and res.max_rotation < 1e-12
    # a perturbed configuration does not close: the residual is a real measurement
    bad = q[0].copy()
    bad[spm.idx_q[1, 1]] += 1e-3
    assert spm.closure_residual(bad).max_rotation > 1e-4


def test_constraint_jacobian_rank_and_admissible_map() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    Q, th = _random_states(d, 10, seed=1)
    q = spm.configuration(Q, th)
    G = spm.admissible_map(Q, th)
    assert q.shape == (10, 9) and G.shape == (10, 9, 3)
    for k in range(len(q)):
        Jc = spm.constraint_jacobian(q[k])
        assert Jc.shape == (12, 9)
        s = np.linalg.svd(Jc, compute_uv=False)
        assert np.linalg.matrix_rank(Jc, tol=1e-9 * s[0]) == 6  # 3 independent rotation rows per weld
        assert s[5] > 1e-3 * s[0]
        np.testing.assert_allclose(Jc @ G[k], 0.0, atol=1e-13)
        assert np.linalg.matrix_rank(G[k]) == 3
        np.testing.assert_allclose(G[k][spm.actuated_v], np.eye(3), atol=1e-14)
        # G spans the null space: same orthogonal projector
        _, _, Vt = np.linalg.svd(Jc)
        N = Vt[6:].T
        Qg, _ = np.linalg.qr(G[k])
        np.testing.assert_allclose(N @ N.T, Qg @ Qg.T, atol=1e-10)


def test_velocity_matches_leg_joint_rates_and_satisfies_constraints() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    Q, th = _random_states(d, 10, seed=2)
    rng = np.random.default_rng(7)
    omega = rng.normal(size=(10, 3))
    v_ax, w_ax = K.v_axes(d, th), K.w_axes(d, Q)
    theta_dot = np.einsum("nij,nj->ni", K.kinematic_jacobian(v_ax, w_ax, K.U_AXES), omega)
    vq = spm.velocity(Q, th, omega, theta_dot)
    np.testing.assert_allclose(vq[:, spm.idx_v], references.leg_joint_rates(v_ax, w_ax, omega), atol=1e-11)
    q = spm.configuration(Q, th)
    for k in range(10):
        Jc = spm.constraint_jacobian(q[k])
        np.testing.assert_allclose(Jc @ vq[k], 0.0, atol=1e-12)
        pin.forwardKinematics(spm.model, spm.data, q[k], vq[k])
        np.testing.assert_allclose(
            spm.data.oMi[spm.platform_joint].rotation @ spm.data.v[spm.platform_joint].angular,
            omega[k],
            atol=1e-12,
        )


def test_constraint_acceleration() -> None:
    """J_c a + gamma = 0 along an Eq. 30 trajectory, gamma = d(J_c)/dt v by central differences; and the
    welded bodies have equal spatial accelerations (Pinocchio's forward kinematics with a)."""
    d = _id1()
    spm = SpmModel.build(d)
    h = 1e-6
    t = np.array([0.4, 1.3, 2.2, 3.9, 5.1])
    tr = eq30_trajectory(d, 2, t=np.concatenate([t - h, t, t + h]))
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    a = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)
    n = len(t)
    for k in range(n):
        km, k0, kp = k, n + k, 2 * n + k
        Jdot = (spm.constraint_jacobian(q[kp]) - spm.constraint_jacobian(q[km])) / (2 * h)
        Jc = spm.constraint_jacobian(q[k0])
        acc = Jc @ a[k0]
        assert np.max(np.abs(acc)) > 1e-2  # the test is not vacuous
        np.testing.assert_allclose(acc + Jdot @ v[k0], 0.0, atol=2e-6)
        pin.forwardKinematics(spm.model, spm.data, q[k0], v[k0], a[k0])
        ref = spm.data.oMi[spm.platform_joint].act(spm.data.a[spm.platform_joint]).vector
        for leg in (1, 2):
            j = int(spm.joint_ids[leg, 2])
            np.testing.assert_allclose(spm.data.oMi[j].act(spm.data.a[j]).vector, ref, atol=1e-11)
        # the platform's angular acceleration is omega_dot
        np.testing.assert_allclose(ref[3:], tr.omega_dot[k0], atol=1e-11)


def test_forward_dynamics_model_has_same_closed_loop_inertia() -> None:
    """The forward-dynamics copy splits the platform inertia over the platform and the stubs: at a closed
    configuration the three pieces sum to the platform's world inertia."""
    d = _id1()
    spm = SpmModel.build(d)
    Q, th = _random_states(d, 1, seed=9)
    q = spm.configuration(Q, th)[0]
    pin.forwardKinematics(spm.model, spm.data, q)
    ref = spm.data.oMi[spm.platform_joint].act(spm.model.inertias[spm.platform_joint]).matrix()
    total = sum(
        spm.data.oMi[int(spm.joint_ids[i, 2])].act(spm.fd_model.inertias[int(spm.joint_ids[i, 2])]).matrix()
        for i in range(3)
    )
    np.testing.assert_allclose(total, ref, atol=1e-14)
