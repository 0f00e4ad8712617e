"""The simulated total station against what was put in: the prism where the base carries it,
its noise, its latency, blocked sight and reflections."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from curtainbot_sim.exceptions import SimConfigError
from curtainbot_sim.sim_config import parse_sim_config
from curtainbot_sim.total_station import TotalStation, TotalStationConfig

DT = 0.002


def _run(config: TotalStationConfig, duration: float):
    """A base moving at 0.1 m/s along x, turned 0.3 rad; every fix with the time it was delivered."""
    station = TotalStation(config)
    rotation = pin.rpy.rpyToMatrix(0.0, 0.0, 0.3)
    delivered = []
    for k in range(round(duration / DT)):
        t = k * DT
        station.sample(t, np.array([0.1 * t, 2.0, 0.85]), rotation, DT)
        delivered += [(t, fix) for fix in station.take_due(t)]
    truth = lambda t: np.array([0.1 * t, 2.0, 0.85]) + rotation @ np.array(config.prism)  # noqa: E731
    return station, delivered, truth


def test_fixes_measure_the_prism_with_their_noise_rate_and_latency() -> None:
    config = TotalStationConfig(blocked_rate=0.0, outlier_probability=0.0)
    _, delivered, truth = _run(config, 60.0)
    stamps = np.array([fix.stamp for _, fix in delivered])
    errors = np.array([fix.position - truth(fix.stamp) for _, fix in delivered])
    latency = np.array([t - fix.stamp for t, fix in delivered])
    assert len(delivered) == pytest.approx(60.0 * config.rate, abs=2)
    assert np.all(np.diff(np.sort(stamps)) == pytest.approx(1.0 / config.rate, abs=DT))
    assert np.abs(errors.mean(axis=0)).max() < 3 * config.noise / np.sqrt(len(errors))  # unbiased
    assert errors.std(axis=0) == pytest.approx([config.noise] * 3, rel=0.1)
    assert latency.min() >= config.latency_min and latency.max() <= config.latency_max + DT
    assert np.ptp(latency) > 0.8 * (config.latency_max - config.latency_min)  # drawn over the range


def test_blocked_sight_leaves_gaps_and_reflections_are_outliers_of_their_size() -> None:
    config = TotalStationConfig(blocked_rate=0.1, outlier_probability=0.05)
    station, delivered, truth = _run(config, 120.0)
    stamps = np.sort([fix.stamp for _, fix in delivered])
    gaps = np.diff(stamps)
    assert station.counts["blocked"] > 0 and gaps.max() >= config.blocked_duration - 0.1
    outliers = [fix for _, fix in delivered if fix.outlier]
    assert len(outliers) == station.counts["outliers"] > 0
    sizes = [np.linalg.norm(fix.position - truth(fix.stamp)) for fix in outliers]
    assert min(sizes) > config.outlier_size - 5 * config.noise


def test_disabled_it_measures_nothing_and_bad_config_is_refused() -> None:
    station, delivered, _ = _run(TotalStationConfig(enabled=False), 5.0)
    assert not delivered and station.counts["measured"] == 0
    with pytest.raises(SimConfigError, match="latency_min"):
        parse_sim_config({"total_station": {"latency_min": 0.2, "latency_max": 0.1}})
    with pytest.raises(SimConfigError, match="total_station: unknown keys"):
        parse_sim_config({"total_station": {"nosie": 0.002}})
    with pytest.raises(SimConfigError, match=r"suction_prism.rate must be positive"):
        parse_sim_config({"suction_prism": {"rate": 0.0}})


def test_the_suction_prisms_station_keeps_its_own_defaults_for_the_keys_not_given() -> None:
    config = parse_sim_config({"suction_prism": {"noise": 0.001}}).suction_prism
    assert config.noise == 0.001
    assert config.prism == (-0.1, 0.0, 0.2) and config.seed == 17  # not the chassis station's
