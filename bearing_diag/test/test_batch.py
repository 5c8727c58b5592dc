"""analyze_dataset's library: the node's pipeline over whole data sets (bearing_diag.batch).

Truth comes from the data sets' own labels (CWRU/MFPT file names, shared/data/real/README.md)
and, for the tachometer case, from the record's RPM; equality with the diagnostic node over
DDS is tests/test_dataset_vs_node.py.
"""
import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from bearing_diag.batch import (
    FileResult,
    Settings,
    analyze_file,
    confusion_matrix,
    find_inputs,
    read_labels,
    run_batch,
    write_table,
)

ROOT = Path(__file__).resolve().parents[2]
REAL = ROOT.parent / 'shared' / 'data' / 'real'
CWRU = REAL / 'cwru'
OR = CWRU / '12k_Drive_End_OR007@6_0_130.mat'
IR = CWRU / '12k_Drive_End_IR007_0_105.mat'
NORMAL = CWRU / 'normal_0_97.mat'
G = 9.80665


def _verdicts(r: FileResult):
    return [(v.sensor, round(v.t0_s, 9), v.channel, v.fault_type, v.detected,
             v.consecutive_windows)
            for v in r.verdicts]


def test_cwru_outer_and_inner_race_get_their_fault_and_no_other():
    o, i = analyze_file(OR), analyze_file(IR)
    assert not o.error and not i.error, (o.error, i.error)
    # the drive-end bearing on its own channel, speed from the record (as the bag's shaft_state)
    assert o.bearing == 'SKF_6205_2RS' and o.channels == 'drive_end'
    assert o.speed_source == 'given: shaft_state' and o.speed_rpm == pytest.approx(1796, rel=1e-9)
    assert (o.predicted == 'outer_race' and o.alarms['BPFO'] >= o.windows // 2
            and o.alarms['BPFI'] == 0)
    assert i.predicted == 'inner_race' and i.alarms['BPFI'] >= 1 and i.alarms['BPFO'] == 0
    # 10.1 s at 12 kHz, 16384-sample windows, hop 4096 (auto overlap 0.75): at least 26 windows
    assert o.windows >= 26


B007 = CWRU / '12k_Drive_End_B007_0_118.mat'


def test_each_channel_is_analysed_with_the_bearing_it_sits_on():
    """CWRU: drive_end sits on the SKF 6205 (the seeded fault), fan_end on the SKF 6203; base on
    no bearing. The input's own fields are the labelled (drive-end) bearing's."""
    o = analyze_file(OR)
    assert [(b.bearing, b.channels) for b in o.bearings] == [('SKF_6205_2RS', 'drive_end'),
                                                            ('SKF_6203_2RS', 'fan_end')]
    de, fe = o.bearings
    assert (o.bearing, o.channels, o.alarms, o.verdicts) == (de.bearing, de.channels, de.alarms,
                                                             de.verdicts)
    assert de.predicted == 'outer_race'
    # the fan-end bearing carries no seeded fault, and its fault orders (BPFO 3.053, BPFI 4.947,
    # BSF 1.994) are far from the drive-end BPFO (3.585 orders) and its harmonics
    assert fe.predicted == 'healthy' and fe.windows == de.windows and fe.speed_rpm == de.speed_rpm
    # given one bearing and its channel, one node's worth, as before
    only = analyze_file(OR, Settings(bearing='SKF_6205_2RS', channels=('drive_end',)))
    assert ([b.bearing for b in only.bearings] == ['SKF_6205_2RS']
            and _verdicts(only) == _verdicts(o))


