"""Benchmark (not a test): how fast the planner answers a cancel, while it plans and while it
executes (issue 13: a cancel must answer within a second; a long walk_to used to block it
for over 60 s).

Starts the planner in a process of its own (as deployed) beside the planner tests' stand-in
machine (`test_planner_node.Machine`: a perfect WBC echoing the targets), then `--repeats`
times: a walk_to 19.5 m (seconds of planning) cancelled 0.5 s after it was accepted, and a
turn_in_place cancelled 1 s into its execution. Per case: the time from the cancel request
to its answer and to the goal's result. The reference is the same run's round trip of a
goal that is refused at once (walk_to 1000 km): what DDS and the executors cost anyway.

    python bench/planner_cancel.py [--repeats 5] [--output bench/results/planner_cancel.json]
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

WORKSPACE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(WORKSPACE / "src" / "curtainbot_planner" / "test"))

from test_planner_node import FAST, Machine, walk_goal  # noqa: E402  the tests' stand-in machine

from curtainbot_model.config import default_config_path, load_robot_config  # noqa: E402
from curtainbot_msgs.action import TurnInPlace, WalkTo  # noqa: E402
from curtainbot_planner.planner_config import planner_config_from_dict, unflatten_parameters  # noqa: E402
from curtainbot_planner.whole_body_model import WholeBodyModel  # noqa: E402

RESULTS = WORKSPACE / "bench" / "results" / "planner_cancel.json"


def wait(future, timeout: float) -> float:
    """Seconds until `future` is done (the executor spins in its own thread); inf on timeout."""
    start = time.perf_counter()
    while not future.done():
        if time.perf_counter() - start > timeout:
            return float("inf")
        time.sleep(0.001)
    return time.perf_counter() - start


def goal(client: ActionClient, message, timeout: float = 30.0):
    future = client.send_goal_async(message)
    if wait(future, timeout) == float("inf"):
        raise RuntimeError("no goal response")
    return future.result()


def cancel_times(handle) -> tuple[float, float]:
    """(cancel answered, result received) [s] after the cancel request."""
    start = time.perf_counter()
    cancel = handle.cancel_goal_async()
    result = handle.get_result_async()
    answered = wait(cancel, 60.0)
    wait(result, 60.0)
    return answered, time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args()
    config = planner_config_from_dict(unflatten_parameters(FAST))
    with tempfile.TemporaryDirectory() as directory:
        parameters = Path(directory) / "planner.yaml"
        parameters.write_text(yaml.safe_dump({"planner": {"ros__parameters": unflatten_parameters(FAST)}}))
        process = subprocess.Popen(
            [sys.executable, "-m", "curtainbot_planner.planner_node", "--ros-args", "--params-file", str(parameters)],
            stdout=subprocess.DEVNULL,
        )
        context = Context()
        rclpy.init(context=context)
        node = rclpy.create_node("cancel_bench", context=context)
        machine = Machine(node, WholeBodyModel(load_robot_config(default_config_path()), config.arm))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        thread = threading.Thread(target=executor.spin, daemon=True)
        thread.start()
        rows = {"refused at once (reference)": [], "cancel while planning": [], "cancel while executing": []}
        results = {"while planning: result": [], "while executing: result": []}
        try:
            walk = ActionClient(node, WalkTo, "walk_to")
            turn = ActionClient(node, TurnInPlace, "turn_in_place")
            if not (walk.wait_for_server(timeout_sec=60.0) and turn.wait_for_server(timeout_sec=60.0)):
                raise RuntimeError("the planner's actions did not come up")
            time.sleep(3.0)  # the stand-in's state streams reach the planner
            for _ in range(args.repeats):
                start = time.perf_counter()
                refused = goal(walk, walk_goal(1e6))
                wait(refused.get_result_async(), 30.0)
                rows["refused at once (reference)"].append(time.perf_counter() - start)
                handle = goal(walk, walk_goal(config.walk.max_distance - 0.5))
                time.sleep(0.5)
                answered, finished = cancel_times(handle)
                rows["cancel while planning"].append(answered)
                results["while planning: result"].append(finished)
                handle = goal(turn, TurnInPlace.Goal(angle=0.3))
                deadline = time.perf_counter() + 90.0
                while not handle.accepted and time.perf_counter() < deadline:  # the abandoned plan finishes
                    time.sleep(1.0)
                    handle = goal(turn, TurnInPlace.Goal(angle=0.3))
                time.sleep(1.0)
                answered, finished = cancel_times(handle)
                rows["cancel while executing"].append(answered)
                results["while executing: result"].append(finished)
                time.sleep(2.0)  # the smooth stop
        finally:
            machine.stop()
            process.send_signal(signal.SIGINT)
            process.wait(timeout=20.0)
            executor.shutdown(timeout_sec=5.0)
            node.destroy_node()
            rclpy.shutdown(context=context)
    reference = float(np.median(rows["refused at once (reference)"]))
    table = {**rows, **results}
    print(f"{'case':34s} {'median [s]':>10s} {'max [s]':>9s} {'x reference':>11s}")
    for name, values in table.items():
        median, worst = float(np.median(values)), float(np.max(values))
        print(f"{name:34s} {median:10.3f} {worst:9.3f} {median / reference:11.1f}")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(
        json.dumps(
            {
                "repeats": args.repeats,
                "reference_s": reference,
                "cases": {
                    k: {"median_s": float(np.median(v)), "max_s": float(np.max(v)), "samples": v}
                    for k, v in table.items()
                },
            },
            indent=2,
        )
        + "\n"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
