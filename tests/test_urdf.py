"""The URDF template and its rendering: validity (check_urdf, yourdfpy, Pinocchio), the frames of
docs/conventions.md ('The kinematic tree and the loop cut', 'Joint names and joint angles'), the inertials
against docs/conventions.md, 'Body frames', and the ``urdf export`` command.

Expected values are computed here from the conventions' formulas, not with spm_pin.urdf.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spm_pin import cli
from spm_pin.design import BodyMass, Design, MassModel
from spm_pin.errors import AssemblyError, ConfigError
from spm_pin.inertia import mass_properties
from spm_pin.kinematics import inverse_kinematics, orientation_matrix
from spm_pin.urdf import (
    STUB_INERTIA,
    STUB_MASS,
    TEMPLATE_PATH,
    export_urdf,
    urdf_from_arguments,
    urdf_string,
    xacro_arguments,
)

ETA = [0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0]
ID_I = (47.2, 91.7, 88.4, 0.012, 0.1659)
JOINTS = [f"leg{i}_{j}" for i in (1, 2, 3) for j in ("theta", "psi", "xi")]
#: designs exercising the frames: ID-I; a Table 1-like geometry; sin(E) == 0.0 in floating point
#: (alpha1 + alpha2/2 = 180 deg, where the rpy of the body frames in the link frames,
#: docs/conventions.md 'Body frames', degenerates); sin(E) < 0; beta = 90 deg
DESIGNS = [
    ID_I,
    (60.0, 75.0, 75.0, 0.01, 0.2),
    (115.0, 130.0, 60.0, 0.01, 0.15),
    (130.0, 120.0, 70.0, 0.02, 0.25),
    (80.0, 100.0, 90.0, 0.015, 0.18),
]


def Rx(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def Rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot(axis: np.ndarray, t: float) -> np.ndarray:
    """Rodrigues."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def design_of(p: tuple) -> Design:
    return Design.from_degrees(*p)


def explicit_design() -> Design:
    """Anisotropic explicit mass model (all three principal moments distinct on every body)."""
    mm = MassModel(
        platform=BodyMass(1.3, (0.011, 0.017, 0.023)),
        distal=BodyMass(0.4, (0.0021, 0.0004, 0.0023)),
        proximal=BodyMass(0.9, (0.0031, 0.0007, 0.0035)),
    )
    return Design.from_degrees(60.0, 75.0, 75.0, 0.01, 0.2, mass=mm)


@pytest.fixture(scope="module")
def id1() -> Design:
    return design_of(ID_I)


@pytest.fixture(scope="module")
def id1_urdf(id1: Design) -> str:
    return urdf_string(id1)


def tool(name: str) -> str | None:
    cand = Path(sys.executable).parent / name
    return str(cand) if cand.exists() else shutil.which(name)


def model_of(text: str) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromXML(text)
    return model, model.createData()


def world_axis(model: pin.Model, data: pin.Data, q: np.ndarray, name: str) -> np.ndarray:
    """World angular direction of joint ``name`` from Pinocchio's Jacobian (independent of the joint type)."""
    pin.computeJointJacobians(model, data, q)
    jid = model.getJointId(name)
    J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
    return J[3:, model.joints[jid].idx_v]


# ------------------------------------------------------------------------------------------------------
# validity
# ------------------------------------------------------------------------------------------------------