@pytest.mark.parametrize('path', [NORMAL, IR, B007], ids=lambda p: p.name)
def test_fan_end_alarms_sit_on_shaft_harmonics(path):
    """The SKF 6203's BPFI (4.947 orders), BSF (1.994) and BPFO (3.053) lie within the
    detector's slip search (3 % below the kinematic line) of the 5th, 2nd and 3rd shaft
    harmonics, so a fan-end channel with shaft harmonics shows them as those faults: every
    fan-end alarm of these records (no fan-end fault seeded) is at an integer shaft order
    within 0.5 %, i.e. a shaft line, which the fan-end bearing's kinematics cannot tell apart."""
    r = analyze_file(path)
    fe = next(b for b in r.bearings if b.bearing == 'SKF_6203_2RS')
    assert fe.channels == 'fan_end' and fe.windows > 0
    shaft_hz = fe.speed_rpm / 60.0
    orders = [v.measured_hz / shaft_hz for v in fe.verdicts if v.detected]
    assert all(abs(o - round(o)) < 0.005 * round(o) for o in orders), orders


def test_healthy_record_raises_no_alarm():
    r = analyze_file(NORMAL)
    assert not r.error and r.predicted == 'healthy' and not any(r.alarms.values())


def test_parallel_results_equal_the_serial_ones_in_input_order():
    files = [IR, OR]
    one = run_batch(files, workers=1, progress=False)
    two = run_batch(files, workers=2, progress=False)
    assert [r.file for r in two] == [str(f) for f in files]
    assert [_verdicts(r) for r in one] == [_verdicts(r) for r in two]
    assert all(_verdicts(r) for r in one)


def _meta(path, **kw):
    d = {'bearing': 'SKF_6205_2RS', 'condition': 'outer_race', 'sample_rate_hz': 12000.0,
         'units': 'm/s^2'}
    d.update(kw)
    d = {k: v for k, v in d.items() if v is not None}
    path.with_suffix('.yaml').write_text(yaml.safe_dump(d))


def test_bad_inputs_fail_alone_with_the_file_and_the_fix(tmp_path):
    (tmp_path / 'notes.txt').write_text('hello\n')                      # a text file, not numbers
    _meta(tmp_path / 'notes.txt', shaft_speed_rpm=1796)
    np.savetxt(tmp_path / 'nofs.csv', np.zeros((2000, 1)))
    _meta(tmp_path / 'nofs.csv', sample_rate_hz=None, shaft_speed_rpm=1796)
    np.savetxt(tmp_path / 'lonely.csv', np.zeros((10, 1)))                # no YAML beside it
    (tmp_path / 'junk.mat').write_bytes(b'not a mat file')
    res = {Path(r.file).name: r for r in run_batch(
        [tmp_path / n for n in ('notes.txt', 'nofs.csv', 'lonely.csv', 'junk.mat')] + [OR],
        workers=2, progress=False)}
    assert "notes.txt: no data lines: line 1 ('hello') reads as a header" in res['notes.txt'].error
    assert 'one column of numbers per channel' in res['notes.txt'].error
    assert "nofs.yaml: missing key 'sample_rate_hz'" in res['nofs.csv'].error
    assert ('lonely.csv: no metadata YAML (lonely.yaml beside it); write one'
            in res['lonely.csv'].error)
    assert 'junk.mat: cannot read as a MATLAB .mat file' in res['junk.mat'].error
    # the batch went on
    assert not res[OR.name].error and res[OR.name].predicted == 'outer_race'
    bad = analyze_file(OR, Settings(channels=('accel_x',)))
    assert "none of the channels ['accel_x'] is in stream 'uniaxial' (it has drive_end, " \
           "fan_end, base); give --channels" in bad.error


def test_folders_expand_to_recordings_and_bags(tmp_path):
    found, problems = find_inputs([CWRU, ROOT / 'bags', tmp_path])
    names = {p.name for p in found}
    assert {OR.name, IR.name, NORMAL.name, 'cwru_OR007_6_0', 'cwru_IR007_0'} <= names
    assert problems == [(str(tmp_path), problems[0][1])] and 'no recording' in problems[0][1]


