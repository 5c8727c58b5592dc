"""ros2msg schema text (with dependencies) and type hashes from the ament index.

The schema of an MCAP channel in the ``ros2`` profile is the ``.msg`` text of the type,
followed, for each type it depends on (depth first, first use), by a line of 80 ``=``,
a line ``MSG: pkg/Type`` and that type's ``.msg`` text -- what rosbag2's
``LocalMessageDefinitionSource`` writes in Jazzy and what Foxglove and rosbags parse.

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
        The package of the message: unqualified types refer to it (``Header`` alone
        means ``std_msgs/Header``, as in rosidl).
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
            base = 'std_msgs/Header' if base == 'Header' else f'{package}/{base}'
        else:
            p, _, t = base.partition('/')
            base = f'{p}/{t.split("/")[-1]}'
        if base not in out:
            out.append(base)
    return out


@lru_cache(maxsize=None)
def msg_definition(type_name: str) -> str:
    """Full ``ros2msg`` schema text of ``type_name`` with its dependencies.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (or ``pkg/Type``).

    Returns
    -------
    str
        The ``.msg`` text, then for each dependency (depth first, first use):
        80 ``=``, ``MSG: pkg/Type``, its ``.msg`` text.
    """
    pkg, name = split_type_name(type_name)
    root = interface_file(f'{pkg}/msg/{name}').read_text(encoding='utf-8')
    order: List[str] = []

    def visit(text: str, package: str) -> None:
        for dep in field_types(text, package):
            if dep in order or dep == f'{pkg}/{name}':
                continue
            order.append(dep)
            dpkg, dname = dep.split('/')
            visit(interface_file(f'{dpkg}/msg/{dname}').read_text(encoding='utf-8'), dpkg)

    visit(root, pkg)
    parts = [root.rstrip('\n')]
    for dep in order:
        dpkg, dname = dep.split('/')
        text = interface_file(f'{dpkg}/msg/{dname}').read_text(encoding='utf-8')
        parts.append(f'{SEPARATOR}\nMSG: {dep}\n{text.rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'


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
