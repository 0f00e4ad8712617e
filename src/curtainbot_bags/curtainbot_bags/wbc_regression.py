"""`wbc_regression`: re-run the WBC core over a bag's recorded inputs and compare its output
with the recorded /joint_commands, field by field (max and RMS differences), pass or fail
against tolerances.

    wbc_regression BAG [--tolerance effort=0.05] [--free-running] [--strict] [--skip 10]

For each recorded command, the inputs that were latest at that moment are the last message
of each input topic received before it (log time); the cycle runs exactly as in the node
(curtainbot_wbc.control_cycle: stale check against the command's stamp, conversions,
posture reference from the first usable cycle, step or hold).

State. The WBC integrates desired joint positions and velocities from cycle to cycle. By
default every cycle starts from the desired state the recording holds, the previous
recorded command of a solved cycle (a hold does not advance the integration), so each
cycle is compared on its own and one difference does not spread to the following ones;
the first command starts as the node's first cycle does (from the measured state).
--free-running lets the controller integrate by itself from the first command instead.
Either is exact for a bag that covers the WBC's start (the recorder started first, as the
bringup does); for a bag that starts later, the posture reference and the integration are
not known, and --skip leaves the first commands out of the comparison.

Input race. The recorder and the WBC receive the same messages, but not in exactly the
same order: an input can reach the recorder before a command although the WBC had not
taken it yet, or the other way round. A cycle that does not match with the latest inputs
is tried again with one input topic shifted by one message (earlier or later); a match that
way counts as `matched_shifted` (reported, not a failure). --strict disables the retry (so
does the first cycle, which has no desired state to restart from).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from curtainbot_bags.bag_reader import Bag, TopicData, read_bag
from curtainbot_bags.exceptions import BagsError
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_wbc.config import WbcConfig, default_wbc_config_path, load_wbc_config
from curtainbot_wbc.control_cycle import INPUTS, ControlCycle
from curtainbot_wbc.controller import WbcCommand, WholeBodyController

COMMAND_TOPIC = "/joint_commands"
STATUS_TOPIC = "/wbc_status"
INPUT_TOPICS = {name: f"/{name}" for name in INPUTS}
FIELDS = ("position", "velocity", "acceleration", "effort")
DEFAULT_TOLERANCES = {  # [rad], [rad/s], [rad/s^2], [N m]: same code, same inputs: differences are rounding
    "position": 1e-6,
    "velocity": 1e-5,
    "acceleration": 1e-3,
    "effort": 1e-2,
}


@dataclass
class FieldDifference:
    max_abs: float  # over all compared cycles and joints, in the field's unit
    rms: float
    tolerance: float
    worst_cycle: int  # index of the recorded command
    worst_joint: str


@dataclass
class RegressionResult:
    commands: int  # recorded joint_commands
    compared: int
    skipped: int
    matched: int  # with the latest inputs
    matched_shifted: int  # with one input shifted by one message (recorder/WBC race)
    mismatched: int
    fields: dict[str, FieldDifference]
    mismatched_cycles: list[int] = field(default_factory=list)  # recorded command indices (first 20)
    fallback_disagreements: int = 0  # cycles where the recorded wbc_status says otherwise about holding
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.compared > 0 and self.mismatched == 0

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "passed": self.passed}


def _canonical(message: object, order: np.ndarray) -> dict[str, np.ndarray]:
    return {name: np.asarray(getattr(message, name), dtype=float)[order] for name in FIELDS}


def _output(command: WbcCommand) -> dict[str, np.ndarray]:
    return {
        "position": command.joint_positions,
        "velocity": command.joint_velocities,
        "acceleration": command.joint_accelerations,
        "effort": command.joint_torques,
    }


def _differences(ours: dict[str, np.ndarray], recorded: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {name: np.abs(ours[name] - recorded[name]) for name in FIELDS}


def _within(differences: dict[str, np.ndarray], tolerances: dict[str, float]) -> bool:
    return all(bool(np.all(differences[name] <= tolerances[name])) for name in FIELDS)


def _stamp(message: object) -> float:
    return message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec


class _Inputs:
    """The input topics' messages, indexed by log time."""

    def __init__(self, bag: Bag) -> None:
        self.topics: dict[str, TopicData] = {}
        for name, topic in INPUT_TOPICS.items():
            data = bag.get(topic)
            if data is not None:
                self.topics[name] = data

    def latest(self, log_time_ns: int) -> dict[str, int]:
        """Input name -> index of its last message received at or before log_time_ns."""
        indices = {}
        for name, data in self.topics.items():
            index = int(np.searchsorted(data.log_time_ns, log_time_ns, side="right")) - 1
            if index >= 0:
                indices[name] = index
        return indices

    def messages(self, indices: dict[str, int]) -> dict[str, object]:
        return {name: self.topics[name].messages[index] for name, index in indices.items()}

    def shifted(self, indices: dict[str, int]) -> list[dict[str, int]]:
        """The alternatives with one topic one message earlier or later."""
        alternatives = []
        for name, data in self.topics.items():
            current = indices.get(name, -1)
            for step in (-1, 1):
                candidate = current + step
                if 0 <= candidate < len(data):
                    alternatives.append({**indices, name: candidate})
                elif candidate == -1 and name in indices:
                    alternatives.append({k: v for k, v in indices.items() if k != name})
        return alternatives


