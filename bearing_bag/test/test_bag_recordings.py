"""Converters of real recordings: units, labels, blocks and stamps, checked against raw files."""
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest
import yaml

from bearing_bag import BagError
from bearing_bag.convert import recording_to_bag
from bearing_bag.recordings import (
    STANDARD_GRAVITY_M_S2,
    bag_name,
    block_bounds,
    load_generic,
    load_recording,
)

ROOT = Path(__file__).resolve().parents[2]
SHARED_REAL = ROOT.parent / 'shared' / 'data' / 'real'      # CI: ../shared next to the clone
CWRU_OR = SHARED_REAL / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'

G = 9.80665   # standard gravity [m/s^2], BIPM
EPOCH_2000_NS = int(datetime(2000, 1, 1, tzinfo=timezone.utc).timestamp()) * 10**9
# The 116-byte MAT-file headers (head -c 116 FILE) say "Created on: Mon Jan 31 13:59:43 2000"
# (CWRU OR007@6_0_130) and "Thu Jan 17 13:15:05 2013" (MFPT OuterRaceFault_vload_1).
CWRU_OR_START_NS = int(datetime(2000, 1, 31, 13, 59, 43, tzinfo=timezone.utc).timestamp()) * 10**9
MFPT_OR_START_NS = int(datetime(2013, 1, 17, 13, 15, 5, tzinfo=timezone.utc).timestamp()) * 10**9
INF = {'sec': 9223372036, 'nsec': 854775807}    # RMW_DURATION_INFINITE = INT64_MAX ns


def _read_bag(bag):
    from rosbags.highlevel import AnyReader
    out = {}
    with AnyReader([Path(bag)]) as r:
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
        meta = r.custom_data if hasattr(r, 'custom_data') else None
    return out, meta


def test_block_bounds_cover_the_stream():
    b = block_bounds(121991, 12000.0, 0.1)
    assert b[0] == (0, 1200) and b[-1] == (121200, 791)
    assert sum(n for _, n in b) == 121991
    assert all(a + n == c for (a, n), (c, _) in zip(b, b[1:]))
    assert block_bounds(10, 48828.0, 0.1) == [(0, 10)]      # round(4882.8) = 4883 > 10
    with pytest.raises(BagError):
        block_bounds(10, float('nan'))


