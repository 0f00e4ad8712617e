"""Episodes of "more than one publisher" per topic, as plain data (no ROS): the monitor
feeds publisher counts in and logs what comes out, so a second source is reported once
when it appears and once when it is gone, however long it stays."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class SourceEvent:
    """An episode of `topic` starting (started=True: more than one publisher) or ending."""

    topic: str
    publishers: int
    started: bool


class SourceEpisodes:
    """Which of `topics` have more than one publisher now; `update` says what changed."""

    def __init__(self, topics: Iterable[str]) -> None:
        self.topics = tuple(topics)
        if not self.topics or len(set(self.topics)) != len(self.topics):
            raise ValueError(f"expected distinct topics, got {self.topics!r}")
        self.counts: dict[str, int] = dict.fromkeys(self.topics, 0)

    @property
    def doubled(self) -> dict[str, int]:
        """topic -> publisher count, for the topics with more than one publisher."""
        return {topic: n for topic, n in self.counts.items() if n > 1}

    def update(self, counts: Mapping[str, int]) -> list[SourceEvent]:
        """Take each topic's publisher count (topics not given keep theirs); return the
        episodes that started or ended, in the order of `topics`."""
        events = []
        for topic in self.topics:
            if topic not in counts:
                continue
            before, now = self.counts[topic], int(counts[topic])
            self.counts[topic] = now
            if (before > 1) != (now > 1):
                events.append(SourceEvent(topic, now, started=now > 1))
        return events
