"""The simulation's lockstep gates, ROS-free: the physics waits for an input that lags, but not
for one that has fallen silent (see sim_node)."""

from __future__ import annotations

import math


class LockstepGate:
    """One input's lag gate: the physics waits while its newest stamp is more than `lag` behind,
    once it has spoken, until `timeout` of wall clock passes without a message (given up)."""

    def __init__(self, lag: float, timeout: float) -> None:
        self.lag, self.timeout = lag, timeout
        self.stamp = -math.inf  # [s] sim time of the newest message
        self.wall = -math.inf  # [s] monotonic wall clock when it arrived
        self.given_up = False

    def heard(self, stamp: float, wall: float) -> bool:
        """A message; True when it brings a given-up lockstep back."""
        self.stamp, self.wall = stamp, wall
        resumed, self.given_up = self.given_up, False
        return resumed

    def gave_up(self, wall: float) -> bool:
        """True once, when the input falls silent for `timeout` of wall clock."""
        if self.given_up or self.timeout <= 0.0 or self.stamp == -math.inf or wall - self.wall < self.timeout:
            return False
        self.given_up = True
        return True

    def waits(self, now: float, wall: float) -> bool:
        """The physics at sim time `now` waits for this input."""
        return self.lag > 0.0 and not self.given_up and self.stamp > -math.inf and self.stamp < now - self.lag
