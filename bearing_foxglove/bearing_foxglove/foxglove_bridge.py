"""foxglove_bridge: the ROS graph as a Foxglove WebSocket server (live view in Foxglove).

Serves the Foxglove WebSocket protocol with the foxglove-sdk server (subprotocol
``foxglove.sdk.v1``, spoken by current Foxglove apps; docs/foxglove.md says which clients
connect). Every topic of the graph that has a publisher and matches ``topic_whitelist`` is
advertised as a channel with schema encoding ``ros2msg`` (the full definition text with
its dependencies, the same text the bags carry) and message encoding ``cdr``. A ROS
subscription exists only while at least one client is subscribed to the channel; it is a
raw subscription and the serialized CDR goes to the client as is (no deserialize /
serialize). The graph is polled every 0.5 s: new topics are advertised, topics without
publishers are removed.

Parameters (``--ros-args -p name:=value``), as in ROS 2's foxglove_bridge:
  port            int       WebSocket port (default 8765; 0 = any free port, logged)
  address         string    interface to bind (default 0.0.0.0 = all)
  topic_whitelist string[]  regular expressions, whole-name match (default ['.*'])
  min_qos_depth   int       lower clamp of the subscription depth (default 1)
  max_qos_depth   int       upper clamp of the subscription depth (default 25)
  use_sim_time    bool      log times from /clock; the server then also sends the /clock
                            time to clients (capability ``time``)

Exit codes (``bearing_common.node.run_node``): 0 after Ctrl-C/SIGTERM, 2 for a bad
parameter, 1 when the server cannot start (e.g. the port is taken).
"""

from __future__ import annotations

import queue
import sys
from dataclasses import dataclass, field
from typing import Dict, Optional, Set

import foxglove
from foxglove.websocket import Capability
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from bearing_bag.errors import BagError
from bearing_bag.schema import msg_definition
from bearing_common.node import MessageTypeError, ParameterError, declare, import_message_type, match_logging, run_node
from bearing_foxglove.channels import (
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    PublisherQos,
    compile_whitelist,
    is_whitelisted,
    subscription_qos,
)
from bearing_foxglove.errors import BridgeError

GRAPH_POLL_S = 0.5          # period of the search for new and vanished topics [s]
SERVER_NAME = 'bearing_foxglove'


@dataclass
class _Topic:
    type_name: str
    channel: foxglove.Channel
    clients: Set[int] = field(default_factory=set)
    subscription: Optional[object] = None


class _Listener:
    """foxglove-sdk server callbacks (called on the server's thread): queue, then wake ROS.

    rclpy entities are created and destroyed only on the executor's thread, so the
    callbacks only hand the request over and trigger a guard condition.
    """

    def __init__(self, requests: 'queue.SimpleQueue', wake):
        self._requests = requests
        self._wake = wake

    def on_subscribe(self, client, channel) -> None:
        self._requests.put(('subscribe', client.id, channel.id))
        self._wake.trigger()

    def on_unsubscribe(self, client, channel) -> None:
        self._requests.put(('unsubscribe', client.id, channel.id))
        self._wake.trigger()


class FoxgloveBridge(Node):
    """Serves the ROS graph to Foxglove clients (see module doc)."""

    def __init__(self):
        super().__init__('foxglove_bridge')
        port = declare(self, 'port', 8765, 'WebSocket port; 0 = any free port (logged at start)',
                       0, 65535)
        address = declare(self, 'address', '0.0.0.0',
                          'interface address to bind (0.0.0.0 = all, 127.0.0.1 = this host only)')
        whitelist = declare(self, 'topic_whitelist', ['.*'],
                            'regular expressions; a topic is served when its full name matches '
                            'one of them as a whole')
        self._min_depth = declare(self, 'min_qos_depth', 1,
                                  'lower clamp of the subscription depth [messages]', 1, 100000)
        self._max_depth = declare(self, 'max_qos_depth', 25,
                                  "upper clamp of the subscription depth (sum of the publishers' "
                                  'depths, each at least 1) [messages]', 1, 100000)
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

        self._topics: Dict[str, _Topic] = {}
        self._by_channel: Dict[int, str] = {}
        self._skipped: Set[str] = set()
        self._requests: 'queue.SimpleQueue' = queue.SimpleQueue()
        self._wake = self.create_guard_condition(self._handle_requests)
        self._fox_context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name=SERVER_NAME, host=address, port=port,
                capabilities=[Capability.Time] if self._sim_time else [],
                server_listener=_Listener(self._requests, self._wake),
                supported_encodings=[MESSAGE_ENCODING], context=self._fox_context)
        except Exception as exc:       # the SDK raises a plain RuntimeError/OSError text
            raise BridgeError(f'cannot start the WebSocket server on {address}:{port}: {exc}; '
                               'choose another port:= (or port:=0 for any free one) or '
                               'address:=') from None
        self.port = self._server.port
        self.get_logger().info(f'Foxglove WebSocket server listening on ws://{address}:'
                               f'{self.port} (subprotocol foxglove.sdk.v1)')
        if self._sim_time:
            from rosgraph_msgs.msg import Clock as ClockMsg
            self._clock_sub = self.create_subscription(
                ClockMsg, '/clock', self._on_clock,
                QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self._poll_graph()
        # Steady clock: with use_sim_time the graph must be polled before any /clock arrives.
        self._timer = self.create_timer(GRAPH_POLL_S, self._poll_graph,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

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
        schema = foxglove.Schema(name=type_name, encoding=SCHEMA_ENCODING,
                                 data=definition.encode('utf-8'))
        channel = foxglove.Channel(name, schema=schema, message_encoding=MESSAGE_ENCODING,
                                   context=self._fox_context)
        self._topics[name] = _Topic(type_name, channel)
        self._by_channel[channel.id()] = name
        self.get_logger().info(f'advertised {name} [{type_name}] as channel {channel.id()}')

    def _remove(self, name: str) -> None:
        t = self._topics.pop(name)
        self._by_channel.pop(t.channel.id(), None)
        if t.subscription is not None:
            self.destroy_subscription(t.subscription)
        t.channel.close()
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
        offered = [PublisherQos(depth=i.qos_profile.depth,
                                reliable=i.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                                transient_local=i.qos_profile.durability ==
                                DurabilityPolicy.TRANSIENT_LOCAL) for i in pubs]
        if not offered:
            offered = [PublisherQos(depth=self._min_depth, reliable=False, transient_local=False)]
        q = subscription_qos(offered, self._min_depth, self._max_depth)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=q.depth,
            reliability=ReliabilityPolicy.RELIABLE if q.reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if q.transient_local
            else DurabilityPolicy.VOLATILE)
        log = t.channel.log
        clock = self.get_clock()

        def forward(data: bytes) -> None:
            log(data, log_time=clock.now().nanoseconds)

        t.subscription = self.create_subscription(import_message_type(t.type_name), name, forward,
                                                  qos, raw=True, event_callbacks=match_logging(self, name))
        self.get_logger().info(
            f'subscribed to {name} [{t.type_name}] (depth {q.depth}, '
            f'{"reliable" if q.reliable else "best_effort"}, '
            f'{"transient_local" if q.transient_local else "volatile"})')

    def _on_clock(self, msg) -> None:
        self._server.broadcast_time(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    def destroy_node(self) -> None:
        server = getattr(self, '_server', None)
        if server is not None:
            server.stop()
        super().destroy_node()


def main(args=None) -> int:
    return run_node(FoxgloveBridge, args, name='foxglove_bridge', fatal_errors=(BridgeError,))


if __name__ == '__main__':
    sys.exit(main())
