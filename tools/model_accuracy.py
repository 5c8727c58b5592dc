"""Accuracy figures of one model run against another (fast vs reference integrator).

What is compared is what the rig publishes: the housing acceleration in the published band
(0 .. 0.4 fs_out, the anti-alias pass band), the squared-envelope-spectrum (SES) lines at
k x BPFO of the housing-resonance band (what the diagnostics detect), the cage slip and
the largest ball-race contact force. Used by ``bench/bench_model.py``
(``sim_fast_vs_reference``) and ``tests/test_fast_integrator.py``.

Not a module of ``bearing_sim``: the SES lines are measured with the diagnostics' own
``bearing_diag.dsp`` (the model does not depend on the diagnostics), so this helper lives
beside the benchmark and the tests that use both (``tools/`` is on their path).
"""

from __future__ import annotations

import math
from typing import Dict

import numpy as np

from bearing_diag.dsp.envelope import envelope_spectrum
from bearing_diag.dsp.spectrum import refine_peak
from bearing_sim.model.antialias import PASS_EDGE
from bearing_sim.model.config import ModelConfig

__all__ = ['band_rms', 'housing_band_hz', 'ses_line_levels_db', 'run_figures', 'compare_figures']


def band_rms(accel_m_s2: np.ndarray, fs_hz: float) -> np.ndarray:
    """RMS [m/s^2] of each column of ``accel_m_s2`` in the published band 0 .. 0.4 fs (DC out)."""
    x = np.asarray(accel_m_s2, dtype=float)
    x = x - x.mean(axis=0)
    X = np.fft.rfft(x, axis=0)
    f = np.fft.rfftfreq(len(x), 1.0 / fs_hz)
    band = (f > 0) & (f <= PASS_EDGE * fs_hz)
    return np.sqrt(2.0 * np.sum(np.abs(X[band]) ** 2, axis=0)) / len(x)


def housing_band_hz(cfg: ModelConfig):
    """Demodulation band around the housing mode, as tools/validate.py uses: (0.5 f_h, 4 f_h)."""
    b = cfg.bearing_data
    f_h = (math.sqrt(cfg.housing_stiffness_n_m / (b.outer_ring_mass_kg + cfg.housing_mass_kg))
           / (2 * math.pi))
    return 0.5 * f_h, min(4.0 * f_h, PASS_EDGE * cfg.output_rate_hz)


def ses_line_levels_db(y_m_s2: np.ndarray, cfg: ModelConfig, line_hz: float, harmonics=(1, 2, 3)):
    """SES levels [dB re (m/s^2)^2] of the lines at k x ``line_hz`` (peak within +-3 %)."""
    lo, hi = housing_band_hz(cfg)
    fe, se = envelope_spectrum(np.asarray(y_m_s2, dtype=float), cfg.output_rate_hz, lo, hi)
    return [20.0 * math.log10(max(refine_peak(fe, se, k * line_hz, 0.03 * k * line_hz)[1], 1e-300))
            for k in harmonics]


def run_figures(accel_m_s2, states, cfg: ModelConfig, line_hz: float) -> Dict[str, object]:
    """The figures of one run: band RMS x/y, SES lines k = 1..3 (vertical channel), mean cage
    slip [%], largest and mean largest contact force [N]."""
    rms = band_rms(accel_m_s2, cfg.output_rate_hz)
    return {'rms_x_m_s2': float(rms[0]), 'rms_y_m_s2': float(rms[1]),
            'ses_db': ses_line_levels_db(np.asarray(accel_m_s2)[:, 1], cfg, line_hz),
            'cage_slip_pct': 100.0 * float(np.mean(states['cage_slip'])),
            'max_contact_force_n': float(np.max(states['max_contact_force_n'])),
            'mean_max_contact_force_n': float(np.mean(states['max_contact_force_n']))}


def compare_figures(test: Dict[str, object], ref: Dict[str, object]) -> Dict[str, float]:
    """Differences test - ref: RMS [dB] (x, y), SES lines [dB], slip [% absolute], largest
    contact force [%]."""
    out = {'rms_x_db': 20.0 * math.log10(test['rms_x_m_s2'] / ref['rms_x_m_s2']),
           'rms_y_db': 20.0 * math.log10(test['rms_y_m_s2'] / ref['rms_y_m_s2'])}
    for k, (a, b) in enumerate(zip(test['ses_db'], ref['ses_db']), start=1):
        out[f'ses_{k}x_db'] = a - b
    out['cage_slip_pct_abs'] = test['cage_slip_pct'] - ref['cage_slip_pct']
    out['max_contact_force_pct'] = 100.0 * (
        test['max_contact_force_n'] / ref['max_contact_force_n'] - 1.0)
    out['mean_max_contact_force_pct'] = 100.0 * (test['mean_max_contact_force_n']
                                                 / ref['mean_max_contact_force_n'] - 1.0)
    return out
