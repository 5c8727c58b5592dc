"""Rig files: the shipped seed rig is today's explicit configuration bit for bit, the CWRU stand
loads with its per-position paths, and every invalid field is named by its dotted path."""
import copy
import math

import numpy as np
import pytest
import yaml

from bearing_sim.model import BearingModel, Defect, ModelConfig
from bearing_sim.rig.chain import RigChain, RigConfig
from bearing_sim.rig.errors import RigFileError
from bearing_sim.rig.rig_file import (
    clock_to_angle_rad,
    load_rig,
    parse_rig,
    rig_names,
    rigs_dir,
    shipped_listing,
)


def _run(cfg: RigConfig, model_kw: dict, blocks: int = 3):
    """Model + chain block by block at a speed ramp: the simulation node's library path."""
    chain = RigChain(cfg)
    model = BearingModel(ModelConfig(output_rate_hz=cfg.model_rate_hz, **model_kw))
    out = []
    for k in range(blocks):
        t0 = k * cfg.block_duration_s
        kt = np.array([t0, t0 + cfg.block_duration_s])
        kw = 60.0 + 5.0 * kt
        w = 60.0 + 5.0 * (t0 + np.arange(chain.n_model) / cfg.model_rate_hz)
        out.append(chain.process(model.advance(chain.n_model, kt, kw).accel_m_s2, w))
    return out


def test_shipped_rigs_are_listed():
    assert {'seed_gearbox', 'cwru_stand'} <= set(rig_names())
    assert (rigs_dir() / 'seed_gearbox.yaml').is_file()


def test_the_list_of_a_tool_names_each_shipped_rig_with_its_description_then_the_folder():
    lines = shipped_listing('rigs', load_rig).splitlines()
    assert lines[:-1] == [f'{n}: {load_rig(n).description}' for n in rig_names()]
    assert lines[-1] == f'(in {rigs_dir()})'


def test_seed_rig_file_gives_bit_identical_streams():
    """The seed rig file's chain and model produce exactly (==, not approx) the arrays of the
    explicit configuration the simulation used before rig files (RigConfig() and the node's
    parameter defaults: ER16K, 500 N, ModelConfig's mount), for the same seed."""
    rig = load_rig('seed_gearbox')
    assert rig.config == RigConfig()
    defect = Defect(kind='outer_race', diameter_m=2e-3, depth_m=2e-4, angle_rad=-math.pi / 2)
    a = _run(RigConfig(seed=4), dict(bearing='ER16K', radial_load_n=500.0, defect=defect, seed=4,
                                     mode='reduced'))
    cfg = RigConfig(**{**rig.config.__dict__, 'seed': 4})
    b = _run(cfg, dict(bearing=rig.monitored.catalog, radial_load_n=rig.load().radial_load_n,
                       defect=defect, seed=4, mode='reduced', **rig.mount()))
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for sid in x:
            assert x[sid].dtype == np.float32 and np.array_equal(x[sid], y[sid]), sid
    assert rig.load().motor_speed_rpm == 1500.0 and rig.shaft_speed_rpm() == 600.0


def test_cwru_stand_positions_see_different_paths():
    rig = load_rig('cwru_stand')
    cfg = rig.config
    assert cfg.gearbox.stages == () and cfg.gearbox.motor_ratio == 1.0
    assert [p.name for p in cfg.paths] == ['drive_end', 'fan_end', 'base']
    assert rig.channel_bearings() == {'drive_end': 'SKF_6205_2RS', 'fan_end': 'SKF_6203_2RS'}
    assert [rig.shaft_speed_rpm(f'{hp} hp') for hp in range(4)] == [1797.0, 1772.0, 1750.0, 1730.0]
    (s,) = cfg.streams
    assert s.channel_axes == ['+z'] * 3 and s.rate_hz == 12000.0
    chain = RigChain(RigConfig(**{**cfg.__dict__, 'sensor_noise': False, 'paths': tuple(
        type(p)(**{**p.__dict__, 'structural_noise_m_s2': 0.0}) for p in cfg.paths)}))
    t = np.arange(chain.n_model) / cfg.model_rate_hz
    # 3 kHz vertical
    bearing = np.stack([np.zeros_like(t), 10.0 * np.sin(2 * np.pi * 3000.0 * t)], axis=1)
    x = chain.process(bearing, np.full(chain.n_model, 188.0))['uniaxial'][:, 600:]
    rms = x.std(axis=1)
    assert rms[0] > 3 * rms[1] > 0 and rms[1] > rms[2] > 0     # the bearing is under drive_end
    # a fan-end fault: the other bearing
    fe = rig.simulating('fan_end')
    assert (fe.monitored.catalog == 'SKF_6203_2RS'
            and [p.bearing_gain for p in fe.config.paths] == [0.1, 0.5, 0.05])
    # drive end: rig_calibrate's fit
    assert [p.bearing_gain for p in cfg.paths] == [0.997, 0.1, 0.05]
    with pytest.raises(ValueError,
                       match="no bearing 'motor_end'; its bearings: drive_end, fan_end"):
        rig.simulating('motor_end')


