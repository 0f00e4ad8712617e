"""Benchmark (not a test): command-to-frame latency of hydraulics_driver and the bus-load table.

Runs the driver and the simulated machine in one executor on the virtual bus (as
`hydraulics_sim` does), publishes joint_commands at the set-point rate from a separate
process (as the WBC does; `--publisher executor`: from a node in the same executor), and
measures in the driver the time from a joint_commands message received to its last CAN
frame sent (median, p99), plus the end-to-end time from publishing (the message's stamp)
to its last frame sent. The reference is
the set-point period of the same run (the target: p99 under one period). Then the bus load
per channel of the default layout (worst case from the database, typical from the frames
actually sent in this run), and of the alternative layouts for comparison.

    python bench/hydraulics_latency.py [--seconds 5] [--publisher process|executor] [--output ...]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from curtainbot_hydraulics.bus_layout import LAYOUT_NAMES, build_layout
from curtainbot_hydraulics.bus_load import compute_bus_load, format_bus_load_table
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_node import HydraulicsDriverNode
from curtainbot_hydraulics.simulated_controller import ControllerTiming
from curtainbot_hydraulics.simulated_machine import SimulatedMachineNode
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.msg import JointCommand

RESULTS = Path(__file__).resolve().parent / "results" / "hydraulics.json"


class Sniffer:
    """The latest payload per frame ID, seen through the simulated machine's tap (every frame it
    receives and sends). A third virtual bus per channel with a Notifier would cost every frame
    another copy and every channel another thread: measurement overhead that the deployed
    process does not have."""

    def __init__(self) -> None:
        self.payloads: dict[int, bytes] = {}

    def __call__(self, received: bool, frame) -> None:
        self.payloads[frame[1]] = frame[2]


class BenchDriver(HydraulicsDriverNode):
    """The driver, recording for every command that released frames: now - its stamp (publish to
    sent); and for every set-point cycle, also the ones the token bucket (burst 2 at the set-point
    rate) holds back to the next control tick, received -> sent (`all_cycles`)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.end_to_end: list[float] = []
        self.all_cycles: list[float] = []
        self.deferred = 0

    def joint_commands_callback(self, msg: JointCommand) -> None:
        before = len(self.latencies)
        super().joint_commands_callback(msg)
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if len(self.latencies) > before:
            self.all_cycles.append(self.latencies[-1])
            if stamp:
                self.end_to_end.append(time.time() - stamp)

    def control_timer_callback(self) -> None:
        cycles = self.core.stats["setpoint_cycles"]
        super().control_timer_callback()
        if self.core.stats["setpoint_cycles"] > cycles:  # a held-back command released by the tick
            self.all_cycles.append(self.steady_clock() - self.core.last_command_time)
            self.deferred += 1


def command_message(names, q: np.ndarray) -> JointCommand:
    msg = JointCommand()
    now = time.time()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(now), int((now % 1.0) * 1e9)
    msg.name = list(names)
    msg.position = (q + 0.01 * np.sin(time.monotonic())).tolist()
    msg.velocity = [0.0] * len(names)
    msg.effort = [0.0] * len(names)
    return msg


