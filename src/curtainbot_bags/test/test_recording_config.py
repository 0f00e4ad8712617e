"""config/recording.yaml and its validation: the defaults the node reads, the errors that
name the bad entry; and the cores import no rclpy (only the two nodes do)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import curtainbot_bags
from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.recorder_node import bag_path
from curtainbot_bags.recording_config import (
    RecordingConfig,
    default_recording_config_path,
    load_recording_config,
    parse_recording_config,
)

CORES = (
    "bag_reader",
    "bag_writer",
    "typestore",
    "metrics",
    "plots",
    "analysis",
    "can_log",
    "replay",
    "recording_config",
    "wbc_regression",
)
NODES = {"recorder_node.py", "replay_node.py"}
WORKSPACE_CONFIG = Path(__file__).resolve().parents[3] / "config" / "recording.yaml"


def test_the_installed_file_is_the_workspace_config() -> None:
    assert default_recording_config_path().read_text() == WORKSPACE_CONFIG.read_text()
    config = load_recording_config(default_recording_config_path())
    assert config.storage == "mcap" and config.qos_depth >= 1000  # 2 s at 500 Hz at the least
    assert config.topic_types()["/cylinder_states"] == "curtainbot_msgs/msg/CylinderStates"
    assert config.topic_types()["/sim/foot_positions"] == "geometry_msgs/msg/PoseArray"
    assert config.topic_types()["/driver_status"] == "curtainbot_msgs/msg/DriverStatus"  # the fault scenarios'
    assert config.topic_types()["/imu/data"] == "sensor_msgs/msg/Imu"
    assert config.topic_types()["/estimation/base_state"] == "nav_msgs/msg/Odometry"  # the shadow estimator's
    assert config.topic_types()["/total_station/suction_prism"] == "geometry_msgs/msg/PointStamped"
    assert config.topic_types()["/estimation/suction_prism"] == "geometry_msgs/msg/PointStamped"  # the docking's input
    assert len(config.topics) == 21
    assert config.topic_types()["/total_station/prism"] == "geometry_msgs/msg/PointStamped"  # the fix, for replays


def test_bag_names() -> None:
    config = RecordingConfig(output_dir="runs/x", topics=("/a",))
    assert bag_path(config, now=0.0) == Path("runs/x/curtainbot_19700101T000000Z")
    assert bag_path(RecordingConfig(output_dir="o", bag_name="b", topics=("/a",))) == Path("o/b")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"topics": ["/a", "/b"], "types": ["std_msgs/msg/String"]}, "1 entries for 2 topics"),
        ({"topics": ["joint_states"]}, "absolute name"),
        ({"topics": ["/a", "/a"]}, "duplicates"),
        ({"topics": ["/a"], "types": ["std_msgs/String"]}, "package/msg/Name"),
        ({"topics": []}, "nothing to record"),
        ({"storage": "rosbag1"}, "mcap, sqlite3"),
        ({"qos_depth": 0}, "at least 1"),
        ({"graph_poll_period": 0.0}, "positive"),
        ({"topic": ["/a"]}, "unknown parameters ['topic']"),
    ],
)
def test_bad_entries_are_named(changes: dict, message: str) -> None:
    raw = yaml.safe_load(WORKSPACE_CONFIG.read_text())["bag_recorder"]["ros__parameters"]
    if "topics" in changes and "types" not in changes:
        raw.pop("types")
    raw.update(changes)
    with pytest.raises(BagsError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_recording_config(raw)


def test_an_empty_type_list_means_all_from_the_graph() -> None:
    config = parse_recording_config({"topics": ["/a", "/b"]})
    assert config.topic_types() == {"/a": "", "/b": ""}


def test_the_cores_import_no_rclpy() -> None:
    imports = ";".join(f"import curtainbot_bags.{name}" for name in CORES)
    code = f"import sys;{imports};print('rclpy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
    package = Path(curtainbot_bags.__file__).parent
    users = {p.name for p in package.glob("*.py") if "import rclpy" in p.read_text() or "from rclpy" in p.read_text()}
    assert users == NODES
