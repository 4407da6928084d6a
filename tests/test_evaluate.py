"""Tests of spm_pin.evaluate and ``spm-pin evaluate``: objectives and constraints against independent
recomputations from the core functions, failure modes, settings and the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import references

from spm_pin import cli
from spm_pin.config import evaluation_settings
from spm_pin.design import Design
from spm_pin.dynamics import trajectory_orientations
from spm_pin.errors import ConfigError
from spm_pin.evaluate import (
    CONSTRAINT_NAMES,
    UNREACHABLE_PENALTY,
    ConstraintSettings,
    EvaluationSettings,
    Evaluator,
    WorkspaceSettings,
    paper_reference,
)
from spm_pin.kinematics import (
    ETA,
    U_AXES,
    closure_miss,
    inverse_condition,
    inverse_kinematics,
    kinematic_jacobian,
    orientation_matrix,
    u_axes,
    workspace_grid,
)
from spm_pin.paper import TABLE5
from spm_pin.stiffness import StiffnessSettings

STUDIES = Path(__file__).resolve().parent.parent / "studies"
#: a grid small enough for loops, with n_phi != n_sigma (the symmetry reduction must still be exact)
SMALL = WorkspaceSettings(n_phi=6, n_tilt=4, n_sigma=4)
NO_DYN = ("g1", "g2", "g3", "g4", "g5", "g6")


def _plain_kinematics(design: Design, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per grid point, one orientation at a time: 1/kappa (numpy cond), min gap [rad], reachable."""
    ic, gap, ok = [], [], []
    for phi, tilt, sigma in grid:
        ik = inverse_kinematics(design, orientation_matrix(phi, tilt, sigma))
        J = kinematic_jacobian(ik.v, ik.w, u_axes(design))[0]
        # an unreachable point's clamped leg can have b_i = 0 exactly (J not finite): 1/kappa = 0 then
        ic.append(1.0 / np.linalg.cond(J, 2) if np.all(np.isfinite(J)) else 0.0)
        az = np.sort(np.mod(np.pi / 2 + ETA - ik.theta_in[0], 2 * np.pi))
        gaps = [az[1] - az[0], az[2] - az[1], az[0] + 2 * np.pi - az[2]]
        gap.append(min(gaps))
        ok.append(bool(ik.reachable[0]))
    return np.array(ic), np.array(gap), np.array(ok)


def _own_mass(x: tuple[float, ...]) -> float:
    """Plate (triangle of circumradius R sin beta, 6 mm steel) + 3 links (rho a^2 R alpha2) + 3 x 2.1 kg."""
    a1, a2, b, a, R = x
    r = R * math.sin(math.radians(b))
    plate = 7850.0 * (3.0 * math.sqrt(3.0) / 4.0) * r * r * 0.006
    link = 7850.0 * a * a * R * math.radians(a2)
    return plate + 3 * link + 3 * 2.1


@pytest.mark.parametrize("x", [TABLE5["ID-I"]["x"], TABLE5["ID-III"]["x"], (70.0, 100.0, 80.0, 0.02, 0.25)])
def test_objectives_and_geometric_constraints_against_a_plain_loop(x: tuple[float, ...]) -> None:
    settings = EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(active=NO_DYN))
    ev = Evaluator(settings).evaluate_variables(x)
    design = Design.from_degrees(*x)
    grid = workspace_grid(6, 4, 4, math.radians(45.0))
    ic, gap, ok = _plain_kinematics(design, grid)
    assert ok.all()
    assert ev.mgci == pytest.approx(1.0 - ic.mean(), abs=1e-12)
    assert ev.diagnostics.min_inverse_condition == pytest.approx(ic.min(), abs=1e-12)
    assert ev.constraint_values["g4"] == pytest.approx(1.0 - ic.min() / 0.1, abs=1e-10)
    assert ev.diagnostics.min_gap_deg == pytest.approx(math.degrees(gap.min()), abs=1e-9)
    assert ev.constraint_values["g2"] == pytest.approx(1.0 - gap.min() / math.radians(10.0), abs=1e-10)
    r_sin = x[4] * math.sin(math.radians(x[0]))
    assert ev.constraint_values["g1"] == pytest.approx(1.0 - r_sin / 0.120, abs=1e-12)
    assert ev.constraint_values["g3"] == 0.0
    assert ev.mass == pytest.approx(_own_mass(x), rel=1e-9)


