"""What the bridge advertises and how it subscribes: pure functions, no rclpy imports.

The rules are those of ROS 2's foxglove_bridge (``ros2_foxglove_bridge.cpp``), so a user
who knows that bridge finds the same behaviour:

- a topic is advertised when its full name matches one of the ``topic_whitelist``
  regular expressions (whole-name match, ``std::regex_match``);
- the subscription QoS follows the publishers: depth = sum of their depths (each at least
  1: the graph reports depth 0 when the RMW does not share it, as Fast DDS does), clamped to
  ``[min_qos_depth, max_qos_depth]``; reliable only when every publisher offers reliable,
  transient_local only when every publisher offers transient_local (otherwise a reliable
  or transient_local subscription would not match the best-effort/volatile publishers);
- a channel carries schema encoding ``ros2msg`` with schema name ``pkg/msg/Type`` and
  message encoding ``cdr``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, List, Pattern, Sequence

__all__ = ['SCHEMA_ENCODING', 'MESSAGE_ENCODING', 'PublisherQos', 'SubscriptionQos',
           'compile_whitelist', 'is_whitelisted', 'subscription_qos']

SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'


@dataclass(frozen=True)
class PublisherQos:
    """The part of a publisher's offered QoS that decides the subscription."""

    depth: int
    reliable: bool
    transient_local: bool


@dataclass(frozen=True)
class SubscriptionQos:
    """Keep-last subscription QoS chosen for a topic."""

    depth: int
    reliable: bool
    transient_local: bool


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


def subscription_qos(publishers: Sequence[PublisherQos], min_depth: int,
                     max_depth: int) -> SubscriptionQos:
    """The subscription QoS foxglove_bridge chooses for these publishers.

    Parameters
    ----------
    publishers : sequence of PublisherQos
        Offered QoS of every publisher of the topic (at least one).
    min_depth, max_depth : int
        Clamp of the summed publisher depths [messages].
    """
    if not publishers:
        raise ValueError('a topic without publishers has no QoS to match')
    depth = sum(max(1, p.depth) for p in publishers)
    depth = min(max(depth, min_depth), max_depth)
    return SubscriptionQos(depth=depth,
                           reliable=all(p.reliable for p in publishers),
                           transient_local=all(p.transient_local for p in publishers))
