"""--scheduler / --workers bad input: exit 2, one line, no traceback, nothing started."""
from __future__ import annotations

import socket
import threading

import pytest

from tests.helpers import assert_bad_input, run_ssgi


def test_scheduler_and_workers_exclude_each_other(tmp_path):
    r = run_ssgi("report", "cornell", "--res", "16", "--out", str(tmp_path / "o"),
                 "--scheduler", "tcp://127.0.0.1:8786", "--workers", "2",
                 env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert_bad_input(r, "--scheduler and --workers exclude each other")


def test_workers_must_be_positive(tmp_path):
    r = run_ssgi("reference", "cornell", "--res", "16", "--workers", "0",
                 env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert_bad_input(r, "--workers must be a whole number in 1..")


def test_malformed_scheduler_address(tmp_path):
    r = run_ssgi("sweep", "cornell", "--method", "ssao", "--param", "samples=4", "--res", "16",
                 "--scheduler", "127.0.0.1:notaport", env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert_bad_input(r, "--scheduler takes HOST:PORT", "notaport")


def test_a_transport_this_dask_lacks_is_bad_input(tmp_path):
    """ucx:// without ucx-py: Dask's connector is an abstract class (a TypeError, exit 70)."""
    r = run_ssgi("reference", "cornell", "--res", "8", "--spp", "8",
                 "--scheduler", "ucx://127.0.0.1:1", env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert_bad_input(r, "cannot reach the Dask scheduler at ucx://127.0.0.1:1",
                     "this Dask cannot connect over ucx")


@pytest.mark.parametrize("kind", ["folder", "missing", "dangling"])
def test_a_scheduler_path_that_is_no_file_says_what_is_there(tmp_path, kind):
    """A path was read as HOST:PORT and echoed as 'tcp:///...', a thing the user never typed."""
    target = {"folder": tmp_path, "missing": tmp_path / "none.json",
              "dangling": tmp_path / "link.json"}[kind]
    if kind == "dangling":
        target.symlink_to(tmp_path / "gone.json")
    r = run_ssgi("reference", "cornell", "--res", "8", "--spp", "8", "--scheduler", str(target),
                 env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    what = {"folder": "a folder", "missing": "no such file", "dangling": "a dangling link"}[kind]
    assert_bad_input(r, f"--scheduler {target}: {what}", "scheduler file")
    assert "tcp:///" not in r.stderr


def test_unreachable_scheduler_is_bad_input(tmp_path):
    with socket.socket() as s:  # a loopback port that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = run_ssgi("reference", "cornell", "--res", "16", "--component", "direct",
                 "--scheduler", f"127.0.0.1:{port}", env={"SSGI_CACHE_DIR": str(tmp_path / "c")},
                 timeout=120)
    assert_bad_input(r, "cannot reach the Dask scheduler", str(port), "connection refused")


def test_a_scheduler_host_that_does_not_resolve_is_bad_input(tmp_path):
    """``.invalid`` never resolves (RFC 6761): the name lookup's own reason, exit 2."""
    r = run_ssgi("reference", "cornell", "--res", "16", "--component", "direct",
                 "--scheduler", "no-such-host.invalid:8786",
                 env={"SSGI_CACHE_DIR": str(tmp_path / "c")}, timeout=120)
    assert_bad_input(r, "cannot reach the Dask scheduler at no-such-host.invalid:8786")


@pytest.mark.parametrize("content, fragment", [
    ("", "not JSON"),
    ("[1]", "got [1]"),
    ('{"address": 5}', 'got {"address": 5}'),
    ("{}", "got {}"),
])
def test_a_scheduler_file_without_an_address_is_bad_input(tmp_path, content, fragment):
    """Dask's own reading of such a file ends in an AssertionError or a TypeError."""
    f = tmp_path / "scheduler.json"
    f.write_text(content)
    r = run_ssgi("sweep", "cornell", "--method", "ssao", "--param", "samples=4", "--res", "8",
                 "--no-mitsuba", "--scheduler", str(f), env={"SSGI_CACHE_DIR": str(tmp_path / "c")})
    assert_bad_input(r, f"--scheduler {f}", "a JSON object with an 'address' string", fragment)


def _serve(listener: socket.socket, answer: bytes | None, stop: threading.Event) -> None:
    """Accept connections; send ``answer`` on each (None: never a byte)."""
    held = []
    listener.settimeout(0.2)
    while not stop.is_set():
        try:
            conn, _ = listener.accept()
        except OSError:
            continue
        held.append(conn)
        if answer is not None:
            try:
                conn.sendall(answer)
            except OSError:
                pass
    for c in held:
        c.close()


def test_a_port_that_is_not_a_dask_scheduler_is_bad_input(tmp_path):
    """A port that accepts the connection and then says nothing held Dask's Client without end
    (its timeout covers the connection only); one that answers something else (an HTTP server)
    made it read a message length of exabytes, reported as out of memory (exit 3). Both are a
    wrong --scheduler: exit 2 in one line, the silent one's naming the ANSWER_TIMEOUT_S it
    waited (a hang fails at the subprocess's own timeout). Run side by side."""
    from concurrent.futures import ThreadPoolExecutor

    from groundtruth.tasks.executors import ANSWER_TIMEOUT_S

    stop = threading.Event()
    servers = {}
    for name, answer in (("silent", None), ("garbage", b"HTTP/1.1 200 OK\r\n\r\n" + b"\xff" * 999)):
        listener = socket.socket()
        listener.bind(("127.0.0.1", 0))
        listener.listen(4)
        servers[name] = listener
        threading.Thread(target=_serve, args=(listener, answer, stop), daemon=True).start()

    def run(name):
        port = servers[name].getsockname()[1]
        return run_ssgi("reference", "ao-corner", "--res", "8", "--component", "ao", "--spp", "8",
                        "--scheduler", f"127.0.0.1:{port}", timeout=ANSWER_TIMEOUT_S + 60,
                        env={"SSGI_CACHE_DIR": str(tmp_path / name)})

    try:
        with ThreadPoolExecutor(2) as pool:
            silent, garbage = pool.map(run, ("silent", "garbage"))
    finally:
        stop.set()
        for listener in servers.values():
            listener.close()
    assert_bad_input(silent, "cannot reach the Dask scheduler",
                     f"gave no Dask answer in {ANSWER_TIMEOUT_S:g} s")
    assert_bad_input(garbage, "cannot reach the Dask scheduler", "not Dask's protocol")


@pytest.mark.parametrize("name, value, says", [
    ("SSGI_TASK_STALL_S", "abc", "$SSGI_TASK_STALL_S must be a positive finite number of "
                                 "seconds; got 'abc'"),
    # -5 had ended the run at once as a stalled task (exit 1); NaN turned the watchdog off
    ("SSGI_TASK_STALL_S", "-5", "got '-5'"),
    ("SSGI_TASK_STALL_S", "nan", "got 'nan'"),
])
def test_a_malformed_cluster_environment_variable_is_bad_input(tmp_path, name, value, says):
    """Read before any task is sent; 'abc' had been an internal error at import in every
    command that loads the task pipeline."""
    r = run_ssgi("reference", "ao-corner", "--component", "ao", "--res", "8", "--spp", "4",
                 "--workers", "1", env={"SSGI_CACHE_DIR": str(tmp_path / "c"), name: value})
    assert_bad_input(r, says)
    assert not (tmp_path / "c" / "references").exists() or not any(
        (tmp_path / "c" / "references").glob("*.exr"))


@pytest.mark.parametrize("value", ["two", "0", "-1", "1.5", "\u00b2"])
def test_a_workers_malformed_thread_count_is_bad_input(monkeypatch, value):
    """What a worker reads from its own environment (a remote one's is not the client's; a
    LocalCluster sets it): a word had been a ValueError inside the render, 0 silently 1, and
    "\u00b2" passes str.isdigit but not int()."""
    from groundtruth.tasks import units
    from scenes.errors import InputError

    monkeypatch.setenv(units.THREADS_ENV, value)
    with pytest.raises(InputError, match=r"\$SSGI_DRJIT_THREADS must be a whole number of "
                                         r"threads >= 1; got"):
        units.drjit_threads_env()
    monkeypatch.setenv(units.THREADS_ENV, "3")
    assert units.drjit_threads_env() == 3 == units.thread_limit(None, None)
