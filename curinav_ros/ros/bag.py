"""rosbag2 bags through the ``rosbags`` library: sim_node's recorder and the replay's reader.

Messages are serialised by rclpy (CDR, what rosbag2 stores) and written with
``rosbags.rosbag2.Writer`` in MCAP storage; message definitions and type hashes
come from the library's Jazzy type store, so ``ros2 bag info``, Foxglove and the
``mcap`` / ``rosbags`` readers open the result.

- ``record:=DIR`` writes a rosbag2 bag directory (``metadata.yaml`` + one ``.mcap``).
- ``record:=FILE.mcap`` writes a single MCAP file: the bag is written into a
  hidden directory beside it (``.FILE.mcap.part``), and on close its ``.mcap``
  is moved to ``FILE.mcap`` and the directory removed (an MCAP file carries its
  own schemas and channels).

Log times are the messages' stamps (simulated time in lockstep), each at least
1 ns after the previous one, so the bag keeps the order in which things
happened: a state, then the command that answered it.
"""

from __future__ import annotations

import importlib
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rclpy.serialization import deserialize_message, serialize_message


class BagError(Exception):
    """A bag cannot be written or read; the message says why."""


def msgtype_of(msg: Any) -> str:
    """The ROS 2 type name of an rclpy message, e.g. ``sensor_msgs/msg/LaserScan``."""
    cls = type(msg)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def message_class(msgtype: str) -> type:
    """The rclpy class of ``pkg/msg/Name`` (BagError when it is not installed)."""
    parts = msgtype.split("/")
    if len(parts) != 3:
        raise BagError(f"not a message type name: {msgtype!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise BagError(f"message type {msgtype} is not installed") from None


def offered_qos(profile: Any) -> list[Any]:
    """An rclpy QoSProfile as the rosbags ``Qos`` a bag stores for its topic (what
    ``ros2 bag play`` offers again: the latched map and goal stay transient local)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def time(duration: Any) -> Any:
        sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
        return QosTime(sec=sec, nsec=nsec)

    return [
        Qos(
            history=QosHistory[profile.history.name],
            depth=int(profile.depth),
            reliability=QosReliability[profile.reliability.name],
            durability=QosDurability[profile.durability.name],
            deadline=time(profile.deadline),
            lifespan=time(profile.lifespan),
            liveliness=QosLiveliness[profile.liveliness.name],
            liveliness_lease_duration=time(profile.liveliness_lease_duration),
            avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
        )
    ]


class BagRecorder:
    """Writes rclpy messages into a rosbag2 bag (MCAP storage) at ``path``."""

    def __init__(self, path: str | Path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        from rosbags.typesys import Stores, get_typestore

        self.target = Path(path)
        self.single_file = self.target.suffix == ".mcap"
        if self.target.exists():
            raise BagError(f"{self.target} exists already")
        if self.single_file:
            bag_dir = self.target.parent / f".{self.target.name}.part"
            shutil.rmtree(bag_dir, ignore_errors=True)  # a stopped recording's leftovers
        else:
            bag_dir = self.target
        self.bag_dir = bag_dir
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        try:
            bag_dir.parent.mkdir(parents=True, exist_ok=True)
            self.writer = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
            self.writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"cannot write {bag_dir}: {exc}") from None
        self.connections: dict[tuple[str, str], Any] = {}
        self.last_ns = 0
        self.count = 0
        self.closed = False

    def write(self, topic: str, msg: Any, stamp_ns: int, qos: Any = None) -> None:
        """Append ``msg`` on ``topic`` at log time ``stamp_ns`` (nudged to keep the order);
        ``qos``: the rclpy QoSProfile it was published or received with (stored once per topic)."""
        if self.closed:
            return
        msgtype = msgtype_of(msg)
        key = (topic, msgtype)
        conn = self.connections.get(key)
        if conn is None:
            offered = offered_qos(qos) if qos is not None else []
            conn = self.writer.add_connection(
                topic, msgtype, typestore=self.typestore, offered_qos_profiles=offered
            )
            self.connections[key] = conn
        self.last_ns = max(int(stamp_ns), self.last_ns + 1)
        self.writer.write(conn, self.last_ns, serialize_message(msg))
        self.count += 1

    def close(self) -> Path:
        """Finish the bag (metadata, MCAP summary); returns the path of what was written."""
        if self.closed:
            return self.target
        self.closed = True
        self.writer.close()
        if self.single_file:
            (mcap,) = sorted(self.bag_dir.glob("*.mcap"))
            mcap.replace(self.target)
            shutil.rmtree(self.bag_dir)
        return self.target


def read_messages(path: str | Path, topics: set[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time ns, rclpy message) of a bag in log-time order: a rosbag2 directory
    (MCAP or sqlite3 storage) or a single ``.mcap`` / ``.db3`` file. Types not installed here
    are skipped unless asked for in ``topics``."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    try:
        reader = Reader(Path(path))
        reader.open()
    except (ReaderError, FileNotFoundError, ValueError, OSError) as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from None
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        classes: dict[str, type] = {}
        for c in conns:
            try:
                classes[c.msgtype] = message_class(c.msgtype)
            except BagError:
                if topics is not None:
                    raise
        conns = [c for c in conns if c.msgtype in classes]
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield conn.topic, int(t_ns), deserialize_message(bytes(raw), classes[conn.msgtype])
    finally:
        reader.close()


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic name -> message type of a bag."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    try:
        with Reader(Path(path)) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except (ReaderError, FileNotFoundError, ValueError, OSError) as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from None
