"""rig_calibrate from outside: the CWRU stand's drive-end path fitted to the real healthy record.

A real process (``rig-run bearing_sim rig_calibrate``) on ``normal_0_97.mat`` (48 kHz, 1796 rpm):
it writes a rig file that loads, whose drive-end path the simulation then uses, and a figure.
The fit's quality is its rms log-PSD error over 100 Hz-5.4 kHz (the band the 12 kHz DAQ passes),
against the running median of the real PSD: under 3 dB (the median of the real record's own
10 Hz bins scatters by ~2-3 dB around a smooth curve, so a perfect path model would not do much
better). Bad input: exit 2 and one line naming the problem.
"""
import subprocess
import sys

import pytest
import yaml

from realdata import REAL
from rigtest import ROOT, ros_env

pytestmark = pytest.mark.slow
HEALTHY = REAL / 'cwru' / 'normal_0_97.mat'
FAULTY = REAL / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'
ONE_HP = REAL / 'cwru' / '12k_Drive_End_OR007@6_1_131.mat'      # 1773 rpm


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), 'bearing_sim',
                           'rig_calibrate', *map(str, args)],
                          env=ros_env(), capture_output=True, text=True, timeout=timeout)


def test_cwru_drive_end_path_is_fitted_and_loads(tmp_path):
    out, fig = tmp_path / 'fitted.yaml', tmp_path / 'fit.png'
    r = _run('--rig', 'cwru_stand', '--healthy', HEALTHY, '-o', out, '--figure', fig)
    assert r.returncode == 0, r.stderr
    assert 'rms log-PSD error' in r.stdout
    err_db = float(r.stdout.split('rms log-PSD error')[1].split('dB')[0])
    assert err_db < 3.0
    doc = yaml.safe_load(out.read_text())
    path = next(p for p in doc['paths'] if p['name'] == 'drive_end')
    assert 1 <= len(path['modes']) <= 4
    assert sum(m['participation'] for m in path['modes']) <= 1.0
    assert 'fitted by rig_calibrate' in path['notes']
    # the record's electrical group at 4.14 kHz (twice the mains apart) becomes the path's tonal
    # lines, in 48 kHz streams (the record's rate) only
    lines = {round(ln['frequency_hz'] / 10) * 10: ln for ln in path['lines']}
    assert {4020, 4140, 4260, 4380} <= set(lines)
    assert lines[4140]['stream_rate_hz'] == 48000.0 and 0.3 < lines[4140]['amplitude_m_s2'] < 0.6
    assert fig.stat().st_size > 10_000
    sys.path.insert(0, str(ROOT / 'bearing_sim'))
    from bearing_sim.rig.rig_file import load_rig
    rig = load_rig(str(out))                     # the fitted file is a valid rig file
    assert rig.name == 'cwru_stand'


def test_noise_path_fits_the_noises_modes_and_keeps_the_bearings(tmp_path):
    # --noise-path on the shipped stand (drive end: modes [], the bearing's vibration as its mount
    # gives it): the fitted modes go to noise_modes, the bearing's path stays as the file has it,
    # and the fit is as good as one path for both (under 3 dB, as above)
    out = tmp_path / 'fitted.yaml'
    r = _run('--rig', 'cwru_stand', '--healthy', HEALTHY, '--noise-path', '--duration', '2',
             '-o', out)
    assert r.returncode == 0, r.stderr
    assert "the bearing's path held" in r.stdout and 'noise mode' in r.stdout
    err_db = float(r.stdout.split('rms log-PSD error')[1].split('dB')[0])
    assert err_db < 3.0
    path = yaml.safe_load(out.read_text())['paths'][0]
    assert path['modes'] == []
    assert 1 <= len(path['noise_modes']) <= 4
    assert sum(m['participation'] for m in path['noise_modes']) <= 1.0
    sys.path.insert(0, str(ROOT / 'bearing_sim'))
    from bearing_sim.rig.rig_file import load_rig
    de = load_rig(str(out)).config.paths[0]
    assert de.modes_hz == () and len(de.noise_modes) == len(path['noise_modes'])


