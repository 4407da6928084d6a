"""The general SPM through the evaluation, the study and the commands: no coaxial symmetry shortcut, g1 and g2
for a general SPM, gamma as a sixth design variable, the study configs, the CLI flags and bad input."""

from __future__ import annotations

import csv
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import references

from spm_pin import cli
from spm_pin import kinematics as K
from spm_pin.config import StudyConfig, design_from_config, design_from_table, evaluation_settings, load_toml
from spm_pin.design import Design
from spm_pin.errors import ConfigError
from spm_pin.evaluate import ConstraintSettings, EvaluationSettings, Evaluator, WorkspaceSettings
from spm_pin.inertia import mass_properties

ROOT = Path(__file__).resolve().parent.parent
GENERAL = (80.0, 100.0, 60.0, 0.012, 0.18)
GAMMA = 35.0
SMALL = WorkspaceSettings(n_phi=6, n_tilt=4, n_sigma=6)
KIN = ConstraintSettings(active=("g1", "g2", "g3", "g4"))


def general(x: tuple[float, ...] = GENERAL, gamma: float = GAMMA) -> Design:
    return Design.from_degrees(*x, gamma=gamma)


def test_the_evaluation_uses_the_full_grid_for_a_general_spm() -> None:
    """GCI, min 1/kappa and its orientation equal a plain loop over every grid point; the coaxial evaluator's
    z-symmetry classes (tilt, sigma - phi) would give another GCI for this design."""
    design = general()
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=KIN), design)
    res = ev.evaluate(design)
    grid = SMALL.grid()
    ic = []
    for phi, tilt, sigma in grid:
        ik = K.inverse_kinematics(design, K.orientation_matrix(phi, tilt, sigma))
        assert ik.reachable[0]
        J = K.kinematic_jacobian(ik.v, ik.w, K.u_axes(design))[0]
        s = np.linalg.svd(J, compute_uv=False)
        ic.append(s[-1] / s[0])
    ic_arr = np.array(ic)
    assert res.mgci == pytest.approx(1.0 - ic_arr.mean(), abs=1e-12)
    assert res.diagnostics.min_inverse_condition == pytest.approx(ic_arr.min(), abs=1e-12)
    at = np.radians(res.diagnostics.at_min_inverse_condition_deg)
    k = int(np.argmin(np.linalg.norm(grid - at, axis=1)))
    assert np.allclose(grid[k], at, atol=1e-12) and ic_arr[k] == pytest.approx(ic_arr.min(), abs=1e-12)
    assert ev.reduction(design).reduced.shape[0] == len(grid)
    # what the coaxial shortcut would have computed: 1/kappa at each class representative, weighted
    coax_classes = ev.reduction(Design.from_degrees(*GENERAL)).reduced
    ic_classes = []
    for phi, tilt, sigma in coax_classes:
        ik = K.inverse_kinematics(design, K.orientation_matrix(phi, tilt, sigma))
        ic_classes.append(K.inverse_condition(K.kinematic_jacobian(ik.v, ik.w, K.u_axes(design)))[0])
    assert len(coax_classes) < len(grid)
    assert abs(np.mean(ic_classes) - ic_arr.mean()) > 1e-3


def test_g1_and_g2_of_a_general_spm() -> None:
    """g1 bounds R sin(gamma) (the circle of the actuated joints); g2 (gap on the guide) does not apply."""
    design = general()
    res = Evaluator(EvaluationSettings(workspace=SMALL, constraints=KIN), design).evaluate(design)
    assert res.constraint_values["g1"] == pytest.approx(1.0 - 0.18 * math.sin(math.radians(GAMMA)) / 0.120)
    assert res.constraint_values["g2"] is None and "g2" not in res.active
    assert res.diagnostics.R_sin_gamma_m == pytest.approx(0.18 * math.sin(math.radians(GAMMA)))
    assert res.diagnostics.min_gap_deg is None
    assert res.variables[5] == pytest.approx(GAMMA)
    assert json.loads(res.to_json())["variables"]["gamma"] == pytest.approx(GAMMA)


