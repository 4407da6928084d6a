"""Benchmarks of the dynamics: median wall time [ms] (time.perf_counter) of

- closed-loop inverse dynamics along a 1,000-sample Eq. 30 trajectory (target <= 2 ms), with and without
  building the trajectory (IK, rates), with ``rneaInParallel``'s default threads (2 from 500 samples on a
  2-core machine) and with one (on one core, ``taskset -c 1``, two threads only take turns);
- building / updating the Pinocchio model for a new design (target < 5 ms), and the URDF path;
- ``trajectory_torques`` for both Eq. 30 trajectories x 200 samples (the optimizer's g7);
- the evaluation's torque kernel (``spm_pin.dynamics.kernel.TorqueKernel``: Eq. 18 contracted without forming
  G, one ``rneaInParallel`` call) on the same 1,000-sample trajectory, where the mirror symmetry of Eq. 30
  leaves 500 samples to compute, and on 2,000 samples (1,000 computed), from the samples' inverse kinematics.

Run: ``.venv/bin/python benchmarks/bench_dynamics.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
from collections.abc import Callable

from spm_pin.design import Design
from spm_pin.dynamics import eq30_trajectory, inverse_dynamics, trajectory_torques
from spm_pin.dynamics.kernel import TorqueKernel
from spm_pin.kinematics.ik import inverse_kinematics
from spm_pin.model import SpmModel


def median_ms(fn: Callable[[], object], repeat: int, warmup: int = 2) -> tuple[float, float]:
    """Median and minimum wall time of ``fn()`` in milliseconds."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def main() -> None:
    """Print the benchmark table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    rep = args.repeat
    id1 = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)
    other = Design.from_degrees(51.0, 95.0, 89.0, 0.010, 0.15)
    spm = SpmModel.build(id1)
    traj = eq30_trajectory(id1, 1, 1000)
    rows = [
        (
            "inverse dynamics, 1000 samples (trajectory given)",
            median_ms(lambda: inverse_dynamics(spm, traj, (5, 5, 5)), rep),
            "<= 2",
        ),
        (
            "the same, rneaInParallel on one thread",
            median_ms(lambda: inverse_dynamics(spm, traj, (5, 5, 5), num_threads=1), rep),
            "<= 2",
        ),
        (
            "trajectory + inverse dynamics, 1000 samples",
            median_ms(lambda: inverse_dynamics(spm, eq30_trajectory(id1, 1, 1000), (5, 5, 5)), rep),
            "<= 2",
        ),
    ]
    for n_samples in (1000, 2000):
        kernel = TorqueKernel((1,), n_samples)
        ik = inverse_kinematics(id1, kernel.Q)
        rows.append(
            (
                f"torque kernel, {n_samples} samples ({len(kernel)} computed), from their IK",
                median_ms(lambda kernel=kernel, ik=ik: kernel.peaks(id1, ik, (5, 5, 5)), rep),
                "<= 2" if len(kernel) == 1000 else "-",
            )
        )
    flip = [id1, other]

    def update() -> None:
        flip.reverse()
        spm.update(flip[0])

    rows.append(("model update in place for a new design", median_ms(update, rep), "< 5"))
    rows.append(("model build (programmatic)", median_ms(lambda: SpmModel.build(other), rep), "< 5"))
    if importlib.util.find_spec("spm_pin.urdf") is not None:
        rows.append(
            (
                "model build from URDF (xacro + buildModelFromXML)",
                median_ms(lambda: SpmModel.from_urdf(other), max(5, rep // 3)),
                "-",
            )
        )
    rows.append(
        (
            "trajectory_torques, both Eq. 30 trajectories x 200 samples",
            median_ms(lambda: (trajectory_torques(id1, 1), trajectory_torques(id1, 2)), rep),
            "few ms",
        )
    )
    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{width}}  median [ms]  min [ms]  target [ms]")
    for name, (med, low), target in rows:
        print(f"{name:<{width}}  {med:11.3f}  {low:8.3f}  {target}")


if __name__ == "__main__":
    main()
