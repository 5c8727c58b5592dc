"""simulate_dataset: matrix validation, case expansion, determinism, resume, local and Dask
engines.

The bags are real simulations (reduced model, 0.2 s records) written by the real bag writer; the
determinism test compares the sha256 of every file of two independent runs.
"""
import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bearing_sim.dataset import (
    MANIFEST_COLUMNS,
    MatrixError,
    bag_sha256,
    case_seed,
    expand,
    load_matrix,
    parse_matrix,
    read_manifest,
    run_dataset,
)

PKG = Path(__file__).resolve().parents[1]
SMALL = {'dataset_version': 1, 'rig': 'cwru_stand', 'conditions': ['healthy', 'outer_race'],
         'defect_sizes_in': [0.014], 'defect_clocks': [6], 'loads': ['0 hp'], 'seeds': 1,
         'duration_s': 0.2, 'settle_s': 0.1, 'model_mode': 'reduced'}


def _matrix_file(tmp_path, **changes):
    doc = dict(SMALL, **changes)
    p = tmp_path / 'matrix.yaml'
    p.write_text(yaml.safe_dump(doc))
    return p


def _cli(*args):
    """simulate_dataset in its own process, importing the packages from the source tree."""
    from srcpath import PACKAGES, ROOT
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT / p) for p in PACKAGES]
                                        + [env.get('PYTHONPATH', '')])
    r = subprocess.run([sys.executable, '-m', 'bearing_sim.simulate_dataset', *map(str, args)],
                       capture_output=True, text=True, timeout=600, env=env)
    return r.returncode, r.stdout, r.stderr


def _digests(d: Path):
    return {p.relative_to(d).as_posix(): bag_sha256(p) if p.is_dir() else p.read_bytes()
            for p in sorted(d.iterdir()) if not p.name.startswith('.')}


# ---------------------------------------------------------------- the matrix

def test_shipped_cwru_matrix_has_the_cwru_cases():
    cases = expand(load_matrix('cwru_stand'))
    # healthy 1 + inner 3 sizes + outer 3 sizes x 3 clocks + ball 3 sizes x 2 track offsets
    # = 19 faults, x 4 loads x 3 seeds
    assert len(cases) == 19 * 4 * 3
    assert len({c.case_id for c in cases}) == len(cases)
    assert len({c.seed for c in cases}) == len(cases)
    assert all(c.defect_clock is None for c in cases if c.condition != 'outer_race')
    assert {c.defect_clock for c in cases if c.condition == 'outer_race'} == {3.0, 6.0, 12.0}
    assert all(c.defect_diameter_m == 0.0 for c in cases if c.condition == 'healthy')
    assert ({round(c.defect_diameter_m / 2.54e-5, 6) for c in cases if c.condition == 'ball'}
            == {7.0, 14.0, 21.0})
    assert {c.defect_track_offset_m for c in cases if c.condition == 'ball'} == {0.0, 2.0e-3}
    assert all(c.defect_track_offset_m is None for c in cases if c.condition != 'ball')


def test_track_offsets_are_for_ball_spalls_within_the_ball(tmp_path):
    f = tmp_path / 'm.yaml'
    f.write_text('rig: seed_gearbox\nconditions: [outer_race]\ndefect_track_offsets_m: [0.001]\n')
    with pytest.raises(MatrixError, match='ball spalls only.*add ball'):
        load_matrix(f)
    # ER16K ball 7.94 mm: its pole is pi/4 x 7.94 mm = 6.2 mm from the track
    f.write_text('rig: seed_gearbox\nconditions: [ball]\ndefect_track_offsets_m: [0.0, 0.007]\n')
    with pytest.raises(MatrixError, match='defect_track_offsets_m: 0.007 m.*quarter'):
        load_matrix(f)


def test_shipped_seed_matrix_expands():
    cases = expand(load_matrix('seed_gearbox'))
    assert len(cases) == (1 + 3 * 2) * 4 * 2
    assert {c.motor_speed_rpm for c in cases} == {250.0, 500.0, 1000.0, 1500.0}


