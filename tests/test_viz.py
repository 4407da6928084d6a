"""meshcat scene of a design: loading, coverage of the bodies, poses along trajectories, self-contained HTML,
and the meshcat server / ``spm-pin view`` process life cycle."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
import psutil
import pytest
import references
import umsgpack

from spm_pin import viz
from spm_pin.dynamics import eq30_trajectory
from spm_pin.errors import SpmError
from spm_pin.kinematics import ETA, v_axes, w_axes

ID1_TOML = """
[design]
alpha1 = 47.2
alpha2 = 91.7
beta = 88.4
a = 0.0120
R = 0.1659
"""


@pytest.fixture(scope="module")
def id1_vm():
    from spm_pin.design import Design

    return viz.load_visual_model(Design.from_degrees(47.2, 91.7, 88.4, 0.0120, 0.1659))


def _recorded(vm, frames=None):
    window = viz.SceneRecorder()
    viewer = meshcat.Visualizer(window=window)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene = viz.build_scene(vm.design, viewer, vm=vm, framing_q=None if frames is None else frames.q)
    if frames is not None:
        viewer.set_animation(viz.make_animation(scene, frames), play=True, repetitions=np.inf)
    return window, scene


def _traj_frames(vm, which=1, duration=2.0, fps=30.0):
    n = int(duration * fps) + 1
    traj = eq30_trajectory(vm.design, which, t=np.arange(n) / fps)
    return viz.motion_frames(vm, traj.t, traj.Q, traj.theta_in, fps=fps), traj


def _animation_tracks(window) -> dict[str, dict[str, np.ndarray]]:
    """path -> {"position": (n, 3), "quaternion": (n, 4) xyzw} from the recorded set_animation command."""
    cmds = [c for c in window.commands if c["type"] == "set_animation"]
    assert len(cmds) == 1
    out = {}
    for item in cmds[0]["animations"]:
        tracks = {}
        for tr in item["clip"]["tracks"]:
            keys = sorted(tr["keys"], key=lambda k: k["time"])
            tracks[tr["name"].lstrip(".")] = np.array([k["value"] for k in keys], dtype=float)
        out[item["path"]] = tracks
    return out


def _track_transform(tracks, k) -> np.ndarray:
    x, y, z, w = tracks["quaternion"][k]
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    T[:3, 3] = tracks["position"][k]
    return T


def test_scene_loads_and_every_body_has_a_visual(id1_vm):
    window, scene = _recorded(id1_vm)
    model, geoms = id1_vm.model, id1_vm.visual_model
    with_visual = {g.parentJoint for g in geoms.geometryObjects}
    assert 0 in with_visual, "the base (guide) has no visual"
    # the bodies: three sliding units, three distal links and the platform (on leg1_xi); the stubs of
    # legs 2, 3 carry a numerical placeholder mass (1e-8 kg) and are not bodies
    # (docs/conventions.md, 'The kinematic tree and the loop cut')
    bodies = [f"leg{i}_{k}" for i in (1, 2, 3) for k in ("theta", "psi")] + ["leg1_xi"]
    massive = [model.names[j] for j in range(1, model.njoints) if model.inertias[j].mass > 1e-6]
    assert sorted(massive) == sorted(bodies)
    for name in bodies:
        assert model.getJointId(name) in with_visual, f"body on joint {name} has no visual"
    # every geometry became a meshcat object under its joint's node
    objects = {c["path"] for c in window.commands if c["type"] == "set_object"}
    assert len(geoms.geometryObjects) > len(bodies)
    for g in geoms.geometryObjects:
        assert f"/meshcat/{viz.VISUALS}/{model.names[g.parentJoint]}/{g.name}" in objects
    # joint axes u, v, w of each leg and the frame at O
    for i in range(1, 4):
        for kind in ("theta", "psi", "xi"):
            assert f"/meshcat/{viz.AXES}/leg{i}_{kind}/axis" in objects
    assert any(p.startswith(f"/meshcat/{viz.FRAME_O}/") for p in objects)
    # three distinct leg colours from the URDF materials
    cols = np.array([c[:3] for c in scene.leg_colors])
    assert min(np.linalg.norm(cols[a] - cols[b]) for a, b in ((0, 1), (0, 2), (1, 2))) > 0.2


def test_animation_poses_follow_the_kinematics(id1_vm):
    frames, traj = _traj_frames(id1_vm, which=1, duration=1.0)
    window, scene = _recorded(id1_vm, frames)
    tracks = _animation_tracks(window)
    model, geoms = id1_vm.model, id1_vm.visual_model
    data, gdata = model.createData(), pin.GeometryData(geoms)
    design = id1_vm.design
    a1, a2 = design.alpha1, design.alpha2
    v0 = np.array([0.0, np.sin(a1), -np.cos(a1)])
    w_ref = np.array([0.0, np.sin(np.pi - a1 - a2), np.cos(np.pi - a1 - a2)])
    local = {}
    for c in window.commands:
        if c["type"] == "set_transform":
            local[c["path"]] = np.array(c["matrix"], dtype=float).reshape(4, 4).T
    v, w = v_axes(design, frames.theta_in), w_axes(design, frames.Q)
    assert len(tracks[f"/meshcat/{viz.VISUALS}/leg1_xi"]["quaternion"]) == len(frames.t)
    for k in (0, len(frames.t) // 3, len(frames.t) - 1):
        # the platform node's rotation is Q of the trajectory at that time
        T_plat = _track_transform(tracks[f"/meshcat/{viz.VISUALS}/leg1_xi"], k)
        np.testing.assert_allclose(T_plat[:3, :3], traj.Q[k], atol=1e-9)
        np.testing.assert_allclose(T_plat[:3, 3], 0.0, atol=1e-12)
        for i in range(3):
            # the distal link frame takes v0 to v_i and w_ref to w_i (kinematics)
            T_d = _track_transform(tracks[f"/meshcat/{viz.VISUALS}/leg{i + 1}_psi"], k)
            np.testing.assert_allclose(T_d[:3, :3] @ v0, v[k, i], atol=1e-9)
            np.testing.assert_allclose(T_d[:3, :3] @ w_ref, w[k, i], atol=1e-9)
            # the slider frame is Rz(eta_i - theta_i)
            T_s = _track_transform(tracks[f"/meshcat/{viz.VISUALS}/leg{i + 1}_theta"], k)
            c, s = np.cos(ETA[i] - frames.theta_in[k, i]), np.sin(ETA[i] - frames.theta_in[k, i])
            np.testing.assert_allclose(T_s[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-9)
            # the axes follow their joints
            np.testing.assert_allclose(
                _track_transform(tracks[f"/meshcat/{viz.AXES}/leg{i + 1}_psi"], k), T_d, atol=1e-12
            )
        # node placement x local placement of every visual = Pinocchio's geometry placement
        pin.forwardKinematics(model, data, frames.q[k])
        pin.updateGeometryPlacements(model, data, geoms, gdata)
        n_distal = sum(model.names[g.parentJoint].endswith("_psi") for g in geoms.geometryObjects)
        assert n_distal >= 3  # the in-plane check below runs on every leg's distal visuals
        for gid, g in enumerate(geoms.geometryObjects):
            jname = model.names[g.parentJoint]
            node = f"/meshcat/{viz.VISUALS}/{jname}"
            T_node = np.eye(4) if g.parentJoint == 0 else _track_transform(tracks[node], k)
            T = T_node @ local[f"{node}/{g.name}"]
            np.testing.assert_allclose(T, gdata.oMg[gid].homogeneous, atol=1e-9)
            if jname.endswith("_psi"):
                # a distal visual lies in the plane of v_i and w_i, between them
                i = int(jname[3]) - 1
                p = T[:3, 3] / np.linalg.norm(T[:3, 3])
                n = np.cross(v[k, i], w[k, i])
                n /= np.linalg.norm(n)
                assert abs(p @ n) < 0.1
                ang = np.arccos(np.clip(p @ v[k, i], -1, 1)) + np.arccos(np.clip(p @ w[k, i], -1, 1))
                assert ang == pytest.approx(a2, abs=0.1)


def test_loop_closes_at_every_frame(id1_vm):
    frames, _ = _traj_frames(id1_vm, which=2, duration=2 * np.pi)
    res = id1_vm.spm.closure_residual(frames.q)
    assert res.max_position < 1e-9 and res.max_rotation < 1e-9
    assert frames.closure_error[0] < 1e-9


_UUID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")


def _canonical(obj, ids):
    """meshcat's commands with their random object UUIDs numbered in order of appearance."""
    if isinstance(obj, dict):
        return {k: _canonical(v, ids) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_canonical(v, ids) for v in obj]
    if isinstance(obj, str) and _UUID.match(obj):
        return ids.setdefault(obj, f"uuid{len(ids)}")
    return obj


