"""The fast multibody integrator against the reference on a short damaged case.

Tolerances of the published comparison (docs/model.md): in the published band
(<= 0.4 fs_out) the housing-acceleration RMS within 0.5 dB, the SES lines at k x BPFO
(k = 1..3) within 1 dB, the cage slip within 0.02 % absolute, the largest contact force
within 2 %. The reference integrator is converged for this case (halving its step changes
these figures by < 0.05 dB / 0.1 %), so the difference is the fast integrator's error.

At 100 rpm with a spall the horizontal channel is weak (0.03 m/s^2 against 0.5 vertical)
and the reference is not converged there (first order: +0.9 dB at half its step, +2.1 dB at
0.305 us); the fast result must lie within what the reference spans over that refinement,
+-0.5 dB. Before the secant-slope film step (kernels.film_traction_secant) the fast
integrator sustained a numerical stick-slip oscillation of a loaded ball's spin there
(~7-8 kHz, +15 dB horizontal).
"""

import math

import numpy as np
import pytest

from bearing_sim.model import BearingModel, Defect, ModelConfig
from bearing_sim.model.run import simulate
from model_accuracy import compare_figures, run_figures

FS = 25600.0
W600 = 600 * 2 * math.pi / 60
W100 = 100 * 2 * math.pi / 60
SETTLE_S = 0.1
DUR_S = 0.5


def _figures(integrator, w=W600, dur_s=DUR_S, max_step_s=None):
    cfg = ModelConfig(output_rate_hz=FS, defect=Defect(), integrator=integrator,
                      max_step_s=max_step_s)
    _, acc, st = simulate(cfg, [0.0, 1e6], [w, w], SETTLE_S + dur_s)
    i0 = int(SETTLE_S * FS)
    bpfo_hz = cfg.bearing_data.fault_orders()['BPFO'] * w / (2 * math.pi)
    return run_figures(acc[i0:], {k: v[i0:] for k, v in st.items()}, cfg, bpfo_hz)


@pytest.fixture(scope='module')
def reference_600rpm():
    return _figures('reference')


# the default step (6.51 us) and the longer option (9.77 us, substeps over the defect)
@pytest.fixture(scope='module', params=[None, 9.8e-6], ids=['default_step', 'step_9u8'])
def diff(request, reference_600rpm):
    return compare_figures(_figures('fast', max_step_s=request.param), reference_600rpm)


def test_fast_integrator_takes_longer_steps():
    fast = BearingModel(ModelConfig(output_rate_hz=FS, integrator='fast'))
    ref = BearingModel(ModelConfig(output_rate_hz=FS, integrator='reference'))
    assert fast.dt_s > 2.5 * ref.dt_s and ref.dt_s == pytest.approx(1 / (16 * FS))


def test_fast_matches_reference_on_a_spall_at_600rpm(diff):
    assert abs(diff['rms_x_db']) <= 0.5 and abs(diff['rms_y_db']) <= 0.5
    for k in (1, 2, 3):
        assert abs(diff[f'ses_{k}x_db']) <= 1.0, k
    assert abs(diff['cage_slip_pct_abs']) <= 0.02
    assert abs(diff['max_contact_force_pct']) <= 2.0



@pytest.fixture(scope='module')
def reference_100rpm():
    """The reference at its step and 8x finer (the converged side), spall at 100 rpm."""
    return _figures('reference', W100, 0.4), _figures('reference', W100, 0.4, max_step_s=0.31e-6)


@pytest.mark.parametrize('max_step_s', [None, 9.8e-6], ids=['default_step', 'step_9u8'])
def test_fast_has_no_spin_limit_cycle_on_a_spall_at_100rpm(max_step_s, reference_100rpm):
    ref, fine = reference_100rpm
    fast = _figures('fast', W100, 0.4, max_step_s=max_step_s)
    lo, hi = sorted((ref['rms_x_m_s2'], fine['rms_x_m_s2']))
    tol = 10 ** (0.5 / 20)
    assert lo / tol <= fast['rms_x_m_s2'] <= hi * tol, (fast['rms_x_m_s2'], lo, hi)
    d = compare_figures(fast, ref)
    assert abs(d['rms_y_db']) <= 0.5
    for k in (1, 2, 3):
        assert abs(d[f'ses_{k}x_db']) <= 1.0, k
    assert abs(d['cage_slip_pct_abs']) <= 0.02
    assert abs(d['max_contact_force_pct']) <= 2.0


def _low_band_bpfo_lines(integrator, max_step_s=None):
    """Amplitudes [m/s^2] of the 1x/2x BPFO lines of the vertical acceleration below 100 Hz
    (what validate's order tracking sees), 2 mm spall at 600 rpm."""
    from scipy.signal import butter, sosfiltfilt
    cfg = ModelConfig(output_rate_hz=FS, defect=Defect(), integrator=integrator,
                      max_step_s=max_step_s)
    _, acc, _ = simulate(cfg, [0.0, 1e6], [W600, W600], SETTLE_S + DUR_S)
    y = sosfiltfilt(butter(8, 100.0, fs=FS, output='sos'), acc[int(SETTLE_S * FS):, 1])
    bpfo_hz = cfg.bearing_data.fault_orders()['BPFO'] * W600 / (2 * math.pi)
    win = np.hanning(len(y))
    t = np.arange(len(y)) / FS
    return np.array([2 * abs(np.sum(y * win * np.exp(-2j * math.pi * k * bpfo_hz * t))) / win.sum()
                     for k in (1, 2)])


@pytest.mark.parametrize('max_step_s', [None, 9.8e-6], ids=['default_step', 'step_9u8'])
def test_fast_keeps_the_low_band_ball_pass_lines(max_step_s):
    # the implicit normal correction acts on the ball; without its reaction on the rings
    # momentum leaked whenever the implicit share changed (a ball entering or leaving the load
    # zone): a spurious low-frequency line at the ball-pass rate, +11 dB at 1x at 6.51 us
    ref = _low_band_bpfo_lines('reference')
    fast = _low_band_bpfo_lines('fast', max_step_s)
    assert np.all(np.abs(20 * np.log10(fast / ref)) <= 2.0), (fast, ref)
