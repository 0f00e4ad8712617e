"""analyze_bag on synthetic bags with known values: it reports those values, writes the PNGs
and the report, and a bag missing topics gives 'not recorded' sections, not a crash."""

from __future__ import annotations

import json
import math

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from curtainbot_bags.analysis import analyze_bag, main
from curtainbot_bags.bag_reader import read_bag
from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bags.metrics import compute_metrics

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.timeout(60)
def test_known_run_reports_its_values(known_run, robot, tmp_path) -> None:
    bag, known = known_run()
    metrics = analyze_bag(bag, tmp_path / "report")
    ee = metrics["end_effector_tracking"]
    # The target moves 1 mm per sample; the measurements fall between samples, so a
    # zero-order hold would add up to 0.5 mm: interpolation leaves exactly the offset.
    assert "/sim/ee_pose" in ee["source"]
    assert ee["position_error_m"]["max"] == pytest.approx(known.ee_offset, abs=1e-9)
    assert ee["position_error_m"]["min"] == pytest.approx(known.ee_offset, abs=1e-9)
    assert ee["orientation_error_rad"]["rms"] == pytest.approx(known.ee_angle, abs=1e-9)
    assert metrics["trunk_tracking"]["position_error_m"]["final"] == pytest.approx(known.trunk_offset, abs=1e-9)
    assert metrics["trunk_tracking"]["orientation_error_rad"]["max"] == pytest.approx(0.0, abs=1e-9)

    contact = metrics["contact"]
    assert contact["support_margin_m"]["min"] == pytest.approx(known.support_margin)
    assert contact["normal_force_n"]["per_leg"]["leg6"]["max"] == pytest.approx(2500.0)
    assert contact["friction_ratio"]["max"] == pytest.approx(0.6)
    assert contact["fallback_cycles"] == 0

    cylinders = metrics["cylinders"]
    tight = robot.cylinders[7].name
    assert cylinders["worst_stroke_margin"] == {"cylinder": tight, "margin_m": pytest.approx(known.stroke_margin)}
    assert cylinders["max_force_utilization"]["cylinder"] == robot.cylinders[3].name
    assert cylinders["max_force_utilization"]["utilization"] == pytest.approx(known.force_use)
    assert cylinders["samples_outside_stroke"] == 0 and cylinders["samples_over_force"] == 0
    pressures = metrics["pressures"]
    assert pressures["max_pressure_pa"]["cylinder"] == robot.cylinders[11].name
    assert pressures["max_pressure_pa"]["pressure_pa"] == pytest.approx(known.pressure_max)

    levels = metrics["wbc_timing"]["levels"]
    for priority, solve_time in zip(("2", "3", "4"), known.solve_times, strict=True):
        assert levels[priority]["solve_time_s"]["median"] == pytest.approx(solve_time)
        assert levels[priority]["solve_time_s"]["max"] == pytest.approx(solve_time)
    assert metrics["wbc_timing"]["cycle_time_s"]["p99"] == pytest.approx(sum(known.solve_times))

    can = metrics["can_timing"]
    assert can["cylinders_commanded"] == 3 and can["unanswered_setpoints"] == 0
    assert can["setpoint_to_feedback_s"]["median"] == pytest.approx(known.can_latency, abs=2e-6)
    assert can["setpoint_to_feedback_s"]["max"] == pytest.approx(known.can_latency, abs=2e-6)
    assert can["setpoint_period_s"]["median"] == pytest.approx(0.005, abs=2e-6)

    rtf = metrics["real_time_factor"]
    assert rtf["overall"] == pytest.approx(known.real_time_factor, rel=1e-6)
    assert rtf["windowed"]["min"] == pytest.approx(known.real_time_factor, rel=1e-3)

    report = tmp_path / "report"
    for name in ("tracking", "contact", "cylinders", "pressures", "wbc_timing", "can_timing", "real_time_factor"):
        png = report / f"{name}.png"
        assert png.read_bytes()[:8] == PNG_MAGIC, name
        assert f"({name}.png)" in (report / "report.md").read_text()
    assert json.loads((report / "report.json").read_text())["plots"]["tracking"] == "tracking.png"
    markdown = (report / "report.md").read_text()
    assert "| End effector position error rms / p95 / max / final [mm] | 3.00 / 3.00 / 3.00 / 3.00 |" in markdown


def test_metrics_without_ground_truth_use_the_wbc_task_error(known_run) -> None:
    bag, _ = known_run(can_log=False)
    data = read_bag(bag, topics=["/wbc_status", "/end_effector_target"])
    metrics = compute_metrics(data)
    ee = metrics["end_effector_tracking"]
    assert ee["source"].startswith("/wbc_status")
    assert ee["position_error_m"]["max"] == pytest.approx(0.007)
    assert metrics["trunk_tracking"]["recorded"] is False
    assert "/base_state" in metrics["trunk_tracking"]["reason"]
    assert metrics["can_timing"]["recorded"] is False


def test_a_bag_without_the_topics_says_not_recorded(tmp_path) -> None:
    with BagWriter(tmp_path / "bag") as writer:
        for k in range(3):
            msg = JointState(name=["a"], position=[0.1 * k], velocity=[0.0])
            writer.write("/joint_states", "sensor_msgs/msg/JointState", 10**18 + k * 10**7, serialize_message(msg))
    assert main([str(tmp_path / "bag"), "-o", str(tmp_path / "out")]) == 0
    metrics = json.loads((tmp_path / "out" / "report.json").read_text())
    for section in (
        "end_effector_tracking",
        "trunk_tracking",
        "contact",
        "cylinders",
        "pressures",
        "wbc_timing",
        "can_timing",
        "real_time_factor",
    ):
        assert metrics[section]["recorded"] is False, section
        assert "not recorded" in metrics[section]["reason"], section
    assert metrics["bag"]["topics"]["/joint_states"]["count"] == 3
    assert metrics["bag"]["topics"]["/joint_states"]["rate_hz"] == pytest.approx(100.0)
    assert not list((tmp_path / "out").glob("*.png"))
    assert "not recorded: /cylinder_states" in (tmp_path / "out" / "report.md").read_text()


def test_a_cut_can_log_is_reported_not_fatal(known_run, tmp_path) -> None:
    bag, _ = known_run(can_log=False)
    (bag.parent / "can.blf").write_bytes(b"LOGG" + bytes(40))  # a header and nothing else
    metrics = analyze_bag(bag, tmp_path / "out")
    assert metrics["can_timing"]["recorded"] is False
    assert "CAN log" in metrics["can_timing"]["reason"]
    assert math.isclose(metrics["real_time_factor"]["overall"], 0.5, rel_tol=1e-6)
