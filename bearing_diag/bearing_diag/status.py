"""The diagnostic node's REP-107 report as plain data (no ROS).

Levels follow REP-107 (``diagnostic_msgs/DiagnosticStatus``): OK 0, WARN 1, ERROR 2,
STALE 3. On a sensor's status they mean

* ERROR -- a bearing fault is detected (persistent evidence), and nothing else;
* WARN -- fault evidence not yet persistent; a doubtful tacho-less speed (fault search
  paused); bad or inconsistent input (gap, malformed block, stamp or axes off), shown
  for ``hold_s`` after it happened;
* STALE -- no data for ``stale_timeout_s``, or the live speed stopped covering the
  windows (fault search paused);
* OK -- no bearing fault, or still collecting the first window (also after the stream
  restarted: the old stream's verdict is forgotten).

A status is published every ``diagnostics_period_s`` but windows come at their own pace,
so a sensor's status reports the **worst window since the last status** (ERROR over STALE
over WARN over OK), not only the last one: a fault seen in one window shows as ERROR at
least once. That holds also when the data went stale before the window was analysed (the
stream's tail, analysed once the data stopped, or windows that waited for the speed): its
status is ERROR, naming how long the data has been missing, and the next one is STALE.

Names carry the node's fully qualified name (``/rig1/diagnostic: triaxial``) and
``hardware_id`` names the rig (``rig1`` for the shaft speed, ``rig1/triaxial`` for a sensor,
``rig1/accel`` for the accelerometer data as a whole), so several rigs never collide on
the global ``/diagnostics`` topic.

Names are never retired, as with ``diagnostic_updater``: every status published once is
in every report for the node's lifetime, with its current state. ``data`` (the
accelerometer topics as a whole) and ``shaft speed`` are there from the first report; a
sensor's status from its first block on. An aggregator keeps the last copy of every name
it saw and marks it stale when no new copy comes, so a status that stopped being
published would read "stale" for ever.

:class:`StatusBoard` keeps what the report needs per sensor; :func:`sensor_status` and
:func:`speed_status` are the pure level logic, :class:`Status` the plain result that the
node turns into a ``DiagnosticStatus``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from bearing_common.status import ERROR, OK, STALE, WARN, Status, rig_id

from .speed_arbiter import EstimateState

__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'Status', 'WindowSummary', 'window_verdict',
           'sensor_status', 'speed_status', 'data_status', 'StatusBoard', 'rig_id']

#: Severity of a window's verdict when choosing the worst since the last status.
_SEVERITY = {OK: 0, WARN: 1, STALE: 2, ERROR: 3}


@dataclass(frozen=True)
class WindowSummary:
    """What one analysed window says, for the status of its sensor."""

    stamp_s: float                        # time of the window's first sample [s]
    detected: Tuple[str, ...]             # 'BPFO@x (35.40 Hz, 30.1 dB)' per detection
    evidence: Tuple[str, ...]             # fault types with evidence in this window
    band_hz: Tuple[float, float]
    shaft_hz: float                       # speed used [Hz]; 0 = none (fault search paused)
    fs: float
    n: int
    domain: str                           # 'frequency' or 'order'
    speed_source: str                     # SpeedInfo.source (speed_arbiter.SOURCES)
    estimate: Optional[EstimateState] = None   # the tacho-less state, source 'estimate*'


def window_verdict(w: WindowSummary) -> Tuple[int, str]:
    """Level and message of one window (see the module docstring)."""
    if w.detected:
        return ERROR, 'bearing fault: ' + ', '.join(w.detected)
    if w.speed_source == 'stale':
        return STALE, 'shaft speed stopped arriving; fault search paused'
    if w.speed_source == 'estimate_unstable':
        cands = (f' (candidates: {w.estimate.candidates})'
                 if w.estimate is not None and w.estimate.candidates else '')
        return WARN, ('speed uncertain: the estimate from the vibration is not locked' + cands
                      + '; fault search paused; set shaft_speed_rpm or publish shaft_state')
    if w.shaft_hz <= 0:
        return STALE, f'shaft speed 0 from {w.speed_source} (standstill); fault search paused'
    if w.evidence:
        return WARN, 'fault evidence, not yet persistent: ' + ', '.join(w.evidence)
    return OK, 'no bearing fault'


def _window_values(w: WindowSummary) -> List[Tuple[str, str]]:
    vals = [('window_start_s', f'{w.stamp_s:.3f}'), ('sample_rate_hz', f'{w.fs:g}'),
            ('window_samples', str(w.n)), ('shaft_speed_rpm', f'{60 * w.shaft_hz:.2f}'),
            ('speed_source', w.speed_source), ('analysis_domain', w.domain),
            ('band_hz', f'{w.band_hz[0]:.0f}-{w.band_hz[1]:.0f}')]
    if w.speed_source.startswith('estimate') and w.estimate is not None:
        vals += [('speed_estimate_rpm', f'{60 * w.estimate.shaft_hz:.1f}'),
                 ('speed_estimate_margin', f'{w.estimate.margin:.2f}')]
    return vals


def sensor_status(name: str, hardware_id: str, bearing: str, data_age_s: float,
                  stale_timeout_s: float,
                  windows: Sequence[WindowSummary], last: Optional[WindowSummary],
                  notes: Sequence[str] = (), restarted: str = '') -> Status:
    """Status of one sensor.

    Parameters
    ----------
    name, hardware_id, bearing : str
    data_age_s : float
        Time since its last block [s].
    stale_timeout_s : float
    windows : sequence of WindowSummary
        Windows analysed since the last status (oldest first); the worst decides.
    last : WindowSummary or None
        The last window analysed (used when ``windows`` is empty); None: none yet.
    notes : sequence of str
        Recent input problems (gap, malformed block, ...): each raises OK to WARN.
    restarted : str
        Why the stream restarted, when it did and no window came since.
    """
    vals = [('bearing', bearing), ('data_age_s', f'{data_age_s:.2f}')]
    shown = last
    if windows:
        verdicts = [window_verdict(w) for w in windows]
        # worst first, then the latest of equals
        i = max(range(len(windows)), key=lambda k: (_SEVERITY[verdicts[k][0]], k))
        level, message = verdicts[i]
        shown = windows[i]
        if len(windows) > 1 and i != len(windows) - 1:
            message += f' (worst of {len(windows)} windows since the last status)'
        vals.append(('windows_since_last_status', str(len(windows))))
    elif last is not None:
        level, message = window_verdict(last)
    else:
        level, message = OK, 'collecting the first window' + (
            f' ({restarted})' if restarted else '')
    if data_age_s > stale_timeout_s:
        stale = f'no data for {data_age_s:.1f} s'
        if windows and level == ERROR:      # a fault found since the last status still shows once
            message = f'{message}; {stale}'
        else:
            level, message = STALE, stale
    for text in notes:
        if level == OK:
            level = WARN
        message = f'{message}; {text}'
    if shown is not None:
        vals += _window_values(shown)
    return Status(level, name, message, hardware_id, tuple(vals))


def speed_status(name: str, hardware_id: str, topic: Optional[str], topic_age_s: float,
                 stale_timeout_s: float, parameter_rpm: float,
                 estimate: Optional[EstimateState]) -> Status:
    """Status of the shaft speed: which source is used (precedence: speed_arbiter).

    Parameters
    ----------
    topic : str or None
        The speed topic received (``shaft_state``/``tachometer``), None when none came.
    topic_age_s : float
        Time since its last message [s].
    parameter_rpm : float
        ``shaft_speed_rpm`` (0 = not given).
    estimate : EstimateState or None
        The tacho-less estimate of a sensor, when one was made.
    """
    vals = [('parameter_shaft_speed_rpm', f'{parameter_rpm:g}')]
    if topic is not None:
        src = topic
        over = (f' (overrides the parameter shaft_speed_rpm = {parameter_rpm:g})'
                if parameter_rpm > 0 else '')
        if topic_age_s > stale_timeout_s:
            level, message = (
                STALE, f'{topic} stopped {topic_age_s:.1f} s ago; fault search paused{over}')
        else:
            level, message = OK, f'from {topic}{over}'
        vals.append(('speed_age_s', f'{topic_age_s:.2f}'))
    elif parameter_rpm > 0:
        src = 'parameter'
        level, message = OK, f'parameter shaft_speed_rpm = {parameter_rpm:g}'
    elif estimate is not None:
        src = 'estimate'
        level = OK if estimate.confident else WARN
        message = f'estimated from the vibration: {60 * estimate.shaft_hz:.1f} rpm'
        if not estimate.confident:
            message += (f' (speed uncertain; candidates {estimate.candidates}; give '
                        'shaft_speed_rpm)')
        vals += [('speed_estimate_rpm', f'{60 * estimate.shaft_hz:.1f}'),
                 ('speed_estimate_margin', f'{estimate.margin:.2f}')]
        if math.isfinite(estimate.uncertainty):
            vals.append(('speed_estimate_uncertainty_pct', f'{100 * estimate.uncertainty:.2f}'))
        if estimate.source:
            vals.append(('speed_estimate_source', estimate.source))
    else:
        src = 'none'
        level, message = OK, 'no speed yet'
    return Status(level, name, message, hardware_id, (('source', src),) + tuple(vals))


def data_status(name: str, hardware_id: str, topics: Sequence[str], last_rx: Mapping[str, float],
                now: float, stale_timeout_s: float) -> Status:
    """Status of the accelerometer data as a whole (published in every report).

    Parameters
    ----------
    name, hardware_id : str
    topics : sequence of str
        The accelerometer topics subscribed (resolved names).
    last_rx : mapping of str to float
        Receive time of each topic's last block [s, steady clock]; a topic that delivered
        nothing yet has no entry.
    now : float
        Current time on the same clock [s].
    stale_timeout_s : float

    Returns
    -------
    Status
        STALE before any block ("no accelerometer data received yet"), and when a topic
        that delivered stopped for longer than ``stale_timeout_s`` (named, with how long
        ago); else OK "receiving ...". A topic that never delivered is named in the
        message but does not make the status STALE once another one delivers (a recording
        replayed on one of the topics).
    """
    got = [t for t in topics if t in last_rx]
    silent = [t for t in topics if t not in last_rx]
    vals = [('topics', ', '.join(topics))]
    vals += [
        (f'{t} age_s', f'{now - last_rx[t]:.2f}' if t in last_rx else 'none yet') for t in topics]
    if not got:
        return Status(STALE, name,
                      'no accelerometer data received yet'
                      + (f' on {", ".join(topics)}' if topics else ''), hardware_id, tuple(vals))
    stopped = [t for t in got if now - last_rx[t] > stale_timeout_s]
    live = [t for t in got if t not in stopped]
    if stopped:
        message = ', '.join(f'{t} stopped {now - last_rx[t]:.1f} s ago' for t in stopped)
        if live:
            message += f'; receiving {", ".join(live)}'
        return Status(STALE, name, message, hardware_id, tuple(vals))
    message = f'receiving {", ".join(live)}' + (
        f' (nothing yet on {", ".join(silent)})' if silent else '')
    return Status(OK, name, message, hardware_id, tuple(vals))


@dataclass
class _Sensor:
    last_rx: float
    last: Optional[WindowSummary] = None
    since: List[WindowSummary] = field(default_factory=list)
    notes: List[Tuple[str, float]] = field(default_factory=list)    # (text, until)
    restarted: str = ''


class StatusBoard:
    """What the report needs per sensor, and the report itself.

    Parameters
    ----------
    node_name : str
        Fully qualified node name (``/rig1/diagnostic``): the prefix of every status name.
    hardware_id : str
        The rig (:func:`rig_id`).
    bearing : str
    stale_timeout_s : float
    topics : sequence of str
        The accelerometer topics (for the ``data`` status).
    """

    def __init__(self, node_name: str, hardware_id: str, bearing: str, stale_timeout_s: float,
                 topics: Sequence[str] = ()):
        self.node_name, self.hardware_id, self.bearing = node_name, hardware_id, bearing
        self.stale_timeout_s = float(stale_timeout_s)
        self.topics = tuple(topics)
        self.sensors: Dict[str, _Sensor] = {}
        self.topic_rx: Dict[str, float] = {}

    def name(self, what: str) -> str:
        return f'{self.node_name}: {what}'

    def topic_block(self, topic: str, now: float) -> None:
        """A block arrived on ``topic`` at ``now`` [s, steady clock] (any sensor, also one
        that the sensor filter drops: the topic delivers)."""
        self.topic_rx[topic] = now

    def block(self, sensor: str, now: float) -> None:
        """A block of ``sensor`` arrived at ``now`` [s, steady clock]."""
        s = self.sensors.get(sensor)
        if s is None:
            self.sensors[sensor] = _Sensor(now)
        else:
            s.last_rx = now

    def restart(self, sensor: str, why: str, notes: bool = True) -> None:
        """The sensor's stream restarted: forget its windows (and its notes, with ``notes``)."""
        s = self.sensors.get(sensor)
        if s is not None:
            s.last, s.since, s.restarted = None, [], why
            if notes:
                s.notes = []

    def window(self, sensor: str, w: WindowSummary) -> None:
        s = self.sensors[sensor]
        s.last = w
        s.since.append(w)
        s.restarted = ''

    def note(self, sensor: str, text: str, now: float, hold_s: float = 5.0) -> None:
        """Show ``text`` on the sensor's status for ``hold_s`` [s] (the last 3 kept)."""
        s = self.sensors.setdefault(sensor, _Sensor(now))
        s.notes = [n for n in s.notes if n[0] != text] + [(text, now + hold_s)]
        del s.notes[:-3]

    def report(self, now: float, speed: Status) -> List[Status]:
        """Every status at ``now`` (``data``, the sensors by name, then ``speed``); starts the
        next "since the last status" period."""
        out = [data_status(self.name('data'), f'{self.hardware_id}/accel', self.topics,
                           self.topic_rx, now, self.stale_timeout_s)]
        for sensor, s in sorted(self.sensors.items()):
            notes = [t for t, until in s.notes if now <= until]
            out.append(sensor_status(self.name(sensor), f'{self.hardware_id}/{sensor}',
                                     self.bearing,
                                     now - s.last_rx, self.stale_timeout_s, s.since, s.last, notes,
                                     s.restarted))
            s.since = []
        out.append(speed)
        return out

    def last_estimate(self) -> Optional[EstimateState]:
        return next((s.last.estimate for _, s in sorted(self.sensors.items())
                     if s.last is not None and s.last.estimate is not None), None)
