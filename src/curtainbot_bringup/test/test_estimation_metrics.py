"""The estimator's shadow-mode errors on synthetic recordings with a known answer (no ROS):
a constant offset, a heading error, a drift over a walked path."""

from __future__ import annotations

import math
from types import SimpleNamespace as Ns

import numpy as np
import pytest

from curtainbot_bags.bag_reader import TopicData
from curtainbot_bringup.estimation_metrics import ESTIMATE, TRUTH, estimation_summary


def _odometry(t: float, position, yaw: float, invalid: bool = False) -> Ns:
    covariance = np.zeros(36)
    covariance[0] = 1.0e6 + 1.0 if invalid else 1e-6
    return Ns(
        header=Ns(stamp=Ns(sec=int(t), nanosec=round((t - int(t)) * 1e9))),
        pose=Ns(
            pose=Ns(
                position=Ns(x=position[0], y=position[1], z=position[2]),
                orientation=Ns(w=math.cos(yaw / 2), x=0.0, y=0.0, z=math.sin(yaw / 2)),
            ),
            covariance=covariance,
        ),
    )


def _topic(name: str, messages: list) -> TopicData:
    return TopicData(name, "nav_msgs/msg/Odometry", np.arange(len(messages), dtype=np.int64), messages, lambda m: m)


def _bag(truth, estimate, times) -> dict:
    return {
        TRUTH: _topic(TRUTH, [_odometry(t, *truth(t)) for t in times]),
        ESTIMATE: _topic(ESTIMATE, [_odometry(t + 1e-4, *estimate(t)) for t in times[5:]]),
    }


def test_a_drifting_estimate_on_a_walk() -> None:
    times = np.arange(0.0, 10.0, 0.01)

    def truth(t: float):  # 1 m in 10 s
        return np.array([0.1 * t, 0.0, 0.9]), 0.0

    def estimate(t: float):  # 1 mm/m ahead, 2 mm high, heading drifting 0.05 deg/s
        return np.array([0.101 * t, 0.0, 0.9 + 0.002]), math.radians(0.05) * t

    summary = estimation_summary(_bag(truth, estimate, times))
    final = times[-1]
    assert summary["position_error_final"] == pytest.approx(math.hypot(0.001 * final, 0.002), rel=1e-6)
    assert summary["height_error_max"] == pytest.approx(0.002, abs=1e-9)
    assert summary["distance_walked"] == pytest.approx(0.1 * (final - times[5]), rel=1e-6)
    assert summary["drift_per_metre"] == pytest.approx(0.001 * final / (0.1 * (final - times[5])), rel=1e-6)
    assert summary["heading_error_final_deg"] == pytest.approx(0.05 * final, rel=1e-6)
    assert summary["tilt_error_max_deg"] == pytest.approx(0.0, abs=1e-6)
    assert summary["valid_fraction"] == 1.0 and summary["samples"] == len(times) - 5


def test_standing_still_has_no_drift_per_metre_and_invalid_samples_are_counted() -> None:
    times = np.arange(0.0, 2.0, 0.01)
    topics = _bag(lambda t: (np.zeros(3), 0.3), lambda t: (np.array([0.003, 0.0, 0.0]), 0.3), times)
    topics[ESTIMATE].messages[-20:] = [_odometry(t, np.zeros(3), 0.3, invalid=True) for t in times[-20:]]
    summary = estimation_summary(topics)
    assert summary["drift_per_metre"] is None and summary["position_error_rms"] == pytest.approx(
        0.003 * math.sqrt((len(times) - 25) / (len(times) - 5)), rel=1e-6
    )
    assert summary["valid_fraction"] == pytest.approx(1.0 - 20 / (len(times) - 5))


def test_no_estimate_no_summary() -> None:
    assert estimation_summary({TRUTH: _topic(TRUTH, [])}) is None


