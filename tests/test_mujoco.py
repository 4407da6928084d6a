"""The exported URDF loads, as exported, in every common consumer: MuJoCo's URDF compiler, urdfdom's
check_urdf, yourdfpy and Pinocchio, for the three designs of Table 5 and for random assemblable designs of
both architectures; and every primitive of it has a finite, positive size.

(The closed-loop MJCF of ``spm-pin mjcf export`` is tested in tests/test_mjcf.py.)
"""

from __future__ import annotations

import functools
import io
import itertools
import math
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from spm_pin.design import Design
from spm_pin.inertia import mass_properties
from spm_pin.kinematics import assembles_somewhere
from spm_pin.paper import TABLE4, TABLE5
from spm_pin.urdf import STUB_MASS, urdf_from_arguments, urdf_string, xacro_arguments

JOINTS = [f"leg{i}_{k}" for i in (1, 2, 3) for k in ("theta", "psi", "xi")]


def _random_designs(n_coaxial: int = 10, n_general: int = 5, seed: int = 12) -> dict[str, Design]:
    """Designs drawn uniformly in Table 4's bounds (alpha1, alpha2, beta [deg], a, R [m]) that
    ``assembles_somewhere`` accepts; the general ones with gamma in (10, 70) deg and random working modes."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(TABLE4["lower"]), np.array(TABLE4["upper"])
    out: dict[str, Design] = {}
    for arch, count in (("coaxial", n_coaxial), ("general", n_general)):
        k = 0
        while k < count:
            x = rng.uniform(lo, hi)
            if arch == "coaxial":
                design = Design.from_degrees(*x)
            else:
                mode = tuple(int(m) for m in rng.choice([-1, 1], size=3))
                design = Design.from_degrees(*x, working_mode=mode, gamma=float(rng.uniform(10.0, 70.0)))
            if assembles_somewhere(design):
                out[f"random-{arch}-{k}"] = design
                k += 1
    return out


DESIGNS: dict[str, Design] = {
    **{name: Design.from_degrees(*row["x"]) for name, row in TABLE5.items()},
    **_random_designs(),
}


@functools.cache
def urdf_of(name: str) -> str:
    return urdf_string(DESIGNS[name])


@pytest.fixture(scope="module")
def urdf_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("urdf")
    for name in DESIGNS:
        (folder / f"{name}.urdf").write_text(urdf_of(name), encoding="utf-8")
    return folder


def test_the_sample() -> None:
    archs = [d.architecture for d in DESIGNS.values()]
    assert archs.count("coaxial") == 13 and archs.count("general") == 5
    for d in DESIGNS.values():
        if not d.is_coaxial:
            assert 10.0 < math.degrees(d.gamma) < 70.0


# ------------------------------------------------------------------------------------------------------
# the consumers
# ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(DESIGNS))
def test_mujoco_loads_the_urdf_as_exported(name: str) -> None:
    text = urdf_of(name)
    m = mujoco.MjModel.from_xml_string(text)  # as is: no <mujoco> extension needed
    assert m.njnt == 9 and m.nq == 9
    assert sorted(m.joint(k).name for k in range(m.njnt)) == sorted(JOINTS)
    assert all(m.jnt_type[k] == mujoco.mjtJoint.mjJNT_HINGE for k in range(m.njnt))
    total = mass_properties(DESIGNS[name]).total + 2 * STUB_MASS
    assert float(np.sum(m.body_mass)) == pytest.approx(total, rel=1e-12)
    n_collision = m.ngeom  # MuJoCo discards the URDF's visuals by default; keeping them doubles the geoms
    assert n_collision > 0
    keep = text.replace('<robot name="spm">', '<robot name="spm"><mujoco><compiler discardvisual="false"/></mujoco>')
    assert mujoco.MjModel.from_xml_string(keep).ngeom == 2 * n_collision
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d)  # and it simulates (the open tree, the loops cut)
    assert np.all(np.isfinite(d.qpos))


def _check_urdf() -> str:
    cand = Path(sys.executable).parent / "check_urdf"
    exe = str(cand) if cand.exists() else shutil.which("check_urdf")
    assert exe is not None, "check_urdf (urdfdom, installed with pin's cmeel-urdfdom) not found"
    return exe


@pytest.mark.parametrize("name", list(DESIGNS))
def test_check_urdf_accepts_it(urdf_dir: Path, name: str) -> None:
    res = subprocess.run([_check_urdf(), str(urdf_dir / f"{name}.urdf")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout and "root Link: base has 3 child(ren)" in res.stdout


@pytest.mark.parametrize("name", list(DESIGNS))
def test_yourdfpy_loads_it(urdf_dir: Path, name: str) -> None:
    import yourdfpy

    robot = yourdfpy.URDF.load(str(urdf_dir / f"{name}.urdf"))
    assert sorted(robot.actuated_joint_names) == sorted(JOINTS)
    assert robot.scene is not None and len(robot.scene.geometry) > 0
    robot.update_cfg(np.zeros(9))


@pytest.mark.parametrize("name", list(DESIGNS))
def test_pinocchio_loads_it(name: str) -> None:
    text = urdf_of(name)
    model = pin.buildModelFromXML(text)
    assert (model.nq, model.nv) == (9, 9) and list(model.names)[1:] == JOINTS
    collision = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    visual = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL)
    assert collision.ngeoms == visual.ngeoms == mujoco.MjModel.from_xml_string(text).ngeom


# ------------------------------------------------------------------------------------------------------
# geometry sizes
# ------------------------------------------------------------------------------------------------------


def primitive_sizes(text: str) -> list[tuple[str, float]]:
    """(what, value) of every size of every primitive; fails on a mesh (the template draws primitives
    only)."""
    root = ET.fromstring(text)
    out = []
    for geometry in root.iter("geometry"):
        (shape,) = list(geometry)
        if shape.tag == "box":
            xyz = [float(x) for x in shape.attrib["size"].split()]
            assert len(xyz) == 3
            out += [("box size", x) for x in xyz]
        elif shape.tag == "cylinder":
            out += [
                ("cylinder radius", float(shape.attrib["radius"])),
                ("cylinder length", float(shape.attrib["length"])),
            ]
        elif shape.tag == "sphere":
            out.append(("sphere radius", float(shape.attrib["radius"])))
        else:
            raise AssertionError(f"unexpected geometry <{shape.tag}>")
    return out


def _bad_sizes(text: str) -> list[tuple[str, float]]:
    return [(what, x) for what, x in primitive_sizes(text) if not (math.isfinite(x) and x > 0.0)]


@pytest.mark.parametrize("name", list(DESIGNS))
def test_every_size_is_finite_and_positive(name: str) -> None:
    sizes = primitive_sizes(urdf_of(name))
    assert len(sizes) > 100
    assert _bad_sizes(urdf_of(name)) == []


def test_every_size_is_positive_at_the_edges_of_the_design_space() -> None:
    """Every size expression of the template is a sum of positive terms for any valid Design (the post
    0.35 R long, the columns R (1.35 - cos alpha1), the platform disc R sin(beta) / 2 wide, ...): checked at
    the corners of the design space (angles 0.5 deg from their limits, a = 0.999 R), assemblable or not; one
    box per arc and three on the guide, as the sizes do not depend on the counts."""
    few = {"distal_segments": "1", "proximal_segments": "1", "guide_segments": "3"}
    for a1, a2, beta, gamma in itertools.product((0.5, 179.5), (0.5, 179.5), (0.5, 90.0), (None, 0.5, 89.5)):
        design = Design.from_degrees(a1, a2, beta, 0.0999, 0.1, gamma=gamma)
        text = urdf_from_arguments({**xacro_arguments(design), **few})
        assert _bad_sizes(text) == [], (a1, a2, beta, gamma)


def test_a_bad_size_is_caught() -> None:
    root = ET.fromstring(urdf_of("ID-I"))
    next(root.iter("cylinder")).set("radius", "-0.01")
    next(root.iter("box")).set("size", "0.01 nan 0.01")
    text = ET.tostring(root, encoding="unicode")
    assert sorted(what for what, _ in _bad_sizes(text)) == ["box size", "cylinder radius"]
    with pytest.raises(AssertionError, match="mesh"):
        primitive_sizes('<robot><link><visual><geometry><mesh filename="a.stl"/></geometry></visual></link></robot>')


def test_yourdfpy_reads_from_a_stream() -> None:
    import yourdfpy

    robot = yourdfpy.URDF.load(io.StringIO(urdf_of("ID-I")))
    assert len(robot.actuated_joint_names) == 9