def run_wbc_regression(
    bag: Bag | str | Path,
    *,
    robot: RobotConfig | None = None,
    config: WbcConfig | None = None,
    tolerances: dict[str, float] | None = None,
    free_running: bool = False,
    strict: bool = False,
    skip: int = 0,
) -> RegressionResult:
    """Re-run the WBC over the bag's inputs and compare with its /joint_commands (see the
    module docstring). `config`: the WBC config the node ran with (default: the installed
    wbc.yaml); its rate and stale_timeout must be the node's."""
    if not isinstance(bag, Bag):
        bag = read_bag(bag, topics=[*INPUT_TOPICS.values(), COMMAND_TOPIC, STATUS_TOPIC])
    robot = robot if robot is not None else load_robot_config(default_config_path())
    config = config if config is not None else load_wbc_config(default_wbc_config_path())
    tolerances = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    unknown = set(tolerances) - set(FIELDS)
    if unknown:
        raise BagsError(f"tolerances for unknown fields {sorted(unknown)}; fields are {', '.join(FIELDS)}")
    commands = bag.get(COMMAND_TOPIC)
    if commands is None:
        raise BagsError(f"{bag.path}: no {COMMAND_TOPIC} recorded: nothing to compare")
    inputs = _Inputs(bag)
    notes = [f"{INPUT_TOPICS[name]} not recorded" for name in INPUTS if name not in inputs.topics]
    joint_names = robot.joint_names
    controller = WholeBodyController(robot, config)
    cycle = ControlCycle(controller)
    stamps = commands.stamp()
    if len(stamps) > 2:
        period = float(np.median(np.diff(stamps)))
        if period > 0 and abs(period * config.rate - 1.0) > 0.02:
            notes.append(
                f"commands come every {period * 1e3:.2f} ms but the config's rate is {config.rate:g} Hz: "
                "the integration will not match (give the node's rate)"
            )
    status = bag.get(STATUS_TOPIC)
    holding_by_stamp = {} if status is None else {_stamp(m): bool(m.fallback_active) for m in status.messages}

    largest = {name: (0.0, -1, "") for name in FIELDS}
    squares = dict.fromkeys(FIELDS, 0.0)
    counts = {"compared": 0, "skipped": 0, "matched": 0, "matched_shifted": 0, "mismatched": 0}
    mismatched_cycles: list[int] = []
    fallback_disagreements = 0
    # The desired state the next cycle integrates from: the last solved cycle's recorded
    # command (default) or our own (free running); None before the first solved cycle.
    previous: dict[str, np.ndarray] | None = None
    order_names: list[str] | None = None
    order = np.arange(len(joint_names))

    def attempt(indices: dict[str, int], now: float) -> WbcCommand:
        if previous is not None:  # every attempt starts from the same state
            controller.seed_desired_state(previous["position"], previous["velocity"])
        return cycle.run(inputs.messages(indices), now)

    for k, (message, log_time) in enumerate(zip(commands.messages, commands.log_time_ns, strict=True)):
        names = list(message.name)
        if names != order_names:
            position = {name: i for i, name in enumerate(names)}
            missing = [n for n in joint_names if n not in position]
            if missing:
                raise BagsError(f"{COMMAND_TOPIC} #{k}: joints {missing} missing")
            order_names, order = names, np.array([position[n] for n in joint_names])
        recorded = _canonical(message, order)
        now = float(stamps[k])
        indices = inputs.latest(int(log_time))
        snapshot = (cycle.posture_initialized, controller.posture_reference.copy())
        command = attempt(indices, now)
        differences = _differences(_output(command), recorded)
        outcome = "matched" if _within(differences, tolerances) else "mismatched"
        if outcome == "mismatched" and not strict and previous is not None:
            for alternative in inputs.shifted(indices):
                cycle.posture_initialized, controller.posture_reference = snapshot[0], snapshot[1].copy()
                candidate = attempt(alternative, now)
                candidate_differences = _differences(_output(candidate), recorded)
                if _within(candidate_differences, tolerances):
                    command, differences, outcome = candidate, candidate_differences, "matched_shifted"
                    break
            else:  # none matched: leave the controller as the latest inputs left it
                cycle.posture_initialized, controller.posture_reference = snapshot[0], snapshot[1].copy()
                command = attempt(indices, now)
        if not command.fallback_active:
            previous = _output(command) if free_running else recorded
        if holding_by_stamp and holding_by_stamp.get(now, command.fallback_active) != command.fallback_active:
            fallback_disagreements += 1
        if k < skip:
            counts["skipped"] += 1
            continue
        counts["compared"] += 1
        counts[outcome] += 1
        if outcome == "mismatched" and len(mismatched_cycles) < 20:
            mismatched_cycles.append(k)
        for name in FIELDS:
            squares[name] += float(np.sum(differences[name] ** 2))
            worst = int(np.argmax(differences[name]))
            if differences[name][worst] > largest[name][0] or largest[name][1] < 0:
                largest[name] = (float(differences[name][worst]), k, joint_names[worst])
    samples = max(1, counts["compared"] * len(joint_names))
    fields = {
        name: FieldDifference(
            max_abs=largest[name][0],
            rms=math.sqrt(squares[name] / samples),
            tolerance=tolerances[name],
            worst_cycle=largest[name][1],
            worst_joint=largest[name][2],
        )
        for name in FIELDS
    }
    return RegressionResult(
        commands=len(commands),
        compared=counts["compared"],
        skipped=counts["skipped"],
        matched=counts["matched"],
        matched_shifted=counts["matched_shifted"],
        mismatched=counts["mismatched"],
        fields=fields,
        mismatched_cycles=mismatched_cycles,
        fallback_disagreements=fallback_disagreements,
        notes=notes,
    )


