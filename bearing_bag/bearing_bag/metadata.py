"""``metadata.yaml`` of a rosbag2 bag, version 9 (ROS 2 Jazzy).

Layout (as ``ros2 bag record -s mcap`` writes it in Jazzy)::

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration: {nanoseconds: N}
      starting_time: {nanoseconds_since_epoch: N}
      message_count: N
      topics_with_message_count:
        - topic_metadata: {name, type, serialization_format: cdr,
                           offered_qos_profiles: [ ...profiles... ],
                           type_description_hash: RIHS01_...}
          message_count: N
      compression_format: ''
      compression_mode: ''
      relative_file_paths: [name_0.mcap, ...]
      files:
        - {path, starting_time, duration, message_count}
      custom_data: {key: value, ...}   # strings only, or null
      ros_distro: jazzy
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

import yaml

from .errors import BagError
from .qos import parse_qos_profiles

VERSION = 9
METADATA_FILE = 'metadata.yaml'


@dataclass
class TopicInfo:
    """One topic of a bag."""

    name: str
    type: str                                  # pkg/msg/Type
    offered_qos_profiles: List[Dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0
    definition: str = ''                       # ros2msg schema text (when read from a bag)


@dataclass
class FileInfo:
    """One storage file of a bag; times in ns since the epoch."""

    path: str
    starting_time_ns: int = 0
    duration_ns: int = 0
    message_count: int = 0


def build_metadata(topics: List[TopicInfo], files: List[FileInfo],
                   custom_data: Optional[Dict[str, str]] = None,
                   ros_distro: str = 'jazzy') -> Dict[str, Any]:
    """The ``metadata.yaml`` document (a dict) of a bag made of ``files``."""
    used = [f for f in files]
    start = min((f.starting_time_ns for f in used if f.message_count), default=0)
    end = max((f.starting_time_ns + f.duration_ns for f in used if f.message_count), default=0)
    for k, v in (custom_data or {}).items():
        if not isinstance(k, str) or not isinstance(v, str):
            raise BagError(f'custom_data must map strings to strings; {k!r}: {v!r} is not')
    return {'rosbag2_bagfile_information': {
        'version': VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': max(0, end - start)},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.message_count for f in used),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.type,
                                'serialization_format': t.serialization_format,
                                'offered_qos_profiles': parse_qos_profiles(t.offered_qos_profiles),
                                'type_description_hash': t.type_description_hash or ''},
             'message_count': t.message_count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in used],
        'files': [{'path': f.path,
                   'starting_time': {'nanoseconds_since_epoch': f.starting_time_ns},
                   'duration': {'nanoseconds': f.duration_ns},
                   'message_count': f.message_count} for f in used],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ros_distro,
    }}


def dump_metadata(doc: Dict[str, Any]) -> str:
    """YAML text of a metadata document."""
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


def write_metadata(bag_dir: Path, doc: Dict[str, Any]) -> Path:
    """Write ``bag_dir/metadata.yaml`` atomically (temporary file, fsync, rename)."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_name(METADATA_FILE + '.tmp')
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(dump_metadata(doc))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def read_metadata(bag_dir: Path) -> Dict[str, Any]:
    """Parse ``bag_dir/metadata.yaml``; returns the ``rosbag2_bagfile_information`` dict."""
    path = Path(bag_dir) / METADATA_FILE
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        raise BagError(f'{path}: not valid YAML ({exc}); run bag_repair on the bag folder '
                       'to rewrite it from the .mcap files') from None
    info = doc.get('rosbag2_bagfile_information') if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise BagError(f'{path}: no rosbag2_bagfile_information; not a rosbag2 metadata file')
    if info.get('storage_identifier') not in ('mcap', None):
        raise BagError(f'{path}: storage {info.get("storage_identifier")!r} is not supported; '
                       'only mcap bags are (convert sqlite3 bags with rosbags-convert)')
    return info
