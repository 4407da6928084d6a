"""Tests of spm_pin.dynamics: trajectories, closed-loop inverse dynamics against independent formulations,
energy balance, multiplier solve, external moment, forward simulation and the validation motion."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import references
import snapshots

from spm_pin import kinematics as K
from spm_pin.config import design_from_config, load_toml, simulation_settings
from spm_pin.design import Design
from spm_pin.dynamics import (
    SimulationSettings,
    cached_model,
    eq30_orientation,
    eq30_trajectory,
    inverse_dynamics,
    multiplier_solve,
    simulate_forward,
    trajectory_torques,
    tree_torques,
    validation_motion,
)
from spm_pin.errors import ConfigError, SingularityError, UnreachableError
from spm_pin.model import SpmModel

STUDY = "studies/wu2014-validation.toml"


def _id1() -> Design:
    """Paper Table 5 ID-I with the derived mass model."""
    return Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)


def _table1_study() -> tuple[Design, SimulationSettings]:
    cfg = load_toml(STUDY)
    return design_from_config(cfg), simulation_settings(cfg["simulation"])


# ------------------------------------------------------------------ trajectories
def test_eq30_derivatives_by_finite_differences() -> None:
    t = np.linspace(0.1, 6.0, 9)
    h = 1e-6
    for which in (1, 2):
        ang, rate, acc = eq30_orientation(which, t)
        ap, rp, _ = eq30_orientation(which, t + h)
        am, rm, _ = eq30_orientation(which, t - h)
        np.testing.assert_allclose((ap - am) / (2 * h), rate, atol=1e-8)
        np.testing.assert_allclose((rp - rm) / (2 * h), acc, atol=1e-8)
        np.testing.assert_allclose(ang[:, 1], np.pi / 4)
    d = _id1()
    tr = eq30_trajectory(d, 1, t=np.concatenate([t - h, t, t + h]))
    n = len(t)
    fd = lambda x: (x[2 * n :] - x[:n]) / (2 * h)  # noqa: E731
    np.testing.assert_allclose(fd(tr.omega), tr.omega_dot[n : 2 * n], atol=1e-7)
    np.testing.assert_allclose(fd(tr.theta_in), tr.theta_dot[n : 2 * n], atol=1e-7)
    np.testing.assert_allclose(fd(tr.theta_dot), tr.theta_ddot[n : 2 * n], atol=1e-6)


def test_table1_geometry_cannot_follow_eq30() -> None:
    with pytest.raises(UnreachableError):
        trajectory_torques(Design.from_degrees(60.0, 75.0, 75.0, 0.010, 0.11), 1)


# ------------------------------------------------------------------ inverse dynamics, independent checks
# The virtual-power torques (references.virtual_power_torques) are written from the paper's kinematics
# (Eqs. 1, 7-9, 13, 14, 30) and the body frames of docs/conventions.md, 'Body frames': no Pinocchio, no
# spm_pin.model, no spm_pin.dynamics.


def _energy(spm: SpmModel, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """T + V (Pinocchio) of each configuration (n, nq) with velocities (n, nv) [J]."""
    return np.array(
        [
            pin.computeKineticEnergy(spm.model, spm.data, qk, vk) + pin.computePotentialEnergy(spm.model, spm.data, qk)
            for qk, vk in zip(q, v, strict=True)
        ]
    )


@pytest.mark.parametrize("which", [1, 2])
def test_inverse_dynamics_vs_virtual_power(which: int) -> None:
    d = _id1()
    t = np.array([0.3, 1.2, 2.5, 3.3, 4.4, 5.9])
    res = inverse_dynamics(SpmModel.build(d), eq30_trajectory(d, which, t=t))
    ref = np.array([references.virtual_power_torques(d, which, tk) for tk in t])
    assert np.max(np.abs(ref)) > 0.1
    np.testing.assert_allclose(res.tau_dynamic, ref, atol=2e-7 * np.max(np.abs(ref)))
    np.testing.assert_allclose(res.tau_external, 0.0)


def test_inverse_dynamics_vs_virtual_power_explicit_masses() -> None:
    """Table 2 (explicit masses, off-diagonal body frames matter less) on the ID-I geometry."""
    cfg = load_toml(STUDY)
    cfg["design"] = {"alpha1": 47.2, "alpha2": 91.7, "beta": 88.4, "a": 0.012, "R": 0.1659}
    d = design_from_config(cfg)
    t = np.array([0.7, 2.9, 4.1])
    res = inverse_dynamics(SpmModel.build(d), eq30_trajectory(d, 1, t=t))
    ref = np.array([references.virtual_power_torques(d, 1, tk) for tk in t])
    np.testing.assert_allclose(res.tau_dynamic, ref, atol=2e-7 * np.max(np.abs(ref)))


def test_energy_balance() -> None:
    """d(T + V)/dt = tau_a . theta_dot + m . omega, with T, V from Pinocchio and tau_a from Eq. 18."""
    d = _id1()
    spm = SpmModel.build(d)
    m = np.array([5.0, 5.0, 5.0])
    h = 1e-5
    t = np.array([0.5, 1.7, 3.0, 4.6])
    tr = eq30_trajectory(d, 2, t=np.concatenate([t - h, t, t + h]))
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    E = _energy(spm, q, v)
    n = len(t)
    dE = (E[2 * n :] - E[:n]) / (2 * h)
    res = inverse_dynamics(spm, tr, m)
    power = np.sum(res.tau * tr.theta_dot, axis=1) + tr.omega @ m
    sl = slice(n, 2 * n)
    assert np.max(np.abs(dE)) > 0.1
    np.testing.assert_allclose(power[sl], dE, atol=1e-6 * np.max(np.abs(power[sl])) + 1e-8)
    # the external moment alone does no net power: tau_ext . theta_dot = -m . omega
    np.testing.assert_allclose(np.sum(res.tau_external * tr.theta_dot, axis=1), -tr.omega @ m, rtol=1e-10)


def test_external_moment_per_sample_and_scalar() -> None:
    """An (n, 3) moment applies per sample (each sample's torques are those of its own constant moment) and a
    scalar to every component; a moment of another shape is refused."""
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 1, 12)
    m = np.random.default_rng(2).normal(size=(12, 3))
    per = inverse_dynamics(spm, tr, m).tau_external
    for k in (0, 5, 11):
        np.testing.assert_allclose(per[k], inverse_dynamics(spm, tr, m[k]).tau_external[k], rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(inverse_dynamics(spm, tr, 2.0).tau, inverse_dynamics(spm, tr, (2.0, 2.0, 2.0)).tau)
    with pytest.raises(ValueError):
        inverse_dynamics(spm, tr, np.zeros(4))


def test_torques_of_a_tree_not_in_leg_major_order() -> None:
    """The tree's (q, v, a) are a reshape of the per-leg values when its joints are leg-major (every model
    spm_pin builds); otherwise they are scattered by idx_q / idx_v: both give the same torques."""
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 2, 16)
    assert spm.leg_major
    ref = inverse_dynamics(spm, tr, (5.0, 5.0, 5.0))
    spm.leg_major = False
    try:
        other = inverse_dynamics(spm, tr, (5.0, 5.0, 5.0))
    finally:
        spm.leg_major = True
    np.testing.assert_array_equal(other.tau, ref.tau)
    assert np.max(np.abs(ref.tau)) > 1.0


def test_multiplier_solve_equals_GT_tau() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 1, 9)
    assert len(tr) == 9
    res = inverse_dynamics(spm, tr)
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    a = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)
    for k in range(len(tr)):
        tau_tree = pin.rnea(spm.model, spm.data, q[k], v[k], a[k])
        tau_act, lam, resid = multiplier_solve(spm, q[k], tau_tree)
        assert resid < 1e-12  # 6 passive rows, rank 6: always solvable, tau_act unique
        np.testing.assert_allclose(tau_act, res.tau_dynamic[k], atol=1e-12)
        Jc = spm.constraint_jacobian(q[k])
        full = np.zeros(9)
        full[spm.actuated_v] = tau_act
        np.testing.assert_allclose(full + Jc.T @ lam, tau_tree, atol=1e-12)
        assert np.max(np.abs(tau_act)) > 1e-3


def test_batched_rnea_equals_loop() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 2, 64)
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    a = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)
    batched = tree_torques(spm, q, v, a, num_threads=2)
    loop = np.array([pin.rnea(spm.model, spm.data, q[k], v[k], a[k]) for k in range(len(q))])
    np.testing.assert_allclose(batched, loop, atol=1e-13)


def test_external_moment_vs_rnea_fext() -> None:
    """tau_ext = -J^-T m (Eq. 18) equals G^T of Pinocchio's rnea with the moment on the platform joint
    (expressed in its LOCAL frame)."""
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 1, 7)
    assert len(tr) == 7
    m = np.array([5.0, -2.0, 3.0])
    res = inverse_dynamics(spm, tr, m)
    q = spm.configuration(tr.Q, tr.theta_in)
    G = spm.admissible_map(tr.Q, tr.theta_in)
    zero = np.zeros(9)
    for k in range(len(tr)):
        fext = pin.StdVec_Force()
        for _j in range(spm.model.njoints):
            fext.append(pin.Force.Zero())
        fext[spm.platform_joint] = pin.Force(np.zeros(3), tr.Q[k].T @ m)
        tau_f = pin.rnea(spm.model, spm.data, q[k], zero, zero, fext) - pin.rnea(spm.model, spm.data, q[k], zero, zero)
        np.testing.assert_allclose(G[k].T @ tau_f, res.tau_external[k], atol=1e-12)
        J = K.kinematic_jacobian(K.v_axes(d, tr.theta_in[k : k + 1]), K.w_axes(d, tr.Q[k : k + 1]), K.U_AXES)[0]
        np.testing.assert_allclose(res.tau_external[k], -np.linalg.solve(J.T, m), atol=1e-12)


def test_static_part_dominates_the_eq30_torques() -> None:
    """ID-I along Eq. 30 with m = [5, 5, 5] N m (docs/validation.md, 'Dynamics'): max|J^-T m| / tau_a_max is a
    regression snapshot of spm_pin's own output (tests/snapshots/regression.json; 0.977 and 0.984); as a
    squared-norm share sum|J^-T m|^2 / (sum|J^-T m|^2 + sum|tau_dyn|^2) it is 0.9987 and 0.9980, so the static
    part is > 99 % of the torque only in the mean-square sense; the dynamic part reaches 0.38 / 0.42 N m
    (about 7 % of the peak). The torques themselves are checked against the virtual-power reference above."""
    d = _id1()
    for which in (1, 2):
        peak_share = snapshots.snapshot(f"dynamics.eq30_static_peak_share.ID-I.trajectory{which}")
        r = trajectory_torques(d, which)
        ext, dyn = r.tau_external, r.tau_dynamic
        share_peak = np.max(np.abs(ext)) / r.tau_a_max
        share_sq = np.sum(ext**2) / (np.sum(ext**2) + np.sum(dyn**2))
        assert share_peak == pytest.approx(peak_share, abs=2e-3)
        assert share_sq > 0.99
        assert 0.1 < np.max(np.abs(dyn)) < 0.1 * r.tau_a_max
        k, leg = r.argmax
        assert r.tau_a_max == pytest.approx(abs(dyn[k, leg]) + abs(ext[k, leg]))
        assert np.all(np.isfinite(r.tau))


def test_trajectory_torques_cache_updates_design() -> None:
    a = trajectory_torques(_id1(), 1)
    b = trajectory_torques(Design.from_degrees(51.0, 95.0, 89.0, 0.010, 0.15), 1)
    c = trajectory_torques(_id1(), 1)
    assert a.tau_a_max != pytest.approx(b.tau_a_max, rel=1e-3)
    np.testing.assert_allclose(a.tau, c.tau, atol=1e-13)
    fresh = inverse_dynamics(SpmModel.build(_id1()), eq30_trajectory(_id1(), 1), (5.0, 5.0, 5.0))
    np.testing.assert_allclose(a.tau, fresh.tau, atol=1e-12)


# ------------------------------------------------------------------ forward dynamics
def _replay(horizon: float, dt: float, pd: tuple[float, float] = (0.0, 0.0)):
    d = _id1()
    spm = SpmModel.build(d)
    m = np.array([5.0, 5.0, 5.0])
    t0 = 0.5
    n = int(round(horizon / dt))
    times = t0 + 0.5 * dt * np.arange(2 * n + 1)
    tr = eq30_trajectory(d, 1, t=times)
    tau = inverse_dynamics(spm, tr, m).tau

    def lookup(t: float) -> int:
        return int(round((t - t0) / (0.5 * dt)))

    q0 = spm.configuration(tr.Q[:1], tr.theta_in[:1])[0]
    v0 = spm.velocity(tr.Q[:1], tr.theta_in[:1], tr.omega[:1], tr.theta_dot[:1])[0]
    res = simulate_forward(
        spm,
        q0,
        v0,
        dt,
        n,
        lambda t: tau[lookup(t)],
        m,
        reference=lambda t: (tr.theta_in[lookup(t)], tr.theta_dot[lookup(t)]),
        pd_gains=pd,
        t0=t0,
    )
    ref = tr.subset(np.arange(0, 2 * n + 1, 2))
    err_theta = np.max(np.abs(res.theta_in - ref.theta_in))
    err_rot = max(np.linalg.norm(pin.log3(R.T @ Q)) for R, Q in zip(res.Q, ref.Q, strict=True))
    return res, err_theta, err_rot


def test_forward_simulation_reproduces_motion_short_horizon() -> None:
    """Open-loop replay of the inverse-dynamics torques over 0.1 s (RK4, dt = 1 ms, ID-I, Eq. 30 (1) from
    t = 0.5 s, m = [5, 5, 5] N m): errors about 1e-12 rad, closure drift about 1e-12."""
    res, err_theta, err_rot = _replay(0.1, 1e-3)
    assert err_theta < 1e-8 and err_rot < 1e-8
    pos, rot = res.max_drift
    assert pos < 1e-10 and rot < 1e-9
    assert res.pd_share == 0.0


def test_forward_dynamics_detects_wrong_torque() -> None:
    """Control for the replay tests: 1 % less actuator torque gives a clearly different acceleration."""
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 1, t=np.array([0.5]))
    q0 = spm.configuration(tr.Q, tr.theta_in)[0]
    v0 = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)[0]
    a_ref = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)[0]
    tau_act = inverse_dynamics(spm, tr, (5.0, 5.0, 5.0)).tau[0]
    for scale, close in ((1.0, True), (0.99, False)):
        tau = _ext(spm, q0)
        tau[spm.actuated_v] += scale * tau_act
        err = np.max(np.abs(spm.forward_dynamics(q0, v0, tau) - a_ref))
        assert (err < 1e-9) if close else (err > 1e-2)


def _ext(spm: SpmModel, q: np.ndarray) -> np.ndarray:
    from spm_pin.dynamics import external_generalized_force

    return external_generalized_force(spm, q, np.array([5.0, 5.0, 5.0]))


def test_forward_dynamics_matches_prescribed_acceleration() -> None:
    d = _id1()
    spm = SpmModel.build(d)
    tr = eq30_trajectory(d, 2, 5)
    assert len(tr) == 5
    res = inverse_dynamics(spm, tr, (5.0, 5.0, 5.0))
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    a = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)
    for k in range(len(tr)):
        tau = _ext(spm, q[k])
        tau[spm.actuated_v] += res.tau[k]
        np.testing.assert_allclose(spm.forward_dynamics(q[k], v[k], tau), a[k], atol=1e-9)


def test_forward_simulation_with_pd_longer_horizon() -> None:
    """0.5 s with a small PD on the inputs (Kp = 50 N m/rad, Kd = 2 N m s/rad, dt = 2 ms): the PD share of
    the torque stays below 1e-6 of the peak and the motion is reproduced."""
    res, err_theta, err_rot = _replay(0.5, 2e-3, pd=(50.0, 2.0))
    assert err_theta < 1e-7 and err_rot < 1e-7
    assert res.pd_share < 1e-6
    assert res.max_drift[0] < 1e-10 and res.max_drift[1] < 1e-9


# ------------------------------------------------------------------ validation motion (Table 1)
def test_simulation_settings_parsing() -> None:
    _, s = _table1_study()
    assert s.orientation0 == pytest.approx((0.0, math.pi / 6, 0.0))
    assert s.input_speed == (-6.0, -5.0, -7.0) and s.external_moment == (0.1, 0.1, 0.1)
    assert s.duration == 0.17 and s.dt == 0.0005
    base = {"orientation0": [0.0, 30.0, 0.0], "input_speed": [-6.0, -5.0, -7.0]}
    for bad, key in (
        ({"dt": 0.0}, "simulation.dt"),
        ({"duration": -1.0}, "simulation.duration"),
        ({"speed": 1.0}, "simulation.speed"),
        ({"dt": -0.1}, "simulation.dt"),
    ):
        with pytest.raises(ConfigError) as exc:
            simulation_settings({**base, **bad})
        assert exc.value.field == key
    with pytest.raises(ConfigError):
        simulation_settings({"orientation0": [0.0, 30.0]})


def test_validation_serial_singularity_of_leg2() -> None:
    """Table 1's motion (docs/validation.md, 'The validation motion (Sec. 5.1)'): leg 2 reaches b_2 = 0
    (0.2139 s); the event is checked against b_i = (u_i x v_i) . w_i (Eq. 7b) computed here from Eqs. 3, 5
    along the tracked motion, whose loops are checked closed with the same formulas (so it is the motion the
    inputs drive). The tracked motion stays continuous through it; a parallel singularity stops the motion
    later (its time is a regression snapshot, tests/snapshots/regression.json)."""
    d, s = _table1_study()
    from dataclasses import replace

    r = validation_motion(d, replace(s, duration=0.4))
    tr = r.trajectory
    # the inputs are Table 1's: constant speeds from the initial IK solution
    np.testing.assert_allclose(tr.theta_in - tr.theta_in[0], np.outer(tr.t, s.input_speed), atol=1e-9)
    b, miss = references.serial_b_and_closure(d, tr.Q, tr.theta_in)
    np.testing.assert_allclose(miss, 0.0, atol=1e-9)  # every sample closes all three loops
    crossings = {leg: references.sign_changes(b[:, leg]) for leg in range(3)}
    assert crossings[0] == [] and crossings[2] == [] and len(crossings[1]) == 1
    k = crossings[1][0]
    assert [ev["leg"] for ev in r.serial_events] == [2]
    ev = r.serial_events[0]
    assert tr.t[k] <= ev["time"] <= tr.t[k + 1]
    t_lin = tr.t[k] + (tr.t[k + 1] - tr.t[k]) * b[k, 1] / (b[k, 1] - b[k + 1, 1])  # linear interpolation of b_2
    assert ev["time"] == pytest.approx(t_lin, abs=1e-9)
    assert (ev["from_mode"], ev["to_mode"]) == (int(np.sign(b[k, 1])), int(np.sign(b[k + 1, 1]))) == (1, -1)
    assert r.b[k, 1] > 0 > r.b[k + 1, 1]
    # continuity of the platform motion and of the torques through the serial singularity
    steps = np.array(
        [np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(r.trajectory.Q[:-1], r.trajectory.Q[1:], strict=True)]
    )
    omega_max = np.max(np.linalg.norm(r.trajectory.omega, axis=1))
    assert np.max(steps) < 1.01 * omega_max * s.dt
    assert np.max(np.abs(np.diff(r.torques.tau, axis=0))) < 0.01
    assert np.all(np.isfinite(r.torques.tau))
    # the given 0.17 s duration ends before the serial singularity
    assert validation_motion(d, s).serial_events == []
    with pytest.raises(SingularityError) as exc:
        validation_motion(d, replace(s, duration=1.0))
    assert exc.value.kind == "parallel"
    assert exc.value.time == pytest.approx(snapshots.snapshot("validation.parallel_singularity_time_s"), abs=0.05)
    trunc = validation_motion(d, replace(s, duration=1.0, on_singularity="truncate"))
    assert trunc.parallel_event is not None and trunc.trajectory.t[-1] < exc.value.time


def test_validation_torques_consistent_with_kinematics() -> None:
    """Along the validation motion the torques satisfy the energy balance with theta_ddot = 0."""
    d, s = _table1_study()
    r = validation_motion(d, s)
    spm = cached_model(d)
    tr = r.trajectory
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    E = _energy(spm, q, v)
    dE = np.gradient(E, tr.t)
    power = np.sum(r.torques.tau * tr.theta_dot, axis=1) + tr.omega @ np.asarray(s.external_moment)
    np.testing.assert_allclose(power[2:-2], dE[2:-2], atol=2e-4 * np.max(np.abs(power)))
    np.testing.assert_allclose(spm.closure_residual(q).max_rotation, 0.0, atol=1e-11)
