"""The bag files themselves: an MCAP that follows the MCAP specification record by record
(parsed here independently of rosbags), whose schemas are the full ros2msg definitions with
the type hashes rosidl generated, readable by rosbags and by the `mcap` library when it is
installed; the sqlite3 storage reads back the same; every configured topic type resolves."""

from __future__ import annotations

import io
import json
import struct
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from rclpy.serialization import serialize_message
from ros_helpers import filled_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from sensor_msgs.msg import JointState

from curtainbot_bags.bag_reader import read_bag
from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bags.recorder_node import message_class
from curtainbot_bags.recording_config import default_recording_config_path, load_recording_config
from curtainbot_bags.typestore import curtainbot_typestore, message_definition
from curtainbot_msgs.msg import CylinderStates, WbcStatus

MAGIC = b"\x89MCAP0\r\n"
TYPES = {
    "/joint_states": ("sensor_msgs/msg/JointState", JointState),
    "/cylinder_states": ("curtainbot_msgs/msg/CylinderStates", CylinderStates),
    "/wbc_status": ("curtainbot_msgs/msg/WbcStatus", WbcStatus),
}


def _write(path: Path, storage: str = "mcap", count: int = 5) -> dict[str, list[bytes]]:
    written = {topic: [] for topic in TYPES}
    with BagWriter(path, storage) as writer:
        for k in range(count):
            for j, (topic, (msgtype, cls)) in enumerate(TYPES.items()):
                data = serialize_message(filled_message(cls, seed=k + 1))
                writer.write(topic, msgtype, 10**18 + 10**6 * (3 * k + j), data)
                written[topic].append(data)
    return written


class _Buffer:
    def __init__(self, data: bytes) -> None:
        self.stream = io.BytesIO(data)

    def read(self, size: int) -> bytes:
        chunk = self.stream.read(size)
        assert len(chunk) == size, "record runs past the end"
        return chunk

    def u16(self) -> int:
        return struct.unpack("<H", self.read(2))[0]

    def u32(self) -> int:
        return struct.unpack("<I", self.read(4))[0]

    def u64(self) -> int:
        return struct.unpack("<Q", self.read(8))[0]

    def string(self) -> str:
        return self.read(self.u32()).decode()

    def done(self) -> bool:
        return self.stream.tell() == len(self.stream.getbuffer())


def _records(data: bytes):
    buffer = _Buffer(data)
    while not buffer.done():
        opcode = buffer.read(1)[0]
        yield opcode, _Buffer(buffer.read(buffer.u64()))


def parse_mcap(path: Path) -> dict:
    """Schemas, channels, messages and statistics of an MCAP file, checking its framing."""
    data = path.read_bytes()
    assert data[:8] == MAGIC and data[-8:] == MAGIC
    found = {"schemas": {}, "channels": {}, "messages": [], "statistics": None, "opcodes": []}

    def handle(opcode: int, record: _Buffer) -> None:
        found["opcodes"].append(opcode)
        if opcode == 0x01:
            found["profile"] = record.string()
            record.string()
        elif opcode == 0x03:
            schema_id, name, encoding = record.u16(), record.string(), record.string()
            found["schemas"][schema_id] = (name, encoding, record.read(record.u32()).decode())
        elif opcode == 0x04:
            channel_id, schema_id, topic, encoding = record.u16(), record.u16(), record.string(), record.string()
            found["channels"][channel_id] = (schema_id, topic, encoding)
        elif opcode == 0x05:
            channel_id, _, log_time, publish_time = record.u16(), record.u32(), record.u64(), record.u64()
            found["messages"].append(
                (channel_id, log_time, publish_time, record.read(len(record.stream.getbuffer()) - record.stream.tell()))
            )
        elif opcode == 0x06:
            record.u64(), record.u64()
            size, _ = record.u64(), record.u32()
            compression = record.string()
            assert compression == "", f"unexpected chunk compression {compression!r}"
            content = record.read(record.u64())
            assert len(content) == size
            for inner, inner_record in _records(content):
                handle(inner, inner_record)
        elif opcode == 0x0B:
            found["statistics"] = (record.u64(), record.u16(), record.u32())
        elif opcode == 0x02:
            summary_start = record.u64()
            assert 8 <= summary_start < len(data) - 8
        else:
            assert opcode in (0x07, 0x08, 0x0C, 0x0D, 0x0E, 0x0F), hex(opcode)

    for opcode, record in _records(data[8:-8]):
        handle(opcode, record)
    assert found["opcodes"][0] == 0x01 and found["opcodes"][-1] == 0x02 and 0x0F in found["opcodes"]
    return found


