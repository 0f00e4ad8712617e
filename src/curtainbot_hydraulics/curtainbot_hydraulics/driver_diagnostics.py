"""The driver's diagnostics (diagnostic_msgs entries as plain data): state, limits, one per channel."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from curtainbot_hydraulics.driver_state_machine import DriverState
from curtainbot_hydraulics.episodes import ERROR, OK, WARN
from curtainbot_hydraulics.protocol import AxisState

if TYPE_CHECKING:
    from curtainbot_hydraulics.driver_core import HydraulicsDriverCore

CHANNEL_COUNTERS = (
    "rx",
    "tx",
    "unknown_ids",
    "malformed",
    "checksum_errors",
    "lost_frames",
    "unexpected",
    "bus_errors",
    "send_errors",
    "reopens",
)


@dataclass(frozen=True)
class DiagnosticEntry:
    name: str
    level: int
    message: str
    values: dict[str, str]


def _state_name(state: int) -> str:
    return AxisState(state).name if state in AxisState._value2member_map_ else str(state)


def build_diagnostics(core: HydraulicsDriverCore, now: float) -> list[DiagnosticEntry]:
    m, stats, config = core.machine, core.stats, core.config
    level = ERROR if m.state in (DriverState.FAULT, DriverState.ESTOP) else OK
    if m.state == DriverState.ENABLED and m.holding and stats["watchdog_trips"]:
        level = max(level, WARN)
    faults = "; ".join(f.describe() for f in m.faults)
    command_age = now - core.last_command_time
    entries = [
        DiagnosticEntry(
            "hydraulics_driver: state",
            level,
            m.label + (f": {faults}" if faults else ""),
            {
                "state": m.label,
                "device_command": m.device_command.name,
                "enable_required": str(m.enable_required),
                "faults": faults,
                "command_age_s": f"{command_age:.4f}" if math.isfinite(command_age) else "never",
                "command_timeout_s": f"{config.effective_command_timeout:.4f}",
                "watchdog_trips": str(stats["watchdog_trips"]),
                "rejected_commands": str(stats["rejected_commands"]),
                "stale_commands": str(stats["stale_commands"]),
                "last_rejection": core.last_rejection,
                "setpoint_cycles": str(stats["setpoint_cycles"]),
            },
        )
    ]
    clamp_text = "; ".join(core.last_clamps[:6]) + (" ..." if len(core.last_clamps) > 6 else "")
    saturated = ", ".join(core.last_saturated)
    entries.append(
        DiagnosticEntry(
            "hydraulics_driver: limits",
            WARN if (core.last_clamps or core.last_saturated) else OK,
            (f"clamped: {clamp_text}" if clamp_text else "no clamp")
            + (f"; torque saturated: {saturated}" if saturated else ""),
            {
                "clamps": str(len(core.last_clamps)),
                "clamped": clamp_text,
                "largest_extension_clamp_m": f"{core.largest_clamp:.4f}",
                "clamp_warning_margin_m": f"{config.clamp_warning_margin:.4f}",
                "large_clamps": str(stats["large_clamps"]),
                "saturated_modules": saturated,
                "clamped_commands": str(stats["clamped_commands"]),
            },
        )
    )
    for k, channel in enumerate(core.layout.channels):
        s = core.channel_stats[k]
        load = core.bus_loads[k]
        last = core.monitor.heartbeat_time[k]
        down = core.bus_down[k]
        channel_level = ERROR if down else (WARN if load.worst_case_load > config.max_bus_load else OK)
        entries.append(
            DiagnosticEntry(
                f"hydraulics_driver: can {channel.name}",
                channel_level,
                f"bus down: {down}" if down else "ok",
                {
                    "channel": config.channels[k],
                    "bitrate": str(channel.bitrate),
                    "fd": str(channel.fd),
                    "worst_case_load": f"{load.worst_case_load:.3f}",
                    "heartbeat_age_s": f"{now - last:.4f}" if last is not None else "never",
                    "controller_state": _state_name(core.monitor.controller_state[k]),
                    "supply_pressure_pa": f"{core.monitor.supply_pressure[k]:.0f}",
                    **{key: str(s[key]) for key in CHANNEL_COUNTERS},
                },
            )
        )
    if core.gripper is not None:
        g = core.gripper.status(now)
        gripper_faulted = any(f.source == "gripper" for f in m.faults)
        entries.append(
            DiagnosticEntry(
                "hydraulics_driver: gripper",
                ERROR if gripper_faulted else OK,
                ("holding" if g.holding else "not holding") + f", vacuum {g.vacuum:.0f} Pa",
                {
                    "channel": core.layout.channels[core.gripper.channel].name,
                    "suction_commanded": str(g.suction_commanded),
                    "suction_on": str(g.suction_on),
                    "vacuum_pa": f"{g.vacuum:.0f}",
                    "hold_threshold_pa": f"{g.hold_threshold:.0f}",
                    "panel_present": str(g.panel_present),
                    "feedback_age_s": f"{g.feedback_age:.4f}" if math.isfinite(g.feedback_age) else "never",
                },
            )
        )
    return entries
