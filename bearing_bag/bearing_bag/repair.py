"""Repair of a bag whose recording was cut short (SIGKILL, power loss, full disk).

An MCAP file written by :class:`bearing_bag.writer.BagWriter` is a sequence of
self-contained records; every chunk carries its own CRC. After a hard kill the file
lacks the summary and footer, and the last chunk may be cut. :func:`repair_file` reads
the records in order up to the first incomplete or corrupt one, keeps every complete
chunk (schemas, channels, messages, metadata records) and writes a complete MCAP file
(summary, statistics, footer); :func:`repair_bag` does this for every file of a bag
folder and rewrites ``metadata.yaml``. The original file is kept as ``<file>.orig``
unless ``keep_backup=False``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

from mcap.reader import breakup_chunk, make_reader
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .errors import BagError
from .metadata import (
    METADATA_FILE,
    FileInfo,
    TopicInfo,
    build_metadata,
    dump_metadata,
    read_metadata,
    write_metadata,
)
from .qos import parse_qos_profiles
from .reader import MCAP_MAGIC, check_mcap_file
from .writer import LIBRARY, _DirectFile

__all__ = ['FileRepair', 'repair_file', 'repair_bag']


@dataclass
class FileRepair:
    """What :func:`repair_file` did to one file."""

    path: Path
    was_complete: bool
    messages: int
    chunks: int
    bytes_dropped: int
    problem: str = ''


@dataclass
class _Scan:
    header: Optional[Header]
    schemas: Dict[int, Schema]
    channels: Dict[int, Channel]
    messages: List[Message]
    metadata: List[Metadata]
    chunks: int
    good_end: int
    problem: str
    corrupt_chunks: int = 0


def _scan(path: Path) -> _Scan:
    schemas: Dict[int, Schema] = {}
    channels: Dict[int, Channel] = {}
    messages: List[Message] = []
    metadata: List[Metadata] = []
    header = None
    chunks = 0
    corrupt = 0
    good_end = 8
    problem = ''
    with open(path, 'rb') as f:
        if f.read(8) != MCAP_MAGIC:
            raise BagError(f'{path}: not an MCAP file (no MCAP magic at the start); nothing to '
                           'repair')
        f.seek(0)
        records = StreamReader(f, skip_magic=False, emit_chunks=True,
                               validate_crcs=False).records

        def keep(r) -> None:
            """File a schema, channel or message record (in a chunk or at the top level)."""
            if isinstance(r, Schema):
                schemas[r.id] = r
            elif isinstance(r, Channel):
                channels[r.id] = r
            elif isinstance(r, Message):
                messages.append(r)

        while True:
            try:
                rec = next(records)
            except StopIteration:
                break
            except Exception as exc:   # truncated or garbled record: stop here
                problem = f'{type(exc).__name__}: {exc}' if str(exc) else type(exc).__name__
                break
            if isinstance(rec, Chunk):
                try:
                    inner = list(breakup_chunk(rec, validate_crc=True))
                except Exception as exc:
                    # The record's framing held (its length was read), only its content is
                    # bad (CRC, zstd): drop this chunk, keep reading the ones after it.
                    corrupt += 1
                    problem = f'{corrupt} corrupt chunk(s) dropped ({exc})'
                    good_end = f.tell()
                    continue
                chunks += 1
                for r in inner:
                    keep(r)
            elif isinstance(rec, Header):
                header = rec
            elif isinstance(rec, Metadata):
                metadata.append(rec)
            else:
                keep(rec)
            good_end = f.tell()
    return _Scan(header, schemas, channels, messages, metadata, chunks, good_end, problem,
                 corrupt)


def _file_metadata_text(path: Path, scan: _Scan) -> str:
    """The ``rosbag2`` metadata record text of a repaired file (as rosbag2 writes per file)."""
    counts: Dict[int, int] = {}
    for m in scan.messages:
        counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
    topics = []
    for cid, ch in sorted(scan.channels.items()):
        schema = scan.schemas.get(ch.schema_id)
        topics.append(TopicInfo(ch.topic, schema.name if schema else '',
                                parse_qos_profiles(ch.metadata.get('offered_qos_profiles', '')),
                                ch.metadata.get('topic_type_hash', ''),
                                message_count=counts.get(cid, 0)))
    times = [m.log_time for m in scan.messages]
    info = FileInfo(path.name, min(times) if times else 0,
                    max(times) - min(times) if times else 0, len(times))
    return dump_metadata(build_metadata(topics, [info])['rosbag2_bagfile_information'])


def repair_file(path, keep_backup: bool = True) -> FileRepair:
    """Rewrite one MCAP file with every complete record and a fresh summary.

    A file that is already complete (footer present, every chunk's CRC right) is left as it
    is. A chunk whose content is corrupt (CRC, compression) but whose record framing holds
    is dropped and the chunks after it are kept.

    Parameters
    ----------
    path : path
        The ``.mcap`` file.
    keep_backup : bool
        Keep the original as ``<path>.orig``.
    """
    path = Path(path)
    try:
        check_mcap_file(path)
        complete = True
    except BagError:
        complete = False
    scan = _scan(path)
    if complete and not scan.corrupt_chunks:
        return FileRepair(path, True, len(scan.messages), scan.chunks, 0)
    if scan.header is None:
        raise BagError(f'{path}: no complete MCAP header; nothing can be recovered')
    if scan.header.profile != 'ros2':
        raise BagError(f'{path}: MCAP profile {scan.header.profile!r} is not ros2; not a ROS 2 '
                       'bag, not repaired')
    size = path.stat().st_size
    tmp = path.with_name(path.name + '.repair.tmp')
    if tmp.exists():
        tmp.unlink()
    stream = _DirectFile(tmp)
    try:
        w = Writer(stream, compression=CompressionType.ZSTD)
        w.start(scan.header.profile, scan.header.library or LIBRARY)
        for m in scan.metadata:
            if m.name != 'rosbag2':
                w.add_metadata(m.name, m.metadata)
        schema_ids = {sid: w.register_schema(s.name, s.encoding, s.data)
                      for sid, s in sorted(scan.schemas.items())}
        channel_ids = {}
        for cid, ch in sorted(scan.channels.items()):
            channel_ids[cid] = w.register_channel(ch.topic, ch.message_encoding,
                                                  schema_ids.get(ch.schema_id, 0),
                                                  dict(ch.metadata))
        kept = 0
        for m in scan.messages:
            if m.channel_id in channel_ids:
                w.add_message(channel_ids[m.channel_id], m.log_time, m.data, m.publish_time,
                              m.sequence)
                kept += 1
        w.add_metadata('rosbag2', {'serialized_metadata': _file_metadata_text(path, scan)})
        w.finish()
        os.fsync(stream._fd)
    except OSError as exc:
        stream.close()
        tmp.unlink(missing_ok=True)
        raise BagError(f'{path}: cannot write the repaired file ({exc.strerror}); free space '
                       'or copy the bag to a writable disk, then repair again') from None
    stream.close()
    if keep_backup:
        os.replace(path, path.with_name(path.name + '.orig'))
    os.replace(tmp, path)
    return FileRepair(path, False, kept, scan.chunks, size - scan.good_end,
                      scan.problem or 'no summary/footer')


def _file_index(p: Path) -> int:
    m = re.search(r'_(\d+)\.mcap$', p.name)
    return int(m.group(1)) if m else -1


def repair_bag(path, keep_backup: bool = True) -> List[FileRepair]:
    """Repair every ``.mcap`` file of a bag folder (or one file) and rewrite ``metadata.yaml``.

    Returns
    -------
    list of FileRepair
        One entry per file, in bag order.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag folder or file')
    if path.is_file():
        return [repair_file(path, keep_backup)]
    old: dict = {}
    if (path / METADATA_FILE).is_file():
        try:
            old = read_metadata(path)
        except BagError:
            old = {}
    files = sorted(path.glob('*.mcap'), key=lambda p: (_file_index(p), p.name))
    if not files:
        raise BagError(f'{path}: no .mcap files to repair')
    reports = [repair_file(f, keep_backup) for f in files]
    topics: Dict[str, TopicInfo] = {}
    infos: List[FileInfo] = []
    for f in files:
        with open(f, 'rb') as fh:
            summary = make_reader(fh, validate_crcs=True).get_summary()
        st = summary.statistics
        infos.append(FileInfo(f.name, st.message_start_time if st.message_count else 0,
                              st.message_end_time - st.message_start_time
                              if st.message_count else 0, st.message_count))
        for cid, ch in summary.channels.items():
            t = topics.get(ch.topic)
            if t is None:
                schema = summary.schemas.get(ch.schema_id)
                t = topics[ch.topic] = TopicInfo(
                    ch.topic, schema.name if schema else '',
                    parse_qos_profiles(ch.metadata.get('offered_qos_profiles', '')),
                    ch.metadata.get('topic_type_hash', ''))
            t.message_count += st.channel_message_counts.get(cid, 0)
    doc = build_metadata(list(topics.values()), infos, old.get('custom_data') or None,
                         str(old.get('ros_distro') or 'jazzy'))
    write_metadata(path, doc)
    return reports