@pytest.mark.parametrize(
    "x", [TABLE5["ID-I"]["x"], (132.76, 69.08, 69.52, 0.0149, 0.1636), (60.0, 76.5, 90.0, 0.013, 0.14)]
)
def test_kinematic_twin_reverses_the_intermediate_axis(x: tuple[float, ...]) -> None:
    """(alpha1, alpha2) -> (180 - alpha1, 180 - alpha2) with every working mode flipped is the same
    mechanism with each intermediate joint axis pointing the other way (b_i changes sign with it):
    identical 1/kappa, gaps and reachability at every orientation. In the study's working mode (+1, +1, +1)
    the twin is the mirror-image assembly: the same values over the (symmetric) grid, at reflected
    orientations, hence the same MGCI, g2, g3 and g4 (the README's two families of designs are such twins;
    only mass and stiffness differ)."""
    a1, a2, b, a, R = x
    grid = workspace_grid(6, 4, 4, math.radians(45.0))
    ic, gap, ok = _plain_kinematics(Design.from_degrees(*x), grid)
    twin = (180.0 - a1, 180.0 - a2, b, a, R)
    ic_t, gap_t, ok_t = _plain_kinematics(Design.from_degrees(*twin, working_mode=(-1, -1, -1)), grid)
    assert ok.all() and ok_t.all()
    np.testing.assert_allclose(ic_t, ic, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gap_t, gap, rtol=0, atol=1e-9)
    ic_s, gap_s, ok_s = _plain_kinematics(Design.from_degrees(*twin), grid)
    assert ok_s.all()
    assert np.max(np.abs(ic_s - ic)) > 1e-3  # other orientations ...
    np.testing.assert_allclose(np.sort(ic_s), np.sort(ic), rtol=0, atol=1e-9)  # ... the same values
    np.testing.assert_allclose(np.sort(gap_s), np.sort(gap), rtol=0, atol=1e-9)
    # what the study sees: the same MGCI and geometric constraints (the evaluator's own,
    # symmetry-reduced path)
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(active=("g1", "g2", "g3", "g4"))))
    e, e_t = ev.evaluate_variables(x), ev.evaluate_variables(twin)
    assert e_t.mgci == pytest.approx(e.mgci, abs=1e-12)
    for name in ("g2", "g3", "g4"):
        assert e_t.constraint_values[name] == pytest.approx(e.constraint_values[name], abs=1e-9)


@pytest.mark.parametrize(
    ("x", "is_twin"),
    [((60.0, 76.5, 90.0, 0.013, 0.14), True), (TABLE5["ID-I"]["x"], False), ((70.0, 100.0, 80.0, 0.02, 0.25), False)],
)
def test_alpha1_mirror_alone_is_a_twin_only_on_the_beta_90_face(x: tuple[float, ...], is_twin: bool) -> None:
    """alpha1 -> 180 - alpha1 alone keeps the kinematics (the same 1/kappa values over the grid) when
    beta = 90 deg, the platform axes perpendicular to its normal (docs/conventions.md, 'Legs and
    working modes'); for beta < 90 deg that mirror is another mechanism (other 1/kappa values, or
    another reachable set)."""
    a1, a2, b, a, R = x
    grid = workspace_grid(6, 4, 4, math.radians(45.0))
    ic, _, ok = _plain_kinematics(Design.from_degrees(*x), grid)
    ic_m, _, ok_m = _plain_kinematics(Design.from_degrees(180.0 - a1, a2, b, a, R), grid)
    assert ok.all()
    gap = np.max(np.abs(np.sort(ic_m) - np.sort(ic)))
    same_kinematics = bool(ok_m.all()) and gap < 1e-9  # reaches every grid point, with the same 1/kappa values
    clearly_other = (not ok_m.all()) or gap > 1e-3
    assert same_kinematics == is_twin and clearly_other != is_twin


