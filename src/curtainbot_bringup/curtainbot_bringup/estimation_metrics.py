"""How well the base estimator did in a simulated run, against the simulation's truth.

In the sim graph the estimator runs in shadow mode: it publishes `/estimation/base_state`
while the WBC still controls on the simulation's `/base_state`, so that its errors are
measured on the closed loop's own motion before the loop is closed through it. Each estimate
is compared with the truth sample at or just before its stamp (both at 2-5 ms).
"""

from __future__ import annotations

import math

import numpy as np

from curtainbot_bringup.scenario_metrics import Metric

ESTIMATE = "/estimation/base_state"
TRUTH = "/base_state"
CONTACTS_ESTIMATE = "/estimation/foot_contacts"  # on each change of contact, and every 0.1 s
CONTACTS_TRUTH = "/sim/foot_contacts"  # every 10 ms
DETECTION_WINDOW = 0.5  # [s] an estimated touchdown (lift-off) this long after the true one is its detection
MIN_PHASE = 0.1  # [s] a true touchdown (lift-off) counts after this long off (on) the ground: not a bounce
INVALID_VARIANCE = 1.0e6  # the estimator adds this to an invalid estimate's covariance diagonal
START_POSE = ("start_x", "start_y", "start_yaw")  # the estimator's parameters of a scenario's start


def _positions(topic) -> np.ndarray:
    return np.stack([topic.field(f"pose.pose.position.{a}") for a in "xyz"], axis=-1)


