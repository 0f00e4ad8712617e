"""config/estimation.yaml, typed: each section a dataclass of the estimator, unknown keys and
non-numbers refused with the key's name."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import yaml

from curtainbot_estimation.base_ekf import EkfNoise
from curtainbot_estimation.base_estimator import EstimatorConfig
from curtainbot_estimation.contact import ContactThresholds


class EstimationConfigError(ValueError):
    """A key or value of the estimation config is invalid (the message names it)."""


def _section(cls: type, raw: Any, where: str) -> Any:
    if raw is None:
        return cls()
    if not isinstance(raw, dict):
        raise EstimationConfigError(f"{where}: expected a mapping, got {type(raw).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(getattr(cls(), f.name))}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise EstimationConfigError(f"{where}: unknown keys {unknown}; valid: {sorted(fields)}")
    values = {}
    for key, value in raw.items():
        default = getattr(cls(), key)
        try:
            values[key] = tuple(float(v) for v in value) if isinstance(default, tuple) else float(value)
        except (TypeError, ValueError) as error:
            raise EstimationConfigError(f"{where}.{key}: not a number: {value!r}") from error
        if isinstance(default, tuple) and len(values[key]) != len(default):
            raise EstimationConfigError(f"{where}.{key}: expected {len(default)} numbers, got {len(values[key])}")
    return cls(**values)


def parse_estimation_config(raw: Any) -> EstimatorConfig:
    if not isinstance(raw, dict):
        raise EstimationConfigError("estimation config: expected a mapping with noise, contact, estimator")
    unknown = sorted(set(raw) - {"noise", "contact", "estimator"})
    if unknown:
        raise EstimationConfigError(f"estimation config: unknown sections {unknown}")
    estimator = _section(EstimatorConfig, raw.get("estimator"), "estimator") if "estimator" in raw else None
    config = dataclasses.replace(
        estimator or EstimatorConfig(),
        noise=_section(EkfNoise, raw.get("noise"), "noise"),
        contact=_section(ContactThresholds, raw.get("contact"), "contact"),
    )
    try:
        return config.validate()
    except ValueError as error:
        raise EstimationConfigError(str(error)) from error


def load_estimation_config(path: str | Path) -> EstimatorConfig:
    return parse_estimation_config(yaml.safe_load(Path(path).read_text()))
