"""Message types for rosbags: ROS 2 Jazzy's standard types plus the installed definitions.

A bag stores each topic's full message definition (MCAP schema, rosbag2 `ros2msg`), so
that `ros2 bag play` and other tools decode it without our packages. The definitions come
from rosbags' Jazzy store, and for any other type (ours above all) from the `.msg` file
the package installed in share/<package>/msg, as rosbag2 itself does. Reading a bag
prefers the definitions stored in it (a bag from the robot carries its own).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path

from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype
from rosbags.typesys.store import Typestore

from curtainbot_bags.exceptions import BagsError

SOURCE_MSG_DIR = Path(__file__).resolve().parents[2] / "curtainbot_msgs" / "msg"  # src/curtainbot_msgs/msg


def installed_msg_file(msgtype: str) -> Path | None:
    """share/<package>/msg/<Name>.msg of `pkg/msg/Name` in the ament index (None if absent)."""
    package, kind, name = _split(msgtype)
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        path = Path(get_package_share_directory(package)) / kind / f"{name}.msg"
    except PackageNotFoundError:
        path = None
    if (path is None or not path.is_file()) and package == "curtainbot_msgs":
        path = SOURCE_MSG_DIR / f"{name}.msg"  # source tree, before the workspace is installed
    return path if path is not None and path.is_file() else None


def _split(msgtype: str) -> tuple[str, str, str]:
    parts = msgtype.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise BagsError(f"message type {msgtype!r}: expected package/msg/Name")
    return parts[0], parts[1], parts[2]


def _nested_types(store: Typestore, msgtype: str) -> set[str]:
    """Names of the message types that `msgtype`'s fields refer to."""
    nested = set()
    for _, desc in store.fielddefs[msgtype][1]:
        node, value = desc
        if node in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            node, value = value[0]
        if node == Nodetype.NAME:
            nested.add(value)
    return nested


def ensure_type(store: Typestore, msgtype: str) -> None:
    """Register `msgtype` and the types it uses from their installed .msg files, unless the
    store knows them already; BagsError if a definition cannot be found."""
    pending = [msgtype]
    while pending:
        name = pending.pop()
        if name not in store.fielddefs:
            path = installed_msg_file(name)
            if path is None:
                raise BagsError(f"no definition of {name}: not in rosbags' Jazzy store and no installed .msg file")
            try:
                store.register(get_types_from_msg(path.read_text(), name))
            except TypesysError as error:
                raise BagsError(f"{path}: cannot parse the definition of {name}: {error}") from error
        pending.extend(t for t in _nested_types(store, name) if t not in store.fielddefs)


@functools.cache
def curtainbot_typestore() -> Typestore:
    """rosbags' ROS 2 Jazzy types and every curtainbot_msgs message (one shared store; it
    only ever grows, by `ensure_type`)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    example = installed_msg_file("curtainbot_msgs/msg/JointCommand")
    if example is None:
        raise BagsError("curtainbot_msgs definitions not found (neither installed nor in the source tree)")
    for path in sorted(example.parent.glob("*.msg")):
        ensure_type(store, f"curtainbot_msgs/msg/{path.stem}")
    return store


def message_definition(store: Typestore, msgtype: str) -> tuple[str, str]:
    """(ros2msg definition text as rosbag2 stores it, RIHS01 type hash) of `msgtype`."""
    ensure_type(store, msgtype)
    definition, _ = store.generate_msgdef(msgtype, ros_version=2)
    return definition, store.hash_rihs01(msgtype)


def bag_typestore(connections: Sequence[Connection], default: Typestore | None = None) -> Typestore:
    """A store for reading a bag: the definitions stored in it first (a robot's bag carries its
    own, which may differ from ours), then `default` (Jazzy + ours) for the rest."""
    store = get_typestore(Stores.EMPTY)
    for connection in connections:
        definition = connection.msgdef
        if definition.format == MessageDefinitionFormat.NONE or not definition.data:
            continue
        try:
            if definition.format == MessageDefinitionFormat.MSG:
                types = get_types_from_msg(definition.data, connection.msgtype)
            else:
                types = {}
                separator = "=" * 80 + "\n"
                parts = definition.data.split(separator)[1:] if definition.data.startswith(separator) else []
                for part in parts or [definition.data]:
                    types.update(get_types_from_idl(part.split("\n", 1)[1] if parts else part))
            store.register({name: types[name] for name in types if name not in store.fielddefs})
        except TypesysError:
            continue  # unparsable stored definition: the default's is used if it has one
    default = default if default is not None else curtainbot_typestore()
    for connection in connections:
        pending = [connection.msgtype]
        while pending:  # copy the type and what it uses from the default store
            name = pending.pop()
            if name in store.fielddefs:
                continue
            try:
                ensure_type(default, name)
            except BagsError:
                break  # unknown everywhere: that topic cannot be decoded (the reader says so)
            store.register({name: default.fielddefs[name]})
            pending.extend(_nested_types(default, name))
    return store


def deserialize_cdr(store: Typestore, data: bytes | memoryview, msgtype: str) -> object:
    """Decode one CDR message like `store.deserialize_cdr`, but also accept Fast-CDR's final
    padding to an 8-byte boundary: rosbags 0.11 allows at most 3 trailing bytes, while
    Fast DDS pads a message that ends in an empty sequence (JointState without efforts)
    with 4 more, so bytes recorded off the wire would be refused."""
    try:
        return store.deserialize_cdr(data, msgtype)
    except SerdeError as error:
        if "size mismatch" not in str(error):
            raise
    definition = store.get_msgdef(msgtype)
    decode = definition.deserialize_cdr_le if data[1] else definition.deserialize_cdr_be
    message, end = decode(data[4:], 0, definition.cls, store)
    if len(data) - 4 - end > 7:
        raise SerdeError(f"CDR message size mismatch for {msgtype!r}: {len(data) - 4 - end} bytes left over")
    return message
