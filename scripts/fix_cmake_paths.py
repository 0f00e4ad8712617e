"""Rewrite the ROS 2 wheel builder's interpreter paths in a venv's exported CMake files.

The PyPI wheels of ROS 2 Jazzy export CMake targets that name the builder's Python
prefix (``/opt/python/cp311-cp311``); CMake then stops with "Imported target ...
includes non-existent path". Pointing those paths at this interpreter's include dir and
numpy's include dir fixes it. Idempotent: a second run finds nothing to rewrite.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BUILDER_PREFIX = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def fix_file(path: Path, python_include: str, numpy_include: str) -> bool:
    """Rewrite one file in place; return whether it changed."""
    text = path.read_text()
    if not BUILDER_PREFIX.search(text):
        return False
    prefix = BUILDER_PREFIX.pattern
    text = re.sub(prefix + r"/lib/python3\.\d+/site-packages/numpy/_core/include", numpy_include, text)
    text = re.sub(prefix + r"/include/python3\.\d+", python_include, text)
    if BUILDER_PREFIX.search(text):
        raise SystemExit(f"{path}: unrecognized builder path left after rewrite")
    path.write_text(text)
    return True


def main(venv: str) -> int:
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = [p for p in sorted(Path(venv, "share").rglob("*.cmake")) if fix_file(p, python_include, numpy_include)]
    print(f"fix_cmake_paths: rewrote {len(changed)} file(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
