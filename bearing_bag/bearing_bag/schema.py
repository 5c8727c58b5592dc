r"""ros2msg schema text (with dependencies) and type hashes from the ament index.

The schema of an MCAP channel in the ``ros2`` profile is what rosbag2's
``LocalMessageDefinitionSource::get_full_text`` writes in Jazzy, byte for byte: the
``.msg`` file of the type verbatim, then for each type it depends on, visited depth first
with the dependencies of each type in sorted order (a ``std::set``) and each type once,
``"\n"``, a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` file
verbatim. As ``.msg`` files end with a newline, a blank line precedes every separator.
Foxglove and rosbags parse this text.

The type hash (``RIHS01_...``, REP-2011) is read from the type description file
``share/<pkg>/msg/<Type>.json`` that rosidl generates next to the ``.msg`` file.
"""

from __future__ import annotations

import json
import os
import re
from functools import lru_cache
from pathlib import Path
from typing import List, Optional, Tuple

from .errors import BagError

SEPARATOR = '=' * 80

PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring', 'time', 'duration'))


def split_type_name(type_name: str) -> Tuple[str, str]:
    """``'pkg/msg/Type'`` or ``'pkg/Type'`` -> ``('pkg', 'Type')``."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f'message type {type_name!r} is not of the form pkg/msg/Type')


def ament_prefixes() -> List[str]:
    """The prefixes of ``AMENT_PREFIX_PATH`` (the ament index), in search order."""
    return [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


@lru_cache(maxsize=None)
def interface_file(type_name: str, suffix: str = '.msg') -> Path:
    """Path of ``share/<pkg>/msg/<Type><suffix>`` in the first ament prefix that has it."""
    pkg, name = split_type_name(type_name)
    for prefix in ament_prefixes():
        p = Path(prefix) / 'share' / pkg / 'msg' / (name + suffix)
        if p.is_file():
            return p
    raise BagError(f'message type {pkg}/msg/{name}: no share/{pkg}/msg/{name}{suffix} in '
                   f'AMENT_PREFIX_PATH ({os.pathsep.join(ament_prefixes()) or "empty"}); '
                   'source the workspace (. tools/env.sh) or build the package that defines it')


def field_types(msg_text: str, package: str) -> List[str]:
    """Non-primitive field types of a ``.msg`` text, as ``pkg/Type``, in order of first use.

    Parameters
    ----------
    msg_text : str
        Contents of a ``.msg`` file.
    package : str
        The package of the message: unqualified types refer to it (as in rosidl and
        rosbag2; ``Header`` alone is ``<package>/Header``, not ROS 1's ``std_msgs/Header``).
    """
    out: List[str] = []
    for line in msg_text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]
        base = re.sub(r'\[.*\]$', '', token)          # arrays: T[], T[3], T[<=3]
        base = re.sub(r'<=\d+$', '', base)            # bounded strings: string<=10
        if base in PRIMITIVES:
            continue
        if '/' not in base:
            base = f'{package}/{base}'
        else:
            p, _, t = base.partition('/')
            base = f'{p}/{t.split("/")[-1]}'
        if base not in out:
            out.append(base)
    return out


@lru_cache(maxsize=None)
def msg_definition(type_name: str) -> str:
    r"""Full ``ros2msg`` schema text of ``type_name`` with its dependencies, as rosbag2 writes it.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (or ``pkg/Type``).

    Returns
    -------
    str
        The ``.msg`` file verbatim, then for each dependency (depth first, the dependencies
        of each type sorted, each type once): ``"\n"``, 80 ``=``, ``"\nMSG: pkg/Type\n"``
        and its ``.msg`` file verbatim (rosbag2 Jazzy, ``local_message_definition_source.cpp``).
    """
    pkg, name = split_type_name(type_name)
    seen = set()

    def full_text(dep_pkg: str, dep_name: str) -> str:
        text = interface_file(f'{dep_pkg}/msg/{dep_name}').read_bytes().decode('utf-8')
        out = [text]
        for dep in sorted(set(field_types(text, dep_pkg))):
            if dep in seen:
                continue
            seen.add(dep)
            out.append(f'\n{SEPARATOR}\nMSG: {dep}\n')
            out.append(full_text(*dep.split('/')))
        return ''.join(out)

    return full_text(pkg, name)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> Optional[str]:
    """``RIHS01_<sha256 hex>`` of ``type_name`` from its type description JSON, or None.

    None when the package ships no type description (pre-Iron interfaces).
    """
    pkg, name = split_type_name(type_name)
    try:
        path = interface_file(f'{pkg}/msg/{name}', '.json')
    except BagError:
        return None
    data = json.loads(path.read_text(encoding='utf-8'))
    for entry in data.get('type_hashes', []):
        if entry.get('type_name') == f'{pkg}/msg/{name}':
            return entry['hash_string']
    return None
