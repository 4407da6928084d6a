"""User-defined motions: motion CSV files (given or interpolated rates) and the point-to-point motion of
[simulation.motion], through the API and through ``spm-pin simulate`` / ``spm-pin record``."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from spm_pin import Design
from spm_pin.cli import main
from spm_pin.commands.simulate import CSV_HEADER
from spm_pin.config import motion_settings, read_motion_csv
from spm_pin.dynamics import (
    PointToPointMotion,
    SampledMotion,
    UnreachableMotionError,
    cached_model,
    eq30_orientation,
    eq30_trajectory,
    geodesic_motion,
    inverse_dynamics,
    point_to_point_trajectory,
    profile_values,
    rotation_quaternions,
    sampled_trajectory,
    spline_rates,
)
from spm_pin.errors import ConfigError
from spm_pin.kinematics import (
    jacobians,
    orientation_angles,
    orientation_matrix,
    rate_map,
    rate_map_dot,
    rotation_exp,
    u_axes,
    v_axes,
    w_axes,
)

ROOT = Path(__file__).resolve().parent.parent
ID1_TOML = ROOT / "studies" / "wu2014-id-i.toml"


def _id1() -> Design:
    return Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)


def _eq30_rates(which: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angles [rad], omega and omega_dot of Eq. 30 (Eq. 9 and its derivative), analytic."""
    ang, rate, acc = eq30_orientation(which, t)
    Phi = rate_map(ang[:, 0], ang[:, 1])
    Phi_dot = rate_map_dot(ang[:, 0], ang[:, 1], rate[:, 0], rate[:, 1])
    omega = np.einsum("nij,nj->ni", Phi, rate)
    omega_dot = np.einsum("nij,nj->ni", Phi, acc) + np.einsum("nij,nj->ni", Phi_dot, rate)
    return ang, omega, omega_dot


def _write_csv(
    path: Path, t: np.ndarray, ang_rad: np.ndarray, omega: np.ndarray | None = None, omega_dot: np.ndarray | None = None
) -> Path:
    """A motion file with full precision (repr of each float): angles in degrees."""
    header = "t,phi,theta,sigma" + (",wx,wy,wz,ax,ay,az" if omega is not None else "")
    cols = [t[:, None], np.degrees(ang_rad)]
    if omega is not None and omega_dot is not None:
        cols += [omega, omega_dot]
    table = np.hstack(cols)
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(x)) for x in row) for row in table) + "\n")
    return path


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=1)) / np.max(np.linalg.norm(b, axis=1)))


# --- interpolation of the rates -----------------------------------------------------------------------------

#: relative errors (max over samples of |error| / max |exact|) of the interpolated rates along Eq. 30
#: trajectory 1 sampled at N points over [0, 2 pi] s, as measured (docs/configuration.md, 'Motion files')
ACCURACY = {  # N: (omega, omega_dot)
    50: (1.8e-3, 3.6e-2),
    100: (2.2e-4, 8.8e-3),
    200: (2.7e-5, 2.2e-3),
    400: (3.3e-6, 5.4e-4),
    800: (4.1e-7, 1.4e-4),
}


def test_interpolated_rates_converge_on_eq30() -> None:
    """Sample Eq. 30 (trajectory 1) at N points, interpolate the rates from the orientations alone and compare
    with the analytic omega, omega_dot: the errors fall as h^3 and h^2, within the documented figures."""
    errors = {}
    for n in ACCURACY:
        t = np.linspace(0.0, 2.0 * np.pi, n)
        ang, omega, omega_dot = _eq30_rates(1, t)
        om, omd = spline_rates(t, orientation_matrix(*ang.T))
        errors[n] = (_rel_err(om, omega), _rel_err(omd, omega_dot))
        assert errors[n][0] <= ACCURACY[n][0] and errors[n][1] <= ACCURACY[n][1], (n, errors[n])
    ns = sorted(errors)
    for a, b in zip(ns, ns[1:], strict=False):
        order_w = math.log2(errors[a][0] / errors[b][0])
        order_a = math.log2(errors[a][1] / errors[b][1])
        assert order_w > 2.8 and order_a > 1.9, (a, b, order_w, order_a)


