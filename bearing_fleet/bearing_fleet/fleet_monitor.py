"""fleet_monitor node: per-rig health of a fleet, like diagnostic_aggregator.

Subscribes ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, REP-107) from every rig and
publishes on ``/diagnostics_agg`` (the aggregator's conventional topic), every
``publish_period_s``: one status per rig, named after the rig (``/rig1``, hardware_id
``rig1``), with its level, a one-line message (which fault on which sensor, what is stale)
and the values ``faults`` (``BPFO@triaxial, ...``), ``stale_items``, ``last_status_age_s``;
then each item of the rig with its effective level (STALE when it timed out), named
``<rig>/...`` as the aggregator names its children. Every ``print_period_s`` it prints the
table to its log. The grouping and the level rule are in :mod:`bearing_fleet.health`.

Parameters: ``rigs`` (string[]: rigs listed even before their first status; default none),
``stale_timeout_s`` (5.0), ``publish_period_s`` (1.0), ``print_period_s`` (5.0; 0 = off).
Timing runs on the steady clock, so rigs on a /clock of their own are judged in wall time.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile

from bearing_common.node import Param, declare_all, run_node
from bearing_fleet.health import (
    NO_RIG,
    StatusItem,
    StatusStore,
    format_table,
    normalize_rig,
    summarize,
)


def level_int(level) -> int:
    """DiagnosticStatus.level as an int (rclpy gives a bytes of length 1)."""
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


def items_from_msg(msg: DiagnosticArray, received_s: float) -> list:
    """StatusItems of a DiagnosticArray received at ``received_s`` (steady clock) [s]."""
    return [StatusItem(name=s.name, level=level_int(s.level), message=s.message,
                       hardware_id=s.hardware_id,
                       received_s=received_s, values=tuple((kv.key, kv.value) for kv in s.values))
            for s in msg.status]


def summary_statuses(summaries) -> list:
    """The /diagnostics_agg statuses of rig summaries (rig first, then its items)."""
    out = []
    for s in summaries:
        st = DiagnosticStatus(level=bytes([s.level]), name=s.rig,
                              hardware_id='' if s.rig == NO_RIG else s.rig.strip('/'),
                              message=s.message)
        st.values = [KeyValue(key='faults',
                              value=', '.join(f'{f}@{sensor}' for sensor, f in s.faults)),
                     KeyValue(key='stale_items', value=', '.join(s.stale)),
                     KeyValue(key='last_status_age_s',
                              value='inf' if s.age_s == float('inf') else f'{s.age_s:.2f}'),
                     KeyValue(key='items', value=str(len(s.items)))]
        out.append(st)
        for it, lv in s.items:
            name = it.name if it.name.startswith(s.rig + '/') else f'{s.rig}/{it.name}'
            c = DiagnosticStatus(level=bytes([lv]), name=name, hardware_id=it.hardware_id,
                                 message=it.message)
            c.values = [KeyValue(key=k, value=v) for k, v in it.values]
            out.append(c)
    return out


#: The aggregator's parameters (docs/fleet.md, "The aggregator").
PARAMS = (
    Param('rigs', [''], 'rig namespaces listed even before their first status'),
    Param('stale_timeout_s', 5.0, 'an item with no status for this long is STALE [s]', 0.1,
          3600.0),
    Param('publish_period_s', 1.0, 'period of /diagnostics_agg [s]', 0.05, 60.0),
    Param('print_period_s', 5.0, 'print the table this often [s]; 0 = never', 0.0, 3600.0),
)


class FleetMonitorNode(Node):
    """Aggregates /diagnostics per rig onto /diagnostics_agg and prints a table."""

    def __init__(self):
        super().__init__('fleet_monitor')
        p = declare_all(self, PARAMS)
        self.stale_timeout_s = p['stale_timeout_s']
        self.print_period_s = p['print_period_s']
        self.rigs = [normalize_rig(r) for r in p['rigs'] if r and r.strip('/')]
        self.store = StatusStore()
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 QoSProfile(depth=100))
        self.pub = self.create_publisher(DiagnosticArray, '/diagnostics_agg', QoSProfile(depth=10))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['publish_period_s'], self._publish, clock=steady)
        self._last_print = time.monotonic()
        self.get_logger().info(
            'aggregating /diagnostics per rig onto /diagnostics_agg; known rigs: '
            f'{", ".join(self.rigs) or "none (rigs appear with their first status)"}')

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.store.update(items_from_msg(msg, time.monotonic()))

    def _publish(self) -> None:
        now = time.monotonic()
        sums = summarize(self.store.items(), now, self.stale_timeout_s, self.rigs)
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = summary_statuses(sums)
        self.pub.publish(arr)
        if self.print_period_s > 0 and now - self._last_print >= self.print_period_s:
            self._last_print = now
            self.get_logger().info('fleet health\n' + format_table(sums))


def main(args=None):
    return run_node(FleetMonitorNode, args, name='fleet_monitor')


if __name__ == '__main__':
    sys.exit(main())
