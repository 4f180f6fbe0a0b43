"""A real Dask cluster on 127.0.0.1 for the task-layer tests: ``dask scheduler`` and two
``dask worker`` processes started here, every wait bounded, always torn down (process groups,
SIGTERM then SIGKILL), even when a test fails."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import REPO

DASK = str(Path(sys.executable).with_name("dask"))
START_TIMEOUT_S = 90


def _spawn(args, log: Path, env: dict) -> subprocess.Popen:
    fh = open(log, "w")
    try:
        return subprocess.Popen([str(a) for a in args], stdout=fh, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, env=env, start_new_session=True)
    finally:
        fh.close()  # the child has its own descriptor


def _stop(proc: subprocess.Popen) -> None:
    for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
    try:  # a nanny's worker child lives in the same group; make sure it is gone too
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _wait_for(predicate, timeout: float, what: str, procs=()) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        for p in procs:
            if p.poll() is not None:
                raise RuntimeError(f"{what}: {p.args[:2]} exited with {p.returncode}")
        time.sleep(0.2)
    raise TimeoutError(f"{what} not ready after {timeout:.0f} s")


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """(scheduler file, folder with the logs, the workers' forbidden cache path)."""
    from distributed import Client

    folder = tmp_path_factory.mktemp("dask-cluster")
    sched_file = folder / "scheduler.json"
    # The workers get a cache location that cannot exist (below a plain file): any worker
    # that touched the cache would fail, which shows that they need no shared file system.
    blocker = folder / "not-a-folder"
    blocker.write_text("")
    env = {**os.environ, "SSGI_CACHE_DIR": str(blocker / "cache"),
           # the workers import this checkout's code and scenes, as the client does
           "PYTHONPATH": os.pathsep.join(filter(None, (str(REPO), os.environ.get("PYTHONPATH"))))}
    env.pop("PYTEST_CURRENT_TEST", None)
    procs = []
    try:
        procs.append(_spawn([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                             "--no-dashboard", "--scheduler-file", sched_file,
                             "--idle-timeout", "900"], folder / "scheduler.log", env))
        _wait_for(lambda: sched_file.exists() and sched_file.stat().st_size > 0,
                  START_TIMEOUT_S, "dask scheduler", procs)
        for i in range(2):
            procs.append(_spawn([DASK, "worker", "--scheduler-file", sched_file, "--nthreads",
                                 "1", "--nworkers", "1", "--host", "127.0.0.1",
                                 "--no-dashboard", "--local-directory", folder / f"w{i}",
                                 "--death-timeout", "60"], folder / f"worker{i}.log", env))
        with Client(scheduler_file=str(sched_file), timeout=30) as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT_S)
        yield sched_file, folder, blocker / "cache"
    finally:
        for p in reversed(procs):
            _stop(p)
