"""The closed-loop MJCF of spm_pin.mjcf and ``spm-pin mjcf export``: it loads in MuJoCo closed at home, has
the URDF's bodies, inertias and geometry, loads in Pinocchio with its loop constraints and gives spm_pin's
actuator torques there, and MuJoCo's simulation driven by spm_pin's inverse-dynamics torques follows the
motion.

Figures of the simulation: docs/validation.md, 'MuJoCo'.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from spm_pin import cli
from spm_pin.design import Design
from spm_pin.dynamics import eq30_trajectory, inverse_dynamics
from spm_pin.errors import AssemblyError, UnreachableError
from spm_pin.kinematics import admissible_velocity_map, orientation_matrix, u_axes, v_axes, w_axes
from spm_pin.mjcf import (
    INTEGRATOR,
    JOINTS,
    SOLREF,
    TIMESTEP,
    assembly_joint_angles,
    export_mjcf,
    holding_torques,
    mjcf_string,
)
from spm_pin.model import SpmModel
from spm_pin.paper import TABLE5
from spm_pin.urdf import urdf_string

ID_I = Design.from_degrees(*TABLE5["ID-I"]["x"])
AGILE_EYE = Design.from_degrees(90.0, 90.0, 54.7356, 0.01, 0.15, gamma=54.7356)
GENERAL = Design.from_degrees(70.0, 100.0, 60.0, 0.012, 0.16, gamma=30.0, working_mode=(1, -1, 1))
DESIGNS = {
    **{name: Design.from_degrees(*row["x"]) for name, row in TABLE5.items()},
    "agile-eye": AGILE_EYE,
    "general": GENERAL,
}
#: bound of the closure residual at the assembled configuration [m]
CLOSED = 1e-12


def mj_model(design: Design, orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(mjcf_string(design, orientation))


def closure_residual(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[float, float]:
    """Largest distance [m] between paired closure sites (the URDF frames and the connect points) and largest
    relative rotation [rad] of the frames closure{i}_stub, closure{i}_platform."""
    dist, ang = 0.0, 0.0
    for i in (2, 3):
        for tag in ("", "_x", "_z"):
            a, b = d.site(f"closure{i}_stub{tag}"), d.site(f"closure{i}_platform{tag}")
            dist = max(dist, float(np.linalg.norm(a.xpos - b.xpos)))
        E = d.site(f"closure{i}_stub").xmat.reshape(3, 3).T @ d.site(f"closure{i}_platform").xmat.reshape(3, 3)
        ang = max(ang, rotation_angle(E))
    return dist, ang


def rotation_angle(E: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(E)))


def mj_index(m: mujoco.MjModel) -> tuple[list[int], list[int]]:
    """qpos and dof addresses of JOINTS."""
    return [int(m.jnt_qposadr[m.joint(j).id]) for j in JOINTS], [int(m.jnt_dofadr[m.joint(j).id]) for j in JOINTS]


def by_name(model: pin.Model) -> list[int]:
    """q/v indices of JOINTS in a Pinocchio model (all joints are 1-dof revolutes)."""
    return [model.joints[model.getJointId(j)].idx_q for j in JOINTS]


# ------------------------------------------------------------------------------------------------------
# MuJoCo: structure and assembly
# ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(DESIGNS))
def test_loads_in_mujoco_closed_at_home(name: str) -> None:
    design = DESIGNS[name]
    m = mj_model(design)
    assert (m.nq, m.nv, m.njnt, m.nu, m.neq, m.nkey) == (9, 9, 9, 3, 4, 1)
    assert [m.joint(k).name for k in range(m.njnt)] == list(JOINTS)
    assert all(m.jnt_type[k] == mujoco.mjtJoint.mjJNT_HINGE for k in range(m.njnt))
    # one root body under the world, the base, fixed; every moving body hangs under it
    assert [m.body(b).name for b in range(m.nbody) if m.body_parentid[b] == 0 and b > 0] == ["base"]
    assert m.body_jntnum[m.body("base").id] == 0
    assert all(m.body_rootid[b] == m.body("base").id for b in range(1, m.nbody))
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -9.81])
    assert m.opt.timestep == TIMESTEP and m.opt.integrator == getattr(mujoco.mjtIntegrator, f"mjINT_{INTEGRATOR}")
    for k in range(m.neq):
        assert m.eq_type[k] == mujoco.mjtEq.mjEQ_CONNECT and m.eq_objtype[k] == mujoco.mjtObj.mjOBJ_SITE
        np.testing.assert_allclose(m.eq_solref[k], SOLREF)
    for k, leg in enumerate((1, 2, 3)):
        assert m.actuator(k).name == f"leg{leg}_motor"
        assert m.actuator_trnid[k, 0] == m.joint(f"leg{leg}_theta").id and m.actuator_gear[k, 0] == 1.0
    assert m.ngeom > 0 and np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    # closed at qpos0 and at the keyframe, both the assembled home configuration
    home = assembly_joint_angles(design).ravel()
    qadr, _ = mj_index(m)
    np.testing.assert_allclose(m.qpos0[qadr], home, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.key_qpos[0][qadr], home, rtol=0, atol=1e-15)
    d = mujoco.MjData(m)
    for reset in (lambda: mujoco.mj_resetData(m, d), lambda: mujoco.mj_resetDataKeyframe(m, d, 0)):
        reset()
        mujoco.mj_forward(m, d)
        dist, ang = closure_residual(m, d)
        assert dist < CLOSED and ang < 1e-12, (dist, ang)
        np.testing.assert_allclose(d.xmat[m.body("platform").id].reshape(3, 3), np.eye(3), atol=1e-12)
        assert d.nefc == 12 and np.max(np.abs(d.efc_pos[: d.nefc])) < CLOSED
        J = d.efc_J.reshape(d.nefc, m.nv)
        assert np.linalg.matrix_rank(J, tol=1e-9) == 6  # 4 connects x 3 rows, rank 6: mobility 3


@pytest.mark.parametrize("name", list(DESIGNS))
def test_assembled_at_other_orientations(name: str) -> None:
    """MuJoCo's forward kinematics of qpos0 (the joint angles of spm_pin.kinematics.joint_angles) closes the
    loops and puts the platform at the orientation asked for."""
    design = DESIGNS[name]
    assembled = 0
    for ori in ((0.4, 0.3, -0.2), (-2.0, 0.5, 1.0), (0.3, 0.35, -0.5)):
        try:
            m = mj_model(design, ori)
        except UnreachableError:
            continue
        assembled += 1
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        dist, ang = closure_residual(m, d)
        assert dist < CLOSED and ang < 1e-12, (ori, dist, ang)
        R = d.xmat[m.body("platform").id].reshape(3, 3)
        np.testing.assert_allclose(R, orientation_matrix(*ori)[0], atol=1e-12)
    assert assembled > 0


def test_not_assembled_where_a_leg_cannot_close() -> None:
    with pytest.raises(UnreachableError):  # assembles (tilted), but not at home
        mjcf_string(Design.from_degrees(47.2, 91.7, 30.0, 0.012, 0.1659))


@pytest.mark.parametrize("name", ["ID-I", "agile-eye", "general"])
def test_home_keyframe_holds_the_mechanism(name: str) -> None:
    """The keyframe's ctrl (the holding torques) keeps the mechanism at rest against gravity."""
    design = DESIGNS[name]
    m = mj_model(design)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    np.testing.assert_allclose(d.ctrl, holding_torques(design), rtol=0, atol=0)
    for _ in range(400):  # 0.2 s
        mujoco.mj_step(m, d)
    qadr, _ = mj_index(m)
    assert np.max(np.abs(d.qpos[qadr] - m.key_qpos[0][qadr])) < 1e-8
    if name != "ID-I":  # the coaxial home is balanced (every input torque ~ 0); the general ones are not
        assert np.max(np.abs(holding_torques(design))) > 0.05
        d.ctrl[:] = 0.0
        mujoco.mj_resetData(m, d)
        for _ in range(400):
            mujoco.mj_step(m, d)
        assert np.max(np.abs(d.qpos[qadr] - m.key_qpos[0][qadr])) > 1e-3  # falls without them


