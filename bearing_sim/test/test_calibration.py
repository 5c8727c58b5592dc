"""The path fit recovers known modes, gain and noise from a synthetic record.

The record is made the way the rig makes one: a source at the housing (band-limited noise of known
PSD), white structure-borne noise, both through the rig's own housing filter
(:class:`bearing_sim.rig.housing.HousingModes`), plus white electrical noise; its Welch PSD (10 Hz
bins, 20 s: ~400 averages, so each bin scatters by ~0.2 dB) is what the fit sees, with the source's
PSD computed from its filter. Tolerances: the fit's resolution and the model's known bias, stated
per test.
"""
import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from bearing_sim.calibration import (
    ORDER_BIN_HZ,
    PathFit,
    fit_noise_highpass,
    fit_path,
    flat_path,
    follows_speed,
    log_median,
    model_psd,
    narrow_lines,
    order_lines,
    pick_modes,
    record_psd,
    transmissibility,
    white_psd,
    white_rms,
)
from bearing_sim.rig.housing import HousingModes, housing_transmissibility

FS = 48000.0
MODES = ([1800.0, 3000.0, 5200.0], [0.03, 0.03, 0.04], [0.2, 0.4, 0.15])
# gain [-], structural and electrical noise rms at FS [m/s^2]
GAIN, NS_RMS, NE_RMS = 0.5, 0.4, 0.02


def _record(seconds=20.0, seed=7, line=None):
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    sos = signal.butter(4, [2000.0, 8000.0], btype='bandpass', fs=FS, output='sos')
    src = signal.sosfilt(sos, rng.normal(0.0, 3.0, n))
    h = HousingModes(*MODES, FS, n_dirs=1)
    y = (h.process((GAIN * src + rng.normal(0.0, NS_RMS, n))[:, None])[:, 0]
         + rng.normal(0.0, NE_RMS, n))
    if line is not None:
        y = y + line[1] * math.sqrt(2) * np.sin(2 * np.pi * line[0] * np.arange(n) / FS)
    f, p = signal.welch(y, FS, nperseg=4800)
    _, hs = signal.sosfreqz(sos, worN=f, fs=FS)
    src_psd = 9.0 * np.abs(hs) ** 2 / (0.5 * FS)
    return f, p, src_psd


def test_transmissibility_is_the_rig_housing_filter():
    f = np.linspace(10.0, 20000.0, 500)
    assert (transmissibility(f, *MODES)
            == pytest.approx(np.abs(housing_transmissibility(f, *MODES)) ** 2, rel=1e-12))


def test_white_noise_rms_and_psd_are_inverse():
    assert white_rms(white_psd(0.3, FS), FS) == pytest.approx(0.3, rel=1e-12)
    assert white_psd(1.0, 2.0) == pytest.approx(1.0)        # rms^2 spread over fs / 2 = 1 Hz


def test_fit_recovers_known_modes_gain_and_noise():
    f, p, src = _record()
    fit = fit_path(f, p, src, (200.0, 12000.0), max_modes=3)
    # frequencies within 1 % (the smoothing leaves the peak where it is; 10 Hz bins), damping and
    # participation within 15 % (their product sets the peak height, their ratio its width: both
    # seen through a 150 Hz running median, which widens a 108-416 Hz half-power band a little)
    assert fit.modes_hz == pytest.approx(MODES[0], rel=0.01)
    assert fit.damping == pytest.approx(MODES[1], rel=0.15)
    assert fit.participation == pytest.approx(MODES[2], rel=0.15)
    assert fit.gain == pytest.approx(GAIN, rel=0.15)
    assert white_rms(fit.structural_noise_psd, FS) == pytest.approx(NS_RMS, rel=0.15)
    # the model then matches the smoothed record to within its bins' scatter and the median's bias
    assert fit.rms_error_db < 0.5
    assert fit.start is not None and len(fit.start.modes_hz) == 3