def _scene_commands(page: str) -> list:
    import base64

    blobs = re.findall(r"fetch\(\"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)\"\)", page)
    return [_canonical(umsgpack.unpackb(base64.b64decode(b)), {}) for b in blobs]


def test_recorder_matches_a_real_meshcat_server(id1_vm):
    """The in-process recorder writes the scene a real server would; the server ends with the block."""
    frames, _ = _traj_frames(id1_vm, which=1, duration=0.5)
    with viz.meshcat_server() as viewer:
        proc = viewer.window.server_proc
        assert proc.poll() is None
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            scene = viz.build_scene(id1_vm.design, viewer, vm=id1_vm, framing_q=frames.q)
        viewer.set_animation(viz.make_animation(scene, frames), play=True, repetitions=np.inf)
        served = viewer.static_html()
    assert proc.poll() is not None, "the meshcat server is still running"
    assert not psutil.pid_exists(proc.pid) or psutil.Process(proc.pid).status() == psutil.STATUS_ZOMBIE
    window, _ = _recorded(id1_vm, frames)
    mine, theirs = _scene_commands(window.get_scene()), _scene_commands(served)
    assert len(mine) == len(theirs) > 100
    assert mine == theirs


def test_html_is_self_contained_small_and_dense(tmp_path, id1_vm):
    design = id1_vm.design
    traj, slow = viz.scenario_motion(design, None, "1", fps=30.0)
    out = tmp_path / "anim.html"
    res = viz.record_design(design, traj, out, fps=30.0)
    page = out.read_text(encoding="utf-8")
    assert references.external_urls(page) == []
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", page, re.I)
    assert "MeshCat.Viewer" in page
    cmds = _scene_commands(page)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1 and anims[0]["options"]["repetitions"] == float("inf")
    assert res.size_bytes == out.stat().st_size < 5_000_000
    assert res.n_frames / (2 * np.pi) >= 25.0
    assert res.duration == pytest.approx(2 * np.pi, abs=1 / 30)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim.html"]  # atomic write left no temp file
    # the detector itself finds external resources
    assert references.external_urls('<script src="https://cdn.example.org/x.js"></script>')
    assert references.external_urls("<link href='//cdn.example.org/x.css'>")
    assert references.external_urls('import x from "https://esm.example.org/x.js";')


