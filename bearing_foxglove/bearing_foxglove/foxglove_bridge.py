"""foxglove_bridge: the ROS graph as a Foxglove WebSocket server (live view in Foxglove,
Lichtblick and PlotJuggler).

One WebSocket port serves both subprotocols of the Foxglove WebSocket protocol, chosen per
connection in the handshake: ``foxglove.sdk.v1`` (current Foxglove apps) and
``foxglove.websocket.v1`` (the ws-protocol spec: Lichtblick, PlotJuggler, older Foxglove
Studio); the frames used are the same for both (``protocol``, ``server``). Every topic of
the graph that has a publisher and matches ``topic_whitelist`` is advertised as a channel
with schema encoding ``ros2msg`` (the full definition text with its dependencies, the same
text the bags carry) and message encoding ``cdr``. A ROS subscription exists only while at
least one client is subscribed to the channel; it is a raw subscription and the serialized
CDR goes to the clients as is (no deserialize / serialize). The graph is polled every
0.5 s: new topics are advertised, topics without publishers are removed.

No message is lost between DDS and a client that keeps up: the subscription queue
(``min_qos_depth``, 2.5 s of accel blocks by default) absorbs executor stalls, and every
client has its own send queue. A client that does not keep up has its messages dropped
once its queue holds ``send_buffer_limit`` bytes, for that client only; the drops are
counted, logged, and reported on ``/diagnostics`` (status ``<node>: clients``).

Parameters (``--ros-args -p name:=value``), as in ROS 2's foxglove_bridge:
  port              int       WebSocket port (default 8765; 0 = any free port, logged)
  address           string    interface to bind (default 0.0.0.0 = all)
  topic_whitelist   string[]  regular expressions, whole-name match (default ['.*'])
  min_qos_depth     int       lower clamp of the subscription depth (default 25)
  max_qos_depth     int       upper clamp of the subscription depth (default 100)
  send_buffer_limit int       bytes queued per client before its messages are dropped
                              (default 10000000)
  diagnostics_period_s float  period of the bridge's /diagnostics status [s] (default 1.0)
  use_sim_time      bool      log times from /clock; the server then also sends the /clock
                              time to clients (capability ``time``)

Exit codes (``bearing_common.node.run_node``): 0 after Ctrl-C/SIGTERM, 2 for a bad
parameter, 1 when the server cannot start (e.g. the port is taken).
"""

from __future__ import annotations

import queue
import sys
from dataclasses import dataclass, field
from typing import Dict, Optional, Set

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from bearing_bag.errors import BagError
from bearing_bag.schema import msg_definition
from bearing_common.node import (
    MessageTypeError,
    Param,
    ParameterError,
    declare_all,
    import_message_type,
    match_logging,
    match_offered_qos,
    run_node,
)
from bearing_foxglove.channels import (
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    compile_whitelist,
    is_whitelisted,
    subscription_depth,
)
from bearing_foxglove.errors import BridgeError
from bearing_foxglove.protocol import SUBPROTOCOLS
from bearing_foxglove.report import clients_status
from bearing_foxglove.server import FoxgloveServer

GRAPH_POLL_S = 0.5          # period of the search for new and vanished topics [s]
SERVER_NAME = 'bearing_foxglove'

PARAMS = (
    Param('port', 8765, 'WebSocket port; 0 = any free port (logged at start)', 0, 65535),
    Param('address', '0.0.0.0',
          'interface address to bind (0.0.0.0 = all, 127.0.0.1 = this host only)'),
    Param('topic_whitelist', ['.*'],
          'regular expressions; a topic is served when its full name matches one of them as a '
          'whole'),
    Param('min_qos_depth', 25,
          'lower clamp of the subscription depth [messages]; the queue that absorbs '
          'executor stalls (25 = 2.5 s of accel blocks)', 1, 100000),
    Param('max_qos_depth', 100,
          "upper clamp of the subscription depth (sum of the publishers' depths, "
          'each at least 1) [messages]', 1, 100000),
    Param('send_buffer_limit', 10_000_000,
          'bytes queued for one client before its messages are dropped '
          '(for that client only) [bytes]', 1, 2 ** 31 - 1),
    Param('diagnostics_period_s', 1.0, 'period of the bridge status on /diagnostics [s]', 0.05,
          60.0),
)


