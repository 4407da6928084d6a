"""The paper's study against the study before the speed work (commit b5b564b), back to back on this machine.

    .venv/bin/python benchmarks/study_against_before.py [--pairs 3] [--before b5b564b] [--reference-s 35]

Issue 13 measured the study before the speed work at 35 s of generations on its machine; this machine's
speed varies by up to 2 times within minutes, so the shipped study is timed against that one in alternated
pairs (before, shipped, before, shipped, ...), each the whole ``spm-pin study run
studies/wu2014-optimization.toml`` of its own checkout in a temporary folder, with the config's workers (all
cores), pictures included; in each pair the study before runs first. ``--before`` is checked out with ``git
worktree`` (this repository's history is needed) into a temporary folder and run with this venv. Prints, per
pair, the search's time (``summary.json``: generations, local solves and polish) and the whole command's, the
ratio shipped / before, and three estimates of the shipped search's time on issue 13's machine
(``--reference-s`` times the median of the pairs' ratios, the ratio of the sums, the ratio of the fastest
runs).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDY = "studies/wu2014-optimization.toml"


def run_study(tree: Path, out: Path) -> tuple[float, float]:
    """(search time from summary.json, whole command's wall time) [s] of the study of checkout ``tree``."""
    code = f"import sys; from spm_pin import cli; sys.exit(cli.main(['study', 'run', {STUDY!r}, '--out', {str(out)!r}, '--quiet']))"
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    return float(json.loads((out / "summary.json").read_text())["wall_time_s"]), wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--before", default="b5b564b", help="the commit before the speed work")
    parser.add_argument("--reference-s", type=float, default=35.0, help="its study's time on issue 13's machine")
    args = parser.parse_args()
    if args.pairs < 1:
        parser.error("--pairs must be >= 1")
    found = subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{args.before}^{{commit}}"], check=False)
    if found.returncode != 0:
        parser.error(f"--before {args.before}: no such commit here (a shallow clone? git fetch --unshallow)")
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # a kill cleans up like Ctrl-C
    with tempfile.TemporaryDirectory() as tmp:
        before = Path(tmp) / "before"
        try:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(before), args.before], check=True
            )
            rows = []
            for k in range(args.pairs):
                b = run_study(before, Path(tmp) / f"before-{k}")
                s = run_study(ROOT, Path(tmp) / f"shipped-{k}")
                rows.append((b, s))
                print(
                    f"pair {k + 1}: before {b[0]:.1f} s of search ({b[1]:.1f} s in all), shipped {s[0]:.1f} s "
                    f"({s[1]:.1f} s in all): ratio {s[0] / b[0]:.2f}",
                    flush=True,
                )
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(before)], check=False)
            subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], check=False)
    ratios = [s[0] / b[0] for b, s in rows]
    by_median = statistics.median(ratios)
    by_sums = sum(s[0] for _, s in rows) / sum(b[0] for b, _ in rows)
    by_fastest = min(s[0] for _, s in rows) / min(b[0] for b, _ in rows)
    ref = args.reference_s
    print(
        f"ratio median {by_median:.3f}, of the sums {by_sums:.3f}, of the fastest runs {by_fastest:.3f}: "
        f"on issue 13's machine about {ref * by_median:.1f}, {ref * by_sums:.1f}, {ref * by_fastest:.1f} s "
        f"(the study before the speed work: {ref:g} s there)"
    )


if __name__ == "__main__":
    main()
