"""A plain per-orientation evaluation of a coaxial design, the speed baseline of bench_evaluate.py.

The same evaluation as ``spm_pin.evaluate.Evaluator`` (objectives, g1-g7 and their diagnostics), written
the way one would first write it: loops over the 1,440 grid points and the 2 x 200 trajectory samples, one
orientation or sample at a time, small numpy operations per point, no batching, no symmetry shortcut, no
sharing of one computation between constraints. The inverse kinematics is transcribed here from the paper's
Eqs. 1-5 (leg by leg); the stiffness of one orientation and the Pinocchio maps of one sample come from
spm_pin's functions called with n = 1.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from spm_pin.design import Design
from spm_pin.dynamics.inverse import cached_model
from spm_pin.dynamics.trajectory import eq30_orientation
from spm_pin.evaluate.settings import EvaluationSettings
from spm_pin.inertia import total_mass
from spm_pin.kinematics.orientation import rate_map, rate_map_dot
from spm_pin.stiffness.vjm import cartesian_compliance

ETA = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


def q_matrix(phi: float, tilt: float, sigma: float) -> np.ndarray:
    """Eq. 1: Rz(phi) Ry(tilt) Rz(sigma - phi)."""
    cp, sp, ct, st = math.cos(phi), math.sin(phi), math.cos(tilt), math.sin(tilt)
    Rz1 = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    g = sigma - phi
    Rz2 = np.array([[math.cos(g), -math.sin(g), 0.0], [math.sin(g), math.cos(g), 0.0], [0.0, 0.0, 1.0]])
    return Rz1 @ Ry @ Rz2


def leg_ik(d: Design, Q: np.ndarray) -> tuple[list[float], list[np.ndarray], list[np.ndarray], float]:
    """Coaxial IK leg by leg (Eqs. 3-5): input angles, v_i, w_i and the largest closure miss angle [rad]."""
    s1, c1, c2 = math.sin(d.alpha1), math.cos(d.alpha1), math.cos(d.alpha2)
    sb, cb = math.sin(d.beta), math.cos(d.beta)
    th, vs, ws, miss = [], [], [], 0.0
    for i, eta in enumerate(ETA):
        w = Q @ np.array([-math.sin(eta) * sb, math.cos(eta) * sb, cb])  # Eqs. 4, 5
        rho, mu = math.hypot(w[0], w[1]), eta + math.atan2(w[0], w[1])
        c = (c2 + c1 * w[2]) / (s1 * rho) if rho > 0.0 else math.inf
        if abs(c) > 1.0:  # the spherical triangle (u, v, w) does not close: alpha2's distance from its range
            dd = math.acos(max(-1.0, min(1.0, -w[2])))
            lo, hi = abs(dd - d.alpha1), min(dd + d.alpha1, 2.0 * math.pi - dd - d.alpha1)
            miss = max(miss, lo - d.alpha2, d.alpha2 - hi, 1e-12)
        t = mu - d.working_mode[i] * math.acos(max(-1.0, min(1.0, c)))
        t = (t + math.pi) % (2.0 * math.pi) - math.pi
        a = t - eta
        th.append(t)
        vs.append(np.array([math.sin(a) * s1, math.cos(a) * s1, -c1]))  # Eq. 3
        ws.append(w)
    return th, vs, ws, miss


def jacobian(vs: list[np.ndarray], ws: list[np.ndarray]) -> np.ndarray:
    """J = B^-1 A (Eqs. 6-8) with u = -e_z."""
    u = np.array([0.0, 0.0, -1.0])
    return np.array([np.cross(v, w) / float(np.dot(np.cross(u, v), w)) for v, w in zip(vs, ws, strict=True)])


def plain_evaluate(settings: EvaluationSettings, d: Design) -> dict[str, Any]:
    """Objectives, g1-g7 and the main diagnostics of a coaxial design (g2-g7 with the Evaluator's penalty
    conventions are not reproduced for unreachable designs: use reachable ones)."""
    cs, st, ws_ = settings.constraints, settings.stiffness, settings.workspace
    grid = ws_.grid()
    ic, gaps, miss_max = [], [], 0.0
    for phi, tilt, sigma in grid:
        th, vs, ws, miss = leg_ik(d, q_matrix(phi, tilt, sigma))
        miss_max = max(miss_max, miss)
        s = np.linalg.svd(jacobian(vs, ws), compute_uv=False)
        ic.append(s[-1] / s[0])
        az = sorted((math.pi / 2.0 + e - t) % (2.0 * math.pi) for e, t in zip(ETA, th, strict=True))
        gaps.append(min(az[1] - az[0], az[2] - az[1], az[0] + 2.0 * math.pi - az[2]))
    out: dict[str, Any] = {"mass": float(total_mass(d)), "mgci": 1.0 - float(np.mean(ic))}
    out["g1"] = 1.0 - d.R * math.sin(d.alpha1) / cs.R0
    out["g2"] = 1.0 - min(gaps) / cs.gap_min
    out["min_inverse_condition"] = float(min(ic))
    out["g4"] = 1.0 - min(ic) / cs.min_inverse_condition
    # g5, g6: the compliance of each grid point, one at a time
    worst = np.zeros(6)
    box = np.asarray(st.moment_box)
    for ori in grid:
        C = cartesian_compliance(d, st, ori, check_reachable=False)[0]
        per = (np.abs(C[:, 3:]) * box).sum(axis=1) if st.moment_set == "box" else (np.abs(C[:, 3:]) * box).max(axis=1)
        worst = np.maximum(worst, per)
    out["max_translation_m"], out["max_rotation_rad"] = float(worst[:3].max()), float(worst[3:].max())
    out["g5"] = out["max_translation_m"] / st.max_translation - 1.0
    out["g6"] = out["max_rotation_rad"] / st.max_rotation - 1.0
    # g3 over the trajectory samples too; g7: RNEA of the cut tree sample by sample, then G^T tau - J^-T m
    spm = cached_model(d)
    m = np.asarray(cs.external_moment, dtype=float)
    peaks = []
    for which in cs.trajectories:
        t = np.linspace(0.0, 2.0 * math.pi, cs.trajectory_samples)
        ang, rate, acc = eq30_orientation(which, t)
        peak = 0.0
        for k in range(len(t)):
            Q = q_matrix(*ang[k])
            th, vs, ws, miss = leg_ik(d, Q)
            miss_max = max(miss_max, miss)
            Phi = rate_map(ang[k, 0], ang[k, 1])[0]
            Phid = rate_map_dot(ang[k, 0], ang[k, 1], rate[k, 0], rate[k, 1])[0]
            om, omd = Phi @ rate[k], Phi @ acc[k] + Phid @ rate[k]  # Eq. 9
            J = jacobian(vs, ws)
            thd = J @ om  # Eq. 8
            # theta_ddot = J omega_dot + J_dot omega, J_dot omega from the bias of Eq. 6 differentiated: with
            # the joint rates of Eq. 13, c_i = psi_dot theta_dot a.(u x v) + xi_dot a.(omega x w)
            vq = spm.velocity(Q[None], np.array(th)[None], om[None], thd[None])[0]
            u = np.array([0.0, 0.0, -1.0])
            thdd = np.empty(3)
            for i in range(3):
                a = np.cross(vs[i], ws[i])
                b = float(np.dot(np.cross(u, vs[i]), ws[i]))
                psid, xid = vq[spm.idx_v[i, 1]], vq[spm.idx_v[i, 2]]
                c = psid * thd[i] * np.dot(a, np.cross(u, vs[i])) + xid * np.dot(a, np.cross(om, ws[i]))
                thdd[i] = (np.dot(a, omd) - c) / b
            q = spm.configuration(Q[None], np.array(th)[None])[0]
            aq = spm.acceleration(Q[None], np.array(th)[None], om[None], omd[None], thd[None], thdd[None])[0]
            tau_tree = pin.rnea(spm.model, spm.data, q, vq, aq)
            G = spm.admissible_map(Q[None], np.array(th)[None])[0]  # (nv, 3)
            tau_dyn = G.T @ tau_tree
            tau_ext = -np.linalg.solve(J, np.eye(3)).T @ m  # -J^-T m (Eq. 18)
            peak = max(peak, float(np.max(np.abs(tau_dyn) + np.abs(tau_ext))))
        peaks.append(peak)
    out["max_torque_Nm"] = max(peaks)
    out["max_torque_per_trajectory_Nm"] = peaks
    out["g7"] = max(peaks) / cs.T_max - 1.0
    out["g3"] = miss_max / math.pi
    return out