def test_cwru_outer_race_bag(tmp_path):
    from scipy.io import loadmat
    raw = loadmat(str(CWRU_OR))
    rec = load_recording(CWRU_OR)
    assert rec.bearing == 'SKF_6205_2RS' and rec.condition == 'outer_race'
    assert rec.defect_diameter_m == pytest.approx(0.007 * 0.0254, rel=1e-12)
    assert rec.shaft_speed_rad_s == pytest.approx(1796 * 2 * math.pi / 60, rel=1e-12)
    assert bag_name(CWRU_OR) == 'cwru_OR007_6_0'
    bag = tmp_path / 'cwru'
    recording_to_bag(rec, bag)
    msgs, _ = _read_bag(bag)
    blocks = [m for _, m in msgs['/accel/uniaxial']]
    assert [b.first_sample_index for b in blocks] == [a for a, _ in block_bounds(121991, 12e3)]
    de = np.concatenate([np.frombuffer(b.data, np.float32).reshape(3, b.num_samples)[0]
                         for b in blocks])
    # g -> m/s^2 with g_n = 9.80665, stored as float32 (relative error <= 2^-24).
    np.testing.assert_array_equal(de, (raw['X130_DE_time'].ravel() * G).astype(np.float32))
    for t, b in msgs['/accel/uniaxial']:
        assert b.sample_rate_hz == 12000.0 and list(b.channel_names) == ['drive_end', 'fan_end',
                                                                          'base']
        stamp_ns = b.header.stamp.sec * 10**9 + b.header.stamp.nanosec
        # The recording's date from its MAT-file header; header stamp = log time.
        assert stamp_ns == t == CWRU_OR_START_NS + round(b.first_sample_index * 1e9 / 12000.0)
    for t, s in msgs['/shaft_state']:
        assert s.speed_rad_s == pytest.approx(188.0767, abs=1e-4)
        assert s.angle_rad == pytest.approx(s.speed_rad_s * (t - CWRU_OR_START_NS) * 1e-9,
                                            rel=1e-12, abs=1e-9)
    (_, health), = msgs['/bearing_health']
    assert health.condition == 'outer_race' and health.bearing == 'SKF_6205_2RS'
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    cd = meta['custom_data']
    assert cd['fault_label'] == 'OR007@6' and cd['load'] == '0 hp'
    assert cd['sample_rate_hz.uniaxial'] == '12000.0'
    from bearing_bag.reader import BagReader
    assert BagReader(bag).metadata_records['bearing_rig'] == cd
    # The channel accessor the tests and benches use (one CWRU loader for all of them).
    x, fs = rec.channel('fan_end')
    assert fs == 12000.0
    np.testing.assert_array_equal(x, raw['X130_FE_time'].ravel() * G)
    assert rec.shaft_hz == pytest.approx(1796 / 60, rel=1e-12)
    with pytest.raises(BagError, match="no channel 'nope'.*drive_end, fan_end, base"):
        rec.channel('nope')
    # Offered QoS as a Jazzy recording of the rig's publishers holds them (what the graph
    # reports: no history/depth, infinite durations): reliable; bearing_health latched.
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in meta['topics_with_message_count']}
    for topic, durability in [('/accel/uniaxial', 'volatile'), ('/shaft_state', 'volatile'),
                              ('/bearing_health', 'transient_local')]:
        assert qos[topic] == [{'history': 'unknown', 'depth': 0, 'reliability': 'reliable',
                               'durability': durability, 'deadline': INF, 'lifespan': INF,
                               'liveliness': 'automatic', 'liveliness_lease_duration': INF,
                               'avoid_ros_namespace_conventions': False}], topic
    assert meta['starting_time']['nanoseconds_since_epoch'] == CWRU_OR_START_NS


def test_mfpt_outer_race_converted_at_test_time(tmp_path):
    """MFPT is CC BY-NC-SA: converted from ../shared at test time, never committed."""
    src = SHARED_REAL / 'mfpt' / 'OuterRaceFault_vload_1.mat'
    from scipy.io import loadmat
    b = loadmat(str(src), squeeze_me=True, struct_as_record=False)['bearing']
    rec = load_recording(src)
    assert rec.bearing == 'MFPT_NICE' and rec.condition == 'outer_race'
    assert rec.shaft_speed_rad_s == pytest.approx(2 * math.pi * 25.0)
    assert rec.load == '25 lbf'
    s = rec.streams[0]
    assert s.sample_rate_hz == 48828.0 and s.num_samples == 146484
    np.testing.assert_allclose(s.data_m_s2[0], b.gs * STANDARD_GRAVITY_M_S2, rtol=1e-15)
    recording_to_bag(rec, tmp_path / 'mfpt')
    msgs, _ = _read_bag(tmp_path / 'mfpt')
    assert sum(m.num_samples for _, m in msgs['/accel/uniaxial']) == 146484
    assert msgs['/accel/uniaxial'][1][1].num_samples == 4883        # round(0.1 s * 48828 Hz)
    t0, b0 = msgs['/accel/uniaxial'][0]
    assert t0 == b0.header.stamp.sec * 10**9 + b0.header.stamp.nanosec == MFPT_OR_START_NS


def _meta(tmp_path, **kw):
    d = {'bearing': 'ER16K', 'condition': 'outer_race', 'shaft_speed_rpm': 600,
         'sample_rate_hz': 1000.0, 'units': 'g'}
    d.update(kw)
    p = tmp_path / 'meta.yaml'
    p.write_text(yaml.safe_dump(d))
    return p


