"""Link interference (spm_pin.collisions, g8, ``spm-pin collisions``) against distances computed here.

The references are written in this file: the boxes of a curved link are rebuilt from the joint axes of the
inverse kinematics (the template's rule: n boxes of section a along the arc of radius R, each tangent at its
mid-angle), their distances solved as a bounded least-squares problem (separated boxes) or by the separating
axis theorem on the 15 axes of two boxes (penetrating ones), and the carriages of a coaxial SPM placed on the
guide at a chosen gap, whose clearance is known in closed form.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from spm_pin import Design
from spm_pin.cli import main
from spm_pin.collisions import PAIR_CLASSES, CollisionModel, collision_model, segment_distance
from spm_pin.config import evaluation_settings
from spm_pin.errors import ConfigError
from spm_pin.evaluate import (
    CLEARANCE_WINDOW,
    CONSTRAINT_NAMES,
    DEFAULT_ACTIVE,
    UNASSEMBLABLE_RANK,
    UNREACHABLE_PENALTY,
    ConstraintSettings,
    EvaluationSettings,
    Evaluator,
    WorkspaceSettings,
)
from spm_pin.kinematics import inverse_kinematics, orientation_matrix
from spm_pin.kinematics.ik import ETA

ID_I = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)
#: feasible on g1-g7 (a Pareto design of studies/wu2014-optimization.toml, alpha1 < 90 deg): its legs clear
CLEAR = (58.776, 78.987, 89.378, 0.013584, 0.140419)
#: feasible on g1-g7, alpha1 > 90 deg: its links interfere
INTERFERING = (127.043, 74.521, 81.963, 0.014424, 0.150424)
GENERAL = Design.from_degrees(90.0, 87.31, 45.0, 0.0146, 0.155, architecture="general", gamma=51.94)
SMALL = WorkspaceSettings(n_phi=4, n_tilt=3, n_sigma=4)
ALL = tuple(CONSTRAINT_NAMES)


# ---------------------------------------------------------------------- independent references
def box_distance(c1, R1, h1, c2, R2, h2) -> float:
    """Signed distance of two boxes (centre, rotation whose columns are the box axes, half sizes): the
    separation by bounded least squares, the penetration depth by the separating axis theorem."""
    c1, c2, h1, h2 = (np.asarray(v, dtype=float) for v in (c1, c2, h1, h2))
    axes = [R1[:, k] for k in range(3)] + [R2[:, k] for k in range(3)]
    axes += [np.cross(R1[:, i], R2[:, j]) for i in range(3) for j in range(3)]
    overlaps = []
    for e in axes:
        n = np.linalg.norm(e)
        if n < 1e-9:
            continue
        e = e / n
        r1 = np.sum(np.abs(R1.T @ e) * h1)
        r2 = np.sum(np.abs(R2.T @ e) * h2)
        overlaps.append(r1 + r2 - abs(float(e @ (c2 - c1))))
    depth = min(overlaps)
    if depth > 0.0:  # every axis overlaps: the boxes penetrate, by the smallest overlap
        return -depth
    # x = c1 + R1 (h1 u), y = c2 + R2 (h2 w), u, w in [-1, 1]^3: min |x - y|
    M = np.hstack([R1 * h1, -(R2 * h2)])
    sol = lsq_linear(M, c2 - c1, bounds=(-1.0, 1.0), method="bvls", tol=1e-15)
    return float(np.linalg.norm(M @ sol.x - (c2 - c1)))


def arc_boxes(design: Design, a_axis, b_axis, n: int):
    """The template's n boxes along the arc of radius R from axis a to axis b (unit vectors): centre,
    rotation (columns: radial, tangent, normal of the arc's plane) and half sizes."""
    a_axis, b_axis = np.asarray(a_axis, float), np.asarray(b_axis, float)
    span = math.acos(float(np.clip(a_axis @ b_axis, -1.0, 1.0)))
    t = b_axis - (a_axis @ b_axis) * a_axis
    t /= np.linalg.norm(t)
    normal = np.cross(a_axis, t)
    out = []
    for k in range(n):
        s = (k + 0.5) * span / n
        radial = math.cos(s) * a_axis + math.sin(s) * t
        tangent = -math.sin(s) * a_axis + math.cos(s) * t
        half = 0.5 * np.array([design.a, design.R * span / n + design.a / 2, design.a])
        out.append((design.R * radial, np.column_stack([radial, tangent, normal]), half))
    return out


def _pair_index(cm: CollisionModel, first: str, second: str) -> int:
    for k, p in enumerate(cm.pairs):
        if {p.first.name, p.second.name} == {first, second}:
            return k
    raise KeyError((first, second))


def _states(design: Design, ori):
    ori = np.asarray(ori, dtype=float).reshape(-1, 3)
    Q = orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2])
    ik = inverse_kinematics(design, Q)
    assert np.all(ik.reachable)
    return Q, ik