def test_mass_of_a_general_spm() -> None:
    """Eq. 20, derived model: plate + 3 distal + 3 proximal steel links (rho a^2 R alpha); no motor."""
    a1, a2, b, a, R = GENERAL
    r = R * math.sin(math.radians(b))
    plate = 7850.0 * (3.0 * math.sqrt(3.0) / 4.0) * r * r * 0.006
    links = 3 * 7850.0 * a * a * R * (math.radians(a1) + math.radians(a2))
    assert mass_properties(general()).total == pytest.approx(plate + links, rel=1e-12)


def test_torsion_range_and_trajectory_choice() -> None:
    s = evaluation_settings(
        {"workspace": {"torsion_max_deg": 90.0, "n_sigma": 7}, "constraints": {"trajectories": [1]}}
    )
    sig = np.unique(s.workspace.grid()[:, 2])
    np.testing.assert_allclose(np.degrees(sig), [-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0], atol=1e-12)
    assert s.constraints.trajectories == (1,)
    full = evaluation_settings({})
    assert np.degrees(np.unique(full.workspace.grid()[:, 2])).max() == pytest.approx(180.0)
    for bad in ([], [3], [1, 1], "1"):
        with pytest.raises(ConfigError, match=r"^constraints.trajectories: must list"):
            evaluation_settings({"constraints": {"trajectories": bad}})
    with pytest.raises(ConfigError, match=r"^workspace.torsion_max_deg: must lie in \(0, 180\]"):
        evaluation_settings({"workspace": {"torsion_max_deg": 200.0}})


TINY_GENERAL = """
[study]
name = "tiny-general"
seed = 3

[study.bounds]
alpha1 = [85.0, 95.0]
alpha2 = [85.0, 95.0]
beta = [45.0, 60.0]
a = [0.014, 0.020]
R = [0.150, 0.240]
gamma = [45.0, 60.0]

[algorithm]
population = 8
generations = 3

[design]
architecture = "general"

[workspace]
n_phi = 6
n_tilt = 3
n_sigma = 5
torsion_max_deg = 90.0

[constraints]
trajectory_samples = 20
trajectories = [1]
active = ["g1", "g3", "g4", "g5", "g6", "g7"]

[outputs]
plots = false
urdf = false

[parallel]
workers = 1
"""


