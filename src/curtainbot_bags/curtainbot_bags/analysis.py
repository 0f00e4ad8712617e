"""`analyze_bag`: a bag (+ the driver's CAN log) into a report: report.md with a summary
table and the plots, report.json with every number (SI units), and the PNGs.

    analyze_bag bags/curtainbot_20250101T120000Z -o runs/report [--can-log run/can.blf]

Without --can-log, the run's CAN log is looked up beside the bag (can.blf / can.asc /
can.log in the bag directory or its parent). A missing topic or log makes its section
say "not recorded"; the report is written in any case.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from curtainbot_bags.bag_reader import Bag, read_bag
from curtainbot_bags.can_log import CanLog, find_can_log, read_can_log
from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.metrics import analyze, not_recorded
from curtainbot_bags.plots import write_plots
from curtainbot_model.config import default_config_path, load_robot_config

SECTIONS = (
    ("end_effector_tracking", "End-effector tracking"),
    ("trunk_tracking", "Trunk tracking"),
    ("contact", "Contact forces and support margin"),
    ("cylinders", "Cylinder lengths and forces against their limits"),
    ("pressures", "Chamber pressures"),
    ("wbc_timing", "WBC solve times"),
    ("can_timing", "CAN command-to-feedback timing"),
    ("real_time_factor", "Real-time factor"),
)


def _number(value: float | None, scale: float = 1.0, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value * scale:.{digits}f}"


def _triple(entry: dict, keys: tuple[str, ...], scale: float, digits: int = 2) -> str:
    return " / ".join(_number(entry.get(k), scale, digits) for k in keys)


def summary_rows(metrics: dict) -> list[tuple[str, str, str]]:
    """(quantity, value, reference) rows of the summary table; 'not recorded' where missing."""
    rows: list[tuple[str, str, str]] = []

    def missing(label: str, section: dict) -> bool:
        if not section.get("recorded"):
            rows.append((label, section.get("reason", "not recorded"), ""))
            return True
        return False

    for key, label in (("end_effector_tracking", "End effector"), ("trunk_tracking", "Trunk")):
        section = metrics[key]
        if not missing(f"{label} tracking", section):
            rows.append(
                (
                    f"{label} position error rms / p95 / max / final [mm]",
                    _triple(section["position_error_m"], ("rms", "p95", "max", "final"), 1e3),
                    section["source"],
                )
            )
            rows.append(
                (
                    f"{label} orientation error rms / p95 / max / final [mrad]",
                    _triple(section["orientation_error_rad"], ("rms", "p95", "max", "final"), 1e3),
                    section["source"],
                )
            )
    contact = metrics["contact"]
    if not missing("Contact forces", contact):
        rows.append(
            (
                "Normal force min / max [N]",
                _triple(contact["normal_force_n"], ("min", "max"), 1.0, 0),
                "WBC contact model bounds (config/wbc.yaml)",
            )
        )
        rows.append(("Friction ratio max [-]", _number(contact["friction_ratio"]["max"], 1.0, 3), "1 = pyramid edge"))
        rows.append(
            (
                "Support margin min / mean / final [m]",
                _triple(contact["support_margin_m"], ("min", "mean", "final"), 1.0, 3),
                "> 0: COM inside",
            )
        )
        rows.append(
            (
                "WBC fallback cycles / failed solves",
                f"{contact['fallback_cycles']} / {contact['failed_solves']}",
                f"of {contact['cycles']} cycles",
            )
        )
    cylinders = metrics["cylinders"]
    if not missing("Cylinders", cylinders):
        worst = cylinders["worst_stroke_margin"]
        rows.append(
            (
                "Smallest stroke margin [mm]",
                f"{_number(worst['margin_m'], 1e3, 1)} ({worst['cylinder']})",
                f"cushion {_number(cylinders['cushion_m'], 1e3, 0)} mm",
            )
        )
        use = cylinders["max_force_utilization"]
        rows.append(
            (
                "Largest force utilization [%]",
                f"{_number(use['utilization'], 100.0, 1)} ({use['cylinder']})",
                "100 % = supply/return pressure limit",
            )
        )
        rows.append(
            (
                "Samples outside stroke / over force",
                f"{cylinders['samples_outside_stroke']} / {cylinders['samples_over_force']}",
                f"of {cylinders['samples']} x 30",
            )
        )
        faults = cylinders["cylinders_with_faults"]
        rows.append(("Cylinders with faults", ", ".join(faults) or "none", ""))
    pressures = metrics["pressures"]
    if not missing("Chamber pressures", pressures):
        high, low = pressures["max_pressure_pa"], pressures["min_pressure_pa"]
        rows.append(
            (
                "Chamber pressure max / min [MPa]",
                f"{_number(high['pressure_pa'], 1e-6)} ({high['cylinder']}) / "
                f"{_number(low['pressure_pa'], 1e-6)} ({low['cylinder']})",
                f"supply {_number(pressures['supply_pressure_pa'], 1e-6, 1)} MPa",
            )
        )
    timing = metrics["wbc_timing"]
    if not missing("WBC solve times", timing):
        rows.append(
            (
                "WBC cycle time median / p99 / max [ms]",
                _triple(timing["cycle_time_s"], ("median", "p99", "max"), 1e3, 3),
                "500 Hz: 2 ms period",
            )
        )
        for priority, level in timing["levels"].items():
            rows.append(
                (
                    f"WBC level {priority} solve median / p99 / max [ms]",
                    _triple(level["solve_time_s"], ("median", "p99", "max"), 1e3, 3),
                    ", ".join(level["tasks"]),
                )
            )
    can = metrics["can_timing"]
    if not missing("CAN command-to-feedback", can):
        rows.append(
            (
                "CAN set-point to feedback median / p99 / max [ms]",
                _triple(can["setpoint_to_feedback_s"], ("median", "p99", "max"), 1e3, 2),
                f"{can['unanswered_setpoints']} unanswered; feedback period median "
                f"{_number(can['feedback_period_s']['median'], 1e3)} ms",
            )
        )
    rtf = metrics["real_time_factor"]
    if not missing("Real-time factor", rtf):
        rows.append(
            (
                "Real-time factor overall / min / median (1 s windows)",
                f"{_number(rtf['overall'], 1.0, 3)} / {_triple(rtf['windowed'], ('min', 'median'), 1.0, 3)}",
                f"{_number(rtf['sim_duration_s'], 1.0, 1)} s sim in {_number(rtf['wall_duration_s'], 1.0, 1)} s",
            )
        )
    return rows


def _undecodable(topic: dict) -> str:
    return f" (undecodable: {topic['undecodable']})" if "undecodable" in topic else ""


def _markdown(metrics: dict, plots: dict[str, str]) -> str:
    bag = metrics["bag"]
    lines = [
        f"# Run report: {Path(bag['path']).name}",
        "",
        f"Bag `{bag['path']}` ({bag['storage']}), {bag['duration_s']:.1f} s of log time, "
        f"{sum(t['count'] for t in bag['topics'].values())} messages. Every number is in report.json (SI units).",
        "",
        "## Summary",
        "",
        "| quantity | value | reference |",
        "|---|---|---|",
        *[f"| {q} | {v} | {r} |" for q, v, r in summary_rows(metrics)],
        "",
        "## Topics",
        "",
        "| topic | type | messages | rate [Hz] |",
        "|---|---|---|---|",
        *[
            f"| {name} | {t['type']} | {t['count']}{_undecodable(t)} | {_number(t['rate_hz'], 1.0, 1)} |"
            for name, t in bag["topics"].items()
        ],
    ]
    figure_of = {
        "end_effector_tracking": "tracking",
        "trunk_tracking": "tracking",
        "contact": "contact",
        "cylinders": "cylinders",
        "pressures": "pressures",
        "wbc_timing": "wbc_timing",
        "can_timing": "can_timing",
        "real_time_factor": "real_time_factor",
    }
    shown = set()
    for key, title in SECTIONS:
        section = metrics[key]
        lines += ["", f"## {title}", ""]
        if not section.get("recorded"):
            lines.append(section.get("reason", "not recorded"))
            continue
        if section.get("source"):
            lines.append(f"Source: {section['source']}.")
        plot = figure_of[key]
        if plot in plots and plot not in shown:
            lines += ["", f"![{title}]({plots[plot]})"]
            shown.add(plot)
        if key == "cylinders":
            lines += [
                "",
                "| cylinder | extension min / max [mm] | stroke [mm] | margin [mm] | force min / max [kN] "
                "| utilization [%] |",
                "|---|---|---|---|---|---|",
            ]
            for name, c in section["per_cylinder"].items():
                lines.append(
                    f"| {name} | {_number(c['extension_min_m'], 1e3, 1)} / {_number(c['extension_max_m'], 1e3, 1)} "
                    f"| {_number(c.get('stroke_m'), 1e3, 0)} | {_number(c.get('stroke_margin_m'), 1e3, 1)} "
                    f"| {_number(c['force_min_n'], 1e-3)} / {_number(c['force_max_n'], 1e-3)} "
                    f"| {_number(c.get('force_utilization'), 100.0, 1)} |"
                )
    return "\n".join(lines) + "\n"


def _json_ready(value: object) -> object:
    """NaN and infinities as null (JSON has none); numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, str):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_report(metrics: dict, plots: dict[str, Path], output_dir: Path) -> tuple[Path, Path]:
    """report.md and report.json in output_dir; plots are referenced by file name."""
    output_dir.mkdir(parents=True, exist_ok=True)
    names = {name: path.name for name, path in plots.items()}
    metrics = {**metrics, "plots": names}
    markdown, document = output_dir / "report.md", output_dir / "report.json"
    markdown.write_text(_markdown(metrics, names))
    document.write_text(json.dumps(_json_ready(metrics), indent=2, allow_nan=False) + "\n")
    return markdown, document