# ---------------------------------------------------------------------- the geometry and the pairs
def test_coal_signed_distance_of_the_urdf_carriages_at_known_gaps() -> None:
    """Two sliding units on the guide, their azimuths Delta apart, are mirror images about the bisecting
    plane: apart, their clearance is twice the distance of one carriage (half sizes 1.5a tangential, 1.25a
    radial and vertical) from that plane, 2 (r sin(D/2) - 1.5a cos(D/2) - 1.25a sin(D/2)), r = R sin(alpha1);
    at the root of that expression they touch (0); closer, coal's negative distance is the penetration depth
    of the two boxes (the separating axis theorem: the least overlap over the 15 axes, here a carriage's own
    axis, a little less than the overlap across the mirror plane)."""
    from scipy.optimize import brentq

    cm = CollisionModel(ID_I)
    k = _pair_index(cm, "leg1_slider_0", "leg2_slider_0")
    a, r, zc = ID_I.a, ID_I.R * math.sin(ID_I.alpha1), -ID_I.R * math.cos(ID_I.alpha1)

    def gap(delta: float) -> float:
        return 2.0 * (r * math.sin(delta / 2) - 1.5 * a * math.cos(delta / 2) - 1.25 * a * math.sin(delta / 2))

    def carriage(az: float):
        c, s = math.cos(az - math.pi / 2), math.sin(az - math.pi / 2)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return Rz @ np.array([0.0, r, zc]), Rz, np.array([1.5, 1.25, 1.25]) * a

    touch = brentq(gap, 0.05, 1.0)
    for delta in (touch + 0.05, touch + 0.01, touch, touch - 0.03):
        q = np.zeros(cm.spm.model.nq)
        q[cm.spm.idx_q[1, 0]] = ETA[1] - delta  # sliding units at the azimuths pi/2 and pi/2 + delta
        d = cm.distances(q)[k]
        ref = box_distance(*carriage(math.pi / 2), *carriage(math.pi / 2 + delta))
        expected = gap(delta) if delta >= touch else ref
        assert d == pytest.approx(expected, abs=2e-6)
        assert ref == pytest.approx(expected, abs=1e-9)
        if delta == touch:
            assert abs(d) < 2e-6
        if delta < touch:
            assert gap(delta) < d < -1e-3  # penetrating, by less than across the mirror plane


@pytest.mark.parametrize("ori_deg", [(0.0, 0.0, 0.0), (30.0, 45.0, -60.0), (-120.0, 25.0, 150.0), (75.0, 40.0, 10.0)])
def test_distal_boxes_against_an_independent_box_distance(ori_deg: tuple[float, float, float]) -> None:
    """Every pair of boxes of the distal links of legs 1 and 2 and of legs 1 and 3, rebuilt from the IK axes
    v_i, w_i, against coal's distance (design CLEAR: apart; INTERFERING: some penetrate)."""
    for x in (CLEAR, INTERFERING):
        design = Design.from_degrees(*x)
        cm = collision_model(design)
        Q, ik = _states(design, np.radians(ori_deg))
        q = cm.configurations(Q, ik.theta_in)[0]
        dist = cm.distances(q)
        boxes = [arc_boxes(design, ik.v[0, i], ik.w[0, i], 12) for i in range(3)]
        for i, j in ((0, 1), (0, 2)):
            for m, bm in enumerate(boxes[i]):
                for n, bn in enumerate(boxes[j]):
                    k = _pair_index(cm, f"leg{i + 1}_distal_{m}", f"leg{j + 1}_distal_{n}")
                    assert dist[k] == pytest.approx(box_distance(*bm, *bn), abs=2e-6), (x, i, j, m, n)


