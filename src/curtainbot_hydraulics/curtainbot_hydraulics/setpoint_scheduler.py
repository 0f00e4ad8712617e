"""Set-point frames out at most at `setpoint_rate` per cylinder (a token bucket, burst 2).

A command that arrives while the bucket is empty is held back and released by the next
tick that has a token: the newest command always wins, none is queued.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curtainbot_hydraulics.codec import BatchCodec
from curtainbot_hydraulics.cylinder_mapping import CylinderSetpoints
from curtainbot_hydraulics.protocol import COUNTER_MODULO, SetpointMode

TOKEN_BURST = 2.0  # set-point frames per cylinder that may go out back to back


@dataclass(frozen=True)
class OutFrame:
    channel: int  # index into the layout's channels
    frame_id: int
    data: bytes
    name: str


class SetpointScheduler:
    def __init__(
        self,
        codec: BatchCodec,
        names: list[str],
        channels: list[int],
        rate: float,
        mode: SetpointMode,
        now: float,
    ) -> None:
        self.codec = codec
        self.names = names
        self.channels = channels
        self.frame_ids = codec.frame_ids.tolist()
        self.rate = rate
        self.mode = mode
        n = len(names)
        self.counter = np.full(n, -1, dtype=np.int64)  # last counter sent, per cylinder
        self.extension = np.full(n, np.nan)  # last sent [m]
        self.latest: CylinderSetpoints | None = None
        self.pending = False
        self.tokens = TOKEN_BURST
        self.token_time = now
        self.cycles = 0

    def submit(self, setpoints: CylinderSetpoints) -> None:
        self.latest = setpoints
        self.pending = True

    def release(self, now: float) -> list[OutFrame]:
        """The set-point frames of the newest command if a token is there (the caller checks the state)."""
        if self.latest is None:
            return []
        self.tokens = min(TOKEN_BURST, self.tokens + (now - self.token_time) * self.rate)
        self.token_time = now
        if self.tokens < 1.0:
            return []
        self.tokens -= 1.0
        self.pending = False
        sp = self.latest
        counters = (self.counter + 1) % COUNTER_MODULO
        payloads = self.codec.encode(
            {"position": sp.extension, "velocity": sp.velocity, "force": sp.force, "mode": float(self.mode)}, counters
        )
        self.counter = counters
        frames = [
            OutFrame(channel, frame_id, data, name)
            for channel, frame_id, data, name in zip(self.channels, self.frame_ids, payloads, self.names)
        ]
        self.extension[:] = sp.extension
        self.cycles += 1
        return frames
