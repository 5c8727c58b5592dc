"""Gearbox lines, housing resonance, sensor models, DAQ decimation and the whole chain,
each against its closed-form physics."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from bearing_sim.rig.chain import RigChain, RigConfig, StructuralPath, axis_label, default_streams
from bearing_sim.rig.errors import RigConfigError
from bearing_sim.rig.gearbox import Gearbox, drivetrain_vibration, number_of_phases
from bearing_sim.rig.housing import HousingModes, housing_transmissibility
from bearing_sim.rig.resample import DaqDecimator, numtaps_for
from bearing_sim.rig.sensors import (
    SENSOR_MODELS,
    Accelerometer,
    sensor_model,
    sensor_response,
    sensor_sos,
)
from bearing_sim.rig.speed_track import ShaftSpeedTrack

FS = 51200.0


def _line_amplitude(x, fs, f):
    """Peak amplitude of the line at f [Hz] (x holds an integer number of its periods)."""
    n = x.size
    k = int(round(f * n / fs))
    return 2 * abs(np.fft.rfft(x)[k]) / n


def test_gearbox_ratios_and_mesh_orders():
    g = Gearbox.from_teeth([32, 80, 48, 72])
    # seed: motor 1500 -> shaft 600 rpm
    assert g == Gearbox() and g.first_stage_ratio == g.motor_ratio == 2.5
    assert g.shaft_orders()['output'] == pytest.approx(48 / 72)
    assert g.mesh_orders() == (80.0, 48.0)   # mesh 1 = z1 f_in = z2 f_int
    with pytest.raises(ValueError, match='z3'):
        Gearbox.from_teeth([32, 80, 4, 72])


def test_direct_drive_and_other_monitored_shafts():
    d = Gearbox.from_teeth([])                       # the CWRU stand: the motor
                                                     # shaft carries the bearings
    assert d.shaft_names == ('motor',) and d.motor_ratio == 1.0 and d.mesh_orders() == ()
    o = Gearbox(((20, 60),), monitored_shaft=1)      # one 3:1 stage, bearing on the output shaft
    assert o.motor_ratio == 3.0 and o.mesh_orders() == (60.0,)   # mesh = z_driven f_output
    i = Gearbox(((20, 60),), monitored_shaft=0)      # the same, bearing on the input shaft
    assert (i.shaft_orders() == {'input': 1.0, 'output': pytest.approx(1 / 3)}
            and i.mesh_orders() == (20.0,))
    with pytest.raises(RigConfigError, match='monitored shaft 2'):
        Gearbox(((20, 60),), monitored_shaft=2)


def test_drivetrain_lines_sit_at_shaft_orders_and_mesh_with_sidebands():
    g = Gearbox()
    f_int = 10.0                                   # 600 rpm
    w = 2 * np.pi * f_int
    # 3 s: 1/3 Hz bins, every line (6.67 Hz output shaft too) on a bin
    n = int(3 * FS)
    t = np.arange(n) / FS
    ph = np.zeros(number_of_phases(3, 3))
    x = drivetrain_vibration(w * t, np.full(n, w), g, (0.05, 0.08, 0.04), 3, (0.5, 0.3), 3, 0.2, w,
                             ph)
    # Intermediate shaft 1x: 0.08 in x and in y (rotating: full amplitude on each radial axis).
    assert _line_amplitude(x[:, 0], FS, 10.0) == pytest.approx(0.08, rel=1e-3)
    assert _line_amplitude(x[:, 1], FS, 10.0) == pytest.approx(0.08, rel=1e-3)
    # Input shaft 1x at 25 Hz (x 2.5): 0.05; output shaft 1x at 10 x 48/72 = 6.667 Hz: 0.04.
    assert _line_amplitude(x[:, 1], FS, 25.0) == pytest.approx(0.05, rel=1e-3)
    assert _line_amplitude(x[:, 1], FS, 20.0 / 3) == pytest.approx(0.04, rel=1e-3)
    # Mesh 1 at 80 x 10 = 800 Hz along its line of action (cos 20 deg in x), sidebands at
    # +-10 Hz and +-25 Hz with (modulation / 2) of the carrier each.
    carrier = 0.5 * math.cos(math.radians(20))
    assert _line_amplitude(x[:, 0], FS, 800.0) == pytest.approx(carrier, rel=1e-3)
    for sb in (790.0, 810.0, 775.0, 825.0):
        assert _line_amplitude(x[:, 0], FS, sb) == pytest.approx(0.1 * carrier, rel=1e-3)
    # Mesh 2 at 48 x 10 = 480 Hz.
    assert _line_amplitude(x[:, 1], FS, 480.0) == pytest.approx(0.3 * math.sin(math.radians(160)),
                                                                rel=1e-3)
    # Inertial scaling: half the speed -> a quarter of the acceleration.
    x2 = drivetrain_vibration(w / 2 * t, np.full(n, w / 2), g, (0.05, 0.08, 0.04), 3, (0.5, 0.3),
                              3, 0.2, w, ph)
    assert _line_amplitude(x2[:, 0], FS, 400.0) == pytest.approx(carrier / 4, rel=1e-3)


def test_housing_resonance_matches_its_analog_transmissibility():
    modes, zeta, p = (3200.0, 7400.0), (0.04, 0.03), (0.6, 0.3)
    h = HousingModes(modes, zeta, p, FS, n_dirs=1)
    # Steady-state gain of sines, measured through the streaming filter. The bilinear transform
    # is pre-warped at each mode: peaks exact (1 %); below the first mode within 2 %. (Between
    # and above the modes the frequency warping moves the skirts by up to ~10 %: not asserted.)
    for f, tol in ((100.0, 0.02), (1000.0, 0.02), (2000.0, 0.02), (3200.0, 0.01), (7400.0, 0.01)):
        n = int(FS)
        x = np.sin(2 * np.pi * f * np.arange(2 * n) / FS)[:, None]
        y = h.process(x)[n:, 0]
        expected = abs(housing_transmissibility(f, modes, zeta, p))
        assert _line_amplitude(y, FS, f) == pytest.approx(expected, rel=tol), f
    # At its resonance a mode amplifies by about p / (2 zeta) + 1 (the base motion).
    assert abs(housing_transmissibility(3200.0, modes[:1], zeta[:1], p[:1])) == pytest.approx(
        math.hypot(1, 0.6 / (2 * 0.04)), rel=1e-3)
    with pytest.raises(ValueError, match='sum to <= 1'):
        HousingModes((1000.0, 2000.0), (0.05, 0.05), (0.7, 0.7), FS)


@pytest.mark.parametrize('name', sorted(SENSOR_MODELS))
def test_sensor_frequency_response_meets_its_datasheet_tolerance(name):
    m = sensor_model(name)
    if name == 'PCB_356A17':      # +-5 % from 0.5 Hz to 3 kHz
        f, tol = np.array([0.5, 1.0, 100.0, 1000.0, 3000.0]), 0.05
    else:                          # +-3 dB from 0.5 Hz to 10 kHz
        f, tol = np.array([0.5, 1.0, 100.0, 5000.0, 10000.0]), None
    # The digital filter the rig runs (internal rate 51.2 kHz) meets the datasheet tolerance...
    _, hd = signal.sosfreqz(sensor_sos(m, FS), worN=f, fs=FS)
    if tol is not None:
        assert np.all(np.abs(np.abs(hd) - 1) <= tol), np.abs(hd)
    else:   # -3 dB corner exactly at 0.5 Hz: allow the 0.01 dB of 20 log10(1/sqrt(2))
        assert np.all(np.abs(20 * np.log10(np.abs(hd))) <= 3.02), np.abs(hd)
    # ...and matches the analog model at low frequency (0.5 %) and at the resonance (1 %:
    # the bilinear transform is pre-warped there).
    fa = np.array([0.5, 10.0, 1000.0, m.resonance_hz])
    _, hd = signal.sosfreqz(sensor_sos(m, FS), worN=fa, fs=FS)
    ratio = np.abs(hd) / np.abs(sensor_response(fa, m))
    assert np.all(np.abs(ratio - 1) <= [5e-3, 5e-3, 5e-3, 1e-2]), ratio


def test_sensor_noise_has_the_datasheet_resolution_in_its_band():
    m = sensor_model('IMI_608A11')
    acc = Accelerometer(m, [(0, 1, 0)], FS, noise=True, seed=1)
    y = acc.process(np.zeros((int(4 * FS), 3)))[:, 0]
    f, pxx = signal.welch(y, FS, nperseg=8192)
    band = (f >= 1.0) & (f <= 10e3)
    rms = math.sqrt(np.trapezoid(pxx[band], f[band]))
    assert rms == pytest.approx(m.noise_rms_m_s2, rel=0.05)   # 350 ug rms over 1 Hz - 10 kHz


def test_sensor_gain_cross_axis_and_clipping():
    m = sensor_model('PCB_356A17')
    acc = Accelerometer(m, [(1, 0, 0)], FS, sensitivity_error=0.03, noise=False)
    n = int(FS)
    t = np.arange(2 * n) / FS
    x = np.zeros((2 * n, 3))
    x[:, 0] = np.sin(2 * np.pi * 100 * t)          # 1 m/s^2 along the axis
    x[:, 1] = 10 * np.sin(2 * np.pi * 160 * t)     # 10 m/s^2 across it
    y = acc.process(x)[n:, 0]
    # +3 % sensitivity
    assert _line_amplitude(y, FS, 100.0) == pytest.approx(1.03, rel=2e-3)
    assert _line_amplitude(y, FS, 160.0) == pytest.approx(10 * m.cross_axis * 1.03, rel=5e-3)
    big = Accelerometer(m, [(1, 0, 0)], FS, noise=False).process(np.full((1000, 3), 500.0))
    assert np.max(np.abs(big)) <= m.range_m_s2                # +-10 g range


def test_daq_decimator_passes_the_band_rejects_aliases_and_reports_its_delay():
    taps = numtaps_for(2)
    d = DaqDecimator(2, taps, 1)
    n = int(FS)
    i = np.arange(2 * n)
    for f, expected in ((1000.0, 1.0), (11000.0, 1.0)):
        y = d.process(np.sin(2 * np.pi * f * i / FS)[:, None])[:, 0]
        j = np.arange(y.size)[n // 2:]
        # Output sample j is the input at index 2 j - delay.
        np.testing.assert_allclose(y[n // 2:],
                                   expected
                                   * np.sin(2 * np.pi * f * (2 * j - d.delay_samples) / FS),
                                   atol=2e-3)
    d2 = DaqDecimator(2, taps, 1)
    # would alias to 5.6 kHz
    y = d2.process(np.sin(2 * np.pi * 20000.0 * i / FS)[:, None])[n // 2:, 0]
    assert np.max(np.abs(y)) < 1e-4                                            # >= 80 dB down


def test_decimator_streams_like_one_long_filter():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(6000, 2))
    one = DaqDecimator(2, 101, 2).process(x)
    d = DaqDecimator(2, 101, 2)
    parts = np.concatenate([d.process(x[a:a + 1000]) for a in range(0, 6000, 1000)])
    np.testing.assert_allclose(parts, one, atol=1e-12)


def test_chain_is_continuous_across_blocks():
    """Two 0.1 s blocks give exactly what one 0.2 s block gives: no gap, no overlap, no
    reset of any filter, oscillator phase or noise generator at block boundaries."""
    rng = np.random.default_rng(3)
    a = RigChain(RigConfig(block_duration_s=0.1, seed=5))
    b = RigChain(RigConfig(block_duration_s=0.2, seed=5))
    bearing = rng.normal(size=(b.n_model, 2))
    w = np.linspace(30.0, 40.0, b.n_model)
    one = b.process(bearing, w)
    halves = [a.process(bearing[:a.n_model], w[:a.n_model]),
              a.process(bearing[a.n_model:], w[a.n_model:])]
    for sid in one:
        np.testing.assert_allclose(np.concatenate([h[sid] for h in halves], axis=1), one[sid],
                                   atol=1e-5)
    assert one['triaxial'].shape == (3, 5120) and one['uniaxial'].shape == (2, 10240)


def test_noise_with_a_path_of_its_own_adds_to_the_bearing_through_the_positions_modes():
    """A position with ``noise_modes``: its structure-borne noise passes those modes and the
    bearing and drivetrain lines the position's own, so the stream is (to float32 rounding,
    sensor noise off: the chain is linear) the sum of two rigs, one with the position's modes and
    no noise, one with the noise's modes as the position's and neither bearing nor lines. The
    same seed draws the same noise in both. Against one path for both (the noise through the
    position's modes too) the noise channel differs by its whole size."""
    bearing_modes = ((5600.0,), (0.03,), (0.25,))
    noise_modes = ((1500.0, 0.05, 0.6), (7000.0, 0.04, 0.3))
    both = _path(modes_hz=bearing_modes[0], damping=bearing_modes[1],
                 participation=bearing_modes[2], structural_noise_m_s2=2.0,
                 noise_modes=noise_modes)
    parts = [dataclasses.replace(both, structural_noise_m_s2=0.0, noise_modes=None),
             dataclasses.replace(both, modes_hz=tuple(m[0] for m in noise_modes),
                                 damping=tuple(m[1] for m in noise_modes),
                                 participation=tuple(m[2] for m in noise_modes),
                                 bearing_gain=0.0, drivetrain_gain=0.0, noise_modes=None)]
    rng = np.random.default_rng(4)
    chains = [RigChain(RigConfig(paths=(p,), seed=9, sensor_noise=False))
              for p in (both, *parts)]
    bearing = rng.normal(0.0, 5.0, (chains[0].n_model, 2))
    w = np.full(chains[0].n_model, 2 * np.pi * 10.0)
    for _ in range(2):                  # two blocks: every filter state carried
        out = [c.process(bearing, w) for c in chains]
    for sid in out[0]:
        scale = float(np.abs(out[0][sid]).max())
        np.testing.assert_allclose(out[0][sid], out[1][sid] + out[2][sid], atol=1e-6 * scale)
    one = RigChain(RigConfig(paths=(dataclasses.replace(both, noise_modes=None),), seed=9,
                             sensor_noise=False))
    for _ in range(2):
        single = one.process(bearing, w)
    diff = single['triaxial'][2] - out[0]['triaxial'][2]       # z: noise only (no bearing)
    assert np.std(diff) > 0.3 * np.std(out[0]['triaxial'][2])


def test_chain_rejects_rates_it_cannot_produce_and_nan_input():
    tri, uni = default_streams(triaxial_rate_hz=20000.0)
    with pytest.raises(RigConfigError, match='20000.0 Hz must divide the model rate') as e:
        RigChain(RigConfig(streams=(tri, uni)))
    assert e.value.field == 'triaxial.rate_hz'
    with pytest.raises(RigConfigError, match='whole number of samples') as e:
        RigChain(RigConfig(block_duration_s=0.10001))
    assert e.value.field == 'block_duration_s'
    c = RigChain(RigConfig())
    bad = np.zeros((c.n_model, 2))
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match='NaN'):
        c.process(bad, np.full(c.n_model, 10.0))