def test_the_measured_pairs_and_the_excluded_ones() -> None:
    """No pair within one body, none between bodies adjacent along a leg (base - proximal body, proximal
    body - distal link, distal link - platform for every leg: legs 2, 3 through their stubs), none between
    the coaxial proximal arcs of different legs (they meet at R u); their carriages are measured."""
    for design in (ID_I, GENERAL):
        cm = CollisionModel(design)
        prox = "slider" if design.is_coaxial else "proximal"
        adjacent = set()
        for i in (1, 2, 3):
            adjacent |= {
                frozenset(("base", f"leg{i}_{prox}")),
                frozenset((f"leg{i}_{prox}", f"leg{i}_distal")),
                frozenset((f"leg{i}_distal", "platform")),
            }
        links = [s.link for s in cm.shapes]
        assert not any("stub" in link for link in links)  # the stubs carry no geometry
        names = {(p.first.name, p.second.name) for p in cm.pairs}
        expected = set()
        for a in range(len(cm.shapes)):
            for b in range(a + 1, len(cm.shapes)):
                sa, sb = cm.shapes[a], cm.shapes[b]
                if sa.link == sb.link or frozenset((sa.link, sb.link)) in adjacent:
                    continue
                arcs = sa.link.endswith("_slider") and sb.link.endswith("_slider")
                if arcs and not (sa.name.endswith("_slider_0") or sb.name.endswith("_slider_0")):
                    continue  # <link>_0 of a sliding unit is its carriage (the template's first collision)
                expected.add((sa.name, sb.name))
        assert names == expected
        assert len(cm.geometry_model.collisionPairs) == len(cm.pairs)
        classes = {p.pair_class for p in cm.pairs}
        assert classes == set(PAIR_CLASSES)
        for p in cm.pairs:
            kinds = {p.first.kind, p.second.kind}
            assert p.pair_class == ("base" if "base" in kinds else "platform" if "platform" in kinds else "legs")
        if design.is_coaxial:
            carriages = [s.name for s in cm.shapes if s.carriage]
            assert carriages == ["leg1_slider_0", "leg2_slider_0", "leg3_slider_0"]


def test_excluded_pairs_do_touch_by_design() -> None:
    """The reason for the exclusions: at a closed configuration, each distal link overlaps its sliding unit
    and the platform at the joints R v_i and R w_i, and the proximal arcs of two legs overlap at the pole."""
    cm = CollisionModel(ID_I)
    Q, ik = _states(ID_I, np.radians([[20.0, 30.0, 40.0]]))
    q = cm.configurations(Q, ik.theta_in)[0]
    import pinocchio as pin

    gm = cm.geometry_model
    probe = pin.GeometryModel()
    for go in gm.geometryObjects:
        probe.addGeometryObject(go)
    ids = {go.name: k for k, go in enumerate(gm.geometryObjects)}
    for a, b in (
        ("leg1_distal_0", "leg1_slider_0"),
        ("leg2_distal_11", "platform_1"),
        ("leg1_slider_1", "leg2_slider_1"),
    ):
        probe.addCollisionPair(pin.CollisionPair(ids[a], ids[b]))
    pd = pin.GeometryData(probe)
    pin.updateGeometryPlacements(cm.spm.model, cm.spm.model.createData(), probe, pd, q)
    pin.computeDistances(probe, pd)
    assert all(r.min_distance <= 0.0 for r in pd.distanceResults)


def test_the_fast_update_reproduces_the_urdf_geometry() -> None:
    """CollisionModel.update (the template's formulas) gives the shapes, placements and distances of a model
    built from the new design's URDF, for random designs of both architectures."""
    rng = np.random.default_rng(3)
    cm_c, cm_g = CollisionModel(ID_I), CollisionModel(GENERAL)
    assert cm_c.template_checked and cm_g.template_checked
    for _ in range(3):
        a1, a2, b = rng.uniform(45, 135), rng.uniform(45, 135), rng.uniform(45, 90)
        a, R = rng.uniform(0.005, 0.03), rng.uniform(0.12, 0.3)
        for cm, design in (
            (cm_c, Design.from_degrees(a1, a2, b, a, R)),
            (cm_g, Design.from_degrees(a1, a2, b, a, R, architecture="general", gamma=rng.uniform(10, 80))),
        ):
            cm.update(design)
            fresh = CollisionModel(design)
            for g1, g2 in zip(cm.geometry_model.geometryObjects, fresh.geometry_model.geometryObjects, strict=True):
                assert g1.name == g2.name
                np.testing.assert_allclose(g1.placement.homogeneous, g2.placement.homogeneous, atol=1e-12)
            q = rng.uniform(-math.pi, math.pi, cm.spm.model.nq)
            np.testing.assert_allclose(cm.distances(q), fresh.distances(q), atol=2e-6)  # EPA: 1e-6