def test_case_seed_depends_on_the_case_not_its_position():
    a = expand(parse_matrix(dict(SMALL)))
    b = expand(parse_matrix(dict(SMALL, conditions=['outer_race', 'healthy'])))
    assert {c.case_id: c.seed for c in a} == {c.case_id: c.seed for c in b}
    assert case_seed(0, 'x') != case_seed(1, 'x')


@pytest.mark.parametrize('changes, words', [
    ({'rigg': 'x'}, ['unknown field(s) rigg']),
    ({'rig': 'no_such_rig'}, ["rig 'no_such_rig'"]),
    ({'conditions': ['healthy', 'cage']}, ["conditions: 'cage'"]),
    ({'loads': ['5 hp']}, ["loads: '5 hp'", "'0 hp'"]),
    ({'defect_sizes_in': [0.5]}, ['defect_sizes_in', 'not smaller than the ball of SKF_6205_2RS']),
    ({'conditions': ['healthy', 'ball']}, ['defect_clocks is for the outer race only']),
    ({'defect_clocks': [13]}, ['defect_clocks: 13']),
    ({'seeds': 0}, ['seeds: 0']),
    ({'model_mode': 'fast'}, ["model_mode: 'fast'"]),
    ({'duration_s': -1}, ['duration_s: -1']),
    ({'randomise': {'noise_db': [0, 1]}}, ['randomise: unknown field(s) noise_db']),
    ({'randomise': {'noise_floor_db': [5, 1]}}, ['randomise.noise_floor_db: [5, 1]', 'low']),
    ({'randomise': {'resonance_jitter': 0.7}}, ['randomise.resonance_jitter: 0.7']),
])
def test_bad_matrix_is_refused_naming_the_field(tmp_path, changes, words):
    doc = dict(SMALL, **changes)
    with pytest.raises(MatrixError) as exc:
        expand(parse_matrix(doc, 'm.yaml'))
    for w in words:
        assert w in str(exc.value)


def test_cli_bad_matrix_exits_2_before_anything_runs(tmp_path):
    out = tmp_path / 'out'
    code, _, err = _cli(_matrix_file(tmp_path, defect_sizes_in=[0.4]), '-o', out)
    assert code == 2 and 'not smaller than the ball' in err
    assert not out.exists()
    code, _, err = _cli(tmp_path / 'missing.yaml', '-o', out)
    assert code == 2 and 'no such matrix file' in err


def test_cli_help_names_every_option():
    code, out, _ = _cli('--help')
    assert code == 0
    for opt in ('-o', '--workers', '--scheduler', '--dry-run', '--list', '--no-progress',
                'resume'):
        assert opt in out


# ---------------------------------------------------------------- running it

def test_two_runs_give_byte_identical_bags_and_a_full_manifest(tmp_path):
    m = _matrix_file(tmp_path)
    code, _, err = _cli(m, '-o', tmp_path / 'a', '--workers', '2')
    assert code == 0, err
    assert 'cases' in err and 'simulated s/s' in err and 'left' in err
    code, _, err = _cli(m, '-o', tmp_path / 'b', '--workers', '1', '--no-progress')
    assert code == 0, err
    da, db = _digests(tmp_path / 'a'), _digests(tmp_path / 'b')
    assert set(da) == {'manifest.csv', 'normal_0hp_s0', 'OR014@6_0hp_s0'}
    assert da == db
    rows = read_manifest(tmp_path / 'a' / 'manifest.csv')
    assert list(rows[0]) == list(MANIFEST_COLUMNS)
    by = {r['case_id']: r for r in rows}
    assert by['OR014@6_0hp_s0']['fault_label'] == 'OR014@6'
    assert by['OR014@6_0hp_s0']['defect_clock'] == '6'
    assert float(by['OR014@6_0hp_s0']['defect_diameter_m']) == pytest.approx(0.014 * 0.0254)
    assert by['normal_0hp_s0']['condition'] == 'healthy'
    assert float(by['normal_0hp_s0']['motor_speed_rpm']) == 1797.0
    for r in rows:
        assert r['sha256'] == bag_sha256(tmp_path / 'a' / r['file'])
    # the bag holds the labels and 0.2 s of 0.1 s blocks of the three channels
    from bearing_bag.reader import BagReader
    bag = BagReader(tmp_path / 'a' / 'OR014@6_0hp_s0')
    assert bag.custom_data['condition'] == 'outer_race'
    assert bag.custom_data['fault_label'] == 'OR014@6'
    assert bag.custom_data['channels.uniaxial'] == 'drive_end,fan_end,base'
    assert bag.topics['/accel/uniaxial'].message_count == 2

