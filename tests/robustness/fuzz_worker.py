"""``python -m tests.robustness.fuzz_worker``: runs ``ssgi`` command lines in one process, for
the fuzzer (:mod:`tests.robustness.fuzz`), through the CLI's own crash boundary
(:func:`ssgi.common.run_guarded`, exactly what ``ssgi.main`` runs) without paying the
interpreter's and Mitsuba's start-up per case.

Protocol: one JSON request per line on stdin, ``{"argv": [...], "env": {...}, "cwd": DIR}``;
one JSON answer per line on the file descriptor given as the first argument,
``{"code": N, "stdout": ..., "stderr": ...}``. stdout and stderr are captured at the file
descriptor level, so what native libraries (Mitsuba, Dr.Jit, OpenImageIO, Mesa) print is
captured too and judged like the CLI's own lines.
"""
from __future__ import annotations

import json
import os
import sys
import tempfile


def _capture_run(argv: list[str], env: dict, cwd: str) -> dict:
    from ssgi import cli
    from ssgi.common import run_guarded

    saved_env = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    old_cwd = os.getcwd()
    os.chdir(cwd)
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        try:
            code = run_guarded(cli, argv)
        except BaseException as exc:  # noqa: BLE001 - escaping the boundary is the finding
            import traceback

            traceback.print_exc()
            code = f"escaped the crash boundary: {type(exc).__name__}"
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            os.chdir(old_cwd)
            for k, v in saved_env.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        out.seek(0)
        err.seek(0)
        return {"code": code, "stdout": out.read().decode("utf-8", "replace"),
                "stderr": err.read().decode("utf-8", "replace")}


def main() -> None:
    answers = os.fdopen(int(sys.argv[1]), "w", buffering=1)
    os.environ.pop("PYTEST_CURRENT_TEST", None)  # judged as a user's run, not a test's
    for line in sys.stdin:
        request = json.loads(line)
        answer = _capture_run(request["argv"], request.get("env", {}), request["cwd"])
        answers.write(json.dumps(answer) + "\n")


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # as ssgi.main: skip nanobind's shutdown noise
