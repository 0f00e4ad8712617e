"""curtainbot_msgs: every message and action imports, is documented, and round-trips
through a real publisher / subscriber and action server / client over DDS on localhost."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import filled_message, spin_until

WORKSPACE = Path(__file__).resolve().parents[1]
INTERFACE_DIR = WORKSPACE / "src" / "curtainbot_msgs"
MESSAGES = sorted(p.stem for p in (INTERFACE_DIR / "msg").glob("*.msg"))
ACTIONS = sorted(p.stem for p in (INTERFACE_DIR / "action").glob("*.action"))
DESIGN_TOPICS = {  # design card's interface table: topic -> message
    "trunk_target": "TrunkTarget",
    "end_effector_target": "EndEffectorTarget",
    "swing_foot_targets": "SwingFootTargets",
    "joint_commands": "JointCommand",
    "wbc_status": "WbcStatus",
    "cylinder_states": "CylinderStates",
}


def test_design_interfaces_exist() -> None:
    assert set(DESIGN_TOPICS.values()) <= set(MESSAGES)
    assert {"InstallPanel", "TurnInPlace", "WalkTo"} <= set(ACTIONS)


def test_install_panel_goal_commands_the_walk_and_the_angle_adjustment() -> None:
    """The operator's scenario fields: walk while installing, and the panel's angle change."""
    from curtainbot_msgs.action import InstallPanel

    fields = InstallPanel.Goal.get_fields_and_field_types()
    assert fields["walk_while_installing"] == "boolean"
    assert fields["walk_velocity"] == "geometry_msgs/Twist"
    assert fields["angle_adjustment"] == "geometry_msgs/Vector3"
    assert InstallPanel.Goal().angle_adjustment.z == 0.0  # default: no adjust phase


@pytest.mark.parametrize(
    "path",
    sorted((INTERFACE_DIR / "msg").glob("*.msg")) + sorted((INTERFACE_DIR / "action").glob("*.action")),
    ids=lambda p: p.name,
)
def test_every_field_is_documented(path: Path) -> None:
    """Each field line is preceded by a comment (its meaning, unit and frame)."""
    lines = path.read_text().splitlines()
    for number, line in enumerate(lines):
        if line.strip() and not line.startswith("#") and line != "---" and "=" not in line:
            previous = [text for text in lines[:number] if text.strip()]
            assert previous and (previous[-1].startswith("#") or previous[-1] == "---" or "=" in previous[-1]), (
                f"{path.name}:{number + 1} {line!r} has no comment above it"
            )


@pytest.mark.parametrize(
    "name", ["TrunkTarget", "EndEffectorTarget", "SwingFootTargets", "JointCommand", "WbcStatus", "CylinderStates"]
)
def test_top_level_messages_are_stamped(name: str) -> None:
    import curtainbot_msgs.msg as msgs

    assert getattr(msgs, name).get_fields_and_field_types()["header"] == "std_msgs/Header"


def test_swing_foot_targets_has_six_legs() -> None:
    from curtainbot_msgs.msg import SwingFootTargets

    assert len(SwingFootTargets().feet) == 6


@pytest.mark.ros
@pytest.mark.timeout(60)
def test_messages_round_trip_over_dds(ros_context) -> None:
    """Publish a fully filled instance of every message; the subscriber gets it unchanged."""
    import curtainbot_msgs.msg as msgs

    publisher_node = rclpy.create_node("roundtrip_publisher", context=ros_context)
    subscriber_node = rclpy.create_node("roundtrip_subscriber", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(publisher_node)
    executor.add_node(subscriber_node)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    try:
        for name in MESSAGES:
            message_class = getattr(msgs, name)
            sent = filled_message(message_class)
            received: list = []
            topic = f"roundtrip_{re.sub(r'(?<!^)(?=[A-Z])', '_', name).lower()}"
            subscription = subscriber_node.create_subscription(message_class, topic, received.append, qos)
            publisher = publisher_node.create_publisher(message_class, topic, qos)
            assert spin_until(executor, lambda p=publisher: p.get_subscription_count() > 0, 10.0), f"{name}: no match"
            publisher.publish(sent)
            assert spin_until(executor, lambda r=received: bool(r), 10.0), f"{name}: nothing received"
            assert received[0] == sent, f"{name}: received {received[0]} != sent {sent}"
            assert received[0] != message_class(), f"{name}: the filled message equals the default"
            publisher_node.destroy_publisher(publisher)
            subscriber_node.destroy_subscription(subscription)
    finally:
        executor.shutdown()
        publisher_node.destroy_node()
        subscriber_node.destroy_node()


@pytest.mark.ros
@pytest.mark.timeout(60)
@pytest.mark.parametrize("name", ACTIONS)
def test_actions_round_trip_over_dds(ros_context, name: str) -> None:
    """Goal accepted, feedback and result delivered unchanged; a second goal is rejected."""
    import curtainbot_msgs.action as actions

    action_type = getattr(actions, name)
    sent_feedback = filled_message(action_type.Feedback, seed=3)
    sent_result = filled_message(action_type.Result, seed=5)
    sent_goal = filled_message(action_type.Goal, seed=2)
    goals_seen: list = []

    def goal_callback(goal) -> GoalResponse:
        # Accept exactly the filled goal; reject anything else (the rejection path).
        return GoalResponse.ACCEPT if goal == sent_goal else GoalResponse.REJECT

    def execute_callback(goal_handle):
        goals_seen.append(goal_handle.request)
        goal_handle.publish_feedback(sent_feedback)
        goal_handle.succeed()
        return sent_result

    server_node = rclpy.create_node("action_server", context=ros_context)
    client_node = rclpy.create_node("action_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(server_node)
    executor.add_node(client_node)
    server = ActionServer(
        server_node,
        action_type,
        f"roundtrip_{name.lower()}",
        execute_callback,
        goal_callback=goal_callback,
        cancel_callback=lambda _: CancelResponse.ACCEPT,
    )
    client = ActionClient(client_node, action_type, f"roundtrip_{name.lower()}")
    feedback: list = []
    try:
        assert spin_until(executor, client.server_is_ready, 10.0)
        send = client.send_goal_async(sent_goal, feedback_callback=lambda msg: feedback.append(msg.feedback))
        assert spin_until(executor, send.done, 10.0)
        goal_handle = send.result()
        assert goal_handle.accepted
        result_future = goal_handle.get_result_async()
        assert spin_until(executor, result_future.done, 10.0)
        assert result_future.result().result == sent_result
        assert spin_until(executor, lambda: bool(feedback), 5.0)
        assert feedback[0] == sent_feedback
        assert goals_seen == [sent_goal]

        rejected = client.send_goal_async(filled_message(action_type.Goal, seed=9))
        assert spin_until(executor, rejected.done, 10.0)
        assert not rejected.result().accepted
    finally:
        client.destroy()
        server.destroy()
        executor.shutdown()
        server_node.destroy_node()
        client_node.destroy_node()
