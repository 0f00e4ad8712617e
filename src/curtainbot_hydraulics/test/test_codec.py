"""The codec: round trips over every frame, agreement with cantools, range and integrity checks."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curtainbot_hydraulics.codec import Codec, crc8_sae_j1850, frame_checksum
from curtainbot_hydraulics.exceptions import ChecksumError, CodecError, SignalRangeError, UnknownFrameError


def test_crc8_sae_j1850_check_value() -> None:
    assert crc8_sae_j1850(b"123456789") == 0x4B  # the catalogued check value of CRC-8/SAE-J1850


def _payload(codec: Codec, draw, name: str) -> dict[str, float]:
    values = {}
    for s in codec.message(name).signals:
        if s.name in ("counter", "checksum"):
            continue
        if s.choices:
            values[s.name] = float(draw(st.sampled_from(sorted(int(k) for k in s.choices))))
        else:
            raw_min = -(1 << (s.length - 1)) if s.is_signed else 0
            raw_max = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
            values[s.name] = draw(st.floats(raw_min * s.scale, raw_max * s.scale, allow_nan=False))
    return values


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_round_trip_and_agreement_with_cantools(codec: Codec, data) -> None:
    message = data.draw(st.sampled_from(codec.database.messages))
    values = _payload(codec, data.draw, message.name)
    counter = data.draw(st.integers(0, 15))
    encoded = codec.encode(message.name, values, counter)
    decoded = codec.decode(message.frame_id, encoded)
    assert decoded.name == message.name and decoded.counter == counter
    for s in message.signals:
        if s.name in decoded.signals:
            assert abs(decoded.signals[s.name] - values[s.name]) <= 0.5 * s.scale * (1 + 1e-9)
    # cantools, the independent reference, reads the same values and packs the same bits.
    reference = message.decode(encoded, decode_choices=False)
    assert reference["counter"] == counter
    assert reference["checksum"] == frame_checksum(message.frame_id, encoded)
    for name, value in decoded.signals.items():
        assert reference[name] == pytest.approx(value, abs=1e-9 * max(1.0, abs(value)))
    assert message.encode({**decoded.signals, "counter": counter, "checksum": encoded[-1]}) == encoded


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -0.001, 0.7, "x"])
def test_out_of_range_and_non_finite_values_are_rejected(codec: Codec, bad) -> None:
    values = {"position": bad, "velocity": 0.0, "force": 0.0, "mode": 1.0}
    with pytest.raises(CodecError) as error:
        codec.encode("PC_Setpoint_leg1_femur_cyl", values, 0)
    assert "position" in str(error.value)
    if not isinstance(bad, str):
        assert isinstance(error.value, SignalRangeError)


def test_undefined_enumeration_values_and_missing_signals_are_rejected(codec: Codec) -> None:
    with pytest.raises(SignalRangeError, match="mode"):
        codec.encode("PC_Setpoint_leg1_femur_cyl", {"position": 0.1, "velocity": 0.0, "force": 0.0, "mode": 3}, 0)
    with pytest.raises(CodecError, match="expected"):
        codec.encode("PC_Setpoint_leg1_femur_cyl", {"position": 0.1}, 0)
    with pytest.raises(CodecError, match="no frame"):
        codec.encode("PC_Nothing", {}, 0)


def test_received_frames_are_checked(codec: Codec) -> None:
    good = codec.encode("MC_Heartbeat", {"mc_state": 2, "channel": 1, "supply_pressure": 2.1e7}, 5)
    frame_id = codec.frame_id("MC_Heartbeat")
    assert codec.decode(frame_id, good).signals["supply_pressure"] == pytest.approx(2.1e7, abs=2.5e4)
    with pytest.raises(ChecksumError):
        codec.decode(frame_id, good[:-1] + bytes((good[-1] ^ 1,)))
    with pytest.raises(ChecksumError):  # one flipped payload bit
        codec.decode(frame_id, bytes((good[0] ^ 0x10,)) + good[1:])
    with pytest.raises(ChecksumError):  # the same payload under another ID
        codec.decode(codec.frame_id("PC_Control"), good)
    with pytest.raises(CodecError, match="bytes"):
        codec.decode(frame_id, good[:3])
    with pytest.raises(UnknownFrameError):
        codec.decode(0x555, good)
