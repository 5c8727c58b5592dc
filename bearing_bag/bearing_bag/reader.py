"""Reading rosbag2 MCAP bags (a bag folder or a bare ``.mcap`` file), with clear errors.

Checks before anything is played: MCAP magic at both ends (a missing end magic means
the recording was interrupted: run ``bag_repair``), profile ``ros2``, message encoding
``cdr``, schema encoding ``ros2msg``; chunk CRCs are validated while reading.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterator, Optional, Sequence

import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader

from .errors import BagError
from .metadata import METADATA_FILE, TopicInfo, read_metadata
from .qos import parse_qos_profiles

MCAP_MAGIC = b'\x89MCAP0\r\n'


@dataclass
class BagMessage:
    """One serialized message of a bag; times in ns."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


def _repair_hint(bag: Path) -> str:
    return f'repair it with `rig-run bearing_bag bag_repair {bag}`'


def check_mcap_file(path: Path, bag: Optional[Path] = None) -> None:
    """Raise :class:`BagError` unless ``path`` is a complete MCAP file of profile ``ros2``."""
    bag = bag or path
    try:
        size = path.stat().st_size
        with open(path, 'rb') as f:
            head = f.read(64)
            if size >= 8:
                f.seek(-8, io.SEEK_END)
            tail = f.read(8)
    except OSError as exc:
        raise BagError(f'{path}: cannot read ({exc.strerror}); check the path') from None
    if not head.startswith(MCAP_MAGIC):
        raise BagError(f'{path}: not an MCAP file (no MCAP magic at the start); give a bag '
                       'folder or .mcap file written by ros2 bag / this recorder / rosbags')
    # Header record: opcode 0x01, uint64 length, string profile (uint32 length + bytes).
    if len(head) < 8 + 1 + 8 + 4 or head[8] != 0x01:
        raise BagError(f'{path}: MCAP file without a header record; the file is corrupt')
    plen = int.from_bytes(head[17:21], 'little')
    profile = head[21:21 + plen].decode('utf-8', 'replace')
    if profile != 'ros2':
        raise BagError(f'{path}: MCAP profile is {profile!r}, not \'ros2\'; this is not a ROS 2 '
                       'bag (convert it, e.g. with rosbags-convert, or record it with ros2 bag)')
    if tail != MCAP_MAGIC:
        raise BagError(f'{path}: truncated (no MCAP footer: the recording was interrupted or the '
                       f'copy is incomplete); {_repair_hint(bag)}')


