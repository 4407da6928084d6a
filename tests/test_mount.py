"""The SPM on a host robot of example-robot-data (spm_pin.mount, [mount], ``spm-pin mount``).

References are computed here by other routes: the SPM as a point mass on the host's flange for the static
holding torques, the combined tree's RNEA with the host at rest for the torques along a motion, and the time
derivative of the bodies' momentum (central differences) for the base reaction wrench.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spm_pin import cli
from spm_pin.config import load_toml, mount_settings
from spm_pin.design import Design
from spm_pin.dynamics import eq30_trajectory
from spm_pin.errors import ConfigError
from spm_pin.inertia import mass_properties
from spm_pin.kinematics import inverse_kinematics
from spm_pin.model import SpmModel
from spm_pin.mount import (
    HOSTS,
    SPM_BASE,
    MountSettings,
    base_wrench,
    combined_model,
    combined_urdf,
    load_host,
    mount_report,
    robots_dir,
    scene_urdf,
)
from spm_pin.urdf import STUB_MASS

G = np.array([0.0, 0.0, -9.81])
DESIGN_TOML = "[design]\nalpha1 = 47.2\nalpha2 = 91.7\nbeta = 88.4\na = 0.012\nR = 0.1659\n"
#: an orthogonal general SPM (the Agile Eye's angles)
AGILE = Design.from_degrees(90.0, 90.0, 54.7356, 0.01, 0.1, architecture="general", gamma=54.7356)


def _mount(**kw: object) -> MountSettings:
    args: dict[str, object] = {"robot": "ur10", "xyz": (0.0, 0.0, 0.2), "configurations": 20}
    args.update(kw)
    return MountSettings(**args)  # type: ignore[arg-type]


def _config(path: Path, mount: str) -> Path:
    path.write_text(DESIGN_TOML + "\n[mount]\n" + mount, encoding="utf-8")
    return path


def _home_q(spm: SpmModel) -> np.ndarray:
    ik = inverse_kinematics(spm.design, np.eye(3)[None])
    return spm.configuration(np.eye(3)[None], ik.theta_in)[0]


# ------------------------------------------------------------------------------------------------------
# the host robots
# ------------------------------------------------------------------------------------------------------


def test_robots_dir_is_the_installed_package_data() -> None:
    root = robots_dir()
    assert root.is_dir() and root.parts[-2:] == ("example-robot-data", "robots")
    assert (root / "ur_description" / "meshes" / "ur10" / "visual" / "base.dae").is_file()


@pytest.mark.parametrize("name", sorted(HOSTS))
def test_every_host_loads_at_its_flange(name: str) -> None:
    robot = HOSTS[name]
    assert (robots_dir() / robot.urdf).is_file()
    host = load_host(name)
    assert host.path == robots_dir() / robot.urdf and host.link == robot.frame
    n = 7 if name == "panda" else 6
    assert host.model.nq == host.model.nv == n == len(host.joints) == len(robot.home_deg)
    assert np.all(host.effort > 0)
    assert host.model.frames[host.frame_id].name == robot.frame
    assert "package://" not in host.urdf and "transmission" not in host.urdf
    # every mesh of the cut URDF is an existing file
    for uri in {part.split('"')[0] for part in host.urdf.split('filename="')[1:]}:
        assert uri.startswith("file://") and Path(uri[len("file://") :]).is_file(), uri
    lo, hi = host.model.lowerPositionLimit, host.model.upperPositionLimit
    q = np.radians(robot.home_deg)
    assert np.all((lo <= q) & (q <= hi))


def test_the_tool_beyond_the_mount_frame_is_removed() -> None:
    panda = load_host("panda")
    assert set(panda.removed) == {"panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"}
    full = pin.buildModelFromUrdf(str(panda.path))
    hand = sum(full.inertias[j].mass for j in range(full.njoints)) - sum(Y.mass for Y in panda.model.inertias)
    assert hand > 0.7  # the hand and its fingers
    assert set(load_host("panda", "panda_hand").removed) == {"panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"}
    # a joint names its child link
    assert load_host("ur10", "wrist_3_joint").link == "wrist_3_link"
    assert set(load_host("ur10", "wrist_3_joint").removed) == {"ee_link", "tool0"}
    assert load_host("ur5").removed == ()


# ------------------------------------------------------------------------------------------------------
# the combined model and URDF
# ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", ["ur10", "panda"])
def test_combined_model_and_urdf_agree(id1: Design, robot: str) -> None:
    mount = _mount(robot=robot, rpy=(0.3, -0.2, 1.0), xyz=(0.01, -0.02, 0.15))
    host = mount.host
    model = combined_model(id1, mount)
    assert model.nq == model.nv == host.model.nq + 9
    urdf_model = pin.buildModelFromXML(combined_urdf(id1, mount))
    assert urdf_model.nq == host.model.nq + 9
    assert sorted(urdf_model.names) == sorted(model.names)
    rng = np.random.default_rng(3)
    q_h = mount.samples()[1]
    q_spm = rng.uniform(-1.0, 1.0, 9)
    gravities = []
    for m in (model, urdf_model):
        q = pin.neutral(m)
        for name, x in zip((*host.joints, *SpmModel.build(id1).model.names[1:]), (*q_h, *q_spm), strict=True):
            q[m.joints[m.getJointId(name)].idx_q] = x
        g = pin.computeGeneralizedGravity(m, m.createData(), q)
        gravities.append({name: g[m.joints[m.getJointId(name)].idx_v] for name in m.names[1:]})
        d = m.createData()
        pin.framesForwardKinematics(m, d, q)
        gravities[-1]["O"] = d.oMf[m.getFrameId(SPM_BASE, pin.FrameType.BODY)].homogeneous
    for name in gravities[0]:
        np.testing.assert_allclose(gravities[0][name], gravities[1][name], rtol=1e-9, atol=1e-9)
    # the SPM base sits at the given pose in the mount frame
    hd = host.model.createData()
    pin.framesForwardKinematics(host.model, hd, q_h)
    np.testing.assert_allclose(gravities[0]["O"], (hd.oMf[host.frame_id] * mount.placement).homogeneous, atol=1e-12)
    # the closed loops live on the combined model too
    assert SpmModel(model, id1).idx_q.shape == (3, 3)


def test_exported_combined_urdf_is_valid(tmp_path: Path, id1: Design) -> None:
    import yourdfpy

    cfg = _config(tmp_path / "c.toml", 'robot = "ur10"\nxyz = [0.0, 0.0, 0.2]\nrpy_deg = [0.0, 0.0, 90.0]\n')
    out = tmp_path / "ur10_spm.urdf"
    assert cli.main(["urdf", "export", str(cfg), "-o", str(out)]) == 0
    exe = Path(sys.executable).with_name("check_urdf")
    res = subprocess.run([str(exe), str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "root Link: world" in res.stdout, res.stdout + res.stderr
    robot = yourdfpy.URDF.load(str(out))
    assert len(robot.actuated_joint_names) == 15
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == 15
    geom = pin.buildGeomFromUrdf(model, str(out), pin.GeometryType.VISUAL)
    assert any(g.meshPath.endswith("upperarm.dae") for g in geom.geometryObjects)
    mass = sum(Y.mass for Y in model.inertias) - sum(Y.mass for Y in load_host("ur10").model.inertias)
    assert mass == pytest.approx(mass_properties(id1).total + 2 * STUB_MASS, rel=1e-12)


# ------------------------------------------------------------------------------------------------------
# payload and static holding torques
# ------------------------------------------------------------------------------------------------------


def test_payload_and_static_holding_against_a_point_mass(id1: Design) -> None:
    mount = _mount(rpy=(0.2, 0.4, -0.7), configurations=30)
    report = mount_report(id1, mount)
    host = mount.host
    # the SPM's mass and COM at home from the standalone tree, in the mount frame
    spm = SpmModel.build(id1)
    data = spm.model.createData()
    com_b = pin.centerOfMass(spm.model, data, _home_q(spm))
    mass = pin.computeTotalMass(spm.model)
    assert mass == pytest.approx(mass_properties(id1).total + 2 * STUB_MASS, rel=1e-12)
    com_f = mount.placement.act(com_b)
    p = report["payload"]
    assert p["mass_kg"] == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(p["com_m"], com_f, atol=1e-12)
    I_c, I_o = np.array(p["inertia_com_kgm2"]), np.array(p["inertia_frame_origin_kgm2"])
    np.testing.assert_allclose(I_o - I_c, mass * (com_f @ com_f * np.eye(3) - np.outer(com_f, com_f)), atol=1e-12)
    # the host with a point mass at the COM: its gravity torques
    point = pin.Model(host.model)
    frame = point.frames[host.frame_id]
    point.appendBodyToJoint(
        frame.parentJoint, pin.Inertia(mass, frame.placement.act(com_f), np.zeros((3, 3))), pin.SE3.Identity()
    )
    pd = point.createData()
    model = combined_model(id1, mount)
    cd = model.createData()
    q_spm = _home_q(spm)
    ratios = []
    for qh in mount.samples():
        tau = pin.computeGeneralizedGravity(point, pd, qh)
        q = np.concatenate([qh, q_spm])  # appendModel puts the host's joints first
        np.testing.assert_allclose(pin.computeGeneralizedGravity(model, cd, q)[:6], tau, atol=1e-9)
        ratios.append(np.abs(tau) / host.effort)
    ratios_arr = np.array(ratios)
    s = report["static"]
    assert s["configurations"] == 31
    assert s["max_effort_ratio"] == pytest.approx(ratios_arr.max(), rel=1e-10)
    k, j = np.unravel_index(np.argmax(ratios_arr), ratios_arr.shape)
    assert s["joint"] == host.joints[j]
    np.testing.assert_allclose(s["configuration_deg"], np.degrees(mount.samples()[k]), atol=1e-5)
    np.testing.assert_allclose(
        s["nominal_torque_Nm"], pin.computeGeneralizedGravity(point, pd, mount.nominal), atol=1e-9
    )
    assert s["max_effort_ratio_host_alone"] < s["max_effort_ratio"]


# ------------------------------------------------------------------------------------------------------
# base reaction wrench and torques along the Eq. 30 trajectories
# ------------------------------------------------------------------------------------------------------


def _momentum(spm: SpmModel, design: Design, which: int, t: np.ndarray) -> np.ndarray:
    """Linear and angular momentum about O (base frame) of the tree's bodies: sum of Y_j v_j."""
    tr = eq30_trajectory(design, which, t=t)
    q = spm.configuration(tr.Q, tr.theta_in)
    v = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
    model, data = spm.model, spm.model.createData()
    out = np.zeros((len(t), 6))
    for k in range(len(t)):
        pin.forwardKinematics(model, data, q[k], v[k])
        for j in range(1, model.njoints):
            out[k] += data.oMi[j].act(model.inertias[j] * data.v[j]).vector
    return out


