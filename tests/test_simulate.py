"""Tests of ``spm-pin simulate``: outputs, their format, errors, singularity handling."""

from __future__ import annotations

import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest
import references
import snapshots

from spm_pin.cli import main
from spm_pin.commands.simulate import CSV_HEADER

STUDY = Path(__file__).resolve().parent.parent / "studies" / "wu2014-validation.toml"


def _config(tmp_path: Path, **simulation: object) -> Path:
    """The study file with [simulation] keys replaced or added."""
    lines = STUDY.read_text().splitlines()
    out = []
    for line in lines:
        key = line.split("=")[0].strip()
        if key in simulation:
            continue
        out.append(line)
    for key, val in simulation.items():
        out.append(f"{key} = {json.dumps(val)}")
    path = tmp_path / "cfg.toml"
    path.write_text("\n".join(out) + "\n")
    return path


def _read_csv(path: Path) -> tuple[str, np.ndarray]:
    text = path.read_text()
    header = text.splitlines()[0]
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def _assert_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    width, height = struct.unpack(">II", data[16:24])
    assert width > 100 and height > 100
    assert data[-8:-4] == b"IEND"


def test_simulate_study_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["simulate", str(STUDY), "--out", str(out)]) == 0
    header, table = _read_csv(out / "trajectory.csv")
    assert header == CSV_HEADER == "t,theta1,theta2,theta3,phi,theta,sigma,tau1,tau2,tau3"
    assert table.shape == (341, 10)  # 0.17 s / 0.5 ms + 1 (studies/wu2014-validation.toml)
    np.testing.assert_allclose(table[:, 0], 0.0005 * np.arange(341), atol=1e-12)
    np.testing.assert_allclose(table[0, 4:7], [0.0, np.pi / 6, 0.0], atol=1e-9)  # Table 1
    # constant input speeds (rad/s), Table 1
    np.testing.assert_allclose(
        np.diff(table[:, 1:4], axis=0) / 0.0005, np.tile([-6.0, -5.0, -7.0], (340, 1)), atol=1e-5
    )
    assert np.all(np.isfinite(table))
    assert np.max(np.abs(table[:, 7:])) < 1.0  # N m, small machine (Table 2 masses, m = 0.1 N m)
    _assert_png(out / "motion.png")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["serial_singularities"] == [] and summary["parallel_singularity"] is None
    assert summary["closure_residual"]["rotation_rad"] < 1e-10
    assert sorted(p.name for p in out.iterdir()) == ["motion.png", "summary.json", "trajectory.csv"]


