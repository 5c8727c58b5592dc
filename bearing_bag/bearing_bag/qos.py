"""QoS profiles as rosbag2 stores them (metadata.yaml version 9 and MCAP channel metadata).

A profile is a plain dict::

    {'history': 'keep_last', 'depth': 50, 'reliability': 'reliable',
     'durability': 'volatile', 'deadline': {'sec': 0, 'nsec': 0},
     'lifespan': {...}, 'liveliness': 'automatic',
     'liveliness_lease_duration': {...}, 'avoid_ros_namespace_conventions': False}

Jazzy (bag version 9) writes the policy kinds as lower-case names; version <= 8 bags
and some producers write the integer enum values, which :func:`parse_qos_profiles` also
accepts. An infinite duration is ``{'sec': 9223372036, 'nsec': 854775807}``.
"""

from __future__ import annotations

from typing import Any, Dict, List, Union

import yaml

from .errors import BagError

INFINITE_NS = 2 ** 63 - 1

HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')
_KINDS = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
          'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')


def duration_dict(ns: int) -> Dict[str, int]:
    """Nanoseconds -> ``{'sec', 'nsec'}`` as rosbag2 writes it (infinite stays 9223372036 s)."""
    ns = int(ns)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def make_profile(*, history: str = 'keep_last', depth: int = 10, reliability: str = 'reliable',
                 durability: str = 'volatile', deadline_ns: int = 0, lifespan_ns: int = 0,
                 liveliness: str = 'automatic', liveliness_lease_ns: int = 0,
                 avoid_ros_namespace_conventions: bool = False) -> Dict[str, Any]:
    """One QoS profile dict (see module doc). Durations in ns, 0 = default/unset."""
    prof = {'history': history, 'depth': int(depth), 'reliability': reliability,
            'durability': durability, 'deadline': duration_dict(deadline_ns),
            'lifespan': duration_dict(lifespan_ns), 'liveliness': liveliness,
            'liveliness_lease_duration': duration_dict(liveliness_lease_ns),
            'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions)}
    return _normalize(prof)


def offered_profile(*, reliability: str = 'reliable',
                    durability: str = 'volatile') -> Dict[str, Any]:
    """What rosbag2 records as the offered QoS of a publisher with these policies.

    The graph (DDS discovery) does not carry history and depth, and reports unset
    deadline, lifespan and liveliness lease as infinite, so a Jazzy recording of a
    default-QoS publisher says ``history: unknown``, ``depth: 0`` and
    ``{sec: 9223372036, nsec: 854775807}`` for the three durations (what rclpy's
    ``get_publishers_info_by_topic`` returns; the recorder writes exactly that).
    """
    return make_profile(history='unknown', depth=0, reliability=reliability,
                        durability=durability, deadline_ns=INFINITE_NS,
                        lifespan_ns=INFINITE_NS, liveliness_lease_ns=INFINITE_NS)


def _normalize(item: Dict[str, Any]) -> Dict[str, Any]:
    out = dict(item)
    for key, names in _KINDS.items():
        v = out.get(key, 'system_default')
        if isinstance(v, bool) or not isinstance(v, (int, str)):
            raise BagError(f'QoS {key} {v!r} is neither a name nor an enum value')
        if isinstance(v, int):
            if not 0 <= v < len(names):
                raise BagError(f'QoS {key} value {v} is out of range 0..{len(names) - 1}')
            v = names[v]
        v = v.lower()
        if v not in names:
            raise BagError(f'QoS {key} {v!r} is not one of {", ".join(names)}')
        out[key] = v
    for key in _DURATIONS:
        d = out.get(key) or {'sec': 0, 'nsec': 0}
        out[key] = {'sec': int(d.get('sec', 0)), 'nsec': int(d.get('nsec', 0))}
    out['depth'] = int(out.get('depth', 0))
    out['avoid_ros_namespace_conventions'] = bool(out.get('avoid_ros_namespace_conventions',
                                                          False))
    return out


def duration_ns(d: Dict[str, int]) -> int:
    """``{'sec', 'nsec'}`` -> ns, saturating at the infinite value."""
    return min(INFINITE_NS, int(d['sec']) * 1_000_000_000 + int(d['nsec']))


def dump_qos_yaml(profiles: List[Dict[str, Any]]) -> str:
    """The YAML text of a list of profiles, as the MCAP ``offered_qos_profiles`` metadata."""
    return yaml.safe_dump([_normalize(p) for p in profiles], sort_keys=False,
                          default_flow_style=False).strip() if profiles else ''


def parse_qos_profiles(value: Union[str, List[Dict[str, Any]], None]) -> List[Dict[str, Any]]:
    """Parse ``offered_qos_profiles`` (YAML text or already a list) into normalized dicts."""
    if not value:
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f'offered_qos_profiles is not valid YAML: {exc}') from None
    if not isinstance(value, list):
        raise BagError('offered_qos_profiles must be a list of profiles, got '
                       f'{type(value).__name__}')
    return [_normalize(p) for p in value]
