"""Rate limiting per episode: one WARN when a condition starts, one INFO when it ends.

A repeated condition (stale commands, a large clamp, a refused activation) is reported
once per episode instead of once per message; the count of occurrences is kept for the
diagnostics.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels (and log levels of the events)

Emit = Callable[[int, str], None]


class Episodes:
    """Which conditions are active now; `begin` and `end` emit one line at each edge."""

    def __init__(self, emit: Emit) -> None:
        self.emit = emit
        self.active: dict[str, str] = {}  # condition -> the text it started with
        self.counts: Counter[str] = Counter()  # occurrences per condition (all episodes)

    def begin(self, condition: str, text: str, level: int = WARN) -> bool:
        """Count one occurrence; True (and one line) only when the episode starts."""
        self.counts[condition] += 1
        if condition in self.active:
            return False
        self.active[condition] = text
        self.emit(level, text)
        return True

    def end(self, condition: str, text: str) -> bool:
        """True (and one INFO line) only when an active episode ends."""
        if self.active.pop(condition, None) is None:
            return False
        self.emit(OK, text)
        return True

    def is_active(self, condition: str) -> bool:
        return condition in self.active
