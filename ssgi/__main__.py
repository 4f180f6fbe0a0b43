"""``python -m ssgi``: the command line where the package is on the path but not installed (the
GPU machine's run, tools/gpu/device.sh)."""
from . import main

main()