def test_resume_skips_complete_cases_and_redoes_a_half_written_one(tmp_path):
    m = load_matrix(_matrix_file(tmp_path))
    cases = expand(m)
    out = tmp_path / 'out'
    res = run_dataset(cases, out, workers=1)
    assert not any(r.error for r in res)
    good = bag_sha256(out / 'OR014@6_0hp_s0')
    # interrupted: one bag half-written (its completion record missing, a file cut short)
    (out / '.cases' / 'OR014@6_0hp_s0.json').unlink()
    mcap = next((out / 'OR014@6_0hp_s0').glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:1000])
    (out / 'manifest.csv').unlink()
    res = run_dataset(cases, out, workers=1)
    by = {r.case_id: r for r in res}
    assert by['normal_0hp_s0'].skipped and not by['OR014@6_0hp_s0'].skipped
    assert bag_sha256(out / 'OR014@6_0hp_s0') == good
    with open(out / 'manifest.csv', newline='') as fh:
        assert len(list(csv.DictReader(fh))) == 2
    # a changed matrix on the same folder is refused, naming the folder
    changed = expand(parse_matrix(dict(SMALL, duration_s=0.3)))
    with pytest.raises(MatrixError, match='other settings'):
        run_dataset(changed, out, workers=1)


@pytest.mark.slow
def test_dask_cluster_gives_the_local_bags(tmp_path):
    """A real Dask cluster (scheduler + one worker process on loopback) started by the test."""
    distributed = pytest.importorskip('distributed')
    m = _matrix_file(tmp_path)
    code, _, err = _cli(m, '-o', tmp_path / 'local', '--workers', '1', '--no-progress')
    assert code == 0, err
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        code, _, err = _cli(m, '-o', tmp_path / 'dask', '--scheduler', cluster.scheduler_address,
                            '--no-progress')
    assert code == 0, err
    assert _digests(tmp_path / 'dask') == _digests(tmp_path / 'local')


def test_unreachable_scheduler_exits_2_naming_it(tmp_path):
    code, _, err = _cli(_matrix_file(tmp_path), '-o', tmp_path / 'o', '--scheduler',
                        'tcp://127.0.0.1:9', '--scheduler-timeout', '2')
    assert code == 2 and "cannot reach the Dask scheduler 'tcp://127.0.0.1:9'" in err


def test_a_changed_rig_file_is_a_changed_case(tmp_path):
    from bearing_sim.rig.rig_file import rigs_dir
    rig = tmp_path / 'stand.yaml'
    rig.write_text((rigs_dir() / 'cwru_stand.yaml').read_text())
    doc = dict(SMALL, rig=str(rig), conditions=['healthy'])
    doc.pop('defect_sizes_in')
    doc.pop('defect_clocks')
    out = tmp_path / 'out'
    assert not any(r.error for r in run_dataset(expand(parse_matrix(doc)), out, workers=1))
    assert read_manifest(out / 'manifest.csv')[0]['rig_sha256'] == __import__('hashlib').sha256(
        rig.read_bytes()).hexdigest()
    text = rig.read_text()
    changed = re.sub(r'structural_noise_m_s2: ([0-9.]+)',
                     lambda m: f'structural_noise_m_s2: {float(m[1]) + 0.1}', text, count=1)
    assert changed != text
    rig.write_text(changed)
    with pytest.raises(MatrixError, match='another version of the rig file'):
        run_dataset(expand(parse_matrix(doc)), out, workers=1)


