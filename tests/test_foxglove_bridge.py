"""Live view: a real WebSocket client on foxglove_bridge while the rig and the diagnostics run.

speed_profile + simulation (/clock mode, outer-race spall at 600 rpm), the diagnostic node
and foxglove_bridge run as separate processes. The client here is the independent
``websockets`` library speaking the Foxglove protocol, offering one subprotocol only: each
test of the stream runs once with ``foxglove.sdk.v1`` (Foxglove) and once with
``foxglove.websocket.v1`` (Lichtblick, PlotJuggler). The CDR it receives is decoded with
rosbags' deserializer built from the schema text the bridge advertised (not from our own
message classes). What is asserted, and where from:
- channels: ``ros2msg`` schema whose first section is the type's own ``.msg`` file, ``cdr``;
- accel/triaxial: 3 channels x, y, z at 25.6 kHz, num_samples = 25.6 kHz x 0.1 s = 2560 per
  block, first_sample_index continuous from 0 (the stream waits for the bridge's
  subscription, start_after_subscribers), len(data) = 3 x 2560 (message contract);
- fault_detection: BPFO of the ER16K expected at 3.572 x 10 Hz (catalog), the found line
  within -3 %..+0.5 % of it (the model's cage slips 1 %), as in test_diag_rig;
- accel/uniaxial: channels uniaxial_a, uniaxial_b at 51.2 kHz (the rig's configuration),
  first_sample_index continuous from 0 as well;
- ROS subscriptions exist only for channels a client subscribed to: an advertised but
  unsubscribed topic has no subscriber, and unsubscribing removes the bridge's subscriber;
- a client that reads nothing fills its own send queue (send_buffer_limit): its messages
  are dropped, counted and reported on /diagnostics, and a second client still gets every
  block.
"""
import json
import re
import socket
import struct
import threading
import time

import pytest
import websockets.sync.client as websockets_sync

from bearing_common.node import matched_text
from rigtest import ROOT, spin_until

pytestmark = pytest.mark.integration

BLOCK_S = 0.1
RATE_HZ = 25600.0                # triaxial
UNI_RATE_HZ = 51200.0            # uniaxial: two sensors (bearing_sim/config/rig.yaml)
UNI_CHANNELS = ['uniaxial_a', 'uniaxial_b']
BPFO_HZ = 3.572 * 10.0          # ER16K BPFO multiple x 10 Hz shaft (motor 1500 rpm / 2.5)
SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')


def _start_rig(start_node, duration_s, *bridge_args):
    diag = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'use_sim_time:=true')
    # The rig runs in /clock mode (as fast as it computes), faster than real time: the
    # default depth of 25 blocks (2.5 s at real time) was not enough in a fresh-clone CI run
    # (the 80 blocks published in 1.2 s while the nodes compiled their numba caches), so the
    # test asks for a subscription queue that holds a whole 8 s run (100 blocks per topic).
    bridge = start_node('bearing_foxglove', 'foxglove_bridge', '--ros-args',
                        '-p', 'use_sim_time:=true', '-p', 'address:=127.0.0.1', '-p', 'port:=0',
                        '-p', 'min_qos_depth:=100', '-p', 'max_qos_depth:=100', *bridge_args)
    assert bridge.wait_for_output('listening on ws://', 120.0), bridge.output()
    port = int(re.search(r'listening on ws://127\.0\.0\.1:(\d+)', bridge.output()).group(1))
    assert diag.wait_for_output('diagnosing bearing ER16K', 120.0), diag.output()
    # Two subscribers per accel topic before the stream starts: the diagnostic and the bridge
    # (the bridge subscribes only once the client below asked).
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-p', 'fast_clock:=true',
                     '-p', 'condition:=outer_race', '-p', f'duration_s:={duration_s}',
                     '-p', 'start_after_subscribers:=2')

    def start_speed_profile():
        """No block is computed before the first shaft state: the test starts the profile
        once the consumers it counts blocks from have matched the simulation on their side."""
        start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'use_sim_time:=true',
                   '-p', 'profile:=constant', '-p', 'motor_speed_rpm:=1500.0')
    return bridge, sim, port, start_speed_profile