@pytest.mark.parametrize("mode", [(1, 1, 1), (-1, -1, -1), (1, -1, 1)])
@pytest.mark.parametrize("grid", [(12, 10, 12), (6, 4, 4), (5, 3, 7)])
def test_symmetry_reduction_gives_the_full_grid_values(grid: tuple[int, int, int], mode: tuple[int, int, int]) -> None:
    """The classes (tilt, sigma - phi mod 120 deg) of a coaxial SPM in one working mode, (tilt, sigma - phi)
    in mixed modes: 1/kappa, the gaps and the closure miss of every grid point from its class equal those
    computed at the point itself."""
    ws = WorkspaceSettings(*grid)
    ev = Evaluator(EvaluationSettings(workspace=ws))
    design = Design.from_degrees(*TABLE5["ID-I"]["x"], working_mode=mode)
    reduced = ev.kinematic_point_values(design)
    pts = ws.grid()
    ik = inverse_kinematics(design, orientation_matrix(pts[:, 0], pts[:, 1], pts[:, 2]))
    assert ik.reachable.mean() > 0.5  # mostly reachable: the values compared are the mechanism's
    full_ic = inverse_condition(kinematic_jacobian(ik.v, ik.w, U_AXES))
    np.testing.assert_allclose(reduced["inverse_condition"], full_ic, rtol=0, atol=1e-12)
    az = np.sort(np.mod(np.pi / 2 + ETA - ik.theta_in, 2 * np.pi), axis=1)
    full_gap = np.min(np.diff(np.concatenate([az, az[:, :1] + 2 * np.pi], axis=1), axis=1), axis=1)
    np.testing.assert_allclose(reduced["gap"], full_gap, rtol=0, atol=1e-12)
    np.testing.assert_allclose(reduced["miss"], closure_miss(design, ik), rtol=0, atol=1e-12)
    n_classes = ev.reduction(design).reduced.shape[0]
    assert n_classes < len(pts) or grid == (5, 3, 7)
    if grid == (12, 10, 12):  # 10 tilts x 12 values of sigma - phi (30 deg apart), or 4 of them mod 120 deg
        assert n_classes == (120 if len(set(mode)) > 1 else 40)


def test_mixed_working_modes_break_the_three_fold_symmetry() -> None:
    """Q -> Q Rz(120 deg) relabels the legs: 1/kappa is unchanged when the legs share their working mode and
    changes when they do not (why such designs keep the classes (tilt, sigma - phi))."""
    ori = np.array([[0.3, 0.6, 1.1], [0.3, 0.6, 1.1 + 2.0 * math.pi / 3.0], [0.3, 0.6, 1.1 - 2.0 * math.pi / 3.0]])
    Q = orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2])
    values = {}
    for mode in ((1, 1, 1), (1, -1, 1)):
        design = Design.from_degrees(*TABLE5["ID-I"]["x"], working_mode=mode)
        ik = inverse_kinematics(design, Q)
        assert ik.reachable.all()
        values[mode] = inverse_condition(kinematic_jacobian(ik.v, ik.w, U_AXES))
    np.testing.assert_allclose(values[(1, 1, 1)], values[(1, 1, 1)][0], rtol=1e-12)
    assert np.ptp(values[(1, -1, 1)]) > 1e-3


def test_area_measure_weights_tilt_bands() -> None:
    ws = WorkspaceSettings(n_phi=6, n_tilt=4, n_sigma=4, gci_measure="area")
    ev = Evaluator(EvaluationSettings(workspace=ws, constraints=ConstraintSettings(active=NO_DYN)))
    design = Design.from_degrees(*TABLE5["ID-I"]["x"])
    grid = ws.grid()
    ic, _, _ = _plain_kinematics(design, grid)
    tilts = np.linspace(0, math.radians(45), 4)
    edges = np.concatenate([[0.0], (tilts[1:] + tilts[:-1]) / 2, [math.radians(45)]])
    band = np.cos(edges[:-1]) - np.cos(edges[1:])
    level = np.argmin(np.abs(grid[:, 1][:, None] - tilts[None, :]), axis=1)
    w = band[level]  # every level has the same number of points
    expected = 1.0 - float(np.sum(w * ic) / np.sum(w))
    got = ev.evaluate(design).mgci
    assert got == pytest.approx(expected, abs=1e-12)
    assert got != pytest.approx(1.0 - ic.mean(), abs=1e-6)


