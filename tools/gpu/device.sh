#!/usr/bin/env bash
# On the device machine, in the repository's copy: install what this call carried, then measure.
#   bash tools/gpu/device.sh install          the wheels and packages under .gpu/ (either carry)
#   bash tools/gpu/device.sh check            what runs there: Python, GPU, EGL's renderer, Mitsuba
#   bash tools/gpu/device.sh bench            ssgi bench at 1920x1080 and 1024, cuda and llvm
#   bash tools/gpu/device.sh report           a cold ssgi report (every cache empty), timed
#   bash tools/gpu/device.sh gate             ssgi check on that report with the shipped bounds
#   bash tools/gpu/device.sh all              install, check, bench, report, gate
# Results go to $OUT (the device tool's folder that comes back, at most 8 files), else gpu-out/:
# stages.txt (one line per stage: "gpu: STAGE ok|FAILED (seconds)"), device.log (every stage's
# output), bench-gpu.json, report-gpu.json. A failed install or check stops "all" before the
# measurements, so no device minute goes on a bench that would run on the wrong renderer.
set -uo pipefail
shopt -s nullglob
cd "$(dirname "$0")/../.."

SITE=${SSGI_GPU_SITE:-/tmp/ssgi-site}
OUT=${OUT:-gpu-out}
PY=${PYTHON:-python3}
mkdir -p "$OUT"
export PYTHONPATH="$SITE:$PWD${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
export SSGI_CACHE_DIR=${SSGI_CACHE_DIR:-/tmp/ssgi-cache}
# NVIDIA's EGL vendor file, where the driver mount has one: glvnd then never picks another.
vendor=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
[ -f "$vendor" ] && export __EGL_VENDOR_LIBRARY_FILENAMES=$vendor

say() { echo "gpu: $*" | tee -a "$OUT/stages.txt"; }

install() {
    local debs=(.gpu/*/*.deb) wheels=(.gpu/*/*.whl)
    if ((${#debs[@]})); then
        for f in "${debs[@]}"; do dpkg -x "$f" / || return 1; done
        ldconfig
    fi
    if ((${#wheels[@]})); then
        "$PY" -m pip install -q --disable-pip-version-check --no-index --no-deps --no-compile \
            --no-cache-dir --upgrade --target "$SITE" "${wheels[@]}" || return 1
    fi
    echo "installed: ${#debs[@]} package(s), ${#wheels[@]} wheel(s) into $SITE"
}

check() {
    "$PY" - <<'PY'
import json, platform, shutil, subprocess, sys
missing = []
for name in ("numpy", "scipy", "skimage", "click", "rich", "jinja2", "matplotlib", "filelock",
             "platformdirs", "tomli_w", "moderngl", "glcontext", "OpenImageIO", "flip_evaluator",
             "drjit", "mitsuba"):
    try:
        __import__(name)
    except Exception as exc:  # noqa: BLE001 - report every missing piece at once
        missing.append(f"{name} ({type(exc).__name__}: {exc})")
if missing:
    sys.exit("missing: " + "; ".join(missing) + " (carry .gpu/a and .gpu/b: tools/gpu/README.md)")
from renderer.context import info
from scenes.mitsuba_variant import choose_variant
gl = info()
smi = shutil.which("nvidia-smi")
gpu = (subprocess.run([smi, "--query-gpu=name,driver_version,memory.total", "--format=csv,noheader"],
                      capture_output=True, text=True).stdout.strip() if smi else None)
facts = {"python": platform.python_version(), "gpu": gpu, "gl": gl, "mitsuba_variant": choose_variant()}
print(json.dumps(facts, indent=1))
if "NVIDIA" not in (gl.get("GL_VENDOR") or "") + (gl.get("GL_RENDERER") or ""):
    sys.exit(f"EGL gave {gl.get('GL_RENDERER')!r}, not NVIDIA's driver")
if facts["mitsuba_variant"] != "cuda_ad_rgb":
    sys.exit(f"Mitsuba chose {facts['mitsuba_variant']}, not cuda_ad_rgb")
PY
}

bench() {
    "$PY" -m ssgi bench --size 1920x1080 --size 1024 --variant cuda_ad_rgb \
        --variant llvm_ad_rgb --repeats 5 --out "$OUT/bench-gpu.json"
}

report() {
    rm -rf "$SSGI_CACHE_DIR" /tmp/ssgi-report
    local t0=$SECONDS
    "$PY" -m ssgi report --out /tmp/ssgi-report || return 1
    echo "cold report: $((SECONDS - t0)) s of wall time (its phases: report-gpu.json generated.phases)"
    cp /tmp/ssgi-report/report.json "$OUT/report-gpu.json"
}

gate() {
    # The shipped bounds were measured on llvmpipe: what fails here is what differs on NVIDIA.
    "$PY" -m ssgi check --report /tmp/ssgi-report/report.json
}

run_stage() {
    local stage=$1 t0=$SECONDS
    echo "== $stage" >> "$OUT/device.log"
    if "$stage" 2>&1 | tee -a "$OUT/device.log"; then
        say "$stage ok ($((SECONDS - t0)) s)"
    else
        say "$stage FAILED ($((SECONDS - t0)) s; device.log)"
        return 1
    fi
}

case "${1:-}" in
    install|check|bench|report|gate) run_stage "$1" ;;
    all) run_stage install && run_stage check && { run_stage bench; run_stage report && run_stage gate; } ;;
    *) echo "usage: bash tools/gpu/device.sh install|check|bench|report|gate|all" >&2; exit 2 ;;
esac