def _wait_advertised(client, bridge, topics, timeout=120.0):
    """Until the client has the channels (the bridge accepts a subscription to a channel
    from the moment it advertises it)."""
    ok = client.pump(lambda: all(t in client.channels for t in topics), timeout)
    assert ok, f'advertised {sorted(client.channels)}\n{bridge.output()[-3000:]}'


class FoxgloveClient:
    """Just enough of the Foxglove WebSocket protocol (JSON control, binary data frames)."""

    def __init__(self, port, subprotocols, sock=None, max_queue=16):
        self._connection = websockets_sync.connect(f'ws://127.0.0.1:{port}', sock=sock,
                                                   subprotocols=list(subprotocols), max_size=None,
                                                   open_timeout=20, max_queue=max_queue)
        self.ws = self._connection.__enter__()
        self.channels = {}                  # topic -> advertised channel dict
        self.info = None
        self.statuses = []                  # status messages from the server
        self._sub_topic = {}
        self.messages = {}                  # topic -> [(log_time_ns, payload)]

    def pump(self, until, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not until():
            try:
                frame = self.ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg['op'] == 'serverInfo':
                    self.info = msg
                elif msg['op'] == 'advertise':
                    for ch in msg['channels']:
                        self.channels[ch['topic']] = ch
                elif msg['op'] == 'status':
                    self.statuses.append(msg)
                elif msg['op'] == 'unadvertise':
                    gone = set(msg['channelIds'])
                    self.channels = {t: c for t, c in self.channels.items() if c['id'] not in gone}
            elif frame[0] == 0x01:          # message data: op, u32 subscription id, u64 log time
                sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                topic = self._sub_topic[sub_id]
                self.messages.setdefault(topic, []).append((log_time, bytes(frame[13:])))
        return until()

    def subscribe(self, *topics):
        subs = []
        for topic in topics:
            sub_id = len(self._sub_topic) + 1
            self._sub_topic[sub_id] = topic
            subs.append({'id': sub_id, 'channelId': self.channels[topic]['id']})
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def unsubscribe(self, topic):
        sub_id = next(k for k, t in self._sub_topic.items() if t == topic)
        self.ws.send(json.dumps({'op': 'unsubscribe', 'subscriptionIds': [sub_id]}))

    def close(self):
        self._connection.__exit__(None, None, None)


def _decoder(channel):
    """A rosbags type store built only from the advertised schema text."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    assert channel['schemaEncoding'] == 'ros2msg' and channel['encoding'] == 'cdr'
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(channel['schema'], channel['schemaName']))
    return lambda payload: store.deserialize_cdr(payload, channel['schemaName'])


def _wait_subscribers(node, topic, n, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if node.count_subscribers(topic) == n:
            return True
        time.sleep(0.05)
    return node.count_subscribers(topic) == n


def _check_blocks(client, topic, sensor_id, rate_hz, channel_names):
    """Every block of the run, in order, none missing: first_sample_index from 0 in steps of
    num_samples (the message contract), decoded with the advertised schema."""
    decode = _decoder(client.channels[topic])
    blocks = [decode(p) for _, p in client.messages[topic]]
    n = int(round(rate_hz * BLOCK_S))
    for b in blocks:
        assert b.sensor_id == sensor_id and list(b.channel_names) == channel_names
        assert b.sample_rate_hz == rate_hz and b.num_samples == n
        assert len(b.data) == len(channel_names) * n
    idx = [b.first_sample_index for b in blocks]
    assert idx[0] == 0 and all(q - p == n for p, q in zip(idx, idx[1:])), idx
    return blocks


@pytest.mark.parametrize('subprotocol', SUBPROTOCOLS)
def test_client_receives_rig_blocks_and_detections_as_advertised_cdr(start_node, rclpy_node,
                                                                     subprotocol):
    duration_s = 8.0
    bridge, sim, port, start_speed_profile = _start_rig(start_node, duration_s)
    client = FoxgloveClient(port, [subprotocol])
    try:
        assert client.ws.subprotocol == subprotocol
        wanted = ('/accel/triaxial', '/accel/uniaxial', '/fault_detection')
        _wait_advertised(client, bridge, wanted)
        assert 'time' in client.info['capabilities']             # use_sim_time: /clock is served
        for topic, type_name in [('/accel/triaxial', 'AccelerometerBlock'),
                                 ('/fault_detection', 'FaultDetection')]:
            ch = client.channels[topic]
            assert ch['schemaName'] == f'bearing_msgs/msg/{type_name}'
            own = (ROOT / 'bearing_msgs' / 'msg' / f'{type_name}.msg').read_text()
            assert ch['schema'].startswith(own.rstrip('\n') + '\n')
        client.subscribe(*wanted)
        # The simulation starts when it sees the bridge's subscription, which may be before
        # the subscription has matched it (a volatile one drops what comes before): the
        # bridge logs its side of the match (bearing_common.node.match_logging).
        for t in wanted[:2]:
            assert bridge.wait_for_output(matched_text(t, 1), 60.0), bridge.output()[-3000:]
        start_speed_profile()
        n_blocks = int(round(duration_s / BLOCK_S))
        bpfo = lambda: [m for m in fd if m.fault_type == 'BPFO' and m.detected]   # noqa: E731
        fd = []
        decode_fd = _decoder(client.channels['/fault_detection'])

        def done():
            fd[:] = [decode_fd(p) for _, p in client.messages.get('/fault_detection', [])]
            return (all(len(client.messages.get(t, [])) >= n_blocks for t in wanted[:2])
                    and len(bpfo()) >= 3)
        assert client.pump(done, 180.0), (
            f'{len(client.messages.get("/accel/triaxial", []))}, '
            f'{len(client.messages.get("/accel/uniaxial", []))} of {n_blocks} blocks, '
            f'{len(bpfo())} BPFO detections\n--- bridge:\n{bridge.output()[-3000:]}\n'
            f'--- sim:\n{sim.output()[-2000:]}')

        _check_blocks(client, '/accel/triaxial', 'triaxial', RATE_HZ, ['x', 'y', 'z'])
        _check_blocks(client, '/accel/uniaxial', 'uniaxial', UNI_RATE_HZ, UNI_CHANNELS)
        log_times = [t for t, _ in client.messages['/accel/triaxial']]
        assert all(q >= p for p, q in zip(log_times, log_times[1:]))   # sim time, forward only

        assert {m.fault_type for m in fd} <= {'BPFO', 'BPFI', 'BSF', 'FTF'}
        assert all(m.bearing == 'ER16K' and m.sensor_id in ('triaxial', 'uniaxial') for m in fd)
        for m in bpfo():
            assert m.expected_hz == pytest.approx(BPFO_HZ, rel=2e-3)
            assert -3.0 < 100 * (m.measured_hz / BPFO_HZ - 1) < 0.5
            assert m.band_low_hz < m.band_high_hz and m.snr_db > 0 and 0 < m.confidence <= 1
        assert not any(m.detected for m in fd if m.fault_type == 'BPFI')
    finally:
        client.close()


def test_ros_subscriptions_follow_the_client_subscriptions(start_node, rclpy_node):
    bridge, sim, port, start_speed_profile = _start_rig(start_node, 30.0)
    start_speed_profile()
    client = FoxgloveClient(port, SUBPROTOCOLS[1:])
    try:
        wanted = ('/accel/triaxial', '/accel/uniaxial', '/order_spectrum')
        _wait_advertised(client, bridge, wanted)
        # Advertised, nobody asked: only the diagnostic subscribes to the accel topics, and
        # nobody at all to order_spectrum.
        assert rclpy_node.count_subscribers('/accel/triaxial') == 1
        assert rclpy_node.count_subscribers('/order_spectrum') == 0
        client.subscribe('/accel/triaxial', '/accel/uniaxial')
        assert _wait_subscribers(rclpy_node, '/accel/triaxial', 2), bridge.output()[-2000:]
        assert _wait_subscribers(rclpy_node, '/accel/uniaxial', 2), bridge.output()[-2000:]
        assert client.pump(lambda: len(client.messages.get('/accel/uniaxial', [])) >= 3, 60.0)
        assert rclpy_node.count_subscribers('/order_spectrum') == 0
        client.unsubscribe('/accel/uniaxial')
        assert _wait_subscribers(rclpy_node, '/accel/uniaxial', 1), bridge.output()[-2000:]
        assert rclpy_node.count_subscribers('/accel/triaxial') == 2
        # A client that disconnects releases its subscriptions too.
        client.close()
        assert _wait_subscribers(rclpy_node, '/accel/triaxial', 1), bridge.output()[-2000:]
    finally:
        client.close()
    assert bridge.stop() == 0, bridge.output()[-2000:]


def _start_bridge(start_node, *args):
    bridge = start_node('bearing_foxglove', 'foxglove_bridge', '--ros-args',
                        '-p', 'address:=127.0.0.1', '-p', 'port:=0', *args)
    assert bridge.wait_for_output('listening on ws://', 120.0), bridge.output()
    port = int(re.search(r'listening on ws://127\.0\.0\.1:(\d+)', bridge.output()).group(1))
    return bridge, port


def test_topics_appear_and_vanish_and_a_latched_state_reaches_a_late_client(start_node,
                                                                           rclpy_node):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String
    bridge, port = _start_bridge(start_node, '-p', "topic_whitelist:=['/late/.*']")
    client = FoxgloveClient(port, SUBPROTOCOLS[:1])
    try:
        assert client.pump(lambda: client.info is not None, 20.0)
        assert client.channels == {}                 # /rosout etc. are not whitelisted
        # A topic that appears while the bridge runs, latched (transient_local), published
        # before any client subscribed.
        pub = rclpy_node.create_publisher(String, '/late/state', QoSProfile(
            depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        pub.publish(String(data='outer_race'))
        _wait_advertised(client, bridge, ['/late/state'], 20.0)
        ch = client.channels['/late/state']
        assert ch['schemaName'] == 'std_msgs/msg/String'
        assert ch['schema'].endswith('\nstring data\n') and 'MSG:' not in ch['schema']
        client.subscribe('/late/state')
        # Only a transient_local subscription (as offered) gets the sample sent before it.
        assert client.pump(lambda: '/late/state' in client.messages, 20.0), bridge.output()
        assert _decoder(ch)(client.messages['/late/state'][0][1]).data == 'outer_race'
        assert 'transient_local' in bridge.output()
        rclpy_node.destroy_publisher(pub)
        assert client.pump(lambda: '/late/state' not in client.channels, 20.0), bridge.output()
        # logged after the unadvertise
        assert bridge.wait_for_output('removed /late/state', 20.0), bridge.output()
    finally:
        client.close()


def test_subprotocol_is_negotiated_per_connection_and_others_get_http_400(start_node):
    bridge, port = _start_bridge(start_node)
    from websockets.exceptions import InvalidStatus
    with pytest.raises(InvalidStatus) as err:
        FoxgloveClient(port, ['foxglove.sdk.v2'])
    assert err.value.response.status_code == 400
    assert b'foxglove.sdk.v1, foxglove.websocket.v1' in err.value.response.body   # what to offer
    clients = [FoxgloveClient(port, offered) for offered in
               (['foxglove.websocket.v1'], ['foxglove.sdk.v1'],
                ['foxglove.websocket.v1', 'foxglove.sdk.v1'])]
    try:
        # The client's only offer, or, when it offers both, the current one.
        assert [c.ws.subprotocol for c in clients] == ['foxglove.websocket.v1', 'foxglove.sdk.v1',
                                                       'foxglove.sdk.v1']
        for c in clients:
            assert c.pump(lambda: c.info is not None, 20.0)                   # noqa: B023
            assert c.info['name'] and c.info['capabilities'] == []          # no use_sim_time
        # A subscription to a channel that does not exist: an error status, the connection stays.
        clients[0].ws.send(json.dumps({'op': 'subscribe',
                                       'subscriptions': [{'id': 1, 'channelId': 99999}]}))
        assert clients[0].pump(lambda: clients[0].statuses, 20.0)
        assert clients[0].statuses[0]['level'] == 2
        assert '99999' in clients[0].statuses[0]['message']
    finally:
        for c in clients:
            c.close()
    assert bridge.alive()                  # refused and closed clients do not take it down


class _Reader(threading.Thread):
    """Runs a client's pump in the background (the test thread spins rclpy meanwhile)."""

    def __init__(self, client, until):
        super().__init__(daemon=True)
        self.client, self.until = client, until
        self.stop = threading.Event()

    def run(self):
        self.client.pump(lambda: self.stop.is_set() or self.until(), 300.0)


def _bridge_status(arrays, name='/foxglove_bridge: clients'):
    return [s for a in arrays for s in a.status if s.name == name]


def test_a_client_that_reads_nothing_loses_its_own_messages_only_and_it_is_reported(
        start_node, rclpy_node):
    from diagnostic_msgs.msg import DiagnosticArray
    duration_s = 20.0
    # ~2 s of both streams at real time (30 + 41 kB per 0.1 s): room for the reading client
    # to fall behind for a moment on a loaded machine, and a small part of the ~20 MB run
    # for the one that reads nothing.
    limit = 2_000_000
    bridge, sim, port, start_speed_profile = _start_rig(
        start_node, duration_s, '-p', f'send_buffer_limit:={limit}',
        '-p', 'diagnostics_period_s:=0.5')
    arrays = []
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', arrays.append, 100)
    # The slow one: a 4 kB receive buffer and a one-frame queue in the client library, and
    # the test never reads it, so the bridge's send to it stalls almost at once.
    sock = socket.create_connection(('127.0.0.1', port), timeout=20)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    slow = FoxgloveClient(port, SUBPROTOCOLS[:1], sock=sock, max_queue=1)
    fast = FoxgloveClient(port, SUBPROTOCOLS[1:])
    wanted = ('/accel/triaxial', '/accel/uniaxial')
    try:
        _wait_advertised(fast, bridge, wanted)
        slow.channels = dict(fast.channels)        # the same advertisement (not read here)
        fast.subscribe(*wanted)
        slow.subscribe(*wanted)
        for t in wanted:
            assert bridge.wait_for_output(matched_text(t, 1), 60.0), bridge.output()[-3000:]
        n_blocks = int(round(duration_s / BLOCK_S))
        reader = _Reader(fast, lambda: all(len(fast.messages.get(t, [])) >= n_blocks
                                           for t in wanted))
        reader.start()
        start_speed_profile()
        reader.join(240.0)
        got = {t: len(fast.messages.get(t, [])) for t in wanted}
        assert not reader.is_alive(), f'{got} of {n_blocks}\n{bridge.output()[-3000:]}'
        # The client that reads gets every block, in order.
        _check_blocks(fast, '/accel/triaxial', 'triaxial', RATE_HZ, ['x', 'y', 'z'])
        _check_blocks(fast, '/accel/uniaxial', 'uniaxial', UNI_RATE_HZ, UNI_CHANNELS)
        # The other one's messages were dropped, said so in the log and on /diagnostics.
        assert 'does not keep up' in bridge.output(), bridge.output()[-3000:]
        assert spin_until(rclpy_node,
                          lambda: any(s.level == b'\x01' for s in _bridge_status(arrays)),
                          20.0), [s.message for s in _bridge_status(arrays)]
        warn = next(s for s in _bridge_status(arrays) if s.level == b'\x01')
        assert 'do not keep up' in warn.message and 'foxglove.sdk.v1' in warn.message
        assert 'foxglove.websocket.v1' not in warn.message
        values = {kv.key: kv.value for kv in warn.values}
        assert int(values['dropped_total']) > 0
        per_client = {k: v for k, v in values.items() if k.startswith('client ') and '(' in k}
        assert len(per_client) == 2, values
        fast_line = next(v for k, v in per_client.items() if 'websocket.v1' in k)
        slow_line = next(v for k, v in per_client.items() if 'sdk.v1' in k)
        assert ' 0 dropped' in fast_line and ' 0 dropped' not in slow_line, per_client
        assert int(re.search(r'(\d+) dropped', slow_line).group(1)) == int(values['dropped_total'])
    finally:
        fast.close()
        slow.close()


def test_bad_whitelist_exits_2_naming_the_entry(start_node):
    bridge = start_node('bearing_foxglove', 'foxglove_bridge', '--ros-args',
                        '-p', 'port:=0', '-p', "topic_whitelist:=['/rig[']")
    bridge.proc.wait(timeout=120)
    assert bridge.proc.returncode == 2
    assert "topic_whitelist entry '/rig['" in bridge.output()