def publisher_process(rate: float, seconds: float) -> None:
    """`--publish-only`: joint_commands at `rate` around the middle of every joint's range, for `seconds`."""
    robot = load_robot_config(default_config_path())
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])  # the simulated machine starts here
    rclpy.init()
    node = rclpy.create_node("bench_command_publisher")
    publisher = node.create_publisher(JointCommand, "joint_commands", 10)
    node.create_timer(1.0 / rate, lambda: publisher.publish(command_message(robot.joint_names, q)))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + seconds
    try:
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass  # stopped by the benchmark (SIGINT)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def spin_for(executor: SingleThreadedExecutor, seconds: float, until=None) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not (until and until()):
        executor.spin_once(timeout_sec=0.01)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--output", type=Path, default=RESULTS)
    parser.add_argument("--publisher", choices=("process", "executor"), default="process")
    parser.add_argument("--publish-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.publish_only:
        publisher_process(DriverConfig().setpoint_rate, args.seconds)
        return

    defaults = DriverConfig()
    channels = tuple(f"bench_{name}" for name in ("legs_left", "legs_right", "arm"))
    context = Context()
    rclpy.init(context=context)
    sniffer = Sniffer()
    nodes = []
    child = None
    try:
        # Supervision timeouts with room for a shared, loaded machine; the latency is what is measured.
        timing = ControllerTiming(pc_heartbeat_timeout=0.3, setpoint_timeout=0.15)
        sim = SimulatedMachineNode(context=context, config=DriverConfig(channels=channels), timing=timing, tap=sniffer)
        overrides = {"channels": list(channels), "heartbeat_timeout": 0.3, "feedback_timeout": 0.3}
        driver = BenchDriver(context=context, parameter_overrides=overrides)
        nodes = [sim, driver]
        if args.publisher == "executor":
            probe = rclpy.create_node("bench_probe", context=context)
            nodes.append(probe)
        # One executor for the driver and the simulated machine (python-can's virtual bus is in-process).
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        spin_for(executor, 3.0, driver.core.has_complete_feedback)
        q = driver.core.joint_feedback().position
        end_to_end = driver.end_to_end
        if args.publisher == "executor":
            publisher = probe.create_publisher(JointCommand, "joint_commands", 10)
            names = driver.core.robot.joint_names
            probe.create_timer(1.0 / defaults.setpoint_rate, lambda: publisher.publish(command_message(names, q)))
        else:
            child = subprocess.Popen(
                [sys.executable, __file__, "--publish-only", "--seconds", str(args.seconds + 30.0)]
            )
            spin_for(executor, 10.0, lambda: driver.core.latest is not None)  # discovery, first command
        driver.core.request_enable(time.monotonic())
        spin_for(executor, 10.0, lambda: driver.core.machine.label == "ENABLED/ACTIVE")
        if driver.core.machine.label != "ENABLED/ACTIVE":
            raise SystemExit(f"driver did not become active: {driver.core.machine.label} {driver.core.machine.faults}")
        driver.latencies.clear()
        driver.all_cycles.clear()
        driver.deferred = 0
        commands_before = driver.core.stats["setpoint_cycles"]
        trips_before = driver.core.stats["watchdog_trips"]
        spin_for(executor, args.seconds)
        cycles = driver.core.stats["setpoint_cycles"] - commands_before
        trips = driver.core.stats["watchdog_trips"] - trips_before
        latencies = np.array(driver.latencies) * 1e6
        all_cycles = np.array(driver.all_cycles) * 1e6
        deferred = driver.deferred
        e2e = np.array(end_to_end[-latencies.size :]) * 1e6
        payloads = dict(sniffer.payloads)
    finally:
        if child is not None:
            child.send_signal(signal.SIGINT)
            try:
                child.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.shutdown(context=context)

    core_us = core_command_latency(driver.core.robot, driver.core.codec)
    period_us = 1e6 / defaults.setpoint_rate
    load_average = os.getloadavg()[0]
    median, p99 = float(np.median(latencies)), float(np.percentile(latencies, 99))
    print(
        f"command-to-frame latency over {latencies.size} commands at {defaults.setpoint_rate:.0f} Hz "
        f"({cycles} set-point cycles in {args.seconds:.0f} s, {trips} watchdog trips; publisher: {args.publisher})"
    )
    print(f"{'':<28} {'median us':>10} {'p99 us':>10} {'p99 / period':>13}")
    print(f"{'reference: set-point period':<28} {period_us:>10.0f} {period_us:>10.0f} {1.0:>13.2f}")
    print(f"{'driver (received -> sent)':<28} {median:>10.0f} {p99:>10.0f} {p99 / period_us:>13.2f}")
    if all_cycles.size:
        all_median, all_p99 = float(np.median(all_cycles)), float(np.percentile(all_cycles, 99))
        print(
            f"{'every cycle (incl. held)':<28} {all_median:>10.0f} {all_p99:>10.0f} {all_p99 / period_us:>13.2f}"
            f"   ({deferred} of {all_cycles.size} held back by the token bucket to the next tick)"
        )
    print(
        f"{'core only (map + encode)':<28} {np.median(core_us):>10.0f} {np.percentile(core_us, 99):>10.0f} "
        f"{np.percentile(core_us, 99) / period_us:>13.2f}"
    )
    print(f"(1-minute load average of this machine: {load_average:.1f} on {os.cpu_count()} cores)")
    if e2e.size:
        e2e_median, e2e_p99 = float(np.median(e2e)), float(np.percentile(e2e, 99))
        print(f"{'end to end (DDS + driver)':<28} {e2e_median:>10.0f} {e2e_p99:>10.0f} {e2e_p99 / period_us:>13.2f}")

    def typical_payload(message, counter: int) -> bytes:
        """The frame this run sent last, with the counter (and so the checksum) of `counter`."""
        data = payloads.get(message.frame_id)
        if data is None:
            return bytes(message.length)
        decoded = driver.core.codec.decode(message.frame_id, data)
        return driver.core.codec.encode(message.name, decoded.signals, counter)

    database = driver.core.codec.database
    names = driver.core.robot.cylinder_names
    layout = build_layout(defaults.layout, names, defaults.bitrate, defaults.fd, defaults.data_bitrate)
    loads = compute_bus_load(database, layout, defaults.setpoint_rate, defaults.feedback_rate, typical_payload)
    print(
        f"\nbus load, default layout {defaults.layout} (worst case with bit stuffing; typical from this run's frames)"
    )
    print(format_bus_load_table(loads, defaults.max_bus_load))
    alternatives = []
    for name, fd, data_bitrate in [(n, False, 0) for n in LAYOUT_NAMES if n != defaults.layout] + [
        ("legs_arm", True, 2_000_000),
        ("single", True, 5_000_000),
    ]:
        alt = compute_bus_load(
            database, build_layout(name, names, defaults.bitrate, fd, data_bitrate), 200.0, 200.0, typical_payload
        )
        print(f"\nalternative: {name}, {'CAN FD ' + str(data_bitrate // 1000) + ' kbit/s data' if fd else 'classic'}")
        print(format_bus_load_table(alt, defaults.max_bus_load))
        alternatives.append({"layout": name, "fd": fd, "channels": [_row(ld) for ld in alt]})

    results = {
        "latency_median_us": round(median, 1),
        "latency_p99_us": round(p99, 1),
        "latency_samples": int(latencies.size),
        "setpoint_cycles": int(cycles),
        "publisher": args.publisher,
        "watchdog_trips": int(trips),
        "setpoint_rate_hz": defaults.setpoint_rate,
        "setpoint_period_us": period_us,
        "latency_p99_over_period": round(p99 / period_us, 4),
        "all_cycles_median_us": round(float(np.median(all_cycles)), 1) if all_cycles.size else None,
        "all_cycles_p99_us": round(float(np.percentile(all_cycles, 99)), 1) if all_cycles.size else None,
        "held_back_cycles": int(deferred),
        "core_median_us": round(float(np.median(core_us)), 1),
        "core_p99_us": round(float(np.percentile(core_us, 99)), 1),
        "load_average": round(load_average, 2),
        "end_to_end_median_us": round(float(np.median(e2e)), 1) if e2e.size else None,
        "end_to_end_p99_us": round(float(np.percentile(e2e, 99)), 1) if e2e.size else None,
        "layout": defaults.layout,
        "channels": [_row(ld) for ld in loads],
        "alternative_layouts": alternatives,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2) + "\n")
    print(f"\nwritten {args.output}")


