"""Reading a rosbag2 bag (MCAP or sqlite3; ours or one recorded on the robot) into per-topic
time series.

Messages are decoded with rosbags' CDR deserializer and a store that prefers the
definitions the bag carries (a robot's bag brings its own schemas) and falls back to
rosbags' Jazzy types plus our installed .msg files; each topic is decoded when first used.
A topic whose type nobody defines is listed in `Bag.undecodable` instead of failing the
read; bytes that do not decode raise BagsError when that topic is used.

    bag = read_bag("bags/curtainbot_20250101T120000Z")
    base = bag["/base_state"]
    t = base.stamp()                                 # [s] header stamps
    xyz = base.field("pose.pose.position")           # objects; use .x etc. for numbers:
    z = base.field("pose.pose.position.z")           # (N,) float array
    extension = bag["/cylinder_states"].field("cylinders.extension")  # (N, 30)
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from rosbags.interfaces import Qos
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
from rosbags.serde import SerdeError
from rosbags.typesys.store import Typestore

from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.typestore import bag_typestore, deserialize_cdr


class RawMessage(NamedTuple):
    topic: str
    msgtype: str
    log_time_ns: int  # [ns since the epoch] when the recorder received it
    data: bytes  # serialized CDR, as on the wire


class TopicData:
    """One topic's messages in log-time order, decoded on first use (reading a bag is fast;
    decoding, ~0.05-0.4 ms a message, is paid only for the topics used)."""

    def __init__(
        self,
        name: str,
        msgtype: str,
        log_time_ns: np.ndarray,
        raw: list[bytes],
        decode: Callable[[bytes], object] | None,
        keep_raw: bool = False,
    ) -> None:
        self.name = name
        self.msgtype = msgtype
        self.log_time_ns = log_time_ns  # int64 [ns since the epoch]
        self._raw: list[bytes] | None = raw
        self._decode = decode
        self._keep_raw = keep_raw
        self._messages: list[object] | None = None

    @property
    def messages(self) -> list[object]:
        """The decoded rosbags message objects; BagsError if they cannot be decoded."""
        if self._messages is None:
            if self._decode is None:
                raise BagsError(f"{self.name}: no definition of {self.msgtype} to decode it with")
            decoded = []
            for index, data in enumerate(self._raw or ()):
                try:
                    decoded.append(self._decode(data))
                except (SerdeError, ValueError, IndexError, KeyError) as error:
                    raise BagsError(f"{self.name}: message {index} is not a valid {self.msgtype}: {error}") from error
            self._messages = decoded
            if not self._keep_raw:
                self._raw = None
        return self._messages

    @property
    def raw(self) -> list[bytes] | None:
        """The serialized messages as recorded (read_bag(keep_raw=True)), else None."""
        return self._raw if self._keep_raw else None

    def __len__(self) -> int:
        return len(self.log_time_ns)

    @property
    def log_time(self) -> np.ndarray:
        """Receive times [s since the epoch] (float64: ~0.2 us resolution today)."""
        return self.log_time_ns.astype(np.float64) * 1e-9

    def stamp(self) -> np.ndarray:
        """header.stamp of every message [s] (the publisher's clock: sim time in simulation)."""
        if self.messages and not hasattr(self.messages[0], "header"):
            raise BagsError(f"{self.name} ({self.msgtype}) has no header")
        return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in self.messages], dtype=float)

    def field(self, path: str) -> np.ndarray:
        """The values at a dotted path for every message, stacked: a scalar field gives (N,),
        a fixed-size numeric array or a field inside a sequence of messages gives (N, K)
        (e.g. "cylinders.extension"). BagsError for a missing field or ragged sizes."""
        parts = path.split(".")
        try:
            values = [_resolve(message, parts) for message in self.messages]
        except AttributeError as error:
            raise BagsError(f"{self.name} ({self.msgtype}): no field {path!r} ({error})") from error
        try:
            return np.asarray(values) if values else np.zeros((0,))
        except ValueError as error:
            raise BagsError(f"{self.name}.{path}: sizes differ between messages; use .messages") from error


def _resolve(value: object, parts: list[str]) -> object:
    for index, part in enumerate(parts):
        if isinstance(value, list):  # a sequence of messages: the rest of the path in each
            return [_resolve(item, parts[index:]) for item in value]
        value = getattr(value, part)
    return value


