"""Executors: in-process serial (the default) and Dask distributed.

``open_executor(scheduler, workers)`` is what the CLI's ``--scheduler ADDRESS`` and
``--workers N`` open: neither gives :class:`SerialExecutor`; ``--scheduler`` connects a
``distributed.Client`` to an existing cluster (an address such as ``tcp://127.0.0.1:8786`` or
a scheduler file written by ``dask scheduler --scheduler-file``); ``--workers N`` starts an
embedded ``LocalCluster`` on 127.0.0.1 of N worker *processes* with one task thread each (one
Mitsuba render per process) and ``cores // N`` Dr.Jit threads each, so N x threads <= cores.
"""
from __future__ import annotations

import json
import logging
import os
import socket
import threading
import warnings
from contextlib import contextmanager
from pathlib import Path

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS, InputError

from .units import THREADS_ENV, ReferenceTask, cores, host_of, run_reference_task

#: Retries of a task that *raised* (a lost worker's tasks are rescheduled by the scheduler on
#: its own, up to ``distributed.scheduler.allowed-failures`` times).
RETRIES = 2
CONNECT_TIMEOUT_S = 10.0
#: How long a scheduler that accepted the connection has to answer as Dask (the handshake).
ANSWER_TIMEOUT_S = CONNECT_TIMEOUT_S + 5.0
#: How long a cluster may have no worker at all before the run gives up.
NO_WORKER_TIMEOUT_S = 60.0
MAX_WORKERS = 256
#: Run by each embedded worker as it starts: it ignores SIGINT (see the module).
WORKER_PRELOAD = "groundtruth.tasks.worker_preload"


class SerialExecutor:
    """In-process and lazy: each ``get_reference`` renders its own miss (under the key's lock)."""

    distributed = False
    description = "serial (in-process)"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class DaskExecutor:
    """Reference tasks on a ``distributed.Client``; the client keeps the cache."""

    distributed = True

    def __init__(self, client, *, retries: int = RETRIES, description: str = "dask",
                 overlap: bool | None = None):
        self.client, self.retries, self.description = client, retries, description
        self._handlers = []
        #: May client steps (which time the GL renderer) run while references render? Not
        #: when a worker shares this machine: its renders would be in the timings.
        self.overlap = (not any(_is_local(host_of(a)) for a in self.workers())
                        if overlap is None else overlap)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for topic in self._handlers:
            try:
                self.client.unsubscribe_topic(topic)
            except Exception:  # noqa: BLE001 - the cluster may be gone already
                pass
        return False

    def workers(self) -> dict:
        return self.client.scheduler_info(n_workers=-1)["workers"]

    def renders_by_host(self) -> dict[str, int]:
        """Worker processes per host, each rendering one reference at a time however many
        task threads it has (:data:`units._RENDER_LOCK`): each sizes Dr.Jit's pool from it."""
        busy: dict[str, int] = {}
        for address in self.workers():
            host = host_of(address)
            busy[host] = busy.get(host, 0) + 1
        return busy

    def submit(self, tasks: list[ReferenceTask]) -> dict:
        """Future -> task, longest first (Dask runs higher ``priority`` first)."""
        import uuid

        hosts = self.renders_by_host()
        futures = {}
        for task in sorted(tasks, key=lambda t: -t.cost):
            name = f"ssgi-ref-{task.scene.name}-{task.settings.component}-{task.key[:12]}-" \
                   f"{uuid.uuid4().hex[:6]}"
            fut = self.client.submit(run_reference_task, task, hosts, key=name, pure=False,
                                     retries=self.retries, priority=task.cost)
            futures[fut] = task
        return futures

    def wait(self, futures, timeout: float) -> list:
        """The futures done within ``timeout`` seconds (possibly none)."""
        from distributed import wait

        done = [f for f in futures if f.done()]
        if done or not futures or timeout <= 0:
            return done
        try:
            wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            pass
        return [f for f in futures if f.done()]

    def subscribe(self, topic: str, handler) -> None:
        self.client.subscribe_topic(topic, handler)
        self._handlers.append(topic)