def test_interpolated_rates_on_trajectory_2_and_uneven_times() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0 * np.pi, 400)
    t[1:-1] += rng.uniform(-0.3, 0.3, 398) * (t[1] - t[0])  # uneven steps, still increasing
    ang, omega, omega_dot = _eq30_rates(2, t)
    om, omd = spline_rates(t, orientation_matrix(*ang.T))
    assert _rel_err(om, omega) < 1e-5 and _rel_err(omd, omega_dot) < 2e-3


def test_interpolated_rates_through_tilt_zero() -> None:
    """A rocking motion about x through the vertical: the azimuth jumps by 180 deg (and is 0 at tilt 0) in the
    angles of Eq. 1, but the orientation is smooth and so are the interpolated rates."""
    t = np.linspace(0.0, 2.0 * np.pi, 300)
    amp = 0.5
    Q = np.stack([_rz(0.2 * tk) @ _rx(amp * math.sin(tk)) for tk in t])
    ang = orientation_angles(Q)
    assert np.min(ang[:, 1]) < 1e-12 and np.ptp(ang[:, 0]) > 3.0  # passes tilt 0; phi jumps
    Q_csv = orientation_matrix(*ang.T)
    np.testing.assert_allclose(Q_csv, Q, atol=1e-12)
    om, omd = spline_rates(t, Q_csv)
    # Q = Rz(c t) Rx(a sin t): omega = c e_z + a cos t Rz(c t) e_x
    c = 0.2
    ex = np.stack([np.cos(c * t), np.sin(c * t), 0.0 * t], axis=-1)
    ey = np.stack([-np.sin(c * t), np.cos(c * t), 0.0 * t], axis=-1)
    omega = np.array([0.0, 0.0, c]) + amp * np.cos(t)[:, None] * ex
    omega_dot = -amp * np.sin(t)[:, None] * ex + amp * c * np.cos(t)[:, None] * ey
    assert _rel_err(om, omega) < 1e-5 and _rel_err(omd, omega_dot) < 1e-3


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_quaternions_of_rotations() -> None:
    rng = np.random.default_rng(1)
    vecs = rng.normal(size=(200, 3))
    vecs *= (rng.uniform(0.0, np.pi, 200) / np.linalg.norm(vecs, axis=1))[:, None]
    vecs[:4] = [[np.pi, 0, 0], [0, np.pi, 0], [0, 0, np.pi], [0, 0, 0]]  # the branches of Shepperd's method
    R = np.stack([rotation_exp(v) for v in vecs])
    q = rotation_quaternions(R)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-14)
    assert np.all(q[:, 0] >= 0.0)
    w, x, y, z = q.T
    R_back = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )
    np.testing.assert_allclose(R_back, R, atol=1e-13)


