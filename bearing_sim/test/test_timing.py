"""The stream timing status (bearing_sim.timing) by table: when it warns, what it says."""
import pytest

from bearing_common.status import OK, WARN
from bearing_sim.timing import (
    CHECK_BLOCKS,
    CHECK_S,
    LATE_WINDOW_S,
    REMEDIES,
    WARN_RATIO,
    StreamTiming,
    late_text,
    status_names,
)

NAME, HW = '/rig1/simulation: stream timing', 'rig1/daq'
T = 0.1


def run(timing, walls, t0=100.0, late=None, cpu=None):
    """Feed blocks that take ``walls`` [s] each (back to back from ``t0``); the warnings
    returned."""
    now, out = t0, []
    for i, w in enumerate(walls):
        now += max(w, T)
        out.append(
            timing.block(w, w if cpu is None else cpu, 0.0 if late is None else late[i], now))
    return now, out


def values(st):
    return dict(st.values)


def test_before_the_stream_and_while_measuring_it_is_ok():
    t = StreamTiming(T)
    st = t.status(NAME, HW, 0.0, started=False)
    assert (st.level, st.message, st.name, st.hardware_id) == (OK, 'not streaming yet', NAME, HW)
    now, warns = run(t, [0.09] * (CHECK_BLOCKS - 1))
    assert warns == [None] * (CHECK_BLOCKS - 1)              # 90 % but not decided yet
    st = t.status(NAME, HW, now)
    assert (st.level == OK
            and st.message == f'measuring the compute per block ({CHECK_BLOCKS - 1} of 10 blocks)')


def test_a_cheap_stream_is_ok_with_its_ratio():
    t = StreamTiming(T)
    now, warns = run(t, [0.005] * 30)
    assert warns == [None] * 30
    st = t.status(NAME, HW, now)
    assert st.level == OK and st.message == 'keeping up: a block takes 5 % of its period'
    assert values(st)['compute_ratio'] == '0.050' and values(st)['late_blocks'] == '0'


def test_an_expensive_stream_warns_once_at_the_check_naming_ratio_and_remedies():
    t = StreamTiming(T)
    now, warns = run(t, [0.08] * 30)
    # once, at the 10th block
    assert [i for i, w in enumerate(warns) if w] == [CHECK_BLOCKS - 1]
    w = warns[CHECK_BLOCKS - 1]
    assert 'takes 80 % of its period' in w and 'more than 70 %' in w and REMEDIES in w
    assert 'model_mode:=reduced' in w and 'fast_clock:=true' in w and 'fewer rigs per machine' in w
    st = t.status(NAME, HW, now)
    assert st.level == WARN and st.message.startswith('cannot keep up: a block takes 80 % of its '
                                                      'period (> 70 %')
    assert values(st)['compute_ratio'] == '0.800'


def test_a_block_slower_than_real_time_is_decided_by_time_not_by_count():
    """1.5 s per block: the check comes after CHECK_S [s] (2 blocks), not after 10 blocks."""
    t = StreamTiming(T)
    _, warns = run(t, [1.5, 1.5])
    assert warns[0] is None and warns[1] is not None and 'takes 1500 %' in warns[1]
    assert 1.5 * 2 >= CHECK_S


def test_the_check_uses_the_median_so_one_slow_block_does_not_warn():
    t = StreamTiming(T)
    now, warns = run(t, [0.3] + [0.01] * 20)
    assert not any(warns) and t.status(NAME, HW, now).level == OK
    assert values(t.status(NAME, HW, now))['compute_wall_ms_max'] == '300.00'


def test_it_warns_again_only_after_the_ratio_went_back_under():
    t = StreamTiming(T)
    _, w1 = run(t, [0.09] * 20)
    _, w2 = run(t, [0.09] * 20, t0=200.0)
    _, w3 = run(t, [0.01] * 60, t0=300.0)
    _, w4 = run(t, [0.09] * 60, t0=400.0)
    assert sum(map(bool, w1 + w2)) == 1 and not any(w3) and sum(map(bool, w4)) == 1


@pytest.mark.parametrize('lates, level', [
    ([0.15], OK),                                  # one stall: counted, not a WARN
    ([0.4, 0.3, 0.2], OK),                         # a 300 ms stall
    ([0.15] * 6, OK),                              # 1 % of a minute's 600 blocks
    ([0.15] * 6 + [0.25], WARN),                   # more than 1 %
])
def test_late_blocks_warn_from_more_than_one_percent_of_a_minute(lates, level):
    t = StreamTiming(T)
    now, _ = run(t, [0.01] * 20)
    for x in lates:
        now += T
        t.block(0.01, 0.01, x, now)
    st = t.status(NAME, HW, now)
    assert st.level == level and values(st)['late_blocks'] == str(len(lates))
    if level == WARN:
        assert st.message.startswith('7 blocks late in the last 60 s (worst 250 ms after its '
                                     'end) while a block takes 10 % of its period: the process '
                                     'waited for the CPU')
    # ... and the window moves on: OK again LATE_WINDOW_S later, the total kept
    st = t.status(NAME, HW, now + LATE_WINDOW_S + 0.1)
    assert st.level == OK and values(st)['late_blocks'] == str(len(lates))
    assert values(st)['late_blocks_last_60s'] == '0'


def test_a_block_exactly_one_period_late_is_not_late():
    t = StreamTiming(T)
    run(t, [0.01] * 5, late=[T] * 5)
    assert t.late == 0


def test_fast_clock_mode_has_no_deadline():
    t = StreamTiming(T, real_time=False)
    now, warns = run(t, [0.2] * 20)
    st = t.status(NAME, HW, now)
    assert not any(warns) and st.level == OK
    assert (st.message
            == "fast /clock mode (no deadline): 0.5x real time; a block's compute takes 200 % of "
               'its period')


def test_fast_clock_mode_quotes_the_stream_rate_not_the_compute_of_a_block():
    """Overlapped blocks (bearing_sim.overlap): each one's compute takes 0.05 s, but one is done
    every 0.04 s, so the stream runs at 0.1 / 0.04 = 2.5x real time, not 0.1 / 0.05 = 2x."""
    t = StreamTiming(T, real_time=False)
    now = 100.0
    for _ in range(25):
        now += 0.04
        t.block(0.05, 0.05, 0.0, now)
    # the first block started 0.05 s before it was done: 25 blocks in 0.05 + 24 x 0.04 s
    assert t.stream_rate() == pytest.approx(25 * T / (0.05 + 24 * 0.04), rel=1e-12)
    st = t.status(NAME, HW, now + 5.0)           # a status after the stream: the same rate
    assert st.message.startswith('fast /clock mode (no deadline): 2.5x real time; a block') \
        and '50 % of its period' in st.message, st.message


def test_warn_ratio_is_seventy_percent():
    assert WARN_RATIO == 0.7
    t = StreamTiming(T)
    now, warns = run(t, [0.069] * 20)
    assert not any(warns) and t.status(NAME, HW, now).level == OK


def test_the_status_is_named_after_the_node_under_the_rig():
    assert status_names('/rig1/simulation', '/rig1') == (NAME, HW)
    assert status_names('/simulation', '/') == ('/simulation: stream timing', 'rig/daq')


def test_the_late_block_warning_says_where_the_time_went():
    assert late_text(12, 0.3456, 0.0404, 3) == (
        'block 12 published 346 ms after its end (computing it took 40 ms; the rest was '
        'waiting for the CPU or for shaft_state); 3 late so far')
