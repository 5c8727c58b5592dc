"""Grouping and aggregation of REP-107 statuses per rig (bearing_fleet.health), as tables."""
import pytest

from bearing_fleet.health import (
    ERROR,
    NO_RIG,
    OK,
    STALE,
    WARN,
    StatusItem,
    faults_of,
    format_table,
    rig_of,
    split_name,
    summarize,
)


@pytest.mark.parametrize('name, hardware_id, rigs, rig', [
    # the node's fully qualified name carries the rig
    ('/rig1/diagnostic: triaxial', 'rig1', (), '/rig1'),
    ('/rig2/diagnostic: shaft speed', 'ER16K', (), '/rig2'),
    ('/plant/rig7/diagnostic: uniaxial', '', (), '/plant/rig7'),
    # known rigs: the longest that contains the node's namespace
    ('/plant/rig1/sub/diagnostic: x', '', ('/plant', '/plant/rig1'), '/plant/rig1'),
    # a prefix of the string is not a parent
    ('/rig10/diagnostic: x', '', ('/rig1',), '/rig10'),
    # unknown namespace: a rig of its own
    ('/other/diagnostic: x', '', ('/rig1',), '/other'),
    # no namespace in the name: hardware_id names the rig
    ('bearing_diag: triaxial', 'rig2', (), '/rig2'),
    ('bearing_diag: triaxial', '/rig2', ('rig1', 'rig2'), '/rig2'),
    ('/diagnostic: triaxial', 'rig1', ('/rig1',), '/rig1'),      # root namespace counts as none
    # ... but with known rigs only a known one
    ('bearing_diag: triaxial', 'triaxial', ('/rig1', '/rig2'), NO_RIG),
    ('bearing_diag: triaxial', '', (), NO_RIG),
    ('bearing_diag: triaxial', 'not a name!', (), NO_RIG),
])
def test_rig_of(name, hardware_id, rigs, rig):
    assert rig_of(name, hardware_id, rigs) == rig


@pytest.mark.parametrize('name, parts', [
    ('/rig1/diagnostic: triaxial', ('/rig1/diagnostic', 'triaxial')),
    ('/rig1/diagnostic: shaft speed', ('/rig1/diagnostic', 'shaft speed')),
    ('just a name', ('', 'just a name')),
])
def test_split_name(name, parts):
    assert split_name(name) == parts


@pytest.mark.parametrize('message, values, faults', [
    ('bearing fault: BPFO', (), ['BPFO']),
    # as the diagnostic node writes it: name@channel (frequency, SNR), per channel
    ('bearing fault: BPFO@y (35.37 Hz, 20.9 dB), BPFO@z (35.37 Hz, 22.0 dB), BSF@x (12.1 Hz, 9.0 '
     'dB)', (), ['BPFO', 'BSF']),
    ('bearing fault: BPFI@uniaxial_a (88.01 Hz, 30.2 dB); block gap: 2 missing', (), ['BPFI']),
    ('bearing fault: BPFO, BSF; gap of 2 blocks', (), ['BPFO', 'BSF']),
    ('fault evidence, not yet persistent: BPFI', (), []),
    ('no bearing fault', (), []),
    ('anything', (('faults', 'BPFI, FTF'),), ['BPFI', 'FTF']),     # an explicit value wins
])
def test_faults_of(message, values, faults):
    assert faults_of(
        StatusItem('/r/diagnostic: triaxial', ERROR, message, values=values)) == faults


def _item(name, level, message='', hw='', t=100.0):
    return StatusItem(name, level, message, hw, t)


@pytest.mark.parametrize('levels, expected', [
    ((OK, OK, OK), OK),
    ((OK, WARN, OK), WARN),
    ((WARN, ERROR, OK), ERROR),
    ((OK, STALE, OK), ERROR),          # diagnostic_aggregator: a stale item makes its group ERROR
    ((WARN, STALE), ERROR),
    ((STALE, STALE, STALE), STALE),    # ... STALE only when all are
])
def test_rig_level(levels, expected):
    items = [_item(f'/rig1/diagnostic: s{i}', lv) for i, lv in enumerate(levels)]
    (s,) = summarize(items, now_s=101.0, stale_timeout_s=5.0)
    assert s.rig == '/rig1' and s.level == expected


def test_two_rigs_each_follow_their_own_statuses():
    items = [
        _item('/rig1/diagnostic: triaxial', OK, 'no bearing fault'),
        _item('/rig1/diagnostic: uniaxial', OK, 'no bearing fault'),
        _item('/rig1/diagnostic: shaft speed', OK, 'from shaft_state'),
        _item('/rig2/diagnostic: triaxial', ERROR, 'bearing fault: BPFO'),
        _item('/rig2/diagnostic: uniaxial', ERROR, 'bearing fault: BPFO'),
        _item('/rig2/diagnostic: shaft speed', OK, 'from shaft_state'),
    ]
    s1, s2, s3 = summarize(items, 101.0, 5.0, rigs=['rig1', '/rig2', 'rig3'])
    assert (s1.rig, s1.level, s1.faults, s1.message) == ('/rig1', OK, [], 'OK')
    assert (s2.rig, s2.level) == ('/rig2', ERROR)
    assert s2.faults == [('triaxial', 'BPFO'), ('uniaxial', 'BPFO')]
    assert s2.message == 'BPFO on triaxial, uniaxial'
    # a known rig with no status yet is listed, STALE
    assert (s3.rig, s3.level, s3.message, s3.items) == ('/rig3', STALE, 'no status received', [])


def test_timed_out_items_are_stale_on_the_receive_clock():
    items = [_item('/rig1/diagnostic: triaxial', ERROR, 'bearing fault: BPFO', t=90.0),
             _item('/rig1/diagnostic: shaft speed', OK, t=99.0)]
    (s,) = summarize(items, now_s=100.0, stale_timeout_s=5.0)
    # the faulty item went silent 10 s ago: stale (not counted as a fault), and the rig is ERROR
    assert s.stale == ['/rig1/diagnostic: triaxial'] and s.faults == [] and s.level == ERROR
    assert s.age_s == pytest.approx(1.0)
    (s,) = summarize(items, now_s=120.0, stale_timeout_s=5.0)
    assert s.level == STALE and len(s.stale) == 2


def test_table_lists_every_rig_with_its_message():
    items = [_item('/rig2/diagnostic: triaxial', ERROR, 'bearing fault: BPFO')]
    text = format_table(summarize(items, 100.0, 5.0, ['/rig1', '/rig2']),
                        extra={'/rig1': '4/4 up'})
    lines = text.splitlines()
    assert lines[0].split() == ['rig', 'level', 'age_s', 'nodes', 'state']
    assert lines[1].split()[:2] == ['/rig1', 'STALE'] and '4/4 up' in lines[1]
    assert (lines[2].split()[:3] == ['/rig2', 'ERROR', '0.0']
            and lines[2].endswith('BPFO on triaxial'))