def test_body_rotations_are_pinocchios() -> None:
    import pinocchio as pin

    cm = CollisionModel(GENERAL)
    rng = np.random.default_rng(1)
    q = rng.uniform(-math.pi, math.pi, (5, cm.spm.model.nq))
    Rb = cm.body_rotations(q)
    data = cm.spm.model.createData()
    joints = [0, *cm.spm.joint_ids[:, 0], *cm.spm.joint_ids[:, 1], cm.spm.joint_ids[0, 2]]
    for k in range(q.shape[0]):
        pin.forwardKinematics(cm.spm.model, data, q[k])
        for slot, j in enumerate(joints):
            np.testing.assert_allclose(Rb[k, slot], data.oMi[int(j)].rotation, atol=1e-14)


def test_segment_distance() -> None:
    p0, p1 = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0]]), np.array([[1.0, 0, 0], [1, 0, 0], [1, 0, 0]])
    q0 = np.array([[0.5, 1.0, -1.0], [2.0, 1.0, 0.0], [0.2, 0.3, 0.0]])
    q1 = np.array([[0.5, 1.0, 1.0], [3.0, 1.0, 0.0], [0.8, 0.3, 0.0]])  # crossing above, beyond the end, parallel
    np.testing.assert_allclose(segment_distance(p0, p1, q0, q1), [1.0, math.sqrt(2.0), 0.3], atol=1e-15)


# ---------------------------------------------------------------------- the search
def test_the_search_finds_the_brute_force_minimum() -> None:
    """CollisionModel.clearance against coal's distance of every pair at every configuration: the minimum of
    each class, of each body pair, and the meaning of ``below`` and ``stop_at``."""
    for x in (CLEAR, INTERFERING):
        design = Design.from_degrees(*x)
        cm = collision_model(design)
        Q, ik = _states(design, SMALL.grid())
        q = cm.configurations(Q, ik.theta_in)
        D = np.array([cm.distances(qq) for qq in q])
        cls = np.array([p.pair_class for p in cm.pairs])
        for classes in (PAIR_CLASSES, ("legs",), ("legs", "platform"), ("base",)):
            sel = np.isin(cls, classes)
            res = cm.clearance(q, classes)
            assert res.minimum is not None
            assert res.minimum.clearance == pytest.approx(D[:, sel].min(), abs=1e-12)
            k = res.minimum.index
            p = [n for n, pr in enumerate(cm.pairs) if (pr.first.name, pr.second.name) == res.minimum.shapes][0]
            assert D[k, p] == pytest.approx(res.minimum.clearance, abs=1e-12)
            assert res.n_distances < 0.2 * D[:, sel].size  # the bounds spare most pairs
        per = cm.clearance(q, per_pair=True)
        bodies = [p.bodies for p in cm.pairs]
        assert len(per.per_pair) == len(set(bodies))
        for pc in per.per_pair:
            sel = np.array([b == pc.bodies for b in bodies])
            assert pc.clearance == pytest.approx(D[:, sel].min(), abs=1e-12)
        true = D[:, np.isin(cls, ("legs", "platform"))].min()
        assert cm.clearance(q, ("legs", "platform"), below=true - 1e-6).minimum is None
        stopped = cm.clearance(q, ("legs", "platform"), stop_at=true + 1e-3).minimum
        assert stopped is not None and stopped.clearance <= true + 1e-3


# ---------------------------------------------------------------------- g8
def _evaluator(min_clearance: float = 0.002, pairs=PAIR_CLASSES, active=ALL, samples: int = 20) -> Evaluator:
    cs = ConstraintSettings(
        trajectory_samples=samples, min_clearance=min_clearance, clearance_pairs=tuple(pairs), active=tuple(active)
    )
    return Evaluator(EvaluationSettings(workspace=SMALL, constraints=cs))


