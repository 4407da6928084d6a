"""Benchmark of the clearance (spm_pin.collisions, g8): the model, one configuration, and g8 per design.

    .venv/bin/python benchmarks/bench_collisions.py [--repeat N]

Times, on one core: building the collision model from the URDF (xacro) and moving it to a new design in place;
coal's distance of every measured pair at one configuration (the brute force); g8 per design under the
settings of studies/wu2014-collision-aware.toml (12 x 10 x 12 grid, 2 x 200 Eq. 30 samples, the pairs of
classes "legs" and "platform") and with the base's pairs too, for Pareto designs of the paper's study (both
families: their g1-g7 hold, so g8 is computed) and for the paper's Table 5 designs (they violate g2-g7 under
spm_pin's model: g8 is not computed); the exact report of every body pair (``spm-pin collisions``); a
general SPM under studies/general-optimization.toml's settings.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from bench_evaluate import median_ms

from spm_pin.collisions import CollisionModel, collision_model
from spm_pin.config import StudyConfig
from spm_pin.design import Design
from spm_pin.evaluate import Evaluator
from spm_pin.paper import TABLE5

ROOT = Path(__file__).resolve().parent.parent

#: Pareto designs of studies/wu2014-optimization.toml (seed 1): alpha1 < 90 deg (their links clear) and
#: alpha1 > 90 deg (their links interfere); all meet g1-g7
FRONT = [
    (58.7760, 78.9868, 89.3779, 0.01358, 0.14042),
    (56.0535, 80.4079, 89.9945, 0.01337, 0.14482),
    (54.1843, 83.8974, 89.3213, 0.01341, 0.14802),
    (47.2344, 90.0696, 89.8372, 0.01350, 0.16522),
    (127.9017, 73.2160, 79.4451, 0.01446, 0.15214),
    (129.3665, 74.2180, 77.9369, 0.01423, 0.15557),
    (131.7497, 74.9907, 75.7076, 0.01417, 0.16152),
    (132.7689, 75.3872, 76.3650, 0.01414, 0.16440),
]


def _per_design(ev: Evaluator, designs: list, repeat: int) -> tuple[float, int]:
    """Median time [ms] of one evaluation (each call a new design, nudged by 1e-7), and how many had g8."""
    times, computed = [], 0
    for x in designs:
        for k in range(repeat):
            y = np.array(x, dtype=float) + 1e-7 * (k + 1)
            t = time.perf_counter()
            e = ev.evaluate_variables(y)
            times.append(time.perf_counter() - t)
        computed += e.diagnostics.clearance_m is not None
    return 1e3 * statistics.median(times), computed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="calls per design")
    args = parser.parse_args()
    rep = args.repeat
    d0 = Design.from_degrees(*FRONT[0])
    t = time.perf_counter()
    cm = CollisionModel(d0)
    t_build = 1e3 * (time.perf_counter() - t)
    d1 = Design.from_degrees(*FRONT[4])
    t_update = median_ms(lambda: cm.update(d1 if cm.design == d0 else d0), 20)
    q = np.zeros(cm.spm.model.nq)
    t_one = median_ms(lambda: cm.distances(q), 20)
    print(f"collision model: {len(cm.shapes)} shapes, {len(cm.pairs)} measured pairs (coaxial)")
    print(f"  build from the URDF (xacro)        {t_build:8.1f} ms")
    print(f"  update in place (a new design)     {t_update:8.2f} ms")
    print(f"  every pair at one configuration    {t_one:8.2f} ms  (x 1,840 configurations: {t_one * 1.84:.1f} s)")

    cfg = StudyConfig.from_file(ROOT / "studies" / "wu2014-collision-aware.toml")
    ev_lp = Evaluator(cfg.evaluation, cfg.template)
    cs_all = replace(cfg.evaluation.constraints, clearance_pairs=("legs", "platform", "base"))
    ev_all = Evaluator(replace(cfg.evaluation, constraints=cs_all), cfg.template)
    cs_no = replace(cfg.evaluation.constraints, active=cfg.evaluation.constraints.active[:7])
    ev_no = Evaluator(replace(cfg.evaluation, constraints=cs_no), cfg.template)
    collision_model(d0)  # warm-up: builds the process's model
    ev_lp.evaluate_variables(FRONT[0])
    paper = [ref["x"] for ref in TABLE5.values()]
    print("one evaluation, studies/wu2014-collision-aware.toml's settings (median, a new design each call):")
    for label, designs in (("front, alpha1 < 90", FRONT[:4]), ("front, alpha1 > 90", FRONT[4:]), ("Table 5", paper)):
        base, _ = _per_design(ev_no, designs, rep)
        lp, n_lp = _per_design(ev_lp, designs, rep)
        full, _ = _per_design(ev_all, designs, rep)
        print(
            f"  {label:<20} g1-g7 {base:7.2f} ms; with g8 (legs, platform) {lp:7.2f} ms; with the base too "
            f"{full:7.2f} ms  (g8 computed for {n_lp} of {len(designs)})"
        )
    d = ev_lp.design(FRONT[0])
    t_rep = median_ms(lambda: ev_lp.clearance(d, per_pair=True), max(1, rep // 2))
    print(f"exact report of every body pair (spm-pin collisions), {FRONT[0]}: {t_rep:.0f} ms")

    gen = StudyConfig.from_file(ROOT / "studies" / "general-optimization.toml")
    cs_g = replace(gen.evaluation.constraints, active=(*gen.evaluation.constraints.active, "g8"))
    ev_g = Evaluator(replace(gen.evaluation, constraints=cs_g), gen.template)
    x_g = (90.0, 87.31, 45.0, 0.0146, 0.155, 51.94)
    ev_g.evaluate_variables(x_g)  # builds the general model
    g_ms, _ = _per_design(ev_g, [x_g], rep)
    dg = ev_g.design(x_g)
    t_g = median_ms(lambda: ev_g.clearance(dg, window=True), rep)
    print(
        f"general SPM (studies/general-optimization.toml's settings, every class, 1,440 + 200 configurations): "
        f"g8 alone {t_g:.1f} ms, one evaluation {g_ms:.1f} ms"
    )


if __name__ == "__main__":
    main()