def test_noise_path_is_found_with_the_bearings_path_held():
    """The noise through modes of its own, the source through a flat path (a rig file's
    ``noise_modes`` and ``modes: []``): with the bearing's path held, the fit finds the noise's
    modes (tolerances as above), and one path for both would not describe the record (the source
    band 2-8 kHz then passes the noise's modes: its error is several times the two-path fit's).
    The source at a fifth of the gain above, so that the noise's modes stand over it."""
    gain = GAIN / 5
    rng = np.random.default_rng(11)
    n = int(20.0 * FS)
    sos = signal.butter(4, [2000.0, 8000.0], btype='bandpass', fs=FS, output='sos')
    src = signal.sosfilt(sos, rng.normal(0.0, 3.0, n))
    noise = HousingModes(*MODES, FS, n_dirs=1).process(rng.normal(0.0, NS_RMS, n)[:, None])[:, 0]
    y = gain * src + noise + rng.normal(0.0, NE_RMS, n)
    f, p = signal.welch(y, FS, nperseg=4800)
    _, hs = signal.sosfreqz(sos, worN=f, fs=FS)
    src_psd = 9.0 * np.abs(hs) ** 2 / (0.5 * FS)
    ne = white_psd(NE_RMS, FS)
    fit = fit_path(f, p, src_psd, (200.0, 12000.0), max_modes=3, electrical_noise_psd=ne,
                   bearing_modes=((), (), ()))
    assert fit.bearing_modes == ((), (), ())
    assert fit.modes_hz == pytest.approx(MODES[0], rel=0.01)
    assert fit.damping == pytest.approx(MODES[1], rel=0.15)
    assert fit.participation == pytest.approx(MODES[2], rel=0.15)
    assert fit.gain == pytest.approx(gain, rel=0.15)
    assert white_rms(fit.structural_noise_psd, FS) == pytest.approx(NS_RMS, rel=0.15)
    assert fit.rms_error_db < 0.5
    # the model's two terms: the source flat, the noise through the fitted modes
    flat = dataclasses.replace(fit, structural_noise_psd=0.0, electrical_noise_psd=0.0)
    assert model_psd(f, src_psd, flat) == pytest.approx(fit.gain ** 2 * src_psd, rel=1e-12)
    one = fit_path(f, p, src_psd, (200.0, 12000.0), max_modes=3, electrical_noise_psd=ne)
    assert one.rms_error_db > 3 * fit.rms_error_db


def test_held_electrical_noise_stays_and_the_rest_is_still_found():
    f, p, src = _record()
    ne = white_psd(NE_RMS, FS)
    fit = fit_path(f, p, src, (200.0, 12000.0), max_modes=3, electrical_noise_psd=ne)
    assert fit.electrical_noise_psd == ne
    assert fit.modes_hz == pytest.approx(MODES[0], rel=0.01)
    assert fit.gain == pytest.approx(GAIN, rel=0.15)


def test_narrow_line_is_reported_not_fitted_as_a_mode():
    # An electrical line of 0.2 m/s^2 rms at 4140 Hz: the modes do not move onto it, and it is
    # reported with its rms within 10 % (its power spreads over the Hann window's 3 bins, all
    # counted).
    f, p, src = _record(line=(4140.0, 0.2))
    fit = fit_path(f, p, src, (200.0, 12000.0), max_modes=3)
    assert fit.modes_hz == pytest.approx(MODES[0], rel=0.01)
    (fl, rl), = [ln for ln in fit.lines if abs(ln[0] - 4140.0) < 20.0]
    assert rl == pytest.approx(0.2, rel=0.1)


def test_pick_modes_reads_frequency_and_half_power_damping():
    # One mode of damping 0.02 at 3 kHz over white noise: |T|^2 has its half-power points at
    # f (1 +/- zeta) for light damping: peak picking gives zeta within 10 %.
    f = np.arange(0.0, 24000.0, 5.0)
    psd = transmissibility(f, [3000.0], [0.02], [0.3])
    fr, z, h = pick_modes(f, psd, max_modes=2)
    assert fr == pytest.approx([3000.0], abs=5.0)
    assert z == pytest.approx([0.02], rel=0.1)
    assert h[0] == pytest.approx((0.3 / 0.04) ** 2, rel=0.2)


def test_flat_path_passes_the_sources_unchanged():
    from bearing_sim.rig.chain import StructuralPath
    p = StructuralPath('drive_end', (3000.0, 4000.0), (0.05, 0.03), (0.4, 0.1), 0.5, 0.7, 0.4)
    flat = flat_path(p)
    f = np.linspace(10.0, 20000.0, 300)
    assert (transmissibility(f, flat.modes_hz, flat.damping, flat.participation)
            == pytest.approx(1.0, abs=1e-12))
    kept = (flat.name, flat.bearing_gain, flat.drivetrain_gain, flat.structural_noise_m_s2)
    assert kept == ('drive_end', 1.0, 0.7, 0.0)
    flat.check(48000.0)                                  # a valid path of the rig


def test_record_psd_integrates_to_the_mean_square():
    # Parseval through Welch: the PSD's integral is the record's mean square (white noise, 1 %).
    x = np.random.default_rng(5).normal(0.0, 2.0, 480000)
    f, p = record_psd(x, FS)
    assert f[1] - f[0] == pytest.approx(10.0)
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(4.0, rel=0.01)


def test_model_psd_adds_the_noises():
    f = np.array([100.0, 1000.0])
    fit = PathFit([], [], [], 2.0, 1e-4, 1e-6)
    assert model_psd(f, np.array([1e-3, 0.0]), fit) == pytest.approx([4e-3 + 1e-4 + 1e-6,
                                                                      1e-4 + 1e-6])


def test_log_median_and_lines_leave_a_smooth_spectrum_alone():
    f = np.arange(0.0, 10000.0, 10.0)
    psd = 1e-5 * (1 + (f / 3000.0) ** 2) ** -1
    assert log_median(f, psd) == pytest.approx(psd, rel=0.02)
    assert narrow_lines(f, psd) == []


