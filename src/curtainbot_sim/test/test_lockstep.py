"""The lockstep gate: waits for a lagging input, gives up once on a silent one, resumes on its next message."""

from __future__ import annotations

from curtainbot_sim.lockstep import LockstepGate


def test_waits_only_after_the_first_message_and_only_for_a_lag() -> None:
    gate = LockstepGate(lag=0.001, timeout=1.0)
    assert not gate.waits(now=5.0, wall=0.0)  # never spoken: no lockstep
    gate.heard(stamp=5.0, wall=0.0)
    assert not gate.waits(now=5.001, wall=0.1)
    assert gate.waits(now=5.002, wall=0.1)


def test_gives_up_once_after_the_timeout_and_resumes_on_the_next_message() -> None:
    gate = LockstepGate(lag=0.001, timeout=1.0)
    gate.heard(stamp=5.0, wall=10.0)
    assert not gate.gave_up(10.99) and gate.waits(6.0, 10.99)
    assert gate.gave_up(11.0) and gate.given_up
    assert not gate.gave_up(12.0)  # logged once per episode
    assert not gate.waits(6.0, 12.0)  # the physics runs on
    assert gate.heard(stamp=6.0, wall=12.5)  # a restarted WBC: lockstep resumes (logged once)
    assert not gate.heard(stamp=6.002, wall=12.502)
    assert gate.waits(6.004, 12.51)


def test_a_zero_timeout_never_gives_up() -> None:
    gate = LockstepGate(lag=0.001, timeout=0.0)
    gate.heard(stamp=1.0, wall=0.0)
    assert not gate.gave_up(1e6) and gate.waits(2.0, 1e6)