@pytest.mark.parametrize(("design", "which"), [("id1", 1), ("id1", 2), ("agile", 1)])
def test_base_wrench_is_the_rate_of_momentum(design: str, which: int, request: pytest.FixtureRequest) -> None:
    d = request.getfixturevalue("id1") if design == "id1" else AGILE
    spm = SpmModel.build(d)
    t = np.linspace(0.05, 6.2, 9)
    moment = np.array([1.0, -2.0, 0.5])
    g = np.array([3.0, -1.0, -9.0])
    w = base_wrench(spm, eq30_trajectory(d, which, t=t), moment, g)
    eps = 1e-5
    dh = (_momentum(spm, d, which, t + eps) - _momentum(spm, d, which, t - eps)) / (2.0 * eps)
    mass = sum(Y.mass for Y in spm.model.inertias)
    data = spm.model.createData()
    tr = eq30_trajectory(d, which, t=t)
    com = np.array([pin.centerOfMass(spm.model, data, qk) for qk in spm.configuration(tr.Q, tr.theta_in)])
    scale = np.abs(dh).max()
    np.testing.assert_allclose(w.force, mass * g - dh[:, :3], atol=1e-6 * scale)
    np.testing.assert_allclose(w.moment, moment + np.cross(com, mass * g) - dh[:, 3:], atol=1e-6 * scale)
    np.testing.assert_allclose(w.inertial, -dh, atol=1e-6 * scale)
    s = w.summary()
    assert s["max_force_N"] == pytest.approx(np.linalg.norm(w.force, axis=1).max())
    assert s["weight_N"] == pytest.approx(mass * np.linalg.norm(g))