def test_bearing_gain_is_the_monitored_bearings_share():
    doc = _edit('paths[0].bearing_gains', KeyError)
    doc['paths'][0]['bearing_gain'] = 0.7
    assert parse_rig(doc).config.paths[0].bearing_gain == 0.7
    doc['paths'][0]['bearing_gains'] = {'intermediate': 0.7}
    with pytest.raises(RigFileError, match='not both'):
        parse_rig(doc)


def test_clock_positions():
    assert clock_to_angle_rad(6) == pytest.approx(-math.pi / 2)       # load zone centre
    assert clock_to_angle_rad(3) == pytest.approx(0.0)
    assert math.sin(clock_to_angle_rad(12)) == pytest.approx(1.0)       # top


def _seed_doc():
    return yaml.safe_load((rigs_dir() / 'seed_gearbox.yaml').read_text())


def _edit(path, value):
    doc = copy.deepcopy(_seed_doc())
    node, keys = doc, path.replace(']', '').replace('[', '.').split('.')
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    if value is KeyError:
        del node[keys[-1]]
    else:
        node[int(keys[-1]) if keys[-1].isdigit() else keys[-1]] = value
    return doc


@pytest.mark.parametrize('path, value, field, words', [
    ('paths[0].modes[0].dampin', 0.03, 'paths[0].modes[0].dampin',
     ['unknown field', "did you mean 'damping_ratio'"]),
    ('drivetrain.stagez', [], 'drivetrain.stagez', ['unknown field']),
    ('paths[0].modes[1].frequency_hz', 30000.0, 'paths[0].modes[1].frequency_hz',
     ['out of range', 'Hz']),
    ('paths[0].modes[0].damping_ratio', 1.5, 'paths[0].modes[0].damping_ratio', ['out of range']),
    ('load.settings[0].radial_load_n', -5.0, 'load.settings[0].radial_load_n',
     ['out of range', 'N']),
    ('load.settings[0].motor_speed_rpm', '1500 rpm', 'load.settings[0].motor_speed_rpm',
     ['not a finite number']),
    ('streams[1].sensor_model', 'IMI_999', 'streams[1].sensor_model',
     ['not one of', 'IMI_608A11']),
    ('streams[1].rate_hz', 30000.0, 'streams[1].rate_hz', ['must divide the model rate']),
    ('streams[0].channels[0].position', 'lid', 'streams[0].channels[0].position', ["'housing'"]),
    ('bearings[0].catalog', 'NOPE', 'bearings[0].catalog', ['not in the bearing catalog']),
    ('bearings[0].monitored', False, 'bearings', ['exactly one']),
    ('paths[0].bearing_gains', {'intermediat': 1.0}, 'paths[0].bearing_gains.intermediat',
     ["'intermediate'"]),
    ('drivetrain.shaft_1x_m_s2', [0.2, 0.3], 'drivetrain.shaft_1x_m_s2', ['give 3 amplitudes']),
    ('drivetrain.stages', [[32, 80], [48, 5]], 'drivetrain.stages[1][1]', ['out of range']),
    ('drivetrain.monitored_shaft', 'lay', 'drivetrain.monitored_shaft', ['not one of the shafts']),
    ('load.default', 'heavy', 'load.default', ['nominal']),
    ('name', KeyError, 'name', ['missing']),
    ('rig_file_version', 2, 'rig_file_version', ['version 1']),
    ('paths[0].lines', [{'frequency_hz': 30000.0, 'amplitude_m_s2': 0.1}],
     'paths[0].lines[0].frequency_hz', ['out of range', 'Hz']),
    ('paths[0].lines', [{'frequency_hz': 100.0, 'amplitude_m_s2': -0.1}],
     'paths[0].lines[0].amplitude_m_s2', ['out of range', 'm/s^2']),
    ('paths[0].lines', [{'frequency_hz': 100.0, 'amplitude': 0.1}], 'paths[0].lines[0].amplitude',
     ['unknown field', "did you mean 'amplitude_m_s2'"]),
    ('paths[0].orders', [{'ordr': 1.0, 'amplitude_m_s2': 0.1}], 'paths[0].orders[0].ordr',
     ['unknown field', "did you mean 'order'"]),
    ('paths[0].orders', [{'amplitude_m_s2': 0.1}], 'paths[0].orders[0].order', ['missing']),
    ('paths[0].orders', [{'order': 0.0, 'amplitude_m_s2': 0.1}], 'paths[0].orders[0].order',
     ['out of range', '> 0']),
    ('paths[0].orders', [{'order': 1.0, 'amplitude_m_s2': -0.1}],
     'paths[0].orders[0].amplitude_m_s2', ['out of range', 'm/s^2']),
    ('paths[0].orders', [{'order': 1.0, 'amplitude_m_s2': 0.1, 'speed_exponent': 7}],
     'paths[0].orders[0].speed_exponent', ['out of range', '<= 6']),
    ('paths[0].orders', [{'order': 1.0, 'amplitude_m_s2': 0.1, 'shaft': 'lay'}],
     'paths[0].orders[0].shaft', ['not one of the shafts', 'intermediate']),
    ('paths[0].orders', {'order': 1.0}, 'paths[0].orders', ['must be a list']),
    ('paths[0].structural_noise_highpass_hz', -1.0, 'paths[0].structural_noise_highpass_hz',
     ['out of range', 'Hz']),
    ('defect.track_offset_m', -1e-3, 'defect.track_offset_m', ['out of range', 'm']),
    ('defect.track_ofset_m', 1e-3, 'defect.track_ofset_m',
     ['unknown field', "did you mean 'track_offset_m'"]),
    ('bearings[0].mount.operating_clearance_m', -5e-5, 'bearings[0].mount.operating_clearance_m',
     ['out of range', 'm']),
    ('paths[0].noise_modes', [{'frequency_hz': 30000.0, 'damping_ratio': 0.1,
                               'participation': 0.5}],
     'paths[0].noise_modes[0].frequency_hz', ['out of range', 'Hz']),
    ('paths[0].noise_modes', [{'frequency_hz': 600.0, 'damping_ratio': 0.1, 'participation': 0.7},
                              {'frequency_hz': 3000.0, 'damping_ratio': 0.1,
                               'participation': 0.7}],
     'paths[0].noise_modes', ['sum to 1.4', 'sum <= 1']),
    ('paths[0].noise_modes', [{'frequency_hz': 600.0, 'damping': 0.1, 'participation': 0.5}],
     'paths[0].noise_modes[0].damping', ['unknown field', "did you mean 'damping_ratio'"]),
])
def test_invalid_fields_are_named_by_their_dotted_path(path, value, field, words):
    with pytest.raises(RigFileError) as e:
        parse_rig(_edit(path, value), 'test.yaml')
    assert e.value.field == field, str(e.value)
    assert all(w in str(e.value) for w in words), str(e.value)
    assert str(e.value).startswith(f'rig file test.yaml: {field}: ')


