"""The batched hot paths give what the frame-by-frame ones give: codec, driver feedback, simulated set-points."""

from __future__ import annotations

import copy

import can
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curtainbot_hydraulics.codec import BatchCodec, Codec
from curtainbot_hydraulics.exceptions import SignalRangeError
from curtainbot_hydraulics.protocol import AxisState

FAMILIES = ("PC_Setpoint_", "MC_Feedback_")


def _family(codec: Codec, prefix: str) -> list[str]:
    return [m.name for m in codec.database.messages if m.name.startswith(prefix)]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_batch_codec_matches_codec_byte_for_byte(codec: Codec, data) -> None:
    names = _family(codec, data.draw(st.sampled_from(FAMILIES)))
    batch = BatchCodec(codec, names)
    index = np.array(sorted(data.draw(st.sets(st.integers(0, len(names) - 1), min_size=1))))
    values: dict[str, list[float]] = {}
    for s in codec.message(names[0]).signals:
        if s.name in ("counter", "checksum"):
            continue
        if s.choices:
            strategy = st.sampled_from(sorted(float(k) for k in s.choices))
        else:
            strategy = st.floats(float(s.minimum), float(s.maximum), allow_nan=False)
        values[s.name] = [data.draw(strategy) for _ in index]
    counters = np.array([data.draw(st.integers(0, 40)) for _ in index])
    encoded = batch.encode({k: np.array(v) for k, v in values.items()}, counters, index)
    for j, i in enumerate(index):
        expected = codec.encode(names[i], {k: v[j] for k, v in values.items()}, int(counters[j]))
        assert encoded[j] == expected
    valid, signals, decoded_counters = batch.decode(index, encoded)
    assert valid.all()
    for j, i in enumerate(index):
        reference = codec.decode(codec.frame_id(names[i]), encoded[j])
        assert reference.counter == decoded_counters[j]
        assert {k: signals[k][j] for k in reference.signals} == reference.signals
    corrupt = [encoded[0][:-1] + bytes((encoded[0][-1] ^ 1,)), *encoded[1:]]
    assert not batch.decode(index, corrupt)[0][0]


def test_batch_codec_range_errors_like_codec(codec: Codec) -> None:
    names = _family(codec, "PC_Setpoint_")
    batch = BatchCodec(codec, names)
    values = {"position": np.full(len(names), 0.1), "velocity": 0.0, "force": 0.0, "mode": 1.0}
    values["position"][3] = np.nan
    with pytest.raises(SignalRangeError, match=names[3]):
        batch.encode(values, np.zeros(len(names)))
    values["position"][3] = 0.1
    with pytest.raises(SignalRangeError, match="mode"):
        batch.encode({**values, "mode": 7.0}, np.zeros(len(names)))


def test_driver_handle_frames_equals_handle_frame(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.run(0.1)
    batched, single = loop.core, copy.deepcopy(loop.core)
    frames = loop.sim.advance(0.005)
    # A stale frame, a foreign cylinder's frame, a repeated cylinder, a checksum error, an axis in FAULT.
    feedback = [f for f in frames if 0x300 <= f[1] < 0x320]
    channel, frame_id, data = feedback[2]
    frames.append((channel, frame_id, data))
    frames.append(((channel + 1) % 3, feedback[5][1], feedback[5][2]))
    loop.sim.state[7] = AxisState.FAULT
    frames += loop.sim.advance(0.005)
    for core in (batched, single):
        core.monitor.feedback_repeats[:] = 0
    t = loop.t + 0.01
    batched.handle_frames(frames, t)
    for frame in frames:
        single.handle_frame(*frame, t)
    for name in ("extension", "velocity", "pressure_a", "pressure_b", "axis_state", "feedback_counter",
                 "feedback_repeats", "feedback_time"):  # fmt: skip
        np.testing.assert_array_equal(getattr(batched.monitor, name), getattr(single.monitor, name), err_msg=name)
    assert batched.channel_stats == single.channel_stats
    assert batched.machine.faults == single.machine.faults and batched.machine.faults
    corrupt = [(c, i, d[:-1] + bytes((d[-1] ^ 1,))) if i == feedback[4][1] else (c, i, d) for c, i, d in frames]
    batched2, single2 = copy.deepcopy(batched), copy.deepcopy(single)
    batched2.handle_frames(corrupt, t)
    for frame in corrupt:
        single2.handle_frame(*frame, t)
    assert batched2.channel_stats == single2.channel_stats
    assert batched2.machine.faults == single2.machine.faults


def test_sim_receive_frames_equals_receive(closed_loop, nominal_q) -> None:
    loop = closed_loop()
    loop.enable()
    names = list(loop.robot.joint_names)
    frames = loop.core.handle_command(names, nominal_q + 0.01, np.zeros(24), np.ones(24), loop.t + 0.02)
    assert len(frames) == 30
    tuples = [(f.channel, f.frame_id, f.data) for f in frames]
    tuples.append(((tuples[0][0] + 1) % 3, tuples[0][1], tuples[0][2]))  # on the wrong channel
    tuples.append(tuples[1])  # twice
    batched, single = loop.sim, copy.deepcopy(loop.sim)
    batched.receive_frames(tuples)
    for frame in tuples:
        single.receive(*frame)
    for name in ("target_extension", "target_velocity", "force_ff", "force_limit", "last_setpoint", "state"):
        np.testing.assert_array_equal(getattr(batched, name), getattr(single, name), err_msg=name)
    assert batched.stats == single.stats


def test_sim_feedback_frames_equal_frame_by_frame(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    sim = loop.sim
    for k, axes in enumerate(sim._axes):
        reference = copy.deepcopy(sim)
        batched = sim._feedback_frames(k, axes)
        assert batched == [reference._feedback_frame(k, int(i)) for i in axes]


def test_vectorized_joint_positions_match_the_geometry(closed_loop) -> None:
    loop = closed_loop()
    loop.run(0.1)
    mapping = loop.core.mapping
    lengths = loop.core.monitor.extension + mapping.cylinders.retracted_length
    np.testing.assert_allclose(
        mapping.joint_positions(lengths), mapping.cylinders.joint_positions(lengths), rtol=0, atol=1e-12
    )


def test_sent_frames_deepcopy_to_plain_equal_messages() -> None:
    from curtainbot_hydraulics.can_bus import _OutgoingMessage

    sent = _OutgoingMessage(arbitration_id=0x201, data=b"\x01\x02\x03", is_extended_id=False, is_fd=True)
    sent.timestamp, sent.channel = 12.5, "arm"
    received = copy.deepcopy(sent)
    assert type(received) is can.Message and received.equals(sent)
    assert received.data == sent.data and received.data is not sent.data
