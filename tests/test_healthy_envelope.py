"""A healthy multi-body bearing shows no line at k x BPFO in its envelope spectrum at 100 rpm.

The criterion of the validation (tools/validate.py, reports/validation.md): the model's
vertical housing acceleration plus the rig's broadband floor; the squared envelope spectrum
(SES) of the housing band; each line k x BPFO (k = 1..3) over its local median floor must stay
below the level that the same measurement on the noise alone exceeds with probability 1e-3
per line. The thresholds are the committed validation run's Monte-Carlo over 10 000 noise
records (reports/validation.json, settings.ses_threshold_db: 12.0/12.5/12.8 dB). 100 rpm is
the hard case: the rig's structural floor scales with speed^2, so it is 36x lower than at
600 rpm. Positive control: the same bearing with a rigid cage (no bending of the cage bars)
shows its ball-cage hand-over forces as a 1x BPFO line of about 16 dB.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from bearing_diag.dsp.envelope import envelope_spectrum
from bearing_sim.model import BearingModel, ModelConfig
from bearing_sim.model import kernels as kn

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
import validate  # noqa: E402  (the validation's own measurement: one definition of it)

RPM = 100.0


def _ses_lines_db(rigid_cage: bool):
    cfg = ModelConfig(output_rate_hz=validate.FS)
    m = BearingModel(cfg)
    if rigid_cage:
        m._P[kn.P_KBAR] = 0.0          # 0 = no bar compliance: the pocket is Hertz alone
    w = RPM * 2 * math.pi / 60
    n_hz = RPM / 60
    fs = validate.FS
    m.advance(int(round(validate.SETTLE_S * fs)), [0.0], [w])
    n = int(round(validate.TURNS / n_hz * fs))
    y = np.concatenate([m.advance(min(25600, n - i), [0.0], [w]).accel_m_s2[:, 1]
                        for i in range(0, n, 25600)])
    noise, _ = validate.background_noise(len(y), w, seed=int(RPM))
    lo, hi, _ = validate.housing_band(cfg)
    fe, se = envelope_spectrum(y + noise, fs, lo, hi)
    bpfo = cfg.bearing_data.fault_orders()['BPFO'] * n_hz
    return np.array(
        [validate.line_level_db(fe, se, k * bpfo, fe[1] - fe[0])[2] for k in (1, 2, 3)])


@pytest.fixture(scope='module')
def thresholds_db():
    report = json.loads((ROOT / 'reports' / 'validation.json').read_text())
    assert report['settings']['turns'] == validate.TURNS
    return np.array(report['settings']['ses_threshold_db'])


def test_healthy_lines_stay_below_what_the_noise_alone_reaches(thresholds_db):
    levels = _ses_lines_db(rigid_cage=False)
    assert np.all(levels < thresholds_db), (levels, thresholds_db)


def test_rigid_cage_shows_the_ball_cage_line(thresholds_db):
    levels = _ses_lines_db(rigid_cage=True)
    assert levels[0] > thresholds_db[0], (levels, thresholds_db)
