"""Playing a bag's messages back at their recorded timing: which messages, and when (plain
Python; `replay_node` puts it on the topics).

The timeline is the log time (when the recorder received each message), from the bag's
first message plus `start`, divided by `rate`. The serialized bytes go out as recorded, so
the receivers get the very messages (stamps included) that were recorded. /clock is played
only when asked (`clock=True`), so that a replay never fights a live clock by accident;
with it, nodes running with use_sim_time follow the recorded sim time.
"""

from __future__ import annotations

import fnmatch
import itertools
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

from curtainbot_bags.bag_reader import RawMessage
from curtainbot_bags.exceptions import BagsError

CLOCK_TOPIC = "/clock"


@dataclass(frozen=True)
class ReplayOptions:
    rate: float = 1.0  # [-] 2 plays twice as fast
    topics: tuple[str, ...] = ()  # fnmatch patterns of the topics to play; empty: all
    exclude: tuple[str, ...] = ()  # patterns of topics not to play (wins over `topics`)
    clock: bool = False  # play the recorded /clock too
    start: float = 0.0  # [s] skip this much of the bag's log time
    duration: float | None = None  # [s] of log time to play; None: to the end

    def __post_init__(self) -> None:
        if not self.rate > 0.0:
            raise BagsError(f"rate {self.rate}: must be positive")
        if self.start < 0.0 or (self.duration is not None and self.duration <= 0.0):
            raise BagsError(f"start {self.start} s must be >= 0 and duration {self.duration} s > 0")

    def plays(self, topic: str) -> bool:
        if topic == CLOCK_TOPIC:
            return self.clock
        if any(fnmatch.fnmatchcase(topic, pattern) for pattern in self.exclude):
            return False
        return not self.topics or any(fnmatch.fnmatchcase(topic, pattern) for pattern in self.topics)


def schedule(
    messages: Iterable[RawMessage], options: ReplayOptions, bag_start_ns: int
) -> Iterator[tuple[float, RawMessage]]:
    """(due time [s] after the replay's start, message) in log-time order."""
    first = bag_start_ns + round(options.start * 1e9)
    last = None if options.duration is None else first + round(options.duration * 1e9)
    for message in messages:
        if message.log_time_ns < first or not options.plays(message.topic):
            continue
        if last is not None and message.log_time_ns >= last:
            break
        yield (message.log_time_ns - first) * 1e-9 / options.rate, message


@dataclass
class ReplayStats:
    published: dict[str, int] = field(default_factory=dict)
    late: float = 0.0  # [s] the largest delay of a publication behind its due time


def play(
    timeline: Iterable[tuple[float, RawMessage]],
    publish: Callable[[RawMessage], None],
    *,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    stopped: Callable[[], bool] = lambda: False,
) -> ReplayStats:
    """Publish each message at its due time on `clock` (never early); stop when `stopped()`."""
    stats = ReplayStats()
    iterator = iter(timeline)
    first = next(iterator, None)  # opens the bag: not part of the timeline
    if first is None:
        return stats
    origin = clock()
    for due, message in itertools.chain([first], iterator):
        while (wait := origin + due - clock()) > 0.0:
            if stopped():
                return stats
            sleep(min(wait, 0.1))
        if stopped():
            return stats
        publish(message)
        stats.published[message.topic] = stats.published.get(message.topic, 0) + 1
        stats.late = max(stats.late, clock() - origin - due)
    return stats