def core_command_latency(robot, codec, samples: int = 500) -> np.ndarray:
    """[us] HydraulicsDriverCore.handle_command alone (validation, mapping, 30 frames encoded), no ROS, no bus."""
    from curtainbot_hydraulics.driver_core import HydraulicsDriverCore
    from curtainbot_hydraulics.driver_state_machine import DriverState

    core = HydraulicsDriverCore(DriverConfig(), robot, codec, 0.0)
    core.machine.state, core.machine.holding = DriverState.ENABLED, False  # as if enabled and active
    names = list(robot.joint_names)
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    zeros = [0.0] * 24
    times = []
    for k in range(samples):
        now = 1.0 + k / DriverConfig().setpoint_rate
        start = time.perf_counter()
        frames = core.handle_command(names, (q + 1e-3 * np.sin(k)).tolist(), zeros, zeros, now)
        times.append(time.perf_counter() - start)
        assert len(frames) == 30
    return np.array(times) * 1e6


def _row(load) -> dict:
    return {
        "channel": load.channel,
        "bitrate": load.bitrate,
        "fd": load.fd,
        "data_bitrate": load.data_bitrate,
        "worst_case_load": round(load.worst_case_load, 4),
        "typical_load": round(load.typical_load, 4),
    }


if __name__ == "__main__":
    main()
