"""The recorder's configuration: config/recording.yaml (a ROS 2 parameter file), typed and
validated. The topic list lives only in that file; the scalar defaults are here."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from curtainbot_bags.bag_writer import STORAGES
from curtainbot_bags.exceptions import BagsError

NODE_NAME = "bag_recorder"
TYPE_PATTERN = re.compile(r"^[A-Za-z0-9_]+/msg/[A-Za-z0-9_]+$")


@dataclass(frozen=True)
class RecordingConfig:
    output_dir: str = "bags"  # parent directory of the bag
    bag_name: str = ""  # empty: curtainbot_<UTC time>
    storage: str = "mcap"
    qos_depth: int = 2000  # [messages] per subscription
    graph_poll_period: float = 0.5  # [s]
    topics: tuple[str, ...] = ()
    types: tuple[str, ...] = ()  # same length as topics ("" = from the graph), or empty: all from the graph

    def topic_types(self) -> dict[str, str]:
        """Topic -> configured type ('' where the graph is to tell)."""
        types = self.types or ("",) * len(self.topics)
        return dict(zip(self.topics, types, strict=True))


def validate(config: RecordingConfig) -> RecordingConfig:
    """The config itself, or BagsError naming the bad entry and the valid range."""
    if config.storage not in STORAGES:
        raise BagsError(f"storage {config.storage!r}: expected one of {', '.join(STORAGES)}")
    if config.qos_depth < 1:
        raise BagsError(f"qos_depth {config.qos_depth}: must be at least 1")
    if not config.graph_poll_period > 0.0:
        raise BagsError(f"graph_poll_period {config.graph_poll_period}: must be positive [s]")
    if not config.topics:
        raise BagsError("topics: empty, nothing to record")
    if config.types and len(config.types) != len(config.topics):
        raise BagsError(f"types: {len(config.types)} entries for {len(config.topics)} topics (give one per topic)")
    if len(set(config.topics)) != len(config.topics):
        raise BagsError(f"topics: duplicates in {list(config.topics)}")
    for topic in config.topics:
        if not topic.startswith("/") or topic.endswith("/") or " " in topic:
            raise BagsError(f"topic {topic!r}: expected an absolute name such as /joint_states")
    for msgtype in config.types:
        if msgtype and not TYPE_PATTERN.match(msgtype):
            raise BagsError(f"type {msgtype!r}: expected package/msg/Name or '' (from the graph)")
    return config


def parse_recording_config(raw: dict[str, Any], source: str = "<dict>") -> RecordingConfig:
    """RecordingConfig from a parameter mapping (unknown keys are refused)."""
    fields = {field.name: field for field in dataclasses.fields(RecordingConfig)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise BagsError(f"{source}: unknown parameters {unknown}; valid: {sorted(fields)}")
    values: dict[str, Any] = {}
    for name, value in raw.items():
        default = fields[name].default
        try:
            if isinstance(default, tuple):
                values[name] = tuple(str(v) for v in (value or ()))
            else:
                values[name] = type(default)(value)
        except (TypeError, ValueError) as error:
            raise BagsError(f"{source}: {name}={value!r} is not a {type(default).__name__}") from error
    return validate(RecordingConfig(**values))


def load_recording_config(path: str | Path) -> RecordingConfig:
    """The `bag_recorder.ros__parameters` section of a parameter file."""
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text()) or {}
        raw = document[NODE_NAME]["ros__parameters"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as error:
        raise BagsError(f"{path}: cannot read {NODE_NAME}.ros__parameters: {error}") from error
    return parse_recording_config(raw, str(path))


def default_recording_config_path() -> Path:
    """config/recording.yaml as installed (share/curtainbot_bags/config), else in the source tree."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        installed = Path(get_package_share_directory("curtainbot_bags")) / "config" / "recording.yaml"
        if installed.is_file():
            return installed
    except (ImportError, PackageNotFoundError):
        pass
    source_tree = Path(__file__).resolve().parents[3] / "config" / "recording.yaml"
    if source_tree.is_file():
        return source_tree
    raise BagsError("recording.yaml not found (neither installed nor in the source tree)")
