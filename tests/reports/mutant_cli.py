"""``python -m tests.reports.mutant_cli MUTATION ssgi-args...``: the real ``ssgi`` CLI with one
fault of :mod:`tests.reports.mutations` installed. Exits 3 when the fault never took effect
(its shader was never compiled), so a run that tested nothing cannot pass for a caught fault."""
from __future__ import annotations

import os
import sys

from tests.reports.mutations import apply

NOT_APPLIED = 3


def main() -> None:
    name, args = sys.argv[1], sys.argv[2:]
    applied = apply(name)
    from ssgi import cli
    from ssgi.common import run_guarded

    code = run_guarded(cli, args)
    sys.stdout.flush()
    if not applied["count"]:
        print(f"mutant: {name} never took effect", file=sys.stderr)
        code = NOT_APPLIED
    sys.stderr.flush()
    os._exit(code)  # as ssgi.main: skip nanobind's shutdown noise


if __name__ == "__main__":
    main()
