"""``spm-pin kinematics``: the report closes the loop, FK contains the IK pose, bad input fails cleanly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from spm_pin.cli import main

FLAGS = ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]


def _json(capsys: pytest.CaptureFixture[str], *extra: str) -> dict:
    assert main(["kinematics", *FLAGS, "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_pose_closes_the_loop_and_fk_finds_it(capsys: pytest.CaptureFixture[str]) -> None:
    rep = _json(capsys, "--orientation", "10", "30", "20")
    pose = rep["pose"]
    a1, a2, b = map(math.radians, (47.2, 91.7, 88.4))
    Q = np.array(pose["Q"])
    assert len(pose["theta_in_deg"]) == 3
    for i, th in enumerate(np.radians(pose["theta_in_deg"])):
        eta = 2 * i * math.pi / 3
        v = np.array([math.sin(th - eta) * math.sin(a1), math.cos(th - eta) * math.sin(a1), -math.cos(a1)])
        w = Q @ np.array([-math.sin(eta) * math.sin(b), math.cos(eta) * math.sin(b), math.cos(b)])
        assert v @ w == pytest.approx(math.cos(a2), abs=1e-12)
        assert np.cross([0, 0, -1], v) @ w > 0  # working mode +1
    s = np.linalg.svd(np.array(pose["J"]), compute_uv=False)
    assert pose["inverse_condition"] == pytest.approx(s[-1] / s[0])
    rep2 = _json(capsys, "--inputs", *map(str, pose["theta_in_deg"]))
    oris = [np.radians(a["orientation_deg"]) for a in rep2["assemblies"]]
    target = np.radians([10.0, 30.0, 20.0])
    assert any(np.allclose(o, target, atol=1e-7) for o in oris)
    assert [1, 1, 1] in [a["working_mode"] for a in rep2["assemblies"]]
    assert rep["workspace"]["min_inverse_condition"] == pytest.approx(0.253, abs=5e-4)  # Table 5, ID-I


def test_unreachable_orientation_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kinematics", *FLAGS, "--orientation", "0", "80", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "(0.000, 80.000, 0.000) deg is unreachable" in err


def test_missing_design_variable_names_the_flag(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kinematics", *FLAGS[:-2]]) == 2
    assert "--R" in capsys.readouterr().err
