"""--scheduler / --workers bad input: exit 2, one line, no traceback, nothing started."""
from __future__ import annotations

import socket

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