def test_a_study_searches_gamma_as_a_sixth_variable(tmp_path: Path) -> None:
    cfg = tmp_path / "g.toml"
    cfg.write_text(TINY_GENERAL)
    config = StudyConfig.from_file(cfg)
    assert config.bounds.names[-1] == "gamma" and config.template.architecture == "general"
    assert "g2" not in config.evaluation.constraints.active
    assert cli.main(["study", "run", str(cfg), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    with (tmp_path / "out" / "pareto.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows and "gamma_deg" in rows[0]
    for row in rows:
        assert 45.0 <= float(row["gamma_deg"]) <= 60.0 and row["g2"] == ""
    with (tmp_path / "out" / "history.csv").open() as fh:
        hist = list(csv.DictReader(fh))
    assert len(hist) >= 8 and "gamma" in hist[0]
    gammas = {round(float(h["gamma"]), 9) for h in hist}
    assert len(gammas) > 4  # gamma varies across the designs
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["paper_designs"] == {}  # the paper's Table 5 designs are coaxial: not evaluated here


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ({"design": {}}, "study.bounds.gamma"),  # gamma searched for a coaxial design
        ({"design": {"architecture": "general", "gamma": 50.0}}, "design.gamma"),  # fixed and searched
        ({"constraints": {"active": ["g1", "g2", "g3"]}}, "constraints.active"),  # g2 without a guide
    ],
)
def test_study_config_errors_name_the_key(edit: dict, field: str) -> None:
    cfg = tomllib.loads(TINY_GENERAL)
    for section, table in edit.items():
        cfg[section] = {**cfg.get(section, {}), **table} if section != "design" or table else table
    with pytest.raises(ConfigError) as err:
        StudyConfig.from_config(cfg)
    assert err.value.field == field


def test_study_configs_of_the_general_spm() -> None:
    eye = load_toml(ROOT / "studies" / "agile-eye.toml")
    d = design_from_config(eye)
    ortho = math.degrees(math.acos(1.0 / math.sqrt(3.0)))
    assert d.architecture == "general"
    assert math.degrees(d.gamma) == pytest.approx(ortho) and math.degrees(d.beta) == pytest.approx(ortho)
    assert math.degrees(d.alpha1) == pytest.approx(90.0) and math.degrees(d.alpha2) == pytest.approx(90.0)
    res = Evaluator(evaluation_settings(eye), d).evaluate(d)
    assert res.constraint_values["g3"] == 0.0 and res.diagnostics.min_inverse_condition > 0.1
    config = StudyConfig.from_file(ROOT / "studies" / "general-optimization.toml")
    assert config.bounds.names == ("alpha1", "alpha2", "beta", "a", "R", "gamma")
    assert config.template.architecture == "general"


def test_cli_flags_for_a_general_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flags = ["--alpha1", "80", "--alpha2", "100", "--beta", "60", "--a", "0.012", "--R", "0.18", "--gamma", "35"]
    out = tmp_path / "g.urdf"
    assert cli.main(["urdf", "export", *flags, "--architecture", "general", "-o", str(out)]) == 0
    text = out.read_text()
    assert "leg1_proximal" in text and "general SPM, gamma = 35 deg" in text
    capsys.readouterr()
    assert cli.main(["kinematics", *flags, "--orientation", "10", "20", "30", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= {"design", "pose", "workspace"} and report["design"]["gamma"] == pytest.approx(35.0)
    np.testing.assert_allclose(report["pose"]["u"], K.u_axes(general()), atol=1e-12)
    assert report["pose"]["inverse_condition"] > 0 and report["pose"]["unit_gap_deg"] is None
    assert cli.main(["evaluate", *flags, "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert ev["constraints"]["g2"] is None


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--gamma", "35", "--architecture", "coaxial"], "design.gamma: applies to architecture"),
        (["--gamma", "95"], "design.gamma: must lie in (0, 90)"),
        (["--gamma", "0"], "design.gamma: must lie in (0, 90)"),
        (["--architecture", "general"], "design.gamma: is required"),
    ],
)
def test_cli_bad_gamma_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: list[str], message: str
) -> None:
    base = ["--alpha1", "80", "--alpha2", "100", "--beta", "60", "--a", "0.012", "--R", "0.18"]
    out = tmp_path / "x.urdf"
    assert cli.main(["urdf", "export", *base, *flags, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow
def test_recording_of_a_general_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "eye.html"
    assert cli.main(["record", str(ROOT / "studies" / "agile-eye.toml"), "--trajectory", "1", "--out", str(out)]) == 0
    assert out.stat().st_size > 100_000
    report = capsys.readouterr().out
    residual = float(report.split("closure residual ")[1].split(")")[0])
    assert residual < 1e-9  # the animation's configurations close the loops of the general tree


def test_a_gamma_study_resumes_bit_for_bit_and_plots_its_front(tmp_path: Path) -> None:
    """Interrupted after 2 generations and resumed, a study that searches gamma ends with the files of an
    uninterrupted run; its pictures are drawn from the right history columns (mass, MGCI)."""
    text = TINY_GENERAL.replace("generations = 3", "generations = 4").replace("plots = false", "plots = true")
    cfg = tmp_path / "g.toml"
    cfg.write_text(text)
    full, part = tmp_path / "full", tmp_path / "part"
    assert cli.main(["study", "run", str(cfg), "--out", str(full), "--quiet"]) == 0
    assert cli.main(["study", "run", str(cfg), "--out", str(part), "--quiet", "--stop-after", "2"]) == 130
    assert cli.main(["study", "resume", str(part), "--quiet"]) == 0
    for name in ("pareto.csv", "history.csv"):
        assert (part / name).read_bytes() == (full / name).read_bytes(), name
    assert (full / "pareto.png").stat().st_size > 10_000
    from spm_pin.report.folder import pareto_columns
    from spm_pin.study import history_columns

    cols = history_columns(("alpha1", "alpha2", "beta", "a", "R", "gamma"))
    assert cols[cols.index("mass") : cols.index("mgci") + 1] == ("mass", "mgci")
    assert pareto_columns(6)[5:8] == ("gamma_deg", "mass_kg", "mgci")


def test_a_general_study_with_gamma_fixed(tmp_path: Path) -> None:
    cfg = tomllib.loads(TINY_GENERAL)
    del cfg["study"]["bounds"]["gamma"]
    cfg["design"]["gamma"] = 52.0
    config = StudyConfig.from_config(cfg)
    assert config.bounds.names == ("alpha1", "alpha2", "beta", "a", "R")
    assert math.degrees(config.template.gamma) == pytest.approx(52.0)
    ev = Evaluator(config.evaluation, config.template).evaluate_variables((90.0, 90.0, 50.0, 0.016, 0.2))
    assert ev.variables[5] == pytest.approx(52.0) and ev.constraint_values["g2"] is None


def test_evaluate_paper_refuses_a_general_design(capsys: pytest.CaptureFixture[str]) -> None:
    """Table 5's designs are coaxial: a general design with ID-I's five variables is none of them."""
    flags = ["--alpha1", "47.2", "--alpha2", "91.7", "--beta", "88.4", "--a", "0.012", "--R", "0.1659"]
    assert cli.main(["evaluate", *flags, "--paper"]) == 0
    assert "paper ID-I" in capsys.readouterr().out
    assert cli.main(["evaluate", *flags, "--gamma", "30", "--paper"]) == 2
    err = capsys.readouterr().err.strip()
    assert "none of the paper's Table 5 designs" in err and len(err.splitlines()) == 1


def test_mass_sliding_unit_is_refused_for_a_general_design() -> None:
    base = {"alpha1": 60.0, "alpha2": 80.0, "beta": 60.0, "a": 0.01, "R": 0.2, "architecture": "general"}
    with pytest.raises(ConfigError, match=r"^mass.sliding_unit: applies to a coaxial SPM only"):
        design_from_table({**base, "gamma": 30.0}, {"sliding_unit": {"mass": 2.1}})


def test_closure_miss_of_a_general_design_is_the_angle_to_the_reachable_band() -> None:
    """g3's miss angle uses the general u_i: a leg closes iff |d - alpha1| <= alpha2 <= min(d + alpha1,
    2 pi - d - alpha1), d = angle(u_i, w_i) computed here from Eq. 2; the miss is alpha2's distance to it."""
    design = Design.from_degrees(60.0, 40.0, 60.0, 0.01, 0.2, gamma=40.0)
    g = K.workspace_grid(6, 4, 6, math.radians(45.0))
    ik = K.inverse_kinematics(design, K.orientation_matrix(*g.T))
    assert not ik.reachable.all()
    u = np.array([references.eq2_u(eta, design.gamma) for eta in K.ETA])
    d = np.arccos(np.clip(np.einsum("li,nli->nl", u, ik.w), -1.0, 1.0))
    a1, a2 = design.alpha1, design.alpha2
    miss = np.maximum(np.maximum(np.abs(d - a1) - a2, a2 - np.minimum(d + a1, 2 * math.pi - d - a1)), 0.0)
    expected = np.where(ik.excess > 0.0, np.maximum(miss, 1e-12), 0.0).max(axis=1)
    np.testing.assert_allclose(K.closure_miss(design, ik), expected, atol=1e-12)
    assert expected.max() > 0.05
