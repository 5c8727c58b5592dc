"""simulate_record as a user runs it (the installed executable, no DDS): the bag it writes has the
layout, topics, channel names and units bag_convert writes for the real CWRU record, and its
outer-race record carries the fault at the frequency the catalog geometry gives."""
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bearing_bag.convert import recording_to_bag
from bearing_bag.recordings import load_recording
from bearing_common.catalog import bpfo_hz, load_bearing

ROOT = Path(__file__).resolve().parents[1]
REAL_OR = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'
G = 9.80665


def _run(*args, timeout=300):
    return subprocess.run(['rig-run', 'bearing_sim', 'simulate_record', *args],
                          capture_output=True, text=True, timeout=timeout)


def _read(bag):
    from rosbags.highlevel import AnyReader  # an independent reader (not bearing_bag's)
    out = {}
    with AnyReader([Path(bag)]) as r:
        types = {c.topic: c.msgtype for c in r.connections}
        for c, _, raw in r.messages():
            out.setdefault(c.topic, []).append(r.deserialize(raw, c.msgtype))
    return out, types


def _custom(bag):
    import yaml
    return (yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())
            ['rosbag2_bagfile_information']['custom_data'])


def _channels(blocks):
    return np.concatenate(
        [np.frombuffer(b.data, np.float32).reshape(len(b.channel_names), b.num_samples)
         for b in blocks], axis=1)


@pytest.fixture(scope='module')
def or007(tmp_path_factory):
    """A simulated CWRU OR007@6, 0 hp record (2 s) and the real one through bag_convert's
    writer."""
    d = tmp_path_factory.mktemp('simrec')
    r = _run('--rig', 'cwru_stand', '--condition', 'outer_race', '--defect-size-in', '0.007',
             '--defect-clock', '6', '--load-hp', '0', '--duration', '2', '-o', str(d / 'sim'))
    assert r.returncode == 0, r.stderr[-3000:]
    recording_to_bag(load_recording(REAL_OR), d / 'real')
    return d / 'sim', d / 'real'


def test_simulated_record_has_the_real_records_layout(or007):
    sim, real = or007
    (ms, ts), (mr, tr) = _read(sim), _read(real)
    assert ts == tr                                           # same topics, same message types
    bs, br = ms['/accel/uniaxial'], mr['/accel/uniaxial']
    for f in ('channel_names', 'channel_axes', 'sample_rate_hz', 'num_samples'):
        assert getattr(bs[0], f) == getattr(br[0], f), f
    assert bs[0].header.frame_id == br[0].header.frame_id == 'housing'
    assert (list(bs[0].channel_names) == ['drive_end', 'fan_end', 'base']
            and bs[0].sample_rate_hz == 12000.0)
    # 2 s
    assert len(bs) == 20 and [b.first_sample_index for b in bs] == [1200 * k for k in range(20)]
    cs, cr = _custom(sim), _custom(real)
    for k in ('bearing', 'condition', 'load', 'shaft_id', 'channels.uniaxial',
              'sample_rate_hz.uniaxial', 'channel_bearings', 'speed_source', 'block_duration_s'):
        assert cs[k] == cr[k], k
    assert cs['fault_label'] == cr['fault_label'] == 'OR007@6'
    assert (cs['provenance.dataset'].startswith('simulated')
            and cs['provenance.rig'] == 'cwru_stand')
    assert cs['provenance.seed'] == '0' and cs['provenance.model_mode'] == 'multibody'
    # Units: both m/s^2. The drive-end rms of the two agree within 10 dB (a record left in g would
    # be 20 dB low); the rig file's path is a first estimate, so no closer bound is held here.
    rs, rr = _channels(bs)[0].std(), _channels(br)[0].std()
    assert abs(20 * np.log10(rs / rr)) < 10, (rs / G, rr / G)
    w_sim = ms['/shaft_state'][0].speed_rad_s
    assert w_sim == pytest.approx(1797 * 2 * np.pi / 60, rel=1e-12)     # the 0 hp setting's speed


def test_outer_race_line_is_at_bpfo_of_the_catalog_geometry(or007):
    """Squared-envelope spectrum of the drive-end channel (2-5 kHz band around the path's
    resonance): its largest line in 20-500 Hz is within 1 % of BPFO = 3.5848 x shaft (kinematic,
    SKF 6205-2RS geometry) at 1797 rpm. 1 %: the cage slip of a loaded ball bearing is ~1-2 %
    at most, and the line is 1 bin (0.5 Hz) wide in 2 s."""
    from scipy import signal
    ms, _ = _read(or007[0])
    x = _channels(ms['/accel/uniaxial'])[0].astype(float)
    fs = 12000.0
    e = signal.sosfiltfilt(signal.butter(4, [2000, 5000], 'bandpass', fs=fs, output='sos'), x) ** 2
    spec = np.abs(np.fft.rfft(e - e.mean()))
    f = np.fft.rfftfreq(e.size, 1 / fs)
    sel = (f > 20) & (f < 500)
    peak = f[sel][np.argmax(spec[sel])]
    bpfo = bpfo_hz(load_bearing('SKF_6205_2RS'), 1797 / 60)
    assert peak == pytest.approx(bpfo, rel=0.01), (peak, bpfo)