def test_check_urdf_accepts_export(tmp_path: Path, id1: Design) -> None:
    exe = tool("check_urdf")
    assert exe is not None, "check_urdf (urdfdom, installed with pin's cmeel-urdfdom) not found"
    out = export_urdf(id1, tmp_path / "spm.urdf")
    res = subprocess.run([exe, str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout
    assert "root Link: base has 3 child(ren)" in res.stdout
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left


def test_yourdfpy_loads(tmp_path: Path, id1: Design) -> None:
    import yourdfpy

    path = export_urdf(id1, tmp_path / "spm.urdf")
    robot = yourdfpy.URDF.load(str(path))
    assert sorted(robot.actuated_joint_names) == sorted(JOINTS)
    assert all(robot.joint_map[j].type == "revolute" for j in JOINTS)
    masses = {name: (link.inertial.mass if link.inertial is not None else 0.0) for name, link in robot.link_map.items()}
    assert sum(masses.values()) == pytest.approx(mass_properties(id1).total + 2 * STUB_MASS, rel=1e-14)
    assert masses["leg2_stub"] == masses["leg3_stub"] == STUB_MASS
    for name in ("base", "closure2_platform", "closure2_stub", "closure3_platform", "closure3_stub"):
        assert robot.link_map[name].inertial is None


def test_pinocchio_model_structure(id1: Design, id1_urdf: str) -> None:
    model, _ = model_of(id1_urdf)
    assert (model.nq, model.nv, model.njoints) == (9, 9, 10)
    assert list(model.names)[1:] == JOINTS  # q layout
    for jid in range(1, model.njoints):
        short = model.joints[jid].shortname()
        assert "Revolute" in short and "Unbounded" not in short, short
        assert model.joints[jid].nq == 1
    np.testing.assert_allclose(model.lowerPositionLimit, -2 * math.pi)
    np.testing.assert_allclose(model.upperPositionLimit, 2 * math.pi)
    for name in (
        "base",
        "platform",
        "leg2_stub",
        "leg3_stub",
        "closure2_platform",
        "closure3_platform",
        "closure2_stub",
        "closure3_stub",
    ):
        assert model.existFrame(name), name
    # closure frames hang on the right joints
    assert model.frames[model.getFrameId("closure2_platform")].parentJoint == model.getJointId("leg1_xi")
    assert model.frames[model.getFrameId("closure3_stub")].parentJoint == model.getJointId("leg3_xi")


def test_pinocchio_masses_per_body(id1: Design, id1_urdf: str) -> None:
    mp = mass_properties(id1)
    model, _ = model_of(id1_urdf)
    expect = {"theta": mp.slider.mass, "psi": mp.distal.mass}
    total = 0.0
    for i in (1, 2, 3):
        for j in ("theta", "psi", "xi"):
            m = model.inertias[model.getJointId(f"leg{i}_{j}")].mass
            total += m
            if j == "xi":
                assert m == pytest.approx(mp.platform.mass if i == 1 else STUB_MASS, rel=1e-14)
            else:
                assert m == pytest.approx(expect[j], rel=1e-14)
    # nothing else carries mass (the universe holds the fixed base, which has none)
    assert model.inertias[0].mass == 0.0
    assert total == pytest.approx(mp.total + 2 * STUB_MASS, rel=1e-13)
    assert STUB_MASS < 1e-6 * mp.total
    for i in (2, 3):  # the stubs: COM at O, isotropic negligible inertia
        Y = model.inertias[model.getJointId(f"leg{i}_xi")]
        np.testing.assert_array_equal(Y.lever, np.zeros(3))
        np.testing.assert_allclose(Y.inertia, STUB_INERTIA * np.eye(3), rtol=1e-14)


def test_stubs_make_tree_dynamics_regular(id1_urdf: str) -> None:
    """With the default stub inertia the tree's mass matrix is positive definite and ABA is finite;
    stub_mass:=0 stub_inertia:=0 gives exactly massless stubs (no inertial) and a singular mass matrix."""
    model, data = model_of(id1_urdf)
    q = np.linspace(-0.5, 0.7, 9)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    assert np.linalg.eigvalsh(M).min() > 0.0
    assert np.all(np.isfinite(pin.aba(model, data, q, np.zeros(9), np.zeros(9))))
    args = {**xacro_arguments(design_of(ID_I)), "stub_mass": "0", "stub_inertia": "0"}
    text = urdf_from_arguments(args)
    root = ET.fromstring(text)
    assert root.find("./link[@name='leg2_stub']/inertial") is None
    m0, d0 = model_of(text)
    assert m0.inertias[m0.getJointId("leg3_xi")].mass == 0.0
    M0 = pin.crba(m0, d0, q)
    assert abs(M0[8, 8]) == 0.0 and abs(M0[5, 5]) == 0.0


@pytest.mark.parametrize("params", DESIGNS)
def test_inertias_positive_definite(params: tuple) -> None:
    model, _ = model_of(urdf_string(design_of(params)))
    for jid in range(1, model.njoints):
        Y = model.inertias[jid]
        eig = np.linalg.eigvalsh(Y.inertia)
        assert eig.min() > 0.0, (model.names[jid], eig)


def test_visual_and_collision_geometry(id1_urdf: str) -> None:
    model, _ = model_of(id1_urdf)
    root = ET.fromstring(id1_urdf)
    n_vis = len(root.findall("./link/visual"))
    n_col = len(root.findall("./link/collision"))
    assert n_vis == n_col > 80
    assert not root.findall(".//mesh")
    vis = pin.buildGeomFromUrdfString(model, id1_urdf, pin.GeometryType.VISUAL)
    col = pin.buildGeomFromUrdfString(model, id1_urdf, pin.GeometryType.COLLISION)
    assert vis.ngeoms == n_vis and col.ngeoms == n_col
    # named materials with distinct colours per leg
    rgba = {m.get("name"): [float(x) for x in m.find("color").get("rgba").split()] for m in root.findall("./material")}
    for name in (
        "base_grey",
        "platform_gold",
        "leg1_link",
        "leg2_link",
        "leg3_link",
        "leg1_carriage",
        "leg2_carriage",
        "leg3_carriage",
    ):
        assert name in rgba
    colors = {}
    for go in vis.geometryObjects:
        body = model.frames[go.parentFrame].name
        colors.setdefault(body, set()).add(tuple(np.round(go.meshColor, 3)))
    leg_colors = [colors[f"leg{i}_distal"] for i in (1, 2, 3)]
    assert all(len(c) == 1 for c in leg_colors)
    assert len(set.union(*leg_colors)) == 3
    assert tuple(np.round(rgba["leg2_link"], 3)) in colors["leg2_distal"]


def test_distal_arc_geometry(id1: Design, id1_urdf: str) -> None:
    """The distal boxes lie on the sphere of radius R, between v0 and w_ref, in the leg's y-z plane."""
    root = ET.fromstring(id1_urdf)
    link = root.find("./link[@name='leg1_distal']")
    a1, a2, R = id1.alpha1, id1.alpha2, id1.R
    polar = []
    visuals = link.findall("visual")
    assert len(visuals) > 1
    for v in visuals:
        xyz = np.array([float(x) for x in v.find("origin").get("xyz").split()])
        assert xyz[0] == pytest.approx(0.0, abs=1e-15)
        assert np.linalg.norm(xyz) == pytest.approx(R, rel=1e-12)
        polar.append(math.atan2(xyz[1], xyz[2]))
    polar = np.sort(polar)
    step = a2 / len(polar)
    np.testing.assert_allclose(polar, math.pi - a1 - a2 + step * (np.arange(len(polar)) + 0.5), atol=1e-12)


# ------------------------------------------------------------------------------------------------------
# frames and inertials at q = 0 and on a closed loop
# ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("params", DESIGNS)
def test_joint_axes_at_zero(params: tuple) -> None:
    d = design_of(params)
    model, data = model_of(urdf_string(d))
    q = np.zeros(9)
    a1, a2, b = d.alpha1, d.alpha2, d.beta
    eps = a1 + a2 + b - math.pi
    for i, eta in enumerate(ETA, start=1):
        np.testing.assert_allclose(world_axis(model, data, q, f"leg{i}_theta"), [0, 0, -1], atol=1e-14)
        v0 = Rz(eta) @ [0.0, math.sin(a1), -math.cos(a1)]
        np.testing.assert_allclose(world_axis(model, data, q, f"leg{i}_psi"), v0, atol=1e-14)
        w = world_axis(model, data, q, f"leg{i}_xi")
        np.testing.assert_allclose(w, Rz(eta) @ Rx(eps) @ [0.0, math.sin(b), math.cos(b)], atol=1e-14)
        # second form: v0 turned by alpha2 toward +z in the leg's y-z plane
        p = math.pi - a1 - a2
        np.testing.assert_allclose(w, Rz(eta) @ [0.0, math.sin(p), math.cos(p)], atol=1e-14)
        assert float(v0 @ w) == pytest.approx(math.cos(a2), abs=1e-14)


@pytest.mark.parametrize("params", DESIGNS)
def test_com_at_zero(params: tuple) -> None:
    d = design_of(params)
    mp = mass_properties(d)
    model, data = model_of(urdf_string(d))
    pin.forwardKinematics(model, data, np.zeros(9))
    a1, a2, b, R = d.alpha1, d.alpha2, d.beta, d.R
    eps = a1 + a2 + b - math.pi

    def com(name: str) -> np.ndarray:
        jid = model.getJointId(name)
        return data.oMi[jid].act(model.inertias[jid].lever)

    xbar = 2.0 * (R + d.a**2 / (12.0 * R)) / a2 * math.sin(a2 / 2.0)  # A.2 with the section term
    for i, eta in enumerate(ETA, start=1):
        v0 = np.array([0.0, math.sin(a1), -math.cos(a1)])
        w_ref = np.array([0.0, math.sin(a1 + a2), -math.cos(a1 + a2)])
        ex = (v0 + w_ref) / np.linalg.norm(v0 + w_ref)
        np.testing.assert_allclose(com(f"leg{i}_psi"), Rz(eta) @ (xbar * ex), atol=1e-14)
        # derived model: sliding unit lumped at R v_i
        np.testing.assert_allclose(com(f"leg{i}_theta"), Rz(eta) @ (R * v0), atol=1e-14)
    np.testing.assert_allclose(com("leg1_xi"), R * math.cos(b) * (Rx(eps) @ [0.0, 0.0, 1.0]), atol=1e-14)
    np.testing.assert_allclose(mp.distal.com[0], xbar, rtol=1e-14)


def _inertia_about_o_world(model: pin.Model, data: pin.Data, name: str) -> np.ndarray:
    jid = model.getJointId(name)
    Y = model.inertias[jid]
    c = Y.lever
    I_o = Y.inertia + Y.mass * (c @ c * np.eye(3) - np.outer(c, c))
    Rw = data.oMi[jid].rotation
    assert np.linalg.norm(data.oMi[jid].translation) < 1e-15  # every joint frame sits at O
    return Rw @ I_o @ Rw.T


def _expected_about_o(E: np.ndarray, principal: np.ndarray, mass: float, com_world: np.ndarray) -> np.ndarray:
    return E @ np.diag(principal) @ E.T + mass * (com_world @ com_world * np.eye(3) - np.outer(com_world, com_world))


@pytest.mark.parametrize("which", ["derived", "explicit", "d2", "d3", "d4"])
def test_body_inertias_about_o_world(which: str) -> None:
    """Inertia about O in world axes at q = 0 against the one built from (e_x, e_y, e_z) (docs/conventions.md,
    'Body frames')."""
    if which == "derived":
        d = design_of(ID_I)
    elif which == "explicit":
        d = explicit_design()
    else:
        d = design_of(DESIGNS[int(which[1:])])
    mp = mass_properties(d)
    model, data = model_of(urdf_string(d))
    pin.forwardKinematics(model, data, np.zeros(9))
    a1, a2, b, R = d.alpha1, d.alpha2, d.beta, d.R
    eps = a1 + a2 + b - math.pi
    for i, eta in enumerate(ETA, start=1):
        u = np.array([0.0, 0.0, -1.0])
        v = Rz(eta) @ [0.0, math.sin(a1), -math.cos(a1)]
        w = Rz(eta) @ [0.0, math.sin(a1 + a2), -math.cos(a1 + a2)]
        # distal: e_x = (v + w)/|.|, e_z = v x w/|.|, e_y = e_z x e_x (= (w - v)/|.|)
        ex = (v + w) / np.linalg.norm(v + w)
        ez = np.cross(v, w) / np.linalg.norm(np.cross(v, w))
        ey = np.cross(ez, ex)
        np.testing.assert_allclose(ey, (w - v) / np.linalg.norm(w - v), atol=1e-14)
        E = np.column_stack([ex, ey, ez])
        got = _inertia_about_o_world(model, data, f"leg{i}_psi")
        want = _expected_about_o(E, np.diag(mp.distal.inertia), mp.distal.mass, mp.distal.com[0] * ex)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
        # sliding unit: e_x = h = (u + v)/|.|, e_z = u x v/|.|, e_y = e_z x e_x; COM from the body frame
        hx = (u + v) / np.linalg.norm(u + v)
        hz = np.cross(u, v) / np.linalg.norm(np.cross(u, v))
        S = np.column_stack([hx, np.cross(hz, hx), hz])
        got = _inertia_about_o_world(model, data, f"leg{i}_theta")
        want = _expected_about_o(S, np.diag(mp.slider.inertia), mp.slider.mass, S @ mp.slider.com)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    P = Rx(eps)  # platform axes at q = 0
    got = _inertia_about_o_world(model, data, "leg1_xi")
    want = _expected_about_o(P, np.diag(mp.platform.inertia), mp.platform.mass, R * math.cos(b) * P[:, 2])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("params", DESIGNS)
def test_full_inertia_tensors(params: tuple) -> None:
    """Off-diagonal (body-frame) inertia arguments are honoured: I_link = R_body I_body R_body^T."""
    d = design_of(params)
    args = xacro_arguments(d)
    Ib = np.array([[0.003, 2e-4, -3e-4], [2e-4, 0.002, 1e-4], [-3e-4, 1e-4, 0.004]])
    for key, (r, c) in {
        "ixx": (0, 0),
        "iyy": (1, 1),
        "izz": (2, 2),
        "ixy": (0, 1),
        "ixz": (0, 2),
        "iyz": (1, 2),
    }.items():
        args[f"slider_{key}"] = repr(float(Ib[r, c]))
        args[f"distal_{key}"] = repr(float(Ib[r, c]))
    args["slider_com_z"] = "0.01"
    args["distal_com_y"] = "0.002"  # off the body's e_x axis: the full COM is honoured
    model, _ = model_of(urdf_from_arguments(args))
    for name, X, com in (
        ("leg2_theta", math.pi - d.alpha1 / 2, [float(args["slider_com_x"]), float(args["slider_com_y"]), 0.01]),
        ("leg2_psi", math.pi - d.alpha1 - d.alpha2 / 2, [float(args["distal_com_x"]), 0.002, 0.0]),
    ):
        B = np.column_stack([[0, math.sin(X), math.cos(X)], [0, -math.cos(X), math.sin(X)], [1.0, 0, 0]])
        Y = model.inertias[model.getJointId(name)]
        np.testing.assert_allclose(Y.inertia, B @ Ib @ B.T, atol=1e-16)
        np.testing.assert_allclose(Y.lever, B @ com, atol=1e-15)


def _loop_q(d: Design, Q: np.ndarray, theta: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Pinocchio q from a mechanism state, per docs/conventions.md, 'Joint names and joint angles'."""
    a1, a2, b = d.alpha1, d.alpha2, d.beta
    eps = a1 + a2 + b - math.pi
    v0 = np.array([0.0, math.sin(a1), -math.cos(a1)])
    w_ref = np.array([0.0, math.sin(a1 + a2), -math.cos(a1 + a2)])
    ws = np.array([0.0, math.sin(b), math.cos(b)])
    q = []
    for i, eta in enumerate(ETA):
        target = Rz(theta[i] - eta) @ w[i]
        psi = math.atan2(v0 @ np.cross(w_ref, target), w_ref @ target - (w_ref @ v0) * (target @ v0))
        D = Rz(eta - theta[i]) @ rot(v0, psi)
        X = Rx(-eps) @ D.T @ Q @ Rz(eta)
        np.testing.assert_allclose(X @ ws, ws, atol=1e-12)  # a rotation about w*_leg
        n = np.array([1.0, 0.0, 0.0])
        xi = math.atan2(ws @ np.cross(n, X @ n), n @ X @ n)
        q += [theta[i], psi, xi]
    return np.array(q)


@pytest.mark.parametrize("ori_deg", [(0.0, 0.0, 0.0), (30.0, 20.0, 50.0), (-100.0, 40.0, 170.0), (200.0, 35.0, -75.0)])
def test_closed_loop_frames(ori_deg: tuple) -> None:
    """At a closed configuration the platform frame is Q, each leg's axes are u, v_i, w_i of kinematics.py
    and closure{i}_platform coincides with closure{i}_stub."""
    d = design_of(ID_I)
    model, data = model_of(urdf_string(d))
    Q = orientation_matrix(*np.radians(ori_deg))
    ik = inverse_kinematics(d, Q)
    assert ik.reachable[0]
    q = _loop_q(d, Q[0], ik.theta_in[0], ik.w[0])
    pin.framesForwardKinematics(model, data, q)
    np.testing.assert_allclose(data.oMf[model.getFrameId("platform")].rotation, Q[0], atol=1e-12)
    for i in (1, 2, 3):
        np.testing.assert_allclose(world_axis(model, data, q, f"leg{i}_psi"), ik.v[0, i - 1], atol=1e-12)
        np.testing.assert_allclose(world_axis(model, data, q, f"leg{i}_xi"), ik.w[0, i - 1], atol=1e-12)
    centre = d.R * math.cos(d.beta) * Q[0][:, 2]
    for i in (2, 3):
        Mp = data.oMf[model.getFrameId(f"closure{i}_platform")]
        Ms = data.oMf[model.getFrameId(f"closure{i}_stub")]
        np.testing.assert_allclose(Ms.rotation, Mp.rotation, atol=1e-12)
        np.testing.assert_allclose(Ms.rotation, Q[0] @ Rz(ETA[i - 1]), atol=1e-12)
        np.testing.assert_allclose(Ms.translation, Mp.translation, atol=1e-13)
        np.testing.assert_allclose(Mp.translation, centre, atol=1e-13)
        stub = data.oMf[model.getFrameId(f"leg{i}_stub")]
        np.testing.assert_allclose(stub.rotation, Q[0] @ Rz(ETA[i - 1]), atol=1e-12)


# ------------------------------------------------------------------------------------------------------
# template arguments
# ------------------------------------------------------------------------------------------------------


def _template_defaults() -> dict[str, str]:
    root = ET.parse(TEMPLATE_PATH).getroot()
    ns = "{http://www.ros.org/wiki/xacro}"
    return {e.get("name"): e.get("default") for e in root.iter(f"{ns}arg")}


def test_template_defaults_are_id1_derived() -> None:
    """Every arg has a default; the defaults are design ID-I with its derived mass model."""
    defaults = _template_defaults()
    assert len(defaults) > 30 and all(v not in (None, "") for v in defaults.values())
    d1 = design_of(ID_I)
    mp = mass_properties(d1)
    want = {
        "alpha1": 47.2,
        "alpha2": 91.7,
        "beta": 88.4,
        "a": 0.012,
        "R": 0.1659,
        "platform_mass": mp.platform.mass,
        "distal_mass": mp.distal.mass,
        "slider_mass": mp.slider.mass,
        "platform_com_x": 0.0,
        "platform_com_y": 0.0,
        "platform_com_z": d1.R * math.cos(d1.beta),  # on the platform axis (docs/conventions.md, 'Body frames')
        "distal_com_x": mp.distal.com[0],
        "distal_com_y": 0.0,
        "distal_com_z": 0.0,
        "slider_com_x": mp.slider.com[0],
        "slider_com_y": mp.slider.com[1],
        "slider_com_z": 0.0,
        "slider_ixy": 0.0,
        "distal_iyz": 0.0,
    }
    for k, body in (("x", 0), ("y", 1), ("z", 2)):
        want[f"platform_i{k}{k}"] = mp.platform.inertia[body, body]
        want[f"distal_i{k}{k}"] = mp.distal.inertia[body, body]
        want[f"slider_i{k}{k}"] = mp.slider.inertia[body, body]
    for k, v in want.items():
        assert float(defaults[k]) == pytest.approx(v, rel=1e-12, abs=1e-300), k
    # and the Python side passes every mass/geometry argument the template declares
    assert set(xacro_arguments(design_of(ID_I))) <= set(defaults)


def test_xacro_command_line_by_hand(tmp_path: Path) -> None:
    """The template instantiates with the plain xacro executable and no Python of ours."""
    exe = tool("xacro")
    assert exe is not None, "the xacro executable (PyPI package xacro) not found"
    res = subprocess.run(
        [exe, str(TEMPLATE_PATH), "alpha1:=60", "alpha2:=75", "beta:=75", "R:=0.2", "a:=0.01"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
    model, data = model_of(res.stdout)
    a1 = math.radians(60)
    np.testing.assert_allclose(
        world_axis(model, data, np.zeros(9), "leg1_psi"), [0, math.sin(a1), -math.cos(a1)], atol=1e-14
    )
    # defaults alone give the ID-I URDF (same inertias as urdf_string)
    res = subprocess.run([exe, str(TEMPLATE_PATH)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    m0, _ = model_of(res.stdout)
    m1, _ = model_of(urdf_string(design_of(ID_I)))
    for jid in range(1, 10):
        assert m0.inertias[jid].isApprox(m1.inertias[jid], 1e-12)


@pytest.mark.parametrize(
    "bad",
    [
        {"alpha1": "190"},
        {"beta": "95"},
        {"a": "0.5"},
        {"distal_mass": "-1"},
        {"slider_ixx": "np.float64(1)"},
        {"stub_mass": "0"},
    ],
)
def test_template_rejects_bad_arguments(bad: dict) -> None:
    with pytest.raises(AssemblyError):
        urdf_from_arguments(bad)


def test_xacro_arguments_rejects_bad_inertia(monkeypatch: pytest.MonkeyPatch) -> None:
    import spm_pin.urdf as mod
    from spm_pin.inertia import BodyInertia, MassProperties

    d = design_of(ID_I)
    mp = mass_properties(d)
    bad = MassProperties(mp.platform, BodyInertia(mp.distal.mass, mp.distal.com, -mp.distal.inertia), mp.slider)
    monkeypatch.setattr(mod, "mass_properties", lambda _d: bad)
    with pytest.raises(ConfigError, match="positive definite"):
        xacro_arguments(d)
    # a platform COM off its axis is passed on, and the URDF puts it there (in the platform frame)
    off = MassProperties(BodyInertia(1.0, np.array([0.01, 0.0, 0.0]), np.eye(3) * 1e-3), mp.distal, mp.slider)
    monkeypatch.setattr(mod, "mass_properties", lambda _d: off)
    args = xacro_arguments(d)
    assert [float(args[f"platform_com_{k}"]) for k in "xyz"] == [0.01, 0.0, 0.0]
    model, _ = model_of(urdf_from_arguments(args))
    np.testing.assert_allclose(model.inertias[model.getJointId("leg1_xi")].lever, [0.01, 0.0, 0.0], atol=1e-15)


# ------------------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------------------


def _write_cfg(path: Path, extra: str = "") -> Path:
    path.write_text(
        "[design]\nalpha1 = 47.2\nalpha2 = 91.7\nbeta = 88.4\na = 0.012\nR = 0.1659\n" + extra, encoding="utf-8"
    )
    return path


def test_cli_export_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = _write_cfg(tmp_path / "d.toml")
    out = tmp_path / "sub" / "spm.urdf"
    assert cli.main(["urdf", "export", str(cfg), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    model, _ = model_of(text)
    assert model.nq == 9
    total = mass_properties(design_of(ID_I)).total + 2 * STUB_MASS
    assert sum(Y.mass for Y in model.inertias) == pytest.approx(total, rel=1e-12)
    assert capsys.readouterr().out == ""


def test_cli_export_flags_and_stdout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f.urdf"
    flags = ["--alpha1", "60", "--alpha2", "75", "--beta", "75", "--a", "0.01", "--R", "0.2"]
    assert cli.main(["urdf", "export", *flags, "-o", str(out)]) == 0
    model, data = model_of(out.read_text(encoding="utf-8"))
    a1 = math.radians(60)
    np.testing.assert_allclose(
        world_axis(model, data, np.zeros(9), "leg1_psi"), [0, math.sin(a1), -math.cos(a1)], atol=1e-14
    )
    capsys.readouterr()
    assert cli.main(["urdf", "export", *flags]) == 0
    assert capsys.readouterr().out == out.read_text(encoding="utf-8")
    # flags override the config
    cfg = _write_cfg(tmp_path / "d.toml")
    assert (
        cli.main(
            [
                "urdf",
                "export",
                str(cfg),
                "--alpha1",
                "60",
                "--alpha2",
                "75",
                "--beta",
                "75",
                "--a",
                "0.01",
                "--R",
                "0.2",
                "-o",
                "-",
            ]
        )
        == 0
    )
    assert capsys.readouterr().out == out.read_text(encoding="utf-8")


@pytest.mark.parametrize("case", ["alpha1", "unknown_key", "missing", "no_file"])
def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str) -> None:
    out = tmp_path / "spm.urdf"
    if case == "alpha1":
        argv = ["--alpha1", "190", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]
    elif case == "unknown_key":
        argv = [str(_write_cfg(tmp_path / "d.toml", "colour = 3\n"))]
    elif case == "missing":
        argv = ["--alpha1", "47.2"]
    else:
        argv = [str(tmp_path / "nope.toml")]
    capsys.readouterr()
    assert cli.main(["urdf", "export", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "error" in err, err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.suffix != ".toml"] == []


def test_export_error_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import spm_pin.urdf as mod

    out = tmp_path / "spm.urdf"
    out.write_text("old", encoding="utf-8")

    def boom(_d: Design) -> str:
        raise AssemblyError("boom")

    monkeypatch.setattr(mod, "urdf_string", boom)
    with pytest.raises(AssemblyError):
        mod.export_urdf(design_of(ID_I), out)
    assert out.read_text(encoding="utf-8") == "old"
    assert list(tmp_path.iterdir()) == [out]


def test_export_refuses_a_design_that_cannot_be_assembled(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """alpha1 = 30, alpha2 = 20 deg: every w_i must lie within 50 deg of the guide axis -z, but the platform
    keeps its three w_i at beta = 89 deg from its own axis: no orientation closes the three legs."""
    out = tmp_path / "bad.urdf"
    flags = ["--alpha1", "30", "--alpha2", "20", "--beta", "89", "--a", "0.01", "--R", "0.2"]
    assert cli.main(["urdf", "export", *flags, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "cannot be assembled" in err
    assert not out.exists()