def test_labels_give_a_confusion_matrix(tmp_path):
    labels = tmp_path / 'labels.csv'
    labels.write_text(
        'file,truth\n' + f'{OR.name},outer_race\n{IR.name},inner_race\n{NORMAL.name},healthy\n')
    truth = read_labels(labels)
    results = run_batch([OR, IR, NORMAL], workers=2, progress=False)
    classes, m, unlabelled = confusion_matrix(results, truth)
    ix = classes.index
    assert m[ix('outer_race'), ix('outer_race')] == 1 and m[ix('inner_race'),
                                                            ix('inner_race')] == 1
    assert m[ix('healthy'), ix('healthy')] == 1 and m.sum() == 3 and not unlabelled
    out = tmp_path / 't.csv'
    write_table(results, out, truth)
    rows = list(csv.DictReader(out.open()))
    # one row per input and bearing: the label and its truth on the labelled (drive-end) bearing's
    assert [(r['bearing'], r['channels']) for r in rows] == [('SKF_6205_2RS', 'drive_end'),
                                                             ('SKF_6203_2RS', 'fan_end')] * 3
    assert [r['truth'] for r in rows] == ['outer_race', '', 'inner_race', '', 'healthy', '']
    rows = rows[::2]
    assert rows[0]['BPFO_verdict'] == 'FAULT' and rows[0]['BPFI_verdict'] == 'ok'
    assert int(rows[0]['BPFO_alarm_windows']) == results[0].alarms['BPFO']
    labels.write_text('name,label\nx,outer_race\n')
    with pytest.raises(ValueError, match='header line "file,truth"'):
        read_labels(labels)
    labels.write_text('file,truth\nx,outer\n')
    with pytest.raises(ValueError, match="line 2: truth 'outer' is not one of healthy"):
        read_labels(labels)


def test_tachometer_channel_drives_the_order_domain_analysis(tmp_path):
    """The CWRU OR007 drive-end channel with a key-phasor made at its RPM (1796): the batch
    takes the speed from the pulses (order domain) and finds BPFO at 3.5848 orders."""
    from scipy.io import loadmat
    d = loadmat(str(OR))
    x = d['X130_DE_time'].ravel()[:60000] * G
    rpm = float(d['X130RPM'].ravel()[0])
    t = np.arange(x.size) / 12000.0
    key = np.where(((rpm / 60.0) * t) % 1.0 < 0.2, 5.0, 0.0)
    np.savetxt(tmp_path / 'or_tach.csv', np.c_[x, key], delimiter='\t', header='drive_end\tkey',
               comments='', fmt='%.9g')
    _meta(tmp_path / 'or_tach.csv', tach_column='key')
    r = analyze_file(tmp_path / 'or_tach.csv')
    assert not r.error, r.error
    assert r.speed_source == 'given: tachometer'
    assert r.speed_rpm == pytest.approx(rpm, rel=2e-3)       # pulses on a 12 kHz grid:
                                                             # 1 sample in 0.033 s
    assert r.predicted == 'outer_race' and r.alarms['BPFI'] == 0
    assert r.channels == 'drive_end'


def test_estimated_speed_is_reported_as_such():
    r = analyze_file(OR, Settings(speed='estimate'))
    assert not r.error and r.speed_source == 'estimated'


def test_settings_defaults_are_the_diagnostic_nodes():
    """The batch runs with the node's defaults (the node's PARAMS table)."""
    from bearing_common.node import defaults
    from bearing_diag.config import PARAMS
    from bearing_diag.dsp.detection import DetectionConfig
    D = defaults(PARAMS)
    s, det = Settings(), DetectionConfig()
    assert D['window_s'] == s.window_s and D['overlap'] == s.overlap
    assert D['kurtogram_every'] == s.kurtogram_every and D['hop_s'] == s.hop_s
    assert (D['speed_search_min_hz'], D['speed_search_max_hz']) == \
        (s.speed_search_min_hz, s.speed_search_max_hz)
    cfg = s.analysis_config()
    for k in ('snr_db', 'harmonics', 'min_harmonics', 'slip_tolerance', 'persistence'):
        assert D[k] == getattr(det, k) == getattr(cfg.detection, k), k
    for k in ('window', 'band_mode', 'order_max'):
        assert D[k] == getattr(cfg, k), k
    assert math.isclose(D['band_low_hz'], cfg.band_low_hz)
