"""Source episodes without ROS: one start and one end per episode, per topic; and the core
imports no ROS client library."""

from __future__ import annotations

import itertools
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st

from curtainbot_ros_tools.source_episodes import SourceEpisodes, SourceEvent


def test_an_episode_starts_once_and_ends_once() -> None:
    episodes = SourceEpisodes(["trunk_target", "joint_states"])
    assert episodes.update({"trunk_target": 1, "joint_states": 1}) == []
    assert episodes.update({"trunk_target": 2, "joint_states": 1}) == [SourceEvent("trunk_target", 2, True)]
    assert episodes.update({"trunk_target": 3}) == []  # a third source: still the same episode
    assert episodes.doubled == {"trunk_target": 3}
    assert episodes.update({"trunk_target": 2, "joint_states": 4}) == [SourceEvent("joint_states", 4, True)]
    assert episodes.update({"trunk_target": 0, "joint_states": 1}) == [
        SourceEvent("trunk_target", 0, False),
        SourceEvent("joint_states", 1, False),
    ]
    assert episodes.doubled == {}
    assert episodes.update({"trunk_target": 2}) == [SourceEvent("trunk_target", 2, True)]  # a new episode


def test_unknown_topics_are_ignored_and_bad_topic_lists_refused() -> None:
    episodes = SourceEpisodes(["a"])
    assert episodes.update({"b": 5}) == [] and episodes.counts == {"a": 0}
    for bad in ([], ["a", "a"]):
        with pytest.raises(ValueError, match="distinct topics"):
            SourceEpisodes(bad)


@given(st.lists(st.integers(min_value=0, max_value=4), max_size=60))
def test_starts_and_ends_alternate_and_match_the_counts(counts: list[int]) -> None:
    episodes = SourceEpisodes(["t"])
    events = [event for n in counts for event in episodes.update({"t": n})]
    assert [e.started for e in events] == [k % 2 == 0 for k in range(len(events))]
    # Independent reference: an event exactly where "more than one" flips.
    flags = [False] + [n > 1 for n in counts]
    assert len(events) == sum(a != b for a, b in itertools.pairwise(flags))
    assert bool(episodes.doubled) == flags[-1]


def test_the_core_imports_no_ros() -> None:
    code = (
        "import sys, curtainbot_ros_tools.source_episodes, curtainbot_ros_tools.exceptions;"
        "sys.exit(1 if any(m.split('.')[0] == 'rclpy' for m in sys.modules) else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0
