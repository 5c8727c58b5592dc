"""The bridge's Foxglove WebSocket server, from outside, with the ``websockets`` client.

foxglove-sdk 0.30.3 (what current Foxglove apps are known to accept) is the reference for
``foxglove.sdk.v1``: for the same channel, message and time, the frames of the bridge's
server are the ones foxglove-sdk's server sends. ``foxglove.websocket.v1`` (the ws-protocol
spec) gets the same frames from the bridge's server.
"""
import json
import socket
import threading
import time

import pytest
import websockets.sync.client as ws_client
from bearing_foxglove.errors import ProtocolError
from bearing_foxglove.report import OK, WARN, clients_status
from bearing_foxglove.server import ClientReport, FoxgloveServer

from bearing_foxglove import protocol

SCHEMA = 'string data\n'
# CDR of std_msgs/String 'abc': encapsulation header, uint32 length 4, 'abc\0'.
PAYLOAD = b'\x00\x01\x00\x00\x04\x00\x00\x00abc\x00'


def _connect(port, subprotocols, **kw):
    return ws_client.connect(f'ws://127.0.0.1:{port}', subprotocols=list(subprotocols),
                             open_timeout=10, max_size=None, **kw)


def _session(port, subprotocol, channel_id, publish):
    """serverInfo, advertise; subscribe (id 7); the data frame and time frame; the status
    answering a subscription to an unknown channel."""
    with _connect(port, [subprotocol]) as ws:
        info = json.loads(ws.recv(timeout=10))
        adv = json.loads(ws.recv(timeout=10))
        ws.send(
            json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 7, 'channelId': channel_id}]}))
        time.sleep(0.3)                  # the subscription is handled on the server's thread
        publish()
        frames = sorted([ws.recv(timeout=10), ws.recv(timeout=10)])   # time, then data
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 8, 'channelId': 999}]}))
        err = json.loads(ws.recv(timeout=10))
        return ws.subprotocol, info, adv, frames, err


def test_frames_are_those_of_foxglove_sdk_on_both_subprotocols():
    foxglove = pytest.importorskip('foxglove')
    from foxglove.websocket import Capability
    ctx = foxglove.Context()
    ref = foxglove.start_server(name='probe', host='127.0.0.1', port=0,
                                capabilities=[Capability.Time], supported_encodings=['cdr'],
                                context=ctx)
    try:
        ch = foxglove.Channel('/a', schema=foxglove.Schema(name='std_msgs/msg/String',
                                                           encoding='ros2msg',
                                                           data=SCHEMA.encode()),
                              message_encoding='cdr', context=ctx)

        def ref_publish():
            ch.log(PAYLOAD, log_time=123)
            ref.broadcast_time(456)
        expected = _session(ref.port, 'foxglove.sdk.v1', ch.id(), ref_publish)
    finally:
        ref.stop()

    ours = FoxgloveServer('probe', '127.0.0.1', 0, capabilities=['time'],
                          supported_encodings=['cdr']).start()
    try:
        c = ours.add_channel('/a', 'cdr', 'std_msgs/msg/String', SCHEMA, 'ros2msg')

        def publish():
            ours.publish(c.id, 123, PAYLOAD)
            ours.broadcast_time(456)
        for sub in protocol.SUBPROTOCOLS:
            got = _session(ours.port, sub, c.id, publish)
            assert got[0] == sub
            # serverInfo: the same fields; metadata and sessionId are the server's own.
            assert got[1].keys() == expected[1].keys()
            for k in ('op', 'name', 'capabilities', 'supportedEncodings'):
                assert got[1][k] == expected[1][k]
            assert got[2] == expected[2]                    # advertise, field for field
            assert got[3] == expected[3]                    # data and time frames, byte for byte
            assert got[4] == expected[4]                    # {"level": 2, "Unknown
                                                            # channel ID: 999"}
    finally:
        ours.stop()


def test_unknown_subprotocol_gets_http_400_naming_the_served_ones():
    from websockets.exceptions import InvalidStatus
    srv = FoxgloveServer('probe', '127.0.0.1', 0).start()
    try:
        with pytest.raises(InvalidStatus) as err:
            _connect(srv.port, ['foxglove.sdk.v2'])
        assert err.value.response.status_code == 400
        assert b'foxglove.sdk.v1, foxglove.websocket.v1' in err.value.response.body
    finally:
        srv.stop()


def test_port_taken_is_an_oserror():
    first = FoxgloveServer('a', '127.0.0.1', 0).start()
    try:
        with pytest.raises(OSError):
            FoxgloveServer('b', '127.0.0.1', first.port).start()
    finally:
        first.stop()


def test_client_messages_are_checked():
    assert protocol.parse_client_message(
        '{"op": "subscribe", "subscriptions": [{"id": 0, "channelId": 3}]}') == ('subscribe',
                                                                                 [(0, 3)])
    assert protocol.parse_client_message('{"op": "unsubscribe", "subscriptionIds": [0, 1]}') == \
        ('unsubscribe', [0, 1])
    with pytest.raises(ProtocolError, match='JSON object'):
        protocol.parse_client_message('not json')
    with pytest.raises(ProtocolError, match='string "op"'):
        protocol.parse_client_message('[1]')
    with pytest.raises(ProtocolError,
                       match="channelId must be an unsigned 32-bit integer, got -1"):
        protocol.parse_client_message('{"op": "subscribe", "subscriptions": [{"id": 0, '
                                      '"channelId": -1}]}')
    with pytest.raises(ProtocolError, match='subscriptionIds'):
        protocol.parse_client_message('{"op": "unsubscribe"}')