def test_holding_torques_are_the_static_inverse_dynamics() -> None:
    from spm_pin.dynamics import Trajectory

    for design in (GENERAL, AGILE_EYE):
        for ori in ((0.0, 0.0, 0.0), (0.4, 0.3, -0.2)):
            th = assembly_joint_angles(design, ori)[:, 0]
            zero = np.zeros((1, 3))
            traj = Trajectory(np.zeros(1), np.array([ori]), orientation_matrix(*ori), zero, zero, th[None], zero, zero)
            ref = inverse_dynamics(SpmModel.build(design), traj).tau[0]
            np.testing.assert_allclose(holding_torques(design, ori), ref, rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------------------------------------------
# the same bodies, inertias and geometry as the URDF
# ------------------------------------------------------------------------------------------------------


def _unfused_urdf(design: Design) -> mujoco.MjModel:
    text = urdf_string(design).replace(
        '<robot name="spm">', '<robot name="spm"><mujoco><compiler fusestatic="false"/></mujoco>', 1
    )
    return mujoco.MjModel.from_xml_string(text)


def _geoms(m: mujoco.MjModel, body: int) -> list[tuple]:
    out = []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == body:
            q = m.geom_quat[g] * (1.0 if m.geom_quat[g][0] >= 0 else -1.0)
            out.append(
                (int(m.geom_type[g]), *np.round(m.geom_size[g], 12), *np.round(m.geom_pos[g], 12), *np.round(q, 9))
            )
    return sorted(out)


def _tensor(m: mujoco.MjModel, body: int) -> np.ndarray:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[body])
    R = R.reshape(3, 3)
    return R @ np.diag(m.body_inertia[body]) @ R.T