def test_paper_masses_within_half_a_percent() -> None:
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(active=NO_DYN)))
    for ref in TABLE5.values():
        assert ev.evaluate_variables(ref["x"]).mass == pytest.approx(ref["mass"], rel=5e-3)


def test_strength_and_torque_constraints_against_independent_references() -> None:
    """g5, g6 (Eq. 28) and g7 (Eq. 29) from their definitions with quantities computed by other routes:

    - deflections from the stiffness model assembled in references.vjm_compliance (quadrature arc compliances,
      KKT leg stiffness, every corner of the +-10 N m box), eps_p = 1 mm, eps_r = 0.0349 rad (paper Sec. 5.2);
    - tau_a = |tau| + |J^-T m| (docs/model.md, 'The optimization problem') with tau by virtual power and
      J^-T m from Eqs. 7-8 (references.eq30_peak_torque, no Pinocchio, no spm_pin.dynamics), along Eq. 30
      written out there, T_max = 15 N m and m = [5, 5, 5] N m (paper Sec. 5.2).

    ID-III's |J^-T m| exceeds T_max at 45 deg tilt, ID-I's does not (docs/validation.md, "The paper's designs
    (Table 5)"): both sides of g7 are exercised."""
    n = 50
    ws = WorkspaceSettings(n_phi=6, n_tilt=4, n_sigma=6)
    cs = ConstraintSettings(trajectory_samples=n)
    ev = Evaluator(EvaluationSettings(workspace=ws, constraints=cs, stiffness=StiffnessSettings()))
    m = np.array([5.0, 5.0, 5.0])
    t_max = 15.0
    over = {}
    for name in ("ID-I", "ID-III"):
        design = Design.from_degrees(*TABLE5[name]["x"])
        e = ev.evaluate(design)
        dx = references.worst_deflections_brute_force(references.vjm_compliance(design, ws.grid()), "box")
        trans, rot = dx[:, :3].max(), dx[:, 3:].max()
        assert e.constraint_values["g5"] == pytest.approx(trans / references.EPS_P - 1.0, rel=1e-9, abs=1e-9)
        assert e.constraint_values["g6"] == pytest.approx(rot / references.EPS_R - 1.0, rel=1e-9, abs=1e-9)
        assert e.diagnostics.max_translation_m == pytest.approx(trans, rel=1e-9)
        assert e.diagnostics.max_rotation_rad == pytest.approx(rot, rel=1e-9)
        peaks = [references.eq30_peak_torque(design, which, n, m) for which in (1, 2)]
        assert e.constraint_values["g7"] == pytest.approx(max(peaks) / t_max - 1.0, rel=1e-6, abs=1e-7)
        assert e.diagnostics.max_torque_Nm == pytest.approx(max(peaks), rel=1e-7)
        assert e.diagnostics.max_torque_trajectory == 1 + int(np.argmax(peaks))
        assert ("g7" in e.violated) == (max(peaks) > t_max)
        over[name] = max(peaks) > t_max
    assert over == {"ID-I": False, "ID-III": True}