def test_order_lines_and_the_lines_that_follow_the_speed(tmp_path):
    # normal_0_97 (1796 rpm) with the 1 hp record (1773 rpm) for the speed: the lines at 161.75
    # and 973.25 Hz move to 159.50 and 961.00 Hz there (0.25 Hz PSD), so they are orders 5.404
    # and 32.51 (to 0.01: one bin over the shaft rate), not fixed lines; 360 and 1440 Hz stay.
    # The harmonics 1x and 4x stand 20-40 dB over their floor in the record: orders 1 and 4
    out = tmp_path / 'fitted.yaml'
    r = _run('--rig', 'cwru_stand', '--healthy', HEALTHY, '--speed-record', ONE_HP,
             '--noise-highpass', '--duration', '2', '-o', out)
    assert r.returncode == 0, r.stderr
    path = yaml.safe_load(out.read_text())['paths'][0]
    orders = {o['order']: o for o in path['orders']}
    assert {1.0, 4.0} <= set(orders)
    assert any(abs(o - 5.404) < 0.01 for o in orders) and any(abs(o - 32.514) < 0.01
                                                              for o in orders)
    assert orders[1.0]['speed_exponent'] == 4.0 and orders[4.0]['speed_exponent'] == 2.0
    fixed = [ln['frequency_hz'] for ln in path['lines']]
    assert 360.0 in fixed and 1440.0 in fixed
    assert not any(150 < hz < 170 or 960 < hz < 980 for hz in fixed)
    # the floor under the shaft lines falls towards low frequencies: a high-pass corner
    # between the shaft rate and the first mode (646 Hz)
    assert 30.0 < path['structural_noise_highpass_hz'] < 646.0


def test_a_bag_that_bag_convert_wrote_gives_the_same_fit(tmp_path):
    # The bag holds the .mat file's samples as float32 and its speed rounded to 1e-6 rpm: the fit
    # is the file's (same simulated source, seed 0) to 0.5 % in mode frequency, gain and noise and
    # 0.005 in damping and participation (what float32 rounding moves a least-squares optimum by).
    from bearing_bag.convert import recording_to_bag
    from bearing_bag.recordings import load_recording
    recording_to_bag(load_recording(HEALTHY), tmp_path / 'healthy_bag')
    paths = []
    for src, name in ((tmp_path / 'healthy_bag', 'bag.yaml'), (HEALTHY, 'mat.yaml')):
        r = _run('--rig', 'cwru_stand', '--healthy', src, '-o', tmp_path / name, '--duration', '2')
        assert r.returncode == 0, r.stderr
        paths.append(yaml.safe_load((tmp_path / name).read_text())['paths'][0])
    bag, mat = paths
    assert len(bag['modes']) == len(mat['modes'])
    for mb, mm in zip(bag['modes'], mat['modes']):
        assert mb['frequency_hz'] == pytest.approx(mm['frequency_hz'], rel=0.005)
        assert mb['damping_ratio'] == pytest.approx(mm['damping_ratio'], abs=0.005)
        assert mb['participation'] == pytest.approx(mm['participation'], abs=0.005)
    assert bag['bearing_gains']['drive_end'] == pytest.approx(mat['bearing_gains']['drive_end'],
                                                              rel=0.005)
    assert bag['structural_noise_m_s2'] == pytest.approx(mat['structural_noise_m_s2'], rel=0.005)


@pytest.mark.parametrize('change, text', [
    ({'--healthy': FAULTY}, "labelled 'outer_race'"),
    ({'--healthy': '/nonexistent.mat'}, 'no such file'),
    ({'--rig': 'no_such_rig'}, 'no_such_rig'),
    ({'--channel': 'vertical'}, 'vertical'),
    ({'--band': ('5000', '100')}, '--band'),
    ({'--speed-record': FAULTY}, 'differ'),            # the same speed as the healthy record
    ({'--speed-record': '/nonexistent.mat'}, 'no such file'),
    ({'--orders': '-1'}, '--orders'),
    ({'--noise-path': (), '--orders-only': ()}, 'give one of them'),
])
def test_bad_input_exits_2_naming_it(tmp_path, change, text):
    opts = {'--rig': 'cwru_stand', '--healthy': HEALTHY, '-o': tmp_path / 'x.yaml', **change}
    argv = [x for k, v in opts.items() for x in ([k, *v] if isinstance(v, tuple) else [k, v])]
    r = _run(*argv, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert text in r.stderr
    assert 'Traceback' not in r.stderr
    assert not (tmp_path / 'x.yaml').exists()