def _rosidl_hash(msgtype: str) -> str:
    package, _, name = msgtype.split("/")
    document = json.loads((Path(get_package_share_directory(package)) / "msg" / f"{name}.json").read_text())
    return next(h["hash_string"] for h in document["type_hashes"] if h["type_name"] == msgtype)


def test_mcap_follows_the_specification_with_full_schemas(tmp_path) -> None:
    written = _write(tmp_path / "bag")
    found = parse_mcap(tmp_path / "bag" / "bag.mcap")
    assert found["profile"] == "ros2"
    channels = {topic: (schema_id, encoding) for schema_id, topic, encoding in found["channels"].values()}
    assert set(channels) == set(TYPES)
    for topic, (msgtype, _) in TYPES.items():
        schema_id, encoding = channels[topic]
        name, schema_encoding, definition = found["schemas"][schema_id]
        assert (name, schema_encoding, encoding) == (msgtype, "ros2msg", "cdr")
        # The stored text alone (as ros2 bag play or Foxglove read it) defines the type
        # with exactly the hash rosidl generated from our .msg files.
        store = get_typestore(Stores.EMPTY)
        for part in definition.split("=" * 80 + "\n"):
            header, _, body = part.partition("\n")
            nested = header.removeprefix("MSG: ") if header.startswith("MSG: ") else None
            text, typename = (body, nested) if nested else (part, msgtype)
            store.register({k: v for k, v in get_types_from_msg(text, typename).items() if k not in store.fielddefs})
        assert store.hash_rihs01(msgtype) == _rosidl_hash(msgtype), topic
    by_channel = {cid: topic for cid, (_, topic, _) in found["channels"].items()}
    for topic in TYPES:
        assert [m[3] for m in found["messages"] if by_channel[m[0]] == topic] == written[topic]
    assert all(log == publish for _, log, publish, _ in found["messages"])
    assert found["statistics"] == (15, 3, 3)


def test_rosbags_reads_it_and_checks_the_stored_hashes(tmp_path) -> None:
    written = _write(tmp_path / "bag")
    with AnyReader([tmp_path / "bag"]) as reader:  # verifies each stored hash against its definition
        assert {c.topic: c.digest for c in reader.connections} == {
            topic: _rosidl_hash(msgtype) for topic, (msgtype, _) in TYPES.items()
        }
        assert sum(1 for _ in reader.messages()) == 15
    bag = read_bag(tmp_path / "bag", keep_raw=True)
    assert {topic: bag[topic].raw for topic in TYPES} == written


def test_the_mcap_library_reads_it(tmp_path) -> None:
    mcap_reader = pytest.importorskip("mcap.reader")  # not a dependency: checked where it is installed
    written = _write(tmp_path / "bag")
    with open(tmp_path / "bag" / "bag.mcap", "rb") as stream:
        reader = mcap_reader.make_reader(stream)
        messages = [(channel.topic, message.data) for _, channel, message in reader.iter_messages()]
    assert sorted(messages) == sorted((t, d) for t, datas in written.items() for d in datas)


def test_sqlite3_storage_reads_back_the_same(tmp_path) -> None:
    written = _write(tmp_path / "bag", storage="sqlite3")
    bag = read_bag(tmp_path / "bag", keep_raw=True)
    assert bag.storage == "sqlite3"
    assert {topic: bag[topic].raw for topic in TYPES} == written


def test_every_configured_topic_type_has_rosidls_hash() -> None:
    config = load_recording_config(default_recording_config_path())
    assert "/clock" in config.topics and "/sim/foot_positions" in config.topics
    store = curtainbot_typestore()
    for topic, msgtype in config.topic_types().items():
        assert msgtype, topic
        message_class(msgtype)  # importable here, as the recorder needs
        _, digest = message_definition(store, msgtype)
        assert digest == _rosidl_hash(msgtype), topic
