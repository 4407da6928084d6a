"""Workers of a study: local workers die with their study however it ends (SIGKILL included); on Dask a
worker that dies mid-study costs only its tasks, which are run again, and the front is the same."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest
from test_study import NO_PICTURES, TINY, TINY_FEASIBLE

from spm_pin import cli


def _checkpoint_generation(out: Path) -> int:
    try:
        return int(json.loads((out / "checkpoint.json").read_text())["state"]["generation"])
    except (OSError, ValueError, KeyError):
        return -1


def _alive(procs: list[psutil.Process]) -> list[psutil.Process]:
    """The processes of ``procs`` still running (a zombie counts as dead)."""
    alive = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except psutil.NoSuchProcess:
            pass
    return alive


def _wait_until_gone(procs: list[psutil.Process], timeout: float) -> tuple[list[psutil.Process], float]:
    """Wait up to ``timeout`` s for ``procs`` to end: (those still alive, seconds waited)."""
    t0 = time.monotonic()
    while _alive(procs) and time.monotonic() - t0 < timeout:
        time.sleep(0.02)
    return _alive(procs), time.monotonic() - t0


def _kill_all(procs: list[psutil.Process]) -> None:
    for p in _alive(procs):  # (only if the test fails: the processes this test started, by their pid)
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_local_workers_die_with_their_study(tmp_path: Path, sig: signal.Signals) -> None:
    """A study on 2 local processes is killed (SIGKILL: no clean-up at all; SIGTERM: the clean stop) during
    its generations: within 5 s none of its processes is left (the workers, the forkserver that started
    them, multiprocessing's resource tracker)."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(
        TINY.replace("generations = 3", "generations = 2000").replace("workers = 1", "workers = 2") + NO_PICTURES
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "spm_pin.cli", "study", "run", str(cfg), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    study = psutil.Process(proc.pid)
    descendants: list[psutil.Process] = []
    try:
        deadline = time.monotonic() + 60
        workers: list[psutil.Process] = []
        while time.monotonic() < deadline and proc.poll() is None:
            descendants = study.children(recursive=True)
            workers = [p for p in descendants if p.ppid() != proc.pid]  # started by the forkserver
            if _checkpoint_generation(out) >= 2 and len(workers) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read().decode()  # type: ignore[union-attr]
        assert len(workers) == 2 and len(descendants) >= 3, [p.cmdline()[-1][:80] for p in descendants]
        os.kill(proc.pid, sig)
        proc.wait(timeout=30)
        left, waited = _wait_until_gone(descendants, timeout=5.0)
        assert not left, f"still alive {waited:.1f} s after the study: {[p.pid for p in left]}"
        print(f"{sig.name}: {len(descendants)} processes gone {waited:.2f} s after the study")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        _kill_all(descendants)
        if proc.stderr is not None:
            proc.stderr.close()
    if sig == signal.SIGTERM:  # the clean stop: exit 130 and a resumable checkpoint
        assert proc.returncode == 130
    assert _checkpoint_generation(out) >= 2


def test_workers_exit_when_the_lifeline_closes() -> None:
    """The mechanism itself, in this process: closing the write end of the workers' lifeline (what the kernel
    does when the study process ends) makes every worker exit at once, even an idle one."""
    from spm_pin.config import StudyConfig
    from spm_pin.study import ProcessBackend

    config = StudyConfig.from_config(__import__("tomllib").loads(TINY), default_name="tiny")
    backend = ProcessBackend(config.evaluation, config.template, 2)
    try:
        xs = np.tile([60.0, 90.0, 80.0, 0.018, 0.145], (8, 1))
        assert len(backend.map(xs)) == 8
        pids = backend.worker_pids()
        assert len(pids) == 2
        workers = [psutil.Process(pid) for pid in pids]
        backend.lifeline.close()
        left, waited = _wait_until_gone(workers, timeout=5.0)
        assert not left, f"workers alive {waited:.1f} s after their lifeline closed"
    finally:
        _kill_all([psutil.Process(p) for p in backend.worker_pids() if psutil.pid_exists(p)])
        backend.close()


# ------------------------------------------------------------------------------------------------------ Dask
def _kill_plugin(marker: Path, after: int) -> Any:
    """A Dask worker plugin: the first worker to start its ``after``-th study task kills itself (SIGKILL) at
    that moment (``marker`` records its pid; a restarted worker does not do it again)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class KillOnce(WorkerPlugin):
        name = "spm-pin-test-kill-once"

        def __init__(self) -> None:
            self.started = 0

        def transition(self, key: Any, start: str, finish: str, **kwargs: Any) -> None:
            if finish != "executing" or "_dask_task" not in str(key):
                return
            self.started += 1
            if self.started != after:
                return
            try:
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os.kill(os.getpid(), signal.SIGKILL)

    return KillOnce()


def _cluster(**config: Any) -> Any:
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(config):
        return LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)


@pytest.mark.cluster
@pytest.mark.slow
def test_a_dask_worker_killed_mid_study_costs_only_its_tasks(tmp_path: Path) -> None:
    """A worker of a 2-worker LocalCluster kills itself as it starts a task of the study's third generation:
    its tasks are run again (on the other worker, or on the one its nanny restarts), the study completes, and
    its history and front are those of an undisturbed run, bit for bit."""
    from dask.distributed import Client

    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE.replace("generations = 3", "generations = 6") + NO_PICTURES)
    serial = tmp_path / "serial"
    assert cli.main(["study", "run", str(cfg), "--out", str(serial), "--quiet", "--workers", "1"]) == 0
    marker = tmp_path / "killed.pid"
    cluster = _cluster()
    try:
        with Client(cluster.scheduler_address) as client:
            client.register_plugin(_kill_plugin(marker, after=9))  # 8 tasks a generation over 2 workers
            out = tmp_path / "dask"
            args = ["study", "run", str(cfg), "--out", str(out), "--quiet", "--scheduler", cluster.scheduler_address]
            assert cli.main(args) == 0
            assert marker.is_file(), "no worker was killed"
            pid = int(marker.read_text())
            assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
            client.wait_for_workers(2, timeout=30)  # the nanny restarted it
    finally:
        cluster.close()
    for name in ("history.csv", "pareto.csv"):
        assert (out / name).read_bytes() == (serial / name).read_bytes(), name


@pytest.mark.cluster
@pytest.mark.slow
def test_a_dask_study_whose_tasks_cannot_complete_stops_with_a_resumable_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """With no failure allowed per task (``allowed-failures = 0``), the worker killed mid-task makes its task
    fail (KilledWorker): the study stops with a one-line error that says how to resume, its last checkpoint
    intact; resumed on a healthy cluster it ends as an undisturbed run."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE.replace("generations = 3", "generations = 5") + NO_PICTURES)
    serial = tmp_path / "serial"
    assert cli.main(["study", "run", str(cfg), "--out", str(serial), "--quiet", "--workers", "1"]) == 0
    from dask.distributed import Client

    out = tmp_path / "dask"
    cluster = _cluster(**{"distributed.scheduler.allowed-failures": 0})
    try:
        with Client(cluster.scheduler_address) as client:
            client.register_plugin(_kill_plugin(tmp_path / "killed.pid", after=9))
            capsys.readouterr()
            args = ["study", "run", str(cfg), "--out", str(out), "--quiet", "--scheduler", cluster.scheduler_address]
            assert cli.main(args) == 2
    finally:
        cluster.close()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "KilledWorker" in err and f"spm-pin study resume {out}" in err, err
    done = _checkpoint_generation(out)
    assert 1 <= done < 5
    cluster = _cluster()
    try:
        resume = ["study", "resume", str(out), "--quiet", "--scheduler", cluster.scheduler_address]
        assert cli.main(resume) == 0
    finally:
        cluster.close()
    for name in ("history.csv", "pareto.csv"):
        assert (out / name).read_bytes() == (serial / name).read_bytes(), name


@pytest.mark.cluster
@pytest.mark.slow
def test_a_dask_study_runs_its_local_solves_as_tasks_to_the_in_process_result(tmp_path: Path) -> None:
    """The rounds of local solves on a 2-worker LocalCluster (one task per solve, ``map_solves``) give the
    history and front of the in-process run, bit for bit."""
    cfg = tmp_path / "s.toml"
    text = TINY_FEASIBLE.replace("generations = 3", "generations = 4").replace(
        "solve_levels = 0", "solve_levels = 2\nsolve_evaluations = 10"
    )
    assert "solve_levels = 2" in text
    cfg.write_text(text + NO_PICTURES)
    serial = tmp_path / "serial"
    assert cli.main(["study", "run", str(cfg), "--out", str(serial), "--quiet", "--workers", "1"]) == 0
    assert json.loads((serial / "summary.json").read_text())["solve_evaluations"] > 0
    cluster = _cluster()
    try:
        out = tmp_path / "dask"
        args = ["study", "run", str(cfg), "--out", str(out), "--quiet", "--scheduler", cluster.scheduler_address]
        assert cli.main(args) == 0
    finally:
        cluster.close()
    for name in ("history.csv", "pareto.csv"):
        assert (out / name).read_bytes() == (serial / name).read_bytes(), name
