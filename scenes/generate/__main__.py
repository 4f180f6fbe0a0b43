"""``python -m scenes.generate [DIR]``: write the generated scenes and their files."""
import sys
from pathlib import Path

from . import BUILTIN_DIR, write

for path in write(Path(sys.argv[1]) if len(sys.argv) > 1 else BUILTIN_DIR):
    print(path)