def _brute_clearance(ev: Evaluator, design: Design, classes) -> float:
    """Coal's distance of every pair of ``classes`` at every grid point and Eq. 30 sample (no symmetry)."""
    traj = np.concatenate(
        [
            np.stack([k * np.cos(t), np.full_like(t, math.pi / 4), s * np.cos(t)], axis=-1)
            for which in ev.settings.constraints.trajectories
            for t in [np.linspace(0.0, 2.0 * math.pi, ev.settings.constraints.trajectory_samples)]
            for k, s in [((math.pi, math.pi / 2) if which == 1 else (math.pi / 2, math.pi))]
        ]
    )  # Eq. 30
    Q, ik = _states(design, np.concatenate([ev.grid, traj]))
    cm = collision_model(design)
    q = cm.configurations(Q, ik.theta_in)
    sel = np.isin([p.pair_class for p in cm.pairs], classes)
    return float(min(cm.distances(qq)[sel].min() for qq in q))


def test_g8_value_and_sign() -> None:
    """g8 = 1 - clearance / min_clearance with the clearance over the grid and the Eq. 30 samples (the
    coaxial symmetry shortcut against every point): negative when the links clear min_clearance, positive
    below it, above 1 when they penetrate; clipped to +-CLEARANCE_WINDOW min_clearance."""
    design = Design.from_degrees(*CLEAR)
    ref = _brute_clearance(_evaluator(), design, ("legs", "platform"))
    assert ref > 0.005
    for cmin, sign in ((ref / 2.0, -1), (ref * 2.0, +1)):
        ev = _evaluator(cmin, ("legs", "platform"))
        e = ev.evaluate(design)
        g8 = e.constraint_values["g8"]
        assert g8 == pytest.approx(1.0 - ref / cmin, abs=1e-9)
        assert math.copysign(1.0, g8) == sign and (("g8" in e.violated) == (sign > 0))
        d = e.diagnostics
        assert d.clearance_m == pytest.approx(ref, abs=1e-12) and d.clearance_clipped is None
        assert d.clearance_class in ("legs", "platform") and len(d.at_clearance_deg) == 3
    e = _evaluator(ref / (2 * CLEARANCE_WINDOW), ("legs", "platform")).evaluate(design)
    assert e.constraint_values["g8"] == pytest.approx(1.0 - CLEARANCE_WINDOW)
    assert e.diagnostics.clearance_clipped == "above"
    # penetrating links: g8 > 1
    bad = Design.from_degrees(*INTERFERING)
    ref_bad = _brute_clearance(_evaluator(), bad, ("legs", "platform"))
    assert ref_bad < 0.0
    cmin = -ref_bad  # within the window
    e = _evaluator(cmin, ("legs", "platform")).evaluate(bad)
    assert e.constraint_values["g8"] == pytest.approx(2.0, abs=1e-9) and not e.feasible
    e = _evaluator(-ref_bad / (2 * CLEARANCE_WINDOW), ("legs", "platform")).evaluate(bad)
    assert e.diagnostics.clearance_clipped == "below"
    assert e.constraint_values["g8"] == pytest.approx(1.0 + CLEARANCE_WINDOW)


def test_g8_with_the_base_and_for_a_general_spm() -> None:
    """Every class, the base searched at every point: the same minimum as every pair everywhere."""
    for design, ws in ((Design.from_degrees(*CLEAR), SMALL), (GENERAL, WorkspaceSettings(4, 3, 4, torsion_max=1.2))):
        cs = ConstraintSettings(trajectory_samples=20, trajectories=(1,), active=ALL, min_clearance=0.01)
        ev = Evaluator(EvaluationSettings(workspace=ws, constraints=cs), design)
        rep = ev.clearance(design)
        assert rep.minimum is not None
        assert rep.minimum.clearance_m == pytest.approx(_brute_clearance(ev, design, PAIR_CLASSES), abs=1e-12)


def test_g8_is_inactive_by_default_and_penalized_when_not_computed() -> None:
    assert DEFAULT_ACTIVE == CONSTRAINT_NAMES[:7] and CONSTRAINT_NAMES[-1] == "g8"
    assert ConstraintSettings().active == DEFAULT_ACTIVE
    assert evaluation_settings({}).constraints.active == DEFAULT_ACTIVE
    e = Evaluator(EvaluationSettings(workspace=SMALL)).evaluate(Design.from_degrees(*CLEAR))
    assert e.constraint_values["g8"] is None and e.diagnostics.clearance_m is None
    assert e.active_constraint_vector().shape == (7,)
    # unreachable: the penalty, and the optimizer ranks it with g4-g7
    e = _evaluator().evaluate(Design.from_degrees(45.0, 45.0, 45.0, 0.01, 0.2))
    assert e.constraint_values["g3"] > 0 and e.constraint_values["g8"] == UNREACHABLE_PENALTY
    assert e.active_constraint_vector()[-1] == UNASSEMBLABLE_RANK
    # another active constraint violated (ID-I violates g2 and g5 under spm_pin's model): not computed
    e = _evaluator().evaluate(ID_I)
    assert e.violated and "g8" in e.violated and e.constraint_values["g8"] == UNREACHABLE_PENALTY
    assert e.diagnostics.clearance_m is None and "g8 not computed" in (e.diagnostics.note or "")
    json.loads(e.to_json())