@pytest.mark.parametrize("name", ["ID-I", "general"])
def test_same_bodies_inertias_and_geometry_as_the_urdf(name: str) -> None:
    design = DESIGNS[name]
    mj, mu = mj_model(design), _unfused_urdf(design)
    prox = "slider" if design.is_coaxial else "proximal"
    moving = [f"leg{i}_{k}" for i in (1, 2, 3) for k in (prox, "distal")] + ["platform", "leg2_stub", "leg3_stub"]
    for body in ["base", *moving]:
        a, b = mj.body(body).id, mu.body(body).id
        assert _geoms(mj, a) == _geoms(mu, b), body
        if body == "base":
            continue
        assert mj.body_mass[a] == pytest.approx(mu.body_mass[b], rel=1e-14)
        np.testing.assert_allclose(mj.body_ipos[a], mu.body_ipos[b], rtol=0, atol=1e-15)
        np.testing.assert_allclose(_tensor(mj, a), _tensor(mu, b), rtol=1e-12, atol=1e-18)
    # the closure sites sit at the URDF's closure frames
    dj, du = mujoco.MjData(mj), mujoco.MjData(mu)
    qadr_j, _ = mj_index(mj)
    qadr_u, _ = mj_index(mu)
    du.qpos[qadr_u] = mj.qpos0[qadr_j]
    mujoco.mj_forward(mj, dj)
    mujoco.mj_forward(mu, du)
    for i in (2, 3):
        for frame in (f"closure{i}_stub", f"closure{i}_platform"):
            np.testing.assert_allclose(dj.site(frame).xpos, du.body(frame).xpos, atol=1e-15)
            np.testing.assert_allclose(dj.site(frame).xmat, du.body(frame).xmat.ravel(), atol=1e-15)


