"""Wall time of the paper's study (studies/wu2014-optimization.toml: 40 x 130, solves, polish) here.

    .venv/bin/python benchmarks/bench_study.py [--workers N] [--generations G] [--scheduler ADDR]

Runs ``spm-pin study run`` into a temporary folder and prints the wall time (whole command, including
the results and pictures), the generations' time from summary.json, and the largest resident memory of this
process and of each worker process (sampled every 0.2 s with psutil).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import threading
import time
from pathlib import Path

import psutil

from spm_pin import cli

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "studies" / "wu2014-optimization.toml"))
    parser.add_argument("--workers", type=int, help="default: the config's (all cores)")
    parser.add_argument("--generations", type=int)
    parser.add_argument("--scheduler")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        argv = ["study", "run", args.config, "--out", str(out), "--quiet"]
        if args.workers is not None:
            argv += ["--workers", str(args.workers)]
        if args.generations is not None:
            argv += ["--generations", str(args.generations)]
        if args.scheduler:
            argv += ["--scheduler", args.scheduler]
        peak: dict[int, int] = {}
        done = threading.Event()

        def sample() -> None:
            me = psutil.Process()
            while not done.wait(0.2):
                for p in [me, *me.children(recursive=True)]:
                    try:
                        peak[p.pid] = max(peak.get(p.pid, 0), p.memory_info().rss)
                    except psutil.Error:
                        pass

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        t = time.perf_counter()
        rc = cli.main(argv)
        wall = time.perf_counter() - t
        done.set()
        sampler.join()
        summary = json.loads((out / "summary.json").read_text())
    print(
        f"exit {rc}; wall time {wall:.1f} s (generations {summary['wall_time_s']:.1f} s) for "
        f"{summary['evaluations']} evaluations on {summary['backend']}; final hypervolume "
        f"{summary['final_hypervolume']:.4f}; {summary['pareto_size']} Pareto designs"
    )
    main_pid = psutil.Process().pid
    workers = sorted((v for k, v in peak.items() if k != main_pid), reverse=True)
    print(
        f"peak resident memory: study process {peak.get(main_pid, 0) / 2**20:.0f} MB; the {len(workers)} child "
        f"processes (workers, forkserver, Chromium) {', '.join(f'{v / 2**20:.0f}' for v in workers)} MB"
    )


if __name__ == "__main__":
    main()
