"""Whether the simulation's stream keeps up, without ROS: its ``stream timing`` status.

The node reports every block it computed to :class:`StreamTiming` (the wall and CPU time the
block took, how late it left) and publishes :meth:`StreamTiming.status` on ``/diagnostics``
as ``<node>: stream timing`` (hardware_id ``<rig>/daq``), in every report from the node's
start to its end (a fixed set of names, docs/diagnostics.md). In real time:

* **WARN, cannot keep up** -- computing a block takes more than :data:`WARN_RATIO` of its
  period (the median wall time of the last :data:`RECENT_BLOCKS` blocks): no margin left for
  the other processes of the rig. Decided within the first seconds of the stream (after
  :data:`CHECK_BLOCKS` blocks or :data:`CHECK_S` of wall time, whichever comes first), with
  one log warning naming the measured ratio and the remedies; re-judged on every block.
* **WARN, blocks late** -- more than :data:`LATE_WARN_SHARE` of a :data:`LATE_WINDOW_S`
  window's blocks (6 of 600 with 0.1 s blocks) left more than one block period after their
  end within the last :data:`LATE_WINDOW_S`. One stall of the process (another process's
  burst on a loaded machine: 300 ms measured, 3 late blocks) is counted in the values and
  logged, not shown as WARN; a stream that keeps missing, or a stall of most of a second, is.
* **OK** otherwise, with the measured ratio.

WARN, not ERROR: a late block still comes, whole and with its index, so the stream and the
verdicts on it hold; ``fleet_monitor`` takes a rig's level as the worst of its items, and
ERROR there means a bearing fault or something that stopped (docs/fleet.md). In ``fast_clock``
mode there is no deadline: the status is OK and says how fast the stream runs.

The wall time of a block is what decides (it is what the deadline sees); its CPU time is given
beside it, so a slow CPU (CPU close to wall) tells apart from a CPU busy with other processes
(wall well over CPU). Times are steady-clock seconds (``time.monotonic()``).
"""

from __future__ import annotations

# statistics.median, not numpy's: on the 50 recent blocks (a deque) numpy's costs ~60 us per
# call in its array conversion, this one ~2 us, the same value (the middle one, or the mean of
# the two middle ones)
import statistics
from collections import deque
from typing import Optional, Tuple

from bearing_common.status import OK, WARN, Status, rig_id

__all__ = ['WARN_RATIO', 'CHECK_BLOCKS', 'CHECK_S', 'RECENT_BLOCKS', 'LATE_WINDOW_S',
           'LATE_WARN_SHARE', 'ITEM', 'REMEDIES', 'StreamTiming', 'status_names', 'late_text']

#: A block whose computation takes more than this share of its period leaves no margin.
WARN_RATIO = 0.7
#: The start-up check is made after this many blocks ...
CHECK_BLOCKS = 10
#: ... or this long [s] after the first block's computation started, whichever comes first.
CHECK_S = 2.0
#: The compute ratio is the median over this many of the latest blocks.
RECENT_BLOCKS = 50
#: Late blocks are counted over this much wall time [s] ...
LATE_WINDOW_S = 60.0
#: ... and more than this share of the window's blocks make the status WARN (10x the fleet's
#: goal of 0.1 % late).
LATE_WARN_SHARE = 0.01
#: The status' item name (after ``<node>: ``).
ITEM = 'stream timing'
#: What to do when the stream cannot keep up.
REMEDIES = ('model_mode:=reduced (several times cheaper), fast_clock:=true with '
            'use_sim_time:=true consumers (no deadline), or fewer rigs per machine')


def status_names(node_name: str, namespace: str) -> Tuple[str, str]:
    """The status' name and hardware_id for the node ``node_name`` (fully qualified) in
    ``namespace``: ``('/rig1/simulation: stream timing', 'rig1/daq')``."""
    return f'{node_name}: {ITEM}', f'{rig_id(namespace)}/daq'


def late_text(k: int, late_s: float, compute_s: float, late_blocks: int) -> str:
    """The log warning for block ``k``, published ``late_s`` [s] after its end (more than a
    block period) when computing it took ``compute_s`` [s]; ``late_blocks`` so far."""
    return (f'block {k} published {late_s * 1e3:.0f} ms after its end (computing it took '
            f'{compute_s * 1e3:.0f} ms; the rest was waiting for the CPU or for shaft_state); '
            f'{late_blocks} late so far')