def test_unknown_rig_name_lists_the_shipped_rigs(tmp_path):
    with pytest.raises(RigFileError,
                       match='unknown rig name; shipped rigs: .*cwru_stand.*seed_gearbox'):
        load_rig('cwru')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: [unclosed\n')
    with pytest.raises(RigFileError, match='cannot read it as YAML'):
        load_rig(str(bad))


def _line_rms(x, fs, hz):
    """rms [m/s^2] of the sinusoid at ``hz`` in ``x`` (least squares on sin and cos)."""
    t = np.arange(x.size) / fs
    a = np.stack([np.sin(2 * np.pi * hz * t), np.cos(2 * np.pi * hz * t), np.ones_like(t)], axis=1)
    c = np.linalg.lstsq(a, x, rcond=None)[0]
    return math.hypot(c[0], c[1]) / math.sqrt(2)


@pytest.mark.parametrize('rate', [12000.0, 48000.0])
def test_tonal_lines_reach_their_streams_only(rate):
    # cwru_stand's drive-end path: a 360 Hz line in any stream, the 4.14 kHz group in 48 kHz
    # streams only; no bearing, no noise: what the channel shows is the lines, at their rms
    # (the DAQ filter passes both within 1 %: passband flat to 0.45 x the stream rate)
    cfg = load_rig('cwru_stand').config
    cfg = RigConfig(**{**cfg.__dict__, 'sensor_noise': False, 'streams': tuple(
        type(s)(**{**s.__dict__, 'rate_hz': rate}) for s in cfg.streams), 'paths': tuple(
        type(p)(**{**p.__dict__, 'structural_noise_m_s2': 0.0, 'orders': ()})
        for p in cfg.paths)})
    chain = RigChain(cfg)
    zero = np.zeros((chain.n_model, 2))
    out = np.concatenate(
        [chain.process(zero, np.full(chain.n_model, 188.0))['uniaxial'] for _ in range(4)], axis=1)
    x, fan = (out[c, out.shape[1] // 4:].astype(float) for c in (0, 1))
    assert _line_rms(x, rate, 360.0) == pytest.approx(0.1126, rel=0.01)
    if rate == 48000.0:
        assert _line_rms(x, rate, 4140.0) == pytest.approx(0.416, rel=0.01)
    else:
        assert _line_rms(x, rate, 4140.0) < 1e-4
    assert _line_rms(fan, rate, 360.0) < 1e-4          # the fan-end position has none


def test_an_order_line_above_the_model_nyquist_is_refused():
    # 1000 x the seed's input shaft (2.5 x the 600 rpm intermediate: 25 kHz) at a 40 kHz model
    doc = _edit('paths[0].orders', [{'order': 1000.0, 'amplitude_m_s2': 0.1, 'shaft': 'input'}])
    doc['model_rate_hz'] = 40000.0
    for s in doc['streams']:
        s['rate_hz'] = 20000.0 if s['rate_hz'] < 40000.0 else 40000.0
    with pytest.raises(RigFileError) as e:
        parse_rig(doc, 'test.yaml')
    assert e.value.field == 'paths[0].orders[0].order', str(e.value)
    assert 'above model_rate_hz/2 = 20000 Hz' in str(e.value) and 'lower order' in str(e.value)


@pytest.mark.parametrize('catalog', ['ER16K', 'SKF_6203_2RS', 'SKF_6205_2RS'])
def test_the_rig_file_takes_the_operating_clearances_the_model_takes(catalog):
    """One range, the model's, for each bearing's balls: a clearance the model refuses is refused
    when the rig file loads, naming the field (a fixed range in metres took 8e-5 m for the
    6203, whose model refuses more than 1 % of its 6.75 mm ball)."""
    from bearing_common.catalog import load_bearing
    d = load_bearing(catalog).element_diameter_m
    for value in (-0.003 * d, -0.002 * d, 0.009 * d, 0.011 * d):
        doc = _edit('bearings[0].catalog', catalog)
        doc['bearings'][0].setdefault('mount', {})['operating_clearance_m'] = value
        try:
            ModelConfig(bearing=catalog, operating_clearance_m=value)
            model_takes = True
        except ValueError:
            model_takes = False
        if model_takes:
            parse_rig(doc, 'test.yaml')
        else:
            with pytest.raises(RigFileError) as e:
                parse_rig(doc, 'test.yaml')
            assert e.value.field == 'bearings[0].mount.operating_clearance_m', str(e.value)
        assert model_takes == (-0.0025 * d <= value <= 0.01 * d)