def test_trajectory_orientations_are_eq30() -> None:
    """Eq. 30 written out: (1) phi = pi cos t, tilt = pi/4, sigma = pi/2 cos t; (2) phi = pi/2 cos t,
    tilt = pi/4, sigma = pi cos t; t uniform over [0, 2 pi] s, both ends included."""
    from spm_pin.dynamics import eq30_trajectory

    design = Design.from_degrees(*TABLE5["ID-I"]["x"])
    n = 37
    t = 2.0 * np.pi * np.arange(n) / (n - 1)  # t_0 = 0, t_36 = 2 pi
    eq30 = {
        1: np.column_stack([np.pi * np.cos(t), np.full(n, np.pi / 4), np.pi / 2 * np.cos(t)]),
        2: np.column_stack([np.pi / 2 * np.cos(t), np.full(n, np.pi / 4), np.pi * np.cos(t)]),
    }
    for which, expected in eq30.items():
        got = trajectory_orientations(which, n)
        assert got.shape == (n, 3)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
        tr = eq30_trajectory(design, which, n)
        np.testing.assert_allclose(tr.t, t, rtol=0, atol=1e-14)
        np.testing.assert_allclose(tr.orientation, expected, rtol=0, atol=1e-14)
    assert not np.allclose(eq30[1], eq30[2])  # the two trajectories differ: swapping them would fail


#: designs that cannot reach the whole workspace or the Eq. 30 trajectories. (135, 45, 45) deg, the corner of
#: Table 4, used to be one: alpha1 + alpha2 = 180 deg closes a leg stretched flat (w_i = -u_i) for every
#: theta_i, which the IK took for a miss (0/0); (130, 45, 45) deg cannot stretch that far.
@pytest.mark.parametrize(
    "x", [(45.0, 45.0, 45.0, 0.01, 0.2), (60.0, 60.0, 80.0, 0.01, 0.2), (130.0, 45.0, 45.0, 0.03, 0.12)]
)
def test_non_assemblable_designs_give_finite_violations(x: tuple[float, ...]) -> None:
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(trajectory_samples=20)))
    e = ev.evaluate_variables(x)
    vals = e.constraint_values
    assert set(vals) == set(CONSTRAINT_NAMES)
    assert all(vals[n] is not None and math.isfinite(vals[n]) for n in e.active)  # g8 is inactive by default
    assert math.isfinite(e.mass) and math.isfinite(e.mgci)
    assert vals["g3"] > 0.0 and not e.feasible
    for name in ("g4", "g5", "g6", "g7"):
        assert vals[name] == UNREACHABLE_PENALTY
    json.loads(e.to_json())  # no NaN


def test_g3_is_continuous_and_recovers() -> None:
    """The closure miss shrinks to 0 as alpha2 grows towards an assemblable design."""
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(active=NO_DYN)))
    g3 = [ev.evaluate_variables((60.0, a2, 80.0, 0.01, 0.2)).constraint_values["g3"] for a2 in (50, 60, 70, 80, 90)]
    assert all(a >= b for a, b in zip(g3, g3[1:], strict=False))
    assert g3[0] > 0.1 and g3[-1] == 0.0


def test_closure_miss_has_the_zero_set_of_the_ik_excess() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        a1, a2, b = rng.uniform(45, 135), rng.uniform(45, 135), rng.uniform(45, 90)
        design = Design.from_degrees(a1, a2, b, 0.01, 0.2)
        ori = np.column_stack(
            [rng.uniform(-np.pi, np.pi, 200), rng.uniform(0, np.pi / 4, 200), rng.uniform(-np.pi, np.pi, 200)]
        )
        ik = inverse_kinematics(design, orientation_matrix(*ori.T))
        miss = closure_miss(design, ik)
        np.testing.assert_array_equal(miss > 0.0, ~ik.reachable)
        assert np.all(np.isfinite(miss)) and np.all(miss <= np.pi)


def test_inactive_constraints_are_not_counted() -> None:
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(active=("g1", "g3"))))
    e = ev.evaluate_variables(TABLE5["ID-III"]["x"])
    assert e.constraint_values["g5"] is None and e.constraint_values["g7"] is None
    assert e.constraint_values["g4"] > 0  # computed, reported, not counted
    assert e.feasible
    assert e.active_constraint_vector().shape == (2,)


