"""Helpers for tests that start processes: is a process (and its group) gone?"""

from __future__ import annotations

import os


def is_gone(pid: int) -> bool:
    """No process group of that id is left, and the process itself is gone or a zombie."""
    try:
        os.killpg(pid, 0)
        return False
    except ProcessLookupError:
        pass
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True
