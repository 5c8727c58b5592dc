"""Per-rig health from REP-107 statuses: the logic of ``fleet_monitor`` (no ROS imports).

A status belongs to the rig whose namespace holds the node that published it. The
diagnostic node names its statuses ``<node fully qualified name>: <item>`` (e.g.
``/rig1/diagnostic: triaxial``), so the rig is the node's namespace (``/rig1``). A
status whose name carries no namespace (``bearing_diag: triaxial``, an old node, or a
node outside any namespace) is assigned by its ``hardware_id`` instead, when that names
a rig.

The rig's level is that of ``diagnostic_aggregator``'s ``GenericAnalyzer``: an item is stale
when it says so (level STALE) or when no status of it arrived for ``stale_timeout_s``
(receive time, so rigs on a /clock of their own are judged on the wall clock); the rig is
STALE when every item is stale, otherwise the worst of its items (OK < WARN < ERROR) with a
stale item counting as ERROR (something stopped reporting). Items are never dropped: a
publisher keeps publishing every name it has published (docs/fleet.md).
"""

from __future__ import annotations

import dataclasses
import re
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}
FAULT_PREFIX = 'bearing fault:'
NO_RIG = '(no rig)'


@dataclasses.dataclass(frozen=True)
class StatusItem:
    """One REP-107 status as last received.

    Attributes
    ----------
    name, message, hardware_id : str
        As in diagnostic_msgs/DiagnosticStatus.
    level : int
        0 OK, 1 WARN, 2 ERROR, 3 STALE.
    received_s : float
        Receive time on the monitor's steady clock [s].
    values : tuple of (str, str)
        The status' key/value pairs.
    """

    name: str
    level: int
    message: str = ''
    hardware_id: str = ''
    received_s: float = 0.0
    values: Tuple[Tuple[str, str], ...] = ()


@dataclasses.dataclass
class RigSummary:
    """The health of one rig.

    Attributes
    ----------
    rig : str
        Rig namespace (``/rig1``) or :data:`NO_RIG`.
    level : int
        Aggregated level (see module doc).
    message : str
        One line: the faults found, then every item that is not OK.
    faults : list of (str, str)
        (sensor, fault name) of every fault an item reports, e.g. ``('triaxial', 'BPFO')``.
    stale : list of str
        Names of the stale items.
    age_s : float
        Time since the rig's newest status arrived [s] (inf: none yet).
    items : list of (StatusItem, int)
        The rig's items with their effective level (STALE when timed out).
    """

    rig: str
    level: int
    message: str
    faults: List[Tuple[str, str]]
    stale: List[str]
    age_s: float
    items: List[Tuple[StatusItem, int]]


def normalize_rig(name: str) -> str:
    """``rig1``, ``/rig1``, ``/rig1/`` -> ``/rig1``."""
    return '/' + name.strip().strip('/')


def split_name(name: str) -> Tuple[str, str]:
    """``'/rig1/diagnostic: triaxial'`` -> (``'/rig1/diagnostic'``, ``'triaxial'``).

    The part before the first ``': '`` is the publishing node's name (fully qualified when it
    starts with ``/``); without ``': '`` the whole name is the item.
    """
    node, sep, item = name.partition(': ')
    if not sep:
        return '', name.strip()
    return node.strip(), item.strip()


def node_namespace(node: str) -> str:
    """Namespace of a fully qualified node name (``/rig1/diagnostic`` -> ``/rig1``); '' when the
    name is not fully qualified, ``/`` for a node in the root namespace."""
    if not node.startswith('/'):
        return ''
    ns = node.rsplit('/', 1)[0]
    return ns or '/'


def rig_of(name: str, hardware_id: str = '', rigs: Sequence[str] = ()) -> str:
    """The rig a status belongs to.

    Parameters
    ----------
    name, hardware_id : str
        The status' name and hardware_id.
    rigs : sequence of str
        Known rig namespaces (e.g. from the fleet file). When given, a namespace maps to the
        longest known rig that contains it (``/plant/rig1/sub`` -> ``/plant/rig1``) and a
        hardware_id counts only when it names a known rig.

    Returns
    -------
    str
        The rig namespace, or :data:`NO_RIG`.
    """
    known = [normalize_rig(r) for r in rigs]
    ns = node_namespace(split_name(name)[0])
    if ns and ns != '/':
        inside = [r for r in known if ns == r or ns.startswith(r + '/')]
        return max(inside, key=len) if inside else ns
    hw = hardware_id.strip()
    if hw and re.fullmatch(r'/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*/?', hw):
        cand = normalize_rig(hw)
        if not known or cand in known:
            return cand
    return NO_RIG