def test_generic_csv_in_g(tmp_path):
    t = np.arange(2500) / 1000.0
    x = 0.5 * np.sin(2 * np.pi * 50 * t)          # 0.5 g amplitude
    csv = tmp_path / 'rec.csv'
    np.savetxt(csv, np.c_[x, -x], delimiter=',', header='a,b', comments='', fmt='%.9f')
    rec = load_generic(csv, _meta(tmp_path))
    s = rec.streams[0]
    assert s.channel_names == ['a', 'b'] and s.sample_rate_hz == 1000.0
    assert np.max(np.abs(s.data_m_s2[0])) == pytest.approx(0.5 * G, rel=1e-6)
    assert rec.shaft_speed_rad_s == pytest.approx(20 * math.pi)      # 600 rpm = 10 Hz


def test_generic_start_time_from_the_yaml_else_the_documented_epoch(tmp_path):
    csv = tmp_path / 'rec.csv'
    np.savetxt(csv, np.zeros((300, 1)), fmt='%.1f')
    for start, expected_ns in [(None, EPOCH_2000_NS),
                               ('2024-05-17T09:30:00+02:00',
                                int(datetime(2024, 5, 17, 7, 30, tzinfo=timezone.utc)
                                    .timestamp()) * 10**9),
                               (1700000000.25, 1700000000_250000000)]:
        bag = tmp_path / f'b{len(list(tmp_path.iterdir()))}'
        kw = {} if start is None else {'start_time': start}
        recording_to_bag(load_generic(csv, _meta(tmp_path, **kw)), bag)
        msgs, _ = _read_bag(bag)
        t, b = msgs['/accel/uniaxial'][0]
        assert t == b.header.stamp.sec * 10**9 + b.header.stamp.nanosec == expected_ns, start
        (th, h), = msgs['/bearing_health']
        assert th == expected_ns
    with pytest.raises(BagError, match=r"start_time 'yesterday' is neither an ISO 8601"):
        load_generic(csv, _meta(tmp_path, start_time='yesterday'))
    with pytest.raises(BagError, match='must be after 1970-01-01'):
        load_generic(csv, _meta(tmp_path, start_time=0))


def test_generic_wav_int16_with_scale(tmp_path):
    from scipy.io import wavfile
    fs = 8000
    x = (10000 * np.sin(2 * np.pi * 100 * np.arange(fs) / fs)).astype(np.int16)
    wav = tmp_path / 'rec.wav'
    wavfile.write(wav, fs, x)
    rec = load_generic(wav, _meta(tmp_path, units='m/s^2', scale=1e-3, sample_rate_hz=None))
    assert rec.streams[0].sample_rate_hz == fs
    np.testing.assert_allclose(rec.streams[0].data_m_s2[0], x * 1e-3)


def test_generic_bad_inputs_name_the_problem(tmp_path):
    csv = tmp_path / 'rec.csv'
    csv.write_text('1.0\n2.0\nnan\n4.0\n')
    with pytest.raises(BagError,
                       match=r'rec\.csv: channel ch0 has 1 non-finite samples .*index 2'):
        load_generic(csv, _meta(tmp_path))
    csv.write_text('1.0\n2.0\n')
    with pytest.raises(BagError, match=r"unknown bearing 'NOPE'.*valid names: ER16K"):
        load_generic(csv, _meta(tmp_path, bearing='NOPE'))
    with pytest.raises(BagError, match="missing key 'sample_rate_hz'"):
        load_generic(csv, _meta(tmp_path, sample_rate_hz=None))
    with pytest.raises(BagError, match='condition .* is not one of'):
        load_generic(csv, _meta(tmp_path, condition='broken'))
    with pytest.raises(BagError, match='not a CWRU file name'):
        load_recording(tmp_path / 'meta.yaml', kind='cwru')