def test_bad_inputs_are_refused_with_the_reason():
    f = np.arange(0.0, 1000.0, 10.0)
    with pytest.raises(ValueError, match='one length'):
        fit_path(f, np.ones(f.size), np.ones(3), (0.0, 500.0))
    with pytest.raises(ValueError, match='band'):
        fit_path(f, np.ones(f.size), np.ones(f.size), (2000.0, 3000.0))
    with pytest.raises(ValueError, match='finite'):
        fit_path(f, np.full(f.size, np.nan), np.ones(f.size), (0.0, 500.0))


def test_fitted_document_sets_the_simulated_bearings_gain_in_either_schema():
    from bearing_sim.rig_calibrate import fitted_document
    fit = PathFit([3000.0], [0.04], [0.3], 0.8, white_psd(0.5, FS), 0.0, (100.0, 5400.0), 1.2)
    per_bearing = {'paths': [{'name': 'de', 'modes': [], 'bearing_gains': {'de': 0.5, 'fe': 0.1}}]}
    out = fitted_document(per_bearing, 0, fit, FS, 'rec.mat', 'de')['paths'][0]
    assert out['bearing_gains'] == {'de': 0.8, 'fe': 0.1} and 'bearing_gain' not in out
    assert out['structural_noise_m_s2'] == pytest.approx(0.5, abs=1e-4)
    assert out['modes'] == [{'frequency_hz': 3000.0, 'damping_ratio': 0.04, 'participation': 0.3}]
    single = {'paths': [{'name': 'de', 'modes': [], 'bearing_gain': 0.5}]}
    assert fitted_document(single, 0, fit, FS, 'rec.mat', 'de')['paths'][0]['bearing_gain'] == 0.8
    # the input is not changed
    assert per_bearing['paths'][0]['bearing_gains'] == {'de': 0.5, 'fe': 0.1}


def _tones(fs, seconds, parts, noise_rms=0.05, seed=3):
    """White noise plus sinusoids ``(frequency [Hz], rms [m/s^2])``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    x = rng.normal(0.0, noise_rms, t.size)
    for hz, rms in parts:
        x += math.sqrt(2.0) * rms * np.sin(2 * np.pi * hz * t + 0.3 * hz)
    return x


def test_order_lines_finds_the_shaft_harmonics_at_their_rms():
    # 29.93 Hz shaft, harmonics 1, 2, 4 at 0.02/0.01/0.03 m/s^2 rms over white noise whose PSD
    # in a 0.25 Hz bin is ~25 dB below the weakest line; 3 and 5 absent. Rms within 5 % (the
    # noise under the main lobe and the Welch estimate's scatter at 10 averages)
    fs, fr = 12000.0, 29.93
    x = _tones(fs, 20.0, [(fr, 0.02), (2 * fr, 0.01), (4 * fr, 0.03)])
    f, p = record_psd(x, fs, ORDER_BIN_HZ)
    found = {k: (hz, rms) for k, hz, rms in order_lines(f, p, fr, 6)}
    assert set(found) == {1, 2, 4}
    for k, rms in ((1, 0.02), (2, 0.01), (4, 0.03)):
        assert found[k][0] == pytest.approx(k * fr, abs=0.25)
        assert found[k][1] == pytest.approx(rms, rel=0.05)


def test_follows_speed_tells_an_order_from_a_fixed_line():
    # record B turns 1.4 % slower: a 161.75 Hz order line moves by 2.3 Hz (9 bins), a 360 Hz
    # mains line stays; a line that has neither place in B cannot be told
    fs = 12000.0
    ratio = 1773.0 / 1796.0
    b = _tones(fs, 10.0, [(161.75 * ratio, 0.05), (360.0, 0.05)], seed=4)
    f, p = record_psd(b, fs, ORDER_BIN_HZ)
    assert follows_speed(161.75, f, p, ratio) is True
    assert follows_speed(360.0, f, p, ratio) is False
    assert follows_speed(1000.0, f, p, ratio) is None
    assert follows_speed(20.0, f, p, ratio) is None          # 0.3 Hz apart: one bin


def test_noise_highpass_corner_is_recovered():
    # a noise PSD N_s |H|^2 (second order at 300 Hz) + a white floor: the fit gives the corner
    # back within 5 % (the running median of a smooth model spectrum has no scatter)
    f = np.arange(0.0, 2000.0, 1.0)
    fit = PathFit([1000.0], [0.05], [0.0], 1.0, 1e-5, 1e-9)
    real = model_psd(f, np.zeros_like(f), PathFit([1000.0], [0.05], [0.0], 1.0, 1e-5, 1e-9,
                                                  noise_highpass_hz=300.0))
    assert fit_noise_highpass(f, real, np.zeros_like(f), fit, (20.0, 500.0)) == pytest.approx(
        300.0, rel=0.05)
