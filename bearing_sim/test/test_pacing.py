"""bearing_sim.pacing: the real-time step, the second /clock owner, the fast /clock (no ROS)."""
import math

import pytest

from bearing_common.errors import ParameterError
from bearing_sim.pacing import (
    CLOCK_DISCOVERY_S,
    FINAL_CLOCK_PERIOD_S,
    UNKNOWN_NODE_NAME,
    ClockOwnerCheck,
    FastClock,
    real_time_step,
)
from bearing_sim.rig.speed_track import ShaftSpeedTrack
from bearing_sim.rig.stream import BlockSchedule

NS = 1_000_000_000


def _schedule(timeout_s=0.5):
    s = BlockSchedule(0.1, 0.0, {'uniaxial': 1000.0}, {'uniaxial': 100}, timeout_s=timeout_s)
    s.start(0)
    return s


def test_real_time_step_waits_for_the_block_end_then_computes_a_covered_block():
    sched, track = _schedule(), ShaftSpeedTrack()
    track.add(0.0, 10.0, 25.0)
    track.add(0.2, 10.0, 25.0)
    # not due before 0.1 s
    assert real_time_step(sched, track, int(0.05 * NS), 0.0) == (False, None)
    assert real_time_step(sched, track, int(0.1 * NS), 0.0) == (True, None)


def test_real_time_step_holds_the_speed_once_states_are_stale_and_warns_once():
    sched, track = _schedule(timeout_s=0.5), ShaftSpeedTrack()
    track.add(0.0, 10.0, 25.0)
    track.add(0.05, 12.0, 30.0)
    # the block ends at 0.1 s, states cover only 0.05 s: wait while the last state is fresh
    assert real_time_step(sched, track, int(0.2 * NS), 0.1) == (False, None)
    # stale (older than the timeout, and the block overdue by more than it): hold and compute
    compute, warning = real_time_step(sched, track, int(0.7 * NS), 0.6)
    assert compute and 'holding 12.000 rad/s' in warning and 'block needs 0.100 s' in warning
    assert track.covers(0.0, 0.1) and sched.holding
    sched.advance()
    # still holding: no new warning
    compute, warning = real_time_step(sched, track, int(0.7 * NS), math.inf)
    assert compute and warning is None


def test_no_other_clock_publisher_passes():
    c = ClockOwnerCheck(('/rig1/', 'simulation'))
    assert c.look([], 0.0) == 0.0
    assert c.look([('/rig1', 'simulation')], 0.0) == 0.0          # its own publisher


def test_a_named_second_owner_is_refused_at_once_naming_it():
    c = ClockOwnerCheck(('/', 'simulation'))
    with pytest.raises(
            ParameterError,
            match=r'another node publishes /clock on this domain \(/player\); only one'):
        c.look([('/', 'simulation'), ('/', 'player')], 0.0)
    # a second node of the same name
    with pytest.raises(ParameterError, match=r'\(/simulation\)'):
        ClockOwnerCheck(('/', 'simulation')).look([('/', 'simulation'), ('/', 'simulation')], 0.0)


def test_an_unnamed_publisher_is_waited_for_then_refused():
    c = ClockOwnerCheck(('/', 'simulation'))
    unnamed = [('/', UNKNOWN_NODE_NAME)]
    assert c.look(unnamed, 10.0) == 10.0 + CLOCK_DISCOVERY_S
    assert c.look(unnamed, 10.5) == 10.0 + CLOCK_DISCOVERY_S
    with pytest.raises(ParameterError, match='a node discovery has not named yet'):
        c.look(unnamed, 10.0 + CLOCK_DISCOVERY_S)


def test_watch_looks_until_the_deadline_and_sleeps_between_looks():
    t = [0.0]
    looks = []

    def publishers():
        looks.append(t[0])
        return []

    def sleep(dt):
        t[0] += dt
    ClockOwnerCheck(('/', 'simulation')).watch(publishers, 0.3, now=lambda: t[0], sleep=sleep,
                                               period_s=0.1)
    assert looks == pytest.approx([0.0, 0.1, 0.2, 0.3])
    t[0] = 0.0
    with pytest.raises(ParameterError):
        ClockOwnerCheck(('/', 'simulation')).watch(
            lambda: [('/', 'player')] if t[0] >= 0.2 else [], 1.0, now=lambda: t[0], sleep=sleep,
            period_s=0.1)


def test_fast_clock_starts_at_zero_with_its_consumers_and_only_moves_forward():
    c = FastClock(now=0.0)
    assert c.tick(0.1, False, lambda: False, 0.5) == (None, False)
    assert c.tick(0.2, False, lambda: True, 0.5) == (0, False) and c.started
    assert c.move_to(100) and c.clock_ns == 100
    assert not c.move_to(100) and not c.move_to(50) and c.clock_ns == 100


def test_fast_clock_is_re_sent_when_idle_and_warns_when_states_do_not_come():
    c = FastClock(now=0.0)
    c.tick(0.0, False, lambda: True, 0.5)
    c.move_to(7)
    c.progressed(1.0)
    assert c.tick(1.04, False, lambda: True, 0.5) == (None, False)     # moved 40 ms ago
    assert c.tick(1.06, False, lambda: True, 0.5) == (7, False)        # re-sent
    assert c.tick(2.01, False, lambda: True, 0.5) == (7, True)         # idle > max(timeout, 1 s)


def test_fast_clock_re_sends_the_final_time_once_per_period_after_the_end():
    c = FastClock(now=0.0)
    c.tick(0.0, False, lambda: True, 0.5)
    c.move_to(42)
    c.progressed(5.0)
    assert c.tick(5.0 + FINAL_CLOCK_PERIOD_S / 2, True, lambda: True, 0.5) == (None, False)
    assert c.tick(5.0 + FINAL_CLOCK_PERIOD_S, True, lambda: True, 0.5) == (42, False)
    assert c.tick(5.0 + 1.5 * FINAL_CLOCK_PERIOD_S, True, lambda: True, 0.5) == (None, False)