def _tolerance(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    if name not in FIELDS or not value:
        raise argparse.ArgumentTypeError(f"{text!r}: expected FIELD=VALUE with FIELD one of {', '.join(FIELDS)}")
    return name, float(value)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="wbc_regression", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag")
    parser.add_argument("--tolerance", type=_tolerance, action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--free-running", action="store_true", help="integrate from the first command on")
    parser.add_argument("--strict", action="store_true", help="no retry with a shifted input")
    parser.add_argument("--skip", type=int, default=0, help="leave the first N commands out of the comparison")
    parser.add_argument("--wbc-config", default="", help="wbc.yaml the node ran with (default: installed)")
    parser.add_argument("--robot-config", default="", help="robot.yaml (default: installed)")
    parser.add_argument("--rate", type=float, default=0.0, help="[Hz] the node's rate parameter, if overridden")
    parser.add_argument("--stale-timeout", type=float, default=0.0, help="[s] the node's stale_timeout, if overridden")
    parser.add_argument("--json", default="", help="also write the result here")
    args = parser.parse_args(argv)
    try:
        config = load_wbc_config(args.wbc_config or default_wbc_config_path())
        overrides = {k: v for k, v in (("rate", args.rate), ("stale_timeout", args.stale_timeout)) if v > 0.0}
        config = dataclasses.replace(config, **overrides)
        robot = load_robot_config(args.robot_config or default_config_path())
        result = run_wbc_regression(
            args.bag,
            robot=robot,
            config=config,
            tolerances=dict(args.tolerance),
            free_running=args.free_running,
            strict=args.strict,
            skip=args.skip,
        )
    except BagsError as error:
        print(f"wbc_regression: {error}", file=sys.stderr)
        return 2
    for note in result.notes:
        print(f"note: {note}")
    print(
        f"{result.compared} of {result.commands} commands compared: {result.matched} matched, "
        f"{result.matched_shifted} matched with a shifted input, {result.mismatched} mismatched"
    )
    for name, difference in result.fields.items():
        print(
            f"  {name:12s} max {difference.max_abs:.3g} (command {difference.worst_cycle}, {difference.worst_joint}), "
            f"rms {difference.rms:.3g}, tolerance {difference.tolerance:g}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    print("PASS" if result.passed else f"FAIL (first mismatched commands: {result.mismatched_cycles})")
    return 0 if result.passed else 1


if __name__ == "__main__":
    sys.exit(main())
