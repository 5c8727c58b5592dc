"""Writing rosbag2-compatible MCAP bags (folder + metadata.yaml v9 + ``<name>_<i>.mcap``).

Every complete chunk goes to the kernel in one ``write`` as soon as it is closed (no
user-space buffering), so after a hard kill (SIGKILL) everything up to the last chunk
is on disk and :func:`bearing_bag.repair.repair_bag` restores the summary and
``metadata.yaml``. Chunks close when they exceed ``chunk_size`` bytes or when
:meth:`BagWriter.flush` is called (the recorder does so every ``flush_interval``).
"""

from __future__ import annotations

import datetime
import errno
import os
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from mcap.writer import CompressionType, Writer

from .errors import BagError
from .metadata import FileInfo, TopicInfo, build_metadata, dump_metadata, write_metadata
from .qos import dump_qos_yaml, parse_qos_profiles
from .schema import msg_definition, split_type_name, type_hash

PROFILE = 'ros2'
LIBRARY = 'bearing_rig bag writer; mcap-python'
DEFAULT_CHUNK_SIZE = 1024 * 1024


def default_bag_name(now: Optional[datetime.datetime] = None) -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS``, the name ``ros2 bag record`` gives a new bag."""
    now = now or datetime.datetime.now()
    return now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class _DirectFile:
    """An append-only file whose writes go straight to the kernel (no user buffer).

    ``good_offset`` is the end of the last write that completed; a failed write (full
    disk) is cut back to it so that the file ends on a record boundary.
    """

    def __init__(self, path: Path):
        self.path = path
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0
        self.good_offset = 0

    def write(self, data) -> int:
        mv = memoryview(data)
        try:
            while mv:
                n = os.write(self._fd, mv)
                mv = mv[n:]
                self._pos += n
        except OSError:
            try:
                os.ftruncate(self._fd, self.good_offset)
                self._pos = self.good_offset
            except OSError:
                pass
            raise
        self.good_offset = self._pos
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class _Topic:
    def __init__(self, info: TopicInfo, definition: str):
        self.info = info
        self.definition = definition
        self.channel_id = 0


def output_problem(bag_dir) -> Optional[str]:
    """Why ``bag_dir`` cannot be a new bag folder (it exists and is not an empty folder), or None.

    Checked by :class:`BagWriter` and, before anything starts, by the executables that take
    an output path (a bad path is a bad parameter there: exit 2).
    """
    bag_dir = Path(bag_dir)
    if bag_dir.exists() and (not bag_dir.is_dir() or any(bag_dir.iterdir())):
        return (f'{bag_dir}: exists and is not an empty folder; choose a new bag name '
                '(bags are never overwritten)')
    return None


class BagWriter:
    """Write a rosbag2 MCAP bag.

    Parameters
    ----------
    bag_dir : path
        The bag folder; created. It must not exist, or be an empty folder.
    chunk_size : int
        Uncompressed bytes per MCAP chunk (zstd compressed).
    max_file_bytes : int
        Split to a new ``_<i>.mcap`` file when a file exceeds this size [bytes]; 0 = never.
    max_file_duration_s : float
        Split when a file spans more than this [s] of log time; 0 = never.
    custom_data : dict of str to str
        Stored in ``metadata.yaml`` ``custom_data``.
    metadata_records : dict of str to dict
        MCAP metadata records (name -> string map) written into every file.
    """

    def __init__(self, bag_dir, *, chunk_size: int = DEFAULT_CHUNK_SIZE, max_file_bytes: int = 0,
                 max_file_duration_s: float = 0.0, custom_data: Optional[Dict[str, str]] = None,
                 metadata_records: Optional[Dict[str, Dict[str, str]]] = None):
        self.bag_dir = Path(bag_dir)
        if chunk_size < 1024:
            raise BagError(f'chunk_size {chunk_size} is too small; use >= 1024 bytes')
        if max_file_bytes < 0 or max_file_duration_s < 0:
            raise BagError('max_file_bytes and max_file_duration_s must be >= 0 (0 = no split)')
        self.chunk_size = int(chunk_size)
        self.max_file_bytes = int(max_file_bytes)
        self.max_file_duration_ns = int(max_file_duration_s * 1e9)
        self.custom_data = dict(custom_data or {})
        self.metadata_records = {k: dict(v) for k, v in (metadata_records or {}).items()}
        build_metadata([], [], self.custom_data)     # validates custom_data
        try:
            problem = output_problem(self.bag_dir)
            if problem:
                raise BagError(problem)
            self.bag_dir.mkdir(parents=True, exist_ok=True)
            probe = self.bag_dir / '.write_test'
            probe.write_bytes(b'')
            probe.unlink()
        except OSError as exc:
            raise BagError(f'{self.bag_dir}: cannot create the bag folder '
                           f'({exc.strerror or exc}); choose a writable output path') from None
        self.name = self.bag_dir.name
        self._topics: Dict[str, _Topic] = {}
        self._files: List[FileInfo] = []
        self._file_topic_counts: Dict[str, int] = {}
        self._stream: Optional[_DirectFile] = None
        self._mcap: Optional[Writer] = None
        self._file_end_ns = 0
        self._failed: Optional[str] = None
        self._closed = False
        self._open_file()

    # -- topics ------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str, qos_profiles: Sequence[dict] = (),
                  type_description_hash: Optional[str] = None,
                  definition: Optional[str] = None) -> None:
        """Declare a topic; schema text and type hash come from the ament index if not given."""
        if name in self._topics:
            return
        pkg, t = split_type_name(type_name)
        type_name = f'{pkg}/msg/{t}'
        if definition is None:
            definition = msg_definition(type_name)
        if type_description_hash is None:
            type_description_hash = type_hash(type_name) or ''
        info = TopicInfo(name=name, type=type_name,
                         offered_qos_profiles=parse_qos_profiles(list(qos_profiles)),
                         type_description_hash=type_description_hash)
        topic = _Topic(info, definition)
        self._topics[name] = topic
        self._register(topic)

    @property
    def topics(self) -> List[TopicInfo]:
        return [t.info for t in self._topics.values()]

    # -- writing -----------------------------------------------------------------
    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        """Append one serialized (CDR) message of a declared topic."""
        self._check_open()
        t = self._topics.get(topic)
        if t is None:
            raise BagError(f'topic {topic!r} was not declared with add_topic()')
        f = self._files[-1]
        if self.max_file_duration_ns and f.message_count and \
                log_time_ns - f.starting_time_ns > self.max_file_duration_ns:
            self._split()
            f = self._files[-1]
        before = self._stream.tell()
        self._guard(self._mcap.add_message, t.channel_id, int(log_time_ns), data,
                    int(log_time_ns if publish_time_ns is None else publish_time_ns))
        if f.message_count == 0:
            f.starting_time_ns = int(log_time_ns)
            self._file_end_ns = int(log_time_ns)
        else:
            f.starting_time_ns = min(f.starting_time_ns, int(log_time_ns))
        self._file_end_ns = max(self._file_end_ns, int(log_time_ns))
        f.duration_ns = self._file_end_ns - f.starting_time_ns
        f.message_count += 1
        t.info.message_count += 1
        if self._stream.tell() != before and self.max_file_bytes and \
                self._stream.tell() >= self.max_file_bytes:
            self._split()

    def flush(self) -> None:
        """Close the open chunk and hand it to the kernel (bounds the loss on a hard kill)."""
        self._check_open()
        self._guard(self._mcap.flush)

    @property
    def bytes_written(self) -> int:
        """Bytes in all files so far."""
        done = sum((self.bag_dir / f.path).stat().st_size for f in self._files[:-1])
        return done + (self._stream.tell() if self._stream else 0)

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self._files)

    def metadata(self) -> dict:
        """The current ``metadata.yaml`` document."""
        return build_metadata(self.topics, self._files, self.custom_data)

    def close(self) -> None:
        """Finish the open file (summary, footer) and write ``metadata.yaml``."""
        if self._closed:
            return
        self._closed = True
        if self._failed:
            self._write_metadata_quietly()
            return
        self._finish_file_and_metadata()

    # -- internals -----------------------------------------------------------------
    def _check_open(self) -> None:
        if self._failed:
            raise self._error()
        if self._closed:
            raise BagError(f'{self.bag_dir}: the bag is closed')

    def _error(self) -> BagError:
        return BagError(self._failed)

    def _fail(self, exc: OSError) -> None:
        path = self._stream.path if self._stream else self.bag_dir
        why = 'the disk is full' if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
        self._failed = (f'{path}: write failed: {why}. Recording stopped; the complete chunks '
                        f'already written are kept. Fix the cause (e.g. free space), then run '
                        f'`rig-run bearing_bag bag_repair {self.bag_dir}` to restore the '
                        'summary and metadata.yaml')
        if self._stream:
            self._stream.close()

    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except OSError as exc:
            self._fail(exc)
            self._write_metadata_quietly()
            raise self._error() from None

    def _write_metadata_quietly(self) -> None:
        try:
            write_metadata(self.bag_dir, self.metadata())
        except OSError:
            pass

    def _open_file(self) -> None:
        index = len(self._files)
        rel = f'{self.name}_{index}.mcap'
        try:
            self._stream = _DirectFile(self.bag_dir / rel)
        except OSError as exc:
            raise BagError(f'{self.bag_dir / rel}: cannot create ({exc.strerror}); choose a '
                           'writable output path') from None
        self._files.append(FileInfo(path=rel))
        self._mcap = Writer(self._stream, chunk_size=self.chunk_size,
                            compression=CompressionType.ZSTD)
        self._guard(self._mcap.start, PROFILE, LIBRARY)
        # rosbag2 writes its metadata record at open too (SequentialWriter::open ->
        # update_metadata), so a file cut short by a kill still says what it is.
        self._guard(self._mcap.add_metadata, 'rosbag2', self._rosbag2_record())
        for name, data in self.metadata_records.items():
            self._guard(self._mcap.add_metadata, name, data)
        for topic in self._topics.values():
            self._register(topic)

    def _register(self, topic: _Topic) -> None:
        info = topic.info
        schema_id = self._guard(self._mcap.register_schema, info.type, 'ros2msg',
                                topic.definition.encode('utf-8'))
        meta = {'offered_qos_profiles': dump_qos_yaml(info.offered_qos_profiles),
                'topic_type_hash': info.type_description_hash}
        topic.channel_id = self._guard(self._mcap.register_channel, info.name, 'cdr',
                                       schema_id, meta)

    def _rosbag2_record(self) -> Dict[str, str]:
        """The ``rosbag2`` metadata record: the bag's metadata as it stands now."""
        return {'serialized_metadata':
                dump_metadata(self.metadata()['rosbag2_bagfile_information'])}

    def _finish_file(self) -> None:
        self._mcap.add_metadata('rosbag2', self._rosbag2_record())
        self._mcap.finish()
        os.fsync(self._stream._fd)
        self._stream.close()

    def _finish_file_and_metadata(self) -> None:
        """Complete the open .mcap file and rewrite metadata.yaml; an OSError (full disk,
        lost permission) marks the bag failed and is raised as a BagError naming the file."""
        try:
            self._finish_file()
            write_metadata(self.bag_dir, self.metadata())
        except OSError as exc:
            self._fail(exc)
            raise self._error() from None

    def _split(self) -> None:
        self._finish_file_and_metadata()
        self._open_file()

