"""The release gate: the panel may be let go only when the mount carries it.

Suction off is requested only when every condition holds at once: the machine follows the
plan (driver ENABLED and active, no latched fault, WBC controlling: `machine_problem`),
ee_link is at the mark within the release phase's tolerances as measured (base_state and
joint_states through the model, not the plan), and the arm carries at most
`max_carried_fraction` of the panel's mass (`carried_payload_mass`: the rest is on the
mount's clips). The refusal says which condition failed, with the numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ReleaseEvidence:
    machine_problem: str  # "" when the machine follows the plan
    position_error: float  # [m] measured ee_link to the mark (inf: no measurement)
    orientation_error: float  # [rad]
    carried_mass: float | None  # [kg] the arm's load from its efforts (None: no efforts)
    panel_mass: float  # [kg]


def release_refusal(
    evidence: ReleaseEvidence, position_tolerance: float, orientation_tolerance: float, max_carried_fraction: float
) -> str:
    """Why the release must not happen now, or "" when it may."""
    if evidence.machine_problem:
        return f"the machine is not following: {evidence.machine_problem}"
    if not (math.isfinite(evidence.position_error) and math.isfinite(evidence.orientation_error)):
        return "no measured ee_link pose (base_state / joint_states stale)"
    if evidence.position_error > position_tolerance or evidence.orientation_error > orientation_tolerance:
        return (
            f"ee_link {evidence.position_error * 1000:.1f} mm, {math.degrees(evidence.orientation_error):.2f} deg "
            f"from the mark (tolerance {position_tolerance * 1000:.1f} mm, "
            f"{math.degrees(orientation_tolerance):.2f} deg)"
        )
    if evidence.panel_mass > 0.0:
        if evidence.carried_mass is None or not math.isfinite(evidence.carried_mass):
            return "no arm joint efforts: the mount's load is unknown"
        if evidence.carried_mass > max_carried_fraction * evidence.panel_mass:
            return (
                f"the arm still carries {evidence.carried_mass:.0f} kg of {evidence.panel_mass:.0f} kg: "
                "the mount has not taken the panel"
            )
    return ""