@dataclass
class Bag:
    """A bag read into memory: per-topic series plus what could not be decoded."""

    path: Path
    storage: str  # "mcap" or "sqlite3"
    start_time_ns: int
    end_time_ns: int
    topics: dict[str, TopicData]
    types: dict[str, str]  # every topic in the bag -> its type (read or not)
    undecodable: dict[str, str] = field(default_factory=dict)  # topic -> why
    typestore: Typestore | None = None

    def __contains__(self, topic: str) -> bool:
        return topic in self.topics and len(self.topics[topic]) > 0

    def __getitem__(self, topic: str) -> TopicData:
        if topic not in self.topics:
            raise BagsError(f"{self.path}: no topic {topic} (has {', '.join(sorted(self.topics)) or 'none'})")
        return self.topics[topic]

    def get(self, topic: str) -> TopicData | None:
        """The topic if it has messages, else None."""
        return self.topics[topic] if topic in self else None

    @property
    def duration(self) -> float:
        """[s] first to last log time."""
        return max(0.0, (self.end_time_ns - self.start_time_ns) * 1e-9)


def _open(path: str | Path) -> Reader:
    path = Path(path)
    try:
        reader = Reader(path)
        reader.open()
    except (ReaderError, FileNotFoundError, OSError) as error:
        raise BagsError(f"cannot read the bag {path}: {error}") from error
    return reader


def _storage(reader: Reader) -> str:
    storages = getattr(reader.storage, "storages", None) or [reader.storage]  # a directory, or one file
    return "sqlite3" if any(isinstance(s, Sqlite3Reader) for s in storages) else "mcap"


@dataclass(frozen=True)
class BagIndex:
    """What a bag holds, without reading its messages."""

    start_time_ns: int
    end_time_ns: int
    types: dict[str, str]  # topic -> message type
    offered_qos: dict[str, list[Qos]]  # topic -> the QoS its publishers offered (may be empty)
    counts: dict[str, int]  # topic -> messages


def read_index(path: str | Path) -> BagIndex:
    reader = _open(path)
    try:
        count = reader.message_count
        return BagIndex(
            int(reader.start_time) if count else 0,
            int(reader.end_time) if count else 0,
            {c.topic: c.msgtype for c in reader.connections},
            {c.topic: list(getattr(c.ext, "offered_qos_profiles", []) or []) for c in reader.connections},
            {c.topic: int(c.msgcount) for c in reader.connections},
        )
    finally:
        reader.close()


def iter_raw(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """The bag's serialized messages in log-time order (optionally only `topics`)."""
    wanted = None if topics is None else set(topics)
    reader = _open(path)
    try:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if not connections:
            return
        for connection, timestamp, data in reader.messages(connections=connections):
            yield RawMessage(connection.topic, connection.msgtype, int(timestamp), bytes(data))
    except ReaderError as error:
        raise BagsError(f"{path}: {error}") from error
    finally:
        reader.close()


def read_bag(
    path: str | Path,
    topics: Iterable[str] | None = None,
    *,
    keep_raw: bool = False,
    typestore: Typestore | None = None,
) -> Bag:
    """Read `topics` (default: all) of the bag at `path` (a rosbag2 directory, or one .mcap or
    .db3 file) into memory. `typestore`: the fallback for types the bag has no definition of
    (default: rosbags' Jazzy types plus curtainbot_msgs)."""
    wanted = None if topics is None else set(topics)
    reader = _open(path)
    try:
        connections = list(reader.connections)
        store = bag_typestore(connections, typestore)
        types = {c.topic: c.msgtype for c in connections}
        series: dict[str, tuple[str, list[int], list[bytes]]] = {}
        selected = [c for c in connections if wanted is None or c.topic in wanted]
        undecodable = {c.topic: f"no definition of {c.msgtype}" for c in selected if c.msgtype not in store.fielddefs}
        if selected:
            for connection, timestamp, data in reader.messages(connections=selected):
                entry = series.setdefault(connection.topic, (connection.msgtype, [], []))
                entry[1].append(int(timestamp))
                entry[2].append(bytes(data))
        start, end = (int(reader.start_time), int(reader.end_time)) if reader.message_count else (0, 0)
        storage = _storage(reader)
    except ReaderError as error:
        raise BagsError(f"{path}: {error}") from error
    finally:
        reader.close()
    data: dict[str, TopicData] = {}
    for topic, (msgtype, times, raws) in series.items():
        stamps = np.asarray(times, dtype=np.int64)
        order = np.argsort(stamps, kind="stable")  # already sorted when read from one file
        if np.any(order != np.arange(len(order))):
            raws, stamps = [raws[i] for i in order], stamps[order]
        decode = None if topic in undecodable else functools.partial(deserialize_cdr, store, msgtype=msgtype)
        data[topic] = TopicData(topic, msgtype, stamps, raws, decode, keep_raw)
    return Bag(Path(path), storage, start, end, data, types, undecodable, store)
