"""bearing_diag.status: REP-107 levels and messages of the diagnostic node, as plain data."""
import pytest

from bearing_diag.speed_arbiter import EstimateState
from bearing_diag.status import (
    ERROR,
    OK,
    STALE,
    WARN,
    StatusBoard,
    WindowSummary,
    data_status,
    rig_id,
    sensor_status,
    speed_status,
    window_verdict,
)


def win(detected=(), evidence=(), source='shaft_state', shaft_hz=10.0, stamp=0.0, estimate=None):
    return WindowSummary(stamp, tuple(detected), tuple(evidence), (1000.0, 4000.0), shaft_hz,
                         25600.0, 32768,
                         'order' if source in ('shaft_state', 'tachometer') else 'frequency',
                         source, estimate)


UNLOCKED = EstimateState(5.97, False, False, 1.1, 3, '358.2 rpm (1.9), 1790.0 rpm (1.7)')

# (case, window, level, words in the message)
VERDICTS = [
    ('healthy', win(), OK, 'no bearing fault'),
    ('detected', win(detected=['BPFO@x (35.40 Hz, 30.1 dB)']), ERROR, 'bearing fault: BPFO@x'),
    ('evidence only', win(evidence=['BPFO']), WARN, 'not yet persistent: BPFO'),
    ('speed topic stopped covering', win(source='stale', shaft_hz=0.0), STALE,
     'fault search paused'),
    ('estimate not locked, with candidates',
     win(source='estimate_unstable', shaft_hz=0.0, estimate=UNLOCKED), WARN, 'speed uncertain'),
    ('shaft at standstill', win(shaft_hz=0.0), STALE, 'standstill'),
    ('parameter speed, healthy', win(source='parameter', shaft_hz=29.9), OK, 'no bearing fault'),
]


@pytest.mark.parametrize('case, w, level, words', VERDICTS, ids=[v[0] for v in VERDICTS])
def test_window_verdict(case, w, level, words):
    lv, msg = window_verdict(w)
    assert lv == level and words in msg


def test_uncertain_estimate_names_the_candidates():
    _, msg = window_verdict(win(source='estimate_unstable', shaft_hz=0.0, estimate=UNLOCKED))
    assert '358.2 rpm' in msg and '1790.0 rpm' in msg


def status(windows=(), last=None, age=0.1, notes=(), restarted=''):
    return sensor_status('/rig1/diagnostic: triaxial', 'rig1/triaxial', 'ER16K', age, 2.0,
                         list(windows), last, notes, restarted)


FAULT = win(detected=['BPFO@x (35.40 Hz, 30.1 dB)'], stamp=1.0)
# (case, kwargs of status(), level, words in the message)
SENSOR = [
    ('no window yet', dict(), OK, 'collecting the first window'),
    ('after a restart: collecting, naming why',
     dict(restarted='stream restarted at first_sample_index 0'), OK,
     'collecting the first window (stream restarted'),
    ('one fault window among healthy ones since the last status: ERROR',
     dict(windows=[win(), FAULT, win(stamp=2.0)], last=win(stamp=2.0)), ERROR,
     'worst of 3 windows'),
    ('fault in the last window', dict(windows=[win(), FAULT], last=FAULT), ERROR, 'bearing fault'),
    ('no new window: the last one holds', dict(last=FAULT), ERROR, 'bearing fault'),
    ('data stopped: STALE over the last verdict', dict(last=FAULT, age=2.5), STALE,
     'no data for 2.5 s'),
    ('data stopped: STALE over a healthy window since the last status',
     dict(windows=[win()], last=win(), age=2.5), STALE, 'no data for 2.5 s'),
    ('a fault found after the data stopped still shows once, with the data age',
     dict(windows=[FAULT], last=FAULT, age=2.5), ERROR,
     'bearing fault: BPFO@x (35.40 Hz, 30.1 dB); no data for 2.5 s'),
    ('a note raises OK to WARN', dict(last=win(), notes=['gap: 600 samples missing']), WARN,
     'gap'),
    ('a note leaves ERROR', dict(last=FAULT, notes=['gap: x']), ERROR, 'gap'),
    ('a note leaves STALE', dict(last=FAULT, age=3.0, notes=['gap: x']), STALE, 'gap'),
    ('a malformed block on a healthy bearing is WARN, never ERROR',
     dict(last=win(), notes=['malformed block: sample_rate_hz = 0.0']), WARN, 'sample_rate_hz'),
]


@pytest.mark.parametrize('case, kw, level, words', SENSOR, ids=[s[0] for s in SENSOR])
def test_sensor_status(case, kw, level, words):
    st = status(**kw)
    assert st.level == level and words in st.message, st.message
    assert st.name == '/rig1/diagnostic: triaxial' and st.hardware_id == 'rig1/triaxial'


