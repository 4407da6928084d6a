"""Tests of the ``spm-pin stiffness`` command (spm_pin.commands.stiffness)."""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import references
import snapshots

from spm_pin.commands import stiffness as cmd
from spm_pin.design import Design, Material
from spm_pin.errors import ConfigError, UnreachableError
from spm_pin.kinematics import workspace_grid
from spm_pin.stiffness import StiffnessSettings, cartesian_compliance, cartesian_stiffness, worst_deflections

DESIGN_TOML = """
[design]
alpha1 = 47.2
alpha2 = 91.7
beta = 88.4
R = 0.1659
a = 0.012
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "cfg.toml"
    p.write_text(text, encoding="utf-8")
    return p


def _run_json(path: Path, orientation: list[float], capsys: pytest.CaptureFixture[str]) -> dict:
    rc = cmd.run(argparse.Namespace(config=str(path), orientation=orientation, json=True))
    assert rc == 0
    return json.loads(capsys.readouterr().out)


def test_json_structure_and_values(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = DESIGN_TOML + "\n[workspace]\nn_phi = 4\nn_tilt = 3\nn_sigma = 4\ntilt_max_deg = 30.0\n"
    text += '\n[stiffness]\nmoment_set = "axes"\nactuator_stiffness = "inf"\nE = 200e9\n'
    out = _run_json(_write(tmp_path, text), [30.0, 20.0, 10.0], capsys)
    assert set(out) == {"orientation_deg", "stiffness", "compliance", "worst_deflection", "moment_set"}
    assert set(out["worst_deflection"]) == {"translation_m", "rotation_rad", "at_orientation_deg"}
    assert out["moment_set"] == "axes"
    assert out["orientation_deg"] == [30.0, 20.0, 10.0]
    d = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659, material=Material(E=200e9))
    s = StiffnessSettings(actuator_stiffness=math.inf, moment_set="axes")
    ori = np.radians([30.0, 20.0, 10.0])
    np.testing.assert_allclose(np.array(out["stiffness"]), cartesian_stiffness(d, s, ori)[0], rtol=1e-12)
    np.testing.assert_allclose(np.array(out["compliance"]), cartesian_compliance(d, s, ori)[0], rtol=1e-12)
    res = worst_deflections(d, s, workspace_grid(4, 3, 4, math.radians(30.0)))
    np.testing.assert_allclose(out["worst_deflection"]["translation_m"], res.translation_m, rtol=1e-12)
    np.testing.assert_allclose(out["worst_deflection"]["rotation_rad"], res.rotation_rad, rtol=1e-12)
    np.testing.assert_allclose(out["worst_deflection"]["at_orientation_deg"], np.degrees(res.at_translation))


def test_default_grid_and_home_orientation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """ID-I, default 12 x 10 x 12 grid and "box": the compliance at the home orientation against the second
    stiffness model of references.vjm_compliance, the worst translation against the regression snapshot of
    spm_pin's own figure (tests/snapshots/regression.json)."""
    out = _run_json(_write(tmp_path, DESIGN_TOML), [0.0, 0.0, 0.0], capsys)
    assert out["moment_set"] == "box"
    t = np.array(out["worst_deflection"]["translation_m"])
    assert t.max() == pytest.approx(snapshots.snapshot("stiffness.max_translation_m.ID-I.box"), rel=2e-3)
    K = np.array(out["stiffness"])
    assert K.shape == (6, 6)
    np.testing.assert_allclose(K @ np.array(out["compliance"]), np.eye(6), atol=1e-8)
    C_ref = references.vjm_compliance(Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659), np.zeros((1, 3)))[0]
    np.testing.assert_allclose(np.array(out["compliance"]), C_ref, rtol=0, atol=1e-9 * np.abs(C_ref).max())


def test_text_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cmd.run(argparse.Namespace(config=str(_write(tmp_path, DESIGN_TOML)), orientation=[0, 0, 0], json=False))
    assert rc == 0
    text = capsys.readouterr().out
    assert "worst deflections over 1440 workspace points" in text
    assert "stiffness K at O" in text and "compliance K^-1" in text


def test_bad_stiffness_key_raises(tmp_path: Path) -> None:
    path = _write(tmp_path, DESIGN_TOML + "\n[stiffness]\nstiffnes = 3\n")
    with pytest.raises(ConfigError, match="stiffness.stiffnes: unknown key"):
        cmd.run(argparse.Namespace(config=str(path), orientation=[0.0, 0.0, 0.0], json=True))


def test_bad_moment_set_and_unreachable_orientation(tmp_path: Path) -> None:
    path = _write(tmp_path, DESIGN_TOML + '\n[stiffness]\nmoment_set = "foo"\n')
    with pytest.raises(ConfigError, match="moment_set"):
        cmd.run(argparse.Namespace(config=str(path), orientation=[0.0, 0.0, 0.0], json=True))
    path = _write(tmp_path, DESIGN_TOML)
    with pytest.raises(UnreachableError, match="unreachable"):
        cmd.run(argparse.Namespace(config=str(path), orientation=[0.0, 89.0, 0.0], json=True))


def test_through_the_cli_main(tmp_path: Path) -> None:
    path = _write(tmp_path, DESIGN_TOML)
    ok = subprocess.run(
        [
            sys.executable,
            "-m",
            "spm_pin.cli",
            "stiffness",
            str(path),
            "--orientation",
            "10",
            "20",
            "30",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["orientation_deg"] == [10.0, 20.0, 30.0]
    bad = _write(tmp_path, DESIGN_TOML + "\n[stiffness]\nbogus = 1\n")
    err = subprocess.run(
        [sys.executable, "-m", "spm_pin.cli", "stiffness", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert err.returncode == 2
    assert "stiffness.bogus: unknown key" in err.stderr and len(err.stderr.strip().splitlines()) == 1


def test_workspace_section_is_validated_like_the_evaluation(tmp_path: Path) -> None:
    path = _write(tmp_path, DESIGN_TOML + "\n[workspace]\nn_phi = 4\nother = 1\n")
    with pytest.raises(ConfigError, match="workspace.other"):
        cmd.run(argparse.Namespace(config=str(path), orientation=[0.0, 0.0, 0.0], json=True))