def test_base_wrench_at_rest_is_the_weight(id1: Design) -> None:
    spm = SpmModel.build(id1)
    tr = eq30_trajectory(id1, 1, t=np.array([0.0]))  # phi_dot = sigma_dot = 0 at t = 0, accelerations not
    still = type(tr)(
        tr.t, tr.orientation, tr.Q, 0 * tr.omega, 0 * tr.omega_dot, tr.theta_in, 0 * tr.theta_dot, 0 * tr.theta_ddot
    )
    w = base_wrench(spm, still)
    mass = mass_properties(id1).total + 2 * STUB_MASS
    np.testing.assert_allclose(w.force[0], mass * G, atol=1e-12)
    com = pin.centerOfMass(spm.model, spm.model.createData(), spm.configuration(tr.Q, tr.theta_in)[0])
    np.testing.assert_allclose(w.moment[0], np.cross(com, mass * G), atol=1e-12)


def test_host_torques_along_a_trajectory_against_the_combined_rnea(id1: Design) -> None:
    """With the host at rest, the host rows of the combined tree's RNEA (world gravity, the SPM's joints
    moving) are the holding torques: the closures act between SPM bodies only."""
    mount = _mount(robot="ur5", rpy=(0.0, 0.5, 0.0), configurations=3, trajectory_samples=40)
    report = mount_report(id1, mount)
    host, model = mount.host, combined_model(id1, mount)
    data = model.createData()
    spm = SpmModel.build(id1)
    for which in ("1", "2"):
        tr = eq30_trajectory(id1, int(which), 40)
        qs = spm.configuration(tr.Q, tr.theta_in)
        vs = spm.velocity(tr.Q, tr.theta_in, tr.omega, tr.theta_dot)
        acc = spm.acceleration(tr.Q, tr.theta_in, tr.omega, tr.omega_dot, tr.theta_dot, tr.theta_ddot)
        best = 0.0
        for i, qh in enumerate(mount.samples()):
            tau = np.array(
                [
                    pin.rnea(model, data, np.r_[qh, q], np.r_[np.zeros(6), v], np.r_[np.zeros(6), a])[:6]
                    for q, v, a in zip(qs, vs, acc, strict=True)
                ]
            )
            r = np.abs(tau) / host.effort
            if i == 0:
                nominal = report["trajectories"][which]["nominal"]
                assert nominal["max_effort_ratio"] == pytest.approx(r.max(), rel=1e-9)
                np.testing.assert_allclose(nominal["max_abs_torque_Nm"], np.abs(tau).max(axis=0), rtol=1e-9, atol=1e-9)
            best = max(best, r.max())
        assert report["trajectories"][which]["max_effort_ratio"] == pytest.approx(best, rel=1e-9)
    assert report["max_effort_ratio"] == pytest.approx(
        max(report["static"]["max_effort_ratio"], *(t["max_effort_ratio"] for t in report["trajectories"].values()))
    )


