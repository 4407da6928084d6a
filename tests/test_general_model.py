"""The general SPM (gamma != 0) through the URDF, the Pinocchio closed-loop model and its dynamics.

Independent checks: the URDF's model against the programmatic one; loop closure of the tree at
inverse-kinematics states; the closure Jacobian's rank and null space; the inverse dynamics against the
multiplier solve with Pinocchio's constraint Jacobian and against the energy balance; forward dynamics
against the prescribed motion.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import references
import yourdfpy
from test_model import _assert_same_model
from test_model import _random_states as states

from spm_pin import kinematics as K
from spm_pin.design import BodyMass, Design, MassModel
from spm_pin.dynamics import (
    Trajectory,
    inverse_dynamics,
    multiplier_solve,
    replay_forward,
    trajectory_torques,
    tree_torques,
)
from spm_pin.inertia import mass_properties
from spm_pin.model import SpmModel
from spm_pin.urdf import urdf_string

GENERAL = (80.0, 100.0, 60.0, 0.012, 0.18)
GAMMA = 35.0


def general(**kwargs: object) -> Design:
    return Design.from_degrees(*GENERAL, gamma=GAMMA, **kwargs)  # type: ignore[arg-type]


def test_urdf_loads_everywhere_and_matches_the_programmatic_model(tmp_path: Path) -> None:
    design = general()
    urdf = urdf_string(design)
    path = tmp_path / "general.urdf"
    path.write_text(urdf, encoding="utf-8")
    check = Path(sys.executable).with_name("check_urdf")
    res = subprocess.run([str(check), str(path)], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stdout + res.stderr
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert {f"leg{i}_proximal" for i in (1, 2, 3)} <= set(robot.link_map)
    assert not any("slider" in name for name in robot.link_map)
    _assert_same_model(pin.buildModelFromXML(urdf), SpmModel.build(design).model)


def test_update_in_place_changes_gamma_like_a_fresh_build() -> None:
    spm = SpmModel.build(general())
    target = Design.from_degrees(70.0, 95.0, 65.0, 0.01, 0.2, gamma=20.0)
    spm.update(target)
    _assert_same_model(spm.model, SpmModel.build(target).model)


def test_loops_close_at_ik_states_and_the_closure_jacobian_has_rank_6() -> None:
    design = general()
    spm = SpmModel.build(design)
    Q, th = states(design, 6)
    q = spm.configuration(Q, th)
    res = spm.closure_residual(q)
    assert res.max_position < 1e-12 and res.max_rotation < 1e-12
    for qk, Qk in zip(q, Q, strict=True):
        pin.framesForwardKinematics(spm.model, spm.data, qk)
        np.testing.assert_allclose(spm.data.oMf[spm.platform_frame].rotation, Qk, atol=1e-12)
    G = spm.admissible_map(Q, th)
    for k in range(len(q)):
        Jc = spm.constraint_jacobian(q[k])
        assert np.linalg.matrix_rank(Jc, tol=1e-9) == 6
        np.testing.assert_allclose(Jc @ G[k], 0.0, atol=1e-10)
    # the joint angles do not fit a coaxial tree: the loops open when the wrong axes are used
    coax = SpmModel.build(Design.from_degrees(*GENERAL))
    assert coax.closure_residual(coax.configuration(Q, th)).max_rotation > 1e-3


def _trajectory(design: Design, n: int = 41, duration: float = 0.4) -> Trajectory:
    """A smooth Q(t) = Rz(a(t)) Ry(b(t)) Q0 with exact angular velocity and acceleration (base frame)."""
    Q0, _ = states(design, 1, seed=3)
    t = np.linspace(0.0, duration, n)
    a, ad, add = 0.4 * np.sin(3 * t), 1.2 * np.cos(3 * t), -3.6 * np.sin(3 * t)
    b, bd, bdd = 0.3 * (1 - np.cos(2 * t)), 0.6 * np.sin(2 * t), 1.2 * np.cos(2 * t)
    ez, ey = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    Q = np.array([K.rot_z(ak) @ _rot_y(bk) @ Q0[0] for ak, bk in zip(a, b, strict=True)])
    omega = np.array([adk * ez + bdk * (K.rot_z(ak) @ ey) for ak, adk, bdk in zip(a, ad, bd, strict=True)])
    omega_dot = np.array(
        [
            addk * ez + bddk * (K.rot_z(ak) @ ey) + bdk * np.cross(adk * ez, K.rot_z(ak) @ ey)
            for ak, adk, addk, bdk, bddk in zip(a, ad, add, bd, bdd, strict=True)
        ]
    )
    ik = K.inverse_kinematics(design, Q)
    assert ik.reachable.all()
    u = K.u_axes(design)
    theta_dot, theta_ddot = K.input_rates(ik.v, ik.w, omega, omega_dot, u)
    theta_in = np.unwrap(ik.theta_in, axis=0)
    return Trajectory(t, K.orientation_angles(Q), Q, omega, omega_dot, theta_in, theta_dot, theta_ddot)


def _rot_y(b: float) -> np.ndarray:
    return np.array([[math.cos(b), 0.0, math.sin(b)], [0.0, 1.0, 0.0], [-math.sin(b), 0.0, math.cos(b)]])


def test_input_rates_against_finite_differences_of_the_ik() -> None:
    design = general()
    traj = _trajectory(design, n=4001)
    fd = np.gradient(traj.theta_in, traj.t, axis=0)
    np.testing.assert_allclose(traj.theta_dot[5:-5], fd[5:-5], atol=2e-5)
    fdd = np.gradient(traj.theta_dot, traj.t, axis=0)
    np.testing.assert_allclose(traj.theta_ddot[5:-5], fdd[5:-5], atol=2e-4)


def test_inverse_dynamics_equals_the_multiplier_solve() -> None:
    design = general(mass=MassModel(rotor_inertia=2e-3))
    spm = SpmModel.build(design)
    traj = _trajectory(design, n=9)
    res = inverse_dynamics(spm, traj)
    q = spm.configuration(traj.Q, traj.theta_in)
    vq = spm.velocity(traj.Q, traj.theta_in, traj.omega, traj.theta_dot)
    aq = spm.acceleration(traj.Q, traj.theta_in, traj.omega, traj.omega_dot, traj.theta_dot, traj.theta_ddot)
    tau_tree = tree_torques(spm, q, vq, aq)
    for k in range(len(q)):
        tau_act, _, resid = multiplier_solve(spm, q[k], tau_tree[k])
        assert resid < 1e-9
        np.testing.assert_allclose(res.tau[k], tau_act, atol=1e-9)


def _mechanical_energy(spm: SpmModel, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.empty(len(q))
    for k in range(len(q)):
        out[k] = pin.computeKineticEnergy(spm.model, spm.data, q[k], v[k]) + pin.computePotentialEnergy(
            spm.model, spm.data, q[k]
        )
    return out


def test_energy_balance_with_rotor_inertia() -> None:
    """d/dt (T + V) = tau . theta_dot along the motion, integrated by the trapezoidal rule; the rotor inertia
    J about u_i adds J theta_dot_i^2 / 2 per leg to T."""
    J = 3e-3
    design = general(mass=MassModel(rotor_inertia=J))
    spm = SpmModel.build(design)
    traj = _trajectory(design, n=2001)
    res = inverse_dynamics(spm, traj)
    q = spm.configuration(traj.Q, traj.theta_in)
    v = spm.velocity(traj.Q, traj.theta_in, traj.omega, traj.theta_dot)
    E = _mechanical_energy(spm, q, v)
    power = np.einsum("ni,ni->n", res.tau, traj.theta_dot)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(traj.t))])
    scale = np.max(np.abs(E - E[0])) + 1e-12
    np.testing.assert_allclose(E - E[0], work, atol=1e-5 * scale + 1e-9)
    # the rotor's share: the same motion without it needs less work by J sum(theta_dot^2) / 2
    spm0 = SpmModel.build(general())
    E0 = _mechanical_energy(spm0, spm0.configuration(traj.Q, traj.theta_in), v)
    rotor = 0.5 * J * np.sum(traj.theta_dot**2, axis=1)
    np.testing.assert_allclose(E - E0, rotor, rtol=1e-9, atol=1e-12)


def test_forward_simulation_reproduces_the_prescribed_motion() -> None:
    design = general()
    traj = _trajectory(design, n=41, duration=0.2)
    res = inverse_dynamics(SpmModel.build(design), traj)
    rep = replay_forward(design, traj, res, substeps=4)
    assert rep.forward.diverged_at is None
    assert float(np.max(rep.input_error)) < 1e-4
    assert rep.forward.max_drift[0] < 1e-8


def _body_frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """docs/conventions.md, 'Body frames': e_x = (a + b)/|.|, e_z = a x b/|.|, e_y = e_z x e_x (columns)."""
    ex = (a + b) / np.linalg.norm(a + b)
    ez = np.cross(a, b) / np.linalg.norm(np.cross(a, b))
    return np.column_stack([ex, np.cross(ez, ex), ez])


def _hand_energy(
    design: Design, traj: Trajectory, bodies: dict[str, tuple[float, np.ndarray, np.ndarray]]
) -> np.ndarray:
    """T + V of every body, each rotating about O, from the given (mass, COM, tensor about the COM) in its
    body frame: T = omega^T I_O omega / 2, I_O = R (I_c + m (|c|^2 1 - c c^T)) R^T; V = m g (R c)_z. The
    links' angular velocities are theta_dot u (proximal) and theta_dot u + psi_dot v (distal, Eq. 13 with
    Eq. 14)."""
    g = 9.81
    u_all = K.u_axes(design)
    ik = K.inverse_kinematics(design, traj.Q)
    out = np.zeros(len(traj.t))

    def body(m: float, c: np.ndarray, Ic: np.ndarray, R: np.ndarray, om: np.ndarray) -> float:
        I_o = R @ (Ic + m * (float(c @ c) * np.eye(3) - np.outer(c, c))) @ R.T
        return 0.5 * float(om @ I_o @ om) + m * g * float((R @ c)[2])

    for k in range(len(traj.t)):
        out[k] += body(*bodies["platform"], traj.Q[k], traj.omega[k])
        for i in range(3):
            u, v, w = u_all[i], ik.v[k, i], ik.w[k, i]
            psi_dot = np.cross(u, w) @ traj.omega[k] / (np.cross(u, w) @ v)  # Eq. 14
            om_p = traj.theta_dot[k, i] * u
            out[k] += body(*bodies["proximal"], _body_frame(u, v), om_p)
            out[k] += body(*bodies["distal"], _body_frame(v, w), om_p + psi_dot * v)
    return out


def test_explicit_full_tensors_against_a_hand_energy_balance() -> None:
    """Bodies given as a CAD tool gives them (mass, COM, six tensor values with the products as URDF writes
    them): the inverse-dynamics power tau . theta_dot equals d/dt of the mechanical energy computed in the
    test from those inputs, and a tensor R diag(p) R^T has the principal moments p."""
    rng = np.random.default_rng(7)
    p = np.array([2e-3, 3e-3, 4e-3])
    Rr = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    T = Rr @ np.diag(p) @ Rr.T
    six = (T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2])
    given = {
        "platform": (1.3, np.array([0.004, -0.002, 0.09]), T),
        "distal": (0.4, np.array([0.16, 0.003, 0.0]), np.diag([1e-3, 2e-4, 1.1e-3])),
        "proximal": (0.35, np.array([0.15, 0.01, -0.005]), 0.5 * T),
    }
    masses = {
        "platform": BodyMass(1.3, six, (0.004, -0.002, 0.09)),
        "distal": BodyMass(0.4, (1e-3, 2e-4, 1.1e-3), (0.16, 0.003, 0.0)),
        "proximal": BodyMass(0.35, tuple(0.5 * x for x in six), (0.15, 0.01, -0.005)),
    }
    design = general(mass=MassModel(**masses))
    mp = mass_properties(design)
    np.testing.assert_allclose(mp.platform.inertia, T, atol=1e-15)
    np.testing.assert_allclose(np.linalg.eigvalsh(mp.platform.inertia), np.sort(p), rtol=1e-12)
    traj = _trajectory(design, n=2001, duration=0.4)
    tau = inverse_dynamics(SpmModel.build(design), traj).tau
    E = _hand_energy(design, traj, given)
    dE = np.gradient(E, traj.t)
    power = np.einsum("ni,ni->n", tau, traj.theta_dot)
    np.testing.assert_allclose(dE[5:-5], power[5:-5], atol=1e-4 * np.max(np.abs(power)))
    # the URDF path carries the same tensors
    urdf_model = pin.buildModelFromXML(urdf_string(design))
    tau_urdf = inverse_dynamics(SpmModel(urdf_model, design), traj.subset(np.arange(0, 2001, 400))).tau
    np.testing.assert_allclose(tau_urdf, tau[::400], atol=1e-10)


@pytest.mark.parametrize("gamma", [1e-6])
def test_the_limit_gamma_to_zero_of_the_dynamics(gamma: float) -> None:
    """With explicit bodies (the same for both architectures) a general SPM with gamma -> 0 has the coaxial
    SPM's torques."""
    bodies = {"platform": BodyMass(1.0, (3e-3, 3e-3, 5e-3)), "distal": BodyMass(0.3), "proximal": BodyMass(0.5)}
    x = (47.2, 91.7, 88.4, 0.012, 0.1659)
    gen = Design.from_degrees(*x, gamma=gamma, mass=MassModel(**bodies))
    coax = Design.from_degrees(*x, mass=MassModel(**bodies))
    traj = _trajectory(coax, n=5)
    tau_c = inverse_dynamics(SpmModel.build(coax), traj).tau
    ik = K.inverse_kinematics(gen, traj.Q)
    th_dot, th_ddot = K.input_rates(ik.v, ik.w, traj.omega, traj.omega_dot, K.u_axes(gen))
    traj_g = Trajectory(traj.t, traj.orientation, traj.Q, traj.omega, traj.omega_dot, ik.theta_in, th_dot, th_ddot)
    tau_g = inverse_dynamics(SpmModel.build(gen), traj_g).tau
    np.testing.assert_allclose(tau_g, tau_c, atol=1e-5)