# --- point-to-point motion ----------------------------------------------------------------------------------


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_point_to_point_profile(profile: str) -> None:
    """Endpoints, rest at both ends (and zero acceleration for quintic), and omega integrated in the base
    frame from R0 ends at R1; omega also matches finite differences of the rotations."""
    start, end, T = np.radians([10.0, 20.0, -30.0]), np.radians([-50.0, 35.0, 40.0]), 1.7
    R0, R1 = orientation_matrix(*start)[0], orientation_matrix(*end)[0]
    t = np.linspace(0.0, T, 4001)
    Q, omega, omega_dot = geodesic_motion(R0, R1, t, T, profile)
    np.testing.assert_allclose(Q[0], R0, atol=1e-14)
    np.testing.assert_allclose(Q[-1], R1, atol=1e-13)
    np.testing.assert_allclose(omega[[0, -1]], 0.0, atol=1e-15)
    if profile == "quintic":
        np.testing.assert_allclose(omega_dot[[0, -1]], 0.0, atol=1e-15)
    else:
        assert np.linalg.norm(omega_dot[0]) > 1.0  # the cubic starts with a jump of acceleration
    # integrate omega in the base frame: R_{k+1} = exp(omega_k dt) R_k, omega_k Simpson's mean over the step
    t_mid = 0.5 * (t[1:] + t[:-1])
    _, om_mid, _ = geodesic_motion(R0, R1, t_mid, T, profile)
    om_step = (omega[:-1] + 4.0 * om_mid + omega[1:]) / 6.0
    R = R0.copy()
    for k in range(len(t_mid)):
        R = rotation_exp(om_step[k] * (t[k + 1] - t[k])) @ R
    assert np.linalg.norm(R - R1) < 1e-11
    # in the platform frame (the mistake omega = s_dot k) the same integration would miss R1
    R = R0.copy()
    for k in range(len(t_mid)):
        R = rotation_exp(R0.T @ om_step[k] * (t[k + 1] - t[k])) @ R
    assert np.linalg.norm(R - R1) > 0.1
    # finite differences: log(Q_{k+1} Q_k^T) / dt = omega at mid-step, O(dt^2)
    dq = np.einsum("nij,nkj->nik", Q[1:], Q[:-1])
    fd = np.stack([(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]) for m in dq]) / 2.0 / np.diff(t)[:, None]
    np.testing.assert_allclose(fd, om_mid, atol=1e-6)
    # omega_dot is the derivative of omega
    np.testing.assert_allclose(np.gradient(omega, t, axis=0)[1:-1], omega_dot[1:-1], atol=2e-4)


def test_profiles() -> None:
    tau = np.linspace(0.0, 1.0, 11)
    for name in ("cubic", "quintic"):
        s, sd, sdd = profile_values(name, tau, 2.0)
        assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) > 0)
        assert sd[0] == sd[-1] == 0.0
        np.testing.assert_allclose(s[5], 0.5)
    with pytest.raises(ValueError, match="profile"):
        profile_values("linear", tau, 1.0)


def test_point_to_point_trajectory_inputs() -> None:
    """The inputs of a point-to-point motion close the legs, and theta_dot, theta_ddot are the derivatives of
    theta_in; the same for a general (gamma > 0) design."""
    for design in (_id1(), Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659, gamma=20.0)):
        motion = PointToPointMotion(
            tuple(np.radians([0.0, 5.0, 0.0])), tuple(np.radians([40.0, 30.0, 25.0])), 1.0, "quintic", 2001
        )
        tr = point_to_point_trajectory(design, motion)
        np.testing.assert_allclose(tr.orientation[0], np.radians([0.0, 5.0, 0.0]), atol=1e-12)
        np.testing.assert_allclose(orientation_matrix(*tr.orientation.T), tr.Q, atol=1e-12)
        v, w = v_axes(design, tr.theta_in), w_axes(design, tr.Q)
        np.testing.assert_allclose(np.einsum("nli,nli->nl", v, w), math.cos(design.alpha2), atol=1e-12)
        _, b = jacobians(v, w, u_axes(design))
        assert np.all(np.sign(b) == np.asarray(design.working_mode))
        np.testing.assert_allclose(np.gradient(tr.theta_in, tr.t, axis=0)[1:-1], tr.theta_dot[1:-1], atol=1e-5)
        np.testing.assert_allclose(np.gradient(tr.theta_dot, tr.t, axis=0)[1:-1], tr.theta_ddot[1:-1], atol=2e-3)
        np.testing.assert_allclose(tr.theta_dot[[0, -1]], 0.0, atol=1e-14)


