"""The mount report: payload at the flange, the host's holding torques, static and while the SPM moves.

Masses [kg], lengths [m], inertias [kg m^2], torques [N m] against the host's URDF effort limits (ratios
|tau_j| / effort_j); the payload in the mount frame; host configurations reported in degrees.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..dynamics import GRAVITY, eq30_trajectory
from ..errors import UnreachableError
from ..kinematics import inverse_kinematics, require_reachable
from ..model import SpmModel
from .combined import SPM_BASE, combined_model
from .settings import MountSettings
from .wrench import base_wrench

__all__ = ["home_configuration", "spm_inertia", "mount_report"]

Array = NDArray[np.float64]

#: the SPM's joints in the combined model (their names are kept by :func:`~spm_pin.mount.combined_model`)
_SPM_JOINTS = tuple(f"leg{i}_{k}" for i in (1, 2, 3) for k in ("theta", "psi", "xi"))


def home_configuration(spm: SpmModel) -> Array:
    """The tree's configuration (nq,) at the home orientation Q = I, inputs by IK in the working modes.

    Raises:
        UnreachableError: the home orientation is not reachable.
    """
    ik = inverse_kinematics(spm.design, np.eye(3)[None])
    require_reachable(ik, np.zeros((1, 3)))
    return spm.configuration(np.eye(3)[None], ik.theta_in)[0]


def spm_inertia(model: pin.Model, q: ArrayLike) -> pin.Inertia:
    """Total inertia of a standalone SPM tree's bodies at q, about O in the base frame (the two stubs
    included: 2e-8 kg)."""
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    total = pin.Inertia.Zero()
    for j in range(1, model.njoints):
        total += data.oMi[j].act(model.inertias[j])
    return total


def _ratio_peak(tau: Array, effort: Array) -> tuple[float, tuple[int, ...]]:
    """max |tau| / effort and its index (joints without a finite positive limit count 0)."""
    lim = np.where(np.isfinite(effort) & (effort > 0), effort, np.inf)
    r = np.abs(tau) / lim
    idx = np.unravel_index(int(np.argmax(r)), r.shape)
    return float(r[idx]), tuple(int(i) for i in idx)


def _clean(x: ArrayLike) -> Any:
    """A list without the round-off noise below 1e-12 (of a COM on the axis, of products of inertia)."""
    a = np.asarray(x, dtype=float)
    return np.where(np.abs(a) < 1e-12, 0.0, a).tolist()


def _deg(q: Array) -> list[float]:
    return [round(float(x), 6) for x in np.degrees(q)]


def mount_report(design: Design, mount: MountSettings) -> dict[str, Any]:
    """What a designer must know of the SPM on its host (JSON-ready; docs/configuration.md, '[mount] and
    spm-pin mount').

    - ``payload``: mass, COM and inertia of the SPM's moving bodies at home (Q = I, inputs by IK), in the
      mount frame;
    - ``static``: the host's gravity torques holding the SPM (at home) over the nominal and the random host
      configurations, against the URDF's effort limits;
    - ``trajectories``: along Eq. 30 trajectories 1 and 2, the base reaction wrench (gravity of the nominal
      configuration) and the host's torques g(q) - J^T W holding each configuration while the SPM moves.
    """
    host = mount.host
    spm = SpmModel.build(design)
    q_home = home_configuration(spm)
    inertia = mount.placement.act(spm_inertia(spm.model, q_home))  # in the mount frame
    c, m = np.asarray(inertia.lever), float(inertia.mass)
    I_c = np.asarray(inertia.inertia)
    model = combined_model(design, mount)
    data = model.createData()
    hv = np.array([model.joints[model.getJointId(n)].idx_v for n in host.joints])
    sq = np.array([model.joints[model.getJointId(n)].idx_q for n in _SPM_JOINTS])
    fid = model.getFrameId(SPM_BASE, pin.FrameType.BODY)
    qs = mount.samples()
    k = len(qs)
    tau_s, tau_h, J, g_b = np.empty((k, len(hv))), np.empty((k, len(hv))), np.empty((k, 6, len(hv))), np.empty((k, 3))
    hdata = host.model.createData()
    q_full = pin.neutral(model)
    q_full[sq] = q_home[spm.idx_q.ravel()]
    for i, qh in enumerate(qs):
        q_full[hv] = qh  # revolute joints: idx_q = idx_v
        tau_s[i] = pin.computeGeneralizedGravity(model, data, q_full)[hv]
        tau_h[i] = pin.computeGeneralizedGravity(host.model, hdata, qh)
        J[i] = pin.computeFrameJacobian(model, data, q_full, fid, pin.ReferenceFrame.LOCAL)[:, hv]
        pin.framesForwardKinematics(model, data, q_full)  # computeFrameJacobian (LOCAL) leaves data.oMi as it was
        g_b[i] = data.oMf[fid].rotation.T @ np.array([0.0, 0.0, -GRAVITY])
    r_s, (ks, js) = _ratio_peak(tau_s, host.effort)
    report: dict[str, Any] = {
        "robot": mount.robot,
        "urdf": str(host.path),
        "frame": mount.frame,
        "link": host.link,
        "removed_links": list(host.removed),
        "xyz_m": [float(x) for x in mount.xyz],
        "rpy_deg": _deg(np.asarray(mount.rpy)),
        "nq": {"host": host.model.nq, "combined": model.nq},
        "host_joints": list(host.joints),
        "effort_limits_Nm": host.effort.tolist(),
        "host_configuration_deg": _deg(qs[0]),
        "payload": {
            "configuration": "home: Q = I, inputs by IK in the design's working modes",
            "frame": host.link,
            "mass_kg": m,
            "com_m": _clean(c),
            "inertia_com_kgm2": _clean(I_c),
            "inertia_frame_origin_kgm2": _clean(I_c + m * (c @ c * np.eye(3) - np.outer(c, c))),
        },
        "static": {
            "configurations": k,
            "seed": mount.seed,
            "max_effort_ratio": r_s,
            "joint": host.joints[js],
            "configuration_deg": _deg(qs[ks]),
            "max_effort_ratio_host_alone": _ratio_peak(tau_h, host.effort)[0],
            "max_abs_torque_Nm": np.max(np.abs(tau_s), axis=0).tolist(),
            "nominal_torque_Nm": tau_s[0].tolist(),
        },
        "trajectories": {},
    }
    peak = r_s
    for which in (1, 2):
        try:
            traj = eq30_trajectory(design, which, mount.trajectory_samples)
        except UnreachableError as exc:
            report["trajectories"][str(which)] = {"unreachable": str(exc)}
            continue
        w = base_wrench(spm, traj, mount.external_moment, g_b[0])
        best = (-1.0, 0, 0, 0)
        nominal: dict[str, Any] = {}
        for i in range(k):
            W = w.with_gravity(g_b[i], mount.external_moment)  # (n, 6)
            tau = tau_h[i] - W @ J[i]  # (n, nv): g(q) - J^T W
            r, (t_i, j_i) = _ratio_peak(tau, host.effort)
            if i == 0:
                nominal = {"max_effort_ratio": r, "joint": host.joints[j_i], "time_s": float(traj.t[t_i])}
                nominal["max_abs_torque_Nm"] = np.max(np.abs(tau), axis=0).tolist()
            if r > best[0]:
                best = (r, i, t_i, j_i)
        report["trajectories"][str(which)] = {
            "samples": len(traj),
            "base_wrench": w.summary(),
            "max_effort_ratio": best[0],
            "joint": host.joints[best[3]],
            "configuration_deg": _deg(qs[best[1]]),
            "time_s": float(traj.t[best[2]]),
            "nominal": nominal,
        }
        peak = max(peak, best[0])
    report["max_effort_ratio"] = peak
    return report