@pytest.mark.parametrize("name", ["ID-I", "general"])
def test_pinocchio_tree_of_the_mjcf_is_the_urdf_tree(tmp_path: Path, name: str) -> None:
    """Joint order, placements, axes and inertias: RNEA and the closure frames agree at random states."""
    design = DESIGNS[name]
    mjcf_model = pin.buildModelFromMJCF(str(export_mjcf(design, tmp_path / "spm.xml")))
    urdf_model = pin.buildModelFromXML(urdf_string(design))
    assert (mjcf_model.nq, mjcf_model.nv) == (9, 9)  # the three legs: all under the one root body
    assert list(mjcf_model.names)[1:] == list(urdf_model.names)[1:] == list(JOINTS)
    dm, du = mjcf_model.createData(), urdf_model.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v, a = (rng.uniform(-3.0, 3.0, 9) for _ in range(3))
        np.testing.assert_allclose(pin.rnea(mjcf_model, dm, q, v, a), pin.rnea(urdf_model, du, q, v, a), atol=1e-12)
        pin.framesForwardKinematics(mjcf_model, dm, q)
        pin.framesForwardKinematics(urdf_model, du, q)
        for i in (2, 3):
            for frame in (f"closure{i}_stub", f"closure{i}_platform"):
                Mm, Mu = dm.oMf[mjcf_model.getFrameId(frame)], du.oMf[urdf_model.getFrameId(frame)]
                assert Mm.isApprox(Mu, 1e-12), frame


# ------------------------------------------------------------------------------------------------------
# Pinocchio: the loop constraints, the actuator torques
# ------------------------------------------------------------------------------------------------------


@dataclass
class PinMjcf:
    model: pin.Model
    data: pin.Data
    points: pin.StdVec_PointAnchorConstraintModel
    constraints: pin.StdVec_ConstraintModel
    datas: pin.StdVec_ConstraintData

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        pin.forwardKinematics(self.model, self.data, q)
        pin.computeJointJacobians(self.model, self.data, q)
        for cm, cd in zip(self.constraints, self.datas, strict=True):
            cm.calc(self.model, self.data, cd)
        return pin.getConstraintsJacobian(self.model, self.data, self.constraints, self.datas)


def load_pin(path: Path) -> PinMjcf:
    """pin 4.1's current MJCF constraint API: the ``connect`` equalities as PointAnchorConstraintModels."""
    model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(path))
    assert len(points) == 4 and len(frames) == 0
    cms = pin.StdVec_ConstraintModel()
    for cm in points:
        cms.append(pin.ConstraintModel(cm))
    cds = pin.StdVec_ConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    return PinMjcf(model, model.createData(), points, cms, cds)


def test_pinocchio_reads_the_loop_constraints(tmp_path: Path) -> None:
    path = export_mjcf(ID_I, tmp_path / "spm.xml")
    pm = load_pin(path)
    model = pm.model
    legs = {model.getJointId(f"leg{i}_xi"): i for i in (2, 3)}
    plat = model.getJointId("leg1_xi")
    seen = []
    for cm in pm.points:
        assert cm.joint2_id == plat and cm.joint1_id in legs
        seen.append(legs[cm.joint1_id])
    assert sorted(seen) == [2, 2, 3, 3]
    # the keyframe 'home' and qpos0 are the assembled configuration; closed there
    home = model.referenceConfigurations["home"]
    np.testing.assert_allclose(home, model.referenceConfigurations["qpos0"], atol=0)
    np.testing.assert_allclose(home[by_name(model)], assembly_joint_angles(ID_I).ravel(), atol=1e-15)
    pin.framesForwardKinematics(model, pm.data, home)
    for i in (2, 3):
        rel = pm.data.oMf[model.getFrameId(f"closure{i}_stub")].actInv(
            pm.data.oMf[model.getFrameId(f"closure{i}_platform")]
        )
        assert np.linalg.norm(rel.translation) < CLOSED and np.linalg.norm(pin.log3(rel.rotation)) < 1e-12
    J = pm.jacobian(home)
    assert J.shape == (12, 9) and np.linalg.matrix_rank(J, tol=1e-9) == 6
    # the legacy API gives the same closures as CONTACT_3D RigidConstraintModels
    _, legacy = pin.buildModelAndLegacyConstraintsFromMJCF(str(path))
    assert [c.type for c in legacy] == [pin.ContactType.CONTACT_3D] * 4