def test_conversion_is_reproducible_and_rclpy_reads_the_same_values(tmp_path):
    """Same bytes on every run (zero CDR padding), and rclpy's own deserializer agrees."""
    from rclpy.serialization import deserialize_message

    from bearing_bag.convert import recording_messages
    from bearing_msgs.msg import AccelerometerBlock, BearingHealth, ShaftState
    rec = load_recording(CWRU_OR)
    rec.streams[0].data_m_s2 = rec.streams[0].data_m_s2[:, :3000]
    a = list(recording_messages(rec))
    b = list(recording_messages(rec))
    assert [m[3] for m in a] == [m[3] for m in b]
    types = {'/accel/uniaxial': AccelerometerBlock, '/shaft_state': ShaftState,
             '/bearing_health': BearingHealth}
    for t_ns, _, topic, data in a:
        m = deserialize_message(data, types[topic])
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t_ns
        if topic == '/accel/uniaxial':
            ref = rec.streams[0].data_m_s2[:, m.first_sample_index:
                                           m.first_sample_index + m.num_samples]
            np.testing.assert_array_equal(np.frombuffer(m.data, np.float32).reshape(3, -1),
                                          ref.astype(np.float32))
        elif topic == '/shaft_state':
            assert m.speed_rad_s == rec.shaft_speed_rad_s and m.ratio_to_motor == 1.0
        else:
            assert m.condition == 'outer_race' and list(m.sensor_ids) == ['uniaxial']


# ---------------------------------------------------------------- converters

def _cwru_like(tmp_path, name, rec, fs=12000.0, n=24000, rpm=1797.0):
    """A file with the CWRU layout (X<rec>_DE_time, _FE_time, _BA_time [g], X<rec>RPM)."""
    from scipy.io import savemat
    rng = np.random.default_rng(rec)
    p = tmp_path / name
    savemat(p, {f'X{rec:03d}_DE_time': rng.normal(0, 0.1, (n, 1)),
                f'X{rec:03d}_FE_time': rng.normal(0, 0.1, (n, 1)),
                f'X{rec:03d}_BA_time': rng.normal(0, 0.1, (n, 1)),
                f'X{rec:03d}RPM': np.array([[rpm]])})
    return p


def test_cwru_fan_end_record_is_labelled_with_the_fan_end_bearing(tmp_path):
    fe = load_recording(_cwru_like(tmp_path, '12k_Fan_End_IR007_0_278.mat', 278))
    de = load_recording(_cwru_like(tmp_path, '12k_Drive_End_IR007_0_105.mat', 105))
    assert fe.bearing == 'SKF_6203_2RS' and fe.provenance['fault_channel'] == 'fan_end'
    assert de.bearing == 'SKF_6205_2RS' and de.provenance['fault_channel'] == 'drive_end'
    bag = tmp_path / 'fe'
    recording_to_bag(fe, bag)
    msgs, meta = _read_bag(bag)
    assert msgs['/bearing_health'][0][1].bearing == 'SKF_6203_2RS'
    # the fan-end entry comes from the packaged data-set catalog: BPFI 4.9469 x shaft (CWRU)
    from bearing_common.catalog import DATASETS_CATALOG_PATH, load_bearing
    assert load_bearing(fe.bearing, extra_catalog=DATASETS_CATALOG_PATH).fault_orders()[
        'BPFI'] == \
        pytest.approx(4.9469, rel=1e-4)


def test_cwru_default_bag_names_do_not_collide():
    names = {bag_name(Path(n))
             for n in ('12k_Drive_End_IR007_0_105.mat', '48k_Drive_End_IR007_0_109.mat',
                                         '12k_Fan_End_IR007_0_278.mat',
                                         '12k_Drive_End_IR007_1_106.mat',
                                         '12k_Drive_End_OR007@6_0_130.mat',
                                         '12k_Drive_End_OR007@3_0_144.mat')}
    assert len(names) == 6
    # the shipped bags' names
    assert bag_name(Path('12k_Drive_End_OR007@6_0_130.mat')) == 'cwru_OR007_6_0'
    assert bag_name(Path('48k_Drive_End_IR007_0_109.mat')) == 'cwru_48k_IR007_0'
    assert bag_name(Path('12k_Fan_End_IR007_0_278.mat')) == 'cwru_fe_IR007_0'