class BagReader:
    """A rosbag2 MCAP bag opened for reading.

    Parameters
    ----------
    path : path
        A bag folder (``metadata.yaml`` + ``.mcap`` files; without ``metadata.yaml`` the
        folder's ``*.mcap`` files in name order) or one ``.mcap`` file.
    """

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f'{self.path}: no such bag folder or file')
        self.custom_data: Dict[str, str] = {}
        self.ros_distro = ''
        if self.path.is_dir():
            if (self.path / METADATA_FILE).is_file():
                info = read_metadata(self.path)
                self.files = [self.path / p for p in info.get('relative_file_paths', [])]
                self.custom_data = dict(info.get('custom_data') or {})
                self.ros_distro = str(info.get('ros_distro') or '')
                missing = [str(p) for p in self.files if not p.is_file()]
                if missing:
                    raise BagError(f'{self.path}: metadata.yaml lists missing files '
                                   f'{", ".join(missing)}; {_repair_hint(self.path)}')
            else:
                self.files = sorted(self.path.glob('*.mcap'))
            if not self.files:
                raise BagError(f'{self.path}: no .mcap files; not an MCAP bag folder')
        else:
            self.files = [self.path]
        self.topics: Dict[str, TopicInfo] = {}
        self.metadata_records: Dict[str, Dict[str, str]] = {}
        self.start_ns: Optional[int] = None
        self.end_ns: Optional[int] = None
        self.message_count = 0
        for f in self.files:
            self._scan(f)
        if self.start_ns is None:
            self.start_ns = self.end_ns = 0

    def _scan(self, path: Path) -> None:
        check_mcap_file(path, self.path)
        try:
            with open(path, 'rb') as fh:
                reader = make_reader(fh, validate_crcs=True)
                summary = reader.get_summary()
                if summary is None or summary.statistics is None:
                    raise BagError(f'{path}: MCAP file without summary statistics; '
                                   f'{_repair_hint(self.path)}')
                records: Dict[str, Dict[str, str]] = {}
                for meta in reader.iter_metadata():     # a later record of a name wins: the
                    records[meta.name] = dict(meta.metadata)   # rosbag2 one of the close
                for name, data in records.items():
                    self.metadata_records.setdefault(name, data)
        except McapError as exc:
            raise BagError(f'{path}: corrupt MCAP file ({exc}); {_repair_hint(self.path)}') \
                from None
        stats = summary.statistics
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            if ch.message_encoding != 'cdr':
                raise BagError(f'{path}: topic {ch.topic} has message encoding '
                               f'{ch.message_encoding!r}, not \'cdr\'; not a ROS 2 bag')
            if schema is None or schema.encoding != 'ros2msg':
                enc = schema.encoding if schema else 'none'
                raise BagError(f'{path}: topic {ch.topic} has schema encoding {enc!r}, not '
                               '\'ros2msg\'; not a ROS 2 bag')
            topic = self.topics.get(ch.topic)
            if topic is None:
                topic = TopicInfo(
                    name=ch.topic, type=schema.name,
                    offered_qos_profiles=parse_qos_profiles(
                        ch.metadata.get('offered_qos_profiles', '')),
                    type_description_hash=ch.metadata.get('topic_type_hash', ''),
                    definition=schema.data.decode('utf-8', 'replace'))
                self.topics[ch.topic] = topic
            elif topic.type != schema.name:
                raise BagError(f'{path}: topic {ch.topic} has two types, {topic.type} and '
                               f'{schema.name}')
            topic.message_count += stats.channel_message_counts.get(cid, 0)
        if stats.message_count:
            s, e = stats.message_start_time, stats.message_end_time
            self.start_ns = s if self.start_ns is None else min(self.start_ns, s)
            self.end_ns = e if self.end_ns is None else max(self.end_ns, e)
        self.message_count += stats.message_count

    @property
    def duration_ns(self) -> int:
        return (self.end_ns or 0) - (self.start_ns or 0)

    def messages(self, topics: Optional[Sequence[str]] = None,
                 start_ns: Optional[int] = None) -> Iterator[BagMessage]:
        """Messages in log-time order (file by file: split files follow each other in time).

        Parameters
        ----------
        topics : list of str, optional
            Only these topics (all when None).
        start_ns : int, optional
            Skip messages logged before this time [ns since the epoch].
        """
        if topics is not None:
            unknown = sorted(set(topics) - set(self.topics))
            if unknown:
                raise BagError(f'{self.path}: no topic {", ".join(unknown)} in the bag; topics: '
                               f'{", ".join(sorted(self.topics))}')
        for path in self.files:
            try:
                with open(path, 'rb') as fh:
                    reader = make_reader(fh, validate_crcs=True)
                    for schema, channel, msg in reader.iter_messages(
                            topics=list(topics) if topics is not None else None,
                            starting_at=start_ns, log_time_order=True):
                        yield BagMessage(channel.topic, schema.name, msg.log_time,
                                         msg.publish_time, msg.data)
            except McapError as exc:
                raise BagError(f'{path}: corrupt MCAP data ({exc}); {_repair_hint(self.path)}') \
                    from None
            except (EOFError, ValueError, struct.error, zstandard.ZstdError) as exc:
                raise BagError(f'{path}: corrupt MCAP data ({exc or type(exc).__name__}); '
                               f'{_repair_hint(self.path)}') from None