def test_uniaxials_measure_along_their_mounting_axes():
    tri, uni = default_streams()
    assert uni.channel_axes == ['+y', '+x'] and tri.channel_axes == ['+x', '+y', '+z']
    assert axis_label((0.6, 0.8, 0.0)) == '0.6,0.8,0'


def test_speed_track_coverage_and_hold():
    s = ShaftSpeedTrack()
    for k in range(5):
        assert s.add(0.005 * k, 10.0 + k, 25.0 + 2.5 * k)
    assert not s.add(0.01, 99.0, 99.0)            # older than the last knot: ignored
    assert not s.add(0.03, float('nan'), 1.0)
    assert s.covers(0.0, 0.02) and not s.covers(0.0, 0.021)
    assert float(s.speed_at(0.0075)) == pytest.approx(11.5)
    assert s.motor_ratio() == pytest.approx(2.5)
    s.hold_until(0.1)
    assert s.covers(0.0, 0.1) and float(s.speed_at(0.09)) == pytest.approx(14.0)
    s.prune_before(0.012)
    assert s.t[0] == pytest.approx(0.01) and s.covers(0.012, 0.1)


def _path(**change):
    return dataclasses.replace(StructuralPath(), **change)


@pytest.mark.parametrize('change, field', [
    ({'model_rate_hz': 0.0}, 'model_rate_hz'),
    ({'block_duration_s': 0.1 + 1 / 102400}, 'block_duration_s'),            # half a model sample
    # 1 sample: no 25.6 kHz
    ({'model_rate_hz': 51200.0, 'block_duration_s': 1 / 51200}, 'block_duration_s'),
    ({'shaft_1x_m_s2': (0.2, 0.3)}, 'shaft_1x_m_s2'),
    ({'shaft_1x_m_s2': (0.2, -0.3, 0.1)}, 'shaft_1x_m_s2'),
    ({'mesh_m_s2': (2.0, 1.2, 1.0)}, 'mesh_m_s2'),
    ({'reference_speed_rad_s': 0.0}, 'reference_speed_rad_s'),
    # above fs/2 = 25.6 kHz
    ({'paths': (_path(modes_hz=(5600.0, 30000.0)),)}, 'paths.housing.modes_hz'),
    ({'paths': (_path(damping=(0.03,)),)}, 'paths.housing.damping'),
    ({'paths': (_path(damping=(0.03, 1.5)),)}, 'paths.housing.damping'),
    ({'paths': (_path(participation=(0.25,)),)}, 'paths.housing.participation'),
    ({'paths': (_path(participation=(0.6, 0.6)),)}, 'paths.housing.participation'),
    ({'paths': (_path(bearing_gain=-1.0),)}, 'paths.housing.bearing_gain'),
    ({'paths': (_path(noise_modes=((30000.0, 0.05, 0.2),)),)},
     'paths.housing.noise_modes[0].frequency_hz'),
    ({'paths': (_path(noise_modes=((1000.0, 0.05, 0.7), (2000.0, 0.05, 0.7))),)},
     'paths.housing.noise_modes'),
    ({'paths': (_path(), _path())}, 'paths'),
    ({'paths': ()}, 'paths'),
    ({'streams': (dataclasses.replace(default_streams()[0],
                                      positions=('housing', 'base', 'housing')),)},
     'triaxial.positions'),
    ({'streams': (default_streams()[0], dataclasses.replace(default_streams()[1], axes=()))},
     'uniaxial.axes'),
    ({'streams': (dataclasses.replace(default_streams()[0], sensor_model='X1'),
                  default_streams()[1])},
     'triaxial.sensor_model'),
    ({'streams': default_streams(uniaxial_rate_hz=30000.0)}, 'uniaxial.rate_hz'),
])
def test_rig_config_errors_name_their_field(change, field):
    """Each invalid field raises RigConfigError naming that field (so the node can name its
    parameter)."""
    with pytest.raises(RigConfigError) as e:
        RigChain(RigConfig(**change))
    assert e.value.field == field and str(e.value).startswith(field + ': ')
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize('teeth',
                         [[32, 80, 48], [32, 80, 48, 72, 10], [32, 7, 48, 72], [32, 80.5, 48, 72]])
def test_gearbox_from_teeth_names_the_gearbox(teeth):
    with pytest.raises(RigConfigError) as e:
        Gearbox.from_teeth(teeth)
    assert e.value.field == 'gearbox'


@pytest.mark.parametrize('teeth, ratio_to_motor, mismatch', [
    ([32, 80, 48, 72], 0.4, False),            # seed: 32/80
    ([32, 80, 48, 72], 1 / 2.5, False),
    ([32, 80, 48, 72], 0.0, False),            # not stated by the publisher
    ([32, 80, 48, 72], 1 / 3.0, True),         # speed_profile on a 3:1 first stage
    ([30, 90, 48, 72], 1 / 3.0, False),
    ([30, 90, 48, 72], 0.4, True),
    ([32, 80, 48, 72], 0.4 * (1 + 1e-4), True),   # 0.01 %: a real (if small) disagreement
])
def test_gearbox_checks_the_ratio_speed_profile_states(teeth, ratio_to_motor, mismatch):
    text = Gearbox.from_teeth(teeth).ratio_mismatch(ratio_to_motor)
    assert (text is not None) == mismatch
    if mismatch:
        assert str(teeth) in text
