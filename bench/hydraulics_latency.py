"""Benchmark (not a test): command-to-frame latency of hydraulics_driver and the bus-load table.

Runs the driver and the simulated machine in one executor on the virtual bus, publishes
joint_commands at the set-point rate, and measures in the driver the time from a
joint_commands message received to its last CAN frame sent (median, p99), plus the end-to-
end time from publishing to the last frame seen by a sniffer on the bus. The reference is
the set-point period of the same run (the target: p99 under one period). Then the bus load
per channel of the default layout (worst case from the database, typical from the frames
actually sent in this run), and of the alternative layouts for comparison.

    python bench/hydraulics_latency.py [--seconds 5] [--output bench/results/hydraulics.json]
"""

from __future__ import annotations

import argparse
import json
import os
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
from curtainbot_msgs.msg import JointCommand

RESULTS = Path(__file__).resolve().parent / "results" / "hydraulics.json"


class Sniffer:
    """Sees the bus through the simulated machine's tap: every frame it receives (the driver's,
    with python-can's send timestamp) and sends. A third virtual bus per channel with a Notifier
    would cost every frame another copy and every channel another thread: measurement overhead
    that the deployed process does not have."""

    def __init__(self) -> None:
        self.last_setpoint_time = 0.0  # [s] time.time() of the latest set-point frame
        self.payloads: dict[int, bytes] = {}

    def __call__(self, received: bool, frame) -> None:
        frame_id, data = frame[1], frame[2]
        self.payloads[frame_id] = data
        if received and 0x200 <= frame_id < 0x280:
            self.last_setpoint_time = frame.timestamp


def spin_for(executor: SingleThreadedExecutor, seconds: float, until=None) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not (until and until()):
        executor.spin_once(timeout_sec=0.01)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args()

    defaults = DriverConfig()
    channels = tuple(f"bench_{name}" for name in ("legs_left", "legs_right", "arm"))
    context = Context()
    rclpy.init(context=context)
    sniffer = Sniffer()
    nodes = []
    try:
        # Supervision timeouts with room for a shared, loaded machine; the latency is what is measured.
        timing = ControllerTiming(pc_heartbeat_timeout=0.3, setpoint_timeout=0.15)
        sim = SimulatedMachineNode(context=context, config=DriverConfig(channels=channels), timing=timing, tap=sniffer)
        overrides = {"channels": list(channels), "heartbeat_timeout": 0.3, "feedback_timeout": 0.3}
        driver = HydraulicsDriverNode(context=context, parameter_overrides=overrides)
        probe = rclpy.create_node("bench_probe", context=context)
        nodes = [sim, driver, probe]
        # One executor for the driver, the simulated machine and the publisher: python-can's virtual
        # bus is in-process, and a second Python thread would only contend for the GIL.
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        spin_for(executor, 3.0, driver.core.has_complete_feedback)
        q = driver.core.joint_feedback().position
        publisher = probe.create_publisher(JointCommand, "joint_commands", 10)
        end_to_end: list[float] = []
        published = {"t": 0.0, "last_seen": 0.0}

        def publish() -> None:
            seen = sniffer.last_setpoint_time
            if published["t"] and seen > published["t"] and seen != published["last_seen"]:
                end_to_end.append(seen - published["t"])
                published["last_seen"] = seen
            msg = JointCommand()
            msg.name = list(driver.core.robot.joint_names)
            msg.position = (q + 0.01 * np.sin(time.monotonic())).tolist()
            msg.velocity = [0.0] * 24
            msg.effort = [0.0] * 24
            published["t"] = time.time()
            publisher.publish(msg)

        probe.create_timer(1.0 / defaults.setpoint_rate, publish)
        driver.core.request_enable(time.monotonic())
        spin_for(executor, 3.0, lambda: driver.core.machine.label == "ENABLED/ACTIVE")
        if driver.core.machine.label != "ENABLED/ACTIVE":
            raise SystemExit(f"driver did not become active: {driver.core.machine.label} {driver.core.machine.faults}")
        driver.latencies.clear()
        commands_before = driver.core.stats["setpoint_cycles"]
        trips_before = driver.core.stats["watchdog_trips"]
        spin_for(executor, args.seconds)
        cycles = driver.core.stats["setpoint_cycles"] - commands_before
        trips = driver.core.stats["watchdog_trips"] - trips_before
        latencies = np.array(driver.latencies) * 1e6
        e2e = np.array(end_to_end) * 1e6
        payloads = dict(sniffer.payloads)
    finally:
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.shutdown(context=context)

    core_us = core_command_latency(driver.core.robot, driver.core.codec)
    period_us = 1e6 / defaults.setpoint_rate
    load_average = os.getloadavg()[0]
    median, p99 = float(np.median(latencies)), float(np.percentile(latencies, 99))
    print(
        f"command-to-frame latency over {latencies.size} commands at {defaults.setpoint_rate:.0f} Hz "
        f"({cycles} set-point cycles in {args.seconds:.0f} s, {trips} watchdog trips)"
    )
    print(f"{'':<28} {'median us':>10} {'p99 us':>10} {'p99 / period':>13}")
    print(f"{'reference: set-point period':<28} {period_us:>10.0f} {period_us:>10.0f} {1.0:>13.2f}")
    print(f"{'driver (received -> sent)':<28} {median:>10.0f} {p99:>10.0f} {p99 / period_us:>13.2f}")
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
        "watchdog_trips": int(trips),
        "setpoint_rate_hz": defaults.setpoint_rate,
        "setpoint_period_us": period_us,
        "latency_p99_over_period": round(p99 / period_us, 4),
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
