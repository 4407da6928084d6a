"""The fast evaluation (shared IK, fused kernels: spm_pin/dynamics/kernel.py, Evaluator.deflections) against
the slow path that composes the per-concept functions, each with its own inverse kinematics and every
trajectory sample (``Evaluator(fast=False)``): every output equal within 1e-12 relative.

The exception, measured and bounded here rather than hidden: the torques of a design near a parallel
singularity along a trajectory. Both paths apply J^-1 = A^-1 B, whose rounding error is about eps kappa(J);
for those outputs the tolerance is 4 eps kappa, with kappa the largest condition number of J over the
trajectory samples, computed in the test (the 1e-12 bound binds up to kappa ~ 1,000).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spm_pin.config import StudyConfig
from spm_pin.design import Design
from spm_pin.dynamics.kernel import TorqueKernel, _first_half
from spm_pin.dynamics.trajectory import eq30_motion
from spm_pin.evaluate import EvaluationSettings, Evaluator
from spm_pin.kinematics.ik import inverse_kinematics, u_axes
from spm_pin.kinematics.jacobians import kinematic_jacobian
from spm_pin.paper import TABLE4, TABLE5
from spm_pin.peaks import first_peak

ROOT = Path(__file__).resolve().parent.parent

TORQUE_FIELDS = {"max_torque_Nm", "max_torque_per_trajectory_Nm"}
EPS = float(np.finfo(float).eps)


def _coaxial_designs() -> list[np.ndarray]:
    rng = np.random.default_rng(20261220)
    lo, hi = np.array(TABLE4["lower"]), np.array(TABLE4["upper"])
    return [np.array(v["x"], dtype=float) for v in TABLE5.values()] + list(lo + (hi - lo) * rng.random((60, 5)))


def _trajectory_kappa(ev: Evaluator, design: Design) -> float:
    """The largest cond(J) over all Eq. 30 samples the slow path uses (inf where a leg is serial-singular)."""
    Q = np.concatenate([eq30_motion(k, ev.settings.constraints.trajectory_samples)[2] for k in (1, 2)])
    ik = inverse_kinematics(design, Q)
    J = kinematic_jacobian(ik.v, ik.w, u_axes(design))
    if not np.all(np.isfinite(J)):
        return math.inf
    return float(np.linalg.cond(J).max())


def _compare(a: Any, b: Any, rtol: float, torque_rtol: float, path: str = "") -> list[str]:
    """The paths where a and b differ by more than the tolerance (floats: relative; the rest: exactly)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return [
            m
            for f in dataclasses.fields(a)
            for m in _compare(getattr(a, f.name), getattr(b, f.name), rtol, torque_rtol, f"{path}.{f.name}")
        ]
    if isinstance(a, (tuple, list)):
        if not isinstance(b, (tuple, list)) or len(a) != len(b):
            return [f"{path}: {a!r} != {b!r}"]
        return [
            m
            for k, (x, y) in enumerate(zip(a, b, strict=True))
            for m in _compare(x, y, rtol, torque_rtol, f"{path}[{k}]")
        ]
    if isinstance(a, float) and isinstance(b, float):
        tol = torque_rtol if any(f in path for f in TORQUE_FIELDS) or path.startswith(".constraints[6]") else rtol
        if a == b or abs(a - b) <= tol * max(abs(a), abs(b)):
            return []
        return [f"{path}: {a!r} vs {b!r} (relative {abs(a - b) / max(abs(a), abs(b)):.2e} > {tol:.1e})"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def _check(fast: Evaluator, slow: Evaluator, x: np.ndarray) -> tuple[bool, bool]:
    """Compare both paths on x; returns (reachable, torques computed)."""
    ef, es = fast.evaluate_variables(x), slow.evaluate_variables(x)
    kappa = _trajectory_kappa(slow, slow.design(x)) if es.constraint_values["g7"] is not None else 1.0
    torque_rtol = max(1e-12, 4.0 * EPS * kappa)
    diff = _compare(ef, es, 1e-12, torque_rtol)
    assert not diff, f"x = {x.tolist()}, kappa = {kappa:.3g}: " + "; ".join(diff)
    reachable = es.constraint_values["g3"] == 0.0
    return reachable, es.diagnostics.max_torque_Nm is not None


def test_fast_equals_slow_on_table5_and_random_coaxial_designs() -> None:
    fast, slow = Evaluator(EvaluationSettings()), Evaluator(EvaluationSettings(), fast=False)
    assert fast.fast and not slow.fast
    seen = [_check(fast, slow, x) for x in _coaxial_designs()]
    # the set exercises every branch: unreachable designs, and reachable ones whose torques were computed
    assert sum(r for r, _ in seen) >= 10 and sum(not r for r, _ in seen) >= 10
    assert sum(t for _, t in seen) >= 10


def test_fast_equals_slow_on_general_designs() -> None:
    cfg = StudyConfig.from_file(ROOT / "studies" / "general-optimization.toml")
    fast = Evaluator(cfg.evaluation, cfg.template)
    slow = Evaluator(cfg.evaluation, cfg.template, fast=False)
    rng = np.random.default_rng(7)
    xs = [np.array([90.0, 87.31, 45.0, 0.0146, 0.155, 51.94])]
    lo, hi = np.asarray(cfg.bounds.lower), np.asarray(cfg.bounds.upper)
    xs += list(lo + (hi - lo) * rng.random((80, 6)))
    seen = [_check(fast, slow, x) for x in xs]
    assert sum(r for r, _ in seen) >= 3 and sum(not r for r, _ in seen) >= 3
    assert sum(t for _, t in seen) >= 3


def test_fast_evaluation_of_a_study_config_with_other_settings() -> None:
    """The quick study's settings (a coarser grid, fewer samples: odd and even) give the same equality."""
    cfg = StudyConfig.from_file(ROOT / "studies" / "wu2014-quick.toml")
    for n in (cfg.evaluation.constraints.trajectory_samples, 51):
        settings = dataclasses.replace(
            cfg.evaluation, constraints=dataclasses.replace(cfg.evaluation.constraints, trajectory_samples=n)
        )
        fast, slow = Evaluator(settings, cfg.template), Evaluator(settings, cfg.template, fast=False)
        for x in _coaxial_designs()[:12]:
            _check(fast, slow, x)


def test_the_kernel_computes_half_of_each_mirrored_trajectory_and_all_of_another() -> None:
    kernel = TorqueKernel((1, 2), 200)
    assert len(kernel) == 200  # 100 + 100 of 2 x 200
    assert len(TorqueKernel((1,), 51)) == 26  # the middle sample t = pi is its own mirror
    t = np.linspace(0.0, math.pi, 40)  # half a period: not mirrored
    motion = eq30_motion(1, t=t)
    assert len(_first_half(motion)[0]) == 40
    full = eq30_motion(2, 200)
    half = _first_half(full)
    assert len(half[0]) == 100
    np.testing.assert_array_equal(half[2], full[2][:100])


def test_kernel_names_the_first_unreachable_sample() -> None:
    from spm_pin.errors import UnreachableError

    d = Design.from_degrees(45.0, 45.0, 45.0, 0.01, 0.2)
    kernel = TorqueKernel((1, 2), 40)
    ik = inverse_kinematics(d, kernel.Q)
    assert not np.all(ik.reachable)
    with pytest.raises(UnreachableError, match="orientation"):
        kernel.peaks(d, ik, (5.0, 5.0, 5.0))


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([1.0, 3.0, 3.0 * (1.0 + 1e-13), 2.0], 1),  # a tie within 1e-9: the first
        ([1.0, 3.0, 3.1, 2.0], 2),  # no tie: the maximum
        ([[1.0, 2.0], [2.0 * (1.0 + 1e-12), 0.5]], 1),  # C order over (sample, leg)
        ([-3.0, -1.0, -2.0], 1),  # non-positive values: the plain argmax
    ],
)
def test_first_peak(values: list[float], expected: int) -> None:
    assert first_peak(np.array(values)) == expected