def test_validation_motion_is_slowed_down_and_closed(tmp_path):
    from spm_pin.config import design_from_config, load_toml, simulation_settings

    cfg = load_toml(Path(__file__).resolve().parent.parent / "studies" / "wu2014-validation.toml")
    design = design_from_config(cfg)
    traj, slow = viz.scenario_motion(design, simulation_settings(cfg["simulation"]), "validation", fps=30.0)
    assert slow * 0.17 >= 4.0
    res = viz.record_design(design, traj, tmp_path / "v.html", fps=30.0, slowdown=slow)
    assert res.motion_fps >= 25.0 and res.closure_error[1] < 1e-9
    with pytest.raises(SpmError, match="simulation"):
        viz.scenario_motion(design, None, "validation")


def test_unreachable_motion_is_an_error(table1):
    with pytest.raises(SpmError):
        traj, _ = viz.scenario_motion(table1, None, "1")
        viz.record_design(table1, traj, "/nonexistent/never.html")


def _children(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _sigint_as_in_a_terminal() -> None:
    """(preexec_fn) Give the child the default SIGINT disposition, whatever the test runner's: a
    job started in the background by a non-interactive shell inherits SIGINT ignored, and Python
    then keeps ignoring it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 130)])
def test_view_ends_its_meshcat_server(tmp_path, sig, code):
    cfg = tmp_path / "id1.toml"
    cfg.write_text(ID1_TOML)
    proc = subprocess.Popen(
        [sys.executable, "-m", "spm_pin.cli", "view", str(cfg), "--trajectory", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        preexec_fn=_sigint_as_in_a_terminal,
    )
    try:
        line = proc.stdout.readline()
        assert "http://127.0.0.1:" in line, line + proc.stderr.read()
        kids = _children(proc.pid)
        assert any("meshcat.servers.zmqserver" in " ".join(k.cmdline()) for k in kids)
        time.sleep(1.0)  # playing
        proc.send_signal(sig)
        assert proc.wait(timeout=20) == code
        _, err = proc.communicate(timeout=5)
        assert "Traceback" not in err
        deadline = time.time() + 10
        while time.time() < deadline and any(k.is_running() and k.status() != psutil.STATUS_ZOMBIE for k in kids):
            time.sleep(0.1)
        assert not any(k.is_running() and k.status() != psutil.STATUS_ZOMBIE for k in kids), "server left running"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
