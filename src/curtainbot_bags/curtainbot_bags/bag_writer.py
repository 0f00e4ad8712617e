"""Writing a rosbag2 bag (MCAP by default) with rosbags, one topic connection at a time.

The recorder hands in serialized CDR bytes as they came off the wire, so nothing is
decoded on the hot path; each topic's connection carries the full message definition and
RIHS01 hash (the MCAP schema) so that `ros2 bag play` and other tools can decode it. The
bag is valid only once `close` has written the MCAP summary and metadata.yaml.
"""

from __future__ import annotations

import threading
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys.store import Typestore

from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.typestore import curtainbot_typestore, ensure_type, message_definition

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


class BagWriter:
    """A rosbag2 (format version 9, Jazzy's) bag that topics join as they first appear.

    Thread-safe: the recorder's callbacks and its shutdown may run on different threads.
    """

    def __init__(self, path: str | Path, storage: str = "mcap", typestore: Typestore | None = None) -> None:
        if storage not in STORAGES:
            raise BagsError(f"storage {storage!r}: expected one of {', '.join(STORAGES)}")
        self.path = Path(path)
        self.typestore = typestore if typestore is not None else curtainbot_typestore()
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        except WriterError as error:
            raise BagsError(f"cannot create the bag {self.path}: {error}") from error
        self._connections: dict[str, Connection] = {}
        self._counts: dict[str, int] = {}
        self._lock = threading.Lock()
        self._open = False
        try:
            self._writer.open()
        except (WriterError, OSError) as error:
            raise BagsError(f"cannot create the bag {self.path}: {error}") from error
        self._writer.set_custom_data("recorded_with", "curtainbot_bags")  # never null in metadata.yaml
        self._open = True

    @property
    def is_open(self) -> bool:
        return self._open

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        with self._lock:
            return dict(self._counts)

    def add_topic(self, topic: str, msgtype: str, offered_qos: tuple[Qos, ...] = ()) -> None:
        """Declare a topic (idempotent for the same type; BagsError for a different one)."""
        with self._lock:
            self._add_topic(topic, msgtype, offered_qos)

    def _add_topic(self, topic: str, msgtype: str, offered_qos: tuple[Qos, ...]) -> Connection:
        connection = self._connections.get(topic)
        if connection is not None:
            if connection.msgtype != msgtype:
                raise BagsError(f"{topic}: recorded as {connection.msgtype}, now offered as {msgtype}")
            return connection
        if not self._open:
            raise BagsError(f"{self.path} is closed")
        definition, digest = message_definition(self.typestore, msgtype)
        connection = self._writer.add_connection(
            topic, msgtype, msgdef=definition, rihs01=digest, offered_qos_profiles=list(offered_qos)
        )
        self._connections[topic] = connection
        self._counts[topic] = 0
        return connection

    def write(self, topic: str, msgtype: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one serialized (CDR) message received at `log_time_ns` [ns since the epoch]."""
        with self._lock:
            if not self._open:
                return  # closed by shutdown while a callback was still running: dropped, bag stays valid
            connection = self._add_topic(topic, msgtype, ())
            self._writer.write(connection, int(log_time_ns), data)
            self._counts[topic] += 1

    def write_message(self, topic: str, msgtype: str, log_time_ns: int, message: object) -> None:
        """Serialize a rosbags message object (of `self.typestore`) and append it."""
        ensure_type(self.typestore, msgtype)
        self.write(topic, msgtype, log_time_ns, self.typestore.serialize_cdr(message, msgtype))

    def close(self) -> None:
        """Write the MCAP summary and metadata.yaml; the bag is valid from here on."""
        with self._lock:
            if self._open:
                self._open = False
                self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()