def test_shipped_seed_gearbox_matrix_runs(tmp_path):
    """Two cases of the shipped seed-gearbox matrix, shortened: the speed axis reaches the bag."""
    doc = yaml.safe_load((PKG / 'config' / 'datasets' / 'seed_gearbox.yaml').read_text())
    doc.update(conditions=['outer_race'], defect_sizes_m=[0.001], motor_speeds_rpm=[500, 1500],
               seeds=1, duration_s=0.2, settle_s=0.1)
    res = run_dataset(expand(parse_matrix(doc, 'seed_gearbox.yaml')), tmp_path, workers=1)
    assert not any(r.error for r in res), [r.error for r in res]
    rows = {r['case_id']: r for r in read_manifest(tmp_path / 'manifest.csv')}
    # 1 mm = 0.039 in: CWRU-style label OR039@6
    assert set(rows) == {'OR039@6_nominal_500rpm_s0', 'OR039@6_nominal_1500rpm_s0'}
    # the monitored shaft turns at the motor speed / 2.5 (the first stage, 32:80)
    for r in rows.values():
        assert float(r['shaft_speed_rpm']) == pytest.approx(float(r['motor_speed_rpm']) * 32 / 80,
                                                            rel=1e-9)


def test_sigterm_stops_the_run_and_a_second_run_finishes_it_with_the_same_bags(tmp_path):
    """A real interruption: SIGTERM to simulate_dataset while its two workers write bags."""
    import signal
    import time
    # 16 cases of 1.1 simulated s: > 1 s of work left when the first case is complete,
    # even at 15 s/s
    m = _matrix_file(tmp_path, conditions=['healthy', 'inner_race', 'outer_race', 'ball'],
                     loads=['0 hp', '1 hp', '2 hp', '3 hp'], duration_s=1.0)
    from srcpath import PACKAGES, ROOT
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / p) for p in PACKAGES]
                                                      + [os.environ.get('PYTHONPATH', '')]))
    out = tmp_path / 'out'
    proc = subprocess.Popen([sys.executable, '-m', 'bearing_sim.simulate_dataset', str(m), '-o',
                             str(out),
                             '--workers', '2'], stderr=subprocess.PIPE, text=True, env=env)
    t_end = time.monotonic() + 300
    while time.monotonic() < t_end and not any((out / '.cases').glob('*.json')):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'interrupted' in err and 'Run the same command again to resume' in err
    done = len(list((out / '.cases').glob('*.json')))
    assert 1 <= done < 16, err
    code, stdout, err = _cli(m, '-o', out, '--workers', '2')
    assert code == 0, err
    assert f'16 of 16 cases in {out} ({done} were already there)' in stdout
    code, _, err = _cli(m, '-o', tmp_path / 'clean', '--workers', '1', '--no-progress')
    assert code == 0, err
    assert _digests(out) == _digests(tmp_path / 'clean')
    assert not (out / '.partial').exists()

HEALTHY = dict({k: v for k, v in SMALL.items() if not k.startswith('defect_')},
               conditions=['healthy'])


def test_randomised_cases_draw_from_their_seed_within_the_ranges():
    doc = dict(SMALL, randomise={'noise_floor_db': [0.0, 20.0], 'path_gain_db': [-6.0, 6.0],
                                 'resonance_jitter': 0.1}, seeds=8)
    cases = expand(parse_matrix(doc, 'm.yaml'))
    again = expand(parse_matrix(doc, 'm.yaml'))
    assert [(c.noise_floor_db, c.path_gain_db, c.resonance_scale) for c in cases] == \
        [(c.noise_floor_db, c.path_gain_db, c.resonance_scale) for c in again]
    assert all(0.0 <= c.noise_floor_db <= 20.0 and -6.0 <= c.path_gain_db <= 6.0
               and 0.9 <= c.resonance_scale <= 1.1 for c in cases)
    # every case its own draw
    assert len({c.noise_floor_db for c in cases}) == len(cases)
    # not randomised: the rig file's values
    plain = expand(parse_matrix(SMALL, 'm.yaml'))
    assert {(c.noise_floor_db, c.path_gain_db, c.resonance_scale) for c in plain} == \
        {(0.0, 0.0, 1.0)}