def test_motion_settings() -> None:
    m = motion_settings({"from": [0, 10, 0], "to": [30, 40, 20], "duration": 2.0})
    assert m.profile == "quintic" and m.samples == 200 and m.external_moment == (0.0, 0.0, 0.0)
    np.testing.assert_allclose(m.end, np.radians([30.0, 40.0, 20.0]))
    m = motion_settings(
        {
            "from": [0, 10, 0],
            "to": [0, 0, 0],
            "duration": 0.5,
            "profile": "cubic",
            "samples": 3,
            "external_moment": [1, 2, 3],
        }
    )
    assert m.profile == "cubic" and m.samples == 3 and m.external_moment == (1.0, 2.0, 3.0)
    with pytest.raises(ConfigError, match=r"^simulation\.motion\.duration: must lie in \(0, inf\), got 0$"):
        motion_settings({"from": [0, 0, 0], "to": [0, 0, 0], "duration": 0})


# --- motion files -------------------------------------------------------------------------------------------


def test_csv_with_analytic_rates_reproduces_eq30_torques(tmp_path: Path) -> None:
    """Trajectory 1 of Eq. 30 written as a motion file with its analytic rates gives eq30_trajectory's inputs
    and torques (ID-I, moment (5, 5, 5) N m) to 1e-9; without the rates, the spline's torques are close."""
    design = _id1()
    n = 200
    t = np.linspace(0.0, 2.0 * np.pi, n)
    ang, omega, omega_dot = _eq30_rates(1, t)
    motion = read_motion_csv(_write_csv(tmp_path / "eq30.csv", t, ang, omega, omega_dot))
    assert motion.has_rates and motion.source.endswith("eq30.csv")
    mine = sampled_trajectory(design, motion)
    ref = eq30_trajectory(design, 1, n)
    spm = cached_model(design)
    tau_mine = inverse_dynamics(spm, mine, (5.0, 5.0, 5.0)).tau
    tau_ref = inverse_dynamics(spm, ref, (5.0, 5.0, 5.0)).tau
    assert np.max(np.abs(tau_ref)) > 1.0
    np.testing.assert_allclose(tau_mine, tau_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mine.theta_in, ref.theta_in, atol=1e-12)
    np.testing.assert_allclose(mine.theta_ddot, ref.theta_ddot, atol=1e-9)
    # interpolated rates: torque error 2.3e-4 of the largest torque at N = 200 (docs/configuration.md,
    # 'Motion files')
    bare = read_motion_csv(_write_csv(tmp_path / "bare.csv", t, ang))
    assert not bare.has_rates
    tau_bare = inverse_dynamics(spm, sampled_trajectory(design, bare), (5.0, 5.0, 5.0)).tau
    assert np.max(np.abs(tau_bare - tau_ref)) < 5e-4 * np.max(np.abs(tau_ref))


def test_simulate_csv_matches_trajectory_1(tmp_path: Path) -> None:
    """Through the CLI: the same trajectory.csv as ``--trajectory 1`` (to its 10 printed digits)."""
    n = 120
    t = np.linspace(0.0, 2.0 * np.pi, n)
    ang, omega, omega_dot = _eq30_rates(1, t)
    csv = _write_csv(tmp_path / "eq30.csv", t, ang, omega, omega_dot)
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", str(ID1_TOML), "--trajectory", "1", "--samples", str(n), "--out", str(a)]) == 0
    assert main(["simulate", str(ID1_TOML), "--trajectory", str(csv), "--moment", "5", "5", "5", "--out", str(b)]) == 0
    ta = np.loadtxt(a / "trajectory.csv", delimiter=",", skiprows=1)
    tb = np.loadtxt(b / "trajectory.csv", delimiter=",", skiprows=1)
    assert (b / "trajectory.csv").read_text().splitlines()[0] == CSV_HEADER
    np.testing.assert_allclose(tb, ta, rtol=1e-9, atol=1e-9)
    summary = json.loads((b / "summary.json").read_text())
    assert summary["rates"] == "given" and summary["trajectory"] == str(csv) and summary["samples"] == n
    assert sorted(p.name for p in b.iterdir()) == ["motion.png", "summary.json", "trajectory.csv"]