def test_pinocchio_model_of_the_mjcf_gives_spm_pins_torques(tmp_path: Path) -> None:
    """Eq. 30 trajectory 1 of ID-I, t in [0, 1] s: inverse_dynamics on SpmModel against RNEA on the MJCF tree,
    mapped by joint names, with the admissible-velocity map G, and against the MJCF's own constraints
    (tau_tree = S^T tau_a + J_c^T lambda, the passive rows solved for lambda)."""
    design = ID_I
    traj = eq30_trajectory(design, 1, t=np.linspace(0.0, 1.0, 21))
    spm = SpmModel.build(design)
    ref = inverse_dynamics(spm, traj).tau
    q = spm.configuration(traj.Q, traj.theta_in)
    v = spm.velocity(traj.Q, traj.theta_in, traj.omega, traj.theta_dot)
    a = spm.acceleration(traj.Q, traj.theta_in, traj.omega, traj.omega_dot, traj.theta_dot, traj.theta_ddot)
    src = by_name(spm.model)
    pm = load_pin(export_mjcf(design, tmp_path / "spm.xml"))
    dst = by_name(pm.model)
    G_legs, _ = admissible_velocity_map(v_axes(design, traj.theta_in), w_axes(design, traj.Q), u_axes(design))
    act = [pm.model.joints[pm.model.getJointId(f"leg{i}_theta")].idx_v for i in (1, 2, 3)]
    passive = np.setdiff1d(np.arange(9), act)
    for k in range(len(traj)):
        qm, vm, am = np.zeros(9), np.zeros(9), np.zeros(9)
        qm[dst], vm[dst], am[dst] = q[k, src], v[k, src], a[k, src]
        tau_tree = pin.rnea(pm.model, pm.data, qm, vm, am)
        G = np.zeros((9, 3))
        G[dst] = G_legs[k].reshape(9, 3)  # rows leg1 theta, psi, xi, leg2 ... = JOINTS order
        np.testing.assert_allclose(G.T @ tau_tree, ref[k], rtol=1e-10, atol=1e-12)
        Jc = pm.jacobian(qm)
        assert np.max(np.abs(Jc @ G)) < 1e-12  # G spans the null space of the MJCF's closures
        lam, *_ = np.linalg.lstsq(Jc[:, passive].T, tau_tree[passive], rcond=None)
        np.testing.assert_allclose(tau_tree[act] - Jc[:, act].T @ lam, ref[k], rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------------------------------------------
# MuJoCo follows the prescribed motion
# ------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Tracking:
    orientation: float  # max angle between MuJoCo's platform and the reference [rad]
    inputs: float  # max |theta_i - theta_i,ref| [rad]
    closure: float  # max distance between paired closure sites [m]
    closure_rotation: float  # max relative rotation of the closure frames [rad]
    pd_share: float  # max |PD torque| / max |feed-forward torque|
    tau_max: float  # max |feed-forward torque| [N m]


def track(design: Design, duration: float, kp: float, kd: float, hold: str = "mid") -> Tracking:
    """MuJoCo from the start of Eq. 30 trajectory 1 (at rest), each step's motor torque spm_pin's inverse
    dynamics at the step's midpoint (``hold="mid"``) or start (``"start"``), plus a PD on the inputs."""
    m = mujoco.MjModel.from_xml_string(mjcf_string(design))
    d = mujoco.MjData(m)
    dt = m.opt.timestep
    n = int(round(duration / dt))
    traj = eq30_trajectory(design, 1, t=np.arange(n + 1) * dt)
    spm = SpmModel.build(design)
    shift = 0.5 * dt if hold == "mid" else 0.0
    tau = inverse_dynamics(spm, eq30_trajectory(design, 1, t=np.arange(n) * dt + shift)).tau
    qadr, dadr = mj_index(m)
    q0 = spm.configuration(traj.Q[:1], traj.theta_in[:1])[0]
    v0 = spm.velocity(traj.Q[:1], traj.theta_in[:1], traj.omega[:1], traj.theta_dot[:1])[0]
    d.qpos[qadr], d.qvel[dadr] = q0[by_name(spm.model)], v0[by_name(spm.model)]
    mujoco.mj_forward(m, d)
    th_q, th_v = qadr[0::3], dadr[0::3]
    plat = m.body("platform").id
    err_Q = err_th = res = res_rot = pd_max = 0.0
    for k in range(n):
        pd_tau = kp * (traj.theta_in[k] - d.qpos[th_q]) + kd * (traj.theta_dot[k] - d.qvel[th_v])
        d.ctrl[:] = tau[k] + pd_tau
        mujoco.mj_step(m, d)
        pd_max = max(pd_max, float(np.max(np.abs(pd_tau))))
        err_Q = max(err_Q, rotation_angle(d.xmat[plat].reshape(3, 3).T @ traj.Q[k + 1]))
        err_th = max(err_th, float(np.max(np.abs(d.qpos[th_q] - traj.theta_in[k + 1]))))
        dist, ang = closure_residual(m, d)
        res, res_rot = max(res, dist), max(res_rot, ang)
    tau_max = float(np.max(np.abs(tau)))
    return Tracking(err_Q, err_th, res, res_rot, pd_max / tau_max, tau_max)


#: PD gains on the inputs: kp [N m/rad], kd [N m s/rad] (about 30 rad/s and critical damping for the
#: ~0.04 kg m^2 that an input of ID-I sees)
KP, KD = 40.0, 2.5


@pytest.mark.parametrize(
    ("name", "bound_pd", "bound_open", "bound_share"), [("ID-I", 2e-8, 1e-7, 1e-5), ("general", 5e-7, 3e-6, 1e-4)]
)
def test_mujoco_follows_the_prescribed_motion(
    name: str, bound_pd: float, bound_open: float, bound_share: float
) -> None:
    """0.5 s of Eq. 30 trajectory 1 from rest, spm_pin's inverse-dynamics torques as the motor controls (held
    over each step at their midpoint value), with and without a PD on the inputs: the orientation error [rad],
    the PD's share of the torque and the closure residual; the figures of docs/validation.md, 'MuJoCo'."""
    design = DESIGNS[name]
    pd = track(design, 0.5, KP, KD)
    open_loop = track(design, 0.5, 0.0, 0.0)
    print(f"\n{name} PD: {pd}\n{name} open loop: {open_loop}")
    assert pd.orientation < bound_pd and pd.inputs < 2 * bound_pd, pd
    assert pd.pd_share < bound_share, pd
    assert open_loop.orientation < bound_open and open_loop.inputs < 2 * bound_open, open_loop
    for run in (pd, open_loop):
        assert run.closure < 5e-9 and run.closure_rotation < 5e-8, run


def test_a_torque_held_from_the_step_start_drifts_more() -> None:
    """The same with each step's torque taken at its start: an O(dt) error of the control hold, ~4e-5 rad
    after 0.5 s without the PD, which the PD removes with ~5e-4 of the torque."""
    pd = track(ID_I, 0.5, KP, KD, hold="start")
    open_loop = track(ID_I, 0.5, 0.0, 0.0, hold="start")
    print(f"\nID-I start-of-step hold, PD: {pd}\nopen loop: {open_loop}")
    assert 1e-6 < open_loop.orientation < 1e-4, open_loop
    assert pd.orientation < 2e-6 and pd.pd_share < 2e-3, pd


def test_a_weld_would_not_hold_the_stub(monkeypatch: pytest.MonkeyPatch) -> None:
    """Why the MJCF closes its loops with connects: with a site weld of closure{i}_stub to closure{i}_platform
    instead, MuJoCo regularizes the weld's rotation rows by the stub's huge rotational inverse weight and the
    stub spins about the platform axis (spm_pin/mjcf/writer.py, module docstring)."""
    import re

    import spm_pin.mjcf as mod

    def welded(design: Design, orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> str:
        text = re.sub(r"\s*<connect [^>]*/>", "", mod.mjcf_string(design, orientation))
        welds = "".join(f'<weld site1="closure{i}_stub" site2="closure{i}_platform"/>' for i in (2, 3))
        return text.replace("<equality>", "<equality>" + welds, 1)

    m = mujoco.MjModel.from_xml_string(welded(ID_I))
    assert list(m.eq_type) == [mujoco.mjtEq.mjEQ_WELD] * 2
    assert m.body_invweight0[m.body("leg2_stub").id][1] > 1e8
    monkeypatch.setattr(sys.modules[__name__], "mjcf_string", welded)
    run = track(ID_I, 0.1, 0.0, 0.0)
    assert run.closure_rotation > 0.05 and run.orientation > 1e-3, run


# ------------------------------------------------------------------------------------------------------
# the command
# ------------------------------------------------------------------------------------------------------


def _write_cfg(path: Path, extra: str = "") -> Path:
    path.write_text(
        "[design]\nalpha1 = 47.2\nalpha2 = 91.7\nbeta = 88.4\na = 0.012\nR = 0.1659\n" + extra, encoding="utf-8"
    )
    return path


def test_cli_export_config_and_stdout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = _write_cfg(tmp_path / "d.toml")
    out = tmp_path / "sub" / "spm.xml"
    assert cli.main(["mjcf", "export", str(cfg), "-o", str(out)]) == 0
    assert capsys.readouterr().out == ""
    text = out.read_text(encoding="utf-8")
    assert text == mjcf_string(ID_I)
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nq == 9
    assert sorted(p.name for p in out.parent.iterdir()) == ["spm.xml"]  # no temporary file left
    assert cli.main(["mjcf", "export", str(cfg)]) == 0
    assert capsys.readouterr().out == text
    flags = ["--alpha1", "70", "--alpha2", "100", "--beta", "60", "--a", "0.012", "--R", "0.16", "--gamma", "30"]
    assert cli.main(["mjcf", "export", str(cfg), *flags, "--working-mode", "1", "-1", "1", "-o", "-"]) == 0
    assert capsys.readouterr().out == mjcf_string(GENERAL)
    assert cli.main(["mjcf", "export", *flags, "--working-mode", "1", "-1", "1", "--orientation", "10", "20", "0"]) == 0
    assert capsys.readouterr().out == mjcf_string(GENERAL, (math.radians(10), math.radians(20), 0.0))


@pytest.mark.parametrize("case", ["alpha1", "unknown_key", "missing", "no_file", "not_assemblable", "unreachable_here"])
def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str) -> None:
    out = tmp_path / "spm.xml"
    argv = {
        "alpha1": ["--alpha1", "190", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"],
        "unknown_key": [str(_write_cfg(tmp_path / "d.toml", "colour = 3\n"))],
        "missing": ["--alpha1", "47.2"],
        "no_file": [str(tmp_path / "nope.toml")],
        # alpha1 = 30, alpha2 = 20, beta = 89 deg closes the legs at no orientation (as in tests/test_urdf.py)
        "not_assemblable": ["--alpha1", "30", "--alpha2", "20", "--beta", "89", "--a", "0.01", "--R", "0.2"],
        # beta = 30 deg: assembles, but not at home
        "unreachable_here": ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "30", "--a", "0.012", "--R", "0.1659"],
    }[case]
    capsys.readouterr()
    assert cli.main(["mjcf", "export", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("spm-pin mjcf: error: "), err
    if case == "not_assemblable":
        assert "cannot be assembled" in err
    if case == "unreachable_here":
        assert "--orientation" in err and "unreachable" in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.suffix != ".toml"] == []


def test_cli_rejects_a_bad_orientation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "spm.xml"
    with pytest.raises(SystemExit) as exc:
        cli.main(
            ["mjcf", "export", str(_write_cfg(tmp_path / "d.toml")), "--orientation", "0", "inf", "0", "-o", str(out)]
        )
    assert exc.value.code == 2
    assert "must be finite" in capsys.readouterr().err.strip().splitlines()[-1]
    assert not out.exists()


def test_export_error_leaves_no_file(tmp_path: Path) -> None:
    out = tmp_path / "spm.xml"
    out.write_text("old", encoding="utf-8")
    bad = Design.from_degrees(30.0, 20.0, 89.0, 0.01, 0.2)
    with pytest.raises(AssemblyError):
        export_mjcf(bad, out)
    assert out.read_text(encoding="utf-8") == "old"
    assert list(tmp_path.iterdir()) == [out]
