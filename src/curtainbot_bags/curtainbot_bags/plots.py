"""PNG plots of an analysis (matplotlib's object API on the Agg canvas: no pyplot state,
no display). One figure per section that has data; none for a section not recorded."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from curtainbot_bags.metrics import Analysis
from curtainbot_model.config import RobotConfig

DPI = 110


def _figure(rows: int, cols: int = 1, height: float = 2.6) -> Figure:
    figure = Figure(figsize=(9.0, height * rows), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save(figure: Figure, path: Path) -> Path:
    figure.savefig(path, format="png")
    return path


def plot_tracking(analysis: Analysis, path: Path) -> Path | None:
    sections = [
        (key, title)
        for key, title in (("end_effector_tracking", "end effector"), ("trunk_tracking", "trunk"))
        if key in analysis.series
    ]
    if not sections:
        return None
    figure = _figure(len(sections), 2)
    axes = figure.subplots(len(sections), 2, squeeze=False)
    for row, (key, title) in enumerate(sections):
        series = analysis.series[key]
        source = analysis.metrics[key].get("source", "")
        axes[row][0].plot(series["time"], 1e3 * series["position_error"], lw=0.8)
        axes[row][0].set_ylabel("position error [mm]")
        axes[row][0].set_title(f"{title}: {source}", fontsize=8, loc="left")
        axes[row][1].plot(series["time"], 1e3 * series["orientation_error"], lw=0.8, color="tab:orange")
        axes[row][1].set_ylabel("orientation error [mrad]")
        for axis in axes[row]:
            axis.set_xlabel("time since the bag's start [s]")
            axis.grid(alpha=0.3)
    return _save(figure, path)


def plot_contact(analysis: Analysis, path: Path) -> Path | None:
    series = analysis.series.get("contact")
    if series is None or len(series["time"]) == 0:
        return None
    figure = _figure(2)
    forces, margin = figure.subplots(2, 1, sharex=True)
    for name in sorted(k for k in series if k.startswith("normal_")):
        forces.plot(series["time"], 1e-3 * series[name], lw=0.8, label=name.removeprefix("normal_"))
    forces.set_ylabel("normal force [kN]")
    forces.legend(fontsize=7, ncol=6)
    margin.plot(series["time"], series["support_margin"], lw=0.8, color="tab:green")
    margin.axhline(0.0, color="tab:red", lw=0.8)
    margin.set_ylabel("support margin [m]")
    margin.set_xlabel("time since the bag's start [s]")
    for axis in (forces, margin):
        axis.grid(alpha=0.3)
    return _save(figure, path)


def plot_cylinders(analysis: Analysis, robot: RobotConfig, path: Path) -> Path | None:
    series = analysis.series.get("cylinders")
    if series is None:
        return None
    specs = {spec.name: spec for spec in robot.cylinders}
    names = [str(n) for n in series["names"]]
    strokes = np.array([specs[n].stroke if n in specs else np.nan for n in names])
    push = np.array([specs[n].max_push_force if n in specs else np.nan for n in names])
    pull = np.array([specs[n].max_pull_force if n in specs else np.nan for n in names])
    low = np.nanmin(series["extension"], axis=0) / strokes
    high = np.nanmax(series["extension"], axis=0) / strokes
    figure = _figure(2, height=3.0)
    extent, force = figure.subplots(2, 1, sharex=True)
    x = np.arange(len(names))
    extent.bar(x, high - low, bottom=low, color="tab:blue", width=0.7)
    extent.axhline(0.0, color="k", lw=0.8)
    extent.axhline(1.0, color="k", lw=0.8)
    cushion = robot.cushion / np.nanmin(strokes)
    extent.axhspan(0.0, cushion, color="tab:red", alpha=0.15)
    extent.axhspan(1.0 - cushion, 1.0, color="tab:red", alpha=0.15)
    extent.set_ylabel("extension / stroke [-]")
    extent.set_title("extension range against the stroke (red: cushion)", fontsize=8, loc="left")
    pushing = np.maximum(np.nanmax(series["force"], axis=0), 0.0) / push
    pulling = np.maximum(-np.nanmin(series["force"], axis=0), 0.0) / pull
    force.bar(x - 0.2, pushing, width=0.4, label="largest push / max push")
    force.bar(x + 0.2, pulling, width=0.4, label="largest pull / max pull")
    force.axhline(1.0, color="tab:red", lw=0.8)
    force.set_ylabel("force utilization [-]")
    force.legend(fontsize=7)
    force.set_xticks(x, names, rotation=90, fontsize=7)
    for axis in (extent, force):
        axis.grid(alpha=0.3, axis="y")
    return _save(figure, path)


def plot_pressures(analysis: Analysis, robot: RobotConfig, path: Path) -> Path | None:
    series = analysis.series.get("cylinders")
    if series is None:
        return None
    names = [str(n) for n in series["names"]]
    figure = _figure(1, height=3.4)
    axis = figure.subplots()
    x = np.arange(len(names))
    chambers = (
        (-0.15, "pressure_a", "chamber A (cap)", "tab:blue"),
        (0.15, "pressure_b", "chamber B (rod)", "tab:orange"),
    )
    for offset, key, label, color in chambers:  # a line from min to max, a dash at each end
        low, high = 1e-6 * np.nanmin(series[key], axis=0), 1e-6 * np.nanmax(series[key], axis=0)
        axis.vlines(x + offset, low, high, color=color, lw=4, label=label)
        axis.scatter(np.concatenate([x, x]) + offset, np.concatenate([low, high]), marker="_", s=60, color=color)
    if robot.cylinders:
        axis.axhline(1e-6 * robot.cylinders[0].supply_pressure, color="tab:red", lw=0.8, label="supply")
    axis.set_ylabel("pressure range [MPa]")
    axis.set_xticks(x, names, rotation=90, fontsize=7)
    axis.legend(fontsize=7)
    axis.grid(alpha=0.3, axis="y")
    return _save(figure, path)


def plot_wbc_timing(analysis: Analysis, path: Path) -> Path | None:
    series = analysis.series.get("wbc_timing")
    if series is None or len(series["cycle_time"]) == 0:
        return None
    figure = _figure(1, height=3.2)
    axis = figure.subplots()
    everything = np.concatenate([v for v in series.values() if len(v)])
    bins = np.linspace(0.0, 1e3 * float(np.nanmax(everything)) * 1.05 + 1e-6, 60)
    for key in sorted(series):
        label = "cycle (all levels)" if key == "cycle_time" else f"level {key.removeprefix('level_')}"
        axis.hist(1e3 * series[key], bins=bins, histtype="step", label=label)
    axis.set_yscale("log")
    axis.set_xlabel("solve time [ms]")
    axis.set_ylabel("cycles")
    axis.legend(fontsize=7)
    axis.grid(alpha=0.3)
    return _save(figure, path)


def plot_can_timing(analysis: Analysis, path: Path) -> Path | None:
    series = analysis.series.get("can_timing")
    if series is None or not np.isfinite(series["latency"]).any():
        return None
    figure = _figure(1, height=3.0)
    axis = figure.subplots()
    latency = series["latency"][np.isfinite(series["latency"])]
    axis.hist(1e3 * latency, bins=60)
    axis.set_xlabel("set-point frame to the next feedback frame of the same cylinder [ms]")
    axis.set_ylabel("set-points")
    axis.grid(alpha=0.3)
    return _save(figure, path)


def plot_real_time_factor(analysis: Analysis, path: Path) -> Path | None:
    series = analysis.series.get("real_time_factor")
    if series is None or len(series["rtf"]) == 0:
        return None
    figure = _figure(1, height=2.6)
    axis = figure.subplots()
    axis.step(series["time"], series["rtf"], where="post")
    axis.axhline(1.0, color="k", lw=0.8)
    axis.set_xlabel("time since the bag's start [s]")
    axis.set_ylabel("real-time factor [-]")
    axis.grid(alpha=0.3)
    return _save(figure, path)


def write_plots(analysis: Analysis, robot: RobotConfig, output_dir: Path) -> dict[str, Path]:
    """Every plot that has data, as output_dir/<name>.png; name -> path. A plot that fails on
    odd data is left out (its numbers are still in the report)."""
    output_dir.mkdir(parents=True, exist_ok=True)
    plots = {
        "tracking": lambda path: plot_tracking(analysis, path),
        "contact": lambda path: plot_contact(analysis, path),
        "cylinders": lambda path: plot_cylinders(analysis, robot, path),
        "pressures": lambda path: plot_pressures(analysis, robot, path),
        "wbc_timing": lambda path: plot_wbc_timing(analysis, path),
        "can_timing": lambda path: plot_can_timing(analysis, path),
        "real_time_factor": lambda path: plot_real_time_factor(analysis, path),
    }
    made = {}
    for name, plot in plots.items():
        try:
            path = plot(output_dir / f"{name}.png")
        except (ValueError, KeyError, IndexError, TypeError):
            path = None
        if path is not None:
            made[name] = path
    return made
