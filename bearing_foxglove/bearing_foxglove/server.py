"""A Foxglove WebSocket server over the ``websockets`` library, with a send queue per client.

One asyncio event loop in its own thread serves every connection on one port; the
subprotocol (``foxglove.sdk.v1`` or ``foxglove.websocket.v1``, :mod:`.protocol`) is
negotiated per connection in the handshake, a client that offers neither gets HTTP 400.
No rclpy here: the caller (``foxglove_bridge``) adds and removes channels, hands over the
messages with :meth:`FoxgloveServer.publish` from its own thread, and hears of client
subscriptions through a listener (called on the server's thread).

Flow control: every client has its own queue of frames to send, drained by its own
writer task at the pace the client's connection takes them (``websockets`` waits while
the socket's buffer is full). A message that would take a client's queue past
``send_buffer_limit`` bytes is dropped for that client only, counted (per topic) and
logged; the other clients' queues are not touched. Control frames (serverInfo,
advertise, unadvertise, status) are never dropped. :meth:`FoxgloveServer.clients`
gives each client's counters for a report.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Deque, Dict, List, Optional, Protocol, Sequence

from bearing_foxglove import protocol
from bearing_foxglove.errors import ProtocolError

__all__ = ['ClientReport', 'ServerListener', 'FoxgloveServer']

_START_TIMEOUT_S = 20.0
_STOP_TIMEOUT_S = 5.0


class ServerListener(Protocol):
    """What the server tells its owner (called on the server's thread; keep it short)."""

    def on_subscribe(self, client_id: int, channel_id: int) -> None: ...

    def on_unsubscribe(self, client_id: int, channel_id: int) -> None: ...


@dataclass(frozen=True)
class ClientReport:
    """Counters of one connected client, a snapshot."""

    id: int
    address: str
    subprotocol: str
    subscriptions: int
    sent: int                      # message data frames handed to the connection
    dropped: int                   # message data frames dropped at send_buffer_limit
    dropped_by_topic: Dict[str, int]
    queued_bytes: int


@dataclass
class _Client:
    id: int
    ws: object
    address: str
    subprotocol: str
    queue: Deque[bytes] = field(default_factory=deque)
    queued_bytes: int = 0
    sent: int = 0
    dropped: int = 0
    dropped_by_topic: Counter = field(default_factory=Counter)
    dropping: bool = False         # in a drop episode (logged once at its start and end)
    episode_drops: int = 0
    idle: bool = False             # the writer waits for the wake event
    subs: Dict[int, int] = field(default_factory=dict)     # subscription id -> channel id
    wake: asyncio.Event = field(default_factory=asyncio.Event)


class _NullLogger:
    def info(self, text: str) -> None:
        pass

    warning = info


class FoxgloveServer:
    """Foxglove WebSocket server (both subprotocols) on ``host:port``.

    Parameters
    ----------
    name : str
        Server name sent in ``serverInfo``.
    host : str
        Interface to bind (``0.0.0.0`` = all).
    port : int
        TCP port; 0 = any free port (then read :attr:`port`).
    capabilities : sequence of str
        ``serverInfo`` capabilities (``'time'`` when :meth:`broadcast_time` is used).
    supported_encodings : sequence of str
        ``serverInfo`` supportedEncodings.
    send_buffer_limit : int
        Bytes a client's send queue may hold before its messages are dropped [bytes].
    listener : ServerListener, optional
    logger : object with ``info`` and ``warning``, optional

    Raises
    ------
    OSError
        From :meth:`start` when the port cannot be bound (the message names it).
    """

    def __init__(self, name: str, host: str, port: int, *, capabilities: Sequence[str] = (),
                 supported_encodings: Sequence[str] = (), send_buffer_limit: int = 10_000_000,
                 listener: Optional[ServerListener] = None, logger=None):
        self._name = name
        self._host, self._port = host, port
        self._capabilities = list(capabilities)
        self._encodings = list(supported_encodings)
        self._limit = int(send_buffer_limit)
        self._listener = listener
        self._log = logger or _NullLogger()
        self._session = str(int(time.time() * 1000))
        self._lock = threading.Lock()
        self._channels: Dict[int, protocol.ChannelInfo] = {}
        # channel id -> client id -> (client, the client's subscription id)
        self._subscribers: Dict[int, Dict[int, tuple]] = {}
        self._clients: Dict[int, _Client] = {}
        self._next_channel = 1
        self._next_client = 1
        self._dropped_total = 0
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._server = None
        self._thread: Optional[threading.Thread] = None
        self.port: Optional[int] = None

    # -- life cycle ------------------------------------------------------------------
    def start(self) -> 'FoxgloveServer':
        ready = threading.Event()
        failure: List[BaseException] = []
        self._thread = threading.Thread(target=self._run, args=(ready, failure),
                                        name='foxglove-websocket', daemon=True)
        self._thread.start()
        if not ready.wait(_START_TIMEOUT_S):
            raise OSError(f'the WebSocket server did not start within {_START_TIMEOUT_S:.0f} s')
        if failure:
            raise failure[0]
        return self

    def _run(self, ready: threading.Event, failure: list) -> None:
        from websockets.asyncio.server import serve
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        self._loop = loop
        quiet = logging.getLogger('bearing_foxglove.websockets')
        quiet.addHandler(logging.NullHandler())
        quiet.propagate = False

        async def open_server():
            return await serve(self._handle, self._host, self._port,
                               subprotocols=list(protocol.SUBPROTOCOLS), compression=None,
                               max_size=1 << 20, logger=quiet)
        try:
            self._server = loop.run_until_complete(open_server())
            self.port = self._server.sockets[0].getsockname()[1]
        except BaseException as exc:      # bind errors: handed to start()
            failure.append(exc)
            ready.set()
            loop.close()
            return
        ready.set()
        try:
            loop.run_forever()
        finally:
            loop.close()

    def stop(self) -> None:
        """Close every connection and the listening socket; wait for the thread."""
        loop, server = self._loop, self._server
        if loop is None or server is None or loop.is_closed():
            return

        async def shutdown():
            server.close()
            await server.wait_closed()
        try:
            asyncio.run_coroutine_threadsafe(shutdown(), loop).result(_STOP_TIMEOUT_S)
        except Exception:            # already closing / timed out: stop the loop anyway
            pass
        loop.call_soon_threadsafe(loop.stop)
        if self._thread is not None:
            self._thread.join(_STOP_TIMEOUT_S)

    # -- channels ----------------------------------------------------------------------
    def add_channel(self, topic: str, encoding: str, schema_name: str, schema: str,
                    schema_encoding: str) -> protocol.ChannelInfo:
        """Advertise a channel to every client (now and on connection); returns it."""
        with self._lock:
            ch = protocol.ChannelInfo(self._next_channel, topic, encoding, schema_name, schema,
                                      schema_encoding)
            self._next_channel += 1
            self._channels[ch.id] = ch
            wake = self._put_control_all(protocol.advertise([ch]))
        self._wake(wake)
        return ch

    def remove_channel(self, channel_id: int) -> None:
        """Unadvertise a channel; its client subscriptions end (no listener call)."""
        with self._lock:
            if self._channels.pop(channel_id, None) is None:
                return
            for client, sub_id in self._subscribers.pop(channel_id, {}).values():
                client.subs.pop(sub_id, None)
            wake = self._put_control_all(protocol.unadvertise([channel_id]))
        self._wake(wake)

    # -- data --------------------------------------------------------------------------
    def publish(self, channel_id: int, log_time_ns: int, payload: bytes) -> None:
        """Queue one message for every client subscribed to the channel (any thread)."""
        started, wake = [], []
        with self._lock:
            subs = self._subscribers.get(channel_id)
            if not subs:
                return
            topic = self._channels[channel_id].topic
            for client, sub_id in subs.values():
                frame = protocol.message_data(sub_id, log_time_ns, payload)
                if client.queue and client.queued_bytes + len(frame) > self._limit:
                    client.dropped += 1
                    self._dropped_total += 1
                    client.episode_drops += 1
                    client.dropped_by_topic[topic] += 1
                    if not client.dropping:
                        client.dropping = True
                        started.append((client, client.queued_bytes))
                    continue
                self._put(client, frame, wake)
        self._wake(wake)
        for client, queued in started:
            self._log.warning(
                f'client {client.address} ({client.subprotocol}) does not keep up: its send '
                f'queue holds {queued} bytes (send_buffer_limit {self._limit}); dropping its '
                'messages until it has caught up (other clients are not affected)')

    def broadcast_time(self, time_ns: int) -> None:
        """Send the server time to every client (capability ``time``)."""
        frame = protocol.time_frame(time_ns)
        wake = []
        with self._lock:
            for client in self._clients.values():
                if not client.queue or client.queued_bytes + len(frame) <= self._limit:
                    self._put(client, frame, wake)
        self._wake(wake)

    @property
    def dropped_total(self) -> int:
        """Messages dropped at send_buffer_limit since the start, every client."""
        return self._dropped_total

    def clients(self) -> List[ClientReport]:
        with self._lock:
            return [ClientReport(c.id, c.address, c.subprotocol, len(c.subs), c.sent, c.dropped,
                                 dict(c.dropped_by_topic), c.queued_bytes)
                    for c in self._clients.values()]

    # -- queues (call with the lock held) ------------------------------------------------
    def _put(self, client: _Client, frame, wake: list) -> None:
        client.queue.append(frame)
        client.queued_bytes += len(frame)
        if client.idle:
            client.idle = False
            wake.append(client)

    def _put_control_all(self, frame: str) -> list:
        wake = []
        for client in self._clients.values():
            self._put(client, frame, wake)
        return wake

    def _wake(self, clients: list) -> None:
        if clients and self._loop is not None and not self._loop.is_closed():
            try:
                self._loop.call_soon_threadsafe(_set_all, clients)
            except RuntimeError:         # loop closed meanwhile (stopping)
                pass

    # -- connections (server thread) ---------------------------------------------------
    async def _handle(self, ws) -> None:
        host, port = ws.remote_address[:2]
        with self._lock:
            client = _Client(self._next_client, ws, f'{host}:{port}', ws.subprotocol)
            self._next_client += 1
            self._clients[client.id] = client
            self._put(client, protocol.server_info(self._name, self._capabilities,
                                                   self._encodings, self._session), [])
            if self._channels:
                self._put(client, protocol.advertise(self._channels.values()), [])
        self._log.info(f'client {client.address} connected ({client.subprotocol})')
        writer = asyncio.get_running_loop().create_task(self._writer(client))
        try:
            async for frame in ws:
                if isinstance(frame, str):
                    self._on_text(client, frame)
                else:
                    self._status(client, protocol.STATUS_ERROR,
                                 'binary client messages (client publish, service calls) '
                                 'are not supported by this server')
        except Exception:               # connection lost: the same clean-up as a close
            pass
        finally:
            writer.cancel()
            with self._lock:
                self._clients.pop(client.id, None)
                gone = list(client.subs.items())
                for _, channel_id in gone:
                    self._subscribers.get(channel_id, {}).pop(client.id, None)
                client.subs.clear()
            for _, channel_id in gone:
                if self._listener is not None:
                    self._listener.on_unsubscribe(client.id, channel_id)
            self._log.info(f'client {client.address} ({client.subprotocol}) disconnected: '
                           f'{client.sent} messages sent, {client.dropped} dropped')

    async def _writer(self, client: _Client) -> None:
        ws = client.ws
        while True:
            with self._lock:
                if client.queue:
                    frame = client.queue.popleft()
                    client.queued_bytes -= len(frame)
                    if isinstance(frame, bytes) and frame[0] == 0x01:
                        client.sent += 1
                    ended = client.episode_drops if (client.dropping and client.queued_bytes
                                                     <= self._limit // 2) else 0
                    if ended:
                        client.dropping, client.episode_drops = False, 0
                else:
                    frame, ended = None, 0
                    client.idle = True
                    client.wake.clear()
            if ended:
                self._log.warning(f'client {client.address} ({client.subprotocol}) caught up '
                                  f'after {ended} dropped messages ({client.dropped} in all)')
            if frame is None:
                await client.wake.wait()
                continue
            try:
                await ws.send(frame)
            except Exception:           # closed: the handler cleans up
                return

    def _status(self, client: _Client, level: int, message: str) -> None:
        wake = []
        with self._lock:
            self._put(client, protocol.status(level, message), wake)
        _set_all(wake)

    def _on_text(self, client: _Client, text: str) -> None:
        try:
            op, args = protocol.parse_client_message(text)
        except ProtocolError as exc:
            self._status(client, protocol.STATUS_ERROR, str(exc))
            return
        if op == 'subscribe':
            self._subscribe(client, args)
        elif op == 'unsubscribe':
            self._unsubscribe(client, args)
        else:
            self._status(client, protocol.STATUS_ERROR,
                         f'"{op}" is not supported by this server (capabilities: '
                         f'{self._capabilities})')

    def _subscribe(self, client: _Client, pairs) -> None:
        errors, added = [], []
        with self._lock:
            for sub_id, channel_id in pairs:
                if sub_id in client.subs:
                    errors.append(f'subscription id {sub_id} is already in use; unsubscribe '
                                  'it first or choose another id')
                elif channel_id not in self._channels:
                    errors.append(f'Unknown channel ID: {channel_id}')
                elif channel_id in client.subs.values():
                    errors.append(f'already subscribed to channel {channel_id}')
                else:
                    client.subs[sub_id] = channel_id
                    self._subscribers.setdefault(channel_id, {})[client.id] = (client, sub_id)
                    added.append(channel_id)
        for e in errors:
            self._status(client, protocol.STATUS_ERROR, e)
        if self._listener is not None:
            for channel_id in added:
                self._listener.on_subscribe(client.id, channel_id)

    def _unsubscribe(self, client: _Client, sub_ids) -> None:
        errors, removed = [], []
        with self._lock:
            for sub_id in sub_ids:
                channel_id = client.subs.pop(sub_id, None)
                if channel_id is None:
                    errors.append(f'no subscription with id {sub_id}')
                    continue
                self._subscribers.get(channel_id, {}).pop(client.id, None)
                removed.append(channel_id)
        for e in errors:
            self._status(client, protocol.STATUS_WARNING, e)
        if self._listener is not None:
            for channel_id in removed:
                self._listener.on_unsubscribe(client.id, channel_id)


def _set_all(clients) -> None:
    for c in clients:
        c.wake.set()
