"""REP-107 statuses as plain data, shared by every node that publishes ``/diagnostics`` (no ROS).

Levels follow REP-107 (``diagnostic_msgs/DiagnosticStatus``): OK 0, WARN 1, ERROR 2,
STALE 3. A node names its statuses ``<its fully qualified name>: <item>``
(``/rig1/diagnostic: triaxial``, ``/rig1/simulation: stream timing``) and gives them a
``hardware_id`` under the rig's id (:func:`rig_id`: ``rig1``, ``rig1/triaxial``), so several
rigs never collide on the global topic and ``fleet_monitor`` files each status under its rig
(docs/fleet.md). :func:`diagnostic_array` turns a list of :class:`Status` into the message
(it imports ``diagnostic_msgs`` when called; the rest of the module needs no ROS).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, Tuple

__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'Status', 'rig_id', 'diagnostic_array']

OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class Status:
    """One ``diagnostic_msgs/DiagnosticStatus`` as plain data."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: Tuple[Tuple[str, str], ...] = ()


def rig_id(namespace: str, hardware_id: str = '') -> str:
    """The rig's hardware_id: the parameter when given, else the namespace without its
    slashes (``/rig1`` -> ``rig1``), ``rig`` in the root namespace."""
    return hardware_id or namespace.strip('/') or 'rig'


def diagnostic_array(statuses: Sequence[Status], stamp):
    """REP-107 ``diagnostic_msgs/DiagnosticArray`` of plain statuses (levels as the bytes rclpy
    uses), stamped ``stamp`` (a ``builtin_interfaces/Time``)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    for s in statuses:
        st = DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                              hardware_id=s.hardware_id)
        st.values = [KeyValue(key=k, value=v) for k, v in s.values]
        arr.status.append(st)
    return arr