def analyze_bag(
    bag_path: str | Path,
    output_dir: str | Path,
    *,
    can_log: str | Path | None = None,
    robot_config: str | Path | None = None,
    look_for_can_log: bool = True,
    bag: Bag | None = None,
) -> dict:
    """Read the bag (and the CAN log: given, or found beside the bag), write the report and
    the plots into output_dir, and return the metrics (as in report.json). `bag`: the bag at
    bag_path already read in full (a caller judging it too need not read it twice)."""
    output_dir = Path(output_dir)
    bag = bag if bag is not None else read_bag(bag_path)
    robot = load_robot_config(robot_config or default_config_path())
    log_path = Path(can_log) if can_log else (find_can_log(bag_path) if look_for_can_log else None)
    log: CanLog | None = None
    log_problem = ""
    if log_path is not None:
        try:
            log = read_can_log(log_path)
        except BagsError as error:
            log_problem = str(error)
    analysis = analyze(bag, robot, log)
    if log_problem:
        analysis.metrics["can_timing"] = not_recorded(why=f"CAN log unreadable: {log_problem}")
    plots = write_plots(analysis, robot, output_dir)
    write_report(analysis.metrics, plots, output_dir)
    return json.loads((output_dir / "report.json").read_text())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="analyze_bag", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="rosbag2 directory (or one .mcap / .db3 file)")
    parser.add_argument("-o", "--output", default="", help="output directory (default: <bag>_report)")
    parser.add_argument("--can-log", default="", help="the driver's CAN log (.blf, .asc, .log)")
    parser.add_argument("--no-can-log", action="store_true", help="do not look for a CAN log beside the bag")
    parser.add_argument("--robot-config", default="", help="robot.yaml (default: the installed one)")
    args = parser.parse_args(argv)
    output = Path(args.output or f"{Path(args.bag).resolve()}_report")
    try:
        metrics = analyze_bag(
            args.bag,
            output,
            can_log=args.can_log or None,
            robot_config=args.robot_config or None,
            look_for_can_log=not args.no_can_log,
        )
    except BagsError as error:
        print(f"analyze_bag: {error}", file=sys.stderr)
        return 1
    for quantity, value, _ in summary_rows(metrics):
        print(f"{quantity}: {value}")
    print(f"report: {output / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