def _is_local(host: str) -> bool:
    import socket

    if host.startswith("127.") or host in ("::1", "localhost"):
        return True
    try:
        return host in {socket.gethostbyname(socket.gethostname()), socket.getfqdn()}
    except OSError:
        return False


def _quiet_dask_logs() -> None:
    if not os.environ.get("SSGI_DASK_LOGS"):
        for name in ("distributed", "distributed.client", "distributed.scheduler",
                     "distributed.worker", "distributed.nanny", "distributed.core",
                     "distributed.batched", "distributed.comm", "tornado"):
            logging.getLogger(name).setLevel(logging.CRITICAL)


def _check_scheduler_file(path: Path) -> None:
    """A scheduler file is the JSON object ``dask scheduler --scheduler-file`` writes, with its
    ``address``: anything else is refused here (Dask would fail on it with an assertion)."""
    rule = "a Dask scheduler file is a JSON object with an 'address' string"
    try:
        info = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--scheduler {path}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"--scheduler {path}: not JSON ({exc.msg} at line {exc.lineno}); "
                         f"{rule}") from None
    except RecursionError:
        raise InputError(f"--scheduler {path}: {TOO_DEEP}; {rule}") from None
    except ValueError:  # an integer of more digits than Python converts
        raise InputError(f"--scheduler {path}: {TOO_MANY_DIGITS}; {rule}") from None
    if not isinstance(info, dict) or not isinstance(info.get("address"), str):
        raise InputError(f"--scheduler {path}: {rule}; got {json.dumps(info)[:60]}")


def _address(text: str) -> dict:
    """``Client`` arguments for ``--scheduler``: a scheduler file or an address."""
    text = text.strip()
    if not text:
        raise InputError("--scheduler takes an address like tcp://127.0.0.1:8786 or a scheduler "
                         "file; got ''")
    path = Path(text)
    if path.is_file():
        _check_scheduler_file(path)
        return {"scheduler_file": text}
    if "://" not in text and ("/" in text or path.is_dir() or path.is_symlink()):
        # a path, not HOST:PORT: say what is there rather than read it as an address
        what = ("a folder" if path.is_dir() else "a dangling link" if path.is_symlink()
                else "not a file" if path.exists() else "no such file")
        raise InputError(f"--scheduler {text}: {what}; it takes a scheduler file (written by "
                         "`dask scheduler --scheduler-file FILE`) or an address like "
                         "tcp://127.0.0.1:8786")
    given, address = text, text if "://" in text else f"tcp://{text}"
    host_port = address.split("://", 1)[1]
    host, _, port = host_port.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(f"--scheduler takes HOST:PORT, a tcp:// address or a scheduler file; "
                         f"got {given!r}")
    return {"address": address}


def _refused(address: str) -> str | None:
    """Why no TCP connection to ``address`` (tcp:// or tls://) can be made, or None when one
    can. Said at once for a port that refuses, where Dask's ``Client`` would retry it until
    its timeout (10 s for a typo'd port); a host that does not answer has had that timeout
    here already, so the Client is not given a second one."""
    scheme, _, rest = address.partition("://")
    if scheme not in ("tcp", "tls"):
        return None
    host, _, port = rest.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S):
            return None
    except ConnectionRefusedError:
        return "connection refused"
    except TimeoutError:
        return f"no answer in {CONNECT_TIMEOUT_S:g} s"
    except OSError as exc:  # an unknown host, no route
        return " ".join(str(exc.strerror or exc).split()) or type(exc).__name__


