"""The Foxglove WebSocket protocol, the part the bridge speaks: pure functions, no I/O.

Two WebSocket subprotocols carry it, negotiated per connection in the handshake:

- ``foxglove.sdk.v1``: current Foxglove apps, ROS 2's foxglove_bridge 3.x, foxglove-sdk;
- ``foxglove.websocket.v1``: the published ws-protocol spec (github.com/foxglove/ws-protocol,
  ``docs/spec.md``), spoken by Lichtblick, PlotJuggler and older Foxglove Studio versions.

For every message used here (serverInfo, status, advertise, unadvertise, subscribe,
unsubscribe, binary message data and time) the two are the same bytes: foxglove-sdk 0.30.3
on ``foxglove.sdk.v1`` sends exactly the spec's frames (checked in
``test/test_protocol.py`` against foxglove-sdk's own server). So one codec serves both.

Frames sent by the server:

- JSON text: ``serverInfo``, ``advertise`` (``id``, ``topic``, ``encoding``,
  ``schemaName``, ``schema``, ``schemaEncoding``), ``unadvertise``, ``status``;
- binary message data: opcode 0x01, uint32 subscription id, uint64 log time [ns], payload;
- binary time: opcode 0x02, uint64 time [ns]. All integers little endian.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from typing import Iterable, List, Sequence, Tuple

from bearing_foxglove.errors import ProtocolError

__all__ = ['SUBPROTOCOLS', 'STATUS_INFO', 'STATUS_WARNING', 'STATUS_ERROR', 'ChannelInfo',
           'server_info', 'advertise', 'unadvertise', 'status', 'message_data', 'time_frame',
           'MESSAGE_DATA_HEADER', 'parse_client_message']

#: Subprotocols served, in the order of preference when a client offers both.
SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
STATUS_INFO, STATUS_WARNING, STATUS_ERROR = 0, 1, 2
_OP_MESSAGE_DATA = 0x01
_OP_TIME = 0x02
_DATA_HEADER = struct.Struct('<BIQ')
#: Bytes before the payload in a message data frame (opcode, subscription id, log time).
MESSAGE_DATA_HEADER = _DATA_HEADER.size


@dataclass(frozen=True)
class ChannelInfo:
    """One advertised channel (a topic with its schema)."""

    id: int
    topic: str
    encoding: str
    schema_name: str
    schema: str
    schema_encoding: str

    def advertisement(self) -> dict:
        return {'id': self.id, 'topic': self.topic, 'encoding': self.encoding,
                'schemaName': self.schema_name, 'schemaEncoding': self.schema_encoding,
                'schema': self.schema}


def _json(obj: dict) -> str:
    return json.dumps(obj, separators=(',', ':'))


def server_info(name: str, capabilities: Sequence[str], supported_encodings: Sequence[str],
                session_id: str) -> str:
    """The ``serverInfo`` text frame sent first on every connection."""
    return _json({'op': 'serverInfo', 'name': name, 'capabilities': list(capabilities),
                  'supportedEncodings': list(supported_encodings), 'metadata': {},
                  'sessionId': session_id})


def advertise(channels: Iterable[ChannelInfo]) -> str:
    return _json({'op': 'advertise', 'channels': [c.advertisement() for c in channels]})


def unadvertise(channel_ids: Iterable[int]) -> str:
    return _json({'op': 'unadvertise', 'channelIds': list(channel_ids)})


def status(level: int, message: str) -> str:
    """A ``status`` frame; level 0 info, 1 warning, 2 error."""
    return _json({'op': 'status', 'level': level, 'message': message})


def message_data(subscription_id: int, log_time_ns: int, payload: bytes) -> bytes:
    """A binary message data frame.

    Parameters
    ----------
    subscription_id : int
        The id the client chose in its ``subscribe``.
    log_time_ns : int
        Log (receive) time [ns since the epoch, or since the /clock origin].
    payload : bytes
        The message in the channel's encoding (CDR here), as it came.
    """
    return _DATA_HEADER.pack(_OP_MESSAGE_DATA, subscription_id, log_time_ns) + bytes(payload)


def time_frame(time_ns: int) -> bytes:
    """A binary time frame (capability ``time``) [ns]."""
    return struct.pack('<BQ', _OP_TIME, time_ns)


def _uint32(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2 ** 32:
        raise ProtocolError(f'{what} must be an unsigned 32-bit integer, got {value!r}')
    return value


def parse_client_message(text: str) -> Tuple[str, object]:
    """Decode a client's JSON frame into ``(op, arguments)``.

    ``subscribe`` gives a list of ``(subscription id, channel id)``, ``unsubscribe`` a
    list of subscription ids; any other ``op`` comes back with its decoded dict (the
    server answers what it does not support with a status).

    Raises
    ------
    ProtocolError
        Naming what is wrong: not JSON, not an object, no ``op``, bad ids.
    """
    try:
        msg = json.loads(text)
    except ValueError as exc:
        raise ProtocolError(f'a text frame must be a JSON object ({exc})') from None
    if not isinstance(msg, dict) or not isinstance(msg.get('op'), str):
        raise ProtocolError('a text frame must be a JSON object with a string "op"')
    op = msg['op']
    if op == 'subscribe':
        subs = msg.get('subscriptions')
        if not isinstance(subs, list):
            raise ProtocolError('subscribe needs "subscriptions": [{"id": .., "channelId": ..}]')
        out: List[Tuple[int, int]] = []
        for s in subs:
            if not isinstance(s, dict):
                raise ProtocolError(f'a subscription must be an object, got {s!r}')
            out.append((_uint32(s.get('id'), 'subscription id'),
                        _uint32(s.get('channelId'), 'channelId')))
        return op, out
    if op == 'unsubscribe':
        ids = msg.get('subscriptionIds')
        if not isinstance(ids, list):
            raise ProtocolError('unsubscribe needs "subscriptionIds": [..]')
        return op, [_uint32(i, 'subscription id') for i in ids]
    return op, msg