def _tsv(path, cols, header=None):
    lines = ([('\t'.join(header))] if header else []) + [
        '\t'.join(f'{v:.9g}' for v in row) for row in cols.T]
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_tab_separated_file_keeps_its_first_data_line(tmp_path):
    x = np.array([[0.25, -0.5, 0.125, 1.0], [1.0, 2.0, 3.0, 4.0]])
    rec = load_generic(_tsv(tmp_path / 'rec.tsv', x), _meta(tmp_path))
    s = rec.streams[0]
    # no line taken as a header
    assert s.channel_names == ['ch0', 'ch1'] and s.num_samples == 4
    np.testing.assert_allclose(s.data_m_s2[0], x[0] * G)
    rec = load_generic(_tsv(tmp_path / 'hdr.tsv', x, ['de', 'fe']), _meta(tmp_path))
    assert rec.streams[0].channel_names == ['de', 'fe'] and rec.streams[0].num_samples == 4


def test_bad_line_is_quoted_with_its_line_number(tmp_path):
    p = tmp_path / 'rec.tsv'
    p.write_text('de\tfe\n0.1\t0.2\n0.3\t0.4\n0.5\toops\n')
    with pytest.raises(BagError, match=r"rec\.tsv: line 4 is not numbers \('0\.5\\toops'"):
        load_generic(p, _meta(tmp_path))
    p.write_text('0.1,0.2\n0.3\n')
    with pytest.raises(BagError, match=r'line 2 has 1 columns, line 1 has 2'):
        load_generic(p, _meta(tmp_path))


def test_tach_column_goes_to_the_tachometer_not_the_accelerometer(tmp_path):
    """A 1x/rev key-phasor on a 4 -> 6 Hz ramp: the pulses land at the ramp's integer turns."""
    fs, T = 5000.0, 4.0
    t = np.arange(int(fs * T)) / fs
    f0, f1 = 4.0, 6.0
    turns = f0 * t + 0.5 * (f1 - f0) / T * t * t                  # shaft angle / 2 pi
    tach = np.where((turns % 1.0) < 0.1, 5.0, 0.0)                # 5 V pulse over 10 % of a turn
    accel = 0.1 * np.sin(2 * np.pi * 300 * t)
    csv = tmp_path / 'ramp.csv'
    np.savetxt(csv, np.c_[accel, tach], delimiter=',', header='drive_end,key', comments='',
               fmt='%.9g')
    meta = _meta(tmp_path, tach_column='key', sample_rate_hz=fs)
    m = yaml.safe_load(meta.read_text())
    del m['shaft_speed_rpm']
    meta.write_text(yaml.safe_dump(m))
    rec = load_generic(csv, meta)
    assert rec.streams[0].channel_names == ['drive_end']
    # pulse k at turns(t) = k: t = (-f0 + sqrt(f0^2 + 2 a k)) / a; within one sample
    a = (f1 - f0) / T
    k = np.arange(1, rec.tach_pulses_s.size + 1)
    want = (-f0 + np.sqrt(f0 ** 2 + 2 * a * k)) / a
    assert rec.tach_pulses_s.size == int(turns[-1])
    np.testing.assert_allclose(rec.tach_pulses_s, want, atol=1 / fs)
    bag = tmp_path / 'ramp'
    recording_to_bag(rec, bag)
    msgs, _ = _read_bag(bag)
    assert '/shaft_state' not in msgs and '/tachometer' in msgs
    # stamps relative to the bag's start (no date in the source: 2000-01-01T00:00:00Z), in ns
    # first so that the epoch does not eat the float's resolution
    got = np.concatenate([[(
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec - EPOCH_2000_NS) * 1e-9 + o
                           for o in m.pulse_offsets_s] for _, m in msgs['/tachometer']])
    np.testing.assert_allclose(got, rec.tach_pulses_s, atol=1e-9)
    firsts = [m.first_pulse_index for _, m in msgs['/tachometer']]
    counts = [len(m.pulse_offsets_s) for _, m in msgs['/tachometer']]
    assert firsts == list(np.concatenate([[0], np.cumsum(counts)[:-1]]))


