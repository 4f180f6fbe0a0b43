#!/usr/bin/env bash
# On the device machine, in the repository's copy, with .gpu carried (tools/gpu/fetch.sh):
#   bash tools/gpu/device.sh all       install, check, then bench, report and gate
#   bash tools/gpu/device.sh STAGE     one of: install check bench report gate
# install: the carried wheels, Mitsuba's repacked files and the EGL loader's packages.
# check:   imports, the GPU, EGL's renderer (must be NVIDIA's), Mitsuba's variant (must be
#          cuda_ad_rgb), and whether Dr.Jit finds a libLLVM for llvm_ad_rgb (the image may lack
#          one: its throughput row then records the error).
# bench:   ssgi bench --size 1920x1080 --size 1024, cuda_ad_rgb and llvm_ad_rgb throughput.
# report:  ssgi report with every cache empty (the references, Dr.Jit's kernels, the CUDA
#          driver's, OptiX's and NVIDIA's GL shader caches: folders of its own, or off), timed.
# gate:    ssgi check on that report with the shipped bounds (measured on llvmpipe: a bound
#          that fails here, exit 1, is a difference between the drivers to read).
# Results go to $OUT (the folder that comes back; else gpu-out/): stages.txt (per stage: ok or
# FAILED with its exit code and seconds), device.log (every stage's output), bench-gpu.json,
# report-gpu.json. "all" stops before the measurements when install or check fail, and exits 1
# when any stage failed.
set -uo pipefail
shopt -s nullglob
cd "$(dirname "$0")/../.."

PY=${PYTHON:-python3}
OUT=${OUT:-gpu-out}
# Folders of this script's own, never a caller's SSGI_CACHE_DIR: the report stage empties them.
WORK=${SSGI_GPU_WORK:-/tmp/ssgi-gpu}
SITE=$WORK/site
mkdir -p "$OUT" "$WORK"
export PYTHONPATH="$SITE:$PWD${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
export SSGI_CACHE_DIR=$WORK/bench-cache
# NVIDIA's EGL vendor file, where the driver mount has one: glvnd then never picks another.
vendor=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
[ -f "$vendor" ] && export __EGL_VENDOR_LIBRARY_FILENAMES=$vendor

say() { echo "gpu: $*" | tee -a "$OUT/stages.txt"; }

install() {
    local debs=(.gpu/*.deb) wheels=(.gpu/*.whl) packs=(.gpu/*.tar.xz)
    if ! ((${#wheels[@]} + ${#packs[@]})); then
        echo "nothing to install: carry .gpu (made by tools/gpu/fetch.sh)"
        return 1
    fi
    if ((${#debs[@]})) && [ ! -d /usr/local/nvidia ]; then
        # Unpacked over /, they would replace this machine's own GL dispatch libraries.
        echo "no NVIDIA driver mount (/usr/local/nvidia): the EGL loader's packages stay packed"
        debs=()
    fi
    for f in "${debs[@]}"; do dpkg -x "$f" / || return 1; done
    ((${#debs[@]})) && ldconfig
    if ((${#wheels[@]})); then
        "$PY" -m pip install -q --disable-pip-version-check --no-index --no-deps --no-compile \
            --no-cache-dir --upgrade --target "$SITE" "${wheels[@]}" || return 1
    fi
    for f in "${packs[@]}"; do  # a wheel's files, repacked: unpacked where pip puts them
        "$PY" -c 'import sys, tarfile; tarfile.open(sys.argv[1]).extractall(sys.argv[2], filter="data")' \
            "$f" "$SITE" || return 1
    done
    echo "installed: ${#debs[@]} package(s), ${#wheels[@]} wheel(s), ${#packs[@]} repacked into $SITE"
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
    sys.exit("missing: " + "; ".join(missing) + " (carry .gpu: tools/gpu/README.md)")
from renderer.context import info
from scenes.mitsuba_variant import _llvm_problem, choose_variant
gl = info()
smi = shutil.which("nvidia-smi")
gpu = (subprocess.run([smi, "--query-gpu=name,driver_version,memory.total", "--format=csv,noheader"],
                      capture_output=True, text=True).stdout.strip() if smi else None)
facts = {"python": platform.python_version(), "gpu": gpu, "gl": gl,
         "mitsuba_variant": choose_variant(), "llvm_ad_rgb": _llvm_problem() or "usable"}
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
    rm -rf "$WORK/cold"
    mkdir -p "$WORK/cold/gl"
    local t0=$SECONDS
    # Dr.Jit's kernels, the CUDA driver's and OptiX's compiled code, NVIDIA's GL shaders
    SSGI_CACHE_DIR=$WORK/cold/references DRJIT_CACHE_DIR=$WORK/cold/drjit \
        CUDA_CACHE_PATH=$WORK/cold/cuda OPTIX_CACHE_MAXSIZE=0 \
        __GL_SHADER_DISK_CACHE_PATH=$WORK/cold/gl \
        "$PY" -m ssgi report --out "$WORK/report"
    local rc=$?
    echo "cold report: exit $rc, $((SECONDS - t0)) s of wall time (phases: report-gpu.json" \
         "generated.phases)"
    # exit 1 (a comparison failed, a regression) still writes report.json: it says which
    [ -f "$WORK/report/report.json" ] && cp "$WORK/report/report.json" "$OUT/report-gpu.json"
    return "$rc"
}

gate() {
    "$PY" -m ssgi check --report "$WORK/report/report.json"
}

failed=0
run_stage() {
    local stage=$1 t0=$SECONDS rc
    echo "== $stage" >> "$OUT/device.log"
    "$stage" 2>&1 | tee -a "$OUT/device.log"
    rc=${PIPESTATUS[0]}
    if ((rc == 0)); then
        say "$stage ok ($((SECONDS - t0)) s)"
    else
        say "$stage FAILED (exit $rc, $((SECONDS - t0)) s; device.log)"
        failed=1
    fi
    return "$rc"
}

case "${1:-}" in
    install|check|bench|report|gate) run_stage "$1"; exit ;;
    all) run_stage install && run_stage check || exit 1
         run_stage bench
         run_stage report
         [ -f "$OUT/report-gpu.json" ] && run_stage gate
         exit "$failed" ;;
    *) echo "usage: bash tools/gpu/device.sh all|install|check|bench|report|gate" >&2; exit 2 ;;
esac