def _connect(distributed, scheduler: str, kwargs: dict):
    """``distributed.Client(**kwargs)``, given ANSWER_TIMEOUT_S to come up. Its own timeout
    covers the connection, not the handshake after it: a port that accepts connections and
    never answers (another service, a stalled proxy) kept it waiting without end, and one that
    answers something else than Dask's protocol made it read a length of exabytes and fail
    with a MemoryError (reported as out of memory, exit 3). Both are a wrong --scheduler."""
    box: dict = {}

    def connect():
        try:
            box["client"] = distributed.Client(timeout=CONNECT_TIMEOUT_S, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - judged below, in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=connect, name="ssgi-dask-connect", daemon=True)
    thread.start()
    thread.join(ANSWER_TIMEOUT_S)
    if thread.is_alive():  # left behind: the process ends with this error
        raise InputError(f"cannot reach the Dask scheduler at {scheduler} (it accepted the "
                         f"connection but gave no Dask answer in {ANSWER_TIMEOUT_S:g} s)")
    exc = box.get("error")
    if isinstance(exc, MemoryError):
        raise InputError(f"cannot reach the Dask scheduler at {scheduler} (its answer is not "
                         "Dask's protocol)") from None
    if isinstance(exc, (OSError, TimeoutError, ValueError)):
        raise InputError(f"cannot reach the Dask scheduler at {scheduler} "
                         f"({' '.join(str(exc).split()) or type(exc).__name__})") from None
    scheme = kwargs.get("address", "").partition("://")[0]
    if isinstance(exc, (TypeError, ImportError)) and scheme not in ("", "tcp", "tls"):
        # ucx:// without ucx-py: an abstract connector (on tcp or tls, a TypeError is a bug)
        raise InputError(f"cannot reach the Dask scheduler at {scheduler}: this Dask cannot "
                         f"connect over {scheme} ({' '.join(str(exc).split())[:120]}); use a "
                         "tcp:// or tls:// address") from None
    if exc is not None:
        raise exc
    return box["client"]


@contextmanager
def open_executor(scheduler: str | None = None, workers: int | None = None):
    """The executor for ``--scheduler`` / ``--workers`` (neither: serial)."""
    if scheduler is not None and workers is not None:
        raise InputError("--scheduler and --workers exclude each other: --scheduler uses an "
                         "existing cluster, --workers starts one here")
    if scheduler is None and workers is None:
        yield SerialExecutor()
        return
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= MAX_WORKERS):
        raise InputError(f"--workers must be a whole number in 1..{MAX_WORKERS}; got {workers!r}")
    try:
        import distributed
    except ImportError:
        raise InputError("--scheduler/--workers need the 'distributed' package "
                         "(pip install distributed)") from None
    _quiet_dask_logs()
    if workers is not None:
        n_cores = cores()
        threads = max(1, n_cores // workers)
        if workers > n_cores:
            warnings.warn(f"--workers {workers} on {n_cores} cores: the renders oversubscribe "
                          "the cores", RuntimeWarning, stacklevel=3)
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            # the scheduler serves HTTP even without a dashboard: on a free port, or a second
            # run warned of port 8787 in use (and of the socket it left unclosed)
            scheduler_port=0, dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL,
            env={THREADS_ENV: str(threads)}, preload=[WORKER_PRELOAD])
        try:
            with distributed.Client(cluster, timeout=CONNECT_TIMEOUT_S) as client:
                with DaskExecutor(client, description=f"LocalCluster of {workers} worker "
                                  f"processes x {threads} Dr.Jit threads", overlap=False) as ex:
                    yield ex
        finally:
            cluster.close()
        return
    kwargs = _address(scheduler)
    refused = _refused(kwargs["address"]) if "address" in kwargs else None
    if refused:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler} ({refused})")
    client = _connect(distributed, scheduler, kwargs)
    try:
        n = len(client.scheduler_info(n_workers=-1)["workers"])
        with DaskExecutor(client, description=f"scheduler {client.scheduler.address} "
                          f"({n} workers)") as ex:
            yield ex
    finally:
        client.close()