def test_sensor_status_values_describe_the_window_shown():
    st = status(windows=[win(stamp=0.0), FAULT, win(stamp=2.0)], last=win(stamp=2.0))
    v = dict(st.values)
    assert v['window_start_s'] == '1.000' and v['windows_since_last_status'] == '3'
    assert (v['speed_source'] == 'shaft_state' and v['analysis_domain'] == 'order'
            and v['bearing'] == 'ER16K')
    est = dict(status(last=win(source='estimate', shaft_hz=29.9,
                                   estimate=EstimateState(29.9, True, True, 2.0, 5))).values)
    assert est['speed_estimate_rpm'] == '1794.0' and est['speed_source'] == 'estimate'


CONFIDENT = EstimateState(23.7, True, True, 2.5, 5, '1422.0 rpm')
# (case, topic, age, parameter rpm, estimate, level, source, words)
SPEED = [
    ('shaft_state live', 'shaft_state', 0.1, 0.0, None, OK, 'shaft_state', 'from shaft_state'),
    ('shaft_state live overrides the parameter, and says so', 'shaft_state', 0.1, 1797.0, None, OK,
     'shaft_state', 'overrides the parameter shaft_speed_rpm = 1797'),
    ('shaft_state stopped', 'shaft_state', 2.5, 0.0, None, STALE, 'shaft_state',
     'stopped 2.5 s ago'),
    ('tachometer', 'tachometer', 0.1, 0.0, None, OK, 'tachometer', 'from tachometer'),
    ('parameter', None, 0.0, 1797.0, None, OK, 'parameter', 'parameter shaft_speed_rpm = 1797'),
    ('confident estimate', None, 0.0, 0.0, CONFIDENT, OK, 'estimate',
     'estimated from the vibration: 1422.0 rpm'),
    ('doubtful estimate never OK', None, 0.0, 0.0, UNLOCKED, WARN, 'estimate', 'speed uncertain'),
    ('nothing yet', None, 0.0, 0.0, None, OK, 'none', 'no speed yet'),
]


@pytest.mark.parametrize('case, topic, age, rpm, est, level, source, words', SPEED,
                         ids=[s[0] for s in SPEED])
def test_speed_status(case, topic, age, rpm, est, level, source, words):
    st = speed_status('/rig1/diagnostic: shaft speed', 'rig1', topic, age, 2.0, rpm, est)
    assert st.level == level and words in st.message, st.message
    assert dict(st.values)['source'] == source


@pytest.mark.parametrize('ns, given, rid',
                         [('/rig1', '', 'rig1'), ('/plant/rig2', '', 'plant/rig2'),
                                            ('/', '', 'rig'), ('/rig1', 'gearbox_7', 'gearbox_7')])
def test_rig_id(ns, given, rid):
    assert rig_id(ns, given) == rid


TRI, UNI = '/rig1/accel/triaxial', '/rig1/accel/uniaxial'
# (case, receive times per topic, level, words in the message); now = 10 s, stale_timeout_s = 2 s
DATA = [
    ('nothing yet', {}, STALE, f'no accelerometer data received yet on {TRI}, {UNI}'),
    ('both topics deliver', {TRI: 9.9, UNI: 9.95}, OK, f'receiving {TRI}, {UNI}'),
    ('one topic only (a replay of one sensor): OK, the silent one named', {UNI: 9.9}, OK,
     f'receiving {UNI} (nothing yet on {TRI})'),
    ('both stopped: each named with how long ago', {TRI: 3.9, UNI: 4.0}, STALE,
     f'{TRI} stopped 6.1 s ago, {UNI} stopped 6.0 s ago'),
    ('one stopped, the other live', {TRI: 3.9, UNI: 9.9}, STALE,
     f'{TRI} stopped 6.1 s ago; receiving {UNI}'),
    ('just within the timeout', {TRI: 8.0, UNI: 8.0}, OK, f'receiving {TRI}, {UNI}'),
]


@pytest.mark.parametrize('case, rx, level, words', DATA, ids=[d[0] for d in DATA])
def test_data_status(case, rx, level, words):
    st = data_status('/rig1/diagnostic: data', 'rig1', [TRI, UNI], rx, 10.0, 2.0)
    assert st.level == level and st.message == words, st.message
    v = dict(st.values)
    assert v['topics'] == f'{TRI}, {UNI}'
    assert v[f'{TRI} age_s'] == (f'{10.0 - rx[TRI]:.2f}' if TRI in rx else 'none yet')