# ------------------------------------------------------------------------------------------------------
# the report, the config and the commands
# ------------------------------------------------------------------------------------------------------


def test_mount_command_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = _config(tmp_path / "m.toml", 'robot = "ur10"\nxyz = [0.0, 0.0, 0.2]\nconfigurations = 10\n')
    out = tmp_path / "report.json"
    assert cli.main(["mount", str(cfg), "--json", "-o", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    report = json.loads(out.read_text(encoding="utf-8"))
    assert printed == report
    assert set(report) == {
        "robot", "urdf", "frame", "link", "removed_links", "xyz_m", "rpy_deg", "nq", "host_joints",
        "effort_limits_Nm", "host_configuration_deg", "payload", "static", "trajectories", "max_effort_ratio",
    }  # fmt: skip
    assert report["nq"] == {"host": 6, "combined": 15} and report["frame"] == "tool0"
    assert report["host_configuration_deg"] == list(HOSTS["ur10"].home_deg)
    assert set(report["payload"]) >= {"mass_kg", "com_m", "inertia_com_kgm2", "inertia_frame_origin_kgm2"}
    assert set(report["trajectories"]) == {"1", "2"}
    for t in report["trajectories"].values():
        assert set(t) == {
            "samples",
            "base_wrench",
            "max_effort_ratio",
            "joint",
            "configuration_deg",
            "time_s",
            "nominal",
        }
        assert set(t["base_wrench"]) >= {"max_force_N", "max_moment_Nm", "max_force_time_s", "max_moment_time_s"}
        np.testing.assert_allclose(t["base_wrench"]["gravity_in_base_mps2"], [0, 0, 9.81], atol=1e-9)  # tool down
    assert cli.main(["mount", str(cfg)]) == 0
    text = capsys.readouterr().out
    assert "payload at tool0" in text and "max effort ratio" in text


def test_config_mount_section(tmp_path: Path) -> None:
    cfg = _config(
        tmp_path / "p.toml",
        'robot = "panda"\nframe = "panda_hand"\nxyz = [0, 0, 0.1]\nrpy_deg = [180, 0, 45]\n'
        "host_configuration_deg = [0, -30, 0, -120, 0, 90, 45]\nseed = 4\nexternal_moment = [0, 0, 1]\n",
    )
    m = mount_settings(load_toml(cfg))
    assert m is not None and m.robot == "panda" and m.frame == "panda_hand" and m.seed == 4
    np.testing.assert_allclose(m.rpy, [math.pi, 0.0, math.pi / 4])
    np.testing.assert_allclose(m.nominal, np.radians([0, -30, 0, -120, 0, 90, 45]))
    assert m.samples().shape == (201, 7)
    assert mount_settings({"design": {}}) is None
    assert _mount().frame == "tool0"


@pytest.mark.parametrize(
    ("mount", "key", "words"),
    [
        ('robot = "ur11"', "mount.robot", ["'ur10'", "'panda'"]),
        ('robot = "ur10"\nframe = "flange"', "mount.frame", ["'flange'", "tool0", "wrist_3_link"]),
        ('robot = "ur10"\nxyz = [0, 0]', "mount.xyz", ["3 values"]),
        ('robot = "ur10"\nrpy_deg = [0, 0, 0, 1]', "mount.rpy_deg", ["3 values"]),
        ('robot = "ur10"\nhost_configuration_deg = [0, 0]', "mount.host_configuration_deg", ["6 values"]),
        ('robot = "panda"\nhost_configuration_deg = [0, 0, 0, 0, 0, 0, 0]', "mount.host_configuration_deg", ["panda_joint4"]),
        ('robot = "panda"\nframe = "panda_leftfinger"', "mount.frame", ["prismatic"]),
        ('robot = "ur10"\npose = [0, 0, 0, 0, 0, 0]', "mount.pose", ["unknown key"]),
        ("frame = 'tool0'", "mount.robot", ["required"]),
    ],
)  # fmt: skip
def test_bad_mount_is_a_one_line_error_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], mount: str, key: str, words: list[str]
) -> None:
    cfg = _config(tmp_path / "bad.toml", mount + "\n")
    with pytest.raises(ConfigError) as exc:
        mount_settings(load_toml(cfg))
    assert exc.value.field == key
    for command in (["mount", str(cfg), "-o"], ["urdf", "export", str(cfg), "-o"]):
        out = tmp_path / "out" / "file"
        capsys.readouterr()
        assert cli.main([*command, str(out)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and f"{key}:" in err, err
        assert all(w in err for w in words), err
        assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_mount_without_section_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "d.toml"
    cfg.write_text(DESIGN_TOML, encoding="utf-8")
    assert cli.main(["mount", str(cfg)]) == 2
    assert "mount: the config has no [mount] section" in capsys.readouterr().err


def test_simulate_reports_the_base_wrench(tmp_path: Path) -> None:
    alone = tmp_path / "alone.toml"
    alone.write_text(DESIGN_TOML, encoding="utf-8")
    mounted = _config(tmp_path / "ur.toml", 'robot = "ur10"\nxyz = [0.0, 0.0, 0.2]\n')
    infos = []
    for cfg in (alone, mounted):
        out = tmp_path / cfg.stem
        assert cli.main(["simulate", str(cfg), "--trajectory", "1", "--samples", "60", "--out", str(out)]) == 0
        infos.append(json.loads((out / "summary.json").read_text(encoding="utf-8"))["base_wrench"])
    a, m = infos
    assert a["mount"] is None and m["mount"] == {"robot": "ur10", "frame": "tool0"}
    np.testing.assert_allclose(a["gravity_in_base_mps2"], G)
    np.testing.assert_allclose(m["gravity_in_base_mps2"], -G, atol=1e-9)
    assert a["weight_N"] == pytest.approx(m["weight_N"]) and a["max_inertial_force_N"] == pytest.approx(
        m["max_inertial_force_N"]
    )
    assert a["max_force_N"] >= a["weight_N"] - a["max_inertial_force_N"]
    assert a["max_moment_Nm"] > math.sqrt(75.0) - 1.0  # the external moment (5, 5, 5) N m passes to the base


def test_scene_of_the_spm_on_its_host(id1: Design, tmp_path: Path) -> None:
    from spm_pin.viz import load_visual_model, motion_frames, recording_html

    mount = _mount(robot="panda")
    vm = load_visual_model(id1, *scene_urdf(id1, mount))
    assert vm.model.nq == 9  # the host's joints are locked at its nominal configuration
    host_geoms = [g for g in vm.visual_model.geometryObjects if g.name.startswith("panda_link")]
    assert len(host_geoms) == 8 and all(g.parentJoint == 0 for g in host_geoms)
    data = vm.model.createData()
    pin.framesForwardKinematics(vm.model, data, pin.neutral(vm.model))
    hd = mount.host.model.createData()
    pin.framesForwardKinematics(mount.host.model, hd, mount.nominal)
    O = data.oMf[vm.model.getFrameId(SPM_BASE)]
    np.testing.assert_allclose(O.homogeneous, (hd.oMf[mount.host.frame_id] * mount.placement).homogeneous, atol=1e-12)
    tr = eq30_trajectory(id1, 1, 30)
    frames = motion_frames(vm, tr.t, tr.Q, tr.theta_in, fps=4.0, duration=1.0)
    page, scene = recording_html(id1, frames, vm=vm)
    assert len(page) < 3e6 and scene.vm is vm