def test_speed_column_goes_to_shaft_state(tmp_path):
    fs = 2000.0
    t = np.arange(4000) / fs
    rpm = 600 + 300 * t                                           # 600 -> 1200 rpm in 2 s
    np.savetxt(tmp_path / 'r.csv', np.c_[np.sin(t), rpm], delimiter=';', fmt='%.9g')
    m = _meta(tmp_path, speed_column=1, speed_units='rpm', sample_rate_hz=fs)
    meta = m
    rec = load_generic(tmp_path / 'r.csv', meta)
    assert rec.streams[0].channel_names == ['ch0']
    recording_to_bag(rec, tmp_path / 'b')
    msgs, _ = _read_bag(tmp_path / 'b')
    st = [m for _, m in msgs['/shaft_state']]
    ts = np.array(
        [(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec - EPOCH_2000_NS) * 1e-9 for m in st])
    w = np.array([m.speed_rad_s for m in st])
    ang = np.array([m.angle_rad for m in st])
    np.testing.assert_allclose(w, (600 + 300 * ts) * 2 * np.pi / 60, rtol=1e-9)
    # angle = integral of the speed: 2 pi / 60 (600 t + 150 t^2); trapezoid exact for a linear ramp
    np.testing.assert_allclose(ang, 2 * np.pi / 60 * (600 * ts + 150 * ts ** 2), rtol=1e-9,
                               atol=1e-9)
    assert ts[1] - ts[0] == pytest.approx(0.005)


def test_unknown_tach_column_and_key_are_named(tmp_path):
    csv = tmp_path / 'rec.csv'
    csv.write_text('a,b\n1,2\n3,4\n')
    with pytest.raises(BagError,
                       match=r"tach_column 'key' is not a column of rec.csv \(columns: a, b"):
        load_generic(csv, _meta(tmp_path, tach_column='key'))
    with pytest.raises(BagError, match=r'unknown key\(s\) sampl_rate'):
        load_generic(csv, _meta(tmp_path, sampl_rate=3))


def test_bag_convert_reads_a_user_catalog(tmp_path, capsys, monkeypatch):
    from bearing_bag.bag_convert import main
    monkeypatch.delenv('BEARING_CATALOG', raising=False)
    cat = tmp_path / 'mine.yaml'
    cat.write_text(yaml.safe_dump({'bearings': {'MY_6304': {
        'element_type': 'ball', 'num_elements': 8, 'element_diameter_m': 9.5e-3,
        'pitch_diameter_m': 36.0e-3, 'contact_angle_rad': 0.0, 'source': 'test'}}}))
    csv = tmp_path / 'rec.csv'
    np.savetxt(csv, np.random.default_rng(1).normal(size=(3000, 1)))
    meta = _meta(tmp_path, bearing='MY_6304')
    assert main([str(csv), '--meta', str(meta), '-o', str(tmp_path / 'a')]) == 1
    assert "unknown bearing 'MY_6304'" in capsys.readouterr().err
    assert main([str(csv), '--meta', str(meta), '-o', str(tmp_path / 'b'), '--catalog-file',
                 str(cat)]) == 0
    msgs, _ = _read_bag(tmp_path / 'b')
    assert msgs['/bearing_health'][0][1].bearing == 'MY_6304'
    # the environment variable too
    monkeypatch.setenv('BEARING_CATALOG', str(cat))
    assert main([str(csv), '--meta', str(meta), '-o', str(tmp_path / 'c')]) == 0


def test_cwru_channels_say_which_bearing_they_sit_on():
    """drive_end on the drive-end SKF 6205, fan_end on the fan-end SKF 6203, base on none; the map
    goes into custom_data, and a CWRU bag written without it gets the stand's map back."""
    from bearing_bag.recordings import channel_bearings, load_cwru
    rec = load_cwru(CWRU_OR)
    assert rec.channel_bearings == {'drive_end': 'SKF_6205_2RS', 'fan_end': 'SKF_6203_2RS'}
    cd = rec.custom_data()
    assert cd['channel_bearings'] == 'drive_end=SKF_6205_2RS,fan_end=SKF_6203_2RS'
    assert channel_bearings(cd) == rec.channel_bearings
    del cd['channel_bearings']
    assert channel_bearings(cd) == rec.channel_bearings
    assert channel_bearings({'bearing': 'MFPT_NICE'}) == {}
    with pytest.raises(BagError, match='is not channel=bearing'):
        channel_bearings({'channel_bearings': 'drive_end'})