def test_settings_parsing_rejects_bad_values() -> None:
    with pytest.raises(ConfigError, match="workspace.n_psi"):
        evaluation_settings({"workspace": {"n_psi": 3}})
    with pytest.raises(ConfigError, match="workspace.gci_measure"):
        evaluation_settings({"workspace": {"gci_measure": "median"}})
    with pytest.raises(ConfigError, match="constraints.active"):
        evaluation_settings({"constraints": {"active": ["g9"]}})
    with pytest.raises(ConfigError, match="constraints.T_max"):
        evaluation_settings({"constraints": {"T_max": -1.0}})
    with pytest.raises(ConfigError, match="stiffness.moment_set"):
        evaluation_settings({"stiffness": {"moment_set": "ball"}})
    s = evaluation_settings({"workspace": {"tilt_max_deg": 40.0}, "constraints": {"gap_min_deg": 5}})
    assert s.workspace.tilt_max == pytest.approx(math.radians(40))
    assert s.constraints.gap_min == pytest.approx(math.radians(5))


def test_paper_reference_matches_table5() -> None:
    assert paper_reference(Design.from_degrees(*TABLE5["ID-II"]["x"]))[0] == "ID-II"
    assert paper_reference(Design.from_degrees(50.0, 85.0, 88.3, 0.0113, 0.1525)) is None