def _quaternions(topic) -> np.ndarray:
    """(N, 4) as (w, x, y, z), normalized."""
    q = np.stack([topic.field(f"pose.pose.orientation.{a}") for a in "wxyz"], axis=-1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _yaw(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _tilt_axis(q: np.ndarray) -> np.ndarray:
    """base_link's z axis in odom, row by row."""
    w, x, y, z = q.T
    return np.stack([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)], axis=-1)


def estimation_summary(bag) -> dict | None:
    """Errors of the estimate against the truth [m, deg], or None when the run has no estimate.
    Drift per metre: the final horizontal error over the horizontal path the base walked."""
    if ESTIMATE not in bag or TRUTH not in bag or not len(bag[ESTIMATE]) or not len(bag[TRUTH]):
        return None
    estimate, truth = bag[ESTIMATE], bag[TRUTH]
    t_estimate, t_truth = estimate.stamp(), truth.stamp()
    keep = t_estimate >= t_truth[0]
    if not keep.any():
        return None
    index = np.clip(np.searchsorted(t_truth, t_estimate[keep], side="right") - 1, 0, len(t_truth) - 1)
    p_estimate, p_truth = _positions(estimate)[keep], _positions(truth)[index]
    q_estimate, q_truth = _quaternions(estimate)[keep], _quaternions(truth)[index]
    error = p_estimate - p_truth
    horizontal = np.linalg.norm(error[:, :2], axis=1)
    heading = np.angle(np.exp(1j * (_yaw(q_estimate) - _yaw(q_truth))))
    tilt = np.arccos(np.clip(np.sum(_tilt_axis(q_estimate) * _tilt_axis(q_truth), axis=1), -1.0, 1.0))
    path = _positions(truth)[:, :2]
    walked = float(np.sum(np.linalg.norm(np.diff(path[index[0] :], axis=0), axis=1)))
    covariance = np.asarray(estimate.field("pose.covariance"))[keep]
    valid = covariance[:, 0] < INVALID_VARIANCE
    return {
        "samples": int(keep.sum()),
        "valid_fraction": float(valid.mean()),
        "position_error_rms": float(np.sqrt(np.mean(np.sum(error**2, axis=1)))),
        "position_error_max": float(np.linalg.norm(error, axis=1).max()),
        "position_error_final": float(np.linalg.norm(error[-1])),
        "height_error_max": float(np.abs(error[:, 2]).max()),
        "distance_walked": walked,
        "drift_per_metre": float(horizontal[-1] / walked) if walked > 0.05 else None,  # None: stood still
        "heading_error_max_deg": math.degrees(float(np.abs(heading).max())),
        "heading_error_final_deg": math.degrees(float(abs(heading[-1]))),
        "tilt_error_max_deg": math.degrees(float(tilt.max())),
    }


def contact_summary(bag) -> dict | None:
    """The estimator's contact detection against the simulation's contacts, or None when the
    run has neither: the fraction of (truth sample, foot) pairs classified right, of the stance
    and of the swing samples, and each touchdown's and lift-off's detection delay [s] (the
    estimate's nearest change the same way within DETECTION_WINDOW, negative when it came
    first: a foot unloaded before it lifts is let go early; none: missed). The estimate holds
    from one message to the next."""
    if CONTACTS_ESTIMATE not in bag or CONTACTS_TRUTH not in bag:
        return None
    t_estimate = bag[CONTACTS_ESTIMATE].stamp()
    estimated = np.asarray(bag[CONTACTS_ESTIMATE].field("in_contact"), dtype=bool)
    t_truth = bag[CONTACTS_TRUTH].stamp()
    actual = np.asarray(bag[CONTACTS_TRUTH].field("in_contact"), dtype=bool)
    keep = t_truth >= t_estimate[0]
    if keep.sum() < 2:
        return None
    t_truth, actual = t_truth[keep], actual[keep]
    classified = estimated[np.searchsorted(t_estimate, t_truth, side="right") - 1]
    correct = classified == actual
    summary = {
        "samples": int(actual.size),
        "accuracy": float(correct.mean()),
        "stance_accuracy": float(correct[actual].mean()) if actual.any() else None,
        "swing_accuracy": float(correct[~actual].mean()) if (~actual).any() else None,
    }
    for name, on in (("touchdown", True), ("liftoff", False)):
        delays, missed = [], 0
        for foot in range(actual.shape[1]):
            estimated_changes = _changes(t_estimate, estimated[:, foot], on, 0.0)
            for t0 in _changes(t_truth, actual[:, foot], on, MIN_PHASE):
                offsets = estimated_changes - t0
                near = offsets[np.abs(offsets) <= DETECTION_WINDOW]
                if len(near):
                    delays.append(float(near[np.argmin(np.abs(near))]))
                else:
                    missed += 1
        summary[f"{name}s"] = len(delays) + missed
        summary[f"{name}s_missed"] = missed
        for statistic in ("median", "min", "max"):
            summary[f"{name}_delay_{statistic}"] = float(getattr(np, statistic)(delays)) if delays else None
    return summary


def _changes(t: np.ndarray, state: np.ndarray, to: bool, min_before: float) -> np.ndarray:
    """Times at which `state` became `to` after at least `min_before` [s] the other way."""
    change = np.flatnonzero(state[1:] != state[:-1]) + 1
    held = np.diff(np.concatenate([t[:1], t[change]]))  # how long the state before each change lasted
    return t[change[(state[change] == to) & (held >= min_before)]]


ESTIMATION_BOUNDS = {  # issue 12's; config/scenarios.yaml may give them per scenario
    "max_estimate_position_rms": 0.003,  # [m] with the total station's fix
    "max_unaided_drift_per_metre": 0.01,  # [-] horizontal, without the fix (replayed)
    "max_unaided_heading_error_deg": 0.5,  # [deg] without the fix (replayed)
    "min_contact_accuracy": 0.95,  # [-] (truth sample, foot) pairs classified right (wall_walking: 0.984)
    "max_touchdown_delay": 0.05,  # [s] median over the run's touchdowns (wall_walking: 0 at the truth's 10 ms)
}


def estimation_metrics(
    aided: dict | None, unaided: dict | None, bounds: dict, contacts: dict | None = None
) -> list[Metric]:
    """The run's estimation judged: its own estimate (the closed loop's, with the fix), the
    bag replayed without the fix (the odometry's drift) and the contact detection. A run that
    stood still has no drift, one without a touchdown no touchdown delay."""
    b = {**ESTIMATION_BOUNDS, **bounds}
    nan = math.nan
    rms = aided["position_error_rms"] if aided else nan
    metrics = [Metric("max_estimate_position_rms", rms, "m", b["max_estimate_position_rms"])]
    drift = unaided["drift_per_metre"] if unaided else nan
    if drift is not None:
        metrics.append(Metric("max_unaided_drift_per_metre", drift, "-", b["max_unaided_drift_per_metre"]))
    heading = unaided["heading_error_max_deg"] if unaided else nan
    metrics.append(Metric("max_unaided_heading_error_deg", heading, "deg", b["max_unaided_heading_error_deg"]))
    accuracy = contacts["accuracy"] if contacts else nan
    metrics.append(Metric("min_contact_accuracy", accuracy, "-", b["min_contact_accuracy"]))
    delay = contacts["touchdown_delay_median"] if contacts else nan
    if delay is not None:
        metrics.append(Metric("max_touchdown_delay", delay, "s", b["max_touchdown_delay"]))
    return metrics
