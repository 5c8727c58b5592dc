"""What the bridge advertises and how it subscribes: pure functions, no rclpy imports.

The rules are those of ROS 2's foxglove_bridge (``ros2_foxglove_bridge.cpp``), so a user
who knows that bridge finds the same behaviour:

- a topic is advertised when its full name matches one of the ``topic_whitelist``
  regular expressions (whole-name match, ``std::regex_match``);
- the subscription depth follows the publishers: the sum of their depths (each at least
  1: the graph reports depth 0 when the RMW does not share it, as Fast DDS does), clamped to
  ``[min_qos_depth, max_qos_depth]`` (:func:`subscription_depth`); reliability and
  durability match the offered QoS as every node of the suite matches it
  (``bearing_common.node.match_offered_qos``: reliable only when every publisher offers
  reliable, transient_local only when every publisher offers transient_local);
- a channel carries schema encoding ``ros2msg`` with schema name ``pkg/msg/Type`` and
  message encoding ``cdr``.
"""

from __future__ import annotations

import re
from typing import Iterable, List, Pattern, Sequence

__all__ = ['SCHEMA_ENCODING', 'MESSAGE_ENCODING', 'compile_whitelist', 'is_whitelisted',
           'subscription_depth']

SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'


def compile_whitelist(patterns: Iterable[str]) -> List[Pattern[str]]:
    """Compile ``topic_whitelist`` entries; empty entries are ignored.

    Raises
    ------
    ValueError
        Naming the entry that is not a valid regular expression and why.
    """
    out = []
    for p in patterns:
        if not p:
            continue
        try:
            out.append(re.compile(p))
        except re.error as exc:
            raise ValueError(f"topic_whitelist entry {p!r} is not a valid regular expression "
                             f"({exc}); write e.g. '/rig1/.*' or '.*'") from None
    return out


def is_whitelisted(topic: str, whitelist: Sequence[Pattern[str]]) -> bool:
    """True when ``topic`` (full name) matches one of the patterns as a whole."""
    return any(p.fullmatch(topic) for p in whitelist)


def subscription_depth(depths: Iterable[int], min_depth: int, max_depth: int) -> int:
    """The subscription depth foxglove_bridge chooses for a topic's publishers.

    Parameters
    ----------
    depths : iterable of int
        History depth each publisher offers [messages]; 0 (unknown, as Fast DDS reports it)
        counts as 1. At least one publisher.
    min_depth, max_depth : int
        Clamp of the summed depths [messages].

    Raises
    ------
    ValueError
        When there is no publisher.
    """
    depths = list(depths)
    if not depths:
        raise ValueError('a topic without publishers has no QoS to match')
    return min(max(sum(max(1, int(d)) for d in depths), min_depth), max_depth)
