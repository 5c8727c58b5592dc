"""How the simulation paces its stream, without ROS: in real time, or owning a fast /clock.

The node feeds these with what its clocks, its speed input and the graph say; the block
timing itself is :class:`~bearing_sim.rig.stream.BlockSchedule`'s (docs/rig.md).

* :func:`real_time_step` -- real time: whether block ``k`` is computed now, holding the last
  speed over it when shaft states stopped coming (with the warning to log);

In ``fast_clock`` mode the simulation owns ``/clock`` and runs as fast as the model computes:

* :class:`ClockOwnerCheck` -- another node that publishes ``/clock`` on the domain is refused
  (only one node per ROS domain may own ``/clock``), naming it once discovery has named it;
* :class:`FastClock` -- ``/clock`` starts at 0 once the consumers are there, moves block by
  block, is re-sent when nothing moved for a while (a lost message must not stall the rig)
  and, after the stream's end, once per :data:`FINAL_CLOCK_PERIOD_S` (``/clock`` is
  volatile: a subscriber that matches late must still learn where the clock stopped).

Times are steady-clock seconds (``time.monotonic()``), clock values integer nanoseconds.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable, Optional, Tuple

from bearing_common.errors import ParameterError

from .rig.speed_track import ShaftSpeedTrack
from .rig.stream import COMPUTE, HOLD, BlockSchedule

__all__ = ['CLOCK_DISCOVERY_S', 'FINAL_CLOCK_PERIOD_S', 'RESEND_IDLE_S', 'UNKNOWN_NODE_NAME',
           'real_time_step', 'ClockOwnerCheck', 'FastClock']

#: How long a fast_clock node lets discovery run before it creates its own /clock publisher,
#: and how long it waits for discovery to name another publisher of /clock [s].
CLOCK_DISCOVERY_S = 1.0
#: After the stream's end, how often the final time is re-sent on /clock [s].
FINAL_CLOCK_PERIOD_S = 1.0
#: The clock is re-sent when it has not moved for this long [s].
RESEND_IDLE_S = 0.05
#: The node name discovery reports for an endpoint whose node it has not named yet.
UNKNOWN_NODE_NAME = '_NODE_NAME_UNKNOWN_'


def real_time_step(sched: BlockSchedule, track: ShaftSpeedTrack, now_ns: int,
                   state_age_s: float) -> Tuple[bool, Optional[str]]:
    """Real-time pacing of block ``sched.k`` at node-clock time ``now_ns`` [ns].

    Parameters
    ----------
    state_age_s : float
        Steady time since the last shaft state [s] (inf: none yet).

    Returns
    -------
    (compute, warning)
        Whether to compute the block now; a warning text when the speed starts being held
        over it (shaft states stale), else None. Holding extends ``track`` over the block.
    """
    k = sched.k
    a, b = sched.window(k)
    action = sched.real_time_action(now_ns, track.covers(a, b), state_age_s)
    if action != HOLD:
        return action == COMPUTE, None
    warning = None if sched.holding else (
        f'shaft_state stale: last state at stream time {track.last_time_s:.3f} s, block needs '
        f'{b:.3f} s; holding {float(track.speed[-1]):.3f} rad/s until states come again. Check '
        'that speed_profile is running')
    track.hold_until(b)
    sched.held()
    return True, warning


class ClockOwnerCheck:
    """Refuses a second owner of /clock.

    Parameters
    ----------
    me : (str, str)
        This node's namespace and name.
    discovery_s : float
        How long an unnamed publisher is waited for before it is refused unnamed [s].
    """

    def __init__(self, me: Tuple[str, str], discovery_s: float = CLOCK_DISCOVERY_S):
        self.me = (me[0].rstrip('/'), me[1])
        self.discovery_s = discovery_s
        self.seen: Optional[float] = None      # when another publisher was first reported [s]

    def look(self, publishers: Iterable[Tuple[str, str]], now: float) -> float:
        """One look at the (namespace, node name) of every publisher of /clock at time ``now`` [s].

        Returns
        -------
        float
            0 when no other node publishes /clock; else the time [s] until which an unnamed
            publisher is waited for, so that the refusal can name it.

        Raises
        ------
        ParameterError
            When another node publishes /clock (this node's second publisher counts too).
        """
        pubs = [(ns.rstrip('/'), name) for ns, name in publishers]
        mine = [p for p in pubs if p == self.me]
        others = [p for p in pubs if p != self.me] + mine[1:]
        if not others:
            return 0.0
        if self.seen is None:
            self.seen = now
        named = all(name != UNKNOWN_NODE_NAME for _, name in others)
        if named or now - self.seen >= self.discovery_s:
            names = ', '.join(sorted({f'{ns}/{name}' if named
                                      else 'a node discovery has not named yet'
                                      for ns, name in others}))
            raise ParameterError('parameter fast_clock: another node publishes /clock on this '
                                 f'domain ({names}); only one node per ROS domain may own '
                                 '/clock. Stop it, run this rig in real time '
                                 '(fast_clock:=false), or use another ROS_DOMAIN_ID')
        return self.seen + self.discovery_s

    def watch(self, publishers: Callable[[], Iterable[Tuple[str, str]]], deadline: float,
              now: Callable[[], float] = time.monotonic,
              sleep: Callable[[float], None] = time.sleep, period_s: float = 0.05) -> None:
        """At start-up (before the node spins): :meth:`look` once per ``period_s`` until
        ``deadline`` [s] (and, while an unnamed publisher is waited for, until its naming
        time). After that the node looks once per keep-alive tick until its first block is out,
        so a publisher that discovery reports late is still refused.

        Raises
        ------
        ParameterError
            From :meth:`look`.
        """
        while True:
            until = self.look(publishers(), now())
            if now() >= max(deadline, until):
                return
            sleep(period_s)


class FastClock:
    """When the fast mode's /clock moves (see module doc).

    Parameters
    ----------
    now : float
        Steady time of creation [s].
    """

    def __init__(self, now: float):
        self.clock_ns = 0
        self.started = False
        self.last_progress = now

    def move_to(self, t_ns: int) -> bool:
        """Whether /clock is to be published at ``t_ns`` (it only moves forward); records it."""
        if t_ns <= self.clock_ns:
            return False
        self.clock_ns = int(t_ns)
        return True

    def progressed(self, now: float) -> None:
        """A block was computed at ``now`` [s]."""
        self.last_progress = now

    def tick(self, now: float, done: bool, consumers_ready: Callable[[], bool],
             state_timeout_s: float) -> Tuple[Optional[int], bool]:
        """The keep-alive tick at ``now`` [s].

        Parameters
        ----------
        done : bool
            The stream reached its ``duration_s``.
        consumers_ready : callable
            Asked (only before the start) whether the stream's consumers are there.
        state_timeout_s : float
            The shaft_state timeout [s]: idle longer than this (at least 1 s) is worth a warning.

        Returns
        -------
        (clock_ns or None, warn)
            The /clock value to publish now (None: nothing), and whether to warn that shaft
            states do not come.
        """
        if done:
            if now - self.last_progress >= FINAL_CLOCK_PERIOD_S:
                self.last_progress = now
                return self.clock_ns, False
            return None, False
        if not self.started:
            if not consumers_ready():
                return None, False
            self.started = True
            self.last_progress = now
            self.clock_ns = 0
            return 0, False
        idle_s = now - self.last_progress
        return (self.clock_ns if idle_s > RESEND_IDLE_S else None), idle_s > max(state_timeout_s,
                                                                                 1.0)
