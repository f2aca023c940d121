"""Bags in the rosbag2 MCAP layout, written with ``mcap`` and read with ``mcap`` or ``rosbags``.

No ROS needed here (rclpy is not imported).  A bag is a folder holding ``metadata.yaml`` and one
or more ``<bag>_<i>.mcap`` files (profile ``ros2``; schemas ``ros2msg`` with the full message
definition text from rosbags' ``generate_msgdef``; messages ``cdr``), which ``ros2 bag info`` /
``ros2 bag play`` of a full ROS 2 install read.

* :func:`typestore` -- rosbags type store (ROS 2 Jazzy) with ``cdpr_msgs`` registered from
  ``msg_defs/cdpr_msgs/msg/*.msg`` (or the installed ``share/cdpr_msgs/msg``);
* :class:`BagWriter` -- chunked, compressed (zstd) writer that splits by size or duration and
  keeps ``metadata.yaml`` valid at all times (provisional at start and at each split, final at
  :meth:`BagWriter.close`).  Each file is a valid (truncated) MCAP from its first byte on: the
  header and every schema and channel are on disk as soon as they are declared (written outside
  the chunks, and repeated inside the first chunk that uses them, as the MCAP specification
  allows for identical records), and :meth:`BagWriter.flush` closes the open chunk (the
  recorder calls it every ``flush_period``), so a ``kill -9`` loses at most that much;
* as rosbag2 (ROS 2 Jazzy, ``rosbag2_storage_mcap``) writes them: each channel's metadata holds
  ``offered_qos_profiles`` and ``topic_type_hash`` (:func:`type_hash`: the RIHS01 hash of the
  installed type description), and each closed file a Metadata record named ``rosbag2`` with key
  ``serialized_metadata`` (the bag's metadata, ``metadata.yaml``'s
  ``rosbag2_bagfile_information`` as YAML text);
* :func:`iter_raw` -- tolerant reader: every message of every complete chunk, also of files cut
  short (``kill -9``: no summary, no footer);
* :func:`recover` -- rewrites such cut files into complete ones (summary + footer) and rewrites
  metadata.yaml, after which ``rosbags`` (which needs the footer) reads the bag too;
* :func:`read_rosbags` / :func:`read_mcap` -- decoded messages, for tests and analysis.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from collections.abc import Iterable, Iterator
from functools import lru_cache
from typing import Any, BinaryIO

import yaml
from mcap.data_stream import RecordBuilder
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

__all__ = [
    "BagWriter", "Raw", "is_complete", "iter_raw", "mcap_files", "metadata_info", "msg_defs_dir", "msgdef", "qos_dict",
    "qos_yaml", "read_mcap", "read_rosbags", "recover", "type_hash", "typestore", "write_metadata",
]

PathLike = str | os.PathLike[str]

BAG_VERSION = 9  # rosbag2 metadata version of ROS 2 Jazzy
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
LIBRARY = "cdpr_monitor.bagio (mcap python)"
METADATA_NAME = "rosbag2"  # the MCAP Metadata record rosbag2 writes ...
METADATA_KEY = "serialized_metadata"  # ... and its key (value: the bag metadata as YAML)


# --------------------------------------------------------------------------- types


def msg_defs_dir() -> pathlib.Path:
    """Folder with the ``cdpr_msgs`` ``.msg`` files: the repository's ``msg_defs/cdpr_msgs/msg``
    or, outside the repository, the installed ``share/cdpr_msgs/msg``."""
    repo = pathlib.Path(__file__).resolve().parents[3] / "msg_defs" / "cdpr_msgs" / "msg"
    if repo.is_dir():
        return repo
    try:
        from ament_index_python.packages import get_package_share_directory

        share = pathlib.Path(get_package_share_directory("cdpr_msgs")) / "msg"
    except (ImportError, LookupError, ValueError):
        share = pathlib.Path()
    if share.is_dir():
        return share
    raise FileNotFoundError("cannot find the cdpr_msgs .msg files (msg_defs/cdpr_msgs/msg or share/cdpr_msgs/msg)")


@lru_cache(maxsize=1)
def typestore() -> Any:
    """rosbags type store of ROS 2 Jazzy plus ``cdpr_msgs/msg/*``."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for path in sorted(msg_defs_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf8"), f"cdpr_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def msgdef(typename: str) -> str:
    """Full ROS 2 message definition text of ``pkg/msg/Type`` (rosbag2 MCAP schema data)."""
    text, _ = typestore().generate_msgdef(typename, ros_version=2)
    return str(text)


@lru_cache(maxsize=256)
def type_hash(typename: str) -> str:
    """The RIHS01 type hash of ``pkg/msg/Type`` (what rclpy's ``topic_type_hash`` shows for a
    publisher of it), read from the type description rosidl generated at build time:
    ``share/<pkg>/msg/<Type>.json`` (``type_hashes[0].hash_string``) under each prefix of
    ``AMENT_PREFIX_PATH`` or the repository's ``install/``.  '' if not found (the type is
    not installed here)."""
    pkg, kind, name = typename.split("/")
    prefixes = [pathlib.Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(pathlib.Path(__file__).resolve().parents[3] / "install" / pkg)
    for prefix in prefixes:
        path = prefix / "share" / pkg / kind / f"{name}.json"
        try:
            hashes = json.loads(path.read_text(encoding="utf8"))["type_hashes"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        for h in hashes:
            if isinstance(h, dict) and h.get("type_name") == typename and str(h.get("hash_string", "")):
                return str(h["hash_string"])
    return ""


_installed_type_hash = type_hash  # (BagWriter.add_topic has a parameter of that name)


def qos_yaml(profiles: Iterable[dict[str, Any]]) -> str:
    """The offered QoS profiles as rosbag2 (metadata version 9) writes them in MCAP channel
    metadata: a YAML list of mappings (see :func:`qos_dict`)."""
    return str(yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False))


def qos_dict(
    history: str = "keep_last", depth: int = 10, reliability: str = "reliable", durability: str = "volatile",
    deadline_ns: int = 0, lifespan_ns: int = 0, liveliness: str = "automatic", lease_ns: int = 0,
) -> dict[str, Any]:
    """One QoS profile in the rosbag2 metadata version 9 layout (names in lower case)."""

    def dur(ns: int) -> dict[str, int]:
        return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}

    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dur(deadline_ns),
        "lifespan": dur(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": dur(lease_ns),
        "avoid_ros_namespace_conventions": False,
    }


# --------------------------------------------------------------------------- writing


@dataclasses.dataclass
class _Topic:
    name: str
    typename: str
    qos: str = ""  # offered_qos_profiles YAML text
    type_hash: str = ""
    count: int = 0


@dataclasses.dataclass
class _File:
    name: str
    count: int = 0
    start_ns: int | None = None
    end_ns: int = 0


class BagWriter:
    """rosbag2-layout MCAP bag writer.

    ``chunk_size`` bytes (uncompressed) per chunk: a process killed with ``kill -9`` loses at most
    the chunk being filled.  ``max_file_size`` (bytes on disk, 0 = unlimited) and
    ``max_file_duration`` (ns of log time, 0 = unlimited) start a new ``<bag>_<i>.mcap`` file.
    Each file's header, schemas and channels are in the OS as soon as they are declared, and
    every finished chunk too (:meth:`flush` finishes the open one); see the module docstring.
    """

    def __init__(
        self,
        path: PathLike,
        compression: str = "zstd",
        chunk_size: int = 1024 * 1024,
        max_file_size: int = 0,
        max_file_duration: int = 0,
        ros_distro: str = "jazzy",
    ) -> None:
        self.path = pathlib.Path(path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"bag folder {self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                            "none": CompressionType.NONE, "": CompressionType.NONE}[compression]
        self.chunk_size = int(chunk_size)
        self.max_file_size = int(max_file_size)
        self.max_file_duration = int(max_file_duration)
        self.ros_distro = ros_distro
        self.topics: dict[str, _Topic] = {}
        self.files: list[_File] = []
        self.custom_data: dict[str, str] = {}
        self._stream: BinaryIO | None = None
        self._writer: Writer | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._unflushed = 0  # messages written since the last flush
        self.closed = False
        self._open_file()

    # -- public ----------------------------------------------------------------------------
    def add_topic(self, name: str, typename: str, qos: str = "", type_hash: str = "") -> None:
        """Declare a topic (``/name``, ``pkg/msg/Type``); idempotent."""
        if name in self.topics:
            return
        msgdef(typename)  # fail early on unknown types
        self.topics[name] = _Topic(name, typename, qos, type_hash or _installed_type_hash(typename))
        self._add_channel(self.topics[name])
        self.write_metadata()

    def set_type_hash(self, name: str, type_hash: str) -> None:
        """Record the type hash (``RIHS01_...``) of topic ``name`` for the metadata (empty: unknown)."""
        if name in self.topics and type_hash:
            self.topics[name].type_hash = type_hash

    def flush(self) -> None:
        """Write the open chunk (if it holds messages) and everything before it to the OS, so
        that a process killed now leaves every message written so far readable."""
        if self._writer is not None and self._stream is not None and self._unflushed:
            self._writer.flush()  # type: ignore[no-untyped-call]  # mcap's Writer is untyped
            self._unflushed = 0

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """One serialized (CDR) message; times in ns."""
        if self.closed:
            raise ValueError("bag is closed")
        f = self.files[-1]
        if f.count and (
            (self.max_file_size and self._stream is not None and self._stream.tell() >= self.max_file_size)
            or (self.max_file_duration and f.start_ns is not None and log_time - f.start_ns >= self.max_file_duration)
        ):
            self._close_file()
            self._open_file()
            f = self.files[-1]
        assert self._writer is not None
        t = self.topics[topic]
        self._writer.add_message(self._channels[topic], log_time=int(log_time), data=bytes(data),
                                 publish_time=int(log_time if publish_time is None else publish_time),
                                 sequence=t.count)
        t.count += 1
        f.count += 1
        self._unflushed += 1
        f.start_ns = log_time if f.start_ns is None else min(f.start_ns, log_time)
        f.end_ns = max(f.end_ns, log_time)

    def close(self) -> None:
        """Finish the current file (summary, footer) and write the final metadata.yaml."""
        if self.closed:
            return
        self._close_file()
        self.closed = True
        self.write_metadata()

    @property
    def message_count(self) -> int:
        """Messages written so far, all files."""
        return sum(f.count for f in self.files)

    def write_metadata(self) -> None:
        """metadata.yaml as rosbag2 writes it (atomically replaced)."""
        write_metadata(self.path, self.topics.values(), self.files, self.ros_distro, self.custom_data)

    def set_custom_data(self, key: str, value: str) -> None:
        """One ``custom_data`` entry of the bag metadata (metadata.yaml and the files'
        serialized metadata), e.g. the namespace of the robot recorded."""
        self.custom_data[str(key)] = str(value)
        self.write_metadata()

    # -- internals -----------------------------------------------------------------------------
    def _open_file(self) -> None:
        name = f"{self.path.name}_{len(self.files)}.mcap"
        # a buffered file that the writer uses as it is (it wraps an unbuffered one in a
        # BufferedWriter of its own, which held the first 8 KiB back), flushed here
        self._stream = open(self.path / name, "wb")  # noqa: SIM115 (closed in _close_file)
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=self.compression)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._unflushed = 0
        self._schemas = {}
        self._channels = {}
        self.files.append(_File(name))
        for t in self.topics.values():
            self._add_channel(t)
        self._stream.flush()
        self.write_metadata()

    def _add_channel(self, t: _Topic) -> None:
        """Register the topic's schema and channel with the writer (they go into the next chunk
        and the summary) and write them to the data section at once (between chunks: the
        writer keeps no record half-built between its calls)."""
        assert self._writer is not None and self._stream is not None
        out = RecordBuilder()
        if t.typename not in self._schemas:
            data = msgdef(t.typename).encode("utf8")
            sid = self._writer.register_schema(name=t.typename, encoding=SCHEMA_ENCODING, data=data)
            self._schemas[t.typename] = sid
            Schema(id=sid, name=t.typename, encoding=SCHEMA_ENCODING, data=data).write(out)
        metadata = channel_metadata(t)
        cid = self._writer.register_channel(
            topic=t.name, message_encoding=MESSAGE_ENCODING, schema_id=self._schemas[t.typename], metadata=metadata
        )
        self._channels[t.name] = cid
        Channel(id=cid, topic=t.name, message_encoding=MESSAGE_ENCODING, schema_id=self._schemas[t.typename],
                metadata=metadata).write(out)
        self._stream.write(out.end())  # type: ignore[no-untyped-call]  # (mcap's RecordBuilder)
        self._stream.flush()

    def _close_file(self) -> None:
        if self._writer is not None:
            self._writer.add_metadata(METADATA_NAME, {METADATA_KEY: serialized_metadata(
                self.topics.values(), self.files, self.ros_distro, self.custom_data)})
            self._writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer is untyped
            self._writer = None
        if self._stream is not None:
            self._stream.close()
            self._stream = None


def channel_metadata(t: _Topic) -> dict[str, str]:
    """The MCAP channel metadata of a topic as rosbag2 writes it (both keys always present)."""
    return {"offered_qos_profiles": t.qos, "topic_type_hash": t.type_hash}


def metadata_info(topics: Iterable[_Topic], files: list[_File], ros_distro: str = "jazzy",
                  custom_data: dict[str, str] | None = None) -> dict[str, Any]:
    """The bag metadata (``rosbag2_bagfile_information`` of metadata.yaml, version 9)."""
    starts = [f.start_ns for f in files if f.start_ns is not None]
    start = min(starts) if starts else 0
    end = max((f.end_ns for f in files if f.count), default=start)

    def file_entry(f: _File) -> dict[str, Any]:
        s = f.start_ns if f.start_ns is not None else 0
        return {
            "path": f.name,
            "starting_time": {"nanoseconds_since_epoch": s},
            "duration": {"nanoseconds": max(0, f.end_ns - s) if f.count else 0},
            "message_count": f.count,
        }

    info = {
        "version": BAG_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.count for f in files),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.typename,
                    "serialization_format": MESSAGE_ENCODING,
                    "offered_qos_profiles": yaml.safe_load(t.qos) if t.qos else [],
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.name for f in files],
        "files": [file_entry(f) for f in files],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ros_distro,
    }
    return info


def serialized_metadata(topics: Iterable[_Topic], files: list[_File], ros_distro: str = "jazzy",
                        custom_data: dict[str, str] | None = None) -> str:
    """The ``serialized_metadata`` value of the ``rosbag2`` Metadata record: the bag metadata as
    YAML (the mapping under ``rosbag2_bagfile_information``, as rosbag2 and rosbags write it)."""
    info = metadata_info(topics, files, ros_distro, custom_data)
    return str(yaml.safe_dump(info, default_flow_style=False, sort_keys=False))


def write_metadata(
    path: pathlib.Path, topics: Iterable[_Topic], files: list[_File], ros_distro: str = "jazzy",
    custom_data: dict[str, str] | None = None,
) -> None:
    """Write the rosbag2 ``metadata.yaml`` (version 9) of the bag folder ``path`` atomically."""
    info = metadata_info(topics, files, ros_distro, custom_data)
    text = yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False, sort_keys=False)
    tmp = path / "metadata.yaml.tmp"
    tmp.write_text(text, encoding="utf8")
    tmp.replace(path / "metadata.yaml")


# --------------------------------------------------------------------------- reading


@dataclasses.dataclass(frozen=True)
class Raw:
    """One message as stored: topic, ``pkg/msg/Type``, log time (ns), CDR bytes, file."""

    topic: str
    typename: str
    log_time: int
    data: bytes
    file: str


def mcap_files(bag: PathLike) -> list[pathlib.Path]:
    """The bag's .mcap files in order (from metadata.yaml if readable, else by name)."""
    path = pathlib.Path(bag)
    if path.is_file():
        return [path]
    try:
        info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        names = [path / n for n in info["relative_file_paths"]]
        if all(p.is_file() for p in names):
            return names
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        pass
    return sorted(path.glob("*.mcap"), key=lambda p: (len(p.name), p.name))


def iter_raw(bag: PathLike, errors: list[str] | None = None,
             channels: dict[str, str] | None = None) -> Iterator[Raw]:
    """Every message of the bag in file order, tolerating files cut short.

    The files are read sequentially (``mcap.stream_reader.StreamReader``, no summary needed) in
    file order; a file that ends inside a record (``kill -9``) yields the messages of its
    complete chunks and the reason it stopped is appended to ``errors`` (if given).  Every
    channel read (also of a topic without a message) is put in ``channels`` (if given) as
    topic -> ``pkg/msg/Type``.
    """
    for path in mcap_files(bag):
        schemas: dict[int, Schema] = {}
        chans: dict[int, Channel] = {}
        with open(path, "rb") as stream:
            try:
                for record in StreamReader(stream).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        chans[record.id] = record
                        if channels is not None:
                            sch = schemas.get(record.schema_id)
                            channels.setdefault(record.topic, sch.name if sch is not None else "")
                    elif isinstance(record, Message):
                        channel = chans.get(record.channel_id)
                        if channel is None:
                            raise McapError(f"no channel record found with id {record.channel_id}")
                        schema = schemas.get(channel.schema_id)
                        typename = schema.name if schema is not None else ""
                        yield Raw(channel.topic, typename, record.log_time, bytes(record.data), path.name)
            except Exception as err:  # McapError, EOFError, struct / decompression errors on cut data
                if errors is not None:
                    errors.append(f"{path.name}: {type(err).__name__}: {err}")


def is_complete(path: PathLike) -> bool:
    """True if the .mcap file ends with a footer and the closing magic."""
    p = pathlib.Path(path)
    size = p.stat().st_size
    if size < 8 + 37:
        return False
    with open(p, "rb") as f:
        f.seek(-8, os.SEEK_END)
        return f.read(8) == b"\x89MCAP0\r\n"


def recover(bag: PathLike) -> list[str]:
    """Rewrite every cut .mcap file of the bag into a complete one (messages of its complete
    chunks, with summary and footer) and rewrite metadata.yaml from the files' contents.

    Returns what was done, one line per file.  Complete files are left as they are.
    """
    path = pathlib.Path(bag)
    notes: list[str] = []
    topics: dict[str, _Topic] = {}
    files: list[_File] = []
    for mfile in mcap_files(path):
        complete = is_complete(mfile)
        errors: list[str] = []
        channels_meta: dict[str, dict[str, str]] = {}
        declared: dict[str, str] = {}  # every channel read, also of topics without a message
        with open(mfile, "rb") as stream:
            for channel in _channels_tolerant(stream):
                channels_meta.setdefault(channel.topic, dict(channel.metadata))
        msgs = list(iter_raw(mfile, errors, declared))
        for name, typename in declared.items():
            if typename and name not in topics and _known_type(typename):
                meta = channels_meta.get(name, {})
                topics[name] = _Topic(name, typename, meta.get("offered_qos_profiles", ""),
                                      meta.get("topic_type_hash", "") or type_hash(typename))
        f = _File(mfile.name)
        for m in msgs:
            t = topics.setdefault(m.topic, _Topic(m.topic, m.typename))
            meta = channels_meta.get(m.topic, {})
            t.qos = t.qos or meta.get("offered_qos_profiles", "")
            t.type_hash = t.type_hash or meta.get("topic_type_hash", "")
            t.count += 1
            f.count += 1
            f.start_ns = m.log_time if f.start_ns is None else min(f.start_ns, m.log_time)
            f.end_ns = max(f.end_ns, m.log_time)
        files.append(f)
        if complete:
            notes.append(f"{mfile.name}: complete, {f.count} messages")
            continue
        tmp = mfile.with_suffix(".mcap.tmp")
        with open(tmp, "wb") as out:
            w = Writer(out, compression=CompressionType.ZSTD)
            w.start(profile="ros2", library=LIBRARY)
            schema_ids: dict[str, int] = {}
            channel_ids: dict[str, int] = {}
            for name in [*declared, *(m.topic for m in msgs)]:
                if name not in channel_ids and name in topics:
                    t = topics[name]
                    if t.typename not in schema_ids:
                        schema_ids[t.typename] = w.register_schema(t.typename, SCHEMA_ENCODING,
                                                                   msgdef(t.typename).encode("utf8"))
                    channel_ids[name] = w.register_channel(name, MESSAGE_ENCODING, schema_ids[t.typename],
                                                           channel_metadata(t))
            for m in msgs:
                w.add_message(channel_ids[m.topic], log_time=m.log_time, data=m.data, publish_time=m.log_time)
            w.add_metadata(METADATA_NAME, {METADATA_KEY: serialized_metadata(topics.values(), files)})
            w.finish()  # type: ignore[no-untyped-call]  # mcap's Writer is untyped
        tmp.replace(mfile)
        notes.append(f"{mfile.name}: cut ({'; '.join(errors) or 'no footer'}); rewritten with {f.count} messages")
    write_metadata(path, topics.values(), files)
    return notes


def _channels_tolerant(stream: BinaryIO) -> Iterator[Channel]:
    """The channel records of a file, also of a cut one (up to the cut)."""
    try:
        for record in StreamReader(stream).records:
            if isinstance(record, Channel):
                yield record
    except Exception:  # cut file: the channels before the cut
        return


def _known_type(typename: str) -> bool:
    try:
        msgdef(typename)
    except Exception:  # not in the type store: its channel is not rewritten
        return False
    return True


def read_mcap(bag: PathLike) -> list[tuple[str, int, Any]]:
    """(topic, log time ns, message decoded by rosbags' CDR decoder) of every message,
    read with the mcap library (tolerant of cut files)."""
    store = typestore()
    return [(m.topic, m.log_time, store.deserialize_cdr(m.data, m.typename)) for m in iter_raw(bag)]


def read_rosbags(bag: PathLike) -> list[tuple[str, int, Any]]:
    """(topic, log time ns, decoded message) of every message, read with
    ``rosbags.highlevel.AnyReader`` (needs complete files: see :func:`recover`)."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([pathlib.Path(bag)], default_typestore=typestore()) as reader:
        for conn, timestamp, raw in reader.messages():
            out.append((conn.topic, timestamp, reader.deserialize(raw, conn.msgtype)))
    return out