def test_load_setting_sets_the_speed_and_rates_are_options(tmp_path):
    r = _run('--rig', 'cwru_stand', '--condition', 'inner_race', '--load-hp', '2', '--rate-hz',
             '48000', '--duration', '0.2', '--settle', '0', '--model-mode', 'reduced', '-o',
             str(tmp_path / 'b'))
    assert r.returncode == 0, r.stderr[-3000:]
    m, _ = _read(tmp_path / 'b')
    assert m['/shaft_state'][0].speed_rad_s == pytest.approx(1750 * 2 * np.pi / 60, rel=1e-12)
    b = m['/accel/uniaxial']
    assert b[0].sample_rate_hz == 48000.0 and b[0].num_samples == 4800 and len(b) == 2
    assert (_custom(tmp_path / 'b')['fault_label'] == 'IR007'
            and _custom(tmp_path / 'b')['load'] == '2 hp')


def test_fan_end_fault_is_in_the_fan_end_bearing(tmp_path):
    """--bearing fan_end: the model simulates the SKF 6203-2RS (its BPFI, 4.947 x shaft, differs
    from the drive end's 5.415); the label says so as bag_convert's does for a fan-end record."""
    r = _run('--rig', 'cwru_stand', '--bearing', 'fan_end', '--condition', 'inner_race',
             '--defect-size-in', '0.007', '--duration', '1', '-o', str(tmp_path / 'fe'))
    assert r.returncode == 0, r.stderr[-3000:]
    c = _custom(tmp_path / 'fe')
    assert c['bearing'] == 'SKF_6203_2RS' and c['provenance.fault_channel'] == 'fan_end'
    assert c['channel_bearings'] == 'drive_end=SKF_6205_2RS,fan_end=SKF_6203_2RS'


def test_cwru_ball_pit_is_off_its_rolling_track_unless_put_on_it(tmp_path):
    """cwru_stand's ball spall lies 2 mm from the rolling track (rig file): clear of the race
    contacts (semi-major axis 0.76 mm at 400 N), so the record is the damaged bearing's defect
    noise, Gaussian (kurtosis 3 +- 0.5, the real B007_0_118 reads 2.98); put on the track it
    strikes both races (kurtosis well above: > 6)."""
    kurt = {}
    for name, extra in (('off', []), ('on', ['--defect-track-offset-m', '0'])):
        r = _run('--rig', 'cwru_stand', '--condition', 'ball', '--duration', '2',
                 '--model-mode', 'reduced', *extra, '-o', str(tmp_path / name))
        assert r.returncode == 0, r.stderr[-3000:]
        c = _custom(tmp_path / name)
        assert c['provenance.defect_meets_races'] == ('true' if extra else 'false')
        m, _ = _read(tmp_path / name)
        x = np.concatenate([np.frombuffer(b.data, np.float32).reshape(3, b.num_samples)[0]
                            for b in m['/accel/uniaxial']]).astype(float)
        x -= x.mean()
        kurt[name] = float(np.mean(x ** 4) / np.mean(x ** 2) ** 2)
    assert kurt['off'] == pytest.approx(3.0, abs=0.5) and kurt['on'] > 6.0, kurt


@pytest.mark.parametrize('args, words', [
    (['--rig', 'cwru_stand', '--condition', 'outer_race', '--defect-track-offset-m', '0.001'],
     ['--defect-track-offset-m', '--condition ball']),
    (['--rig', 'cwru_stand', '--condition', 'ball', '--defect-track-offset-m', '-0.001'],
     ['--defect-track-offset-m', '>= 0']),
    (['--rig', 'cwru_stand', '--condition', 'ball', '--defect-track-offset-m', '0.01'],
     ['track_offset_m', 'quarter of its circumference']),
    (['--rig', 'no_such_rig'], ['unknown rig name', 'cwru_stand', 'seed_gearbox']),
    (['--rig', 'cwru_stand', '--condition', 'inner_race', '--defect-clock', '6'],
     ['--defect-clock', 'outer_race']),
    (['--rig', 'cwru_stand', '--load-hp', '7'], ['no load setting', "'7 hp'", "'3 hp'"]),
    (['--rig', 'cwru_stand', '--condition', 'ball', '--defect-size-in', '0.6'],
     ['larger than the ball', 'smaller']),
    (['--rig', 'cwru_stand', '--rate-hz', '10000'], ['10000', 'must divide the model rate']),
    (['--rig', 'cwru_stand', '--duration', '-1'], ['--duration']),
    (['--rig', 'cwru_stand', '--bearing', 'middle'],
     ["no bearing 'middle'", 'drive_end, fan_end']),
])
def test_bad_options_exit_2_naming_the_problem(tmp_path, args, words):
    r = _run(*args, '-o', str(tmp_path / 'out'), timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert all(w in r.stderr for w in words), r.stderr[-2000:]
    assert not (tmp_path / 'out').exists()


def test_existing_output_is_kept_unless_forced_and_help_lists_every_option(tmp_path):
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'keep.txt').write_text('x')
    r = _run('--rig', 'cwru_stand', '-o', str(out), timeout=120)
    assert r.returncode == 2 and '--force' in r.stderr and (out / 'keep.txt').exists()
    h = _run('--help', timeout=120)
    assert h.returncode == 0
    for opt in ('--rig', '--list-rigs', '--condition', '--defect-size-in', '--defect-clock',
                '--defect-track-offset-m',
                '--load-hp', '--duration', '--rate-hz', '--model-rate-hz', '--model-mode',
                '--seed', '--force', '-o'):
        assert opt in h.stdout, opt
    ls = _run('--list-rigs', timeout=120)
    assert ls.returncode == 0 and 'cwru_stand' in ls.stdout and 'seed_gearbox' in ls.stdout