def faults_of(item: StatusItem) -> List[str]:
    """Fault names an item reports, each once: its ``faults`` value (comma separated) if it has
    one, else the entries after ``bearing fault:`` in its message, as the diagnostic node writes
    them (``BPFO@y (35.37 Hz, 20.9 dB), BPFI@z (...)``: the name before ``@``; the list ends at
    the first ``;`` outside parentheses)."""
    vals = dict(item.values)
    text = vals.get('faults')
    if text is None:
        i = item.message.find(FAULT_PREFIX)
        if i < 0:
            return []
        text = re.sub(r'\([^)]*\)', '', item.message[i + len(FAULT_PREFIX):]).split(';', 1)[0]
    out: List[str] = []
    for entry in text.split(','):
        name = entry.split('@', 1)[0].strip()
        if name and name not in out:
            out.append(name)
    return out


def sensor_of(item: StatusItem) -> str:
    """The item part of the name (``triaxial`` in ``/rig1/diagnostic: triaxial``)."""
    return split_name(item.name)[1]


def summarize(items: Iterable[StatusItem], now_s: float, stale_timeout_s: float,
              rigs: Sequence[str] = ()) -> List[RigSummary]:
    """Group statuses by rig and aggregate each rig (see module doc).

    Parameters
    ----------
    items : iterable of StatusItem
        The latest status of every item name.
    now_s : float
        Current time on the clock of ``StatusItem.received_s`` [s].
    stale_timeout_s : float
        An item with no status for longer than this is STALE [s].
    rigs : sequence of str
        Known rigs: each gets a summary even with no status yet (STALE, "no status received").

    Returns
    -------
    list of RigSummary
        Known rigs in the given order, then other rigs sorted by name.
    """
    groups: Dict[str, List[StatusItem]] = {normalize_rig(r): [] for r in rigs}
    for it in items:
        groups.setdefault(rig_of(it.name, it.hardware_id, rigs), []).append(it)
    order = [normalize_rig(r) for r in rigs]
    order += sorted(k for k in groups if k not in order)
    out = []
    for rig in order:
        its = sorted(groups[rig], key=lambda i: i.name)
        eff = [(i, STALE if now_s - i.received_s > stale_timeout_s else min(max(int(i.level), OK),
                                                                            STALE))
               for i in its]
        out.append(_aggregate(rig, eff, now_s))
    return out


def _aggregate(rig: str, eff: List[Tuple[StatusItem, int]], now_s: float) -> RigSummary:
    if not eff:
        return RigSummary(rig, STALE, 'no status received', [], [], float('inf'), [])
    stale = [i.name for i, lv in eff if lv == STALE]
    live = [lv for _, lv in eff if lv != STALE]
    if not live:
        level = STALE
    else:
        level = max(live)
        if stale:
            level = max(level, ERROR)
    faults = [(sensor_of(i), f) for i, lv in eff if lv in (WARN, ERROR) for f in faults_of(i)]
    parts = []
    if faults:
        by_fault: Dict[str, List[str]] = {}
        for s, f in faults:
            by_fault.setdefault(f, []).append(s)
        parts.append('; '.join(f'{f} on {", ".join(s)}' for f, s in by_fault.items()))
    for i, lv in eff:
        if lv == STALE:
            parts.append(f'{sensor_of(i)} stale' + (f' ({i.message})' if i.message else ''))
        elif lv != OK and not faults_of(i):
            parts.append(f'{sensor_of(i)}: {i.message}')
    age = now_s - max(i.received_s for i, _ in eff)
    return RigSummary(rig, level, '; '.join(parts) or 'OK', faults, stale, age, eff)


def format_table(summaries: Sequence[RigSummary], extra: Optional[Dict[str, str]] = None,
                 width: int = 100) -> str:
    """A text table: rig, level, age of its newest status, message (and an ``extra`` column,
    e.g. the launcher's process states, keyed by rig)."""
    rows = [('rig', 'level', 'age_s') + (('nodes',) if extra is not None else ()) + ('state',)]
    for s in summaries:
        age = '-' if s.age_s == float('inf') else f'{s.age_s:.1f}'
        row = (s.rig, LEVEL_NAMES.get(s.level, str(s.level)), age)
        if extra is not None:
            row += (extra.get(s.rig, ''),)
        rows.append(row + (s.message,))
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]) - 1)]
    lines = []
    for r in rows:
        line = '  '.join(v.ljust(w) for v, w in zip(r, widths)) + '  ' + r[-1]
        lines.append(line if len(line) <= width else line[:width - 3] + '...')
    return '\n'.join(lines)


class StatusStore:
    """The latest status of every item name, with its receive time (feed :func:`summarize`)."""

    def __init__(self):
        self._items: Dict[str, StatusItem] = {}

    def update(self, items: Iterable[StatusItem]) -> None:
        for it in items:
            self._items[it.name] = it

    def items(self) -> List[StatusItem]:
        return list(self._items.values())

    def __len__(self) -> int:
        return len(self._items)