def test_simulate_point_to_point_motion(tmp_path: Path) -> None:
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(
        ID1_TOML.read_text()
        + '\n[simulation.motion]\nfrom = [0, 0, 0]\nto = [30, 40, 20]\nduration = 1.5\nprofile = "cubic"\n'
        + "samples = 101\nexternal_moment = [0, 0, 1]\n"
    )
    out = tmp_path / "out"
    assert main(["simulate", str(cfg), "--trajectory", "motion", "--out", str(out)]) == 0
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert table.shape == (101, 10)
    np.testing.assert_allclose(table[:, 0], np.linspace(0.0, 1.5, 101), atol=1e-12)
    np.testing.assert_allclose(
        orientation_matrix(*table[-1, 4:7]), orientation_matrix(*np.radians([30, 40, 20])), atol=1e-9
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rates"] == "closed form" and summary["external_moment_Nm"] == [0.0, 0.0, 1.0]
    # without --trajectory motion, the default is still the validation motion, which this config lacks
    err_out = tmp_path / "none"
    assert main(["simulate", str(cfg), "--out", str(err_out)]) == 2
    assert not err_out.exists()


def test_unreachable_motion_names_time_and_orientation() -> None:
    t = np.linspace(0.0, 0.3, 4)
    motion = SampledMotion(t, np.radians([[0, 10, 0], [0, 40, 0], [0, 80, 0], [0, 100, 0]]).astype(float))
    with pytest.raises(
        UnreachableMotionError,
        match=r"^at t = 0\.2 s: orientation \(phi, tilt, sigma\) = \(0\.000, 80\.000, 0\.000\) deg is unreachable: leg \d",
    ) as info:
        sampled_trajectory(_id1(), motion)
    assert info.value.time == pytest.approx(0.2) and info.value.orientation_deg == pytest.approx((0.0, 80.0, 0.0))


# --- bad input through the CLI ------------------------------------------------------------------------------

GOOD_ROWS = "0,0,10,0\n0.1,5,12,2\n0.2,10,14,4\n0.3,15,16,6\n"


def _bad_csv(tmp_path: Path, text: str) -> str:
    path = tmp_path / "motion.csv"
    path.write_text(text)
    return str(path)


BAD_FILES: list[tuple[str, str, str]] = [
    ("missing_column", "t,phi,theta\n0,0,10\n0.1,0,11\n", "missing column 'sigma'"),
    ("empty", "", "the motion file is empty"),
    ("blank", "\n  \n# only a comment\n", "the motion file is empty"),
    ("header_only", "t,phi,theta,sigma\n", "no data rows"),
    (
        "non_monotonic",
        "t,phi,theta,sigma\n0,0,10,0\n0.2,0,11,0\n0.15,0,12,0\n0.3,0,13,0\n",
        r"row 3 \(line 4\): t = 0\.15 s does not increase \(previous row: t = 0\.2 s\)",
    ),
    ("repeated_time", "t,phi,theta,sigma\n0,0,10,0\n0,0,11,0\n0.2,0,12,0\n0.3,0,13,0\n", r"row 2 \(line 3\): t = 0 s"),
    (
        "nan",
        "t,phi,theta,sigma\n0,0,10,0\n0.1,0,nan,0\n0.2,0,12,0\n0.3,0,13,0\n",
        r"row 2 \(line 3\), column theta: must be finite",
    ),
    ("inf", "t,phi,theta,sigma\n0,0,10,0\n0.1,0,11,inf\n0.2,0,12,0\n0.3,0,13,0\n", r"row 2 \(line 3\), column sigma"),
    (
        "not_a_number",
        "t,phi,theta,sigma\n0,0,10,0\n0.1,x,11,0\n0.2,0,12,0\n0.3,0,13,0\n",
        r"column phi: not a number: 'x'",
    ),
    (
        "short_row",
        "t,phi,theta,sigma\n0,0,10,0\n0.1,0,11\n0.2,0,12,0\n0.3,0,13,0\n",
        r"row 2 \(line 3\): 3 values, the header has 4",
    ),
    (
        "some_rates",
        "t,phi,theta,sigma,wx,wy,wz\n0,0,10,0,0,0,0\n0.1,0,11,0,0,0,0\n",
        "has rate columns wx,wy,wz but not ax,ay,az",
    ),
    ("unknown_column", "t,phi,theta,sigma,psi\n0,0,10,0,0\n", "unknown column 'psi'"),
    ("repeated_column", "t,phi,theta,sigma,phi\n0,0,10,0,0\n", "column 'phi' appears twice"),
    ("too_few_rows", "t,phi,theta,sigma\n0,0,10,0\n0.1,0,11,0\n0.2,0,12,0\n", "has 3 data rows; at least 4 are needed"),
    (
        "unreachable",
        "t,phi,theta,sigma\n0,0,10,0\n0.1,0,40,0\n0.2,0,80,0\n0.3,0,100,0\n",
        r"at t = 0\.2 s: orientation \(phi, tilt, sigma\) = \(0\.000, 80\.000, 0\.000\) deg is unreachable",
    ),
]


def _run_fails(argv: Sequence[str], out: Path, capsys: pytest.CaptureFixture[str], pattern: str) -> str:
    """Run the CLI; it must exit with 2, print one line matching ``pattern`` on stderr and write nothing."""
    capsys.readouterr()
    assert main(list(argv)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists() or (out.is_dir() and not any(out.iterdir()))
    assert "wrote" not in captured.out
    return lines[0]


@pytest.mark.parametrize(("case", "text", "pattern"), BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_motion_file_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str, text: str, pattern: str
) -> None:
    out = tmp_path / "out"
    csv = _bad_csv(tmp_path, text)
    line = _run_fails(["simulate", str(ID1_TOML), "--trajectory", csv, "--out", str(out)], out, capsys, pattern)
    if case != "unreachable":  # a format error names the file
        assert line.startswith(f"spm-pin simulate: error: {csv}: "), line


def test_missing_motion_file_and_unknown_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    for name in (str(tmp_path / "nope.csv"), "3"):
        _run_fails(
            ["simulate", str(ID1_TOML), "--trajectory", name, "--out", str(out)],
            out,
            capsys,
            r"--trajectory: .* is none of validation, 1, 2, motion and no such motion file exists",
        )


def test_forward_needs_even_times(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv = _bad_csv(tmp_path, "t,phi,theta,sigma\n0,0,10,0\n0.1,5,12,2\n0.25,10,14,4\n0.3,15,16,6\n")
    out = tmp_path / "out"
    _run_fails(
        ["simulate", str(ID1_TOML), "--trajectory", csv, "--forward", "--out", str(out)],
        out,
        capsys,
        r"--forward: needs uniformly spaced times",
    )


BAD_TABLES: list[tuple[str, str]] = [
    (
        "from = [0, 0, 0]\nto = [10, 10, 0]\nduration = 1\nspeed = 3\n",
        r"simulation\.motion\.speed: unknown key; valid keys are from, to, duration, profile, samples, external_moment",
    ),
    ("from = [0, 0]\nto = [10, 10, 0]\nduration = 1\n", r"simulation\.motion\.from: must have 3 values, got 2"),
    ("from = [0, 0, 0]\nto = [10, 10, 0, 1]\nduration = 1\n", r"simulation\.motion\.to: must have 3 values, got 4"),
    (
        "from = [0, 0, 0]\nto = [10, 10, 0]\nduration = 0\n",
        r"simulation\.motion\.duration: must lie in \(0, inf\), got 0",
    ),
    (
        "from = [0, 0, 0]\nto = [10, 10, 0]\nduration = -1\n",
        r"simulation\.motion\.duration: must lie in \(0, inf\), got -1",
    ),
    ("from = [0, 0, 0]\nto = [10, 10, 0]\n", r"simulation\.motion\.duration: is required"),
    (
        'from = [0, 0, 0]\nto = [10, 10, 0]\nduration = 1\nprofile = "linear"\n',
        r"simulation\.motion\.profile: must be one of 'cubic', 'quintic', got 'linear'",
    ),
    (
        "from = [0, 0, 0]\nto = [10, 10, 0]\nduration = 1\nsamples = 1\n",
        r"simulation\.motion\.samples: must lie in \[2, 1000000\], got 1",
    ),
    ('from = [0, 0, 0]\nto = [10, "a", 0]\nduration = 1\n', r"simulation\.motion\.to\[1\]: must be a number"),
    ("to = [10, 10, 0]\nduration = 1\n", r"simulation\.motion\.from: is required"),
    ("from = [0, 0, 0]\nto = [0, 100, 0]\nduration = 1\n", r"at t = [0-9.]+ s: orientation .* deg is unreachable"),
]


@pytest.mark.parametrize(("table", "pattern"), BAD_TABLES)
def test_bad_motion_table_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, pattern: str
) -> None:
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(ID1_TOML.read_text() + "\n[simulation.motion]\n" + table)
    out = tmp_path / "out"
    _run_fails(["simulate", str(cfg), "--trajectory", "motion", "--out", str(out)], out, capsys, pattern)


def test_motion_without_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    _run_fails(
        ["simulate", str(ID1_TOML), "--trajectory", "motion", "--out", str(out)],
        out,
        capsys,
        r"simulation\.motion: --trajectory motion needs a \[simulation\.motion\] table",
    )


# --- record -------------------------------------------------------------------------------------------------


def test_record_a_motion_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``spm-pin record --trajectory FILE.csv`` writes its self-contained HTML (a 1 s motion, 31 frames)."""
    t = np.linspace(0.0, 1.0, 21)
    R0, R1 = orientation_matrix(0.0, 0.0, 0.0)[0], orientation_matrix(*np.radians([30.0, 25.0, 10.0]))[0]
    Q, _, _ = geodesic_motion(R0, R1, t, 1.0, "quintic")
    csv = _write_csv(tmp_path / "p2p.csv", t, orientation_angles(Q))
    html = tmp_path / "anim.html"
    assert main(["record", str(ID1_TOML), "--trajectory", str(csv), "--out", str(html)]) == 0
    page = html.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in page and "set_animation" in page
    assert "31 frames" in capsys.readouterr().out
    bad = _bad_csv(tmp_path, "t,phi,theta,sigma\n0,0,10,0\n")
    out_html = tmp_path / "bad.html"
    _run_fails(
        ["record", str(ID1_TOML), "--trajectory", bad, "--out", str(out_html)], out_html, capsys, "has 1 data rows"
    )
    assert not out_html.exists()


def test_record_and_view_take_user_motions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``record --trajectory motion`` records [simulation.motion]; ``view`` parses a motion file and plays a
    user motion in real time by default (``scenario_motion``)."""
    from spm_pin import viz
    from spm_pin.cli import build_parser

    cfg = tmp_path / "cfg.toml"
    cfg.write_text(ID1_TOML.read_text() + "\n[simulation.motion]\nfrom = [0, 0, 0]\nto = [20, 30, 0]\nduration = 0.5\n")
    html = tmp_path / "p2p.html"
    assert main(["record", str(cfg), "--trajectory", "motion", "--out", str(html)]) == 0
    assert html.is_file() and "16 frames" in capsys.readouterr().out
    args = build_parser().parse_args(["view", str(cfg), "--trajectory", str(tmp_path / "m.csv")])
    assert args.trajectory == str(tmp_path / "m.csv")
    t = np.linspace(0.0, 0.3, 4)
    motion = SampledMotion(t, np.radians([[0, 10, 0], [5, 12, 2], [10, 14, 4], [15, 16, 6]]).astype(float))
    traj, slowdown = viz.scenario_motion(_id1(), None, "m.csv", motion=motion)
    assert slowdown == 1.0 and len(traj) == 4
    assert viz.scenario_motion(_id1(), None, "m.csv", slowdown=3.0, motion=motion)[1] == 3.0