def test_config_errors() -> None:
    for bad in (0.0, -0.001, "2 mm", True):
        with pytest.raises(ConfigError, match=r"^constraints\.min_clearance: ") as err:
            evaluation_settings({"constraints": {"min_clearance": bad}})
        assert "\n" not in str(err.value)
    for bad in ([], ["legs", "legs"], ["links"], "legs"):
        with pytest.raises(ConfigError, match=r"^constraints\.clearance_pairs: "):
            evaluation_settings({"constraints": {"clearance_pairs": bad}})
    s = evaluation_settings(
        {"constraints": {"min_clearance": 0.004, "clearance_pairs": ["base", "legs"], "active": list(ALL)}}
    )
    assert s.constraints.min_clearance == 0.004 and s.constraints.clearance_pairs == ("legs", "base")
    assert s.constraints.active == ALL
    with pytest.raises(ValueError):
        ConstraintSettings(min_clearance=0.0)


# ---------------------------------------------------------------------- the command
def _config(tmp_path: Path, extra: str = "") -> Path:
    path = tmp_path / "design.toml"
    path.write_text(
        "[design]\nalpha1 = 58.776\nalpha2 = 78.987\nbeta = 89.378\na = 0.013584\nR = 0.140419\n"
        "[workspace]\nn_phi = 4\nn_tilt = 3\nn_sigma = 4\n"
        f"[constraints]\ntrajectory_samples = 20\nclearance_pairs = ['legs', 'platform']\n{extra}"
    )
    return path


def test_cli_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _config(tmp_path, "min_clearance = 0.003\n")
    assert main(["collisions", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"min_clearance_m", "clearance_pairs", "clearance_m", "g8", "minimum", "pairs", "variables"} <= set(out)
    assert out["min_clearance_m"] == 0.003 and out["clearance_pairs"] == ["legs", "platform"]
    ref = _brute_clearance(_evaluator(), Design.from_degrees(*CLEAR), ("legs", "platform"))
    assert out["clearance_m"] == pytest.approx(ref, abs=1e-12)
    assert out["g8"] == pytest.approx(1.0 - ref / 0.003, abs=1e-9)
    m = out["minimum"]
    assert {"clearance_m", "bodies", "shapes", "class", "orientation_deg", "trajectory", "time_s"} == set(m)
    classes = {p["class"] for p in out["pairs"]}
    assert classes == set(PAIR_CLASSES)  # every body pair is listed, the base's too
    assert [p["clearance_m"] for p in out["pairs"]] == sorted(p["clearance_m"] for p in out["pairs"])
    assert main(["collisions", str(path)]) == 0
    text = capsys.readouterr().out
    assert "minimum clearance" in text and "(not in g8)" in text


@pytest.mark.parametrize(
    "extra, flags, message",
    [
        ("min_clearance = 0.0\n", [], "constraints.min_clearance"),
        ("clearance_pairs = ['arms']\n", [], "constraints.clearance_pairs"),
        ("", ["--alpha1", "45", "--alpha2", "45", "--beta", "45"], "unreachable"),
    ],
)
def test_cli_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: str, flags: list[str], message: str
) -> None:
    path = _config(tmp_path)
    text = path.read_text().replace("clearance_pairs = ['legs', 'platform']\n", "")
    path.write_text(text + extra)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["collisions", str(path), *flags]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_state_clearance() -> None:
    from spm_pin.collisions import state_clearance
    from spm_pin.errors import UnreachableError

    design = Design.from_degrees(*CLEAR)
    res, q = state_clearance(design, SMALL.grid(), ("legs",))
    assert q.shape == (SMALL.grid().shape[0], 9) and res.minimum is not None and res.minimum.pair_class == "legs"
    with pytest.raises(UnreachableError):
        state_clearance(Design.from_degrees(45.0, 45.0, 45.0, 0.01, 0.2), SMALL.grid())
