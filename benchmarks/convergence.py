"""Convergence of the paper's NSGA-II settings (40 x 200) against a reference front from 5x longer runs.

    .venv/bin/python benchmarks/convergence.py [--seeds 5] [--factor 5] [--workers N] [--config PATH]

For every seed: one run with the config's settings (40 x 200) and one run ``factor`` times longer
(40 x 1000). The reference front is the non-dominated set of the feasible fronts of all long runs; the
hypervolumes use the config's reference point (mass 12 kg, MGCI 1.0). Prints the hypervolume of each
short run, of the reference front, their ratio (target >= 98 %) and its spread over the seeds.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from spm_pin.problem import ParallelSettings, StudyConfig
from spm_pin.results import non_dominated
from spm_pin.study import _front_objectives, hypervolume, make_backend, new_state, run_generations

ROOT = Path(__file__).resolve().parent.parent


def _run(config: StudyConfig, backend, tmp: Path) -> np.ndarray:
    state = new_state(config)
    run_generations(state, config, backend, tmp)
    return _front_objectives(state.algorithm)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--factor", type=int, default=5, help="length of the reference runs / the config's")
    parser.add_argument("--workers", type=int, default=0, help="0 = all cores")
    args = parser.parse_args()
    base = StudyConfig.from_file(args.config)
    base = dataclasses.replace(base, parallel=ParallelSettings(workers=args.workers))
    backend = make_backend(base.evaluation, base.template, base.parallel)
    gens = base.algorithm.generations
    short_hv, long_fronts, short_fronts = [], [], []
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for seed in range(1, args.seeds + 1):
                cfg = dataclasses.replace(base, seed=seed)
                F = _run(cfg, backend, Path(tmp))
                short_fronts.append(F)
                short_hv.append(hypervolume(F, base.hv_reference))
                long_cfg = dataclasses.replace(
                    cfg, algorithm=dataclasses.replace(cfg.algorithm, generations=gens * args.factor)
                )
                long_fronts.append(_run(long_cfg, backend, Path(tmp)))
                print(
                    f"seed {seed}: HV {short_hv[-1]:.5f} ({len(F)} designs, {gens} generations); long run HV "
                    f"{hypervolume(long_fronts[-1], base.hv_reference):.5f} ({time.perf_counter() - t0:.0f} s)",
                    flush=True,
                )
    finally:
        backend.close()
    union = np.concatenate(long_fronts)
    ref_front = union[non_dominated(union)]
    hv_ref = hypervolume(ref_front, base.hv_reference)
    ratios = [h / hv_ref for h in short_hv]
    print()
    print(
        f"reference front: {len(ref_front)} designs from {args.seeds} runs of {base.algorithm.population} x "
        f"{gens * args.factor}; HV {hv_ref:.5f} (reference point {list(base.hv_reference)})"
    )
    print(
        f"paper settings ({base.algorithm.population} x {gens}): HV mean {statistics.mean(short_hv):.5f}, "
        f"min {min(short_hv):.5f}, max {max(short_hv):.5f}"
    )
    print(
        f"ratio to the reference: mean {100 * statistics.mean(ratios):.2f} %, min {100 * min(ratios):.2f} %, "
        f"max {100 * max(ratios):.2f} %, std {100 * statistics.pstdev(ratios):.2f} % (target >= 98 %)"
    )
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