def test_simulate_through_serial_singularity(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The reported serial singularity is where b_2 = (u_2 x v_2) . w_2 (Eq. 7b), computed here from the CSV's
    inputs and orientation (Eqs. 1, 3, 5), changes sign; the CSV's rows close every loop."""
    from spm_pin.config import design_from_config, load_toml

    out = tmp_path / "out"
    assert main(["simulate", str(_config(tmp_path, duration=0.3)), "--out", str(out)]) == 0
    printed = re.search(r"leg 2 changes working mode \+1 -> -1 at t = ([0-9.]+) s", capsys.readouterr().out)
    assert printed is not None
    summary = json.loads((out / "summary.json").read_text())
    (ev,) = summary["serial_singularities"]
    _, table = _read_csv(out / "trajectory.csv")
    design = design_from_config(load_toml(STUDY))
    Q = np.array([references.eq1_orientation(*row[4:7]) for row in table])
    b, miss = references.serial_b_and_closure(design, Q, table[:, 1:4])
    np.testing.assert_allclose(miss, 0.0, atol=1e-9)
    flips = [(leg, k) for leg in range(3) for k in references.sign_changes(b[:, leg])]
    assert len(flips) == 1 and flips[0][0] == 1  # leg 2, once
    k = flips[0][1]
    assert ev["leg"] == 2 and (ev["from_mode"], ev["to_mode"]) == (1, -1)
    assert table[k, 0] <= ev["time"] <= table[k + 1, 0]
    assert float(printed.group(1)) == pytest.approx(ev["time"], abs=5e-5)  # printed with 4 decimals
    # the platform angles stay smooth through the singularity (no jump)
    d2 = np.diff(table[:, 4:7], n=2, axis=0)
    assert np.max(np.abs(d2)) < 1e-4


def test_simulate_parallel_singularity_error_and_truncate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["simulate", str(_config(tmp_path, duration=1.0)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    t_parallel = snapshots.snapshot("validation.parallel_singularity_time_s")  # spm_pin's own output (regression)
    printed = re.search(r"parallel singularity at t = ([0-9.]+) s", err)
    assert "\n" not in err and printed is not None
    assert float(printed.group(1)) == pytest.approx(t_parallel, abs=0.01)
    assert not out.exists()
    cfg = _config(tmp_path, duration=1.0, on_singularity="truncate")
    assert main(["simulate", str(cfg), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parallel_singularity"]["time"] == pytest.approx(t_parallel, abs=0.01)
    assert summary["t_end"] < summary["parallel_singularity"]["time"]


def test_simulate_unreachable_start(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    cfg = _config(tmp_path, orientation0=[0.0, 90.0, 0.0])
    assert main(["simulate", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "unreachable" in err
    assert not out.exists()


def test_simulate_bad_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    for key, val in (("dt", 0.0), ("duration", -0.1), ("speeed", 1.0)):
        assert main(["simulate", str(_config(tmp_path, **{key: val})), "--out", str(out)]) == 2
        assert f"simulation.{key}" in capsys.readouterr().err
    assert not out.exists()


def test_simulate_forward_replay_reproduces_the_validation_motion(tmp_path: Path) -> None:
    """--forward integrates constraintDynamics with the inverse-dynamics torques (open loop, 0.17 s):
    the simulated inputs must follow the prescribed constant speeds and the loops stay closed."""
    out = tmp_path / "fwd"
    assert main(["simulate", str(STUDY), "--out", str(out), "--forward"]) == 0
    info = json.loads((out / "summary.json").read_text())["forward"]
    assert info["diverged_at_s"] is None
    assert info["max_input_error_rad"] < 1e-4
    assert info["max_orientation_error_rad"] < 1e-4
    assert info["max_closure_drift_m"] < 1e-9 and info["max_closure_drift_rad"] < 1e-8
    header, fwd = _read_csv(out / "forward.csv")
    _, ref = _read_csv(out / "trajectory.csv")
    assert header == CSV_HEADER and fwd.shape == ref.shape
    np.testing.assert_allclose(fwd[:, 1:4], ref[:, 1:4], atol=1e-4)  # inputs from the dynamics, not prescribed


def test_simulate_eq30_trajectory_of_a_design_given_by_flags(tmp_path: Path) -> None:
    out = tmp_path / "eq30"
    flags = ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]
    assert main(["simulate", *flags, "--trajectory", "2", "--samples", "101", "--out", str(out)]) == 0
    _, table = _read_csv(out / "trajectory.csv")
    assert table.shape == (101, 10)
    t = table[:, 0]
    np.testing.assert_allclose(t, np.linspace(0.0, 2 * np.pi, 101), atol=1e-9)
    np.testing.assert_allclose(table[:, 4], np.pi / 2 * np.cos(t), atol=1e-8)  # Eq. 30 (2): phi
    np.testing.assert_allclose(table[:, 5], np.pi / 4, atol=1e-8)
    info = json.loads((out / "summary.json").read_text())
    assert info["external_moment_Nm"] == [5.0, 5.0, 5.0]
    _assert_png(out / "motion.png")


def test_simulate_validation_without_simulation_section_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "none"
    flags = ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]
    assert main(["simulate", *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "simulation" in err
    assert not out.exists()


def test_forward_replay_that_loses_the_motion_exits_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Coarse torque samples replayed open loop over a whole period cannot follow the motion (docs/model.md,
    'Forward dynamics': the external moment acts as a negative stiffness):
    the command says when it lost it and exits 3; a small PD on the inputs follows it."""
    flags = ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]
    out = tmp_path / "lost"
    assert main(["simulate", *flags, "--trajectory", "1", "--samples", "40", "--forward", "--out", str(out)]) == 3
    assert "lost the prescribed motion at t =" in capsys.readouterr().err
    info = json.loads((out / "summary.json").read_text())["forward"]
    assert info["tracking_lost_at_s"] is not None and info["max_input_error_rad"] > 0.01
    out2 = tmp_path / "pd"
    args = ["simulate", *flags, "--trajectory", "1", "--samples", "629", "--forward", "--pd", "50", "2"]
    assert main([*args, "--out", str(out2)]) == 0
    info2 = json.loads((out2 / "summary.json").read_text())["forward"]
    assert info2["tracking_lost_at_s"] is None and info2["max_input_error_rad"] < 1e-3
    assert info2["pd_share"] < 0.01  # the PD only corrects: the feed-forward torques carry the motion


def test_unwritable_output_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["simulate", str(STUDY), "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "error" in err