def test_randomised_rig_scales_noise_gain_and_modes():
    import dataclasses

    from bearing_sim.dataset import randomised_rig
    from bearing_sim.rig.rig_file import load_rig
    rig = load_rig('cwru_stand')
    (case,) = expand(parse_matrix(dict(HEALTHY), 'm.yaml'))
    assert randomised_rig(rig, case) is rig
    c = dataclasses.replace(case, noise_floor_db=20.0, path_gain_db=-6.0, resonance_scale=1.1)
    r = randomised_rig(rig, c)
    for p, q in zip(rig.config.paths, r.config.paths):
        assert q.structural_noise_m_s2 == pytest.approx(10.0 * p.structural_noise_m_s2)
        assert q.bearing_gain == pytest.approx(10 ** (-6.0 / 20) * p.bearing_gain)
        assert q.modes_hz == pytest.approx(tuple(1.1 * f for f in p.modes_hz))
        assert q.lines == p.lines                # electrical lines: after the sensor, not the path


def test_a_raised_noise_floor_raises_a_healthy_record_by_its_db(tmp_path):
    import dataclasses

    import numpy as np

    from bearing_sim.dataset import randomised_rig, run_case
    from bearing_sim.record import RecordSettings, simulate_recording
    from bearing_sim.rig.rig_file import load_rig
    (case,) = expand(parse_matrix(dict(HEALTHY, duration_s=0.5), 'm.yaml'))
    loud = dataclasses.replace(case, case_id=case.case_id + '_loud', noise_floor_db=20.0)
    rig = load_rig('cwru_stand')
    powers = []
    for c in (case, loud):
        rec = simulate_recording(randomised_rig(rig, c), RecordSettings(
            condition='healthy', load='0 hp', duration_s=0.5, settle_s=0.1, seed=c.seed,
            model_mode='reduced'))
        st = rec.streams[0]
        powers.append(np.var(st.data_m_s2[st.channel_names.index('drive_end')]))
    # the healthy drive-end channel: the structural noise through the modes, and the electrical
    # lines of a 12 kHz stream (rms amplitudes in the rig file) and the shaft-order lines (rms at
    # the housing, through the modes' |T|, at the reference speed = the 0 hp speed), which do
    # not scale; the healthy bearing's own vibration and the sensor noise are small beside them
    from bearing_sim.rig.housing import housing_transmissibility
    de = next(p for p in rig.config.paths if p.name == 'drive_end')
    p_lines = sum(a * a for f, a, rate in de.lines if rate in (0.0, 12000.0))
    shaft_hz = rig.shaft_speed_rpm('0 hp') / 60.0
    p_lines += sum(a * a * abs(housing_transmissibility(
        o * shaft_hz, de.modes_hz, de.damping, de.participation)) ** 2 for o, a, _ in de.orders)
    expect = (powers[0] - p_lines) * 10 ** (20.0 / 10) + p_lines
    assert 10 * np.log10(powers[1] / powers[0]) == pytest.approx(
        10 * np.log10(expect / powers[0]), abs=0.3)
    # run_case simulates the randomised rig and states the draw in the manifest row
    rows = [run_case(c, tmp_path).row for c in (case, loud)]
    assert rows[1]['noise_floor_db'] == '20.0' and rows[0]['noise_floor_db'] == '0.0'
    assert rows[0]['sha256'] != rows[1]['sha256']