def test_message_data_layout():
    frame = protocol.message_data(5, 2 ** 40 + 3, b'xyz')
    assert frame == b'\x01' + (5).to_bytes(4, 'little') + (2 ** 40 + 3).to_bytes(8,
                                                                                 'little') + b'xyz'
    assert len(frame) == protocol.MESSAGE_DATA_HEADER + 3
    assert protocol.time_frame(456) == b'\x02' + (456).to_bytes(8, 'little')


class _Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(('info', text))

    def warning(self, text):
        self.lines.append(('warning', text))


def test_a_stalled_client_loses_its_own_messages_only():
    """Two clients on one channel; one never reads (4 kB receive buffer, one-frame queue in
    its library). Messages go out two at a time (100 kB, under the 200 kB limit), each pair
    after the reading client has had the previous one: it gets all of them, in order; the
    other one's queue fills and the rest is dropped for it, counted and logged."""
    log = _Log()
    limit, size, n = 200_000, 50_000, 200
    srv = FoxgloveServer('probe', '127.0.0.1', 0, send_buffer_limit=limit, logger=log).start()
    try:
        ch = srv.add_channel('/big', 'cdr', 'std_msgs/msg/String', SCHEMA, 'ros2msg')
        sock = socket.create_connection(('127.0.0.1', srv.port), timeout=10)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        with _connect(srv.port, ['foxglove.sdk.v1'], sock=sock, max_queue=1,
                      close_timeout=1) as slow, \
                _connect(srv.port, ['foxglove.websocket.v1']) as fast:
            for ws in (slow, fast):
                ws.send(json.dumps({'op': 'subscribe',
                                    'subscriptions': [{'id': 1, 'channelId': ch.id}]}))
            got, cond = [], threading.Condition()

            def read():
                while len(got) < n:
                    f = fast.recv(timeout=20)
                    if isinstance(f, bytes):
                        with cond:
                            got.append(int.from_bytes(f[13:17], 'little'))
                            cond.notify()
            reader = threading.Thread(target=read, daemon=True)
            reader.start()
            deadline = time.monotonic() + 20
            while sum(c.subscriptions for c in srv.clients()) < 2 and time.monotonic() < deadline:
                time.sleep(0.05)
            for i in range(0, n, 2):
                for k in (i, i + 1):
                    srv.publish(ch.id, k, k.to_bytes(4, 'little') + bytes(size - 4))
                with cond:
                    assert cond.wait_for(lambda: len(got) >= i + 2, 20), len(got)   # noqa: B023
            reader.join(20)
            assert got == list(range(n))
            reports = {c.subprotocol: c for c in srv.clients()}
            assert reports['foxglove.websocket.v1'].dropped == 0
            s = reports['foxglove.sdk.v1']
            assert s.dropped > 0 and s.sent + s.dropped + s.queued_bytes // (size + 13) == n
            assert s.dropped_by_topic == {'/big': s.dropped} and srv.dropped_total == s.dropped
            assert s.queued_bytes <= limit
            warnings = [t for level, t in log.lines if level == 'warning']
            # one warning when an episode of drops starts and one when it ends, never one per
            # message: how often the stalled socket drains between messages (kernel buffers)
            # depends on the machine's load, so a loaded run may see several episodes
            assert warnings and all('foxglove.sdk.v1' in w for w in warnings)
            starts = [w for w in warnings if 'does not keep up' in w]
            ends = [w for w in warnings if 'caught up after' in w]
            assert 'does not keep up' in warnings[0] and str(limit) in warnings[0]
            assert all(('does not keep up' in w) == (i % 2 == 0)
                       for i, w in enumerate(warnings)), warnings
            assert len(starts) + len(ends) == len(warnings)
    finally:
        srv.stop()


def _report(id_, sub, dropped, by_topic=None):
    return ClientReport(id_, f'10.0.0.{id_}:5000', sub, 2, 100, dropped, by_topic or {}, 0)


def test_status_warns_while_a_client_drops_and_names_it():
    a = _report(1, 'foxglove.sdk.v1', 0)
    b = _report(2, 'foxglove.websocket.v1', 7, {'/accel/triaxial': 7})
    st = clients_status('/rig1/foxglove_bridge', 'ws://0.0.0.0:8765', [a, b], {2: 3}, 9, 1000)
    assert st.name == '/rig1/foxglove_bridge: clients' and st.level == WARN
    assert '10.0.0.2:5000 (foxglove.websocket.v1) 4' in st.message and '10.0.0.1' not in st.message
    values = dict(st.values)
    assert values['dropped_total'] == '9' and values['clients'] == '2'
    assert values['client 10.0.0.2:5000 dropped by topic'] == '/accel/triaxial: 7'
    # Nothing new since the previous status: OK again, the totals stay.
    st = clients_status('/rig1/foxglove_bridge', 'ws://0.0.0.0:8765', [a, b], {2: 7}, 9, 1000)
    assert st.level == OK and st.message == '2 client(s), none dropping'
    assert clients_status('/b', 'ws://x', [], {}, 0, 1000).message == 'no client connected'
