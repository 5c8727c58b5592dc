"""The bridge's ``/diagnostics`` status as plain data (no rclpy): its clients and their drops."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

from bearing_foxglove.server import ClientReport

__all__ = ['OK', 'WARN', 'BridgeStatus', 'clients_status']

OK, WARN = 0, 1


@dataclass(frozen=True)
class BridgeStatus:
    """One ``diagnostic_msgs/DiagnosticStatus`` as plain data."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: Tuple[Tuple[str, str], ...]


def clients_status(node_name: str, hardware_id: str, clients: Sequence[ClientReport],
                   dropped_before: Dict[int, int], dropped_total: int,
                   send_buffer_limit: int) -> BridgeStatus:
    """The status ``<node_name>: clients``: WARN while a client has messages dropped.

    Parameters
    ----------
    node_name : str
        The bridge's fully qualified node name (makes the status name unique).
    hardware_id : str
        The server's address, e.g. ``ws://0.0.0.0:8765``.
    clients : sequence of ClientReport
        The connected clients now.
    dropped_before : dict
        Client id -> its ``dropped`` count at the previous status.
    dropped_total : int
        Messages dropped since the start, for every client including those gone.
    send_buffer_limit : int
        The per-client queue limit [bytes] (named in the message).

    Returns
    -------
    BridgeStatus
        Level WARN when a client had messages dropped since the previous status, else OK.
    """
    values: List[Tuple[str, str]] = [('clients', str(len(clients))),
                                     ('dropped_total', str(dropped_total)),
                                     ('send_buffer_limit_bytes', str(send_buffer_limit))]
    lagging = []
    for c in clients:
        new = c.dropped - dropped_before.get(c.id, 0)
        values.append((f'client {c.address} ({c.subprotocol})',
                       f'{c.subscriptions} subscriptions, {c.sent} sent, {c.dropped} dropped, '
                       f'{c.queued_bytes} bytes queued'))
        if c.dropped_by_topic:
            values.append((f'client {c.address} dropped by topic',
                           ', '.join(f'{t}: {n}' for t, n in sorted(c.dropped_by_topic.items()))))
        if new > 0:
            lagging.append(f'client {c.address} ({c.subprotocol}) {new}')
    if lagging:
        message = (f'messages dropped for clients that do not keep up (send_buffer_limit '
                   f'{send_buffer_limit} bytes) since the last status: {"; ".join(lagging)}')
        level = WARN
    elif clients:
        message = f'{len(clients)} client(s), none dropping'
        level = OK
    else:
        message = 'no client connected'
        level = OK
    return BridgeStatus(level, f'{node_name}: clients', message, hardware_id, tuple(values))