def test_every_name_stays_in_the_report_for_the_nodes_lifetime():
    """data and shaft speed from the first report on, a sensor from its first block on; none
    leaves when its data stops or comes back (an aggregator would keep its last copy as stale)."""
    b = StatusBoard('/rig1/diagnostic', 'rig1', 'ER16K', 2.0, [TRI, UNI])
    sp = speed_status(b.name('shaft speed'), b.hardware_id, None, 0.0, 2.0, 0.0, None)
    names = lambda t: [s.name for s in b.report(t, sp)]                   # noqa: E731
    assert names(0.0) == ['/rig1/diagnostic: data', '/rig1/diagnostic: shaft speed']
    b.topic_block(TRI, 1.0)
    b.block('triaxial', 1.0)
    full = ['/rig1/diagnostic: data', '/rig1/diagnostic: triaxial',
            '/rig1/diagnostic: shaft speed']
    levels = {}
    for t in (1.5, 2.0, 10.0):                        # receiving, then stopped for 9 s
        rep = b.report(t, sp)
        assert [s.name for s in rep] == full
        levels[t] = [s.level for s in rep]
    assert levels[1.5] == [OK, OK, OK] and levels[10.0] == [STALE, STALE, OK]
    b.topic_block(TRI, 11.0)                          # the stream comes back
    b.block('triaxial', 11.0)
    rep = b.report(11.5, sp)
    assert [s.name for s in rep] == full and [s.level for s in rep] == [OK, OK, OK]


def test_two_rigs_never_share_a_status_name_or_hardware_id():
    out = []
    for ns in ('/rig1', '/rig2'):
        b = StatusBoard(f'{ns}/diagnostic', rig_id(ns), 'ER16K', 2.0, ['accel/triaxial'])
        for s in ('triaxial', 'uniaxial'):
            b.block(s, 0.0)
            b.window(s, win())
        sp = speed_status(b.name('shaft speed'), b.hardware_id, None, 0.0, 2.0, 0.0, None)
        out += b.report(0.5, sp)
    names = [s.name for s in out]
    hw = [s.hardware_id for s in out]
    assert len(set(names)) == len(names) == 8 and len(set(hw)) == 8
    assert '/rig2/diagnostic: triaxial' in names and 'rig2/triaxial' in hw


def test_board_reports_the_worst_since_the_last_status_once_then_the_last():
    b = StatusBoard('/diagnostic', 'rig', 'ER16K', 2.0)
    sp = speed_status('/diagnostic: shaft speed', 'rig', None, 0.0, 2.0, 0.0, None)
    assert [s.name for s in b.report(0.0, sp)] == ['/diagnostic: data', '/diagnostic: shaft speed']
    assert b.report(0.0, sp)[0].level == STALE          # data: nothing received yet
    b.block('x', 0.0)
    for w in (win(), FAULT, win(stamp=2.0)):
        b.window('x', w)
    assert b.report(0.5, sp)[1].level == ERROR          # the one fault window shows
    assert b.report(1.0, sp)[1].level == OK             # then the last window's verdict
    b.note('x', 'gap: 10 samples missing', 1.0, hold_s=5.0)
    assert b.report(1.5, sp)[1].level == WARN
    assert b.report(6.5, sp)[1].level == STALE          # the note expired; no data for 6.5 s


def test_board_shows_a_fault_found_in_the_tail_as_error_once_then_stale():
    """The stream's tail is analysed once its data stopped (the node's stale flush): the fault
    it finds is ERROR in the next status, and only the status after that is STALE."""
    b = StatusBoard('/diagnostic', 'rig', 'ER16K', 2.0)
    sp = speed_status('/diagnostic: shaft speed', 'rig', None, 0.0, 2.0, 0.0, None)
    b.block('x', 0.0)
    b.window('x', win())
    assert b.report(0.5, sp)[1].level == OK
    b.window('x', FAULT)                                # the tail, analysed 2.2
                                                        # s after the last block
    st = b.report(2.2, sp)[1]
    assert st.level == ERROR and 'no data for 2.2 s' in st.message, st.message
    st = b.report(2.7, sp)[1]
    assert st.level == STALE and st.message == 'no data for 2.7 s', st.message


def test_board_restart_forgets_the_old_verdict():
    b = StatusBoard('/diagnostic', 'rig', 'ER16K', 2.0)
    sp = speed_status('/diagnostic: shaft speed', 'rig', None, 0.0, 2.0, 0.0, None)
    b.block('x', 0.0)
    b.window('x', FAULT)
    b.note('x', 'gap: x', 0.0)
    b.restart('x', 'stream restarted at first_sample_index 0')
    b.block('x', 10.0)
    st = b.report(10.0, sp)[1]
    assert st.level == OK and st.message.startswith('collecting the first window'), st.message
    b.window('x', win(stamp=0.0))
    assert b.report(10.5, sp)[1].message == 'no bearing fault'


def test_board_restart_can_keep_the_new_streams_notes():
    b = StatusBoard('/diagnostic', 'rig', 'ER16K', 2.0)
    sp = speed_status('/diagnostic: shaft speed', 'rig', None, 0.0, 2.0, 0.0, None)
    b.block('x', 0.0)
    b.window('x', FAULT)
    b.note('x', 'channel_axes has 0 entries for 1 channel_names', 0.0)
    b.restart('x', 'stream restarted at first_sample_index 0', notes=False)
    st = b.report(0.5, sp)[1]
    assert (st.level == WARN and 'collecting the first window' in st.message
            and 'channel_axes' in st.message)