def test_the_estimation_is_judged_with_and_without_the_fix() -> None:
    from curtainbot_bringup.estimation_metrics import estimation_metrics

    aided = {"position_error_rms": 0.001}
    unaided = {"drift_per_metre": 0.012, "heading_error_max_deg": 0.2}
    metrics = {m.name: m for m in estimation_metrics(aided, unaided, {})}
    assert metrics["max_estimate_position_rms"].passed and metrics["max_unaided_heading_error_deg"].passed
    assert not metrics["max_unaided_drift_per_metre"].passed  # 1.2 % of the walk beyond issue 12's 1 %
    loose = {m.name: m for m in estimation_metrics(aided, unaided, {"max_unaided_drift_per_metre": 0.02})}
    assert loose["max_unaided_drift_per_metre"].passed
    standing = {m.name for m in estimation_metrics(aided, {**unaided, "drift_per_metre": None}, {})}
    assert "max_unaided_drift_per_metre" not in standing  # no walk, no drift per metre
    missing = {m.name: m for m in estimation_metrics(None, None, {})}
    assert not missing["max_estimate_position_rms"].passed, "no estimate is a failure, not a pass"
    assert not missing["min_contact_accuracy"].passed, "no contact estimate neither"
    contacts = {"accuracy": 0.97, "touchdown_delay_median": 0.08}
    judged = {m.name: m for m in estimation_metrics(aided, unaided, {}, contacts)}
    assert judged["min_contact_accuracy"].passed and not judged["max_touchdown_delay"].passed
    standing = {m.name for m in estimation_metrics(aided, unaided, {}, {**contacts, "touchdown_delay_median": None})}
    assert "max_touchdown_delay" not in standing


def _contacts(t: float, in_contact) -> Ns:
    return Ns(header=Ns(stamp=Ns(sec=int(t), nanosec=round((t - int(t)) * 1e9))), in_contact=list(in_contact))


def _contact_topic(name: str, times, states) -> TopicData:
    messages = [_contacts(t, s) for t, s in zip(times, states)]
    stamps = np.arange(len(messages), dtype=np.int64)
    return TopicData(name, "curtainbot_msgs/msg/FootContacts", stamps, messages, lambda m: m)


def test_contact_detection_is_judged_sample_by_sample_and_touchdown_by_touchdown() -> None:
    from curtainbot_bringup.estimation_metrics import CONTACTS_ESTIMATE, CONTACTS_TRUTH, contact_summary

    # The truth at 100 Hz over 4 s: leg1 swings 1.0-1.5 s and 2.5-3.0 s (with a 20 ms bounce at
    # 1.52 s), the others stand throughout. The estimate: every change, touchdowns 60 ms late,
    # the first lift-off 30 ms late, the second 30 ms early (the foot let go as it unloads), and
    # the second touchdown never seen (the foot kept in swing).
    truth_t = np.round(np.arange(0.0, 4.0, 0.01), 6)
    leg1 = ~(((truth_t >= 1.0) & (truth_t < 1.5)) | ((truth_t >= 2.5) & (truth_t < 3.0)))
    leg1[(truth_t >= 1.52) & (truth_t < 1.54)] = False
    truth = np.ones((len(truth_t), 6), dtype=bool)
    truth[:, 0] = leg1
    changes = [(0.0, True), (1.03, False), (1.56, True), (2.47, False)]  # then no touchdown at 3.0
    estimate_t = [t for t, _ in changes]
    estimate = [[state] + [True] * 5 for _, state in changes]
    bag = {
        CONTACTS_TRUTH: _contact_topic(CONTACTS_TRUTH, truth_t, truth),
        CONTACTS_ESTIMATE: _contact_topic(CONTACTS_ESTIMATE, estimate_t, estimate),
    }
    summary = contact_summary(bag)
    # leg1 misclassified: 1.00-1.03, 1.50-1.52 and 1.54-1.56 (the bounce classified right), 2.47-2.50, 3.00-4.00
    wrong = 3 + 2 + 2 + 3 + 100
    assert summary["samples"] == 6 * len(truth_t)
    assert summary["accuracy"] == pytest.approx(1.0 - wrong / (6 * len(truth_t)))
    swing_samples = int((~leg1).sum())
    assert summary["swing_accuracy"] == pytest.approx(1.0 - 3 / swing_samples)
    assert summary["stance_accuracy"] == pytest.approx(1.0 - (2 + 2 + 3 + 100) / (6 * len(truth_t) - swing_samples))
    assert summary["touchdowns"] == 2 and summary["touchdowns_missed"] == 1  # the bounce is not a touchdown
    # the touchdown after the swing is at 1.50 (the bounce's own lift-off and re-touch are not counted)
    assert summary["touchdown_delay_median"] == pytest.approx(0.06, abs=1e-9)
    assert summary["liftoffs"] == 2 and summary["liftoffs_missed"] == 0
    assert summary["liftoff_delay_max"] == pytest.approx(0.03, abs=1e-9)
    assert summary["liftoff_delay_min"] == pytest.approx(-0.03, abs=1e-9)


def test_no_contact_topics_no_contact_summary() -> None:
    from curtainbot_bringup.estimation_metrics import contact_summary

    assert contact_summary({}) is None
