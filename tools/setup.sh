#!/usr/bin/env bash
# One set-up step for `make report` and `make test` on a fresh machine: system libraries,
# a virtual environment, an editable install. Fast (well under 5 s) when all is in place.
set -euo pipefail
cd "$(dirname "$0")/.."

DEB_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libllvm19)
# The test suite also opens the HTML report in a real headless browser.
[ "${1:-}" = "test" ] && DEB_PACKAGES+=(chromium)
PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3

missing=()
for pkg in "${DEB_PACKAGES[@]}"; do
    status=$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)
    [ "$status" = "installed" ] || missing+=("$pkg")
done
if ((${#missing[@]})); then
    if [ "$(id -u)" = "0" ]; then
        echo "setup: installing Debian packages: ${missing[*]}" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    else
        echo "setup: missing Debian packages: ${missing[*]}; run as root:" >&2
        echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
        exit 2
    fi
fi

if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv with $PYTHON" >&2
    "$PYTHON" -m venv .venv
fi
# Reinstall when the dependency list changed since the last install, or the venv lost it.
STAMP=.venv/.setup-stamp
if [ ! -f "$STAMP" ] || [ pyproject.toml -nt "$STAMP" ] || [ ! -x .venv/bin/ssgi ]; then
    echo "setup: installing ssgi-validate (editable) and its dependencies" >&2
    .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip
    .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]'
    touch "$STAMP"
fi
# The project's modules byte-compiled, for every process the commands and tests start: where
# PYTHONDONTWRITEBYTECODE is set (as on the development and CI machines) Python never writes
# them itself, and each `ssgi` process compiled some 100 modules again (1.8-2.8 s -> 1.4-1.5 s
# for `ssgi compare ao-corner --method ssao --res 8`). Files already compiled are skipped
# (0.4 s); a module edited since is compiled in memory as before (Python's own timestamp check:
# source mtime and size). Only a speed-up: a file that does not compile (an edit in progress)
# is named, and reported again where it is imported, but never stops the set-up.
if ! compiled=$(.venv/bin/python -m compileall -q -j 0 renderer groundtruth metrics scenes reports \
        ssgi tests 2>&1); then
    echo "setup: warning: some modules did not byte-compile (each import compiles them):" >&2
    printf '%s\n' "$compiled" | grep -E '^\*\*\*|Error' | head -5 >&2 || true
fi
