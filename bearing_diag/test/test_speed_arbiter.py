"""bearing_diag.speed_arbiter: the speed source of each window, and the wait for the speed."""
import math

import numpy as np
import pytest

from bearing_diag.speed_arbiter import (
    EstimateState,
    PendingBlocks,
    SpeedArbiter,
    node_estimator,
    tracker_estimator,
)


class FakeEstimator:
    """Says ``locked`` at 25 Hz; counts its calls."""

    def __init__(self, locked):
        self.locked, self.calls, self.resets = locked, 0, 0

    def update(self, x, fs):
        self.calls += 1
        return EstimateState(25.0, self.locked, self.locked, 2.0, self.calls)

    def reset(self):
        self.resets += 1


def arbiter(rpm=0.0, locked=True, shaft_state=None, tachometer=None, now=100.0):
    """An arbiter with knots of a 10 Hz shaft over ``shaft_state``/``tachometer`` = (t0, t1)
    [s]."""
    a = SpeedArbiter(rpm, lambda sensor: FakeEstimator(locked), stale_timeout_s=2.0)
    if shaft_state is not None:
        for t in np.arange(shaft_state[0], shaft_state[1] + 1e-9, 0.005):
            a.add_angle(float(t), 2 * math.pi * 10.0 * t, now)
    if tachometer is not None:
        t0, t1 = tachometer
        a.add_pulses(t0, np.arange(0.0, t1 - t0 + 1e-9, 0.1), int(round(t0 * 10)), 1, now)
    return a


X = np.zeros((1, 1024))

# (case, arbiter kwargs, expected source, expected shaft_hz (None: from the angle knots), knots?)
CASES = [
    ('nothing given: the estimate', dict(), 'estimate', 25.0, False),
    ('estimate not locked: no speed', dict(locked=False), 'estimate_unstable', 0.0, False),
    ('parameter', dict(rpm=1800.0), 'parameter', 30.0, False),
    ('shaft_state covers: it wins over the parameter', dict(rpm=1800.0, shaft_state=(0, 3)),
     'shaft_state', None, True),
    ('tachometer covers', dict(tachometer=(0, 3)), 'tachometer', None, True),
    ('both cover: shaft_state first', dict(shaft_state=(0, 3), tachometer=(0, 3)), 'shaft_state',
     None, True),
    ('shaft_state covers not, tachometer does', dict(shaft_state=(5, 8), tachometer=(0, 3)),
     'tachometer', None, True),
    ('a topic came but covers not: stale, no fallback to the parameter',
     dict(rpm=1800.0, shaft_state=(5, 8)), 'stale', 0.0, False),
]


@pytest.mark.parametrize('case, kw, source, hz, knots', CASES, ids=[c[0] for c in CASES])
def test_source_of_a_window(case, kw, source, hz, knots):
    a = arbiter(**kw)
    s = a.speed('s', 1.0, 2.0, X, 1024.0)
    assert s.source == source
    assert (s.angle_knots is not None) == knots
    if hz is not None:
        assert s.shaft_hz == pytest.approx(hz)
    else:                                  # the window [1, 2] s is covered by the knots
        t, ang = s.angle_knots
        assert t[0] <= 1.0 and t[-1] >= 2.0
        assert np.all(np.diff(ang) > 0)


def test_the_parameter_is_reported_as_overridden_only_once_a_topic_arrives():
    a = arbiter(rpm=1800.0)
    assert not a.overridden() and 'shaft_speed_rpm = 1800' in a.configured()
    assert 'override' in a.configured()
    a.add_angle(0.0, 0.0, 1.0)
    assert a.overridden() and a.topic_seen() == 'shaft_state'
    assert not arbiter(rpm=0.0, shaft_state=(0, 1)).overridden()


def test_the_decisions_are_carried_one_per_window_in_order():
    a = arbiter(shaft_state=(0, 1.5))
    f, decided = a.callback('s')
    f(0.0, 1.0, X, 1024.0)
    f(5.0, 6.0, X, 1024.0)
    assert [d.source for d in decided] == ['shaft_state', 'stale']


def test_an_estimator_per_sensor_made_once_and_reset_on_restart():
    made = []

    def make(sensor):
        made.append(sensor)
        return FakeEstimator(True)
    a = SpeedArbiter(0.0, make, 2.0)
    for _ in range(3):
        a.speed('a', 0, 1, X, 1024.0)
    a.speed('b', 0, 1, X, 1024.0)
    assert made == ['a', 'b'] and a.estimators['a'].calls == 3
    a.reset('a')
    assert a.estimators['a'].resets == 1 and 'a' not in a.estimates and 'b' in a.estimates