@dataclass
class _Topic:
    type_name: str
    channel_id: int
    clients: Set[int] = field(default_factory=set)
    subscription: Optional[object] = None


class _Listener:
    """Server callbacks (called on the server's thread): queue, then wake ROS.

    rclpy entities are created and destroyed only on the executor's thread, so the
    callbacks only hand the request over and trigger a guard condition.
    """

    def __init__(self, requests: 'queue.SimpleQueue', wake):
        self._requests = requests
        self._wake = wake

    def on_subscribe(self, client_id: int, channel_id: int) -> None:
        self._requests.put(('subscribe', client_id, channel_id))
        self._wake.trigger()

    def on_unsubscribe(self, client_id: int, channel_id: int) -> None:
        self._requests.put(('unsubscribe', client_id, channel_id))
        self._wake.trigger()


class FoxgloveBridge(Node):
    """Serves the ROS graph to Foxglove-protocol clients (see module doc)."""

    def __init__(self):
        super().__init__('foxglove_bridge')
        p = declare_all(self, PARAMS)
        port, address, whitelist = p['port'], p['address'], p['topic_whitelist']
        self._min_depth = p['min_qos_depth']
        self._max_depth = p['max_qos_depth']
        send_limit = p['send_buffer_limit']
        diag_period = p['diagnostics_period_s']
        try:
            self._whitelist = compile_whitelist(whitelist)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        if not self._whitelist:
            raise ParameterError("topic_whitelist is empty: no topic would be advertised; "
                                 "give at least one pattern, e.g. ['.*']")
        if self._min_depth > self._max_depth:
            raise ParameterError(f'min_qos_depth ({self._min_depth}) > max_qos_depth '
                                 f'({self._max_depth}); make min_qos_depth <= max_qos_depth')
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._send_limit = send_limit

        self._topics: Dict[str, _Topic] = {}
        self._by_channel: Dict[int, str] = {}
        self._skipped: Set[str] = set()
        self._requests: 'queue.SimpleQueue' = queue.SimpleQueue()
        self._wake = self.create_guard_condition(self._handle_requests)
        self._server = FoxgloveServer(
            SERVER_NAME, address, port, capabilities=['time'] if self._sim_time else [],
            supported_encodings=[MESSAGE_ENCODING], send_buffer_limit=send_limit,
            listener=_Listener(self._requests, self._wake), logger=self.get_logger())
        try:
            self._server.start()
        except OSError as exc:
            raise BridgeError(f'cannot start the WebSocket server on {address}:{port}: {exc}; '
                              'choose another port:= (or port:=0 for any free one) or '
                              'address:=') from None
        self.port = self._server.port
        self.get_logger().info(f'Foxglove WebSocket server listening on ws://{address}:'
                               f'{self.port} (subprotocols {", ".join(SUBPROTOCOLS)})')
        self._hardware_id = f'ws://{address}:{self.port}'
        self._reported_drops: Dict[int, int] = {}
        self._dropped_gone = 0
        if self._sim_time:
            from rosgraph_msgs.msg import Clock as ClockMsg
            self._clock_sub = self.create_subscription(
                ClockMsg, '/clock', self._on_clock,
                QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        from diagnostic_msgs.msg import DiagnosticArray
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics',
                                               QoSProfile(depth=10))
        self._poll_graph()
        # Steady clock: with use_sim_time the graph must be polled before any /clock arrives.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(GRAPH_POLL_S, self._poll_graph, clock=steady)
        self._diag_timer = self.create_timer(diag_period, self._publish_diagnostics, clock=steady)

    # -- graph -------------------------------------------------------------------------
    def _poll_graph(self) -> None:
        present = set()
        for name, _types in self.get_topic_names_and_types():
            if not is_whitelisted(name, self._whitelist) or name in self._skipped:
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue                    # only subscribers (e.g. our own): nothing to show
            present.add(name)
            if name not in self._topics:
                self._advertise(name, pubs[0].topic_type)
        for name in [n for n in self._topics if n not in present]:
            self._remove(name)

    def _advertise(self, name: str, type_name: str) -> None:
        try:
            definition = msg_definition(type_name)
            import_message_type(type_name)
        except (BagError, MessageTypeError) as exc:
            self.get_logger().warning(f'not advertising {name}: {exc}')
            self._skipped.add(name)
            return
        channel = self._server.add_channel(name, MESSAGE_ENCODING, type_name, definition,
                                           SCHEMA_ENCODING)
        self._topics[name] = _Topic(type_name, channel.id)
        self._by_channel[channel.id] = name
        self.get_logger().info(f'advertised {name} [{type_name}] as channel {channel.id}')

    def _remove(self, name: str) -> None:
        t = self._topics.pop(name)
        self._by_channel.pop(t.channel_id, None)
        if t.subscription is not None:
            self.destroy_subscription(t.subscription)
        self._server.remove_channel(t.channel_id)
        self.get_logger().info(f'removed {name}: no publisher left')

    # -- client subscriptions ----------------------------------------------------------
    def _handle_requests(self) -> None:
        while True:
            try:
                kind, client, channel_id = self._requests.get_nowait()
            except queue.Empty:
                return
            name = self._by_channel.get(channel_id)
            if name is None:
                continue                    # channel removed meanwhile
            t = self._topics[name]
            if kind == 'subscribe':
                t.clients.add(client)
                if t.subscription is None:
                    self._subscribe(name, t)
            else:
                t.clients.discard(client)
                if not t.clients and t.subscription is not None:
                    self.destroy_subscription(t.subscription)
                    t.subscription = None
                    self.get_logger().info(f'unsubscribed from {name}: no client left')

    def _subscribe(self, name: str, t: _Topic) -> None:
        pubs = [i for i in self.get_publishers_info_by_topic(name) if i.topic_type == t.type_name]
        offered = [i.qos_profile for i in pubs]
        depth = subscription_depth([q.depth for q in offered] or [self._min_depth],
                                   self._min_depth, self._max_depth)
        if not offered:         # the publisher left: best effort matches whatever comes next
            offered = [{'reliability': 'best_effort', 'durability': 'volatile'}]
        qos = match_offered_qos(offered, depth)
        publish, channel_id = self._server.publish, t.channel_id
        clock = self.get_clock()

        def forward(data: bytes) -> None:
            publish(channel_id, clock.now().nanoseconds, data)

        t.subscription = self.create_subscription(import_message_type(t.type_name), name, forward,
                                                  qos, raw=True,
                                                  event_callbacks=match_logging(self, name))
        self.get_logger().info(
            f'subscribed to {name} [{t.type_name}] (depth {qos.depth}, '
            f'{qos.reliability.name.lower()}, {qos.durability.name.lower()})')

    def _on_clock(self, msg) -> None:
        self._server.broadcast_time(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    def _publish_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        clients = self._server.clients()
        st = clients_status(self.get_fully_qualified_name(), self._hardware_id, clients,
                            self._reported_drops, self._server.dropped_total, self._send_limit)
        self._reported_drops = {c.id: c.dropped for c in clients}
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status.append(DiagnosticStatus(level=bytes([st.level]), name=st.name,
                                           message=st.message, hardware_id=st.hardware_id,
                                           values=[KeyValue(key=k, value=v) for k,
                                                   v in st.values]))
        self._pub_diag.publish(arr)

    def destroy_node(self) -> None:
        server = getattr(self, '_server', None)
        if server is not None:
            server.stop()
        super().destroy_node()


def main(args=None) -> int:
    return run_node(FoxgloveBridge, args, name='foxglove_bridge', fatal_errors=(BridgeError,))


if __name__ == '__main__':
    sys.exit(main())