class StreamTiming:
    """The timing of one stream (see module doc).

    Parameters
    ----------
    block_s : float
        Block period [s].
    real_time : bool
        False in ``fast_clock`` mode (no deadline).
    """

    def __init__(self, block_s: float, real_time: bool = True):
        self.block_s = float(block_s)
        self.real_time = bool(real_time)
        self.wall = deque(maxlen=RECENT_BLOCKS)     # [s] per block
        self.cpu = deque(maxlen=RECENT_BLOCKS)
        self.late_times = deque()                   # (now, late_s) of the late
                                                    # blocks in the window
        self.blocks = 0
        self.late = 0
        self.t_first: Optional[float] = None        # when the first block's computation started
        self.t_last: Optional[float] = None         # when the latest block was done
        self.checked = False
        self.over = False                           # the ratio was over
                                                    # WARN_RATIO at the last block

    def ratio(self) -> float:
        """Median wall time of the latest blocks / block period (nan before the first block)."""
        return float(statistics.median(self.wall)) / self.block_s if self.wall else float('nan')

    def stream_rate(self) -> float:
        """Stream seconds per wall second from the first block's start to the latest block
        (nan before the first block). In /clock mode not 1 / :meth:`ratio`: a block's model
        and the chain of the block before run at once (bearing_sim.overlap)."""
        if self.t_first is None or self.t_last <= self.t_first:
            return float('nan')
        return self.blocks * self.block_s / (self.t_last - self.t_first)

    def cpu_ratio(self) -> float:
        """The same with the blocks' CPU time (the node's own work)."""
        return float(statistics.median(self.cpu)) / self.block_s if self.cpu else float('nan')

    def block(self, wall_s: float, cpu_s: float, late_s: float, now: float) -> Optional[str]:
        """Block computed: it took ``wall_s`` [s] (``cpu_s`` of CPU) and left ``late_s`` [s]
        after its end, at ``now`` [s].

        Returns
        -------
        str or None
            A warning for the log when the stream, in real time, starts not keeping up: at the
            start-up check, and again each time the ratio goes over :data:`WARN_RATIO` after it
            was under.
        """
        if self.t_first is None:
            self.t_first = now - wall_s
        self.t_last = now
        self.blocks += 1
        self.wall.append(float(wall_s))
        self.cpu.append(float(cpu_s))
        if late_s > self.block_s:
            self.late += 1
            self.late_times.append((now, float(late_s)))
        self._expire(now)
        if not self.checked:
            if self.blocks < CHECK_BLOCKS and now - self.t_first < CHECK_S:
                return None
            self.checked = True
        was, self.over = self.over, self.ratio() > WARN_RATIO
        if not self.real_time or not self.over or was:
            return None
        return (f'cannot keep up in real time: computing a {self.block_s:g} s block takes '
                f'{self.ratio() * 100:.0f} % of its period ({self._times_text()}; more than '
                f'{WARN_RATIO * 100:.0f} % leaves no margin, and blocks will be late). Remedies: '
                f'{REMEDIES}')

    def _expire(self, now: float) -> None:
        while self.late_times and now - self.late_times[0][0] > LATE_WINDOW_S:
            self.late_times.popleft()

    def _times_text(self) -> str:
        wall, cpu = statistics.median(self.wall), statistics.median(self.cpu)
        return (f'median of the last {len(self.wall)} blocks: {wall * 1e3:.1f} ms wall, '
                f'{cpu * 1e3:.1f} ms CPU')

    def status(self, name: str, hardware_id: str, now: float, started: bool = True) -> Status:
        """The ``stream timing`` status at ``now`` [s].

        Parameters
        ----------
        name, hardware_id : str
            The status' name (``/rig1/simulation: stream timing``) and hardware_id.
        started : bool
            Whether the stream started (before: OK, "not streaming yet").
        """
        self._expire(now)
        vals = [('mode', 'real time' if self.real_time else 'fast /clock'),
                ('block_period_s', f'{self.block_s:g}'),
                ('warn_ratio', f'{WARN_RATIO:g}'), ('blocks', str(self.blocks)),
                ('late_blocks', str(self.late)),
                (f'late_blocks_last_{LATE_WINDOW_S:g}s', str(len(self.late_times)))]
        if self.wall:
            vals += [('compute_ratio', f'{self.ratio():.3f}'),
                     ('compute_cpu_ratio', f'{self.cpu_ratio():.3f}'),
                     ('compute_wall_ms_median', f'{statistics.median(self.wall) * 1e3:.2f}'),
                     ('compute_wall_ms_max', f'{max(self.wall) * 1e3:.2f}'),
                     ('compute_cpu_ms_median', f'{statistics.median(self.cpu) * 1e3:.2f}')]
        if self.late_times:
            worst_ms = max(x for _, x in self.late_times) * 1e3
            vals.append((f'worst_lateness_last_{LATE_WINDOW_S:g}s_ms', f'{worst_ms:.0f}'))
        level, message = OK, ''
        if not started and not self.blocks:
            message = 'not streaming yet'
        elif not self.real_time:
            r, rate = self.ratio(), self.stream_rate()
            message = (f'fast /clock mode (no deadline): {rate:.1f}x real time; a block\'s '
                       f'compute takes {r * 100:.0f} % of its period'
                       if r > 0 and rate > 0 else 'fast /clock mode (no deadline)')
        elif not self.checked:
            message = f'measuring the compute per block ({self.blocks} of {CHECK_BLOCKS} blocks)'
        elif self.over:
            level = WARN
            message = (f'cannot keep up: a block takes {self.ratio() * 100:.0f} % of its period '
                       f'(> {WARN_RATIO * 100:.0f} %; {self._times_text()}); {REMEDIES}')
        elif len(self.late_times) > round(LATE_WARN_SHARE * LATE_WINDOW_S / self.block_s, 6):
            level = WARN
            message = (f'{len(self.late_times)} blocks late in the last {LATE_WINDOW_S:g} s '
                       f'(worst {max(x for _, x in self.late_times) * 1e3:.0f} ms after its end) '
                       f'while a block takes {self.ratio() * 100:.0f} % of its period: the '
                       'process waited for the CPU (other processes) or for shaft_state; '
                       f'{REMEDIES}')
        else:
            message = f'keeping up: a block takes {self.ratio() * 100:.0f} % of its period'
        return Status(level, name, message, hardware_id, tuple(vals))