def test_cli_json_from_flags(capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(
        [
            "evaluate",
            "--alpha1",
            "47.2",
            "--alpha2",
            "91.7",
            "--beta",
            "88.4",
            "--a",
            "0.012",
            "--R",
            "0.1659",
            "--json",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["objectives"]) == {"mass", "mgci"}
    assert set(out["constraints"]) == set(CONSTRAINT_NAMES)
    assert out["feasible"] is False
    for key in ("min_inverse_condition", "max_translation_m", "max_rotation_rad", "max_torque_Nm", "min_gap_deg"):
        assert isinstance(out["diagnostics"][key], float)
    # the flags are design ID-I of paper Table 5: m_spm = 8.882 kg, min 1/kappa = 0.253
    assert out["objectives"]["mass"] == pytest.approx(8.882, rel=5e-3)  # Table 5
    assert out["objectives"]["mass"] == pytest.approx(_own_mass((47.2, 91.7, 88.4, 0.012, 0.1659)), rel=1e-9)
    assert out["diagnostics"]["min_inverse_condition"] == pytest.approx(0.253, abs=1e-3)  # Table 5


@pytest.mark.parametrize("key", ["i", "ii", "iii"])
def test_cli_paper_configs(key: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = STUDIES / f"wu2014-id-{key}.toml"
    assert cli.main(["evaluate", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = TABLE5[out["paper"]["name"]]
    assert out["objectives"]["mass"] == pytest.approx(ref["mass"], rel=5e-3)
    assert out["paper"]["mgci"] == ref["mgci"]
    assert cli.main(["evaluate", str(path)]) == 0
    text = capsys.readouterr().out
    assert "paper" in text and f"{ref['mass']:.3f}" in text and "feasible: no" in text


def test_cli_paper_flag_and_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        cli.main(
            [
                "evaluate",
                "--alpha1",
                "63.5",
                "--alpha2",
                "72.2",
                "--beta",
                "89.6",
                "--a",
                "0.0119",
                "--R",
                "0.1342",
                "--paper",
                "--moment-set",
                "axes",
            ]
        )
        == 0
    )
    assert "paper ID-III" in capsys.readouterr().out
    assert (
        cli.main(
            [
                "evaluate",
                "--alpha1",
                "60",
                "--alpha2",
                "72.2",
                "--beta",
                "89.6",
                "--a",
                "0.0119",
                "--R",
                "0.1342",
                "--paper",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Table 5" in err
    assert cli.main(["evaluate", "/nonexistent.toml"]) == 2
    assert "no such config file" in capsys.readouterr().err


@pytest.mark.parametrize("moment_set", ["box", "axes"])
@pytest.mark.parametrize("grid", [(12, 10, 12), (6, 4, 6), (5, 3, 7)])
def test_rotated_compliance_gives_the_full_grid_deflections(moment_set: str, grid: tuple[int, int, int]) -> None:
    from spm_pin.stiffness import worst_deflections

    st = StiffnessSettings(moment_set=moment_set)
    ws = WorkspaceSettings(*grid)
    ev = Evaluator(EvaluationSettings(workspace=ws, stiffness=st))
    for name in ("ID-I", "ID-III"):
        design = Design.from_degrees(*TABLE5[name]["x"])
        trans, rot, at_t, at_r = ev.deflections(design)
        ref = worst_deflections(design, st, ws.grid())
        np.testing.assert_allclose(trans, ref.translation_m, rtol=1e-12)
        np.testing.assert_allclose(rot, ref.rotation_rad, rtol=1e-12)
        # the reported orientations carry the worst value
        per = {tuple(np.round(p, 9)): v for p, v in zip(ws.grid(), ref.per_point, strict=True)}
        assert per[tuple(np.round(at_t, 9))][:3].max() == pytest.approx(trans.max(), rel=1e-12)
        assert per[tuple(np.round(at_r, 9))][3:].max() == pytest.approx(rot.max(), rel=1e-12)


def test_optimizer_ranks_every_assemblable_design_before_every_unassemblable_one() -> None:
    """pymoo ranks infeasible designs by the sum of positive G: a reachable design with a huge violation
    (tiny section a: deflections thousands of times the limit) must still rank before a design that
    cannot be assembled, and among the unassemblable ones the smaller closure miss ranks first."""
    ev = Evaluator(EvaluationSettings(workspace=SMALL, constraints=ConstraintSettings(trajectory_samples=20)))

    def cv(x: tuple[float, ...]) -> float:
        return float(np.clip(ev.evaluate_variables(x).active_constraint_vector(), 0.0, None).sum())

    weak = (47.2, 91.7, 88.4, 0.005, 0.30)  # reachable, thin links: g5 far above its limit
    e_weak = ev.evaluate_variables(weak)
    assert e_weak.constraint_values["g3"] == 0.0 and e_weak.constraint_values["g5"] > 100.0
    near = (60.0, 80.0, 80.0, 0.01, 0.2)  # almost assemblable
    far = (60.0, 50.0, 80.0, 0.01, 0.2)  # far from assemblable
    g3_near = ev.evaluate_variables(near).constraint_values["g3"]
    g3_far = ev.evaluate_variables(far).constraint_values["g3"]
    assert 0.0 < g3_near < g3_far <= 1.0  # normalized miss angle
    assert cv(weak) < cv(near) < cv(far)
    # feasibility is unchanged by the transformation
    for x in (weak, near, TABLE5["ID-I"]["x"]):
        e = ev.evaluate_variables(x)
        assert e.feasible == bool(np.all(e.active_constraint_vector() <= 0.0))


def test_rotation_map_rotates_both_compliance_blocks() -> None:
    """``GridReduction.rotation_map`` against Rz C Rz^T written with einsum, for random 6 x 3 blocks and
    every rotation of the paper's grid, in the column order [column, rotation, row] it documents."""
    from spm_pin.evaluate.symmetry import grid_reduction

    red = grid_reduction(WorkspaceSettings(12, 10, 12), z_symmetric=True, three_fold=True)
    r = red.rotations.shape[0]
    assert r == 12 and red.rotation_map.shape == (18, 18 * r)
    C = np.random.default_rng(3).standard_normal((5, 6, 3))
    got = (C.reshape(5, 18) @ red.rotation_map).reshape(5, 3, r, 6)  # [m, column l, rotation, row]
    for q, (c, s) in enumerate(red.rotations):
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for blk in (slice(0, 3), slice(3, 6)):
            ref = np.einsum("ij,mjk,lk->mil", Rz, C[:, blk], Rz)  # [m, row i, column l]
            np.testing.assert_allclose(got[:, :, q, blk].transpose(0, 2, 1), ref, rtol=0, atol=1e-14)
    # each grid point's rotation is the one it is mapped to
    g = red.rot_of_point
    np.testing.assert_allclose(red.rotations[red.rotation_of_point], np.stack([g[:, 0, 0], g[:, 1, 0]], -1), atol=1e-14)