def test_inverse_dynamics_against_virtual_power_along_eq30() -> None:
    """tau of inertia and gravity along trajectory 1 of Eq. 30 equals the virtual-power sum over the bodies
    rotating about O (tests/references.py, with the general u_i of Eq. 2), for CAD-style bodies: off-arc COMs
    and full inertia tensors; and tau_a = tau - J^-T m with the external moment."""
    six = (2e-3, 3e-3, 4e-3, 4e-4, -2e-4, 1e-4)
    masses = {
        "platform": BodyMass(1.3, six, (0.004, -0.002, 0.09)),
        "distal": BodyMass(0.4, (1e-3, 2e-4, 1.1e-3, 0.0, 5e-5, 0.0), (0.16, 0.003, 0.002)),
        "proximal": BodyMass(0.35, tuple(0.5 * x for x in six), (0.15, 0.01, -0.005)),
    }
    design = general(mass=MassModel(**masses, rotor_inertia=1e-3))
    m = np.array([5.0, 5.0, 5.0])
    res = trajectory_torques(design, 1, n_samples=13, external_moment=m)
    for k in (1, 4, 7, 10):
        t = float(res.t[k])
        tau_vp = references.virtual_power_torques(design, 1, t)
        np.testing.assert_allclose(res.tau_dynamic[k], tau_vp, atol=1e-6 * (1.0 + np.abs(tau_vp).max()))
        ang, _ = references.eq30_angles(1, t)
        tau_ext = references.static_torques(design, references.eq1_orientation(*ang), m)
        np.testing.assert_allclose(res.tau_external[k], -tau_ext, atol=1e-9)