# (case, knots up to [s], received at, now, block end [s], covered)
COVER = [
    ('no speed topic: nothing to wait for', None, None, 10.0, 5.0, True),
    ('live topic behind the block end by more than 0.5 s: wait', 3.0, 10.0, 10.5, 5.0, False),
    ('live topic within the 0.5 s extrapolation', 4.6, 10.0, 10.5, 5.0, True),
    ('topic silent longer than stale_timeout: do not wait', 3.0, 10.0, 12.5, 5.0, True),
]


@pytest.mark.parametrize('case, upto, rx, now, t_end, covered', COVER, ids=[c[0] for c in COVER])
def test_covers(case, upto, rx, now, t_end, covered):
    a = SpeedArbiter(0.0, lambda s: FakeEstimator(True), stale_timeout_s=2.0)
    if upto is not None:
        for t in np.arange(0.0, upto + 1e-9, 0.1):
            a.add_angle(float(t), float(t), rx)
    assert a.covers(t_end, now) is covered


def test_pending_blocks_wait_for_the_speed_then_go_in_order():
    a = SpeedArbiter(0.0, lambda s: FakeEstimator(True), stale_timeout_s=2.0)
    for t in np.arange(0.0, 1.0 + 1e-9, 0.1):
        a.add_angle(float(t), float(t), 0.0)
    q = PendingBlocks(a, max_pending=3)
    q.add('s', 'b1', 1.0, 0.0)        # covered by the knots up to 1.0 s
    q.add('s', 'b2', 2.0, 0.0)        # beyond 1.0 + 0.5 s: waits
    q.add('s', 'b3', 2.1, 0.1)
    assert q.pop_ready('s', 0.2) == ['b1']
    assert q.pop_ready('s', 0.3) == []
    a.add_angle(1.7, 1.7, 0.4)        # the speed catches up with b2 and b3
    assert q.pop_ready('s', 0.4) == ['b2', 'b3']
    # waiting longer than stale_timeout_s releases a block (its windows then get 'stale')
    q.add('s', 'b4', 9.0, 1.0)
    a.add_angle(1.75, 1.75, 2.8)      # the topic stays live, but does not reach 9 s
    assert q.pop_ready('s', 2.9) == []
    assert q.pop_ready('s', 3.1) == ['b4']
    # more than max_pending blocks waiting: the oldest go
    a.add_angle(1.8, 1.8, 3.1)
    for k in range(5):
        q.add('s', f'c{k}', 9.0, 3.1)
    assert q.pop_ready('s', 3.2) == ['c0', 'c1']
    assert q.sensors() == ['s']


def test_node_estimator_locks_on_a_shaft_series():
    # a shaft series (5 harmonics, 1/h) in noise: the node's tacho-less tracker locks on it
    fs, shaft, n = 12000.0, 23.7, 16384
    rng = np.random.default_rng(0)
    est = node_estimator(1.0, 40.0, {'BPFO': 3.585, 'BPFI': 5.415, 'BSF': 2.357, 'FTF': 0.398})
    states = []
    for k in range(4):
        t = (np.arange(n) + k * n) / fs
        x = (sum(0.5 / h * np.cos(2 * np.pi * h * shaft * t + h) for h in range(1, 6))
             + rng.normal(0, 0.2, n))
        states.append(est.update(x[None], fs))
    assert all(s.locked and s.confident for s in states[1:])
    # 0.5 %: the accuracy goal for the tacho-less speed (bin 0.73 Hz, refined on the harmonics)
    assert states[-1].shaft_hz == pytest.approx(shaft, rel=0.005)
    est.reset()
    assert est.update(x[None], fs).windows == 1


def test_node_estimator_is_not_locked_on_noise():
    rng = np.random.default_rng(3)
    est = node_estimator(1.0, 40.0, {'BPFO': 3.585, 'BPFI': 5.415, 'BSF': 2.357, 'FTF': 0.398})
    states = [est.update(rng.normal(size=(1, 16384)), 12000.0) for _ in range(6)]
    assert not any(s.confident for s in states)


def test_tracker_adapter():
    class Result:
        shaft_hz, locked, margin, windows_used = 29.9, False, 1.1, 4

        def describe(self):
            return '1794.0 rpm (1.90), 358.8 rpm (1.71)'

    class Tracker:
        resets = 0

        def update(self, x, fs):
            return Result()

        def reset(self):
            self.resets += 1
    tr = Tracker()
    e = tracker_estimator(tr)
    s = e.update(X, 1024.0)
    assert (s.shaft_hz, s.locked, s.confident, s.margin, s.windows) == (29.9, False, False, 1.1, 4)
    assert '358.8 rpm' in s.candidates
    e.reset()
    assert tr.resets == 1
    a = SpeedArbiter(0.0, lambda sensor: tracker_estimator(Tracker()), 2.0)
    assert a.speed('s', 0, 1, X, 1024.0).source == 'estimate_unstable'
